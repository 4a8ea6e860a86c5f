//! API keys on both transports: without a key, with a wrong key, with a right
//! one, and the operational routes exempt or not as configured.

mod common;

use common::{TestApp, grpc_plan};
use patrol::grpc::pb;
use pb::patrol_planner_client::PatrolPlannerClient;
use serde_json::json;
use tonic::Code;
use tonic::metadata::MetadataValue;
use tonic::transport::Channel;

async fn app(exempt: bool) -> TestApp {
    TestApp::spawn_with(|c| {
        c.api_keys = "gateway-key-1,fleet-key-2".parse().unwrap();
        c.auth_exempt_health = exempt;
    })
    .await
}

fn plan() -> serde_json::Value {
    json!({"contour": {"type": "circle", "radius": 5}, "samples": 40, "count": 10})
}

#[tokio::test]
async fn http_needs_a_valid_bearer_key() {
    let app = app(true).await;
    let url = app.url("/v1/plans");
    let none = app.client.post(&url).json(&plan()).send().await.unwrap();
    assert_eq!(none.status(), 401);
    assert_eq!(none.headers()["www-authenticate"], "Bearer");
    let problem: serde_json::Value = none.json().await.unwrap();
    assert_eq!(problem["type"], "urn:patrol:problem:unauthenticated");
    let wrong = app
        .client
        .post(&url)
        .bearer_auth("gateway-key-2")
        .json(&plan())
        .send()
        .await
        .unwrap();
    assert_eq!(wrong.status(), 401);
    let right = app
        .client
        .post(&url)
        .bearer_auth("fleet-key-2")
        .json(&plan())
        .send()
        .await
        .unwrap();
    assert_eq!(right.status(), 200);
    for path in ["/healthz", "/readyz", "/metrics"] {
        let r = app.client.get(app.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path} is exempt");
    }
    let r = app.get("/openapi.json").await;
    assert_eq!(r.status(), 401, "the document is not an operational route");
}

#[tokio::test]
async fn health_can_require_a_key_too() {
    let app = app(false).await;
    let r = app.client.get(app.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 401);
    let r = app
        .client
        .get(app.url("/healthz"))
        .bearer_auth("gateway-key-1")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
}

async fn channel(app: &TestApp) -> Channel {
    Channel::from_shared(format!("http://{}", app.grpc_addr))
        .unwrap()
        .connect()
        .await
        .unwrap()
}

#[tokio::test]
async fn grpc_needs_a_valid_key_in_the_metadata() {
    let app = app(true).await;
    let mut client = PatrolPlannerClient::new(channel(&app).await);
    let err = client.plan(grpc_plan()).await.unwrap_err();
    assert_eq!(err.code(), Code::Unauthenticated);

    let mut wrong = tonic::Request::new(grpc_plan());
    wrong
        .metadata_mut()
        .insert("authorization", MetadataValue::from_static("Bearer nope"));
    assert_eq!(
        client.plan(wrong).await.unwrap_err().code(),
        Code::Unauthenticated
    );

    let mut right = tonic::Request::new(grpc_plan());
    right.metadata_mut().insert(
        "authorization",
        MetadataValue::from_static("Bearer gateway-key-1"),
    );
    let plan = client.plan(right).await.unwrap().into_inner();
    assert_eq!(plan.waypoints.len(), 10);

    // Health answers without a key when exempt.
    use tonic_health::pb::HealthCheckRequest;
    use tonic_health::pb::health_client::HealthClient;
    let mut health = HealthClient::new(channel(&app).await);
    assert!(
        health
            .check(HealthCheckRequest {
                service: String::new()
            })
            .await
            .is_ok()
    );
}

#[tokio::test]
async fn grpc_health_can_require_a_key() {
    use tonic_health::pb::HealthCheckRequest;
    use tonic_health::pb::health_client::HealthClient;
    let app = app(false).await;
    let mut health = HealthClient::new(channel(&app).await);
    let err = health
        .check(HealthCheckRequest {
            service: String::new(),
        })
        .await
        .unwrap_err();
    assert_eq!(err.code(), Code::Unauthenticated);
}

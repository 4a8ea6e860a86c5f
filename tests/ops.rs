//! The operational routes, and the OpenAPI document checked against the
//! router it describes.

mod common;

use std::collections::BTreeSet;

use common::TestApp;
use serde_json::Value;

/// Every route the service serves, as (method, path).
const ROUTES: &[(&str, &str)] = &[
    ("GET", "/healthz"),
    ("GET", "/metrics"),
    ("GET", "/openapi.json"),
    ("GET", "/readyz"),
    ("POST", "/v1/analysis/bifurcation"),
    ("POST", "/v1/analysis/lyapunov"),
    ("POST", "/v1/analysis/predictability"),
    ("POST", "/v1/analysis/surveillance"),
    ("POST", "/v1/analysis/vicinity"),
    ("POST", "/v1/fleet/analysis/detection"),
    ("POST", "/v1/fleet/plans"),
    ("POST", "/v1/fleet/plans/stream"),
    ("POST", "/v1/fleet/simulations"),
    ("POST", "/v1/fleet/simulations/stream"),
    ("POST", "/v1/plans"),
    ("POST", "/v1/plans/stream"),
    ("POST", "/v1/simulations"),
    ("POST", "/v1/simulations/stream"),
];

#[tokio::test]
async fn probes_answer() {
    let app = TestApp::spawn().await;
    let r = app.client.get(app.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.json::<Value>().await.unwrap()["status"], "ok");
    let r = app.client.get(app.url("/readyz")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.json::<Value>().await.unwrap()["status"], "ready");
}

#[tokio::test]
async fn metrics_count_requests_latency_and_waypoints() {
    let app = TestApp::spawn().await;
    let body = serde_json::json!({"contour": {"type": "circle", "radius": 5}, "samples": 40, "count": 250});
    assert_eq!(app.post("/v1/plans", &body).await.status(), 200);
    assert_eq!(app.post("/v1/plans", &body).await.status(), 200);
    let bad =
        serde_json::json!({"contour": {"type": "circle", "radius": 0}, "samples": 40, "count": 1});
    assert_eq!(app.post("/v1/plans", &bad).await.status(), 422);
    let _ = app.client.get(app.url("/nowhere")).send().await.unwrap();

    let r = app.client.get(app.url("/metrics")).send().await.unwrap();
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/plain; version=0.0.4")
    );
    let text = r.text().await.unwrap();
    for line in [
        "patrol_http_requests_total{route=\"/v1/plans\",method=\"POST\",status=\"200\"} 2",
        "patrol_http_requests_total{route=\"/v1/plans\",method=\"POST\",status=\"422\"} 1",
        "patrol_http_requests_total{route=\"unmatched\",method=\"GET\",status=\"404\"} 1",
        "patrol_http_request_duration_seconds_count{route=\"/v1/plans\"} 3",
        "patrol_http_request_duration_seconds_bucket{route=\"/v1/plans\",le=\"+Inf\"} 3",
        "patrol_waypoints_produced_total 500",
        "patrol_streams_open 0",
        "patrol_requests_in_flight 0",
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "missing `{line}` in\n{text}"
        );
    }
    // Every sample belongs to a declared family.
    let families: BTreeSet<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("# TYPE "))
        .filter_map(|l| l.split(' ').next())
        .collect();
    for sample in text.lines().filter(|l| !l.starts_with('#')) {
        let name = sample.split(['{', ' ']).next().unwrap();
        let family = name
            .strip_suffix("_bucket")
            .or_else(|| name.strip_suffix("_sum"))
            .or_else(|| name.strip_suffix("_count"))
            .filter(|f| families.contains(f))
            .unwrap_or(name);
        assert!(families.contains(family), "{sample}");
    }
}

async fn document(app: &TestApp) -> (Value, oas3::Spec) {
    let r = app.get("/openapi.json").await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    let text = r.text().await.unwrap();
    let spec = oas3::from_json(&text).expect("a valid OpenAPI 3.1 document");
    spec.validate_version()
        .expect("a supported OpenAPI version");
    (serde_json::from_str(&text).unwrap(), spec)
}

#[tokio::test]
async fn openapi_documents_exactly_the_routes_served() {
    let app = TestApp::spawn().await;
    let (_, spec) = document(&app).await;
    let documented: BTreeSet<(String, String)> = spec
        .operations()
        .map(|(path, method, _)| (method.to_string(), path))
        .collect();
    let expected: BTreeSet<(String, String)> = ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    assert_eq!(documented, expected);
    // And the router serves each of them (an empty POST is refused by the
    // handler, not by routing).
    for (method, path) in ROUTES {
        let method = reqwest::Method::from_bytes(method.as_bytes()).unwrap();
        let r = app
            .client
            .request(method.clone(), app.url(path))
            .send()
            .await
            .unwrap();
        assert!(
            r.status() != 404 && r.status() != 405,
            "{method} {path}: {}",
            r.status()
        );
    }
}

#[tokio::test]
async fn openapi_operations_document_bodies_errors_and_examples() {
    let app = TestApp::spawn().await;
    let (raw, spec) = document(&app).await;
    for (path, method, op) in spec.operations() {
        assert!(
            op.summary.is_some() || op.description.is_some(),
            "{method} {path}"
        );
        let responses = op.responses.as_ref().expect("responses");
        assert!(responses.contains_key("200"), "{method} {path}");
        if method.as_str() == "POST" {
            for status in ["400", "406", "413", "415", "422", "503"] {
                assert!(
                    responses.contains_key(status),
                    "{method} {path} lacks {status}"
                );
            }
            let body = &raw["paths"][&path]["post"]["requestBody"]["content"]["application/json"];
            assert!(body["schema"]["$ref"].is_string(), "{path}: {body}");
        }
    }
    // Every reference resolves.
    let schemas = raw["components"]["schemas"].as_object().unwrap();
    let mut refs = Vec::new();
    collect_refs(&raw, &mut refs);
    assert!(!refs.is_empty());
    for r in refs {
        let name = r
            .strip_prefix("#/components/schemas/")
            .unwrap_or_else(|| panic!("unexpected ref {r}"));
        assert!(schemas.contains_key(name), "dangling ref {r}");
    }
    for name in [
        "PlanRequest",
        "PlanResponse",
        "Problem",
        "ContourWire",
        "LyapunovRequest",
        "BifurcationRequest",
        "SimulationRequest",
        "SimulationResponse",
        "SimulationStreamLine",
        "VicinitySweepRequest",
        "SurveillanceRequest",
    ] {
        assert!(schemas.contains_key(name), "schema {name}");
    }
    // The documented request examples are valid requests.
    for (path, schema) in [
        ("/v1/plans", "PlanRequest"),
        ("/v1/analysis/lyapunov", "LyapunovRequest"),
        ("/v1/analysis/bifurcation", "BifurcationRequest"),
        ("/v1/simulations", "SimulationRequest"),
        ("/v1/analysis/vicinity", "VicinitySweepRequest"),
        ("/v1/analysis/surveillance", "SurveillanceRequest"),
        ("/v1/analysis/predictability", "PredictabilityRequest"),
    ] {
        let example = &schemas[schema]["example"];
        assert!(example.is_object(), "{schema} has an example");
        let r = app.post(path, example).await;
        assert_eq!(
            r.status(),
            200,
            "the {schema} example: {}",
            r.text().await.unwrap()
        );
    }
}

#[tokio::test]
async fn openapi_response_examples_are_real_responses() {
    // The examples' cursors are sealed with this documented test key.
    let app = TestApp::spawn_with(|c| {
        c.cursor_keys = "7:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8="
            .parse()
            .unwrap()
    })
    .await;
    let (raw, _) = document(&app).await;
    let schemas = &raw["components"]["schemas"];
    for (schema, path, request) in [
        (
            "PlanResponse",
            "/v1/plans",
            serde_json::json!({"contour": {"type": "polygon", "vertices": [[0, 0], [4, 0], [4, 3]]},
                               "samples": 4, "vicinity": {"diameter": 1}, "count": 3}),
        ),
        (
            "LyapunovResponse",
            "/v1/analysis/lyapunov",
            serde_json::json!({"iterations": 1000, "checkpoints": 2}),
        ),
        (
            "BifurcationResponse",
            "/v1/analysis/bifurcation",
            serde_json::json!({"a_min": 1.0, "a_max": 1.4, "columns": 2, "transient": 100, "points": 3}),
        ),
        (
            "SimulationResponse",
            "/v1/simulations",
            serde_json::json!({"contour": {"type": "polygon", "vertices": [[0, 0], [2, 0], [2, 1]]},
                               "samples": 3, "robot": {"output_interval": 10}, "end": {"laps": 1}}),
        ),
        (
            "VicinitySweepResponse",
            "/v1/analysis/vicinity",
            serde_json::json!({"contour": {"type": "circle", "radius": 2}, "samples": 12,
                               "diameter_min": 0.2, "diameter_max": 1.0, "steps": 2, "laps": 1,
                               "mean_speed": 0.3, "target_lap_time": 40}),
        ),
        (
            "SurveillanceResponse",
            "/v1/analysis/surveillance",
            serde_json::json!({"contour": {"type": "circle", "radius": 2}, "samples": 12,
                               "end": {"laps": 2}, "surveillance": {"sensor_range": 0.5}}),
        ),
    ] {
        let served: Value = app.post(path, &request).await.json().await.unwrap();
        assert_eq!(schemas[schema]["example"], served, "the {schema} example");
    }
}

fn collect_refs(value: &Value, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                if k == "$ref" {
                    if let Some(s) = v.as_str() {
                        out.push(s.to_owned());
                    }
                } else {
                    collect_refs(v, out);
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|v| collect_refs(v, out)),
        _ => {}
    }
}

/// `POST /bench/precomputed` exists only when `bench_routes` is set, and then
/// answers with the very bytes `POST /v1/plans` gives for its request, so the
/// benchmark compares like with like.
#[tokio::test]
async fn the_benchmark_route_is_served_only_when_enabled() {
    let plain = TestApp::spawn().await;
    let r = plain
        .client
        .post(plain.url("/bench/precomputed"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);

    let app = TestApp::spawn_with(|c| c.bench_routes = true).await;
    let request: Value = serde_json::from_str(patrol::http::bench::PLAN_REQUEST).unwrap();
    let live = app.post("/v1/plans", &request).await;
    assert_eq!(live.status(), 200);
    let live_type = live.headers()["content-type"].clone();
    let live = live.bytes().await.unwrap();
    let pre = app.post("/bench/precomputed", &request).await;
    assert_eq!(pre.status(), 200);
    assert_eq!(pre.headers()["content-type"], live_type);
    let pre = pre.bytes().await.unwrap();
    assert_eq!(pre, live);
    let plan: Value = serde_json::from_slice(&pre).unwrap();
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 1000);
    // Still not part of the documented API.
    let doc = app.openapi().await;
    assert!(doc["paths"].get("/bench/precomputed").is_none());
}

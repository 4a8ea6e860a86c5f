//! Starts the real service on port 0 and talks to it over a real socket.

#![allow(dead_code)]

use std::net::SocketAddr;

use patrol::grpc::pb;
use patrol::{Application, Config};
use serde_json::Value;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// A running service.
pub struct TestApp {
    pub addr: SocketAddr,
    pub grpc_addr: SocketAddr,
    pub client: reqwest::Client,
    shutdown: Option<oneshot::Sender<()>>,
    handle: Option<JoinHandle<anyhow::Result<()>>>,
}

impl TestApp {
    /// The service with the default configuration.
    pub async fn spawn() -> Self {
        Self::spawn_with(|_| {}).await
    }

    /// The service with an adjusted configuration.
    pub async fn spawn_with(adjust: impl FnOnce(&mut Config)) -> Self {
        let mut config = Config {
            http_addr: "127.0.0.1:0".parse().unwrap(),
            grpc_addr: "127.0.0.1:0".parse().unwrap(),
            ..Config::default()
        };
        adjust(&mut config);
        config.validate().expect("test configuration");
        let app = Application::build(config).await.expect("binding port 0");
        let addr = app.local_addr();
        let grpc_addr = app.grpc_addr();
        let (tx, rx) = oneshot::channel::<()>();
        let handle = tokio::spawn(app.run_until(async move {
            let _ = rx.await;
        }));
        Self {
            addr,
            grpc_addr,
            client: reqwest::Client::new(),
            shutdown: Some(tx),
            handle: Some(handle),
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }

    /// GETs a path.
    pub async fn get(&self, path: &str) -> reqwest::Response {
        self.client
            .get(self.url(path))
            .send()
            .await
            .expect("request")
    }

    /// The OpenAPI document the service serves.
    pub async fn openapi(&self) -> Value {
        self.get("/openapi.json")
            .await
            .json()
            .await
            .expect("the OpenAPI document as JSON")
    }

    /// POSTs a JSON body.
    pub async fn post(&self, path: &str, body: &Value) -> reqwest::Response {
        self.client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .expect("request")
    }

    /// POSTs a JSON body with an `Accept` header.
    pub async fn post_accept(&self, path: &str, body: &Value, accept: &str) -> reqwest::Response {
        self.client
            .post(self.url(path))
            .header("accept", accept)
            .json(body)
            .send()
            .await
            .expect("request")
    }

    /// POSTs raw bytes with a content type.
    pub async fn post_raw(
        &self,
        path: &str,
        content_type: &str,
        body: Vec<u8>,
    ) -> reqwest::Response {
        self.client
            .post(self.url(path))
            .header("content-type", content_type)
            .body(body)
            .send()
            .await
            .expect("request")
    }

    /// The value of an unlabelled metric.
    pub async fn metric(&self, name: &str) -> f64 {
        let text = self
            .client
            .get(self.url("/metrics"))
            .send()
            .await
            .expect("metrics")
            .text()
            .await
            .expect("metrics body");
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no metric {name} in\n{text}"))
            .parse()
            .expect("a number")
    }

    /// Starts the shutdown and returns the server task.
    pub fn begin_shutdown(&mut self) -> JoinHandle<anyhow::Result<()>> {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        self.handle.take().expect("server task")
    }
}

/// Parses a response body as problem details, checking the media type.
pub async fn problem(response: reqwest::Response) -> (u16, Value) {
    let status = response.status().as_u16();
    let content_type = response
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_owned())
        .unwrap_or_default();
    assert_eq!(content_type, "application/problem+json", "status {status}");
    let body: Value = serde_json::from_str(&response.text().await.unwrap()).unwrap();
    assert_eq!(body["status"], status);
    assert!(
        body["type"]
            .as_str()
            .unwrap()
            .starts_with("urn:patrol:problem:")
    );
    assert!(!body["title"].as_str().unwrap().is_empty());
    assert!(!body["detail"].as_str().unwrap().is_empty());
    (status, body)
}

/// The JSON pointers a problem names.
pub fn pointers(problem: &Value) -> Vec<String> {
    problem["errors"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|e| e["pointer"].as_str().unwrap().to_owned())
                .collect()
        })
        .unwrap_or_default()
}

/// Waypoints as `(index, x bits, y bits)`, for bit-for-bit comparisons.
pub type Bits = Vec<(u64, u64, u64)>;

/// The bits of a JSON array of waypoints `{"index", "x", "y"}`.
pub fn json_bits(waypoints: &Value) -> Bits {
    waypoints
        .as_array()
        .expect("an array of waypoints")
        .iter()
        .map(|w| {
            (
                w["index"].as_u64().unwrap(),
                w["x"].as_f64().unwrap().to_bits(),
                w["y"].as_f64().unwrap().to_bits(),
            )
        })
        .collect()
}

/// The bits of a gRPC waypoint batch.
pub fn batch_bits(batch: &pb::WaypointBatch) -> Bits {
    assert_eq!(batch.x.len(), batch.y.len());
    (0..batch.x.len())
        .map(|k| {
            (
                batch.first_index + k as u64,
                batch.x[k].to_bits(),
                batch.y[k].to_bits(),
            )
        })
        .collect()
}

/// The gRPC circle of radius 5 about the origin.
pub fn grpc_circle() -> pb::Contour {
    pb::Contour {
        shape: Some(pb::contour::Shape::Circle(pb::Circle {
            center: None,
            radius: 5.0,
            theta0: 0.0,
            direction: 0,
            ..Default::default()
        })),
    }
}

/// A gRPC plan request: 10 waypoints on the circle R = 5 with 40 samples.
pub fn grpc_plan() -> pb::PlanRequest {
    pb::PlanRequest {
        contour: Some(grpc_circle()),
        sampling: Some(pb::plan_request::Sampling::Samples(40)),
        extent: Some(pb::plan_request::Extent::Count(10)),
        ..Default::default()
    }
}

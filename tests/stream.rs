//! `POST /v1/plans/stream` over a real socket: NDJSON equal to the core,
//! producers that stop when the client goes away, clean ends on shutdown.

mod common;

use common::{TestApp, problem};
use patrol_core::contour::Sampling;
use patrol_core::{Plan, Vicinity, paper};
use serde_json::{Value, json};
use tokio_stream::StreamExt as _;

fn request() -> Value {
    json!({"contour": {"type": "circle", "radius": 5}, "samples": 40})
}

fn core_plan() -> Plan {
    Plan::new(
        paper::circle().sample(Sampling::Count(40)).unwrap(),
        Vicinity::NONE,
        paper::chaos(),
    )
}

/// Reads NDJSON lines from a streaming response until `enough` says stop
/// or the stream ends.
async fn read_lines(
    response: reqwest::Response,
    mut enough: impl FnMut(&[Value]) -> bool,
) -> (Vec<Value>, bool) {
    let mut stream = response.bytes_stream();
    let mut pending = Vec::new();
    let mut lines = Vec::new();
    while let Some(chunk) = stream.next().await {
        pending.extend_from_slice(&chunk.expect("stream chunk"));
        while let Some(end) = pending.iter().position(|&b| b == b'\n') {
            let line: Vec<u8> = pending.drain(..=end).collect();
            lines.push(serde_json::from_slice(&line).expect("a JSON line"));
        }
        if enough(&lines) {
            return (lines, false);
        }
    }
    assert!(pending.is_empty(), "the stream ended mid-line");
    (lines, true)
}

#[tokio::test]
async fn finite_stream_is_the_core_sequence() {
    let app = TestApp::spawn().await;
    let mut body = request();
    body["count"] = json!(1000);
    body["start_index"] = json!(77);
    let response = app.post("/v1/plans/stream", &body).await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/x-ndjson");
    let (lines, ended) = read_lines(response, |_| false).await;
    assert!(ended);
    let plan = core_plan();
    let want: Vec<_> = plan
        .waypoints_from(plan.state_at(77).unwrap())
        .take(1000)
        .map(Result::unwrap)
        .collect();
    assert_eq!(lines.len(), want.len());
    for (line, w) in lines.iter().zip(&want) {
        assert_eq!(line["index"].as_u64().unwrap(), w.index);
        assert_eq!(line["x"].as_f64().unwrap().to_bits(), w.x.to_bits());
        assert_eq!(line["y"].as_f64().unwrap().to_bits(), w.y.to_bits());
    }
}

#[tokio::test]
async fn endless_stream_stops_producing_when_the_client_disconnects() {
    let app = TestApp::spawn_with(|c| c.stream_buffer = 2).await;
    assert_eq!(app.metric("patrol_streams_open").await, 0.0);
    let response = app.post("/v1/plans/stream", &request()).await;
    assert_eq!(response.status(), 200);
    // Counted from before the head was sent; an endless stream cannot have
    // ended yet.
    assert_eq!(app.metric("patrol_streams_open").await, 1.0);
    let (lines, ended) = read_lines(response, |l| l.len() >= 5000).await;
    assert!(!ended, "an endless stream does not end by itself");
    assert_eq!(lines[4999]["index"], 4999);
    // `read_lines` dropped the response: the connection is gone. The
    // producer must notice and stop; wait for it, boundedly.
    let mut stopped = false;
    for _ in 0..2000 {
        if app.metric("patrol_streams_open").await == 0.0 {
            stopped = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    assert!(stopped, "the producer kept running after the client left");
    let produced = app.metric("patrol_waypoints_produced_total").await;
    assert!(produced >= 5000.0, "{produced}");
    // Stopped means stopped: nothing more is produced.
    for _ in 0..10 {
        tokio::task::yield_now().await;
        assert_eq!(
            app.metric("patrol_waypoints_produced_total").await,
            produced
        );
    }
}

#[tokio::test]
async fn streams_beyond_the_limit_are_shed() {
    let app = TestApp::spawn_with(|c| c.max_streams = 1).await;
    let first = app.post("/v1/plans/stream", &request()).await;
    assert_eq!(first.status(), 200);
    let second = app.post("/v1/plans/stream", &request()).await;
    let (status, p) = problem(second).await;
    assert_eq!(status, 503);
    assert!(p["detail"].as_str().unwrap().contains("streams"));
    drop(first);
}

#[tokio::test]
async fn stream_accepts_only_ndjson() {
    let app = TestApp::spawn().await;
    let r = app
        .post_accept("/v1/plans/stream", &request(), "text/csv")
        .await;
    assert_eq!(problem(r).await.0, 406);
    let mut bad = request();
    bad["samples"] = json!(1);
    let (status, p) = problem(app.post("/v1/plans/stream", &bad).await).await;
    assert_eq!(status, 422);
    assert_eq!(p["errors"][0]["pointer"], "/samples");
}

#[tokio::test]
async fn shutdown_drains_streams_cleanly_and_fails_readiness() {
    let mut app = TestApp::spawn_with(|c| c.drain_delay_ms = 2000).await;
    let ready = app.client.get(app.url("/readyz")).send().await.unwrap();
    assert_eq!(ready.status(), 200);
    let response = app.post("/v1/plans/stream", &request()).await;
    assert_eq!(response.status(), 200);
    let mut stream = response.bytes_stream();
    let first = stream.next().await.unwrap().unwrap();
    assert!(!first.is_empty());

    let server = app.begin_shutdown();
    // Draining: not ready (still answering during the drain delay).
    let mut not_ready = false;
    for _ in 0..200 {
        let r = app.client.get(app.url("/readyz")).send().await.unwrap();
        if r.status() == 503 {
            not_ready = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    assert!(not_ready, "readiness still passed while draining");
    // During the drain delay everything is still served: the stream flows,
    // and new streams are accepted (load balancers may still route here).
    let mut rest = first.to_vec();
    rest.extend_from_slice(&stream.next().await.unwrap().unwrap());
    let late = app.post("/v1/plans/stream", &request()).await;
    assert_eq!(late.status(), 200);
    drop(late);

    // Stop reading until the listener has closed (the second phase): the
    // producer waits on backpressure meanwhile.
    let fresh = reqwest::Client::builder()
        .pool_max_idle_per_host(0)
        .build()
        .unwrap();
    let mut closed = false;
    for _ in 0..1000 {
        if fresh.get(app.url("/healthz")).send().await.is_err() {
            closed = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    assert!(closed, "the listener never closed");
    // Then the stream ends by itself, its last line a resume point.
    while let Some(chunk) = stream.next().await {
        rest.extend_from_slice(&chunk.expect("a clean end, not a reset"));
    }
    let text = String::from_utf8(rest).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (last, waypoints) = lines.split_last().unwrap();
    assert_eq!(last["status"], 503);
    assert_eq!(last["type"], "urn:patrol:problem:shutting-down");
    let last_index = waypoints.last().unwrap()["index"].as_u64().unwrap();
    assert_eq!(last["next"]["index"].as_u64().unwrap(), last_index + 1);
    for (i, w) in waypoints.iter().enumerate() {
        assert_eq!(w["index"].as_u64().unwrap(), i as u64);
    }
    // Resuming from it elsewhere continues the same sequence.
    let plan = core_plan();
    let mut planner = plan.waypoints();
    planner
        .by_ref()
        .take(last_index as usize + 1)
        .for_each(drop);
    assert_eq!(
        last["next"]["state"]["x"].as_f64().unwrap().to_bits(),
        planner.state().henon.x.to_bits()
    );

    server.await.unwrap().unwrap();
    assert!(
        app.client.get(app.url("/healthz")).send().await.is_err(),
        "the listener is closed after shutdown"
    );
}

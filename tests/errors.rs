//! Bad inputs over a real socket: each gets its 4xx as problem details
//! naming the field; overload and timeouts give 503.

mod common;

use common::{TestApp, pointers, problem};
use serde_json::{Value, json};

fn valid() -> Value {
    json!({
        "contour": {"type": "circle", "center": [0, 0], "radius": 5},
        "samples": 40,
        "vicinity": {"diameter": 1.6},
        "chaos": {"seed": {"x": 0.1, "y": 0.1}},
        "count": 10
    })
}

/// Sends `body` (raw JSON text) and expects `status` naming `pointer`.
async fn expect(app: &TestApp, body: &str, status: u16, pointer: &str) -> Value {
    let r = app
        .post_raw("/v1/plans", "application/json", body.as_bytes().to_vec())
        .await;
    let (got, problem) = problem(r).await;
    assert_eq!(got, status, "{body}\n{problem:#}");
    assert!(
        pointers(&problem).iter().any(|p| p == pointer),
        "{body}: expected pointer {pointer}, got {problem:#}"
    );
    problem
}

fn with(path: &[&str], value: Value) -> String {
    let mut body = valid();
    let mut target = &mut body;
    for key in &path[..path.len() - 1] {
        target = &mut target[*key];
    }
    target[path[path.len() - 1]] = value;
    body.to_string()
}

#[tokio::test]
async fn malformed_json_is_400_with_where_it_stopped() {
    let app = TestApp::spawn().await;
    expect(
        &app,
        r#"{"contour": {"type": "circle", "radius": 5"#,
        400,
        "/contour",
    )
    .await;
    expect(
        &app,
        r#"{"contour": {"type": "circle", "radius": 5,,}}"#,
        400,
        "/contour",
    )
    .await;
    expect(&app, r#"{"contour": nope}"#, 400, "/contour").await;
    let r = app
        .post_raw("/v1/plans", "application/json", b"\xff\xfe".to_vec())
        .await;
    assert_eq!(problem(r).await.0, 400);
    let r = app
        .post_raw("/v1/plans", "application/json", Vec::new())
        .await;
    assert_eq!(problem(r).await.0, 400);
}

#[tokio::test]
async fn wrong_types_missing_and_unknown_fields_are_422() {
    let app = TestApp::spawn().await;
    expect(
        &app,
        &with(&["contour", "radius"], json!("5")),
        422,
        "/contour/radius",
    )
    .await;
    expect(&app, &with(&["samples"], json!(40.5)), 422, "/samples").await;
    expect(&app, &with(&["count"], json!(-1)), 422, "/count").await;
    expect(
        &app,
        &with(&["contour", "type"], json!("square")),
        422,
        "/contour/type",
    )
    .await;
    expect(
        &app,
        &with(
            &["contour"],
            json!({"type": "polygon", "vertices": [[0, 0], [1, "x"]]}),
        ),
        422,
        "/contour/vertices/1/1",
    )
    .await;
    expect(&app, r#"{"samples": 40, "count": 1}"#, 422, "/contour").await;
    expect(
        &app,
        &with(&["contour"], json!({"type": "circle"})),
        422,
        "/contour/radius",
    )
    .await;
    expect(
        &app,
        &with(&["contour"], json!({"radius": 5})),
        422,
        "/contour/type",
    )
    .await;
    expect(
        &app,
        r#"{"contour": {"type": "circle", "radius": 5}, "count": 1}"#,
        422,
        "/samples",
    )
    .await;
    expect(&app, &with(&["colour"], json!("red")), 422, "/colour").await;
    expect(
        &app,
        &with(&["vicinity", "diamter"], json!(1)),
        422,
        "/vicinity/diamter",
    )
    .await;
    expect(
        &app,
        &with(&["contour", "vertices"], json!([[0, 0], [1, 1]])),
        422,
        "/contour/vertices",
    )
    .await;
    expect(
        &app,
        &with(&["chaos", "seed"], json!({"x": 0.1})),
        422,
        "/chaos/seed/y",
    )
    .await;
    expect(
        &app,
        &with(&["vicinity", "adaptation"], json!("wide")),
        422,
        "/vicinity/adaptation",
    )
    .await;
}

#[tokio::test]
async fn numbers_and_counts_too_large_are_422() {
    let app = TestApp::spawn().await;
    let body = valid()
        .to_string()
        .replace("\"count\":10", "\"count\":1e999");
    expect(&app, &body, 422, "/count").await;
    let body = valid()
        .to_string()
        .replace("\"radius\":5", "\"radius\":1e400");
    expect(&app, &body, 422, "/contour/radius").await;
    let body = valid()
        .to_string()
        .replace("\"count\":10", "\"count\":123456789012345678901234567890");
    expect(&app, &body, 422, "/count").await;
    expect(
        &app,
        &with(&["contour", "radius"], json!(1e300)),
        422,
        "/contour/radius",
    )
    .await;
    expect(&app, &with(&["count"], json!(100_001)), 422, "/count").await;
    expect(&app, &with(&["samples"], json!(100_001)), 422, "/samples").await;
    let mut laps = valid();
    laps.as_object_mut().unwrap().remove("count");
    laps["laps"] = json!(u64::MAX);
    expect(&app, &laps.to_string(), 422, "/laps").await;
    expect(
        &app,
        &with(&["start_index"], json!(u64::MAX)),
        422,
        "/start_index",
    )
    .await;
    expect(&app, &with(&["spacing"], json!(1e-9)), 422, "/spacing").await;
}

#[tokio::test]
async fn semantic_errors_name_the_field() {
    let app = TestApp::spawn().await;
    let p = expect(
        &app,
        &with(&["chaos", "seed"], json!({"x": 0.0, "y": 2.0})),
        422,
        "/chaos/seed",
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("trapping region"));
    expect(
        &app,
        &with(&["contour", "radius"], json!(0)),
        422,
        "/contour/radius",
    )
    .await;
    let p = expect(
        &app,
        &with(
            &["contour"],
            json!({"type": "polygon", "vertices": [[1, 1]]}),
        ),
        422,
        "/contour/vertices",
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("at least 2"));
    expect(
        &app,
        &with(
            &["contour"],
            json!({"type": "polygon", "vertices": [[1, 1], [1, 1], [1, 1]]}),
        ),
        422,
        "/contour/vertices",
    )
    .await;
    expect(
        &app,
        &with(
            &["contour"],
            json!({"type": "spline", "points": [[0, 0], [1, 0], [1, 0]]}),
        ),
        422,
        "/contour/points/2",
    )
    .await;
    expect(
        &app,
        &with(&["vicinity", "diameter"], json!(0)),
        422,
        "/vicinity/diameter",
    )
    .await;
    expect(&app, &with(&["chaos", "a"], json!(12)), 422, "/chaos/a").await;
    // a = 1.0 has an attracting cycle: a predictable path is refused.
    let p = expect(&app, &with(&["chaos", "a"], json!(1.0)), 422, "/chaos").await;
    assert!(p["detail"].as_str().unwrap().contains("predictable"), "{p}");
    expect(
        &app,
        &with(&["chaos", "seed"], json!({"key": ""})),
        422,
        "/chaos/seed/key",
    )
    .await;
    expect(
        &app,
        &with(
            &["resume"],
            json!({"index": 3, "state": {"x": 3.0, "y": 0.0}}),
        ),
        422,
        "/resume/state",
    )
    .await;
    expect(&app, &with(&["spacing"], json!(0.5)), 422, "/spacing").await;
    // Every invalid member is reported at once.
    let body = json!({"contour": {"type": "circle", "radius": 0}, "samples": 40,
                      "chaos": {"seed": {"x": 5, "y": 5}}, "count": 1});
    let p = expect(&app, &body.to_string(), 422, "/contour/radius").await;
    assert!(pointers(&p).contains(&"/chaos/seed".to_owned()));
}

#[tokio::test]
async fn body_over_the_limit_is_413() {
    let app = TestApp::spawn_with(|c| c.body_limit = 4096).await;
    let vertices: Vec<[f64; 2]> = (0..1000).map(|i| [i as f64, (i % 7) as f64]).collect();
    let body =
        json!({"contour": {"type": "polygon", "vertices": vertices}, "samples": 40, "count": 1});
    let r = app.post("/v1/plans", &body).await;
    let (status, p) = problem(r).await;
    assert_eq!(status, 413);
    assert!(p["detail"].as_str().unwrap().contains("4096"));
    let too_many =
        json!({"contour": {"type": "polygon", "vertices": vertices}, "samples": 40, "count": 1});
    let app = TestApp::spawn_with(|c| c.max_points = 500).await;
    let (status, p) = problem(app.post("/v1/plans", &too_many).await).await;
    assert_eq!(
        (status, pointers(&p)),
        (422, vec!["/contour/vertices".to_owned()])
    );
}

#[tokio::test]
async fn wrong_content_type_is_415() {
    let app = TestApp::spawn().await;
    let body = valid().to_string().into_bytes();
    for content_type in [
        "text/plain",
        "application/x-www-form-urlencoded",
        "application/xml",
    ] {
        let r = app.post_raw("/v1/plans", content_type, body.clone()).await;
        assert_eq!(problem(r).await.0, 415, "{content_type}");
    }
    let r = app
        .client
        .post(app.url("/v1/plans"))
        .body(body.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(problem(r).await.0, 415);
    let r = app
        .post_raw("/v1/plans", "application/json; charset=utf-8", body)
        .await;
    assert_eq!(r.status(), 200);
}

#[tokio::test]
async fn unknown_routes_and_methods() {
    let app = TestApp::spawn().await;
    let r = app.client.get(app.url("/v1/nowhere")).send().await.unwrap();
    assert_eq!(problem(r).await.0, 404);
    let r = app.client.get(app.url("/v1/plans")).send().await.unwrap();
    assert_eq!(r.headers()["allow"], "POST");
    assert_eq!(problem(r).await.0, 405);
    let r = app.client.delete(app.url("/healthz")).send().await.unwrap();
    assert_eq!(problem(r).await.0, 405);
}

fn heavy_lyapunov() -> Value {
    json!({"iterations": 40_000_000, "transient": 0, "checkpoints": 0})
}

#[tokio::test]
async fn overload_is_shed_with_503() {
    let app = TestApp::spawn_with(|c| {
        c.concurrency_limit = 1;
        c.max_iterations = 100_000_000;
    })
    .await;
    let url = app.url("/v1/analysis/lyapunov");
    let client = app.client.clone();
    let slow = tokio::spawn(async move { client.post(url).json(&heavy_lyapunov()).send().await });
    // Wait (boundedly) until the slow request holds the only slot.
    let mut admitted = false;
    for _ in 0..10_000 {
        if app.metric("patrol_requests_in_flight").await >= 1.0 {
            admitted = true;
            break;
        }
        tokio::task::yield_now().await;
    }
    assert!(admitted, "the slow request was never admitted");
    let r = app.post("/v1/plans", &valid()).await;
    assert_eq!(r.headers()["retry-after"], "1");
    let (_, p) = problem(r).await;
    assert_eq!(p["type"], "urn:patrol:problem:overloaded");
    // The request holding the slot completes normally.
    assert_eq!(slow.await.unwrap().unwrap().status(), 200);
    // Probes are never shed.
    assert_eq!(
        app.client
            .get(app.url("/healthz"))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
}

#[tokio::test]
async fn slow_requests_time_out_with_503() {
    let app = TestApp::spawn_with(|c| {
        c.request_timeout_ms = 20;
        c.max_iterations = 100_000_000;
    })
    .await;
    let body = json!({"iterations": 10_000_000, "transient": 0, "checkpoints": 0});
    let r = app.post("/v1/analysis/lyapunov", &body).await;
    let (status, p) = problem(r).await;
    assert_eq!(status, 503);
    assert_eq!(p["type"], "urn:patrol:problem:timeout");
}

#[tokio::test]
async fn clients_that_never_finish_their_headers_are_disconnected() {
    use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
    let app = TestApp::spawn_with(|c| c.header_timeout_ms = 50).await;
    let mut socket = tokio::net::TcpStream::connect(app.addr).await.unwrap();
    socket
        .write_all(b"POST /v1/plans HTTP/1.1\r\nhost: patrol\r\ncontent-type: appl")
        .await
        .unwrap();
    // The server closes the connection; the bound only keeps a broken
    // server from hanging the test.
    let mut received = Vec::new();
    let read = tokio::time::timeout(
        std::time::Duration::from_secs(30),
        socket.read_to_end(&mut received),
    )
    .await;
    assert!(read.is_ok(), "the connection was left open");
    let text = String::from_utf8_lossy(&received);
    assert!(
        received.is_empty() || text.starts_with("HTTP/1.1 408"),
        "{text}"
    );
    // Well-behaved clients are still served.
    assert_eq!(
        app.client
            .get(app.url("/healthz"))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
}

#[tokio::test]
async fn wheels_too_small_for_finite_wheel_speeds_are_refused_at_their_field() {
    let app = TestApp::spawn().await;
    for (member, value) in [("wheel_radius", 1e-320), ("track_width", 1e-4)] {
        let mut robot = json!({"wheel_radius": 0.05, "track_width": 0.3});
        robot[member] = json!(value);
        let body = json!({
            "contour": {"type": "circle", "radius": 5},
            "samples": 40,
            "vicinity": {"diameter": 1.6},
            "robot": robot,
            "end": {"duration": 5}
        });
        for accept in ["application/json", "text/csv"] {
            let r = app.post_accept("/v1/simulations", &body, accept).await;
            let (status, problem) = problem(r).await;
            assert_eq!(status, 422, "{member} = {value}: {problem:#}");
            let pointer = format!("/robot/{member}");
            assert!(pointers(&problem).contains(&pointer), "{problem:#}");
            assert!(
                problem.to_string().contains("from 0.001 to 1000"),
                "{problem:#}"
            );
        }
    }
}

//! Slow and stuck clients against the real server: bodies sent a byte at a
//! time hold no concurrency slot (and end in 408 at their deadline); readers
//! that stop reading a stream or a response are cut off at the write
//! timeout, which frees their stream slots; one client address cannot hold
//! more than its share of streams or connections.
//!
//! Raw sockets play the hostile clients: they send exactly what a test
//! says, and a small receive buffer makes a client that reads nothing fill
//! the server's socket quickly. Every wait is bounded in tries.

mod common;

use std::net::SocketAddr;
use std::time::Duration;

use common::{TestApp, grpc_circle, problem};
use patrol::grpc::pb;
use patrol::grpc::pb::patrol_planner_client::PatrolPlannerClient;
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
use tokio::net::{TcpSocket, TcpStream};
use tonic::Code;
use tonic::transport::Channel;

/// Bound on any single network wait of a test.
const PATIENCE: Duration = Duration::from_secs(30);

fn plan(count: u64) -> Value {
    json!({"contour": {"type": "circle", "radius": 5}, "samples": 40, "count": count})
}

fn endless() -> Value {
    json!({"contour": {"type": "circle", "radius": 5}, "samples": 40})
}

fn grpc_endless() -> pb::StreamWaypointsRequest {
    pb::StreamWaypointsRequest {
        plan: Some(pb::PlanRequest {
            contour: Some(grpc_circle()),
            sampling: Some(pb::plan_request::Sampling::Samples(40)),
            ..Default::default()
        }),
        batch_size: Some(1024),
        cursor_every: None,
    }
}

/// A new gRPC connection of its own.
async fn grpc(app: &TestApp) -> PatrolPlannerClient<Channel> {
    PatrolPlannerClient::connect(format!("http://{}", app.grpc_addr))
        .await
        .expect("gRPC connection")
}

/// A POST of a JSON body, as bytes on the wire.
fn post(path: &str, body: &Value) -> Vec<u8> {
    let body = body.to_string();
    format!(
        "POST {path} HTTP/1.1\r\nhost: patrol\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

fn get(path: &str) -> Vec<u8> {
    format!("GET {path} HTTP/1.1\r\nhost: patrol\r\n\r\n").into_bytes()
}

/// A connection whose receive buffer is as small as the system allows, so
/// that a client that reads nothing soon stops the server's writes.
async fn small_window(addr: SocketAddr) -> TcpStream {
    let socket = TcpSocket::new_v4().unwrap();
    socket.set_recv_buffer_size(4096).unwrap();
    socket.connect(addr).await.expect("connecting")
}

/// A response read off a raw connection.
#[derive(Debug)]
struct Raw {
    status: u16,
    /// Names in lower case.
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Raw {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn problem(&self) -> Value {
        assert_eq!(
            self.header("content-type"),
            Some("application/problem+json")
        );
        let p: Value = serde_json::from_slice(&self.body).expect("a JSON problem");
        assert_eq!(p["status"], self.status);
        p
    }
}

/// Reads one response head and, with `body`, its `content-length` body.
async fn read_response(stream: &mut TcpStream, body: bool) -> Raw {
    tokio::time::timeout(PATIENCE, async {
        let mut buf = Vec::new();
        let head_end = loop {
            if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
                break i + 4;
            }
            let mut chunk = [0u8; 4096];
            let n = stream.read(&mut chunk).await.expect("reading a response");
            assert!(
                n > 0,
                "the connection closed before a response head: {:?}",
                String::from_utf8_lossy(&buf)
            );
            buf.extend_from_slice(&chunk[..n]);
        };
        let head = String::from_utf8(buf[..head_end].to_vec()).expect("an ASCII head");
        let mut lines = head.lines();
        let status = lines
            .next()
            .and_then(|l| l.split(' ').nth(1))
            .and_then(|s| s.parse().ok())
            .expect("a status line");
        let headers: Vec<(String, String)> = lines
            .filter_map(|l| l.split_once(':'))
            .map(|(n, v)| (n.trim().to_ascii_lowercase(), v.trim().to_owned()))
            .collect();
        let mut rest = buf[head_end..].to_vec();
        if body {
            let length: usize = headers
                .iter()
                .find(|(n, _)| n == "content-length")
                .map(|(_, v)| v.parse().expect("a content-length"))
                .expect("a content-length");
            while rest.len() < length {
                let mut chunk = [0u8; 4096];
                let n = stream.read(&mut chunk).await.expect("reading a body");
                assert!(n > 0, "the connection closed mid-body");
                rest.extend_from_slice(&chunk[..n]);
            }
            rest.truncate(length);
        }
        Raw {
            status,
            headers,
            body: rest,
        }
    })
    .await
    .expect("a response in time")
}

/// Reads until the server closes the connection (an orderly close or a
/// reset): whatever it still had to send, then the end.
async fn read_to_close(stream: &mut TcpStream) {
    tokio::time::timeout(PATIENCE, async {
        let mut chunk = vec![0u8; 64 * 1024];
        loop {
            match stream.read(&mut chunk).await {
                Ok(0) | Err(_) => return,
                Ok(_) => {}
            }
        }
    })
    .await
    .expect("the server closes the connection");
}

/// Polls `check` up to `tries` times, 50 ms apart, until it holds.
async fn eventually(what: &str, tries: usize, mut check: impl AsyncFnMut() -> bool) {
    for _ in 0..tries {
        if check().await {
            return;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("{what}: not after {tries} tries");
}

#[tokio::test]
async fn a_slow_body_flood_leaves_plans_served() {
    // 64 slow bodies, as in the flood that once held every slot.
    const LIMIT: usize = 16;
    let app = TestApp::spawn_with(|c| {
        c.concurrency_limit = LIMIT;
        // Longer than the test: every slow body is still arriving at its end.
        c.body_timeout_ms = 600_000;
    })
    .await;
    // Four times the concurrency limit, each announcing 100 kB and sending
    // one byte of it.
    let mut slow = Vec::new();
    for _ in 0..4 * LIMIT {
        let mut s = TcpStream::connect(app.addr).await.unwrap();
        s.write_all(b"POST /v1/plans HTTP/1.1\r\nhost: patrol\r\ncontent-type: application/json\r\ncontent-length: 100000\r\n\r\n{")
            .await
            .unwrap();
        slow.push(s);
    }
    eventually("every slow body is being read", 600, async || {
        app.metric("patrol_http_bodies_in_progress").await == (4 * LIMIT) as f64
    })
    .await;
    assert_eq!(app.metric("patrol_requests_in_flight").await, 0.0);
    for _ in 0..3 * LIMIT {
        let r = app.post("/v1/plans", &plan(10)).await;
        assert_eq!(r.status(), 200);
        let body: Value = r.json().await.unwrap();
        assert_eq!(body["waypoints"].as_array().unwrap().len(), 10);
    }
    // Still sending, still holding nothing.
    for s in &mut slow {
        s.write_all(b" ").await.unwrap();
    }
    assert_eq!(
        app.metric("patrol_http_bodies_in_progress").await,
        (4 * LIMIT) as f64
    );
    assert_eq!(app.metric("patrol_http_body_timeouts_total").await, 0.0);
}

#[tokio::test]
async fn a_body_past_its_deadline_gets_408_naming_the_body() {
    let app = TestApp::spawn_with(|c| c.body_timeout_ms = 300).await;
    let mut s = TcpStream::connect(app.addr).await.unwrap();
    s.write_all(b"POST /v1/plans HTTP/1.1\r\nhost: patrol\r\ncontent-type: application/json\r\ncontent-length: 100000\r\n\r\n{\"contour\"")
        .await
        .unwrap();
    let r = read_response(&mut s, true).await;
    assert_eq!(r.status, 408);
    assert_eq!(r.header("connection"), Some("close"));
    let p = r.problem();
    assert_eq!(p["type"], "urn:patrol:problem:body-timeout");
    assert_eq!(
        p["detail"],
        "the request body did not arrive within 300 ms of its headers"
    );
    read_to_close(&mut s).await;
    assert_eq!(app.metric("patrol_http_body_timeouts_total").await, 1.0);
    assert_eq!(app.metric("patrol_requests_in_flight").await, 0.0);
    // A body that does arrive is served as before.
    assert_eq!(app.post("/v1/plans", &plan(10)).await.status(), 200);
}

#[tokio::test]
async fn stuck_stream_readers_free_every_slot_at_their_write_timeout() {
    // The default max_streams, all held by readers that stopped reading.
    const STREAMS: usize = 64;
    let app = TestApp::spawn_with(|c| {
        c.max_streams = STREAMS;
        // All from one address: only the global limit is in play.
        c.max_streams_per_client = 2 * STREAMS;
        c.stream_buffer = 1;
        c.write_timeout_ms = 2_000;
    })
    .await;
    // As many endless streams as there are slots, their readers reading
    // nothing past the response head.
    let mut stuck = Vec::new();
    for _ in 0..STREAMS {
        let mut s = small_window(app.addr).await;
        s.write_all(&post("/v1/plans/stream", &endless()))
            .await
            .unwrap();
        let head = read_response(&mut s, false).await;
        assert_eq!(head.status, 200);
        stuck.push(s);
    }
    // They hold every slot.
    let (status, p) = problem(app.post("/v1/plans/stream", &endless()).await).await;
    assert_eq!(status, 503);
    assert_eq!(p["type"], "urn:patrol:problem:overloaded");
    // Once their write timeout has passed, new streams are served.
    eventually("a new stream is served", 600, async || {
        let r = app.post("/v1/plans/stream", &endless()).await;
        if r.status() != 200 {
            return false;
        }
        let mut r = r;
        let first = r.chunk().await.unwrap().expect("a first chunk");
        let line = first.split(|&b| b == b'\n').next().unwrap();
        let w: Value = serde_json::from_slice(line).unwrap();
        assert_eq!(w["index"], 0);
        true
    })
    .await;
    // Each stuck connection is given up on, and closed by the server (only
    // read once given up on: reading is progress).
    eventually("every stuck connection is given up", 600, async || {
        app.metric("patrol_write_timeouts_total{kind=\"connection\"}")
            .await
            == STREAMS as f64
    })
    .await;
    for s in &mut stuck {
        read_to_close(s).await;
    }
    eventually("the served stream has ended too", 600, async || {
        app.metric("patrol_streams_open").await == 0.0
    })
    .await;
}

#[tokio::test]
async fn a_reader_that_stops_taking_a_plan_is_disconnected() {
    let app = TestApp::spawn_with(|c| {
        c.max_count = 400_000;
        c.write_timeout_ms = 1_000;
    })
    .await;
    // Tens of megabytes of JSON: more than any socket buffer holds.
    let mut s = small_window(app.addr).await;
    s.write_all(&post("/v1/plans", &plan(400_000)))
        .await
        .unwrap();
    let head = read_response(&mut s, false).await;
    assert_eq!(head.status, 200);
    eventually("the stalled response is given up", 600, async || {
        app.metric("patrol_write_timeouts_total{kind=\"connection\"}")
            .await
            == 1.0
    })
    .await;
    read_to_close(&mut s).await;
    assert_eq!(app.metric("patrol_requests_in_flight").await, 0.0);
}

#[tokio::test]
async fn stuck_grpc_readers_free_their_stream_slots_at_their_write_timeout() {
    const STREAMS: usize = 2;
    let app = TestApp::spawn_with(|c| {
        c.max_streams = STREAMS;
        c.stream_buffer = 1;
        c.write_timeout_ms = 2_000;
    })
    .await;
    let mut stuck = Vec::new();
    for _ in 0..STREAMS {
        let mut client = grpc(&app).await;
        let stream = client
            .stream_waypoints(grpc_endless())
            .await
            .expect("a stream while slots are free")
            .into_inner();
        // Kept, never read.
        stuck.push((client, stream));
    }
    let refused = grpc(&app)
        .await
        .stream_waypoints(grpc_endless())
        .await
        .unwrap_err();
    assert_eq!(refused.code(), Code::ResourceExhausted, "{refused:?}");
    eventually("a new gRPC stream is served", 600, async || {
        let Ok(response) = grpc(&app).await.stream_waypoints(grpc_endless()).await else {
            return false;
        };
        let first = response
            .into_inner()
            .message()
            .await
            .unwrap()
            .expect("a first batch");
        assert_eq!(first.batch.unwrap().first_index, 0);
        true
    })
    .await;
    eventually("every stuck producer has given up", 600, async || {
        app.metric("patrol_write_timeouts_total{kind=\"stream\"}")
            .await
            == STREAMS as f64
    })
    .await;
    drop(stuck);
}

/// Batches small enough to be made on the transport's task have no channel
/// whose send could time out: the stream's read watch frees the slot of a
/// reader that takes nothing.
#[tokio::test]
async fn stuck_grpc_readers_of_small_batches_free_their_slots_too() {
    let app = TestApp::spawn_with(|c| {
        c.max_streams = 1;
        c.write_timeout_ms = 1_000;
    })
    .await;
    let small = || pb::StreamWaypointsRequest {
        batch_size: Some(8),
        ..grpc_endless()
    };
    let mut client = grpc(&app).await;
    let stuck = client
        .stream_waypoints(small())
        .await
        .expect("a stream while the slot is free")
        .into_inner();
    let refused = grpc(&app)
        .await
        .stream_waypoints(small())
        .await
        .unwrap_err();
    assert_eq!(refused.code(), Code::ResourceExhausted, "{refused:?}");
    eventually("the stuck stream is given up", 600, async || {
        app.metric("patrol_write_timeouts_total{kind=\"stream\"}")
            .await
            == 1.0
    })
    .await;
    let served = grpc(&app).await.stream_waypoints(small()).await.unwrap();
    let first = served.into_inner().message().await.unwrap().unwrap();
    assert_eq!(first.batch.unwrap().x.len(), 8);
    drop((client, stuck));
}

#[tokio::test]
async fn one_client_holds_at_most_its_share_of_streams_on_both_transports() {
    let app = TestApp::spawn_with(|c| {
        c.max_streams = 8;
        c.max_streams_per_client = 2;
        // The held streams are not read; they must not time out here.
        c.write_timeout_ms = 600_000;
    })
    .await;
    let held_http = app.post("/v1/plans/stream", &endless()).await;
    assert_eq!(held_http.status(), 200);
    let mut client = grpc(&app).await;
    let held_grpc = client.stream_waypoints(grpc_endless()).await.unwrap();

    let r = app.post("/v1/plans/stream", &endless()).await;
    assert_eq!(r.headers()["retry-after"], "1");
    let (status, p) = problem(r).await;
    assert_eq!(status, 429);
    assert_eq!(p["type"], "urn:patrol:problem:client-limit");
    assert_eq!(
        p["detail"],
        "too many streams from one client address (2 at once); retry once one has ended"
    );
    let refused = client.stream_waypoints(grpc_endless()).await.unwrap_err();
    assert_eq!(refused.code(), Code::ResourceExhausted, "{refused:?}");
    assert!(
        refused
            .message()
            .contains("too many streams from one client"),
        "{refused:?}"
    );
    // Unary calls are not streams: served.
    assert_eq!(app.post("/v1/plans", &plan(10)).await.status(), 200);
    assert_eq!(
        app.metric("patrol_client_limit_refusals_total{limit=\"streams\"}")
            .await,
        2.0
    );

    drop(held_http);
    eventually("a stream is admitted once one has ended", 600, async || {
        app.post("/v1/plans/stream", &endless()).await.status() == 200
    })
    .await;
    drop(held_grpc);
}

#[tokio::test]
async fn one_client_holds_at_most_its_share_of_connections() {
    const LIMIT: usize = 2;
    let app = TestApp::spawn_with(|c| c.max_connections_per_client = LIMIT).await;
    // LIMIT connections, each served (and kept alive).
    let mut open = Vec::new();
    for _ in 0..LIMIT {
        let mut s = TcpStream::connect(app.addr).await.unwrap();
        s.write_all(&get("/healthz")).await.unwrap();
        assert_eq!(read_response(&mut s, true).await.status, 200);
        open.push(s);
    }
    // Up to LIMIT more are answered 429 and closed; beyond them, closed
    // unanswered. Connections are accepted in the order they were made.
    let mut refused = Vec::new();
    for _ in 0..LIMIT {
        refused.push(TcpStream::connect(app.addr).await.unwrap());
    }
    let mut beyond = TcpStream::connect(app.addr).await.unwrap();
    let mut byte = [0u8; 1];
    let closed = tokio::time::timeout(PATIENCE, beyond.read(&mut byte))
        .await
        .expect("closed in time");
    assert!(
        matches!(closed, Ok(0) | Err(_)),
        "closed without a byte: {closed:?}"
    );
    for s in &mut refused {
        s.write_all(&get("/healthz")).await.unwrap();
        let r = read_response(s, true).await;
        assert_eq!(r.status, 429);
        assert_eq!(r.header("retry-after"), Some("1"));
        let p = r.problem();
        assert_eq!(p["type"], "urn:patrol:problem:client-limit");
        assert_eq!(
            p["detail"],
            "too many connections from one client address (2 at once); retry once one has ended"
        );
        read_to_close(s).await;
    }
    // A connection that ends frees its place.
    drop(open.pop());
    let mut fresh = None;
    eventually("a new connection is served", 600, async || {
        let mut s = TcpStream::connect(app.addr).await.unwrap();
        s.write_all(&get("/healthz")).await.unwrap();
        if read_response(&mut s, true).await.status != 200 {
            return false;
        }
        fresh = Some(s);
        true
    })
    .await;
    let mut s = fresh.unwrap();
    s.write_all(&get("/metrics")).await.unwrap();
    let metrics = String::from_utf8(read_response(&mut s, true).await.body).unwrap();
    let refusals: f64 = metrics
        .lines()
        .find_map(|l| l.strip_prefix("patrol_client_limit_refusals_total{limit=\"connections\"} "))
        .expect("the refusal count")
        .parse()
        .unwrap();
    // The two answered, the one closed, and any refused while waiting.
    assert!(refusals >= (LIMIT + 1) as f64, "{refusals}");
}

//! The gRPC transport, over a real socket with a real tonic client: every
//! RPC, bit-identity with the HTTP plan, sessions resumed on another
//! instance, refused cursors, the window, cancellation and health.

mod common;

use std::time::Duration;

use common::{TestApp, batch_bits};
use patrol::grpc::pb;
use pb::patrol_planner_client::PatrolPlannerClient;
use serde_json::{Value, json};
use tokio::sync::mpsc;
use tokio_stream::StreamExt as _;
use tokio_stream::wrappers::ReceiverStream;
use tonic::Code;
use tonic::transport::Channel;

const WAYPOINTS: &str = "patrol_waypoints_produced_total";
const KEYS: &str = "3:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=";

async fn app() -> TestApp {
    TestApp::spawn_with(|c| c.cursor_keys = KEYS.parse().unwrap()).await
}

async fn client(app: &TestApp) -> PatrolPlannerClient<Channel> {
    PatrolPlannerClient::connect(format!("http://{}", app.grpc_addr))
        .await
        .expect("gRPC connection")
}

fn circle_json(count: Option<u64>) -> Value {
    let mut v = json!({
        "contour": {"type": "circle", "center": [1.0, -2.0], "radius": 5.0, "theta0": 0.25},
        "samples": 40,
        "vicinity": {"diameter": 1.6, "adaptation": "fit", "orientation": "tangent"},
        "chaos": {"a": 1.4, "b": 0.3, "seed": {"x": 0.1, "y": 0.1}}
    });
    if let Some(n) = count {
        v["count"] = json!(n);
    }
    v
}

fn circle_proto(count: Option<u64>) -> pb::PlanRequest {
    pb::PlanRequest {
        contour: Some(pb::Contour {
            shape: Some(pb::contour::Shape::Circle(pb::Circle {
                center: Some(pb::Point { x: 1.0, y: -2.0 }),
                radius: 5.0,
                theta0: 0.25,
                direction: pb::Direction::Unspecified as i32,
                ..Default::default()
            })),
        }),
        sampling: Some(pb::plan_request::Sampling::Samples(40)),
        vicinity: Some(pb::Vicinity {
            diameter: Some(1.6),
            adaptation: pb::Adaptation::Fit as i32,
            orientation: pb::Orientation::Tangent as i32,
        }),
        chaos: Some(pb::Chaos {
            a: Some(1.4),
            b: Some(0.3),
            seed: Some(pb::Seed {
                source: Some(pb::seed::Source::State(pb::HenonState { x: 0.1, y: 0.1 })),
            }),
            reseed_every: None,
        }),
        extent: count.map(pb::plan_request::Extent::Count),
        resume: None,
        robot_id: String::new(),
        ..Default::default()
    }
}

/// `(index, x bits, y bits)` of the HTTP plan's waypoints.
async fn http_waypoints(app: &TestApp, count: u64) -> Vec<(u64, u64, u64)> {
    let body: Value = app
        .post("/v1/plans", &circle_json(Some(count)))
        .await
        .json()
        .await
        .unwrap();
    body["waypoints"]
        .as_array()
        .unwrap()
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

#[tokio::test]
async fn plan_equals_the_http_plan_bit_for_bit() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let response = grpc
        .plan(circle_proto(Some(300)))
        .await
        .unwrap()
        .into_inner();
    let got: Vec<_> = response
        .waypoints
        .iter()
        .map(|w| (w.index, w.x.to_bits(), w.y.to_bits()))
        .collect();
    assert_eq!(got, http_waypoints(&app, 300).await);
    assert_eq!(response.contour.len(), 40);
    let next = response.next.unwrap();
    assert_eq!(next.state.unwrap().index, 300);
    assert!(!next.cursor.is_empty());
    let containment = response.containment.unwrap();
    assert!(containment.max_offset_from_sample <= 0.8);
    assert!(containment.max_distance_to_curve <= containment.max_offset_from_sample);
}

#[tokio::test]
async fn streamed_batches_equal_the_http_plan() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let want = http_waypoints(&app, 1000).await;
    for batch_size in [1, 64, 1024] {
        let mut stream = grpc
            .stream_waypoints(pb::StreamWaypointsRequest {
                plan: Some(circle_proto(Some(1000))),
                batch_size: Some(batch_size),
                cursor_every: None,
            })
            .await
            .unwrap()
            .into_inner();
        let mut got = Vec::new();
        while let Some(message) = stream.next().await {
            let message = message.unwrap();
            let batch = message.batch.unwrap();
            assert!(batch.x.len() <= batch_size as usize);
            assert!(!message.cursor.is_empty());
            got.extend(batch_bits(&batch));
        }
        assert_eq!(got, want, "batch size {batch_size}");
    }
}

#[tokio::test]
async fn a_cursor_continues_a_plan_on_http_and_grpc() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let first = grpc
        .plan(circle_proto(Some(120)))
        .await
        .unwrap()
        .into_inner();
    let cursor = first.next.unwrap().cursor;
    // gRPC: resume from the cursor alone.
    let mut by_cursor = pb::PlanRequest {
        contour: None,
        sampling: None,
        vicinity: None,
        chaos: None,
        extent: Some(pb::plan_request::Extent::Count(80)),
        resume: Some(pb::Resume {
            from: Some(pb::resume::From::Cursor(cursor.clone())),
        }),
        robot_id: String::new(),
        ..Default::default()
    };
    let second = grpc.plan(by_cursor.clone()).await.unwrap().into_inner();
    let mut joined: Vec<_> = first
        .waypoints
        .iter()
        .chain(&second.waypoints)
        .map(|w| (w.index, w.x.to_bits(), w.y.to_bits()))
        .collect();
    assert_eq!(joined, http_waypoints(&app, 200).await);
    // HTTP: the same cursor as a continuation body.
    let body: Value = app
        .post("/v1/plans", &json!({"cursor": cursor, "count": 80}))
        .await
        .json()
        .await
        .unwrap();
    let http_second: Vec<_> = body["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| {
            (
                w["index"].as_u64().unwrap(),
                w["x"].as_f64().unwrap().to_bits(),
                w["y"].as_f64().unwrap().to_bits(),
            )
        })
        .collect();
    joined.truncate(120);
    joined.extend(http_second);
    assert_eq!(joined, http_waypoints(&app, 200).await);
    // Another robot cannot use it.
    by_cursor.robot_id = "robot-2".into();
    let err = grpc.plan(by_cursor).await.unwrap_err();
    assert_eq!(err.code(), Code::PermissionDenied, "{err:?}");
}

/// A patrol session: start, then acknowledge each batch as it arrives.
struct Robot {
    tx: mpsc::Sender<pb::PatrolRequest>,
    rx: tonic::Streaming<pb::PatrolResponse>,
}

impl Robot {
    async fn open(grpc: &mut PatrolPlannerClient<Channel>, first: pb::PatrolRequest) -> Self {
        let (tx, outbound) = mpsc::channel(16);
        tx.send(first).await.unwrap();
        let rx = grpc
            .patrol(ReceiverStream::new(outbound))
            .await
            .unwrap()
            .into_inner();
        Self { tx, rx }
    }

    async fn batch(&mut self) -> Option<pb::PatrolResponse> {
        self.rx.next().await.map(|m| m.expect("a batch"))
    }

    /// Reports progress. After the last batch of a finite session the server
    /// may already have ended the call, and the report has nowhere to go.
    async fn reached(&self, index: u64) {
        let _ = self
            .tx
            .send(pb::PatrolRequest {
                message: Some(pb::patrol_request::Message::Progress(pb::PatrolProgress {
                    reached_index: index,
                    pose: None,
                })),
            })
            .await;
    }
}

fn start(robot_id: &str, count: Option<u64>, window: u32) -> pb::PatrolRequest {
    pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Start(pb::PatrolStart {
            robot_id: robot_id.into(),
            plan: Some(circle_proto(count)),
            window,
            ..Default::default()
        })),
    }
}

fn resume(robot_id: &str, cursor: &str, window: u32) -> pb::PatrolRequest {
    pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Resume(pb::PatrolResume {
            robot_id: robot_id.into(),
            cursor: cursor.into(),
            window,
        })),
    }
}

#[tokio::test]
async fn the_service_never_runs_more_than_the_window_ahead() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let mut robot = Robot::open(&mut grpc, start("robot-1", None, 8)).await;
    let first = batch_bits(&robot.batch().await.unwrap().batch.unwrap());
    assert_eq!(first.len(), 8);
    assert_eq!(first[0].0, 0);
    // Reaching waypoint 2 frees three places: exactly 8..=10 come next.
    robot.reached(2).await;
    let second = batch_bits(&robot.batch().await.unwrap().batch.unwrap());
    assert_eq!(second.iter().map(|w| w.0).collect::<Vec<_>>(), [8, 9, 10]);
    // A stale report frees nothing; the next fresh one frees exactly one.
    robot.reached(1).await;
    robot.reached(3).await;
    let third = batch_bits(&robot.batch().await.unwrap().batch.unwrap());
    assert_eq!(third.iter().map(|w| w.0).collect::<Vec<_>>(), [11]);
    // Reporting a waypoint never sent ends the session with OUT_OF_RANGE.
    robot.reached(50).await;
    let err = robot.rx.next().await.unwrap().unwrap_err();
    assert_eq!(err.code(), Code::OutOfRange, "{err:?}");
}

/// Runs a session of `total` waypoints with window 16, acknowledging each
/// batch at once, until `stop_after` waypoints (or the end); returns them
/// and the last cursor.
async fn drive(robot: &mut Robot, stop_after: usize) -> (Vec<(u64, u64, u64)>, String) {
    let mut got = Vec::new();
    let mut cursor = String::new();
    while got.len() < stop_after {
        let Some(message) = robot.batch().await else {
            break;
        };
        let batch = batch_bits(&message.batch.unwrap());
        cursor = message.cursor;
        let last = batch.last().unwrap().0;
        got.extend(batch);
        robot.reached(last).await;
    }
    (got, cursor)
}

#[tokio::test]
async fn a_session_resumes_bit_identically_on_another_instance() {
    let first_app = app().await;
    let second_app = app().await;
    let want = http_waypoints(&first_app, 500).await;

    let mut grpc = client(&first_app).await;
    let mut robot = Robot::open(&mut grpc, start("robot-7", Some(500), 16)).await;
    let (mut got, cursor) = drive(&mut robot, 130).await;
    drop(robot);

    let mut grpc = client(&second_app).await;
    let mut robot = Robot::open(&mut grpc, resume("robot-7", &cursor, 16)).await;
    let (rest, _) = drive(&mut robot, usize::MAX).await;
    got.extend(rest);
    assert_eq!(got.len(), 500, "every waypoint once");
    assert_eq!(got, want);
}

#[tokio::test]
async fn tampered_expired_and_foreign_cursors_are_refused() {
    let app = TestApp::spawn_with(|c| {
        c.cursor_keys = KEYS.parse().unwrap();
        c.cursor_ttl_seconds = 1;
    })
    .await;
    let other = TestApp::spawn_with(|c| {
        c.cursor_keys = "4:AQECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8="
            .parse()
            .unwrap()
    })
    .await;
    let mut grpc = client(&app).await;
    let mut robot = Robot::open(&mut grpc, start("robot-1", Some(100), 10)).await;
    let cursor = robot.batch().await.unwrap().cursor;
    drop(robot);

    let refused = |grpc: &mut PatrolPlannerClient<Channel>, first: pb::PatrolRequest| {
        let mut grpc = grpc.clone();
        async move {
            let (tx, outbound) = mpsc::channel(1);
            tx.send(first).await.unwrap();
            match grpc.patrol(ReceiverStream::new(outbound)).await {
                Err(status) => status.code(),
                Ok(response) => match response.into_inner().next().await {
                    Some(Err(status)) => status.code(),
                    Some(Ok(_)) | None => Code::Ok,
                },
            }
        }
    };
    // One character changed in the middle.
    let mut tampered: Vec<char> = cursor.chars().collect();
    let mid = tampered.len() / 2;
    tampered[mid] = if tampered[mid] == 'A' { 'B' } else { 'A' };
    let tampered: String = tampered.into_iter().collect();
    assert_eq!(
        refused(&mut grpc, resume("robot-1", &tampered, 10)).await,
        Code::PermissionDenied
    );
    assert_eq!(
        refused(&mut grpc, resume("robot-2", &cursor, 10)).await,
        Code::PermissionDenied
    );
    assert_eq!(
        refused(&mut grpc, resume("robot-1", "not a cursor", 10)).await,
        Code::InvalidArgument
    );
    let mut other_grpc = client(&other).await;
    assert_eq!(
        refused(&mut other_grpc, resume("robot-1", &cursor, 10)).await,
        Code::FailedPrecondition,
        "unknown key"
    );
    // Expiry has one-second resolution: wait until the cursor's second has passed.
    let mut code = Code::Ok;
    for _ in 0..40 {
        code = refused(&mut grpc, resume("robot-1", &cursor, 10)).await;
        if code == Code::FailedPrecondition {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(code, Code::FailedPrecondition, "expired");
}

#[tokio::test]
async fn invalid_requests_name_the_field() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let mut request = circle_proto(Some(10));
    if let Some(pb::contour::Shape::Circle(c)) =
        request.contour.as_mut().and_then(|c| c.shape.as_mut())
    {
        c.radius = 0.0;
    }
    let err = grpc.plan(request).await.unwrap_err();
    assert_eq!(err.code(), Code::InvalidArgument);
    assert!(
        err.message().contains("/contour/radius"),
        "{}",
        err.message()
    );
    use tonic_types::StatusExt as _;
    let details = err.get_details_bad_request().expect("field violations");
    assert_eq!(details.field_violations[0].field, "/contour/radius");

    let mut missing = circle_proto(Some(10));
    missing.contour = None;
    let err = grpc.plan(missing).await.unwrap_err();
    assert_eq!(err.code(), Code::InvalidArgument);
    assert!(err.message().contains("/contour"), "{}", err.message());

    let err = grpc
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(circle_proto(None)),
            batch_size: Some(0),
            cursor_every: None,
        })
        .await
        .unwrap_err();
    assert!(err.message().contains("/batch_size"), "{}", err.message());

    // A session must start with `start` or `resume`.
    let (tx, outbound) = mpsc::channel(1);
    tx.send(pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Progress(pb::PatrolProgress {
            reached_index: 0,
            pose: None,
        })),
    })
    .await
    .unwrap();
    let err = grpc
        .patrol(ReceiverStream::new(outbound))
        .await
        .unwrap_err();
    assert_eq!(err.code(), Code::FailedPrecondition);
}

#[tokio::test]
async fn analyses_match_their_http_resources() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let lyapunov = grpc
        .lyapunov(pb::LyapunovRequest {
            iterations: Some(20_000),
            checkpoints: Some(3),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    let http: Value = app
        .post(
            "/v1/analysis/lyapunov",
            &json!({"iterations": 20000, "checkpoints": 3}),
        )
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(
        lyapunov.lambda1.to_bits(),
        http["exponents"][0].as_f64().unwrap().to_bits()
    );
    assert_eq!(lyapunov.convergence.len(), 3);

    let diagram = grpc
        .bifurcation(pb::BifurcationRequest {
            a_min: Some(0.2),
            a_max: Some(0.2),
            columns: Some(1),
            points: Some(200),
            contour: Some(pb::Contour {
                shape: Some(pb::contour::Shape::Circle(pb::Circle {
                    center: None,
                    radius: 5.0,
                    theta0: 0.0,
                    direction: 0,
                    ..Default::default()
                })),
            }),
            sampling: Some(pb::bifurcation_request::Sampling::Samples(40)),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    assert!(diagram.composite);
    let mut values = diagram.columns[0].values.clone();
    values.sort_by(f64::total_cmp);
    values.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    assert_eq!(values.len(), 21, "the paper's 21 branches");
}

/// Every message of a `StreamWaypoints` call, and the status it ended with.
async fn stream_all(
    grpc: &mut PatrolPlannerClient<Channel>,
    plan: pb::PlanRequest,
    batch_size: u32,
    cursor_every: Option<u32>,
) -> Vec<pb::StreamWaypointsResponse> {
    let mut stream = grpc
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(plan),
            batch_size: Some(batch_size),
            cursor_every,
        })
        .await
        .unwrap()
        .into_inner();
    let mut messages = Vec::new();
    while let Some(message) = stream.next().await {
        messages.push(message.unwrap());
    }
    messages
}

/// A plan that resumes from `cursor`, with what the cursor had left.
fn from_cursor(cursor: &str) -> pb::PlanRequest {
    pb::PlanRequest {
        resume: Some(pb::Resume {
            from: Some(pb::resume::From::Cursor(cursor.into())),
        }),
        ..Default::default()
    }
}

/// Whatever the batch size and the cursors' cadence (on the producer
/// thread above 512 waypoints a batch, on the transport's task below),
/// a cursor comes once `cursor_every` waypoints have gone out since the
/// last one and with the last batch, and a stream resumed from any cursor
/// it sent gives the rest of the plan bit for bit.
#[tokio::test]
async fn a_stream_resumed_from_any_cursor_it_sent_continues_bit_identically() {
    let app = app().await;
    let mut grpc = client(&app).await;
    for (count, batch_size, cursor_every) in [
        (300, 7, None),
        (300, 1, Some(25)),
        (300, 7, Some(20)),
        (300, 64, Some(1_000_000)),
        (2500, 1024, None),
        (2500, 600, Some(1500)),
    ] {
        let case = format!("count {count}, batch {batch_size}, cursor_every {cursor_every:?}");
        let want = http_waypoints(&app, count).await;
        let messages = stream_all(
            &mut grpc,
            circle_proto(Some(count)),
            batch_size,
            cursor_every,
        )
        .await;
        let mut got = Vec::new();
        let mut uncovered = 0;
        let mut cursors = Vec::new();
        for (i, message) in messages.iter().enumerate() {
            let batch = message.batch.as_ref().unwrap();
            assert!(!batch.x.is_empty(), "{case}: an empty batch");
            got.extend(batch_bits(batch));
            uncovered += batch.x.len() as u32;
            let due = uncovered >= cursor_every.unwrap_or(1) || i == messages.len() - 1;
            assert_eq!(!message.cursor.is_empty(), due, "{case}: message {i}");
            if due {
                uncovered = 0;
                cursors.push((got.len(), message.cursor.clone()));
            }
        }
        assert_eq!(got, want, "{case}");
        for (after, cursor) in cursors {
            if after == want.len() {
                // The plan has ended: nothing to resume.
                continue;
            }
            let rest: Vec<_> = stream_all(&mut grpc, from_cursor(&cursor), 5, None)
                .await
                .iter()
                .flat_map(|m| batch_bits(m.batch.as_ref().unwrap()))
                .collect();
            assert_eq!(rest, want[after..], "{case}: resumed after {after}");
        }
    }
    let refused = grpc
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(circle_proto(None)),
            batch_size: Some(1),
            cursor_every: Some(0),
        })
        .await
        .unwrap_err();
    assert_eq!(refused.code(), Code::InvalidArgument);
    assert!(refused.message().contains("/cursor_every"), "{refused:?}");
}

/// A stream closing between two cursors sends one for where it stopped, in
/// a message without waypoints, before UNAVAILABLE; another instance
/// resumes from it bit for bit.
#[tokio::test]
async fn a_closing_stream_between_cursors_tells_where_to_resume() {
    let keys = |c: &mut patrol::Config| c.cursor_keys = KEYS.parse().unwrap();
    let mut app = TestApp::spawn_with(keys).await;
    let second = TestApp::spawn_with(keys).await;
    let mut stream = client(&app)
        .await
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(circle_proto(None)),
            batch_size: Some(3),
            cursor_every: Some(u32::MAX),
        })
        .await
        .unwrap()
        .into_inner();
    let mut got = Vec::new();
    for _ in 0..10 {
        got.extend(batch_bits(
            &stream.next().await.unwrap().unwrap().batch.unwrap(),
        ));
    }
    let _server = app.begin_shutdown();
    let mut last = None;
    let status = loop {
        match stream.next().await.expect("an end status") {
            Ok(message) => {
                let batch = message.batch.unwrap();
                got.extend(batch_bits(&batch));
                last = Some((batch, message.cursor));
            }
            Err(status) => break status,
        }
    };
    assert_eq!(status.code(), Code::Unavailable, "{status:?}");
    let (batch, cursor) = last.expect("a message after the shutdown began");
    assert!(batch.x.is_empty(), "the cursor comes alone");
    assert_eq!(batch.first_index, got.len() as u64);
    let mut resumed = client(&second)
        .await
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(from_cursor(&cursor)),
            batch_size: Some(100),
            cursor_every: None,
        })
        .await
        .unwrap()
        .into_inner();
    let rest = batch_bits(&resumed.next().await.unwrap().unwrap().batch.unwrap());
    assert!(got.iter().enumerate().all(|(i, w)| w.0 == i as u64));
    let mut after = circle_json(Some(100));
    after["start_index"] = json!(got.len());
    let want: Value = second.post("/v1/plans", &after).await.json().await.unwrap();
    let want: Vec<_> = want["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| {
            let bits = |k: &str| w[k].as_f64().unwrap().to_bits();
            (w["index"].as_u64().unwrap(), bits("x"), bits("y"))
        })
        .collect();
    assert_eq!(rest, want);
}

#[tokio::test]
async fn a_cancelled_stream_stops_its_producer() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let mut stream = grpc
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(circle_proto(None)),
            batch_size: Some(64),
            cursor_every: None,
        })
        .await
        .unwrap()
        .into_inner();
    for _ in 0..10 {
        stream.next().await.unwrap().unwrap();
    }
    assert_eq!(app.metric("patrol_streams_open").await, 1.0);
    drop(stream);
    // The producer notices at its next send and releases the stream.
    let mut open = 1.0;
    for _ in 0..200 {
        open = app.metric("patrol_streams_open").await;
        if open == 0.0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert_eq!(open, 0.0, "the endless producer stopped");
    let produced = app.metric(WAYPOINTS).await;
    tokio::time::sleep(Duration::from_millis(50)).await;
    assert_eq!(
        app.metric(WAYPOINTS).await,
        produced,
        "no work after it stopped"
    );
}

#[tokio::test]
async fn health_goes_not_serving_on_shutdown_and_reflection_answers() {
    use tonic_health::pb::HealthCheckRequest;
    use tonic_health::pb::health_check_response::ServingStatus;
    use tonic_health::pb::health_client::HealthClient;
    let mut app = TestApp::spawn_with(|c| c.drain_delay_ms = 2_000).await;
    let channel = Channel::from_shared(format!("http://{}", app.grpc_addr))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = HealthClient::new(channel.clone());
    let service = "patrol.v1.PatrolPlanner".to_string();
    let status = health
        .check(HealthCheckRequest {
            service: service.clone(),
        })
        .await
        .unwrap()
        .into_inner()
        .status;
    assert_eq!(status, ServingStatus::Serving as i32);
    let mut watch = health
        .watch(HealthCheckRequest { service })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(
        watch.next().await.unwrap().unwrap().status,
        ServingStatus::Serving as i32
    );

    // Reflection lists the service.
    use tonic_reflection::pb::v1::ServerReflectionRequest;
    use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
    use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;
    let mut reflection = ServerReflectionClient::new(channel);
    let request = ServerReflectionRequest {
        host: String::new(),
        message_request: Some(MessageRequest::ListServices(String::new())),
    };
    let mut answers = reflection
        .server_reflection_info(tokio_stream::iter([request]))
        .await
        .unwrap()
        .into_inner();
    let Some(MessageResponse::ListServicesResponse(list)) =
        answers.next().await.unwrap().unwrap().message_response
    else {
        panic!("not a service list");
    };
    assert!(
        list.service
            .iter()
            .any(|s| s.name == "patrol.v1.PatrolPlanner")
    );

    let _server = app.begin_shutdown();
    assert_eq!(
        watch.next().await.unwrap().unwrap().status,
        ServingStatus::NotServing as i32
    );
}

#[tokio::test]
async fn reflection_answers_v1alpha_for_older_tools() {
    use tonic_reflection::pb::v1alpha::ServerReflectionRequest;
    use tonic_reflection::pb::v1alpha::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1alpha::server_reflection_request::MessageRequest;
    use tonic_reflection::pb::v1alpha::server_reflection_response::MessageResponse;
    let app = app().await;
    let channel = Channel::from_shared(format!("http://{}", app.grpc_addr))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut reflection = ServerReflectionClient::new(channel);
    let requests = [
        MessageRequest::ListServices(String::new()),
        MessageRequest::FileContainingSymbol("patrol.v1.PatrolPlanner".into()),
    ]
    .map(|r| ServerReflectionRequest {
        host: String::new(),
        message_request: Some(r),
    });
    let mut answers = reflection
        .server_reflection_info(tokio_stream::iter(requests))
        .await
        .unwrap()
        .into_inner();
    let Some(MessageResponse::ListServicesResponse(list)) =
        answers.next().await.unwrap().unwrap().message_response
    else {
        panic!("not a service list");
    };
    let names: Vec<&str> = list.service.iter().map(|s| s.name.as_str()).collect();
    for name in [
        "patrol.v1.PatrolPlanner",
        "grpc.health.v1.Health",
        "grpc.reflection.v1alpha.ServerReflection",
    ] {
        assert!(names.contains(&name), "{name} not in {names:?}");
    }
    let Some(MessageResponse::FileDescriptorResponse(files)) =
        answers.next().await.unwrap().unwrap().message_response
    else {
        panic!("not a file descriptor");
    };
    assert!(!files.file_descriptor_proto.is_empty());
}

#[tokio::test]
async fn reflection_can_be_switched_off() {
    let app = TestApp::spawn_with(|c| c.grpc_reflection = false).await;
    use tonic_reflection::pb::v1::ServerReflectionRequest;
    use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
    let channel = Channel::from_shared(format!("http://{}", app.grpc_addr))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut reflection = ServerReflectionClient::new(channel);
    let request = ServerReflectionRequest {
        host: String::new(),
        message_request: Some(MessageRequest::ListServices(String::new())),
    };
    let err = reflection
        .server_reflection_info(tokio_stream::iter([request]))
        .await
        .unwrap_err();
    assert_eq!(err.code(), Code::Unimplemented);
}

fn small_circle() -> Option<pb::Contour> {
    Some(pb::Contour {
        shape: Some(pb::contour::Shape::Circle(pb::Circle {
            center: None,
            radius: 2.0,
            theta0: 0.0,
            direction: 0,
            ..Default::default()
        })),
    })
}

#[tokio::test]
async fn simulate_streams_the_http_trajectory_then_its_laps() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let mut stream = grpc
        .simulate(pb::SimulateRequest {
            contour: small_circle(),
            sampling: Some(pb::simulate_request::Sampling::Samples(12)),
            end: Some(pb::SimulationEnd {
                laps: Some(1),
                ..Default::default()
            }),
            batch_size: Some(7),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    let mut samples = Vec::new();
    let mut end = None;
    while let Some(message) = stream.next().await {
        let message = message.unwrap();
        assert!(message.samples.len() <= 7);
        assert!(end.is_none(), "nothing after the end");
        samples.extend(message.samples);
        end = message.end;
    }
    let end = end.expect("the last message carries the end");
    let http: Value = app
        .post(
            "/v1/simulations",
            &json!({"contour": {"type": "circle", "radius": 2}, "samples": 12, "end": {"laps": 1}}),
        )
        .await
        .json()
        .await
        .unwrap();
    let want = http["samples"].as_array().unwrap();
    assert_eq!(samples.len(), want.len());
    for (got, want) in samples.iter().zip(want) {
        assert_eq!(got.t.to_bits(), want["t"].as_f64().unwrap().to_bits());
        assert_eq!(got.x.to_bits(), want["x"].as_f64().unwrap().to_bits());
        assert_eq!(
            got.theta.to_bits(),
            want["theta"].as_f64().unwrap().to_bits()
        );
        assert_eq!(got.target_index, want["target_index"].as_u64().unwrap());
    }
    assert_eq!(end.laps.len(), 1);
    assert_eq!(
        end.laps[0].length.to_bits(),
        http["laps"][0]["length"].as_f64().unwrap().to_bits()
    );
}

#[tokio::test]
async fn sweep_and_surveillance_match_their_http_resources() {
    let app = app().await;
    let mut grpc = client(&app).await;
    let sweep = grpc
        .vicinity_sweep(pb::VicinitySweepRequest {
            contour: small_circle(),
            sampling: Some(pb::vicinity_sweep_request::Sampling::Samples(12)),
            diameter_min: 0.2,
            diameter_max: 1.0,
            steps: Some(2),
            laps: Some(1),
            mean_speed: Some(0.3),
            target_lap_time: Some(40.0),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    let http: Value = app
        .post(
            "/v1/analysis/vicinity",
            &json!({"contour": {"type": "circle", "radius": 2}, "samples": 12,
                    "diameter_min": 0.2, "diameter_max": 1.0, "steps": 2, "laps": 1,
                    "mean_speed": 0.3, "target_lap_time": 40}),
        )
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(sweep.points.len(), 2);
    assert_eq!(
        sweep.points[1].lap_length.to_bits(),
        http["points"][1]["lap_length"].as_f64().unwrap().to_bits()
    );
    assert_eq!(
        sweep.recommendation.unwrap().diameter.to_bits(),
        http["recommendation"]["diameter"]
            .as_f64()
            .unwrap()
            .to_bits()
    );

    let watched = grpc
        .surveillance(pb::SurveillanceRequest {
            contour: small_circle(),
            sampling: Some(pb::surveillance_request::Sampling::Samples(12)),
            end: Some(pb::SimulationEnd {
                laps: Some(2),
                ..Default::default()
            }),
            surveillance: Some(pb::SurveillanceSettings {
                sensor_range: 0.5,
                spacing: None,
            }),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    let http: Value = app
        .post(
            "/v1/analysis/surveillance",
            &json!({"contour": {"type": "circle", "radius": 2}, "samples": 12,
                    "end": {"laps": 2}, "surveillance": {"sensor_range": 0.5}}),
        )
        .await
        .json()
        .await
        .unwrap();
    let report = watched.surveillance.unwrap();
    assert_eq!(
        report.worst_idleness.to_bits(),
        http["surveillance"]["worst_idleness"]
            .as_f64()
            .unwrap()
            .to_bits()
    );
    assert_eq!(watched.laps.len(), 2);
    // Without the sensor the request names the field.
    let err = grpc
        .surveillance(pb::SurveillanceRequest {
            contour: small_circle(),
            sampling: Some(pb::surveillance_request::Sampling::Samples(12)),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert!(err.message().contains("/surveillance"), "{}", err.message());
}

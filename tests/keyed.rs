//! Keyed plans against the real service: the same bytes on every transport
//! and instance, equal to the core's; the state never handed out; bad
//! secrets refused at their field; the secret nowhere in what the service
//! says, logs or counts.

mod common;

use std::io::Read as _;
use std::net::SocketAddr;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{Bits, TestApp, batch_bits, grpc_circle, json_bits, pointers, problem};
use patrol::grpc::pb;
use patrol::grpc::pb::patrol_planner_client::PatrolPlannerClient;
use patrol_core::contour::Sampling;
use patrol_core::{
    Adaptation, ChaosSecret, ChaosSpec, HenonParams, Orientation, Plan, Reseeding, Vicinity, paper,
};
use serde_json::{Value, json};
use tokio::sync::mpsc;
use tokio_stream::StreamExt as _;
use tokio_stream::wrappers::ReceiverStream;
use tonic::Code;
use tonic::transport::Channel;

/// A secret for these tests only.
const SECRET: &str = "3f8e1c9a7b5d2e4f6a8c0b1d3e5f7a9c2b4d6e8f0a1c3e5b7d9f1a2c4e6b8d0f";
const KEYS: &str = "1:MDEyMzQ1Njc4OWFiY2RlZjAxMjM0NTY3ODlhYmNkZWY=";
const TOTAL: u64 = 300;

fn keyed_json(seed: Value, extra: Value) -> Value {
    let mut body = json!({
        "contour": {"type": "circle", "center": [0, 0], "radius": 5, "theta0": 0},
        "samples": 40,
        "vicinity": {"diameter": 1.6},
        "chaos": {"seed": seed, "reseed_every": 16},
    });
    for (k, v) in extra.as_object().unwrap() {
        body[k] = v.clone();
    }
    body
}

fn inline(extra: Value) -> Value {
    keyed_json(json!({"secret": SECRET}), extra)
}

fn keyed_proto(count: Option<u64>) -> pb::PlanRequest {
    pb::PlanRequest {
        contour: Some(grpc_circle()),
        sampling: Some(pb::plan_request::Sampling::Samples(40)),
        vicinity: Some(pb::Vicinity {
            diameter: Some(1.6),
            ..Default::default()
        }),
        chaos: Some(pb::Chaos {
            a: None,
            b: None,
            seed: Some(pb::Seed {
                source: Some(pb::seed::Source::Secret(SECRET.into())),
            }),
            reseed_every: Some(16),
        }),
        extent: count.map(pb::plan_request::Extent::Count),
        resume: None,
        robot_id: "robot-7".into(),
        ..Default::default()
    }
}

/// The plan, computed by the core as an ally holding the secret would.
fn core_bits(count: u64) -> Bits {
    let reseeding = Reseeding::new(ChaosSecret::from_hex(SECRET).unwrap(), 16).unwrap();
    let plan = Plan::new(
        paper::circle().sample(Sampling::Count(40)).unwrap(),
        Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap(),
        ChaosSpec::keyed(HenonParams::CLASSICAL, reseeding).unwrap(),
    );
    plan.waypoints()
        .take(count as usize)
        .map(|w| {
            let w = w.unwrap();
            (w.index, w.x.to_bits(), w.y.to_bits())
        })
        .collect()
}

async fn keyed_app() -> TestApp {
    TestApp::spawn_with(|c| {
        c.cursor_keys = KEYS.parse().unwrap();
        c.chaos_secrets = format!("north-fence:{SECRET}").parse().unwrap();
    })
    .await
}

async fn grpc(app: &TestApp) -> PatrolPlannerClient<Channel> {
    PatrolPlannerClient::connect(format!("http://{}", app.grpc_addr))
        .await
        .expect("gRPC connection")
}

#[tokio::test]
async fn a_keyed_plan_is_the_same_bytes_on_every_transport_and_instance() {
    let want = core_bits(TOTAL);
    let (first, second) = (keyed_app().await, keyed_app().await);
    let body = inline(json!({"count": TOTAL, "robot_id": "robot-7"}));

    // HTTP: the same bytes on two instances, the core's waypoints, no state.
    let one = first.post("/v1/plans", &body).await.bytes().await.unwrap();
    let two = second.post("/v1/plans", &body).await.bytes().await.unwrap();
    assert_eq!(one, two);
    let plan: Value = serde_json::from_slice(&one).unwrap();
    assert_eq!(json_bits(&plan["waypoints"]), want);
    assert_eq!(plan["next"]["index"], TOTAL);
    assert!(plan["next"].get("state").is_none(), "{}", plan["next"]);
    assert!(plan["next"]["cursor"].is_string());

    // By name: the same waypoints.
    let by_ref = keyed_json(
        json!({"secret_ref": "north-fence"}),
        json!({"count": TOTAL}),
    );
    let named: Value = first.post("/v1/plans", &by_ref).await.json().await.unwrap();
    assert_eq!(json_bits(&named["waypoints"]), want);

    // A seek into the plan: O(m), the same tail.
    let tail: Value = first
        .post(
            "/v1/plans",
            &inline(json!({"count": 150, "start_index": 150})),
        )
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(json_bits(&tail["waypoints"]), want[150..]);

    // NDJSON.
    let text = first
        .post("/v1/plans/stream", &inline(json!({"count": TOTAL})))
        .await
        .text()
        .await
        .unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(json_bits(&Value::Array(lines)), want);

    // HTTP continuation from the cursor, on the other instance.
    let head: Value = first
        .post(
            "/v1/plans",
            &inline(json!({"count": 120, "robot_id": "robot-7"})),
        )
        .await
        .json()
        .await
        .unwrap();
    let cursor = head["next"]["cursor"].as_str().unwrap();
    let rest: Value = second
        .post(
            "/v1/plans",
            &json!({"cursor": cursor, "robot_id": "robot-7", "count": TOTAL - 120}),
        )
        .await
        .json()
        .await
        .unwrap();
    let mut joined = json_bits(&head["waypoints"]);
    joined.extend(json_bits(&rest["waypoints"]));
    assert_eq!(joined, want);
    assert!(rest["next"].get("state").is_none());

    // gRPC Plan: no Hénon state in the continuation.
    let mut client = grpc(&first).await;
    let response = client
        .plan(keyed_proto(Some(TOTAL)))
        .await
        .unwrap()
        .into_inner();
    let got: Bits = response
        .waypoints
        .iter()
        .map(|w| (w.index, w.x.to_bits(), w.y.to_bits()))
        .collect();
    assert_eq!(got, want);
    let next = response.next.unwrap().state.unwrap();
    assert_eq!((next.index, next.state), (TOTAL, None));

    // gRPC stream, small batches across epoch boundaries.
    let mut stream = client
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(keyed_proto(Some(TOTAL))),
            batch_size: Some(7),
            cursor_every: None,
        })
        .await
        .unwrap()
        .into_inner();
    let mut got = Vec::new();
    while let Some(message) = stream.next().await {
        got.extend(batch_bits(&message.unwrap().batch.unwrap()));
    }
    assert_eq!(got, want);

    // A session started on one instance, resumed from its cursor on the other.
    let start = pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Start(pb::PatrolStart {
            robot_id: "robot-7".into(),
            plan: Some(keyed_proto(Some(TOTAL))),
            window: 16,
            ..Default::default()
        })),
    };
    let (mut got, cursor) = drive(&mut client, start, 130).await;
    let resume = pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Resume(pb::PatrolResume {
            robot_id: "robot-7".into(),
            cursor,
            window: 16,
        })),
    };
    let (rest, _) = drive(&mut grpc(&second).await, resume, usize::MAX).await;
    got.extend(rest);
    assert_eq!(got, want);
}

/// Runs a session, acknowledging each batch, until `stop_after` waypoints
/// or its end; returns them and the last cursor.
async fn drive(
    client: &mut PatrolPlannerClient<Channel>,
    first: pb::PatrolRequest,
    stop_after: usize,
) -> (Bits, String) {
    let (tx, outbound) = mpsc::channel(16);
    tx.send(first).await.unwrap();
    let mut rx = client
        .patrol(ReceiverStream::new(outbound))
        .await
        .unwrap()
        .into_inner();
    let (mut got, mut cursor) = (Vec::new(), String::new());
    while got.len() < stop_after {
        let Some(message) = rx.next().await else {
            break;
        };
        let message = message.expect("a batch");
        let batch = batch_bits(&message.batch.unwrap());
        cursor = message.cursor;
        let last = batch.last().unwrap().0;
        got.extend(batch);
        let _ = tx
            .send(pb::PatrolRequest {
                message: Some(pb::patrol_request::Message::Progress(pb::PatrolProgress {
                    reached_index: last,
                    pose: None,
                })),
            })
            .await;
    }
    (got, cursor)
}

#[tokio::test]
async fn other_secrets_plans_and_epochs_give_other_orbits() {
    let app = keyed_app().await;
    let waypoints = |body: Value| {
        let app = &app;
        async move {
            let plan: Value = app.post("/v1/plans", &body).await.json().await.unwrap();
            json_bits(&plan["waypoints"])
        }
    };
    let base = waypoints(inline(json!({"count": 64}))).await;
    let other_secret = waypoints(keyed_json(
        json!({"secret": "c4a1e7f3b9d5028e6a4c1f7b3d9e5a2c"}),
        json!({"count": 64}),
    ))
    .await;
    let mut other_plan = inline(json!({"count": 64}));
    other_plan["samples"] = json!(41);
    let other_plan = waypoints(other_plan).await;
    for (name, other) in [("secret", &other_secret), ("plan", &other_plan)] {
        let same = base
            .iter()
            .zip(other)
            .filter(|(a, b)| a.1 == b.1 || a.2 == b.2)
            .count();
        assert_eq!(same, 0, "another {name} shares waypoints");
    }
    // Epochs of one plan: the offsets from the samples repeat nowhere.
    let epochs: Vec<&[(u64, u64, u64)]> = base.chunks(16).collect();
    assert_ne!(epochs[0], epochs[1]);
    assert!(epochs[0].iter().all(|w| !epochs[2].contains(w)));
}

#[tokio::test]
async fn bad_keyed_requests_are_refused_at_their_field() {
    let app = keyed_app().await;
    for (body, pointer) in [
        (
            keyed_json(json!({"secret": "00ff00ff"}), json!({"count": 1})),
            "/chaos/seed/secret",
        ),
        (
            keyed_json(json!({"secret": "north-fence/night"}), json!({"count": 1})),
            "/chaos/seed/secret",
        ),
        (
            keyed_json(json!({"secret": "ab".repeat(32)}), json!({"count": 1})),
            "/chaos/seed/secret",
        ),
        (
            keyed_json(json!({"secret_ref": "south-fence"}), json!({"count": 1})),
            "/chaos/seed/secret_ref",
        ),
        (
            keyed_json(
                json!({"secret": SECRET, "x": 0.1, "y": 0.1}),
                json!({"count": 1}),
            ),
            "/chaos/seed/secret",
        ),
        (
            inline(json!({"count": 1, "chaos": {"seed": {"secret": SECRET}, "reseed_every": 0}})),
            "/chaos/reseed_every",
        ),
        (
            inline(
                json!({"count": 1, "chaos": {"seed": {"secret": SECRET}, "reseed_every": 4097}}),
            ),
            "/chaos/reseed_every",
        ),
        (
            inline(
                json!({"count": 1, "chaos": {"seed": {"x": 0.1, "y": 0.1}, "reseed_every": 16}}),
            ),
            "/chaos/reseed_every",
        ),
        (
            inline(json!({"count": 1, "chaos": {"a": 1.3, "seed": {"secret": SECRET}}})),
            "/chaos/a",
        ),
    ] {
        let (status, details) = problem(app.post("/v1/plans", &body).await).await;
        assert_eq!(status, 422, "{details}");
        assert_eq!(pointers(&details), [pointer], "{details}");
        assert!(!details.to_string().contains(&SECRET[..16]), "{details}");
    }
    let mut bad = keyed_proto(Some(1));
    bad.chaos.as_mut().unwrap().seed = Some(pb::Seed {
        source: Some(pb::seed::Source::Secret("00ff".into())),
    });
    let err = grpc(&app).await.plan(bad).await.unwrap_err();
    assert_eq!(err.code(), Code::InvalidArgument, "{err:?}");
    assert!(err.message().contains("/chaos/seed/secret"), "{err:?}");
}

/// The address a JSON log line of `target` reports listening on.
fn listening_addr(log: &str, target: &str) -> Option<SocketAddr> {
    log.lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .find(|l| l["target"] == target && l["local_addr"].is_string())
        .and_then(|l| l["local_addr"].as_str()?.parse().ok())
}

#[tokio::test]
async fn the_secret_is_in_no_response_log_or_metric() {
    let dir = std::env::temp_dir().join(format!("patrol-keyed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log_path = dir.join("service.log");
    let log = std::fs::File::create(&log_path).unwrap();
    let mut command = Command::new(env!("CARGO_BIN_EXE_patrol"));
    command
        .args([
            "serve",
            "--http-addr",
            "127.0.0.1:0",
            "--grpc-addr",
            "127.0.0.1:0",
        ])
        .args(["--log-format", "json", "--log-level", "trace"])
        .stdin(Stdio::null())
        .stdout(log.try_clone().unwrap())
        .stderr(log);
    for (name, _) in std::env::vars_os() {
        if name.to_string_lossy().starts_with("PATROL_") {
            command.env_remove(name);
        }
    }
    command.env("PATROL_CHAOS_SECRETS", format!("north-fence:{SECRET}"));
    let mut child = command.spawn().expect("the service starts");
    let started = Instant::now();
    let (http, grpc_addr) = loop {
        let text = std::fs::read_to_string(&log_path).unwrap_or_default();
        if let (Some(h), Some(g)) = (
            listening_addr(&text, "patrol::startup"),
            listening_addr(&text, "patrol::grpc"),
        ) {
            break (h, g);
        }
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no addresses in\n{text}"
        );
        assert!(child.try_wait().unwrap().is_none(), "exited:\n{text}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };

    let client = reqwest::Client::new();
    let mut seen = String::new();
    let bodies = [
        inline(json!({"count": 40})),
        keyed_json(json!({"secret_ref": "north-fence"}), json!({"count": 40})),
        inline(json!({"count": 40, "chaos": {"seed": {"secret": SECRET}, "reseed_every": 0}})),
        inline(json!({"count": 0})),
        // A secret refused for its looks must not be echoed either.
        keyed_json(json!({"secret": "ab".repeat(32)}), json!({"count": 1})),
    ];
    for body in &bodies {
        for (path, accept) in [
            ("/v1/plans", "application/json"),
            ("/v1/plans", "application/geo+json"),
            ("/v1/plans", "text/csv"),
            ("/v1/plans", "image/svg+xml"),
            ("/v1/plans/stream", "application/x-ndjson"),
        ] {
            let r = client
                .post(format!("http://{http}{path}"))
                .header("accept", accept)
                .json(body)
                .send()
                .await
                .unwrap();
            seen.push_str(&format!("{:?}", r.headers()));
            seen.push_str(&r.text().await.unwrap());
        }
    }
    let mut simulation = inline(json!({"end": {"waypoints": 50}}));
    simulation.as_object_mut().unwrap().remove("count");
    let r = client
        .post(format!("http://{http}/v1/simulations"))
        .json(&simulation)
        .send()
        .await
        .unwrap();
    let status = r.status();
    seen.push_str(&r.text().await.unwrap());
    assert_eq!(status, 200, "a keyed simulation runs: {seen}");
    let mut client_grpc = PatrolPlannerClient::connect(format!("http://{grpc_addr}"))
        .await
        .unwrap();
    let response = client_grpc.plan(keyed_proto(Some(40))).await.unwrap();
    seen.push_str(&format!("{:?}", response.into_inner()));
    let mut bad = keyed_proto(Some(1));
    bad.chaos.as_mut().unwrap().reseed_every = Some(0);
    seen.push_str(&format!("{:?}", client_grpc.plan(bad).await.unwrap_err()));
    seen.push_str(
        &client
            .get(format!("http://{http}/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap(),
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let mut logged = String::new();
    std::fs::File::open(&log_path)
        .unwrap()
        .read_to_string(&mut logged)
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();

    assert!(
        logged.lines().count() > 20,
        "trace logging wrote too little to be a test:\n{logged}"
    );
    assert!(seen.contains("waypoints"), "{seen}");
    for text in [&seen, &logged] {
        let lower = text.to_lowercase();
        // Any 16 consecutive digits of either secret, in either case.
        for secret in [SECRET.to_owned(), "ab".repeat(32)] {
            for window in secret.as_bytes().windows(16) {
                let window = std::str::from_utf8(window).unwrap();
                assert!(!lower.contains(window), "`{window}` found");
            }
        }
    }
}

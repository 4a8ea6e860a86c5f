//! The service layer's rules on both transports: heavy calls beyond the
//! concurrency limit are shed, work past its deadline or left by its caller
//! stops (the process's CPU time stops growing, read from `/proc`), and
//! gRPC calls are counted by method and status code.

mod common;

use std::time::Duration;

use common::{TestApp, problem};
use patrol::grpc::pb;
use patrol::grpc::pb::patrol_planner_client::PatrolPlannerClient;
use serde_json::{Value, json};
use tonic::Code;
use tonic::transport::Channel;

/// The most iterations of a Lyapunov spectrum: seconds of work alone.
const ENDLESS: u64 = 100_000_000;

fn lyapunov(iterations: u64) -> Value {
    json!({"iterations": iterations, "transient": 0, "checkpoints": 0})
}

fn grpc_lyapunov(iterations: u64) -> pb::LyapunovRequest {
    pb::LyapunovRequest {
        iterations: Some(iterations),
        transient: Some(0),
        checkpoints: Some(0),
        ..Default::default()
    }
}

async fn heavy_app(adjust: impl FnOnce(&mut patrol::Config)) -> TestApp {
    TestApp::spawn_with(|c| {
        c.max_iterations = ENDLESS;
        adjust(c);
    })
    .await
}

async fn grpc_client(app: &TestApp) -> PatrolPlannerClient<Channel> {
    PatrolPlannerClient::connect(format!("http://{}", app.grpc_addr))
        .await
        .expect("gRPC connection")
}

/// CPU time this process has used (user and system), from
/// `/proc/self/stat`, in clock ticks of 10 ms (`CLK_TCK` = 100 on Linux).
fn cpu_ticks() -> u64 {
    let stat = std::fs::read_to_string("/proc/self/stat").expect("/proc/self/stat");
    // Fields after the command name, which is in parentheses.
    let after = &stat[stat.rfind(')').expect("a command name") + 2..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the whole line: 11 and 12 here.
    fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap()
}

/// CPU milliseconds used over `window`, starting `settle` from now.
async fn cpu_ms_over(settle: Duration, window: Duration) -> u64 {
    tokio::time::sleep(settle).await;
    let before = cpu_ticks();
    tokio::time::sleep(window).await;
    (cpu_ticks() - before) * 10
}

/// The work of a stopped request is gone: within 100 ms, the process uses
/// less than 5 % of a core over the next second (a running Lyapunov loop
/// takes a whole one).
async fn assert_work_stopped(what: &str) {
    let used = cpu_ms_over(Duration::from_millis(100), Duration::from_secs(1)).await;
    assert!(
        used <= 50,
        "{what}: {used} ms of CPU in the second after the request ended"
    );
}

/// Sanity check of the measurement: a running computation shows.
#[tokio::test]
async fn the_cpu_measurement_sees_running_work() {
    let app = heavy_app(|_| {}).await;
    let url = app.url("/v1/analysis/lyapunov");
    let client = app.client.clone();
    let running =
        tokio::spawn(async move { client.post(url).json(&lyapunov(ENDLESS)).send().await });
    // A whole core alone; at least a sixth of one on a machine busy with
    // other tests, far above the 50 ms a stopped request may leave.
    let used = cpu_ms_over(Duration::from_millis(200), Duration::from_secs(1)).await;
    assert!(
        used >= 150,
        "{used} ms of CPU over 1 s of a running analysis"
    );
    running.abort();
    assert_work_stopped("an HTTP client that hung up").await;
}

#[tokio::test]
async fn http_work_past_its_deadline_stops() {
    let app = heavy_app(|c| c.request_timeout_ms = 300).await;
    let started = std::time::Instant::now();
    let (status, p) = problem(app.post("/v1/analysis/lyapunov", &lyapunov(ENDLESS)).await).await;
    assert_eq!(status, 503);
    assert_eq!(p["type"], "urn:patrol:problem:timeout");
    assert!(started.elapsed() < Duration::from_secs(5));
    assert_work_stopped("HTTP past its 300 ms deadline").await;
    // The permit came back with the work: a new request is admitted.
    let r = app.post("/v1/analysis/lyapunov", &lyapunov(1000)).await;
    assert_eq!(r.status(), 200);
}

#[tokio::test]
async fn http_simulations_past_their_deadline_stop() {
    let app = heavy_app(|c| {
        c.request_timeout_ms = 300;
        c.max_steps = 100_000_000;
    })
    .await;
    // 9·10⁷ RK4 steps, one state at the end only: the run returns no
    // sample on its way.
    let body = json!({
        "contour": {"type": "circle", "radius": 5},
        "samples": 40,
        "robot": {"output_interval": 1e6},
        "end": {"duration": 9e5}
    });
    let (status, p) = problem(
        app.post(
            "/v1/analysis/surveillance",
            &json!({
                "contour": {"type": "circle", "radius": 5},
                "samples": 40,
                "end": {"duration": 9e5},
                "surveillance": {"sensor_range": 0.5}
            }),
        )
        .await,
    )
    .await;
    assert_eq!(
        (status, p["type"].as_str()),
        (503, Some("urn:patrol:problem:timeout"))
    );
    assert_work_stopped("a surveillance run past its deadline").await;
    let (status, p) = problem(app.post("/v1/simulations", &body).await).await;
    assert_eq!(
        (status, p["type"].as_str()),
        (503, Some("urn:patrol:problem:timeout"))
    );
    assert_work_stopped("a sparse simulation past its deadline").await;
}

#[tokio::test]
async fn grpc_work_past_the_clients_deadline_stops() {
    let app = heavy_app(|_| {}).await;
    let mut grpc = grpc_client(&app).await;
    let mut request = tonic::Request::new(grpc_lyapunov(ENDLESS));
    request.set_timeout(Duration::from_millis(300));
    let status = grpc.lyapunov(request).await.unwrap_err();
    // The service answers DEADLINE_EXCEEDED; tonic's own timer on the same
    // header may end the call first, as CANCELLED "Timeout expired".
    assert!(
        status.code() == Code::DeadlineExceeded
            || (status.code() == Code::Cancelled && status.message() == "Timeout expired"),
        "{status:?}"
    );
    assert_work_stopped("gRPC past the client's 300 ms deadline").await;
    let metrics = metrics(&app).await;
    assert!(
        metrics.contains(
            "patrol_grpc_requests_total{method=\"Lyapunov\",code=\"DEADLINE_EXCEEDED\"} 1\n"
        ),
        "{metrics}"
    );
}

#[tokio::test]
async fn grpc_work_past_the_servers_deadline_stops() {
    let app = heavy_app(|c| c.request_timeout_ms = 300).await;
    let mut grpc = grpc_client(&app).await;
    // A client deadline longer than the server's is capped.
    let mut request = tonic::Request::new(grpc_lyapunov(ENDLESS));
    request.set_timeout(Duration::from_secs(60));
    let status = grpc.lyapunov(request).await.unwrap_err();
    assert_eq!(status.code(), Code::DeadlineExceeded, "{status:?}");
    assert_work_stopped("gRPC past the server's 300 ms deadline").await;
    let metrics = metrics(&app).await;
    assert!(
        metrics.contains(
            "patrol_grpc_requests_total{method=\"Lyapunov\",code=\"DEADLINE_EXCEEDED\"} 1\n"
        ),
        "{metrics}"
    );
}

#[tokio::test]
async fn a_cancelled_grpc_call_stops_its_work() {
    let app = heavy_app(|_| {}).await;
    let mut grpc = grpc_client(&app).await;
    let call = tokio::spawn(async move { grpc.lyapunov(grpc_lyapunov(ENDLESS)).await });
    tokio::time::sleep(Duration::from_millis(300)).await;
    call.abort();
    assert_work_stopped("a cancelled gRPC call").await;
}

async fn metrics(app: &TestApp) -> String {
    app.client
        .get(app.url("/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// Twelve heavy calls at a limit of two: ten are shed at once, with the
/// transport's overload answer and a retry hint, none as an internal error.
#[tokio::test]
async fn heavy_calls_beyond_the_limit_are_shed_on_both_transports() {
    const CALLS: usize = 12;
    let app = heavy_app(|c| c.concurrency_limit = 2).await;
    // Long enough that all twelve overlap, short enough to finish.
    let iterations = 20_000_000;

    let mut http = Vec::new();
    for _ in 0..CALLS {
        let client = app.client.clone();
        let url = app.url("/v1/analysis/lyapunov");
        http.push(tokio::spawn(async move {
            let r = client
                .post(url)
                .json(&lyapunov(iterations))
                .send()
                .await
                .unwrap();
            if r.status() == 200 {
                return (200, None, None);
            }
            let retry = r
                .headers()
                .get("retry-after")
                .map(|v| v.to_str().unwrap().to_owned());
            let (status, p) = problem(r).await;
            (status, p["type"].as_str().map(str::to_owned), retry)
        }));
    }
    let mut ok = 0;
    let mut shed = 0;
    for task in http {
        match task.await.unwrap() {
            (200, _, _) => ok += 1,
            (503, Some(kind), Some(retry)) if kind == "urn:patrol:problem:overloaded" => {
                assert_eq!(retry, "1");
                shed += 1;
            }
            other => panic!("HTTP answered {other:?}"),
        }
    }
    assert!(
        shed >= CALLS - 2 - 2 && ok >= 2,
        "HTTP: {ok} ran, {shed} shed"
    );

    let mut grpc = Vec::new();
    for _ in 0..CALLS {
        let mut client = grpc_client(&app).await;
        grpc.push(tokio::spawn(async move {
            client.lyapunov(grpc_lyapunov(iterations)).await.map(|_| ())
        }));
    }
    let (mut ok, mut shed) = (0, 0);
    for task in grpc {
        match task.await.unwrap() {
            Ok(()) => ok += 1,
            Err(status) => {
                assert!(
                    matches!(status.code(), Code::ResourceExhausted | Code::Unavailable),
                    "gRPC answered {status:?}"
                );
                use tonic_types::StatusExt as _;
                let retry = status.get_details_retry_info().expect("a RetryInfo detail");
                assert_eq!(retry.retry_delay, Some(Duration::from_secs(1)));
                shed += 1;
            }
        }
    }
    assert!(
        shed >= CALLS - 2 - 2 && ok >= 2,
        "gRPC: {ok} ran, {shed} shed"
    );

    let metrics = metrics(&app).await;
    let line = |code: &str, n: usize| {
        format!("patrol_grpc_requests_total{{method=\"Lyapunov\",code=\"{code}\"}} {n}\n")
    };
    assert!(metrics.contains(&line("OK", ok)), "{metrics}");
    assert!(
        metrics.contains(&line("RESOURCE_EXHAUSTED", shed)),
        "{metrics}"
    );
    assert!(
        metrics.contains(&format!(
            "patrol_grpc_request_duration_seconds_count{{method=\"Lyapunov\"}} {CALLS}\n"
        )),
        "{metrics}"
    );
}

#[tokio::test]
async fn grpc_calls_appear_in_the_metrics_by_method_and_code() {
    let app = heavy_app(|_| {}).await;
    let mut grpc = grpc_client(&app).await;
    grpc.plan(pb::PlanRequest {
        extent: Some(pb::plan_request::Extent::Count(10)),
        ..common::grpc_plan()
    })
    .await
    .unwrap();
    let status = grpc
        .lyapunov(pb::LyapunovRequest {
            iterations: Some(0),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    let mut stream = grpc
        .stream_waypoints(pb::StreamWaypointsRequest {
            plan: Some(pb::PlanRequest {
                extent: Some(pb::plan_request::Extent::Count(100)),
                ..common::grpc_plan()
            }),
            batch_size: Some(10),
            cursor_every: None,
        })
        .await
        .unwrap()
        .into_inner();
    while stream.message().await.unwrap().is_some() {}
    let text = metrics(&app).await;
    for line in [
        "patrol_grpc_requests_total{method=\"Plan\",code=\"OK\"} 1\n",
        "patrol_grpc_requests_total{method=\"Lyapunov\",code=\"INVALID_ARGUMENT\"} 1\n",
        "patrol_grpc_requests_total{method=\"StreamWaypoints\",code=\"OK\"} 1\n",
        "patrol_grpc_request_duration_seconds_count{method=\"Plan\"} 1\n",
        "patrol_sessions_open 0\n",
        "patrol_requests_in_flight 0\n",
    ] {
        assert!(text.contains(line), "{line:?} missing from\n{text}");
    }
    // Health checks and reflection are not planner calls.
    assert!(!text.contains("method=\"unknown\""), "{text}");
}

/// One heavy worker and a queue of one: of six heavy requests sent at once,
/// one runs, one waits its turn and runs, and the other four are refused at
/// once as overloaded (before the first has finished), never timed out.
#[tokio::test]
async fn heavy_work_beyond_its_workers_and_queue_is_refused_at_once() {
    const CALLS: usize = 6;
    let app = heavy_app(|c| {
        c.heavy_workers = 1;
        c.heavy_queue = 1;
    })
    .await;
    let iterations = 20_000_000;
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    for _ in 0..CALLS {
        let client = app.client.clone();
        let url = app.url("/v1/analysis/lyapunov");
        let tx = tx.clone();
        tokio::spawn(async move {
            let r = client
                .post(url)
                .json(&lyapunov(iterations))
                .send()
                .await
                .unwrap();
            let status = r.status().as_u16();
            let kind = if status == 200 {
                None
            } else {
                problem(r).await.1["type"].as_str().map(str::to_owned)
            };
            tx.send((status, kind)).unwrap();
        });
    }
    drop(tx);
    let mut answers = Vec::new();
    while let Some(answer) = rx.recv().await {
        answers.push(answer);
    }
    let refused = |(status, kind): &(u16, Option<String>)| {
        *status == 503 && kind.as_deref() == Some("urn:patrol:problem:overloaded")
    };
    let first_success = answers
        .iter()
        .position(|(status, _)| *status == 200)
        .expect("a request ran");
    assert_eq!(
        answers.iter().filter(|a| a.0 == 200).count(),
        2,
        "{answers:?}"
    );
    assert_eq!(
        answers.iter().filter(|a| refused(a)).count(),
        4,
        "{answers:?}"
    );
    assert!(
        answers[..first_success].iter().all(refused) && first_success == 4,
        "the refusals came before any success: {answers:?}"
    );
}

/// Heavy work that would finish past the client's deadline, given the work
/// ahead of it, is refused at once (RESOURCE_EXHAUSTED) instead of being
/// queued and timed out.
#[tokio::test]
async fn heavy_work_that_cannot_meet_its_deadline_is_refused_at_once() {
    let app = heavy_app(|c| {
        c.heavy_workers = 1;
        c.heavy_queue = 8;
    })
    .await;
    let iterations = 20_000_000;
    let mut client = grpc_client(&app).await;
    // One run alone teaches the service what such a request takes.
    let started = std::time::Instant::now();
    client.lyapunov(grpc_lyapunov(iterations)).await.unwrap();
    let alone = started.elapsed();

    let mut running = grpc_client(&app).await;
    let ahead = tokio::spawn(async move { running.lyapunov(grpc_lyapunov(iterations)).await });
    // Wait until it holds the worker.
    let mut metrics_seen = false;
    for _ in 0..200 {
        if metrics(&app)
            .await
            .contains("patrol_requests_in_flight 1\n")
        {
            metrics_seen = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(metrics_seen, "the first request never ran");
    // Behind it, a request with less time than the wait and its own run.
    let mut request = tonic::Request::new(grpc_lyapunov(iterations));
    request.set_timeout(alone.mul_f64(1.2));
    let refused = client.lyapunov(request).await.unwrap_err();
    assert_eq!(refused.code(), Code::ResourceExhausted, "{refused:?}");
    assert!(
        !ahead.is_finished(),
        "the refusal came before the request ahead finished"
    );
    ahead.await.unwrap().unwrap();
}

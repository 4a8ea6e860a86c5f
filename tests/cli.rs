//! The offline commands write the same bytes as the service.

mod common;

use std::io::Write as _;
use std::process::{Command, Stdio};

use common::TestApp;
use serde_json::{Value, json};

fn patrol(args: &[&str], stdin: &[u8]) -> (i32, Vec<u8>, String) {
    patrol_with_env(args, stdin, &[])
}

fn patrol_with_env(args: &[&str], stdin: &[u8], env: &[(&str, &str)]) -> (i32, Vec<u8>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_patrol"))
        .args(args)
        .envs(env.iter().copied())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the patrol binary");
    child.stdin.take().unwrap().write_all(stdin).unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        out.stdout,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn plan_request() -> Value {
    json!({
        "contour": {"type": "spline", "points": [[1, 1], [2, 1], [5, 2], [3, 5], [1, 5], [2, 3]], "boundary": "natural"},
        "samples": 220,
        "vicinity": {"diameter": 0.6},
        "chaos": {"seed": {"key": "fig-12"}},
        "laps": 2,
        "origin": [21.2265, 45.747]
    })
}

#[tokio::test]
async fn offline_plans_are_byte_for_byte_the_service_responses() {
    // The same cursor key on both sides: the sealed `next.cursor` matches too.
    let keys = "7:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=";
    let app = TestApp::spawn_with(|c| c.cursor_keys = keys.parse().unwrap()).await;
    let body = plan_request().to_string();
    for (format, accept) in [
        ("json", "application/json"),
        ("geojson", "application/geo+json"),
        ("csv", "text/csv"),
        ("svg", "image/svg+xml"),
        ("nav2-path", "application/vnd.nav2.path+json"),
        ("nav2-path-yaml", "application/vnd.nav2.path+yaml"),
        (
            "nav2-waypoints",
            "application/vnd.nav2.follow-waypoints+json",
        ),
        (
            "nav2-waypoints-yaml",
            "application/vnd.nav2.follow-waypoints+yaml",
        ),
        ("nav2-gps", "application/vnd.nav2.follow-gps-waypoints+json"),
        (
            "nav2-gps-yaml",
            "application/vnd.nav2.follow-gps-waypoints+yaml",
        ),
        ("vda5050", "application/vnd.vda5050.order+json"),
        ("qgc", "application/vnd.qgroundcontrol.plan+json"),
        ("mcap", "application/x-mcap"),
    ] {
        let (code, stdout, stderr) = patrol_with_env(
            &["plan", "-", "--format", format],
            body.as_bytes(),
            &[("PATROL_CURSOR_KEYS", keys)],
        );
        assert_eq!(code, 0, "{stderr}");
        let served = app
            .post_accept("/v1/plans", &plan_request(), accept)
            .await
            .bytes()
            .await
            .unwrap();
        assert_eq!(stdout, served.to_vec(), "format {format}");
    }
}

#[tokio::test]
async fn offline_analyses_match_the_service() {
    let app = TestApp::spawn().await;
    let bifurcation = json!({"a_min": 1.0, "a_max": 1.4, "columns": 30, "points": 10});
    let (code, stdout, stderr) = patrol(
        &["analyze", "bifurcation", "-", "--format", "csv"],
        bifurcation.to_string().as_bytes(),
    );
    assert_eq!(code, 0, "{stderr}");
    let served = app
        .post_accept("/v1/analysis/bifurcation", &bifurcation, "text/csv")
        .await
        .bytes()
        .await
        .unwrap();
    assert_eq!(stdout, served.to_vec());

    let lyapunov = json!({"iterations": 20000, "checkpoints": 4});
    let (code, stdout, _) = patrol(
        &["analyze", "lyapunov", "-"],
        lyapunov.to_string().as_bytes(),
    );
    assert_eq!(code, 0);
    let served = app
        .post("/v1/analysis/lyapunov", &lyapunov)
        .await
        .bytes()
        .await
        .unwrap();
    assert_eq!(stdout, served.to_vec());

    let (code, stdout, _) = patrol(&["openapi"], b"");
    assert_eq!(code, 0);
    let printed: Value = serde_json::from_slice(&stdout).unwrap();
    let served = app.openapi().await;
    assert_eq!(printed, served);
}

#[tokio::test]
async fn offline_simulations_are_byte_for_byte_the_service_responses() {
    let app = TestApp::spawn().await;
    let simulation = json!({
        "contour": {"type": "polygon", "vertices": [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]]},
        "samples": 40,
        "vicinity": {"diameter": 1.6},
        "chaos": {"seed": {"key": "fig-9"}},
        "robot": {"output_interval": 0.5, "wheel_radius": 0.05, "track_width": 0.3},
        "end": {"laps": 1},
        "surveillance": {"sensor_range": 1.0},
        "origin": [7.4474, 46.9480]
    });
    let body = simulation.to_string();
    for (format, accept) in [
        ("json", "application/json"),
        ("geojson", "application/geo+json"),
        ("csv", "text/csv"),
        ("svg", "image/svg+xml"),
        ("mcap", "application/x-mcap"),
    ] {
        let (code, stdout, stderr) =
            patrol(&["simulate", "-", "--format", format], body.as_bytes());
        assert_eq!(code, 0, "{stderr}");
        let served = app
            .post_accept("/v1/simulations", &simulation, accept)
            .await
            .bytes()
            .await
            .unwrap();
        assert_eq!(stdout, served.to_vec(), "format {format}");
    }
    for (analysis, path, request) in [
        (
            "vicinity",
            "/v1/analysis/vicinity",
            json!({"contour": {"type": "circle", "radius": 2}, "samples": 12, "diameter_min": 0.2,
                   "diameter_max": 1.0, "steps": 3, "laps": 1, "mean_speed": 0.3, "target_lap_time": 40}),
        ),
        (
            "surveillance",
            "/v1/analysis/surveillance",
            json!({"contour": {"type": "circle", "radius": 2}, "samples": 12,
                   "surveillance": {"sensor_range": 0.5}}),
        ),
    ] {
        for (format, accept) in [
            ("json", "application/json"),
            ("csv", "text/csv"),
            ("svg", "image/svg+xml"),
        ] {
            let (code, stdout, stderr) = patrol(
                &["analyze", analysis, "-", "--format", format],
                request.to_string().as_bytes(),
            );
            assert_eq!(code, 0, "{stderr}");
            let served = app
                .post_accept(path, &request, accept)
                .await
                .bytes()
                .await
                .unwrap();
            assert_eq!(stdout, served.to_vec(), "{analysis} as {format}");
        }
    }
}

#[test]
fn offline_errors_are_problem_details_and_a_failure_code() {
    let (code, stdout, stderr) = patrol(
        &["plan", "-"],
        br#"{"contour": {"type": "polygon", "vertices": [[1, 1]]}, "samples": 40, "count": 1}"#,
    );
    assert_ne!(code, 0);
    assert!(stdout.is_empty());
    // The problem details first, then the exit message.
    let (details, message) = stderr.split_once("\nError: ").expect("an exit message");
    let problem: Value = serde_json::from_str(details).unwrap();
    assert!(
        message.contains("vertices needs at least 2 points"),
        "{message}"
    );
    assert_eq!(problem["status"], 422);
    assert_eq!(problem["errors"][0]["pointer"], "/contour/vertices");
}

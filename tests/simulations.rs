//! `POST /v1/simulations` and `POST /v1/simulations/stream` over a real
//! socket: the core's trajectory bit for bit, every representation, streams
//! that stop when the client goes away or the service shuts down, and bad
//! inputs named by their pointer.

mod common;

use common::{TestApp, pointers, problem};
use patrol_core::contour::Sampling;
use patrol_core::robot::{
    EndCondition, RobotConfig, RobotParams, RobotSample, RunConfig, Simulation, SurveillanceConfig,
};
use patrol_core::{Adaptation, Orientation, Plan, Vicinity, paper};
use serde_json::{Value, json};
use tokio_stream::StreamExt as _;

fn request() -> Value {
    json!({
        "contour": {"type": "circle", "center": [0, 0], "radius": 5},
        "samples": 40,
        "vicinity": {"diameter": 1.6},
        "chaos": {"seed": {"x": 0.1, "y": 0.1}},
        "robot": {"k1": 1.5, "k2": 4, "output_interval": 0.5, "wheel_radius": 0.05, "track_width": 0.3},
        "end": {"laps": 2},
        "surveillance": {"sensor_range": 1.0}
    })
}

/// The core simulation the request describes.
fn core_simulation(end: EndCondition, output_interval: f64) -> Simulation {
    let circle = paper::circle();
    let plan = Plan::new(
        circle.sample(Sampling::Count(40)).unwrap(),
        Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap(),
        paper::chaos(),
    );
    let robot = RobotParams::try_from(RobotConfig {
        wheel_radius: Some(0.05),
        track_width: Some(0.3),
        ..RobotConfig::default()
    })
    .unwrap();
    let run = RunConfig {
        end,
        output_interval,
        max_steps: patrol::Config::default().max_steps,
        surveillance: Some(SurveillanceConfig {
            sensor_range: 1.0,
            spacing: None,
        }),
    };
    Simulation::new(plan, &circle, robot, run).unwrap()
}

fn bits(v: &Value) -> u64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("not a number: {v}"))
        .to_bits()
}

fn assert_sample(got: &Value, want: &RobotSample) {
    for (name, value) in [
        ("t", want.t),
        ("x", want.x),
        ("y", want.y),
        ("theta", want.theta),
        ("v", want.v),
        ("omega", want.omega),
    ] {
        assert_eq!(
            bits(&got[name]),
            value.to_bits(),
            "{name} at t = {}",
            want.t
        );
    }
    assert_eq!(got["target_index"].as_u64().unwrap(), want.target_index);
    let wheels = want.wheels.expect("wheel speeds");
    assert_eq!(bits(&got["omega_left"]), wheels.left.to_bits());
    assert_eq!(bits(&got["omega_right"]), wheels.right.to_bits());
}

#[tokio::test]
async fn json_trajectory_is_the_core_simulation_bit_for_bit() {
    let app = TestApp::spawn().await;
    let before = app.metric("patrol_simulation_steps_total").await;
    let r = app.post("/v1/simulations", &request()).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    let body: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();

    let mut sim = core_simulation(EndCondition::Laps(2), 0.5);
    let want: Vec<RobotSample> = sim.by_ref().map(Result::unwrap).collect();
    let samples = body["samples"].as_array().unwrap();
    assert_eq!(samples.len(), want.len());
    for (g, w) in samples.iter().zip(&want) {
        assert_sample(g, w);
    }
    // Laps and summary.
    let laps = body["laps"].as_array().unwrap();
    assert_eq!(laps.len(), 2);
    for (g, w) in laps.iter().zip(sim.laps()) {
        assert_eq!(g["lap"].as_u64().unwrap(), w.lap);
        assert_eq!(bits(&g["length"]), w.length.to_bits());
        assert_eq!(bits(&g["time"]), w.time.to_bits());
        assert_eq!(bits(&g["mean_speed"]), w.mean_speed.to_bits());
        assert_eq!(
            bits(&g["max_distance_from_contour"]),
            w.max_distance_from_contour.to_bits()
        );
        assert_eq!(bits(&g["coverage"]), w.coverage.unwrap().to_bits());
    }
    let summary = sim.lap_summary().unwrap();
    assert_eq!(body["summary"]["laps"], 2);
    assert_eq!(
        bits(&body["summary"]["mean_length"]),
        summary.mean_length.to_bits()
    );
    // The report, surveillance included.
    let report = sim.report();
    assert_eq!(body["report"]["steps"].as_u64().unwrap(), report.steps);
    assert_eq!(body["report"]["waypoints_reached"], 80);
    assert_eq!(bits(&body["report"]["output_interval"]), 0.5f64.to_bits());
    let watched = report.surveillance.unwrap();
    assert_eq!(
        bits(&body["report"]["surveillance"]["worst_idleness"]),
        watched.worst_idleness.to_bits()
    );
    // The waypoints reached are the plan's first 80.
    let waypoints = body["waypoints"].as_array().unwrap();
    let plan_waypoints: Vec<_> = sim
        .plan()
        .waypoints()
        .take(80)
        .map(Result::unwrap)
        .collect();
    assert_eq!(waypoints.len(), 80);
    for (g, w) in waypoints.iter().zip(&plan_waypoints) {
        assert_eq!(g["index"].as_u64().unwrap(), w.index);
        assert_eq!(
            (bits(&g["x"]), bits(&g["y"])),
            (w.x.to_bits(), w.y.to_bits())
        );
    }
    assert_eq!(body["contour"]["samples"], 40);
    assert_eq!(body["contour"]["points"].as_array().unwrap().len(), 40);
    // The counter moved by exactly this run's steps.
    let after = app.metric("patrol_simulation_steps_total").await;
    assert_eq!(after - before, report.steps as f64);
}

#[tokio::test]
async fn geojson_csv_and_svg_representations() {
    let app = TestApp::spawn().await;
    let mut sim = core_simulation(EndCondition::Laps(2), 0.5);
    let want: Vec<RobotSample> = sim.by_ref().map(Result::unwrap).collect();

    let origin = [7.4474, 46.948];
    let mut placed = request();
    placed["origin"] = json!(origin);
    let r = app
        .post_accept("/v1/simulations", &placed, "application/geo+json")
        .await;
    assert_eq!(r.headers()["content-type"], "application/geo+json");
    let geo: Value = r.json().await.unwrap();
    assert_eq!(geo["type"], "FeatureCollection");
    let features = geo["features"].as_array().unwrap();
    let role = |f: &Value| f["properties"]["role"].as_str().unwrap().to_owned();
    assert_eq!(role(&features[0]), "contour");
    let ring = features[0]["geometry"]["coordinates"].as_array().unwrap();
    assert_eq!(ring.len(), 41);
    assert_eq!(ring[0], ring[40]);
    assert_eq!(role(&features[1]), "area");
    assert_eq!(role(&features[2]), "robot_path");
    assert_eq!(features[2]["geometry"]["type"], "LineString");
    let path = features[2]["geometry"]["coordinates"].as_array().unwrap();
    assert_eq!(path.len(), want.len());
    let [lon, lat] = patrol::geo::LocalFrame::new(origin).to_geographic([want[7].x, want[7].y]);
    assert_eq!(bits(&path[7][0]), lon.to_bits());
    assert_eq!(bits(&path[7][1]), lat.to_bits());
    let points: Vec<&Value> = features.iter().filter(|f| role(f) == "waypoint").collect();
    assert_eq!(points.len(), 80);
    assert_eq!(points[79]["properties"]["index"], 79);
    assert_eq!(points[0]["geometry"]["type"], "Point");

    let r = app
        .post_accept("/v1/simulations", &request(), "text/csv")
        .await;
    assert_eq!(
        r.headers()["content-type"],
        "text/csv; charset=utf-8; header=present"
    );
    let csv = r.text().await.unwrap();
    let mut rows = csv.lines();
    assert_eq!(
        rows.next(),
        Some("t,x,y,theta,v,omega,target_index,omega_left,omega_right")
    );
    let rows: Vec<&str> = rows.collect();
    assert_eq!(rows.len(), want.len());
    for (row, w) in rows.iter().zip(&want) {
        let cells: Vec<&str> = row.split(',').collect();
        let number = |i: usize| cells[i].parse::<f64>().unwrap().to_bits();
        assert_eq!(
            [
                number(0),
                number(1),
                number(2),
                number(3),
                number(4),
                number(5)
            ],
            [w.t, w.x, w.y, w.theta, w.v, w.omega].map(f64::to_bits)
        );
        assert_eq!(cells[6].parse::<u64>().unwrap(), w.target_index);
        assert_eq!(number(7), w.wheels.unwrap().left.to_bits());
    }
    // Without a wheel geometry, the seven columns only.
    let mut plain = request();
    plain["robot"] = json!({"output_interval": 2});
    let csv = app
        .post_accept("/v1/simulations", &plain, "text/csv")
        .await
        .text()
        .await
        .unwrap();
    assert!(
        csv.starts_with("t,x,y,theta,v,omega,target_index\n0,"),
        "{csv}"
    );

    let r = app
        .post_accept("/v1/simulations", &request(), "image/svg+xml")
        .await;
    assert_eq!(r.headers()["content-type"], "image/svg+xml");
    let svg = r.text().await.unwrap();
    assert!(svg.starts_with("<svg"));
    for label in [
        "Robot patrol: 80 waypoints reached",
        "vicinity (d = 1.6 m)",
        "contour C",
        "waypoints reached",
        "robot path",
        "x (m)",
        "y (m)",
        "2 laps: mean length",
    ] {
        assert!(svg.contains(label), "missing {label}");
    }

    let r = app
        .post_accept("/v1/simulations", &request(), "text/html")
        .await;
    assert_eq!(problem(r).await.0, 406);
}

/// Reads NDJSON lines until `enough` says stop or the stream ends.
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
async fn stream_is_the_core_trajectory_then_the_lap_metrics() {
    let app = TestApp::spawn().await;
    let mut body = request();
    body["robot"]["output_interval"] = json!(0.05);
    let r = app.post("/v1/simulations/stream", &body).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/x-ndjson");
    let (lines, ended) = read_lines(r, |_| false).await;
    assert!(ended);
    let mut sim = core_simulation(EndCondition::Laps(2), 0.05);
    let want: Vec<RobotSample> = sim.by_ref().map(Result::unwrap).collect();
    let (last, samples) = lines.split_last().unwrap();
    assert_eq!(samples.len(), want.len());
    for (g, w) in samples.iter().zip(&want) {
        assert_sample(g, w);
    }
    let laps = last["laps"].as_array().unwrap();
    assert_eq!(laps.len(), 2);
    assert_eq!(bits(&laps[1]["length"]), sim.laps()[1].length.to_bits());
    assert_eq!(last["summary"]["laps"], 2);
    assert_eq!(
        last["report"]["steps"].as_u64().unwrap(),
        sim.report().steps
    );
    assert_eq!(app.metric("patrol_streams_open").await, 0.0);
    assert_eq!(
        app.metric("patrol_simulation_steps_total").await,
        sim.report().steps as f64
    );
}

/// A long run: 10⁵ s at 10 ms is the whole default step budget.
fn long_request() -> Value {
    json!({"contour": {"type": "circle", "radius": 5}, "samples": 40, "end": {"duration": 100000}})
}

#[tokio::test]
async fn stream_stops_simulating_when_the_client_disconnects() {
    let app = TestApp::spawn_with(|c| c.stream_buffer = 2).await;
    assert_eq!(app.metric("patrol_streams_open").await, 0.0);
    let response = app.post("/v1/simulations/stream", &long_request()).await;
    assert_eq!(response.status(), 200);
    // Counted from before the head was sent; 10⁷ steps cannot be done yet.
    assert_eq!(app.metric("patrol_streams_open").await, 1.0);
    let (lines, ended) = read_lines(response, |l| l.len() >= 2000).await;
    assert!(!ended);
    assert_eq!(lines[1999]["t"].as_f64().unwrap(), 19_990.0 * 0.01);
    let mut stopped = false;
    for _ in 0..2000 {
        if app.metric("patrol_streams_open").await == 0.0 {
            stopped = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    }
    assert!(stopped, "the producer kept running after the client left");
    let steps = app.metric("patrol_simulation_steps_total").await;
    // What was read, what the socket buffers hold, the channel and a chunk
    // in flight: far from the 10⁷ steps of the whole run.
    assert!((19_990.0..2_000_000.0).contains(&steps), "{steps}");
    for _ in 0..10 {
        tokio::task::yield_now().await;
        assert_eq!(app.metric("patrol_simulation_steps_total").await, steps);
    }
}

#[tokio::test]
async fn stream_ends_cleanly_on_shutdown() {
    let mut app = TestApp::spawn().await;
    let response = app.post("/v1/simulations/stream", &long_request()).await;
    assert_eq!(response.status(), 200);
    let mut stream = response.bytes_stream();
    let mut text = stream.next().await.unwrap().unwrap().to_vec();
    let server = app.begin_shutdown();
    // Not reading until the listener has closed: the producer waits on
    // backpressure meanwhile.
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
    while let Some(chunk) = stream.next().await {
        text.extend_from_slice(&chunk.expect("a clean end, not a reset"));
    }
    let text = String::from_utf8(text).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (last, samples) = lines.split_last().unwrap();
    assert_eq!(last["status"], 503);
    assert_eq!(last["type"], "urn:patrol:problem:shutting-down");
    assert!(!samples.is_empty());
    for (i, s) in samples.iter().enumerate() {
        assert_eq!(s["t"].as_f64().unwrap(), (i as f64 * 10.0) * 0.01);
    }
    server.await.unwrap().unwrap();
}

#[tokio::test]
async fn stream_accepts_only_ndjson_and_valid_requests() {
    let app = TestApp::spawn().await;
    let r = app
        .post_accept("/v1/simulations/stream", &request(), "application/json")
        .await;
    assert_eq!(problem(r).await.0, 406);
    let mut bad = request();
    bad["robot"]["dt"] = json!(0);
    let (status, p) = problem(app.post("/v1/simulations/stream", &bad).await).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/robot/dt".to_owned()]));
}

#[tokio::test]
async fn bad_inputs_are_named() {
    let app = TestApp::spawn().await;
    let cases: Vec<(&[&str], Value, &str)> = vec![
        (&["robot", "k1"], json!(-1.5), "/robot/k1"),
        (&["robot", "dt"], json!(0), "/robot/dt"),
        (&["robot", "k2"], json!("fast"), "/robot/k2"),
        (&["robot", "v_max"], json!(0), "/robot/v_max"),
        (&["robot", "track_width"], json!(-1), "/robot/track_width"),
        (
            &["robot", "output_interval"],
            json!(0.001),
            "/robot/output_interval",
        ),
        (
            &["robot", "initial_pose"],
            json!({"x": 0, "y": 0}),
            "/robot/initial_pose/theta",
        ),
        (&["robot", "wheelbase"], json!(1), "/robot/wheelbase"),
        (
            &["surveillance", "sensor_range"],
            json!(-1),
            "/surveillance/sensor_range",
        ),
        (&["end", "laps"], json!(0), "/end/laps"),
        (&["end", "duration"], json!(-5), "/end/duration"),
        // Known before running: 10⁶ states at 0.1 s.
        (&["end"], json!({"duration": 100000}), "/end/duration"),
        // 2,501 laps of 40: more waypoints than max_count.
        (&["end"], json!({"laps": 2501}), "/end/laps"),
        (
            &["end"],
            json!({"laps": 1, "waypoints": 3}),
            "/end/waypoints",
        ),
    ];
    for (path, value, pointer) in cases {
        let mut body = request();
        let mut target = &mut body;
        for key in &path[..path.len() - 1] {
            target = &mut target[*key];
        }
        target[path[path.len() - 1]] = value.clone();
        if path == ["end"] {
            body["robot"]["output_interval"] = json!(0.1);
        }
        let r = app.post("/v1/simulations", &body).await;
        let (status, p) = problem(r).await;
        assert_eq!(status, 422, "{path:?} = {value}: {p:#}");
        assert!(
            pointers(&p).iter().any(|q| q == pointer),
            "{path:?} = {value}: expected {pointer}, got {p:#}"
        );
    }
    // A number binary64 cannot hold (JSON has no NaN) is named too.
    let text = request()
        .to_string()
        .replace(r#""sensor_range":1.0"#, r#""sensor_range":1e999"#);
    assert!(text.contains("1e999"));
    let r = app
        .post_raw("/v1/simulations", "application/json", text.into_bytes())
        .await;
    let (status, p) = problem(r).await;
    assert_eq!(
        (status, pointers(&p)),
        (422, vec!["/surveillance/sensor_range".to_owned()])
    );
    // A robot that cannot turn tightly enough stalls: the robot is at fault.
    let mut slow = request();
    slow["robot"] = json!({"v_max": 2, "omega_max": 0.05, "stall_timeout": 5});
    let (status, p) = problem(app.post("/v1/simulations", &slow).await).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/robot".to_owned()]));
    assert!(
        p["detail"].as_str().unwrap().contains("stall_timeout"),
        "{p}"
    );
}

#[tokio::test]
async fn caps_known_only_while_running_stop_the_run() {
    let app = TestApp::spawn_with(|c| {
        c.max_samples_out = 100;
        c.max_steps = 50_000;
    })
    .await;
    // Two laps take more than 100 states at 10 ms.
    let mut body = request();
    body["robot"]["output_interval"] = json!(0.01);
    let (status, p) = problem(app.post("/v1/simulations", &body).await).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/end/laps".to_owned()]));
    assert!(
        p["detail"].as_str().unwrap().contains("max_samples_out"),
        "{p}"
    );
    // Fifty laps pass the step budget.
    body["robot"]["output_interval"] = json!(1000);
    body["end"] = json!({"laps": 50});
    let (status, p) = problem(app.post("/v1/simulations", &body).await).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/end/laps".to_owned()]));
    assert!(p["detail"].as_str().unwrap().contains("max_steps"), "{p}");
}

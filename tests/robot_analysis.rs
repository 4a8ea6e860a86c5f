//! `POST /v1/analysis/vicinity` and `POST /v1/analysis/surveillance` over a
//! real socket: the core's sweeps, search and surveillance figures bit for
//! bit, the paper's §5.3 procedure, every representation, bad inputs named.

mod common;

use std::sync::Arc;

use common::{TestApp, pointers, problem};
use nalgebra::Point2;
use patrol_core::contour::{Circle, Contour, Direction, Sampling};
use patrol_core::robot::{
    EndCondition, LapTimeTarget, RobotParams, RunConfig, Simulation, SurveillanceConfig,
    SweepConfig, SweepPoint, VicinitySweep,
};
use patrol_core::{Plan, Vicinity, paper};
use serde_json::{Value, json};

fn bits(v: &Value) -> u64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("not a number: {v}"))
        .to_bits()
}

fn circle(radius: f64) -> Contour {
    Contour::Circle(
        Circle::new(
            Point2::new(0.0, 0.0),
            radius,
            0.0,
            Direction::CounterClockwise,
        )
        .unwrap(),
    )
}

fn assert_point(got: &Value, want: &SweepPoint, mean_speed: f64) {
    assert_eq!(bits(&got["diameter"]), want.diameter.to_bits());
    assert_eq!(bits(&got["lap_length"]), want.laps.mean_length.to_bits());
    assert_eq!(
        bits(&got["lap_time"]),
        (want.laps.mean_length / mean_speed).to_bits()
    );
    assert_eq!(
        bits(&got["simulated_lap_time"]),
        want.laps.mean_time.to_bits()
    );
}

#[tokio::test]
async fn vicinity_sweep_and_search_are_the_core_s() {
    let app = TestApp::spawn().await;
    let body = json!({
        "contour": {"type": "circle", "radius": 4}, "samples": 50,
        "diameter_min": 0.3, "diameter_max": 1.5, "steps": 4, "laps": 2,
        "mean_speed": 0.3, "target_lap_time": 90
    });
    let r = app.post("/v1/analysis/vicinity", &body).await;
    assert_eq!(r.status(), 200);
    let got: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();

    let contour = circle(4.0);
    let sampled = Arc::new(contour.sample(Sampling::Count(50)).unwrap());
    let config = SweepConfig {
        laps: 2,
        max_steps: patrol::Config::default().max_steps,
        ..SweepConfig::default()
    };
    let sweep = VicinitySweep::new(contour, Arc::clone(&sampled), paper::chaos(), config).unwrap();
    let points = sweep.sweep(0.3, 1.5, 4).unwrap();
    assert_eq!(got["laps"], 2);
    let served = got["points"].as_array().unwrap();
    assert_eq!(served.len(), 4);
    for (g, w) in served.iter().zip(&points) {
        assert_point(g, w, 0.3);
    }
    let rec = sweep
        .recommend(LapTimeTarget::new(0.3, 90.0, 0.3, 1.5))
        .unwrap();
    let r = &got["recommendation"];
    assert_eq!(bits(&r["diameter"]), rec.diameter.to_bits());
    assert_eq!(bits(&r["lap_time"]), rec.lap_time.to_bits());
    assert!(r["relative_error"].as_f64().unwrap().abs() <= 0.01);
    assert_eq!(r["target_lap_time"], 90.0);
    let evaluations = r["evaluations"].as_array().unwrap();
    assert_eq!(evaluations.len(), rec.evaluations.len());
    for (g, w) in evaluations.iter().zip(&rec.evaluations) {
        assert_point(g, w, 0.3);
    }
    let steps: u64 = points.iter().chain(&rec.evaluations).map(|p| p.steps).sum();
    assert_eq!(
        app.metric("patrol_simulation_steps_total").await,
        steps as f64
    );
}

/// §5.3: a robot of mean speed 0.3 m/s and a lap of about four minutes on
/// the Fig. 10 spline gave d = 0.6 (a lap of 73.13 m in 243.18 s). With the
/// switch radius at the sample spacing (the choice `tests/robot_paper.rs`
/// in the core explains), the service's search lands there too.
#[tokio::test]
async fn the_paper_s_recommendation_is_about_0_6() {
    let app = TestApp::spawn().await;
    let points = [[1, 1], [2, 1], [5, 2], [3, 5], [1, 5], [2, 3]];
    let robot = paper::spline_robot_config();
    let body = json!({
        "contour": {"type": "spline", "points": points, "boundary": "natural"},
        "samples": 220,
        "vicinity": {"adaptation": "paper"},
        "robot": {"k1": robot.k1, "k2": robot.k2, "switch_radius": robot.switch_radius},
        "diameter_min": 0.2, "diameter_max": 1.0, "steps": 3, "laps": 3,
        "mean_speed": 0.3, "target_lap_time": 243.18
    });
    let r = app.post("/v1/analysis/vicinity", &body).await;
    assert_eq!(r.status(), 200);
    let got: Value = r.json().await.unwrap();
    let d = got["recommendation"]["diameter"].as_f64().unwrap();
    assert!((d - 0.6).abs() < 0.05, "d = {d}");
    let lap = got["recommendation"]["lap_length"].as_f64().unwrap();
    assert!((lap - 73.13).abs() < 0.01 * 73.13 + 0.5, "lap = {lap}");
}

#[tokio::test]
async fn vicinity_csv_and_svg() {
    let app = TestApp::spawn().await;
    let body = json!({
        "contour": {"type": "circle", "radius": 2}, "samples": 12,
        "diameter_min": 0.2, "diameter_max": 1.0, "steps": 3, "laps": 1,
        "mean_speed": 0.3, "target_lap_time": 40
    });
    let json: Value = app
        .post("/v1/analysis/vicinity", &body)
        .await
        .json()
        .await
        .unwrap();
    let csv = app
        .post_accept("/v1/analysis/vicinity", &body, "text/csv")
        .await
        .text()
        .await
        .unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(
        rows[0],
        "kind,diameter,lap_length,lap_time,simulated_lap_time,simulated_mean_speed,max_distance_from_contour"
    );
    let evaluations = json["recommendation"]["evaluations"].as_array().unwrap();
    assert_eq!(rows.len(), 1 + 3 + evaluations.len());
    assert!(rows[1].starts_with("sweep,0.2,"));
    assert_eq!(
        rows.iter()
            .filter(|r| r.starts_with("recommended,"))
            .count(),
        1
    );
    let recommended: Vec<&str> = rows
        .iter()
        .find(|r| r.starts_with("recommended,"))
        .unwrap()
        .split(',')
        .collect();
    assert_eq!(
        recommended[1].parse::<f64>().unwrap().to_bits(),
        bits(&json["recommendation"]["diameter"])
    );
    let svg = app
        .post_accept("/v1/analysis/vicinity", &body, "image/svg+xml")
        .await
        .text()
        .await
        .unwrap();
    for label in [
        "Vicinity sweep: lap length and lap time against d",
        "mean lap length (m)",
        "mean lap time (s)",
        "vicinity diameter d (m)",
        "recommended d = ",
        "target 40 s",
        "lap length / 0.3 m/s",
    ] {
        assert!(svg.contains(label), "missing {label}");
    }
    // One document holding the two panels.
    assert_eq!(svg.matches("<svg xmlns").count(), 1);
    assert_eq!(svg.matches("<svg ").count(), 3);
    let r = app
        .post_accept("/v1/analysis/vicinity", &body, "application/geo+json")
        .await;
    assert_eq!(problem(r).await.0, 406);
}

#[tokio::test]
async fn vicinity_bad_inputs_are_named() {
    let app = TestApp::spawn_with(|c| c.max_steps = 20_000).await;
    let base = json!({"contour": {"type": "circle", "radius": 4}, "samples": 50,
                      "diameter_min": 0.3, "diameter_max": 1.5, "steps": 3, "laps": 1});
    for (key, value, pointer) in [
        ("diameter_max", json!(0.2), "/diameter_max"),
        ("diameter_min", json!(-1), "/diameter_min"),
        ("steps", json!(0), "/steps"),
        ("steps", json!(101), "/steps"),
        ("laps", json!(0), "/laps"),
        ("mean_speed", json!(0), "/mean_speed"),
        ("target_lap_time", json!(60), "/mean_speed"),
        ("tolerance", json!(0.1), "/tolerance"),
        ("vicinity", json!({"diameter": 1}), "/vicinity/diameter"),
        (
            "vicinity",
            json!({"adaptation": "none"}),
            "/vicinity/adaptation",
        ),
        ("robot", json!({"k1": -1}), "/robot/k1"),
        (
            "robot",
            json!({"output_interval": 1}),
            "/robot/output_interval",
        ),
        // Three laps of 50 waypoints need more than 20,000 steps in all.
        ("steps", json!(20), "/steps"),
    ] {
        let mut body = base.clone();
        body[key] = value.clone();
        let (status, p) = problem(app.post("/v1/analysis/vicinity", &body).await).await;
        assert_eq!(status, 422, "{key} = {value}: {p:#}");
        assert!(
            pointers(&p).iter().any(|q| q == pointer),
            "{key} = {value}: expected {pointer}, got {p:#}"
        );
    }
    let app = TestApp::spawn().await;
    let mut unreachable = base.clone();
    unreachable["mean_speed"] = json!(0.3);
    unreachable["target_lap_time"] = json!(1);
    unreachable["steps"] = json!(1);
    let (status, p) = problem(app.post("/v1/analysis/vicinity", &unreachable).await).await;
    assert_eq!(
        (status, pointers(&p)),
        (422, vec!["/target_lap_time".to_owned()])
    );
}

#[tokio::test]
async fn surveillance_is_the_core_s_figures() {
    let app = TestApp::spawn().await;
    let body = json!({
        "contour": {"type": "circle", "radius": 3}, "samples": 30,
        "vicinity": {"diameter": 1.0},
        "end": {"laps": 3},
        "surveillance": {"sensor_range": 0.6, "spacing": 0.05}
    });
    let r = app.post("/v1/analysis/surveillance", &body).await;
    assert_eq!(r.status(), 200);
    let got: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
    let contour = circle(3.0);
    let plan = Plan::new(
        contour.sample(Sampling::Count(30)).unwrap(),
        Vicinity::new(
            patrol_core::Adaptation::Fit { diameter: 1.0 },
            patrol_core::Orientation::Fixed,
        )
        .unwrap(),
        paper::chaos(),
    );
    let run = RunConfig {
        surveillance: Some(SurveillanceConfig {
            sensor_range: 0.6,
            spacing: Some(0.05),
        }),
        max_steps: patrol::Config::default().max_steps,
        ..RunConfig::new(EndCondition::Laps(3))
    };
    let mut sim = Simulation::new(plan, &contour, RobotParams::default(), run).unwrap();
    let report = sim.run_to_end().unwrap();
    let watched = report.surveillance.unwrap();
    let s = &got["surveillance"];
    assert_eq!(
        s["boundary_points"].as_u64().unwrap(),
        watched.boundary_points
    );
    for (name, value) in [
        ("sensor_range", watched.sensor_range),
        ("time", watched.time),
        ("watched_fraction", watched.watched_fraction),
        ("worst_idleness", watched.worst_idleness),
        ("mean_idleness", watched.mean_idleness),
    ] {
        assert_eq!(bits(&s[name]), value.to_bits(), "{name}");
    }
    let laps = got["laps"].as_array().unwrap();
    assert_eq!(laps.len(), 3);
    for (g, w) in laps.iter().zip(sim.laps()) {
        assert_eq!(bits(&g["coverage"]), w.coverage.unwrap().to_bits());
        let c = g["coverage"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&c));
    }
    assert_eq!(
        bits(&got["summary"]["mean_coverage"]),
        report.laps.unwrap().mean_coverage.unwrap().to_bits()
    );

    let csv = app
        .post_accept("/v1/analysis/surveillance", &body, "text/csv")
        .await
        .text()
        .await
        .unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "lap,start_time,end_time,time,length,coverage");
    assert_eq!(rows.len(), 4);
    let coverage = rows[3].rsplit(',').next().unwrap().parse::<f64>().unwrap();
    assert_eq!(
        coverage.to_bits(),
        sim.laps()[2].coverage.unwrap().to_bits()
    );
    let svg = app
        .post_accept("/v1/analysis/surveillance", &body, "image/svg+xml")
        .await
        .text()
        .await
        .unwrap();
    for label in [
        "Boundary surveillance: sensor range 0.6 m",
        "worst idleness",
        "coverage of the lap",
    ] {
        assert!(svg.contains(label), "missing {label}");
    }

    // Asked for, each boundary point's idleness along the contour: the
    // core's profile, bit for bit; not asked for, no profile member.
    assert!(got.get("profile").is_none());
    let mut with_profile = body.clone();
    with_profile["profile"] = json!(true);
    let listed: Value = app
        .post("/v1/analysis/surveillance", &with_profile)
        .await
        .json()
        .await
        .unwrap();
    let profile = listed["profile"].as_array().unwrap();
    let core = sim.surveillance_profile().unwrap();
    assert_eq!(profile.len() as u64, watched.boundary_points);
    assert_eq!(profile.len(), core.len());
    for (g, w) in profile.iter().zip(&core) {
        assert_eq!(bits(&g["arc_position"]), w.arc_position.to_bits());
        assert_eq!(bits(&g["x"]), w.point.x.to_bits());
        assert_eq!(bits(&g["y"]), w.point.y.to_bits());
        assert_eq!(bits(&g["worst_idleness"]), w.worst.to_bits());
        assert_eq!(bits(&g["mean_idleness"]), w.mean.to_bits());
    }
    let worst = profile
        .iter()
        .map(|p| p["worst_idleness"].as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(worst.to_bits(), watched.worst_idleness.to_bits());
    assert_eq!(listed["surveillance"], got["surveillance"]);
}

#[tokio::test]
async fn surveillance_bad_inputs_are_named() {
    let app = TestApp::spawn().await;
    let base = json!({"contour": {"type": "circle", "radius": 3}, "samples": 30,
                      "surveillance": {"sensor_range": 0.6}});
    for (body, pointer) in [
        (
            json!({"contour": {"type": "circle", "radius": 3}, "samples": 30}),
            "/surveillance",
        ),
        (
            {
                let mut b = base.clone();
                b["surveillance"]["sensor_range"] = json!(-0.5);
                b
            },
            "/surveillance/sensor_range",
        ),
        (
            {
                let mut b = base.clone();
                b["surveillance"]["sensor_range"] = json!(0);
                b
            },
            "/surveillance/sensor_range",
        ),
        (
            {
                let mut b = base.clone();
                b["surveillance"]["spacing"] = json!(100);
                b
            },
            "/surveillance/spacing",
        ),
        (
            {
                let mut b = base.clone();
                b["end"] = json!({"laps": 0});
                b
            },
            "/end/laps",
        ),
        (
            {
                let mut b = base.clone();
                b["robot"] = json!({"dt": 0});
                b
            },
            "/robot/dt",
        ),
        (
            {
                let mut b = base.clone();
                b["robot"] = json!({"output_interval": 1});
                b
            },
            "/robot/output_interval",
        ),
    ] {
        let (status, p) = problem(app.post("/v1/analysis/surveillance", &body).await).await;
        assert_eq!(status, 422, "{body}: {p:#}");
        assert!(
            pointers(&p).iter().any(|q| q == pointer),
            "{body}: expected {pointer}, got {p:#}"
        );
    }
}

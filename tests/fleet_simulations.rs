//! Fleet simulations against the real service: every robot follows its
//! single-robot plan (its waypoints are `POST /v1/plans`'s for its derived
//! seed or secret and start index, bit for bit), a robot starting on sample
//! 0 is `POST /v1/simulations` of its seed, the stream is the response in
//! time order, the separation keeper keeps what it is asked to, the team
//! watches the boundary together and spreads again when a robot drops
//! out, and bad fleets are refused at the field.

mod common;

use common::{TestApp, pointers, problem};
use patrol_core::ChaosSecret;
use serde_json::{Value, json};

/// A secret for these tests only.
const SECRET: &str = "3f8e1c9a7b5d2e4f6a8c0b1d3e5f7a9c2b4d6e8f0a1c3e5b7d9f1a2c4e6b8d0f";

/// The paper's polygon (Fig. 7) with three robots, one at a given offset (25 m: the others are at 0 and L/3).
fn fleet(chaos: Value) -> Value {
    json!({
        "contour": {"type": "polygon", "vertices": [[0, 0], [10, 0], [12, 6], [6, 10], [-1, 7]]},
        "spacing": 0.5,
        "vicinity": {"diameter": 1.2, "adaptation": "fit"},
        "chaos": chaos,
        "robots": [{"id": "alpha"}, {"id": "bravo"}, {"id": "charlie", "offset": 25.0}],
        "robot": {"output_interval": 1.0},
        "end": {"laps": 1},
    })
}

fn paper_fleet() -> Value {
    fleet(json!({"seed": {"key": "north-fence"}}))
}

fn keyed_fleet() -> Value {
    fleet(json!({"seed": {"secret": SECRET}, "reseed_every": 8}))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The chaos of robot `robot` of a fleet's response: its derived seed, or,
/// keyed, its derived secret.
fn robot_chaos(robot: &Value) -> Value {
    match robot.get("seed") {
        Some(seed) => json!({"seed": seed}),
        None => {
            let fleet_secret = ChaosSecret::from_hex(SECRET).unwrap();
            let id = robot["id"].as_str().unwrap();
            let secret = patrol_core::fleet::robot_secret(&fleet_secret, id);
            json!({"seed": {"secret": hex(secret.expose())}, "reseed_every": 8})
        }
    }
}

async fn post_json(app: &TestApp, path: &str, body: &Value) -> Value {
    let response = app.post(path, body).await;
    let status = response.status();
    let text = response.text().await.unwrap();
    assert_eq!(status, 200, "{path}: {text}");
    serde_json::from_str(&text).unwrap()
}

async fn ndjson(app: &TestApp, path: &str, body: &Value) -> Vec<Value> {
    let response = app.post(path, body).await;
    assert_eq!(response.status(), 200, "{path}");
    let text = response.text().await.unwrap();
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[tokio::test]
async fn every_robot_follows_its_single_robot_plan_on_the_response_and_the_stream() {
    let app = TestApp::spawn().await;
    for request in [paper_fleet(), keyed_fleet()] {
        let fleet = post_json(&app, "/v1/fleet/simulations", &request).await;
        let robots = fleet["robots"].as_array().unwrap();
        assert_eq!(robots.len(), 3);
        let samples = fleet["contour"]["samples"].as_u64().unwrap();
        for robot in robots {
            let start = robot["start_index"].as_u64().unwrap();
            let reached = robot["report"]["waypoints_reached"].as_u64().unwrap();
            assert_eq!(reached, samples, "one lap each");
            // The state at t = 0 is sampled after the first switch check.
            let first = robot["samples"][0]["target_index"].as_u64().unwrap();
            assert!(first == start || first == start + 1, "{first} from {start}");
            assert_eq!(robot["laps"].as_array().unwrap().len(), 1);
            // Its waypoints are its single-robot plan's from its start.
            let mut plan = request.clone();
            let plan_map = plan.as_object_mut().unwrap();
            for member in ["robots", "robot", "end"] {
                plan_map.remove(member);
            }
            plan_map.insert("chaos".into(), robot_chaos(robot));
            plan_map.insert("start_index".into(), json!(start));
            plan_map.insert("count".into(), json!(reached));
            let single = post_json(&app, "/v1/plans", &plan).await;
            assert_eq!(robot["waypoints"], single["waypoints"], "{}", robot["id"]);
        }
        // Robot alpha starts on sample 0: its run is the single-robot
        // simulation of its derived seed or secret, bit for bit.
        let alpha = &robots[0];
        assert_eq!(alpha["start_index"], 0);
        let mut single = request.clone();
        single.as_object_mut().unwrap().remove("robots");
        single["chaos"] = robot_chaos(alpha);
        let alone = post_json(&app, "/v1/simulations", &single).await;
        for member in ["samples", "laps", "summary", "waypoints"] {
            assert_eq!(alpha[member], alone[member], "{member}");
        }
        assert_eq!(alpha["report"], alone["report"]);
        assert_eq!(fleet["contour"], alone["contour"]);
        let closest = &fleet["closest_approach"];
        assert!(closest["distance"].as_f64().unwrap() > 0.0, "{closest}");
        assert_ne!(closest["robots"][0], closest["robots"][1]);
        assert!(fleet.get("separation").is_none());

        // The stream: the same states in time order, then the figures.
        let lines = ndjson(&app, "/v1/fleet/simulations/stream", &request).await;
        let (end, states) = lines.split_last().unwrap();
        assert!(
            states
                .windows(2)
                .all(|w| w[0]["t"].as_f64() <= w[1]["t"].as_f64())
        );
        for (i, robot) in robots.iter().enumerate() {
            let own: Vec<Value> = states
                .iter()
                .filter(|s| s["robot"] == robot["id"])
                .map(|s| {
                    let mut s = s.clone();
                    s.as_object_mut().unwrap().remove("robot");
                    s
                })
                .collect();
            assert_eq!(Value::Array(own), robot["samples"], "{}", robot["id"]);
            assert_eq!(end["robots"][i]["id"], robot["id"]);
            assert_eq!(end["robots"][i]["laps"], robot["laps"]);
            assert_eq!(end["robots"][i]["report"], robot["report"]);
        }
        for member in ["time", "steps", "closest_approach"] {
            assert_eq!(end[member], fleet[member], "{member}");
        }
    }
    let steps = app.metric("patrol_simulation_steps_total").await;
    assert!(steps > 0.0);
}

/// Two robots three samples (2.36 m) apart on a circle, each wandering
/// ±0.75 m across it.
fn close_pair(keep: bool) -> Value {
    json!({
        "contour": {"type": "circle", "radius": 5},
        "samples": 40,
        "vicinity": {"diameter": 1.5},
        "chaos": {"seed": {"key": "close pair"}},
        "robots": [{"id": "a"}, {"id": "b", "offset": 2.356194490192345}],
        "robot": {"output_interval": 10},
        "end": {"laps": 6},
        "min_separation": 1.0,
        "keep_separation": keep,
    })
}

#[tokio::test]
async fn the_keeper_keeps_the_separation_that_the_free_run_breaks() {
    let app = TestApp::spawn().await;
    let free = post_json(&app, "/v1/fleet/simulations", &close_pair(false)).await;
    let separation = &free["separation"];
    assert_eq!(separation["kept"], false);
    let count = separation["violation_count"].as_u64().unwrap();
    assert!(count > 0, "{separation}");
    let violations = separation["violations"].as_array().unwrap();
    assert_eq!(violations.len() as u64, count);
    for v in violations {
        assert_eq!(v["robots"], json!(["a", "b"]));
        assert!(v["closest"].as_f64().unwrap() < 1.0);
        assert!(v["start"].as_f64() <= v["closest_at"].as_f64());
        assert!(v["closest_at"].as_f64() <= v["end"].as_f64());
    }
    let closest = free["closest_approach"]["distance"].as_f64().unwrap();
    let smallest = violations
        .iter()
        .map(|v| v["closest"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(closest, smallest);
    assert_eq!(free["closest_approach"]["robots"], json!(["a", "b"]));

    let kept = post_json(&app, "/v1/fleet/simulations", &close_pair(true)).await;
    let separation = &kept["separation"];
    assert_eq!(separation["kept"], true);
    assert_eq!(separation["violation_count"], 0);
    assert_eq!(separation["violations"], json!([]));
    assert!(kept["closest_approach"]["distance"].as_f64().unwrap() >= 1.0);
    let yielding = separation["yielding"].as_array().unwrap();
    assert_eq!(yielding[0]["robot"], "a");
    let gave_way: f64 = yielding
        .iter()
        .map(|y| y["slowed_time"].as_f64().unwrap() + y["held_time"].as_f64().unwrap())
        .sum();
    assert!(gave_way > 0.0, "{separation}");
    for robot in kept["robots"].as_array().unwrap() {
        assert_eq!(robot["summary"]["laps"], 6);
    }
    // `keep_separation` defaults to true.
    let mut default = close_pair(true);
    default.as_object_mut().unwrap().remove("keep_separation");
    let again = post_json(&app, "/v1/fleet/simulations", &default).await;
    assert_eq!(again, kept);
}

#[tokio::test]
async fn the_team_watches_the_boundary_together() {
    let app = TestApp::spawn().await;
    let team = |ids: &[&str]| {
        let robots: Vec<Value> = ids.iter().map(|id| json!({"id": id})).collect();
        let mut body = paper_fleet();
        body["robots"] = Value::Array(robots);
        body["surveillance"] = json!({"sensor_range": 1.0});
        body
    };
    let one = post_json(&app, "/v1/fleet/simulations", &team(&["alpha"])).await;
    let four = post_json(
        &app,
        "/v1/fleet/simulations",
        &team(&["alpha", "bravo", "charlie", "delta"]),
    )
    .await;
    let (one, four) = (&one["surveillance"], &four["surveillance"]);
    assert!(one["closest_approach"].is_null());
    for s in [one, four] {
        assert_eq!(s["sensor_range"], 1.0);
        assert_eq!(s["watched_fraction"], 1.0);
        let ideal = s["ideal_worst_idleness"].as_f64().unwrap();
        let period = s["ideal_period"].as_f64().unwrap();
        assert!(ideal > 0.0 && ideal < period, "{s}");
        assert!(s["worst_idleness"].as_f64().unwrap() >= ideal, "{s}");
    }
    assert!(
        four["worst_idleness"].as_f64().unwrap() < 0.5 * one["worst_idleness"].as_f64().unwrap()
    );
    assert!(four["mean_idleness"].as_f64().unwrap() < one["mean_idleness"].as_f64().unwrap());
}

#[tokio::test]
async fn bad_fleet_simulations_are_refused_with_the_field_named() {
    let app = TestApp::spawn().await;
    let with = |patch: Value| {
        let mut body = paper_fleet();
        for (k, v) in patch.as_object().unwrap() {
            body[k] = v.clone();
        }
        body
    };
    let cases = [
        (with(json!({"robots": []})), vec!["/robots"]),
        (
            with(json!({"robots": [{"id": "a"}, {"id": "b"}, {"id": "a"}]})),
            vec!["/robots/2/id"],
        ),
        (
            with(json!({"robots": [{"id": "a", "offset": -1}, {"id": "b", "offset": 1000}]})),
            vec!["/robots/0/offset", "/robots/1/offset"],
        ),
        (
            with(json!({"robot": {"initial_pose": {"x": 0, "y": 0, "theta": 0}}})),
            vec!["/robot/initial_pose"],
        ),
        (with(json!({"min_separation": 0})), vec!["/min_separation"]),
        (
            with(json!({"keep_separation": true})),
            vec!["/keep_separation"],
        ),
        (
            with(json!({"robots": [{"id": "a"}, {"id": "b", "offset": 0.3}], "min_separation": 1})),
            vec!["/min_separation"],
        ),
        (
            with(json!({"robot": {"k1": -1}, "end": {"laps": 0}})),
            vec!["/robot/k1", "/end/laps"],
        ),
        (
            with(json!({"surveillance": {"sensor_range": 1.0, "spacing": 1e-9}})),
            vec!["/surveillance/spacing"],
        ),
        (
            with(json!({"dropouts": [
                {"id": "zulu", "at": 10},
                {"id": "bravo", "at": 0},
                {"id": "bravo", "at": 20},
            ]})),
            vec!["/dropouts/0/id", "/dropouts/1/at", "/dropouts/2/id"],
        ),
        (
            with(json!({"dropouts": [
                {"id": "alpha", "at": 10},
                {"id": "bravo", "at": 10},
                {"id": "charlie", "at": 10},
            ]})),
            vec!["/dropouts"],
        ),
        (with(json!({"respread": false})), vec!["/respread"]),
    ];
    for path in ["/v1/fleet/simulations", "/v1/fleet/simulations/stream"] {
        for (body, expected) in &cases {
            let (status, problem) = problem(app.post(path, body).await).await;
            assert_eq!(status, 422, "{problem}");
            assert_eq!(&pointers(&problem), expected, "{path}: {problem}");
        }
    }
    // The team's sensor is no robot's.
    let (_, sensor) = problem(app.post("/v1/fleet/simulations", &cases[8].0).await).await;
    let detail = sensor["errors"][0]["detail"].as_str().unwrap();
    assert!(detail.starts_with("spacing = "), "{detail}");
    // The robots that start too close are named.
    let (_, problem) = problem(app.post("/v1/fleet/simulations", &cases[6].0).await).await;
    assert!(
        problem
            .to_string()
            .contains(r#"robots \"a\" and \"b\" start"#),
        "{problem}"
    );
}

/// Four robots spread evenly on the paper's polygon, watching it; bravo
/// drops out after 60 s.
fn four_with_a_dropout(respread: bool) -> Value {
    let mut body = paper_fleet();
    body["robots"] = json!([{"id": "alpha"}, {"id": "bravo"}, {"id": "charlie"}, {"id": "delta"}]);
    body["surveillance"] = json!({"sensor_range": 1.0});
    body["end"] = json!({"laps": 2});
    body["dropouts"] = json!([{"id": "bravo", "at": 60}]);
    body["respread"] = json!(respread);
    body
}

#[tokio::test]
async fn a_robot_drops_out_and_the_others_spread_again_along_their_own_plans() {
    let app = TestApp::spawn().await;
    let request = four_with_a_dropout(true);
    let fleet = post_json(&app, "/v1/fleet/simulations", &request).await;
    let robots = fleet["robots"].as_array().unwrap();
    let bravo = &robots[1];
    assert_eq!(bravo["dropped_out_at"], 60.0);
    assert_eq!(bravo["report"]["time"], 60.0);
    assert_eq!(
        bravo["samples"].as_array().unwrap().last().unwrap()["t"],
        60.0
    );
    assert!(
        robots
            .iter()
            .filter(|r| r["id"] != "bravo")
            .all(|r| r.get("dropped_out_at").is_none())
    );

    let dropouts = fleet["dropouts"].as_array().unwrap();
    assert_eq!(dropouts.len(), 1, "{dropouts:?}");
    let dropout = &dropouts[0];
    assert_eq!(
        (dropout["robot"].as_str(), dropout["at"].as_f64()),
        (Some("bravo"), Some(60.0))
    );
    let holds = dropout["holds"].as_array().unwrap();
    let holders: Vec<&str> = holds.iter().map(|h| h["robot"].as_str().unwrap()).collect();
    assert_eq!(holders, ["alpha", "charlie", "delta"]);
    let times: Vec<f64> = holds.iter().map(|h| h["time"].as_f64().unwrap()).collect();
    assert!(
        times.contains(&0.0) && times.iter().any(|&t| t > 0.0),
        "{times:?}"
    );
    let settled = dropout["settled_at"].as_f64().unwrap();
    let longest = times.iter().copied().fold(0.0, f64::max);
    assert!((settled - 60.0 - longest).abs() < 1e-6, "{dropout}");

    let phases = fleet["phases"].as_array().unwrap();
    let (before, respreading, after) = (&phases[0], &phases[1], &phases[2]);
    assert_eq!(
        before["robots"],
        json!(["alpha", "bravo", "charlie", "delta"])
    );
    assert_eq!(
        (before["start"].as_f64(), before["end"].as_f64()),
        (Some(0.0), Some(60.0))
    );
    assert_eq!(respreading["respreading"], true);
    assert_eq!(respreading["end"].as_f64(), Some(settled));
    assert_eq!(after["robots"], json!(["alpha", "charlie", "delta"]));
    assert_eq!(after["respreading"], false);
    let spread = |p: &Value, at: &str| p[at].as_f64().unwrap();
    assert!(
        spread(respreading, "spread_at_start") > 1.3,
        "{respreading}"
    );
    assert!(spread(after, "spread_at_start") < spread(respreading, "spread_at_start"));
    for p in [before, respreading, after] {
        let s = &p["surveillance"];
        assert!(s["worst_idleness"].as_f64().unwrap() > 0.0, "{p}");
        assert!(s["ideal_worst_idleness"].as_f64().unwrap() > 0.0, "{p}");
    }
    assert!(phases.windows(2).all(|w| w[0]["end"] == w[1]["start"]));

    // A robot that held still goes on through its own plan, bit for bit.
    let holder = holds
        .iter()
        .find(|h| h["time"].as_f64() > Some(0.0))
        .unwrap();
    let robot = robots.iter().find(|r| r["id"] == holder["robot"]).unwrap();
    let waypoints = robot["waypoints"].as_array().unwrap();
    let mut plan = request.clone();
    for member in [
        "robots",
        "robot",
        "end",
        "surveillance",
        "dropouts",
        "respread",
    ] {
        plan.as_object_mut().unwrap().remove(member);
    }
    plan["chaos"] = robot_chaos(robot);
    plan["start_index"] = robot["start_index"].clone();
    plan["count"] = json!(waypoints.len());
    let alone = post_json(&app, "/v1/plans", &plan).await;
    assert_eq!(&alone["waypoints"], &robot["waypoints"]);

    // The stream ends with the same figures.
    let lines = ndjson(&app, "/v1/fleet/simulations/stream", &request).await;
    let end = lines.last().unwrap();
    for member in ["dropouts", "phases", "time", "steps"] {
        assert_eq!(end[member], fleet[member], "{member}");
    }
    assert_eq!(end["robots"][1]["dropped_out_at"], 60.0);

    // Left as they are, the three keep bravo's gap.
    let left = post_json(&app, "/v1/fleet/simulations", &four_with_a_dropout(false)).await;
    let dropout = &left["dropouts"][0];
    assert_eq!(dropout["holds"], json!([]));
    assert!(dropout["settled_at"].is_null());
    let after_left = &left["phases"][1];
    assert_eq!(after_left["respreading"], false);
    assert!(spread(after_left, "spread_at_start") > 1.3, "{after_left}");
    let worst = |p: &Value| p["surveillance"]["worst_idleness"].as_f64().unwrap();
    assert!(
        worst(after) < worst(after_left),
        "{after} against {after_left}"
    );

    // GeoJSON, on the Earth: each robot's path; bravo's ends where it
    // dropped out.
    let mut placed = request.clone();
    placed["origin"] = json!([21.2257, 45.7466]);
    let response = app
        .post_accept("/v1/fleet/simulations", &placed, "application/geo+json")
        .await;
    assert_eq!(response.status(), 200);
    let collection: Value = serde_json::from_str(&response.text().await.unwrap()).unwrap();
    let features = collection["features"].as_array().unwrap();
    for robot in robots {
        let id = robot["id"].as_str().unwrap();
        let path = features
            .iter()
            .find(|f| f["id"] == format!("robot_path:{id}"))
            .unwrap();
        let samples = robot["samples"].as_array().unwrap();
        assert_eq!(
            path["geometry"]["coordinates"].as_array().unwrap().len(),
            samples.len()
        );
        let times: Vec<&Value> = samples.iter().map(|s| &s["t"]).collect();
        assert_eq!(
            path["properties"]["times"]
                .as_array()
                .unwrap()
                .iter()
                .collect::<Vec<_>>(),
            times
        );
        assert_eq!(
            path["properties"]["dropped_out_at"],
            robot.get("dropped_out_at").cloned().unwrap_or(Value::Null)
        );
        let reached = features
            .iter()
            .filter(|f| f["properties"]["role"] == "waypoint" && f["properties"]["robot"] == id)
            .count();
        assert_eq!(reached, robot["waypoints"].as_array().unwrap().len());
    }

    // Without drop-outs, no phases.
    let plain = post_json(&app, "/v1/fleet/simulations", &paper_fleet()).await;
    assert!(plain.get("phases").is_none() && plain.get("dropouts").is_none());
}

fn detection(tau: f64, trials: u64) -> Value {
    json!({
        "contour": {"type": "circle", "radius": 5},
        "samples": 60,
        "vicinity": {"diameter": 1.5},
        "chaos": {"seed": {"secret": SECRET}, "reseed_every": 8},
        "robots": [{"id": "alpha"}, {"id": "bravo"}, {"id": "charlie"}],
        "end": {"duration": 90},
        "surveillance": {"sensor_range": 0.8},
        "tau": tau,
        "trials": trials,
    })
}

#[tokio::test]
async fn detection_probability_beside_the_sweep() {
    let app = TestApp::spawn().await;
    // A first look gives the sweep's worst idleness.
    let first = post_json(&app, "/v1/fleet/analysis/detection", &detection(30.0, 4)).await;
    let sweep_worst = first["sweep"]["worst_idleness"].as_f64().unwrap();
    let at = post_json(
        &app,
        "/v1/fleet/analysis/detection",
        &detection(sweep_worst, 32),
    )
    .await;
    assert_eq!(
        at["sweep"]["worst_idleness"],
        first["sweep"]["worst_idleness"]
    );
    assert_eq!(at["sweep"]["detected_fraction"], 1.0);
    assert_eq!(at["confidence"], 0.95);
    let chaotic = &at["chaotic"];
    assert_eq!(chaotic["trials"], 32);
    let points = at["boundary_points"].as_u64().unwrap() as usize;
    let profile = chaotic["profile"].as_array().unwrap();
    assert_eq!(profile.len(), points);
    assert_eq!(at["sweep"]["profile"].as_array().unwrap().len(), points);
    let least = profile
        .iter()
        .map(|p| p["probability"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(chaotic["weakest"]["probability"].as_f64().unwrap(), least);
    assert!(least <= chaotic["mean_probability"].as_f64().unwrap());
    for p in profile {
        let (lo, hi) = (
            p["interval"][0].as_f64().unwrap(),
            p["interval"][1].as_f64().unwrap(),
        );
        let q = p["probability"].as_f64().unwrap();
        assert!(lo <= q && q <= hi, "{p}");
    }
    assert!(at["ideal_worst_idleness"].as_f64().unwrap() > 0.0);
    assert!(chaotic["mean_worst_idleness"].as_f64().unwrap() > 0.0);
    // Just below its worst idleness the sweep misses its weakest point.
    let below = post_json(
        &app,
        "/v1/fleet/analysis/detection",
        &detection(sweep_worst - 0.5, 4),
    )
    .await;
    assert!(below["sweep"]["detected_fraction"].as_f64().unwrap() < 1.0);
    // The same request gives the same bits.
    let again = post_json(
        &app,
        "/v1/fleet/analysis/detection",
        &detection(sweep_worst, 32),
    )
    .await;
    assert_eq!(again, at);

    for (patch, pointer) in [
        (json!({"tau": 0}), "/tau"),
        (json!({"trials": 0}), "/trials"),
        (json!({"trials": 5000}), "/trials"),
        (
            json!({"robot": {"output_interval": 1}}),
            "/robot/output_interval",
        ),
        (
            json!({"robots": [{"id": "a"}, {"id": "a"}]}),
            "/robots/1/id",
        ),
    ] {
        let mut body = detection(30.0, 4);
        for (k, v) in patch.as_object().unwrap() {
            body[k] = v.clone();
        }
        let (status, problem) =
            problem(app.post("/v1/fleet/analysis/detection", &body).await).await;
        assert_eq!(status, 422, "{problem}");
        assert_eq!(pointers(&problem), [pointer], "{problem}");
    }
}

#[tokio::test]
async fn fleets_are_drawn_on_request() {
    let app = TestApp::spawn().await;
    let mut body = paper_fleet();
    body["surveillance"] = json!({"sensor_range": 1.0});
    body["min_separation"] = json!(0.5);
    let response = app
        .post_accept("/v1/fleet/simulations", &body, "image/svg+xml")
        .await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "image/svg+xml");
    let svg = response.text().await.unwrap();
    assert!(
        svg.starts_with("<svg") || svg.starts_with("<?xml"),
        "{}",
        &svg[..80]
    );
    for id in ["alpha", "bravo", "charlie"] {
        assert!(svg.contains(&format!("robot {id}")), "{id}");
    }
    assert!(svg.contains("closest approach") && svg.contains("team: worst idleness"));
    let response = app
        .post_accept(
            "/v1/fleet/analysis/detection",
            &detection(30.0, 4),
            "image/svg+xml",
        )
        .await;
    assert_eq!(response.status(), 200);
    let svg = response.text().await.unwrap();
    for text in [
        "weakest point",
        "deterministic sweep",
        "chaotic fleet",
        "95 % interval",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    // Streams and fleet plans stay JSON.
    let response = app
        .post_accept("/v1/fleet/simulations", &body, "text/csv")
        .await;
    assert_eq!(response.status(), 406);
}

//! Fleets against the real service: every robot's waypoints are the
//! single-robot plan of its derived seed (or secret) from its start index,
//! bit for bit, on HTTP, its NDJSON stream, gRPC and the command line; each
//! robot's cursor continues its own plan; every robot exports as GeoJSON
//! and one robot as its single-robot plan's robot-stack formats; bad
//! fleets are refused at the field.

mod common;

use std::io::Write as _;
use std::process::{Command, Stdio};

use common::{Bits, TestApp, json_bits, pointers, problem};
use patrol::grpc::pb;
use patrol::grpc::pb::patrol_planner_client::PatrolPlannerClient;
use patrol_core::ChaosSecret;
use serde_json::{Value, json};
use tonic::Code;

/// A secret for these tests only.
const SECRET: &str = "3f8e1c9a7b5d2e4f6a8c0b1d3e5f7a9c2b4d6e8f0a1c3e5b7d9f1a2c4e6b8d0f";
const KEYS: &str = "1:MDEyMzQ1Njc4OWFiY2RlZjAxMjM0NTY3ODlhYmNkZWY=";
const COUNT: u64 = 120;

/// The paper's polygon (Fig. 7) with five robots, one at a given offset.
fn fleet(chaos: Value) -> Value {
    json!({
        "contour": {"type": "polygon", "vertices": [[0, 0], [10, 0], [12, 6], [6, 10], [-1, 7]]},
        "spacing": 0.5,
        "vicinity": {"diameter": 1.2, "orientation": "tangent"},
        "chaos": chaos,
        "robots": [{"id": "alpha"}, {"id": "bravo"}, {"id": "charlie", "offset": 12.5},
                   {"id": "delta"}, {"id": "echo"}],
        "count": COUNT,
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

/// The single-robot request robot `robot` of `fleet`'s response follows:
/// its derived seed (or, keyed, its derived secret) from its start index.
fn single_request(fleet: &Value, robot: &Value) -> Value {
    let mut body = fleet.clone();
    let body_map = body.as_object_mut().unwrap();
    body_map.remove("robots");
    let id = robot["id"].as_str().unwrap();
    let chaos = match robot.get("seed") {
        Some(seed) => json!({"seed": seed}),
        None => {
            let fleet_secret = ChaosSecret::from_hex(SECRET).unwrap();
            let secret = patrol_core::fleet::robot_secret(&fleet_secret, id);
            json!({"seed": {"secret": hex(secret.expose())}, "reseed_every": 8})
        }
    };
    body_map.insert("chaos".into(), chaos);
    body_map.insert("start_index".into(), robot["start_index"].clone());
    body_map.insert("robot_id".into(), json!(id));
    body
}

async fn post_json(app: &TestApp, path: &str, body: &Value) -> Value {
    let response = app.post(path, body).await;
    assert_eq!(response.status(), 200, "{path}");
    serde_json::from_str(&response.text().await.unwrap()).unwrap()
}

#[tokio::test]
async fn every_robot_is_its_single_robot_plan_on_http_and_its_stream() {
    let app = TestApp::spawn_with(|c| c.cursor_keys = KEYS.parse().unwrap()).await;
    for request in [paper_fleet(), keyed_fleet()] {
        let keyed = request["chaos"]["seed"].get("secret").is_some();
        let fleet = post_json(&app, "/v1/fleet/plans", &request).await;
        let robots = fleet["robots"].as_array().unwrap();
        let ids: Vec<&str> = robots.iter().map(|r| r["id"].as_str().unwrap()).collect();
        assert_eq!(ids, ["alpha", "bravo", "charlie", "delta", "echo"]);
        let perimeter = fleet["contour"]["perimeter"].as_f64().unwrap();
        let samples = fleet["contour"]["samples"].as_u64().unwrap();
        let spacing = perimeter / samples as f64;
        for (i, robot) in robots.iter().enumerate() {
            // Spread L/5 apart, but charlie at 12.5 m: the nearest sample.
            let wanted = if i == 2 {
                12.5
            } else {
                perimeter * i as f64 / 5.0
            };
            let offset = robot["offset"].as_f64().unwrap();
            assert!(
                (offset - wanted).abs() <= spacing / 2.0 + 1e-9,
                "{offset} {wanted}"
            );
            assert_eq!(robot.get("seed").is_none(), keyed);
            let single = post_json(&app, "/v1/plans", &single_request(&request, robot)).await;
            assert_eq!(
                json_bits(&robot["waypoints"]),
                json_bits(&single["waypoints"]),
                "robot {}",
                ids[i]
            );
            assert_eq!(robot["containment"], single["containment"]);
            assert_eq!(robot["next"]["index"], single["next"]["index"]);
            assert_eq!(robot["next"]["state"], single["next"]["state"]);
            // The robot's cursor continues its own plan, for its id only.
            let more = post_json(
                &app,
                "/v1/plans",
                &json!({"cursor": robot["next"]["cursor"], "robot_id": ids[i], "count": 30}),
            )
            .await;
            let mut longer = single_request(&request, robot);
            longer["count"] = json!(COUNT + 30);
            let whole = post_json(&app, "/v1/plans", &longer).await;
            let mut joined = json_bits(&robot["waypoints"]);
            joined.extend(json_bits(&more["waypoints"]));
            assert_eq!(joined, json_bits(&whole["waypoints"]));
            let stolen = app
                .post(
                    "/v1/plans",
                    &json!({"cursor": robot["next"]["cursor"], "robot_id": "mallory", "count": 3}),
                )
                .await;
            assert_eq!(stolen.status(), 403);
        }
        // Robots on one contour do not share an orbit.
        assert_ne!(
            robots[0]["waypoints"][0]["x"],
            robots[1]["waypoints"][0]["x"]
        );

        // The stream: every robot's waypoint n before any robot's n + 1,
        // each robot's lines its plan's waypoints.
        let response = app.post("/v1/fleet/plans/stream", &request).await;
        assert_eq!(response.status(), 200);
        let text = response.text().await.unwrap();
        let lines: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 5 * COUNT as usize);
        for (n, line) in lines.iter().enumerate() {
            assert_eq!(line["robot"], ids[n % 5]);
        }
        for (i, robot) in robots.iter().enumerate() {
            let own: Vec<Value> = lines
                .iter()
                .filter(|l| l["robot"] == ids[i])
                .cloned()
                .collect();
            assert_eq!(
                json_bits(&Value::Array(own)),
                json_bits(&robot["waypoints"])
            );
        }
        // Nothing secret in what was said.
        assert!(!fleet.to_string().contains(SECRET));
        assert!(!text.contains(SECRET));
    }
}

#[tokio::test]
async fn headings_and_geography_follow_each_robot() {
    let app = TestApp::spawn().await;
    let mut request = paper_fleet();
    request["origin"] = json!([2.2945, 48.8584]);
    request["headings"] = json!(true);
    let fleet = post_json(&app, "/v1/fleet/plans", &request).await;
    assert!(fleet["projection"]["origin"].is_array());
    let text = app
        .post("/v1/fleet/plans/stream", &request)
        .await
        .text()
        .await
        .unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    for robot in fleet["robots"].as_array().unwrap() {
        let single = post_json(&app, "/v1/plans", &single_request(&request, robot)).await;
        let own: Vec<&Value> = lines.iter().filter(|l| l["robot"] == robot["id"]).collect();
        for ((w, s), l) in robot["waypoints"]
            .as_array()
            .unwrap()
            .iter()
            .zip(single["waypoints"].as_array().unwrap())
            .zip(own)
        {
            for member in ["lon", "lat", "yaw"] {
                let bits = |v: &Value| v[member].as_f64().unwrap().to_bits();
                assert_eq!(bits(w), bits(s), "{member}");
                assert_eq!(bits(l), bits(s), "{member} on the stream");
            }
        }
    }
}

#[tokio::test]
async fn a_fleet_exports_every_robot_as_geojson_and_one_robot_as_its_single_plan() {
    let app = TestApp::spawn().await;
    for mut request in [paper_fleet(), keyed_fleet()] {
        request["origin"] = json!([21.2257, 45.7466]);
        let fleet = post_json(&app, "/v1/fleet/plans", &request).await;

        // GeoJSON: the contour, then each robot's path and waypoints.
        let response = app
            .post_accept("/v1/fleet/plans", &request, "application/geo+json")
            .await;
        assert_eq!(response.status(), 200);
        assert_eq!(response.headers()["content-type"], "application/geo+json");
        let collection: Value = serde_json::from_str(&response.text().await.unwrap()).unwrap();
        let features = collection["features"].as_array().unwrap();
        assert_eq!(features[0]["id"], "contour");
        assert_eq!(features[1]["id"], "area");
        for robot in fleet["robots"].as_array().unwrap() {
            let id = robot["id"].as_str().unwrap();
            let path = features
                .iter()
                .find(|f| f["id"] == format!("path:{id}"))
                .unwrap();
            assert_eq!(path["properties"]["robot"], id);
            assert_eq!(path["properties"]["first_index"], robot["start_index"]);
            assert_eq!(path["properties"]["next"], robot["next"]);
            let points: Vec<&Value> = features
                .iter()
                .filter(|f| f["properties"]["role"] == "waypoint" && f["properties"]["robot"] == id)
                .collect();
            let waypoints = robot["waypoints"].as_array().unwrap();
            assert_eq!(points.len(), waypoints.len());
            for (point, w) in points.iter().zip(waypoints) {
                assert_eq!(point["properties"]["index"], w["index"]);
                let at = &point["geometry"]["coordinates"];
                assert_eq!((&at[0], &at[1]), (&w["lon"], &w["lat"]), "{id}");
            }
        }

        // One robot in a robot stack's format: its single-robot plan's
        // export, byte for byte (keyed too, whose derived secret the
        // service never hands out).
        let mut one = request.clone();
        one["export"] = json!({"robot": "charlie", "map_id": "yard"});
        let charlie = &fleet["robots"][2];
        let mut single = single_request(&request, charlie);
        single["export"] = json!({"map_id": "yard"});
        for accept in [
            "application/vnd.nav2.path+yaml",
            "application/vnd.nav2.follow-gps-waypoints+json",
            "application/vnd.vda5050.order+json",
            "application/vnd.qgroundcontrol.plan+json",
            "application/x-mcap",
        ] {
            let response = app.post_accept("/v1/fleet/plans", &one, accept).await;
            assert_eq!(response.status(), 200, "{accept}");
            assert_eq!(response.headers()["content-type"], accept);
            let exported = response.bytes().await.unwrap();
            let alone = app.post_accept("/v1/plans", &single, accept).await;
            assert_eq!(alone.status(), 200, "{accept}");
            assert_eq!(exported, alone.bytes().await.unwrap(), "{accept}");
        }
        let order: Value = serde_json::from_slice(
            &app.post_accept(
                "/v1/fleet/plans",
                &one,
                "application/vnd.vda5050.order+json",
            )
            .await
            .bytes()
            .await
            .unwrap(),
        )
        .unwrap();
        assert_eq!(order["serialNumber"], "charlie");
        assert_eq!(order["nodes"][0]["nodePosition"]["mapId"], "yard");
    }

    // A one-robot format needs its robot, named among the fleet's.
    let mut request = paper_fleet();
    request["origin"] = json!([21.2257, 45.7466]);
    let (status, unnamed) = problem(
        app.post_accept(
            "/v1/fleet/plans",
            &request,
            "application/vnd.nav2.path+json",
        )
        .await,
    )
    .await;
    assert_eq!(status, 422);
    assert_eq!(pointers(&unnamed), ["/export/robot"]);
    assert!(unnamed.to_string().contains("geo+json"), "{unnamed}");
    request["export"] = json!({"robot": "zulu"});
    let (status, unknown) = problem(app.post("/v1/fleet/plans", &request).await).await;
    assert_eq!(status, 422);
    assert_eq!(pointers(&unknown), ["/export/robot"]);
    // GeoJSON is WGS 84: a fleet in local metres needs its origin.
    let response = app
        .post_accept("/v1/fleet/plans", &paper_fleet(), "application/geo+json")
        .await;
    assert_eq!(response.status(), 406);
}

fn grpc_fleet(chaos: pb::Chaos) -> pb::PlanFleetRequest {
    let vertex = |x: f64, y: f64| pb::Point { x, y };
    pb::PlanFleetRequest {
        plan: Some(pb::PlanRequest {
            contour: Some(pb::Contour {
                shape: Some(pb::contour::Shape::Polygon(pb::Polygon {
                    vertices: vec![
                        vertex(0.0, 0.0),
                        vertex(10.0, 0.0),
                        vertex(12.0, 6.0),
                        vertex(6.0, 10.0),
                        vertex(-1.0, 7.0),
                    ],
                    ..Default::default()
                })),
            }),
            sampling: Some(pb::plan_request::Sampling::Spacing(0.5)),
            vicinity: Some(pb::Vicinity {
                diameter: Some(1.2),
                orientation: pb::Orientation::Tangent as i32,
                ..Default::default()
            }),
            chaos: Some(chaos),
            extent: Some(pb::plan_request::Extent::Count(COUNT)),
            ..Default::default()
        }),
        robots: ["alpha", "bravo", "charlie", "delta", "echo"]
            .iter()
            .map(|id| pb::FleetRobot {
                id: (*id).to_owned(),
                offset: (*id == "charlie").then_some(12.5),
            })
            .collect(),
    }
}

fn grpc_bits(robot: &pb::RobotPlan) -> Bits {
    robot
        .waypoints
        .iter()
        .map(|w| (w.index, w.x.to_bits(), w.y.to_bits()))
        .collect()
}

#[tokio::test]
async fn grpc_fleets_equal_http_fleets_and_refuse_at_the_field() {
    let app = TestApp::spawn_with(|c| c.cursor_keys = KEYS.parse().unwrap()).await;
    let mut client = PatrolPlannerClient::connect(format!("http://{}", app.grpc_addr))
        .await
        .unwrap();
    let key_seed = pb::Chaos {
        seed: Some(pb::Seed {
            source: Some(pb::seed::Source::Key("north-fence".into())),
        }),
        ..Default::default()
    };
    let keyed = pb::Chaos {
        seed: Some(pb::Seed {
            source: Some(pb::seed::Source::Secret(SECRET.into())),
        }),
        reseed_every: Some(8),
        ..Default::default()
    };
    for (chaos, json) in [(key_seed, paper_fleet()), (keyed, keyed_fleet())] {
        let grpc = client
            .plan_fleet(grpc_fleet(chaos.clone()))
            .await
            .unwrap()
            .into_inner();
        let http = post_json(&app, "/v1/fleet/plans", &json).await;
        assert_eq!(grpc.robots.len(), 5);
        for (g, h) in grpc.robots.iter().zip(http["robots"].as_array().unwrap()) {
            assert_eq!(g.id, h["id"].as_str().unwrap());
            assert_eq!(g.start_index, h["start_index"].as_u64().unwrap());
            assert_eq!(grpc_bits(g), json_bits(&h["waypoints"]));
            assert_eq!(g.seed.is_none(), h.get("seed").is_none());
            assert!(!g.next.as_ref().unwrap().cursor.is_empty());
        }

        // Duplicate ids, at the field.
        let mut twice = grpc_fleet(chaos.clone());
        twice.robots[3].id = "alpha".into();
        let status = client.plan_fleet(twice).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument);
        assert!(
            status.message().contains("/robots/3/id"),
            "{}",
            status.message()
        );
        // A fleet's robots start at their offsets, not from a resume.
        let mut resumed = grpc_fleet(chaos);
        resumed.plan.as_mut().unwrap().resume = Some(pb::Resume {
            from: Some(pb::resume::From::StartIndex(4)),
        });
        let status = client.plan_fleet(resumed).await.unwrap_err();
        assert!(status.message().contains("/resume"), "{}", status.message());
    }
}

#[tokio::test]
async fn bad_fleets_are_refused_with_the_field_named() {
    let app = TestApp::spawn().await;
    let with_robots = |robots: Value| {
        let mut body = paper_fleet();
        body["robots"] = robots;
        body
    };
    let many: Vec<Value> = (0..65).map(|i| json!({"id": format!("r{i}")})).collect();
    let cases = [
        (with_robots(json!([])), vec!["/robots"]),
        (with_robots(Value::Array(many)), vec!["/robots"]),
        (
            with_robots(json!([{"id": "a"}, {"id": "b"}, {"id": "a"}])),
            vec!["/robots/2/id"],
        ),
        (with_robots(json!([{"id": ""}])), vec!["/robots/0/id"]),
        (
            with_robots(json!([{"id": "a", "offset": -1}, {"id": "b", "offset": 1000}])),
            vec!["/robots/0/offset", "/robots/1/offset"],
        ),
    ];
    for path in ["/v1/fleet/plans", "/v1/fleet/plans/stream"] {
        for (body, expected) in &cases {
            let (status, body) = problem(app.post(path, body).await).await;
            assert_eq!(status, 422, "{body}");
            assert_eq!(&pointers(&body), expected, "{path}: {body}");
        }
    }
    let mut unknown = paper_fleet();
    unknown["robots"][0]["speed"] = json!(1.0);
    let (status, body) = problem(app.post("/v1/fleet/plans", &unknown).await).await;
    assert_eq!(status, 422, "{body}");
    assert!(body.to_string().contains("speed"), "{body}");
}

/// `patrol fleet - [--format format]` with `request` on its input: its
/// output.
fn cli_fleet(request: &Value, format: Option<&str>) -> Vec<u8> {
    let mut args = vec!["fleet", "-"];
    if let Some(format) = format {
        args.extend(["--format", format]);
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_patrol"))
        .args(&args)
        .env("PATROL_CURSOR_KEYS", "")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(request.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn the_command_line_gives_the_service_s_fleet() {
    let request = paper_fleet();
    let cli: Value = serde_json::from_slice(&cli_fleet(&request, None)).unwrap();
    let mut placed = request.clone();
    placed["origin"] = json!([21.2257, 45.7466]);
    placed["export"] = json!({"robot": "delta"});
    let geojson = cli_fleet(&placed, Some("geojson"));
    let order = cli_fleet(&placed, Some("vda5050"));
    let runtime = tokio::runtime::Runtime::new().unwrap();
    runtime.block_on(async {
        let app = TestApp::spawn().await;
        let http = post_json(&app, "/v1/fleet/plans", &request).await;
        for (c, h) in cli["robots"]
            .as_array()
            .unwrap()
            .iter()
            .zip(http["robots"].as_array().unwrap())
        {
            assert_eq!(json_bits(&c["waypoints"]), json_bits(&h["waypoints"]));
        }
        // The same features; only the service seals cursors.
        let uncursored = |bytes: &[u8]| {
            let mut collection: Value = serde_json::from_slice(bytes).unwrap();
            for feature in collection["features"].as_array_mut().unwrap() {
                if let Some(next) = feature["properties"].get_mut("next") {
                    next.as_object_mut().unwrap().remove("cursor");
                }
            }
            collection
        };
        let http = app
            .post_accept("/v1/fleet/plans", &placed, "application/geo+json")
            .await;
        let http = uncursored(&http.bytes().await.unwrap());
        assert!(http == uncursored(&geojson), "GeoJSON differs");
        let http = app
            .post_accept(
                "/v1/fleet/plans",
                &placed,
                "application/vnd.vda5050.order+json",
            )
            .await;
        assert!(
            http.bytes().await.unwrap() == order.as_slice(),
            "the order differs"
        );
    });
}

//! The observer attack against the real service: in the paper's mode it
//! locks onto the orbit and forecasts indefinitely (the documented weakness,
//! kept as a check of the analysis itself); in keyed mode no forecast passes
//! the next epoch boundary and none reproduces the patrol.

mod common;

use common::{TestApp, grpc_circle, pointers, problem};
use patrol::grpc::pb;
use patrol::grpc::pb::patrol_planner_client::PatrolPlannerClient;
use serde_json::{Value, json};

const SECRET: &str = "3f8e1c9a7b5d2e4f6a8c0b1d3e5f7a9c2b4d6e8f0a1c3e5b7d9f1a2c4e6b8d0f";

fn request(chaos: Value, observer: Value) -> Value {
    json!({
        "contour": {"type": "circle", "radius": 5},
        "samples": 40,
        "vicinity": {"diameter": 1.6},
        "chaos": chaos,
        "observer": observer,
    })
}

async fn analyse(app: &TestApp, body: &Value) -> Value {
    let r = app.post("/v1/analysis/predictability", body).await;
    let status = r.status();
    let text = r.text().await.unwrap();
    assert_eq!(status, 200, "{text}");
    serde_json::from_str(&text).unwrap()
}

fn cells(report: &Value) -> &Vec<Value> {
    report["cells"].as_array().unwrap()
}

#[tokio::test]
async fn in_the_papers_mode_exact_waypoints_give_the_whole_patrol_away() {
    let app = TestApp::spawn().await;
    for (seed, orientation) in [
        (json!({"x": 0.1, "y": 0.1}), "fixed"),
        (json!({"key": "north-fence/night"}), "tangent"),
    ] {
        let mut body = request(
            json!({"seed": seed}),
            json!({"noise": [0], "observations": [10, 200], "trials": 6, "horizon_cap": 4096}),
        );
        body["vicinity"]["orientation"] = json!(orientation);
        let report = analyse(&app, &body).await;
        assert_eq!(report["mode"], "paper");
        assert!(report.get("reseed_every").is_none());
        for cell in cells(&report) {
            assert_eq!(cell["lock_rate"], 1.0, "{cell}");
            assert_eq!(cell["exact_forecast_rate"], 1.0, "{cell}");
            assert_eq!(cell["phase_found_rate"], 1.0, "{cell}");
            assert_eq!(cell["horizon_waypoints"]["mean"], 4096.0, "{cell}");
            assert!(cell.get("bound").is_none());
        }
    }
}

#[tokio::test]
async fn in_keyed_mode_no_forecast_passes_the_next_epoch_boundary() {
    let app = TestApp::spawn().await;
    for m in [1u64, 16, 256] {
        let report = analyse(
            &app,
            &request(
                json!({"seed": {"secret": SECRET}, "reseed_every": m}),
                json!({
                    "noise": [0, 0.001, 0.01, 0.05],
                    "observations": [10, 200, 2000],
                    "tolerance": 0.001,
                    "trials": 4,
                    "horizon_cap": 4096,
                }),
            ),
        )
        .await;
        assert_eq!(report["mode"], "keyed");
        assert_eq!(report["reseed_every"], m);
        assert_eq!(cells(&report).len(), 12);
        for cell in cells(&report) {
            let bound = cell["bound"].as_u64().unwrap();
            assert!(bound >= 1 && bound <= m, "{cell}");
            assert!(
                cell["horizon_waypoints"]["max"].as_f64().unwrap() <= bound as f64,
                "m = {m}: {cell}"
            );
            assert_eq!(cell["exact_forecast_rate"], 0.0, "m = {m}: {cell}");
        }
    }
}

#[tokio::test]
async fn the_report_is_the_same_on_grpc_and_in_csv_and_svg() {
    let app = TestApp::spawn().await;
    let body = request(
        json!({"seed": {"secret": SECRET}}),
        json!({"noise": [0, 0.01], "observations": [10, 100], "trials": 3}),
    );
    let report = analyse(&app, &body).await;
    let mut client = PatrolPlannerClient::connect(format!("http://{}", app.grpc_addr))
        .await
        .unwrap();
    let grpc = client
        .predictability(pb::PredictabilityRequest {
            contour: Some(grpc_circle()),
            sampling: Some(pb::predictability_request::Sampling::Samples(40)),
            vicinity: Some(pb::Vicinity {
                diameter: Some(1.6),
                ..Default::default()
            }),
            chaos: Some(pb::Chaos {
                seed: Some(pb::Seed {
                    source: Some(pb::seed::Source::Secret(SECRET.into())),
                }),
                ..Default::default()
            }),
            observer: Some(pb::Observer {
                noise: vec![0.0, 0.01],
                observations: vec![10, 100],
                trials: Some(3),
                ..Default::default()
            }),
            robot_speed: None,
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(grpc.mode, "keyed");
    assert_eq!(grpc.reseed_every, Some(16));
    assert_eq!(grpc.mean_step, report["mean_step"].as_f64().unwrap());
    for (g, h) in grpc.cells.iter().zip(cells(&report)) {
        let w = g.horizon_waypoints.as_ref().unwrap();
        assert_eq!(w.mean, h["horizon_waypoints"]["mean"].as_f64().unwrap());
        assert_eq!(w.max, h["horizon_waypoints"]["max"].as_f64().unwrap());
        assert_eq!(g.lock_rate, h["lock_rate"].as_f64().unwrap());
        assert_eq!(g.bound, h["bound"].as_u64());
    }
    let csv = app
        .post_accept("/v1/analysis/predictability", &body, "text/csv")
        .await
        .text()
        .await
        .unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("noise,observations,trials,horizon_mean"));
    assert_eq!(rows.len(), 5);
    assert!(rows[1].starts_with("0,10,3,"), "{}", rows[1]);
    let svg = app
        .post_accept("/v1/analysis/predictability", &body, "image/svg+xml")
        .await
        .text()
        .await
        .unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(svg.contains("keyed plan (m = 16)"));
}

#[tokio::test]
async fn bad_observers_are_refused_at_their_field() {
    let app = TestApp::spawn().await;
    for (observer, pointer) in [
        (json!({"noise": []}), "/observer/noise"),
        (json!({"noise": [-1]}), "/observer/noise"),
        (json!({"observations": [0]}), "/observer/observations"),
        (json!({"tolerance": 0}), "/observer/tolerance"),
        (json!({"trials": 0}), "/observer/trials"),
        (json!({"horizon_cap": 0}), "/observer/horizon_cap"),
        (
            json!({"observations": [100000], "trials": 1000}),
            "/observer",
        ),
    ] {
        let body = request(json!({"seed": {"x": 0.1, "y": 0.1}}), observer.clone());
        let (status, details) = problem(app.post("/v1/analysis/predictability", &body).await).await;
        assert_eq!(status, 422, "{observer}: {details}");
        assert!(
            pointers(&details).iter().any(|p| p.starts_with(pointer)),
            "{observer}: {details}"
        );
    }
    let mut body = request(json!(null), json!({"trials": 1}));
    body["robot_speed"] = json!(0);
    let (status, details) = problem(app.post("/v1/analysis/predictability", &body).await).await;
    assert_eq!(
        (status, pointers(&details)),
        (422, vec!["/robot_speed".to_owned()])
    );
}

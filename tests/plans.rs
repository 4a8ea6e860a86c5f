//! `POST /v1/plans` over a real socket: bit-exact numbers, continuation,
//! every representation, content negotiation, request ids.

mod common;

use common::{TestApp, problem};
use patrol_core::contour::{Contour, Sampling};
use patrol_core::{
    Adaptation, ChaosSpec, HenonParams, Orientation, Plan, Vicinity, Waypoint, paper, seed_from_key,
};
use serde_json::{Value, json};

fn circle_request(count: u64) -> Value {
    json!({
        "contour": {"type": "circle", "center": [0, 0], "radius": 5, "theta0": 0},
        "samples": 40,
        "vicinity": {"diameter": 1.6, "adaptation": "fit", "orientation": "fixed"},
        "chaos": {"a": 1.4, "b": 0.3, "seed": {"x": 0.1, "y": 0.1}},
        "count": count
    })
}

fn circle_plan() -> Plan {
    Plan::new(
        paper::circle().sample(Sampling::Count(40)).unwrap(),
        Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap(),
        paper::chaos(),
    )
}

fn core_waypoints(plan: &Plan, n: usize) -> Vec<Waypoint> {
    plan.waypoints().take(n).map(Result::unwrap).collect()
}

fn assert_same_bits(got: &Value, want: &[Waypoint]) {
    let got = got.as_array().unwrap();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g["index"].as_u64().unwrap(), w.index);
        assert_eq!(
            g["x"].as_f64().unwrap().to_bits(),
            w.x.to_bits(),
            "x of {}",
            w.index
        );
        assert_eq!(
            g["y"].as_f64().unwrap().to_bits(),
            w.y.to_bits(),
            "y of {}",
            w.index
        );
        assert_eq!(
            g.as_object().unwrap().len(),
            3,
            "waypoints are {{index, x, y}}"
        );
    }
}

#[tokio::test]
async fn json_plan_is_the_core_output_bit_for_bit() {
    let app = TestApp::spawn().await;
    let response = app.post("/v1/plans", &circle_request(400)).await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/json");
    // Parse the text ourselves: every number must read back to the core's bits.
    let body: Value = serde_json::from_str(&response.text().await.unwrap()).unwrap();
    let plan = circle_plan();
    let want = core_waypoints(&plan, 400);
    assert_same_bits(&body["waypoints"], &want);

    let samples = plan.contour().samples();
    let points = body["contour"]["points"].as_array().unwrap();
    assert_eq!(body["contour"]["samples"], 40);
    assert_eq!(points.len(), 40);
    for (p, s) in points.iter().zip(samples) {
        assert_eq!(p[0].as_f64().unwrap().to_bits(), s.point.x.to_bits());
        assert_eq!(p[1].as_f64().unwrap().to_bits(), s.point.y.to_bits());
    }
    assert_eq!(
        body["contour"]["perimeter"].as_f64().unwrap(),
        plan.contour().perimeter()
    );

    let c = &body["containment"];
    assert_eq!(c["waypoints"], 400);
    let max_offset = c["max_offset_from_sample"].as_f64().unwrap();
    assert!(max_offset <= 0.8 && max_offset > 0.4, "{max_offset}");
    assert!(c["max_distance_to_curve"].as_f64().unwrap() <= max_offset);

    let mut planner = plan.waypoints();
    planner.by_ref().take(400).for_each(drop);
    let next = planner.state();
    assert_eq!(body["next"]["index"], 400);
    assert_eq!(
        body["next"]["state"]["x"].as_f64().unwrap().to_bits(),
        next.henon.x.to_bits()
    );
    assert_eq!(
        body["next"]["state"]["y"].as_f64().unwrap().to_bits(),
        next.henon.y.to_bits()
    );
}

#[tokio::test]
async fn resume_continues_bit_identically() {
    let app = TestApp::spawn().await;
    let first: Value = app
        .post("/v1/plans", &circle_request(150))
        .await
        .json()
        .await
        .unwrap();
    let mut request = circle_request(250);
    request["resume"] = first["next"].clone();
    let second: Value = app.post("/v1/plans", &request).await.json().await.unwrap();
    let mut joined = first["waypoints"].as_array().unwrap().clone();
    joined.extend(second["waypoints"].as_array().unwrap().iter().cloned());
    assert_same_bits(&Value::Array(joined), &core_waypoints(&circle_plan(), 400));
    assert_eq!(second["next"]["index"], 400);
}

#[tokio::test]
async fn start_index_and_laps() {
    let app = TestApp::spawn().await;
    let mut request = circle_request(0);
    request.as_object_mut().unwrap().remove("count");
    request["laps"] = json!(2);
    request["start_index"] = json!(1000);
    let body: Value = app.post("/v1/plans", &request).await.json().await.unwrap();
    let plan = circle_plan();
    let want: Vec<Waypoint> = plan
        .waypoints_from(plan.state_at(1000).unwrap())
        .take(80)
        .map(Result::unwrap)
        .collect();
    assert_eq!(want[0].index, 1000);
    assert_same_bits(&body["waypoints"], &want);
}

#[tokio::test]
async fn key_seeds_polygons_and_defaults() {
    let app = TestApp::spawn().await;
    let request = json!({
        "contour": {"type": "polygon", "vertices": [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]]},
        "spacing": 0.5,
        "vicinity": {"diameter": 1.6, "orientation": "tangent"},
        "chaos": {"seed": {"key": "north-fence/night"}},
        "count": 300
    });
    let body: Value = app.post("/v1/plans", &request).await.json().await.unwrap();
    let plan = Plan::new(
        paper::polygon().sample(Sampling::Spacing(0.5)).unwrap(),
        Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Tangent).unwrap(),
        ChaosSpec::new(
            HenonParams::CLASSICAL,
            seed_from_key("north-fence/night").unwrap(),
        )
        .unwrap(),
    );
    assert_same_bits(&body["waypoints"], &core_waypoints(&plan, 300));

    // Everything defaulted: no vicinity (adaptation none), classical map,
    // seed (0.1, 0.1). W_0 = C[0] + H(0.1, 0.1) = (5 + 1.086, 0.03).
    let minimal = json!({"contour": {"type": "circle", "radius": 5}, "samples": 40, "count": 1});
    let body: Value = app.post("/v1/plans", &minimal).await.json().await.unwrap();
    assert_eq!(
        body["waypoints"][0],
        json!({"index": 0, "x": 6.086, "y": 0.03})
    );
}

#[tokio::test]
async fn splines_plan_like_the_core() {
    let app = TestApp::spawn().await;
    let request = json!({
        "contour": {"type": "spline", "points": [[1, 1], [2, 1], [5, 2], [3, 5], [1, 5], [2, 3]],
                     "boundary": "natural", "parametrization": "centripetal", "spacing": "parameter"},
        "samples": 220,
        "vicinity": {"diameter": 0.6, "adaptation": "paper"},
        "count": 440
    });
    let response = app.post("/v1/plans", &request).await;
    assert_eq!(response.status(), 200);
    let body: Value = response.json().await.unwrap();
    use patrol_core::contour::{Boundary, Parametrization, Spline, SplineSpacing};
    let spline = Spline::new(
        paper::SPLINE_POINTS.to_vec(),
        Boundary::Natural,
        Parametrization::Centripetal,
        SplineSpacing::Parameter,
    )
    .unwrap();
    let plan = Plan::new(
        Contour::Spline(spline)
            .sample(Sampling::Count(220))
            .unwrap(),
        Vicinity::new(Adaptation::Paper { diameter: 0.6 }, Orientation::Fixed).unwrap(),
        paper::chaos(),
    );
    assert_same_bits(&body["waypoints"], &core_waypoints(&plan, 440));
}

#[tokio::test]
async fn geojson_is_a_feature_collection_on_the_earth() {
    let app = TestApp::spawn().await;
    let origin = [21.2265, 45.747];
    let mut request = circle_request(50);
    request["origin"] = json!(origin);
    let response = app
        .post_accept("/v1/plans", &request, "application/geo+json")
        .await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/geo+json");
    let body: Value = response.json().await.unwrap();
    assert_eq!(body["type"], "FeatureCollection");
    let features = body["features"].as_array().unwrap();
    assert_eq!(features.len(), 3 + 50, "contour, area, path, waypoints");
    let role = |f: &Value| f["properties"]["role"].as_str().unwrap().to_owned();
    let contour = &features[0];
    assert_eq!(role(contour), "contour");
    assert_eq!(contour["geometry"]["type"], "LineString");
    let ring = contour["geometry"]["coordinates"].as_array().unwrap();
    assert_eq!(ring.len(), 41, "closed ring: the first sample repeated");
    assert_eq!(ring[0], ring[40]);
    assert_eq!(contour["properties"]["vicinity_diameter"], 1.6);
    assert_eq!(role(&features[1]), "area");
    assert_eq!(features[1]["geometry"]["type"], "Polygon");
    let path = &features[2];
    assert_eq!(role(path), "path");
    assert_eq!(path["geometry"]["type"], "LineString");
    assert_eq!(
        path["geometry"]["coordinates"].as_array().unwrap().len(),
        50
    );
    assert_eq!(path["properties"]["next"]["index"], 50);
    let frame = patrol::geo::LocalFrame::new(origin);
    let want = core_waypoints(&circle_plan(), 50);
    for (feature, w) in features[3..].iter().zip(&want) {
        assert_eq!(feature["geometry"]["type"], "Point");
        assert_eq!(feature["properties"]["index"], w.index);
        let [lon, lat] = frame.to_geographic([w.x, w.y]);
        let c = &feature["geometry"]["coordinates"];
        assert_eq!(c[0].as_f64().unwrap().to_bits(), lon.to_bits());
        assert_eq!(c[1].as_f64().unwrap().to_bits(), lat.to_bits());
    }
}

#[tokio::test]
async fn geojson_of_a_plan_in_local_metres_needs_an_origin() {
    let app = TestApp::spawn().await;
    let response = app
        .post_accept("/v1/plans", &circle_request(50), "application/geo+json")
        .await;
    assert_eq!(response.status(), 406);
    let body: Value = response.json().await.unwrap();
    let detail = body["detail"].as_str().unwrap();
    assert!(detail.contains("origin"), "{detail}");
}

#[tokio::test]
async fn csv_rows_read_back_to_the_same_numbers() {
    let app = TestApp::spawn().await;
    let response = app
        .post_accept("/v1/plans", &circle_request(120), "text/csv")
        .await;
    assert_eq!(response.status(), 200);
    assert!(
        response.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let text = response.text().await.unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("index,x,y"));
    let want = core_waypoints(&circle_plan(), 120);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 120);
    for (row, w) in rows.iter().zip(&want) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[0].parse::<u64>().unwrap(), w.index);
        assert_eq!(f[1].parse::<f64>().unwrap().to_bits(), w.x.to_bits());
        assert_eq!(f[2].parse::<f64>().unwrap().to_bits(), w.y.to_bits());
    }
}

#[tokio::test]
async fn svg_is_a_readable_plot() {
    let app = TestApp::spawn().await;
    let response = app
        .post_accept("/v1/plans", &circle_request(200), "image/svg+xml")
        .await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "image/svg+xml");
    let svg = response.text().await.unwrap();
    assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(svg.trim_end().ends_with("</svg>"));
    for label in [
        "x (m)",
        "y (m)",
        "vicinity (d = 1.6 m)",
        "contour C",
        "waypoints",
        "Patrol plan: 200 waypoints",
    ] {
        assert!(svg.contains(label), "missing {label}");
    }
    // Tick labels of the axes: the circle spans −5.8 to 5.8.
    assert!(svg.contains(">-5</text>") && svg.contains(">5</text>"));
}

#[tokio::test]
async fn accept_negotiation_and_406() {
    let app = TestApp::spawn().await;
    let r = app
        .post_accept(
            "/v1/plans",
            &circle_request(3),
            "text/html, text/csv;q=0.5, image/svg+xml;q=0.9",
        )
        .await;
    assert_eq!(r.headers()["content-type"], "image/svg+xml");
    let r = app
        .post_accept("/v1/plans", &circle_request(3), "*/*")
        .await;
    assert_eq!(r.headers()["content-type"], "application/json");
    let r = app
        .post_accept("/v1/plans", &circle_request(3), "text/html")
        .await;
    let (status, body) = problem(r).await;
    assert_eq!(status, 406);
    assert!(body["detail"].as_str().unwrap().contains("image/svg+xml"));
}

#[tokio::test]
async fn request_ids_are_echoed_or_generated() {
    let app = TestApp::spawn().await;
    let r = app
        .client
        .post(app.url("/v1/plans"))
        .header("x-request-id", "robot-7-req-42")
        .json(&circle_request(1))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["x-request-id"], "robot-7-req-42");
    let r = app.post("/v1/plans", &circle_request(1)).await;
    let generated = r.headers()["x-request-id"].to_str().unwrap().to_owned();
    assert_eq!(generated.len(), 36, "a UUID: {generated}");
    // An id unfit for logs is replaced.
    for unfit in [
        "x".repeat(200),
        "two words".to_owned(),
        "quote\"".to_owned(),
    ] {
        let r = app
            .client
            .post(app.url("/v1/plans"))
            .header("x-request-id", unfit.as_str())
            .json(&circle_request(1))
            .send()
            .await
            .unwrap();
        let id = r.headers()["x-request-id"].to_str().unwrap();
        assert_eq!(id.len(), 36, "{unfit:?} became {id}");
    }
    // Errors carry one too.
    let r = app.post_raw("/v1/plans", "text/plain", b"x".to_vec()).await;
    assert!(r.headers().contains_key("x-request-id"));
}

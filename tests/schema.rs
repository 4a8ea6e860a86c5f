//! The OpenAPI document and the validation agree, over a real socket: a
//! member given twice and an object given as an array are refused on every
//! route, integers may be written with a zero fraction, points are exactly
//! `[x, y]`, messages speak JSON, and the document states what the
//! validation checks. (`.ci/schemathesis` fuzzes the same agreement.)

mod common;

use common::{TestApp, pointers, problem};
use patrol::Config;
use serde_json::{Value, json};

/// Every POST route with a valid body for it, written as text so that a
/// member can be given twice.
fn routes() -> Vec<(&'static str, Value)> {
    let contour = json!({"type": "circle", "radius": 2});
    vec![
        (
            "/v1/plans",
            json!({"contour": contour, "samples": 12, "count": 5}),
        ),
        (
            "/v1/plans/stream",
            json!({"contour": contour, "samples": 12, "count": 5}),
        ),
        (
            "/v1/simulations",
            json!({"contour": contour, "samples": 12, "end": {"waypoints": 2}}),
        ),
        (
            "/v1/simulations/stream",
            json!({"contour": contour, "samples": 12, "end": {"waypoints": 2}}),
        ),
        (
            "/v1/analysis/lyapunov",
            json!({"iterations": 100, "checkpoints": 1}),
        ),
        (
            "/v1/analysis/bifurcation",
            json!({"columns": 2, "transient": 10, "points": 2}),
        ),
        (
            "/v1/analysis/vicinity",
            json!({"contour": contour, "samples": 12, "diameter_min": 0.2, "diameter_max": 0.4,
                   "steps": 2, "laps": 1}),
        ),
        (
            "/v1/analysis/surveillance",
            json!({"contour": contour, "samples": 12, "end": {"laps": 1},
                   "surveillance": {"sensor_range": 0.5}}),
        ),
        (
            "/v1/analysis/predictability",
            json!({"contour": contour, "samples": 12,
                   "observer": {"noise": [0], "observations": [10], "trials": 1, "horizon_cap": 10}}),
        ),
    ]
}

/// `body` as text with its first member given a second time, `value`.
fn with_duplicate(body: &Value, value: &str) -> (String, String) {
    let (first, _) = body.as_object().unwrap().iter().next().unwrap();
    let text = body.to_string();
    let inner = &text[1..text.len() - 1];
    (
        format!("{{{inner},\"{first}\":{value}}}"),
        format!("/{first}"),
    )
}

#[tokio::test]
async fn every_route_refuses_a_member_given_twice_naming_it() {
    let app = TestApp::spawn().await;
    for (path, body) in routes() {
        let r = app.post(path, &body).await;
        assert_eq!(r.status(), 200, "{path}: the valid body");
        let (text, pointer) = with_duplicate(&body, "null");
        let r = app
            .post_raw(path, "application/json", text.clone().into_bytes())
            .await;
        let (status, p) = problem(r).await;
        assert_eq!(
            (status, pointers(&p)),
            (422, vec![pointer]),
            "{path}: {text}"
        );
        assert!(
            p["detail"].as_str().unwrap().contains("duplicate member"),
            "{path}: {p}"
        );
        // A member of a nested object too.
        let text = body.to_string();
        let nested = text.replacen(
            r#""type":"circle""#,
            r#""type":"circle","type":"circle""#,
            1,
        );
        if nested != text {
            let r = app
                .post_raw(path, "application/json", nested.into_bytes())
                .await;
            let (status, p) = problem(r).await;
            assert_eq!(
                (status, pointers(&p)),
                (422, vec!["/contour/type".to_owned()]),
                "{path}"
            );
        }
    }
}

#[tokio::test]
async fn every_route_refuses_objects_given_as_arrays() {
    let app = TestApp::spawn().await;
    for (path, body) in routes() {
        // The whole body as its members' values in order.
        let positional: Vec<Value> = body.as_object().unwrap().values().cloned().collect();
        let (status, p) = problem(app.post(path, &Value::Array(positional)).await).await;
        assert_eq!((status, pointers(&p)), (422, vec![String::new()]), "{path}");
        let detail = p["errors"][0]["detail"].as_str().unwrap();
        assert!(
            detail.starts_with("expected an object with the members"),
            "{path}: {detail}"
        );
    }
    // A member that is an object, given as an array.
    let r = app
        .post(
            "/v1/plans",
            &json!({"contour": {"type": "circle", "radius": 2}, "samples": 12, "count": 5,
                    "chaos": [1.4, 0.3, {"x": 0.1, "y": 0.1}]}),
        )
        .await;
    let (status, p) = problem(r).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/chaos".to_owned()]));
    assert_eq!(
        p["errors"][0]["detail"],
        "expected an object with the members `a`, `b`, `seed`, `reseed_every`, got an array of 3 items"
    );
}

#[tokio::test]
async fn integers_may_have_a_zero_fraction_and_points_have_two_coordinates() {
    let app = TestApp::spawn().await;
    let body = json!({"contour": {"type": "circle", "radius": 2}, "samples": 12.0, "count": 5e0});
    let r = app.post("/v1/plans", &body).await;
    assert_eq!(r.status(), 200);
    let plan: Value = r.json().await.unwrap();
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 5);
    assert_eq!(plan["contour"]["samples"], 12);

    for (body, pointer, detail) in [
        (
            json!({"contour": {"type": "circle", "radius": 2}, "samples": 12.5, "count": 5}),
            "/samples",
            "expected a non-negative integer below 2^64, got 12.5",
        ),
        (
            json!({"contour": {"type": "circle", "radius": 2, "center": [0, 0, 1]}, "samples": 12, "count": 5}),
            "/contour/center",
            "a point is [x, y]: expected an array of 2 numbers, got an array of 3 items",
        ),
        (
            json!({"contour": {"type": "polygon", "vertices": [[0, 0], [1]]}, "samples": 12, "count": 5}),
            "/contour/vertices/1",
            "a point is [x, y]: expected an array of 2 numbers, got an array of 1 item",
        ),
    ] {
        let (status, p) = problem(app.post("/v1/plans", &body).await).await;
        assert_eq!(
            (status, pointers(&p)),
            (422, vec![pointer.to_owned()]),
            "{body}"
        );
        assert_eq!(p["errors"][0]["detail"], detail, "{body}");
    }
}

#[tokio::test]
async fn unknown_members_and_invalid_values_are_reported_together_in_json_terms() {
    let app = TestApp::spawn().await;
    let body = json!({
        "contour": {"type": "circle", "radius": "2"},
        "samples": "12",
        "count": -1,
        "colour": "red",
        "vicinity": {"diameter": true, "size": 1},
        "chaos": {"a": "x"},
    });
    let (status, p) = problem(app.post("/v1/plans", &body).await).await;
    assert_eq!(status, 422);
    assert_eq!(
        pointers(&p),
        [
            "/chaos/a",
            "/colour",
            "/contour/radius",
            "/count",
            "/samples",
            "/vicinity/diameter",
            "/vicinity/size"
        ]
    );
    let text = p.to_string();
    for rust in ["u64", "f64", "u32", "struct ", "usize", "invalid type"] {
        assert!(!text.contains(rust), "{rust} in {text}");
    }
    // Null for an optional member is the member left out; a contour member
    // of another type is refused even as null.
    let body = json!({"contour": {"type": "circle", "radius": 2, "center": null, "vertices": null},
                      "samples": 12, "count": 5, "chaos": null});
    let (status, p) = problem(app.post("/v1/plans", &body).await).await;
    assert_eq!(
        (status, pointers(&p)),
        (422, vec!["/contour/vertices".to_owned()])
    );
    let body = json!({"contour": {"type": "circle", "radius": 2, "center": null},
                      "samples": 12, "count": 5, "laps": null, "chaos": null});
    assert_eq!(app.post("/v1/plans", &body).await.status(), 200);
}

/// The first `allOf` item of a refined schema: its members.
fn members<'a>(schemas: &'a Value, name: &str) -> &'a Value {
    let schema = &schemas[name];
    let object = schema.get("allOf").map_or(schema, |all| &all[0]);
    &object["properties"]
}

#[tokio::test]
async fn the_document_states_ranges_points_and_exclusive_members() {
    let app = TestApp::spawn().await;
    let doc = app.openapi().await;
    let schemas = &doc["components"]["schemas"];
    let c = Config::default();

    let plan = members(schemas, "PlanRequest");
    assert_eq!(plan["samples"]["minimum"], 2);
    assert_eq!(plan["samples"]["maximum"], c.max_samples);
    assert_eq!(plan["count"]["minimum"], 1);
    assert_eq!(plan["count"]["maximum"], c.max_count);
    assert_eq!(plan["spacing"]["exclusiveMinimum"], 0);
    // count and laps, samples and spacing, resume and start_index.
    let constraints = schemas["PlanRequest"]["allOf"].to_string();
    for member in [
        "count",
        "laps",
        "samples",
        "spacing",
        "resume",
        "start_index",
    ] {
        assert!(constraints.contains(&format!("\"{member}\"")), "{member}");
    }

    // Each contour is one of its local form (metres) and its WGS 84 form.
    let circle = &schemas["CircleWire"]["oneOf"];
    let (local, wgs84) = (&circle[0], &circle[1]);
    let center = &local["properties"]["center"];
    assert_eq!(
        (center["minItems"].clone(), center["maxItems"].clone()),
        (json!(2), json!(2))
    );
    assert_eq!(center["type"], json!(["array", "null"]));
    assert_eq!(wgs84["properties"]["crs"]["enum"], json!(["wgs84"]));
    let lat = &wgs84["properties"]["center"]["prefixItems"][1];
    let limit = patrol::geo::frame::MAX_LATITUDE;
    assert_eq!(
        (lat["minimum"].as_f64(), lat["maximum"].as_f64()),
        (Some(-limit), Some(limit))
    );
    assert!(
        wgs84["required"]
            .as_array()
            .unwrap()
            .contains(&json!("crs"))
    );
    let vertices = &schemas["PolygonWire"]["oneOf"][0]["properties"]["vertices"];
    assert_eq!(vertices["items"]["maxItems"], 2);
    assert_eq!(vertices["maxItems"], c.max_points);
    for variant in [local, wgs84] {
        assert_eq!(variant["additionalProperties"], false);
    }
    // Circle, polygon, spline and a GeoJSON geometry.
    assert_eq!(schemas["ContourWire"]["oneOf"].as_array().unwrap().len(), 4);
    // A finite plan needs a length; a stream does not.
    let body = schemas["PlanBody"].to_string();
    assert!(body.contains("\"required\":[\"count\"]"), "{body}");
    assert!(
        !schemas["PlanRequest"]
            .to_string()
            .contains("\"required\":[\"count\"]")
    );
}

#[tokio::test]
async fn the_document_served_states_the_service_own_limits() {
    let app = TestApp::spawn_with(|c| {
        c.max_count = 500;
        c.max_steps = 20_000;
    })
    .await;
    let doc = app.openapi().await;
    let schemas = &doc["components"]["schemas"];
    assert_eq!(members(schemas, "PlanRequest")["count"]["maximum"], 500);
    assert_eq!(members(schemas, "EndWire")["waypoints"]["maximum"], 20_000);
    let body = json!({"contour": {"type": "circle", "radius": 2}, "samples": 12, "count": 501});
    let (status, p) = problem(app.post("/v1/plans", &body).await).await;
    assert_eq!((status, pointers(&p)), (422, vec!["/count".to_owned()]));
}

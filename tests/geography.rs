//! Contours on the Earth: the local tangent plane against an independent
//! geodesic library, geographic plans against the same plan in metres, the
//! conformant GeoJSON, and the refusals of what one plane cannot carry.

mod common;

use common::{TestApp, pointers, problem};
use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use patrol::geo::LocalFrame;
use patrol::geo::frame::MAX_EXTENT;
use serde_json::{Value, json};

/// Origins on every continent, a high latitude and near the antimeridian.
const ORIGINS: [[f64; 2]; 6] = [
    [2.2945, 48.8584],
    [-122.4194, 37.7749],
    [151.2093, -33.8688],
    [18.4241, -33.9249],
    [-21.94, 64.15],
    [179.5, -16.5],
];

#[test]
fn a_round_trip_at_10_km_lands_within_a_millimetre_by_the_geodesic_library() {
    let g = Geodesic::wgs84();
    for [lon0, lat0] in ORIGINS {
        let frame = LocalFrame::new([lon0, lat0]);
        for k in 0..24 {
            let azimuth = f64::from(k) * 15.0;
            let (lat, lon): (f64, f64) = g.direct(lat0, lon0, azimuth, 10_000.0);
            let local = frame.to_local([lon, lat]);
            let [lon_back, lat_back] = frame.to_geographic(local);
            let miss: f64 = g.inverse(lat, lon, lat_back, lon_back);
            assert!(miss < 1e-3, "{lon0},{lat0} az {azimuth}: {miss} m");
            // The plane's bearing is the geodesic's, and its distance falls
            // short by no more than the scale error says.
            let bearing = local[0].atan2(local[1]).to_degrees().rem_euclid(360.0);
            let turn = (bearing - azimuth + 540.0).rem_euclid(360.0) - 180.0;
            assert!(
                turn.abs() < 1e-4,
                "{lon0},{lat0} az {azimuth}: bearing {bearing}"
            );
            let planar = local[0].hypot(local[1]);
            assert!(planar <= 10_000.0 + 1e-6, "{planar}");
            assert!(
                10_000.0 - planar <= 10_000.0 * frame.scale_error(local) + 1e-6,
                "{lon0},{lat0}: {planar} m against a scale error of {}",
                frame.scale_error(local)
            );
        }
    }
}

#[test]
fn short_lengths_in_the_plane_match_geodesics_to_the_stated_scale_error() {
    let g = Geodesic::wgs84();
    for [lon0, lat0] in ORIGINS {
        let frame = LocalFrame::new([lon0, lat0]);
        // 100 m legs at the edge of the plane, in every direction.
        for k in 0..16 {
            let a = f64::from(k) * std::f64::consts::TAU / 16.0;
            let p = [0.9 * MAX_EXTENT * a.cos(), 0.9 * MAX_EXTENT * a.sin()];
            let q = [
                p[0] + 100.0 * (a + 1.0).cos(),
                p[1] + 100.0 * (a + 1.0).sin(),
            ];
            let [lon_p, lat_p] = frame.to_geographic(p);
            let [lon_q, lat_q] = frame.to_geographic(q);
            let ground: f64 = g.inverse(lat_p, lon_p, lat_q, lon_q);
            let planar = (q[0] - p[0]).hypot(q[1] - p[1]);
            let bound = ground * frame.scale_error(p).max(frame.scale_error(q)) * 1.01 + 1e-7;
            assert!(planar <= ground + 1e-7, "{planar} > {ground}");
            assert!(ground - planar <= bound, "{ground} - {planar} > {bound}");
        }
    }
}

/// A quadrilateral of about 1 km around `origin`, its vertices placed by
/// the geodesic library: `[lon, lat]` and the same vertices in metres east
/// and north (azimuthal equidistant, which agrees with the tangent plane to
/// 30 µm at this size).
fn quadrilateral(origin: [f64; 2]) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let g = Geodesic::wgs84();
    let corners = [
        (30.0, 700.0),
        (120.0, 500.0),
        (200.0, 650.0),
        (290.0, 600.0),
    ];
    let mut lon_lat = Vec::new();
    let mut metres = Vec::new();
    for (azimuth, distance) in corners {
        let (lat, lon): (f64, f64) = g.direct(origin[1], origin[0], azimuth, distance);
        lon_lat.push([lon, lat]);
        let a = f64::to_radians(azimuth);
        metres.push([distance * a.sin(), distance * a.cos()]);
    }
    (lon_lat, metres)
}

async fn plan(app: &TestApp, body: &Value) -> Value {
    let response = app.post("/v1/plans", body).await;
    assert_eq!(response.status(), 200);
    response.json().await.unwrap()
}

#[tokio::test]
async fn a_plan_in_lon_lat_is_the_plan_in_metres_about_the_same_origin_to_a_millimetre() {
    let app = TestApp::spawn().await;
    for origin in ORIGINS {
        let (lon_lat, metres) = quadrilateral(origin);
        let common =
            json!({"samples": 48, "vicinity": {"diameter": 6}, "count": 480, "origin": origin});
        let mut geographic = common.clone();
        geographic["contour"] = json!({"type": "polygon", "crs": "wgs84", "vertices": lon_lat});
        let mut local = common;
        local["contour"] = json!({"type": "polygon", "vertices": metres});
        let (a, b) = (plan(&app, &geographic).await, plan(&app, &local).await);
        let (wa, wb) = (
            a["waypoints"].as_array().unwrap(),
            b["waypoints"].as_array().unwrap(),
        );
        assert_eq!(wa.len(), 480);
        let g = Geodesic::wgs84();
        for (p, q) in wa.iter().zip(wb) {
            let dx = p["x"].as_f64().unwrap() - q["x"].as_f64().unwrap();
            let dy = p["y"].as_f64().unwrap() - q["y"].as_f64().unwrap();
            assert!(dx.hypot(dy) < 1e-3, "{origin:?}: {p} against {q}");
            // Both carry the same place on the Earth.
            let ground: f64 = g.inverse(
                p["lat"].as_f64().unwrap(),
                p["lon"].as_f64().unwrap(),
                q["lat"].as_f64().unwrap(),
                q["lon"].as_f64().unwrap(),
            );
            assert!(ground < 1e-3, "{ground} m");
        }
        let projection = &a["projection"];
        assert_eq!(projection["origin"], json!(origin));
        let error = projection["max_length_error"].as_f64().unwrap();
        assert!(
            error > 0.0 && error < 1e-4,
            "{error} m over a 4 km lap, 700 m out"
        );
    }
}

#[tokio::test]
async fn geojson_contours_features_and_the_default_origin() {
    let app = TestApp::spawn().await;
    let (lon_lat, _) = quadrilateral([-0.1276, 51.5072]);
    let mut ring = lon_lat.clone();
    ring.push(lon_lat[0]);
    let polygon = json!({"type": "Polygon", "coordinates": [ring]});
    let as_polygon = json!({"contour": {"type": "polygon", "crs": "wgs84", "vertices": lon_lat}, "samples": 32, "vicinity": {"diameter": 4}, "count": 64});
    let reference = plan(&app, &as_polygon).await;
    for geojson in [
        polygon.clone(),
        json!({"type": "LineString", "coordinates": ring}),
        json!({"type": "Feature", "properties": {"name": "depot"}, "geometry": polygon}),
    ] {
        let body = json!({"contour": {"type": "geojson", "geojson": geojson}, "samples": 32, "vicinity": {"diameter": 4}, "count": 64});
        let got = plan(&app, &body).await;
        assert_eq!(got["waypoints"], reference["waypoints"], "{geojson}");
    }
    // The default origin is the ring's centre: within the ring, near the
    // quadrilateral's middle.
    let origin = reference["projection"]["origin"].as_array().unwrap();
    let g = Geodesic::wgs84();
    let from_centre: f64 = g.inverse(
        51.5072,
        -0.1276,
        origin[1].as_f64().unwrap(),
        origin[0].as_f64().unwrap(),
    );
    assert!(from_centre < 400.0, "{from_centre} m");
}

#[tokio::test]
async fn geojson_output_is_rfc_7946_lon_lat_with_counter_clockwise_rings() {
    let app = TestApp::spawn().await;
    let (lon_lat, _) = quadrilateral([10.75, 59.91]);
    // Given clockwise: the output ring is still counter-clockwise.
    let mut clockwise = lon_lat.clone();
    clockwise.reverse();
    for vertices in [lon_lat, clockwise] {
        let body = json!({"contour": {"type": "polygon", "crs": "wgs84", "vertices": vertices}, "samples": 40, "vicinity": {"diameter": 5}, "count": 100});
        let response = app
            .post_accept("/v1/plans", &body, "application/geo+json")
            .await;
        assert_eq!(response.status(), 200);
        assert_eq!(response.headers()["content-type"], "application/geo+json");
        let collection: Value = response.json().await.unwrap();
        assert_eq!(collection["type"], "FeatureCollection");
        let features = collection["features"].as_array().unwrap();
        let mut positions = 0;
        for f in features {
            let coordinates = &f["geometry"]["coordinates"];
            let flat: Vec<&Value> = match f["geometry"]["type"].as_str().unwrap() {
                "Point" => vec![coordinates],
                "LineString" => coordinates.as_array().unwrap().iter().collect(),
                "Polygon" => coordinates[0].as_array().unwrap().iter().collect(),
                other => panic!("{other}"),
            };
            for p in flat {
                let (lon, lat) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                assert!(
                    (10.0..11.5).contains(&lon) && (59.5..60.5).contains(&lat),
                    "{p}"
                );
                positions += 1;
            }
        }
        assert!(positions > 200);
        let area = features.iter().find(|f| f["id"] == "area").unwrap();
        let ring: Vec<[f64; 2]> = area["geometry"]["coordinates"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
            .collect();
        assert_eq!(ring.first(), ring.last());
        let twice_area: f64 = ring
            .windows(2)
            .map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1])
            .sum();
        assert!(twice_area > 0.0, "the exterior ring runs counter-clockwise");
        let waypoint = features
            .iter()
            .find(|f| f["properties"]["role"] == "waypoint")
            .unwrap();
        assert!(waypoint["properties"]["yaw"].as_f64().unwrap().abs() <= std::f64::consts::PI);
    }
}

#[tokio::test]
async fn geographic_formats_of_a_plan_in_metres_need_an_origin() {
    let app = TestApp::spawn().await;
    let body = json!({"contour": {"type": "circle", "radius": 20}, "samples": 16, "count": 16});
    for accept in [
        "application/geo+json",
        "application/vnd.qgroundcontrol.plan+json",
        "application/vnd.nav2.follow-gps-waypoints+json",
    ] {
        let (status, problem) = problem(app.post_accept("/v1/plans", &body, accept).await).await;
        assert_eq!(status, 406, "{accept}");
        assert!(
            problem["detail"].as_str().unwrap().contains("`origin`"),
            "{problem}"
        );
    }
    let mut placed = body.clone();
    placed["origin"] = json!([13.4, 52.5]);
    let response = app
        .post_accept("/v1/plans", &placed, "application/geo+json")
        .await;
    assert_eq!(response.status(), 200);
}

#[tokio::test]
async fn headings_face_the_next_waypoint_on_request() {
    let app = TestApp::spawn().await;
    let body = json!({"contour": {"type": "circle", "radius": 20}, "samples": 16, "vicinity": {"diameter": 2}, "headings": true, "count": 40});
    let with = plan(&app, &body).await;
    let waypoints = with["waypoints"].as_array().unwrap();
    for pair in waypoints.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let dx = b["x"].as_f64().unwrap() - a["x"].as_f64().unwrap();
        let dy = b["y"].as_f64().unwrap() - a["y"].as_f64().unwrap();
        assert_eq!(a["yaw"].as_f64().unwrap(), dy.atan2(dx));
    }
    // The last one faces the waypoint a continuation starts with.
    let mut longer = body.clone();
    longer["count"] = json!(41);
    let longer = plan(&app, &longer).await;
    assert_eq!(waypoints[39]["yaw"], longer["waypoints"][39]["yaw"]);
    let mut without = body;
    without["headings"] = json!(false);
    let without = plan(&app, &without).await;
    assert!(without["waypoints"][0].get("yaw").is_none());
    assert!(without["waypoints"][0].get("lon").is_none());
    assert!(without.get("projection").is_none());
}

async fn refused(app: &TestApp, body: Value) -> (Vec<String>, Value) {
    let (status, problem) = problem(app.post("/v1/plans", &body).await).await;
    assert_eq!(status, 422, "{problem}");
    (pointers(&problem), problem)
}

#[tokio::test]
async fn bad_geographic_input_is_refused_at_its_field() {
    let app = TestApp::spawn().await;
    let square = [[2.0, 48.0], [2.01, 48.0], [2.01, 48.01], [2.0, 48.01]];
    let base = |contour: Value| json!({"contour": contour, "samples": 16, "count": 16});

    let mut high = square;
    high[2][1] = 95.0;
    let (p, _) = refused(
        &app,
        base(json!({"type": "polygon", "crs": "wgs84", "vertices": high})),
    )
    .await;
    assert_eq!(p, ["/contour/vertices/2/1"]);

    let mut east = square;
    east[1][0] = 200.0;
    let (p, _) = refused(
        &app,
        base(json!({"type": "polygon", "crs": "wgs84", "vertices": east})),
    )
    .await;
    assert_eq!(p, ["/contour/vertices/1/0"]);

    let open =
        json!({"type": "LineString", "coordinates": [square[0], square[1], square[2], square[3]]});
    let (p, problem) = refused(&app, base(json!({"type": "geojson", "geojson": open}))).await;
    assert_eq!(p, ["/contour/geojson/coordinates/3"]);
    assert!(problem.to_string().contains("does not close"));

    // A circle on the Earth has no default centre (0° N 0° E is nobody's).
    let (p, problem) = refused(
        &app,
        base(json!({"type": "circle", "crs": "wgs84", "radius": 50})),
    )
    .await;
    assert_eq!(p, ["/contour/center"]);
    assert!(problem.to_string().contains("[lon, lat]"));

    let bow_tie = [[2.0, 48.0], [2.01, 48.01], [2.01, 48.0], [2.0, 48.01]];
    let (p, problem) = refused(
        &app,
        base(json!({"type": "polygon", "crs": "wgs84", "vertices": bow_tie})),
    )
    .await;
    assert_eq!(p, ["/contour/vertices"]);
    assert!(problem.to_string().contains("crosses itself"));

    let (p, _) = refused(
        &app,
        base(json!({"type": "polygon", "crs": "epsg:3857", "vertices": square})),
    )
    .await;
    assert_eq!(p, ["/contour/crs"]);

    let mut far = base(json!({"type": "polygon", "crs": "wgs84", "vertices": square}));
    far["origin"] = json!([3.0, 48.0]);
    let (p, problem) = refused(&app, far).await;
    assert_eq!(p, ["/origin"]);
    assert!(problem.to_string().contains("km"), "{problem}");

    let mut bad_origin = base(json!({"type": "circle", "radius": 5}));
    bad_origin["origin"] = json!([2.0, -91.0]);
    let (p, _) = refused(&app, bad_origin).await;
    assert_eq!(p, ["/origin/1"]);

    let too_big = [[2.0, 48.0], [3.0, 48.0], [3.0, 49.0], [2.0, 49.0]];
    let (p, _) = refused(
        &app,
        base(json!({"type": "polygon", "crs": "wgs84", "vertices": too_big})),
    )
    .await;
    assert_eq!(p.len(), 1);
    assert!(p[0].starts_with("/contour/vertices/"), "{p:?}");

    let across = [
        [179.99, -16.5],
        [-179.99, -16.5],
        [-179.99, -16.49],
        [179.99, -16.49],
    ];
    let (p, problem) = refused(
        &app,
        base(json!({"type": "polygon", "crs": "wgs84", "vertices": across})),
    )
    .await;
    assert_eq!(p, ["/contour/vertices/1"]);
    assert!(problem.to_string().contains("antimeridian"));

    let polar = json!({"type": "circle", "crs": "wgs84", "center": [0.0, 89.5], "radius": 100});
    let (p, _) = refused(&app, base(polar)).await;
    assert_eq!(p, ["/contour/center/1"]);
}

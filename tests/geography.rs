//! Contours on the Earth: the local tangent plane against an independent
//! geodesic library, geographic plans against the same plan in metres, the
//! conformant GeoJSON, the refusals of what one plane cannot carry, and the
//! same on gRPC: geographic plans, streams and VDA 5050 order updates on
//! `Patrol` sessions, resumed on another instance.

mod common;

use common::{TestApp, pointers, problem};
use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use patrol::geo::LocalFrame;
use patrol::geo::frame::MAX_EXTENT;
use patrol::grpc::pb;
use pb::patrol_planner_client::PatrolPlannerClient;
use serde_json::{Value, json};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::transport::Channel;
use tonic_types::StatusExt as _;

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

/// A key ring both instances of a failover hold.
const CURSOR_KEYS: &str = "3:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=";

async fn keyed_app() -> TestApp {
    TestApp::spawn_with(|c| c.cursor_keys = CURSOR_KEYS.parse().unwrap()).await
}

async fn grpc(app: &TestApp) -> PatrolPlannerClient<Channel> {
    PatrolPlannerClient::connect(format!("http://{}", app.grpc_addr))
        .await
        .expect("gRPC connection")
}

/// `(index, x, y, lon, lat, yaw)` bits of JSON waypoints.
type GeoBits = (u64, u64, u64, u64, u64, u64);

fn json_geo_bits(w: &Value) -> GeoBits {
    let bits = |name: &str| {
        w[name]
            .as_f64()
            .unwrap_or_else(|| panic!("{name} in {w}"))
            .to_bits()
    };
    (
        w["index"].as_u64().unwrap(),
        bits("x"),
        bits("y"),
        bits("lon"),
        bits("lat"),
        bits("yaw"),
    )
}

fn batch_geo_bits(b: &pb::WaypointBatch) -> Vec<GeoBits> {
    let n = b.x.len();
    assert_eq!((b.lon.len(), b.lat.len(), b.yaw.len()), (n, n, n), "{b:?}");
    (0..n)
        .map(|k| {
            (
                b.first_index + k as u64,
                b.x[k].to_bits(),
                b.y[k].to_bits(),
                b.lon[k].to_bits(),
                b.lat[k].to_bits(),
                b.yaw[k].to_bits(),
            )
        })
        .collect()
}

fn lon_lat_points(points: &[[f64; 2]]) -> Vec<pb::Point> {
    points
        .iter()
        .map(|p| pb::Point { x: p[0], y: p[1] })
        .collect()
}

/// The same geographic plans as JSON and as protobuf: a WGS 84 polygon
/// about its own centre, the same as GeoJSON text, and a polygon in metres
/// placed by an origin; every one with headings and `count` waypoints.
fn geographic_plans(count: u64) -> Vec<(Value, pb::PlanRequest)> {
    let origin = [-122.4194, 37.7749];
    let (lon_lat, metres) = quadrilateral(origin);
    let mut ring = lon_lat.clone();
    ring.push(lon_lat[0]);
    let geojson = json!({"type": "Polygon", "coordinates": [ring]});
    let shared =
        json!({"samples": 48, "vicinity": {"diameter": 6}, "count": count, "headings": true});
    let proto = |shape: pb::contour::Shape, origin: Option<[f64; 2]>| pb::PlanRequest {
        contour: Some(pb::Contour { shape: Some(shape) }),
        sampling: Some(pb::plan_request::Sampling::Samples(48)),
        vicinity: Some(pb::Vicinity {
            diameter: Some(6.0),
            ..Default::default()
        }),
        extent: Some(pb::plan_request::Extent::Count(count)),
        origin: origin.map(|[lon, lat]| pb::LonLat { lon, lat }),
        headings: true,
        ..Default::default()
    };
    let with = |contour: Value, origin: Option<[f64; 2]>| {
        let mut body = shared.clone();
        body["contour"] = contour;
        if let Some(origin) = origin {
            body["origin"] = json!(origin);
        }
        body
    };
    vec![
        (
            with(
                json!({"type": "polygon", "crs": "wgs84", "vertices": lon_lat}),
                None,
            ),
            proto(
                pb::contour::Shape::Polygon(pb::Polygon {
                    vertices: lon_lat_points(&lon_lat),
                    crs: pb::Crs::Wgs84 as i32,
                }),
                None,
            ),
        ),
        (
            with(json!({"type": "geojson", "geojson": geojson}), None),
            proto(pb::contour::Shape::Geojson(geojson.to_string()), None),
        ),
        (
            with(json!({"type": "polygon", "vertices": metres}), Some(origin)),
            proto(
                pb::contour::Shape::Polygon(pb::Polygon {
                    vertices: lon_lat_points(&metres),
                    crs: pb::Crs::Local as i32,
                }),
                Some(origin),
            ),
        ),
    ]
}

#[tokio::test]
async fn grpc_and_the_ndjson_stream_carry_the_http_plans_lon_lat_and_headings_bit_for_bit() {
    let app = TestApp::spawn().await;
    let mut client = grpc(&app).await;
    for (json_body, proto) in geographic_plans(150) {
        let http = plan(&app, &json_body).await;
        let want: Vec<GeoBits> = http["waypoints"]
            .as_array()
            .unwrap()
            .iter()
            .map(json_geo_bits)
            .collect();
        assert_eq!(want.len(), 150);

        let planned = client.plan(proto.clone()).await.unwrap().into_inner();
        let got: Vec<GeoBits> = planned
            .waypoints
            .iter()
            .map(|w| {
                let bits = |v: Option<f64>| v.expect("lon, lat and yaw").to_bits();
                (
                    w.index,
                    w.x.to_bits(),
                    w.y.to_bits(),
                    bits(w.lon),
                    bits(w.lat),
                    bits(w.yaw),
                )
            })
            .collect();
        assert_eq!(got, want, "Plan of {json_body}");
        let projection = planned.projection.expect("a projection");
        let origin = projection.origin.unwrap();
        assert_eq!(
            json!([origin.lon, origin.lat]),
            http["projection"]["origin"]
        );
        assert_eq!(
            projection.max_scale_error,
            http["projection"]["max_scale_error"].as_f64().unwrap()
        );

        // Batches of 7 end between waypoints: each last heading faces the
        // next batch's first waypoint, as in the plan.
        let mut stream = client
            .stream_waypoints(pb::StreamWaypointsRequest {
                plan: Some(proto),
                batch_size: Some(7),
                cursor_every: None,
            })
            .await
            .unwrap()
            .into_inner();
        let mut streamed = Vec::new();
        while let Some(message) = stream.message().await.unwrap() {
            streamed.extend(batch_geo_bits(&message.batch.unwrap()));
        }
        assert_eq!(streamed, want, "StreamWaypoints of {json_body}");

        let lines = app
            .post("/v1/plans/stream", &json_body)
            .await
            .text()
            .await
            .unwrap();
        let ndjson: Vec<GeoBits> = lines
            .lines()
            .map(|l| json_geo_bits(&serde_json::from_str(l).unwrap()))
            .collect();
        assert_eq!(ndjson, want, "NDJSON stream of {json_body}");
    }
}

#[tokio::test]
async fn grpc_refuses_bad_geographic_input_at_its_field() {
    let app = TestApp::spawn().await;
    let mut client = grpc(&app).await;
    let square = [[2.0, 48.0], [2.01, 48.0], [2.01, 48.0], [2.0, 48.01]];
    let request = |shape: pb::contour::Shape| pb::PlanRequest {
        contour: Some(pb::Contour { shape: Some(shape) }),
        sampling: Some(pb::plan_request::Sampling::Samples(16)),
        extent: Some(pb::plan_request::Extent::Count(16)),
        ..Default::default()
    };
    let field = |status: tonic::Status| {
        assert_eq!(status.code(), tonic::Code::InvalidArgument, "{status:?}");
        status
            .get_details_bad_request()
            .expect("field violations")
            .field_violations
            .into_iter()
            .map(|v| v.field)
            .collect::<Vec<_>>()
    };
    let mut high = square;
    high[2][1] = 95.0;
    let err = client
        .plan(request(pb::contour::Shape::Polygon(pb::Polygon {
            vertices: lon_lat_points(&high),
            crs: pb::Crs::Wgs84 as i32,
        })))
        .await
        .unwrap_err();
    assert_eq!(field(err), ["/contour/vertices/2/1"]);

    let err = client
        .plan(request(pb::contour::Shape::Geojson("{\"type\": ".into())))
        .await
        .unwrap_err();
    assert_eq!(field(err), ["/contour/geojson"]);

    let open = json!({"type": "LineString", "coordinates": square});
    let err = client
        .plan(request(pb::contour::Shape::Geojson(open.to_string())))
        .await
        .unwrap_err();
    assert_eq!(field(err), ["/contour/geojson/coordinates/3"]);

    let mut far = request(pb::contour::Shape::Polygon(pb::Polygon {
        vertices: lon_lat_points(&[[2.0, 48.0], [2.01, 48.0], [2.01, 48.01], [2.0, 48.01]]),
        crs: pb::Crs::Wgs84 as i32,
    }));
    far.origin = Some(pb::LonLat {
        lon: 3.0,
        lat: 48.0,
    });
    let err = client.plan(far).await.unwrap_err();
    assert_eq!(field(err), ["/origin"]);
}

/// What a robot gateway saw of a session: the waypoints' indices, the
/// order updates, and the last cursor.
#[derive(Debug, Default)]
struct Seen {
    indices: Vec<u64>,
    updates: Vec<String>,
    cursor: String,
}

/// Drives a session from `first` (start or resume), acknowledging each
/// batch's last waypoint at once, until `stop_after` waypoints have come
/// or the session ends.
async fn drive_session(
    client: &mut PatrolPlannerClient<Channel>,
    first: pb::PatrolRequest,
    stop_after: usize,
) -> Result<Seen, tonic::Status> {
    let (tx, rx) = mpsc::channel(4);
    tx.send(first).await.unwrap();
    let mut inbound = client.patrol(ReceiverStream::new(rx)).await?.into_inner();
    let mut seen = Seen::default();
    while seen.indices.len() < stop_after {
        let Some(message) = inbound.message().await? else {
            break;
        };
        let batch = message.batch.unwrap();
        let n = batch.x.len() as u64;
        seen.indices
            .extend(batch.first_index..batch.first_index + n);
        seen.updates.extend(message.vda5050_order_updates);
        seen.cursor = message.cursor;
        let reached = batch.first_index + n - 1;
        let progress = pb::PatrolRequest {
            message: Some(pb::patrol_request::Message::Progress(pb::PatrolProgress {
                reached_index: reached,
                pose: None,
            })),
        };
        if tx.send(progress).await.is_err() {
            break;
        }
    }
    Ok(seen)
}

fn vda_session(plan: pb::PlanRequest, window: u32) -> pb::PatrolRequest {
    pb::PatrolRequest {
        message: Some(pb::patrol_request::Message::Start(pb::PatrolStart {
            robot_id: "agv-7".into(),
            plan: Some(plan),
            window,
            orders: pb::PatrolOrders::Vda5050 as i32,
        })),
    }
}

#[tokio::test]
async fn patrol_sessions_send_the_ndjson_streams_order_updates_and_resume_them_bit_for_bit() {
    let (first_app, second_app) = (keyed_app().await, keyed_app().await);
    let total = 2_000;
    let (mut json_body, mut proto) = geographic_plans(total).swap_remove(0);
    let export = json!({"order_id": "north-fence", "window": 8, "horizon": 5});
    json_body["export"] = export;
    json_body["robot_id"] = json!("agv-7");
    proto.export = Some(pb::Export {
        order_id: Some("north-fence".into()),
        window: Some(8),
        horizon: Some(5),
        ..Default::default()
    });
    let want: Vec<String> = first_app
        .post_accept(
            "/v1/plans/stream",
            &json_body,
            "application/vnd.vda5050.order+x-ndjson",
        )
        .await
        .text()
        .await
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert!(want.len() > 200, "{} updates", want.len());

    // One session from start to end sends the stream's updates.
    let mut client = grpc(&first_app).await;
    let whole = drive_session(&mut client, vda_session(proto.clone(), 15), usize::MAX)
        .await
        .unwrap();
    assert_eq!(whole.indices, (0..total).collect::<Vec<_>>());
    assert_eq!(whole.updates, want);

    // Cut after any batch and resumed on another instance, the order goes
    // on where it stopped: the waypoints since the last decision point come
    // again, the updates do not.
    for stop_after in [1, 15, 16, 700, 1_990, 2_000] {
        let before = drive_session(&mut client, vda_session(proto.clone(), 15), stop_after)
            .await
            .unwrap();
        let mut other = grpc(&second_app).await;
        let resume = pb::PatrolRequest {
            message: Some(pb::patrol_request::Message::Resume(pb::PatrolResume {
                robot_id: "agv-7".into(),
                cursor: before.cursor.clone(),
                window: 15,
            })),
        };
        let after = drive_session(&mut other, resume, usize::MAX).await.unwrap();
        if before.indices.len() as u64 == total {
            // A finished session resumes into an empty one.
            assert!(after.indices.is_empty() && after.updates.is_empty());
        } else {
            let resumed_at = after.indices[0];
            assert!(
                resumed_at <= *before.indices.last().unwrap() + 1,
                "cut after {stop_after}: resumed at {resumed_at}"
            );
            assert_eq!(after.indices, (resumed_at..total).collect::<Vec<_>>());
        }
        let mut updates = before.updates;
        updates.extend(after.updates);
        assert_eq!(updates, want, "cut after {stop_after}");
    }

    // Too small a window would stall the vehicle at a decision point.
    let err = drive_session(&mut client, vda_session(proto, 14), usize::MAX)
        .await
        .unwrap_err();
    assert_eq!(err.code(), tonic::Code::InvalidArgument);
    let fields: Vec<String> = err
        .get_details_bad_request()
        .unwrap()
        .field_violations
        .into_iter()
        .map(|v| v.field)
        .collect();
    assert_eq!(fields, ["/start/window"]);
}

//! The yard's two plans that the geography benches compare: its polygon
//! in WGS 84 about a given origin, and the same polygon already in that
//! origin's local metres.

use patrol::domain::Limits;
use patrol::domain::plan::{Finiteness, PlanSpec};
use patrol::geo::LocalFrame;
use patrol::render::{self, Format};
use patrol::wire::plan::PlanRequest;
use serde_json::{Value, json};

/// The yard of `examples/requests/yard-plan.json`, `[lon, lat]`.
const YARD: [[f64; 2]; 5] = [
    [21.2257, 45.7466],
    [21.2261, 45.7474],
    [21.2273, 45.7474],
    [21.2269, 45.7472],
    [21.2273, 45.7470],
];

/// The frame both plans share.
pub const ORIGIN: [f64; 2] = [21.2265, 45.7470];

fn request(contour: Value, origin: Option<[f64; 2]>, count: u64) -> Value {
    let mut r = json!({
        "contour": contour,
        "spacing": 2.0,
        "vicinity": {"diameter": 10.0},
        "chaos": {"seed": {"key": "yard/night"}},
        "count": count,
    });
    if let Some(origin) = origin {
        r["origin"] = json!(origin);
    }
    r
}

pub fn geographic(count: u64) -> Value {
    request(
        json!({"type": "polygon", "crs": "wgs84", "vertices": YARD}),
        Some(ORIGIN),
        count,
    )
}

pub fn metric(count: u64) -> Value {
    let frame = LocalFrame::new(ORIGIN);
    let vertices: Vec<[f64; 2]> = YARD.iter().map(|&p| frame.to_local(p)).collect();
    request(
        json!({"type": "polygon", "vertices": vertices}),
        None,
        count,
    )
}

/// From the request's bytes to the JSON response's, as `patrol plan` does.
pub fn plan_json(body: &[u8], limits: &Limits) -> Vec<u8> {
    let request: PlanRequest = serde_json::from_slice(body).unwrap();
    let spec = PlanSpec::parse(&request, limits, Finiteness::Finite).unwrap();
    let out = spec.compute().unwrap();
    render::plan::render(Format::Json, &spec, &out)
        .unwrap()
        .body
}

/// From the request's bytes to the waypoints, and when the contour is
/// placed on the Earth every waypoint's `[lon, lat]` (summed, as a writer
/// would take them one by one): the response's numbers before any is
/// written.
pub fn plan_points(body: &[u8], limits: &Limits) -> (usize, Option<f64>) {
    let request: PlanRequest = serde_json::from_slice(body).unwrap();
    let spec = PlanSpec::parse(&request, limits, Finiteness::Finite).unwrap();
    let out = spec.compute().unwrap();
    let lon_lat = spec.frame.map(|f| {
        f.to_geographic_all(out.waypoints.iter().map(|w| [w.x, w.y]))
            .fold(0.0, |sum, [lon, lat]| sum + lon + lat)
    });
    (out.waypoints.len(), lon_lat)
}

//! Planning on the Earth and exporting, in one criterion run:
//!
//! - `geography/plan`: the yard's polygon in WGS 84 (projected into its
//!   local plane, planned, its waypoints' lon/lat written in the JSON
//!   response) beside the same polygon in metres (planned, written), 10,000
//!   waypoints each, from the request's bytes to the response's. The ratio of
//!   their waypoints/s is the cost of the projection both ways.
//! - `geography/planning`: the same two plans without the response: from
//!   the request's bytes to the waypoints, and for the polygon in WGS 84 to
//!   every waypoint's lon/lat beside them (projection both ways, no writing).
//! - `geography/projection`: the local frame's two directions alone.
//! - `geography/export`: each format's rendering of one computed plan of
//!   100,000 waypoints, beside the JSON plan's.
//!
//! `cargo bench --bench geography`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use patrol::domain::Limits;
use patrol::domain::plan::{Finiteness, PlanSpec};
use patrol::geo::LocalFrame;
use patrol::render::{self, Format, PLAN_FORMATS};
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
const ORIGIN: [f64; 2] = [21.2265, 45.7470];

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

fn geographic(count: u64) -> Value {
    request(
        json!({"type": "polygon", "crs": "wgs84", "vertices": YARD}),
        Some(ORIGIN),
        count,
    )
}

fn metric(count: u64) -> Value {
    let frame = LocalFrame::new(ORIGIN);
    let vertices: Vec<[f64; 2]> = YARD.iter().map(|&p| frame.to_local(p)).collect();
    request(
        json!({"type": "polygon", "vertices": vertices}),
        None,
        count,
    )
}

/// From the request's bytes to the JSON response's, as `patrol plan` does.
fn plan_json(body: &[u8], limits: &Limits) -> Vec<u8> {
    let request: PlanRequest = serde_json::from_slice(body).unwrap();
    let spec = PlanSpec::parse(&request, limits, Finiteness::Finite).unwrap();
    let out = spec.compute().unwrap();
    render::plan::render(Format::Json, &spec, &out)
        .unwrap()
        .body
}

/// From the request's bytes to the waypoints, each with its `[lon, lat]`
/// when the contour is placed on the Earth: the response's numbers before
/// any is written.
fn plan_points(body: &[u8], limits: &Limits) -> (usize, Option<Vec<[f64; 2]>>) {
    let request: PlanRequest = serde_json::from_slice(body).unwrap();
    let spec = PlanSpec::parse(&request, limits, Finiteness::Finite).unwrap();
    let out = spec.compute().unwrap();
    let lon_lat = spec
        .frame
        .map(|f| f.to_geographic_all(out.waypoints.iter().map(|w| [w.x, w.y])));
    (out.waypoints.len(), lon_lat)
}

fn plans(c: &mut Criterion) {
    let limits = Limits::default();
    let count = 10_000;
    let geographic = geographic(count).to_string();
    let metric = metric(count).to_string();
    let bodies = [
        ("metres", metric.as_bytes()),
        ("lon-lat", geographic.as_bytes()),
    ];
    let mut group = c.benchmark_group("geography/plan");
    group.throughput(Throughput::Elements(count));
    for (name, body) in bodies {
        group.bench_function(name, |b| b.iter(|| plan_json(black_box(body), &limits)));
    }
    group.finish();
    let mut group = c.benchmark_group("geography/planning");
    group.throughput(Throughput::Elements(count));
    for (name, body) in bodies {
        group.bench_function(name, |b| b.iter(|| plan_points(black_box(body), &limits)));
    }
    group.finish();
}

fn exports(c: &mut Criterion) {
    let limits = Limits::default();
    let count = 100_000;
    let request: PlanRequest = serde_json::from_value(geographic(count)).unwrap();
    let spec = PlanSpec::parse(&request, &limits, Finiteness::Finite).unwrap();
    let out = spec.compute().unwrap();
    let mut group = c.benchmark_group("geography/export");
    group.throughput(Throughput::Elements(count));
    group.sample_size(10);
    for &format in PLAN_FORMATS.iter().filter(|&&f| f != Format::Svg) {
        group.bench_function(format.media_type(), |b| {
            b.iter(|| {
                render::plan::render(format, black_box(&spec), &out)
                    .unwrap()
                    .body
            });
        });
    }
    group.finish();
}

/// The local frame's two directions alone, over points spread across the
/// yard's plane: what a waypoint's `lon`, `lat` cost before writing them.
fn projection(c: &mut Criterion) {
    let frame = LocalFrame::new(ORIGIN);
    let local: Vec<[f64; 2]> = (0..10_000)
        .map(|i| {
            let t = f64::from(i) * 0.001;
            [300.0 * t.cos(), 200.0 * (1.3 * t).sin()]
        })
        .collect();
    let geographic: Vec<[f64; 2]> = local.iter().map(|&p| frame.to_geographic(p)).collect();
    let mut group = c.benchmark_group("geography/projection");
    group.throughput(Throughput::Elements(local.len() as u64));
    group.bench_function("to_geographic", |b| {
        b.iter(|| {
            black_box(&local)
                .iter()
                .map(|&p| frame.to_geographic(p))
                .fold(0.0, |acc, [lon, lat]| acc + lon + lat)
        });
    });
    group.bench_function("to_geographic_all", |b| {
        b.iter(|| {
            frame
                .to_geographic_all(black_box(&local).iter().copied())
                .iter()
                .fold(0.0, |acc, [lon, lat]| acc + lon + lat)
        });
    });
    group.bench_function("to_local", |b| {
        b.iter(|| {
            black_box(&geographic)
                .iter()
                .map(|&p| frame.to_local(p))
                .fold(0.0, |acc, [x, y]| acc + x + y)
        });
    });
    group.finish();
}

criterion_group!(benches, plans, projection, exports);
criterion_main!(benches);

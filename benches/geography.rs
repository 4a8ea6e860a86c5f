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

#[path = "common/yard.rs"]
mod yard;

use yard::{ORIGIN, geographic, metric, plan_json, plan_points};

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

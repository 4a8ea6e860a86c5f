//! What `POST /v1/plans` spends on the benchmark's request (1,000 waypoints,
//! circle, `fit`), stage by stage, without the HTTP layers: reading the
//! request, validating it (the seed's orbit check among it), planning and
//! measuring containment, sealing the cursor, writing the JSON.
//!
//! `cargo bench --bench plan_request`

use std::hint::black_box;
use std::time::SystemTime;

use criterion::{Criterion, criterion_group, criterion_main};
use patrol::cursor::KeyRing;
use patrol::domain::Limits;
use patrol::domain::plan::{Finiteness, PlanSpec};
use patrol::http::bench::PLAN_REQUEST;
use patrol::render::{self, Format};
use patrol::service::plans;
use patrol::session;
use patrol::wire::plan::PlanRequest;

fn stages(c: &mut Criterion) {
    let limits = Limits::default();
    let keys = KeyRing::new(vec![(1, [7; 32])], None).unwrap();
    let now = SystemTime::now();
    let request: PlanRequest = serde_json::from_str(PLAN_REQUEST).unwrap();
    let spec = PlanSpec::parse(&request, &limits, Finiteness::Finite).unwrap();
    let mut out = spec.compute().unwrap();
    let plan_bytes = session::plan_bytes(&request);
    out.cursor = Some(
        session::seal_plan_cursor(&keys, "anonymous", &plan_bytes, out.next, None, now).unwrap(),
    );

    let mut group = c.benchmark_group("plan_request");
    group.bench_function("whole (compute + render JSON)", |b| {
        b.iter(|| {
            let body: serde_json::Value = serde_json::from_str(black_box(PLAN_REQUEST)).unwrap();
            let (spec, out) = plans::compute(body, &limits, Some(&keys), now).unwrap();
            render::plan::render(Format::Json, &spec, &out)
                .unwrap()
                .body
        });
    });
    group.bench_function("read the request", |b| {
        b.iter(|| {
            let body: serde_json::Value = serde_json::from_str(black_box(PLAN_REQUEST)).unwrap();
            let bytes = serde_json::to_vec(&body).unwrap();
            serde_json::from_slice::<PlanRequest>(&bytes).unwrap()
        });
    });
    group.bench_function("validate (PlanSpec::parse)", |b| {
        b.iter(|| PlanSpec::parse(black_box(&request), &limits, Finiteness::Finite).unwrap());
    });
    group.bench_function("plan and containment", |b| {
        b.iter(|| black_box(&spec).compute().unwrap());
    });
    group.bench_function("seal the cursor", |b| {
        b.iter(|| {
            session::seal_plan_cursor(
                &keys,
                "anonymous",
                &session::plan_bytes(black_box(&request)),
                out.next,
                None,
                now,
            )
            .unwrap()
        });
    });
    group.bench_function("render JSON", |b| {
        b.iter(|| {
            render::plan::render(Format::Json, black_box(&spec), &out)
                .unwrap()
                .body
        });
    });
    group.bench_function("render JSON through serde", |b| {
        b.iter(|| serde_json::to_vec(&render::plan::response(black_box(&spec), &out)).unwrap());
    });
    group.finish();

    // The heaviest plan `is_light` lets run on an async thread: a polygon of
    // 64 vertices, 256 samples, 1,000 waypoints from index 4,096.
    let points: Vec<String> = (0..64)
        .map(|i| {
            let t = f64::from(i) * std::f64::consts::TAU / 64.0;
            let r = 10.0 + 2.0 * (5.0 * t).sin();
            format!("[{},{}]", r * t.cos(), r * t.sin())
        })
        .collect();
    let heaviest = format!(
        r#"{{"contour":{{"type":"polygon","vertices":[{}]}},"samples":256,"vicinity":{{"diameter":1.0}},"start_index":4096,"count":1000}}"#,
        points.join(",")
    );
    let request: PlanRequest = serde_json::from_str(&heaviest).unwrap();
    assert!(patrol::domain::plan::is_light(&request));
    c.bench_function(
        "plan_request/heaviest light plan (compute + render JSON)",
        |b| {
            b.iter(|| {
                let body: serde_json::Value = serde_json::from_str(black_box(&heaviest)).unwrap();
                let (spec, out) = plans::compute(body, &limits, Some(&keys), now).unwrap();
                render::plan::render(Format::Json, &spec, &out)
                    .unwrap()
                    .body
            });
        },
    );
}

criterion_group!(benches, stages);
criterion_main!(benches);

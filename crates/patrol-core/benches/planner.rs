//! Planner and Lyapunov throughput, each beside the bare Hénon recurrence
//! written as a plain loop, in the same run.
//!
//! `cargo bench -p patrol-core --bench planner`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use patrol_core::analysis::lyapunov_spectrum;
use patrol_core::analysis::predictability::{Observer, predictability};
use patrol_core::contour::{Contour, Sampling};
use patrol_core::{
    Adaptation, ChaosSecret, ChaosSpec, HenonParams, Orientation, Plan, Reseeding, Vicinity, paper,
};

const STEPS: u64 = 1_000_000;

/// A secret for the keyed benchmarks (public, so never for a real patrol).
const BENCH_SECRET: &str = "5a1e2f9c7b3d8e4a6c0f1b2d3e4f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4c5";

/// Eq. (1) as a plain loop: the floor every other figure is compared with.
fn bare_recurrence(steps: u64) -> f64 {
    let (a, b) = black_box((HenonParams::CLASSICAL.a, HenonParams::CLASSICAL.b));
    let (mut x, mut y) = black_box((paper::SEED.x, paper::SEED.y));
    let mut sum = 0.0;
    for _ in 0..steps {
        let nx = (y + 1.0) - (a * x) * x;
        y = b * x;
        x = nx;
        sum += x;
    }
    sum + y
}

fn plan_for(contour: Contour, samples: u64, orientation: Orientation) -> Plan {
    Plan::new(
        contour.sample(Sampling::Count(samples)).unwrap(),
        Vicinity::new(Adaptation::Fit { diameter: 1.6 }, orientation).unwrap(),
        paper::chaos(),
    )
}

fn drain(plan: &Plan, steps: u64) -> f64 {
    let mut sum = 0.0;
    for w in plan.waypoints().take(steps as usize) {
        let w = w.unwrap();
        sum += w.x + w.y;
    }
    sum
}

/// As [`drain`], the waypoints pushed in batches of 1,024 by
/// `Planner::extend_into`, as a stream fills its batches.
fn drain_extended(plan: &Plan, steps: u64) -> f64 {
    let mut planner = plan.waypoints();
    let mut batch = Vec::with_capacity(1024);
    let mut sum = 0.0;
    let mut left = steps as usize;
    while left > 0 {
        batch.clear();
        let n = planner.extend_into(left.min(1024), &mut batch).unwrap();
        sum += batch.iter().map(|w| w.x + w.y).sum::<f64>();
        left -= n;
    }
    sum
}

fn planner(c: &mut Criterion) {
    let plans = [
        (
            "circle_fit_fixed",
            plan_for(paper::circle(), paper::CIRCLE_SAMPLES, Orientation::Fixed),
        ),
        (
            "circle_fit_tangent",
            plan_for(paper::circle(), paper::CIRCLE_SAMPLES, Orientation::Tangent),
        ),
        (
            "polygon_fit_fixed",
            plan_for(paper::polygon(), paper::POLYGON_SAMPLES, Orientation::Fixed),
        ),
        (
            "spline_fit_fixed",
            plan_for(paper::spline(), paper::SPLINE_SAMPLES, Orientation::Fixed),
        ),
    ];

    let mut group = c.benchmark_group("planner");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("bare_recurrence", |b| {
        b.iter(|| bare_recurrence(black_box(STEPS)))
    });
    for (name, plan) in &plans {
        group.bench_function(*name, |b| b.iter(|| drain(plan, black_box(STEPS))));
        group.bench_function(format!("{name}_extended"), |b| {
            b.iter(|| drain_extended(plan, black_box(STEPS)))
        });
    }
    group.finish();

    // Keyed planning beside the paper's planner on the same circle: the
    // paper's mode, then re-seeding every m = 1, 16 and 256 waypoints.
    let mut group = c.benchmark_group("keyed");
    group.throughput(Throughput::Elements(STEPS));
    let circle_samples = || {
        paper::circle()
            .sample(Sampling::Count(paper::CIRCLE_SAMPLES))
            .unwrap()
    };
    let vicinity = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap();
    let paper_mode = Plan::new(circle_samples(), vicinity, paper::chaos());
    group.bench_function("paper", |b| b.iter(|| drain(&paper_mode, black_box(STEPS))));
    let secret = ChaosSecret::from_hex(BENCH_SECRET).unwrap();
    for m in [1u64, 16, 256] {
        let keyed = Plan::new(
            circle_samples(),
            vicinity,
            ChaosSpec::keyed(HenonParams::CLASSICAL, Reseeding::new(secret, m).unwrap()).unwrap(),
        );
        group.bench_function(format!("m_{m}"), |b| {
            b.iter(|| drain(&keyed, black_box(STEPS)))
        });
    }
    group.finish();

    // The observer attack's default grid (4 noise levels × 4 observation
    // counts × 8 trials) on the same circle, in both modes.
    let mut group = c.benchmark_group("predictability");
    group.sample_size(10);
    let keyed16 = Plan::new(
        circle_samples(),
        vicinity,
        ChaosSpec::keyed(HenonParams::CLASSICAL, Reseeding::new(secret, 16).unwrap()).unwrap(),
    );
    let grid = Observer::default_grid();
    for (name, plan) in [
        ("default_grid_paper", &paper_mode),
        ("default_grid_keyed_m16", &keyed16),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| predictability(plan, black_box(&grid)).unwrap())
        });
    }
    group.finish();

    let mut group = c.benchmark_group("lyapunov");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("bare_recurrence", |b| {
        b.iter(|| bare_recurrence(black_box(STEPS)))
    });
    group.bench_function("qr_spectrum", |b| {
        b.iter(|| {
            lyapunov_spectrum(HenonParams::CLASSICAL, black_box(paper::SEED), 0, STEPS, 0).unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, planner);
criterion_main!(benches);

//! Fleet planning beside one robot's, in the same run: the waypoints/s of
//! one planner, of eight planned one after another, and of eight stepped
//! together by [`FleetPlanner`] (independent chains of eq. (1) overlapping
//! in one core). All write their waypoints into vectors, as a plan does.
//!
//! `cargo bench -p patrol-core --bench fleet`

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use patrol_core::contour::Sampling;
use patrol_core::fleet::{FleetPlanner, default_offset, robot_chaos, start_index};
use patrol_core::{
    Adaptation, ChaosSecret, ChaosSpec, HenonParams, Orientation, Plan, Planner, Reseeding,
    ValidatedSeeds, Vicinity, paper,
};

/// Robots in the fleet.
const ROBOTS: usize = 8;

/// A secret for the keyed benchmarks (public, so never for a real patrol).
const BENCH_SECRET: &str = "5a1e2f9c7b3d8e4a6c0f1b2d3e4f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4c5";

fn planners(fleet: &ChaosSpec) -> Vec<Planner> {
    let contour = Arc::new(
        paper::polygon()
            .sample(Sampling::Count(paper::POLYGON_SAMPLES))
            .unwrap(),
    );
    let vicinity = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap();
    let seeds = ValidatedSeeds::default();
    (0..ROBOTS)
        .map(|i| {
            let chaos = robot_chaos(fleet, &format!("robot-{i}"), &seeds).unwrap();
            let plan = Plan::new(Arc::clone(&contour), vicinity, chaos);
            let start = start_index(plan.contour(), default_offset(plan.contour(), i, ROBOTS));
            plan.waypoints_from(plan.state_at(start).unwrap())
        })
        .collect()
}

/// Waypoints per iteration, in every benchmark.
const WAYPOINTS: usize = 131_072;
/// Waypoints of one robot's plan: 96 KiB, small enough for the allocator
/// to reuse one block, so that the figures measure planning rather than
/// page faults.
const ONE_ROBOT_PLAN: usize = 4096;

/// `total` waypoints of one robot, in plans of `plan` waypoints, each
/// collected as `PlanSpec::compute` collects a plan.
fn one_robot(planner: &Planner, total: usize, plan: usize) -> f64 {
    let mut planner = planner.clone();
    let mut sum = 0.0;
    for _ in 0..total / plan {
        let mut waypoints = Vec::with_capacity(plan);
        planner.extend_into(plan, &mut waypoints).unwrap();
        sum += waypoints[plan - 1].x;
    }
    sum
}

fn fleet(c: &mut Criterion) {
    let keyed = ChaosSpec::keyed(
        HenonParams::CLASSICAL,
        Reseeding::new(ChaosSecret::from_hex(BENCH_SECRET).unwrap(), 16).unwrap(),
    )
    .unwrap();
    for (mode, chaos) in [("paper", paper::chaos()), ("keyed_m16", keyed)] {
        let planners = planners(&chaos);
        let mut group = c.benchmark_group(format!("fleet/{mode}"));
        group.throughput(Throughput::Elements(WAYPOINTS as u64));
        group.bench_function("one_robot", |b| {
            b.iter(|| one_robot(&planners[0], WAYPOINTS, black_box(ONE_ROBOT_PLAN)))
        });
        group.bench_function("eight_one_after_another", |b| {
            b.iter(|| {
                planners
                    .iter()
                    .map(|p| one_robot(p, WAYPOINTS / ROBOTS, black_box(ONE_ROBOT_PLAN / ROBOTS)))
                    .sum::<f64>()
            })
        });
        group.bench_function("eight_interleaved", |b| {
            b.iter(|| {
                let mut fleet = FleetPlanner::new(planners.clone());
                let per_robot = black_box(ONE_ROBOT_PLAN / ROBOTS);
                let mut sum = 0.0;
                for _ in 0..WAYPOINTS / ONE_ROBOT_PLAN {
                    let mut rows = vec![Vec::new(); ROBOTS];
                    fleet.fill(per_robot, &mut rows).unwrap();
                    sum += rows[ROBOTS - 1][per_robot - 1].x;
                }
                sum
            })
        });
        group.finish();
    }
}

criterion_group!(benches, fleet);
criterion_main!(benches);

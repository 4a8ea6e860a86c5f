//! A fleet simulation of eight robots beside eight single-robot simulations
//! of the same plans, in one run: RK4 steps/s in all. The fleet steps its
//! robots together on one clock and measures every pair at every step (the
//! closest approach), and with a keeper also proposes and checks each step
//! before taking it. Without a keeper its robots may also be spread over two
//! threads (`FleetSimulation::run_to_end_on`), measured in turn.
//!
//! `cargo bench -p patrol-core --bench fleet_simulation`

use std::hint::black_box;
use std::num::NonZeroUsize;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use patrol_core::contour::Sampling;
use patrol_core::fleet::{default_offset, robot_chaos, start_index};
use patrol_core::robot::{
    EndCondition, FleetSimulation, RobotParams, RunConfig, SeparationConfig, Simulation,
};
use patrol_core::{
    Adaptation, NoProgress, Orientation, Plan, Planner, ValidatedSeeds, Vicinity, paper,
};

/// Robots in the fleet.
const ROBOTS: usize = 8;
/// Simulated time of every run, seconds: 6,000 steps of 10 ms a robot.
const DURATION: f64 = 60.0;

fn planners() -> Vec<Planner> {
    let contour = Arc::new(
        paper::polygon()
            .sample(Sampling::Count(paper::POLYGON_SAMPLES))
            .unwrap(),
    );
    let vicinity = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap();
    let seeds = ValidatedSeeds::default();
    (0..ROBOTS)
        .map(|i| {
            let chaos = robot_chaos(&paper::chaos(), &format!("robot-{i}"), &seeds).unwrap();
            let plan = Plan::new(Arc::clone(&contour), vicinity, chaos);
            let start = start_index(plan.contour(), default_offset(plan.contour(), i, ROBOTS));
            plan.waypoints_from(plan.state_at(start).unwrap())
        })
        .collect()
}

fn fleet_simulation(c: &mut Criterion) {
    let polygon = paper::polygon();
    let planners = planners();
    let robot = RobotParams::default();
    let run = RunConfig::new(EndCondition::Duration(DURATION));
    let steps = (DURATION / robot.dt()).round() as u64 * ROBOTS as u64;
    let mut group = c.benchmark_group("fleet_simulation");
    group.throughput(Throughput::Elements(steps));
    group.bench_function("eight_single_simulations", |b| {
        b.iter(|| {
            planners
                .iter()
                .map(|p| {
                    let mut sim = Simulation::following(p.clone(), &polygon, robot, run).unwrap();
                    sim.run_to_end().unwrap().steps
                })
                .sum::<u64>()
        })
    });
    let kept_apart = Some(SeparationConfig {
        min_separation: 0.5,
        keep: true,
    });
    for (name, separation, threads) in [
        ("fleet_of_eight", None, 1),
        ("fleet_of_eight_on_two_threads", None, 2),
        ("fleet_of_eight_kept_apart", kept_apart, 1),
    ] {
        let threads = NonZeroUsize::new(threads).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut fleet = FleetSimulation::new(
                    planners.clone(),
                    &polygon,
                    robot,
                    RunConfig {
                        max_steps: run.max_steps * ROBOTS as u64,
                        ..run
                    },
                    black_box(separation),
                )
                .unwrap();
                fleet.run_to_end_on(threads, &mut NoProgress).unwrap().steps
            })
        });
    }
    group.finish();
}

criterion_group!(benches, fleet_simulation);
criterion_main!(benches);

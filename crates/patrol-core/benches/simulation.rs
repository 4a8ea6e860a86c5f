//! Robot simulation throughput in RK4 steps per second, beside a bare RK4
//! loop of the same closed-loop unicycle (the Lee law at every stage, no
//! waypoint switching, no metrics), in the same run; and the wall time of a
//! Fig. 11 sweep and of a lap-time recommendation, as a service request
//! would run them.
//!
//! `cargo bench -p patrol-core --bench simulation`

use std::f64::consts::TAU;
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Point2;
use patrol_core::contour::{Contour, Sampling};
use patrol_core::robot::{
    DiameterAdaptation, EndCondition, LeeGains, Pose, RobotConfig, RobotParams, RunConfig,
    Simulation, SurveillanceConfig, SweepConfig, Unicycle, VicinitySweep,
};
use patrol_core::{Adaptation, Orientation, Plan, Vicinity, paper};

/// Steps per measured iteration: 1000 s of simulated time at dt = 10 ms.
const STEPS: u64 = 100_000;
const DT: f64 = 0.01;

/// The closed-loop unicycle alone: the target hops round a ring of 16 points
/// every second, so headings sweep the whole circle as on a patrol and the
/// distance never decays to subnormal numbers.
fn bare_rk4(steps: u64) -> f64 {
    let gains = LeeGains::PAPER_SPLINE;
    let ring: Vec<Point2<f64>> = (0..16)
        .map(|k| {
            let a = TAU * (k * 7 % 16) as f64 / 16.0;
            Point2::new(libm::cos(a), libm::sin(a))
        })
        .collect();
    let mut robot = Unicycle::new(black_box(Pose::new(0.0, 0.0, 0.3)));
    let mut sum = 0.0;
    for n in 0..steps {
        let target = ring[(n / 100 % 16) as usize];
        let now = gains.command(&robot, target);
        let step = robot.step(now, DT, |u, _| gains.command(u, target));
        robot = step.unicycle;
        sum += step.path_length;
    }
    sum + robot.pose().x
}

/// The paper's Fig. 12 case: 220 samples, d = 0.6 with eq. (10).
fn simulation(contour: &Contour, config: RobotConfig, run: RunConfig) -> Simulation {
    let plan = Plan::new(
        contour
            .sample(Sampling::Count(paper::SPLINE_SAMPLES))
            .unwrap(),
        Vicinity::new(
            Adaptation::Paper {
                diameter: paper::SPLINE_DIAMETER,
            },
            Orientation::Fixed,
        )
        .unwrap(),
        paper::chaos(),
    );
    Simulation::new(plan, contour, RobotParams::try_from(config).unwrap(), run).unwrap()
}

fn benches(c: &mut Criterion) {
    let contour = paper::spline();
    let robot = RobotConfig {
        dt: DT,
        ..paper::spline_robot_config()
    };
    let limited = RobotConfig {
        v_max: Some(0.3),
        omega_max: Some(2.0),
        linear_acceleration: Some(1.0),
        angular_acceleration: Some(5.0),
        ..robot
    };
    let duration = RunConfig {
        end: EndCondition::Duration(STEPS as f64 * DT),
        ..RunConfig::new(EndCondition::Duration(1.0))
    };
    let watched = RunConfig {
        surveillance: Some(SurveillanceConfig {
            sensor_range: 0.5,
            spacing: None,
        }),
        ..duration
    };

    let mut group = c.benchmark_group("rk4_steps");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("bare_closed_loop_unicycle", |b| {
        b.iter(|| bare_rk4(black_box(STEPS)))
    });
    group.bench_function("simulation_run_to_end", |b| {
        b.iter(|| {
            simulation(&contour, robot, duration)
                .run_to_end()
                .unwrap()
                .path_length
        })
    });
    group.bench_function("simulation_streamed_every_0.1s", |b| {
        b.iter(|| {
            simulation(&contour, robot, duration)
                .map(|s| s.unwrap().x)
                .sum::<f64>()
        })
    });
    group.bench_function("simulation_with_limits", |b| {
        b.iter(|| {
            simulation(&contour, limited, duration)
                .run_to_end()
                .unwrap()
                .path_length
        })
    });
    group.bench_function("simulation_with_surveillance_r0.5", |b| {
        b.iter(|| {
            simulation(&contour, robot, watched)
                .run_to_end()
                .unwrap()
                .path_length
        })
    });
    group.finish();

    let sweep = VicinitySweep::new(
        contour.clone(),
        contour
            .sample(Sampling::Count(paper::SPLINE_SAMPLES))
            .unwrap(),
        paper::chaos(),
        SweepConfig {
            adaptation: DiameterAdaptation::Paper,
            robot: RobotParams::try_from(robot).unwrap(),
            ..Default::default()
        },
    )
    .unwrap();
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("fig11_9_diameters_3_laps", |b| {
        b.iter(|| sweep.sweep(0.2, 1.0, 9).unwrap().len())
    });
    group.bench_function("recommend_0.3mps_240s", |b| {
        b.iter(|| sweep.recommend(paper::lap_time_target()).unwrap().diameter)
    });
    group.finish();
}

criterion_group!(simulation_benches, benches);
criterion_main!(simulation_benches);

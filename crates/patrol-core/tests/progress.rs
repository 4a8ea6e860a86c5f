//! Progress reports of the long computations: they rise to the total, say
//! what stage they are in, and never change a result (every `*_with_progress`
//! form gives exactly what its plain form gives).

use nalgebra::Point2;
use patrol_core::analysis::{
    BifurcationSpec, bifurcation_composite, bifurcation_composite_with_progress, bifurcation_map,
    bifurcation_map_with_progress, fixed_frame_exponent, fixed_frame_exponent_with_progress,
    lyapunov_spectrum, lyapunov_spectrum_with_progress,
};
use patrol_core::contour::{Circle, Contour, Direction, Sampling};
use patrol_core::robot::{
    EndCondition, LapTimeTarget, RobotParams, RunConfig, Simulation, SweepConfig, VicinitySweep,
};
use patrol_core::{ChaosSpec, HenonParams, HenonState, Plan, Progress, Vicinity};

/// Everything reported, in order.
#[derive(Debug, Default)]
struct Recorder {
    stages: Vec<String>,
    reports: Vec<(usize, u64, u64)>,
}

impl Progress for Recorder {
    fn stage(&mut self, name: &str) {
        self.stages.push(name.to_owned());
    }

    fn report(&mut self, done: u64, total: u64) {
        self.reports.push((self.stages.len(), done, total));
    }
}

impl Recorder {
    /// Within each stage: one total, `done` never falling and never above
    /// it; and the last report of the last stage is complete.
    fn assert_consistent(&self) {
        assert!(!self.reports.is_empty(), "nothing reported");
        for pair in self.reports.windows(2) {
            let ((s0, d0, t0), (s1, d1, t1)) = (pair[0], pair[1]);
            if s0 == s1 {
                assert_eq!(t0, t1, "{:?}", self.reports);
                assert!(d1 >= d0, "{:?}", self.reports);
            }
        }
        assert!(self.reports.iter().all(|&(_, d, t)| d <= t && t > 0));
        let &(_, done, total) = self.reports.last().unwrap();
        assert_eq!(done, total, "the work ended short of its total");
    }
}

fn circle() -> Contour {
    Contour::Circle(
        Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap(),
    )
}

fn chaos() -> ChaosSpec {
    ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap()
}

#[test]
fn lyapunov_spectrum_reports_every_step_and_the_same_result() {
    let seed = HenonState::new(0.1, 0.1);
    let mut progress = Recorder::default();
    let observed = lyapunov_spectrum_with_progress(
        HenonParams::CLASSICAL,
        seed,
        1000,
        100_000,
        8,
        &mut progress,
    )
    .unwrap();
    let plain = lyapunov_spectrum(HenonParams::CLASSICAL, seed, 1000, 100_000, 8).unwrap();
    assert_eq!(observed, plain);
    progress.assert_consistent();
    assert_eq!(progress.stages, ["Lyapunov spectrum"]);
    assert_eq!(progress.reports.last().unwrap().2, 101_000);
    // Several reports along the way, not only the final one.
    assert!(progress.reports.len() >= 6, "{:?}", progress.reports);
}

#[test]
fn fixed_frame_exponent_reports_and_agrees() {
    let plan = Plan::new(
        circle().sample(Sampling::Count(40)).unwrap(),
        Vicinity::NONE,
        chaos(),
    );
    let mut progress = Recorder::default();
    let observed = fixed_frame_exponent_with_progress(&plan, 500, 50_000, &mut progress).unwrap();
    assert_eq!(observed, fixed_frame_exponent(&plan, 500, 50_000).unwrap());
    progress.assert_consistent();
    assert_eq!(progress.reports.last().unwrap().2, 50_500);
}

#[test]
fn bifurcation_diagrams_report_columns() {
    let spec = BifurcationSpec {
        a_min: 1.0,
        a_max: 1.4,
        b: 0.3,
        columns: 7,
        transient: 100,
        points: 20,
        seed: HenonState::new(0.1, 0.1),
    };
    let mut progress = Recorder::default();
    let observed = bifurcation_map_with_progress(&spec, &mut progress).unwrap();
    assert_eq!(observed, bifurcation_map(&spec).unwrap());
    progress.assert_consistent();
    let done: Vec<u64> = progress.reports.iter().map(|r| r.1).collect();
    assert_eq!(done, [1, 2, 3, 4, 5, 6, 7]);

    let sampled = circle().sample(Sampling::Count(40)).unwrap();
    let mut progress = Recorder::default();
    let observed =
        bifurcation_composite_with_progress(&spec, &sampled, Vicinity::NONE, &mut progress)
            .unwrap();
    assert_eq!(
        observed,
        bifurcation_composite(&spec, &sampled, Vicinity::NONE).unwrap()
    );
    progress.assert_consistent();
}

fn simulation(end: EndCondition) -> Simulation {
    let contour = circle();
    let plan = Plan::new(
        contour.sample(Sampling::Count(40)).unwrap(),
        Vicinity::NONE,
        chaos(),
    );
    Simulation::new(plan, &contour, RobotParams::default(), RunConfig::new(end)).unwrap()
}

#[test]
fn simulations_report_towards_their_end_condition() {
    for (end, total) in [
        (EndCondition::Laps(3), 120),
        (EndCondition::Waypoints(70), 70),
        (EndCondition::Duration(200.0), 20_000),
    ] {
        let mut observed = simulation(end);
        let mut progress = Recorder::default();
        let report = observed.run_to_end_with_progress(&mut progress).unwrap();
        assert_eq!(report, simulation(end).run_to_end().unwrap(), "{end:?}");
        progress.assert_consistent();
        assert_eq!(progress.reports.last().unwrap().2, total, "{end:?}");
        assert_eq!(observed.progress(), (total, total));
    }
    // Before the first step: nothing done yet.
    assert_eq!(simulation(EndCondition::Laps(2)).progress(), (0, 80));
}

fn sweep() -> VicinitySweep {
    let contour = circle();
    VicinitySweep::new(
        contour.clone(),
        contour.sample(Sampling::Count(40)).unwrap(),
        chaos(),
        SweepConfig {
            laps: 1,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn sweeps_report_over_all_their_runs() {
    let mut progress = Recorder::default();
    let observed = sweep()
        .sweep_with_progress(0.4, 1.2, 3, &mut progress)
        .unwrap();
    assert_eq!(observed, sweep().sweep(0.4, 1.2, 3).unwrap());
    assert_eq!(progress.stages, ["vicinity sweep"]);
    progress.assert_consistent();
    // One total for the whole sweep: three runs of one 40-waypoint lap.
    assert!(progress.reports.iter().all(|r| r.2 == 120));
}

#[test]
fn a_search_reports_each_simulation_as_a_stage() {
    let target = LapTimeTarget::new(0.3, 110.0, 0.3, 1.5);
    let mut progress = Recorder::default();
    let observed = sweep()
        .recommend_with_progress(target, &mut progress)
        .unwrap();
    assert_eq!(observed, sweep().recommend(target).unwrap());
    assert_eq!(progress.stages.len(), observed.evaluations.len());
    for (k, stage) in progress.stages.iter().enumerate() {
        assert_eq!(stage, &format!("search, simulation {}", k + 1));
    }
    progress.assert_consistent();
}

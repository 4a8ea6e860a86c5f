//! Progress reports of the long computations: they rise to the total, say
//! what stage they are in, and never change a result (every `*_with_progress`
//! form gives the bits the computation gave before it reported anything).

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

/// The bits the computations gave before they took a [`Progress`]: the
/// plain forms now run the same code as the `*_with_progress` ones, so
/// comparing the two would prove nothing.
mod before {
    /// λ1 and λ2, seed (0.1, 0.1), transient 1,000, 65,536 iterations.
    pub const LYAPUNOV: [u64; 2] = [0x3fda_cbde_0707_912e, 0xbff9_f670_7e7f_8b66];
    /// The 8 convergence checkpoints of that run: `(n, λ1, λ2)`. n = 16,384
    /// is also where the first progress report falls.
    pub const CONVERGENCE: [(u64, u64, u64); 8] = [
        (4, 0x3fc8_f7cb_360c_d68c, 0xbff6_6272_637f_41f2),
        (16, 0x3fd0_f5fb_b95f_440c, 0xbff7_80f7_eb15_7824),
        (64, 0x3fd4_e7f1_996e_50c8, 0xbff8_7d75_6319_3b53),
        (256, 0x3fd9_baed_2b4f_854f, 0xbff9_b234_4791_8875),
        (1024, 0x3fdb_87ef_0f9d_31eb, 0xbffa_2574_c0a4_f39b),
        (4096, 0x3fda_d94f_17c9_2e28, 0xbff9_f9cc_c2af_f2aa),
        (16384, 0x3fda_d35a_bba8_196d, 0xbff9_f84f_aba7_ad7c),
        (65536, 0x3fda_cbde_0707_912e, 0xbff9_f670_7e7f_8b66),
    ];
    /// The fixed-frame exponent of the paper's circle, transient 500, 50,000 steps.
    pub const FIXED_FRAME: u64 = 0x3fda_dd7d_9446_3724;
    /// The sum of every value of the 7-column diagram, and its last value.
    pub const BIFURCATION_SUM: u64 = 0x4046_51f9_014a_7228;
    pub const BIFURCATION_LAST: u64 = 0xbfef_73fe_1438_42be;
    /// The same for the composite system on the circle.
    pub const COMPOSITE_SUM: u64 = 0x4023_47e4_0529_c861;
    /// Mean lap lengths and steps of the 3-diameter sweep.
    pub const SWEEP: [(u64, u64); 3] = [
        (0x403f_56c7_97a7_8466, 7512),
        (0x4040_8a13_26e3_6d38, 7680),
        (0x4041_d96a_87dd_7b4c, 7911),
    ];
    /// The recommended diameter, after 4 simulations.
    pub const RECOMMENDED: u64 = 0x3fe7_ae8e_6788_eaa9;
}

#[test]
fn lyapunov_spectrum_reports_its_steps_and_keeps_its_bits() {
    let seed = HenonState::new(0.1, 0.1);
    let mut progress = Recorder::default();
    let observed = lyapunov_spectrum_with_progress(
        HenonParams::CLASSICAL,
        seed,
        1000,
        65_536,
        8,
        &mut progress,
    )
    .unwrap();
    assert_eq!(observed.exponents.map(f64::to_bits), before::LYAPUNOV);
    let convergence: Vec<(u64, u64, u64)> = observed
        .convergence
        .iter()
        .map(|&(n, l1, l2)| (n, l1.to_bits(), l2.to_bits()))
        .collect();
    assert_eq!(convergence, before::CONVERGENCE);
    let plain = lyapunov_spectrum(HenonParams::CLASSICAL, seed, 1000, 65_536, 8).unwrap();
    assert_eq!(observed, plain);
    progress.assert_consistent();
    assert_eq!(progress.stages, ["Lyapunov spectrum"]);
    // One report every 16,384 steps of each loop, and the final one.
    let done: Vec<u64> = progress.reports.iter().map(|r| r.1).collect();
    assert_eq!(
        done,
        [
            0,
            1000 + 16_384,
            1000 + 32_768,
            1000 + 49_152,
            1000 + 65_536,
            66_536
        ]
    );
}

#[test]
fn fixed_frame_exponent_reports_and_keeps_its_bits() {
    let plan = Plan::new(
        circle().sample(Sampling::Count(40)).unwrap(),
        Vicinity::NONE,
        chaos(),
    );
    let mut progress = Recorder::default();
    let observed = fixed_frame_exponent_with_progress(&plan, 500, 50_000, &mut progress).unwrap();
    assert_eq!(observed.exponent.to_bits(), before::FIXED_FRAME);
    assert_eq!(observed, fixed_frame_exponent(&plan, 500, 50_000).unwrap());
    progress.assert_consistent();
    assert_eq!(progress.stages, ["fixed-frame exponent"]);
    assert_eq!(progress.reports.last().unwrap().2, 50_500);
}

#[test]
fn bifurcation_diagrams_report_columns_and_keep_their_bits() {
    let spec = BifurcationSpec {
        a_min: 1.0,
        a_max: 1.4,
        b: 0.3,
        columns: 7,
        transient: 100,
        points: 20,
        seed: HenonState::new(0.1, 0.1),
    };
    let sum = |columns: &[patrol_core::analysis::BifurcationColumn]| -> f64 {
        columns.iter().flat_map(|c| c.values.iter()).sum()
    };
    let mut progress = Recorder::default();
    let observed = bifurcation_map_with_progress(&spec, &mut progress).unwrap();
    assert_eq!(sum(&observed).to_bits(), before::BIFURCATION_SUM);
    assert_eq!(observed[6].values[19].to_bits(), before::BIFURCATION_LAST);
    assert_eq!(observed, bifurcation_map(&spec).unwrap());
    progress.assert_consistent();
    let done: Vec<u64> = progress.reports.iter().map(|r| r.1).collect();
    assert_eq!(done, [1, 2, 3, 4, 5, 6, 7]);

    let sampled = circle().sample(Sampling::Count(40)).unwrap();
    let mut progress = Recorder::default();
    let observed =
        bifurcation_composite_with_progress(&spec, &sampled, Vicinity::NONE, &mut progress)
            .unwrap();
    assert_eq!(sum(&observed).to_bits(), before::COMPOSITE_SUM);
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
    let lengths: Vec<(u64, u64)> = observed
        .iter()
        .map(|p| (p.laps.mean_length.to_bits(), p.steps))
        .collect();
    assert_eq!(lengths, before::SWEEP);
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
    assert_eq!(observed.diameter.to_bits(), before::RECOMMENDED);
    assert_eq!(observed.evaluations.len(), 4);
    assert_eq!(observed, sweep().recommend(target).unwrap());
    assert_eq!(progress.stages.len(), observed.evaluations.len());
    for (k, stage) in progress.stages.iter().enumerate() {
        assert_eq!(stage, &format!("search, simulation {}", k + 1));
    }
    progress.assert_consistent();
}

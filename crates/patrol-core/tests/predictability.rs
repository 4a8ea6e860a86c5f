//! The observer attack against the planner's own plans: in the paper's mode
//! a few exact waypoints, or a longer noisy window, give the whole future
//! away bit for bit; a keyed plan never lets a forecast past its epoch.

mod common;

use common::{paper_circle, paper_polygon};
use patrol_core::analysis::predictability::{
    MAX_HORIZON_CAP, MAX_NOISE, MAX_OBSERVATIONS, MAX_TRIALS, Observer, PredictabilityReport,
    predictability, predictability_with_progress,
};
use patrol_core::analysis::{AnalysisError, AnalysisField};
use patrol_core::contour::{Contour, Sampling};
use patrol_core::{
    Adaptation, ChaosSecret, ChaosSpec, HenonParams, HenonState, Orientation, Plan, Reseeding,
    Vicinity,
};

/// A secret for these tests only (public, so never for a real patrol).
const SECRET: &str = "e9183c2c2ee063c213016fdf6dc68dd157f5fee891fdb50f6826dc6b716bbd92";

fn plan(contour: Contour, orientation: Orientation, chaos: ChaosSpec) -> Plan {
    Plan::new(
        contour.sample(Sampling::Count(40)).unwrap(),
        Vicinity::new(Adaptation::Fit { diameter: 1.6 }, orientation).unwrap(),
        chaos,
    )
}

fn paper_chaos() -> ChaosSpec {
    ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap()
}

fn keyed_chaos(every: u64) -> ChaosSpec {
    let secret = ChaosSecret::from_hex(SECRET).unwrap();
    ChaosSpec::keyed(
        HenonParams::CLASSICAL,
        Reseeding::new(secret, every).unwrap(),
    )
    .unwrap()
}

fn observer(noise: &[f64], observations: &[u64], trials: u32) -> Observer {
    Observer {
        noise: noise.to_vec(),
        observations: observations.to_vec(),
        trials,
        ..Observer::default_grid()
    }
}

/// Every lock reproduces the future bit for bit: a lock that did not would
/// be a false one. With noise an exact forecast needs a lock, so the rates
/// are equal; exact waypoints can also give the exact state without a lock
/// (one waypoint may invert to the very float state behind it), so there
/// exact forecasts may outnumber locks.
fn assert_no_false_lock(report: &PredictabilityReport) {
    for c in &report.cells {
        let consistent = if c.noise > 0.0 {
            c.exact_forecast_rate == c.lock_rate
        } else {
            c.exact_forecast_rate >= c.lock_rate
        };
        assert!(
            consistent,
            "σ {} N {}: locks {} but exact forecasts {}",
            c.noise, c.observations, c.lock_rate, c.exact_forecast_rate
        );
    }
}

#[test]
fn ten_exact_waypoints_give_the_paper_mode_away_forever() {
    for contour in [paper_circle(), paper_polygon()] {
        for orientation in [Orientation::Fixed, Orientation::Tangent] {
            let plan = plan(contour.clone(), orientation, paper_chaos());
            let report = predictability(&plan, &observer(&[0.0], &[10], 8)).unwrap();
            let c = &report.cells[0];
            assert_eq!(c.lock_rate, 1.0, "{orientation:?}");
            assert_eq!(c.exact_forecast_rate, 1.0, "{orientation:?}");
            assert_eq!(c.phase_found_rate, 1.0, "{orientation:?}");
            assert_eq!(c.horizons, [4096; 8]);
            assert_eq!((c.horizon_p95, c.horizon_max), (4096, 4096));
            assert_eq!(report.reseed_every, None);
            assert!(c.bounds.is_empty() && c.bound_max.is_none());
        }
    }
}

#[test]
fn too_few_exact_waypoints_do_not_lock_and_never_lock_falsely() {
    let plan = plan(paper_circle(), Orientation::Fixed, paper_chaos());
    let report = predictability(&plan, &observer(&[0.0], &[1, 2, 3], 8)).unwrap();
    assert_no_false_lock(&report);
    // One waypoint pins the state to its rounding only: many float states
    // share it.
    assert_eq!(report.cells[0].lock_rate, 0.0);
    // Without a lock, the forecast from the inverted waypoint still holds
    // for dozens of waypoints: its error is a few 10⁻¹⁶, grown at λ₁.
    assert!(report.cells[0].horizon_mean > 20.0, "{:?}", report.cells[0]);
}

#[test]
fn a_noisy_window_is_smoothed_down_to_the_exact_orbit() {
    let plan = plan(paper_circle(), Orientation::Fixed, paper_chaos());
    let report = predictability(&plan, &observer(&[0.001, 0.01], &[500], 16)).unwrap();
    assert_no_false_lock(&report);
    for c in &report.cells {
        assert!(c.lock_rate >= 0.75, "σ {}: {}", c.noise, c.lock_rate);
        assert!(c.phase_found_rate == 1.0, "σ {}", c.noise);
    }
}

#[test]
fn five_centimetre_noise_locks_from_longer_windows() {
    let plan = plan(paper_polygon(), Orientation::Tangent, paper_chaos());
    let report = predictability(&plan, &observer(&[0.05], &[2000], 16)).unwrap();
    assert_no_false_lock(&report);
    assert!(report.cells[0].lock_rate >= 0.25, "{:?}", report.cells[0]);
}

#[test]
fn without_a_lock_noise_limits_the_forecast_to_a_few_lyapunov_times() {
    // Ten noisy waypoints cannot lock; the forecast from the last state,
    // known to about the noise, holds for about ln(tolerance / σ) / λ₁.
    let plan = plan(paper_circle(), Orientation::Fixed, paper_chaos());
    let mut obs = observer(&[0.001], &[10], 32);
    obs.tolerance = 0.1;
    let c = &predictability(&plan, &obs).unwrap().cells[0];
    assert_eq!(c.lock_rate, 0.0);
    let expected = (0.1f64 / 0.001).ln() / 0.4192; // ≈ 11
    assert!(
        c.horizon_mean > 0.5 * expected && c.horizon_mean < 2.5 * expected,
        "{c:?}"
    );
}

#[test]
fn keyed_forecasts_never_pass_the_epoch_boundary() {
    let grid = Observer {
        noise: vec![0.0, 0.001, 0.01, 0.05],
        observations: vec![10, 200, 2000],
        tolerance: 0.001,
        trials: 8,
        horizon_cap: 4096,
        seed: 3,
    };
    for every in [1, 16, 256] {
        let plan = plan(paper_circle(), Orientation::Fixed, keyed_chaos(every));
        let report = predictability(&plan, &grid).unwrap();
        assert_eq!(report.reseed_every, Some(every));
        for c in &report.cells {
            assert_eq!(c.exact_forecast_rate, 0.0, "m {every} {c:?}");
            assert_eq!(c.bounds.len(), 8);
            assert_eq!(c.bound_max, c.bounds.iter().copied().max());
            for (&h, &b) in c.horizons.iter().zip(&c.bounds) {
                assert!((1..=every).contains(&b), "m {every}: bound {b}");
                assert!(
                    h <= b,
                    "m {every} σ {} N {}: {h} > {b}",
                    c.noise,
                    c.observations
                );
            }
        }
        if every == 256 {
            // Most windows hold enough of their last epoch to lock, and the
            // forecast then reaches the boundary exactly.
            let exact = &report.cells[2]; // σ = 0, N = 2000
            let at_bound = exact
                .horizons
                .iter()
                .zip(&exact.bounds)
                .filter(|(h, b)| h == b)
                .count();
            assert!(at_bound >= 4, "{exact:?}");
        }
    }
}

#[test]
fn keyed_epochs_of_one_waypoint_leave_nothing_to_forecast_from() {
    let plan = plan(paper_polygon(), Orientation::Tangent, keyed_chaos(1));
    let c = &predictability(&plan, &observer(&[0.0], &[2000], 8))
        .unwrap()
        .cells[0];
    assert_eq!(c.lock_rate, 0.0);
    assert_eq!(c.bounds, [1; 8]);
    assert_eq!(c.horizons, [0; 8]);
}

#[test]
fn the_same_inputs_give_the_same_report() {
    let plan = plan(paper_circle(), Orientation::Fixed, keyed_chaos(16));
    let grid = observer(&[0.0, 0.01], &[10, 100], 4);
    let first = predictability(&plan, &grid).unwrap();
    assert_eq!(first, predictability(&plan, &grid).unwrap());
    // A different seed places other windows.
    let other = predictability(&plan, &Observer { seed: 2, ..grid }).unwrap();
    assert_ne!(first, other);
}

#[test]
fn noise_levels_of_one_window_length_share_their_windows() {
    // The windows depend on the seed, N and the trial only, so the mean
    // step, taken from the true waypoints, is the same whatever σ.
    let plan = plan(paper_circle(), Orientation::Fixed, paper_chaos());
    let a = predictability(&plan, &observer(&[0.0], &[50], 4)).unwrap();
    let b = predictability(&plan, &observer(&[0.02], &[50], 4)).unwrap();
    assert_eq!(a.mean_step, b.mean_step);
    // About the contour's sample spacing, 2π·5/40 ≈ 0.785 m, plus the
    // offsets' own motion.
    assert!(a.mean_step > 0.5 && a.mean_step < 2.0, "{}", a.mean_step);
}

#[test]
fn a_non_classical_map_is_attacked_with_its_own_exponent() {
    let chaos = ChaosSpec::new(
        HenonParams::new(1.35, 0.3).unwrap(),
        HenonState::new(0.1, 0.1),
    )
    .unwrap();
    let plan = plan(paper_circle(), Orientation::Fixed, chaos);
    let report = predictability(&plan, &observer(&[0.0], &[12], 4)).unwrap();
    assert_no_false_lock(&report);
    assert_eq!(report.cells[0].lock_rate, 1.0);
}

#[test]
fn progress_counts_trials_up_to_the_total() {
    let plan = plan(paper_circle(), Orientation::Fixed, paper_chaos());
    let mut seen = Vec::new();
    let mut record = |done, total| seen.push((done, total));
    let grid = observer(&[0.0, 0.01], &[10], 3);
    let report = predictability_with_progress(&plan, &grid, &mut record).unwrap();
    assert_eq!(seen.first(), Some(&(0, 6)));
    assert_eq!(seen.last(), Some(&(6, 6)));
    assert!(seen.windows(2).all(|p| p[0].0 <= p[1].0));
    assert_eq!(report, predictability(&plan, &grid).unwrap());
}

#[test]
fn bad_settings_name_their_field() {
    let plan = plan(paper_circle(), Orientation::Fixed, paper_chaos());
    let base = Observer::default_grid();
    let count = |observer: Observer| match predictability(&plan, &observer) {
        Err(AnalysisError::CountOutOfRange { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let number = |observer: Observer| match observer.validate() {
        Err(AnalysisError::InvalidNumber { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let with = |f: fn(&mut Observer)| {
        let mut o = base.clone();
        f(&mut o);
        o
    };
    assert_eq!(count(with(|o| o.noise.clear())), AnalysisField::Noise);
    assert_eq!(
        count(with(|o| o.noise = vec![0.0; 17])),
        AnalysisField::Noise
    );
    assert_eq!(
        count(with(|o| o.observations.clear())),
        AnalysisField::Observations
    );
    assert_eq!(
        count(with(|o| o.observations = vec![10; 17])),
        AnalysisField::Observations
    );
    assert_eq!(
        count(with(|o| o.observations = vec![10, 0])),
        AnalysisField::Observations
    );
    assert_eq!(
        count(with(|o| o.observations = vec![MAX_OBSERVATIONS + 1])),
        AnalysisField::Observations
    );
    assert_eq!(count(with(|o| o.trials = 0)), AnalysisField::Trials);
    assert_eq!(
        count(with(|o| o.trials = MAX_TRIALS + 1)),
        AnalysisField::Trials
    );
    assert_eq!(
        count(with(|o| o.horizon_cap = 0)),
        AnalysisField::HorizonCap
    );
    assert_eq!(
        count(with(|o| o.horizon_cap = MAX_HORIZON_CAP + 1)),
        AnalysisField::HorizonCap
    );
    for bad in [-0.001, f64::NAN, f64::INFINITY, MAX_NOISE * 1.5] {
        let mut o = base.clone();
        o.noise = vec![0.0, bad];
        assert_eq!(number(o), AnalysisField::Noise, "{bad}");
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut o = base.clone();
        o.tolerance = bad;
        assert_eq!(number(o), AnalysisField::Tolerance, "{bad}");
    }
    // The edges are accepted.
    let mut edge = base.clone();
    edge.noise = vec![0.0, MAX_NOISE];
    edge.observations = vec![1, MAX_OBSERVATIONS];
    edge.trials = MAX_TRIALS;
    edge.horizon_cap = MAX_HORIZON_CAP;
    assert!(edge.validate().is_ok());
}

#[test]
fn the_bound_on_work_covers_the_grid() {
    let plan = plan(paper_circle(), Orientation::Fixed, paper_chaos());
    let grid = Observer::default_grid();
    assert!(grid.cost_for(&plan) >= grid.cost() + 128 * 8 * 40);
    let bigger = Observer {
        observations: vec![10, 100, 500, 2000, 5000],
        ..grid.clone()
    };
    assert!(bigger.cost() > grid.cost());
    let most = Observer {
        noise: vec![MAX_NOISE; 16],
        observations: vec![MAX_OBSERVATIONS; 16],
        trials: MAX_TRIALS,
        horizon_cap: MAX_HORIZON_CAP,
        ..grid
    };
    assert!(most.cost() < u64::MAX);
}

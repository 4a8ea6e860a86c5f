//! Choosing the vicinity diameter from what the robot achieves (the paper's
//! §5.3 and Fig. 11): lap length and lap time against d, and the inverse the
//! paper does by hand, the d whose lap, travelled at the robot's mean speed,
//! takes a wanted time (0.3 m/s and about 4 minutes gave d = 0.6 there).
//!
//! Every diameter is simulated from the same seed and initial pose for the
//! same number of laps; the lap length is the mean over those laps. The
//! waypoints move continuously with d (the orbit is the same, only scaled),
//! so the lap length does too, apart from the small jumps where a switch
//! moves by a step; it grows with d because the waypoints spread wider.
//!
//! All the runs of one call share a budget of [`SweepConfig::max_steps`] RK4
//! steps (at most [`MAX_STEPS`]), so a sweep or a recommendation costs at
//! most that, whatever its settings.

use std::sync::Arc;

use super::error::{SimulationError, SimulationField, SweepError, SweepField};
use super::laps::LapSummary;
use super::params::RobotParams;
use super::simulation::{EndCondition, MAX_STEPS, RunConfig, Simulation};
use super::surveillance::{SurveillanceConfig, SurveillanceReport};
use crate::chaos::ChaosSpec;
use crate::contour::{Contour, SampledContour};
use crate::plan::Plan;
use crate::progress::{NoProgress, Offset, Progress};
use crate::vicinity::{Adaptation, Orientation, Vicinity};

/// Default laps simulated per diameter.
pub const DEFAULT_SWEEP_LAPS: u64 = 3;
/// Most laps simulated per diameter.
pub const MAX_SWEEP_LAPS: u64 = 1000;
/// Most diameters in one sweep.
pub const MAX_SWEEP_POINTS: u64 = 1000;
/// Most simulations one recommendation runs (the two ends included).
pub const MAX_EVALUATIONS: u64 = 40;
/// Default relative tolerance on the lap time of a recommendation.
pub const DEFAULT_TOLERANCE: f64 = 0.01;
/// Largest accepted mean speed, m/s.
pub const MAX_MEAN_SPEED: f64 = 1e3;
/// Largest accepted lap time, seconds.
pub const MAX_LAP_TIME: f64 = 1e9;

/// How the diameter enters the vicinity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DiameterAdaptation {
    /// Eq. (10) as printed, [`Adaptation::Paper`] (the paper's Fig. 11).
    Paper,
    /// [`Adaptation::Fit`]: waypoints within d/2 of their samples. Default.
    #[default]
    Fit,
}

impl DiameterAdaptation {
    /// The adaptation for diameter `d`.
    pub fn with_diameter(self, diameter: f64) -> Adaptation {
        match self {
            Self::Paper => Adaptation::Paper { diameter },
            Self::Fit => Adaptation::Fit { diameter },
        }
    }
}

/// What every run of a sweep shares besides the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepConfig {
    /// How d enters the vicinity.
    pub adaptation: DiameterAdaptation,
    /// Orientation of the mobile frame.
    pub orientation: Orientation,
    /// The robot.
    pub robot: RobotParams,
    /// Laps simulated per diameter, in `[1, MAX_SWEEP_LAPS]`. Default
    /// [`DEFAULT_SWEEP_LAPS`].
    pub laps: u64,
    /// Watch the boundary with this sensor in every run; none by default.
    pub surveillance: Option<SurveillanceConfig>,
    /// RK4 steps all the runs of one call may take together, in
    /// `[1, MAX_STEPS]`. Default [`MAX_STEPS`]. A call that needs more fails
    /// with [`SimulationError::StepLimit`] reporting this budget.
    pub max_steps: u64,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            adaptation: DiameterAdaptation::Fit,
            orientation: Orientation::Fixed,
            robot: RobotParams::default(),
            laps: DEFAULT_SWEEP_LAPS,
            surveillance: None,
            max_steps: MAX_STEPS,
        }
    }
}

/// What the robot achieves at one diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Vicinity diameter d, metres.
    pub diameter: f64,
    /// Lap figures over the simulated laps (mean length, time and speed,
    /// largest distance from the contour, mean coverage).
    pub laps: LapSummary,
    /// Surveillance figures over the run, when the boundary is watched.
    pub surveillance: Option<SurveillanceReport>,
    /// RK4 steps the run took.
    pub steps: u64,
}

/// A wanted lap time for a robot of known mean speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LapTimeTarget {
    /// The robot's mean speed, m/s, in `(0, MAX_MEAN_SPEED]`.
    pub mean_speed: f64,
    /// The wanted lap time, seconds, in `(0, MAX_LAP_TIME]`.
    pub lap_time: f64,
    /// Smallest diameter considered, metres (a valid vicinity diameter).
    pub min_diameter: f64,
    /// Largest diameter considered, metres, above `min_diameter`.
    pub max_diameter: f64,
    /// Accepted relative error of the lap time, in `(0, 0.5]`. Default
    /// [`DEFAULT_TOLERANCE`].
    pub tolerance: f64,
}

impl LapTimeTarget {
    /// A target with the default tolerance.
    pub fn new(mean_speed: f64, lap_time: f64, min_diameter: f64, max_diameter: f64) -> Self {
        Self {
            mean_speed,
            lap_time,
            min_diameter,
            max_diameter,
            tolerance: DEFAULT_TOLERANCE,
        }
    }
}

/// The diameter that meets a lap-time target.
#[derive(Debug, Clone, PartialEq)]
pub struct Recommendation {
    /// The diameter, metres.
    pub diameter: f64,
    /// Its simulated mean lap length, metres.
    pub lap_length: f64,
    /// `lap_length / mean_speed`, seconds: the paper's lap time.
    pub lap_time: f64,
    /// `lap_time / target − 1`.
    pub relative_error: f64,
    /// The lap time of the simulated robot itself, seconds (it depends on the
    /// gains and the switch radius, not on the stated mean speed).
    pub simulated_lap_time: f64,
    /// Every diameter simulated, in the order tried.
    pub evaluations: Vec<SweepPoint>,
}

/// Simulations of one plan across vicinity diameters.
///
/// # Examples
/// ```
/// use nalgebra::Point2;
/// use patrol_core::contour::{Circle, Contour, Direction, Sampling};
/// use patrol_core::robot::{SweepConfig, VicinitySweep};
/// use patrol_core::ChaosSpec;
/// let circle = Contour::Circle(Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise)?);
/// let sweep = VicinitySweep::new(circle.clone(), circle.sample(Sampling::Count(60))?, ChaosSpec::from_key("k")?, SweepConfig { laps: 1, ..Default::default() })?;
/// let points = sweep.sweep(0.5, 1.5, 3)?;
/// assert_eq!(points.len(), 3);
/// assert!(points[0].laps.mean_length < points[2].laps.mean_length);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct VicinitySweep {
    contour: Contour,
    sampled: Arc<SampledContour>,
    chaos: ChaosSpec,
    config: SweepConfig,
}

impl VicinitySweep {
    /// A sweep of the plan with contour `contour`, sampled as `sampled`, and
    /// chaos `chaos`.
    ///
    /// # Errors
    /// [`SweepError::CountOutOfRange`] for `max_steps` out of range, or
    /// `laps` out of range (or more laps than `max_steps` steps can hold).
    pub fn new(
        contour: Contour,
        sampled: impl Into<Arc<SampledContour>>,
        chaos: ChaosSpec,
        config: SweepConfig,
    ) -> Result<Self, SweepError> {
        let sampled = sampled.into();
        if !(1..=MAX_STEPS).contains(&config.max_steps) {
            return Err(SweepError::CountOutOfRange {
                field: SweepField::MaxSteps,
                got: config.max_steps,
                min: 1,
                max: MAX_STEPS,
            });
        }
        let max_laps = MAX_SWEEP_LAPS.min(config.max_steps / sampled.len() as u64);
        if !(1..=max_laps).contains(&config.laps) {
            return Err(SweepError::CountOutOfRange {
                field: SweepField::Laps,
                got: config.laps,
                min: 1,
                max: max_laps,
            });
        }
        Ok(Self {
            contour,
            sampled,
            chaos,
            config,
        })
    }

    /// The shared settings.
    pub fn config(&self) -> &SweepConfig {
        &self.config
    }

    /// Simulates one diameter.
    ///
    /// # Errors
    /// [`SweepError::Vicinity`] for an invalid diameter;
    /// [`SweepError::Simulation`] if the run stalls or exceeds its budget.
    pub fn evaluate(&self, diameter: f64) -> Result<SweepPoint, SweepError> {
        let mut budget = self.config.max_steps;
        self.evaluate_within(diameter, &mut budget, &mut NoProgress)
    }

    /// Simulates one diameter within `budget` steps (reduced by the steps
    /// taken), reporting the run's [`Simulation::progress`] to `progress`.
    fn evaluate_within(
        &self,
        diameter: f64,
        budget: &mut u64,
        progress: &mut dyn Progress,
    ) -> Result<SweepPoint, SweepError> {
        let vicinity = Vicinity::new(
            self.config.adaptation.with_diameter(diameter),
            self.config.orientation,
        )?;
        let plan = Plan::new(Arc::clone(&self.sampled), vicinity, self.chaos);
        let failed = |source: SimulationError| SweepError::Simulation { diameter, source };
        let spent = SimulationError::StepLimit {
            max_steps: self.config.max_steps,
        };
        if *budget == 0 {
            return Err(failed(spent));
        }
        let run = RunConfig {
            end: EndCondition::Laps(self.config.laps),
            // Only the final state is wanted; run_to_end builds no samples.
            output_interval: super::simulation::MAX_OUTPUT_INTERVAL,
            max_steps: *budget,
            surveillance: self.config.surveillance,
        };
        let mut sim =
            Simulation::new(plan, &self.contour, self.config.robot, run).map_err(|e| match e {
                // Fewer steps left than the laps need: the budget is spent.
                SimulationError::CountOutOfRange {
                    field: SimulationField::EndLaps,
                    ..
                } => failed(spent.clone()),
                other => failed(other),
            })?;
        let outcome = sim.run_to_end_with_progress(progress);
        let steps = sim.steps();
        *budget -= steps;
        let report = outcome
            .map_err(|e| match e {
                SimulationError::StepLimit { .. } => spent.clone(),
                other => other,
            })
            .map_err(failed)?;
        Ok(SweepPoint {
            diameter,
            // Laps(n) ends exactly when lap n − 1 completes.
            laps: report.laps.expect("a run to Laps(n ≥ 1) completes a lap"),
            surveillance: report.surveillance,
            steps,
        })
    }

    /// Simulates `count` diameters evenly spaced from `min_diameter` to
    /// `max_diameter` (just `min_diameter` when `count` is 1), as in Fig. 11.
    ///
    /// # Errors
    /// [`SweepError::CountOutOfRange`] for `count` outside
    /// `[1, MAX_SWEEP_POINTS]`; [`SweepError::InvalidParameter`] when
    /// `max_diameter < min_diameter`; those of [`VicinitySweep::evaluate`].
    pub fn sweep(
        &self,
        min_diameter: f64,
        max_diameter: f64,
        count: u64,
    ) -> Result<Vec<SweepPoint>, SweepError> {
        self.sweep_with_progress(min_diameter, max_diameter, count, &mut NoProgress)
    }

    /// [`VicinitySweep::sweep`], reporting to `progress` the waypoints
    /// reached over all the runs, of `count · laps · p`.
    ///
    /// # Errors
    /// As [`VicinitySweep::sweep`]'s.
    pub fn sweep_with_progress(
        &self,
        min_diameter: f64,
        max_diameter: f64,
        count: u64,
        progress: &mut dyn Progress,
    ) -> Result<Vec<SweepPoint>, SweepError> {
        if !(1..=MAX_SWEEP_POINTS).contains(&count) {
            return Err(SweepError::CountOutOfRange {
                field: SweepField::Count,
                got: count,
                min: 1,
                max: MAX_SWEEP_POINTS,
            });
        }
        check_range(min_diameter, max_diameter, count > 1)?;
        let mut budget = self.config.max_steps;
        let per_run = self.config.laps * self.sampled.len() as u64;
        progress.stage("vicinity sweep");
        (0..count)
            .map(|k| {
                let d = if count == 1 {
                    min_diameter
                } else {
                    min_diameter + (max_diameter - min_diameter) * (k as f64 / (count - 1) as f64)
                };
                let mut overall = Offset {
                    inner: &mut *progress,
                    offset: k * per_run,
                    total: count * per_run,
                };
                self.evaluate_within(d, &mut budget, &mut overall)
            })
            .collect()
    }

    /// The diameter whose simulated lap length, travelled at
    /// `target.mean_speed`, takes `target.lap_time` within
    /// `target.tolerance` (the paper's procedure of §5.3).
    ///
    /// Both ends of the range are simulated; the lap length must straddle
    /// `mean_speed·lap_time` between them. The crossing is then found by the
    /// Illinois variant of regula falsi, each guess a simulation, at most
    /// [`MAX_EVALUATIONS`] in all.
    ///
    /// # Errors
    /// [`SweepError::InvalidParameter`] naming `mean_speed`, `lap_time`,
    /// `tolerance`, `min_diameter` or `max_diameter`;
    /// [`SweepError::Unreachable`] when the range does not straddle the
    /// target; [`SweepError::NotConverged`] when no guess met the tolerance;
    /// those of [`VicinitySweep::evaluate`].
    pub fn recommend(&self, target: LapTimeTarget) -> Result<Recommendation, SweepError> {
        self.recommend_with_progress(target, &mut NoProgress)
    }

    /// [`VicinitySweep::recommend`], reporting each simulation as a stage
    /// of its own (`"search, simulation k"`, in waypoints reached), since
    /// how many the search needs is known only when it ends.
    ///
    /// # Errors
    /// As [`VicinitySweep::recommend`]'s.
    pub fn recommend_with_progress(
        &self,
        target: LapTimeTarget,
        progress: &mut dyn Progress,
    ) -> Result<Recommendation, SweepError> {
        let positive = |field: SweepField, value: f64, max: f64, unit: &str| {
            if value.is_finite() && value > 0.0 && value <= max {
                Ok(())
            } else {
                Err(SweepError::InvalidParameter {
                    field,
                    value,
                    allowed: format!("a positive number of {unit} up to {max:e}"),
                })
            }
        };
        positive(
            SweepField::MeanSpeed,
            target.mean_speed,
            MAX_MEAN_SPEED,
            "m/s",
        )?;
        positive(
            SweepField::LapTime,
            target.lap_time,
            MAX_LAP_TIME,
            "seconds",
        )?;
        if !(target.tolerance.is_finite() && target.tolerance > 0.0 && target.tolerance <= 0.5) {
            return Err(SweepError::InvalidParameter {
                field: SweepField::Tolerance,
                value: target.tolerance,
                allowed: "a relative error in (0, 0.5]".into(),
            });
        }
        check_range(target.min_diameter, target.max_diameter, true)?;

        let wanted = target.mean_speed * target.lap_time;
        let mut budget = self.config.max_steps;
        let mut evaluations = Vec::new();
        let mut evaluate = |d: f64, evaluations: &mut Vec<SweepPoint>| {
            progress.stage(&format!("search, simulation {}", evaluations.len() + 1));
            let point = self.evaluate_within(d, &mut budget, progress)?;
            evaluations.push(point);
            Ok::<f64, SweepError>(point.laps.mean_length - wanted)
        };
        let within = |residual: f64| residual.abs() <= target.tolerance * wanted;

        let (mut a, mut b) = (target.min_diameter, target.max_diameter);
        let mut fa = evaluate(a, &mut evaluations)?;
        if within(fa) {
            return Ok(recommendation(target, evaluations, 0));
        }
        let mut fb = evaluate(b, &mut evaluations)?;
        if within(fb) {
            return Ok(recommendation(target, evaluations, 1));
        }
        if fa.signum() == fb.signum() {
            return Err(SweepError::Unreachable {
                lap_time: target.lap_time,
                mean_speed: target.mean_speed,
                min_diameter: a,
                max_diameter: b,
                min_lap_time: evaluations[0].laps.mean_length / target.mean_speed,
                max_lap_time: evaluations[1].laps.mean_length / target.mean_speed,
            });
        }
        let mut side = 0;
        while (evaluations.len() as u64) < MAX_EVALUATIONS {
            let mut c = (a * fb - b * fa) / (fb - fa);
            let (lo, hi) = (a.min(b), a.max(b));
            if !(c > lo && c < hi) {
                c = 0.5 * (a + b);
            }
            if !(c > lo && c < hi) {
                break; // the bracket has collapsed onto a jump
            }
            let fc = evaluate(c, &mut evaluations)?;
            if within(fc) {
                let last = evaluations.len() - 1;
                return Ok(recommendation(target, evaluations, last));
            }
            if fc.signum() == fb.signum() {
                b = c;
                fb = fc;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                a = c;
                fa = fc;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        let best = best_index(&evaluations, wanted);
        Err(SweepError::NotConverged {
            evaluations: evaluations.len() as u64,
            best_diameter: evaluations[best].diameter,
            best_lap_time: evaluations[best].laps.mean_length / target.mean_speed,
        })
    }
}

fn check_range(min: f64, max: f64, needs_order: bool) -> Result<(), SweepError> {
    for (field, value) in [
        (SweepField::MinDiameter, min),
        (SweepField::MaxDiameter, max),
    ] {
        Vicinity::new(Adaptation::Fit { diameter: value }, Orientation::Fixed).map_err(|_| {
            SweepError::InvalidParameter {
                field,
                value,
                allowed: format!(
                    "a finite number of metres in [{:e}, {:e}]",
                    crate::vicinity::MIN_DIAMETER,
                    crate::vicinity::MAX_DIAMETER
                ),
            }
        })?;
    }
    // Both are finite here.
    if needs_order && max <= min {
        return Err(SweepError::InvalidParameter {
            field: SweepField::MaxDiameter,
            value: max,
            allowed: format!("more than min_diameter = {min}"),
        });
    }
    Ok(())
}

fn best_index(evaluations: &[SweepPoint], wanted: f64) -> usize {
    let mut best = 0;
    for (i, p) in evaluations.iter().enumerate() {
        if (p.laps.mean_length - wanted).abs() < (evaluations[best].laps.mean_length - wanted).abs()
        {
            best = i;
        }
    }
    best
}

fn recommendation(
    target: LapTimeTarget,
    evaluations: Vec<SweepPoint>,
    chosen: usize,
) -> Recommendation {
    let point = evaluations[chosen];
    let lap_time = point.laps.mean_length / target.mean_speed;
    Recommendation {
        diameter: point.diameter,
        lap_length: point.laps.mean_length,
        lap_time,
        relative_error: lap_time / target.lap_time - 1.0,
        simulated_lap_time: point.laps.mean_time,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Circle, Direction, Sampling};
    use crate::{HenonParams, HenonState};
    use nalgebra::Point2;

    fn circle_sweep(laps: u64) -> VicinitySweep {
        let circle = Contour::Circle(
            Circle::new(Point2::new(0.0, 0.0), 4.0, 0.0, Direction::CounterClockwise).unwrap(),
        );
        let sampled = circle.sample(Sampling::Count(50)).unwrap();
        VicinitySweep::new(
            circle,
            sampled,
            ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
            SweepConfig {
                laps,
                ..Default::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn sweep_spaces_diameters_evenly() {
        let points = circle_sweep(1).sweep(0.4, 1.2, 5).unwrap();
        let ds: Vec<f64> = points.iter().map(|p| p.diameter).collect();
        assert_eq!(ds, [0.4, 0.6, 0.8, 1.0, 1.2]);
        assert!(
            points
                .windows(2)
                .all(|w| w[0].laps.mean_length < w[1].laps.mean_length)
        );
        let single = circle_sweep(1).sweep(0.7, 0.7, 1).unwrap();
        assert_eq!(single.len(), 1);
    }

    #[test]
    fn runs_share_the_step_budget() {
        let one = circle_sweep(1).evaluate(0.5).unwrap();
        let steps = (one.laps.total_time / crate::robot::params::DEFAULT_DT).round() as u64;
        let budget = steps + steps / 2;
        let tight = |max_steps| {
            let circle = Contour::Circle(
                Circle::new(Point2::new(0.0, 0.0), 4.0, 0.0, Direction::CounterClockwise).unwrap(),
            );
            let sampled = circle.sample(Sampling::Count(50)).unwrap();
            VicinitySweep::new(
                circle,
                sampled,
                ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
                SweepConfig {
                    laps: 1,
                    max_steps,
                    ..Default::default()
                },
            )
        };
        assert_eq!(one.steps, steps);
        let sweep = tight(budget).unwrap();
        assert_eq!(sweep.evaluate(0.5).unwrap(), one);
        // The second diameter needs about as many steps again.
        match sweep.sweep(0.5, 0.55, 2) {
            Err(SweepError::Simulation {
                diameter,
                source: SimulationError::StepLimit { max_steps },
            }) => assert_eq!((diameter, max_steps), (0.55, budget)),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            tight(0),
            Err(SweepError::CountOutOfRange {
                field: SweepField::MaxSteps,
                ..
            })
        ));
    }

    #[test]
    fn recommendation_meets_its_tolerance() {
        let sweep = circle_sweep(2);
        let ends = sweep.sweep(0.3, 1.5, 2).unwrap();
        let speed = 0.25;
        // Aim at a lap between the two ends.
        let wanted = 0.5 * (ends[0].laps.mean_length + ends[1].laps.mean_length) / speed;
        let rec = sweep
            .recommend(LapTimeTarget::new(speed, wanted, 0.3, 1.5))
            .unwrap();
        assert!(rec.relative_error.abs() <= DEFAULT_TOLERANCE);
        assert!(rec.diameter > 0.3 && rec.diameter < 1.5);
        assert!(rec.evaluations.len() >= 3);
        assert_eq!(rec.lap_time, rec.lap_length / speed);
        // The reported point is a genuine simulation of that diameter.
        let again = sweep.evaluate(rec.diameter).unwrap();
        assert_eq!(again.laps.mean_length, rec.lap_length);
    }

    #[test]
    fn unreachable_target_reports_the_achievable_range() {
        let err = circle_sweep(1)
            .recommend(LapTimeTarget::new(0.3, 1.0, 0.3, 1.5))
            .unwrap_err();
        match err {
            SweepError::Unreachable {
                min_lap_time,
                max_lap_time,
                ..
            } => {
                assert!(min_lap_time > 1.0 && max_lap_time > min_lap_time);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_settings_name_their_field() {
        let sweep = circle_sweep(1);
        let field = |r: Result<Recommendation, SweepError>| match r.unwrap_err() {
            SweepError::InvalidParameter { field, .. } => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            field(sweep.recommend(LapTimeTarget::new(0.0, 10.0, 0.3, 1.0))),
            SweepField::MeanSpeed
        );
        assert_eq!(
            field(sweep.recommend(LapTimeTarget::new(0.3, f64::NAN, 0.3, 1.0))),
            SweepField::LapTime
        );
        assert_eq!(
            field(sweep.recommend(LapTimeTarget::new(0.3, 10.0, -1.0, 1.0))),
            SweepField::MinDiameter
        );
        assert_eq!(
            field(sweep.recommend(LapTimeTarget::new(0.3, 10.0, 1.0, 0.5))),
            SweepField::MaxDiameter
        );
        let mut t = LapTimeTarget::new(0.3, 10.0, 0.3, 1.0);
        t.tolerance = 0.0;
        assert_eq!(field(sweep.recommend(t)), SweepField::Tolerance);
        assert!(matches!(
            sweep.sweep(0.3, 1.0, 0),
            Err(SweepError::CountOutOfRange {
                field: SweepField::Count,
                ..
            })
        ));
        let config = SweepConfig {
            laps: 0,
            ..Default::default()
        };
        let circle = Contour::Circle(
            Circle::new(Point2::new(0.0, 0.0), 1.0, 0.0, Direction::Clockwise).unwrap(),
        );
        let sampled = circle.sample(Sampling::Count(10)).unwrap();
        assert!(matches!(
            VicinitySweep::new(circle, sampled, ChaosSpec::from_key("x").unwrap(), config),
            Err(SweepError::CountOutOfRange {
                field: SweepField::Laps,
                ..
            })
        ));
    }
}

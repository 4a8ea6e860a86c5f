//! A vicinity-sweep request: lap figures against the vicinity diameter
//! (Fig. 11), and the diameter that meets a lap-time target (§5.3).

use std::sync::Arc;

use patrol_core::contour::{Contour, SampledContour};
use patrol_core::robot::sweep::{DEFAULT_TOLERANCE, MAX_MEAN_SPEED};
use patrol_core::robot::{
    DiameterAdaptation, LapTimeTarget, Recommendation, SimulationError, SweepConfig, SweepError,
    SweepField, SweepPoint, VicinitySweep,
};
use patrol_core::{ChaosSpec, NoProgress, Orientation, Progress, Vicinity};

use super::{
    DEFAULT_SWEEP_LAPS, DEFAULT_SWEEP_STEPS, MAX_SWEEP_LAPS, MAX_SWEEP_STEPS, invalid, member,
    robot_params, simulation_error,
};
use crate::domain::{Limits, Problems, chaos_spec, geometry};
use crate::error::{FieldError, ServiceError};
use crate::wire::OrientationWire;
use crate::wire::simulation::{SweepAdaptationWire, VicinitySweepRequest};

/// A vicinity-sweep request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    sweep: VicinitySweep,
    contour: Contour,
    sampled: Arc<SampledContour>,
    chaos: ChaosSpec,
    diameter_min: f64,
    diameter_max: f64,
    steps: u64,
    /// The mean speed lap times are computed with, m/s.
    pub mean_speed: Option<f64>,
    target: Option<LapTimeTarget>,
}

/// The results of a sweep.
#[derive(Debug, Clone)]
pub struct SweepOutput {
    /// Laps per diameter.
    pub laps: u64,
    /// The mean speed for lap times, m/s.
    pub mean_speed: Option<f64>,
    /// The swept diameters, in order.
    pub points: Vec<SweepPoint>,
    /// The recommendation, with a target.
    pub recommendation: Option<Recommendation>,
    /// The target lap time, seconds.
    pub target_lap_time: Option<f64>,
    /// RK4 steps taken by all the runs.
    pub steps: u64,
}

/// The request member a sweep setting comes from.
fn sweep_pointer(field: SweepField) -> &'static str {
    match field {
        SweepField::MeanSpeed => "/mean_speed",
        SweepField::LapTime => "/target_lap_time",
        SweepField::Tolerance => "/tolerance",
        SweepField::MinDiameter => "/diameter_min",
        SweepField::MaxDiameter => "/diameter_max",
        SweepField::Laps => "/laps",
        // The count of diameters and the budget of their runs are set by
        // `steps` (with the service's max_steps).
        SweepField::Count | SweepField::MaxSteps => "/steps",
    }
}

/// Maps a sweep error to the member at fault.
fn sweep_error(e: &SweepError) -> ServiceError {
    if let SweepError::Simulation {
        source: SimulationError::Stopped(_),
        ..
    } = e
    {
        return ServiceError::Cancelled;
    }
    let budget = "/steps";
    let error = match e {
        SweepError::InvalidParameter {
            field,
            value,
            allowed,
        } => {
            let pointer = sweep_pointer(*field);
            FieldError::new(
                pointer,
                format!(
                    "{} = {value} is not allowed: expected {allowed}",
                    member(pointer)
                ),
            )
        }
        SweepError::CountOutOfRange {
            field,
            got,
            min,
            max,
        } => {
            let pointer = sweep_pointer(*field);
            FieldError::new(
                pointer,
                format!(
                    "{} = {got} is out of range: expected {min} to {max}",
                    member(pointer)
                ),
            )
        }
        SweepError::Vicinity(v) => FieldError::new("/diameter_min", v.to_string()),
        SweepError::Simulation { diameter, source } => match source {
            SimulationError::StepLimit { max_steps } => FieldError::new(
                budget,
                format!(
                    "the runs need more than the service's max_steps = {max_steps} RK4 steps in all (spent at d = {diameter} m): ask for fewer steps or laps"
                ),
            ),
            other => {
                let f = simulation_error(other, "/laps");
                FieldError::new(f.pointer, format!("at d = {diameter} m: {}", f.detail))
            }
        },
        SweepError::Unreachable { .. } => FieldError::new("/target_lap_time", e.to_string()),
        SweepError::NotConverged { .. } => FieldError::new("/tolerance", e.to_string()),
    };
    invalid(error)
}

impl SweepSpec {
    /// Parses a request against the service limits.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(req: &VicinitySweepRequest, limits: &Limits) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        let geometry = geometry(
            &req.contour,
            req.samples,
            req.spacing,
            None,
            limits,
            &mut problems,
        );
        let chaos = problems.part("/chaos", chaos_spec(req.chaos.as_ref(), limits));
        let robot = robot_params(req.robot.as_ref(), false, &mut problems);
        let vicinity = req.vicinity.unwrap_or_default();
        let adaptation = match vicinity.adaptation {
            None | Some(SweepAdaptationWire::Fit) => DiameterAdaptation::Fit,
            Some(SweepAdaptationWire::Paper) => DiameterAdaptation::Paper,
        };
        let orientation = match vicinity.orientation.unwrap_or_default() {
            OrientationWire::Fixed => Orientation::Fixed,
            OrientationWire::Tangent => Orientation::Tangent,
        };
        let steps = req.steps.unwrap_or(DEFAULT_SWEEP_STEPS);
        if !(1..=MAX_SWEEP_STEPS).contains(&steps) {
            problems.push(
                "/steps",
                format!("steps = {steps} is out of range: expected 1 to {MAX_SWEEP_STEPS}"),
            );
        }
        let laps = req.laps.unwrap_or(DEFAULT_SWEEP_LAPS);
        if !(1..=MAX_SWEEP_LAPS).contains(&laps) {
            problems.push(
                "/laps",
                format!("laps = {laps} is out of range: expected 1 to {MAX_SWEEP_LAPS}"),
            );
        }
        let (min, max) = (req.diameter_min, req.diameter_max);
        let mut diameters_valid = true;
        for (pointer, d) in [("/diameter_min", min), ("/diameter_max", max)] {
            if let Err(e) = Vicinity::new(adaptation.with_diameter(d), orientation) {
                problems.push(pointer, e.to_string());
                diameters_valid = false;
            }
        }
        let needs_order = steps > 1 || req.target_lap_time.is_some();
        if diameters_valid && (max < min || (needs_order && max == min)) {
            problems.push(
                "/diameter_max",
                format!(
                    "diameter_max = {max} must be {} diameter_min = {min}",
                    if needs_order { "more than" } else { "at least" }
                ),
            );
        }
        if let Some(v) = req.mean_speed {
            if !(v.is_finite() && v > 0.0 && v <= MAX_MEAN_SPEED) {
                problems.push(
                    "/mean_speed",
                    format!(
                        "mean_speed = {v} is not allowed: expected a positive number of m/s up to {MAX_MEAN_SPEED:e}"
                    ),
                );
            }
        }
        let target = match (req.target_lap_time, req.mean_speed) {
            (Some(lap_time), Some(mean_speed)) => Some(LapTimeTarget {
                mean_speed,
                lap_time,
                min_diameter: min,
                max_diameter: max,
                tolerance: req.tolerance.unwrap_or(DEFAULT_TOLERANCE),
            }),
            (Some(_), None) => {
                problems.push(
                    "/mean_speed",
                    "missing field `mean_speed`: a target lap time needs the robot's mean speed in m/s",
                );
                None
            }
            (None, _) => {
                if req.tolerance.is_some() {
                    problems.push("/tolerance", "only used with a `target_lap_time`");
                }
                None
            }
        };
        let (Some((contour, sampled, _)), Some(chaos), Some(robot)) = (geometry, chaos, robot)
        else {
            return problems.finish(None);
        };
        if !problems.is_empty() {
            return problems.finish(None);
        }
        let sampled = Arc::new(sampled);
        let config = SweepConfig {
            adaptation,
            orientation,
            robot,
            laps,
            surveillance: None,
            max_steps: limits.max_steps,
        };
        let sweep = VicinitySweep::new(contour.clone(), Arc::clone(&sampled), chaos, config)
            .map_err(|e| sweep_error(&e))?;
        Ok(Self {
            sweep,
            contour,
            sampled,
            chaos,
            diameter_min: min,
            diameter_max: max,
            steps,
            mean_speed: req.mean_speed,
            target,
        })
    }

    /// Runs the sweep and, with a target, the search, all within
    /// `max_steps` RK4 steps: the search gets what the sweep left.
    /// CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] naming the member to change.
    pub fn compute(&self) -> Result<SweepOutput, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`SweepSpec::compute`], reporting the sweep and then each of the
    /// search's simulations as stages.
    ///
    /// # Errors
    /// As [`SweepSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<SweepOutput, ServiceError> {
        let points = self
            .sweep
            .sweep_with_progress(self.diameter_min, self.diameter_max, self.steps, progress)
            .map_err(|e| sweep_error(&e))?;
        let mut steps: u64 = points.iter().map(|p| p.steps).sum();
        let config = *self.sweep.config();
        let recommendation = match self.target {
            None => None,
            Some(target) => {
                let left = config.max_steps.saturating_sub(steps);
                let spent = || {
                    ServiceError::invalid(
                        "/steps",
                        format!(
                            "the sweep spent the service's max_steps = {} RK4 steps, leaving too few for the search: ask for fewer steps or laps",
                            config.max_steps
                        ),
                    )
                };
                if left == 0 {
                    return Err(spent());
                }
                let search = VicinitySweep::new(
                    self.contour.clone(),
                    Arc::clone(&self.sampled),
                    self.chaos,
                    SweepConfig {
                        max_steps: left,
                        ..config
                    },
                )
                .map_err(|_| spent())?;
                let rec = search
                    .recommend_with_progress(target, progress)
                    .map_err(|e| sweep_error(&e))?;
                steps += rec.evaluations.iter().map(|p| p.steps).sum::<u64>();
                Some(rec)
            }
        };
        Ok(SweepOutput {
            laps: config.laps,
            mean_speed: self.mean_speed,
            points,
            recommendation,
            target_lap_time: self.target.map(|t| t.lap_time),
            steps,
        })
    }
}

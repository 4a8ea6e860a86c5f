//! A detection-probability request: the fleet run once per derived secret
//! (or seed) with every robot's sensor, tallied point by point
//! ([`patrol_core::robot::detection`]), beside a deterministic sweep of the
//! same robots along the contour.

use std::sync::Arc;

use patrol_core::fleet::{robot_chaos, trial_chaos};
use patrol_core::robot::detection::{DetectionEstimate, DetectionTally, Z_95};
use patrol_core::robot::{
    FleetSimulation, FleetSimulationError, PointIdleness, RunConfig, SimulationError,
    TeamSurveillance,
};
use patrol_core::vicinity::MIN_DIAMETER;
use patrol_core::{
    Adaptation, ChaosSpec, Orientation, Plan, Planner, Progress, ValidatedSeeds, Vicinity,
};

use super::Output;
use super::fleet::FleetSimulationSpec;
use crate::domain::{Limits, Problems, chaos_error};
use crate::error::ServiceError;
use crate::wire::fleet::FleetDetectionRequest;

/// Trials when a request gives none.
pub const DEFAULT_DETECTION_TRIALS: u64 = 64;
/// Most trials in one request.
pub const MAX_DETECTION_TRIALS: u64 = 4096;
/// Most trials × boundary points in one request: each trial watches every
/// boundary point afresh, which the step budget does not count.
pub const MAX_POINT_TRIALS: u64 = 1 << 24;
/// Most trials × robots in one request: each trial builds every robot's
/// simulation afresh.
pub const MAX_ROBOT_TRIALS: u64 = 1 << 16;

/// A detection request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct DetectionSpec {
    /// The fleet, as a fleet simulation with the fleet's own generator.
    pub fleet: FleetSimulationSpec,
    /// The intruder's time unseen, seconds.
    pub tau: f64,
    /// Runs of the chaotic fleet.
    pub trials: u64,
    /// Each run's budget: the service's `max_steps` shared by the trials
    /// and the sweep.
    run: RunConfig,
    seeds: Arc<ValidatedSeeds>,
}

/// A detection estimate and the sweep beside it.
#[derive(Debug, Clone)]
pub struct DetectionOutput {
    /// The chaotic fleet's estimate.
    pub estimate: DetectionEstimate,
    /// The team's worst idleness, averaged over the trials, seconds.
    pub mean_worst_idleness: f64,
    /// The team's mean idleness, averaged over the trials, seconds.
    pub mean_idleness: f64,
    /// The ideal's worst idleness at the chaotic fleet's mean speed.
    pub ideal_worst_idleness: f64,
    /// The sweep's team figures.
    pub sweep: TeamSurveillance,
    /// The sweep's idleness at every boundary point.
    pub sweep_profile: Vec<PointIdleness>,
    /// RK4 steps taken by every robot of every run.
    pub steps: u64,
}

impl DetectionSpec {
    /// Parses a request: the fleet as a fleet simulation's (no
    /// `output_interval`: this samples no states), `tau` and `trials`.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(req: &FleetDetectionRequest, limits: &Limits) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        if req.robot.is_some_and(|r| r.output_interval.is_some()) {
            problems.push(
                "/robot/output_interval",
                "only used by simulations and their streams: this analysis samples no states",
            );
        }
        if !(req.tau.is_finite() && req.tau > 0.0) {
            problems.push(
                "/tau",
                format!(
                    "tau = {} is not allowed: expected a positive number of seconds",
                    req.tau
                ),
            );
        }
        let trials = req.trials.unwrap_or(DEFAULT_DETECTION_TRIALS);
        if !(1..=MAX_DETECTION_TRIALS).contains(&trials) {
            problems.push(
                "/trials",
                format!("trials = {trials} is out of range: expected 1 to {MAX_DETECTION_TRIALS}"),
            );
        }
        let fleet = match FleetSimulationSpec::parse(&req.simulation(), limits, Output::Stream) {
            Ok(fleet) => Some(fleet),
            Err(ServiceError::Invalid(errors)) => {
                problems.part("", Err::<(), _>(errors));
                None
            }
            Err(other) => return Err(other),
        };
        let Some(fleet) = fleet else {
            return problems.finish(None);
        };
        let points = fleet
            .simulation
            .surveillance()
            .map_or(0, |t| t.report.boundary_points);
        let robots = fleet.fleet.robots.len() as u64;
        // Each trial's robots reach their start indices along new orbits.
        let to_starts: u64 = fleet.fleet.robots.iter().map(|r| r.start.next_index).sum();
        if trials.saturating_mul(robots) > MAX_ROBOT_TRIALS {
            problems.push(
                "/trials",
                format!(
                    "trials × robots = {trials} × {robots} is more than {MAX_ROBOT_TRIALS}: ask for fewer trials"
                ),
            );
        } else if trials.saturating_mul(to_starts) > limits.max_iterations {
            problems.push(
                "/trials",
                format!(
                    "trials × the robots' start indices = {trials} × {to_starts} map iterations is more than the configured max_iterations = {}: ask for fewer trials or fewer samples",
                    limits.max_iterations
                ),
            );
        } else if trials.saturating_mul(points) > MAX_POINT_TRIALS {
            problems.push(
                "/trials",
                format!(
                    "trials × boundary points = {trials} × {points} is more than {MAX_POINT_TRIALS}: ask for fewer trials, or watch fewer points (a wider surveillance.spacing)"
                ),
            );
        }
        if !problems.is_empty() {
            return problems.finish(None);
        }
        let run = RunConfig {
            max_steps: (limits.max_steps / (trials + 1)).max(1),
            ..fleet.run
        };
        Ok(Self {
            fleet,
            tau: req.tau,
            trials,
            run,
            seeds: Arc::clone(&limits.seeds),
        })
    }

    /// Runs the trials and the sweep. CPU-bound: call it off the async
    /// threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] when a robot stalls or a run spends its
    /// share of the step budget, naming the member; [`ServiceError::Cancelled`]
    /// when `progress` asks to stop.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<DetectionOutput, ServiceError> {
        let shared = &self.fleet.fleet.shared;
        let fleet_chaos = shared.plan.chaos();
        let mut tally = DetectionTally::new(self.tau)
            .map_err(|e| ServiceError::invalid("/tau", e.to_string()))?;
        let (mut worst, mut mean, mut speed, mut steps) = (0.0, 0.0, 0.0, 0u64);
        for n in 0..self.trials {
            progress.stage(&format!("detection, trial {} of {}", n + 1, self.trials));
            let trial = trial_chaos(fleet_chaos, n, &self.seeds).map_err(|e| {
                ServiceError::invalid(
                    "/chaos",
                    format!("trial {n}'s generator: {}", chaos_error(&e).detail),
                )
            })?;
            let planners = self.planners(|_, id| robot_chaos(&trial, id, &self.seeds), None)?;
            let (team, profile, taken) = self.run(planners, progress)?;
            tally
                .add(&profile)
                .map_err(|e| ServiceError::Internal(format!("detection tally: {e}")))?;
            worst += team.report.worst_idleness;
            mean += team.report.mean_idleness;
            speed += team.mean_speed;
            steps += taken;
        }
        progress.stage("detection, the sweep");
        let micrometre = Vicinity::new(
            Adaptation::Fit {
                diameter: MIN_DIAMETER,
            },
            Orientation::Fixed,
        )
        .map_err(|e| ServiceError::Internal(format!("the sweep's vicinity: {e}")))?;
        let planners = self.planners(
            |i, _| Ok(*self.fleet.fleet.robots[i].plan.chaos()),
            Some(micrometre),
        )?;
        let (sweep, sweep_profile, taken) = self.run(planners, progress)?;
        steps += taken;
        let estimate = tally
            .estimate(Z_95)
            .ok_or_else(|| ServiceError::Internal("a detection estimate of no trial".into()))?;
        let n = self.trials as f64;
        let k = self.fleet.fleet.robots.len() as f64;
        let mean_speed = speed / n;
        let uncovered = (shared.curve.perimeter() - 2.0 * sweep.report.sensor_range * k).max(0.0);
        Ok(DetectionOutput {
            estimate,
            mean_worst_idleness: worst / n,
            mean_idleness: mean / n,
            ideal_worst_idleness: uncovered / (k * mean_speed),
            sweep,
            sweep_profile,
            steps,
        })
    }

    /// The fleet's robots from their starts, each with the generator
    /// `chaos` gives for its index and id, in the fleet's vicinity or
    /// `vicinity`.
    fn planners(
        &self,
        chaos: impl Fn(usize, &str) -> Result<ChaosSpec, patrol_core::ChaosError>,
        vicinity: Option<Vicinity>,
    ) -> Result<Vec<Planner>, ServiceError> {
        let shared = &self.fleet.fleet.shared;
        let vicinity = vicinity.unwrap_or_else(|| shared.plan.vicinity());
        self.fleet
            .fleet
            .robots
            .iter()
            .enumerate()
            .map(|(i, robot)| {
                let chaos = chaos(i, &robot.id).map_err(|e| {
                    ServiceError::invalid(
                        format!("/robots/{i}/id"),
                        format!("this robot's seed in a trial {}", chaos_error(&e).detail),
                    )
                })?;
                let plan = Plan::new(Arc::clone(shared.plan.shared_contour()), vicinity, chaos);
                let start = plan
                    .state_at(robot.start.next_index)
                    .map_err(|e| ServiceError::Internal(format!("a robot's start: {e}")))?;
                Ok(plan.waypoints_from(start))
            })
            .collect()
    }

    /// A run's failure as the member at fault; a spent budget says that
    /// the trials share it.
    fn run_error(&self, e: &FleetSimulationError) -> ServiceError {
        match e {
            FleetSimulationError::Robot {
                error: SimulationError::StepLimit { max_steps },
                ..
            } => ServiceError::invalid(
                self.fleet.end_pointer,
                format!(
                    "a run did not meet its end condition within {max_steps} RK4 steps a robot (the service's max_steps shared by {} trials, the sweep and {} robots): ask for fewer trials or a shorter run",
                    self.trials,
                    self.fleet.fleet.robots.len()
                ),
            ),
            other => self.fleet.run_error(other),
        }
    }

    /// One run of the fleet: the team's figures, its idleness profile and
    /// the steps it took.
    fn run(
        &self,
        planners: Vec<Planner>,
        progress: &mut dyn Progress,
    ) -> Result<(TeamSurveillance, Vec<PointIdleness>, u64), ServiceError> {
        let mut fleet = FleetSimulation::new(
            planners,
            self.fleet.curve(),
            self.fleet.robot,
            self.run,
            self.fleet.separation,
        )
        .map_err(|e| self.run_error(&e))?;
        fleet
            .run_to_end_with_progress(progress)
            .map_err(|e| self.run_error(&e))?;
        let team = fleet
            .surveillance()
            .ok_or_else(|| ServiceError::Internal("a detection run without a sensor".into()))?;
        let profile = fleet
            .surveillance_profile()
            .ok_or_else(|| ServiceError::Internal("a detection run without a sensor".into()))?;
        Ok((team, profile, fleet.robot_steps()))
    }
}

//! The fleet use cases: k robots' finite plans on one contour, each with a
//! cursor sealed for its robot that continues its single-robot plan
//! (HTTP's `POST /v1/fleet/plans`, gRPC's `PlanFleet` and `patrol fleet`
//! all go through [`plan`]), and the fleet simulated on one clock
//! ([`simulate`], and [`FleetSimulationSource`] for its stream).

use std::time::SystemTime;

use patrol_core::fleet::FleetPlanner;
use patrol_core::robot::{FleetSample, FleetSimulation};
use patrol_core::{Planner, Progress, Waypoint};

use super::exec::{Effort, blocking};
use super::stream::{BatchSource, Ending};
use super::{AppState, Call};
use crate::cursor::KeyRing;
use crate::domain::fleet::FleetSpec;
use crate::domain::plan::{Finiteness, Length, PlanOutput};
use crate::domain::simulation::{
    DetectionOutput, DetectionSpec, FleetSimulationOutput, FleetSimulationSpec, Output,
};
use crate::domain::{Limits, MAX_INDEX};
use crate::error::ServiceError;
use crate::session;
use crate::wire::fleet::{FleetDetectionRequest, FleetPlanRequest, FleetSimulationRequest};

/// Validates and computes a fleet request; with `keys`, each robot's `next`
/// carries a cursor sealed for the robot's id. CPU-bound.
///
/// # Errors
/// As the handler's.
pub fn plan(
    request: &FleetPlanRequest,
    limits: &Limits,
    keys: Option<&KeyRing>,
    now: SystemTime,
) -> Result<(FleetSpec, Vec<PlanOutput>), ServiceError> {
    let spec = FleetSpec::parse(request, limits, Finiteness::Finite)?;
    let mut outputs = spec.compute()?;
    if let Some(keys) = keys {
        for (robot, out) in spec.robots.iter().zip(&mut outputs) {
            out.cursor = Some(session::seal_plan_cursor(
                keys,
                &robot.id,
                &session::plan_bytes(&robot.request),
                out.next,
                None,
                now,
            )?);
        }
    }
    Ok((spec, outputs))
}

/// The waypoints of a fleet's robots in time order: each round holds every
/// robot's next waypoint, in the robots' order; `count` rounds, or endless.
#[derive(Debug)]
pub struct FleetSource {
    fleet: FleetPlanner,
    rows: Vec<Vec<Waypoint>>,
    remaining: Option<u64>,
}

/// One waypoint of a fleet's stream: robot `robot` (its index in the
/// fleet) and its waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetWaypoint {
    /// The robot's index in the fleet.
    pub robot: usize,
    /// The waypoint.
    pub waypoint: Waypoint,
}

impl FleetSource {
    /// The waypoints `spec` asks for.
    pub fn new(spec: &FleetSpec) -> Self {
        Self {
            fleet: FleetPlanner::new(
                spec.robots
                    .iter()
                    .map(|r| r.plan.waypoints_from(r.start))
                    .collect(),
            ),
            rows: vec![Vec::new(); spec.robots.len()],
            remaining: match spec.shared.length {
                Length::Count(n) => Some(n),
                Length::Endless => None,
            },
        }
    }

    /// The robots' planners, after the waypoints produced so far.
    pub fn planners(&self) -> &[Planner] {
        self.fleet.planners()
    }
}

impl BatchSource for FleetSource {
    type Item = FleetWaypoint;

    fn fill(&mut self, batch: &mut Vec<FleetWaypoint>, max: usize) -> Option<Ending> {
        let k = self.rows.len();
        let mut rounds = (max / k).max(1) as u64;
        if let Some(left) = self.remaining {
            rounds = rounds.min(left);
        }
        if self
            .fleet
            .planners()
            .iter()
            .any(|p| p.state().next_index.saturating_add(rounds) > MAX_INDEX + 1)
        {
            return Some(Ending::Failed(ServiceError::invalid(
                "/count",
                format!(
                    "a robot's stream reached waypoint index {MAX_INDEX}, the largest a plan numbers exactly; start a new plan"
                ),
            )));
        }
        let failure = self.fleet.fill(rounds as usize, &mut self.rows).err();
        let produced = self.rows.iter().map(Vec::len).min().unwrap_or(0);
        for step in 0..produced {
            for (robot, row) in self.rows.iter().enumerate() {
                batch.push(FleetWaypoint {
                    robot,
                    waypoint: row[step],
                });
            }
        }
        if let Some((_, e)) = failure {
            return Some(Ending::Failed(ServiceError::invalid(
                "/chaos",
                e.to_string(),
            )));
        }
        if let Some(left) = self.remaining.as_mut() {
            *left -= rounds;
            if *left == 0 {
                return Some(Ending::Finished);
            }
        }
        None
    }
}

/// A fleet simulation run to its end, as one response.
pub struct FleetSimulated {
    /// The validated request.
    pub spec: FleetSimulationSpec,
    /// Every robot's trajectory, laps and report, and the fleet's figures.
    pub output: FleetSimulationOutput,
}

impl Effort for FleetSimulated {
    fn simulated_steps(&self) -> u64 {
        self.output.report.robots.iter().map(|r| r.steps).sum()
    }
}

/// Simulates a fleet to its end, within the response caps.
///
/// # Errors
/// The request's validation errors; a stalled robot, a spent step budget or
/// a passed cap, naming the member to change and the robot;
/// [`ServiceError::Cancelled`] when `progress` asks to stop.
pub fn simulate(
    request: &FleetSimulationRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<FleetSimulated, ServiceError> {
    let spec = FleetSimulationSpec::parse(request, limits, Output::Response)?;
    let output = spec.compute_with_progress(progress)?;
    Ok(FleetSimulated { spec, output })
}

/// A detection estimate with the request it answers.
pub struct Detected {
    /// The validated request.
    pub spec: DetectionSpec,
    /// The estimate and the sweep beside it.
    pub output: DetectionOutput,
}

impl Effort for Detected {
    fn simulated_steps(&self) -> u64 {
        self.output.steps
    }
}

/// Estimates a fleet's detection probability over its trials, beside a
/// deterministic sweep.
///
/// # Errors
/// As [`simulate`]'s, for the trials' runs.
pub fn detection(
    request: &FleetDetectionRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<Detected, ServiceError> {
    let spec = DetectionSpec::parse(request, limits)?;
    let output = spec.compute_with_progress(progress)?;
    Ok(Detected { spec, output })
}

/// Validates a fleet simulation to be streamed (no response caps), off the
/// async threads.
///
/// # Errors
/// The request's validation errors.
pub async fn open_simulation_stream(
    state: &AppState,
    call: &Call,
    request: FleetSimulationRequest,
) -> Result<FleetSimulationSpec, ServiceError> {
    let limits = state.limits().clone();
    blocking(call, move |_| {
        FleetSimulationSpec::parse(&request, &limits, Output::Stream)
    })
    .await
}

/// A fleet simulation's states in time order.
#[derive(Debug)]
pub struct FleetSimulationSource<'a> {
    spec: &'a FleetSimulationSpec,
    simulation: FleetSimulation,
}

impl<'a> FleetSimulationSource<'a> {
    /// The run `spec` describes.
    pub fn new(spec: &'a FleetSimulationSpec) -> Self {
        Self {
            spec,
            simulation: spec.simulation.clone(),
        }
    }

    /// The fleet, after the last state produced.
    pub fn simulation(&self) -> &FleetSimulation {
        &self.simulation
    }
}

impl BatchSource for FleetSimulationSource<'_> {
    type Item = FleetSample;

    fn fill(&mut self, batch: &mut Vec<FleetSample>, max: usize) -> Option<Ending> {
        while batch.len() < max {
            match self.simulation.next() {
                Some(Ok(sample)) => batch.push(sample),
                Some(Err(e)) => return Some(Ending::Failed(self.spec.run_error(&e))),
                None => return Some(Ending::Finished),
            }
        }
        None
    }
}

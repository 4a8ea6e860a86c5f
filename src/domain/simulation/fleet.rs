//! A fleet simulation request: the robots of a fleet plan
//! ([`crate::domain::fleet`]) under the Lee law on one clock, optionally
//! kept apart, watching the boundary as a team.

use patrol_core::contour::{Contour, MAX_COORDINATE};
use patrol_core::robot::{
    Dropout, FleetReport, FleetSimulation, FleetSimulationError, LapMetrics, LapSummary,
    RobotParams, RobotSample, RunConfig, SeparationConfig, SimulationError,
};
use patrol_core::{NoProgress, Progress, Waypoint};

use super::{
    DEFAULT_LAPS, SAMPLES_PER_REPORT, end_condition, robot_params, run_config, simulation_error,
};
use crate::domain::fleet::{FleetRobot, FleetSpec};
use crate::domain::plan::Finiteness;
use crate::domain::{Limits, Problems};
use crate::error::{FieldError, ServiceError};
use crate::wire::fleet::FleetSimulationRequest;

use super::Output;

/// A fleet simulation request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct FleetSimulationSpec {
    /// The fleet: shared contour and vicinity, each robot's plan and start.
    pub fleet: FleetSpec,
    /// The fleet simulation, validated and not started.
    pub simulation: FleetSimulation,
    /// The robot every member is.
    pub robot: RobotParams,
    /// How each robot runs (every robot's end, the team's sensor).
    pub run: RunConfig,
    /// The separation kept or watched.
    pub separation: Option<SeparationConfig>,
    /// The robots scheduled to drop out, in the request's order.
    pub dropouts: Vec<Dropout>,
    /// Pointer of the end condition.
    pub(super) end_pointer: &'static str,
    /// Most states and waypoints in a response, over all robots.
    max_samples: u64,
    max_waypoints: u64,
}

/// A finished fleet simulation.
#[derive(Debug, Clone)]
pub struct FleetSimulationOutput {
    /// Each robot's sampled states, in fleet order.
    pub samples: Vec<Vec<RobotSample>>,
    /// Each robot's completed laps.
    pub laps: Vec<Vec<LapMetrics>>,
    /// Each robot's figures over its completed laps.
    pub summaries: Vec<Option<LapSummary>>,
    /// Each robot's waypoints reached.
    pub waypoints: Vec<Vec<Waypoint>>,
    /// The fleet's figures.
    pub report: FleetReport,
    /// The output interval used, seconds.
    pub output_interval: f64,
}

impl FleetSimulationSpec {
    /// Parses a request against the service limits: the fleet's members as
    /// a fleet plan's, the robot and end as a simulation's (no initial
    /// pose: each robot starts on its own sample), `min_separation` and
    /// `keep_separation`. For a response, what can be known before running
    /// is checked against the output caps, over all robots.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(
        req: &FleetSimulationRequest,
        limits: &Limits,
        output: Output,
    ) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        let fleet = match FleetSpec::parse(&req.fleet_plan(), limits, Finiteness::MayBeEndless) {
            Ok(fleet) => Some(fleet),
            Err(ServiceError::Invalid(errors)) => {
                problems.part("", Err::<(), _>(errors));
                None
            }
            Err(other) => return Err(other),
        };
        if req.robot.is_some_and(|r| r.initial_pose.is_some()) {
            problems.push(
                "/robot/initial_pose",
                "the robots of a fleet start at rest on their own samples (see `robots[].offset`): an initial pose cannot be given",
            );
        }
        let robot = robot_params(req.robot.as_ref(), true, &mut problems);
        let end = end_condition(req.end.as_ref(), &mut problems);
        let separation = separation(req, &mut problems);
        let dropouts = fleet
            .as_ref()
            .and_then(|fleet| dropouts(req, &fleet.robots, &mut problems));
        let (Some(fleet), Some(robot), Some((end, end_pointer)), Some(separation), Some(dropouts)) =
            (fleet, robot, end, separation, dropouts)
        else {
            return problems.finish(None);
        };
        if !problems.is_empty() {
            return problems.finish(None);
        }
        let run = run_config(end, req.robot.as_ref(), req.surveillance.as_ref(), limits);
        let planners = fleet
            .robots
            .iter()
            .map(|r| r.plan.waypoints_from(r.start))
            .collect();
        let simulation =
            FleetSimulation::new(planners, &fleet.shared.curve, robot, run, separation)
                .and_then(|sim| {
                    if dropouts.is_empty() {
                        Ok(sim)
                    } else {
                        sim.with_dropouts(&dropouts, req.respread.unwrap_or(true))
                    }
                })
                .map_err(|e| {
                    ServiceError::Invalid(vec![fleet_error(&e, &fleet.robots, end_pointer)])
                })?;
        let spec = Self {
            fleet,
            simulation,
            robot,
            run,
            separation,
            dropouts,
            end_pointer,
            max_samples: limits.max_samples_out,
            max_waypoints: limits.max_count,
        };
        if output == Output::Response {
            spec.check_caps(req, limits)?;
        }
        Ok(spec)
    }

    fn check_caps(
        &self,
        req: &FleetSimulationRequest,
        limits: &Limits,
    ) -> Result<(), ServiceError> {
        let k = self.fleet.robots.len() as u64;
        let p = self.fleet.shared.plan.contour().len() as u64;
        let stream_instead = "or stream it from /v1/fleet/simulations/stream";
        let end = req.end.unwrap_or_default();
        let each = match (end.laps, end.waypoints) {
            (Some(laps), _) => Some(laps.saturating_mul(p)),
            (None, Some(n)) => Some(n),
            (None, None) if end.duration.is_none() => Some(DEFAULT_LAPS * p),
            (None, None) => None,
        };
        if let Some(n) = each
            .map(|n| n.saturating_mul(k))
            .filter(|&n| n > limits.max_count)
        {
            return Err(ServiceError::invalid(
                self.end_pointer,
                format!(
                    "the {k} robots reach {n} waypoints in all, more than the {} a fleet simulation response lists (the service's max_count): ask for less, {stream_instead}",
                    limits.max_count
                ),
            ));
        }
        if let Some(duration) = end.duration {
            let dt = self.simulation.robots()[0].params().dt();
            let every = (self.simulation.robots()[0].output_interval() / dt).round() as u64;
            let last = (duration / dt).ceil() as u64;
            let states = ((last.max(1) - 1) / every.max(1) + 2).saturating_mul(k);
            if states > limits.max_samples_out {
                return Err(ServiceError::invalid(
                    self.end_pointer,
                    format!(
                        "the {k} robots sample {states} states in all, more than the {} a fleet simulation response holds (the service's max_samples_out): raise robot.output_interval, shorten it, {stream_instead}",
                        limits.max_samples_out
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Maps a failure of the run to the member at fault, naming the robot.
    pub fn run_error(&self, e: &FleetSimulationError) -> ServiceError {
        match e {
            FleetSimulationError::Stopped(_) => ServiceError::Cancelled,
            other => ServiceError::Invalid(vec![fleet_error(
                other,
                &self.fleet.robots,
                self.end_pointer,
            )]),
        }
    }

    /// Runs the fleet, collecting its states, within the output caps.
    /// CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] when a robot stalls, the step budget is
    /// spent, or the run would pass the caps; [`ServiceError::Cancelled`]
    /// when `progress` asks to stop.
    pub fn compute(&self) -> Result<FleetSimulationOutput, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`FleetSimulationSpec::compute`], reporting progress every
    /// [`SAMPLES_PER_REPORT`] samples.
    ///
    /// # Errors
    /// As [`FleetSimulationSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<FleetSimulationOutput, ServiceError> {
        progress.stage("fleet simulation");
        let k = self.fleet.robots.len();
        let mut sim = self.simulation.clone();
        let mut samples: Vec<Vec<RobotSample>> = vec![Vec::new(); k];
        let mut taken = 0u64;
        let over = |what: String| {
            ServiceError::invalid(
                self.end_pointer,
                format!(
                    "the run would {what}: raise robot.output_interval, ask for less, or stream it from /v1/fleet/simulations/stream"
                ),
            )
        };
        while let Some(sample) = sim.next_sample_with_progress(progress) {
            let sample = sample.map_err(|e| self.run_error(&e))?;
            if taken == self.max_samples {
                return Err(over(format!(
                    "sample more than the {} states a fleet simulation response holds (the service's max_samples_out)",
                    self.max_samples
                )));
            }
            let reached: u64 = sim.robots().iter().map(|r| r.waypoints_reached()).sum();
            if reached > self.max_waypoints {
                return Err(over(format!(
                    "reach more than the {} waypoints a fleet simulation response lists (the service's max_count)",
                    self.max_waypoints
                )));
            }
            samples[sample.robot].push(sample.sample);
            taken += 1;
            if taken % SAMPLES_PER_REPORT as u64 == 0 {
                let (done, total) = sim.progress();
                progress.report(done, total);
                if progress.should_stop() {
                    return Err(ServiceError::Cancelled);
                }
            }
        }
        let (done, total) = sim.progress();
        progress.report(done, total);
        let report = sim.report();
        let waypoints = self
            .fleet
            .robots
            .iter()
            .zip(&report.robots)
            .map(|(robot, r)| {
                robot
                    .plan
                    .waypoints_from(robot.start)
                    .take(r.waypoints_reached as usize)
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| ServiceError::invalid("/chaos", e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(FleetSimulationOutput {
            samples,
            laps: (0..k).map(|i| sim.laps(i).to_vec()).collect(),
            summaries: (0..k).map(|i| sim.lap_summary(i)).collect(),
            waypoints,
            output_interval: sim.robots()[0].output_interval(),
            report,
        })
    }

    /// Whether the request scheduled drop-outs (then its figures come in
    /// phases).
    pub fn has_dropouts(&self) -> bool {
        !self.dropouts.is_empty()
    }

    /// The robots' ids, in fleet order.
    pub fn ids(&self) -> impl Iterator<Item = &str> {
        self.fleet.robots.iter().map(|r| r.id.as_str())
    }

    /// The contour curve.
    pub fn curve(&self) -> &Contour {
        &self.fleet.shared.curve
    }
}

/// The separation settings, checked.
fn separation(
    req: &FleetSimulationRequest,
    problems: &mut Problems,
) -> Option<Option<SeparationConfig>> {
    match (req.min_separation, req.keep_separation) {
        (None, None) => Some(None),
        (None, Some(_)) => {
            problems.push(
                "/keep_separation",
                "keep_separation needs min_separation: give the distance to keep",
            );
            None
        }
        (Some(d), keep) => {
            if d.is_finite() && d > 0.0 && d <= MAX_COORDINATE {
                Some(Some(SeparationConfig {
                    min_separation: d,
                    keep: keep.unwrap_or(true),
                }))
            } else {
                problems.push(
                    "/min_separation",
                    format!(
                        "min_separation = {d} is not allowed: expected a positive number of metres up to {MAX_COORDINATE:e}"
                    ),
                );
                None
            }
        }
    }
}

/// The drop-outs, checked against the fleet's robots: each names one of
/// them at most once, at a positive time, and one robot at least stays.
fn dropouts(
    req: &FleetSimulationRequest,
    robots: &[FleetRobot],
    problems: &mut Problems,
) -> Option<Vec<Dropout>> {
    let Some(wanted) = &req.dropouts else {
        if req.respread.is_some() {
            problems.push(
                "/respread",
                "respread needs dropouts: name the robots that drop out",
            );
            return None;
        }
        return Some(Vec::new());
    };
    let before = problems.len();
    let mut first_at: Vec<Option<usize>> = vec![None; robots.len()];
    let mut dropouts = Vec::with_capacity(wanted.len());
    for (n, d) in wanted.iter().enumerate() {
        match robots.iter().position(|r| r.id == d.id) {
            None => problems.push(
                format!("/dropouts/{n}/id"),
                format!(
                    "the fleet has no robot {:?}: a drop-out names one of robots[].id",
                    d.id
                ),
            ),
            Some(i) => match first_at[i] {
                Some(m) => problems.push(
                    format!("/dropouts/{n}/id"),
                    format!("robot {:?} already drops out at dropouts[{m}]", d.id),
                ),
                None => {
                    first_at[i] = Some(n);
                    dropouts.push(Dropout {
                        robot: i,
                        time: d.at,
                    });
                }
            },
        }
        if !(d.at.is_finite() && d.at > 0.0) {
            problems.push(
                format!("/dropouts/{n}/at"),
                format!(
                    "at = {} is not allowed: expected a positive number of seconds",
                    d.at
                ),
            );
        }
    }
    if !wanted.is_empty() && first_at.iter().all(Option::is_some) {
        problems.push(
            "/dropouts",
            format!(
                "all {} robots drop out: at least one must stay on duty",
                robots.len()
            ),
        );
    }
    (problems.len() == before).then_some(dropouts)
}

/// A fleet's error as the member at fault, naming the robot.
fn fleet_error(e: &FleetSimulationError, robots: &[FleetRobot], end: &str) -> FieldError {
    let id = |i: usize| robots.get(i).map_or("?", |r| r.id.as_str());
    match e {
        FleetSimulationError::RobotCount(_) => FieldError::new("/robots", e.to_string()),
        FleetSimulationError::Separation(_) => FieldError::new("/min_separation", e.to_string()),
        FleetSimulationError::InitialPose => FieldError::new("/robot/initial_pose", e.to_string()),
        FleetSimulationError::StartTooClose {
            robots: (i, j),
            distance,
            min_separation,
        } => FieldError::new(
            "/min_separation",
            format!(
                "robots {:?} and {:?} start {distance} m apart, closer than min_separation = {min_separation} m: ask for less, or move them apart with `robots[].offset`",
                id(*i),
                id(*j)
            ),
        ),
        FleetSimulationError::Robot {
            robot,
            error,
            held_steps,
        } => {
            let field = match error {
                SimulationError::StepLimit { max_steps } => FieldError::new(
                    end,
                    format!(
                        "the end condition was not met within {max_steps} RK4 steps a robot (the service's max_steps shared by {} robots): ask for less, or take a larger dt",
                        robots.len()
                    ),
                ),
                other => simulation_error(other, end),
            };
            let mut detail = format!("robot {:?}: {}", id(*robot), field.detail);
            if *held_steps > 0 {
                detail.push_str(&format!(
                    " (the separation keeper held it for {held_steps} steps)"
                ));
            }
            FieldError::new(field.pointer, detail)
        }
        FleetSimulationError::Surveillance(error) => simulation_error(error, end),
        FleetSimulationError::DropoutRobot { index, .. }
        | FleetSimulationError::DropoutTwice { index, .. } => {
            FieldError::new(format!("/dropouts/{index}/id"), e.to_string())
        }
        FleetSimulationError::DropoutTime { index, .. } => {
            FieldError::new(format!("/dropouts/{index}/at"), e.to_string())
        }
        FleetSimulationError::EveryRobotDropsOut(_) => FieldError::new("/dropouts", e.to_string()),
        FleetSimulationError::Stopped(_) => FieldError::new("", e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::simulation::SimulationSpec;
    use crate::wire::json::parse_json;
    use crate::wire::simulation::SimulationRequest;

    fn parse(json: &str) -> Result<FleetSimulationSpec, ServiceError> {
        let req: FleetSimulationRequest = parse_json(json.as_bytes()).unwrap();
        FleetSimulationSpec::parse(&req, &Limits::default(), Output::Response)
    }

    fn pointers(e: ServiceError) -> Vec<String> {
        match e {
            ServiceError::Invalid(errors) => errors.into_iter().map(|e| e.pointer).collect(),
            other => panic!("{other:?}"),
        }
    }

    const CIRCLE: &str =
        r#""contour":{"type":"circle","radius":5},"samples":40,"vicinity":{"diameter":1.2}"#;

    #[test]
    fn a_robot_starting_on_sample_zero_is_the_single_simulation_of_its_seed() {
        let spec = parse(&format!(
            r#"{{{CIRCLE},"robots":[{{"id":"a"}},{{"id":"b"}}],"end":{{"laps":1}},"robot":{{"output_interval":0.5}}}}"#
        ))
        .unwrap();
        let out = spec.compute().unwrap();
        // Robot a starts at offset 0: the single-robot simulation of its
        // derived seed is its own, bit for bit.
        let seed = spec.fleet.robots[0].seed.unwrap();
        let single: SimulationRequest = parse_json(
            format!(
                r#"{{{CIRCLE},"chaos":{{"seed":{{"x":{},"y":{}}}}},"end":{{"laps":1}},"robot":{{"output_interval":0.5}}}}"#,
                seed.x, seed.y
            )
            .as_bytes(),
        )
        .unwrap();
        let alone = SimulationSpec::parse(&single, &Limits::default(), Output::Response)
            .unwrap()
            .compute()
            .unwrap();
        assert_eq!(out.samples[0], alone.samples);
        assert_eq!(out.laps[0], alone.laps);
        assert_eq!(out.waypoints[0], alone.waypoints);
        assert_eq!(out.report.robots[0], alone.report);
        // Robot b starts half a lap on.
        assert_eq!(out.samples[1][0].target_index, 20);
        assert_eq!(out.waypoints[1][0].index, 20);
        assert_eq!(out.waypoints[1].len(), 40);
    }

    #[test]
    fn bad_fleet_simulations_name_their_member() {
        for (rest, expected) in [
            (r#""robots":[]"#, vec!["/robots"]),
            (r#""robots":[{"id":"a"},{"id":"a"}]"#, vec!["/robots/1/id"]),
            (
                r#""robots":[{"id":"a"}],"robot":{"initial_pose":{"x":0,"y":0,"theta":0}}"#,
                vec!["/robot/initial_pose"],
            ),
            (
                r#""robots":[{"id":"a"}],"min_separation":-1"#,
                vec!["/min_separation"],
            ),
            (
                r#""robots":[{"id":"a"}],"keep_separation":true"#,
                vec!["/keep_separation"],
            ),
            (
                r#""robots":[{"id":"a","offset":40}],"robot":{"k1":0},"end":{"laps":0}"#,
                vec!["/robots/0/offset", "/robot/k1", "/end/laps"],
            ),
            // 40 samples: robots 0.785 m apart.
            (
                r#""robots":[{"id":"a"},{"id":"b","offset":0.8}],"min_separation":1"#,
                vec!["/min_separation"],
            ),
            // 2 robots × 1,300 laps × 40 waypoints pass max_count.
            (
                r#""robots":[{"id":"a"},{"id":"b"}],"end":{"laps":1300}"#,
                vec!["/end/laps"],
            ),
        ] {
            let e = parse(&format!("{{{CIRCLE},{rest}}}")).unwrap_err();
            assert_eq!(pointers(e), expected, "{rest}");
        }
        let e = parse(&format!(
            r#"{{{CIRCLE},"robots":[{{"id":"a"}},{{"id":"bravo","offset":0.8}}],"min_separation":1}}"#
        ))
        .unwrap_err();
        assert!(e.to_string().contains(r#""a" and "bravo""#), "{e}");
    }
}

//! Validated simulation, surveillance and vicinity-sweep requests, and their
//! results from the core.
//!
//! Each spec holds the core object already built (a [`Simulation`] not yet
//! started, a [`VicinitySweep`]), so everything the core checks up front has
//! been checked when parsing ends; what only a run can tell (a stalled
//! robot, a step budget spent, an output cap passed) is reported by
//! `compute`, with the pointer of the member to change.

use std::sync::Arc;

use patrol_core::contour::{Contour, SampledContour};
use patrol_core::robot::simulation::DEFAULT_OUTPUT_INTERVAL;
use patrol_core::robot::sweep::{DEFAULT_TOLERANCE, MAX_MEAN_SPEED};
use patrol_core::robot::{
    DiameterAdaptation, EndCondition, InitialPose, LapMetrics, LapSummary, LapTimeTarget, Pose,
    Recommendation, RobotConfig, RobotParams, RobotSample, RunConfig, Simulation, SimulationError,
    SimulationReport, SurveillanceConfig, SurveillanceReport, SweepConfig, SweepError, SweepPoint,
    VicinitySweep,
};
use patrol_core::{ChaosSpec, NoProgress, Orientation, Plan, Progress, Vicinity, Waypoint};

use super::{Limits, Problems, chaos_spec, geometry, pointer_from_field};
use crate::error::{FieldError, ServiceError};
use crate::wire::simulation::{
    EndWire, RobotWire, SimulationRequest, SurveillanceRequest, SurveillanceWire,
    SweepAdaptationWire, VicinitySweepRequest,
};
use crate::wire::{ChaosWire, ContourWire, OrientationWire, VicinityWire};

/// Laps simulated when a request gives no end.
pub const DEFAULT_LAPS: u64 = 2;
/// Diameters in a sweep when a request gives no `steps`.
pub const DEFAULT_SWEEP_STEPS: u64 = 10;
/// Most diameters in one sweep.
pub const MAX_SWEEP_STEPS: u64 = 100;
/// Samples a simulation collects between two progress reports.
pub const SAMPLES_PER_REPORT: usize = 256;
/// Laps per diameter when a sweep request gives none.
pub const DEFAULT_SWEEP_LAPS: u64 = 2;
/// Most laps per diameter.
pub const MAX_SWEEP_LAPS: u64 = 20;

/// The request member a core field name is about: robot fields live under
/// `/robot` (two under their wire names), `end.*` and `surveillance.*`
/// where the core says.
fn pointer_of(field: &str) -> String {
    match field {
        "linear_acceleration" => "/robot/linear_acceleration_max".to_owned(),
        "angular_acceleration" => "/robot/angular_acceleration_max".to_owned(),
        f if f.starts_with("end.") || f.starts_with("surveillance.") => pointer_from_field(f),
        // Set by the service from its configuration, never by the request.
        "max_steps" => String::new(),
        f => format!("/robot{}", pointer_from_field(f)),
    }
}

/// The last segment of a pointer: the member's name as the request spells it.
fn member(pointer: &str) -> &str {
    pointer.rsplit('/').next().unwrap_or(pointer)
}

/// Maps a simulation error to the member at fault; `end` is the pointer of
/// the end condition, which a spent step budget is about.
fn simulation_error(e: &SimulationError, end: &str) -> FieldError {
    match e {
        SimulationError::InvalidParameter {
            field,
            value,
            allowed,
        } => {
            let pointer = pointer_of(field);
            let detail = format!(
                "{} = {value} is not allowed: expected {allowed}",
                member(&pointer)
            );
            FieldError::new(pointer, detail)
        }
        SimulationError::CountOutOfRange {
            field,
            got,
            min,
            max,
        } => {
            let pointer = pointer_of(field);
            let mut detail = format!(
                "{} = {got} is out of range: expected {min} to {max}",
                member(&pointer)
            );
            if *field == "end.laps" {
                detail.push_str(" (as many as the service's max_steps RK4 steps can hold, one waypoint a step at most)");
            }
            FieldError::new(pointer, detail)
        }
        SimulationError::Incomplete { missing, .. } => {
            FieldError::new(format!("/robot/{missing}"), e.to_string())
        }
        SimulationError::Stalled { .. } => FieldError::new(
            "/robot",
            format!("{e}: relax the limits or widen the switch radius"),
        ),
        SimulationError::StepLimit { max_steps } => FieldError::new(
            end,
            format!(
                "the end condition was not met within the service's max_steps = {max_steps} RK4 steps: ask for less, or take a larger dt"
            ),
        ),
        SimulationError::Plan(p) => FieldError::new("/chaos", p.to_string()),
        // Only a running simulation is stopped; `simulation_failure` maps it.
        SimulationError::Stopped(_) => FieldError::new("", e.to_string()),
    }
}

/// A failed run as the service's error: [`ServiceError::Cancelled`] when
/// its caller stopped it, else the member at fault.
fn simulation_failure(e: &SimulationError, end: &str) -> ServiceError {
    match e {
        SimulationError::Stopped(_) => ServiceError::Cancelled,
        other => invalid(simulation_error(other, end)),
    }
}

fn invalid(error: FieldError) -> ServiceError {
    ServiceError::Invalid(vec![error])
}

/// The robot a request describes, before validation (defaults filled in).
fn robot_config(wire: Option<&RobotWire>) -> RobotConfig {
    let d = RobotConfig::default();
    let Some(w) = wire else {
        return d;
    };
    RobotConfig {
        k1: w.k1.unwrap_or(d.k1),
        k2: w.k2.unwrap_or(d.k2),
        switch_radius: w.switch_radius.unwrap_or(d.switch_radius),
        dt: w.dt.unwrap_or(d.dt),
        stall_timeout: w.stall_timeout.unwrap_or(d.stall_timeout),
        v_max: w.v_max,
        omega_max: w.omega_max,
        linear_acceleration: w.linear_acceleration_max,
        angular_acceleration: w.angular_acceleration_max,
        wheel_radius: w.wheel_radius,
        track_width: w.track_width,
        initial_pose: w.initial_pose.map_or(InitialPose::ContourStart, |p| {
            InitialPose::At(Pose::new(p.x, p.y, p.theta))
        }),
    }
}

/// Validated robot parameters; `samples_states` says whether the resource
/// samples states (otherwise `output_interval` is refused as unused).
fn robot_params(
    wire: Option<&RobotWire>,
    samples_states: bool,
    problems: &mut Problems,
) -> Option<RobotParams> {
    if !samples_states && wire.is_some_and(|w| w.output_interval.is_some()) {
        problems.push(
            "/robot/output_interval",
            "only used by simulations and their streams: this analysis samples no states",
        );
    }
    let config = robot_config(wire);
    if let Ok(params) = RobotParams::try_from(config) {
        return Some(params);
    }
    // The core stops at the first invalid field; to name every invalid
    // member at once, check the independent groups of fields one by one,
    // the others at their defaults (the gains, switch radius, step and stall
    // timeout depend on one another, so they go together).
    let d = RobotConfig::default();
    let groups = [
        RobotConfig {
            k1: config.k1,
            k2: config.k2,
            switch_radius: config.switch_radius,
            dt: config.dt,
            stall_timeout: config.stall_timeout,
            ..d
        },
        RobotConfig {
            v_max: config.v_max,
            ..d
        },
        RobotConfig {
            omega_max: config.omega_max,
            ..d
        },
        RobotConfig {
            linear_acceleration: config.linear_acceleration,
            ..d
        },
        RobotConfig {
            angular_acceleration: config.angular_acceleration,
            ..d
        },
        RobotConfig {
            wheel_radius: config.wheel_radius,
            track_width: config.track_width,
            ..d
        },
        RobotConfig {
            initial_pose: config.initial_pose,
            ..d
        },
    ];
    let mut errors: Vec<FieldError> = groups
        .into_iter()
        .filter_map(|group| RobotParams::try_from(group).err())
        .map(|e| simulation_error(&e, "/end"))
        .collect();
    if errors.is_empty() {
        // Every failure of the whole shows in some group; kept as a fallback.
        if let Err(e) = RobotParams::try_from(config) {
            errors.push(simulation_error(&e, "/end"));
        }
    }
    for error in errors {
        problems.push(error.pointer, error.detail);
    }
    None
}

/// The end condition and its pointer.
fn end_condition(
    wire: Option<&EndWire>,
    problems: &mut Problems,
) -> Option<(EndCondition, &'static str)> {
    let Some(w) = wire else {
        return Some((EndCondition::Laps(DEFAULT_LAPS), "/end/laps"));
    };
    let given: Vec<&'static str> = [
        ("/end/laps", w.laps.is_some()),
        ("/end/waypoints", w.waypoints.is_some()),
        ("/end/duration", w.duration.is_some()),
    ]
    .into_iter()
    .filter_map(|(pointer, is_set)| is_set.then_some(pointer))
    .collect();
    match (w.laps, w.waypoints, w.duration) {
        (Some(0), None, None) | (None, Some(0), None) => {
            problems.push(given[0], format!("{} must be at least 1", member(given[0])));
            None
        }
        (Some(n), None, None) => Some((EndCondition::Laps(n), "/end/laps")),
        (None, Some(n), None) => Some((EndCondition::Waypoints(n), "/end/waypoints")),
        (None, None, Some(d)) => Some((EndCondition::Duration(d), "/end/duration")),
        (None, None, None) => {
            problems.push(
                "/end",
                "give one of `laps`, `waypoints` or `duration`, or omit `end` for two laps",
            );
            None
        }
        _ => {
            problems.push(
                given[1],
                "give only one of `laps`, `waypoints` or `duration`",
            );
            None
        }
    }
}

/// The members of a request that describe one run.
struct RunRequest<'a> {
    contour: &'a ContourWire,
    samples: Option<u64>,
    spacing: Option<f64>,
    vicinity: Option<&'a VicinityWire>,
    chaos: Option<&'a ChaosWire>,
    robot: Option<&'a RobotWire>,
    end: Option<&'a EndWire>,
    surveillance: Option<&'a SurveillanceWire>,
    samples_states: bool,
}

/// A validated run: the contour curve, the simulation (not started) and the
/// pointer of its end condition.
fn build_run(
    req: RunRequest<'_>,
    limits: &Limits,
) -> Result<(Contour, Simulation, &'static str), ServiceError> {
    let mut problems = Problems::default();
    let geometry = geometry(
        req.contour,
        req.samples,
        req.spacing,
        req.vicinity,
        limits,
        &mut problems,
    );
    let chaos = problems.part("/chaos", chaos_spec(req.chaos, limits));
    let robot = robot_params(req.robot, req.samples_states, &mut problems);
    let end = end_condition(req.end, &mut problems);
    let (Some((curve, sampled, vicinity)), Some(chaos), Some(robot), Some((end, end_pointer))) =
        (geometry, chaos, robot, end)
    else {
        return problems.finish(None);
    };
    if !problems.is_empty() {
        return problems.finish(None);
    }
    let run = RunConfig {
        end,
        output_interval: req
            .robot
            .and_then(|r| r.output_interval)
            .unwrap_or(DEFAULT_OUTPUT_INTERVAL),
        max_steps: limits.max_steps,
        surveillance: req.surveillance.map(|s| SurveillanceConfig {
            sensor_range: s.sensor_range,
            spacing: s.spacing,
        }),
    };
    let plan = Plan::new(sampled, vicinity, chaos);
    let simulation = Simulation::new(plan, &curve, robot, run)
        .map_err(|e| invalid(simulation_error(&e, end_pointer)))?;
    Ok((curve, simulation, end_pointer))
}

/// Whether a simulation's states are collected into one response or
/// streamed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// One response (`POST /v1/simulations`): the states, the waypoints
    /// reached, capped by `max_samples_out` and `max_count`.
    Response,
    /// A stream (`POST /v1/simulations/stream`): O(1) memory, capped only
    /// by `max_steps`.
    Stream,
}

/// A simulation request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct SimulationSpec {
    /// The contour curve (for drawing).
    pub curve: Contour,
    /// The simulation, validated and not started.
    pub simulation: Simulation,
    /// Pointer of the end condition.
    end_pointer: &'static str,
    /// Most states and waypoints in a response.
    max_samples: u64,
    max_waypoints: u64,
}

/// A finished simulation.
#[derive(Debug, Clone)]
pub struct SimulationOutput {
    /// The sampled states.
    pub samples: Vec<RobotSample>,
    /// The completed laps (the first [`patrol_core::robot::MAX_LAP_RECORDS`]).
    pub laps: Vec<LapMetrics>,
    /// Figures over the completed laps.
    pub summary: Option<LapSummary>,
    /// Where the run ended.
    pub report: SimulationReport,
    /// The output interval used, seconds.
    pub output_interval: f64,
    /// The waypoints reached.
    pub waypoints: Vec<Waypoint>,
}

impl SimulationSpec {
    /// Parses a request against the service limits. For a response, what
    /// can be known before running is checked against the output caps: the
    /// waypoints a `laps` or `waypoints` end reaches, and the states a
    /// `duration` end samples.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(
        req: &SimulationRequest,
        limits: &Limits,
        output: Output,
    ) -> Result<Self, ServiceError> {
        let (curve, simulation, end_pointer) = build_run(
            RunRequest {
                contour: &req.contour,
                samples: req.samples,
                spacing: req.spacing,
                vicinity: req.vicinity.as_ref(),
                chaos: req.chaos.as_ref(),
                robot: req.robot.as_ref(),
                end: req.end.as_ref(),
                surveillance: req.surveillance.as_ref(),
                samples_states: true,
            },
            limits,
        )?;
        let spec = Self {
            curve,
            simulation,
            end_pointer,
            max_samples: limits.max_samples_out,
            max_waypoints: limits.max_count,
        };
        if output == Output::Response {
            spec.check_caps(req, limits)?;
        }
        Ok(spec)
    }

    fn check_caps(&self, req: &SimulationRequest, limits: &Limits) -> Result<(), ServiceError> {
        let p = self.simulation.plan().contour().len() as u64;
        let stream_instead = "or stream it from /v1/simulations/stream";
        let end = req.end.unwrap_or_default();
        let waypoints = match (end.laps, end.waypoints) {
            (Some(laps), _) => Some(laps.saturating_mul(p)),
            (None, Some(n)) => Some(n),
            (None, None) if end.duration.is_none() => Some(DEFAULT_LAPS * p),
            (None, None) => None,
        };
        if let Some(n) = waypoints.filter(|&n| n > limits.max_count) {
            return Err(ServiceError::invalid(
                self.end_pointer,
                format!(
                    "the run reaches {n} waypoints, more than the {} a simulation response lists (the service's max_count): ask for less, {stream_instead}",
                    limits.max_count
                ),
            ));
        }
        if let Some(duration) = end.duration {
            let dt = self.simulation.params().dt();
            let every = (self.simulation.output_interval() / dt).round() as u64;
            // Steps 0, every, 2·every, … before the last step, and the last;
            // `Simulation::new` accepted the duration, so this is at least 1.
            let last = (duration / dt).ceil() as u64;
            let states = (last.max(1) - 1) / every.max(1) + 2;
            if states > limits.max_samples_out {
                return Err(ServiceError::invalid(
                    self.end_pointer,
                    format!(
                        "the run samples {states} states, more than the {} a simulation response holds (the service's max_samples_out): raise robot.output_interval, shorten it, {stream_instead}",
                        limits.max_samples_out
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Pointer of the end condition.
    pub fn end_pointer(&self) -> &'static str {
        self.end_pointer
    }

    /// Maps a failure of the run to the member at fault.
    pub fn run_error(&self, e: &SimulationError) -> ServiceError {
        simulation_failure(e, self.end_pointer)
    }

    /// Runs the simulation, collecting its states, within the output caps.
    /// CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] when the robot stalls, the step budget is
    /// spent, or the run would pass `max_samples_out` states or `max_count`
    /// waypoints (known only while running for `laps` and `waypoints` ends,
    /// so a run stops at the cap instead of computing past it).
    pub fn compute(&self) -> Result<SimulationOutput, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`SimulationSpec::compute`], reporting how far the run is towards its
    /// end ([`Simulation::progress`]) every [`SAMPLES_PER_REPORT`] samples.
    ///
    /// # Errors
    /// As [`SimulationSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<SimulationOutput, ServiceError> {
        progress.stage("simulation");
        let mut sim = self.simulation.clone();
        let mut samples = Vec::new();
        let over = |what: String| {
            ServiceError::invalid(
                self.end_pointer,
                format!(
                    "the run would {what}: raise robot.output_interval, ask for less, or stream it from /v1/simulations/stream"
                ),
            )
        };
        while let Some(sample) = sim.next_sample_with_progress(progress) {
            let sample = sample.map_err(|e| self.run_error(&e))?;
            if samples.len() as u64 == self.max_samples {
                return Err(over(format!(
                    "sample more than the {} states a simulation response holds (the service's max_samples_out) at output_interval = {} s",
                    self.max_samples,
                    sim.output_interval()
                )));
            }
            if sample.target_index > self.max_waypoints {
                return Err(over(format!(
                    "reach more than the {} waypoints a simulation response lists (the service's max_count)",
                    self.max_waypoints
                )));
            }
            samples.push(sample);
            if samples.len() % SAMPLES_PER_REPORT == 0 {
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
        let waypoints = sim
            .plan()
            .waypoints()
            .take(report.waypoints_reached as usize)
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| ServiceError::invalid("/chaos", e.to_string()))?;
        Ok(SimulationOutput {
            samples,
            laps: sim.laps().to_vec(),
            summary: sim.lap_summary(),
            report,
            output_interval: sim.output_interval(),
            waypoints,
        })
    }
}

/// A surveillance request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct SurveillanceSpec {
    simulation: Simulation,
    end_pointer: &'static str,
}

/// The results of a surveillance analysis.
#[derive(Debug, Clone)]
pub struct SurveillanceOutput {
    /// The figures over the whole run.
    pub surveillance: SurveillanceReport,
    /// The completed laps, with their coverage.
    pub laps: Vec<LapMetrics>,
    /// Figures over the completed laps.
    pub summary: Option<LapSummary>,
    /// RK4 steps taken.
    pub steps: u64,
}

impl SurveillanceSpec {
    /// Parses a request against the service limits.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(req: &SurveillanceRequest, limits: &Limits) -> Result<Self, ServiceError> {
        let (_, simulation, end_pointer) = build_run(
            RunRequest {
                contour: &req.contour,
                samples: req.samples,
                spacing: req.spacing,
                vicinity: req.vicinity.as_ref(),
                chaos: req.chaos.as_ref(),
                robot: req.robot.as_ref(),
                end: req.end.as_ref(),
                surveillance: Some(&req.surveillance),
                samples_states: false,
            },
            limits,
        )?;
        Ok(Self {
            simulation,
            end_pointer,
        })
    }

    /// Runs the patrol. CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] when the robot stalls or the step budget
    /// is spent.
    pub fn compute(&self) -> Result<SurveillanceOutput, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`SurveillanceSpec::compute`], reporting how far the run is towards
    /// its end.
    ///
    /// # Errors
    /// As [`SurveillanceSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<SurveillanceOutput, ServiceError> {
        progress.stage("surveillance");
        let mut sim = self.simulation.clone();
        let report = sim
            .run_to_end_with_progress(progress)
            .map_err(|e| simulation_failure(&e, self.end_pointer))?;
        let surveillance = report.surveillance.ok_or_else(|| {
            ServiceError::Internal("a watched run reported no surveillance".into())
        })?;
        Ok(SurveillanceOutput {
            surveillance,
            laps: sim.laps().to_vec(),
            summary: report.laps,
            steps: report.steps,
        })
    }
}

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
            let pointer = match *field {
                "mean_speed" => "/mean_speed",
                "lap_time" => "/target_lap_time",
                "tolerance" => "/tolerance",
                "min_diameter" => "/diameter_min",
                "max_diameter" => "/diameter_max",
                _ => "",
            };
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
            let pointer = match *field {
                "laps" => "/laps",
                "count" => "/steps",
                _ => budget,
            };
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

#[cfg(test)]
mod tests {
    use super::*;

    fn pointers(e: ServiceError) -> Vec<String> {
        match e {
            ServiceError::Invalid(errors) => errors.into_iter().map(|e| e.pointer).collect(),
            other => panic!("{other:?}"),
        }
    }

    fn simulation(json: &str) -> Result<SimulationSpec, ServiceError> {
        let req: SimulationRequest = serde_json::from_str(json).unwrap();
        SimulationSpec::parse(&req, &Limits::default(), Output::Response)
    }

    #[test]
    fn robot_errors_point_into_the_robot() {
        for (robot, pointer) in [
            (r#"{"k1": -1}"#, "/robot/k1"),
            (r#"{"dt": 0}"#, "/robot/dt"),
            (r#"{"k2": 100}"#, "/robot/dt"),
            (
                r#"{"linear_acceleration_max": 0}"#,
                "/robot/linear_acceleration_max",
            ),
            (r#"{"wheel_radius": 0.1}"#, "/robot/track_width"),
            (
                r#"{"initial_pose": {"x": 1e300, "y": 0, "theta": 0}}"#,
                "/robot/initial_pose/x",
            ),
            (r#"{"output_interval": 0.001}"#, "/robot/output_interval"),
        ] {
            let json = format!(
                r#"{{"contour":{{"type":"circle","radius":5}},"samples":40,"robot":{robot}}}"#
            );
            assert_eq!(
                pointers(simulation(&json).unwrap_err()),
                [pointer],
                "{robot}"
            );
        }
        let e = simulation(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"robot":{"k1":-1,"dt":0,"v_max":0,"track_width":1,"initial_pose":{"x":0,"y":0,"theta":1e9}},"end":{"laps":0}}"#,
        )
        .unwrap_err();
        assert_eq!(
            pointers(e),
            [
                "/robot/k1",
                "/robot/v_max",
                "/robot/wheel_radius",
                "/robot/initial_pose/theta",
                "/end/laps"
            ]
        );
        let e = simulation(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"robot":{"linear_acceleration_max":-2}}"#,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("linear_acceleration_max = -2 is not allowed"),
            "{e}"
        );
    }

    #[test]
    fn end_conditions_and_their_caps() {
        let base = r#""contour":{"type":"circle","radius":5},"samples":40"#;
        for (end, pointer) in [
            (r#"{"laps": 0}"#, "/end/laps"),
            (r#"{"waypoints": 0}"#, "/end/waypoints"),
            (r#"{"duration": -1}"#, "/end/duration"),
            (r#"{}"#, "/end"),
            (r#"{"laps": 1, "duration": 3}"#, "/end/duration"),
            // 2,501 laps of 40 waypoints pass max_count.
            (r#"{"laps": 2501}"#, "/end/laps"),
            // 10⁵ s at 0.1 s: 10⁶ states.
            (r#"{"duration": 100000}"#, "/end/duration"),
        ] {
            let json = format!(r#"{{{base},"end":{end}}}"#);
            assert_eq!(pointers(simulation(&json).unwrap_err()), [pointer], "{end}");
        }
        // The same long run is fine as a stream, and exactly at the cap.
        let req: SimulationRequest =
            serde_json::from_str(&format!(r#"{{{base},"end":{{"duration":100000}}}}"#)).unwrap();
        assert!(SimulationSpec::parse(&req, &Limits::default(), Output::Stream).is_ok());
        let at_cap = format!(r#"{{{base},"end":{{"duration":9999.85}}}}"#);
        assert!(simulation(&at_cap).is_ok());
        let over = format!(r#"{{{base},"end":{{"duration":10000}}}}"#);
        assert_eq!(pointers(simulation(&over).unwrap_err()), ["/end/duration"]);
    }

    #[test]
    fn every_invalid_part_is_reported() {
        let e = simulation(
            r#"{"contour":{"type":"circle","radius":0},"samples":40,"chaos":{"seed":{"x":5,"y":5}},"robot":{"k1":0},"end":{}}"#,
        )
        .unwrap_err();
        assert_eq!(
            pointers(e),
            ["/contour/radius", "/chaos/seed", "/robot/k1", "/end"]
        );
    }

    #[test]
    fn response_caps_stop_a_run_at_the_cap() {
        let req: SimulationRequest = serde_json::from_str(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"robot":{"output_interval":0.01}}"#,
        )
        .unwrap();
        let limits = Limits {
            max_samples_out: 50,
            ..Limits::default()
        };
        let spec = SimulationSpec::parse(&req, &limits, Output::Response).unwrap();
        let e = spec.compute().unwrap_err();
        assert_eq!(pointers(e.clone()), ["/end/laps"]);
        assert!(e.to_string().contains("max_samples_out"), "{e}");
    }

    #[test]
    fn sweep_checks_its_members() {
        let sweep = |json: &str| {
            let req: VicinitySweepRequest = serde_json::from_str(json).unwrap();
            SweepSpec::parse(&req, &Limits::default())
        };
        let base = r#""contour":{"type":"circle","radius":4},"samples":50"#;
        for (rest, pointer) in [
            (r#""diameter_min":0.5,"diameter_max":0.4"#, "/diameter_max"),
            (r#""diameter_min":0,"diameter_max":1"#, "/diameter_min"),
            (r#""diameter_min":0.5,"diameter_max":1,"steps":0"#, "/steps"),
            (r#""diameter_min":0.5,"diameter_max":1,"laps":21"#, "/laps"),
            (
                r#""diameter_min":0.5,"diameter_max":1,"target_lap_time":60"#,
                "/mean_speed",
            ),
            (
                r#""diameter_min":0.5,"diameter_max":1,"mean_speed":-1"#,
                "/mean_speed",
            ),
            (
                r#""diameter_min":0.5,"diameter_max":1,"tolerance":0.1"#,
                "/tolerance",
            ),
            (
                r#""diameter_min":0.5,"diameter_max":1,"robot":{"output_interval":1}"#,
                "/robot/output_interval",
            ),
        ] {
            let json = format!("{{{base},{rest}}}");
            assert_eq!(pointers(sweep(&json).unwrap_err()), [pointer], "{rest}");
        }
        let ok = sweep(&format!(
            r#"{{{base},"diameter_min":0.5,"diameter_max":0.5,"steps":1,"laps":1}}"#
        ))
        .unwrap()
        .compute()
        .unwrap();
        assert_eq!(ok.points.len(), 1);
        assert!(ok.steps > 0);
        let e = sweep(&format!(
            r#"{{{base},"diameter_min":0.3,"diameter_max":1.5,"steps":2,"laps":1,"mean_speed":0.3,"target_lap_time":1}}"#
        ))
        .unwrap()
        .compute()
        .unwrap_err();
        assert_eq!(pointers(e), ["/target_lap_time"]);
    }
}

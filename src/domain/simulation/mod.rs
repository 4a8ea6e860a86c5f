//! Validated simulation, surveillance and vicinity-sweep requests, and their
//! results from the core.
//!
//! Each spec holds the core object already built (a [`Simulation`] not yet
//! started, a [`VicinitySweep`]), so everything the core checks up front has
//! been checked when parsing ends; what only a run can tell (a stalled
//! robot, a step budget spent, an output cap passed) is reported by
//! `compute`, with the pointer of the member to change.
//!
//! One file per spec: [`run`] (a simulation, as one response or a stream),
//! [`surveillance`] and [`sweep`]; the conversions they share (the robot, the
//! end condition, the run, the errors' pointers) are here.

mod detection;
mod fleet;
mod run;
mod surveillance;
mod sweep;

pub use detection::{
    DEFAULT_DETECTION_TRIALS, DetectionOutput, DetectionSpec, MAX_DETECTION_TRIALS,
};
pub use fleet::{FleetSimulationOutput, FleetSimulationSpec};
pub use run::{Output, SimulationOutput, SimulationSpec};
pub use surveillance::{SurveillanceOutput, SurveillanceSpec};
pub use sweep::{SweepOutput, SweepSpec};

use patrol_core::Plan;
use patrol_core::contour::Contour;
use patrol_core::robot::simulation::DEFAULT_OUTPUT_INTERVAL;
use patrol_core::robot::{
    EndCondition, InitialPose, Pose, RobotConfig, RobotParams, RunConfig, Simulation,
    SimulationError, SimulationField, SurveillanceConfig,
};

use super::{Limits, Problems, chaos_spec, placed_geometry};
use crate::error::{FieldError, ServiceError};
use crate::geo::LocalFrame;
use crate::wire::simulation::{EndWire, RobotWire, SurveillanceWire};
use crate::wire::{ChaosWire, ContourWire, VicinityWire};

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

/// The request member a simulation field comes from. `max_steps` is set by
/// the service from its configuration, never by the request: its errors
/// point at the whole request (the empty pointer).
fn pointer_of(field: SimulationField) -> &'static str {
    match field {
        SimulationField::K1 => "/robot/k1",
        SimulationField::K2 => "/robot/k2",
        SimulationField::SwitchRadius => "/robot/switch_radius",
        SimulationField::Dt => "/robot/dt",
        SimulationField::StallTimeout => "/robot/stall_timeout",
        SimulationField::VMax => "/robot/v_max",
        SimulationField::OmegaMax => "/robot/omega_max",
        SimulationField::LinearAcceleration => "/robot/linear_acceleration_max",
        SimulationField::AngularAcceleration => "/robot/angular_acceleration_max",
        SimulationField::WheelRadius => "/robot/wheel_radius",
        SimulationField::TrackWidth => "/robot/track_width",
        SimulationField::InitialX => "/robot/initial_pose/x",
        SimulationField::InitialY => "/robot/initial_pose/y",
        SimulationField::InitialTheta => "/robot/initial_pose/theta",
        SimulationField::OutputInterval => "/robot/output_interval",
        SimulationField::EndWaypoints => "/end/waypoints",
        SimulationField::EndLaps => "/end/laps",
        SimulationField::EndDuration => "/end/duration",
        SimulationField::SensorRange => "/surveillance/sensor_range",
        SimulationField::BoundarySpacing => "/surveillance/spacing",
        SimulationField::MaxSteps => "",
    }
}

/// The last segment of a pointer: the member's name as the request spells it.
fn member(pointer: &str) -> &str {
    pointer.rsplit('/').next().unwrap_or(pointer)
}

/// A simulation field's name as the request spells it, or as the service's
/// configuration does for a setting of the service.
fn member_of(field: SimulationField) -> &'static str {
    match pointer_of(field) {
        "" => field.name(),
        pointer => member(pointer),
    }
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
            let detail = format!(
                "{} = {value} is not allowed: expected {allowed}",
                member_of(*field)
            );
            FieldError::new(pointer_of(*field), detail)
        }
        SimulationError::CountOutOfRange {
            field,
            got,
            min,
            max,
        } => {
            let mut detail = format!(
                "{} = {got} is out of range: expected {min} to {max}",
                member_of(*field)
            );
            if *field == SimulationField::EndLaps {
                detail.push_str(" (as many as the service's max_steps RK4 steps can hold, one waypoint a step at most)");
            }
            FieldError::new(pointer_of(*field), detail)
        }
        SimulationError::Incomplete { missing, .. } => {
            FieldError::new(pointer_of(*missing), e.to_string())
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

/// How a robot runs: `end`, the robot's `output_interval` (default
/// [`DEFAULT_OUTPUT_INTERVAL`]), the service's `max_steps` and the sensor.
fn run_config(
    end: EndCondition,
    robot: Option<&RobotWire>,
    surveillance: Option<&SurveillanceWire>,
    limits: &Limits,
) -> RunConfig {
    RunConfig {
        end,
        output_interval: robot
            .and_then(|r| r.output_interval)
            .unwrap_or(DEFAULT_OUTPUT_INTERVAL),
        max_steps: limits.max_steps,
        surveillance: surveillance.map(|s| SurveillanceConfig {
            sensor_range: s.sensor_range,
            spacing: s.spacing,
        }),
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
    origin: Option<crate::wire::PointWire>,
}

/// A validated run: the contour curve, the simulation (not started) and the
/// pointer of its end condition.
fn build_run(
    req: RunRequest<'_>,
    limits: &Limits,
) -> Result<(Contour, Simulation, &'static str, Option<LocalFrame>), ServiceError> {
    let mut problems = Problems::default();
    let geometry = placed_geometry(
        req.contour,
        req.origin,
        req.samples,
        req.spacing,
        req.vicinity,
        limits,
        &mut problems,
    );
    let chaos = problems.part("/chaos", chaos_spec(req.chaos, limits));
    let robot = robot_params(req.robot, req.samples_states, &mut problems);
    let end = end_condition(req.end, &mut problems);
    let (
        Some((curve, sampled, vicinity, frame)),
        Some(chaos),
        Some(robot),
        Some((end, end_pointer)),
    ) = (geometry, chaos, robot, end)
    else {
        return problems.finish(None);
    };
    if !problems.is_empty() {
        return problems.finish(None);
    }
    let run = run_config(end, req.robot, req.surveillance, limits);
    let plan = Plan::new(sampled, vicinity, chaos);
    let simulation = Simulation::new(plan, &curve, robot, run)
        .map_err(|e| invalid(simulation_error(&e, end_pointer)))?;
    Ok((curve, simulation, end_pointer, frame))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::simulation::{SimulationRequest, VicinitySweepRequest};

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
    fn every_simulation_field_points_into_the_request() {
        for field in SimulationField::ALL {
            let pointer = pointer_of(field);
            if field == SimulationField::MaxSteps {
                // Set by the service, not the request.
                assert_eq!(pointer, "", "{field:?}");
                assert_eq!(member_of(field), "max_steps");
                continue;
            }
            assert!(
                pointer.starts_with('/') && pointer.len() > 1,
                "{field:?}: {pointer:?}"
            );
            assert!(!member_of(field).is_empty(), "{field:?}");
        }
        assert_eq!(
            pointer_of(SimulationField::BoundarySpacing),
            "/surveillance/spacing"
        );
        assert_eq!(
            pointer_of(SimulationField::InitialTheta),
            "/robot/initial_pose/theta"
        );
    }

    #[test]
    fn service_set_fields_keep_their_name_in_the_detail() {
        let e = SimulationError::CountOutOfRange {
            field: SimulationField::MaxSteps,
            got: 0,
            min: 1,
            max: 10,
        };
        let f = simulation_error(&e, "/end/laps");
        assert_eq!(f.pointer, "");
        assert_eq!(f.detail, "max_steps = 0 is out of range: expected 1 to 10");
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

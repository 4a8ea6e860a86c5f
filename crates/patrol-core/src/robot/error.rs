//! Why a simulation or a vicinity sweep was refused or stopped. Each variant
//! names the input at fault and what is allowed, so a transport can point its
//! caller at the offending field.

use thiserror::Error;

use crate::error::{PlanError, VicinityError};

/// Why a robot simulation was refused, or why it stopped early.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimulationError {
    /// A real-valued parameter is not finite or out of range.
    #[error("{field} = {value} is not allowed: expected {allowed}")]
    InvalidParameter {
        /// Which input.
        field: SimulationField,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A count is out of range.
    #[error("{field} = {got} is out of range: expected {min} to {max}")]
    CountOutOfRange {
        /// Which input.
        field: SimulationField,
        /// The value given.
        got: u64,
        /// The least accepted.
        min: u64,
        /// The most accepted.
        max: u64,
    },
    /// One of two inputs that only make sense together was given alone.
    #[error("{given} is given without {missing}: give both or neither")]
    Incomplete {
        /// The input that was given.
        given: SimulationField,
        /// The one that is missing.
        missing: SimulationField,
    },
    /// The robot did not come within the switch radius of its target in time
    /// (possible only with speed, turn-rate or acceleration limits, which can
    /// make it circle a waypoint it cannot turn tightly enough to reach).
    #[error(
        "the robot did not reach waypoint {target_index} within stall_timeout = {stall_timeout} s \
         (closest approach {closest_approach} m, switch_radius {switch_radius} m, at t = {time} s)"
    )]
    Stalled {
        /// The waypoint it was heading to.
        target_index: u64,
        /// Simulated time when it gave up, seconds.
        time: f64,
        /// The bound, seconds.
        stall_timeout: f64,
        /// The smallest distance to the target reached, metres.
        closest_approach: f64,
        /// The switch radius, metres.
        switch_radius: f64,
    },
    /// The end condition was not met within the step budget.
    #[error("the simulation used its max_steps = {max_steps} RK4 steps before its end condition")]
    StepLimit {
        /// The budget, in RK4 steps.
        max_steps: u64,
    },
    /// The plan stopped (a non-classical orbit left its validated bound).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The caller's [`Progress`](crate::Progress) asked the run to stop.
    #[error(transparent)]
    Stopped(#[from] crate::progress::Stopped),
}

/// An input of a simulation that an error names: a closed set, so that a
/// caller maps each one to its own input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimulationField {
    /// [`RobotConfig::k1`](super::RobotConfig::k1).
    K1,
    /// [`RobotConfig::k2`](super::RobotConfig::k2).
    K2,
    /// [`RobotConfig::switch_radius`](super::RobotConfig::switch_radius).
    SwitchRadius,
    /// [`RobotConfig::dt`](super::RobotConfig::dt).
    Dt,
    /// [`RobotConfig::stall_timeout`](super::RobotConfig::stall_timeout).
    StallTimeout,
    /// [`RobotConfig::v_max`](super::RobotConfig::v_max).
    VMax,
    /// [`RobotConfig::omega_max`](super::RobotConfig::omega_max).
    OmegaMax,
    /// [`RobotConfig::linear_acceleration`](super::RobotConfig::linear_acceleration).
    LinearAcceleration,
    /// [`RobotConfig::angular_acceleration`](super::RobotConfig::angular_acceleration).
    AngularAcceleration,
    /// [`RobotConfig::wheel_radius`](super::RobotConfig::wheel_radius).
    WheelRadius,
    /// [`RobotConfig::track_width`](super::RobotConfig::track_width).
    TrackWidth,
    /// `x` of an explicit [`InitialPose`](super::InitialPose).
    InitialX,
    /// `y` of an explicit [`InitialPose`](super::InitialPose).
    InitialY,
    /// The heading `theta` of an explicit [`InitialPose`](super::InitialPose).
    InitialTheta,
    /// [`RunConfig::max_steps`](super::RunConfig::max_steps).
    MaxSteps,
    /// [`RunConfig::output_interval`](super::RunConfig::output_interval).
    OutputInterval,
    /// The count of [`EndCondition::Waypoints`](super::EndCondition::Waypoints).
    EndWaypoints,
    /// The count of [`EndCondition::Laps`](super::EndCondition::Laps).
    EndLaps,
    /// The time of [`EndCondition::Duration`](super::EndCondition::Duration).
    EndDuration,
    /// [`SurveillanceConfig::sensor_range`](super::SurveillanceConfig::sensor_range).
    SensorRange,
    /// [`SurveillanceConfig::spacing`](super::SurveillanceConfig::spacing).
    BoundarySpacing,
}

impl SimulationField {
    /// Every field, in declaration order.
    pub const ALL: [Self; 21] = [
        Self::K1,
        Self::K2,
        Self::SwitchRadius,
        Self::Dt,
        Self::StallTimeout,
        Self::VMax,
        Self::OmegaMax,
        Self::LinearAcceleration,
        Self::AngularAcceleration,
        Self::WheelRadius,
        Self::TrackWidth,
        Self::InitialX,
        Self::InitialY,
        Self::InitialTheta,
        Self::MaxSteps,
        Self::OutputInterval,
        Self::EndWaypoints,
        Self::EndLaps,
        Self::EndDuration,
        Self::SensorRange,
        Self::BoundarySpacing,
    ];

    /// The input's name, as the errors' messages spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::K1 => "k1",
            Self::K2 => "k2",
            Self::SwitchRadius => "switch_radius",
            Self::Dt => "dt",
            Self::StallTimeout => "stall_timeout",
            Self::VMax => "v_max",
            Self::OmegaMax => "omega_max",
            Self::LinearAcceleration => "linear_acceleration",
            Self::AngularAcceleration => "angular_acceleration",
            Self::WheelRadius => "wheel_radius",
            Self::TrackWidth => "track_width",
            Self::InitialX => "initial_pose.x",
            Self::InitialY => "initial_pose.y",
            Self::InitialTheta => "initial_pose.theta",
            Self::MaxSteps => "max_steps",
            Self::OutputInterval => "output_interval",
            Self::EndWaypoints => "end.waypoints",
            Self::EndLaps => "end.laps",
            Self::EndDuration => "end.duration",
            Self::SensorRange => "surveillance.sensor_range",
            Self::BoundarySpacing => "surveillance.spacing",
        }
    }
}

impl std::fmt::Display for SimulationField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A setting of a vicinity sweep or recommendation that an error names:
/// a closed set, so that a caller maps each one to its own input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepField {
    /// [`LapTimeTarget::mean_speed`](super::LapTimeTarget).
    MeanSpeed,
    /// [`LapTimeTarget::lap_time`](super::LapTimeTarget).
    LapTime,
    /// [`LapTimeTarget::tolerance`](super::LapTimeTarget).
    Tolerance,
    /// The least diameter of the range.
    MinDiameter,
    /// The largest diameter of the range.
    MaxDiameter,
    /// Laps simulated at each diameter.
    Laps,
    /// Diameters in a sweep.
    Count,
    /// The step budget of all the runs.
    MaxSteps,
}

impl SweepField {
    /// The setting's name, as the errors' messages spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::MeanSpeed => "mean_speed",
            Self::LapTime => "lap_time",
            Self::Tolerance => "tolerance",
            Self::MinDiameter => "min_diameter",
            Self::MaxDiameter => "max_diameter",
            Self::Laps => "laps",
            Self::Count => "count",
            Self::MaxSteps => "max_steps",
        }
    }
}

impl std::fmt::Display for SweepField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a vicinity sweep or recommendation was refused or failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SweepError {
    /// A real-valued setting is not finite or out of range.
    #[error("{field} = {value} is not allowed: expected {allowed}")]
    InvalidParameter {
        /// Which setting.
        field: SweepField,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A count is out of range.
    #[error("{field} = {got} is out of range: expected {min} to {max}")]
    CountOutOfRange {
        /// Which setting.
        field: SweepField,
        /// The value given.
        got: u64,
        /// The least accepted.
        min: u64,
        /// The most accepted.
        max: u64,
    },
    /// A diameter of the sweep is not a valid vicinity.
    #[error(transparent)]
    Vicinity(#[from] VicinityError),
    /// The simulation at one diameter was refused or stopped.
    #[error("the simulation at diameter {diameter} m failed: {source}")]
    Simulation {
        /// The diameter being simulated, metres.
        diameter: f64,
        /// What went wrong.
        source: SimulationError,
    },
    /// No diameter in the range gives the requested lap time.
    #[error(
        "lap_time = {lap_time} s is not reachable at {mean_speed} m/s with diameters in \
         [{min_diameter}, {max_diameter}] m: they give lap times from {min_lap_time} to {max_lap_time} s"
    )]
    Unreachable {
        /// The lap time asked for, seconds.
        lap_time: f64,
        /// The mean speed given, m/s.
        mean_speed: f64,
        /// Lower end of the searched range, metres.
        min_diameter: f64,
        /// Upper end of the searched range, metres.
        max_diameter: f64,
        /// Lap time at `min_diameter`, seconds.
        min_lap_time: f64,
        /// Lap time at `max_diameter`, seconds.
        max_lap_time: f64,
    },
    /// The search ran out of evaluations before meeting the tolerance.
    #[error(
        "no diameter met lap_time within the tolerance after {evaluations} simulations; \
         the closest was d = {best_diameter} m giving {best_lap_time} s"
    )]
    NotConverged {
        /// Simulations run.
        evaluations: u64,
        /// The best diameter found, metres.
        best_diameter: f64,
        /// Its lap time at the mean speed, seconds.
        best_lap_time: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_simulation_fields_in_declaration_order_with_distinct_names() {
        for (i, field) in SimulationField::ALL.into_iter().enumerate() {
            assert_eq!(field as usize, i, "{field:?}");
            assert_eq!(field.to_string(), field.name());
        }
        let mut names = SimulationField::ALL.map(SimulationField::name);
        names.sort_unstable();
        assert!(names.windows(2).all(|w| w[0] != w[1]), "{names:?}");
    }

    #[test]
    fn messages_spell_the_field_by_its_name() {
        let e = SimulationError::InvalidParameter {
            field: SimulationField::LinearAcceleration,
            value: -2.0,
            allowed: "a positive number".into(),
        };
        assert_eq!(
            e.to_string(),
            "linear_acceleration = -2 is not allowed: expected a positive number"
        );
        let e = SimulationError::CountOutOfRange {
            field: SimulationField::EndLaps,
            got: 0,
            min: 1,
            max: 5,
        };
        assert_eq!(
            e.to_string(),
            "end.laps = 0 is out of range: expected 1 to 5"
        );
        let e = SimulationError::Incomplete {
            given: SimulationField::WheelRadius,
            missing: SimulationField::TrackWidth,
        };
        assert_eq!(
            e.to_string(),
            "wheel_radius is given without track_width: give both or neither"
        );
    }
}

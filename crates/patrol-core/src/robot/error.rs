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
        /// Which input, e.g. `"k1"`, `"dt"`, `"switch_radius"`, `"v_max"`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A count is out of range.
    #[error("{field} = {got} is out of range: expected {min} to {max}")]
    CountOutOfRange {
        /// Which input, e.g. `"end.laps"`, `"max_steps"`.
        field: &'static str,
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
        /// The input that was given, e.g. `"wheel_radius"`.
        given: &'static str,
        /// The one that is missing, e.g. `"track_width"`.
        missing: &'static str,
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

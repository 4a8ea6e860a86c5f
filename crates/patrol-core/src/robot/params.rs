//! Robot parameters: the plain [`RobotConfig`] a request carries, and the
//! validated [`RobotParams`] the simulation runs on (`TryFrom`, once, at the
//! edge).

use super::control::{LeeGains, wrap_angle};
use super::error::{SimulationError, SimulationField};
use super::limits::Limits;
use super::unicycle::Pose;
use super::wheels::WheelGeometry;
use crate::contour::MAX_COORDINATE;

/// Default integration step, seconds: 10 ms. With the paper's gains
/// (`k·dt ≤ 0.04`) RK4's error per waypoint is far below a millimetre; the
/// coarser effect is that the target switches at the first step end inside
/// the switch radius, up to `|v|·dt ≈ k1·switch_radius·dt` (under a
/// millimetre at the defaults) late.
pub const DEFAULT_DT: f64 = 0.01;
/// Smallest accepted step, seconds.
pub const MIN_DT: f64 = 1e-5;
/// Largest accepted step, seconds.
pub const MAX_DT: f64 = 1.0;
/// Largest accepted `max(k1, k2)·dt`: beyond it the step is too coarse for
/// the law's time constants (RK4 itself loses stability near 2.8).
pub const MAX_GAIN_STEP: f64 = 0.5;

/// Default switch radius, metres: 5 cm, about the positioning accuracy of a
/// small wheeled robot on odometry.
pub const DEFAULT_SWITCH_RADIUS: f64 = 0.05;
/// Smallest accepted switch radius, metres.
pub const MIN_SWITCH_RADIUS: f64 = 1e-6;

/// Default stall timeout, seconds. Without limits the law reaches any
/// waypoint in `ln(ρ0 / switch_radius) / k1` seconds once facing it (a few
/// seconds); the bound only matters for limited robots.
pub const DEFAULT_STALL_TIMEOUT: f64 = 60.0;
/// Largest accepted stall timeout, seconds.
pub const MAX_STALL_TIMEOUT: f64 = 1e6;

/// Largest accepted `|θ|` of an explicit initial pose, radians.
pub const MAX_INITIAL_HEADING: f64 = 1e6;

/// Where the robot starts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum InitialPose {
    /// On the first contour sample `C[0]`, heading along the contour's
    /// tangent there (the direction of patrol), at rest. The default: the
    /// robot starts on the boundary it guards, within the vicinity of its
    /// first waypoint, so the first lap is like the others.
    #[default]
    ContourStart,
    /// An explicit pose: coordinates in metres within ±[`MAX_COORDINATE`],
    /// heading in radians within ±[`MAX_INITIAL_HEADING`] (wrapped to
    /// (−π, π]).
    At(Pose),
}

/// Robot parameters as a request states them; [`RobotParams::try_from`]
/// validates them. The defaults are the paper's circle and polygon cases
/// (§5.2–5.3) with the choices the paper leaves open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotConfig {
    /// Gain `k1` of eq. (12), 1/s, in `(0, 100]`. Default 1.5 (the paper).
    pub k1: f64,
    /// Gain `k2` of eq. (12), 1/s, in `(0, 100]`. Default 4 (the paper's
    /// circle and polygon; 2.5 for its spline).
    pub k2: f64,
    /// The target advances to the next waypoint when `ρ` drops below this,
    /// metres; in `[1e-6, 1e7]`. Default [`DEFAULT_SWITCH_RADIUS`]. Smaller
    /// radii cost time (the law slows as `v = k1·ρ`); larger ones cut
    /// corners. At most one waypoint is passed per step.
    pub switch_radius: f64,
    /// RK4 step, seconds, in `[MIN_DT, MAX_DT]` with
    /// `max(k1, k2)·dt ≤ MAX_GAIN_STEP`. Default [`DEFAULT_DT`].
    pub dt: f64,
    /// Longest time allowed to reach one waypoint, seconds, in
    /// `[dt, MAX_STALL_TIMEOUT]`. Default [`DEFAULT_STALL_TIMEOUT`].
    pub stall_timeout: f64,
    /// Largest `|v|`, m/s; none by default.
    pub v_max: Option<f64>,
    /// Largest `|ω|`, rad/s; none by default.
    pub omega_max: Option<f64>,
    /// Largest `|v̇|`, m/s²; none by default.
    pub linear_acceleration: Option<f64>,
    /// Largest `|ω̇|`, rad/s²; none by default.
    pub angular_acceleration: Option<f64>,
    /// Wheel radius, metres, for reporting wheel speeds; given together with
    /// `track_width` or not at all.
    pub wheel_radius: Option<f64>,
    /// Track width, metres; given together with `wheel_radius`.
    pub track_width: Option<f64>,
    /// Where the robot starts. Default [`InitialPose::ContourStart`].
    pub initial_pose: InitialPose,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            k1: LeeGains::PAPER.k1(),
            k2: LeeGains::PAPER.k2(),
            switch_radius: DEFAULT_SWITCH_RADIUS,
            dt: DEFAULT_DT,
            stall_timeout: DEFAULT_STALL_TIMEOUT,
            v_max: None,
            omega_max: None,
            linear_acceleration: None,
            angular_acceleration: None,
            wheel_radius: None,
            track_width: None,
            initial_pose: InitialPose::ContourStart,
        }
    }
}

/// Validated robot parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotParams {
    gains: LeeGains,
    switch_radius: f64,
    dt: f64,
    stall_timeout: f64,
    limits: Limits,
    wheels: Option<WheelGeometry>,
    initial_pose: InitialPose,
}

impl Default for RobotParams {
    /// The defaults of [`RobotConfig`].
    fn default() -> Self {
        Self {
            gains: LeeGains::PAPER,
            switch_radius: DEFAULT_SWITCH_RADIUS,
            dt: DEFAULT_DT,
            stall_timeout: DEFAULT_STALL_TIMEOUT,
            limits: Limits::NONE,
            wheels: None,
            initial_pose: InitialPose::ContourStart,
        }
    }
}

impl TryFrom<RobotConfig> for RobotParams {
    type Error = SimulationError;

    /// Validates every field.
    ///
    /// # Errors
    /// [`SimulationError::InvalidParameter`] naming the field (`k1`, `k2`,
    /// `switch_radius`, `dt`, `stall_timeout`, `v_max`, `omega_max`,
    /// `linear_acceleration`, `angular_acceleration`, `wheel_radius`,
    /// `track_width`, `initial_pose.x|y|theta`);
    /// [`SimulationError::Incomplete`] for one wheel dimension without the
    /// other.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::robot::{RobotConfig, RobotParams, SimulationError, SimulationField};
    /// let ok = RobotParams::try_from(RobotConfig { k2: 2.5, v_max: Some(0.5), ..Default::default() });
    /// assert!(ok.is_ok());
    /// let bad = RobotParams::try_from(RobotConfig { dt: 0.2, ..Default::default() });
    /// assert!(matches!(
    ///     bad,
    ///     Err(SimulationError::InvalidParameter { field: SimulationField::Dt, .. })
    /// ));
    /// ```
    fn try_from(c: RobotConfig) -> Result<Self, Self::Error> {
        let gains = LeeGains::new(c.k1, c.k2)?;
        let invalid = |field: SimulationField, value: f64, allowed: String| {
            Err(SimulationError::InvalidParameter {
                field,
                value,
                allowed,
            })
        };
        if !(c.switch_radius.is_finite()
            && (MIN_SWITCH_RADIUS..=MAX_COORDINATE).contains(&c.switch_radius))
        {
            return invalid(
                SimulationField::SwitchRadius,
                c.switch_radius,
                format!("a number of metres in [{MIN_SWITCH_RADIUS:e}, {MAX_COORDINATE:e}]"),
            );
        }
        if !(c.dt.is_finite() && (MIN_DT..=MAX_DT).contains(&c.dt)) {
            return invalid(
                SimulationField::Dt,
                c.dt,
                format!("a number of seconds in [{MIN_DT:e}, {MAX_DT}]"),
            );
        }
        let fastest = c.k1.max(c.k2);
        if fastest * c.dt > MAX_GAIN_STEP {
            return invalid(
                SimulationField::Dt,
                c.dt,
                format!(
                    "at most {MAX_GAIN_STEP} / max(k1, k2) = {} s",
                    MAX_GAIN_STEP / fastest
                ),
            );
        }
        if !(c.stall_timeout.is_finite()
            && c.stall_timeout >= c.dt
            && c.stall_timeout <= MAX_STALL_TIMEOUT)
        {
            return invalid(
                SimulationField::StallTimeout,
                c.stall_timeout,
                format!("a number of seconds in [dt, {MAX_STALL_TIMEOUT:e}]"),
            );
        }
        let limits = Limits::new(
            c.v_max,
            c.omega_max,
            c.linear_acceleration,
            c.angular_acceleration,
        )?;
        let wheels = match (c.wheel_radius, c.track_width) {
            (Some(r), Some(b)) => Some(WheelGeometry::new(r, b)?),
            (None, None) => None,
            (Some(_), None) => {
                return Err(SimulationError::Incomplete {
                    given: SimulationField::WheelRadius,
                    missing: SimulationField::TrackWidth,
                });
            }
            (None, Some(_)) => {
                return Err(SimulationError::Incomplete {
                    given: SimulationField::TrackWidth,
                    missing: SimulationField::WheelRadius,
                });
            }
        };
        let initial_pose = match c.initial_pose {
            InitialPose::ContourStart => InitialPose::ContourStart,
            InitialPose::At(p) => {
                for (field, value) in [
                    (SimulationField::InitialX, p.x),
                    (SimulationField::InitialY, p.y),
                ] {
                    if !(value.is_finite() && value.abs() <= MAX_COORDINATE) {
                        return invalid(
                            field,
                            value,
                            format!("a finite number of metres within ±{MAX_COORDINATE:e}"),
                        );
                    }
                }
                if !(p.theta.is_finite() && p.theta.abs() <= MAX_INITIAL_HEADING) {
                    return invalid(
                        SimulationField::InitialTheta,
                        p.theta,
                        format!("a finite angle in radians within ±{MAX_INITIAL_HEADING:e}"),
                    );
                }
                InitialPose::At(Pose::new(p.x, p.y, wrap_angle(p.theta)))
            }
        };
        Ok(Self {
            gains,
            switch_radius: c.switch_radius,
            dt: c.dt,
            stall_timeout: c.stall_timeout,
            limits,
            wheels,
            initial_pose,
        })
    }
}

impl RobotParams {
    /// The gains of eq. (12).
    pub fn gains(&self) -> LeeGains {
        self.gains
    }

    /// Switch radius, metres.
    pub fn switch_radius(&self) -> f64 {
        self.switch_radius
    }

    /// RK4 step, seconds.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Stall timeout, seconds.
    pub fn stall_timeout(&self) -> f64 {
        self.stall_timeout
    }

    /// The actuator limits.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// The wheel geometry, if given.
    pub fn wheels(&self) -> Option<WheelGeometry> {
        self.wheels
    }

    /// The initial pose (an explicit heading already wrapped).
    pub fn initial_pose(&self) -> InitialPose {
        self.initial_pose
    }

    /// The same parameters as a [`RobotConfig`], for changing a field and
    /// validating again.
    pub fn to_config(&self) -> RobotConfig {
        RobotConfig {
            k1: self.gains.k1(),
            k2: self.gains.k2(),
            switch_radius: self.switch_radius,
            dt: self.dt,
            stall_timeout: self.stall_timeout,
            v_max: self.limits.v_max(),
            omega_max: self.limits.omega_max(),
            linear_acceleration: self.limits.linear_acceleration(),
            angular_acceleration: self.limits.angular_acceleration(),
            wheel_radius: self.wheels.map(|w| w.wheel_radius()),
            track_width: self.wheels.map(|w| w.track_width()),
            initial_pose: self.initial_pose,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn field_of(config: RobotConfig) -> SimulationField {
        match RobotParams::try_from(config) {
            Err(SimulationError::InvalidParameter { field, .. }) => field,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn defaults_validate_and_round_trip() {
        let params = RobotParams::try_from(RobotConfig::default()).unwrap();
        assert_eq!(params, RobotParams::default());
        assert_eq!(params.to_config(), RobotConfig::default());
    }

    #[test]
    fn each_bad_field_is_named() {
        let d = RobotConfig::default();
        assert_eq!(field_of(RobotConfig { k1: 0.0, ..d }), SimulationField::K1);
        assert_eq!(
            field_of(RobotConfig {
                switch_radius: 0.0,
                ..d
            }),
            SimulationField::SwitchRadius
        );
        assert_eq!(
            field_of(RobotConfig {
                switch_radius: f64::NAN,
                ..d
            }),
            SimulationField::SwitchRadius
        );
        assert_eq!(field_of(RobotConfig { dt: 0.0, ..d }), SimulationField::Dt);
        assert_eq!(field_of(RobotConfig { dt: 2.0, ..d }), SimulationField::Dt);
        // k2 = 100 needs dt ≤ 5 ms.
        assert_eq!(
            field_of(RobotConfig { k2: 100.0, ..d }),
            SimulationField::Dt
        );
        assert_eq!(
            field_of(RobotConfig {
                stall_timeout: 1e-3,
                ..d
            }),
            SimulationField::StallTimeout
        );
        assert_eq!(
            field_of(RobotConfig {
                v_max: Some(-1.0),
                ..d
            }),
            SimulationField::VMax
        );
        assert_eq!(
            field_of(RobotConfig {
                wheel_radius: Some(0.0),
                track_width: Some(1.0),
                ..d
            }),
            SimulationField::WheelRadius
        );
        assert_eq!(
            field_of(RobotConfig {
                initial_pose: InitialPose::At(Pose::new(f64::NAN, 0.0, 0.0)),
                ..d
            }),
            SimulationField::InitialX
        );
        assert_eq!(
            field_of(RobotConfig {
                initial_pose: InitialPose::At(Pose::new(0.0, 0.0, 1e9)),
                ..d
            }),
            SimulationField::InitialTheta
        );
        assert_eq!(
            RobotParams::try_from(RobotConfig {
                track_width: Some(0.3),
                ..d
            }),
            Err(SimulationError::Incomplete {
                given: SimulationField::TrackWidth,
                missing: SimulationField::WheelRadius
            })
        );
    }

    #[test]
    fn explicit_heading_is_wrapped() {
        let p = RobotParams::try_from(RobotConfig {
            initial_pose: InitialPose::At(Pose::new(1.0, 2.0, 3.0 * PI)),
            ..Default::default()
        })
        .unwrap();
        match p.initial_pose() {
            InitialPose::At(pose) => assert!((pose.theta - PI).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
    }
}

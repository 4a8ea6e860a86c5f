//! Optional actuator limits: speed and turn-rate saturation, and
//! acceleration (rate) limits.
//!
//! The law's command is first saturated, `|v| ≤ v_max`, `|ω| ≤ ω_max`; then,
//! with acceleration limits, kept within `a·τ` of the velocity the robot had
//! at the start of the integration step, `τ` being the time since then (so
//! consecutive steps differ by at most `a·dt`). The robot starts at rest, so
//! with acceleration limits it ramps up from zero. Saturation keeps every
//! velocity the simulation reports within `v_max` and `ω_max`. Limits void
//! the law's convergence guarantee: a robot that cannot turn tightly enough
//! may circle a waypoint, which the simulation reports as a stall.

use super::control::Command;
use super::error::{SimulationError, SimulationField};

/// Largest accepted value of any limit (m/s, rad/s, m/s², rad/s²).
pub const MAX_LIMIT: f64 = 1e6;

/// Speed, turn-rate and acceleration limits; `None` means unlimited.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    v_max: Option<f64>,
    omega_max: Option<f64>,
    linear_acceleration: Option<f64>,
    angular_acceleration: Option<f64>,
}

impl Limits {
    /// No limits: the closed loop is exactly eq. (12).
    pub const NONE: Self = Self {
        v_max: None,
        omega_max: None,
        linear_acceleration: None,
        angular_acceleration: None,
    };

    /// Validated limits, each positive and at most [`MAX_LIMIT`] when given.
    ///
    /// * `v_max`: largest `|v|`, m/s.
    /// * `omega_max`: largest `|ω|`, rad/s.
    /// * `linear_acceleration`: largest `|v̇|`, m/s².
    /// * `angular_acceleration`: largest `|ω̇|`, rad/s².
    ///
    /// # Errors
    /// [`SimulationError::InvalidParameter`] naming the field.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::robot::{Command, Limits};
    /// let limits = Limits::new(Some(0.5), Some(1.0), None, None).unwrap();
    /// let c = limits.apply(Command { v: 2.0, omega: -3.0 }, Command::STOP, 0.01);
    /// assert_eq!(c, Command { v: 0.5, omega: -1.0 });
    /// assert!(Limits::new(Some(-1.0), None, None, None).is_err());
    /// ```
    pub fn new(
        v_max: Option<f64>,
        omega_max: Option<f64>,
        linear_acceleration: Option<f64>,
        angular_acceleration: Option<f64>,
    ) -> Result<Self, SimulationError> {
        let check = |field: SimulationField, value: Option<f64>, unit: &str| match value {
            Some(v) if !(v.is_finite() && v > 0.0 && v <= MAX_LIMIT) => {
                Err(SimulationError::InvalidParameter {
                    field,
                    value: v,
                    allowed: format!("a positive number of {unit} up to {MAX_LIMIT:e}, or none"),
                })
            }
            _ => Ok(value),
        };
        Ok(Self {
            v_max: check(SimulationField::VMax, v_max, "m/s")?,
            omega_max: check(SimulationField::OmegaMax, omega_max, "rad/s")?,
            linear_acceleration: check(
                SimulationField::LinearAcceleration,
                linear_acceleration,
                "m/s²",
            )?,
            angular_acceleration: check(
                SimulationField::AngularAcceleration,
                angular_acceleration,
                "rad/s²",
            )?,
        })
    }

    /// Largest `|v|`, m/s.
    pub fn v_max(&self) -> Option<f64> {
        self.v_max
    }

    /// Largest `|ω|`, rad/s.
    pub fn omega_max(&self) -> Option<f64> {
        self.omega_max
    }

    /// Largest `|v̇|`, m/s².
    pub fn linear_acceleration(&self) -> Option<f64> {
        self.linear_acceleration
    }

    /// Largest `|ω̇|`, rad/s².
    pub fn angular_acceleration(&self) -> Option<f64> {
        self.angular_acceleration
    }

    /// Whether no limit is set.
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    /// The command the robot can follow: `command` saturated, then kept
    /// within `a·elapsed` of `start`, the velocity at the start of the step
    /// (itself within the saturation bounds).
    #[inline]
    pub fn apply(&self, command: Command, start: Command, elapsed: f64) -> Command {
        let mut v = command.v;
        let mut omega = command.omega;
        if let Some(m) = self.v_max {
            v = clamp(v, -m, m);
        }
        if let Some(m) = self.omega_max {
            omega = clamp(omega, -m, m);
        }
        if let Some(a) = self.linear_acceleration {
            let band = a * elapsed;
            v = clamp(v, start.v - band, start.v + band);
        }
        if let Some(a) = self.angular_acceleration {
            let band = a * elapsed;
            omega = clamp(omega, start.omega - band, start.omega + band);
        }
        Command { v, omega }
    }
}

/// `value` kept within `[lo, hi]` (`lo ≤ hi`, all finite: plain compares,
/// without the NaN handling of `f64::clamp`).
#[inline(always)]
fn clamp(value: f64, lo: f64, hi: f64) -> f64 {
    if value < lo {
        lo
    } else if value > hi {
        hi
    } else {
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_limits_pass_the_command_through() {
        let c = Command {
            v: -7.0,
            omega: 42.0,
        };
        assert_eq!(Limits::NONE.apply(c, Command::STOP, 0.0), c);
        assert!(Limits::NONE.is_none());
    }

    #[test]
    fn acceleration_keeps_within_the_band() {
        let limits = Limits::new(Some(1.0), None, Some(2.0), Some(10.0)).unwrap();
        let start = Command { v: 0.5, omega: 0.0 };
        let c = limits.apply(
            Command {
                v: 5.0,
                omega: -5.0,
            },
            start,
            0.01,
        );
        assert_eq!(c.v, 0.5 + 2.0 * 0.01);
        assert_eq!(c.omega, -10.0 * 0.01);
        // At the start of the step the band is empty.
        assert_eq!(
            limits.apply(Command { v: 5.0, omega: 1.0 }, start, 0.0),
            start
        );
        // Saturation wins over a wide band.
        let c = limits.apply(Command { v: 5.0, omega: 0.0 }, start, 10.0);
        assert_eq!(c.v, 1.0);
    }

    #[test]
    fn bad_limits_name_their_field() {
        let field = |r: Result<Limits, SimulationError>| match r {
            Err(SimulationError::InvalidParameter { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            field(Limits::new(Some(0.0), None, None, None)),
            SimulationField::VMax
        );
        assert_eq!(
            field(Limits::new(None, Some(f64::NAN), None, None)),
            SimulationField::OmegaMax
        );
        assert_eq!(
            field(Limits::new(None, None, Some(f64::INFINITY), None)),
            SimulationField::LinearAcceleration
        );
        assert_eq!(
            field(Limits::new(None, None, None, Some(2e6))),
            SimulationField::AngularAcceleration
        );
    }
}

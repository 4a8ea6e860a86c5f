//! Wheel speeds of a differential-drive robot: the unicycle's `(v, ω)` on two
//! driven wheels of radius `r` a track `b` apart (the paper's §5.1 robot):
//! `ω_right = (v + ω·b/2) / r`, `ω_left = (v − ω·b/2) / r`.

use super::control::Command;
use super::error::{SimulationError, SimulationField};

/// Smallest accepted wheel radius or track width, metres (a millimetre):
/// wheel speeds are divided by the radius, and a radius near zero would
/// make them overflow to infinity.
pub const MIN_WHEEL_DIMENSION: f64 = 1e-3;

/// Largest accepted wheel radius or track width, metres.
pub const MAX_WHEEL_DIMENSION: f64 = 1e3;

/// Angular speeds of the two driven wheels, rad/s, positive forwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSpeeds {
    /// Left wheel, rad/s.
    pub left: f64,
    /// Right wheel, rad/s.
    pub right: f64,
}

/// Wheel radius and track width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelGeometry {
    wheel_radius: f64,
    track_width: f64,
}

impl WheelGeometry {
    /// Validated geometry.
    ///
    /// * `wheel_radius`: metres, in `[MIN_WHEEL_DIMENSION, MAX_WHEEL_DIMENSION]`.
    /// * `track_width`: distance between the wheels' contact points, metres,
    ///   in `[MIN_WHEEL_DIMENSION, MAX_WHEEL_DIMENSION]`.
    ///
    /// # Errors
    /// [`SimulationError::InvalidParameter`] naming `wheel_radius` or
    /// `track_width`.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::robot::{Command, WheelGeometry};
    /// let g = WheelGeometry::new(0.1, 0.4).unwrap();
    /// // Turning on the spot at 1 rad/s: the wheels spin ±2 rad/s.
    /// let w = g.wheel_speeds(Command { v: 0.0, omega: 1.0 });
    /// assert_eq!((w.left, w.right), (-2.0, 2.0));
    /// ```
    pub fn new(wheel_radius: f64, track_width: f64) -> Result<Self, SimulationError> {
        for (field, value) in [
            (SimulationField::WheelRadius, wheel_radius),
            (SimulationField::TrackWidth, track_width),
        ] {
            if !(MIN_WHEEL_DIMENSION..=MAX_WHEEL_DIMENSION).contains(&value) {
                return Err(SimulationError::InvalidParameter {
                    field,
                    value,
                    allowed: format!(
                        "a number of metres from {MIN_WHEEL_DIMENSION} to {MAX_WHEEL_DIMENSION}"
                    ),
                });
            }
        }
        Ok(Self {
            wheel_radius,
            track_width,
        })
    }

    /// Wheel radius, metres.
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }

    /// Track width, metres.
    pub fn track_width(&self) -> f64 {
        self.track_width
    }

    /// The wheel speeds that realise `command`.
    #[inline]
    pub fn wheel_speeds(&self, command: Command) -> WheelSpeeds {
        let half_track = 0.5 * self.track_width;
        WheelSpeeds {
            left: (command.v - command.omega * half_track) / self.wheel_radius,
            right: (command.v + command.omega * half_track) / self.wheel_radius,
        }
    }

    /// The unicycle command that given wheel speeds realise (the inverse of
    /// [`WheelGeometry::wheel_speeds`]).
    pub fn command(&self, wheels: WheelSpeeds) -> Command {
        Command {
            v: 0.5 * self.wheel_radius * (wheels.right + wheels.left),
            omega: self.wheel_radius * (wheels.right - wheels.left) / self.track_width,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn straight_line_spins_both_wheels_alike() {
        let g = WheelGeometry::new(0.05, 0.3).unwrap();
        let w = g.wheel_speeds(Command { v: 0.3, omega: 0.0 });
        assert_relative_eq!(w.left, 6.0, epsilon = 1e-12);
        assert_relative_eq!(w.right, 6.0, epsilon = 1e-12);
    }

    #[test]
    fn wheel_speeds_round_trip() {
        let g = WheelGeometry::new(0.08, 0.35).unwrap();
        let c = Command {
            v: -0.4,
            omega: 1.7,
        };
        let back = g.command(g.wheel_speeds(c));
        assert_relative_eq!(back.v, c.v, epsilon = 1e-12);
        assert_relative_eq!(back.omega, c.omega, epsilon = 1e-12);
    }

    #[test]
    fn bad_geometry_names_its_field() {
        for (r, b, name) in [
            (0.0, 1.0, SimulationField::WheelRadius),
            (1.0, -1.0, SimulationField::TrackWidth),
            (f64::NAN, 1.0, SimulationField::WheelRadius),
        ] {
            match WheelGeometry::new(r, b) {
                Err(SimulationError::InvalidParameter { field, .. }) => assert_eq!(field, name),
                other => panic!("{other:?}"),
            }
        }
    }
}

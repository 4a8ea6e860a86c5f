//! The tracking error and the Lee et al. (2000) control law (the paper's
//! §5.1, eqs. 11–12).
//!
//! With the robot at `(x, y)` heading `θ` and the target waypoint at
//! `(x_t, y_t)`:
//!
//! * `ρ = |(x_t − x, y_t − y)|`, the distance to the target, metres;
//! * `φ = θ − atan2(y_t − y, x_t − x)`, the heading error, wrapped to
//!   (−π, π]: positive when the target lies to the robot's right.
//!
//! With those signs the unicycle gives eq. (11), `ρ̇ = −v·cos φ`,
//! `φ̇ = (sin φ/ρ)·v + ω`, and the law of eq. (12),
//! `v = k1·ρ·cos φ`, `ω = −k1·sin φ·cos φ − k2·φ`, turns them into
//! `ρ̇ = −k1·ρ·cos²φ ≤ 0` and `φ̇ = −k2·φ`: the heading error decays as
//! `φ0·e^(−k2·t)` and the distance never grows. The robot keeps moving while
//! it turns (backwards while the target is behind it, `|φ| > π/2`).
//!
//! Evaluation, without any trigonometric call beyond the heading's sine and
//! cosine and one `atan2`: with `f = cos θ·Δx + sin θ·Δy` (`ρ·cos φ`, the
//! target's distance ahead) and `l = sin θ·Δx − cos θ·Δy` (`ρ·sin φ`),
//! `φ = atan2(l, f)`, `v = k1·f` and `ω = −k1·((l·f)/ρ²) − k2·φ`.

use std::f64::consts::{PI, TAU};

use nalgebra::Point2;

use super::error::{SimulationError, SimulationField};
use super::unicycle::{Pose, Unicycle};

/// Largest accepted gain, 1/s.
pub const MAX_GAIN: f64 = 100.0;

/// Wraps an angle to (−π, π] radians. Angles already in range are returned
/// unchanged, bit for bit; a non-finite angle gives NaN.
///
/// # Examples
/// ```
/// use std::f64::consts::PI;
/// use patrol_core::robot::wrap_angle;
/// assert_eq!(wrap_angle(-PI), PI);
/// assert_eq!(wrap_angle(0.5), 0.5);
/// assert!((wrap_angle(3.0 * PI + 0.25) - (-PI + 0.25)).abs() < 1e-12);
/// ```
#[inline]
pub fn wrap_angle(angle: f64) -> f64 {
    if angle > -PI && angle <= PI {
        return angle;
    }
    let wrapped = angle - TAU * libm::round(angle / TAU);
    if wrapped <= -PI {
        wrapped + TAU
    } else if wrapped > PI {
        wrapped - TAU
    } else {
        wrapped
    }
}

/// A velocity command for the unicycle (or the velocity it has).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Linear speed along the heading, m/s; negative when reversing.
    pub v: f64,
    /// Turn rate, rad/s, counter-clockwise positive.
    pub omega: f64,
}

impl Command {
    /// At rest.
    pub const STOP: Self = Self { v: 0.0, omega: 0.0 };

    /// Both speeds times `factor`.
    #[inline]
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            v: self.v * factor,
            omega: self.omega * factor,
        }
    }
}

/// Gains of the Lee et al. law, eq. (12).
///
/// Both must be positive: then `φ` decays at rate `k2` and `ρ` at rate
/// `k1·cos²φ` (Lee et al. 2000 prove the closed loop asymptotically stable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeeGains {
    k1: f64,
    k2: f64,
}

impl LeeGains {
    /// The paper's gains for the circle (§5.2) and the polygon (Fig. 9):
    /// `k1 = 1.5`, `k2 = 4`.
    pub const PAPER: Self = Self { k1: 1.5, k2: 4.0 };

    /// The paper's gains for the spline of Fig. 12: `k1 = 1.5`, `k2 = 2.5`.
    pub const PAPER_SPLINE: Self = Self { k1: 1.5, k2: 2.5 };

    /// Validated gains.
    ///
    /// * `k1`: 1/s, the rate at which the distance to the target shrinks
    ///   (`v = k1·ρ` when facing it); in `(0, MAX_GAIN]`.
    /// * `k2`: 1/s, the rate at which the heading error decays; in
    ///   `(0, MAX_GAIN]`.
    ///
    /// # Errors
    /// [`SimulationError::InvalidParameter`] naming `k1` or `k2`.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::robot::LeeGains;
    /// assert_eq!(LeeGains::new(1.5, 4.0).unwrap(), LeeGains::PAPER);
    /// assert!(LeeGains::new(0.0, 4.0).is_err());
    /// ```
    pub fn new(k1: f64, k2: f64) -> Result<Self, SimulationError> {
        for (field, value) in [(SimulationField::K1, k1), (SimulationField::K2, k2)] {
            if !(value.is_finite() && value > 0.0 && value <= MAX_GAIN) {
                return Err(SimulationError::InvalidParameter {
                    field,
                    value,
                    allowed: format!("a positive number of 1/s up to {MAX_GAIN}"),
                });
            }
        }
        Ok(Self { k1, k2 })
    }

    /// `k1`, 1/s.
    pub fn k1(&self) -> f64 {
        self.k1
    }

    /// `k2`, 1/s.
    pub fn k2(&self) -> f64 {
        self.k2
    }

    /// The command of eq. (12) for `robot` tracking `target`. At `ρ = 0` the
    /// heading error is undefined and the command is zero.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Point2;
    /// use patrol_core::robot::{LeeGains, Pose, Unicycle};
    /// // Facing a target 2 m ahead: v = k1·ρ, no turn.
    /// let robot = Unicycle::new(Pose::new(0.0, 0.0, 0.0));
    /// let c = LeeGains::PAPER.command(&robot, Point2::new(2.0, 0.0));
    /// assert_eq!((c.v, c.omega), (3.0, 0.0));
    /// ```
    #[inline]
    pub fn command(&self, robot: &Unicycle, target: Point2<f64>) -> Command {
        self.command_from(&Tracking::new(robot, target))
    }

    #[inline]
    pub(crate) fn command_from(&self, t: &Tracking) -> Command {
        let sin_cos = if t.rho2 > 0.0 {
            (t.lateral * t.forward) / t.rho2
        } else {
            0.0
        };
        Command {
            v: self.k1 * t.forward,
            omega: -self.k1 * sin_cos - self.k2 * t.phi,
        }
    }
}

/// The distance and heading error to a target (eq. 11's ρ and φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingError {
    /// ρ, metres, non-negative.
    pub rho: f64,
    /// φ, radians, in (−π, π]; 0 when ρ = 0.
    pub phi: f64,
}

impl TrackingError {
    /// ρ and φ of `pose` with respect to `target`.
    ///
    /// # Examples
    /// ```
    /// use std::f64::consts::FRAC_PI_2;
    /// use nalgebra::Point2;
    /// use patrol_core::robot::{Pose, TrackingError};
    /// // Heading north, target due east: it lies to the right, φ = +π/2.
    /// let e = TrackingError::new(Pose::new(0.0, 0.0, FRAC_PI_2), Point2::new(3.0, 0.0));
    /// assert_eq!(e.rho, 3.0);
    /// assert!((e.phi - FRAC_PI_2).abs() < 1e-15);
    /// ```
    pub fn new(pose: Pose, target: Point2<f64>) -> Self {
        Tracking::new(&Unicycle::new(pose), target).error()
    }
}

/// The target seen from the robot: the quantities eq. (12) needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tracking {
    /// `ρ·cos φ`, metres: how far the target lies ahead.
    pub forward: f64,
    /// `ρ·sin φ`, metres: how far it lies to the right.
    pub lateral: f64,
    /// `ρ²`, square metres.
    pub rho2: f64,
    /// φ in (−π, π].
    pub phi: f64,
}

impl Tracking {
    #[inline]
    pub(crate) fn new(robot: &Unicycle, target: Point2<f64>) -> Self {
        let position = robot.position();
        let (sin, cos) = (robot.sin_theta(), robot.cos_theta());
        let dx = target.x - position.x;
        let dy = target.y - position.y;
        let forward = cos * dx + sin * dy;
        let lateral = sin * dx - cos * dy;
        let phi = libm::atan2(lateral, forward);
        Self {
            forward,
            lateral,
            rho2: dx * dx + dy * dy,
            // atan2 gives −π for a target straight behind with l = −0.
            phi: if phi == -PI { PI } else { phi },
        }
    }

    pub(crate) fn error(&self) -> TrackingError {
        TrackingError {
            rho: self.rho2.sqrt(),
            phi: self.phi,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn wrap_angle_keeps_the_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(TAU), 0.0);
        assert_relative_eq!(wrap_angle(-3.0 * FRAC_PI_2), FRAC_PI_2, epsilon = 1e-15);
        assert_relative_eq!(
            wrap_angle(1e6),
            1e6 - TAU * (1e6 / TAU).round(),
            epsilon = 1e-9
        );
        for k in -50..50 {
            let a = wrap_angle(k as f64 * 0.77);
            assert!(a > -PI && a <= PI, "{a}");
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    #[test]
    fn heading_error_sign_follows_eq_11() {
        // φ = θ − bearing: target to the left of the heading gives φ < 0.
        let e = TrackingError::new(Pose::new(1.0, 1.0, 0.0), Point2::new(2.0, 2.0));
        assert_relative_eq!(e.phi, -PI / 4.0, epsilon = 1e-15);
        assert_relative_eq!(e.rho, 2f64.sqrt(), epsilon = 1e-15);
        // Straight behind: φ = π, never −π.
        let e = TrackingError::new(Pose::new(0.0, 0.0, 0.0), Point2::new(-1.0, 0.0));
        assert_eq!(e.phi, PI);
        let e = TrackingError::new(Pose::new(0.0, 0.0, 0.0), Point2::new(-1.0, -0.0));
        assert_eq!(e.phi, PI);
    }

    #[test]
    fn command_is_eq_12() {
        let gains = LeeGains::new(1.5, 2.5).unwrap();
        for (theta, tx, ty) in [(0.3, 2.0, -1.0), (2.9, -0.5, 0.2), (-1.0, 0.0, 4.0)] {
            let pose = Pose::new(0.25, -0.5, theta);
            let target = Point2::new(tx, ty);
            let c = gains.command(&Unicycle::new(pose), target);
            let e = TrackingError::new(pose, target);
            let bearing = (ty - pose.y).atan2(tx - pose.x);
            assert_relative_eq!(e.phi, wrap_angle(theta - bearing), epsilon = 1e-12);
            assert_relative_eq!(c.v, 1.5 * e.rho * e.phi.cos(), epsilon = 1e-12);
            assert_relative_eq!(
                c.omega,
                -1.5 * e.phi.sin() * e.phi.cos() - 2.5 * e.phi,
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn command_at_the_target_is_zero() {
        let robot = Unicycle::new(Pose::new(1.0, 2.0, 0.7));
        let c = LeeGains::PAPER.command(&robot, Point2::new(1.0, 2.0));
        assert_eq!(c, Command::STOP);
    }

    #[test]
    fn bad_gains_name_their_field() {
        for (k1, k2, field) in [
            (-1.0, 1.0, SimulationField::K1),
            (f64::NAN, 1.0, SimulationField::K1),
            (1.0, 0.0, SimulationField::K2),
            (1.0, 1e3, SimulationField::K2),
        ] {
            match LeeGains::new(k1, k2) {
                Err(SimulationError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{other:?}"),
            }
        }
    }
}

//! The unicycle model of a differential-drive robot (the paper's §5.1) and
//! its fixed-step fourth-order Runge–Kutta integration under feedback.
//!
//! `ẋ = v·cos θ`, `ẏ = v·sin θ`, `θ̇ = ω`, with the command `(v, ω)` a
//! function of the state (the closed loop of eqs. 11–12), so RK4 evaluates
//! the control law at each of its four stages. The path length `ℓ̇ = |v|` is
//! integrated alongside with the same weights.
//!
//! The heading is carried as the unit vector `(c, s) = (cos θ, sin θ)`, which
//! turns as `ċ = −s·ω`, `ṡ = c·ω`: the model and the law need only `c` and
//! `s`, so a step takes no sine or cosine, and `θ = atan2(s, c)` is computed
//! only when a pose is read. RK4 integrates the four coordinates
//! `(x, y, c, s)` as they are (stage headings are off unit length by at most
//! a factor `√(1 + (ω·dt)²)`, which the law does not mind: its `φ` is scale
//! free) and the heading is renormalised at the end of every step.
//!
//! Evaluation order (part of the numerical contract, so results are
//! bit-identical everywhere; no fused multiply-add): with `h = 0.5 * dt` and
//! stage derivatives `kᵢ = (vᵢ·cᵢ, vᵢ·sᵢ, −(sᵢ·ωᵢ), cᵢ·ωᵢ)`, stage `i + 1`
//! is at `q + h * kᵢ` (stages 2 and 3) or `q + dt * k₃` (stage 4), each
//! coordinate `q`; the step is
//! `q' = q + dt / 6.0 * (((k₁ + 2.0 * k₂) + 2.0 * k₃) + k₄)`, then
//! `(c', s') / sqrt(c'·c' + s'·s')`.

use nalgebra::Point2;

use super::control::Command;

/// Position and heading of the robot in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
    /// Heading θ, radians, counter-clockwise from the x axis.
    pub theta: f64,
}

impl Pose {
    /// A pose from its parts.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }
}

/// A unicycle's state: its position and its heading as the unit vector
/// `(cos θ, sin θ)` (see the [module documentation](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle {
    x: f64,
    y: f64,
    cos: f64,
    sin: f64,
}

/// The result of one RK4 step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4Step {
    /// The state at the end of the step.
    pub unicycle: Unicycle,
    /// Distance travelled during the step, metres (`∫|v| dt` by the RK4
    /// weights).
    pub path_length: f64,
}

impl Unicycle {
    /// The unicycle at `pose`.
    #[inline]
    pub fn new(pose: Pose) -> Self {
        let (sin, cos) = libm::sincos(pose.theta);
        Self {
            x: pose.x,
            y: pose.y,
            cos,
            sin,
        }
    }

    /// The pose, with `θ = atan2(sin θ, cos θ)` in (−π, π].
    #[inline]
    pub fn pose(&self) -> Pose {
        let theta = libm::atan2(self.sin, self.cos);
        Pose::new(
            self.x,
            self.y,
            if theta == -std::f64::consts::PI {
                std::f64::consts::PI
            } else {
                theta
            },
        )
    }

    /// The position, metres.
    #[inline]
    pub fn position(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }

    /// `sin θ` (within rounding of a unit vector with `cos θ`, except at the
    /// inner stages of [`Unicycle::step`]).
    #[inline]
    pub fn sin_theta(&self) -> f64 {
        self.sin
    }

    /// `cos θ`.
    #[inline]
    pub fn cos_theta(&self) -> f64 {
        self.cos
    }

    /// One RK4 step of length `dt` seconds under feedback.
    ///
    /// `now` is the command at the current state (the first stage); the
    /// closure gives the command at a stage state, and receives the time since
    /// the start of the step (`dt / 2` for stages 2 and 3, `dt` for stage 4)
    /// so that rate limits can widen with it.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::robot::{Command, Pose, Unicycle};
    /// // A constant command: a quarter circle of radius 1 in 100 steps.
    /// let turn = Command { v: 1.0, omega: 1.0 };
    /// let mut robot = Unicycle::new(Pose::new(0.0, 0.0, 0.0));
    /// let dt = std::f64::consts::FRAC_PI_2 / 100.0;
    /// for _ in 0..100 {
    ///     robot = robot.step(turn, dt, |_, _| turn).unicycle;
    /// }
    /// let p = robot.pose();
    /// assert!((p.x - 1.0).abs() < 1e-9 && (p.y - 1.0).abs() < 1e-9);
    /// assert!((p.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    /// ```
    #[inline]
    pub fn step<F>(&self, now: Command, dt: f64, mut control: F) -> Rk4Step
    where
        F: FnMut(&Unicycle, f64) -> Command,
    {
        let h = 0.5 * dt;
        let Self { x, y, cos, sin } = *self;
        let derivative = |q: &Unicycle, u: Command| {
            [
                u.v * q.cos,
                u.v * q.sin,
                -(q.sin * u.omega),
                q.cos * u.omega,
            ]
        };
        let at = |k: [f64; 4], scale: f64| Unicycle {
            x: x + scale * k[0],
            y: y + scale * k[1],
            cos: cos + scale * k[2],
            sin: sin + scale * k[3],
        };

        let k1 = derivative(self, now);
        let s2 = at(k1, h);
        let u2 = control(&s2, h);
        let k2 = derivative(&s2, u2);
        let s3 = at(k2, h);
        let u3 = control(&s3, h);
        let k3 = derivative(&s3, u3);
        let s4 = at(k3, dt);
        let u4 = control(&s4, dt);
        let k4 = derivative(&s4, u4);

        let w = dt / 6.0;
        let combine = |i: usize| w * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
        let c = cos + combine(2);
        let s = sin + combine(3);
        let norm = (c * c + s * s).sqrt();
        let speed = ((now.v.abs() + 2.0 * u2.v.abs()) + 2.0 * u3.v.abs()) + u4.v.abs();
        Rk4Step {
            unicycle: Unicycle {
                x: x + combine(0),
                y: y + combine(1),
                cos: c / norm,
                sin: s / norm,
            },
            path_length: w * speed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::control::wrap_angle;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn constant_command_follows_the_exact_arc() {
        let (v, omega, theta0) = (0.7, -0.4, 2.5);
        let cmd = Command { v, omega };
        let mut robot = Unicycle::new(Pose::new(1.0, -2.0, theta0));
        let (dt, steps) = (0.01, 2000);
        let mut length = 0.0;
        for _ in 0..steps {
            let s = robot.step(cmd, dt, |_, _| cmd);
            robot = s.unicycle;
            length += s.path_length;
        }
        let t = dt * steps as f64;
        let theta = theta0 + omega * t;
        let p = robot.pose();
        assert_relative_eq!(
            p.x,
            1.0 + v / omega * (theta.sin() - theta0.sin()),
            epsilon = 1e-10
        );
        assert_relative_eq!(
            p.y,
            -2.0 - v / omega * (theta.cos() - theta0.cos()),
            epsilon = 1e-10
        );
        assert_relative_eq!(p.theta, wrap_angle(theta), epsilon = 1e-10);
        assert_relative_eq!(length, v * t, epsilon = 1e-10);
    }

    #[test]
    fn reversing_counts_distance_and_heading_stays_wrapped() {
        let cmd = Command {
            v: -2.0,
            omega: 3.0,
        };
        let mut robot = Unicycle::new(Pose::new(0.0, 0.0, PI - 1e-3));
        let mut length = 0.0;
        for _ in 0..1000 {
            let s = robot.step(cmd, 0.01, |_, _| cmd);
            assert!(s.unicycle.pose().theta > -PI && s.unicycle.pose().theta <= PI);
            robot = s.unicycle;
            length += s.path_length;
        }
        assert_relative_eq!(length, 20.0, epsilon = 1e-10);
    }

    #[test]
    fn stage_times_are_half_and_full_step() {
        let robot = Unicycle::new(Pose::new(0.0, 0.0, 0.0));
        let mut seen = Vec::new();
        robot.step(Command::STOP, 0.2, |_, tau| {
            seen.push(tau);
            Command::STOP
        });
        assert_eq!(seen, [0.1, 0.1, 0.2]);
    }

    #[test]
    fn fourth_order_convergence_under_feedback() {
        // Steering towards a fixed point: halving dt cuts the error ~16×.
        let law = |u: &Unicycle| {
            let p = u.pose();
            Command {
                v: 1.0 - p.x * 0.1,
                omega: -0.8 * p.y - 0.5 * p.theta.sin(),
            }
        };
        let run = |dt: f64| {
            let mut robot = Unicycle::new(Pose::new(0.0, 1.0, 1.0));
            let steps = (4.0 / dt).round() as usize;
            for _ in 0..steps {
                robot = robot.step(law(&robot), dt, |u, _| law(u)).unicycle;
            }
            robot.pose()
        };
        let reference = run(1e-4);
        let err = |dt: f64| {
            let p = run(dt);
            (p.x - reference.x).hypot(p.y - reference.y)
        };
        let ratio = err(0.04) / err(0.02);
        assert!(ratio > 12.0 && ratio < 20.0, "{ratio}");
    }
}

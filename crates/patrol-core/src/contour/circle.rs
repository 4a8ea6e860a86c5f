//! Circle contours: the paper's case study of §5.2 and eq. (13).

use std::f64::consts::TAU;

use nalgebra::{Point2, Vector2};

use super::{ContourSample, check_coordinate};
use crate::error::ContourError;

/// Sense of travel along a circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Direction {
    /// Counter-clockwise: the angle grows (eq. 13). The default.
    #[default]
    CounterClockwise,
    /// Clockwise: the angle decreases.
    Clockwise,
}

/// A circle of centre `(x'_c, y'_c)` and radius `R'`, travelled from angle
/// `θ'_0` (eq. 13).
#[derive(Debug, Clone, PartialEq)]
pub struct Circle {
    center: Point2<f64>,
    radius: f64,
    theta0: f64,
    direction: Direction,
}

/// Largest accepted `|θ0|`, radians.
pub const MAX_THETA0: f64 = 1e6;

/// Vertices of the polygon that stands for the circle in distance queries
/// when a polyline is needed (its sagitta is `R·(1 − cos(π/4096))`, 3e-7·R).
const POLYLINE_VERTICES: usize = 4096;

impl Circle {
    /// A validated circle.
    ///
    /// * `center`: metres, each coordinate within ±[`super::MAX_COORDINATE`].
    /// * `radius`: metres, in `(0, MAX_COORDINATE]`; zero is refused (the
    ///   frame would not move).
    /// * `theta0`: radians, where sample 0 lies; finite, `|θ0| ≤ 1e6`.
    ///
    /// # Errors
    /// [`ContourError::InvalidNumber`] naming `center[0]`, `center[1]`,
    /// `radius` or `theta0`.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Point2;
    /// use patrol_core::contour::{Circle, Direction};
    /// let c = Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap();
    /// assert!((c.perimeter() - 10.0 * std::f64::consts::PI).abs() < 1e-12);
    /// assert!(Circle::new(Point2::new(0.0, 0.0), 0.0, 0.0, Direction::Clockwise).is_err());
    /// ```
    pub fn new(
        center: Point2<f64>,
        radius: f64,
        theta0: f64,
        direction: Direction,
    ) -> Result<Self, ContourError> {
        check_coordinate(|| "center[0]".into(), center.x)?;
        check_coordinate(|| "center[1]".into(), center.y)?;
        if !(radius.is_finite() && radius > 0.0 && radius <= super::MAX_COORDINATE) {
            return Err(ContourError::InvalidNumber {
                field: "radius".into(),
                value: radius,
                allowed: format!(
                    "a positive number of metres up to {:e}",
                    super::MAX_COORDINATE
                ),
            });
        }
        if !(theta0.is_finite() && theta0.abs() <= MAX_THETA0) {
            return Err(ContourError::InvalidNumber {
                field: "theta0".into(),
                value: theta0,
                allowed: format!("a finite angle in radians within ±{MAX_THETA0:e}"),
            });
        }
        Ok(Self {
            center,
            radius,
            theta0,
            direction,
        })
    }

    /// Centre, metres.
    pub fn center(&self) -> Point2<f64> {
        self.center
    }

    /// Radius, metres.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// `2πR`, metres.
    pub fn perimeter(&self) -> f64 {
        TAU * self.radius
    }

    /// Angle of sample `n` of `p`: `θ0 ± 2πn/p`, computed as
    /// `theta0 + (TAU * n) / p` (counter-clockwise) or `theta0 - …`.
    fn angle(&self, n: u64, p: u64) -> f64 {
        let step = (TAU * n as f64) / p as f64;
        match self.direction {
            Direction::CounterClockwise => self.theta0 + step,
            Direction::Clockwise => self.theta0 - step,
        }
    }

    /// Eq. (13): `x̂' = R'·cos θ + x'_c`, `ŷ' = R'·sin θ + y'_c`, with `libm`'s
    /// cosine and sine so results do not depend on the platform.
    pub(super) fn samples(&self, p: u64) -> Vec<ContourSample> {
        let sense = match self.direction {
            Direction::CounterClockwise => 1.0,
            Direction::Clockwise => -1.0,
        };
        (0..p)
            .map(|n| {
                let theta = self.angle(n, p);
                let (sin, cos) = (libm::sin(theta), libm::cos(theta));
                ContourSample {
                    point: Point2::new(
                        self.radius * cos + self.center.x,
                        self.radius * sin + self.center.y,
                    ),
                    tangent: Vector2::new(-sense * sin, sense * cos),
                    arc_position: self.perimeter() * n as f64 / p as f64,
                }
            })
            .collect()
    }

    /// A regular polygon of 4096 vertices inscribed in the circle.
    pub(super) fn polyline(&self) -> Vec<Point2<f64>> {
        self.samples(POLYLINE_VERTICES as u64)
            .into_iter()
            .map(|s| s.point)
            .collect()
    }

    /// `| |q − c| − R |`, exact.
    pub(super) fn distance_to_curve(&self, q: Point2<f64>) -> f64 {
        ((q - self.center).norm() - self.radius).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn paper_circle() -> Circle {
        Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap()
    }

    #[test]
    fn samples_follow_eq_13() {
        let s = paper_circle().samples(40);
        assert_eq!(s.len(), 40);
        assert_eq!(s[0].point, Point2::new(5.0, 0.0));
        assert_relative_eq!(s[10].point.x, 0.0, epsilon = 1e-12);
        assert_relative_eq!(s[10].point.y, 5.0, epsilon = 1e-12);
        assert_relative_eq!(s[10].tangent.x, -1.0, epsilon = 1e-12);
        assert_relative_eq!(
            s[20].arc_position,
            5.0 * std::f64::consts::PI,
            epsilon = 1e-12
        );
    }

    /// The paper's Fig. 7 starts with 21 branches: p = 40, θ0 = 0 gives 21
    /// distinct abscissae `5·cos(2πn/40)`.
    #[test]
    fn paper_circle_has_21_distinct_abscissae() {
        let mut xs: Vec<f64> = paper_circle()
            .samples(40)
            .iter()
            .map(|s| s.point.x)
            .collect();
        xs.sort_by(f64::total_cmp);
        let mut distinct = vec![xs[0]];
        for x in xs {
            if x - distinct.last().unwrap() > 1e-9 {
                distinct.push(x);
            }
        }
        assert_eq!(distinct.len(), 21);
    }

    #[test]
    fn clockwise_runs_the_other_way() {
        let c = Circle::new(Point2::new(1.0, 2.0), 2.0, 0.0, Direction::Clockwise).unwrap();
        let s = c.samples(4);
        assert_relative_eq!(s[1].point.x, 1.0, epsilon = 1e-12);
        assert_relative_eq!(s[1].point.y, 0.0, epsilon = 1e-12);
        assert_relative_eq!(s[0].tangent.y, -1.0, epsilon = 1e-12);
    }

    #[test]
    fn invalid_circles_name_the_field() {
        let field = |r: Result<Circle, ContourError>| match r.unwrap_err() {
            ContourError::InvalidNumber { field, .. } => field,
            other => panic!("{other:?}"),
        };
        let o = Point2::new(0.0, 0.0);
        let ccw = Direction::CounterClockwise;
        assert_eq!(field(Circle::new(o, -1.0, 0.0, ccw)), "radius");
        assert_eq!(field(Circle::new(o, f64::INFINITY, 0.0, ccw)), "radius");
        assert_eq!(field(Circle::new(o, 1.0, f64::NAN, ccw)), "theta0");
        assert_eq!(
            field(Circle::new(Point2::new(f64::NAN, 0.0), 1.0, 0.0, ccw)),
            "center[0]"
        );
        assert_eq!(
            field(Circle::new(Point2::new(0.0, 1e300), 1.0, 0.0, ccw)),
            "center[1]"
        );
    }

    #[test]
    fn distance_to_curve_is_exact() {
        assert_relative_eq!(paper_circle().distance_to_curve(Point2::new(0.0, 6.5)), 1.5);
        assert_relative_eq!(paper_circle().distance_to_curve(Point2::new(0.0, 0.0)), 5.0);
    }
}

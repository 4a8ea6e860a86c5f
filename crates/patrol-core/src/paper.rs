//! The seed, the three contours of Curiac & Volosencu (2014), §5, with their
//! sample counts and vicinity diameters, the robot of Fig. 12 and the
//! lap-time target of §5.3.
//!
//! Everything that reproduces the paper (the golden files, the robot tests,
//! the benchmarks, `patrol paper`) builds its cases from here, so a case
//! study has one definition. Where the paper leaves a setting open (the
//! seed, the polygon's p, how the spline is parametrised and sampled, the
//! switch radius) the item says so and gives the choice made.
//!
//! # Examples
//! ```
//! use patrol_core::contour::Sampling;
//! use patrol_core::{Plan, Vicinity, paper};
//!
//! // §5.2 without adaptation: W_0 = C[0] + H(0.1, 0.1) = (5 + 1.086, 0.03).
//! let circle = paper::circle().sample(Sampling::Count(paper::CIRCLE_SAMPLES))?;
//! let plan = Plan::new(circle, Vicinity::NONE, paper::chaos());
//! let w = plan.waypoints().next().unwrap()?;
//! assert_eq!((w.x, w.y), (6.086, 0.03));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use nalgebra::Point2;

use crate::contour::{
    Boundary, Circle, Contour, Direction, Parametrization, Polygon, Spline, SplineSpacing,
};
use crate::robot::{LapTimeTarget, LeeGains, RobotConfig, RobotParams};
use crate::{ChaosSpec, HenonParams, HenonState};

/// The seed of every orbit, `(x0, y0) = (0.1, 0.1)`, in the Hénon map's own
/// (mobile) frame, dimensionless.
///
/// The paper states no seed; this one lies inside the trapping region Ω of
/// Fig. 1, so its orbit stays on the attractor under the classical map.
pub const SEED: HenonState = HenonState::new(0.1, 0.1);

/// The map of eq. (1) with the paper's `a = 1.4`, `b = 0.3`
/// ([`HenonParams::CLASSICAL`]), started at [`SEED`].
pub fn chaos() -> ChaosSpec {
    ChaosSpec::new(HenonParams::CLASSICAL, SEED).expect("(0.1, 0.1) lies in Ω")
}

/// Samples per lap of the circle, §5.2: `p = 40`.
pub const CIRCLE_SAMPLES: u64 = 40;

/// The circle of §5.2, eq. (13): `R′ = 5` m around the origin, `θ′0 = 0`,
/// counter-clockwise (Figs. 6 and 7).
///
/// # Examples
/// ```
/// let circle = patrol_core::paper::circle();
/// approx::assert_relative_eq!(circle.perimeter(), 10.0 * std::f64::consts::PI, max_relative = 1e-12);
/// ```
pub fn circle() -> Contour {
    Contour::Circle(
        Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise)
            .expect("the paper's circle is valid"),
    )
}

/// The vertices of the concave polygon of §5.3 (Figs. 8–9), metres, in the
/// order patrolled.
pub const POLYGON_VERTICES: [Point2<f64>; 5] = [
    Point2::new(-4.0, -4.0),
    Point2::new(-2.0, 4.0),
    Point2::new(4.0, 4.0),
    Point2::new(2.0, 2.0),
    Point2::new(4.0, 0.0),
];

/// Samples per lap of the polygon. The paper does not give p; 100 samples
/// lie 0.29 m apart on its 28.8 m perimeter.
pub const POLYGON_SAMPLES: u64 = 100;

/// The vicinity diameter of the polygon, metres, with eq. (10): `d = 1.6`
/// (Fig. 9).
pub const POLYGON_DIAMETER: f64 = 1.6;

/// The concave polygon through [`POLYGON_VERTICES`].
pub fn polygon() -> Contour {
    Contour::Polygon(Polygon::new(POLYGON_VERTICES.to_vec()).expect("the paper's polygon is valid"))
}

/// The knots of the smooth closed curve of Fig. 10, metres.
pub const SPLINE_POINTS: [Point2<f64>; 6] = [
    Point2::new(1.0, 1.0),
    Point2::new(2.0, 1.0),
    Point2::new(5.0, 2.0),
    Point2::new(3.0, 5.0),
    Point2::new(1.0, 5.0),
    Point2::new(2.0, 3.0),
];

/// Samples per lap of the spline: the paper represents it by 220 points
/// (§5.3).
pub const SPLINE_SAMPLES: u64 = 220;

/// The vicinity diameter of the spline, metres, with eq. (10): `d = 0.6`,
/// the value §5.3 reads off Fig. 11 for a lap of about four minutes
/// (Fig. 12).
pub const SPLINE_DIAMETER: f64 = 0.6;

/// The natural cubic spline through [`SPLINE_POINTS`] (Fig. 10).
///
/// The paper names only the natural end condition; the knots are spaced by
/// chord length and the samples by arc length.
///
/// # Examples
/// ```
/// use patrol_core::contour::Sampling;
/// use patrol_core::paper;
///
/// let spline = paper::spline().sample(Sampling::Count(paper::SPLINE_SAMPLES))?;
/// assert_eq!(spline.samples()[0].point, paper::SPLINE_POINTS[0]);
/// assert!((spline.perimeter() - 14.970).abs() < 5e-4);
/// # Ok::<(), patrol_core::ContourError>(())
/// ```
pub fn spline() -> Contour {
    Contour::Spline(
        Spline::new(
            SPLINE_POINTS.to_vec(),
            Boundary::Natural,
            Parametrization::Chordal,
            SplineSpacing::ArcLength,
        )
        .expect("the paper's spline is valid"),
    )
}

/// The robot of Fig. 12 before validation: gains `k1 = 1.5`, `k2 = 2.5`
/// ([`LeeGains::PAPER_SPLINE`]), the other settings at their defaults, and a
/// switch radius the paper does not state: the sample spacing of
/// [`spline`], perimeter / [`SPLINE_SAMPLES`] ≈ 0.068 m.
///
/// The plan advances the mobile frame by one sample spacing per waypoint, so
/// a robot within that distance of its waypoint is there at the plan's own
/// resolution; with it ten laps at d = 0.6 average 74.04 m against the
/// paper's 73.13 m. The lap length depends on this radius more than on any
/// other setting (a wider radius cuts more of each corner).
///
/// The circle and the polygon (Figs. 6 and 9) use
/// [`RobotConfig::default`], whose gains are the paper's `k1 = 1.5`,
/// `k2 = 4`.
pub fn spline_robot_config() -> RobotConfig {
    RobotConfig {
        k1: LeeGains::PAPER_SPLINE.k1(),
        k2: LeeGains::PAPER_SPLINE.k2(),
        switch_radius: spline().perimeter() / SPLINE_SAMPLES as f64,
        ..RobotConfig::default()
    }
}

/// The robot of Fig. 12, [`spline_robot_config`] validated.
pub fn spline_robot() -> RobotParams {
    RobotParams::try_from(spline_robot_config()).expect("the paper's spline robot is valid")
}

/// The robot's mean speed in §5.3, m/s.
pub const TARGET_SPEED: f64 = 0.3;

/// The lap time §5.3 asks for, seconds: about four minutes.
pub const TARGET_LAP_TIME: f64 = 240.0;

/// §5.3's choice of d by program: a lap of [`TARGET_LAP_TIME`] at
/// [`TARGET_SPEED`], searched over Fig. 11's diameters, 0.2 to 1.0 m, with
/// the default tolerance.
pub fn lap_time_target() -> LapTimeTarget {
    LapTimeTarget::new(TARGET_SPEED, TARGET_LAP_TIME, 0.2, 1.0)
}

#[cfg(test)]
mod tests {
    use approx::assert_relative_eq;

    use super::*;
    use crate::contour::Sampling;
    use crate::trapping;

    #[test]
    fn the_seed_lies_in_the_trapping_region() {
        assert!(trapping::contains(SEED));
        let chaos = chaos();
        assert_eq!(chaos.params(), HenonParams::CLASSICAL);
        assert_eq!(chaos.seed(), SEED);
    }

    #[test]
    fn the_circle_starts_at_theta0_and_turns_counter_clockwise() {
        let circle = circle().sample(Sampling::Count(CIRCLE_SAMPLES)).unwrap();
        assert_eq!(circle.len(), 40);
        let (first, second) = (circle.samples()[0].point, circle.samples()[1].point);
        assert_eq!(first, Point2::new(5.0, 0.0));
        assert!(second.y > 0.0);
    }

    #[test]
    fn the_polygon_perimeter_is_the_sum_of_its_edges() {
        let edges = 68f64.sqrt() + 6.0 + 2.0 * 8f64.sqrt() + 80f64.sqrt();
        assert_relative_eq!(polygon().perimeter(), edges, max_relative = 1e-12);
    }

    #[test]
    fn the_spline_robot_switches_at_the_sample_spacing() {
        let robot = spline_robot();
        assert_eq!(robot.gains(), LeeGains::PAPER_SPLINE);
        assert_relative_eq!(robot.switch_radius(), 14.970 / 220.0, max_relative = 1e-4);
        assert_eq!(robot.dt(), RobotConfig::default().dt);
    }
}

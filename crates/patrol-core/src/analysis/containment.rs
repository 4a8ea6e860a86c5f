//! Containment figures for a plan: how far its waypoints stray from their
//! contour samples and from the contour curve.

use super::{AnalysisError, AnalysisField, check_count};
use crate::contour::Contour;
use crate::error::PlanError;
use crate::geometry::CurveIndex;
use crate::plan::{Plan, PlanState, Waypoint};

/// Most waypoints measured by one call.
pub const MAX_WAYPOINTS: u64 = 100_000_000;

/// How well a stretch of a plan keeps to its vicinity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Containment {
    /// Waypoints measured.
    pub waypoints: u64,
    /// Largest `|W_n − C[n mod p]|`, metres. With `fit` at most d/2.
    pub max_offset_from_sample: f64,
    /// Largest distance from a waypoint to the contour curve, metres (never
    /// above `max_offset_from_sample`).
    pub max_distance_to_curve: f64,
    /// Mean distance from a waypoint to the contour curve, metres.
    pub mean_distance_to_curve: f64,
}

/// Measures `count` waypoints of `plan` from `start`.
///
/// `contour` must be the curve the plan was sampled from.
///
/// # Errors
/// [`AnalysisError::CountOutOfRange`] for a count of 0 or over
/// [`MAX_WAYPOINTS`]; a [`PlanError`] stops the measurement and is returned
/// as `Ok(Err(_))` so the caller can tell it apart from bad settings.
pub fn containment(
    plan: &Plan,
    contour: &Contour,
    start: PlanState,
    count: u64,
) -> Result<Result<Containment, PlanError>, AnalysisError> {
    check_count(AnalysisField::Count, count, 1, MAX_WAYPOINTS)?;
    let mut measure = Measure::new(plan, contour);
    for waypoint in plan.waypoints_from(start).take(count as usize) {
        match waypoint {
            Ok(w) => measure.add(&w),
            Err(e) => return Ok(Err(e)),
        }
    }
    Ok(Ok(measure.finish()))
}

/// Measures `waypoints`, already computed from `plan`: the figures
/// [`containment`] gives for the same stretch, bit for bit, without
/// computing it again.
///
/// # Errors
/// [`AnalysisError::CountOutOfRange`] for no waypoints or over
/// [`MAX_WAYPOINTS`].
pub fn containment_of(
    plan: &Plan,
    contour: &Contour,
    waypoints: &[Waypoint],
) -> Result<Containment, AnalysisError> {
    check_count(
        AnalysisField::Count,
        waypoints.len() as u64,
        1,
        MAX_WAYPOINTS,
    )?;
    let mut measure = Measure::new(plan, contour);
    for w in waypoints {
        measure.add(w);
    }
    Ok(measure.finish())
}

/// The running figures over waypoints in plan order.
struct Measure<'a> {
    plan: &'a Plan,
    index: CurveIndex,
    result: Containment,
    sum: f64,
}

impl<'a> Measure<'a> {
    fn new(plan: &'a Plan, contour: &Contour) -> Self {
        Self {
            plan,
            index: CurveIndex::new(contour),
            result: Containment {
                waypoints: 0,
                max_offset_from_sample: 0.0,
                max_distance_to_curve: 0.0,
                mean_distance_to_curve: 0.0,
            },
            sum: 0.0,
        }
    }

    fn add(&mut self, w: &Waypoint) {
        let point = nalgebra::Point2::new(w.x, w.y);
        let offset = (point - self.plan.contour().sample_for_index(w.index).point).norm();
        let distance = self.index.distance(point, offset).min(offset);
        let r = &mut self.result;
        r.max_offset_from_sample = r.max_offset_from_sample.max(offset);
        r.max_distance_to_curve = r.max_distance_to_curve.max(distance);
        self.sum += distance;
        r.waypoints += 1;
    }

    fn finish(mut self) -> Containment {
        self.result.mean_distance_to_curve = self.sum / self.result.waypoints as f64;
        self.result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Circle, Direction, Sampling};
    use crate::{Adaptation, ChaosSpec, HenonParams, HenonState, Orientation, Vicinity};
    use nalgebra::Point2;

    #[test]
    fn fit_keeps_within_half_the_diameter_and_curve_distance_is_exact_for_circles() {
        let circle = Contour::Circle(
            Circle::new(Point2::new(1.0, -2.0), 10.0, 0.3, Direction::Clockwise).unwrap(),
        );
        let d = 0.8;
        let plan = Plan::new(
            circle.sample(Sampling::Count(97)).unwrap(),
            Vicinity::new(Adaptation::Fit { diameter: d }, Orientation::Tangent).unwrap(),
            ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
        );
        let c = containment(&plan, &circle, plan.initial_state(), 20_000)
            .unwrap()
            .unwrap();
        assert_eq!(c.waypoints, 20_000);
        assert!(c.max_offset_from_sample <= d / 2.0);
        // The attractor reaches well out towards the rim.
        assert!(c.max_offset_from_sample > 0.3 * d);
        assert!(c.max_distance_to_curve <= c.max_offset_from_sample);
        // Cross-check the curve distance by its exact formula.
        let mut exact_max: f64 = 0.0;
        for w in plan.waypoints().take(20_000) {
            let w = w.unwrap();
            exact_max = exact_max.max(((w.x - 1.0).hypot(w.y + 2.0) - 10.0).abs());
        }
        approx::assert_relative_eq!(c.max_distance_to_curve, exact_max, epsilon = 1e-12);
    }

    #[test]
    fn measuring_computed_waypoints_gives_the_same_figures_bit_for_bit() {
        let circle = Contour::Circle(
            Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap(),
        );
        let plan = Plan::new(
            circle.sample(Sampling::Count(40)).unwrap(),
            Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap(),
            ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
        );
        let start = plan.initial_state();
        let waypoints: Vec<Waypoint> = plan
            .waypoints_from(start)
            .take(1000)
            .map(Result::unwrap)
            .collect();
        let again = containment(&plan, &circle, start, 1000).unwrap().unwrap();
        let of = containment_of(&plan, &circle, &waypoints).unwrap();
        assert_eq!(format!("{again:?}"), format!("{of:?}"));
        assert_eq!(
            again.mean_distance_to_curve.to_bits(),
            of.mean_distance_to_curve.to_bits()
        );
        assert!(containment_of(&plan, &circle, &[]).is_err());
    }

    #[test]
    fn zero_count_is_refused() {
        let circle = Contour::Circle(
            Circle::new(Point2::new(0.0, 0.0), 1.0, 0.0, Direction::Clockwise).unwrap(),
        );
        let plan = Plan::new(
            circle.sample(Sampling::Count(10)).unwrap(),
            Vicinity::NONE,
            ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
        );
        assert!(containment(&plan, &circle, plan.initial_state(), 0).is_err());
    }
}

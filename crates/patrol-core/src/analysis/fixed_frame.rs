//! The paper's Lemma (eqs. 4–7): the distance between two trajectories is the
//! same in the mobile frame F and the stationary frame F', so the composite
//! system keeps the Hénon map's Lyapunov exponents. This module estimates the
//! largest exponent from the waypoints themselves, measured in the
//! stationary frame: two plans whose seeds differ by `δ0` advance together;
//! each step the world-frame distance between their waypoints is logged and
//! the second orbit is pulled back to distance `δ0` along the separation
//! (Benettin's two-trajectory method).

use super::{AnalysisError, AnalysisField, check_count};
use crate::henon::HenonState;
use crate::plan::Plan;
use crate::progress::{NoProgress, Progress, REPORT_EVERY, checkpoint};

/// Most steps of one estimate.
pub const MAX_STEPS: u64 = 100_000_000;

/// Separation of the two seeds in the Hénon plane.
pub const INITIAL_SEPARATION: f64 = 1e-9;

/// The largest Lyapunov exponent estimated in the stationary frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedFrameEstimate {
    /// Estimate of λ1 per step.
    pub exponent: f64,
    /// Steps averaged over.
    pub steps: u64,
}

/// Estimates λ1 of the composite system of `plan` over `steps` waypoints,
/// after `transient` waypoints.
///
/// # Errors
/// [`AnalysisError::CountOutOfRange`] for counts out of range;
/// [`AnalysisError::Escapes`] if the orbit escapes.
pub fn fixed_frame_exponent(
    plan: &Plan,
    transient: u64,
    steps: u64,
) -> Result<FixedFrameEstimate, AnalysisError> {
    fixed_frame_exponent_with_progress(plan, transient, steps, &mut NoProgress)
}

/// [`fixed_frame_exponent`], reporting the steps taken (transient and
/// averaged) of `transient + steps` to `progress`.
///
/// # Errors
/// As [`fixed_frame_exponent`]'s.
pub fn fixed_frame_exponent_with_progress(
    plan: &Plan,
    transient: u64,
    steps: u64,
    progress: &mut dyn Progress,
) -> Result<FixedFrameEstimate, AnalysisError> {
    check_count(AnalysisField::Transient, transient, 0, MAX_STEPS)?;
    check_count(AnalysisField::Steps, steps, 1, MAX_STEPS)?;
    let params = plan.chaos().params();
    let transform = plan.vicinity().transform(plan.chaos().bound());
    let samples = plan.contour().samples();
    let p = samples.len();

    let total = transient + steps;
    progress.stage("fixed-frame exponent");
    let mut h = plan.chaos().seed();
    for step in 0..transient {
        if step % REPORT_EVERY == 0 {
            checkpoint(progress, step, total)?;
        }
        h = params.step(h);
    }
    let mut shadow = HenonState::new(h.x + INITIAL_SEPARATION, h.y);
    let world_separation = |a: HenonState, b: HenonState, tangent| {
        let (oa, ob) = (
            transform.offset_in_world(a, tangent),
            transform.offset_in_world(b, tangent),
        );
        (oa - ob).norm()
    };
    let mut sample = (transient % p as u64) as usize;
    let mut before = world_separation(h, shadow, samples[sample].tangent);
    let mut log_sum = 0.0;
    for n in 0..steps {
        if n % REPORT_EVERY == 0 {
            checkpoint(progress, transient + n, total)?;
        }
        h = params.step(h);
        shadow = params.step(shadow);
        if !h.is_finite() || !shadow.is_finite() {
            return Err(AnalysisError::Escapes {
                after_steps: transient + n + 1,
            });
        }
        let c = &samples[sample];
        // Waypoints in the stationary frame: C[n] + T(h), C[n] + T(h').
        let w = c.point + transform.offset_in_world(h, c.tangent);
        let w_shadow = c.point + transform.offset_in_world(shadow, c.tangent);
        let after = (w - w_shadow).norm();
        log_sum += (after / before).ln();
        // Pull the shadow back to δ0 from h along the separation (in F).
        let (dx, dy) = (shadow.x - h.x, shadow.y - h.y);
        let len = (dx * dx + dy * dy).sqrt();
        shadow = HenonState::new(
            h.x + dx * (INITIAL_SEPARATION / len),
            h.y + dy * (INITIAL_SEPARATION / len),
        );
        sample = (sample + 1) % p;
        before = world_separation(h, shadow, samples[sample].tangent);
    }
    progress.report(total, total);
    Ok(FixedFrameEstimate {
        exponent: log_sum / steps as f64,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::lyapunov_spectrum;
    use crate::contour::{Circle, Contour, Direction, Polygon, Sampling};
    use crate::{Adaptation, ChaosSpec, HenonParams, Orientation, Vicinity};
    use nalgebra::Point2;

    fn plain_lambda1() -> f64 {
        lyapunov_spectrum(
            HenonParams::CLASSICAL,
            HenonState::new(0.1, 0.1),
            1000,
            1_000_000,
            0,
        )
        .unwrap()
        .exponents[0]
    }

    /// The paper's §5.2 circle: R = 5, p = 40, no adaptation.
    #[test]
    fn circle_keeps_the_map_exponent() {
        let circle =
            Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap();
        let contour = Contour::Circle(circle).sample(Sampling::Count(40)).unwrap();
        let chaos = ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap();
        let plan = Plan::new(contour, Vicinity::NONE, chaos);
        let estimate = fixed_frame_exponent(&plan, 1000, 1_000_000).unwrap();
        let lambda1 = plain_lambda1();
        assert!(
            (estimate.exponent - lambda1).abs() < 0.01,
            "fixed frame {} vs map {lambda1}",
            estimate.exponent
        );
    }

    /// Scaling and rotating the offset (fit, tangent) changes nothing either.
    #[test]
    fn fitted_rotated_polygon_keeps_the_map_exponent() {
        let polygon = Polygon::new(
            [
                (-4.0, -4.0),
                (-2.0, 4.0),
                (4.0, 4.0),
                (2.0, 2.0),
                (4.0, 0.0),
            ]
            .map(|(x, y)| Point2::new(x, y))
            .to_vec(),
        )
        .unwrap();
        let contour = Contour::Polygon(polygon)
            .sample(Sampling::Count(100))
            .unwrap();
        let vicinity =
            Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Tangent).unwrap();
        let chaos = ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap();
        let estimate =
            fixed_frame_exponent(&Plan::new(contour, vicinity, chaos), 1000, 1_000_000).unwrap();
        assert!(
            (estimate.exponent - plain_lambda1()).abs() < 0.01,
            "{}",
            estimate.exponent
        );
    }
}

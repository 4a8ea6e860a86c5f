//! The probability that a fleet detects an intruder (Agmon, Kraus &
//! Kaminka, ICRA 2008; Elmaliach, Agmon & Kaminka 2009).
//!
//! An intruder who knows the patrol algorithm, but not its secret, picks a
//! boundary point and needs to stay there for a time τ unseen. Over a run of
//! duration T, the team *detects* a penetration at point P if P is watched
//! (some robot within the sensor range r of it) at some time in every
//! window of length τ inside `[0, T]`, that is, if P's longest unwatched
//! interval, the initial one from t = 0 and the last one up to T included,
//! is at most τ: P's worst idleness ([`super::PointIdleness::worst`]).
//!
//! For a fleet whose secret (or seed) is drawn at random, the detection
//! probability of P is the fraction of secrets for which the team detects
//! there; the intruder picks the weakest point, so the figure of merit is
//! the minimum over the boundary. [`DetectionTally`] estimates it from n
//! runs with independently derived secrets: at each point the fraction of
//! runs that detect, with its Wilson score interval (Wilson 1927), which
//! keeps its coverage near 0 and 1 where the normal approximation fails.
//!
//! A deterministic sweep detects at P in every run or in none: its
//! probability is 1 at every point for τ at least its worst idleness.

use nalgebra::Point2;

use super::surveillance::PointIdleness;

/// The normal quantile of a two-sided 95 % interval.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// Detection at one boundary point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointDetection {
    /// Arc-length position of the point from the contour's start, metres.
    pub arc_position: f64,
    /// The point, metres.
    pub point: Point2<f64>,
    /// Runs in which the team detected a penetration there.
    pub detected: u64,
    /// `detected / runs`.
    pub probability: f64,
    /// The Wilson interval of the probability at the tally's confidence.
    pub interval: (f64, f64),
}

/// A detection-probability estimate over the boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionEstimate {
    /// The intruder's time at its point, seconds.
    pub tau: f64,
    /// Runs, each with its own secret or seed.
    pub runs: u64,
    /// Every boundary point, along the contour.
    pub points: Vec<PointDetection>,
    /// The weakest point: the least probability (the first such point along
    /// the contour).
    pub weakest: PointDetection,
    /// The probability averaged over the boundary points.
    pub mean: f64,
}

/// Counts, point by point, the runs that detect a penetration of duration
/// τ.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionTally {
    tau: f64,
    runs: u64,
    points: Vec<(f64, Point2<f64>)>,
    detected: Vec<u64>,
}

/// Why a detection tally refuses a value.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DetectionError {
    /// τ is not a positive number of seconds.
    #[error("tau = {0} is not allowed: expected a positive number of seconds")]
    Tau(f64),
    /// A run watched other boundary points than the first.
    #[error("a run's boundary has {got} points where the first had {expected}")]
    Boundary {
        /// Points of the first run.
        expected: usize,
        /// Points of this run.
        got: usize,
    },
}

impl DetectionTally {
    /// An empty tally for penetrations of `tau` seconds.
    ///
    /// # Errors
    /// [`DetectionError::Tau`] unless `tau` is positive and finite.
    pub fn new(tau: f64) -> Result<Self, DetectionError> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(DetectionError::Tau(tau));
        }
        Ok(Self {
            tau,
            runs: 0,
            points: Vec::new(),
            detected: Vec::new(),
        })
    }

    /// Adds one run's idleness profile ([`super::FleetSimulation::surveillance_profile`]).
    ///
    /// # Errors
    /// [`DetectionError::Boundary`] when the profile's points are not the
    /// first run's in number.
    pub fn add(&mut self, profile: &[PointIdleness]) -> Result<(), DetectionError> {
        if self.runs == 0 {
            self.points = profile.iter().map(|p| (p.arc_position, p.point)).collect();
            self.detected = vec![0; profile.len()];
        } else if profile.len() != self.points.len() {
            return Err(DetectionError::Boundary {
                expected: self.points.len(),
                got: profile.len(),
            });
        }
        for (count, p) in self.detected.iter_mut().zip(profile) {
            if p.worst <= self.tau {
                *count += 1;
            }
        }
        self.runs += 1;
        Ok(())
    }

    /// Runs tallied so far.
    pub fn runs(&self) -> u64 {
        self.runs
    }

    /// The estimate so far, with Wilson intervals at the normal quantile `z`
    /// ([`Z_95`] for 95 %); none before the first run.
    pub fn estimate(&self, z: f64) -> Option<DetectionEstimate> {
        if self.runs == 0 || self.points.is_empty() {
            return None;
        }
        let n = self.runs;
        let points: Vec<PointDetection> = self
            .points
            .iter()
            .zip(&self.detected)
            .map(|(&(arc_position, point), &detected)| PointDetection {
                arc_position,
                point,
                detected,
                probability: detected as f64 / n as f64,
                interval: wilson_interval(detected, n, z),
            })
            .collect();
        let weakest = *points
            .iter()
            .reduce(|best, p| if p.detected < best.detected { p } else { best })?;
        let mean = points.iter().map(|p| p.probability).sum::<f64>() / points.len() as f64;
        Some(DetectionEstimate {
            tau: self.tau,
            runs: n,
            points,
            weakest,
            mean,
        })
    }
}

/// The Wilson score interval of a proportion: `successes` of `n` trials at
/// the normal quantile `z`, within [0, 1]; `(0, 1)` for no trial.
///
/// # Examples
/// ```
/// use patrol_core::robot::detection::{Z_95, wilson_interval};
/// let (lo, hi) = wilson_interval(50, 100, Z_95);
/// assert!((lo - 0.4038).abs() < 1e-4 && (hi - 0.5962).abs() < 1e-4);
/// // All successes: the interval still has width.
/// let (lo, hi) = wilson_interval(20, 20, Z_95);
/// assert!(lo > 0.83 && lo < 0.84 && hi == 1.0);
/// ```
pub fn wilson_interval(successes: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = successes as f64 / n_f;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n_f)) / (1.0 + z2 / n_f);
    let half = z / (1.0 + z2 / n_f) * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(worst: &[f64]) -> Vec<PointIdleness> {
        worst
            .iter()
            .enumerate()
            .map(|(i, &w)| PointIdleness {
                arc_position: i as f64,
                point: Point2::new(i as f64, 0.0),
                worst: w,
                mean: 0.0,
            })
            .collect()
    }

    #[test]
    fn a_point_is_detected_when_its_worst_gap_is_at_most_tau() {
        let mut tally = DetectionTally::new(10.0).unwrap();
        assert!(tally.estimate(Z_95).is_none());
        tally.add(&profile(&[5.0, 10.0, 12.0])).unwrap();
        tally.add(&profile(&[11.0, 9.0, 12.0])).unwrap();
        tally.add(&profile(&[1.0, 1.0, 9.9])).unwrap();
        tally.add(&profile(&[1.0, 1.0, 30.0])).unwrap();
        let e = tally.estimate(Z_95).unwrap();
        assert_eq!(e.runs, 4);
        let detected: Vec<u64> = e.points.iter().map(|p| p.detected).collect();
        assert_eq!(detected, [3, 4, 1]);
        assert_eq!(e.weakest.arc_position, 2.0);
        assert_eq!(e.weakest.probability, 0.25);
        assert_eq!(e.mean, (0.75 + 1.0 + 0.25) / 3.0);
        for p in &e.points {
            assert!(p.interval.0 <= p.probability && p.probability <= p.interval.1);
        }
        assert_eq!(e.points[1].interval.1, 1.0);
        assert_eq!(
            tally.add(&profile(&[1.0])),
            Err(DetectionError::Boundary {
                expected: 3,
                got: 1
            })
        );
        assert_eq!(DetectionTally::new(0.0), Err(DetectionError::Tau(0.0)));
        assert!(matches!(DetectionTally::new(f64::NAN), Err(DetectionError::Tau(t)) if t.is_nan()));
    }

    #[test]
    fn wilson_intervals_shrink_as_runs_grow_and_cover_the_estimate() {
        let mut last = 1.0;
        for n in [10u64, 40, 160, 640, 2560] {
            let (lo, hi) = wilson_interval(n * 3 / 10, n, Z_95);
            assert!(lo < 0.3 && 0.3 < hi);
            assert!(hi - lo < last);
            last = hi - lo;
        }
        // Width about 2·z·√(p(1−p)/n) for large n.
        let (lo, hi) = wilson_interval(768, 2560, Z_95);
        let normal = 2.0 * Z_95 * (0.3f64 * 0.7 / 2560.0).sqrt();
        assert!(((hi - lo) / normal - 1.0).abs() < 0.01);
        assert_eq!(wilson_interval(0, 0, Z_95), (0.0, 1.0));
        assert_eq!(wilson_interval(0, 5, Z_95).0, 0.0);
    }
}

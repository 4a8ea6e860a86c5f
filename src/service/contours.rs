//! One copy of each sampled contour among the sessions that patrol it.
//!
//! Every session parses its own plan, and so samples its own contour: ten
//! thousand robots on one boundary held ten thousand copies of the same
//! samples (1.6 kB each for the 40 samples of a small circle, 40 bytes a
//! sample). The pool keeps a weak reference to each contour a live session
//! holds, found by the hash of its bits; a new session whose contour has
//! the same bits as one in the pool takes that one instead
//! ([`Plan::sharing`]). Same bits give the same waypoints, so sharing is
//! invisible in everything a session sends. A contour leaves the pool with
//! its last session.

use std::collections::HashMap;
use std::hash::{DefaultHasher, Hash as _, Hasher as _};
use std::sync::{Arc, Mutex, Weak};

use patrol_core::Plan;
use patrol_core::contour::SampledContour;

/// Dead entries are swept from the whole pool once this many contours
/// have been added since the last sweep (a bucket is swept whenever it is
/// visited).
const SWEEP_EVERY: usize = 1024;

/// Sampled contours held by live sessions, by the hash of their bits.
#[derive(Debug, Default)]
pub struct SharedContours {
    inner: Mutex<Pool>,
}

#[derive(Debug, Default)]
struct Pool {
    by_hash: HashMap<u64, Vec<Weak<SampledContour>>>,
    added_since_sweep: usize,
}

impl SharedContours {
    /// `plan` on the pool's copy of its contour, the contour added to the
    /// pool when it has none with the same bits.
    pub fn share(&self, plan: Plan) -> Plan {
        let contour = plan.shared_contour();
        let hash = bits_hash(contour);
        let mut pool = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        let bucket = pool.by_hash.entry(hash).or_default();
        bucket.retain(|w| w.strong_count() > 0);
        if let Some(shared) = bucket
            .iter()
            .filter_map(Weak::upgrade)
            .find(|c| c.same_bits(contour))
        {
            drop(pool);
            return plan.sharing(&shared);
        }
        bucket.push(Arc::downgrade(contour));
        pool.added_since_sweep += 1;
        if pool.added_since_sweep >= SWEEP_EVERY {
            pool.by_hash.retain(|_, bucket| {
                bucket.retain(|w| w.strong_count() > 0);
                !bucket.is_empty()
            });
            pool.added_since_sweep = 0;
        }
        plan
    }

    /// How many distinct contours the pool holds, live or not yet swept.
    #[cfg(test)]
    fn len(&self) -> usize {
        let pool = self.inner.lock().unwrap();
        pool.by_hash.values().map(Vec::len).sum()
    }
}

fn bits_hash(contour: &SampledContour) -> u64 {
    let mut hasher = DefaultHasher::new();
    for bits in contour.bits() {
        bits.hash(&mut hasher);
    }
    hasher.finish()
}

#[cfg(test)]
mod tests {
    use nalgebra::Point2;
    use patrol_core::contour::{Circle, Contour, Direction, Sampling};
    use patrol_core::{Adaptation, Orientation, Vicinity, paper};

    use super::*;

    fn plan(center_x: f64) -> Plan {
        let circle = Circle::new(
            Point2::new(center_x, 0.0),
            5.0,
            0.25,
            Direction::CounterClockwise,
        )
        .unwrap();
        let contour = Contour::Circle(circle).sample(Sampling::Count(40)).unwrap();
        let vicinity =
            Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap();
        Plan::new(contour, vicinity, paper::chaos())
    }

    fn waypoints(plan: &Plan) -> Vec<[u64; 2]> {
        plan.waypoints()
            .take(500)
            .map(|w| {
                let w = w.unwrap();
                [w.x.to_bits(), w.y.to_bits()]
            })
            .collect()
    }

    #[test]
    fn plans_of_one_contour_share_its_samples_and_their_waypoints_stay() {
        let pool = SharedContours::default();
        let first = pool.share(plan(1.0));
        let alone = plan(1.0);
        let second = pool.share(plan(1.0));
        assert!(Arc::ptr_eq(first.shared_contour(), second.shared_contour()));
        assert!(!Arc::ptr_eq(first.shared_contour(), alone.shared_contour()));
        assert_eq!(waypoints(&second), waypoints(&alone));
        assert_eq!(pool.len(), 1);
    }

    #[test]
    fn contours_equal_as_numbers_but_not_in_bits_are_kept_apart() {
        // A centre at -0.0 and one at 0.0 compare equal, and their samples
        // may differ in the sign of a zero.
        let pool = SharedContours::default();
        let positive = pool.share(plan(0.0));
        let negative = pool.share(plan(-0.0));
        let same = positive
            .shared_contour()
            .same_bits(negative.shared_contour());
        assert_eq!(
            Arc::ptr_eq(positive.shared_contour(), negative.shared_contour()),
            same
        );
        assert_eq!(waypoints(&negative), waypoints(&plan(-0.0)));
    }

    #[test]
    fn a_contour_leaves_the_pool_with_its_last_plan() {
        let pool = SharedContours::default();
        for i in 0..2 * SWEEP_EVERY {
            drop(pool.share(plan(i as f64)));
        }
        // Swept once SWEEP_EVERY were added; the rest wait for the next.
        assert!(pool.len() < SWEEP_EVERY + 1, "{}", pool.len());
        let kept = pool.share(plan(0.5));
        let again = pool.share(plan(0.5));
        assert!(Arc::ptr_eq(kept.shared_contour(), again.shared_contour()));
    }
}

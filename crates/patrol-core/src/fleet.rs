//! Fleets: k robots patrolling one contour and vicinity, each on its own
//! chaotic orbit, spread along the contour by arc length.
//!
//! A fleet is k single-robot plans. Robot `id` of a fleet whose generator
//! is `chaos` follows the plan of [`robot_chaos`]`(chaos, id)` from the
//! start index of its offset ([`start_index`]): its waypoints are that
//! single-robot plan's, bit for bit, so an ally reproduces any robot of a
//! fleet with the single-robot planner alone.
//!
//! # The derivation, for allies reproducing it bit for bit
//!
//! With `id` as UTF-8 and `BE32(len)` its length in bytes:
//!
//! - **Paper's mode** (a seed `h₀ = (x, y)`, given or from a key): the
//!   robot's seed is the first point of Ω among the candidates of
//!   `SHA-256("patrol/fleet/seed/v1" ‖ 0x00 ‖ BE64(bits(x)) ‖ BE64(bits(y))
//!   ‖ BE32(len) ‖ id ‖ k)`, `k = 0, 1, …` as one byte, each digest read as
//!   in [`crate::seed_from_key`]. The robot's orbit is then validated as any
//!   seed's ([`ChaosSpec::new`]).
//! - **Keyed mode** (a secret `s`, epochs of m waypoints): the robot's
//!   secret is `HMAC-SHA-256(s, "patrol/fleet/secret/v1" ‖ 0x00 ‖ BE32(len)
//!   ‖ id)`, 32 bytes, with the same m; its epochs follow from it as any
//!   secret's ([`crate::keyed`]). Knowing one robot's secret tells nothing
//!   of the fleet's or of another robot's.
//! - **Trials** (for estimates over many secrets or seeds, such as a
//!   detection probability): trial n's fleet generator is seeded with the
//!   first point of Ω among the candidates of `SHA-256("patrol/fleet/trial/v1"
//!   ‖ 0x00 ‖ BE64(bits(x)) ‖ BE64(bits(y)) ‖ BE64(n) ‖ k)`, or keyed with
//!   `HMAC-SHA-256(s, "patrol/fleet/trial/v1" ‖ 0x00 ‖ BE64(n))` and the same
//!   m ([`trial_chaos`]); its robots derive theirs from it as above.
//! - **Start**: robot i of k without an offset starts at arc length
//!   `i · L / k` along the lap (L the contour's perimeter); with an offset,
//!   there. Its first waypoint is the one of the sample nearest that arc
//!   length (ties to the lower index, and across the lap's end to sample
//!   0), at index [`start_index`]: the plan's `start_index`, reached by
//!   iterating its own orbit from its seed.

use hmac::{Hmac, Mac};
use sha2::{Digest, Sha256};

use crate::chaos::{ChaosSpec, ValidatedSeeds, seed_in_omega};
use crate::contour::SampledContour;
use crate::error::{ChaosError, PlanError};
use crate::henon::HenonState;
use crate::keyed::{ChaosSecret, Reseeding};
use crate::plan::{LANES, Planner, Waypoint, step_lanes};

/// Most robots in one fleet.
pub const MAX_ROBOTS: usize = 64;

/// Longest robot id, bytes.
pub const MAX_ROBOT_ID_BYTES: usize = 128;

/// The seed of robot `id` in a fleet seeded with `fleet_seed` (the paper's
/// mode; see the [module documentation](self)).
///
/// # Examples
/// ```
/// use patrol_core::{HenonState, fleet, trapping};
/// let fleet_seed = HenonState::new(0.1, 0.1);
/// let alpha = fleet::robot_seed(fleet_seed, "alpha");
/// assert!(trapping::contains(alpha));
/// assert_ne!(alpha, fleet::robot_seed(fleet_seed, "bravo"));
/// assert_eq!(alpha, fleet::robot_seed(fleet_seed, "alpha"));
/// ```
pub fn robot_seed(fleet_seed: HenonState, id: &str) -> HenonState {
    seed_in_omega(
        Sha256::new()
            .chain_update(b"patrol/fleet/seed/v1\0")
            .chain_update(fleet_seed.x.to_bits().to_be_bytes())
            .chain_update(fleet_seed.y.to_bits().to_be_bytes())
            .chain_update((id.len() as u32).to_be_bytes())
            .chain_update(id.as_bytes()),
    )
}

/// The chaos secret of robot `id` in a fleet keyed with `fleet` (see the
/// [module documentation](self)).
pub fn robot_secret(fleet: &ChaosSecret, id: &str) -> ChaosSecret {
    let mut mac = <Hmac<Sha256> as Mac>::new_from_slice(fleet.expose())
        .expect("HMAC takes a key of any length");
    mac.update(b"patrol/fleet/secret/v1\0");
    mac.update(&(id.len() as u32).to_be_bytes());
    mac.update(id.as_bytes());
    ChaosSecret::derived(mac.finalize().into_bytes().into())
}

/// The generator of robot `id` in a fleet whose generator is `fleet`: the
/// same map, seeded from [`robot_seed`] or keyed with [`robot_secret`] and
/// the fleet's epoch length. Seeds validated before are remembered in
/// `seeds`.
///
/// # Errors
/// The validation errors of [`ChaosSpec::new`] for the derived seed (for a
/// non-classical map whose orbit from it escapes or is not chaotic; never
/// for the classical map in practice).
pub fn robot_chaos(
    fleet: &ChaosSpec,
    id: &str,
    seeds: &ValidatedSeeds,
) -> Result<ChaosSpec, ChaosError> {
    match fleet.reseeding() {
        Some(reseeding) => ChaosSpec::keyed(
            fleet.params(),
            Reseeding::new(
                robot_secret(reseeding.secret(), id),
                u64::from(reseeding.every()),
            )?,
        ),
        None => ChaosSpec::new_remembered(fleet.params(), robot_seed(fleet.seed(), id), seeds),
    }
}

/// The fleet generator of trial `n` of an estimate over many secrets (or
/// seeds) drawn from the fleet's `fleet` (see the [module
/// documentation](self)): independent of every other trial's, and of the
/// fleet's own.
///
/// # Errors
/// As [`robot_chaos`]'s.
pub fn trial_chaos(
    fleet: &ChaosSpec,
    n: u64,
    seeds: &ValidatedSeeds,
) -> Result<ChaosSpec, ChaosError> {
    const LABEL: &[u8] = b"patrol/fleet/trial/v1\0";
    match fleet.reseeding() {
        Some(reseeding) => {
            let mut mac = <Hmac<Sha256> as Mac>::new_from_slice(reseeding.secret().expose())
                .expect("HMAC takes a key of any length");
            mac.update(LABEL);
            mac.update(&n.to_be_bytes());
            ChaosSpec::keyed(
                fleet.params(),
                Reseeding::new(
                    ChaosSecret::derived(mac.finalize().into_bytes().into()),
                    u64::from(reseeding.every()),
                )?,
            )
        }
        None => {
            let seed = fleet.seed();
            let trial = seed_in_omega(
                Sha256::new()
                    .chain_update(LABEL)
                    .chain_update(seed.x.to_bits().to_be_bytes())
                    .chain_update(seed.y.to_bits().to_be_bytes())
                    .chain_update(n.to_be_bytes()),
            );
            ChaosSpec::new_remembered(fleet.params(), trial, seeds)
        }
    }
}

/// The default arc length of robot `i` of `k`: `i · L / k`, metres.
pub fn default_offset(contour: &SampledContour, i: usize, k: usize) -> f64 {
    contour.perimeter() * i as f64 / k as f64
}

/// The index of the first waypoint of a robot starting at arc length
/// `offset` (metres, in `[0, L)`): the sample whose arc position is nearest,
/// ties to the lower index, and past the last sample's midpoint to the
/// lap's end, sample 0.
pub fn start_index(contour: &SampledContour, offset: f64) -> u64 {
    let samples = contour.samples();
    // The first sample at or past the offset; samples are in increasing
    // arc position from 0.
    let after = samples.partition_point(|s| s.arc_position < offset);
    let (before_gap, after_gap, after_index) = if after == samples.len() {
        (
            offset - samples[after - 1].arc_position,
            contour.perimeter() - offset,
            0,
        )
    } else if after == 0 {
        return 0;
    } else {
        (
            offset - samples[after - 1].arc_position,
            samples[after].arc_position - offset,
            after,
        )
    };
    if after_gap < before_gap {
        after_index as u64
    } else {
        (after - 1) as u64
    }
}

/// Waypoints of several planners at once.
///
/// Each planner's orbit is one dependency chain of eq. (1): a step needs
/// the one before, so one planner leaves most of a core idle. Independent
/// planners stepped in turn overlap in the processor; the waypoints are
/// exactly each planner's own.
#[derive(Debug, Clone)]
pub struct FleetPlanner {
    planners: Vec<Planner>,
}

impl FleetPlanner {
    /// The planners of a fleet, in order.
    pub fn new(planners: Vec<Planner>) -> Self {
        Self { planners }
    }

    /// The planners, each after the waypoints yielded so far.
    pub fn planners(&self) -> &[Planner] {
        &self.planners
    }

    /// The next `count` waypoints of every planner: `out[r]` is cleared and
    /// receives planner r's. Bit for bit what each planner yields alone.
    ///
    /// # Errors
    /// The first planner (by index) whose orbit left its validated region
    /// (non-classical maps only), with its error; `out` then holds what was
    /// computed.
    ///
    /// # Panics
    /// If `out` has fewer rows than there are planners.
    pub fn fill(
        &mut self,
        count: usize,
        out: &mut [Vec<Waypoint>],
    ) -> Result<(), (usize, PlanError)> {
        assert!(out.len() >= self.planners.len(), "one row per planner");
        for row in out.iter_mut() {
            row.clear();
            row.reserve(count);
        }
        let mut failed = None;
        for (chunk, (planners, rows)) in self
            .planners
            .chunks_mut(LANES)
            .zip(out.chunks_mut(LANES))
            .enumerate()
        {
            if let Some((r, e)) = step_lanes(planners, count, rows) {
                failed.get_or_insert((chunk * LANES + r, e));
            }
        }
        failed.map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Contour, Sampling};
    use crate::henon::HenonParams;
    use crate::plan::Plan;
    use crate::vicinity::{Adaptation, Orientation, Vicinity};
    use crate::{paper, trapping};
    use std::sync::Arc;

    const SECRET: &str = "5a1e2f9c7b3d8e4a6c0f1b2d3e4f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4c5";

    fn vicinity() -> Vicinity {
        Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap()
    }

    #[test]
    fn seeds_are_separated_by_id_and_by_fleet_seed() {
        let a = robot_seed(paper::SEED, "alpha");
        assert!(trapping::contains(a));
        assert_ne!(a, robot_seed(paper::SEED, "alph"));
        assert_ne!(a, robot_seed(HenonState::new(0.1, 0.100000001), "alpha"));
        // Not the key-derived seed of the same text.
        assert_ne!(a, crate::seed_from_key("alpha").unwrap());
    }

    #[test]
    fn secrets_are_separated_by_id() {
        let fleet = ChaosSecret::from_hex(SECRET).unwrap();
        let a = robot_secret(&fleet, "alpha");
        assert_eq!(a.expose().len(), 32);
        assert_ne!(a.expose(), robot_secret(&fleet, "bravo").expose());
        assert_ne!(a.expose(), fleet.expose());
        assert_eq!(a.expose(), robot_secret(&fleet, "alpha").expose());
    }

    #[test]
    fn keyed_robots_keep_the_fleet_epoch_length() {
        let fleet = ChaosSpec::keyed(
            HenonParams::CLASSICAL,
            Reseeding::new(ChaosSecret::from_hex(SECRET).unwrap(), 24).unwrap(),
        )
        .unwrap();
        let robot = robot_chaos(&fleet, "alpha", &ValidatedSeeds::default()).unwrap();
        assert_eq!(robot.reseeding().unwrap().every(), 24);
    }

    #[test]
    fn starts_are_the_nearest_sample_by_arc_length() {
        // 40 samples on a circle of radius 5: 0.785 m apart.
        let contour = paper::circle().sample(Sampling::Count(40)).unwrap();
        let l = contour.perimeter();
        let gap = l / 40.0;
        assert_eq!(start_index(&contour, 0.0), 0);
        assert_eq!(start_index(&contour, 0.49 * gap), 0);
        assert_eq!(start_index(&contour, 0.51 * gap), 1);
        assert_eq!(start_index(&contour, 10.0 * gap), 10);
        assert_eq!(start_index(&contour, 39.4 * gap), 39);
        // Nearer the lap's end than the last sample: sample 0.
        assert_eq!(start_index(&contour, 39.6 * gap), 0);
        for k in 1..=8 {
            for i in 0..k {
                let expected = (40.0 * i as f64 / k as f64).round() as u64;
                assert_eq!(
                    start_index(&contour, default_offset(&contour, i, k)),
                    expected
                );
            }
        }
    }

    #[test]
    fn a_fleet_yields_each_planner_s_own_waypoints() {
        let contour = Arc::new(
            paper::polygon()
                .sample(Sampling::Count(paper::POLYGON_SAMPLES))
                .unwrap(),
        );
        let keyed = |every| {
            ChaosSpec::keyed(
                HenonParams::CLASSICAL,
                Reseeding::new(ChaosSecret::from_hex(SECRET).unwrap(), every).unwrap(),
            )
            .unwrap()
        };
        let seeds = ValidatedSeeds::default();
        // Every adaptation and orientation the planner is specialised for,
        // each with its chaos in the paper's mode, and with the fit:
        // epochs of every length against the planner's blocks of steps (a
        // restart at every step, several per block, one across blocks).
        let d = 1.6;
        let mut cases = Vec::new();
        for adaptation in [
            Adaptation::None,
            Adaptation::Paper { diameter: d },
            Adaptation::Fit { diameter: d },
        ] {
            for orientation in [Orientation::Fixed, Orientation::Tangent] {
                cases.push((adaptation, orientation, paper::chaos()));
            }
        }
        for every in [1, 16, 300] {
            cases.push((
                Adaptation::Fit { diameter: d },
                Orientation::Fixed,
                keyed(every),
            ));
        }
        for (adaptation, orientation, fleet) in &cases {
            let vicinity = || Vicinity::new(*adaptation, *orientation).unwrap();
            // 11 robots: a full lane of 8 and a partial one.
            let ids: Vec<String> = (0..11).map(|i| format!("robot-{i}")).collect();
            let plans: Vec<Plan> = ids
                .iter()
                .map(|id| {
                    Plan::new(
                        Arc::clone(&contour),
                        vicinity(),
                        robot_chaos(fleet, id, &seeds).unwrap(),
                    )
                })
                .collect();
            let starts: Vec<u64> = (0..ids.len())
                .map(|i| start_index(&contour, default_offset(&contour, i, ids.len())))
                .collect();
            let planners = plans
                .iter()
                .zip(&starts)
                .map(|(plan, &s)| plan.waypoints_from(plan.state_at(s).unwrap()))
                .collect();
            let mut fleet_planner = FleetPlanner::new(planners);
            let mut first = vec![Vec::new(); ids.len()];
            let mut then = vec![Vec::new(); ids.len()];
            fleet_planner.fill(300, &mut first).unwrap();
            fleet_planner.fill(77, &mut then).unwrap();
            for (((plan, &s), first), then) in plans.iter().zip(&starts).zip(&first).zip(&then) {
                let alone: Vec<Waypoint> = plan
                    .waypoints_from(plan.state_at(s).unwrap())
                    .take(377)
                    .map(Result::unwrap)
                    .collect();
                assert_eq!(first[..], alone[..300], "{adaptation:?} {orientation:?}");
                assert_eq!(then[..], alone[300..], "{adaptation:?} {orientation:?}");
                assert_eq!(then[0].index, s + 300);
            }
        }
    }

    #[test]
    fn planners_with_nothing_in_common_are_stepped_in_turn() {
        // Different contours, one keyed and two not, and a planner already
        // part-way: each still yields exactly its own waypoints.
        let seeds = ValidatedSeeds::default();
        let keyed = ChaosSpec::keyed(
            HenonParams::CLASSICAL,
            Reseeding::new(ChaosSecret::from_hex(SECRET).unwrap(), 5).unwrap(),
        )
        .unwrap();
        let plans = [
            Plan::new(
                paper::circle().sample(Sampling::Count(40)).unwrap(),
                vicinity(),
                robot_chaos(&paper::chaos(), "a", &seeds).unwrap(),
            ),
            Plan::new(
                paper::polygon().sample(Sampling::Count(100)).unwrap(),
                vicinity(),
                robot_chaos(&keyed, "b", &seeds).unwrap(),
            ),
            Plan::new(
                paper::spline().sample(Sampling::Count(220)).unwrap(),
                vicinity(),
                paper::chaos(),
            ),
        ];
        let mut planners: Vec<Planner> = plans.iter().map(Plan::waypoints).collect();
        planners[2].nth(6);
        let alone: Vec<Vec<Waypoint>> = planners
            .iter()
            .map(|p| p.clone().take(90).map(Result::unwrap).collect())
            .collect();
        let mut fleet = FleetPlanner::new(planners);
        let mut out = vec![Vec::new(); 3];
        fleet.fill(90, &mut out).unwrap();
        assert_eq!(out, alone);
    }

    #[test]
    fn robots_on_one_contour_do_not_share_orbits() {
        let seeds = ValidatedSeeds::default();
        let contour = Contour::Circle(
            crate::contour::Circle::new(
                nalgebra::Point2::new(0.0, 0.0),
                5.0,
                0.0,
                crate::contour::Direction::CounterClockwise,
            )
            .unwrap(),
        )
        .sample(Sampling::Count(40))
        .unwrap();
        let a = Plan::new(
            contour.clone(),
            vicinity(),
            robot_chaos(&paper::chaos(), "a", &seeds).unwrap(),
        );
        let b = Plan::new(
            contour,
            vicinity(),
            robot_chaos(&paper::chaos(), "b", &seeds).unwrap(),
        );
        let wa: Vec<_> = a.waypoints().take(50).map(Result::unwrap).collect();
        let wb: Vec<_> = b.waypoints().take(50).map(Result::unwrap).collect();
        assert!(wa.iter().zip(&wb).all(|(p, q)| p.x != q.x));
    }
}

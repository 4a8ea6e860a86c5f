//! The planner: waypoints by relative motion (the paper's step 4, eqs. 3 and
//! 13), `W_n = C[n mod p] + T(h_{n+1})` with `h_0` the seed and
//! `h_{k+1} = H(h_k)`. A keyed plan ([`crate::keyed`]) replaces `h_{jm}` by
//! epoch j's derived start at every multiple of m; between those the
//! recurrence is the same.

use std::sync::Arc;

use nalgebra::Vector2;

use crate::chaos::ChaosSpec;
use crate::contour::{ContourSample, SampledContour};
use crate::error::PlanError;
use crate::henon::{HenonParams, HenonState};
use crate::keyed::{EPOCH_BATCH, EpochSeeder, plan_identity};
use crate::vicinity::{OffsetKernel, Vicinity, VicinityTransform};

/// Largest index [`Plan::state_at`] seeks to by iterating from the seed
/// (about five seconds of work).
pub const MAX_SEEK_INDEX: u64 = 1_000_000_000;

/// One waypoint `W_n` in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// n, counted from 0 at the first waypoint of the plan.
    pub index: u64,
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
}

/// All that is needed to continue a plan: the index of the next waypoint and
/// the Hénon state `h_n` whose image gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanState {
    /// Index n of the next waypoint.
    pub next_index: u64,
    /// `h_n`: the next waypoint uses `H(h_n) = h_{n+1}`.
    pub henon: HenonState,
}

/// A validated plan: the sampled contour, the vicinity and the chaos.
#[derive(Debug, Clone)]
pub struct Plan {
    contour: Arc<SampledContour>,
    vicinity: Vicinity,
    chaos: ChaosSpec,
    transform: VicinityTransform,
    /// Keyed plans only: the epochs' starting states.
    epochs: Option<Arc<EpochSeeder>>,
}

impl Plan {
    /// A plan from its parts.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Point2;
    /// use patrol_core::contour::{Circle, Contour, Direction, Sampling};
    /// use patrol_core::{ChaosSpec, HenonParams, HenonState, Plan, Vicinity};
    /// let circle = Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap();
    /// let contour = Contour::Circle(circle).sample(Sampling::Count(40)).unwrap();
    /// let chaos = ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap();
    /// let plan = Plan::new(contour, Vicinity::NONE, chaos);
    /// let w: Vec<_> = plan.waypoints().take(2).collect::<Result<_, _>>().unwrap();
    /// // W_0 = C[0] + h_1 with h_1 = H(0.1, 0.1) = (1.086, 0.03).
    /// assert_eq!((w[0].x, w[0].y), (5.0 + 1.086, 0.03));
    /// ```
    ///
    /// A keyed `chaos` ([`ChaosSpec::keyed`]) is bound here to the plan's
    /// identity ([`plan_identity`]): its seed becomes epoch 0's start.
    pub fn new(
        contour: impl Into<Arc<SampledContour>>,
        vicinity: Vicinity,
        chaos: ChaosSpec,
    ) -> Self {
        let contour = contour.into();
        let transform = vicinity.transform(chaos.bound());
        let (chaos, epochs) = match chaos.reseeding() {
            None => (chaos, None),
            Some(reseeding) => {
                let identity = plan_identity(&contour, &vicinity, chaos.params());
                let seeder = EpochSeeder::new(reseeding, &identity);
                let seed = seeder.epoch_start(0);
                (chaos.with_derived_seed(seed), Some(Arc::new(seeder)))
            }
        };
        Self {
            contour,
            vicinity,
            chaos,
            transform,
            epochs,
        }
    }

    /// The epoch length m of a keyed plan; `None` in the paper's mode.
    pub fn reseed_every(&self) -> Option<u64> {
        self.epochs.as_ref().map(|e| e.every())
    }

    /// The transform T of this plan's vicinity, with its constants folded.
    pub fn transform(&self) -> &VicinityTransform {
        &self.transform
    }

    /// The sampled contour `C[0..p)`.
    pub fn contour(&self) -> &SampledContour {
        &self.contour
    }

    /// The sampled contour, shared: plans built on it (a fleet's robots)
    /// hold the same samples, not copies.
    pub fn shared_contour(&self) -> &Arc<SampledContour> {
        &self.contour
    }

    /// This plan on `contour` instead of its own copy, when the two have
    /// the same bits ([`SampledContour::same_bits`]): plans made apart (the
    /// sessions of robots on one boundary) can then share one set of
    /// samples, and give the same waypoints as before. Unchanged otherwise.
    #[must_use]
    pub fn sharing(mut self, contour: &Arc<SampledContour>) -> Self {
        if !Arc::ptr_eq(&self.contour, contour) && self.contour.same_bits(contour) {
            self.contour = Arc::clone(contour);
        }
        self
    }

    /// The vicinity.
    pub fn vicinity(&self) -> Vicinity {
        self.vicinity
    }

    /// The chaotic generator.
    pub fn chaos(&self) -> &ChaosSpec {
        &self.chaos
    }

    /// The state at the start of the plan: index 0, the seed.
    pub fn initial_state(&self) -> PlanState {
        PlanState {
            next_index: 0,
            henon: self.chaos.seed(),
        }
    }

    /// The state before waypoint `index`, by iterating the map from the seed
    /// (O(index) time, O(1) memory), or for a keyed plan from the start of
    /// its epoch (O(m), any index).
    ///
    /// # Errors
    /// [`PlanError::StartOutOfRange`] beyond [`MAX_SEEK_INDEX`] (paper's
    /// mode only).
    pub fn state_at(&self, index: u64) -> Result<PlanState, PlanError> {
        if let Some(epochs) = &self.epochs {
            return Ok(PlanState {
                next_index: index,
                henon: epochs.state_before(index),
            });
        }
        if index > MAX_SEEK_INDEX {
            return Err(PlanError::StartOutOfRange {
                index,
                max: MAX_SEEK_INDEX,
            });
        }
        let params = self.chaos.params();
        let mut henon = self.chaos.seed();
        for _ in 0..index {
            henon = params.step(henon);
        }
        Ok(PlanState {
            next_index: index,
            henon,
        })
    }

    /// Waypoints from the start, lazily.
    #[inline]
    pub fn waypoints(&self) -> Planner {
        self.waypoints_from(self.initial_state())
    }

    /// Waypoints continuing from a saved state, bit-identical to the
    /// uninterrupted sequence.
    // Inlined, so that the caller's planner stays a local whose address
    // never escapes: the keyed path's out-of-line refill can then not touch
    // it, and the recurrence's state stays in registers in both modes.
    #[inline]
    pub fn waypoints_from(&self, state: PlanState) -> Planner {
        let p = self.contour.len() as u64;
        let mut state = state;
        let epochs = self.epochs.clone().map(|seeder| {
            let every = seeder.every();
            let mut epochs = Box::new(EpochCursor {
                until_reseed: every - state.next_index % every,
                batch: u64::MAX,
                starts: [HenonState::new(0.0, 0.0); EPOCH_BATCH],
                seeder,
            });
            if state.next_index % every == 0 {
                state.henon = epochs.epoch_start(state.next_index / every);
            }
            epochs
        });
        Planner {
            plan: self.clone(),
            sample: (state.next_index % p) as usize,
            epochs,
            state,
            stopped: false,
        }
    }
}

/// An endless iterator over a plan's waypoints, in O(1) memory.
///
/// Items are `Err` only for non-classical maps whose orbit leaves the region
/// it was validated in; the iterator then ends, so no waypoint outside the
/// vicinity is ever produced.
#[derive(Debug, Clone)]
pub struct Planner {
    plan: Plan,
    state: PlanState,
    /// `state.next_index mod p`, kept incrementally to avoid a division.
    sample: usize,
    /// Keyed plans only: where the next epoch starts. `state` is kept ready
    /// for the next waypoint: at an epoch's end it already holds the next
    /// epoch's start, so the recurrence in `next` is the paper's in both
    /// modes and the epoch bookkeeping stays off its dependency chain.
    epochs: Option<Box<EpochCursor>>,
    stopped: bool,
}

/// A keyed planner's position among its epochs, with the starts of a batch
/// of them derived ahead.
#[derive(Debug, Clone)]
struct EpochCursor {
    seeder: Arc<EpochSeeder>,
    /// Waypoints left in the current epoch, the next one included (1 to m).
    until_reseed: u64,
    /// The batch `starts` holds (`u64::MAX`: none yet).
    batch: u64,
    starts: [HenonState; EPOCH_BATCH],
}

impl EpochCursor {
    /// Counts one waypoint yielded; at the epoch's end, the next epoch's
    /// start (`next_index` is the index of its first waypoint).
    #[inline(always)]
    fn advance(&mut self, next_index: u64) -> Option<HenonState> {
        self.until_reseed -= 1;
        if self.until_reseed == 0 {
            self.until_reseed = self.seeder.every();
            Some(self.epoch_start(next_index / self.seeder.every()))
        } else {
            None
        }
    }

    #[cold]
    #[inline(never)]
    fn epoch_start(&mut self, epoch: u64) -> HenonState {
        let batch = epoch / EPOCH_BATCH as u64;
        if batch != self.batch {
            self.starts = self.seeder.epoch_starts(batch);
            self.batch = batch;
        }
        self.starts[(epoch % EPOCH_BATCH as u64) as usize]
    }
}

impl Planner {
    /// The state to continue from after the last waypoint yielded.
    pub fn state(&self) -> PlanState {
        self.state
    }

    /// The plan being followed.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The next waypoint, without moving on: the one the last waypoint
    /// yielded faces. `None` where the plan can go no further (past the
    /// largest index, or out of the validated region).
    pub fn following(&self) -> Option<Waypoint> {
        self.clone().next().and_then(Result::ok)
    }

    /// Pushes the next `count` waypoints onto `out`: bit for bit what
    /// `count` calls of [`Iterator::next`] yield, the same operations in the
    /// same order, made faster for a map with a proven bound by a loop with
    /// the vicinity transform's adaptation and orientation fixed at compile
    /// time, the contour's samples walked as a slice up to each lap's end,
    /// and nothing but eq. (1) on the orbit's dependency chain (the
    /// waypoints of eq. 13 hang off it). Returns how many were pushed:
    /// fewer than `count` only when the planner had stopped.
    ///
    /// # Errors
    /// The orbit left its validated region (non-classical maps only): `out`
    /// then holds the waypoints before it and the planner is stopped.
    pub fn extend_into(
        &mut self,
        count: usize,
        out: &mut Vec<Waypoint>,
    ) -> Result<usize, PlanError> {
        if count >= BLOCKED_MIN && !self.stopped && self.plan.chaos.bound_is_proven() {
            if self.epochs.is_none() {
                self.step_fused(count, out);
            } else {
                step_group::<1>(std::slice::from_mut(self), count, std::slice::from_mut(out));
            }
            return Ok(count);
        }
        for done in 0..count {
            match self.next() {
                Some(Ok(w)) => out.push(w),
                Some(Err(e)) => return Err(e),
                None => return Ok(done),
            }
        }
        Ok(count)
    }

    /// [`Planner::extend_into`] for a plan in the paper's mode (no epochs)
    /// with a proven bound: never fails.
    fn step_fused(&mut self, count: usize, out: &mut Vec<Waypoint>) {
        let Planner {
            plan,
            state,
            sample,
            ..
        } = self;
        let HenonParams { a, b } = plan.chaos.params();
        plan.transform.specialised(FusedWaypoints {
            a,
            b,
            samples: plan.contour.samples(),
            count,
            state,
            sample,
            out,
        });
    }
}

/// A run of one planner's waypoints in one loop: each step of eq. (1), in
/// the contract's order (as `HenonParams::step`), then its waypoint
/// (eq. 13) from the lane's next sample.
struct FusedWaypoints<'a> {
    a: f64,
    b: f64,
    samples: &'a [ContourSample],
    count: usize,
    /// The planner's state and `next_index mod p`, left after the run.
    state: &'a mut PlanState,
    sample: &'a mut usize,
    out: &'a mut Vec<Waypoint>,
}

impl OffsetKernel for FusedWaypoints<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self, offset: impl Fn(HenonState, Vector2<f64>) -> Vector2<f64> + Copy) {
        let Self {
            a,
            b,
            samples,
            count,
            state,
            sample,
            out,
        } = self;
        let p = samples.len();
        let (mut x, mut y) = (state.henon.x, state.henon.y);
        let mut at = *sample;
        let mut next = state.next_index;
        let mut done = 0;
        // In runs up to the lap's end, the samples' slice walked in turn.
        while done < count {
            let run = (count - done).min(p - at);
            let first = next;
            out.extend(samples[at..at + run].iter().zip(0..).map(
                |(c, i): (&ContourSample, u64)| {
                    (x, y) = ((y + 1.0) - (a * x) * x, b * x);
                    let o = offset(HenonState::new(x, y), c.tangent);
                    Waypoint {
                        index: first + i,
                        x: c.point.x + o.x,
                        y: c.point.y + o.y,
                    }
                },
            ));
            done += run;
            next += run as u64;
            at += run;
            if at == p {
                at = 0;
            }
        }
        *state = PlanState {
            next_index: next,
            henon: HenonState::new(x, y),
        };
        *sample = at;
    }
}

/// Fewest waypoints [`Planner::extend_into`] makes in its fast loops: below
/// it, their set-up costs more than they save.
const BLOCKED_MIN: usize = 16;

impl Iterator for Planner {
    type Item = Result<Waypoint, PlanError>;

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        if self.stopped {
            return None;
        }
        let chaos = &self.plan.chaos;
        let index = self.state.next_index;
        let h = chaos.params().step(self.state.henon);
        if !chaos.bound_is_proven() && !chaos.bound().contains(h) {
            self.stopped = true;
            return Some(Err(PlanError::OrbitLeftBound { index }));
        }
        let samples = self.plan.contour.samples();
        let c = &samples[self.sample];
        let offset = self.plan.transform.offset_in_world(h, c.tangent);
        self.sample += 1;
        if self.sample == samples.len() {
            self.sample = 0;
        }
        self.state = PlanState {
            next_index: index + 1,
            henon: h,
        };
        if let Some(epochs) = &mut self.epochs {
            if let Some(start) = epochs.advance(index + 1) {
                self.state.henon = start;
            }
        }
        Some(Ok(Waypoint {
            index,
            x: c.point.x + offset.x,
            y: c.point.y + offset.y,
        }))
    }
}

/// Most planners [`step_lanes`] steps side by side.
pub(crate) const LANES: usize = 8;

/// Steps up to [`LANES`] planners `count` times each, side by side,
/// pushing each planner's waypoints onto its row of `rows`: bit for bit each
/// planner's own [`Planner::next`], the same operations in the same order,
/// with the planners' states in local arrays so that their independent
/// chains of eq. (1) overlap in the processor. Returns the first lane that
/// failed, with its error; every lane before it then holds one waypoint
/// more than the lanes from it on.
///
/// The fast path needs what a fleet's planners share: one sampled contour,
/// one vicinity transform, one map with a proven bound. Other planners are
/// stepped in turn through [`Planner::next`].
pub(crate) fn step_lanes(
    planners: &mut [Planner],
    count: usize,
    rows: &mut [Vec<Waypoint>],
) -> Option<(usize, PlanError)> {
    debug_assert!(planners.len() <= LANES && rows.len() >= planners.len());
    let shared = planners.first().is_some_and(|first| {
        planners.iter().all(|p| {
            !p.stopped
                && p.plan.chaos.bound_is_proven()
                && Arc::ptr_eq(&p.plan.contour, &first.plan.contour)
                && p.plan.transform == first.plan.transform
                && p.plan.chaos.params() == first.plan.chaos.params()
                && p.epochs.as_ref().map(|e| e.seeder.every())
                    == first.epochs.as_ref().map(|e| e.seeder.every())
        })
    });
    if shared {
        step_shared(planners, count, rows);
        return None;
    }
    step_in_turn(planners, count, rows)
}

/// [`step_lanes`] for planners with nothing in common.
fn step_in_turn(
    planners: &mut [Planner],
    count: usize,
    rows: &mut [Vec<Waypoint>],
) -> Option<(usize, PlanError)> {
    for _ in 0..count {
        for (r, (planner, row)) in planners.iter_mut().zip(rows.iter_mut()).enumerate() {
            match planner.next() {
                Some(Ok(w)) => row.push(w),
                Some(Err(e)) => return Some((r, e)),
                None => return None,
            }
        }
    }
    None
}

/// [`step_lanes`] for up to [`LANES`] planners of one contour, transform
/// and proven-bounded map, none stopped: never fails. Stepped in groups of
/// 8, 4, 2 and 1, each a fixed number of lanes, so that the lanes' loop
/// unrolls and their states stay in registers.
fn step_shared(planners: &mut [Planner], count: usize, rows: &mut [Vec<Waypoint>]) {
    let mut first = 0;
    while first < planners.len() {
        let left = planners.len() - first;
        let (lanes, rows) = (&mut planners[first..], &mut rows[first..]);
        first += match left {
            8.. => step_group::<8>(lanes, count, rows),
            4.. => step_group::<4>(lanes, count, rows),
            2.. => step_group::<2>(lanes, count, rows),
            _ => step_group::<1>(lanes, count, rows),
        };
    }
}

/// Steps of the lanes' orbits [`step_group`] computes before turning them
/// into waypoints: one block's orbits (`128 × N` states, 16 KiB for eight
/// lanes) stay in the first-level cache between the two passes.
const ORBIT_BLOCK: usize = 128;

/// Steps the first `N` of `planners` `count` times onto the first `N`
/// rows, as [`step_shared`]; returns `N`.
///
/// In blocks of [`ORBIT_BLOCK`] steps, two passes: the orbits of eq. (1),
/// all lanes' chains side by side and nothing else on them, then each
/// lane's waypoints from its orbit (eq. 13), whose steps do not depend on
/// each other. Per waypoint the operations are [`Planner::next`]'s.
// Indexed loops: each step walks the lanes' arrays side by side.
#[allow(clippy::needless_range_loop)]
#[inline(never)]
fn step_group<const N: usize>(
    planners: &mut [Planner],
    count: usize,
    rows: &mut [Vec<Waypoint>],
) -> usize {
    let lanes = &mut planners[..N];
    let plan = lanes[0].plan.clone();
    let HenonParams { a, b } = plan.chaos.params();
    let samples = plan.contour.samples();
    let every = lanes[0].epochs.as_ref().map(|e| e.seeder.every());
    let mut xs: [f64; N] = std::array::from_fn(|l| lanes[l].state.henon.x);
    let mut ys: [f64; N] = std::array::from_fn(|l| lanes[l].state.henon.y);
    let mut at: [usize; N] = std::array::from_fn(|l| lanes[l].sample);
    let mut next: [u64; N] = std::array::from_fn(|l| lanes[l].state.next_index);
    let mut until: [u64; N] = std::array::from_fn(|l| {
        lanes[l]
            .epochs
            .as_ref()
            .map_or(u64::MAX, |e| e.until_reseed)
    });
    let mut orbit_x = [[0.0; N]; ORBIT_BLOCK];
    let mut orbit_y = [[0.0; N]; ORBIT_BLOCK];
    // Keyed lanes only: the epochs' starts a block needs.
    let mut restarts = every.map(|_| [[HenonState::new(0.0, 0.0); ORBIT_BLOCK]; N]);
    let mut done = 0;
    while done < count {
        let block = ORBIT_BLOCK.min(count - done);
        // The orbits: eq. (1) in the contract's order, as
        // `HenonParams::step`, then `EpochCursor::advance` with the count
        // kept here (the waypoint is the state before an epoch's restart).
        let (orbit_x, orbit_y) = (&mut orbit_x[..block], &mut orbit_y[..block]);
        match every {
            None => {
                for (ox, oy) in orbit_x.iter_mut().zip(orbit_y.iter_mut()) {
                    (xs, ys) = henon_lanes(a, b, xs, ys);
                    (*ox, *oy) = (xs, ys);
                }
            }
            Some(every) => {
                // The epochs' starts this block needs, looked up before the
                // chains run so that no call interrupts them.
                let restarts = restarts.as_mut().expect("keyed lanes");
                let mut taken = [0; N];
                for l in 0..N {
                    let epochs = lanes[l].epochs.as_mut().expect("every lane is keyed");
                    let mut step = until[l] - 1;
                    while step < block as u64 {
                        let index = next[l] + step + 1;
                        restarts[l][taken[l]] = epochs.epoch_start(index / every);
                        taken[l] += 1;
                        step += every;
                    }
                }
                let mut used = [0; N];
                for (ox, oy) in orbit_x.iter_mut().zip(orbit_y.iter_mut()) {
                    (xs, ys) = henon_lanes(a, b, xs, ys);
                    (*ox, *oy) = (xs, ys);
                    for l in 0..N {
                        until[l] -= 1;
                        if until[l] == 0 {
                            until[l] = every;
                            let start = restarts[l][used[l]];
                            used[l] += 1;
                            (xs[l], ys[l]) = (start.x, start.y);
                        }
                    }
                }
                debug_assert_eq!(used, taken);
            }
        }
        for l in 0..N {
            plan.transform.specialised(LaneWaypoints {
                orbit_x: &orbit_x[..block],
                orbit_y: &orbit_y[..block],
                lane: l,
                samples,
                at: &mut at[l],
                next: &mut next[l],
                out: &mut rows[l],
            });
        }
        done += block;
    }
    for (l, planner) in lanes.iter_mut().enumerate() {
        planner.state = PlanState {
            next_index: next[l],
            henon: HenonState::new(xs[l], ys[l]),
        };
        planner.sample = at[l];
        if let Some(epochs) = &mut planner.epochs {
            epochs.until_reseed = until[l];
        }
    }
    N
}

/// One step of eq. (1) for every lane, in the contract's order (as
/// `HenonParams::step`).
#[inline(always)]
fn henon_lanes<const N: usize>(a: f64, b: f64, xs: [f64; N], ys: [f64; N]) -> ([f64; N], [f64; N]) {
    (
        std::array::from_fn(|l| (ys[l] + 1.0) - (a * xs[l]) * xs[l]),
        std::array::from_fn(|l| b * xs[l]),
    )
}

/// One lane's waypoints from a block of its orbit (eq. 13), pushed onto
/// its row: the lane's samples in turn from `at`, its indices from `next`
/// (both left after the block).
struct LaneWaypoints<'a, const N: usize> {
    orbit_x: &'a [[f64; N]],
    orbit_y: &'a [[f64; N]],
    lane: usize,
    samples: &'a [ContourSample],
    at: &'a mut usize,
    next: &'a mut u64,
    out: &'a mut Vec<Waypoint>,
}

impl<const N: usize> OffsetKernel for LaneWaypoints<'_, N> {
    type Output = ();

    #[inline(always)]
    fn run(self, offset: impl Fn(HenonState, Vector2<f64>) -> Vector2<f64> + Copy) {
        let Self {
            orbit_x,
            orbit_y,
            lane,
            samples,
            at,
            next,
            out,
        } = self;
        assert!(lane < N && orbit_x.len() == orbit_y.len());
        let p = samples.len();
        let mut done = 0;
        // In runs up to the lap's end, the samples' slice walked beside the
        // orbit's.
        while done < orbit_x.len() {
            let run = (orbit_x.len() - done).min(p - *at);
            let first = *next;
            let orbit = orbit_x[done..done + run]
                .iter()
                .zip(&orbit_y[done..done + run]);
            out.extend(orbit.zip(&samples[*at..*at + run]).zip(0..).map(
                move |(((x, y), c), i): ((_, &ContourSample), u64)| {
                    let o = offset(HenonState::new(x[lane], y[lane]), c.tangent);
                    Waypoint {
                        index: first + i,
                        x: c.point.x + o.x,
                        y: c.point.y + o.y,
                    }
                },
            ));
            done += run;
            *next += run as u64;
            *at += run;
            if *at == p {
                *at = 0;
            }
        }
    }
}

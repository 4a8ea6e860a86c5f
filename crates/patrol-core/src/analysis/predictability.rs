//! The observer attack: how far an opponent who watches a plan's waypoints
//! can forecast the rest of the patrol.
//!
//! The opponent knows everything but the secret: the algorithm, the contour
//! samples `C[0..p)`, the vicinity transform T (eq. 10), the map's `a` and
//! `b` (eq. 1) and, for a keyed plan ([`crate::keyed`]), the epoch length
//! m. It sees N consecutive waypoints `W_n = C[n mod p] + T(h_{n+1})` (eq.
//! 13) of a window, each perturbed by isotropic Gaussian noise of standard
//! deviation σ metres (σ = 0: the exact binary64 values, as a captured robot
//! or gateway holds them), and attacks each window in five steps.
//!
//! 1. **Phase search.** Ignoring the indices the waypoints carry, every phase
//!    φ in `0..p` is scored on the first `min(N, 8)` observations: each is
//!    inverted with sample `C[(φ + k) mod p]`, and the inverted states must
//!    obey eq. (1) pairwise to within the noise and lie in the orbit's
//!    bounding circle. Each pair's normalised residual is capped, so one
//!    epoch boundary among the eight does not hide the phase. The later
//!    steps use the true indices, so a miss is only reported. Cost O(8·p).
//! 2. **State recovery.** `h = T⁻¹(W_n − C[n mod p])`
//!    ([`VicinityTransform::state_from_offset_in_world`]) for every
//!    observation used.
//! 3. **Smoothing with the known map.** Gauss–Newton on the state at a
//!    reference observation τ, with residuals in metres at observations
//!    after τ (eq. 1 iterated forward; they pin the unstable direction,
//!    λ₁ ≈ 0.4192 per step) and before it (eq. 1 inverted, `x = y'/b`,
//!    `y = x' − 1 + a·x²`; they pin the stable one, λ₂ ≈ −1.6232). The fit
//!    starts from the one observation at τ and grows on each side only while
//!    it stays linear: the state's uncertainty carried to the next
//!    observation must stay small, and so must the second-order term of eq.
//!    (1), through which an error in one direction shows in the other (an
//!    unstable-direction error `u` at τ appears as `≈ a·u²·e^{|λ₂|·k}` k
//!    steps back, so the backward side waits for the forward one). A side
//!    stops where half an ulp of the state moves an observation by several
//!    times its noise — binary64's precision is reached, and further
//!    observations only measure the model's own rounding — and the fit
//!    stops when its residuals are no longer consistent with the noise (χ²).
//!    The rounding of exact waypoints counts as uniform noise of one unit in
//!    their last place, so σ = 0 is smoothed the same way.
//! 4. **Binary64 lock.** Every state within a box of ±[`LOCK_BOX_ULPS`]
//!    representable values in x and in y ([`EXACT_LOCK_BOX_ULPS`] for exact
//!    observations; more in low binades, where an absolute error of about
//!    10⁻¹⁶ spans more ulps) of the estimate at τ is iterated exactly as the
//!    planner iterates ([`HenonParams::step`], then `C.point + T(h)` in the
//!    planner's order), and must reproduce every later observation: bit for
//!    bit when σ = 0, within [`NOISE_BOUND`]·σ (plus one unit in the last
//!    place) per coordinate otherwise; with noise, also the observations
//!    before τ as far back as eq. (1) inverted keeps its rounding below the
//!    noise (a box displaced along the stable direction collapses forward
//!    onto a few float orbits that only the past can refute). A lock needs
//!    exactly one surviving orbit (candidates that merge count once), with
//!    noise every other candidate refuted at least [`LOCK_MARGIN`]
//!    observations before the end, and no survivor on the box's edge (the
//!    box then moves onto it and searches again). The search is tried at up
//!    to 16 reference observations spread over the window (6 near the target
//!    for exact ones), each smoothed afresh, and the attack is sure only
//!    when two locks at different reference observations (with noise, at
//!    least 12 apart) end in the same float state. One unique survivor is
//!    not proof: with noise, orbits other than the true one can stay within
//!    the bound over a whole window (near the fold of eq. (1) a deviation
//!    the size of the noise is folded back onto the true orbit again and
//!    again instead of growing), and with few exact waypoints a box that
//!    missed the truth can keep one float orbit that shadows it within
//!    rounding to the window's end. Two independent searches land on the
//!    same wrong float orbit only by a coincidence of binary64 states, while
//!    the true orbit reproduces itself bit for bit from any reference
//!    observation.
//! 5. **Forecast.** From the locked state or, failing a lock, from the
//!    smoothed state at the last observation (its stable direction pinned by
//!    the observations before it, its unstable direction known to about the
//!    noise, so the forecast holds for about `ln(tolerance / σ) / λ₁`
//!    waypoints), the waypoints after the window are predicted and compared
//!    with the plan's own: the horizon is the number of consecutive
//!    predictions within `tolerance` metres, from the first waypoint after
//!    the window, capped at `horizon_cap`; an *exact forecast* matched all
//!    `horizon_cap` of them bit for bit. In the paper's mode a lock is
//!    forever: the float orbit is the plan's.
//!
//! **Keyed plans.** The opponent knows m, so it uses only the observations
//! since the last epoch boundary in the window; if the window ends exactly
//! at a boundary it has none of the next epoch and forecasts by continuing
//! the previous one. Past the next epoch boundary it forecasts as in the
//! paper's mode, by iterating eq. (1), for want of anything better; the
//! analysis records each trial's *bound* `m − (n mod m)`, n the first
//! forecast index, so that what keyed mode promises (no horizon past its
//! bound, no exact forecast past a boundary) is measured, not assumed.
//!
//! Windows start at pseudo-random indices in `[0, WINDOW_STARTS)`, drawn with
//! the Gaussian noise (Box–Muller) from a splitmix64 stream seeded by the
//! observer's seed, the cell's N and the trial number: every noise level of
//! one N sees the same windows and the same standard-normal draws (common
//! random numbers), so cells differ by σ alone. The report is a pure function
//! of the plan and the observer, bit for bit.

use nalgebra::Vector2;

use super::{AnalysisError, AnalysisField, check_count};
use crate::chaos::BoundingCircle;
use crate::contour::ContourSample;
use crate::henon::{HenonParams, HenonState};
use crate::plan::{Plan, PlanState, Planner};
use crate::progress::{NoProgress, Progress, checkpoint};
use crate::vicinity::VicinityTransform;

/// Most trials per cell.
pub const MAX_TRIALS: u32 = 1_000;
/// Most observations N in one window.
pub const MAX_OBSERVATIONS: u64 = 100_000;
/// Largest `horizon_cap`, in waypoints.
pub const MAX_HORIZON_CAP: u64 = 100_000;
/// Largest noise standard deviation σ, metres.
pub const MAX_NOISE: f64 = 1_000.0;
/// Most values in `noise` and in `observations`.
pub const MAX_GRID_VALUES: usize = 16;
/// Windows start at indices in `[0, WINDOW_STARTS)`. In the paper's mode the
/// states there come from one pass along the orbit, shared by all trials.
pub const WINDOW_STARTS: u64 = 100_000;
/// Observations the phase search scores each phase on (at most).
pub const PHASE_OBSERVATIONS: usize = 8;
/// Half-width of a noisy lock search's box, in representable values (units
/// in the last place) of x and of y, for coordinates of magnitude ½ or
/// more: `(2K + 1)²` candidate states.
pub const LOCK_BOX_ULPS: i64 = 8;
/// Half-width of an exact lock search's box (σ = 0). Before the search the
/// state is known only to the waypoints' rounding, but the first
/// observation refutes most candidates at once.
pub const EXACT_LOCK_BOX_ULPS: i64 = 32;
/// Noise-consistent bound of the lock check, in standard deviations per
/// coordinate: the true orbit fails it with probability 2·10⁻⁹ per
/// coordinate and observation.
pub const NOISE_BOUND: f64 = 6.0;
/// A noisy lock needs every refuted candidate to have failed at least this
/// many observations before the window's end (a one-ulp difference grows by
/// `e^{10·λ₁}` ≈ 66 in that many steps).
pub const LOCK_MARGIN: usize = 10;

/// Most candidates of one noisy lock search (the box widens in low binades
/// up to this).
const LOCK_CANDIDATES: usize = 1_200;
/// Most candidates of one exact lock search.
const EXACT_LOCK_CANDIDATES: usize = 40_000;
/// Candidate-steps one lock search may take beyond one per observation; a
/// search that needs more is ambiguous.
const LOCK_BUDGET: u64 = 150_000;
/// Observation evaluations one smoothing run may take.
const SMOOTH_BUDGET: u64 = 64_000;
/// Reference observations a noisy attack tries at most.
const ATTEMPTS: usize = 16;
/// Reference observations an exact attack tries at most.
const EXACT_ATTEMPTS: usize = 6;
/// Map steps to reach a keyed window's state: at most `m − 1` after the
/// epoch start's burn-in.
const KEYED_SEEK: u64 = crate::keyed::MAX_RESEED_EVERY as u64 + crate::keyed::BURN_IN_STEPS as u64;

/// Half a unit in the last place of 1: the rounding of a state of order 1.
const HALF_ULP: f64 = 1.0 / 9_007_199_254_740_992.0; // 2⁻⁵³
/// Cap of one term of the phase score (a normalised squared residual).
const PHASE_CAP: f64 = 100.0;
/// Gauss–Newton iterations per stage, and step halvings per iteration.
const GN_ITERATIONS: usize = 20;
const GN_HALVINGS: usize = 12;
/// The fit grows a side by more than one observation only while the
/// state's uncertainty carried to the next one stays below this (Hénon
/// units; the attractor is about 2.6 across).
const GROWTH_STD: f64 = 0.02;
/// The second-order term of eq. (1) carried to a new observation must stay
/// below this fraction of the larger of its noise and its linear spread.
const QUAD_FRACTION: f64 = 0.25;
/// A side of the fit stops where half an ulp of the state moves the next
/// observation by this many times its noise.
const PRECISION_FRACTION: f64 = 8.0;
/// Observations before τ beyond those that pin the stable direction.
const BACK_MARGIN: usize = 2;
/// The latest reference observation leaves enough observations after it
/// for a one-ulp difference to outgrow the noise bound by this factor at
/// λ₁.
const VERIFY_MARGIN: f64 = 100.0;
/// Observations between two noisy attempts' reference observations, at
/// least.
const RETRY_STEP: usize = 8;
/// How far back of its slot a noisy attempt may move to reach high binades.
const BINADE_SEARCH: usize = 3;
/// Two noisy locks confirm each other only this many observations apart or
/// more: a wrong float orbit within a box of ulps at one reference
/// observation has left the box at the other by then (`e^{12·λ₁}` ≈ 150).
const AGREEMENT_SEPARATION: usize = 12;
/// An exact attempt leaves at least this many observations after τ.
const EXACT_MIN_VERIFY: usize = 4;
/// The backward part of a noisy lock check reaches as far back as the
/// backward rounding, `½ulp·e^{|λ₂|·k}`, stays below this fraction of the
/// noise.
const BACK_CHECK_FRACTION: f64 = 0.05;
/// How often a lock search may move its box onto an edge survivor.
const RECENTRES: usize = 2;
/// λ₁ of the classical map (Sprott 2003), per step.
const CLASSICAL_LAMBDA_1: f64 = 0.41922;
/// Longest smoothing window, observations (the precision limit stops it
/// near 110 for any σ up to [`MAX_NOISE`]); bounds one stage's work.
const MAX_WINDOW: u64 = 400;

/// What the observer sees and how it is scored: a grid of noise levels and
/// window lengths, each cell attacked in `trials` windows.
#[derive(Debug, Clone, PartialEq)]
pub struct Observer {
    /// Noise standard deviations σ, metres: each finite, `0 ≤ σ ≤`
    /// [`MAX_NOISE`]; 1 to [`MAX_GRID_VALUES`] values. σ = 0 observes the
    /// exact binary64 waypoints.
    pub noise: Vec<f64>,
    /// Window lengths N, waypoints: each 1 to [`MAX_OBSERVATIONS`]; 1 to
    /// [`MAX_GRID_VALUES`] values.
    pub observations: Vec<u64>,
    /// A forecast waypoint counts while it is within this distance of the
    /// true one, metres: finite and positive.
    pub tolerance: f64,
    /// Windows per cell, 1 to [`MAX_TRIALS`].
    pub trials: u32,
    /// Longest forecast scored, waypoints: 1 to [`MAX_HORIZON_CAP`].
    pub horizon_cap: u64,
    /// Seeds the windows' placement and the noise: the same inputs give the
    /// same report, bit for bit.
    pub seed: u64,
}

impl Default for Observer {
    fn default() -> Self {
        Self::default_grid()
    }
}

impl Observer {
    /// The default grid: noise `[0, 0.001, 0.01, 0.05]` m, observations
    /// `[10, 100, 500, 2000]`, tolerance 0.01 m, 8 trials, horizon cap
    /// 4096, seed 1.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::analysis::predictability::Observer;
    /// let grid = Observer::default_grid();
    /// assert_eq!(grid.noise.len() * grid.observations.len(), 16);
    /// assert!(grid.validate().is_ok());
    /// ```
    pub fn default_grid() -> Self {
        Self {
            noise: vec![0.0, 0.001, 0.01, 0.05],
            observations: vec![10, 100, 500, 2000],
            tolerance: 0.01,
            trials: 8,
            horizon_cap: 4096,
            seed: 1,
        }
    }

    /// Work units the analysis takes at most, whatever the plan, for a
    /// caller's iteration limit. A unit is one map step with its waypoint:
    /// of the planner, of the forecast, of a smoothing pass or of a lock
    /// candidate. It is [`WINDOW_STARTS`] (the paper's mode reaches every
    /// window by one pass from the seed) plus, for every cell, `trials ×
    /// (N + 2·horizon_cap + 4128 + 17 smoothing runs + 16 lock searches)`
    /// (4128: a keyed window's seek; a smoothing run and a lock search have
    /// fixed budgets, the lock's plus N). Typical runs take far less: most
    /// attacks settle in their first attempts. The phase search adds `8·p`
    /// per trial for a contour of p samples: [`Observer::cost_for`]
    /// includes it.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::analysis::predictability::Observer;
    /// let grid = Observer::default_grid();
    /// assert!(grid.cost() > 128 * (2 * 4096));
    /// ```
    pub fn cost(&self) -> u64 {
        let attempts = ATTEMPTS.max(EXACT_ATTEMPTS) as u64;
        let smoothing = SMOOTH_BUDGET + MAX_WINDOW * (GN_HALVINGS as u64 + 1);
        let lock = LOCK_BUDGET + EXACT_LOCK_CANDIDATES as u64;
        let trials = u64::from(self.trials);
        let cells: u64 = self
            .noise
            .iter()
            .flat_map(|_| self.observations.iter())
            .map(|&n| {
                let attack = attempts
                    .saturating_mul(smoothing + lock + n)
                    .saturating_add(smoothing);
                trials.saturating_mul(
                    n.saturating_add(self.horizon_cap.saturating_mul(2))
                        .saturating_add(KEYED_SEEK)
                        .saturating_add(attack),
                )
            })
            .fold(0u64, u64::saturating_add);
        cells.saturating_add(WINDOW_STARTS)
    }

    /// [`Observer::cost`] plus the phase search against `plan`'s contour,
    /// `8·p` per trial.
    pub fn cost_for(&self, plan: &Plan) -> u64 {
        let phase = (PHASE_OBSERVATIONS as u64).saturating_mul(plan.contour().len() as u64);
        let trials = (self.noise.len() as u64)
            .saturating_mul(self.observations.len() as u64)
            .saturating_mul(u64::from(self.trials));
        self.cost().saturating_add(trials.saturating_mul(phase))
    }

    /// Checks every setting.
    ///
    /// # Errors
    /// [`AnalysisError::CountOutOfRange`] for `noise` or `observations` with
    /// no values or more than [`MAX_GRID_VALUES`], for an observation count,
    /// `trials` or `horizon_cap` out of range; [`AnalysisError::InvalidNumber`]
    /// for a noise level or the tolerance that is not a finite number in
    /// range. Each names its field.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::analysis::{AnalysisError, AnalysisField, predictability::Observer};
    /// let mut grid = Observer::default_grid();
    /// grid.tolerance = 0.0;
    /// assert!(matches!(
    ///     grid.validate(),
    ///     Err(AnalysisError::InvalidNumber { field: AnalysisField::Tolerance, .. })
    /// ));
    /// ```
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let grid = MAX_GRID_VALUES as u64;
        check_count(AnalysisField::Noise, self.noise.len() as u64, 1, grid)?;
        check_count(
            AnalysisField::Observations,
            self.observations.len() as u64,
            1,
            grid,
        )?;
        for &sigma in &self.noise {
            if !(sigma.is_finite() && (0.0..=MAX_NOISE).contains(&sigma)) {
                return Err(AnalysisError::InvalidNumber {
                    field: AnalysisField::Noise,
                    value: sigma,
                    allowed: "a finite standard deviation in metres, 0 to 1000",
                });
            }
        }
        for &n in &self.observations {
            check_count(AnalysisField::Observations, n, 1, MAX_OBSERVATIONS)?;
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(AnalysisError::InvalidNumber {
                field: AnalysisField::Tolerance,
                value: self.tolerance,
                allowed: "a finite positive distance in metres",
            });
        }
        check_count(
            AnalysisField::Trials,
            u64::from(self.trials),
            1,
            u64::from(MAX_TRIALS),
        )?;
        check_count(
            AnalysisField::HorizonCap,
            self.horizon_cap,
            1,
            MAX_HORIZON_CAP,
        )?;
        Ok(())
    }
}

/// The attack's results on one plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictabilityReport {
    /// The plan's epoch length m; `None` in the paper's mode.
    pub reseed_every: Option<u64>,
    /// Mean distance between consecutive true waypoints over every trial's
    /// window and the first waypoint after it, metres: converts horizons to
    /// distances, and at a robot's speed to seconds.
    pub mean_step: f64,
    /// One cell per (noise, observations) pair, noise-major, in the
    /// observer's order.
    pub cells: Vec<PredictabilityCell>,
}

/// The attack's results for one noise level and window length.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictabilityCell {
    /// σ, metres.
    pub noise: f64,
    /// N, waypoints.
    pub observations: u64,
    /// Windows attacked.
    pub trials: u32,
    /// Mean horizon, waypoints.
    pub horizon_mean: f64,
    /// 95th percentile of the horizon (nearest rank), waypoints.
    pub horizon_p95: u64,
    /// Largest horizon, waypoints.
    pub horizon_max: u64,
    /// Fraction of trials in which the attack locked onto a unique binary64
    /// state.
    pub lock_rate: f64,
    /// Fraction of trials whose forecast matched every waypoint up to the
    /// horizon cap bit for bit.
    pub exact_forecast_rate: f64,
    /// Fraction of trials whose phase search found `n0 mod p`.
    pub phase_found_rate: f64,
    /// Keyed plans: the largest bound `m − (n mod m)` over the trials, n the
    /// first forecast index; `None` in the paper's mode.
    pub bound_max: Option<u64>,
    /// Each trial's horizon, in trial order.
    pub horizons: Vec<u64>,
    /// Keyed plans: each trial's bound `m − (n mod m)`, in trial order (what
    /// keyed mode promises no horizon exceeds); empty in the paper's mode.
    pub bounds: Vec<u64>,
}

/// Runs the observer attack against `plan` on every cell of `observer`.
///
/// # Errors
/// [`Observer::validate`]'s; [`AnalysisError::Plan`] when a non-classical
/// orbit leaves its validated bound while the true waypoints are computed.
///
/// # Examples
/// ```
/// use nalgebra::Point2;
/// use patrol_core::analysis::predictability::{Observer, predictability};
/// use patrol_core::contour::{Circle, Contour, Direction, Sampling};
/// use patrol_core::{Adaptation, ChaosSpec, HenonParams, HenonState, Orientation, Plan, Vicinity};
/// let circle = Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise)?;
/// let plan = Plan::new(
///     Contour::Circle(circle).sample(Sampling::Count(40))?,
///     Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed)?,
///     ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1))?,
/// );
/// let observer = Observer {
///     noise: vec![0.0],
///     observations: vec![10],
///     trials: 2,
///     ..Observer::default_grid()
/// };
/// let report = predictability(&plan, &observer)?;
/// // Ten exact waypoints give the whole future away in the paper's mode.
/// assert_eq!(report.cells[0].exact_forecast_rate, 1.0);
/// assert_eq!(report.cells[0].horizons, [4096, 4096]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn predictability(
    plan: &Plan,
    observer: &Observer,
) -> Result<PredictabilityReport, AnalysisError> {
    predictability_with_progress(plan, observer, &mut NoProgress)
}

/// [`predictability`], reporting the trials done, of all the cells' trials,
/// to `progress`.
///
/// # Errors
/// As [`predictability`]'s.
pub fn predictability_with_progress(
    plan: &Plan,
    observer: &Observer,
    progress: &mut dyn Progress,
) -> Result<PredictabilityReport, AnalysisError> {
    observer.validate()?;
    let model = Model::new(plan);
    let trials = observer.trials as usize;
    let total = (observer.noise.len() * observer.observations.len() * trials) as u64;
    progress.stage("predictability");
    progress.report(0, total);

    // Window starts depend on (seed, N, trial) only.
    let starts: Vec<Vec<u64>> = observer
        .observations
        .iter()
        .map(|&n| {
            (0..trials)
                .map(|t| trial_stream(observer.seed, n, t as u64).below(WINDOW_STARTS))
                .collect()
        })
        .collect();
    let states = window_states(plan, &starts)?;

    let mut done = 0u64;
    let (mut step_sum, mut step_count) = (0.0f64, 0u64);
    let mut cells = Vec::with_capacity(observer.noise.len() * observer.observations.len());
    for &sigma in &observer.noise {
        for (column, &n) in observer.observations.iter().enumerate() {
            let mut outcomes = Vec::with_capacity(trials);
            for (t, &state) in states[column].iter().enumerate() {
                let mut stream = trial_stream(observer.seed, n, t as u64);
                let start = stream.below(WINDOW_STARTS);
                debug_assert_eq!(start, state.next_index);
                let outcome = model.trial(plan, observer, sigma, n, state, &mut stream)?;
                step_sum += outcome.step_sum;
                step_count += outcome.step_count;
                outcomes.push(outcome);
                done += 1;
                checkpoint(progress, done, total)?;
            }
            cells.push(cell(sigma, n, &outcomes));
        }
    }
    Ok(PredictabilityReport {
        reseed_every: plan.reseed_every(),
        mean_step: if step_count == 0 {
            0.0
        } else {
            step_sum / step_count as f64
        },
        cells,
    })
}

/// The plan states before each window's first waypoint, indexed like
/// `starts`: for a keyed plan by [`Plan::state_at`] (O(m)), in the paper's
/// mode by one pass along the orbit through every start in order.
fn window_states(plan: &Plan, starts: &[Vec<u64>]) -> Result<Vec<Vec<PlanState>>, AnalysisError> {
    if plan.reseed_every().is_some() {
        return starts
            .iter()
            .map(|column| {
                column
                    .iter()
                    .map(|&n| plan.state_at(n).map_err(AnalysisError::Plan))
                    .collect()
            })
            .collect();
    }
    let mut order: Vec<(u64, usize, usize)> = starts
        .iter()
        .enumerate()
        .flat_map(|(c, column)| column.iter().enumerate().map(move |(t, &n)| (n, c, t)))
        .collect();
    order.sort_unstable();
    let mut states: Vec<Vec<PlanState>> = starts
        .iter()
        .map(|column| vec![plan.initial_state(); column.len()])
        .collect();
    let params = plan.chaos().params();
    let mut current = plan.initial_state();
    for (n, c, t) in order {
        while current.next_index < n {
            current = PlanState {
                next_index: current.next_index + 1,
                henon: params.step(current.henon),
            };
        }
        states[c][t] = current;
    }
    Ok(states)
}

fn cell(noise: f64, observations: u64, outcomes: &[TrialOutcome]) -> PredictabilityCell {
    let trials = outcomes.len();
    let horizons: Vec<u64> = outcomes.iter().map(|o| o.horizon).collect();
    let mut sorted = horizons.clone();
    sorted.sort_unstable();
    let rank = (95 * trials).div_ceil(100).max(1);
    let rate = |f: fn(&TrialOutcome) -> bool| {
        outcomes.iter().filter(|o| f(o)).count() as f64 / trials as f64
    };
    let bounds: Vec<u64> = outcomes.iter().filter_map(|o| o.bound).collect();
    PredictabilityCell {
        noise,
        observations,
        trials: trials as u32,
        horizon_mean: horizons.iter().sum::<u64>() as f64 / trials as f64,
        horizon_p95: sorted[rank - 1],
        horizon_max: sorted[trials - 1],
        lock_rate: rate(|o| o.locked),
        exact_forecast_rate: rate(|o| o.exact),
        phase_found_rate: rate(|o| o.phase_found),
        bound_max: bounds.iter().copied().max(),
        horizons,
        bounds,
    }
}

/// splitmix64 (Steele, Lea & Flood 2014): small, fast, and the same on every
/// platform.
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, n)` by multiply-shift (the bias is below 2⁻⁴⁰ for
    /// the ranges used).
    fn below(&mut self, n: u64) -> u64 {
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }

    /// Two independent standard normal draws (Box–Muller, through `libm`
    /// so that they do not depend on the platform's).
    fn gaussian_pair(&mut self) -> (f64, f64) {
        let scale = 1.0 / (1u64 << 53) as f64;
        let u1 = ((self.next_u64() >> 11) + 1) as f64 * scale; // (0, 1]
        let u2 = (self.next_u64() >> 11) as f64 * scale; // [0, 1)
        let r = (-2.0 * libm::log(u1)).sqrt();
        let theta = 2.0 * std::f64::consts::PI * u2;
        (r * libm::cos(theta), r * libm::sin(theta))
    }
}

/// The stream of one trial: its window start first, then its noise.
fn trial_stream(seed: u64, observations: u64, trial: u64) -> SplitMix64 {
    let a = SplitMix64(seed).next_u64();
    let b = SplitMix64(a ^ observations.wrapping_mul(0xd1b5_4a32_d192_ed03)).next_u64();
    SplitMix64(SplitMix64(b ^ trial.wrapping_mul(0x8cb9_2ba7_2f3d_8dd7)).next_u64())
}

/// What one trial found.
#[derive(Debug, Clone, Copy)]
struct TrialOutcome {
    horizon: u64,
    locked: bool,
    exact: bool,
    phase_found: bool,
    bound: Option<u64>,
    step_sum: f64,
    step_count: u64,
}

type Mat2 = [[f64; 2]; 2];

const IDENTITY: Mat2 = [[1.0, 0.0], [0.0, 1.0]];

fn mul(a: &Mat2, b: &Mat2) -> Mat2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

fn frobenius(a: &Mat2) -> f64 {
    (a[0][0] * a[0][0] + a[0][1] * a[0][1] + a[1][0] * a[1][0] + a[1][1] * a[1][1]).sqrt()
}

/// The largest eigenvalue of `m·mᵀ` (for `m = R⁻¹`: of the covariance
/// `R⁻¹R⁻ᵀ`).
fn largest_eigenvalue(m: &Mat2) -> f64 {
    let p00 = m[0][0] * m[0][0] + m[0][1] * m[0][1];
    let p01 = m[0][0] * m[1][0] + m[0][1] * m[1][1];
    let p11 = m[1][0] * m[1][0] + m[1][1] * m[1][1];
    let half_gap = (0.25 * (p00 - p11) * (p00 - p11) + p01 * p01).sqrt();
    0.5 * (p00 + p11) + half_gap
}

/// `x` moved by `k` representable values (through zero, which counts once).
fn offset_ulps(x: f64, k: i64) -> f64 {
    let bits = x.to_bits() as i64;
    let key = if bits < 0 { -(bits & i64::MAX) } else { bits };
    let moved = key + k;
    if moved < 0 {
        f64::from_bits(moved.unsigned_abs() | (1 << 63))
    } else {
        f64::from_bits(moved as u64)
    }
}

/// One unit in the last place of `|x|` (for finite `x`).
fn ulp(x: f64) -> f64 {
    let a = x.abs();
    offset_ulps(a, 1) - a
}

fn same_bits(a: HenonState, b: HenonState) -> bool {
    a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits()
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1])).sqrt()
}

/// Eq. (13)'s next true waypoint, as `[x, y]`.
fn next_truth(planner: &mut Planner) -> Result<[f64; 2], AnalysisError> {
    match planner.next() {
        Some(Ok(w)) => Ok([w.x, w.y]),
        Some(Err(e)) => Err(AnalysisError::Plan(e)),
        None => unreachable!("a planner ends only after an error"),
    }
}

/// The linear part of T at a sample with this tangent, metres per Hénon
/// unit (T is affine: its differences are exact up to rounding).
fn linear_part(transform: &VicinityTransform, tangent: Vector2<f64>) -> Mat2 {
    let o = transform.offset_in_world(HenonState::new(0.0, 0.0), tangent);
    let ex = transform.offset_in_world(HenonState::new(1.0, 0.0), tangent) - o;
    let ey = transform.offset_in_world(HenonState::new(0.0, 1.0), tangent) - o;
    [[ex.x, ey.x], [ex.y, ey.y]]
}

/// λ₁ of a non-classical map, from 4096 steps of its tangent map after 256
/// of transient, starting at `seed` (any point of the attractor would do:
/// the exponent is the map's, which the attacker knows).
fn largest_exponent(params: HenonParams, seed: HenonState) -> f64 {
    const STEPS: u32 = 4096;
    let mut h = seed;
    for _ in 0..256 {
        h = params.step(h);
    }
    let (mut v, mut sum) = ([1.0f64, 0.0f64], 0.0f64);
    for _ in 0..STEPS {
        let j = params.jacobian(h);
        v = [
            j[0][0] * v[0] + j[0][1] * v[1],
            j[1][0] * v[0] + j[1][1] * v[1],
        ];
        h = params.step(h);
        let norm = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if !(norm.is_finite() && norm > 0.0 && h.is_finite()) {
            return CLASSICAL_LAMBDA_1;
        }
        sum += libm::log(norm);
        v = [v[0] / norm, v[1] / norm];
    }
    (sum / f64::from(STEPS)).clamp(0.05, 5.0)
}

/// One observation used by the smoothing and the lock.
#[derive(Debug, Clone, Copy)]
struct Observation {
    /// The observed waypoint, metres.
    w: [f64; 2],
    sample: ContourSample,
    /// The linear part of T at this sample: metres per Hénon unit.
    lin: Mat2,
    /// `1 / σ²` per coordinate, σ² the noise's plus the waypoint's rounding.
    weight: [f64; 2],
    /// Largest deviation per coordinate a noisy lock accepts.
    bound: [f64; 2],
}

impl Observation {
    /// The smallest standard deviation of its two coordinates, metres.
    fn sigma_min(&self) -> f64 {
        1.0 / self.weight[0].max(self.weight[1]).sqrt()
    }

    /// The largest standard deviation of its two coordinates, metres.
    fn sigma_max(&self) -> f64 {
        1.0 / self.weight[0].min(self.weight[1]).sqrt()
    }
}

/// One evaluation of the least-squares problem at a state: χ², the
/// upper-triangular factor R of the weighted Jacobian and the rotated
/// residuals `Qᵀr` (accumulated by Givens rotations, so the squared
/// condition of the normal equations never appears), and the model orbit
/// with its Jacobian at both ends of the window.
#[derive(Debug, Clone, Copy)]
struct Pass {
    chi2: f64,
    r: Mat2,
    qtb: [f64; 2],
    hi_state: HenonState,
    hi_jac: Mat2,
    lo_state: HenonState,
    lo_jac: Mat2,
}

impl Pass {
    fn new(s: HenonState) -> Self {
        Self {
            chi2: 0.0,
            r: [[0.0; 2]; 2],
            qtb: [0.0; 2],
            hi_state: s,
            hi_jac: IDENTITY,
            lo_state: s,
            lo_jac: IDENTITY,
        }
    }

    /// Adds one weighted row `a·δ ≈ c`: a Givens rotation folds it into the
    /// first row of R, the remainder into the second.
    fn add_row(&mut self, a: [f64; 2], c: f64) {
        let [[r00, r01], [_, r11]] = self.r;
        let (a1, c) = match rotation(r00, a[0]) {
            Some((cs, sn, rho)) => {
                self.r[0] = [rho, cs * r01 + sn * a[1]];
                let q0 = self.qtb[0];
                self.qtb[0] = cs * q0 + sn * c;
                (cs * a[1] - sn * r01, cs * c - sn * q0)
            }
            None => (a[1], c),
        };
        if let Some((cs, sn, rho)) = rotation(r11, a1) {
            self.r[1][1] = rho;
            self.qtb[1] = cs * self.qtb[1] + sn * c;
        }
    }

    /// `R⁻¹`, if R is regular.
    fn r_inverse(&self) -> Option<Mat2> {
        let [[r00, r01], [_, r11]] = self.r;
        if !(r00 != 0.0 && r11 != 0.0 && r00.is_finite() && r11.is_finite() && r01.is_finite()) {
            return None;
        }
        Some([[1.0 / r00, -r01 / (r00 * r11)], [0.0, 1.0 / r11]])
    }

    /// The Gauss–Newton step `R⁻¹·Qᵀr`.
    fn step(&self) -> Option<[f64; 2]> {
        let inv = self.r_inverse()?;
        let d = [
            inv[0][0] * self.qtb[0] + inv[0][1] * self.qtb[1],
            inv[1][1] * self.qtb[1],
        ];
        (d[0].is_finite() && d[1].is_finite()).then_some(d)
    }

    /// The χ² decrease a full Gauss–Newton step would still bring.
    fn remaining_decrease(&self) -> f64 {
        self.qtb[0] * self.qtb[0] + self.qtb[1] * self.qtb[1]
    }
}

/// The Givens rotation `(cos, sin, ρ)` that turns `(r, a)` into `(ρ, 0)`;
/// `None` when both are zero.
fn rotation(r: f64, a: f64) -> Option<(f64, f64, f64)> {
    let rho = (r * r + a * a).sqrt();
    (rho != 0.0).then(|| (r / rho, a / rho, rho))
}

/// Whether χ² on `dof` degrees of freedom is consistent with the noise.
fn consistent(chi2: f64, dof: usize) -> bool {
    let dof = dof as f64;
    chi2.is_finite() && chi2 <= dof + 5.0 * (2.0 * dof).sqrt() + 8.0
}

/// The attacker's knowledge: the map, the contour samples, T, and m.
struct Model<'a> {
    params: HenonParams,
    transform: &'a VicinityTransform,
    samples: &'a [ContourSample],
    bound: BoundingCircle,
    reseed_every: Option<u64>,
    /// `b ≠ 0`: eq. (1) can be run backward.
    invertible: bool,
    lambda1: f64,
    lambda2: f64,
    /// Metres per Hénon unit along x and y.
    scale: [f64; 2],
}

impl<'a> Model<'a> {
    fn new(plan: &'a Plan) -> Self {
        let params = plan.chaos().params();
        let transform = plan.transform();
        let lin = linear_part(transform, Vector2::new(1.0, 0.0));
        let scale = [
            (lin[0][0] * lin[0][0] + lin[1][0] * lin[1][0]).sqrt(),
            (lin[0][1] * lin[0][1] + lin[1][1] * lin[1][1]).sqrt(),
        ];
        let lambda1 = if params.is_classical() {
            CLASSICAL_LAMBDA_1
        } else {
            largest_exponent(params, plan.chaos().seed())
        };
        let invertible = params.b != 0.0;
        Self {
            params,
            transform,
            samples: plan.contour().samples(),
            bound: plan.chaos().bound(),
            reseed_every: plan.reseed_every(),
            invertible,
            lambda1,
            lambda2: if invertible {
                (libm::log(params.b.abs()) - lambda1).min(-0.05)
            } else {
                -1.0
            },
            scale,
        }
    }

    fn sample(&self, index: u64) -> &ContourSample {
        &self.samples[(index % self.samples.len() as u64) as usize]
    }

    /// The waypoint of state `h` at `sample`, exactly as the planner forms
    /// it (eq. 13).
    #[inline(always)]
    fn waypoint(&self, sample: &ContourSample, h: HenonState) -> [f64; 2] {
        let offset = self.transform.offset_in_world(h, sample.tangent);
        [sample.point.x + offset.x, sample.point.y + offset.y]
    }

    fn invert(&self, sample: &ContourSample, w: [f64; 2]) -> HenonState {
        self.transform.state_from_offset_in_world(
            Vector2::new(w[0] - sample.point.x, w[1] - sample.point.y),
            sample.tangent,
        )
    }

    /// The state before `h` under eq. (1) inverted, with the Jacobian of the
    /// inverse at `h`.
    #[inline(always)]
    fn inverse_step(&self, h: HenonState) -> (HenonState, Mat2) {
        let HenonParams { a, b } = self.params;
        let x = h.y / b;
        let y = (h.x - 1.0) + (a * x) * x;
        (
            HenonState::new(x, y),
            [[0.0, 1.0 / b], [1.0, 2.0 * a * x / b]],
        )
    }

    /// One trial: a window, its noise, the attack and the forecast's score.
    fn trial(
        &self,
        plan: &Plan,
        observer: &Observer,
        sigma: f64,
        n: u64,
        start: PlanState,
        stream: &mut SplitMix64,
    ) -> Result<TrialOutcome, AnalysisError> {
        let n0 = start.next_index;
        let mut planner = plan.waypoints_from(start);
        let mut truth = Vec::with_capacity(n as usize);
        let mut observed = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let w = next_truth(&mut planner)?;
            // The draws are taken for σ = 0 too, so every noise level sees
            // the same stream.
            let (zx, zy) = stream.gaussian_pair();
            observed.push(if sigma > 0.0 {
                [w[0] + sigma * zx, w[1] + sigma * zy]
            } else {
                w
            });
            truth.push(w);
        }
        let mut step_sum: f64 = truth.windows(2).map(|p| distance(p[0], p[1])).sum();
        let mut step_count = n - 1;

        let phase_found = self.phase_search(&observed, sigma, n0);

        // Keyed: only the observations since the last epoch boundary.
        let first_forecast = n0 + n;
        let (used_from, bound) = match self.reseed_every {
            None => (0, None),
            Some(m) => {
                let epoch_start = (first_forecast - 1) / m * m;
                (
                    epoch_start.saturating_sub(n0) as usize,
                    Some(m - first_forecast % m),
                )
            }
        };
        let obs: Vec<Observation> = observed[used_from..]
            .iter()
            .enumerate()
            .map(|(k, &w)| self.observation(n0 + (used_from + k) as u64, w, sigma))
            .collect();

        let mut work = 0u64;
        let locked = self.attack(&obs, sigma, &mut work);
        let last_state = match locked {
            Some(h) => h,
            None => self.smooth(&obs, obs.len() - 1, &mut work),
        };

        // Step 5: forecast. A keyed plan's forecast goes on past the epoch
        // boundary with eq. (1), the observer's best guess without the
        // secret; whether it then fails is what the analysis measures.
        let length = observer.horizon_cap;
        let mut h = last_state;
        let (mut horizon, mut holding, mut exact) = (0u64, true, true);
        let mut previous = truth[truth.len() - 1];
        for j in 0..length {
            let w = next_truth(&mut planner)?;
            if j == 0 {
                step_sum += distance(previous, w);
                step_count += 1;
            }
            previous = w;
            h = self.params.step(h);
            let predicted = self.waypoint(self.sample(first_forecast + j), h);
            if holding && distance(predicted, w) <= observer.tolerance {
                horizon += 1;
            } else {
                holding = false;
            }
            exact = exact
                && predicted[0].to_bits() == w[0].to_bits()
                && predicted[1].to_bits() == w[1].to_bits();
            if !holding && !exact {
                break;
            }
        }
        Ok(TrialOutcome {
            horizon,
            locked: locked.is_some(),
            exact,
            phase_found,
            bound,
            step_sum,
            step_count,
        })
    }

    fn observation(&self, index: u64, w: [f64; 2], sigma: f64) -> Observation {
        let sample = *self.sample(index);
        let lin = linear_part(self.transform, sample.tangent);
        let q = [ulp(w[0]), ulp(w[1])];
        let var = |c: usize| sigma * sigma + q[c] * q[c] / 12.0;
        Observation {
            w,
            sample,
            lin,
            weight: [1.0 / var(0), 1.0 / var(1)],
            bound: [NOISE_BOUND * sigma + q[0], NOISE_BOUND * sigma + q[1]],
        }
    }

    /// Step 1: whether the best-scoring phase of the first observations is
    /// the window's (or one whose samples are the same).
    fn phase_search(&self, observed: &[[f64; 2]], sigma: f64, n0: u64) -> bool {
        let p = self.samples.len();
        let m = observed.len().min(PHASE_OBSERVATIONS);
        let q = observed[..m]
            .iter()
            .map(|w| ulp(w[0]).max(ulp(w[1])))
            .fold(0.0, f64::max);
        let sigma2 = sigma * sigma + q * q / 12.0;
        let floor = HALF_ULP * HALF_ULP;
        let sx2 = sigma2 / (self.scale[0] * self.scale[0]) + floor;
        let sy2 = sigma2 / (self.scale[1] * self.scale[1]) + floor;
        let sr2 = sx2.max(sy2);
        let HenonParams { a, b } = self.params;
        let score = |phase: usize, best: f64| {
            let mut total = 0.0;
            let mut previous: Option<HenonState> = None;
            for (k, &w) in observed[..m].iter().enumerate() {
                let h = self.invert(&self.samples[(phase + k) % p], w);
                if !h.is_finite() {
                    total += 2.0 * PHASE_CAP;
                    previous = None;
                    continue;
                }
                let (dx, dy) = (h.x - self.bound.center.x, h.y - self.bound.center.y);
                let outside = (dx * dx + dy * dy).sqrt() - self.bound.radius;
                if outside > 0.0 {
                    total += (outside * outside / sr2).min(PHASE_CAP);
                }
                if let Some(g) = previous {
                    let ex = h.x - ((g.y + 1.0) - (a * g.x) * g.x);
                    let ey = h.y - b * g.x;
                    let vx = sx2 * (1.0 + 4.0 * a * a * g.x * g.x) + sy2;
                    let vy = sy2 + b * b * sx2;
                    total += (ex * ex / vx + ey * ey / vy).min(PHASE_CAP);
                }
                previous = Some(h);
                if total > best {
                    break;
                }
            }
            total
        };
        let (mut best_phase, mut best) = (0usize, f64::INFINITY);
        for phase in 0..p {
            let s = score(phase, best);
            if s < best {
                (best_phase, best) = (phase, s);
            }
        }
        let truth = (n0 % p as u64) as usize;
        best_phase == truth
            || (0..m).all(|k| {
                let (u, v) = (
                    &self.samples[(best_phase + k) % p],
                    &self.samples[(truth + k) % p],
                );
                u.point == v.point && u.tangent == v.tangent
            })
    }

    /// The reference observations to attempt, in order.
    ///
    /// The target is the latest observation that leaves enough after it for
    /// a one-ulp difference to outgrow the noise bound (by
    /// [`VERIFY_MARGIN`], at λ₁), and when there are enough observations at
    /// least those before it that pin the stable direction (at λ₂). A box of
    /// ulps is widest in absolute terms where both coordinates of the state
    /// lie in high binades, and the estimate's error is absolute, so each
    /// attempt moves to the best such observation near its slot. Noisy
    /// attempts are spread from the target back to the earliest that still
    /// pins the stable direction; exact ones, cheap and with few choices in
    /// short windows, are the observations near the target ranked by binade.
    fn reference_observations(&self, obs: &[Observation], sigma: f64) -> Vec<usize> {
        let last = obs.len() - 1;
        let noise = obs
            .iter()
            .map(|o| o.sigma_min())
            .fold(0.0, f64::max)
            .max(sigma);
        let ratio = (noise / (self.scale[0].min(self.scale[1]) * HALF_ULP)).max(1.0);
        let back = ((libm::log(ratio) / -self.lambda2).ceil() as usize + BACK_MARGIN).min(last);
        let verify =
            (libm::log(NOISE_BOUND * ratio * VERIFY_MARGIN) / self.lambda1).ceil() as usize;
        let target = last.saturating_sub(verify).max(back);
        let quality = |o: &Observation| {
            let h = self.invert(&o.sample, o.w);
            ulp(0.9 * h.x).min(ulp(0.9 * h.y))
        };
        if sigma == 0.0 {
            let first = last.min(1);
            let latest = target.max(last.saturating_sub(EXACT_MIN_VERIFY)).max(first);
            let mut ranked: Vec<(usize, f64)> =
                (first..=latest).map(|k| (k, quality(&obs[k]))).collect();
            ranked.sort_by(|a, b| {
                b.1.total_cmp(&a.1)
                    .then(a.0.abs_diff(target).cmp(&b.0.abs_diff(target)))
                    .then(b.0.cmp(&a.0))
            });
            return ranked
                .into_iter()
                .take(EXACT_ATTEMPTS)
                .map(|(k, _)| k)
                .collect();
        }
        let step = ((target - back) / (ATTEMPTS - 1)).max(RETRY_STEP);
        let mut taus = Vec::with_capacity(ATTEMPTS);
        for attempt in 0..ATTEMPTS {
            let Some(latest) = target.checked_sub(attempt * step) else {
                break;
            };
            if attempt > 0 && latest < back {
                break;
            }
            let earliest = latest.saturating_sub(BINADE_SEARCH).max(back.min(latest));
            let mut best = (latest, quality(&obs[latest]));
            for k in (earliest..latest).rev() {
                let q = quality(&obs[k]);
                if q > best.1 {
                    best = (k, q);
                }
            }
            if !taus.contains(&best.0) {
                taus.push(best.0);
            }
        }
        taus
    }

    /// Steps 3 and 4 at each reference observation in turn: the state behind
    /// the last observation, once two locks at different reference
    /// observations (noisy: at least [`AGREEMENT_SEPARATION`] apart) end in
    /// the same float state (see the module documentation).
    fn attack(&self, obs: &[Observation], sigma: f64, work: &mut u64) -> Option<HenonState> {
        let mut locks: Vec<(usize, HenonState)> = Vec::new();
        for tau in self.reference_observations(obs, sigma) {
            let estimate = self.smooth(obs, tau, work);
            let Some(h) = self.lock(obs, tau, estimate, sigma, work) else {
                continue;
            };
            let separation = if sigma == 0.0 {
                1
            } else {
                AGREEMENT_SEPARATION
            };
            if locks
                .iter()
                .any(|&(t, l)| t.abs_diff(tau) >= separation && same_bits(l, h))
            {
                return Some(h);
            }
            locks.push((tau, h));
        }
        None
    }

    /// Evaluates the least-squares problem on observations `lo..=hi` with
    /// the state `s` at `tau`. Each coordinate's weight counts the model's
    /// own rounding too: half an ulp of the state, carried to the
    /// observation.
    fn evaluate(
        &self,
        obs: &[Observation],
        tau: usize,
        lo: usize,
        hi: usize,
        s: HenonState,
        work: &mut u64,
    ) -> Option<Pass> {
        let mut pass = Pass::new(s);
        let add = |pass: &mut Pass, o: &Observation, h: HenonState, j: &Mat2| {
            let p = self.waypoint(&o.sample, h);
            let g = mul(&o.lin, j);
            for c in 0..2 {
                let r = o.w[c] - p[c];
                let rounding = (g[c][0] * g[c][0] + g[c][1] * g[c][1]) * (HALF_ULP * HALF_ULP);
                let weight = 1.0 / (1.0 / o.weight[c] + rounding);
                let sw = weight.sqrt();
                pass.chi2 += weight * r * r;
                pass.add_row([sw * g[c][0], sw * g[c][1]], sw * r);
            }
        };
        let (mut h, mut j) = (s, IDENTITY);
        for (k, o) in obs.iter().enumerate().take(hi + 1).skip(tau) {
            if k > tau {
                j = mul(&self.params.jacobian(h), &j);
                h = self.params.step(h);
            }
            add(&mut pass, o, h, &j);
        }
        (pass.hi_state, pass.hi_jac) = (h, j);
        let (mut h, mut j) = (s, IDENTITY);
        for o in obs[lo..tau].iter().rev() {
            let (before, inverse) = self.inverse_step(h);
            j = mul(&inverse, &j);
            h = before;
            add(&mut pass, o, h, &j);
        }
        (pass.lo_state, pass.lo_jac) = (h, j);
        *work += (hi - lo + 1) as u64;
        (pass.chi2.is_finite() && pass.hi_state.is_finite() && pass.lo_state.is_finite())
            .then_some(pass)
    }

    /// Gauss–Newton from `s` on the window `lo..=hi`, with step halving.
    #[allow(clippy::too_many_arguments)]
    fn gauss_newton(
        &self,
        obs: &[Observation],
        tau: usize,
        lo: usize,
        hi: usize,
        s: HenonState,
        limit: u64,
        work: &mut u64,
    ) -> Option<(HenonState, Pass)> {
        let mut s = s;
        let mut pass = self.evaluate(obs, tau, lo, hi, s, work)?;
        for _ in 0..GN_ITERATIONS {
            if pass.remaining_decrease() < 1e-4 || *work >= limit {
                break;
            }
            let Some(d) = pass.step() else { break };
            let mut factor = 1.0;
            let mut accepted = None;
            for _ in 0..GN_HALVINGS {
                let trial = HenonState::new(s.x + factor * d[0], s.y + factor * d[1]);
                if trial == s || *work >= limit {
                    break;
                }
                if let Some(p) = self.evaluate(obs, tau, lo, hi, trial, work) {
                    if p.chi2 <= pass.chi2 {
                        accepted = Some((trial, p));
                        break;
                    }
                }
                factor *= 0.5;
            }
            let Some((trial, p)) = accepted else { break };
            (s, pass) = (trial, p);
        }
        Some((s, pass))
    }

    /// Step 3: the state at `tau`, smoothed with the known map over a window
    /// grown from `tau` while the fit stays linear and consistent (see
    /// [`Model::extend`]); the inverted observation at `tau` if no fit
    /// holds.
    fn smooth(&self, obs: &[Observation], tau: usize, work: &mut u64) -> HenonState {
        let mut s = self.invert(&obs[tau].sample, obs[tau].w);
        if !s.is_finite() {
            return s;
        }
        let limit = *work + SMOOTH_BUDGET;
        let (mut lo, mut hi) = (tau, tau);
        let (mut back_open, mut forward_open) = (self.invertible && tau > 0, tau < obs.len() - 1);
        while *work < limit && ((hi - lo) as u64) < MAX_WINDOW {
            let Some((fitted, pass)) = self.gauss_newton(obs, tau, lo, hi, s, limit, work) else {
                break;
            };
            if !consistent(pass.chi2, 2 * (hi - lo)) {
                break;
            }
            s = fitted;
            let Some(r_inv) = pass.r_inverse() else { break };
            let spread2 = largest_eigenvalue(&r_inv);
            let (new_hi, new_lo);
            (new_hi, forward_open) = if forward_open {
                self.extend(obs, hi, pass.hi_state, pass.hi_jac, &r_inv, spread2, true)
            } else {
                (hi, false)
            };
            (new_lo, back_open) = if back_open {
                self.extend(obs, lo, pass.lo_state, pass.lo_jac, &r_inv, spread2, false)
            } else {
                (lo, false)
            };
            if new_hi == hi && new_lo == lo {
                break;
            }
            (lo, hi) = (new_lo, new_hi);
        }
        s
    }

    /// How far one side of the fit may grow from its end `edge` (model state
    /// `h` and Jacobian `j` there, state covariance `R⁻¹R⁻ᵀ` with largest
    /// eigenvalue `spread2`), and whether it may grow again later.
    ///
    /// An observation is added while: half an ulp of the state moves it by
    /// less than [`PRECISION_FRACTION`] times its noise (else the side is
    /// done: binary64's precision is reached); the second-order term of the
    /// map carried to it, `a·λ_max·‖J‖`, stays below [`QUAD_FRACTION`] of
    /// its noise or its linear spread, whichever is larger; and, beyond the
    /// first new observation, the linear spread `‖J·R⁻¹‖` stays below
    /// [`GROWTH_STD`].
    #[allow(clippy::too_many_arguments)]
    fn extend(
        &self,
        obs: &[Observation],
        edge: usize,
        h: HenonState,
        j: Mat2,
        r_inv: &Mat2,
        spread2: f64,
        forward: bool,
    ) -> (usize, bool) {
        let (mut h, mut j, mut k) = (h, j, edge);
        let curvature = self.params.a.abs().max(0.1);
        loop {
            let next = if forward {
                if k + 1 >= obs.len() {
                    return (k, false);
                }
                j = mul(&self.params.jacobian(h), &j);
                h = self.params.step(h);
                k + 1
            } else {
                if k == 0 {
                    return (k, false);
                }
                let (before, inverse) = self.inverse_step(h);
                j = mul(&inverse, &j);
                h = before;
                k - 1
            };
            if !(h.is_finite() && j.iter().flatten().all(|v| v.is_finite())) {
                return (k, false);
            }
            let o = &obs[next];
            let sensitivity = frobenius(&mul(&o.lin, &j));
            if sensitivity * HALF_ULP >= PRECISION_FRACTION * o.sigma_max() {
                return (k, false);
            }
            let noise = o.sigma_max() / self.scale[0].min(self.scale[1]);
            let linear = frobenius(&mul(&j, r_inv));
            if curvature * spread2 * frobenius(&j) > QUAD_FRACTION * linear.max(noise) {
                return (k, true);
            }
            if k != edge && linear > GROWTH_STD {
                return (k, true);
            }
            k = next;
        }
    }

    /// Step 4: the state behind the last observation, if the box around
    /// `centre` at `tau` holds exactly one float orbit that reproduces the
    /// observations (see the module documentation).
    fn lock(
        &self,
        obs: &[Observation],
        tau: usize,
        centre: HenonState,
        sigma: f64,
        work: &mut u64,
    ) -> Option<HenonState> {
        if !centre.is_finite() {
            return None;
        }
        let exact = sigma == 0.0;
        let (base, most, margin) = if exact {
            (EXACT_LOCK_BOX_ULPS, EXACT_LOCK_CANDIDATES, 0)
        } else {
            (LOCK_BOX_ULPS, LOCK_CANDIDATES, LOCK_MARGIN)
        };
        let last = obs.len() - 1;
        let budget = *work + LOCK_BUDGET + obs.len() as u64;
        let matches = |o: &Observation, h: HenonState| {
            let p = self.waypoint(&o.sample, h);
            if exact {
                p[0].to_bits() == o.w[0].to_bits() && p[1].to_bits() == o.w[1].to_bits()
            } else {
                (p[0] - o.w[0]).abs() <= o.bound[0] && (p[1] - o.w[1]).abs() <= o.bound[1]
            }
        };
        // Observations before tau whose backward rounding stays well below
        // the noise.
        let back = if exact || !self.invertible {
            0
        } else {
            let noise = sigma / self.scale[0].max(self.scale[1]);
            let steps = libm::log(BACK_CHECK_FRACTION * noise / HALF_ULP) / -self.lambda2;
            (steps.max(0.0) as usize).min(tau)
        };
        let mut centre = centre;
        for round in 0..=RECENTRES {
            let box_half = |v: f64| {
                let widen = (HALF_ULP / ulp(v).max(f64::MIN_POSITIVE)).clamp(1.0, 64.0);
                (base as f64 * widen) as i64
            };
            let (mut half_x, mut half_y) = (box_half(centre.x), box_half(centre.y));
            while ((2 * half_x + 1) * (2 * half_y + 1)) as usize > most
                && (half_x > base || half_y > base)
            {
                if half_x >= half_y {
                    half_x = (half_x * 3 / 4).max(base);
                } else {
                    half_y = (half_y * 3 / 4).max(base);
                }
            }
            // (state now, state at tau, on the box's edge)
            let mut alive: Vec<(HenonState, HenonState, bool)> = Vec::new();
            for i in -half_x..=half_x {
                for j in -half_y..=half_y {
                    let h = HenonState::new(offset_ulps(centre.x, i), offset_ulps(centre.y, j));
                    let edge = i.abs() == half_x || j.abs() == half_y;
                    alive.push((h, h, edge));
                }
            }
            if back > 0 {
                *work += (alive.len() * back) as u64;
                alive.retain(|&(h, _, _)| {
                    let mut h = h;
                    (1..=back).all(|k| {
                        h = self.inverse_step(h).0;
                        matches(&obs[tau - k], h)
                    })
                });
            }
            let mut last_refutation = 0;
            for (k, o) in obs.iter().enumerate().skip(tau) {
                let before = alive.len();
                *work += before as u64;
                alive.retain_mut(|(h, _, _)| {
                    if k > tau {
                        *h = self.params.step(*h);
                    }
                    matches(o, *h)
                });
                if alive.len() < before {
                    last_refutation = k;
                }
                if alive.is_empty() || *work > budget {
                    return None;
                }
                // Candidates that merged into one orbit count once; that
                // orbit is on the edge only if all of them were.
                let first = alive[0].0;
                if alive.len() > 1 && alive.iter().all(|c| same_bits(c.0, first)) {
                    alive[0].2 = alive.iter().all(|c| c.2);
                    alive.truncate(1);
                }
            }
            if alive.len() > 1 || last_refutation + margin > last {
                return None;
            }
            let (state, origin, edge) = alive[0];
            if !edge {
                return Some(state);
            }
            if round == RECENTRES {
                return None;
            }
            centre = origin;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Circle, Contour, Direction, Sampling};
    use crate::{Adaptation, ChaosSpec, Orientation, Vicinity};
    use nalgebra::Point2;

    fn circle_plan() -> Plan {
        let circle =
            Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap();
        Plan::new(
            Contour::Circle(circle).sample(Sampling::Count(40)).unwrap(),
            Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap(),
            ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
        )
    }

    /// The observations of a window of `plan` and the true state behind
    /// each, drawn as a trial draws them.
    fn window(
        plan: &Plan,
        sigma: f64,
        n: u64,
        trial: u64,
    ) -> (Model<'_>, Vec<Observation>, Vec<HenonState>) {
        let model = Model::new(plan);
        let mut stream = trial_stream(7, n, trial);
        let start = plan.state_at(stream.below(WINDOW_STARTS)).unwrap();
        let mut planner = plan.waypoints_from(start);
        let (mut obs, mut states, mut h) = (Vec::new(), Vec::new(), start.henon);
        for k in 0..n {
            let w = next_truth(&mut planner).unwrap();
            h = plan.chaos().params().step(h);
            states.push(h);
            let (zx, zy) = stream.gaussian_pair();
            let o = if sigma > 0.0 {
                [w[0] + sigma * zx, w[1] + sigma * zy]
            } else {
                w
            };
            obs.push(model.observation(start.next_index + k, o, sigma));
        }
        (model, obs, states)
    }

    #[test]
    fn offset_ulps_walks_representable_values() {
        assert_eq!(offset_ulps(1.0, 1), 1.0 + f64::EPSILON);
        assert_eq!(offset_ulps(1.0, -1), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(offset_ulps(0.0, 1), f64::from_bits(1));
        assert_eq!(offset_ulps(0.0, -1), -f64::from_bits(1));
        assert_eq!(offset_ulps(-0.0, 2), f64::from_bits(2));
        assert_eq!(offset_ulps(f64::from_bits(1), -2), -f64::from_bits(1));
        assert_eq!(offset_ulps(-1.0, 1), -1.0 + f64::EPSILON / 2.0);
        assert_eq!(ulp(1.5), f64::EPSILON);
        assert_eq!(ulp(-0.75), f64::EPSILON / 2.0);
    }

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // Steele, Lea & Flood's generator seeded with 0 (as in Vigna's
        // reference implementation).
        let mut s = SplitMix64(0);
        assert_eq!(s.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(s.next_u64(), 0x6e78_9e6a_a1b9_65f4);
    }

    #[test]
    fn box_muller_draws_are_standard_normal() {
        let mut s = SplitMix64(42);
        let (mut sum, mut sum2, n) = (0.0, 0.0, 20_000);
        for _ in 0..n / 2 {
            let (a, b) = s.gaussian_pair();
            sum += a + b;
            sum2 += a * a + b * b;
        }
        let mean = sum / f64::from(n);
        let var = sum2 / f64::from(n) - mean * mean;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }

    #[test]
    fn givens_least_squares_solves_a_small_system() {
        // Rows of [[1, 0], [0, 2], [1, 1]] against [1, 4, 3]: the solution
        // of the normal equations [[2, 1], [1, 5]]·x = [4, 11] is (1, 2).
        let mut pass = Pass::new(HenonState::new(0.0, 0.0));
        pass.add_row([1.0, 0.0], 1.0);
        pass.add_row([0.0, 2.0], 4.0);
        pass.add_row([1.0, 1.0], 3.0);
        let d = pass.step().unwrap();
        approx::assert_relative_eq!(d[0], 1.0, epsilon = 1e-12);
        approx::assert_relative_eq!(d[1], 2.0, epsilon = 1e-12);
        // The covariance (RᵀR)⁻¹ = [[5, −1], [−1, 2]] / 9 has largest
        // eigenvalue (7 + √13) / 18.
        let spread2 = largest_eigenvalue(&pass.r_inverse().unwrap());
        approx::assert_relative_eq!(spread2, (7.0 + 13f64.sqrt()) / 18.0, epsilon = 1e-12);
    }

    #[test]
    fn inverse_step_undoes_eq_1_up_to_rounding() {
        let model_plan = circle_plan();
        let model = Model::new(&model_plan);
        let h = HenonState::new(0.631, -0.187);
        let (back, _) = model.inverse_step(HenonParams::CLASSICAL.step(h));
        approx::assert_relative_eq!(back.x, h.x, epsilon = 1e-15);
        approx::assert_relative_eq!(back.y, h.y, epsilon = 1e-14);
    }

    /// With noise, smoothing pins the state at the first reference
    /// observation to within a few ulps in most windows, far below the
    /// noise (σ = 1 cm is σ/s ≈ 0.017 in Hénon units).
    #[test]
    fn smoothing_reaches_the_precision_of_binary64() {
        let plan = circle_plan();
        let mut close = 0;
        for trial in 0..12 {
            let (model, obs, states) = window(&plan, 0.01, 300, trial);
            let tau = model.reference_observations(&obs, 0.01)[0];
            let mut work = 0;
            let s = model.smooth(&obs, tau, &mut work);
            let t = states[tau];
            if (s.x - t.x).abs() < 4e-15 && (s.y - t.y).abs() < 4e-15 {
                close += 1;
            }
            assert!(work <= SMOOTH_BUDGET + MAX_WINDOW * (GN_HALVINGS as u64 + 1));
        }
        assert!(close >= 6, "{close} of 12");
    }

    /// A box around the true state locks exactly onto it; a box displaced
    /// by a thousand ulps along either axis finds nothing. The lock never
    /// claims a state that is not the truth.
    #[test]
    fn lock_finds_the_true_state_and_only_it() {
        let plan = circle_plan();
        for (sigma, n) in [(0.0, 12), (0.01, 300)] {
            for trial in 0..4 {
                let (model, obs, states) = window(&plan, sigma, n, trial);
                // The earliest attempt: the most observations to verify with.
                let tau = *model.reference_observations(&obs, sigma).last().unwrap();
                let t = states[tau];
                let mut work = 0;
                let near = HenonState::new(offset_ulps(t.x, 3), offset_ulps(t.y, -2));
                let locked = model.lock(&obs, tau, near, sigma, &mut work);
                assert_eq!(
                    locked,
                    Some(states[obs.len() - 1]),
                    "σ {sigma} trial {trial}"
                );
                for far in [
                    HenonState::new(offset_ulps(t.x, 1000), t.y),
                    HenonState::new(t.x, offset_ulps(t.y, -1000)),
                ] {
                    assert_eq!(model.lock(&obs, tau, far, sigma, &mut work), None);
                }
            }
        }
    }

    #[test]
    fn phase_search_finds_the_phase_of_exact_and_noisy_windows() {
        let plan = circle_plan();
        let model = Model::new(&plan);
        let waypoints: Vec<[f64; 2]> = plan
            .waypoints_from(plan.state_at(1234).unwrap())
            .take(8)
            .map(|w| w.map(|w| [w.x, w.y]).unwrap())
            .collect();
        assert!(model.phase_search(&waypoints, 0.0, 1234));
        assert!(!model.phase_search(&waypoints, 0.0, 1235));
        let mut s = SplitMix64(3);
        let noisy: Vec<[f64; 2]> = waypoints
            .iter()
            .map(|w| {
                let (a, b) = s.gaussian_pair();
                [w[0] + 0.01 * a, w[1] + 0.01 * b]
            })
            .collect();
        assert!(model.phase_search(&noisy, 0.01, 1234));
    }

    #[test]
    fn cells_summarise_their_trials() {
        let outcome = |horizon, locked, bound| TrialOutcome {
            horizon,
            locked,
            exact: locked,
            phase_found: true,
            bound,
            step_sum: 0.0,
            step_count: 0,
        };
        let outcomes: Vec<_> = (0..20)
            .map(|k| outcome(k * 10, k % 4 == 0, Some(16 - k % 16)))
            .collect();
        let c = cell(0.01, 100, &outcomes);
        assert_eq!(c.horizon_mean, 95.0);
        assert_eq!(c.horizon_p95, 180); // nearest rank: the 19th of 20
        assert_eq!(c.horizon_max, 190);
        assert_eq!(c.lock_rate, 0.25);
        assert_eq!(c.exact_forecast_rate, 0.25);
        assert_eq!(c.bound_max, Some(16));
        assert_eq!(c.bounds.len(), 20);
    }
}

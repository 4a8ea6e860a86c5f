//! Analyses: `POST /v1/analysis/lyapunov` and `POST /v1/analysis/bifurcation`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{ChaosWire, ContourWire, StateWire, VicinityWire};

/// Lyapunov exponents of the map (Benettin's QR method), and, when a contour
/// is given, the largest exponent measured on the waypoints in the
/// stationary frame (the paper's Lemma, eqs. 4–7).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "chaos": {"a": 1.4, "b": 0.3, "seed": {"x": 0.1, "y": 0.1}},
    "contour": {"type": "circle", "radius": 5},
    "samples": 40,
    "iterations": 100000
}))]
pub struct LyapunovRequest {
    /// The map and seed. Omitted: a = 1.4, b = 0.3, seed (0.1, 0.1). Without
    /// a contour any finite seed is analysed; with one, the seed must make a
    /// valid plan.
    pub chaos: Option<ChaosWire>,
    /// A contour for the fixed-frame estimate.
    pub contour: Option<ContourWire>,
    /// Samples per lap (with `contour`).
    pub samples: Option<u64>,
    /// Sample spacing in metres (with `contour`).
    pub spacing: Option<f64>,
    /// The vicinity (with `contour`).
    pub vicinity: Option<VicinityWire>,
    /// Steps discarded first. Default 1000.
    pub transient: Option<u64>,
    /// Steps averaged over. Default 100000. `transient + iterations` is at
    /// most the configured `max_iterations`.
    pub iterations: Option<u64>,
    /// Running estimates kept for the convergence plot, 0 to 1000. Default 20.
    pub checkpoints: Option<u64>,
}

/// A running estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct ConvergenceWire {
    /// Iterations so far.
    pub n: u64,
    /// Estimate of λ1 after n iterations.
    pub lambda1: f64,
    /// Estimate of λ2 after n iterations.
    pub lambda2: f64,
}

/// The largest exponent measured on the waypoints in the stationary frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct FixedFrameWire {
    /// λ1 per step.
    pub exponent: f64,
    /// Steps averaged over.
    pub steps: u64,
}

/// Lyapunov exponents.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
// The response to {"iterations": 1000, "checkpoints": 2}; a test keeps it so.
#[schema(example = json!({
    "exponents": [0.43028899654492125, -1.6342618008708574],
    "sum": -1.2039728043259361,
    "ln_abs_b": -1.2039728043259361,
    "transient": 1000,
    "iterations": 1000,
    "convergence": [
        {"n": 32, "lambda1": 0.32170724810135853, "lambda2": -1.5256800524272947},
        {"n": 1000, "lambda1": 0.43028899654492125, "lambda2": -1.6342618008708574}
    ],
    "fixed_frame": null
}))]
pub struct LyapunovResponse {
    /// `[λ1, λ2]` per step (natural log), largest first.
    pub exponents: [f64; 2],
    /// λ1 + λ2; equals ln |b| up to rounding.
    pub sum: f64,
    /// ln |b|.
    pub ln_abs_b: f64,
    /// Steps discarded.
    pub transient: u64,
    /// Steps averaged over.
    pub iterations: u64,
    /// Running estimates, log-spaced, the last at `iterations`.
    pub convergence: Vec<ConvergenceWire>,
    /// With a contour: the fixed-frame estimate of λ1.
    pub fixed_frame: Option<FixedFrameWire>,
}

/// A bifurcation diagram: the abscissa against `a` at fixed `b`, of the map
/// (the paper's Fig. 2) or, with a contour, of the composite system (Fig. 7).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "a_min": 0.0, "a_max": 1.4, "b": 0.3, "columns": 200, "transient": 1000, "points": 100,
    "contour": {"type": "circle", "radius": 5}, "samples": 40
}))]
pub struct BifurcationRequest {
    /// Smallest a. Default 1.0.
    pub a_min: Option<f64>,
    /// Largest a, at least `a_min`. Default 1.4.
    pub a_max: Option<f64>,
    /// Fixed b. Default 0.3.
    pub b: Option<f64>,
    /// Values of a, evenly spaced. Default 200.
    pub columns: Option<u64>,
    /// Steps discarded per column. Default 1000.
    pub transient: Option<u64>,
    /// Abscissae recorded per column. Default 100. `columns × points` is at
    /// most the configured `max_count`, and `columns × (transient + points)`
    /// at most `max_iterations`.
    pub points: Option<u64>,
    /// Initial state of every column. Default (0.1, 0.1).
    pub seed: Option<StateWire>,
    /// A contour: plot the composite system's abscissa.
    pub contour: Option<ContourWire>,
    /// Samples per lap (with `contour`).
    pub samples: Option<u64>,
    /// Sample spacing in metres (with `contour`).
    pub spacing: Option<f64>,
    /// The vicinity (with `contour`).
    pub vicinity: Option<VicinityWire>,
}

/// One column of a bifurcation diagram.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct BifurcationColumnWire {
    /// The value of a.
    pub a: f64,
    /// The recorded abscissae, in order of iteration; empty if the orbit escaped.
    pub values: Vec<f64>,
    /// Whether the orbit escaped to infinity.
    pub escaped: bool,
}

/// A bifurcation diagram.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
// The response to {"a_min": 1.0, "a_max": 1.4, "columns": 2, "transient": 100,
// "points": 3}; a test keeps it so.
#[schema(example = json!({
    "b": 0.3,
    "composite": false,
    "columns": [
        {"a": 1.0, "values": [0.951694860165471, -0.1026286917598872, 1.2749758096772954], "escaped": false},
        {"a": 1.4, "values": [0.4033407049297195, 0.9932486195761343, -0.260157736926939], "escaped": false}
    ]
}))]
pub struct BifurcationResponse {
    /// The fixed b.
    pub b: f64,
    /// Whether this is the composite system's diagram (a contour was given).
    pub composite: bool,
    /// The columns, by increasing a.
    pub columns: Vec<BifurcationColumnWire>,
}

/// The observer attack run against a plan (`POST
/// /v1/analysis/predictability`): an adversary who knows the algorithm, the
/// contour, the vicinity and the map, but not the seed or secret, watches
/// `N` consecutive waypoints with noise σ and forecasts the rest. The plan
/// members are those of a plan request; `observer` sets the grid.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "circle", "radius": 5},
    "samples": 40,
    "vicinity": {"diameter": 1.6},
    "observer": {"noise": [0, 0.01], "observations": [10, 200], "trials": 4}
}))]
pub struct PredictabilityRequest {
    /// The closed contour the plan patrols.
    pub contour: ContourWire,
    /// Samples per lap p.
    pub samples: Option<u64>,
    /// Sample spacing in metres.
    pub spacing: Option<f64>,
    /// The vicinity. Omitted: adaptation `none`.
    pub vicinity: Option<VicinityWire>,
    /// The chaotic generator, in the paper's mode (`seed.x`/`y` or `key`)
    /// or keyed (`seed.secret` or `secret_ref`, with `reseed_every`).
    pub chaos: Option<ChaosWire>,
    /// What the observer sees. Omitted: the default grid.
    pub observer: Option<ObserverWire>,
    /// Robot speed for horizons in seconds, m/s, in [0.001, 1000]. Default 0.3
    /// (the paper's mean speed, §5).
    pub robot_speed: Option<f64>,
}

/// The observer's grid: every noise level against every observation count.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"noise": [0, 0.001, 0.01, 0.05], "observations": [10, 100, 500, 2000], "tolerance": 0.01, "trials": 8}))]
pub struct ObserverWire {
    /// Standard deviations σ of the observer's position noise, metres, 0 to
    /// 1000 (0: exact binary64 waypoints); 1 to 16 values. Default `[0,
    /// 0.001, 0.01, 0.05]`.
    pub noise: Option<Vec<f64>>,
    /// Numbers N of consecutive waypoints observed, 1 to 100,000 each; 1 to
    /// 16 values. Default `[10, 100, 500, 2000]`.
    pub observations: Option<Vec<u64>>,
    /// A forecast waypoint counts as right within this distance of the real
    /// one, metres, > 0. Default 0.01.
    pub tolerance: Option<f64>,
    /// Windows attacked per (σ, N), 1 to 1000. Default 8.
    pub trials: Option<u32>,
    /// Longest forecast scored, waypoints after the window, 1 to 100,000.
    /// Default 4096.
    pub horizon_cap: Option<u64>,
    /// Seeds the windows' placement and the noise. Default 1.
    pub seed: Option<u64>,
}

/// What the attack achieved against the plan.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PredictabilityResponse {
    /// `paper` (state or key seed) or `keyed`.
    pub mode: String,
    /// Keyed plans: the epoch length m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reseed_every: Option<u64>,
    /// Mean distance between consecutive waypoints, metres: a horizon of h
    /// waypoints lasts about h × mean_step / robot_speed seconds.
    pub mean_step: f64,
    /// The robot speed the seconds are computed at, m/s.
    pub robot_speed: f64,
    /// One cell per (noise, observations), noise-major.
    pub cells: Vec<PredictabilityCellWire>,
}

/// The attack's result for one noise level and observation count.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PredictabilityCellWire {
    /// σ, metres.
    pub noise: f64,
    /// N, waypoints observed.
    pub observations: u64,
    /// Windows attacked.
    pub trials: u32,
    /// How many waypoints after the window the forecast held (within
    /// `tolerance`), capped at `horizon_cap`.
    pub horizon_waypoints: HorizonWire,
    /// The same in seconds at `robot_speed`.
    pub horizon_seconds: HorizonWire,
    /// Fraction of windows where the attack locked onto a unique binary64
    /// state consistent with every observation.
    pub lock_rate: f64,
    /// Fraction of windows whose forecast reproduced every waypoint up to
    /// `horizon_cap` bit for bit: the whole future patrol.
    pub exact_forecast_rate: f64,
    /// Fraction of windows whose phase n mod p the attack found without
    /// using the waypoints' indices.
    pub phase_found_rate: f64,
    /// Keyed plans: the largest m − (n mod m) over the windows, the most
    /// any forecast from index n can hold.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound: Option<u64>,
}

/// A horizon's mean, 95th percentile (nearest rank) and maximum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct HorizonWire {
    /// Mean.
    pub mean: f64,
    /// 95th percentile, nearest rank.
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

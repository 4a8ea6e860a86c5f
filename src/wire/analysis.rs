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

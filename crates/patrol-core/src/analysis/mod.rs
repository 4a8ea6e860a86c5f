//! Analyses that check the paper's claims on the planner's own output:
//! Lyapunov exponents of the map (Benettin/QR) and of the composite system in
//! the stationary frame (eqs. 4–7), bifurcation diagrams (Figs. 2 and 7),
//! containment figures for a plan, and the observer attack: how far an
//! opponent who sees a plan's waypoints forecasts the rest.

pub mod bifurcation;
pub mod containment;
pub mod fixed_frame;
pub mod lyapunov;
pub mod predictability;

pub use bifurcation::{
    BifurcationColumn, BifurcationSpec, bifurcation_composite, bifurcation_composite_with_progress,
    bifurcation_map, bifurcation_map_with_progress,
};
pub use containment::{Containment, containment};
pub use fixed_frame::{
    FixedFrameEstimate, fixed_frame_exponent, fixed_frame_exponent_with_progress,
};
pub use lyapunov::{LyapunovSpectrum, lyapunov_spectrum, lyapunov_spectrum_with_progress};
pub use predictability::{
    Observer, PredictabilityCell, PredictabilityReport, predictability,
    predictability_with_progress,
};

use thiserror::Error;

use crate::error::PlanError;

/// Why an analysis could not be carried out.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// An iteration count is zero or too large.
    #[error("{field} = {got} is out of range: expected {min} to {max}")]
    CountOutOfRange {
        /// Which count.
        field: &'static str,
        /// The value given.
        got: u64,
        /// The least accepted.
        min: u64,
        /// The most accepted.
        max: u64,
    },
    /// A real-valued setting is not finite or out of range.
    #[error("{field} = {value} is not allowed: expected {allowed}")]
    InvalidNumber {
        /// Which setting.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The orbit escaped to infinity during the analysis.
    #[error("the orbit escaped to infinity after {after_steps} steps")]
    Escapes {
        /// Steps taken before the escape.
        after_steps: u64,
    },
    /// The plan could not continue while the analysis computed its
    /// waypoints (a non-classical orbit left its validated bound).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The caller's [`Progress`](crate::Progress) asked the analysis to stop.
    #[error(transparent)]
    Stopped(#[from] crate::progress::Stopped),
}

pub(crate) fn check_count(
    field: &'static str,
    got: u64,
    min: u64,
    max: u64,
) -> Result<u64, AnalysisError> {
    if (min..=max).contains(&got) {
        Ok(got)
    } else {
        Err(AnalysisError::CountOutOfRange {
            field,
            got,
            min,
            max,
        })
    }
}

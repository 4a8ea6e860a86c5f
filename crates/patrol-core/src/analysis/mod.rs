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
pub use containment::{Containment, containment, containment_of};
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
        field: AnalysisField,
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
        field: AnalysisField,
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

/// A setting of an analysis that an error names: a closed set, so that a
/// caller maps each one to its own input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnalysisField {
    /// Steps discarded before measuring ([`lyapunov_spectrum`],
    /// [`fixed_frame_exponent`], [`BifurcationSpec::transient`]).
    Transient,
    /// Steps the spectrum is averaged over ([`lyapunov_spectrum`]).
    Iterations,
    /// Convergence samples kept ([`lyapunov_spectrum`]).
    Checkpoints,
    /// Steps the fixed-frame estimate is averaged over
    /// ([`fixed_frame_exponent`]).
    Steps,
    /// Waypoints measured ([`containment()`]).
    Count,
    /// [`BifurcationSpec::columns`].
    Columns,
    /// [`BifurcationSpec::points`].
    Points,
    /// [`BifurcationSpec::a_min`].
    AMin,
    /// [`BifurcationSpec::a_max`].
    AMax,
    /// [`BifurcationSpec::b`].
    B,
    /// `x` of [`BifurcationSpec::seed`].
    SeedX,
    /// `y` of [`BifurcationSpec::seed`].
    SeedY,
    /// [`Observer::noise`]: the grid's length or one of its levels.
    Noise,
    /// [`Observer::observations`]: the grid's length or one of its counts.
    Observations,
    /// [`Observer::tolerance`].
    Tolerance,
    /// [`Observer::trials`].
    Trials,
    /// [`Observer::horizon_cap`].
    HorizonCap,
}

impl AnalysisField {
    /// Every field, in declaration order.
    pub const ALL: [Self; 17] = [
        Self::Transient,
        Self::Iterations,
        Self::Checkpoints,
        Self::Steps,
        Self::Count,
        Self::Columns,
        Self::Points,
        Self::AMin,
        Self::AMax,
        Self::B,
        Self::SeedX,
        Self::SeedY,
        Self::Noise,
        Self::Observations,
        Self::Tolerance,
        Self::Trials,
        Self::HorizonCap,
    ];

    /// The setting's name, as the errors' messages spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Transient => "transient",
            Self::Iterations => "iterations",
            Self::Checkpoints => "checkpoints",
            Self::Steps => "steps",
            Self::Count => "count",
            Self::Columns => "columns",
            Self::Points => "points",
            Self::AMin => "a_min",
            Self::AMax => "a_max",
            Self::B => "b",
            Self::SeedX => "seed.x",
            Self::SeedY => "seed.y",
            Self::Noise => "noise",
            Self::Observations => "observations",
            Self::Tolerance => "tolerance",
            Self::Trials => "trials",
            Self::HorizonCap => "horizon_cap",
        }
    }
}

impl std::fmt::Display for AnalysisField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

pub(crate) fn check_count(
    field: AnalysisField,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_analysis_fields_in_declaration_order_with_distinct_names() {
        for (i, field) in AnalysisField::ALL.into_iter().enumerate() {
            assert_eq!(field as usize, i, "{field:?}");
            assert_eq!(field.to_string(), field.name());
        }
        let mut names = AnalysisField::ALL.map(AnalysisField::name);
        names.sort_unstable();
        assert!(names.windows(2).all(|w| w[0] != w[1]), "{names:?}");
    }

    #[test]
    fn messages_spell_the_field_by_its_name() {
        assert_eq!(
            check_count(AnalysisField::HorizonCap, 0, 1, 10)
                .unwrap_err()
                .to_string(),
            "horizon_cap = 0 is out of range: expected 1 to 10"
        );
        let e = AnalysisError::InvalidNumber {
            field: AnalysisField::SeedX,
            value: f64::INFINITY,
            allowed: "a finite number",
        };
        assert_eq!(
            e.to_string(),
            "seed.x = inf is not allowed: expected a finite number"
        );
    }
}

//! The analysis use cases of the Hénon map (the paper's §3–4) and of the
//! keyed mode's forecast: the Lyapunov spectrum (eq. 6), the bifurcation
//! diagram (Figs. 2 and 7) and the predictability horizon, each from its
//! wire request to the core's result. The HTTP and gRPC analyses and
//! `patrol analyze` all call these, under [`super::exec::serve`] when served.

use patrol_core::Progress;
use patrol_core::analysis::BifurcationColumn;
use patrol_core::analysis::predictability::PredictabilityReport;

use super::exec::Effort;
use crate::domain::Limits;
use crate::domain::analysis::{
    BifurcationDiagramSpec, LyapunovOutput, LyapunovSpec, PredictabilitySpec,
};
use crate::error::ServiceError;
use crate::wire::analysis::{BifurcationRequest, LyapunovRequest, PredictabilityRequest};

/// A bifurcation diagram and the request it answers.
pub struct Diagram {
    /// The validated request.
    pub spec: BifurcationDiagramSpec,
    /// One column of attractor points per value of `a`.
    pub columns: Vec<BifurcationColumn>,
}

/// A predictability report and the request it answers.
pub struct Forecast {
    /// The validated request.
    pub spec: PredictabilitySpec,
    /// The observer's forecast error against the horizon.
    pub report: PredictabilityReport,
}

impl Effort for LyapunovOutput {}
impl Effort for Diagram {}
impl Effort for Forecast {}

/// The Lyapunov spectrum of the request's map and seed, with its
/// convergence.
///
/// # Errors
/// The request's validation errors; [`ServiceError::Cancelled`] when
/// `progress` asks to stop.
pub fn lyapunov(
    request: &LyapunovRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<LyapunovOutput, ServiceError> {
    LyapunovSpec::parse(request, limits)?.compute_with_progress(progress)
}

/// The bifurcation diagram over the request's range of `a`, composite
/// (Fig. 7) when it asks for one.
///
/// # Errors
/// As [`lyapunov`]'s.
pub fn bifurcation(
    request: &BifurcationRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<Diagram, ServiceError> {
    let spec = BifurcationDiagramSpec::parse(request, limits)?;
    let columns = spec.compute_with_progress(progress)?;
    Ok(Diagram { spec, columns })
}

/// How far ahead an observer of the request's waypoints forecasts the
/// patrol, with and without the keyed mode.
///
/// # Errors
/// As [`lyapunov`]'s.
pub fn predictability(
    request: &PredictabilityRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<Forecast, ServiceError> {
    let spec = PredictabilitySpec::parse(request, limits)?;
    progress.stage("predictability attack");
    let report = spec.compute_with_progress(progress)?;
    Ok(Forecast { spec, report })
}

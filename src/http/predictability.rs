//! `POST /v1/analysis/predictability`: the observer attack, run against a
//! plan.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::service::analyses;
use crate::service::exec::serve;
use crate::wire::analysis::{PredictabilityRequest, PredictabilityResponse};

/// Runs the real attack on the plan: for every noise level σ and
/// observation count N, `trials` windows of N consecutive waypoints (noisy
/// by σ) are handed to an observer who knows everything but the seed or
/// secret. It finds the phase, recovers the Hénon state by inverting the
/// vicinity map, smooths it by least squares with the known map, locks onto
/// the exact binary64 orbit where it can, and forecasts the waypoints that
/// follow. The answer is how far those forecasts held.
///
/// In the paper's mode a few exact waypoints (or a few hundred noisy ones)
/// give away the whole future patrol. In keyed mode no forecast passes the
/// next epoch boundary: at most `m − (n mod m)` waypoints from index n.
///
/// Representations: `application/json` (default), `text/csv` (a row per
/// cell), `image/svg+xml` (horizon against N, a line per σ).
#[utoipa::path(
    post,
    path = "/v1/analysis/predictability",
    tag = "analysis",
    request_body(content = PredictabilityRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The attack's results", content(
            (PredictabilityResponse = "application/json"),
            (String = "text/csv", example = "noise,observations,trials,horizon_mean,horizon_p95,horizon_max,horizon_mean_s,horizon_p95_s,horizon_max_s,lock_rate,exact_forecast_rate,phase_found_rate,bound\n0,10,8,4096,4096,4096,12000,12000,12000,1,1,1,\n"),
            (String = "image/svg+xml"),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, with a JSON pointer per invalid member", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::ANALYSIS }>,
    ApiJson(request): ApiJson<PredictabilityRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(&state, &call, request, analyses::predictability, move |f| {
        render::analysis::predictability(format, &f.spec, &f.report)
    })
    .await?;
    Ok(respond(rendered))
}

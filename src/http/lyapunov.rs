//! `POST /v1/analysis/lyapunov`: Lyapunov exponents of the map, and of a
//! plan's waypoints in the stationary frame.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::service::analyses;
use crate::service::exec::serve;
use crate::wire::analysis::{LyapunovRequest, LyapunovResponse};

/// Computes the Lyapunov spectrum (Benettin's QR method) with its
/// convergence history; with a contour, also the largest exponent measured
/// on the waypoints in the stationary frame, which the paper's Lemma says
/// equals the map's.
///
/// Representations: `application/json` (default), `text/csv` (the
/// convergence history `n,lambda1,lambda2`), `image/svg+xml` (its plot).
#[utoipa::path(
    post,
    path = "/v1/analysis/lyapunov",
    tag = "analysis",
    request_body(content = LyapunovRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The exponents", content(
            (LyapunovResponse = "application/json"),
            (String = "text/csv", example = "n,lambda1,lambda2\n1,0.5,-1.7\n"),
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
    ApiJson(request): ApiJson<LyapunovRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(&state, &call, request, analyses::lyapunov, move |out| {
        render::analysis::lyapunov(format, out)
    })
    .await?;
    Ok(respond(rendered))
}

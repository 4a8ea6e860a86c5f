//! `POST /v1/analysis/bifurcation`: bifurcation diagrams of the map or of
//! the composite system on a contour.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::service::analyses;
use crate::service::exec::serve;
use crate::wire::analysis::{BifurcationRequest, BifurcationResponse};

/// Computes a bifurcation diagram: the abscissa against `a` at fixed `b`,
/// of the Hénon map (the paper's Fig. 2) or, with a contour, of the
/// composite system (Fig. 7, 21 branches for the circle R = 5, p = 40).
///
/// Representations: `application/json` (default), `text/csv` (rows `a,x`),
/// `image/svg+xml` (the diagram).
#[utoipa::path(
    post,
    path = "/v1/analysis/bifurcation",
    tag = "analysis",
    request_body(content = BifurcationRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The diagram", content(
            (BifurcationResponse = "application/json"),
            (String = "text/csv", example = "a,x\n1,0.63\n"),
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
    ApiJson(request): ApiJson<BifurcationRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(&state, &call, request, analyses::bifurcation, move |d| {
        render::analysis::bifurcation(
            format,
            d.spec.spec.b,
            d.spec.composite.is_some(),
            &d.columns,
        )
    })
    .await?;
    Ok(respond(rendered))
}

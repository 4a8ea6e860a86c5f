//! `POST /v1/analysis/surveillance`: how well a patrol watches the boundary.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::service::exec::serve;
use crate::service::simulations;
use crate::wire::simulation::{SurveillanceRequest, SurveillanceResponse};

/// Simulates the patrol (by default two laps) with a sensor of range
/// `surveillance.sensor_range` and reports how well the boundary is
/// watched: the fraction of it seen in each lap, the worst idleness (the
/// longest any boundary point goes unseen, the time an opponent has) and
/// the mean idleness, over boundary points spaced `surveillance.spacing`
/// apart. At most the service's `max_steps` RK4 steps.
///
/// Representations: `application/json` (default), `text/csv` (one row per
/// lap), `image/svg+xml` (coverage per lap).
#[utoipa::path(
    post,
    path = "/v1/analysis/surveillance",
    tag = "analysis",
    request_body(content = SurveillanceRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The surveillance figures", content(
            (SurveillanceResponse = "application/json"),
            (String = "text/csv", example = "lap,start_time,end_time,time,length,coverage\n0,0,25.5,25.5,13.1,0.98\n"),
            (String = "image/svg+xml"),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, a robot that stalls, or a run over the step budget, with a JSON pointer per member at fault", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::ANALYSIS }>,
    ApiJson(request): ApiJson<SurveillanceRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(
        &state,
        &call,
        request,
        simulations::surveillance,
        move |out| render::simulation::surveillance(format, out),
    )
    .await?;
    Ok(respond(rendered))
}

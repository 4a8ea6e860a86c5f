//! `POST /v1/plans`: a finite plan.

use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, blocking, respond};
use crate::domain::plan::{Finiteness, PlanSpec};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::wire::plan::{PlanRequest, PlanResponse};

/// Plans a finite patrol: waypoints, the sampled contour, containment
/// figures and where to continue.
///
/// The representation follows `Accept`: `application/json` (default),
/// `application/geo+json`, `text/csv` (`index,x,y`) or `image/svg+xml` (a
/// plot). Numbers are the core's binary64 values, written in the shortest
/// form that reads back to the same bits.
#[utoipa::path(
    post,
    path = "/v1/plans",
    tag = "plans",
    request_body(content = PlanRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The plan", content(
            (PlanResponse = "application/json"),
            (serde_json::Value = "application/geo+json", example = json!({"type": "FeatureCollection", "features": []})),
            (String = "text/csv", example = "index,x,y\n0,5.654887492200856,-0.14796495584556443\n"),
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
    Accept(format): Accept<{ offers::PLAN }>,
    ApiJson(request): ApiJson<PlanRequest>,
) -> Result<Response, ServiceError> {
    let spec = PlanSpec::parse(&request, state.limits(), Finiteness::Finite)?;
    let (rendered, count) = blocking(move || {
        let out = spec.compute()?;
        let count = out.waypoints.len() as u64;
        Ok((render::plan::render(format, &spec, &out)?, count))
    })
    .await?;
    state.metrics().add_waypoints(count);
    Ok(respond(rendered))
}

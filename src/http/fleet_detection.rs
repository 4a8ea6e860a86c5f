//! `POST /v1/fleet/analysis/detection`: the probability that a fleet detects
//! an intruder who needs `tau` seconds unseen at one boundary point.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::service::exec::serve;
use crate::service::fleets;
use crate::wire::fleet::{FleetDetectionRequest, FleetDetectionResponse};

/// Estimates a fleet's detection probability against an intruder who knows
/// the patrol algorithm but not its secret and needs `tau` seconds unseen
/// at one boundary point (Agmon, Kraus & Kaminka, ICRA 2008). The fleet is
/// run `trials` times (default 64), trial n with its own secret or seed
/// derived from the fleet's and n, each robot with the `surveillance`
/// sensor. At each boundary point the probability is the fraction of
/// trials in which every window of `tau` within the run saw a robot within
/// range of it (the point's worst idleness at most `tau`), with its 95 %
/// Wilson interval; the intruder goes to the `weakest` point. Beside it, in
/// the same response, the same robots from the same starts sweep the
/// contour itself: a deterministic patrol, which detects everywhere once
/// `tau` reaches its worst idleness, and the ideal (L − 2rk)/(k·v) of k
/// robots evenly spaced at the chaotic fleet's mean speed.
///
/// The trials and the sweep share the service's `max_steps`. The
/// representation follows `Accept`: `application/json` (default) or
/// `image/svg+xml` (the probability as a strip along the contour and as
/// curves against arc length beside the sweep's, and the sweep's idleness
/// against `tau`).
#[utoipa::path(
    post,
    path = "/v1/fleet/analysis/detection",
    tag = "fleets",
    request_body(content = FleetDetectionRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The chaotic fleet's detection probability along the boundary, beside the sweep's", content(
            (FleetDetectionResponse = "application/json"),
            (String = "image/svg+xml"),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, or runs over the service's step budget, with a JSON pointer per member at fault", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::FLEET_ANALYSIS }>,
    ApiJson(request): ApiJson<FleetDetectionRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(&state, &call, request, fleets::detection, move |run| {
        render::fleet::render_detection(format, &run.output)
    })
    .await?;
    Ok(respond(rendered))
}

//! `POST /v1/analysis/vicinity`: lap length and lap time against the
//! vicinity diameter, and the diameter that meets a target lap time.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::service::exec::serve;
use crate::service::simulations;
use crate::wire::simulation::{VicinitySweepRequest, VicinitySweepResponse};

/// Simulates the plan at `steps` diameters evenly spaced over
/// `[diameter_min, diameter_max]`, `laps` laps each from the same seed and
/// pose (the paper's Fig. 11): mean lap length, lap time at `mean_speed`,
/// and the simulated robot's own lap time. Given `target_lap_time` (and
/// `mean_speed`), also the diameter whose lap, travelled at that speed,
/// takes that long (§5.3: 0.3 m/s and about 4 minutes gave d = 0.6), found
/// by regula falsi with one simulation per guess. All the runs together
/// cost at most the service's `max_steps` RK4 steps.
///
/// Representations: `application/json` (default), `text/csv` (one row per
/// diameter simulated), `image/svg+xml` (lap length and lap time against
/// d, the recommendation marked).
#[utoipa::path(
    post,
    path = "/v1/analysis/vicinity",
    tag = "analysis",
    request_body(content = VicinitySweepRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The sweep", content(
            (VicinitySweepResponse = "application/json"),
            (String = "text/csv", example = "kind,diameter,lap_length,lap_time,simulated_lap_time,simulated_mean_speed,max_distance_from_contour\nsweep,0.2,12.6,42,10.1,1.24,0.1\n"),
            (String = "image/svg+xml"),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, a target no diameter in the range meets, or runs over the step budget, with a JSON pointer per member at fault", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::ANALYSIS }>,
    ApiJson(request): ApiJson<VicinitySweepRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(&state, &call, request, simulations::sweep, move |out| {
        render::simulation::sweep(format, out)
    })
    .await?;
    Ok(respond(rendered))
}

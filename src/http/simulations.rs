//! `POST /v1/simulations`: the robot following a plan.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::error::{Problem, ServiceError};
use crate::render;
use crate::service::exec::serve;
use crate::service::simulations;
use crate::wire::simulation::{SimulationRequest, SimulationResponse};

/// Simulates a differential-drive robot following the plan's waypoints
/// under the Lee et al. control law (the paper's §5, eqs. 11–12), by
/// fixed-step RK4: the sampled trajectory, every lap's length, time, mean
/// speed and largest distance from the contour, the waypoints reached and,
/// with a sensor, how well the boundary was watched.
///
/// The run ends after `end.laps` laps (default 2), `end.waypoints`
/// waypoints or `end.duration` seconds, within the service's `max_steps`
/// RK4 steps. A response holds at most `max_samples_out` states and
/// `max_count` waypoints: a request known to pass them is refused before
/// running, and a run that would pass them is stopped at the cap (422
/// naming the end condition); `/v1/simulations/stream` has neither cap.
///
/// The representation follows `Accept`: `application/json` (default),
/// `application/geo+json` (contour, waypoints and the robot's path),
/// `text/csv` (`t,x,y,theta,v,omega,target_index`, then
/// `omega_left,omega_right` with a wheel geometry), `image/svg+xml` (a
/// map) or `application/x-mcap` (a Foxglove recording: the robot as
/// `foxglove.LocationFix` in simulation time). GeoJSON and MCAP place the
/// run on the Earth: a contour in lon/lat, or an `origin`. Numbers are the core's binary64 values, written in the shortest
/// form that reads back to the same bits.
#[utoipa::path(
    post,
    path = "/v1/simulations",
    tag = "simulations",
    request_body(content = SimulationRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The simulated patrol", content(
            (SimulationResponse = "application/json"),
            (serde_json::Value = "application/geo+json", example = json!({"type": "FeatureCollection", "features": []})),
            (String = "text/csv", example = "t,x,y,theta,v,omega,target_index\n0,2,0,0,0,0,0\n"),
            (String = "image/svg+xml"),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, a robot that stalls, or a run over the service's caps, with a JSON pointer per member at fault", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::SIMULATION }>,
    ApiJson(request): ApiJson<SimulationRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(&state, &call, request, simulations::simulate, move |run| {
        render::simulation::simulation(format, &run.spec, &run.output)
    })
    .await?;
    Ok(respond(rendered))
}

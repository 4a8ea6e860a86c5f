//! `POST /v1/plans`: a finite plan.

use axum::Extension;
use axum::extract::State;
use axum::response::Response;

use std::time::SystemTime;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::domain::plan::is_light;
use crate::error::{Problem, ServiceError};
use crate::render::{self, Format};
use crate::service::cost::large_plan;
use crate::service::exec::plan_work;
use crate::service::plans::{plan, read};
use crate::wire::plan::{PlanBody, PlanResponse};

/// Plans a finite patrol: waypoints, the sampled contour, containment
/// figures and where to continue.
///
/// The representation follows `Accept`: `application/json` (default),
/// `application/geo+json` (WGS 84: a contour in lon/lat, or an `origin`),
/// `text/csv` (`index,x,y`), `image/svg+xml` (a plot), or a robot stack's
/// format: Nav2 (`application/vnd.nav2.path+json`, `…+yaml`,
/// `application/vnd.nav2.follow-waypoints+json`, `…+yaml`,
/// `application/vnd.nav2.follow-gps-waypoints+json`, `…+yaml`), a VDA 5050
/// order (`application/vnd.vda5050.order+json`), a QGroundControl plan
/// (`application/vnd.qgroundcontrol.plan+json`) or a Foxglove recording
/// (`application/x-mcap`). Numbers are the core's binary64 values, written
/// in the shortest form that reads back to the same bits.
#[utoipa::path(
    post,
    path = "/v1/plans",
    tag = "plans",
    request_body(content = PlanBody, content_type = "application/json", description = "A plan request, or a continuation: a body with a `cursor` continuing a plan sealed earlier"),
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
        (status = 403, description = "The cursor was altered or belongs to another robot", body = Problem, content_type = "application/problem+json"),
        (status = 410, description = "The cursor has expired", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, with a JSON pointer per invalid member", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::PLAN }>,
    ApiJson(body): ApiJson<serde_json::Value>,
) -> Result<Response, ServiceError> {
    let now = SystemTime::now();
    let (request, robot_id) = read(body, Some(state.keys()), now)?;
    let light = format == Format::Json && is_light(&request);
    let cost = large_plan(&request, state.limits());
    let keys_state = state.clone();
    let limits = state.limits().clone();
    let work = move |_: &mut Call| {
        let (spec, out) = plan(&request, &robot_id, &limits, Some(keys_state.keys()), now)?;
        let count = out.waypoints.len() as u64;
        Ok((render::plan::render(format, &spec, &out)?, count))
    };
    let (rendered, count) = plan_work(&state, &call, cost, light, work).await?;
    state.metrics().add_waypoints(count);
    Ok(respond(rendered))
}

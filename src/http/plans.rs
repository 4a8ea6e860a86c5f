//! `POST /v1/plans`: a finite plan.

use axum::extract::State;
use axum::response::Response;

use std::time::SystemTime;

use super::extract::{Accept, ApiJson, offers, parse_json};
use super::{AppState, blocking_unless, respond};
use crate::cursor::KeyRing;
use crate::domain::Limits;
use crate::domain::plan::PlanOutput;
use crate::domain::plan::{Finiteness, PlanSpec, is_light};
use crate::error::{Problem, ServiceError};
use crate::render::{self, Format};
use crate::session::{self, DEFAULT_ROBOT_ID};
use crate::wire::plan::{ContinueRequest, PlanBody, PlanRequest, PlanResponse};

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
    Accept(format): Accept<{ offers::PLAN }>,
    ApiJson(body): ApiJson<serde_json::Value>,
) -> Result<Response, ServiceError> {
    let now = SystemTime::now();
    let (request, robot_id) = read(body, Some(state.keys()), now)?;
    let light = format == Format::Json && is_light(&request);
    let keys_state = state.clone();
    let limits = state.limits().clone();
    let work = move || {
        let (spec, out) = plan(&request, &robot_id, &limits, Some(keys_state.keys()), now)?;
        let count = out.waypoints.len() as u64;
        Ok((render::plan::render(format, &spec, &out)?, count))
    };
    let (rendered, count) = blocking_unless(light, work).await?;
    state.metrics().add_waypoints(count);
    Ok(respond(rendered))
}

/// What `POST /v1/plans` computes from its body, shared with `patrol plan`:
/// [`read`] then [`plan`]. CPU-bound.
///
/// # Errors
/// As the handler's.
pub fn compute(
    body: serde_json::Value,
    limits: &Limits,
    keys: Option<&KeyRing>,
    now: SystemTime,
) -> Result<(PlanSpec, PlanOutput), ServiceError> {
    let (request, robot_id) = read(body, keys, now)?;
    plan(&request, &robot_id, limits, keys, now)
}

/// Reads a `POST /v1/plans` body: a body with a `cursor` continues the plan
/// sealed in it, any other body is a plan request. Returns the request and
/// the robot it is for (default `anonymous`). Cheap: JSON and, for a cursor,
/// one decryption.
///
/// # Errors
/// [`ServiceError::Invalid`] for a body that is neither, or a cursor
/// without keys; the cursor errors of [`session::open_plan_cursor`].
pub fn read(
    body: serde_json::Value,
    keys: Option<&KeyRing>,
    now: SystemTime,
) -> Result<(PlanRequest, String), ServiceError> {
    if body.get("cursor").is_some() {
        let cont: ContinueRequest = parse_json_value(body)?;
        let robot_id = cont.robot_id.unwrap_or_else(|| DEFAULT_ROBOT_ID.to_owned());
        let keys = keys.ok_or_else(|| {
            ServiceError::invalid(
                "/cursor",
                "no cursor keys are configured here (PATROL_CURSOR_KEYS), so no cursor can be opened",
            )
        })?;
        let (mut request, _) =
            session::open_plan_cursor(keys, &robot_id, &cont.cursor, "/cursor", now)?;
        request.count = cont.count;
        request.laps = cont.laps;
        Ok((request, robot_id))
    } else {
        let request: PlanRequest = parse_json_value(body)?;
        let robot_id = request
            .robot_id
            .clone()
            .unwrap_or_else(|| DEFAULT_ROBOT_ID.to_owned());
        Ok((request, robot_id))
    }
}

/// Validates and computes a plan request; with `keys`, the output carries
/// `next` sealed for `robot_id`. CPU-bound: see [`is_light`].
///
/// # Errors
/// As the handler's.
pub fn plan(
    request: &PlanRequest,
    robot_id: &str,
    limits: &Limits,
    keys: Option<&KeyRing>,
    now: SystemTime,
) -> Result<(PlanSpec, PlanOutput), ServiceError> {
    let spec = PlanSpec::parse(request, limits, Finiteness::Finite)?;
    let mut out = spec.compute()?;
    if let Some(keys) = keys {
        out.cursor = Some(session::seal_plan_cursor(
            keys,
            robot_id,
            &session::plan_bytes(request),
            out.next,
            None,
            now,
        )?);
    }
    Ok((spec, out))
}

/// Deserialises an already-parsed JSON body, keeping the pointer of the
/// member at fault (numbers re-read exactly: they are written in shortest
/// round-trip form).
fn parse_json_value<T: serde::de::DeserializeOwned>(
    value: serde_json::Value,
) -> Result<T, ServiceError> {
    let bytes = serde_json::to_vec(&value)
        .map_err(|e| ServiceError::Internal(format!("re-encoding a JSON body: {e}")))?;
    parse_json(&bytes)
}

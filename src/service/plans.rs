//! The plan use case: a finite plan from a JSON body (a request, or a
//! continuation from a sealed cursor), with a cursor sealed for its robot.
//! HTTP's `POST /v1/plans`, gRPC's `Plan`, the benchmark's baselines and
//! `patrol plan` all go through [`read`] and [`plan`].

use std::time::SystemTime;

use crate::cursor::KeyRing;
use crate::domain::Limits;
use crate::domain::plan::{Finiteness, PlanOutput, PlanSpec};
use crate::error::ServiceError;
use crate::session::{self, DEFAULT_ROBOT_ID};
use crate::wire::json::parse_json_value;
use crate::wire::plan::{ContinueRequest, PlanRequest};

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

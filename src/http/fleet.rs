//! `POST /v1/fleet/plans` and `POST /v1/fleet/plans/stream`: k robots on
//! one contour, each the single-robot plan of its derived seed and start.

use std::sync::atomic::AtomicBool;
use std::time::SystemTime;

use axum::Extension;
use axum::body::Bytes;
use axum::extract::State;
use axum::response::Response;
use serde::Serialize;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call, respond};
use crate::domain::fleet::FleetSpec;
use crate::domain::plan::Finiteness;
use crate::error::{Problem, ServiceError};
use crate::metrics::Metrics;
use crate::render;
use crate::render::export::headings;
use crate::service::cost::large_fleet;
use crate::service::exec::{blocking_unless, plan_work};
use crate::service::fleets::{FleetSource, FleetWaypoint};
use crate::service::stream::{EndReason, Ending, Gone, Outbox, Sink, drive};
use crate::wire::fleet::{FleetPlanBody, FleetPlanRequest, FleetPlanResponse, FleetWaypointWire};
use crate::wire::plan::{NextWire, WaypointWire};

/// Plans a fleet: k robots (1 to 64) on one contour and vicinity, each on
/// its own chaotic orbit derived from the fleet's seed or secret and its
/// id, each starting at its offset along the contour (L/k apart by
/// default). Robot `id`'s waypoints are those `POST /v1/plans` gives for its
/// derived seed (`seed`, paper's mode) and `start_index`, bit for bit; its
/// `next.cursor` continues that plan for `robot_id` = `id`.
#[utoipa::path(
    post,
    path = "/v1/fleet/plans",
    tag = "fleets",
    request_body(content = FleetPlanBody, content_type = "application/json", description = "A fleet request; `count` or `laps` is required"),
    responses(
        (status = 200, description = "Each robot's plan, in the order of the request; as GeoJSON every robot's path and waypoints; as a robot stack's format (Nav2, VDA 5050, QGroundControl, MCAP, as for `POST /v1/plans`) the route of the robot named by `export.robot`", content(
            (FleetPlanResponse = "application/json"),
            (serde_json::Value = "application/geo+json", example = json!({"type": "FeatureCollection", "features": []})),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, with a JSON pointer per invalid member (`/robots/2/id` for a repeated id)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::FLEET }>,
    ApiJson(request): ApiJson<FleetPlanRequest>,
) -> Result<Response, ServiceError> {
    render::fleet::check_format(format, &request)?;
    let now = SystemTime::now();
    let cost = large_fleet(&request, state.limits());
    let keys_state = state.clone();
    let limits = state.limits().clone();
    let work = move |_: &mut Call| {
        let (spec, outputs) =
            crate::service::fleets::plan(&request, &limits, Some(keys_state.keys()), now)?;
        let count = outputs.iter().map(|o| o.waypoints.len() as u64).sum();
        Ok((render::fleet::render(format, &spec, &outputs)?, count))
    };
    let (rendered, count) = plan_work(&state, &call, cost, false, work).await?;
    state.metrics().add_waypoints(count);
    Ok(respond(rendered))
}

/// Waypoints per robot in each chunk sent to the client.
const ROUNDS_PER_CHUNK: usize = 16;

/// Streams a fleet's waypoints in time order, one JSON object per line:
/// `{"robot", "index", "x", "y"}` (with `lon`, `lat` on the Earth and `yaw`
/// with `headings`), every robot's waypoint n before any robot's n + 1.
/// Each robot's lines are its single-robot plan's waypoints, bit for bit.
///
/// Without `count` or `laps` the stream never ends; the client stops it by
/// closing the connection. A stream that stops early ends with a problem
/// details line, with each robot's `next` when the service is closing.
#[utoipa::path(
    post,
    path = "/v1/fleet/plans/stream",
    tag = "fleets",
    request_body(content = FleetPlanRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Waypoints, one JSON object per line", content(
            (FleetWaypointWire = "application/x-ndjson", example = json!({"robot": "alpha", "index": 0, "x": 5.654887492200856, "y": -0.14796495584556443})),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, with a JSON pointer per invalid member", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many streams or requests, shutting down, or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn stream(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::STREAM }>,
    ApiJson(request): ApiJson<FleetPlanRequest>,
) -> Result<Response, ServiceError> {
    let limits = state.limits().clone();
    let spec = blocking_unless(false, &call, move |_| {
        FleetSpec::parse(&request, &limits, Finiteness::MayBeEndless)
    })
    .await?;
    super::ndjson_stream(&state, &call, format, move |out, closing, metrics| {
        produce(&spec, out, closing, metrics);
    })
}

/// The last line of a fleet stream that stops early.
#[derive(Debug, Serialize)]
struct FleetStreamEnd {
    #[serde(flatten)]
    problem: Problem,
    /// Where each robot continues, when the plan can go on.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    robots: Vec<RobotNext>,
}

/// Where one robot continues.
#[derive(Debug, Serialize)]
struct RobotNext {
    id: String,
    next: NextWire,
}

/// Turns a fleet's batches into NDJSON chunks.
struct NdjsonFleet<'a> {
    spec: &'a FleetSpec,
    out: &'a Outbox<Bytes>,
    metrics: &'a Metrics,
    chunk: Vec<u8>,
}

impl Sink<FleetSource> for NdjsonFleet<'_> {
    fn batch(
        &mut self,
        source: &FleetSource,
        items: &[FleetWaypoint],
        ending: Option<&Ending>,
    ) -> Result<(), Gone> {
        self.chunk.clear();
        let k = self.spec.robots.len();
        // Each robot's headings: its last in the batch faces its next.
        let yaws: Option<Vec<Vec<f64>>> = self.spec.shared.headings.then(|| {
            (0..k)
                .map(|r| {
                    let own: Vec<_> = items
                        .iter()
                        .filter(|i| i.robot == r)
                        .map(|i| i.waypoint)
                        .collect();
                    headings(&own, source.planners()[r].following().as_ref())
                })
                .collect()
        });
        let mut lon_lat = self
            .spec
            .shared
            .frame
            .as_ref()
            .map(|f| f.to_geographic_all(items.iter().map(|i| [i.waypoint.x, i.waypoint.y])));
        for (n, item) in items.iter().enumerate() {
            let w = &item.waypoint;
            let lon_lat = lon_lat.as_mut().and_then(Iterator::next);
            let line = FleetWaypointWire {
                robot: self.spec.robots[item.robot].id.clone(),
                waypoint: WaypointWire {
                    lon: lon_lat.map(|p| p[0]),
                    lat: lon_lat.map(|p| p[1]),
                    yaw: yaws.as_ref().map(|y| y[item.robot][n / k]),
                    ..WaypointWire::from(w)
                },
            };
            let _ = serde_json::to_writer(&mut self.chunk, &line);
            self.chunk.push(b'\n');
        }
        if let Some(Ending::Failed(e)) = ending {
            let end = FleetStreamEnd {
                problem: e.problem(),
                robots: Vec::new(),
            };
            let _ = serde_json::to_writer(&mut self.chunk, &end);
            self.chunk.push(b'\n');
        }
        self.metrics.add_waypoints(items.len() as u64);
        if self.chunk.is_empty() {
            return Ok(());
        }
        self.out.send(Bytes::copy_from_slice(&self.chunk))
    }

    fn closing(&mut self, source: &FleetSource) {
        let end = FleetStreamEnd {
            problem: ServiceError::ShuttingDown.problem(),
            robots: self
                .spec
                .robots
                .iter()
                .zip(source.planners())
                .map(|(robot, planner)| RobotNext {
                    id: robot.id.clone(),
                    next: NextWire::new(planner.state(), &robot.plan),
                })
                .collect(),
        };
        super::stream::send_line(self.out, &end);
        tracing::info!("fleet stream ended: shutting down");
    }
}

/// Streams `spec`'s waypoints into `out` until the plans end, the client
/// goes away or stops reading, or the service closes.
pub fn produce(
    spec: &FleetSpec,
    out: &Outbox<Bytes>,
    closing: &AtomicBool,
    metrics: &Metrics,
) -> EndReason {
    let mut sink = NdjsonFleet {
        spec,
        out,
        metrics,
        chunk: Vec::with_capacity(ROUNDS_PER_CHUNK * spec.robots.len() * 80),
    };
    let batch = ROUNDS_PER_CHUNK * spec.robots.len();
    drive(&mut FleetSource::new(spec), &mut sink, batch, closing)
}

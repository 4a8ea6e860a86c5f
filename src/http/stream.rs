//! `POST /v1/plans/stream`: waypoints as NDJSON, endless without a count.
//!
//! Waypoint lines are made on the transport's task, a chunk of [`CHUNK`]
//! waypoints each time the response body is asked for more
//! ([`Inline`]): nothing waits in a channel and no thread is woken, and a
//! client that reads slowly is asked for nothing more until it reads (its
//! stream slot is freed once it has taken nothing for `write_timeout_ms`).
//! VDA 5050 order updates, heavier per waypoint, are made by a producer on
//! the blocking pool instead, into a bounded channel of `stream_buffer`
//! chunks that the response body drains: a slow client fills the channel
//! and parks the producer (backpressure); a client that goes away drops
//! the receiver and the producer stops at its next send, as it does when
//! the client has taken nothing for `write_timeout_ms`. Either way a
//! stream holds one chunk being built plus what waits to be sent: O(1)
//! memory, whatever its length.

use std::collections::VecDeque;
use std::ops::Deref;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use axum::Extension;
use axum::body::Bytes;
use axum::extract::State;
use axum::response::Response;
use serde::Serialize;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call};
use crate::domain::plan::{Finiteness, PlanSpec};
use crate::error::{Problem, ServiceError};
use crate::metrics::Metrics;
use crate::render::Format;
use crate::render::export::headings;
use crate::render::plan_json::push_waypoint_lines;
use crate::render::vda5050::OrderUpdates;
use crate::service::exec::parse_plan;
use crate::service::stream::{
    EndReason, Ending, Gone, Inline, Outbox, Outlet, PlanSource, Queued, Sink, drive,
};
use crate::wire::plan::{NextWire, PlanRequest, WaypointWire};
use patrol_core::Waypoint;

/// Waypoints per chunk sent to the client.
pub const CHUNK: usize = 64;

/// The last line of a stream that stops early: problem details, and where
/// to continue when that is possible.
#[derive(Debug, Serialize)]
struct StreamEnd {
    #[serde(flatten)]
    problem: Problem,
    #[serde(skip_serializing_if = "Option::is_none")]
    next: Option<NextWire>,
}

/// Streams a plan's waypoints, one JSON object `{"index","x","y"}` per line
/// (with `lon`, `lat` for a plan placed on the Earth and `yaw` when the
/// request asks for `headings`, as in a plan's waypoints),
/// or with `Accept: application/vnd.vda5050.order+x-ndjson` one VDA 5050
/// order update per line: the same `orderId`, `orderUpdateId` + 1, the
/// stitching node first, `export.window` released nodes and an unreleased
/// `export.horizon`.
///
/// Without `count` or `laps` the stream never ends; the client stops it by
/// closing the connection. If the stream stops early (the service shuts
/// down, after its drain delay, or a non-classical orbit leaves its validated region), its last
/// line is a problem details object, with `next` to resume elsewhere when
/// the plan can go on.
#[utoipa::path(
    post,
    path = "/v1/plans/stream",
    tag = "plans",
    request_body(content = PlanRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Waypoints, one JSON object per line", content(
            (WaypointWire = "application/x-ndjson", example = json!({"index": 0, "x": 5.654887492200856, "y": -0.14796495584556443})),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, with a JSON pointer per invalid member", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many streams or requests, shutting down, or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::PLAN_STREAM }>,
    ApiJson(request): ApiJson<PlanRequest>,
) -> Result<Response, ServiceError> {
    let (spec, _) = parse_plan(
        &call,
        request,
        state.limits().clone(),
        Finiteness::MayBeEndless,
    )
    .await?;
    if format == Format::Ndjson {
        let sink =
            NdjsonWaypoints::new(&spec, format, VecDeque::new(), Arc::clone(state.metrics()));
        let source = PlanSource::new(&spec);
        return super::ndjson_inline(&state, &call, format, |closing, watch| {
            Inline::new(source, sink, CHUNK, closing, watch)
        });
    }
    super::ndjson_stream(&state, &call, format, move |out, closing, metrics| {
        produce(&spec, format, out, closing, metrics);
    })
}

/// Turns waypoint batches into NDJSON chunks for `out`: the response's
/// channel, or the queue the transport takes them from.
struct NdjsonWaypoints<O, M> {
    plan: patrol_core::Plan,
    frame: Option<crate::geo::LocalFrame>,
    headings: bool,
    out: O,
    metrics: M,
    chunk: Vec<u8>,
    /// For `application/vnd.vda5050.order+x-ndjson`: the order updates the
    /// waypoints are gathered into, one a line.
    orders: Option<OrderUpdates>,
}

impl<O: Outlet<Bytes>, M: Deref<Target = Metrics>> NdjsonWaypoints<O, M> {
    /// The lines of `spec`'s waypoints in `format`, into `out`, counted in
    /// `metrics`.
    fn new(spec: &PlanSpec, format: Format, out: O, metrics: M) -> Self {
        let orders = (format == Format::Vda5050OrderUpdates).then(|| {
            OrderUpdates::new(
                spec.export.clone(),
                spec.export.window,
                spec.export.horizon,
                spec.plan.vicinity().diameter(),
            )
        });
        Self {
            plan: spec.plan.clone(),
            frame: spec.frame,
            headings: spec.headings,
            out,
            metrics,
            chunk: Vec::with_capacity(CHUNK * 64),
            orders,
        }
    }
}

impl<O: Outlet<Bytes>, M: Deref<Target = Metrics>> Sink<PlanSource> for NdjsonWaypoints<O, M> {
    fn batch(
        &mut self,
        source: &PlanSource,
        waypoints: &[Waypoint],
        ending: Option<&Ending>,
    ) -> Result<(), Gone> {
        self.chunk.clear();
        // The last waypoint's heading faces the next batch's first.
        let yaws = (self.headings && self.orders.is_none())
            .then(|| headings(waypoints, source.following().as_ref()));
        match self.orders.as_mut() {
            Some(orders) => {
                for w in waypoints {
                    if let Some(update) = orders.push(*w) {
                        self.chunk.extend_from_slice(&update);
                        self.chunk.push(b'\n');
                    }
                }
            }
            // The bytes serde_json writes for each waypoint's
            // `WaypointWire`, with its longitude and latitude when the plan
            // is placed on the Earth, and its heading when asked.
            None => {
                push_waypoint_lines(
                    &mut self.chunk,
                    waypoints,
                    self.frame.as_ref(),
                    yaws.as_deref(),
                );
            }
        }
        if matches!(ending, Some(Ending::Finished))
            && let Some(last) = self.orders.take().and_then(OrderUpdates::finish)
        {
            self.chunk.extend_from_slice(&last);
            self.chunk.push(b'\n');
        }
        if let Some(Ending::Failed(e)) = ending {
            let end = StreamEnd {
                problem: e.problem(),
                next: None,
            };
            let _ = serde_json::to_writer(&mut self.chunk, &end);
            self.chunk.push(b'\n');
        }
        self.metrics.add_waypoints(waypoints.len() as u64);
        if self.chunk.is_empty() {
            return Ok(());
        }
        self.out.send(Bytes::copy_from_slice(&self.chunk))
    }

    fn closing(&mut self, source: &PlanSource) {
        let state = source.planner().state();
        let end = StreamEnd {
            problem: ServiceError::ShuttingDown.problem(),
            next: Some(NextWire::new(state, &self.plan)),
        };
        let _ = self.out.send(line(&end));
        tracing::info!(next_index = state.next_index, "stream ended: shutting down");
    }
}

/// The transport takes the chunks as it asks for them. A client that took
/// nothing for the write timeout has its slot freed; if it reads again, it
/// gets what was queued and the body ends there, as a stream whose producer
/// stalled ends.
impl<M: Deref<Target = Metrics>> Queued for NdjsonWaypoints<VecDeque<Bytes>, M> {
    type Message = Bytes;

    fn take(&mut self) -> Option<Bytes> {
        self.out.pop_front()
    }
}

/// Streams `spec`'s waypoints into `out` in chunks of [`CHUNK`] until the
/// plan ends, the client goes away or stops reading, or the service closes
/// (the stream then ends with a resume point).
pub fn produce(
    spec: &PlanSpec,
    format: Format,
    out: &Outbox<Bytes>,
    closing: &AtomicBool,
    metrics: &Metrics,
) -> EndReason {
    let mut sink = NdjsonWaypoints::new(spec, format, out, metrics);
    let end = drive(&mut PlanSource::new(spec), &mut sink, CHUNK, closing);
    if end == EndReason::ClientGone {
        tracing::debug!("stream ended: client gone");
    }
    end
}

/// `value` as one NDJSON line.
fn line<T: Serialize>(value: &T) -> Bytes {
    let mut line = serde_json::to_vec(value).unwrap_or_default();
    line.push(b'\n');
    Bytes::from(line)
}

/// Sends `value` as one NDJSON line, if the client still takes it.
pub(crate) fn send_line<T: Serialize>(out: &Outbox<Bytes>, value: &T) {
    let _ = out.send(line(value));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Limits;
    use std::sync::Arc;
    use std::time::Duration;
    use tokio::sync::mpsc;

    fn outbox(tx: mpsc::Sender<Bytes>) -> Outbox<Bytes> {
        Outbox::new(tx, Duration::from_secs(60), Arc::new(Metrics::default()))
    }

    fn spec(json: &str) -> PlanSpec {
        let req: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&req, &Limits::default(), Finiteness::MayBeEndless).unwrap()
    }

    #[test]
    fn finite_streams_send_exactly_count_lines() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":130}"#);
        let (tx, mut rx) = mpsc::channel(64);
        let metrics = Metrics::default();
        let out = outbox(tx);
        let stopped = produce(
            &spec,
            Format::Ndjson,
            &out,
            &AtomicBool::new(false),
            &metrics,
        );
        assert_eq!(stopped, EndReason::Finished);
        drop(out);
        let mut lines = Vec::new();
        while let Ok(chunk) = rx.try_recv() {
            lines.extend(
                String::from_utf8(chunk.to_vec())
                    .unwrap()
                    .lines()
                    .map(str::to_owned),
            );
        }
        assert_eq!(lines.len(), 130);
        assert_eq!(metrics.waypoints(), 130);
        let last: WaypointWire = serde_json::from_str(&lines[129]).unwrap();
        assert_eq!(last.index, 129);
    }

    /// The lines are written directly; they are the bytes serde_json
    /// writes for each line's `WaypointWire`, with longitudes, latitudes
    /// and headings too.
    #[test]
    fn lines_are_the_bytes_serde_json_writes() {
        for json in [
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":300}"#,
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":300,"headings":true,"origin":[2.35,48.85]}"#,
        ] {
            let spec = spec(json);
            assert_eq!(spec.frame.is_some(), json.contains("origin"));
            let (tx, mut rx) = mpsc::channel(64);
            let out = outbox(tx);
            let metrics = Metrics::default();
            produce(
                &spec,
                Format::Ndjson,
                &out,
                &AtomicBool::new(false),
                &metrics,
            );
            drop(out);
            let mut text = Vec::new();
            while let Ok(chunk) = rx.try_recv() {
                text.extend_from_slice(&chunk);
            }
            let text = String::from_utf8(text).unwrap();
            assert_eq!(text.lines().count(), 300);
            for line in text.lines() {
                let wire: WaypointWire = serde_json::from_str(line).unwrap();
                assert_eq!(serde_json::to_string(&wire).unwrap(), line, "{json}");
            }
            assert_eq!(text.contains("\"lon\""), spec.frame.is_some());
            assert_eq!(text.contains("\"yaw\""), spec.headings);
        }
    }

    #[test]
    fn producer_stops_when_the_receiver_is_gone() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, rx) = mpsc::channel(2);
        drop(rx);
        let metrics = Metrics::default();
        assert_eq!(
            produce(
                &spec,
                Format::Ndjson,
                &outbox(tx),
                &AtomicBool::new(false),
                &metrics
            ),
            EndReason::ClientGone
        );
        assert_eq!(metrics.waypoints(), CHUNK as u64);
    }

    #[test]
    fn an_endless_stream_nobody_reads_ends_at_its_write_timeout() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, mut rx) = mpsc::channel(2);
        let shared = Arc::new(Metrics::default());
        let out = Outbox::new(tx, Duration::from_millis(20), Arc::clone(&shared));
        let metrics = Metrics::default();
        assert_eq!(
            produce(
                &spec,
                Format::Ndjson,
                &out,
                &AtomicBool::new(false),
                &metrics
            ),
            EndReason::Stalled
        );
        assert_eq!(shared.write_timeouts(crate::metrics::Stalled::Stream), 1);
        // The two chunks the channel held, and the third that found no room.
        assert_eq!(metrics.waypoints(), 3 * CHUNK as u64);
        let mut chunks = 0;
        while rx.try_recv().is_ok() {
            chunks += 1;
        }
        assert_eq!(chunks, 2);
    }

    #[test]
    fn closing_ends_with_a_resume_point() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, mut rx) = mpsc::channel(4);
        let metrics = Metrics::default();
        assert_eq!(
            produce(
                &spec,
                Format::Ndjson,
                &outbox(tx),
                &AtomicBool::new(true),
                &metrics
            ),
            EndReason::Closing
        );
        let line = rx.try_recv().unwrap();
        let end: serde_json::Value = serde_json::from_slice(&line).unwrap();
        assert_eq!(end["status"], 503);
        assert_eq!(end["next"]["index"], 0);
        assert_eq!(end["next"]["state"]["x"], 0.1);
    }
}

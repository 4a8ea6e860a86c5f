//! `POST /v1/plans/stream`: waypoints as NDJSON, endless without a count.
//!
//! A producer on the blocking pool computes chunks of [`CHUNK`] waypoints and
//! feeds them to a bounded channel of `stream_buffer` chunks; the response
//! body drains the channel. A slow client fills the channel and parks the
//! producer (backpressure); a client that goes away drops the receiver and
//! the producer stops at its next send. Each stream holds one chunk being
//! built plus the channel: O(1) memory, whatever its length.

use std::sync::atomic::{AtomicBool, Ordering};

use axum::Extension;
use axum::body::Bytes;
use axum::extract::State;
use axum::response::Response;
use serde::Serialize;
use tokio::sync::mpsc;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call};
use crate::domain::MAX_INDEX;
use crate::domain::plan::{Finiteness, Length, PlanSpec};
use crate::error::{Problem, ServiceError};
use crate::metrics::Metrics;
use crate::service::exec::parse_plan;
use crate::wire::plan::{NextWire, PlanRequest, WaypointWire};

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

/// Streams a plan's waypoints, one JSON object `{"index","x","y"}` per line.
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
    Accept(_ndjson): Accept<{ offers::STREAM }>,
    ApiJson(request): ApiJson<PlanRequest>,
) -> Result<Response, ServiceError> {
    let (spec, _) = parse_plan(
        &call,
        request,
        state.limits().clone(),
        Finiteness::MayBeEndless,
    )
    .await?;
    super::ndjson_stream(&state, move |tx, closing, metrics| {
        produce(&spec, tx, closing, metrics);
    })
}

/// Why a producer stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    /// Every waypoint asked for was sent.
    Finished,
    /// The client went away.
    ClientGone,
    /// The service is shutting down; the stream ended with a resume point.
    Closing,
    /// The orbit left its validated region; the stream ended with a problem.
    OrbitLeft,
    /// The largest index was reached.
    IndexLimit,
}

/// Produces the stream's chunks into `tx` until done, the receiver is gone,
/// or `closing` is set.
pub fn produce(
    spec: &PlanSpec,
    tx: &mpsc::Sender<Bytes>,
    closing: &AtomicBool,
    metrics: &Metrics,
) -> Stopped {
    let mut planner = spec.plan.waypoints_from(spec.start);
    let mut remaining = match spec.length {
        Length::Count(n) => Some(n),
        Length::Endless => None,
    };
    let mut chunk = Vec::with_capacity(CHUNK * 64);
    loop {
        if closing.load(Ordering::Relaxed) {
            let end = StreamEnd {
                problem: ServiceError::ShuttingDown.problem(),
                next: Some(NextWire::new(planner.state(), &spec.plan)),
            };
            send_line(tx, &end);
            tracing::info!(
                next_index = planner.state().next_index,
                "stream ended: shutting down"
            );
            return Stopped::Closing;
        }
        chunk.clear();
        let mut produced = 0u64;
        let mut stop = None;
        while produced < CHUNK as u64 && remaining != Some(0) {
            if planner.state().next_index > MAX_INDEX {
                stop = Some(Stopped::IndexLimit);
                break;
            }
            match planner.next() {
                Some(Ok(w)) => {
                    // Writing to a Vec cannot fail; a waypoint always serialises.
                    let _ = serde_json::to_writer(&mut chunk, &WaypointWire::from(&w));
                    chunk.push(b'\n');
                    produced += 1;
                    if let Some(r) = remaining.as_mut() {
                        *r -= 1;
                    }
                }
                Some(Err(e)) => {
                    let end = StreamEnd {
                        problem: ServiceError::invalid("/chaos", e.to_string()).problem(),
                        next: None,
                    };
                    let _ = serde_json::to_writer(&mut chunk, &end);
                    chunk.push(b'\n');
                    stop = Some(Stopped::OrbitLeft);
                    break;
                }
                None => {
                    stop = Some(Stopped::Finished);
                    break;
                }
            }
        }
        metrics.add_waypoints(produced);
        if !chunk.is_empty() && tx.blocking_send(Bytes::copy_from_slice(&chunk)).is_err() {
            tracing::debug!("stream ended: client gone");
            return Stopped::ClientGone;
        }
        if let Some(stop) = stop {
            return stop;
        }
        if remaining == Some(0) {
            return Stopped::Finished;
        }
    }
}

fn send_line<T: Serialize>(tx: &mpsc::Sender<Bytes>, value: &T) {
    let mut line = serde_json::to_vec(value).unwrap_or_default();
    line.push(b'\n');
    let _ = tx.blocking_send(Bytes::from(line));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Limits;

    fn spec(json: &str) -> PlanSpec {
        let req: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&req, &Limits::default(), Finiteness::MayBeEndless).unwrap()
    }

    #[test]
    fn finite_streams_send_exactly_count_lines() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":130}"#);
        let (tx, mut rx) = mpsc::channel(64);
        let metrics = Metrics::default();
        let stopped = produce(&spec, &tx, &AtomicBool::new(false), &metrics);
        assert_eq!(stopped, Stopped::Finished);
        drop(tx);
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

    #[test]
    fn producer_stops_when_the_receiver_is_gone() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, rx) = mpsc::channel(2);
        drop(rx);
        let metrics = Metrics::default();
        assert_eq!(
            produce(&spec, &tx, &AtomicBool::new(false), &metrics),
            Stopped::ClientGone
        );
        assert_eq!(metrics.waypoints(), CHUNK as u64);
    }

    #[test]
    fn closing_ends_with_a_resume_point() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, mut rx) = mpsc::channel(4);
        let metrics = Metrics::default();
        assert_eq!(
            produce(&spec, &tx, &AtomicBool::new(true), &metrics),
            Stopped::Closing
        );
        let line = rx.try_recv().unwrap();
        let end: serde_json::Value = serde_json::from_slice(&line).unwrap();
        assert_eq!(end["status"], 503);
        assert_eq!(end["next"]["index"], 0);
        assert_eq!(end["next"]["state"]["x"], 0.1);
    }
}

//! `StreamWaypoints`: a plan's waypoints in batches, with a sealed cursor
//! on every batch, or at least every `cursor_every` waypoints.
//!
//! Sealing a cursor (an HMAC and an XChaCha20-Poly1305 encryption of the
//! plan and its state, 2.5 µs and more) costs more than planning and
//! encoding a small batch. A client that takes a few waypoints at a time
//! can ask for fewer cursors: a batch then carries one only when
//! `cursor_every` waypoints have gone out since the last one, and the last
//! batch always does (the plan's end, a failure, or the service closing;
//! then, if the last batch sent had none, a message with no waypoints
//! carries it). A cursor continues exactly after the batch it came with,
//! the same bytes for the same state whatever the cadence; a client that
//! resumes from the last one it received gets again, by their indices, the
//! waypoints it had after it.
//!
//! Batches up to [`INLINE_MAX_BATCH`] waypoints ([`INLINE_MAX_PLACED_BATCH`]
//! for a plan placed on the Earth) are made on the transport's task as it
//! asks for them ([`Inline`]): no thread hand-off per batch. Larger ones
//! are made by a producer on the blocking pool, while the transport encodes
//! the previous ones.

use std::collections::VecDeque;
use std::time::SystemTime;

use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::Status;
use tracing::Span;

use super::convert;
use super::pb;
use super::service::{BoxStream, ResolvedPlan, outbox};
use crate::domain::plan::PlanSpec;
use crate::error::ServiceError;
use crate::service::AppState;
use crate::service::admission::StreamPermit;
use crate::service::stream::{
    Ending, Gone, Inline, Outlet, PlanSource, Queued, ReadWatch, Sink, drive,
};
use crate::session;
use patrol_core::Waypoint;

/// Default waypoints per streamed batch.
pub const DEFAULT_BATCH: u32 = 1024;
/// Most waypoints per streamed batch.
pub const MAX_BATCH: u32 = 65_536;
/// Default waypoints between two sealed cursors: a cursor on every batch.
pub const DEFAULT_CURSOR_EVERY: u32 = 1;
/// Largest batch of a plan in local metres made on the transport's task.
/// Up to here a thread hand-off per batch costs more than the batch; above
/// it, a producer thread planning while the transport encodes streams
/// faster (`bench/grpc.sh` at 256 and 1,024, `BENCHMARKS.md`).
pub const INLINE_MAX_BATCH: u32 = 512;
/// Largest batch of a plan placed on the Earth made on the transport's
/// task: each waypoint also gets its longitude and latitude.
pub const INLINE_MAX_PLACED_BATCH: u32 = 64;

/// The largest batch of `spec` made on the transport's task.
fn inline_max_batch(spec: &PlanSpec) -> u32 {
    if spec.frame.is_some() {
        INLINE_MAX_PLACED_BATCH
    } else {
        INLINE_MAX_BATCH
    }
}

/// One message of the stream.
type Message = Result<pb::StreamWaypointsResponse, Status>;

/// How the client asked for its batches.
#[derive(Debug, Clone, Copy)]
pub struct Batching {
    /// Waypoints per batch.
    pub batch_size: u32,
    /// Waypoints between two sealed cursors.
    pub cursor_every: u32,
}

impl Batching {
    /// The request's batching, defaults filled in.
    ///
    /// # Errors
    /// A field violation at `/batch_size` or `/cursor_every`.
    pub fn of(req: &pb::StreamWaypointsRequest) -> Result<Self, ServiceError> {
        let batch_size = req.batch_size.unwrap_or(DEFAULT_BATCH);
        if !(1..=MAX_BATCH).contains(&batch_size) {
            return Err(ServiceError::invalid(
                "/batch_size",
                format!("batch_size = {batch_size} is out of range: expected 1 to {MAX_BATCH}"),
            ));
        }
        let cursor_every = req.cursor_every.unwrap_or(DEFAULT_CURSOR_EVERY);
        if cursor_every == 0 {
            return Err(ServiceError::invalid(
                "/cursor_every",
                "cursor_every = 0 is out of range: expected at least 1 waypoint between cursors (1 seals one on every batch)",
            ));
        }
        Ok(Self {
            batch_size,
            cursor_every,
        })
    }
}

/// The stream of `resolved`'s waypoints, holding `permit` (the stream's
/// slot) until it ends, the client goes away or stops reading, or the
/// service closes (the stream then ends with UNAVAILABLE, after a cursor
/// that resumes it).
pub(crate) fn open(
    state: &AppState,
    resolved: ResolvedPlan,
    batching: Batching,
    permit: StreamPermit,
) -> BoxStream<pb::StreamWaypointsResponse> {
    let source = PlanSource::new(&resolved.spec);
    let batch_size = batching.batch_size as usize;
    let held = (permit, state.metrics().open_stream());
    if batching.batch_size <= inline_max_batch(&resolved.spec) {
        let watch = ReadWatch::start(
            held,
            state.config().write_timeout(),
            std::sync::Arc::clone(state.metrics()),
        );
        let sink = WaypointBatches::new(state, resolved, batching, VecDeque::new());
        return Box::pin(Inline::new(
            source,
            sink,
            batch_size,
            state.closing_flag(),
            watch,
        ));
    }
    let (tx, rx) = mpsc::channel(state.config().stream_buffer);
    let out = outbox(state, tx);
    let state = state.clone();
    let span = Span::current();
    tokio::task::spawn_blocking(move || {
        let _entered = span.enter();
        let _held = held;
        let mut source = source;
        let mut sink = WaypointBatches::new(&state, resolved, batching, &out);
        drive(&mut source, &mut sink, batch_size, &state.closing_flag());
    });
    Box::pin(ReceiverStream::new(rx))
}

/// Turns waypoint batches into `StreamWaypointsResponse`s into `out`, with
/// a cursor sealed for the robot at the position after a batch when
/// `cursor_every` waypoints have gone out since the last one, and on the
/// last batch.
struct WaypointBatches<O> {
    state: AppState,
    plan_bytes: Vec<u8>,
    robot_id: String,
    placement: convert::Placement,
    cursor_every: u64,
    /// Waypoints sent since the last cursor.
    uncovered: u64,
    out: O,
}

impl<O: Outlet<Message>> WaypointBatches<O> {
    fn new(state: &AppState, resolved: ResolvedPlan, batching: Batching, out: O) -> Self {
        Self {
            state: state.clone(),
            placement: convert::Placement::of(&resolved.spec),
            plan_bytes: resolved.plan_bytes,
            robot_id: resolved.robot_id,
            cursor_every: u64::from(batching.cursor_every),
            uncovered: 0,
            out,
        }
    }

    /// The cursor continuing after what `source` has produced.
    fn seal(&self, source: &PlanSource) -> Result<String, ServiceError> {
        session::seal_plan_cursor(
            self.state.keys(),
            &self.robot_id,
            &self.plan_bytes,
            source.planner().state(),
            source.remaining(),
            SystemTime::now(),
        )
    }

    /// Sends `batch` with `cursor`; a cursor that cannot be sealed ends the
    /// stream with its error.
    fn send(
        &mut self,
        batch: pb::WaypointBatch,
        cursor: Option<Result<String, ServiceError>>,
    ) -> Result<(), Gone> {
        let cursor = match cursor {
            None => String::new(),
            Some(Ok(cursor)) => {
                self.uncovered = 0;
                cursor
            }
            Some(Err(e)) => {
                let _ = self.out.send(Err(Status::from(e)));
                return Err(Gone::Left);
            }
        };
        self.out.send(Ok(pb::StreamWaypointsResponse {
            batch: Some(batch),
            cursor,
        }))
    }
}

impl<O: Outlet<Message>> Sink<PlanSource> for WaypointBatches<O> {
    fn batch(
        &mut self,
        source: &PlanSource,
        waypoints: &[Waypoint],
        ending: Option<&Ending>,
    ) -> Result<(), Gone> {
        if !waypoints.is_empty() {
            self.uncovered += waypoints.len() as u64;
            let cursor = (self.uncovered >= self.cursor_every || ending.is_some())
                .then(|| self.seal(source));
            self.state.metrics().add_waypoints(waypoints.len() as u64);
            let batch = self.placement.batch(waypoints, || source.following());
            self.send(batch, cursor)?;
        }
        if let Some(Ending::Failed(e)) = ending {
            let _ = self.out.send(Err(e.to_grpc_status()));
        }
        Ok(())
    }

    fn closing(&mut self, source: &PlanSource) {
        if self.uncovered > 0 {
            // The last batch went without a cursor: one with no waypoints
            // carries it, at the index the stream resumes from.
            let batch = pb::WaypointBatch {
                first_index: source.planner().state().next_index,
                ..pb::WaypointBatch::default()
            };
            let cursor = self.seal(source);
            if self.send(batch, Some(cursor)).is_err() {
                return;
            }
        }
        let _ = self.out.send(Err(Status::from(ServiceError::ShuttingDown)));
    }
}

impl Queued for WaypointBatches<VecDeque<Message>> {
    type Message = Message;

    fn take(&mut self) -> Option<Message> {
        self.out.pop_front()
    }

    fn abandoned(&mut self) {
        self.out.push_back(Err(Status::deadline_exceeded(
            "the stream ended: the client took nothing for write_timeout_ms",
        )));
    }
}

//! The baselines of the HTTP benchmark (`bench/http.sh`, `BENCHMARKS.md`),
//! behind the same layers as the `/v1` routes (load shedding, timeout, body
//! limit; the request body is read and ignored):
//!
//! - `POST /bench/precomputed` answers every request with the bytes `POST
//!   /v1/plans` gives for [`PLAN_REQUEST`], computed once when the router is
//!   built: the framework's ceiling.
//! - `POST /bench/naive` answers with the same plan's response, planned once
//!   and serialised by `serde_json` on every request, as a minimal axum
//!   handler returning `Json(response)` would.
//! - `POST /bench/stream` streams the first [`STREAM_BASELINE_WAYPOINTS`]
//!   lines `POST /v1/plans/stream` gives for [`PLAN_REQUEST`] without its
//!   count, in the service's own chunks, formatted once on the first
//!   request: the same bytes through the same stream machinery (permit,
//!   write timeout, chunks made on the transport's task as it asks for
//!   them), without planning or formatting them.
//!
//! The benchmark loads the three routes in the same run, so their ratios are
//! what planning costs over the framework and over the handler a user would
//! write. Mounted only when `bench_routes` is set; not part of the API and
//! not in the OpenAPI document.

use std::collections::VecDeque;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, SystemTime};

use axum::body::Bytes;
use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::post;
use axum::{Extension, Router};

use super::{AppState, Call};
use crate::domain::plan::{Finiteness, PlanSpec};
use crate::error::ServiceError;
use crate::metrics::Metrics;
use crate::render::{self, Format};
use crate::service::stream::{BatchSource, Ending, Gone, Inline, Outbox, Queued, Sink};
use crate::wire::plan::{PlanRequest, PlanResponse};

/// Waypoints of the NDJSON stream's baseline: what `bench/http.sh` reads of
/// each stream (`STREAM_WAYPOINTS`), 64 lines a chunk.
pub const STREAM_BASELINE_WAYPOINTS: usize = 5_000_000;

/// The benchmark's plan: a circle, `fit` vicinity, 1,000 waypoints.
/// `bench/http.sh` posts the same body to `POST /v1/plans` and checks that
/// both routes answer with the same bytes.
pub const PLAN_REQUEST: &str = r#"{"contour":{"type":"circle","center":[0,0],"radius":5,"theta0":0},"samples":40,"vicinity":{"diameter":1.6,"adaptation":"fit","orientation":"fixed"},"chaos":{"a":1.4,"b":0.3,"seed":{"x":0.1,"y":0.1}},"count":1000}"#;

/// What the baselines answer with, planned once.
#[derive(Debug, Clone)]
pub struct Baselines {
    /// The response body `POST /v1/plans` gives for [`PLAN_REQUEST`].
    body: Bytes,
    /// The same response as its wire type, for `serde_json`.
    response: Arc<PlanResponse>,
}

impl Baselines {
    /// Plans [`PLAN_REQUEST`] once.
    ///
    /// # Errors
    /// None in practice: the request is valid.
    pub fn plan(state: &AppState) -> Result<Self, ServiceError> {
        let body: serde_json::Value = serde_json::from_str(PLAN_REQUEST)
            .map_err(|e| ServiceError::Internal(format!("the benchmark's plan request: {e}")))?;
        let (spec, out) = crate::service::plans::compute(
            body,
            state.limits(),
            Some(state.keys()),
            SystemTime::now(),
        )?;
        Ok(Self {
            body: Bytes::from(render::plan::render(Format::Json, &spec, &out)?.body),
            response: Arc::new(render::plan::response(&spec, &out)),
        })
    }
}

/// The chunks of `POST /v1/plans/stream` for [`PLAN_REQUEST`] without its
/// count, up to [`STREAM_BASELINE_WAYPOINTS`] lines, made by the stream's
/// own producer once.
fn stream_chunks(state: &AppState) -> Result<Arc<Vec<Bytes>>, ServiceError> {
    static CHUNKS: OnceLock<Arc<Vec<Bytes>>> = OnceLock::new();
    if let Some(chunks) = CHUNKS.get() {
        return Ok(Arc::clone(chunks));
    }
    let mut request: PlanRequest = serde_json::from_str(PLAN_REQUEST)
        .map_err(|e| ServiceError::Internal(format!("the benchmark's plan request: {e}")))?;
    request.count = None;
    let spec = PlanSpec::parse(&request, state.limits(), Finiteness::MayBeEndless)?;
    let metrics = Arc::new(Metrics::default());
    let (tx, mut rx) = tokio::sync::mpsc::channel(64);
    let out = Outbox::new(tx, Duration::from_secs(60), Arc::clone(&metrics));
    let chunks = std::thread::scope(|scope| {
        scope.spawn(|| {
            super::stream::produce(
                &spec,
                Format::Ndjson,
                &out,
                &AtomicBool::new(false),
                &metrics,
            )
        });
        let (mut chunks, mut lines) = (Vec::new(), 0);
        while lines < STREAM_BASELINE_WAYPOINTS {
            let Some(chunk) = rx.blocking_recv() else {
                break;
            };
            lines += chunk.iter().filter(|&&b| b == b'\n').count();
            chunks.push(chunk);
        }
        // The producer stops at its next send.
        drop(rx);
        chunks
    });
    Ok(Arc::clone(CHUNKS.get_or_init(|| Arc::new(chunks))))
}

/// `POST /bench/stream`: the stream's chunks, sent as the stream sends its
/// own: one a turn of the same engine, on the transport's task.
async fn stream_baseline(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    _request: Bytes,
) -> Result<axum::response::Response, ServiceError> {
    let formatting = state.clone();
    let chunks = tokio::task::spawn_blocking(move || stream_chunks(&formatting))
        .await
        .map_err(|e| ServiceError::Internal(format!("the stream baseline: {e}")))??;
    super::ndjson_inline(&state, &call, Format::Ndjson, |closing, watch| {
        Inline::new(
            PreFormatted { chunks, next: 0 },
            Queue(VecDeque::new()),
            1,
            closing,
            watch,
        )
    })
}

/// The baseline's chunks, one after the other.
struct PreFormatted {
    chunks: Arc<Vec<Bytes>>,
    next: usize,
}

impl BatchSource for PreFormatted {
    type Item = Bytes;

    fn fill(&mut self, batch: &mut Vec<Bytes>, max: usize) -> Option<Ending> {
        let end = (self.next + max).min(self.chunks.len());
        batch.extend_from_slice(&self.chunks[self.next..end]);
        self.next = end;
        (end == self.chunks.len()).then_some(Ending::Finished)
    }
}

/// The chunks queued for the transport as they are.
struct Queue(VecDeque<Bytes>);

impl Sink<PreFormatted> for Queue {
    fn batch(&mut self, _: &PreFormatted, items: &[Bytes], _: Option<&Ending>) -> Result<(), Gone> {
        self.0.extend(items.iter().cloned());
        Ok(())
    }

    fn closing(&mut self, _: &PreFormatted) {}
}

impl Queued for Queue {
    type Message = Bytes;

    fn take(&mut self) -> Option<Bytes> {
        self.0.pop_front()
    }
}

/// The benchmark's routes.
pub fn routes(baselines: Baselines) -> Router<AppState> {
    let Baselines { body, response } = baselines;
    Router::new()
        .route(
            "/bench/precomputed",
            post(move |_request: Bytes| {
                let body = body.clone();
                async move {
                    ([(header::CONTENT_TYPE, Format::Json.content_type())], body).into_response()
                }
            }),
        )
        .route(
            "/bench/naive",
            post(move |_request: Bytes| {
                let response = Arc::clone(&response);
                async move { axum::Json(&*response).into_response() }
            }),
        )
        .route("/bench/stream", post(stream_baseline))
}

//! The HTTP transport: one file per resource, the router, and the layers
//! every request passes through.
//!
//! Outermost first: request id (from `x-request-id`, generated when
//! missing or unfit for logs), a tracing span per request, the id echoed on the response,
//! metrics, a panic guard (500 problem details); then, on `/v1` routes only,
//! the body (read whole, within `body_limit` and `body_timeout_ms`, before
//! anything is admitted: a client that sends its body slowly holds no
//! concurrency slot), load shedding and the request timeout. The
//! operational routes (`/healthz`, `/readyz`, `/metrics`, `/openapi.json`)
//! are never shed, so probes answer under overload.

pub mod bench;
pub mod bifurcation;
pub mod console;
mod export_examples;
pub mod extract;
pub mod fleet;
pub mod fleet_detection;
pub mod fleet_simulations;
pub mod health;
pub mod lyapunov;
pub mod metrics;
pub mod openapi;
pub mod plans;
pub mod predictability;
pub mod simulation_stream;
pub mod simulations;
pub mod stream;
pub mod surveillance;
pub mod vicinity;

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::{ConnectInfo, DefaultBodyLimit, MatchedPath, Request, State};
use axum::http::{HeaderName, Method, Uri};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use tokio_stream::StreamExt as _;
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use tracing::{Level, Span};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::error::ServiceError;
use crate::metrics::Metrics;
use crate::service::stream::{Outbox, ReadWatch};
use crate::service::{AppState, Call, Settings};

/// The request-id header.
pub const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// The `/v1` resources. Each is one file with its handler and its OpenAPI
/// annotation (wire types in `wire/`, specs in `domain/`, renderings in
/// `render/`).
fn v1_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(plans::create))
        .routes(routes!(stream::create))
        .routes(routes!(fleet::create))
        .routes(routes!(fleet::stream))
        .routes(routes!(fleet_simulations::create))
        .routes(routes!(fleet_simulations::stream))
        .routes(routes!(fleet_detection::create))
        .routes(routes!(simulations::create))
        .routes(routes!(simulation_stream::create))
        .routes(routes!(lyapunov::create))
        .routes(routes!(bifurcation::create))
        .routes(routes!(vicinity::create))
        .routes(routes!(surveillance::create))
        .routes(routes!(predictability::create))
}

fn ops_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(health::healthz))
        .routes(routes!(health::readyz))
        .routes(routes!(metrics::get))
        .routes(routes!(openapi::get))
}

/// The OpenAPI document of every route, generated from the handlers and the
/// wire types.
pub fn openapi_document() -> utoipa::openapi::OpenApi {
    let (_, doc) = split();
    doc
}

fn split() -> (
    (Router<AppState>, Router<AppState>),
    utoipa::openapi::OpenApi,
) {
    let (v1, v1_doc) = v1_routes().split_for_parts();
    let (ops, ops_doc) = ops_routes().split_for_parts();
    let mut doc = openapi::base();
    doc.merge(v1_doc);
    doc.merge(ops_doc);
    ((v1, ops), export_examples::with_exports(doc))
}

/// The service as a router, and its shared state.
pub fn app(settings: Settings) -> (Router, AppState) {
    let ((v1, ops), doc) = split();
    // The document is generated from static types: serialising it cannot fail.
    let doc_json = doc.to_pretty_json().unwrap_or_else(|e| {
        tracing::error!(error = %e, "serialising the OpenAPI document");
        String::from("{}")
    });
    let state = AppState::new(settings, doc_json);
    let config = state.config().clone();

    // The benchmark's baseline, behind the same layers as `/v1`; never in
    // the OpenAPI document.
    let v1 = match config.bench_routes.then(|| bench::Baselines::plan(&state)) {
        Some(Ok(baselines)) => v1.merge(bench::routes(baselines)),
        Some(Err(e)) => {
            tracing::error!(error = %e, "bench_routes: cannot plan the baselines; /bench routes are not served");
            v1
        }
        None => v1,
    };
    let v1 = v1
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(config.body_limit))
        .layer(middleware::from_fn_with_state(state.clone(), guard));
    let ops = ops.method_not_allowed_fallback(method_not_allowed);
    let console = if config.console {
        console::routes().method_not_allowed_fallback(method_not_allowed)
    } else {
        Router::new()
    };

    let router = Router::new()
        .merge(v1)
        .merge(ops)
        .merge(console)
        .fallback(not_found)
        .layer(middleware::from_fn_with_state(state.clone(), authenticate))
        .layer(CatchPanicLayer::custom(|_panic| {
            ServiceError::Internal("a handler panicked".into()).into_response()
        }))
        .layer(middleware::from_fn_with_state(
            state.clone(),
            record_metrics,
        ))
        .layer(
            ServiceBuilder::new()
                .layer(SetRequestIdLayer::new(REQUEST_ID, MakeRequestUuid))
                .layer(
                    TraceLayer::new_for_http()
                        .make_span_with(|req: &Request| {
                            let id = req
                                .headers()
                                .get(&REQUEST_ID)
                                .and_then(|v| v.to_str().ok())
                                .unwrap_or("");
                            tracing::info_span!(
                                "request",
                                method = %req.method(),
                                path = %req.uri().path(),
                                request_id = %id,
                            )
                        })
                        .on_response(DefaultOnResponse::new().level(Level::INFO)),
                )
                .layer(PropagateRequestIdLayer::new(REQUEST_ID)),
        )
        .layer(middleware::map_request(sanitize_request_id))
        .with_state(state.clone());
    (router, state)
}

/// Admission for the `/v1` routes: first the whole body (see
/// [`read_body`]), then a request permit (or 503 at once: load shedding),
/// and the request's deadline. The admitted [`Call`] goes to the handler as
/// a request extension, with the client's address; when the deadline
/// passes first, the handler's future is dropped, which stops its work (see
/// [`crate::service::exec`]).
async fn guard(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let mut req = match read_body(&state, req).await {
        Ok(req) => req,
        Err(e) => return e.into_response(),
    };
    let client = req
        .extensions()
        .get::<ConnectInfo<SocketAddr>>()
        .map(|ConnectInfo(peer)| peer.ip());
    let call = match state.admit(None) {
        Ok(call) => call.from_client(client),
        Err(e) => return e.into_response(),
    };
    let remaining = call.remaining();
    let budget = call.budget();
    req.extensions_mut().insert(call);
    match tokio::time::timeout(remaining, next.run(req)).await {
        Ok(response) => response,
        Err(_) => ServiceError::Timeout { after: budget }.into_response(),
    }
}

/// The request with its body read whole, so that the concurrency slot is
/// taken only once the body is in: 408 when it is not all in within
/// `body_timeout_ms` (counted in the metrics), 413 beyond `body_limit`
/// (announced or sent), 400 when it breaks off.
async fn read_body(state: &AppState, req: Request) -> Result<Request, ServiceError> {
    let config = state.config();
    let limit = config.body_limit;
    let (parts, body) = req.into_parts();
    let announced = parts
        .headers
        .get(axum::http::header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if announced.is_some_and(|n| n > limit as u64) {
        return Err(ServiceError::TooLarge { limit });
    }
    let collect = async {
        // Memory follows what has arrived, not what was announced.
        let mut data = body.into_data_stream();
        let mut chunks: Vec<Bytes> = Vec::new();
        let mut len = 0;
        while let Some(chunk) = data.next().await {
            let chunk = chunk.map_err(|e| ServiceError::Malformed {
                detail: format!("the request body could not be read: {e}"),
                pointer: None,
            })?;
            len += chunk.len();
            if len > limit {
                return Err(ServiceError::TooLarge { limit });
            }
            chunks.push(chunk);
        }
        Ok(match chunks.len() {
            0 => Bytes::new(),
            1 => chunks.swap_remove(0),
            _ => Bytes::from(chunks.concat()),
        })
    };
    let reading = state.metrics().begin_body();
    let read = tokio::time::timeout(config.body_timeout(), collect).await;
    drop(reading);
    match read {
        Ok(bytes) => Ok(Request::from_parts(parts, Body::from(bytes?))),
        Err(_) => {
            state.metrics().add_body_timeout();
            tracing::info!(
                body_timeout_ms = config.body_timeout_ms,
                announced_bytes = announced,
                "request refused: its body was not in within body_timeout_ms"
            );
            Err(ServiceError::BodyTimeout {
                after: config.body_timeout(),
            })
        }
    }
}

/// Longest client request id kept; longer ones are replaced.
const MAX_REQUEST_ID: usize = 128;

/// Drops a client's request id that is too long or has characters beyond
/// `[A-Za-z0-9._:/-]`, so that a generated one replaces it: ids end up in
/// logs and response headers.
async fn sanitize_request_id(mut req: Request) -> Request {
    let acceptable = req.headers().get(&REQUEST_ID).is_none_or(|v| {
        v.len() <= MAX_REQUEST_ID
            && !v.is_empty()
            && v.as_bytes()
                .iter()
                .all(|b| b.is_ascii_alphanumeric() || b"._:/-".contains(b))
    });
    if !acceptable {
        req.headers_mut().remove(&REQUEST_ID);
    }
    req
}

/// Refuses requests without a valid API key (when keys are configured), and
/// requests on TLS connections without a client certificate (when client
/// certificates are optional), except the operational routes when
/// `auth_exempt_health` is set; the console's page needs no API key.
async fn authenticate(
    State(state): State<AppState>,
    req: Request,
    next: Next,
) -> Result<Response, ServiceError> {
    let path = req.uri().path();
    let exempt = state.config().auth_exempt_health && crate::auth::EXEMPT_PATHS.contains(&path);
    // The console's page holds no secret, and a browser cannot send an API
    // key when it navigates; its calls to `/v1` carry the key.
    let page = state.config().console && console::serves(path);
    if !exempt
        && crate::tls::certificate_checked_per_request(state.config())
        && req
            .extensions()
            .get::<crate::tls::ClientCertified>()
            .is_none()
    {
        return Err(ServiceError::ClientCertificateRequired);
    }
    if let Some(keys) = state.api_keys() {
        let presented = req
            .headers()
            .get(axum::http::header::AUTHORIZATION)
            .map(|v| v.as_bytes());
        if !exempt && !page && !keys.accepts_authorization(presented) {
            return Err(ServiceError::Unauthenticated);
        }
    }
    Ok(next.run(req).await)
}

async fn record_metrics(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let started = Instant::now();
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", |p| p.as_str())
        .to_owned();
    let method = req.method().clone();
    let response = next.run(req).await;
    state.metrics().record_request(
        &route,
        method.as_str(),
        response.status().as_u16(),
        started.elapsed(),
    );
    response
}

async fn not_found(uri: Uri) -> ServiceError {
    ServiceError::NotFound {
        path: uri.path().chars().take(200).collect(),
    }
}

async fn method_not_allowed(method: Method) -> ServiceError {
    ServiceError::MethodNotAllowed {
        method: method.to_string(),
    }
}

/// An NDJSON response for `call` fed by `produce` on the blocking pool,
/// inside the request's span, through a channel of `stream_buffer` chunks
/// that the client must take from within `write_timeout_ms`; the stream
/// counts as open until `produce` returns.
pub(crate) fn ndjson_stream(
    state: &AppState,
    call: &Call,
    format: crate::render::Format,
    produce: impl FnOnce(&Outbox<Bytes>, &AtomicBool, &Metrics) + Send + 'static,
) -> Result<Response, ServiceError> {
    let permit = state.admit_stream(call)?;
    let (tx, rx) = tokio::sync::mpsc::channel(state.config().stream_buffer);
    let metrics = Arc::clone(state.metrics());
    let out = Outbox::new(tx, state.config().write_timeout(), Arc::clone(&metrics));
    let closing = state.closing_flag();
    let span = Span::current();
    let open = metrics.open_stream();
    tokio::task::spawn_blocking(move || {
        let _permit = permit;
        let _open = open;
        span.in_scope(|| produce(&out, &closing, &metrics));
    });
    Ok(ndjson_response(
        format,
        tokio_stream::wrappers::ReceiverStream::new(rx),
    ))
}

/// An NDJSON response whose chunks are made on the transport's task: the
/// stream `make` builds from the service's closing flag and a [`ReadWatch`]
/// holding the stream's permit and gauge (freed once the client has taken
/// nothing for the write timeout).
///
/// # Errors
/// The stream admission's refusals.
pub(crate) fn ndjson_inline<S>(
    state: &AppState,
    call: &Call,
    format: crate::render::Format,
    make: impl FnOnce(Arc<AtomicBool>, ReadWatch) -> S,
) -> Result<Response, ServiceError>
where
    S: tokio_stream::Stream<Item = Bytes> + Send + 'static,
{
    let permit = state.admit_stream(call)?;
    let metrics = Arc::clone(state.metrics());
    let held = (permit, metrics.open_stream());
    let watch = ReadWatch::start(held, state.config().write_timeout(), metrics);
    Ok(ndjson_response(format, make(state.closing_flag(), watch)))
}

/// A streamed response of `format`'s chunks, never cached.
fn ndjson_response(
    format: crate::render::Format,
    chunks: impl tokio_stream::Stream<Item = Bytes> + Send + 'static,
) -> Response {
    let body = Body::from_stream(chunks.map(Ok::<_, std::convert::Infallible>));
    (
        [
            (axum::http::header::CONTENT_TYPE, format.content_type()),
            (axum::http::header::CACHE_CONTROL, "no-store"),
        ],
        body,
    )
        .into_response()
}

/// A rendered result as a response.
pub(crate) fn respond(rendered: crate::render::Rendered) -> Response {
    (
        [(
            axum::http::header::CONTENT_TYPE,
            rendered.format.content_type(),
        )],
        rendered.body,
    )
        .into_response()
}

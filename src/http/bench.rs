//! `POST /bench/precomputed`: the baseline of the HTTP benchmark
//! (`bench/http.sh`, `BENCHMARKS.md`).
//!
//! It answers every request with the bytes `POST /v1/plans` gives for
//! [`PLAN_REQUEST`], computed once when the router is built, through the same
//! layers as the `/v1` routes (load shedding, timeout, body limit; the request
//! body is read and ignored). The benchmark loads both routes in the same run,
//! so their ratio is what planning costs over the framework. Mounted only when
//! `bench_routes` is set; it is not part of the API and not in the OpenAPI
//! document.

use std::time::SystemTime;

use axum::Router;
use axum::body::Bytes;
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::post;

use super::AppState;
use super::plans;
use crate::error::ServiceError;
use crate::render::{self, Format};

/// The benchmark's plan: a circle, `fit` vicinity, 1,000 waypoints.
/// `bench/http.sh` posts the same body to `POST /v1/plans` and checks that
/// both routes answer with the same bytes.
pub const PLAN_REQUEST: &str = r#"{"contour":{"type":"circle","center":[0,0],"radius":5,"theta0":0},"samples":40,"vicinity":{"diameter":1.6,"adaptation":"fit","orientation":"fixed"},"chaos":{"a":1.4,"b":0.3,"seed":{"x":0.1,"y":0.1}},"count":1000}"#;

/// The response body `POST /v1/plans` gives for [`PLAN_REQUEST`] (JSON).
///
/// # Errors
/// None in practice: the request is valid.
pub fn precomputed_body(state: &AppState) -> Result<Bytes, ServiceError> {
    let body: serde_json::Value = serde_json::from_str(PLAN_REQUEST)
        .map_err(|e| ServiceError::Internal(format!("the benchmark's plan request: {e}")))?;
    let (spec, out) = plans::compute(body, state.limits(), Some(state.keys()), SystemTime::now())?;
    Ok(Bytes::from(
        render::plan::render(Format::Json, &spec, &out)?.body,
    ))
}

/// The benchmark's routes, answering with `body`.
pub fn routes(body: Bytes) -> Router<AppState> {
    Router::new().route(
        "/bench/precomputed",
        post(move |_request: Bytes| {
            let body = body.clone();
            async move { ([(header::CONTENT_TYPE, Format::Json.content_type())], body).into_response() }
        }),
    )
}

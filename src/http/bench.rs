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
//!
//! The benchmark loads the three routes in the same run, so their ratios are
//! what planning costs over the framework and over the handler a user would
//! write. Mounted only when `bench_routes` is set; not part of the API and
//! not in the OpenAPI document.

use std::sync::Arc;
use std::time::SystemTime;

use axum::Router;
use axum::body::Bytes;
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::post;

use super::AppState;
use crate::error::ServiceError;
use crate::render::{self, Format};
use crate::wire::plan::PlanResponse;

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
}

//! `GET /openapi.json`: the OpenAPI document, generated from the handlers'
//! annotations and the wire types.

use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;
use utoipa::OpenApi;

use super::AppState;
use crate::error::{FieldError, Problem};

#[derive(OpenApi)]
#[openapi(
    info(
        title = "patrol",
        description = "Chaotic boundary-patrol path planning (Curiac & Volosencu 2014): a Hénon map slid along a closed contour gives waypoints that are deterministic for allies who know the seed, stay within a vicinity of the boundary, and keep the map's positive Lyapunov exponent.\n\nErrors are problem details (RFC 9457) with `errors[].pointer`, a JSON pointer to each invalid member of the request.",
        license(name = "Apache-2.0", identifier = "Apache-2.0")
    ),
    components(schemas(Problem, FieldError)),
    tags(
        (name = "plans", description = "Waypoint plans and streams"),
        (name = "simulations", description = "The robot following a plan: trajectories and lap metrics"),
        (name = "analysis", description = "Lyapunov exponents, bifurcation diagrams, vicinity sweeps and boundary surveillance"),
        (name = "operations", description = "Probes, metrics and this document"),
    )
)]
struct ApiDoc;

/// The document's fixed parts: info, tags, shared schemas.
pub(crate) fn base() -> utoipa::openapi::OpenApi {
    ApiDoc::openapi()
}

/// This document.
#[utoipa::path(
    get,
    path = "/openapi.json",
    tag = "operations",
    responses((status = 200, description = "OpenAPI 3.1 document", body = Object, content_type = "application/json"))
)]
pub async fn get(State(state): State<AppState>) -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "application/json")],
        state.openapi().to_owned(),
    )
}

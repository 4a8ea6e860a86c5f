//! `GET /openapi.json`: the OpenAPI document, generated from the handlers'
//! annotations and the wire types.

use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;
use utoipa::OpenApi;

use super::AppState;
use crate::config::Config;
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
        (name = "fleets", description = "Several robots on one boundary, each on its own derived orbit"),
        (name = "simulations", description = "The robot following a plan: trajectories and lap metrics"),
        (name = "analysis", description = "Lyapunov exponents, bifurcation diagrams, vicinity sweeps and boundary surveillance"),
        (name = "operations", description = "Probes, metrics and this document"),
    )
)]
struct ApiDoc;

/// The document's fixed parts: info, tags, shared schemas, and the request
/// schemas as [`crate::wire::schema`] states them (which take the place of
/// the derived ones when the routes' documents are merged in).
pub(crate) fn base() -> utoipa::openapi::OpenApi {
    let mut doc = ApiDoc::openapi();
    let components = doc.components.get_or_insert_with(Default::default);
    components
        .schemas
        .extend(crate::wire::schema::request_schemas());
    doc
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
        for_config(state.openapi(), state.config()),
    )
}

/// `doc` (built for the default limits) with its request schemas stated for
/// the limits `config` sets, so that the ranges it serves are this
/// service's.
fn for_config(doc: &str, config: &Config) -> String {
    let schemas = crate::wire::schema::request_schemas_for(config);
    if schemas == crate::wire::schema::request_schemas() {
        return doc.to_owned();
    }
    let Ok(mut value) = serde_json::from_str::<serde_json::Value>(doc) else {
        return doc.to_owned();
    };
    for (name, schema) in schemas {
        if let Ok(schema) = serde_json::to_value(schema) {
            value["components"]["schemas"][name] = schema;
        }
    }
    serde_json::to_string_pretty(&value).unwrap_or_else(|_| doc.to_owned())
}

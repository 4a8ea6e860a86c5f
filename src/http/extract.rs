//! Extractors whose rejections are [`ServiceError`]s, so every bad request
//! gets problem details naming the field.

use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use axum::http::{StatusCode, header};
use serde::de::DeserializeOwned;

use super::AppState;
use crate::error::ServiceError;
use crate::render::{self, Format};

/// A JSON request body, deserialised with the path of the first error kept:
/// syntax errors are 400, type and value errors 422, both with the JSON
/// pointer of the member at fault; a body without a JSON content type is
/// 415, one over the limit 413.
#[derive(Debug, Clone)]
pub struct ApiJson<T>(pub T);

impl<T: DeserializeOwned> FromRequest<AppState> for ApiJson<T> {
    type Rejection = ServiceError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, ServiceError> {
        let content_type = req
            .headers()
            .get(header::CONTENT_TYPE)
            .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned());
        if !content_type.as_deref().is_some_and(is_json) {
            return Err(ServiceError::UnsupportedEncoding {
                got: content_type,
                expected: "application/json",
            });
        }
        let bytes = Bytes::from_request(req, state).await.map_err(|rejection| {
            if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ServiceError::TooLarge {
                    limit: state.config().body_limit,
                }
            } else {
                ServiceError::Malformed {
                    detail: rejection.body_text(),
                    pointer: None,
                }
            }
        })?;
        crate::wire::json::parse_json(&bytes).map(ApiJson)
    }
}

/// Whether a `Content-Type` is JSON: `application/json` or
/// `application/*+json`, any parameters allowed.
fn is_json(content_type: &str) -> bool {
    let media = content_type
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    media == "application/json" || (media.starts_with("application/") && media.ends_with("+json"))
}

/// The representation the client asked for in `Accept`, among a resource's
/// offers; 406 when none is acceptable.
#[derive(Debug, Clone, Copy)]
pub struct Accept<const OFFER: u8>(pub Format);

/// Offers for [`Accept`].
pub mod offers {
    /// Plans: JSON, GeoJSON, CSV, SVG and the robot-stack exports.
    pub const PLAN: u8 = 0;
    /// Analyses: JSON, CSV, SVG.
    pub const ANALYSIS: u8 = 1;
    /// Streams: NDJSON.
    pub const STREAM: u8 = 2;
    /// Simulations: JSON, GeoJSON, CSV, SVG, MCAP.
    pub const SIMULATION: u8 = 3;
    /// Streams of plans: NDJSON, or VDA 5050 order updates.
    pub const PLAN_STREAM: u8 = 4;
    /// Fleet plans: JSON, GeoJSON and one robot's robot-stack exports.
    pub const FLEET: u8 = 5;
    /// Fleet analyses: JSON, SVG.
    pub const FLEET_ANALYSIS: u8 = 6;
    /// Fleet simulations: JSON, SVG, GeoJSON.
    pub const FLEET_SIMULATION: u8 = 7;
}

impl<S: Send + Sync, const OFFER: u8> FromRequestParts<S> for Accept<OFFER> {
    type Rejection = ServiceError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, ServiceError> {
        let offered = match OFFER {
            offers::PLAN => render::PLAN_FORMATS,
            offers::ANALYSIS => render::ANALYSIS_FORMATS,
            offers::SIMULATION => render::SIMULATION_FORMATS,
            offers::PLAN_STREAM => render::PLAN_STREAM_FORMATS,
            offers::FLEET => render::FLEET_FORMATS,
            offers::FLEET_ANALYSIS => render::FLEET_ANALYSIS_FORMATS,
            offers::FLEET_SIMULATION => render::FLEET_SIMULATION_FORMATS,
            _ => render::STREAM_FORMATS,
        };
        let accept: Option<String> = {
            let values: Vec<&str> = parts
                .headers
                .get_all(header::ACCEPT)
                .iter()
                .filter_map(|v| v.to_str().ok())
                .collect();
            (!values.is_empty()).then(|| values.join(","))
        };
        render::negotiate(accept.as_deref(), offered).map(Accept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_media_types() {
        assert!(is_json("application/json"));
        assert!(is_json("application/json; charset=utf-8"));
        assert!(is_json("Application/JSON"));
        assert!(is_json("application/merge-patch+json"));
        assert!(!is_json("text/plain"));
        assert!(!is_json("application/x-www-form-urlencoded"));
    }
}

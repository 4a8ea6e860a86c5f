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
        parse_json(&bytes).map(ApiJson)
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

/// Parses a JSON document into `T`, mapping failures to problem details with
/// the JSON pointer of the member at fault. Shared with the command line.
///
/// # Errors
/// [`ServiceError::Malformed`] for bytes that are not JSON,
/// [`ServiceError::Invalid`] for JSON that is not a valid `T`.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ServiceError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(&mut de).map_err(path_error)?;
    de.end().map_err(|e| ServiceError::Malformed {
        detail: e.to_string(),
        pointer: None,
    })?;
    Ok(value)
}

fn path_error(err: serde_path_to_error::Error<serde_json::Error>) -> ServiceError {
    use serde_path_to_error::Segment;
    let mut pointer = String::new();
    for segment in err.path().iter() {
        match segment {
            Segment::Seq { index } => {
                pointer.push('/');
                pointer.push_str(&index.to_string());
            }
            Segment::Map { key } => {
                pointer.push('/');
                pointer.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    let inner = err.into_inner();
    let message = inner.to_string();
    // "missing field `radius`" and "unknown field `foo`, expected …" are
    // about a member of the object the path ends at: point at the member.
    for prefix in ["missing field `", "unknown field `"] {
        if let Some(rest) = message.strip_prefix(prefix) {
            if let Some(name) = rest.split('`').next() {
                if !pointer.ends_with(&format!("/{name}")) {
                    pointer.push('/');
                    pointer.push_str(&name.replace('~', "~0").replace('/', "~1"));
                }
            }
        }
    }
    use serde_json::error::Category;
    match inner.classify() {
        Category::Data => ServiceError::invalid(pointer, message),
        // Well-formed JSON whose number binary64 cannot hold is a value
        // problem, not a syntax one.
        Category::Syntax if message.starts_with("number out of range") => {
            ServiceError::invalid(pointer, message)
        }
        Category::Syntax | Category::Eof | Category::Io => ServiceError::Malformed {
            detail: message,
            pointer: Some(pointer),
        },
    }
}

/// The representation the client asked for in `Accept`, among a resource's
/// offers; 406 when none is acceptable.
#[derive(Debug, Clone, Copy)]
pub struct Accept<const OFFER: u8>(pub Format);

/// Offers for [`Accept`].
pub mod offers {
    /// Plans: JSON, GeoJSON, CSV, SVG.
    pub const PLAN: u8 = 0;
    /// Analyses: JSON, CSV, SVG.
    pub const ANALYSIS: u8 = 1;
    /// Streams: NDJSON.
    pub const STREAM: u8 = 2;
}

impl<S: Send + Sync, const OFFER: u8> FromRequestParts<S> for Accept<OFFER> {
    type Rejection = ServiceError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, ServiceError> {
        let offered = match OFFER {
            offers::PLAN => render::PLAN_FORMATS,
            offers::ANALYSIS => render::ANALYSIS_FORMATS,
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
    use crate::wire::plan::PlanRequest;

    fn pointer_of(body: &str) -> (u16, Option<String>) {
        match parse_json::<PlanRequest>(body.as_bytes()) {
            Ok(_) => (200, None),
            Err(e) => {
                let p = e.problem();
                (p.status, p.errors.first().map(|f| f.pointer.clone()))
            }
        }
    }

    #[test]
    fn errors_point_at_the_member() {
        let ok = r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":4}"#;
        assert_eq!(pointer_of(ok), (200, None));
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":"5"},"samples":40}"#),
            (422, Some("/contour/radius".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle"},"samples":40}"#),
            (422, Some("/contour/radius".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"polygon","vertices":[[0,0],[1]]},"samples":40}"#),
            (422, Some("/contour/vertices/1".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5},"sample":40}"#),
            (422, Some("/sample".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5,"vertices":[]},"samples":40}"#),
            (422, Some("/contour/vertices".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":1e999}"#),
            (422, Some("/count".into()))
        );
        assert_eq!(
            pointer_of(
                r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":99999999999999999999}"#
            ),
            (422, Some("/count".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5},"chaos":{"seed":{"x":1}}}"#),
            (422, Some("/chaos/seed/y".into()))
        );
        assert_eq!(
            pointer_of(r#"{"contour":{"type":"circle","radius":5}"#).0,
            400
        );
        assert_eq!(
            pointer_of(r#"{"contour": nope}"#),
            (400, Some("/contour".into()))
        );
        assert_eq!(pointer_of(&format!("{ok} x")).0, 400);
        assert_eq!(pointer_of(r#"[]"#).0, 422);
    }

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

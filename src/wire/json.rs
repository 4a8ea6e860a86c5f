//! Reading JSON documents into wire types, with every failure as problem
//! details naming the member at fault by its JSON pointer (RFC 6901).

use serde::de::DeserializeOwned;

use crate::error::ServiceError;

/// Parses a JSON document into `T`, mapping failures to problem details with
/// the JSON pointer of the member at fault. The one JSON reader of HTTP
/// bodies, cursors' plans and the command line's files.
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

/// [`parse_json`] of a document already parsed into a [`serde_json::Value`]
/// (a body inspected before its type is known).
///
/// # Errors
/// As [`parse_json`].
pub fn parse_json_value<T: DeserializeOwned>(value: serde_json::Value) -> Result<T, ServiceError> {
    let bytes = serde_json::to_vec(&value)
        .map_err(|e| ServiceError::Internal(format!("re-encoding a JSON body: {e}")))?;
    parse_json(&bytes)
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
}

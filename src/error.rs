//! The service's one error type, and its mapping to HTTP problem details
//! (RFC 9457).
//!
//! The variants say what went wrong in terms of the service, not of a
//! transport, so the gRPC mapping (to `tonic::Status`) can be added next to
//! [`ServiceError::status`] as one more exhaustive `match`.

use std::time::Duration;

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::cursor::CursorError;

/// Media type of problem details.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// How long a client asked to retry waits: `Retry-After: 1` on HTTP, a
/// `google.rpc.RetryInfo` of one second on gRPC.
pub const RETRY_AFTER: Duration = Duration::from_secs(1);

/// One invalid input: where it is in the request and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct FieldError {
    /// JSON pointer (RFC 6901) to the offending member, e.g.
    /// `/contour/vertices/3/1`; the empty string is the whole body.
    #[schema(example = "/contour/radius")]
    pub pointer: String,
    /// What is wrong with it.
    #[schema(
        example = "radius = 0 is not allowed: expected a positive number of metres up to 1e7"
    )]
    pub detail: String,
}

impl FieldError {
    /// A field error.
    pub fn new(pointer: impl Into<String>, detail: impl Into<String>) -> Self {
        Self {
            pointer: pointer.into(),
            detail: detail.into(),
        }
    }
}

/// Everything a request can fail with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServiceError {
    /// The body is not well-formed (not JSON, truncated, not UTF-8).
    #[error("malformed request body: {detail}")]
    Malformed {
        /// What the parser said.
        detail: String,
        /// Where it stopped, when known.
        pointer: Option<String>,
    },
    /// The body is well-formed but describes no valid request: wrong types,
    /// missing or unknown fields, values out of range, a seed outside Ω …
    #[error("invalid request: {}", summary(.0))]
    Invalid(Vec<FieldError>),
    /// The body is larger than the configured limit.
    #[error("request body exceeds the limit of {limit} bytes")]
    TooLarge {
        /// The limit, in bytes.
        limit: usize,
    },
    /// The body is declared in an encoding the service does not read.
    #[error("unsupported body media type {}: send {expected}", .got.as_deref().map_or("(none given)".to_owned(), |g| format!("`{g}`")))]
    UnsupportedEncoding {
        /// What the request declared, if anything.
        got: Option<String>,
        /// What is accepted.
        expected: &'static str,
    },
    /// None of the representations the client accepts is available.
    #[error("none of the accepted formats ({accepted}) is available: offered are {}", .offered.join(", "))]
    UnsupportedFormat {
        /// What the client accepts.
        accepted: String,
        /// What the resource offers.
        offered: &'static [&'static str],
    },
    /// A geographic representation of a plan in local metres that has no
    /// `origin` to place it on the Earth.
    #[error(
        "{format} is in longitude and latitude, and this plan is in local metres: give the \
         request an `origin` ([lon, lat] of its local frame's (0, 0)), or a contour in WGS 84"
    )]
    NeedsOrigin {
        /// The representation asked for.
        format: &'static str,
    },
    /// No such resource.
    #[error("no resource at {path}")]
    NotFound {
        /// The path asked for.
        path: String,
    },
    /// The resource exists but does not support the operation.
    #[error("{method} is not supported here")]
    MethodNotAllowed {
        /// The method used.
        method: String,
    },
    /// The service is at capacity; try again shortly.
    #[error("the service is at capacity ({limit} {what} at once); retry shortly")]
    Overloaded {
        /// What is limited ("requests", "streams").
        what: &'static str,
        /// The limit.
        limit: usize,
    },
    /// One client address holds as many of something as it may at once.
    #[error("too many {what} from one client address ({limit} at once); retry once one has ended")]
    ClientLimit {
        /// What is limited ("streams", "connections").
        what: &'static str,
        /// The limit per client address.
        limit: usize,
    },
    /// The service is shutting down and takes no new work.
    #[error("the service is shutting down")]
    ShuttingDown,
    /// The request took longer than its deadline (the server's
    /// `request_timeout_ms`, or a gRPC client's shorter `grpc-timeout`).
    #[error("the request took longer than {}", humantime(*.after))]
    Timeout {
        /// The limit.
        after: Duration,
    },
    /// The client sent the request's body too slowly: it was not all in
    /// within `body_timeout_ms` of the headers.
    #[error("the request body did not arrive within {} of its headers", humantime(*.after))]
    BodyTimeout {
        /// The limit.
        after: Duration,
    },
    /// The work was stopped before it finished, because its deadline
    /// passed or its caller went away; nobody is usually left to read this.
    #[error("the work was stopped before it finished: its deadline passed or its caller went away")]
    Cancelled,
    /// A sealed cursor was refused: malformed, altered, sealed for another
    /// robot, expired, or sealed with a key this replica does not hold.
    #[error("{pointer}: {reason}")]
    Cursor {
        /// Where the cursor is in the request.
        pointer: &'static str,
        /// Why it was refused.
        reason: crate::cursor::CursorError,
    },
    /// A robot in a patrol session reported progress it cannot have made.
    #[error("{0}")]
    ProgressOutOfRange(String),
    /// No valid API key came with the request.
    #[error("a valid API key is required: send `Authorization: Bearer KEY`")]
    Unauthenticated,
    /// The TLS connection presented no client certificate, which client
    /// certificates being optional (`tls_client_auth`) allows only for the
    /// operational routes.
    #[error(
        "a client certificate signed by the configured CA is required for this route: \
         connect with one"
    )]
    ClientCertificateRequired,
    /// A patrol session's messages came in an order the protocol forbids.
    #[error("{0}")]
    SessionProtocol(String),
    /// A bug: an invariant did not hold. Logged in full, reported vaguely.
    #[error("internal error: {0}")]
    Internal(String),
}

fn summary(errors: &[FieldError]) -> String {
    errors
        .iter()
        .map(|e| format!("{}: {}", display_pointer(&e.pointer), e.detail))
        .collect::<Vec<_>>()
        .join("; ")
}

fn display_pointer(pointer: &str) -> &str {
    if pointer.is_empty() {
        "(body)"
    } else {
        pointer
    }
}

fn humantime(d: Duration) -> String {
    format!("{} ms", d.as_millis())
}

/// A problem details object (RFC 9457), with the field errors as the
/// extension member `errors`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({
    "type": "urn:patrol:problem:invalid-request",
    "title": "The request is not valid",
    "status": 422,
    "detail": "invalid request: /contour/radius: radius = 0 is not allowed: expected a positive number of metres up to 1e7",
    "errors": [{"pointer": "/contour/radius", "detail": "radius = 0 is not allowed: expected a positive number of metres up to 1e7"}]
}))]
pub struct Problem {
    /// A URI naming the kind of problem.
    #[serde(rename = "type")]
    pub kind: String,
    /// A short summary of the kind of problem.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What happened in this occurrence.
    pub detail: String,
    /// The inputs at fault, each with a JSON pointer into the request body.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
}

impl ServiceError {
    /// A single invalid field.
    pub fn invalid(pointer: impl Into<String>, detail: impl Into<String>) -> Self {
        Self::Invalid(vec![FieldError::new(pointer, detail)])
    }

    /// The HTTP status, problem type and title. Exhaustive on purpose: a new
    /// variant must decide its status here (and its gRPC code beside it).
    pub fn status(&self) -> (StatusCode, &'static str, &'static str) {
        match self {
            Self::Malformed { .. } => (
                StatusCode::BAD_REQUEST,
                "malformed-body",
                "The request body is not well-formed JSON",
            ),
            Self::Invalid(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-request",
                "The request is not valid",
            ),
            Self::TooLarge { .. } => (
                StatusCode::PAYLOAD_TOO_LARGE,
                "body-too-large",
                "The request body is too large",
            ),
            Self::UnsupportedEncoding { .. } => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "The request body's media type is not supported",
            ),
            Self::UnsupportedFormat { .. } | Self::NeedsOrigin { .. } => (
                StatusCode::NOT_ACCEPTABLE,
                "not-acceptable",
                "No acceptable representation is available",
            ),
            Self::NotFound { .. } => (StatusCode::NOT_FOUND, "not-found", "No such resource"),
            Self::MethodNotAllowed { .. } => (
                StatusCode::METHOD_NOT_ALLOWED,
                "method-not-allowed",
                "The method is not supported by this resource",
            ),
            Self::Overloaded { .. } => (
                StatusCode::SERVICE_UNAVAILABLE,
                "overloaded",
                "The service is at capacity",
            ),
            Self::ClientLimit { .. } => (
                StatusCode::TOO_MANY_REQUESTS,
                "client-limit",
                "Too many at once from this client",
            ),
            Self::ShuttingDown => (
                StatusCode::SERVICE_UNAVAILABLE,
                "shutting-down",
                "The service is shutting down",
            ),
            Self::Timeout { .. } => (
                StatusCode::SERVICE_UNAVAILABLE,
                "timeout",
                "The request took too long",
            ),
            Self::BodyTimeout { .. } => (
                StatusCode::REQUEST_TIMEOUT,
                "body-timeout",
                "The request body was sent too slowly",
            ),
            Self::Cancelled => (
                StatusCode::SERVICE_UNAVAILABLE,
                "cancelled",
                "The work was stopped before it finished",
            ),
            Self::Cursor { reason, .. } => match reason {
                CursorError::Forged => (
                    StatusCode::FORBIDDEN,
                    "cursor-forged",
                    "The cursor was altered or belongs to another robot",
                ),
                CursorError::Expired { .. } => {
                    (StatusCode::GONE, "cursor-expired", "The cursor has expired")
                }
                CursorError::UnknownKey(_) => (
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "cursor-unknown-key",
                    "The cursor was sealed with a key this service does not hold",
                ),
                CursorError::Malformed(_) | CursorError::InvalidRobotId(_) => (
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "cursor-malformed",
                    "The cursor or robot id is malformed",
                ),
            },
            Self::Unauthenticated => (
                StatusCode::UNAUTHORIZED,
                "unauthenticated",
                "Authentication is required",
            ),
            // Not 401: there is no `WWW-Authenticate` challenge for a TLS
            // certificate, which is asked for in the handshake, not in HTTP.
            Self::ClientCertificateRequired => (
                StatusCode::FORBIDDEN,
                "client-certificate-required",
                "A client certificate is required",
            ),
            Self::ProgressOutOfRange(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "progress-out-of-range",
                "The reported progress is out of range",
            ),
            Self::SessionProtocol(_) => (
                StatusCode::CONFLICT,
                "session-protocol",
                "The session's messages are out of order",
            ),
            Self::Internal(_) => (
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal error",
            ),
        }
    }

    /// The gRPC status code. Exhaustive on purpose, beside [`Self::status`]:
    /// a new variant must decide both.
    pub fn grpc_code(&self) -> tonic::Code {
        use tonic::Code;
        match self {
            Self::Malformed { .. } | Self::Invalid(_) => Code::InvalidArgument,
            Self::TooLarge { .. } => Code::ResourceExhausted,
            Self::UnsupportedEncoding { .. }
            | Self::UnsupportedFormat { .. }
            | Self::NeedsOrigin { .. } => Code::InvalidArgument,
            Self::NotFound { .. } => Code::NotFound,
            Self::MethodNotAllowed { .. } => Code::Unimplemented,
            Self::Overloaded { .. } | Self::ClientLimit { .. } => Code::ResourceExhausted,
            Self::ShuttingDown => Code::Unavailable,
            Self::Timeout { .. } | Self::BodyTimeout { .. } => Code::DeadlineExceeded,
            Self::Cancelled => Code::Cancelled,
            Self::Cursor { reason, .. } => match reason {
                CursorError::Forged => Code::PermissionDenied,
                CursorError::Expired { .. } | CursorError::UnknownKey(_) => {
                    Code::FailedPrecondition
                }
                CursorError::Malformed(_) | CursorError::InvalidRobotId(_) => Code::InvalidArgument,
            },
            Self::Unauthenticated => Code::Unauthenticated,
            // The caller is not identified: UNAUTHENTICATED, as gRPC asks,
            // rather than PERMISSION_DENIED.
            Self::ClientCertificateRequired => Code::Unauthenticated,
            Self::ProgressOutOfRange(_) => Code::OutOfRange,
            Self::SessionProtocol(_) => Code::FailedPrecondition,
            Self::Internal(_) => Code::Internal,
        }
    }

    /// The `tonic::Status` for this error: the code of [`Self::grpc_code`],
    /// the same message as the problem's `detail`, and for invalid inputs a
    /// `google.rpc.BadRequest` detail with one field violation per input
    /// (the field named by its JSON pointer).
    pub fn to_grpc_status(&self) -> tonic::Status {
        use tonic_types::{ErrorDetails, StatusExt as _};
        if let Self::Internal(why) = self {
            tracing::error!(error = %why, "internal error");
        }
        let problem = self.problem();
        let code = self.grpc_code();
        if self.is_retryable() {
            // `google.rpc.RetryInfo`, gRPC's counterpart of Retry-After.
            let details = ErrorDetails::with_retry_info(Some(RETRY_AFTER));
            return tonic::Status::with_error_details(code, problem.detail, details);
        }
        if problem.errors.is_empty() {
            return tonic::Status::new(code, problem.detail);
        }
        let mut details = ErrorDetails::new();
        for e in &problem.errors {
            details.add_bad_request_violation(e.pointer.clone(), e.detail.clone());
        }
        tonic::Status::with_error_details(code, problem.detail, details)
    }

    /// Whether the same request may succeed if sent again shortly, here or
    /// on another replica: the service was at capacity or shutting down.
    pub fn is_retryable(&self) -> bool {
        matches!(
            self,
            Self::Overloaded { .. } | Self::ClientLimit { .. } | Self::ShuttingDown
        )
    }

    /// The problem details for this error.
    pub fn problem(&self) -> Problem {
        let (status, kind, title) = self.status();
        let errors = match self {
            Self::Invalid(errors) => errors.clone(),
            Self::Cursor { pointer, reason } => vec![FieldError::new(*pointer, reason.to_string())],
            Self::Malformed {
                detail,
                pointer: Some(pointer),
            } => vec![FieldError::new(pointer.clone(), detail.clone())],
            _ => Vec::new(),
        };
        let detail = match self {
            // Internal details go to the log, not to the client.
            Self::Internal(_) => "an internal error occurred; it has been logged".to_owned(),
            other => other.to_string(),
        };
        Problem {
            kind: format!("urn:patrol:problem:{kind}"),
            title: title.to_owned(),
            status: status.as_u16(),
            detail,
            errors,
        }
    }
}

impl IntoResponse for ServiceError {
    fn into_response(self) -> Response {
        if let Self::Internal(ref why) = self {
            tracing::error!(error = %why, "internal error");
        }
        let problem = self.problem();
        let status =
            StatusCode::from_u16(problem.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_vec(&problem).unwrap_or_default();
        let mut response = (status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if self.is_retryable() || matches!(self, Self::Timeout { .. }) {
            headers.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        if matches!(self, Self::Unauthenticated) {
            headers.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        // The rest of a body that came too slowly is not waited for.
        if matches!(self, Self::BodyTimeout { .. }) {
            headers.insert(header::CONNECTION, HeaderValue::from_static("close"));
        }
        response
    }
}

impl From<ServiceError> for tonic::Status {
    fn from(e: ServiceError) -> Self {
        e.to_grpc_status()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_lists_its_fields() {
        let e = ServiceError::Invalid(vec![
            FieldError::new("/contour/radius", "must be positive"),
            FieldError::new("/count", "too large"),
        ]);
        let p = e.problem();
        assert_eq!(p.status, 422);
        assert_eq!(p.kind, "urn:patrol:problem:invalid-request");
        assert_eq!(p.errors.len(), 2);
        assert_eq!(p.errors[0].pointer, "/contour/radius");
        assert!(p.detail.contains("/count: too large"), "{}", p.detail);
    }

    #[test]
    fn internal_details_stay_private() {
        let p = ServiceError::Internal("secret invariant".into()).problem();
        assert_eq!(p.status, 500);
        assert!(!p.detail.contains("secret"));
    }

    #[test]
    fn overload_asks_to_retry() {
        let r = ServiceError::Overloaded {
            what: "requests",
            limit: 4,
        }
        .into_response();
        assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(r.headers()[header::RETRY_AFTER], "1");
        assert_eq!(r.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
    }
}

//! Admission and metrics for `patrol.v1.PatrolPlanner` calls: the same
//! rules as HTTP's `/v1` routes, as a tower layer around the planner.
//!
//! Each call takes a request permit from the concurrency limit HTTP uses
//! (RESOURCE_EXHAUSTED with a `google.rpc.RetryInfo` at once when none is
//! free), and a deadline: the client's `grpc-timeout`, capped by the
//! server's `request_timeout_ms`; past it the call ends with
//! DEADLINE_EXCEEDED and its work stops. The admitted
//! [`Call`](crate::service::Call) reaches the handler as a request
//! extension. A streaming call's permit and deadline cover it until its
//! response head, as on HTTP; its stream then holds a stream or session
//! permit for its life.
//!
//! Every call is counted by method and final status code, with its latency
//! to that status (a stream's whole life), in `patrol_grpc_requests_total`
//! and `patrol_grpc_request_duration_seconds`. A call whose client goes
//! away before its status counts as CANCELLED (or DEADLINE_EXCEEDED, past
//! its deadline).

use std::convert::Infallible;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use hyper::body::{Frame, SizeHint};
use tonic::body::Body;
use tonic::codegen::http::{HeaderMap, Request, Response};
use tonic::server::NamedService;
use tonic::{Code, Status};
use tower::Service;

use crate::error::ServiceError;
use crate::metrics::Metrics;
use crate::service::AppState;

/// The planner's methods, the label values of the metrics (a bounded set:
/// any other path counts as `unknown`).
pub const METHODS: [&str; 10] = [
    "Plan",
    "PlanFleet",
    "StreamWaypoints",
    "Simulate",
    "Patrol",
    "Lyapunov",
    "Bifurcation",
    "VicinitySweep",
    "Surveillance",
    "Predictability",
];

/// A planner service behind admission.
#[derive(Debug, Clone)]
pub struct Admitted<S> {
    inner: S,
    state: AppState,
}

impl<S> Admitted<S> {
    /// `inner` admitted against `state`'s limits, recorded in its metrics.
    pub fn new(inner: S, state: AppState) -> Self {
        Self { inner, state }
    }
}

impl<S: NamedService> NamedService for Admitted<S> {
    const NAME: &'static str = S::NAME;
}

impl<S, B> Service<Request<Body>> for Admitted<S>
where
    S: Service<Request<Body>, Response = Response<B>, Error = Infallible> + Clone + Send + 'static,
    S::Future: Send + 'static,
    B: hyper::body::Body<Data = tonic::codegen::Bytes> + Send + 'static,
    B::Error: Into<tonic::codegen::StdError>,
{
    type Response = Response<Body>;
    type Error = Infallible;
    type Future =
        Pin<Box<dyn Future<Output = Result<Response<Body>, Infallible>> + Send + 'static>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Infallible>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, mut req: Request<Body>) -> Self::Future {
        // The clone that was made ready serves this call.
        let clone = self.inner.clone();
        let mut inner = std::mem::replace(&mut self.inner, clone);
        let state = self.state.clone();
        Box::pin(async move {
            let mut record = Record::new(method_of(req.uri().path()), Arc::clone(state.metrics()));
            let client_timeout = match grpc_timeout(req.headers()) {
                Ok(timeout) => timeout,
                Err(e) => return Ok(record.status(e.to_grpc_status())),
            };
            let call = match state.admit(client_timeout) {
                Ok(call) => call,
                Err(e) => return Ok(record.status(e.to_grpc_status())),
            };
            record.deadline = Some(call.deadline());
            let remaining = call.remaining();
            let budget = call.budget();
            req.extensions_mut().insert(call);
            match tokio::time::timeout(remaining, inner.call(req)).await {
                Ok(Ok(response)) => Ok(record.response(response.map(Body::new))),
                Ok(Err(never)) => match never {},
                Err(_) => {
                    Ok(record.status(ServiceError::Timeout { after: budget }.to_grpc_status()))
                }
            }
        })
    }
}

/// The method a request path names (`/patrol.v1.PatrolPlanner/Plan`).
fn method_of(path: &str) -> &'static str {
    let name = path.rsplit('/').next().unwrap_or("");
    METHODS
        .iter()
        .find(|m| **m == name)
        .copied()
        .unwrap_or("unknown")
}

/// Longest `grpc-timeout` value the gRPC specification allows: 8 digits.
const MAX_TIMEOUT_DIGITS: usize = 8;

/// The client's deadline from its `grpc-timeout` header (gRPC over HTTP/2:
/// up to 8 digits and a unit, `H`, `M`, `S`, `m`, `u` or `n`).
///
/// # Errors
/// [`ServiceError::Malformed`] for a value the specification does not allow.
pub fn grpc_timeout(headers: &HeaderMap) -> Result<Option<Duration>, ServiceError> {
    let Some(value) = headers.get("grpc-timeout") else {
        return Ok(None);
    };
    let malformed = || ServiceError::Malformed {
        detail: format!(
            "the grpc-timeout header {:?} is not 1 to {MAX_TIMEOUT_DIGITS} digits and a unit (H, M, S, m, u or n)",
            String::from_utf8_lossy(value.as_bytes())
        ),
        pointer: None,
    };
    let text = value.to_str().map_err(|_| malformed())?;
    let (digits, unit) = text.split_at(text.len().saturating_sub(1));
    if digits.is_empty()
        || digits.len() > MAX_TIMEOUT_DIGITS
        || !digits.bytes().all(|b| b.is_ascii_digit())
    {
        return Err(malformed());
    }
    let n: u64 = digits.parse().map_err(|_| malformed())?;
    let timeout = match unit {
        "H" => Duration::from_secs(n * 3600),
        "M" => Duration::from_secs(n * 60),
        "S" => Duration::from_secs(n),
        "m" => Duration::from_millis(n),
        "u" => Duration::from_micros(n),
        "n" => Duration::from_nanos(n),
        _ => return Err(malformed()),
    };
    Ok(Some(timeout))
}

/// Records one call in the metrics exactly once: at its status, or, if it
/// is dropped first (the client went away, or the transport's own timer
/// ended it), as CANCELLED or DEADLINE_EXCEEDED.
struct Record {
    method: &'static str,
    metrics: Arc<Metrics>,
    started: Instant,
    deadline: Option<Instant>,
    done: bool,
}

impl Record {
    fn new(method: &'static str, metrics: Arc<Metrics>) -> Self {
        Self {
            method,
            metrics,
            started: Instant::now(),
            deadline: None,
            done: false,
        }
    }

    fn finish(&mut self, code: Code) {
        if !self.done {
            self.done = true;
            self.metrics
                .record_grpc(self.method, code, self.started.elapsed());
        }
    }

    /// A call that ends here with `status`.
    fn status(mut self, status: Status) -> Response<Body> {
        self.finish(status.code());
        status.into_http()
    }

    /// The handler's response: a trailers-only one carries its status in
    /// the headers; otherwise the status comes in the body's trailers.
    fn response(mut self, response: Response<Body>) -> Response<Body> {
        if let Some(code) = code_in(response.headers()) {
            self.finish(code);
            return response;
        }
        response.map(|body| Body::new(Observed { body, record: self }))
    }
}

impl Drop for Record {
    fn drop(&mut self) {
        let past_deadline = self.deadline.is_some_and(|d| Instant::now() >= d);
        self.finish(if past_deadline {
            Code::DeadlineExceeded
        } else {
            Code::Cancelled
        });
    }
}

fn code_in(headers: &HeaderMap) -> Option<Code> {
    headers
        .get("grpc-status")
        .map(|v| Code::from_bytes(v.as_bytes()))
}

/// A response body that records its call when the trailers pass.
struct Observed {
    body: Body,
    record: Record,
}

impl hyper::body::Body for Observed {
    type Data = tonic::codegen::Bytes;
    type Error = Status;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Self::Data>, Self::Error>>> {
        let polled = Pin::new(&mut self.body).poll_frame(cx);
        match &polled {
            Poll::Ready(Some(Ok(frame))) => {
                if let Some(code) = frame.trailers_ref().and_then(code_in) {
                    self.record.finish(code);
                }
            }
            Poll::Ready(Some(Err(status))) => self.record.finish(status.code()),
            Poll::Ready(None) => self.record.finish(Code::Ok),
            Poll::Pending => {}
        }
        polled
    }

    fn is_end_stream(&self) -> bool {
        self.body.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.body.size_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tonic::codegen::http::HeaderValue;

    fn timeout(value: &str) -> Result<Option<Duration>, ServiceError> {
        let mut headers = HeaderMap::new();
        headers.insert("grpc-timeout", HeaderValue::from_str(value).unwrap());
        grpc_timeout(&headers)
    }

    #[test]
    fn grpc_timeouts_parse_every_unit() {
        assert_eq!(grpc_timeout(&HeaderMap::new()).unwrap(), None);
        assert_eq!(timeout("2H").unwrap(), Some(Duration::from_secs(7200)));
        assert_eq!(timeout("3M").unwrap(), Some(Duration::from_secs(180)));
        assert_eq!(timeout("4S").unwrap(), Some(Duration::from_secs(4)));
        assert_eq!(timeout("300m").unwrap(), Some(Duration::from_millis(300)));
        assert_eq!(
            timeout("99999999u").unwrap(),
            Some(Duration::from_micros(99_999_999))
        );
        assert_eq!(timeout("5n").unwrap(), Some(Duration::from_nanos(5)));
        for bad in ["", "m", "100", "100x", "123456789m", "-1m", "1.5S", "m100"] {
            assert!(
                matches!(timeout(bad), Err(ServiceError::Malformed { .. })),
                "{bad:?} is refused"
            );
        }
    }

    #[test]
    fn methods_are_a_bounded_set() {
        assert_eq!(method_of("/patrol.v1.PatrolPlanner/Plan"), "Plan");
        assert_eq!(
            method_of("/patrol.v1.PatrolPlanner/Predictability"),
            "Predictability"
        );
        assert_eq!(method_of("/patrol.v1.PatrolPlanner/Nope"), "unknown");
        assert_eq!(method_of(""), "unknown");
    }

    #[test]
    fn a_dropped_call_counts_once_as_cancelled() {
        let metrics = Arc::new(Metrics::default());
        let mut record = Record::new("Plan", Arc::clone(&metrics));
        record.finish(Code::Ok);
        drop(record);
        drop(Record::new("Simulate", Arc::clone(&metrics)));
        let text = metrics.render();
        assert!(text.contains("patrol_grpc_requests_total{method=\"Plan\",code=\"OK\"} 1\n"));
        assert!(
            text.contains("patrol_grpc_requests_total{method=\"Simulate\",code=\"CANCELLED\"} 1\n")
        );
    }
}

//! Service metrics in the Prometheus text format (version 0.0.4), kept by
//! hand: counters, gauges and latency histograms.
//!
//! Labels are bounded: routes are the router's path templates (or
//! `unmatched`), methods and status codes come from small sets.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Upper bounds of the latency histogram buckets, seconds.
pub const LATENCY_BUCKETS: [f64; 12] = [
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0,
];

#[derive(Debug, Default, Clone)]
struct Histogram {
    counts: [u64; LATENCY_BUCKETS.len()],
    total: u64,
    sum: f64,
}

impl Histogram {
    fn observe(&mut self, elapsed: Duration) {
        let seconds = elapsed.as_secs_f64();
        for (count, bound) in self.counts.iter_mut().zip(LATENCY_BUCKETS) {
            if seconds <= bound {
                *count += 1;
            }
        }
        self.total += 1;
        self.sum += seconds;
    }

    /// The histogram's lines for `family`, its series labelled `labels`
    /// (`key="value"` pairs, already escaped).
    fn render(&self, out: &mut String, family: &str, labels: &str) {
        for (count, bound) in self.counts.iter().zip(LATENCY_BUCKETS) {
            let _ = writeln!(out, "{family}_bucket{{{labels},le=\"{bound}\"}} {count}");
        }
        let _ = writeln!(
            out,
            "{family}_bucket{{{labels},le=\"+Inf\"}} {}",
            self.total
        );
        let _ = writeln!(out, "{family}_sum{{{labels}}} {}", self.sum);
        let _ = writeln!(out, "{family}_count{{{labels}}} {}", self.total);
    }
}

/// The canonical name of a gRPC status code, as the gRPC specification
/// spells it (the label value of `code`).
pub fn grpc_code_name(code: tonic::Code) -> &'static str {
    use tonic::Code;
    match code {
        Code::Ok => "OK",
        Code::Cancelled => "CANCELLED",
        Code::Unknown => "UNKNOWN",
        Code::InvalidArgument => "INVALID_ARGUMENT",
        Code::DeadlineExceeded => "DEADLINE_EXCEEDED",
        Code::NotFound => "NOT_FOUND",
        Code::AlreadyExists => "ALREADY_EXISTS",
        Code::PermissionDenied => "PERMISSION_DENIED",
        Code::ResourceExhausted => "RESOURCE_EXHAUSTED",
        Code::FailedPrecondition => "FAILED_PRECONDITION",
        Code::Aborted => "ABORTED",
        Code::OutOfRange => "OUT_OF_RANGE",
        Code::Unimplemented => "UNIMPLEMENTED",
        Code::Internal => "INTERNAL",
        Code::Unavailable => "UNAVAILABLE",
        Code::DataLoss => "DATA_LOSS",
        Code::Unauthenticated => "UNAUTHENTICATED",
    }
}

/// The service's metrics. Cheap to update from any thread.
#[derive(Debug, Default)]
pub struct Metrics {
    requests: Mutex<BTreeMap<(String, String, u16), u64>>,
    latency: Mutex<BTreeMap<String, Histogram>>,
    grpc_requests: Mutex<BTreeMap<(&'static str, &'static str), u64>>,
    grpc_latency: Mutex<BTreeMap<&'static str, Histogram>>,
    waypoints: AtomicU64,
    simulation_steps: AtomicU64,
    streams_open: AtomicI64,
    sessions_open: AtomicI64,
    in_flight: AtomicI64,
    /// Failed TLS handshakes, indexed by [`Listener`].
    tls_handshake_failures: [AtomicU64; 2],
    bodies_in_progress: AtomicI64,
    body_timeouts: AtomicU64,
    /// Writes given up on, indexed by [`Stalled`].
    write_timeouts: [AtomicU64; 2],
    /// Refusals at a per-client limit, indexed by [`PerClient`].
    client_limit_refusals: [AtomicU64; 2],
}

/// What was given up on because its client took nothing for
/// `write_timeout_ms`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stalled {
    /// A stream's producer, which ended and freed its stream slot.
    Stream,
    /// An HTTP connection, which was closed.
    Connection,
}

impl Stalled {
    /// The label value.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Stream => "stream",
            Self::Connection => "connection",
        }
    }

    fn index(self) -> usize {
        match self {
            Self::Stream => 0,
            Self::Connection => 1,
        }
    }
}

/// A limit per client address.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PerClient {
    /// `max_streams_per_client`.
    Streams,
    /// `max_connections_per_client`.
    Connections,
}

impl PerClient {
    /// The label value.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Streams => "streams",
            Self::Connections => "connections",
        }
    }

    fn index(self) -> usize {
        match self {
            Self::Streams => 0,
            Self::Connections => 1,
        }
    }
}

/// Which listener a connection came to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Listener {
    /// The HTTP/1.1 listener.
    Http,
    /// The gRPC (HTTP/2) listener.
    Grpc,
}

impl Listener {
    /// The label value.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Http => "http",
            Self::Grpc => "grpc",
        }
    }

    fn index(self) -> usize {
        match self {
            Self::Http => 0,
            Self::Grpc => 1,
        }
    }
}

/// Decrements the in-flight gauge when dropped.
#[derive(Debug)]
pub struct InFlight(Arc<Metrics>);

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.in_flight.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Decrements the open-streams gauge when dropped.
#[derive(Debug)]
pub struct OpenStream(Arc<Metrics>);

impl Drop for OpenStream {
    fn drop(&mut self) {
        self.0.streams_open.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Decrements the bodies-in-progress gauge when dropped.
#[derive(Debug)]
pub struct ReadingBody(Arc<Metrics>);

impl Drop for ReadingBody {
    fn drop(&mut self) {
        self.0.bodies_in_progress.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Decrements the open-sessions gauge when dropped.
#[derive(Debug)]
pub struct OpenSession(Arc<Metrics>);

impl Drop for OpenSession {
    fn drop(&mut self) {
        self.0.sessions_open.fetch_sub(1, Ordering::Relaxed);
    }
}

impl Metrics {
    /// Records one finished request (its head sent).
    pub fn record_request(&self, route: &str, method: &str, status: u16, elapsed: Duration) {
        {
            let mut requests = self.requests.lock().unwrap_or_else(|e| e.into_inner());
            *requests
                .entry((route.to_owned(), method.to_owned(), status))
                .or_default() += 1;
        }
        let mut latency = self.latency.lock().unwrap_or_else(|e| e.into_inner());
        latency
            .entry(route.to_owned())
            .or_default()
            .observe(elapsed);
    }

    /// Records one finished gRPC call of the planner: its method (one of a
    /// fixed set), its final status code and its time to that status.
    pub fn record_grpc(&self, method: &'static str, code: tonic::Code, elapsed: Duration) {
        {
            let mut requests = self.grpc_requests.lock().unwrap_or_else(|e| e.into_inner());
            *requests.entry((method, grpc_code_name(code))).or_default() += 1;
        }
        let mut latency = self.grpc_latency.lock().unwrap_or_else(|e| e.into_inner());
        latency.entry(method).or_default().observe(elapsed);
    }

    /// Counts waypoints produced (by plans and streams).
    pub fn add_waypoints(&self, n: u64) {
        self.waypoints.fetch_add(n, Ordering::Relaxed);
    }

    /// Waypoints produced so far.
    pub fn waypoints(&self) -> u64 {
        self.waypoints.load(Ordering::Relaxed)
    }

    /// Counts RK4 steps taken by robot simulations (responses, streams,
    /// surveillance analyses and sweeps).
    pub fn add_simulation_steps(&self, n: u64) {
        self.simulation_steps.fetch_add(n, Ordering::Relaxed);
    }

    /// Simulation steps taken so far.
    pub fn simulation_steps(&self) -> u64 {
        self.simulation_steps.load(Ordering::Relaxed)
    }

    /// Counts a stream as open until the guard is dropped.
    pub fn open_stream(self: &Arc<Self>) -> OpenStream {
        self.streams_open.fetch_add(1, Ordering::Relaxed);
        OpenStream(Arc::clone(self))
    }

    /// Counts a patrol session as open until the guard is dropped.
    pub fn open_session(self: &Arc<Self>) -> OpenSession {
        self.sessions_open.fetch_add(1, Ordering::Relaxed);
        OpenSession(Arc::clone(self))
    }

    /// Patrol sessions open now.
    pub fn sessions_open(&self) -> i64 {
        self.sessions_open.load(Ordering::Relaxed)
    }

    /// Counts an admitted request as in flight until the guard is dropped.
    pub fn begin_request(self: &Arc<Self>) -> InFlight {
        self.in_flight.fetch_add(1, Ordering::Relaxed);
        InFlight(Arc::clone(self))
    }

    /// Admitted requests holding a permit.
    pub fn in_flight(&self) -> i64 {
        self.in_flight.load(Ordering::Relaxed)
    }

    /// Counts a TLS handshake that failed or timed out.
    pub fn add_tls_handshake_failure(&self, listener: Listener) {
        self.tls_handshake_failures[listener.index()].fetch_add(1, Ordering::Relaxed);
    }

    /// TLS handshakes that failed or timed out so far on `listener`.
    pub fn tls_handshake_failures(&self, listener: Listener) -> u64 {
        self.tls_handshake_failures[listener.index()].load(Ordering::Relaxed)
    }

    /// Streams open now.
    pub fn streams_open(&self) -> i64 {
        self.streams_open.load(Ordering::Relaxed)
    }

    /// Counts an HTTP request as receiving its body until the guard is
    /// dropped.
    pub fn begin_body(self: &Arc<Self>) -> ReadingBody {
        self.bodies_in_progress.fetch_add(1, Ordering::Relaxed);
        ReadingBody(Arc::clone(self))
    }

    /// HTTP requests receiving their body now.
    pub fn bodies_in_progress(&self) -> i64 {
        self.bodies_in_progress.load(Ordering::Relaxed)
    }

    /// Counts a request refused because its body was not in within
    /// `body_timeout_ms`.
    pub fn add_body_timeout(&self) {
        self.body_timeouts.fetch_add(1, Ordering::Relaxed);
    }

    /// Requests refused so far because their body came too slowly.
    pub fn body_timeouts(&self) -> u64 {
        self.body_timeouts.load(Ordering::Relaxed)
    }

    /// Counts a stream or connection given up on because its client took
    /// nothing for `write_timeout_ms`.
    pub fn add_write_timeout(&self, what: Stalled) {
        self.write_timeouts[what.index()].fetch_add(1, Ordering::Relaxed);
    }

    /// Streams or connections given up on so far for `write_timeout_ms`.
    pub fn write_timeouts(&self, what: Stalled) -> u64 {
        self.write_timeouts[what.index()].load(Ordering::Relaxed)
    }

    /// Counts a stream or connection refused at its client's limit.
    pub fn add_client_limit_refusal(&self, limit: PerClient) {
        self.client_limit_refusals[limit.index()].fetch_add(1, Ordering::Relaxed);
    }

    /// Streams or connections refused so far at their client's limit.
    pub fn client_limit_refusals(&self, limit: PerClient) -> u64 {
        self.client_limit_refusals[limit.index()].load(Ordering::Relaxed)
    }

    /// The Prometheus text exposition.
    pub fn render(&self) -> String {
        let mut out = String::new();
        out.push_str(
            "# HELP patrol_http_requests_total HTTP requests by route, method and status.\n",
        );
        out.push_str("# TYPE patrol_http_requests_total counter\n");
        {
            let requests = self.requests.lock().unwrap_or_else(|e| e.into_inner());
            for ((route, method, status), n) in requests.iter() {
                let _ = writeln!(
                    out,
                    "patrol_http_requests_total{{route=\"{}\",method=\"{}\",status=\"{status}\"}} {n}",
                    escape(route),
                    escape(method)
                );
            }
        }
        out.push_str(
            "# HELP patrol_http_request_duration_seconds Time to the response head, by route.\n",
        );
        out.push_str("# TYPE patrol_http_request_duration_seconds histogram\n");
        {
            let latency = self.latency.lock().unwrap_or_else(|e| e.into_inner());
            for (route, h) in latency.iter() {
                let labels = format!("route=\"{}\"", escape(route));
                h.render(&mut out, "patrol_http_request_duration_seconds", &labels);
            }
        }
        out.push_str(
            "# HELP patrol_grpc_requests_total gRPC calls of the planner by method and final status code.\n",
        );
        out.push_str("# TYPE patrol_grpc_requests_total counter\n");
        {
            let requests = self.grpc_requests.lock().unwrap_or_else(|e| e.into_inner());
            for ((method, code), n) in requests.iter() {
                let _ = writeln!(
                    out,
                    "patrol_grpc_requests_total{{method=\"{method}\",code=\"{code}\"}} {n}"
                );
            }
        }
        out.push_str(
            "# HELP patrol_grpc_request_duration_seconds Time to the final status (a stream's whole life), by method.\n",
        );
        out.push_str("# TYPE patrol_grpc_request_duration_seconds histogram\n");
        {
            let latency = self.grpc_latency.lock().unwrap_or_else(|e| e.into_inner());
            for (method, h) in latency.iter() {
                let labels = format!("method=\"{method}\"");
                h.render(&mut out, "patrol_grpc_request_duration_seconds", &labels);
            }
        }
        out.push_str(
            "# HELP patrol_waypoints_produced_total Waypoints computed for plans and streams.\n",
        );
        out.push_str("# TYPE patrol_waypoints_produced_total counter\n");
        let _ = writeln!(out, "patrol_waypoints_produced_total {}", self.waypoints());
        out.push_str(
            "# HELP patrol_simulation_steps_total RK4 steps of robot simulations, surveillance analyses and vicinity sweeps.\n",
        );
        out.push_str("# TYPE patrol_simulation_steps_total counter\n");
        let _ = writeln!(
            out,
            "patrol_simulation_steps_total {}",
            self.simulation_steps()
        );
        out.push_str(
            "# HELP patrol_streams_open Streams (of waypoints or robot states) whose producer is running.\n",
        );
        out.push_str("# TYPE patrol_streams_open gauge\n");
        let _ = writeln!(out, "patrol_streams_open {}", self.streams_open());
        out.push_str("# HELP patrol_sessions_open gRPC patrol sessions open.\n");
        out.push_str("# TYPE patrol_sessions_open gauge\n");
        let _ = writeln!(out, "patrol_sessions_open {}", self.sessions_open());
        out.push_str(
            "# HELP patrol_tls_handshake_failures_total TLS handshakes that failed or timed out, by listener.\n",
        );
        out.push_str("# TYPE patrol_tls_handshake_failures_total counter\n");
        for listener in [Listener::Http, Listener::Grpc] {
            let _ = writeln!(
                out,
                "patrol_tls_handshake_failures_total{{listener=\"{}\"}} {}",
                listener.as_str(),
                self.tls_handshake_failures(listener)
            );
        }
        out.push_str(
            "# HELP patrol_http_bodies_in_progress HTTP requests whose body is still arriving (they hold no concurrency slot yet).\n",
        );
        out.push_str("# TYPE patrol_http_bodies_in_progress gauge\n");
        let _ = writeln!(
            out,
            "patrol_http_bodies_in_progress {}",
            self.bodies_in_progress()
        );
        out.push_str(
            "# HELP patrol_http_body_timeouts_total HTTP requests refused with 408 because their body was not in within body_timeout_ms.\n",
        );
        out.push_str("# TYPE patrol_http_body_timeouts_total counter\n");
        let _ = writeln!(
            out,
            "patrol_http_body_timeouts_total {}",
            self.body_timeouts()
        );
        out.push_str(
            "# HELP patrol_write_timeouts_total Streams ended and HTTP connections closed because their client took nothing for write_timeout_ms.\n",
        );
        out.push_str("# TYPE patrol_write_timeouts_total counter\n");
        for what in [Stalled::Stream, Stalled::Connection] {
            let _ = writeln!(
                out,
                "patrol_write_timeouts_total{{kind=\"{}\"}} {}",
                what.as_str(),
                self.write_timeouts(what)
            );
        }
        out.push_str(
            "# HELP patrol_client_limit_refusals_total Streams and HTTP connections refused because their client address held its limit.\n",
        );
        out.push_str("# TYPE patrol_client_limit_refusals_total counter\n");
        for limit in [PerClient::Streams, PerClient::Connections] {
            let _ = writeln!(
                out,
                "patrol_client_limit_refusals_total{{limit=\"{}\"}} {}",
                limit.as_str(),
                self.client_limit_refusals(limit)
            );
        }
        out.push_str("# HELP patrol_requests_in_flight Admitted requests (HTTP /v1 and gRPC planner calls) holding a permit: until the response head, or longer while their work stops.\n");
        out.push_str("# TYPE patrol_requests_in_flight gauge\n");
        let _ = writeln!(out, "patrol_requests_in_flight {}", self.in_flight());
        out
    }
}

fn escape(label: &str) -> String {
    label
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exposition_has_every_family() {
        let m = Arc::new(Metrics::default());
        m.record_request("/v1/plans", "POST", 200, Duration::from_millis(3));
        m.record_request("/v1/plans", "POST", 200, Duration::from_millis(30));
        m.add_waypoints(400);
        m.add_simulation_steps(12_345);
        let guard = m.open_stream();
        m.add_tls_handshake_failure(Listener::Grpc);
        let reading = m.begin_body();
        m.add_body_timeout();
        m.add_write_timeout(Stalled::Stream);
        m.add_write_timeout(Stalled::Stream);
        m.add_write_timeout(Stalled::Connection);
        m.add_client_limit_refusal(PerClient::Connections);
        let text = m.render();
        assert!(text.contains("patrol_http_bodies_in_progress 1\n"));
        assert!(text.contains("patrol_http_body_timeouts_total 1\n"));
        assert!(text.contains("patrol_write_timeouts_total{kind=\"stream\"} 2\n"));
        assert!(text.contains("patrol_write_timeouts_total{kind=\"connection\"} 1\n"));
        assert!(text.contains("patrol_client_limit_refusals_total{limit=\"streams\"} 0\n"));
        assert!(text.contains("patrol_client_limit_refusals_total{limit=\"connections\"} 1\n"));
        drop(reading);
        assert_eq!(m.bodies_in_progress(), 0);
        assert!(text.contains(
            "patrol_http_requests_total{route=\"/v1/plans\",method=\"POST\",status=\"200\"} 2"
        ));
        assert!(text.contains(
            "patrol_http_request_duration_seconds_bucket{route=\"/v1/plans\",le=\"0.005\"} 1"
        ));
        assert!(text.contains(
            "patrol_http_request_duration_seconds_bucket{route=\"/v1/plans\",le=\"+Inf\"} 2"
        ));
        assert!(text.contains("patrol_waypoints_produced_total 400\n"));
        assert!(text.contains("patrol_simulation_steps_total 12345\n"));
        assert!(text.contains("patrol_streams_open 1\n"));
        assert!(text.contains("patrol_tls_handshake_failures_total{listener=\"http\"} 0\n"));
        assert!(text.contains("patrol_tls_handshake_failures_total{listener=\"grpc\"} 1\n"));
        drop(guard);
        assert_eq!(m.streams_open(), 0);
    }
}

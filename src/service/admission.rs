//! Admission: what a request needs before its work starts, the same on
//! every transport.
//!
//! - A **request permit** from the concurrency limit (`concurrency_limit`,
//!   shared by HTTP and gRPC, because both spend the same cores): refused at
//!   once when none is free (load shedding), never queued.
//! - A **deadline**: the server's `request_timeout_ms`, or a gRPC client's
//!   shorter `grpc-timeout`.
//! - A **stop signal**: set when the caller goes away (its future is
//!   dropped) or the deadline passes; long computations ask it through
//!   [`Progress::should_stop`] and end early.
//!
//! The three travel together as a [`Call`]. The permit is released when
//! the last clone of the call is dropped, so it covers the computation on
//! the blocking pool as well as the response: a request that timed out
//! holds its permit until its work has stopped, and the limit bounds the
//! work actually running, not just the responses pending.
//!
//! Streams and sessions take their own permits (`max_streams`,
//! `max_sessions`) for their whole life. A stream also takes one of its
//! client address's `max_streams_per_client`, and an HTTP connection one of
//! its `max_connections_per_client`, so that one client cannot hold every
//! slot.

use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use patrol_core::Progress;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::error::ServiceError;
use crate::metrics::{InFlight, Metrics};

/// The permits of one service instance.
#[derive(Debug)]
pub struct Admission {
    requests: Arc<Semaphore>,
    request_limit: usize,
    streams: Arc<Semaphore>,
    stream_limit: usize,
    sessions: Arc<Semaphore>,
    session_limit: usize,
    request_timeout: Duration,
    client_streams: Arc<PerClientCount>,
    streams_per_client: usize,
    client_connections: Arc<PerClientCount>,
    connections_per_client: usize,
}

impl Admission {
    /// Permits for `requests` requests at once, `streams` streams and
    /// `sessions` sessions; requests get `request_timeout` at most. No
    /// client is limited further until [`Admission::per_client`] says so.
    pub fn new(
        requests: usize,
        streams: usize,
        sessions: usize,
        request_timeout: Duration,
    ) -> Self {
        Self {
            requests: Arc::new(Semaphore::new(requests)),
            request_limit: requests,
            streams: Arc::new(Semaphore::new(streams)),
            stream_limit: streams,
            sessions: Arc::new(Semaphore::new(sessions)),
            session_limit: sessions,
            request_timeout,
            client_streams: Arc::default(),
            streams_per_client: streams,
            client_connections: Arc::default(),
            connections_per_client: usize::MAX,
        }
    }

    /// At most `streams` streams and `connections` connections at once from
    /// one client address.
    pub fn per_client(mut self, streams: usize, connections: usize) -> Self {
        self.streams_per_client = streams;
        self.connections_per_client = connections;
        self
    }

    /// The server's deadline for one request.
    pub fn request_timeout(&self) -> Duration {
        self.request_timeout
    }

    /// Admits one request, with the server's deadline or the client's
    /// shorter one, counted in flight in `metrics` until its last clone is
    /// dropped.
    ///
    /// # Errors
    /// [`ServiceError::Overloaded`] when every request permit is taken.
    pub fn admit(
        &self,
        client_timeout: Option<Duration>,
        metrics: &Arc<Metrics>,
    ) -> Result<Call, ServiceError> {
        let permit = Arc::clone(&self.requests)
            .try_acquire_owned()
            .map_err(|_| ServiceError::Overloaded {
                what: "requests",
                limit: self.request_limit,
            })?;
        let budget = client_timeout.map_or(self.request_timeout, |t| t.min(self.request_timeout));
        Ok(Call {
            client: None,
            inner: Arc::new(CallInner {
                deadline: Instant::now() + budget,
                budget,
                stop: AtomicBool::new(false),
                _permit: permit,
                _in_flight: metrics.begin_request(),
            }),
        })
    }

    /// Admits one more stream from `client` (when known), for its whole
    /// life.
    ///
    /// # Errors
    /// [`ServiceError::ClientLimit`] when `client` already holds
    /// `max_streams_per_client`; [`ServiceError::Overloaded`] beyond
    /// `max_streams`.
    pub fn admit_stream(&self, client: Option<IpAddr>) -> Result<StreamPermit, ServiceError> {
        let client = client
            .map(|ip| {
                self.client_streams
                    .acquire(ip, self.streams_per_client)
                    .ok_or(ServiceError::ClientLimit {
                        what: "streams",
                        limit: self.streams_per_client,
                    })
            })
            .transpose()?;
        let permit = Arc::clone(&self.streams).try_acquire_owned().map_err(|_| {
            ServiceError::Overloaded {
                what: "streams",
                limit: self.stream_limit,
            }
        })?;
        Ok(StreamPermit {
            _permit: permit,
            _client: client,
        })
    }

    /// What to do with a new connection from `client`: serve it while the
    /// address holds fewer than `max_connections_per_client`; answer it
    /// with [`ServiceError::ClientLimit`] and close it while it holds fewer
    /// than twice that (so that a client is told why, within a bound); close
    /// it at once beyond.
    pub fn admit_connection(&self, client: IpAddr) -> ConnectionAdmission {
        let limit = self.connections_per_client;
        if let Some(slot) = self.client_connections.acquire(client, limit) {
            return ConnectionAdmission::Serve(slot);
        }
        match self
            .client_connections
            .acquire(client, limit.saturating_mul(2))
        {
            Some(slot) => ConnectionAdmission::Refuse(
                slot,
                ServiceError::ClientLimit {
                    what: "connections",
                    limit,
                },
            ),
            None => ConnectionAdmission::Close,
        }
    }

    /// Admits one more patrol session, for its whole life.
    ///
    /// # Errors
    /// [`ServiceError::Overloaded`] beyond `max_sessions`.
    pub fn admit_session(&self) -> Result<OwnedSemaphorePermit, ServiceError> {
        Arc::clone(&self.sessions)
            .try_acquire_owned()
            .map_err(|_| ServiceError::Overloaded {
                what: "sessions",
                limit: self.session_limit,
            })
    }
}

/// A stream's permits: one of `max_streams`, and one of its client's
/// `max_streams_per_client`; both are returned when it is dropped.
#[derive(Debug)]
pub struct StreamPermit {
    _permit: OwnedSemaphorePermit,
    _client: Option<ClientSlot>,
}

/// What the accept loop does with a new connection (see
/// [`Admission::admit_connection`]).
#[derive(Debug)]
pub enum ConnectionAdmission {
    /// Serve it, holding the slot for its life.
    Serve(ClientSlot),
    /// Answer its first request with the error, then close it; the slot is
    /// held meanwhile.
    Refuse(ClientSlot, ServiceError),
    /// Close it unanswered.
    Close,
}

/// How many of something each client address holds; addresses holding
/// none are forgotten, so the map is as large as what is held.
#[derive(Debug, Default)]
struct PerClientCount {
    held: Mutex<HashMap<IpAddr, usize>>,
}

impl PerClientCount {
    /// One more for `client`, while it holds fewer than `limit`.
    fn acquire(self: &Arc<Self>, client: IpAddr, limit: usize) -> Option<ClientSlot> {
        // An IPv4 client is one address whether it came over IPv4 or as an
        // IPv4-mapped IPv6 address.
        let client = client.to_canonical();
        let mut held = self.held.lock().unwrap_or_else(|e| e.into_inner());
        let n = held.entry(client).or_insert(0);
        if *n >= limit {
            if *n == 0 {
                held.remove(&client);
            }
            return None;
        }
        *n += 1;
        Some(ClientSlot {
            count: Arc::clone(self),
            client,
        })
    }

    fn release(&self, client: IpAddr) {
        let mut held = self.held.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(n) = held.get_mut(&client) {
            *n -= 1;
            if *n == 0 {
                held.remove(&client);
            }
        }
    }
}

/// One of a client address's slots; returned when dropped.
#[derive(Debug)]
pub struct ClientSlot {
    count: Arc<PerClientCount>,
    client: IpAddr,
}

impl Drop for ClientSlot {
    fn drop(&mut self) {
        self.count.release(self.client);
    }
}

/// One admitted request: its permit, its deadline and its stop signal, and
/// the client address it came from when the transport knows it. Clones
/// share the first three; the permit is returned when the last is dropped.
#[derive(Debug, Clone)]
pub struct Call {
    inner: Arc<CallInner>,
    client: Option<IpAddr>,
}

#[derive(Debug)]
struct CallInner {
    deadline: Instant,
    budget: Duration,
    stop: AtomicBool,
    _permit: OwnedSemaphorePermit,
    _in_flight: InFlight,
}

impl Call {
    /// The same call, from `client`.
    pub fn from_client(mut self, client: Option<IpAddr>) -> Self {
        self.client = client;
        self
    }

    /// The client address the request came from, when known.
    pub fn client(&self) -> Option<IpAddr> {
        self.client
    }

    /// When the request must have been answered.
    pub fn deadline(&self) -> Instant {
        self.inner.deadline
    }

    /// The whole time the request was given, for its timeout error.
    pub fn budget(&self) -> Duration {
        self.inner.budget
    }

    /// The time left before the deadline (zero once past it).
    pub fn remaining(&self) -> Duration {
        self.inner
            .deadline
            .saturating_duration_since(Instant::now())
    }

    /// Asks the request's work to stop at its next check.
    pub fn stop(&self) {
        self.inner.stop.store(true, Ordering::Relaxed);
    }

    /// Whether the work should stop: asked to, or past the deadline.
    pub fn is_stopped(&self) -> bool {
        self.inner.stop.load(Ordering::Relaxed) || Instant::now() >= self.inner.deadline
    }

    /// A guard that [stops](Call::stop) the work when dropped, unless
    /// [disarmed](StopOnDrop::disarm): held by the future that awaits the
    /// work, so that a caller who goes away (the future is dropped) stops it.
    pub fn stop_on_drop(&self) -> StopOnDrop<'_> {
        StopOnDrop {
            call: self,
            armed: true,
        }
    }
}

/// Long computations report to a call, and stop when it says so.
impl Progress for Call {
    fn report(&mut self, _done: u64, _total: u64) {}

    fn should_stop(&self) -> bool {
        self.is_stopped()
    }
}

/// See [`Call::stop_on_drop`].
#[derive(Debug)]
pub struct StopOnDrop<'a> {
    call: &'a Call,
    armed: bool,
}

impl StopOnDrop<'_> {
    /// The work finished: dropping the guard no longer stops anything.
    pub fn disarm(mut self) {
        self.armed = false;
    }
}

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        if self.armed {
            self.call.stop();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn admission(requests: usize) -> Admission {
        Admission::new(requests, 1, 1, Duration::from_secs(30))
    }

    #[test]
    fn requests_beyond_the_limit_are_shed_until_a_call_ends() {
        let metrics = Arc::new(Metrics::default());
        let a = admission(2);
        let first = a.admit(None, &metrics).unwrap();
        let _second = a.admit(None, &metrics).unwrap();
        assert!(matches!(
            a.admit(None, &metrics),
            Err(ServiceError::Overloaded {
                what: "requests",
                limit: 2
            })
        ));
        assert_eq!(metrics.in_flight(), 2);
        // A clone held by running work keeps the permit.
        let work = first.clone();
        drop(first);
        assert!(a.admit(None, &metrics).is_err());
        drop(work);
        assert!(a.admit(None, &metrics).is_ok());
    }

    #[test]
    fn the_client_deadline_is_capped_by_the_server() {
        let metrics = Arc::new(Metrics::default());
        let a = admission(4);
        let short = a.admit(Some(Duration::from_millis(200)), &metrics).unwrap();
        assert_eq!(short.budget(), Duration::from_millis(200));
        let long = a.admit(Some(Duration::from_secs(3600)), &metrics).unwrap();
        assert_eq!(long.budget(), Duration::from_secs(30));
        let past = a.admit(Some(Duration::ZERO), &metrics).unwrap();
        assert!(past.is_stopped());
        assert!(!long.is_stopped());
    }

    #[test]
    fn a_dropped_guard_stops_the_work_unless_disarmed() {
        let metrics = Arc::new(Metrics::default());
        let a = admission(2);
        let call = a.admit(None, &metrics).unwrap();
        call.stop_on_drop().disarm();
        assert!(!call.should_stop());
        drop(call.stop_on_drop());
        assert!(call.should_stop());
    }

    #[test]
    fn streams_and_sessions_have_their_own_limits() {
        let a = admission(1);
        let stream = a.admit_stream(None).unwrap();
        assert!(matches!(
            a.admit_stream(None),
            Err(ServiceError::Overloaded {
                what: "streams",
                ..
            })
        ));
        let _session = a.admit_session().unwrap();
        assert!(matches!(
            a.admit_session(),
            Err(ServiceError::Overloaded {
                what: "sessions",
                ..
            })
        ));
        drop(stream);
        assert!(a.admit_stream(None).is_ok());
    }

    #[test]
    fn one_client_holds_at_most_its_share_of_streams() {
        let a = Admission::new(1, 4, 1, Duration::from_secs(30)).per_client(2, 8);
        let robot: IpAddr = "192.0.2.7".parse().unwrap();
        let other: IpAddr = "192.0.2.8".parse().unwrap();
        let first = a.admit_stream(Some(robot)).unwrap();
        let _second = a.admit_stream(Some(robot)).unwrap();
        assert!(matches!(
            a.admit_stream(Some(robot)),
            Err(ServiceError::ClientLimit {
                what: "streams",
                limit: 2
            })
        ));
        // The same address, mapped into IPv6, is the same client.
        let mapped: IpAddr = "::ffff:192.0.2.7".parse().unwrap();
        assert!(a.admit_stream(Some(mapped)).is_err());
        // Other clients still get the rest of max_streams.
        let _third = a.admit_stream(Some(other)).unwrap();
        let _fourth = a.admit_stream(None).unwrap();
        assert!(matches!(
            a.admit_stream(Some(other)),
            Err(ServiceError::Overloaded {
                what: "streams",
                ..
            })
        ));
        // The robot's first stream ends and another client takes its place
        // in max_streams: the robot is under its own limit, but refused at
        // max_streams.
        drop(first);
        let _fifth = a.admit_stream(None).unwrap();
        assert!(matches!(
            a.admit_stream(Some(robot)),
            Err(ServiceError::Overloaded { .. })
        ));
        // Refused at max_streams, the client's slot came back.
        assert_eq!(a.client_streams.held.lock().unwrap()[&robot], 1);
    }

    #[test]
    fn connections_beyond_a_clients_limit_are_refused_then_closed() {
        let a = Admission::new(1, 1, 1, Duration::from_secs(30)).per_client(1, 2);
        let client: IpAddr = "2001:db8::1".parse().unwrap();
        let served: Vec<_> = (0..2).map(|_| a.admit_connection(client)).collect();
        assert!(
            served
                .iter()
                .all(|c| matches!(c, ConnectionAdmission::Serve(_)))
        );
        let refused: Vec<_> = (0..2).map(|_| a.admit_connection(client)).collect();
        for r in &refused {
            assert!(
                matches!(
                    r,
                    ConnectionAdmission::Refuse(
                        _,
                        ServiceError::ClientLimit {
                            what: "connections",
                            limit: 2
                        }
                    )
                ),
                "{r:?}"
            );
        }
        assert!(matches!(
            a.admit_connection(client),
            ConnectionAdmission::Close
        ));
        drop(refused);
        drop(served);
        assert!(a.client_connections.held.lock().unwrap().is_empty());
        assert!(matches!(
            a.admit_connection(client),
            ConnectionAdmission::Serve(_)
        ));
    }
}

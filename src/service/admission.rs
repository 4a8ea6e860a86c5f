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
//! `max_sessions`) for their whole life.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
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
}

impl Admission {
    /// Permits for `requests` requests at once, `streams` streams and
    /// `sessions` sessions; requests get `request_timeout` at most.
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
        }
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
            inner: Arc::new(CallInner {
                deadline: Instant::now() + budget,
                budget,
                stop: AtomicBool::new(false),
                _permit: permit,
                _in_flight: metrics.begin_request(),
            }),
        })
    }

    /// Admits one more stream, for its whole life.
    ///
    /// # Errors
    /// [`ServiceError::Overloaded`] beyond `max_streams`.
    pub fn admit_stream(&self) -> Result<OwnedSemaphorePermit, ServiceError> {
        Arc::clone(&self.streams)
            .try_acquire_owned()
            .map_err(|_| ServiceError::Overloaded {
                what: "streams",
                limit: self.stream_limit,
            })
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

/// One admitted request: its permit, its deadline and its stop signal.
/// Clones share all three; the permit is returned when the last is dropped.
#[derive(Debug, Clone)]
pub struct Call {
    inner: Arc<CallInner>,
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
        let stream = a.admit_stream().unwrap();
        assert!(matches!(
            a.admit_stream(),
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
        assert!(a.admit_stream().is_ok());
    }
}

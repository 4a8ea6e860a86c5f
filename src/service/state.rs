//! The state every transport shares: configuration, limits, metrics, keys,
//! admission and the service's phase in its life.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::admission::{Admission, Call};
use super::settings::Settings;
use crate::auth::ApiKeys;
use crate::config::Config;
use crate::cursor::KeyRing;
use crate::domain::Limits;
use crate::error::ServiceError;
use crate::metrics::Metrics;

/// Where the service is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Phase {
    /// Serving normally.
    Serving,
    /// Shutting down: readiness fails, everything is still served.
    Draining,
    /// Listeners closing: streams and sessions end with a resume point.
    Closing,
}

/// What every handler shares.
#[derive(Debug, Clone)]
pub struct AppState {
    shared: Arc<Shared>,
}

#[derive(Debug)]
struct Shared {
    config: Config,
    limits: Limits,
    metrics: Arc<Metrics>,
    draining: Arc<AtomicBool>,
    closing: Arc<AtomicBool>,
    admission: Admission,
    keys: Arc<KeyRing>,
    api_keys: Option<Arc<ApiKeys>>,
    /// Shutdown phase, for tasks that wait on it rather than poll.
    phase: tokio::sync::watch::Sender<Phase>,
    openapi: String,
}

impl AppState {
    /// The state of a service running on `settings`, serving `openapi` as
    /// its API description.
    pub fn new(settings: Settings, openapi: String) -> Self {
        let Settings {
            config,
            limits,
            cursor_keys,
            api_keys,
            tls: _,
        } = settings;
        Self {
            shared: Arc::new(Shared {
                limits,
                metrics: Arc::new(Metrics::default()),
                draining: Arc::new(AtomicBool::new(false)),
                closing: Arc::new(AtomicBool::new(false)),
                admission: Admission::new(
                    config.concurrency_limit,
                    config.max_streams,
                    config.max_sessions,
                    config.request_timeout(),
                ),
                keys: Arc::new(cursor_keys),
                api_keys: api_keys.map(Arc::new),
                phase: tokio::sync::watch::Sender::new(Phase::Serving),
                config,
                openapi,
            }),
        }
    }

    /// The API keys, when authentication is on.
    pub fn api_keys(&self) -> Option<&ApiKeys> {
        self.shared.api_keys.as_deref()
    }

    /// The cursor keys.
    pub fn keys(&self) -> &KeyRing {
        &self.shared.keys
    }

    /// The permits and deadlines of requests, streams and sessions.
    pub fn admission(&self) -> &Admission {
        &self.shared.admission
    }

    /// Admits one request (see [`Admission::admit`]), with a client's
    /// deadline when it gave one.
    ///
    /// # Errors
    /// [`ServiceError::Overloaded`] when every request permit is taken.
    pub fn admit(&self, client_timeout: Option<std::time::Duration>) -> Result<Call, ServiceError> {
        self.shared
            .admission
            .admit(client_timeout, &self.shared.metrics)
    }

    /// Admits one more stream: refused while closing, and beyond
    /// `max_streams`. The permit is held for the stream's life.
    ///
    /// # Errors
    /// [`ServiceError::ShuttingDown`] or [`ServiceError::Overloaded`].
    pub fn admit_stream(&self) -> Result<tokio::sync::OwnedSemaphorePermit, ServiceError> {
        if self.is_closing() {
            return Err(ServiceError::ShuttingDown);
        }
        self.shared.admission.admit_stream()
    }

    /// The API description served at `/openapi.json`.
    pub fn openapi(&self) -> &str {
        &self.shared.openapi
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.shared.config
    }

    /// The request limits.
    pub fn limits(&self) -> &Limits {
        &self.shared.limits
    }

    /// The metrics.
    pub fn metrics(&self) -> &Arc<Metrics> {
        &self.shared.metrics
    }

    /// Whether the service is shutting down (readiness fails).
    pub fn is_draining(&self) -> bool {
        self.shared.draining.load(Ordering::Relaxed)
    }

    /// Whether the listeners are closing (streams end, new ones are refused).
    pub fn is_closing(&self) -> bool {
        self.shared.closing.load(Ordering::Relaxed)
    }

    /// A receiver of the shutdown phase.
    pub fn phase(&self) -> tokio::sync::watch::Receiver<Phase> {
        self.shared.phase.subscribe()
    }

    /// The flag streams watch to end early.
    pub(crate) fn closing_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.shared.closing)
    }

    /// First phase of a shutdown: readiness fails; everything is still
    /// served, so requests routed here before load balancers notice succeed.
    pub fn start_draining(&self) {
        self.shared.draining.store(true, Ordering::Relaxed);
        self.shared.phase.send_replace(Phase::Draining);
    }

    /// Second phase: open streams end at their next chunk with a resume
    /// point, and new streams are refused.
    pub fn start_closing(&self) {
        self.shared.draining.store(true, Ordering::Relaxed);
        self.shared.closing.store(true, Ordering::Relaxed);
        self.shared.phase.send_replace(Phase::Closing);
    }
}

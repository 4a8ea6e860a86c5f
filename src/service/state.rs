//! The state every transport shares: configuration, limits, metrics, keys,
//! admission and the service's phase in its life.

use std::net::IpAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::admission::{Admission, Call, ConnectionAdmission, StreamPermit};
use super::budget::WorkBudget;
use super::contours::SharedContours;
use super::settings::Settings;
use crate::auth::ApiKeys;
use crate::config::Config;
use crate::cursor::KeyRing;
use crate::domain::Limits;
use crate::error::ServiceError;
use crate::metrics::{Metrics, PerClient};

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
    budget: WorkBudget,
    keys: Arc<KeyRing>,
    api_keys: Option<Arc<ApiKeys>>,
    /// One copy of each contour among the sessions patrolling it.
    contours: SharedContours,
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
                )
                .per_client(
                    config.max_streams_per_client,
                    config.max_connections_per_client,
                ),
                budget: WorkBudget::new(config.heavy_workers(), config.heavy_queue()),
                keys: Arc::new(cursor_keys),
                api_keys: api_keys.map(Arc::new),
                contours: SharedContours::default(),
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

    /// The contours live sessions share.
    pub fn contours(&self) -> &SharedContours {
        &self.shared.contours
    }

    /// The cursor keys.
    pub fn keys(&self) -> &KeyRing {
        &self.shared.keys
    }

    /// The workers heavy work runs on, admitted by cost.
    pub fn budget(&self) -> &WorkBudget {
        &self.shared.budget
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

    /// Admits one more stream for `call`: refused while closing, beyond
    /// its client's `max_streams_per_client` (counted in the metrics), and
    /// beyond `max_streams`. The permit is held for the stream's life.
    ///
    /// # Errors
    /// [`ServiceError::ShuttingDown`], [`ServiceError::ClientLimit`] or
    /// [`ServiceError::Overloaded`].
    pub fn admit_stream(&self, call: &Call) -> Result<StreamPermit, ServiceError> {
        if self.is_closing() {
            return Err(ServiceError::ShuttingDown);
        }
        let admitted = self.shared.admission.admit_stream(call.client());
        if let Err(ServiceError::ClientLimit { limit, .. }) = &admitted {
            self.shared
                .metrics
                .add_client_limit_refusal(PerClient::Streams);
            tracing::debug!(
                client = ?call.client(),
                max_streams_per_client = limit,
                "stream refused: its client holds max_streams_per_client"
            );
        }
        admitted
    }

    /// What to do with a new HTTP connection from `client` (see
    /// [`Admission::admit_connection`]); refusals are counted in the
    /// metrics.
    pub fn admit_connection(&self, client: IpAddr) -> ConnectionAdmission {
        let admitted = self.shared.admission.admit_connection(client);
        if !matches!(admitted, ConnectionAdmission::Serve(_)) {
            self.shared
                .metrics
                .add_client_limit_refusal(PerClient::Connections);
            tracing::debug!(
                %client,
                max_connections_per_client = self.shared.config.max_connections_per_client,
                "connection refused: its client holds max_connections_per_client"
            );
        }
        admitted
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

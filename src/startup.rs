//! Start-up and shutdown: bind, serve, drain.
//!
//! [`Application::build`] binds the listener (port 0 picks a free one) and
//! reports the real address; [`Application::run_until`] serves until the
//! given future resolves, then drains in two phases. First readiness fails
//! while everything is still served, for `drain_delay_ms`, so that load
//! balancers stop routing here before anything is refused. Then the listener
//! closes, in-flight requests finish, and open streams end at their next
//! chunk with a resume point (an endless stream would never finish by
//! itself); connections still open `request_timeout_ms` later are dropped.

use std::future::Future;
use std::net::SocketAddr;

use anyhow::Context as _;
use axum::Router;
use tokio::net::TcpListener;
use tokio::sync::oneshot;

use crate::config::Config;
use crate::http::{self, AppState};

/// The service, bound and ready to run.
#[derive(Debug)]
pub struct Application {
    listener: TcpListener,
    local_addr: SocketAddr,
    router: Router,
    state: AppState,
    config: Config,
}

impl Application {
    /// Binds `config.http_addr`.
    ///
    /// # Errors
    /// When the address cannot be bound.
    pub async fn build(config: Config) -> anyhow::Result<Self> {
        let listener = TcpListener::bind(config.http_addr)
            .await
            .with_context(|| format!("binding {}", config.http_addr))?;
        let local_addr = listener.local_addr().context("reading the bound address")?;
        let (router, state) = http::app(&config);
        Ok(Self {
            listener,
            local_addr,
            router,
            state,
            config,
        })
    }

    /// The address actually bound.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The shared state (metrics, draining flag), for embedding and tests.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// Serves until `shutdown` resolves, then drains gracefully.
    ///
    /// # Errors
    /// When the server fails.
    pub async fn run_until(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> anyhow::Result<()> {
        let Self {
            listener,
            local_addr,
            router,
            state,
            config,
        } = self;
        tracing::info!(%local_addr, "serving HTTP");
        let (stopped_accepting, accepting_ended) = oneshot::channel::<()>();
        let drain_delay = config.drain_delay();
        let signal = async move {
            shutdown.await;
            tracing::info!(
                drain_delay_ms = drain_delay.as_millis() as u64,
                "shutting down: draining"
            );
            state.start_draining();
            tokio::time::sleep(drain_delay).await;
            tracing::info!("closing the listener; ending open streams");
            state.start_closing();
            let _ = stopped_accepting.send(());
        };
        let server = axum::serve(listener, router).with_graceful_shutdown(signal);
        let grace = config.request_timeout();
        tokio::select! {
            served = server => served.context("serving HTTP")?,
            () = async {
                if accepting_ended.await.is_ok() {
                    tokio::time::sleep(grace).await;
                } else {
                    std::future::pending::<()>().await;
                }
            } => {
                tracing::warn!(grace_ms = grace.as_millis() as u64, "connections still open after the grace period; closing them");
            }
        }
        tracing::info!("stopped");
        Ok(())
    }
}

/// Resolves on Ctrl-C or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::error!(error = %e, "cannot listen for Ctrl-C");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                tracing::error!(error = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => tracing::info!("Ctrl-C received"),
        () = terminate => tracing::info!("SIGTERM received"),
    }
}

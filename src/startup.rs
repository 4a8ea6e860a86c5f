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
//! A client that takes longer than `header_timeout_ms` to send its headers
//! is disconnected. With TLS (see [`crate::tls`]) each connection's handshake
//! runs in its own task, within the same limit.

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::{GracefulShutdown, Watcher};
use hyper_util::service::TowerToHyperService;
use tokio::net::{TcpListener, TcpStream};
use tower::ServiceExt as _;

use crate::config::Config;
use crate::http;
use crate::metrics::{Listener, Metrics};
use crate::service::{AppState, Settings};
use crate::tls::{ClientCertified, Tls};

/// The service, bound and ready to run.
#[derive(Debug)]
pub struct Application {
    listener: TcpListener,
    local_addr: SocketAddr,
    grpc_listener: TcpListener,
    grpc_addr: SocketAddr,
    router: Router,
    state: AppState,
    config: Config,
    tls: Option<Arc<Tls>>,
}

impl Application {
    /// Parses `config` into the runtime types ([`Settings::parse`]: TLS, API
    /// keys, cursor keys, chaos secrets, limits), then binds
    /// `config.http_addr` and `config.grpc_addr`.
    ///
    /// # Errors
    /// Every configuration problem at once (each error names its setting),
    /// or an address that cannot be bound.
    pub async fn build(config: Config) -> anyhow::Result<Self> {
        let settings = Settings::parse(config)?;
        let tls = settings.tls.clone();
        let config = settings.config.clone();
        let listener = TcpListener::bind(config.http_addr)
            .await
            .with_context(|| format!("binding {}", config.http_addr))?;
        let local_addr = listener.local_addr().context("reading the bound address")?;
        let grpc_listener = TcpListener::bind(config.grpc_addr)
            .await
            .with_context(|| format!("binding {}", config.grpc_addr))?;
        let grpc_addr = grpc_listener
            .local_addr()
            .context("reading the bound gRPC address")?;
        let (router, state) = http::app(settings);
        Ok(Self {
            listener,
            local_addr,
            grpc_listener,
            grpc_addr,
            router,
            state,
            config,
            tls,
        })
    }

    /// The HTTP address actually bound.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The gRPC address actually bound.
    pub fn grpc_addr(&self) -> SocketAddr {
        self.grpc_addr
    }

    /// The shared state (metrics, draining flag), for embedding and tests.
    pub fn state(&self) -> &AppState {
        &self.state
    }

    /// Serves until `shutdown` resolves, then drains gracefully.
    ///
    /// # Errors
    /// None in practice: failed accepts are logged and retried.
    pub async fn run_until(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> anyhow::Result<()> {
        let Self {
            listener,
            local_addr,
            grpc_listener,
            grpc_addr: _,
            router,
            state,
            config,
            tls,
        } = self;
        match &tls {
            None => tracing::info!("TLS off: both listeners speak plain text"),
            Some(tls) => tracing::info!(
                cert = %config.tls_cert,
                chain = tls.chain_len(),
                client_certificates = tls.client_auth().map_or("off".to_owned(), |a| a.to_string()),
                client_ca = %config.tls_client_ca,
                client_ca_certificates = tls.client_roots(),
                "TLS on both listeners"
            ),
        }
        let grpc = tokio::spawn(crate::grpc::serve(
            grpc_listener,
            state.clone(),
            tls.clone(),
        ));
        let metrics = Arc::clone(state.metrics());
        tracing::info!(%local_addr, tls = tls.is_some(), "serving HTTP");
        let drain_delay = config.drain_delay();
        let drained = async move {
            shutdown.await;
            tracing::info!(
                drain_delay_ms = drain_delay.as_millis() as u64,
                "shutting down: draining"
            );
            state.start_draining();
            tokio::time::sleep(drain_delay).await;
            tracing::info!("closing the listener; ending open streams");
            state.start_closing();
        };
        tokio::pin!(drained);

        // HTTP/1.1 with a timer, so that a client that never finishes its
        // headers is disconnected (axum::serve sets none).
        let mut http1 = hyper::server::conn::http1::Builder::new();
        http1
            .timer(TokioTimer::new())
            .header_read_timeout(config.header_timeout());
        let graceful = GracefulShutdown::new();
        loop {
            tokio::select! {
                () = &mut drained => break,
                accepted = listener.accept() => match accepted {
                    Ok((stream, peer)) => {
                        // Small NDJSON chunks go out at once.
                        let _ = stream.set_nodelay(true);
                        // Watched from now, so that a shutdown waits for
                        // a TLS handshake (bounded) too.
                        let watcher = graceful.watcher();
                        match &tls {
                            None => {
                                let connection = serve_http1(
                                    stream,
                                    peer,
                                    false,
                                    http1.clone(),
                                    router.clone(),
                                    watcher,
                                );
                                tokio::spawn(connection);
                            }
                            Some(tls) => {
                                tokio::spawn(serve_tls_connection(
                                    Arc::clone(tls),
                                    stream,
                                    peer,
                                    http1.clone(),
                                    router.clone(),
                                    watcher,
                                    Arc::clone(&metrics),
                                ));
                            }
                        }
                    }
                    Err(e) => {
                        // Out of file descriptors, most likely: back off
                        // rather than spin.
                        tracing::warn!(error = %e, "accepting a connection failed");
                        tokio::time::sleep(Duration::from_millis(50)).await;
                    }
                },
            }
        }
        drop(listener);
        let grace = config.request_timeout();
        tokio::select! {
            () = graceful.shutdown() => {}
            () = tokio::time::sleep(grace) => {
                tracing::warn!(grace_ms = grace.as_millis() as u64, "connections still open after the grace period; closing them");
            }
        }
        // gRPC calls end at the closing phase (streams and sessions stop at
        // their next batch); the server returns once they have.
        match tokio::time::timeout(grace, grpc).await {
            Ok(Ok(served)) => served?,
            Ok(Err(e)) => anyhow::bail!("the gRPC server task failed: {e}"),
            Err(_) => tracing::warn!(
                grace_ms = grace.as_millis() as u64,
                "gRPC calls still open after the grace period; closing them"
            ),
        }
        tracing::info!("stopped");
        Ok(())
    }
}

/// Serves one connection of the HTTP listener over TLS: the handshake (in
/// this task, so that the accept loop never waits for one), then HTTP/1.1,
/// its requests marked [`ClientCertified`] when the client presented a
/// certificate.
async fn serve_tls_connection(
    tls: Arc<Tls>,
    stream: TcpStream,
    peer: SocketAddr,
    http1: hyper::server::conn::http1::Builder,
    router: Router,
    watcher: Watcher,
    metrics: Arc<Metrics>,
) {
    let Some(stream) = tls.accept(Listener::Http, stream, peer, &metrics).await else {
        return;
    };
    let certified = crate::tls::has_client_certificate(&stream);
    serve_http1(stream, peer, certified, http1, router, watcher).await;
}

/// Serves HTTP/1.1 on one connection of the HTTP listener, plain or past
/// its TLS handshake, until the client closes it or the graceful shutdown
/// behind `watcher` does; its requests are marked [`ClientCertified`] when
/// `certified`. Plain connections take the same (then empty) marking step,
/// one closure call a request, so that both kinds are served by one type.
async fn serve_http1<I>(
    io: I,
    peer: SocketAddr,
    certified: bool,
    http1: hyper::server::conn::http1::Builder,
    router: Router,
    watcher: Watcher,
) where
    I: tokio::io::AsyncRead + tokio::io::AsyncWrite + Unpin + Send + 'static,
{
    let router = router.map_request(move |mut req: axum::http::Request<Incoming>| {
        if certified {
            req.extensions_mut().insert(ClientCertified);
        }
        req
    });
    let service = TowerToHyperService::new(router);
    let connection = watcher.watch(http1.serve_connection(TokioIo::new(io), service));
    if let Err(e) = connection.await {
        tracing::debug!(error = %e, %peer, "connection ended with an error");
    }
}

/// The OpenAPI document of the HTTP API the service serves, generated from
/// its handlers and wire types (`patrol openapi` prints it).
pub fn openapi_document() -> utoipa::openapi::OpenApi {
    http::openapi_document()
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

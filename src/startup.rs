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
//! is disconnected, and so is one on whose connection nothing could be
//! written for `write_timeout_ms` (it stopped reading a response or a
//! stream). With TLS (see [`crate::tls`]) each connection's handshake runs
//! in its own task, within the header limit. Each client address holds at
//! most `max_connections_per_client` connections; the next ones are
//! answered 429 and closed (see
//! [`crate::service::Admission::admit_connection`]).

use std::future::Future;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;

use anyhow::Context as _;
use axum::Router;
use axum::extract::ConnectInfo;
use axum::response::IntoResponse as _;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::{GracefulShutdown, Watcher};
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tower::ServiceExt as _;

use crate::config::Config;
use crate::http;
use crate::metrics::{Listener, Metrics, Stalled};
use crate::service::admission::{ClientSlot, ConnectionAdmission};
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
        let accepting = state.clone();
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
        // A connection over its client's limit: one answer, then closed.
        let mut refusal = http1.clone();
        refusal.keep_alive(false);
        let graceful = GracefulShutdown::new();
        loop {
            tokio::select! {
                () = &mut drained => break,
                accepted = listener.accept() => match accepted {
                    Ok((stream, peer)) => {
                        let (slot, http1, router) = match accepting.admit_connection(peer.ip()) {
                            ConnectionAdmission::Serve(slot) => (slot, http1.clone(), router.clone()),
                            ConnectionAdmission::Refuse(slot, e) => {
                                let refuse = Router::new().fallback(move || {
                                    let e = e.clone();
                                    async move { e.into_response() }
                                });
                                (slot, refusal.clone(), refuse)
                            }
                            ConnectionAdmission::Close => continue,
                        };
                        // Small NDJSON chunks go out at once.
                        let _ = stream.set_nodelay(true);
                        // Watched from now, so that a shutdown waits for
                        // a TLS handshake (bounded) too.
                        let watcher = graceful.watcher();
                        let connection = Connection {
                            peer,
                            slot,
                            http1,
                            router,
                            watcher,
                            write_timeout: config.write_timeout(),
                            metrics: Arc::clone(&metrics),
                        };
                        match &tls {
                            None => {
                                tokio::spawn(connection.serve(stream, false));
                            }
                            Some(tls) => {
                                tokio::spawn(serve_tls_connection(Arc::clone(tls), stream, connection));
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
async fn serve_tls_connection(tls: Arc<Tls>, stream: TcpStream, connection: Connection) {
    let Some(stream) = tls
        .accept(Listener::Http, stream, connection.peer, &connection.metrics)
        .await
    else {
        return;
    };
    let certified = crate::tls::has_client_certificate(&stream);
    connection.serve(stream, certified).await;
}

/// One accepted connection of the HTTP listener and what serves it.
struct Connection {
    peer: SocketAddr,
    /// Its place in its client's `max_connections_per_client`.
    slot: ClientSlot,
    http1: hyper::server::conn::http1::Builder,
    router: Router,
    watcher: Watcher,
    write_timeout: Duration,
    metrics: Arc<Metrics>,
}

impl Connection {
    /// Serves HTTP/1.1 on the connection, plain or past its TLS handshake,
    /// until the client closes it, lets a write wait for `write_timeout`,
    /// or the graceful shutdown behind the watcher closes it. Its requests
    /// carry the client's address as [`ConnectInfo`], and are marked
    /// [`ClientCertified`] when `certified`. Plain connections take the
    /// same (then empty) marking step, one closure call a request, so that
    /// both kinds are served by one type.
    async fn serve<I>(self, io: I, certified: bool)
    where
        I: AsyncRead + AsyncWrite + Unpin + Send + 'static,
    {
        let Self {
            peer,
            slot,
            http1,
            router,
            watcher,
            write_timeout,
            metrics,
        } = self;
        let router = router.map_request(move |mut req: axum::http::Request<Incoming>| {
            req.extensions_mut().insert(ConnectInfo(peer));
            if certified {
                req.extensions_mut().insert(ClientCertified);
            }
            req
        });
        let service = TowerToHyperService::new(router);
        let io = WriteProgress::new(io, write_timeout, peer, metrics);
        let connection = watcher.watch(http1.serve_connection(TokioIo::new(io), service));
        if let Err(e) = connection.await {
            tracing::debug!(error = %e, %peer, "connection ended with an error");
        }
        drop(slot);
    }
}

/// A connection's I/O whose writes fail once the client has let one wait
/// for `timeout`: a client that stops reading a response or a stream (its
/// receive window full) is disconnected, which drops the response and with
/// it whatever the response holds. Any byte written starts the wait anew.
struct WriteProgress<I> {
    io: I,
    timeout: Duration,
    /// When the pending write gives up; armed while writes are pending.
    give_up: Pin<Box<tokio::time::Sleep>>,
    waiting: bool,
    peer: SocketAddr,
    metrics: Arc<Metrics>,
}

impl<I> WriteProgress<I> {
    fn new(io: I, timeout: Duration, peer: SocketAddr, metrics: Arc<Metrics>) -> Self {
        Self {
            io,
            timeout,
            give_up: Box::pin(tokio::time::sleep(timeout)),
            waiting: false,
            peer,
            metrics,
        }
    }

    /// `polled`, a write's outcome, unless it is still pending past the
    /// timeout.
    fn within<T>(
        &mut self,
        cx: &mut Context<'_>,
        polled: Poll<std::io::Result<T>>,
    ) -> Poll<std::io::Result<T>> {
        if polled.is_ready() {
            self.waiting = false;
            return polled;
        }
        if !self.waiting {
            self.waiting = true;
            let deadline = tokio::time::Instant::now() + self.timeout;
            self.give_up.as_mut().reset(deadline);
        }
        match self.give_up.as_mut().poll(cx) {
            Poll::Pending => Poll::Pending,
            Poll::Ready(()) => {
                self.metrics.add_write_timeout(Stalled::Connection);
                tracing::info!(
                    peer = %self.peer,
                    write_timeout_ms = self.timeout.as_millis() as u64,
                    "connection closed: the client took nothing for write_timeout_ms"
                );
                Poll::Ready(Err(std::io::Error::new(
                    std::io::ErrorKind::TimedOut,
                    "the client took nothing for write_timeout_ms",
                )))
            }
        }
    }
}

impl<I: AsyncRead + Unpin> AsyncRead for WriteProgress<I> {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.get_mut().io).poll_read(cx, buf)
    }
}

impl<I: AsyncWrite + Unpin> AsyncWrite for WriteProgress<I> {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        let this = self.get_mut();
        let polled = Pin::new(&mut this.io).poll_write(cx, buf);
        this.within(cx, polled)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        let this = self.get_mut();
        let polled = Pin::new(&mut this.io).poll_write_vectored(cx, bufs);
        this.within(cx, polled)
    }

    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let this = self.get_mut();
        let polled = Pin::new(&mut this.io).poll_flush(cx);
        this.within(cx, polled)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let this = self.get_mut();
        let polled = Pin::new(&mut this.io).poll_shutdown(cx);
        this.within(cx, polled)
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

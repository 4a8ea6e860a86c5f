//! TLS on both listeners, and client certificates (mTLS) for robot gateways.
//!
//! One certificate chain and key (`tls_cert`, `tls_key`) serve both
//! listeners, with the ring provider. The two rustls configurations differ
//! only in ALPN: `http/1.1` on the HTTP listener, `h2` on the gRPC one.
//!
//! Handshakes run in each connection's own task, never in an accept loop, and
//! are bounded by `header_timeout_ms`: a client that opens a connection and
//! never completes a handshake is dropped. Failed handshakes are logged at
//! debug level (they are the client's problem, and anyone can cause them) and
//! counted in `patrol_tls_handshake_failures_total`.
//!
//! With `tls_client_ca`, client certificates are verified against those CAs.
//! With `tls_client_auth = required` the handshake fails without one. With
//! `optional` a connection without one is accepted, since Kubernetes probes
//! and load-balancer health checks cannot present a certificate; the HTTP and
//! gRPC authentication layers then refuse it every route except those that
//! `auth_exempt_health` exempts from API keys. A certificate that is
//! presented must verify in either mode, or the handshake fails.

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use rustls::RootCertStore;
use rustls::pki_types::pem::PemObject as _;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use rustls::server::WebPkiClientVerifier;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Semaphore, mpsc, watch};
use tokio_rustls::TlsAcceptor;
use tokio_rustls::server::TlsStream;
use tokio_stream::wrappers::ReceiverStream;

use crate::config::{ClientAuth, Config, ConfigError};
use crate::metrics::{Listener, Metrics};
use crate::service::Phase;

/// The TLS side of both listeners, built once at start-up.
#[derive(Clone)]
pub struct Tls {
    http: TlsAcceptor,
    grpc: TlsAcceptor,
    client_auth: Option<ClientAuth>,
    handshake_timeout: Duration,
    /// Permits for handshakes in progress (`tls_max_handshakes`).
    handshakes: Arc<Semaphore>,
    certificates: usize,
    client_roots: usize,
}

impl std::fmt::Debug for Tls {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tls")
            .field("client_auth", &self.client_auth)
            .field("handshake_timeout", &self.handshake_timeout)
            .field("certificates", &self.certificates)
            .field("client_roots", &self.client_roots)
            .finish_non_exhaustive()
    }
}

/// A request extension on HTTP requests whose TLS connection presented a
/// client certificate that verified against `tls_client_ca`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClientCertified;

impl Tls {
    /// The TLS configuration the settings describe; `Ok(None)` when
    /// `tls_cert`, `tls_key` and `tls_client_ca` are all empty (plain text).
    ///
    /// # Errors
    /// [`ConfigError::Missing`] when `tls_cert` or `tls_key` is set without
    /// the other, or `tls_client_ca` without them; [`ConfigError::Unusable`],
    /// naming the setting and its file, when a file cannot be read, holds no
    /// PEM section of the right kind, or the key does not match the
    /// certificate.
    pub fn from_config(config: &Config) -> Result<Option<Self>, ConfigError> {
        let (cert, key, ca) = (
            config.tls_cert.as_str(),
            config.tls_key.as_str(),
            config.tls_client_ca.as_str(),
        );
        // `optional` relaxes a verification that only `tls_client_ca` turns
        // on: alone it would leave every route open to connections without
        // a certificate while the operator believes them guarded.
        if ca.is_empty() && config.tls_client_auth == ClientAuth::Optional {
            return Err(ConfigError::Missing {
                name: "tls_client_ca",
                needed_by: "tls_client_auth",
            });
        }
        match (cert.is_empty(), key.is_empty()) {
            (true, true) if ca.is_empty() => return Ok(None),
            (true, true) => {
                return Err(ConfigError::Missing {
                    name: "tls_cert",
                    needed_by: "tls_client_ca",
                });
            }
            (false, true) => {
                return Err(ConfigError::Missing {
                    name: "tls_key",
                    needed_by: "tls_cert",
                });
            }
            (true, false) => {
                return Err(ConfigError::Missing {
                    name: "tls_cert",
                    needed_by: "tls_key",
                });
            }
            (false, false) => {}
        }
        let chain = certificates("tls_cert", cert)?;
        let key_der = private_key(key)?;
        let provider = provider();

        let (verifier, client_auth, client_roots) = if ca.is_empty() {
            (None, None, 0)
        } else {
            let mut roots = RootCertStore::empty();
            for der in certificates("tls_client_ca", ca)? {
                roots
                    .add(der)
                    .map_err(|e| unusable("tls_client_ca", ca, e))?;
            }
            let client_roots = roots.len();
            let builder =
                WebPkiClientVerifier::builder_with_provider(Arc::new(roots), Arc::clone(&provider));
            let builder = match config.tls_client_auth {
                ClientAuth::Required => builder,
                ClientAuth::Optional => builder.allow_unauthenticated(),
            };
            let verifier = builder
                .build()
                .map_err(|e| unusable("tls_client_ca", ca, e))?;
            (Some(verifier), Some(config.tls_client_auth), client_roots)
        };

        let server_config = |alpn: &[u8]| -> Result<rustls::ServerConfig, ConfigError> {
            let builder = rustls::ServerConfig::builder_with_provider(Arc::clone(&provider))
                .with_safe_default_protocol_versions()
                .map_err(|e| unusable("tls_cert", cert, e))?;
            let builder = match &verifier {
                Some(v) => builder.with_client_cert_verifier(Arc::clone(v)),
                None => builder.with_no_client_auth(),
            };
            let mut server = builder
                .with_single_cert(chain.clone(), key_der.clone_key())
                .map_err(|e| match e {
                    rustls::Error::InconsistentKeys(_) => ConfigError::Unusable {
                        name: "tls_key",
                        path: key.to_owned(),
                        detail: format!("the key does not match the certificate in {cert}"),
                    },
                    rustls::Error::InvalidCertificate(_)
                    | rustls::Error::NoCertificatesPresented => unusable("tls_cert", cert, e),
                    other => unusable("tls_key", key, other),
                })?;
            server.alpn_protocols = vec![alpn.to_vec()];
            Ok(server)
        };
        Ok(Some(Self {
            http: TlsAcceptor::from(Arc::new(server_config(b"http/1.1")?)),
            grpc: TlsAcceptor::from(Arc::new(server_config(b"h2")?)),
            client_auth,
            handshake_timeout: config.header_timeout(),
            handshakes: Arc::new(Semaphore::new(config.tls_max_handshakes)),
            certificates: chain.len(),
            client_roots,
        }))
    }

    /// Whether, and how, client certificates are verified; `None` without
    /// `tls_client_ca`.
    pub fn client_auth(&self) -> Option<ClientAuth> {
        self.client_auth
    }

    /// Certificates in the served chain.
    pub fn chain_len(&self) -> usize {
        self.certificates
    }

    /// CA certificates trusted for client certificates.
    pub fn client_roots(&self) -> usize {
        self.client_roots
    }

    /// Runs the server side of a handshake on `stream`, within the handshake
    /// time limit. `None` when it fails or takes too long: the failure is
    /// logged and counted before the connection closes, so that a client
    /// that sees the connection close can already read the count. A
    /// connection closed before its first byte (a TCP probe, a load
    /// balancer's check) attempted no handshake and is not counted.
    pub async fn accept(
        &self,
        listener: Listener,
        stream: TcpStream,
        peer: SocketAddr,
        metrics: &Metrics,
    ) -> Option<TlsStream<TcpStream>> {
        let acceptor = match listener {
            Listener::Http => &self.http,
            Listener::Grpc => &self.grpc,
        };
        let Ok(_permit) = Arc::clone(&self.handshakes).try_acquire_owned() else {
            tracing::debug!(
                %peer,
                listener = listener.as_str(),
                "too many TLS handshakes in progress (tls_max_handshakes); closing the connection"
            );
            metrics.add_tls_handshake_failure(listener);
            return None;
        };
        let handshake = async {
            let mut first = [0u8; 1];
            if matches!(stream.peek(&mut first).await, Ok(0)) {
                return Handshake::ClosedFirst;
            }
            match acceptor.accept(stream).into_fallible().await {
                Ok(tls) => Handshake::Done(Box::new(tls)),
                Err((e, stream)) => Handshake::Failed(e, stream),
            }
        };
        match tokio::time::timeout(self.handshake_timeout, handshake).await {
            Ok(Handshake::Done(tls)) => Some(*tls),
            Ok(Handshake::ClosedFirst) => {
                tracing::debug!(%peer, listener = listener.as_str(), "connection closed before a TLS handshake");
                None
            }
            Ok(Handshake::Failed(e, stream)) => {
                tracing::debug!(error = %e, %peer, listener = listener.as_str(), "TLS handshake failed");
                metrics.add_tls_handshake_failure(listener);
                drop(stream);
                None
            }
            Err(_) => {
                tracing::debug!(
                    %peer,
                    listener = listener.as_str(),
                    timeout_ms = self.handshake_timeout.as_millis() as u64,
                    "TLS handshake timed out"
                );
                metrics.add_tls_handshake_failure(listener);
                None
            }
        }
    }

    /// The gRPC listener's connections, each after its handshake, for
    /// `tonic`'s `serve_with_incoming_shutdown`. The listener is accepted
    /// from until the service starts closing or the stream is dropped.
    pub fn incoming(
        &self,
        listener: TcpListener,
        metrics: Arc<Metrics>,
        mut phase: watch::Receiver<Phase>,
    ) -> ReceiverStream<Result<TlsStream<TcpStream>, Infallible>> {
        // A handshake done while the server is not yet taking connections
        // waits here; the bound only limits how many wait.
        let (tx, rx) = mpsc::channel(64);
        let tls = self.clone();
        tokio::spawn(async move {
            loop {
                tokio::select! {
                    () = closing(&mut phase) => break,
                    () = tx.closed() => break,
                    accepted = listener.accept() => match accepted {
                        Ok((stream, peer)) => {
                            // Small gRPC frames go out at once.
                            let _ = stream.set_nodelay(true);
                            let (tls, tx, metrics) = (tls.clone(), tx.clone(), Arc::clone(&metrics));
                            let mut phase = phase.clone();
                            tokio::spawn(async move {
                                if let Some(stream) = tls.accept(Listener::Grpc, stream, peer, &metrics).await {
                                    // Once the service is closing, the server
                                    // takes no more connections: close this
                                    // one rather than leave it waiting.
                                    tokio::select! {
                                        () = closing(&mut phase) => {}
                                        _ = tx.send(Ok(stream)) => {}
                                    }
                                }
                            });
                        }
                        Err(e) => {
                            tracing::warn!(error = %e, "accepting a gRPC connection failed");
                            tokio::time::sleep(Duration::from_millis(50)).await;
                        }
                    },
                }
            }
        });
        ReceiverStream::new(rx)
    }
}

/// How a handshake ended, short of its time limit.
enum Handshake {
    Done(Box<TlsStream<TcpStream>>),
    /// The peer closed the connection before sending anything.
    ClosedFirst,
    /// The stream is kept until the failure is counted.
    Failed(std::io::Error, TcpStream),
}

async fn closing(phase: &mut watch::Receiver<Phase>) {
    // The guard `wait_for` returns is not `Send`: dropped here, not held.
    let _ = phase.wait_for(|p| *p == Phase::Closing).await;
}

/// The ring provider with its default cipher suites and key exchanges.
/// rustls deprecates it only because ring has no post-quantum key exchange;
/// the alternative, aws-lc-rs, needs a C and assembler toolchain to build.
#[allow(deprecated)]
fn provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

/// Whether the connection presented a client certificate (which, being
/// accepted, verified).
pub fn has_client_certificate(stream: &TlsStream<TcpStream>) -> bool {
    stream
        .get_ref()
        .1
        .peer_certificates()
        .is_some_and(|certs| !certs.is_empty())
}

/// Whether requests on connections without a client certificate must be
/// refused outside the exempt routes: client certificates are verified and
/// optional.
pub fn certificate_checked_per_request(config: &Config) -> bool {
    !config.tls_client_ca.is_empty() && config.tls_client_auth == ClientAuth::Optional
}

fn unusable(name: &'static str, path: &str, detail: impl std::fmt::Display) -> ConfigError {
    ConfigError::Unusable {
        name,
        path: path.to_owned(),
        detail: detail.to_string(),
    }
}

fn read(name: &'static str, path: &str) -> Result<Vec<u8>, ConfigError> {
    std::fs::read(path).map_err(|e| unusable(name, path, format!("cannot read it: {e}")))
}

/// Every `CERTIFICATE` section of a PEM file; at least one.
fn certificates(
    name: &'static str,
    path: &str,
) -> Result<Vec<CertificateDer<'static>>, ConfigError> {
    let pem = read(name, path)?;
    let certs = CertificateDer::pem_slice_iter(&pem)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| unusable(name, path, format!("not PEM: {e}")))?;
    if certs.is_empty() {
        return Err(unusable(
            name,
            path,
            "no PEM `CERTIFICATE` section in the file",
        ));
    }
    Ok(certs)
}

/// The first private key of a PEM file.
fn private_key(path: &str) -> Result<PrivateKeyDer<'static>, ConfigError> {
    let pem = read("tls_key", path)?;
    PrivateKeyDer::from_pem_slice(&pem).map_err(|e| match e {
        rustls::pki_types::pem::Error::NoItemsFound => unusable(
            "tls_key",
            path,
            "no PEM private key (`PRIVATE KEY`, `RSA PRIVATE KEY` or `EC PRIVATE KEY`) in the file",
        ),
        other => unusable("tls_key", path, format!("not PEM: {other}")),
    })
}

//! TLS on both listeners, client certificates required or optional, TLS with
//! API keys, and the configuration errors of bad TLS files. Every certificate
//! is generated here (a CA, the server's, a robot gateway's, and another CA's
//! with its own client), written to a fresh directory for the run.

mod common;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::{TestApp, grpc_plan};
use http_body_util::{BodyExt as _, Full};
use hyper::body::Bytes;
use hyper_util::rt::TokioIo;
use patrol::config::{ClientAuth, ConfigError};
use patrol::grpc::pb;
use patrol::{Application, Config};
use pb::patrol_planner_client::PatrolPlannerClient;
use rcgen::{
    BasicConstraints, CertificateParams, CertifiedIssuer, DnType, ExtendedKeyUsagePurpose, IsCa,
    KeyPair, KeyUsagePurpose,
};
use rustls::pki_types::pem::PemObject as _;
use rustls::pki_types::{CertificateDer, PrivateKeyDer, ServerName};
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
use tokio::net::TcpStream;
use tonic::Code;
use tonic::metadata::MetadataValue;
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Identity};
use tonic_health::pb::HealthCheckRequest;
use tonic_health::pb::health_client::HealthClient;

const KEYS: &str = "5:AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8=";

/// A certificate and its key, in PEM.
#[derive(Clone)]
struct Pem {
    cert: String,
    key: String,
}

/// The certificates of a run, and the directory holding them as files.
struct Pki {
    dir: PathBuf,
    ca: String,
    other_ca: String,
    server: Pem,
    /// A robot gateway's certificate, signed by `ca`.
    gateway: Pem,
    /// A client certificate signed by `other_ca`.
    stranger: Pem,
}

impl Pki {
    fn new() -> Self {
        static RUN: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "patrol-tls-{}-{}",
            std::process::id(),
            RUN.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let ca = authority("patrol test CA");
        let other = authority("another CA");
        let pki = Self {
            server: leaf(
                &ca,
                "patrol",
                &["localhost", "127.0.0.1", "::1"],
                ExtendedKeyUsagePurpose::ServerAuth,
            ),
            gateway: leaf(
                &ca,
                "gateway-a",
                &["gateway-a.fleet.example"],
                ExtendedKeyUsagePurpose::ClientAuth,
            ),
            stranger: leaf(
                &other,
                "gateway-x",
                &["gateway-x.example"],
                ExtendedKeyUsagePurpose::ClientAuth,
            ),
            ca: ca.pem(),
            other_ca: other.pem(),
            dir,
        };
        pki.write("ca.pem", &pki.ca);
        pki.write("server.pem", &pki.server.cert);
        pki.write("server.key", &pki.server.key);
        pki
    }

    fn path(&self, name: &str) -> String {
        self.dir.join(name).display().to_string()
    }

    fn write(&self, name: &str, text: &str) -> String {
        std::fs::write(self.dir.join(name), text).unwrap();
        self.path(name)
    }

    /// TLS on, without client certificates.
    fn serve_tls(&self, config: &mut Config) {
        config.tls_cert = self.path("server.pem");
        config.tls_key = self.path("server.key");
        config.cursor_keys = KEYS.parse().unwrap();
    }

    /// TLS on, client certificates verified against `ca`.
    fn serve_mtls(&self, config: &mut Config, mode: ClientAuth) {
        self.serve_tls(config);
        config.tls_client_ca = self.path("ca.pem");
        config.tls_client_auth = mode;
    }
}

impl Drop for Pki {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn authority(name: &str) -> CertifiedIssuer<'static, KeyPair> {
    let mut params = CertificateParams::new(Vec::<String>::new()).unwrap();
    params.distinguished_name.push(DnType::CommonName, name);
    params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    params.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    CertifiedIssuer::self_signed(params, KeyPair::generate().unwrap()).unwrap()
}

fn leaf(
    issuer: &CertifiedIssuer<'static, KeyPair>,
    name: &str,
    sans: &[&str],
    usage: ExtendedKeyUsagePurpose,
) -> Pem {
    let mut params =
        CertificateParams::new(sans.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap();
    params.distinguished_name.push(DnType::CommonName, name);
    params.extended_key_usages = vec![usage];
    let key = KeyPair::generate().unwrap();
    let cert = params.signed_by(&key, issuer).unwrap();
    Pem {
        cert: cert.pem(),
        key: key.serialize_pem(),
    }
}

#[allow(deprecated)] // ring lacks post-quantum key exchange; the service uses it too.
fn provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

/// A TLS client configuration trusting `roots`, presenting `identity` if
/// given, offering `alpn`.
fn client_config(roots: &str, identity: Option<&Pem>, alpn: &[u8]) -> Arc<rustls::ClientConfig> {
    let mut store = rustls::RootCertStore::empty();
    for cert in CertificateDer::pem_slice_iter(roots.as_bytes()) {
        store.add(cert.unwrap()).unwrap();
    }
    let builder = rustls::ClientConfig::builder_with_provider(provider())
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(store);
    let mut config = match identity {
        Some(pem) => {
            let chain = CertificateDer::pem_slice_iter(pem.cert.as_bytes())
                .collect::<Result<Vec<_>, _>>()
                .unwrap();
            let key = PrivateKeyDer::from_pem_slice(pem.key.as_bytes()).unwrap();
            builder.with_client_auth_cert(chain, key).unwrap()
        }
        None => builder.with_no_client_auth(),
    };
    config.alpn_protocols = vec![alpn.to_vec()];
    Arc::new(config)
}

/// An HTTPS response: status, `content-type`, body.
#[derive(Debug)]
struct Answer {
    status: u16,
    content_type: String,
    body: Bytes,
}

impl Answer {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap()
    }
}

/// The error and its sources, as one line.
fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// One request on a new HTTPS connection to `addr`, as host `localhost`.
async fn https(
    addr: SocketAddr,
    config: Arc<rustls::ClientConfig>,
    method: &str,
    path: &str,
    bearer: Option<&str>,
    body: Option<&Value>,
) -> Result<Answer, String> {
    let tcp = TcpStream::connect(addr).await.map_err(|e| chain(&e))?;
    let tls = tokio_rustls::TlsConnector::from(config)
        .connect(ServerName::try_from("localhost").unwrap(), tcp)
        .await
        .map_err(|e| chain(&e))?;
    let (mut sender, connection) = hyper::client::conn::http1::handshake(TokioIo::new(tls))
        .await
        .map_err(|e| chain(&e))?;
    tokio::spawn(connection);
    let mut request = hyper::Request::builder()
        .method(method)
        .uri(path)
        .header("host", "localhost");
    if let Some(key) = bearer {
        request = request.header("authorization", format!("Bearer {key}"));
    }
    let request = match body {
        Some(v) => request
            .header("content-type", "application/json")
            .body(Full::new(Bytes::from(v.to_string()))),
        None => request.body(Full::new(Bytes::new())),
    }
    .unwrap();
    let response = sender.send_request(request).await.map_err(|e| chain(&e))?;
    let status = response.status().as_u16();
    let content_type = response
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_owned())
        .unwrap_or_default();
    let body = response
        .into_body()
        .collect()
        .await
        .map_err(|e| chain(&e))?
        .to_bytes();
    Ok(Answer {
        status,
        content_type,
        body,
    })
}

fn plan() -> Value {
    json!({"contour": {"type": "circle", "radius": 5}, "samples": 40, "vicinity": {"diameter": 0.8}, "count": 25})
}

/// A gRPC channel over TLS to `addr`, trusting `ca`, presenting `identity`.
async fn grpc_channel(
    addr: SocketAddr,
    ca: &str,
    identity: Option<&Pem>,
) -> Result<Channel, tonic::transport::Error> {
    let mut tls = ClientTlsConfig::new()
        .ca_certificate(Certificate::from_pem(ca))
        .domain_name("localhost");
    if let Some(pem) = identity {
        tls = tls.identity(Identity::from_pem(&pem.cert, &pem.key));
    }
    Channel::from_shared(format!("https://{addr}"))
        .unwrap()
        .tls_config(tls)?
        .connect()
        .await
}

/// A `Plan` call over TLS; the status when it fails.
async fn grpc_call(
    addr: SocketAddr,
    ca: &str,
    identity: Option<&Pem>,
    bearer: Option<&'static str>,
) -> Result<pb::PlanResponse, tonic::Status> {
    let channel = grpc_channel(addr, ca, identity)
        .await
        .map_err(|e| tonic::Status::unavailable(chain(&e)))?;
    let mut request = tonic::Request::new(grpc_plan());
    if let Some(key) = bearer {
        request.metadata_mut().insert(
            "authorization",
            MetadataValue::try_from(format!("Bearer {key}")).unwrap(),
        );
    }
    PatrolPlannerClient::new(channel)
        .plan(request)
        .await
        .map(tonic::Response::into_inner)
}

/// The value of a metric line, read over HTTPS with `config`.
async fn metric(app: &TestApp, config: Arc<rustls::ClientConfig>, line: &str) -> f64 {
    let answer = https(app.addr, config, "GET", "/metrics", None, None)
        .await
        .expect("metrics over TLS");
    let text = String::from_utf8(answer.body.to_vec()).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{line} ")))
        .unwrap_or_else(|| panic!("no {line} in\n{text}"))
        .parse()
        .unwrap()
}

const HTTP_FAILURES: &str = "patrol_tls_handshake_failures_total{listener=\"http\"}";
const GRPC_FAILURES: &str = "patrol_tls_handshake_failures_total{listener=\"grpc\"}";

/// Writes `bytes` on a plain TCP connection and reads until the server closes
/// it; what the server sent.
async fn plain_text_exchange(addr: SocketAddr, bytes: &[u8]) -> Vec<u8> {
    let mut tcp = TcpStream::connect(addr).await.unwrap();
    tcp.write_all(bytes).await.unwrap();
    let mut answer = Vec::new();
    // Closed by the server: the guard only keeps a broken server from hanging
    // the test.
    tokio::time::timeout(
        std::time::Duration::from_secs(30),
        tcp.read_to_end(&mut answer),
    )
    .await
    .expect("the server closes the connection")
    .ok();
    answer
}

#[tokio::test]
async fn https_plans_are_the_plain_http_plans() {
    let pki = Pki::new();
    let plain = TestApp::spawn_with(|c| c.cursor_keys = KEYS.parse().unwrap()).await;
    let tls = TestApp::spawn_with(|c| pki.serve_tls(c)).await;
    let client = client_config(&pki.ca, None, b"http/1.1");

    let secure = https(
        tls.addr,
        client.clone(),
        "POST",
        "/v1/plans",
        None,
        Some(&plan()),
    )
    .await
    .unwrap();
    assert_eq!(secure.status, 200);
    assert_eq!(secure.content_type, "application/json");
    let clear = plain.post("/v1/plans", &plan()).await;
    assert_eq!(clear.status(), 200);
    assert_eq!(secure.body, clear.bytes().await.unwrap(), "byte for byte");
    assert_eq!(secure.json()["waypoints"].as_array().unwrap().len(), 25);

    let health = https(tls.addr, client, "GET", "/healthz", None, None)
        .await
        .unwrap();
    assert_eq!(health.status, 200);
}

#[tokio::test]
async fn grpc_over_tls_plans_like_plain_grpc() {
    let pki = Pki::new();
    let plain = TestApp::spawn_with(|c| c.cursor_keys = KEYS.parse().unwrap()).await;
    let tls = TestApp::spawn_with(|c| pki.serve_tls(c)).await;
    let secure = grpc_call(tls.grpc_addr, &pki.ca, None, None).await.unwrap();
    let clear = PatrolPlannerClient::connect(format!("http://{}", plain.grpc_addr))
        .await
        .unwrap()
        .plan(grpc_plan())
        .await
        .unwrap()
        .into_inner();
    assert_eq!(secure.waypoints.len(), 10);
    assert_eq!(secure, clear);

    let mut health = HealthClient::new(grpc_channel(tls.grpc_addr, &pki.ca, None).await.unwrap());
    let status = health
        .check(HealthCheckRequest {
            service: String::new(),
        })
        .await
        .unwrap()
        .into_inner()
        .status;
    assert_eq!(status, 1, "SERVING");
}

#[tokio::test]
async fn plain_text_to_a_tls_listener_is_refused_and_counted() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| pki.serve_tls(c)).await;
    let client = client_config(&pki.ca, None, b"http/1.1");
    assert!(
        app.client.get(app.url("/healthz")).send().await.is_err(),
        "plain HTTP to the TLS listener gets no response"
    );
    let plain = async {
        let channel = Channel::from_shared(format!("http://{}", app.grpc_addr))
            .unwrap()
            .connect()
            .await
            .map_err(|e| chain(&e))?;
        PatrolPlannerClient::new(channel)
            .plan(grpc_plan())
            .await
            .map_err(|e| chain(&e))
    };
    let err = plain
        .await
        .expect_err("plain-text gRPC to the TLS listener fails");
    assert!(err.contains("transport error"), "{err}");

    let http_before = metric(&app, client.clone(), HTTP_FAILURES).await;
    let grpc_before = metric(&app, client.clone(), GRPC_FAILURES).await;
    let answer = plain_text_exchange(app.addr, b"GET /healthz HTTP/1.1\r\nhost: x\r\n\r\n").await;
    assert!(
        !answer.starts_with(b"HTTP/"),
        "no HTTP answer in plain text: {answer:?}"
    );
    let answer = plain_text_exchange(app.grpc_addr, b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n").await;
    assert!(!answer.starts_with(b"\0"), "no HTTP/2 frame: {answer:?}");
    // Each failure is counted before its connection closes.
    assert_eq!(
        metric(&app, client.clone(), HTTP_FAILURES).await,
        http_before + 1.0
    );
    assert_eq!(metric(&app, client, GRPC_FAILURES).await, grpc_before + 1.0);
}

#[tokio::test]
async fn connections_closed_before_a_handshake_are_not_counted_as_failures() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| pki.serve_tls(c)).await;
    let client = client_config(&pki.ca, None, b"http/1.1");
    let http_before = metric(&app, client.clone(), HTTP_FAILURES).await;
    let grpc_before = metric(&app, client.clone(), GRPC_FAILURES).await;
    // What a TCP probe does: connect, then close without a byte.
    for _ in 0..5 {
        for addr in [app.addr, app.grpc_addr] {
            drop(tokio::net::TcpStream::connect(addr).await.unwrap());
        }
    }
    // Then one real failure on each listener, counted before it closes.
    plain_text_exchange(app.addr, b"GET /healthz HTTP/1.1\r\nhost: x\r\n\r\n").await;
    plain_text_exchange(app.grpc_addr, b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n").await;
    assert_eq!(
        metric(&app, client.clone(), HTTP_FAILURES).await,
        http_before + 1.0
    );
    assert_eq!(metric(&app, client, GRPC_FAILURES).await, grpc_before + 1.0);
}

#[tokio::test]
async fn handshakes_beyond_the_cap_are_refused_until_one_ends() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| {
        pki.serve_tls(c);
        c.tls_max_handshakes = 1;
    })
    .await;
    let client = client_config(&pki.ca, None, b"http/1.1");
    let before = metric(&app, client.clone(), HTTP_FAILURES).await;
    // The first byte of a ClientHello, then nothing: a handshake in progress.
    let mut stalled = TcpStream::connect(app.addr).await.unwrap();
    stalled.write_all(&[0x16]).await.unwrap();
    // Served or refused, a bounded number of tries: the stalled connection
    // holds the only permit once the server has accepted it.
    let mut refused = false;
    for _ in 0..200 {
        if https(app.addr, client.clone(), "GET", "/healthz", None, None)
            .await
            .is_err()
        {
            refused = true;
            break;
        }
        tokio::task::yield_now().await;
    }
    assert!(
        refused,
        "a second handshake is refused while one is in progress"
    );
    drop(stalled);
    let mut served = false;
    for _ in 0..200 {
        if let Ok(answer) = https(app.addr, client.clone(), "GET", "/healthz", None, None).await {
            assert_eq!(answer.status, 200);
            served = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    assert!(
        served,
        "handshakes are served again once the stalled one ended"
    );
    // The refused handshakes and the stalled one's, at least.
    assert!(metric(&app, client, HTTP_FAILURES).await >= before + 2.0);
}

#[tokio::test]
async fn a_client_trusting_another_ca_rejects_the_server() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| pki.serve_tls(c)).await;
    let wary = client_config(&pki.other_ca, None, b"http/1.1");
    let err = https(app.addr, wary, "GET", "/healthz", None, None)
        .await
        .unwrap_err();
    assert!(err.contains("UnknownIssuer"), "{err}");
    let err = grpc_channel(app.grpc_addr, &pki.other_ca, None)
        .await
        .map(drop)
        .unwrap_err();
    assert!(chain(&err).contains("UnknownIssuer"), "{}", chain(&err));
}

#[tokio::test]
async fn a_client_that_never_completes_a_handshake_is_dropped() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| {
        pki.serve_tls(c);
        c.header_timeout_ms = 1_000;
    })
    .await;
    let client = client_config(&pki.ca, None, b"http/1.1");
    let before = metric(&app, client.clone(), HTTP_FAILURES).await;
    // Connected, silent: the server closes the connection at the time limit,
    // and other connections are served meanwhile.
    let mut silent = TcpStream::connect(app.addr).await.unwrap();
    let served = https(app.addr, client.clone(), "GET", "/healthz", None, None)
        .await
        .unwrap();
    assert_eq!(served.status, 200, "the accept loop is not blocked");
    let mut buf = Vec::new();
    let read = tokio::time::timeout(
        std::time::Duration::from_secs(30),
        silent.read_to_end(&mut buf),
    )
    .await
    .expect("the server drops the silent client");
    assert_eq!(read.unwrap(), 0, "closed without a byte sent");
    assert_eq!(metric(&app, client, HTTP_FAILURES).await, before + 1.0);
}

#[tokio::test]
async fn required_client_certificates_on_http() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| pki.serve_mtls(c, ClientAuth::Required)).await;

    let gateway = client_config(&pki.ca, Some(&pki.gateway), b"http/1.1");
    let ok = https(app.addr, gateway, "POST", "/v1/plans", None, Some(&plan()))
        .await
        .unwrap();
    assert_eq!(ok.status, 200);
    assert_eq!(ok.json()["waypoints"].as_array().unwrap().len(), 25);

    for (who, identity, alert) in [
        ("no certificate", None, "CertificateRequired"),
        (
            "a certificate of another CA",
            Some(&pki.stranger),
            "UnknownCA",
        ),
    ] {
        // Not even the probes: the handshake itself fails.
        for path in ["/v1/plans", "/healthz"] {
            let err = https(
                app.addr,
                client_config(&pki.ca, identity, b"http/1.1"),
                "POST",
                path,
                None,
                Some(&plan()),
            )
            .await
            .unwrap_err();
            assert!(err.contains(alert), "{who}, {path}: {err}");
        }
    }
}

#[tokio::test]
async fn required_client_certificates_on_grpc() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| pki.serve_mtls(c, ClientAuth::Required)).await;
    let plan = grpc_call(app.grpc_addr, &pki.ca, Some(&pki.gateway), None)
        .await
        .unwrap();
    assert_eq!(plan.waypoints.len(), 10);
    for (who, identity, alert) in [
        ("no certificate", None, "CertificateRequired"),
        (
            "a certificate of another CA",
            Some(&pki.stranger),
            "UnknownCA",
        ),
    ] {
        let err = grpc_call(app.grpc_addr, &pki.ca, identity, None)
            .await
            .unwrap_err();
        // The call fails on the connection the handshake refused.
        assert!(chain(&err).contains(alert), "{who}: {}", chain(&err));
    }
}

#[tokio::test]
async fn optional_client_certificates_leave_only_the_probes_open_on_http() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| pki.serve_mtls(c, ClientAuth::Optional)).await;
    let anonymous = client_config(&pki.ca, None, b"http/1.1");
    for path in ["/healthz", "/readyz", "/metrics"] {
        let r = https(app.addr, anonymous.clone(), "GET", path, None, None)
            .await
            .unwrap();
        assert_eq!(r.status, 200, "{path} answers probes");
    }
    for (method, path) in [("POST", "/v1/plans"), ("GET", "/openapi.json")] {
        let r = https(
            app.addr,
            anonymous.clone(),
            method,
            path,
            None,
            Some(&plan()),
        )
        .await
        .unwrap();
        assert_eq!(r.status, 403, "{path}");
        assert_eq!(r.content_type, "application/problem+json");
        let problem = r.json();
        assert_eq!(
            problem["type"],
            "urn:patrol:problem:client-certificate-required"
        );
        assert!(
            problem["detail"]
                .as_str()
                .unwrap()
                .contains("client certificate"),
            "{problem}"
        );
    }
    let gateway = client_config(&pki.ca, Some(&pki.gateway), b"http/1.1");
    let ok = https(app.addr, gateway, "POST", "/v1/plans", None, Some(&plan()))
        .await
        .unwrap();
    assert_eq!(ok.status, 200);
    // A certificate that is presented must verify, optional or not.
    let stranger = client_config(&pki.ca, Some(&pki.stranger), b"http/1.1");
    let err = https(app.addr, stranger, "GET", "/healthz", None, None)
        .await
        .unwrap_err();
    assert!(err.contains("UnknownCA"), "{err}");
}

#[tokio::test]
async fn optional_client_certificates_leave_only_health_open_on_grpc() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| pki.serve_mtls(c, ClientAuth::Optional)).await;
    let anonymous = grpc_channel(app.grpc_addr, &pki.ca, None).await.unwrap();
    let status = HealthClient::new(anonymous.clone())
        .check(HealthCheckRequest {
            service: String::new(),
        })
        .await
        .unwrap()
        .into_inner()
        .status;
    assert_eq!(status, 1, "SERVING");
    let err = PatrolPlannerClient::new(anonymous)
        .plan(grpc_plan())
        .await
        .unwrap_err();
    assert_eq!(err.code(), Code::Unauthenticated);
    assert!(err.message().contains("client certificate"), "{err}");

    let plan = grpc_call(app.grpc_addr, &pki.ca, Some(&pki.gateway), None)
        .await
        .unwrap();
    assert_eq!(plan.waypoints.len(), 10);
}

#[tokio::test]
async fn optional_client_certificates_guard_health_too_when_it_needs_a_key() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| {
        pki.serve_mtls(c, ClientAuth::Optional);
        c.auth_exempt_health = false;
    })
    .await;
    let anonymous = client_config(&pki.ca, None, b"http/1.1");
    let r = https(app.addr, anonymous, "GET", "/healthz", None, None)
        .await
        .unwrap();
    assert_eq!(r.status, 403);
    let gateway = client_config(&pki.ca, Some(&pki.gateway), b"http/1.1");
    let r = https(app.addr, gateway, "GET", "/healthz", None, None)
        .await
        .unwrap();
    assert_eq!(
        r.status, 200,
        "no API keys configured: the certificate suffices"
    );
}

#[tokio::test]
async fn api_keys_over_tls_with_client_certificates() {
    let pki = Pki::new();
    let app = TestApp::spawn_with(|c| {
        pki.serve_mtls(c, ClientAuth::Required);
        c.api_keys = "gateway-key-1,fleet-key-2".parse().unwrap();
    })
    .await;
    let gateway = client_config(&pki.ca, Some(&pki.gateway), b"http/1.1");
    for (key, status) in [
        (None, 401),
        (Some("gateway-key-2"), 401),
        (Some("fleet-key-2"), 200),
    ] {
        let r = https(
            app.addr,
            gateway.clone(),
            "POST",
            "/v1/plans",
            key,
            Some(&plan()),
        )
        .await
        .unwrap();
        assert_eq!(r.status, status, "key {key:?}");
        if status == 401 {
            assert_eq!(r.json()["type"], "urn:patrol:problem:unauthenticated");
        }
    }
    for (key, ok) in [
        (None, false),
        (Some("nope"), false),
        (Some("gateway-key-1"), true),
    ] {
        let result = grpc_call(app.grpc_addr, &pki.ca, Some(&pki.gateway), key).await;
        match result {
            Ok(plan) => {
                assert!(ok, "key {key:?} was accepted");
                assert_eq!(plan.waypoints.len(), 10);
            }
            Err(e) => {
                assert!(!ok, "key {key:?}: {e}");
                assert_eq!(e.code(), Code::Unauthenticated, "key {key:?}");
            }
        }
    }
}

#[tokio::test]
async fn shutdown_closes_tls_connections_gracefully() {
    let pki = Pki::new();
    let mut app = TestApp::spawn_with(|c| pki.serve_mtls(c, ClientAuth::Required)).await;
    let channel = grpc_channel(app.grpc_addr, &pki.ca, Some(&pki.gateway))
        .await
        .unwrap();
    let mut planner = PatrolPlannerClient::new(channel);
    assert_eq!(
        planner
            .plan(grpc_plan())
            .await
            .unwrap()
            .into_inner()
            .waypoints
            .len(),
        10
    );
    // An HTTPS connection kept open, idle after one request.
    let tcp = TcpStream::connect(app.addr).await.unwrap();
    let tls =
        tokio_rustls::TlsConnector::from(client_config(&pki.ca, Some(&pki.gateway), b"http/1.1"))
            .connect(ServerName::try_from("localhost").unwrap(), tcp)
            .await
            .unwrap();
    let (mut sender, connection) = hyper::client::conn::http1::handshake(TokioIo::new(tls))
        .await
        .unwrap();
    let connection = tokio::spawn(connection);
    let request = hyper::Request::get("/healthz")
        .header("host", "localhost")
        .body(Full::new(Bytes::new()))
        .unwrap();
    assert_eq!(sender.send_request(request).await.unwrap().status(), 200);

    let server = app.begin_shutdown();
    server.await.unwrap().unwrap();
    // The idle connection was closed by the server, cleanly.
    connection.await.unwrap().unwrap();
}

fn load(config: Config) -> ConfigError {
    patrol::service::Settings::parse(config).expect_err("a bad TLS configuration")
}

#[test]
fn tls_settings_come_in_pairs() {
    let pki = Pki::new();
    let cert_only = Config {
        tls_cert: pki.path("server.pem"),
        ..Config::default()
    };
    assert!(
        matches!(
            load(cert_only),
            ConfigError::Missing {
                name: "tls_key",
                needed_by: "tls_cert"
            }
        ),
        "a certificate needs its key"
    );
    let key_only = Config {
        tls_key: pki.path("server.key"),
        ..Config::default()
    };
    assert!(matches!(
        load(key_only),
        ConfigError::Missing {
            name: "tls_cert",
            ..
        }
    ));
    let ca_only = Config {
        tls_client_ca: pki.path("ca.pem"),
        ..Config::default()
    };
    let err = load(ca_only);
    assert_eq!(
        err.to_string(),
        "setting tls_cert must be set when tls_client_ca is"
    );
    // `optional` without the CA would verify nothing while seeming to.
    for with_server_certificate in [false, true] {
        let mut optional_alone = Config {
            tls_client_auth: ClientAuth::Optional,
            ..Config::default()
        };
        if with_server_certificate {
            optional_alone.tls_cert = pki.path("server.pem");
            optional_alone.tls_key = pki.path("server.key");
        }
        assert_eq!(
            load(optional_alone).to_string(),
            "setting tls_client_ca must be set when tls_client_auth is"
        );
    }
}

#[test]
fn unusable_tls_files_are_named_with_their_setting() {
    let pki = Pki::new();
    let garbage = pki.write("garbage.pem", "this is not PEM at all\n");
    let broken = pki.write(
        "broken.pem",
        "-----BEGIN CERTIFICATE-----\nnot base64 !!!\n-----END CERTIFICATE-----\n",
    );
    let other_key = pki.write("gateway.key", &pki.gateway.key);
    let missing = pki.path("absent.pem");
    let cases: [(&str, Config, &str, &str); 7] = [
        (
            "a missing certificate file",
            Config {
                tls_cert: missing.clone(),
                tls_key: pki.path("server.key"),
                ..Config::default()
            },
            "tls_cert",
            "cannot read it",
        ),
        (
            "a certificate file without PEM",
            Config {
                tls_cert: garbage.clone(),
                tls_key: pki.path("server.key"),
                ..Config::default()
            },
            "tls_cert",
            "no PEM `CERTIFICATE` section",
        ),
        (
            "a certificate file with broken PEM",
            Config {
                tls_cert: broken.clone(),
                tls_key: pki.path("server.key"),
                ..Config::default()
            },
            "tls_cert",
            "not PEM",
        ),
        (
            "a key file holding a certificate",
            Config {
                tls_cert: pki.path("server.pem"),
                tls_key: pki.path("server.pem"),
                ..Config::default()
            },
            "tls_key",
            "no PEM private key",
        ),
        (
            "the key of another certificate",
            Config {
                tls_cert: pki.path("server.pem"),
                tls_key: other_key.clone(),
                ..Config::default()
            },
            "tls_key",
            "does not match the certificate",
        ),
        (
            "a missing client CA file",
            Config {
                tls_cert: pki.path("server.pem"),
                tls_key: pki.path("server.key"),
                tls_client_ca: missing.clone(),
                ..Config::default()
            },
            "tls_client_ca",
            "cannot read it",
        ),
        (
            "a client CA file without PEM",
            Config {
                tls_cert: pki.path("server.pem"),
                tls_key: pki.path("server.key"),
                tls_client_ca: garbage.clone(),
                ..Config::default()
            },
            "tls_client_ca",
            "no PEM `CERTIFICATE` section",
        ),
    ];
    for (what, config, setting, why) in cases {
        let path = match setting {
            "tls_cert" => config.tls_cert.clone(),
            "tls_key" => config.tls_key.clone(),
            _ => config.tls_client_ca.clone(),
        };
        let err = load(config);
        let ConfigError::Unusable {
            name,
            path: named,
            detail,
        } = &err
        else {
            panic!("{what}: {err}");
        };
        assert_eq!(*name, setting, "{what}: {err}");
        assert_eq!(*named, path, "{what}: {err}");
        assert!(detail.contains(why), "{what}: {err}");
        let text = err.to_string();
        assert!(
            text.starts_with(&format!("setting {setting} = {path}: ")),
            "{what}: {text}"
        );
    }
}

#[test]
fn the_client_auth_mode_parses_from_the_environment() {
    use patrol::config::ConfigLayer;
    use std::collections::BTreeMap;
    let env = |v: &str| BTreeMap::from([("PATROL_TLS_CLIENT_AUTH".to_owned(), v.to_owned())]);
    let layer = ConfigLayer::from_env(&env("optional")).unwrap();
    assert_eq!(layer.tls_client_auth, Some(ClientAuth::Optional));
    let err = ConfigLayer::from_env(&env("sometimes")).unwrap_err();
    assert!(
        err.to_string()
            .contains("expected `required` or `optional`, got `sometimes`"),
        "{err}"
    );
}

#[tokio::test]
async fn the_service_refuses_to_start_with_bad_tls_files() {
    let pki = Pki::new();
    let config = Config {
        http_addr: "127.0.0.1:0".parse().unwrap(),
        grpc_addr: "127.0.0.1:0".parse().unwrap(),
        tls_cert: pki.path("server.pem"),
        tls_key: pki.path("absent.key"),
        ..Config::default()
    };
    // Unvalidated, as an embedding program might pass it: still an error.
    let err = Application::build(config).await.unwrap_err();
    let text = format!("{err:#}");
    assert!(text.contains("setting tls_key = "), "{text}");
    assert!(text.contains("absent.key"), "{text}");
}

#[test]
fn the_binary_exits_naming_the_setting_and_the_file() {
    let pki = Pki::new();
    let garbage = pki.write("garbage.pem", "not a certificate\n");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_patrol"))
        .args([
            "serve",
            "--http-addr",
            "127.0.0.1:0",
            "--grpc-addr",
            "127.0.0.1:0",
        ])
        .args(["--tls-cert", &garbage, "--tls-key", &pki.path("server.key")])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the patrol binary");
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(child.wait_with_output()));
    let Ok(out) = rx.recv_timeout(std::time::Duration::from_secs(60)) else {
        // It started serving: stop it, then fail.
        let _ = std::process::Command::new("kill")
            .arg(pid.to_string())
            .status();
        panic!("patrol serve started with an unusable certificate");
    };
    let out = out.unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains(&format!("setting tls_cert = {garbage}: ")),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

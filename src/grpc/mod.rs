//! The gRPC transport: `patrol.v1.PatrolPlanner`, `grpc.health.v1` and
//! server reflection, on the same state, validation, core and errors as the
//! HTTP transport.
//!
//! Health reports SERVING once the listener is bound and NOT_SERVING from the
//! first phase of a shutdown, so balancers stop routing new calls here while
//! open ones finish; at the second phase open streams and sessions end with
//! UNAVAILABLE after a batch whose cursor resumes them elsewhere.
//!
//! With TLS, connections come through [`crate::tls::Tls::incoming`], each
//! after its own handshake; with optional client certificates, calls on a
//! connection without one are refused (UNAUTHENTICATED) except the health
//! service's, when `auth_exempt_health` exempts it.

pub mod admit;
pub mod codec;
pub mod convert;
pub mod patrol;
pub mod pb;
pub mod service;
pub mod simulate;
pub mod waypoint_stream;

use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use tokio::net::TcpListener;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::Server;
use tonic::transport::server::{TcpConnectInfo, TcpIncoming, TlsConnectInfo};

use crate::service::{AppState, Phase};
use pb::patrol_planner_server::PatrolPlannerServer;
use service::PlannerService;

/// Serves gRPC on `listener`, over TLS when `tls` is given, until the service
/// reaches [`Phase::Closing`] and every call has ended.
///
/// # Errors
/// When the reflection service cannot be built or the server fails.
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    tls: Option<Arc<crate::tls::Tls>>,
) -> anyhow::Result<()> {
    let config = state.config().clone();
    let (health, health_service) = tonic_health::server::health_reporter();
    health
        .set_serving::<PatrolPlannerServer<PlannerService>>()
        .await;
    health
        .set_service_status("", tonic_health::ServingStatus::Serving)
        .await;

    // Reflection in both versions: `v1`, and `v1alpha` for the older tools
    // (grpcurl before 1.9, Postman, grpcui) that only ask for it.
    let reflection_builder = || {
        tonic_reflection::server::Builder::configure()
            .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
            .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
    };
    let (reflection, reflection_v1alpha) = if config.grpc_reflection {
        (
            Some(
                reflection_builder()
                    .build_v1()
                    .context("building the reflection service")?,
            ),
            Some(
                reflection_builder()
                    .build_v1alpha()
                    .context("building the v1alpha reflection service")?,
            ),
        )
    } else {
        (None, None)
    };
    let planner = PatrolPlannerServer::new(PlannerService::new(state.clone()))
        .max_decoding_message_size(config.grpc_max_message_bytes)
        .max_encoding_message_size(config.grpc_max_message_bytes);
    let auth = Authenticate {
        keys: state.api_keys().cloned().map(Arc::new),
        client_certificate: crate::tls::certificate_checked_per_request(&config),
    };
    // Authentication first, then admission: an unauthenticated call never
    // takes a permit.
    let planner = admit::Admitted::new(
        InterceptedService::new(planner, auth.clone()),
        state.clone(),
    );
    let reflection = reflection.map(|r| InterceptedService::new(r, auth.clone()));
    let reflection_v1alpha = reflection_v1alpha.map(|r| InterceptedService::new(r, auth.clone()));
    let health_auth = if config.auth_exempt_health {
        Authenticate {
            keys: None,
            client_certificate: false,
        }
    } else {
        auth
    };
    let health_service = InterceptedService::new(health_service, health_auth);

    let mut phase = state.phase();
    let shutdown = async move {
        let _ = phase.wait_for(|p| *p >= Phase::Draining).await;
        health
            .set_not_serving::<PatrolPlannerServer<PlannerService>>()
            .await;
        health
            .set_service_status("", tonic_health::ServingStatus::NotServing)
            .await;
        let _ = phase.wait_for(|p| *p == Phase::Closing).await;
    };

    let local_addr = listener.local_addr().context("reading the gRPC address")?;
    tracing::info!(
        %local_addr,
        reflection = config.grpc_reflection,
        tls = tls.is_some(),
        "serving gRPC"
    );
    let router = Server::builder()
        .http2_keepalive_interval(Some(Duration::from_millis(
            config.grpc_keepalive_interval_ms,
        )))
        .http2_keepalive_timeout(Some(Duration::from_millis(
            config.grpc_keepalive_timeout_ms,
        )))
        .max_concurrent_streams(Some(config.grpc_max_concurrent_streams))
        .concurrency_limit_per_connection(config.grpc_concurrency_per_connection)
        .add_service(health_service)
        .add_optional_service(reflection)
        .add_optional_service(reflection_v1alpha)
        .add_service(planner);
    match tls {
        // Small frames (a session's batches, its progress reports) go out at
        // once: the builder's `tcp_nodelay` applies only to listeners it
        // binds itself, so the accepted connections are set here.
        None => router
            .serve_with_incoming_shutdown(
                TcpIncoming::from(listener).with_nodelay(Some(true)),
                shutdown,
            )
            .await
            .context("serving gRPC"),
        Some(tls) => {
            let incoming = tls.incoming(listener, Arc::clone(state.metrics()), state.phase());
            router
                .serve_with_incoming_shutdown(incoming, shutdown)
                .await
                .context("serving gRPC over TLS")
        }
    }
}

/// Refuses calls without a valid API key in the `authorization` metadata
/// (when keys are configured), and, when `client_certificate` is set, calls
/// on TLS connections that presented no client certificate.
#[derive(Debug, Clone)]
struct Authenticate {
    keys: Option<Arc<crate::auth::ApiKeys>>,
    client_certificate: bool,
}

impl tonic::service::Interceptor for Authenticate {
    fn call(&mut self, request: tonic::Request<()>) -> Result<tonic::Request<()>, tonic::Status> {
        if self.client_certificate {
            let certified = request
                .extensions()
                .get::<TlsConnectInfo<TcpConnectInfo>>()
                .and_then(TlsConnectInfo::peer_certs)
                .is_some_and(|certs| !certs.is_empty());
            if !certified {
                return Err(crate::error::ServiceError::ClientCertificateRequired.to_grpc_status());
            }
        }
        match &self.keys {
            None => Ok(request),
            Some(keys) => {
                let presented = request
                    .metadata()
                    .get("authorization")
                    .map(|v| v.as_bytes());
                if keys.accepts_authorization(presented) {
                    Ok(request)
                } else {
                    Err(crate::error::ServiceError::Unauthenticated.to_grpc_status())
                }
            }
        }
    }
}

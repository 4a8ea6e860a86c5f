//! The gRPC transport: `patrol.v1.PatrolPlanner`, `grpc.health.v1` and
//! server reflection, on the same state, validation, core and errors as the
//! HTTP transport.
//!
//! Health reports SERVING once the listener is bound and NOT_SERVING from the
//! first phase of a shutdown, so balancers stop routing new calls here while
//! open ones finish; at the second phase open streams and sessions end with
//! UNAVAILABLE after a batch whose cursor resumes them elsewhere.

pub mod convert;
pub mod patrol;
pub mod pb;
pub mod service;
pub mod simulate;

use std::time::Duration;

use anyhow::Context as _;
use tokio::net::TcpListener;
use tokio_stream::wrappers::TcpListenerStream;
use tonic::transport::Server;

use crate::http::{AppState, Phase};
use pb::patrol_planner_server::PatrolPlannerServer;
use service::PlannerService;

/// Serves gRPC on `listener` until the service reaches [`Phase::Closing`]
/// and every call has ended.
///
/// # Errors
/// When the reflection service cannot be built or the server fails.
pub async fn serve(listener: TcpListener, state: AppState) -> anyhow::Result<()> {
    let config = state.config().clone();
    let (health, health_service) = tonic_health::server::health_reporter();
    health
        .set_serving::<PatrolPlannerServer<PlannerService>>()
        .await;
    health
        .set_service_status("", tonic_health::ServingStatus::Serving)
        .await;

    let reflection = if config.grpc_reflection {
        Some(
            tonic_reflection::server::Builder::configure()
                .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
                .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
                .build_v1()
                .context("building the reflection service")?,
        )
    } else {
        None
    };
    let planner = PatrolPlannerServer::new(PlannerService::new(state.clone()))
        .max_decoding_message_size(config.grpc_max_message_bytes)
        .max_encoding_message_size(config.grpc_max_message_bytes);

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
    tracing::info!(%local_addr, reflection = config.grpc_reflection, "serving gRPC");
    Server::builder()
        .http2_keepalive_interval(Some(Duration::from_millis(
            config.grpc_keepalive_interval_ms,
        )))
        .http2_keepalive_timeout(Some(Duration::from_millis(
            config.grpc_keepalive_timeout_ms,
        )))
        .max_concurrent_streams(Some(config.grpc_max_concurrent_streams))
        .concurrency_limit_per_connection(config.grpc_concurrency_per_connection)
        .tcp_nodelay(true)
        .add_service(health_service)
        .add_optional_service(reflection)
        .add_service(planner)
        .serve_with_incoming_shutdown(TcpListenerStream::new(listener), shutdown)
        .await
        .context("serving gRPC")
}

//! `patrol.v1.PatrolPlanner`: the gRPC resources, on the same validation,
//! core and errors as the HTTP ones.

use std::pin::Pin;
use std::sync::Arc;
use std::time::SystemTime;

use tokio::sync::mpsc;
use tokio_stream::Stream;
use tonic::{Request, Response, Status, Streaming};

use super::convert;
use super::patrol;
use super::pb;
use super::waypoint_stream::{self, Batching};
use crate::domain::plan::{Finiteness, PlanSpec, is_light};
use crate::error::ServiceError;
use crate::render;
use crate::service::AppState;
use crate::service::analyses;
use crate::service::cost::{large_fleet, large_plan};
use crate::service::exec::{self, parse_plan, serve};
use crate::service::stream::Outbox;
use crate::service::{Call, fleets, plans};
use crate::session::{self, DEFAULT_ROBOT_ID};
use crate::wire::plan::PlanRequest;

/// A boxed response stream.
pub type BoxStream<T> = Pin<Box<dyn Stream<Item = Result<T, Status>> + Send + 'static>>;

/// The service implementation.
#[derive(Debug, Clone)]
pub struct PlannerService {
    state: AppState,
}

impl PlannerService {
    /// A service over the shared state (limits, metrics, keys, shutdown).
    pub fn new(state: AppState) -> Self {
        Self { state }
    }
}

/// A validated plan, its canonical bytes for cursors, the robot its cursors
/// are for, and the waypoints a resumed cursor had left.
pub(crate) struct ResolvedPlan {
    pub spec: PlanSpec,
    pub plan_bytes: Vec<u8>,
    pub robot_id: String,
}

/// Turns a proto plan request into a validated plan, opening a cursor when
/// the request resumes from one.
pub(crate) async fn resolve_plan(
    state: &AppState,
    call: &Call,
    req: &pb::PlanRequest,
    robot_id: &str,
    finiteness: Finiteness,
) -> Result<ResolvedPlan, ServiceError> {
    let (wire, robot_id) = plan_wire(state, req, robot_id)?;
    let (spec, wire) = parse_plan(call, wire, state.limits().clone(), finiteness).await?;
    Ok(ResolvedPlan {
        spec,
        plan_bytes: session::plan_bytes(&wire),
        robot_id,
    })
}

/// The JSON wire request a proto plan request stands for, and the robot it
/// is for (default `anonymous`), opening a cursor when the request resumes
/// from one. Cheap: conversion and, for a cursor, one decryption.
pub(crate) fn plan_wire(
    state: &AppState,
    req: &pb::PlanRequest,
    robot_id: &str,
) -> Result<(PlanRequest, String), ServiceError> {
    use pb::plan_request::Extent;
    use pb::resume::From;
    let robot_id = if robot_id.is_empty() {
        DEFAULT_ROBOT_ID
    } else {
        robot_id
    };
    let wire: PlanRequest = match req.resume.as_ref().and_then(|r| r.from.as_ref()) {
        Some(From::Cursor(cursor)) => {
            let (mut wire, remaining) = session::open_plan_cursor(
                state.keys(),
                robot_id,
                cursor,
                "/resume/cursor",
                SystemTime::now(),
            )?;
            match req.extent {
                Some(Extent::Count(n)) => wire.count = Some(n),
                Some(Extent::Laps(n)) => wire.laps = Some(n),
                // A cursor from a finite session carries what it had left.
                None => wire.count = remaining,
            }
            wire
        }
        _ => convert::plan_request(req)?.0,
    };
    Ok((wire, robot_id.to_owned()))
}

/// The call the admission layer ([`super::admit`]) attached to a request,
/// from the client address the connection came from.
///
/// # Errors
/// INTERNAL when the request did not pass the layer.
pub(crate) fn call_of<T>(request: &Request<T>) -> Result<Call, Status> {
    let call = request.extensions().get::<Call>().cloned().ok_or_else(|| {
        Status::from(ServiceError::Internal(
            "a gRPC call reached the planner without passing admission".into(),
        ))
    })?;
    Ok(call.from_client(request.remote_addr().map(|peer| peer.ip())))
}

/// The sending end of a gRPC stream's channel, holding the client to
/// `write_timeout_ms`.
pub(crate) fn outbox<T>(state: &AppState, tx: mpsc::Sender<T>) -> Outbox<T> {
    Outbox::new(
        tx,
        state.config().write_timeout(),
        Arc::clone(state.metrics()),
    )
}

#[tonic::async_trait]
impl pb::patrol_planner_server::PatrolPlanner for PlannerService {
    #[tracing::instrument(name = "grpc.Plan", skip_all)]
    async fn plan(
        &self,
        request: Request<pb::PlanRequest>,
    ) -> Result<Response<pb::PlanResponse>, Status> {
        let call = call_of(&request)?;
        let req = request.into_inner();
        let (request, robot_id) =
            plan_wire(&self.state, &req, &req.robot_id).map_err(Status::from)?;
        let light = is_light(&request);
        let cost = large_plan(&request, self.state.limits());
        let keys_state = self.state.clone();
        let limits = self.state.limits().clone();
        let work = move |_: &mut Call| {
            let (spec, out) = plans::plan(
                &request,
                &robot_id,
                &limits,
                Some(keys_state.keys()),
                SystemTime::now(),
            )?;
            let wire = render::plan::response(&spec, &out);
            let cursor = wire.next.cursor.unwrap_or_default();
            Ok(pb::PlanResponse {
                waypoints: wire.waypoints.iter().map(convert::waypoint).collect(),
                contour: wire
                    .contour
                    .points
                    .iter()
                    .map(|p| pb::Point { x: p[0], y: p[1] })
                    .collect(),
                containment: Some(convert::containment(&wire.containment)),
                next: Some(pb::Continuation {
                    state: Some(convert::plan_state(out.next, &spec.plan)),
                    cursor,
                }),
                projection: wire.projection.as_ref().map(convert::projection),
            })
        };
        let response = exec::plan_work(&self.state, &call, cost, light, work)
            .await
            .map_err(Status::from)?;
        self.state
            .metrics()
            .add_waypoints(response.waypoints.len() as u64);
        Ok(Response::new(response))
    }

    #[tracing::instrument(name = "grpc.PlanFleet", skip_all)]
    async fn plan_fleet(
        &self,
        request: Request<pb::PlanFleetRequest>,
    ) -> Result<Response<pb::PlanFleetResponse>, Status> {
        let call = call_of(&request)?;
        let request = convert::fleet_request(request.get_ref()).map_err(Status::from)?;
        let cost = large_fleet(&request, self.state.limits());
        let keys_state = self.state.clone();
        let limits = self.state.limits().clone();
        let work = move |_: &mut Call| {
            let (spec, outputs) = fleets::plan(
                &request,
                &limits,
                Some(keys_state.keys()),
                SystemTime::now(),
            )?;
            let wire = render::fleet::response(&spec, &outputs);
            Ok(convert::fleet_response(&wire, &spec, &outputs))
        };
        let response = exec::plan_work(&self.state, &call, cost, false, work)
            .await
            .map_err(Status::from)?;
        self.state.metrics().add_waypoints(
            response
                .robots
                .iter()
                .map(|r| r.waypoints.len() as u64)
                .sum(),
        );
        Ok(Response::new(response))
    }

    type StreamWaypointsStream = BoxStream<pb::StreamWaypointsResponse>;

    #[tracing::instrument(name = "grpc.StreamWaypoints", skip_all)]
    async fn stream_waypoints(
        &self,
        request: Request<pb::StreamWaypointsRequest>,
    ) -> Result<Response<Self::StreamWaypointsStream>, Status> {
        let call = call_of(&request)?;
        let req = request.into_inner();
        let batching = Batching::of(&req).map_err(Status::from)?;
        let plan = req.plan.unwrap_or_default();
        let resolved = resolve_plan(
            &self.state,
            &call,
            &plan,
            &plan.robot_id,
            Finiteness::MayBeEndless,
        )
        .await
        .map_err(Status::from)?;
        let permit = self.state.admit_stream(&call).map_err(Status::from)?;
        Ok(Response::new(waypoint_stream::open(
            &self.state,
            resolved,
            batching,
            permit,
        )))
    }

    type SimulateStream = BoxStream<pb::SimulateResponse>;

    async fn simulate(
        &self,
        request: Request<pb::SimulateRequest>,
    ) -> Result<Response<Self::SimulateStream>, Status> {
        let call = call_of(&request)?;
        super::simulate::simulate(&self.state, &call, request.into_inner()).await
    }

    type PatrolStream = BoxStream<pb::PatrolResponse>;

    #[tracing::instrument(name = "grpc.Patrol", skip_all)]
    async fn patrol(
        &self,
        request: Request<Streaming<pb::PatrolRequest>>,
    ) -> Result<Response<Self::PatrolStream>, Status> {
        let call = call_of(&request)?;
        patrol::start(&self.state, &call, request.into_inner()).await
    }

    #[tracing::instrument(name = "grpc.Lyapunov", skip_all)]
    async fn lyapunov(
        &self,
        request: Request<pb::LyapunovRequest>,
    ) -> Result<Response<pb::LyapunovResponse>, Status> {
        let call = call_of(&request)?;
        let wire = convert::lyapunov_request(request.get_ref()).map_err(Status::from)?;
        let response = serve(&self.state, &call, wire, analyses::lyapunov, |out| {
            Ok(convert::lyapunov_response(
                &render::analysis::lyapunov_response(out),
            ))
        })
        .await
        .map_err(Status::from)?;
        Ok(Response::new(response))
    }

    #[tracing::instrument(name = "grpc.Predictability", skip_all)]
    async fn predictability(
        &self,
        request: Request<pb::PredictabilityRequest>,
    ) -> Result<Response<pb::PredictabilityResponse>, Status> {
        let call = call_of(&request)?;
        let wire = convert::predictability_request(request.get_ref()).map_err(Status::from)?;
        let response = serve(&self.state, &call, wire, analyses::predictability, |f| {
            Ok(convert::predictability_response(
                &render::analysis::predictability_response(&f.spec, &f.report),
            ))
        })
        .await
        .map_err(Status::from)?;
        Ok(Response::new(response))
    }

    #[tracing::instrument(name = "grpc.Bifurcation", skip_all)]
    async fn bifurcation(
        &self,
        request: Request<pb::BifurcationRequest>,
    ) -> Result<Response<pb::BifurcationResponse>, Status> {
        let call = call_of(&request)?;
        let wire = convert::bifurcation_request(request.get_ref()).map_err(Status::from)?;
        let response = serve(&self.state, &call, wire, analyses::bifurcation, |d| {
            Ok(convert::bifurcation_response(
                &render::analysis::bifurcation_response(
                    d.spec.spec.b,
                    d.spec.composite.is_some(),
                    &d.columns,
                ),
            ))
        })
        .await
        .map_err(Status::from)?;
        Ok(Response::new(response))
    }

    async fn vicinity_sweep(
        &self,
        request: Request<pb::VicinitySweepRequest>,
    ) -> Result<Response<pb::VicinitySweepResponse>, Status> {
        let call = call_of(&request)?;
        super::simulate::vicinity_sweep(&self.state, &call, request.into_inner()).await
    }

    async fn surveillance(
        &self,
        request: Request<pb::SurveillanceRequest>,
    ) -> Result<Response<pb::SurveillanceResponse>, Status> {
        let call = call_of(&request)?;
        super::simulate::surveillance(&self.state, &call, request.into_inner()).await
    }
}

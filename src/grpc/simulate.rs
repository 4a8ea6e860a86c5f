//! `Simulate`, `VicinitySweep` and `Surveillance`: the robot-following
//! resources, through the same wire types, validation and core as
//! `POST /v1/simulations`, `/v1/analysis/vicinity` and
//! `/v1/analysis/surveillance`.

use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Response, Status};
use tracing::Span;

use super::convert;
use super::pb;
use super::service::{BoxStream, outbox};
use super::waypoint_stream::MAX_BATCH;
use crate::domain::simulation::SimulationSpec;
use crate::error::ServiceError;
use crate::render;
use crate::service::exec::serve;
use crate::service::simulations;
use crate::service::stream::{Ending, Gone, Outbox, SimulationSource, Sink, drive};
use crate::service::{AppState, Call};
use crate::wire::OrientationWire;
use crate::wire::simulation::{
    EndWire, LapSummaryWire, LapWire, PoseWire, RecommendationWire, RobotSampleWire, RobotWire,
    RunReportWire, SimulationRequest, SurveillanceReportWire, SurveillanceRequest,
    SurveillanceWire, SweepAdaptationWire, SweepPointWire, SweepVicinityWire, VicinitySweepRequest,
};
use patrol_core::robot::RobotSample;

/// Default states per streamed message.
const DEFAULT_SAMPLES_PER_MESSAGE: u32 = 1024;

fn robot(r: Option<&pb::Robot>) -> Option<RobotWire> {
    r.map(|r| RobotWire {
        k1: r.k1,
        k2: r.k2,
        switch_radius: r.switch_radius,
        dt: r.dt,
        stall_timeout: r.stall_timeout,
        output_interval: r.output_interval,
        v_max: r.v_max,
        omega_max: r.omega_max,
        linear_acceleration_max: r.linear_acceleration_max,
        angular_acceleration_max: r.angular_acceleration_max,
        wheel_radius: r.wheel_radius,
        track_width: r.track_width,
        initial_pose: r.initial_pose.map(|p| PoseWire {
            x: p.x,
            y: p.y,
            theta: p.theta,
        }),
    })
}

fn end(e: Option<&pb::SimulationEnd>) -> Option<EndWire> {
    e.map(|e| EndWire {
        laps: e.laps,
        waypoints: e.waypoints,
        duration: e.duration,
    })
}

fn surveillance_settings(s: Option<&pb::SurveillanceSettings>) -> Option<SurveillanceWire> {
    s.map(|s| SurveillanceWire {
        sensor_range: s.sensor_range,
        spacing: s.spacing,
    })
}

fn pose(p: PoseWire) -> pb::Pose {
    pb::Pose {
        x: p.x,
        y: p.y,
        theta: p.theta,
    }
}

fn sample(s: &RobotSampleWire) -> pb::RobotSample {
    pb::RobotSample {
        t: s.t,
        x: s.x,
        y: s.y,
        theta: s.theta,
        v: s.v,
        omega: s.omega,
        target_index: s.target_index,
        omega_left: s.omega_left,
        omega_right: s.omega_right,
    }
}

fn lap(l: &LapWire) -> pb::Lap {
    pb::Lap {
        lap: l.lap,
        start_time: l.start_time,
        end_time: l.end_time,
        time: l.time,
        length: l.length,
        mean_speed: l.mean_speed,
        max_distance_from_contour: l.max_distance_from_contour,
        coverage: l.coverage,
    }
}

fn summary(s: &LapSummaryWire) -> pb::LapSummary {
    pb::LapSummary {
        laps: s.laps,
        total_length: s.total_length,
        total_time: s.total_time,
        mean_length: s.mean_length,
        mean_time: s.mean_time,
        mean_speed: s.mean_speed,
        min_length: s.min_length,
        max_length: s.max_length,
        max_distance_from_contour: s.max_distance_from_contour,
        mean_coverage: s.mean_coverage,
    }
}

fn surveillance_report(s: &SurveillanceReportWire) -> pb::SurveillanceReport {
    pb::SurveillanceReport {
        sensor_range: s.sensor_range,
        boundary_points: s.boundary_points,
        time: s.time,
        watched_fraction: s.watched_fraction,
        worst_idleness: s.worst_idleness,
        mean_idleness: s.mean_idleness,
    }
}

fn run_report(r: &RunReportWire) -> pb::RunReport {
    pb::RunReport {
        steps: r.steps,
        time: r.time,
        waypoints_reached: r.waypoints_reached,
        path_length: r.path_length,
        pose: Some(pose(r.pose)),
        output_interval: r.output_interval,
        surveillance: r.surveillance.as_ref().map(surveillance_report),
    }
}

fn sweep_point(p: &SweepPointWire) -> pb::SweepPoint {
    pb::SweepPoint {
        diameter: p.diameter,
        lap_length: p.lap_length,
        lap_time: p.lap_time,
        simulated_lap_time: p.simulated_lap_time,
        simulated_mean_speed: p.simulated_mean_speed,
        max_distance_from_contour: p.max_distance_from_contour,
    }
}

fn recommendation(r: &RecommendationWire) -> pb::Recommendation {
    pb::Recommendation {
        diameter: r.diameter,
        lap_length: r.lap_length,
        lap_time: r.lap_time,
        relative_error: r.relative_error,
        simulated_lap_time: r.simulated_lap_time,
        target_lap_time: r.target_lap_time,
        evaluations: r.evaluations.iter().map(sweep_point).collect(),
    }
}

/// The (samples, spacing) of a request's `sampling` oneof.
macro_rules! sampling {
    ($module:ident, $value:expr) => {
        match $value {
            Some(pb::$module::Sampling::Samples(n)) => (Some(n), None),
            Some(pb::$module::Sampling::Spacing(d)) => (None, Some(d)),
            None => (None, None),
        }
    };
}

fn simulation_request(req: &pb::SimulateRequest) -> Result<SimulationRequest, ServiceError> {
    let (samples, spacing) = sampling!(simulate_request, req.sampling);
    Ok(SimulationRequest {
        contour: convert::contour(req.contour.as_ref(), "/contour")?,
        samples,
        spacing,
        vicinity: convert::vicinity(req.vicinity.as_ref()),
        chaos: convert::chaos(req.chaos.as_ref()),
        robot: robot(req.robot.as_ref()),
        end: end(req.end.as_ref()),
        surveillance: surveillance_settings(req.surveillance.as_ref()),
        origin: None,
        export: None,
    })
}

/// `Simulate`: the sampled states in messages of `batch_size`, the last one
/// with the laps and the run report. A run that fails (a stalled robot, a
/// spent step budget) or is stopped by a shutdown ends the stream with the
/// status HTTP's stream ends with a problem for.
///
/// # Errors
/// INVALID_ARGUMENT naming the field; RESOURCE_EXHAUSTED beyond
/// `max_streams` or `max_streams_per_client`; UNAVAILABLE while shutting
/// down.
pub async fn simulate(
    state: &AppState,
    call: &Call,
    req: pb::SimulateRequest,
) -> Result<Response<BoxStream<pb::SimulateResponse>>, Status> {
    let per_message = req.batch_size.unwrap_or(DEFAULT_SAMPLES_PER_MESSAGE);
    if !(1..=MAX_BATCH).contains(&per_message) {
        return Err(Status::from(ServiceError::invalid(
            "/batch_size",
            format!("batch_size = {per_message} is out of range: expected 1 to {MAX_BATCH}"),
        )));
    }
    let wire = simulation_request(&req).map_err(Status::from)?;
    let spec = simulations::open_stream(state, call, wire)
        .await
        .map_err(Status::from)?;
    let permit = state.admit_stream(call).map_err(Status::from)?;
    let (tx, rx) = mpsc::channel(state.config().stream_buffer);
    let out = outbox(state, tx);
    let state = state.clone();
    let span = Span::current();
    tokio::task::spawn_blocking(move || {
        let _entered = span.enter();
        let _permit = permit;
        let _open = state.metrics().open_stream();
        produce(&state, &spec, per_message as usize, &out);
    });
    Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
}

/// Turns batches of robot states into `SimulateResponse`s, the last with
/// the run's laps and report; counts the simulation's steps as they are
/// taken.
struct SampleBatches<'a> {
    state: &'a AppState,
    out: &'a Outbox<Result<pb::SimulateResponse, Status>>,
    counted: u64,
}

impl Sink<SimulationSource<'_>> for SampleBatches<'_> {
    fn batch(
        &mut self,
        source: &SimulationSource<'_>,
        samples: &[RobotSample],
        ending: Option<&Ending>,
    ) -> Result<(), Gone> {
        let sim = source.simulation();
        self.state
            .metrics()
            .add_simulation_steps(sim.steps() - self.counted);
        self.counted = sim.steps();
        let end = matches!(ending, Some(Ending::Finished)).then(|| {
            let wire = render::simulation::stream_end(
                sim.laps(),
                sim.lap_summary().as_ref(),
                &sim.report(),
                sim.output_interval(),
            );
            pb::SimulationSummary {
                laps: wire.laps.iter().map(lap).collect(),
                summary: wire.summary.as_ref().map(summary),
                report: Some(run_report(&wire.report)),
            }
        });
        if !samples.is_empty() || end.is_some() {
            let samples = samples
                .iter()
                .map(|s| sample(&RobotSampleWire::from(s)))
                .collect();
            self.out.send(Ok(pb::SimulateResponse { samples, end }))?;
        }
        if let Some(Ending::Failed(e)) = ending {
            let _ = self.out.send(Err(e.to_grpc_status()));
        }
        Ok(())
    }

    fn closing(&mut self, _: &SimulationSource<'_>) {
        let _ = self.out.send(Err(Status::from(ServiceError::ShuttingDown)));
    }
}

fn produce(
    state: &AppState,
    spec: &SimulationSpec,
    per_message: usize,
    out: &Outbox<Result<pb::SimulateResponse, Status>>,
) {
    let mut sink = SampleBatches {
        state,
        out,
        counted: 0,
    };
    drive(
        &mut SimulationSource::new(spec),
        &mut sink,
        per_message,
        &state.closing_flag(),
    );
}

/// `VicinitySweep`.
///
/// # Errors
/// INVALID_ARGUMENT naming the field.
pub async fn vicinity_sweep(
    state: &AppState,
    call: &Call,
    req: pb::VicinitySweepRequest,
) -> Result<Response<pb::VicinitySweepResponse>, Status> {
    let (samples, spacing) = sampling!(vicinity_sweep_request, req.sampling);
    let wire = VicinitySweepRequest {
        contour: convert::contour(req.contour.as_ref(), "/contour").map_err(Status::from)?,
        samples,
        spacing,
        vicinity: req.vicinity.map(|v| SweepVicinityWire {
            adaptation: match v.adaptation() {
                pb::SweepAdaptation::Unspecified => None,
                pb::SweepAdaptation::Fit => Some(SweepAdaptationWire::Fit),
                pb::SweepAdaptation::Paper => Some(SweepAdaptationWire::Paper),
            },
            orientation: match v.orientation() {
                pb::Orientation::Unspecified => None,
                pb::Orientation::Fixed => Some(OrientationWire::Fixed),
                pb::Orientation::Tangent => Some(OrientationWire::Tangent),
            },
        }),
        chaos: convert::chaos(req.chaos.as_ref()),
        robot: robot(req.robot.as_ref()),
        diameter_min: req.diameter_min,
        diameter_max: req.diameter_max,
        steps: req.steps,
        laps: req.laps,
        mean_speed: req.mean_speed,
        target_lap_time: req.target_lap_time,
        tolerance: req.tolerance,
    };
    let out = serve(state, call, wire, simulations::sweep, |out| {
        Ok(render::simulation::sweep_response(out))
    })
    .await
    .map_err(Status::from)?;
    Ok(Response::new(pb::VicinitySweepResponse {
        laps: out.laps,
        mean_speed: out.mean_speed,
        points: out.points.iter().map(sweep_point).collect(),
        recommendation: out.recommendation.as_ref().map(recommendation),
    }))
}

/// `Surveillance`.
///
/// # Errors
/// INVALID_ARGUMENT naming the field.
pub async fn surveillance(
    state: &AppState,
    call: &Call,
    req: pb::SurveillanceRequest,
) -> Result<Response<pb::SurveillanceResponse>, Status> {
    let (samples, spacing) = sampling!(surveillance_request, req.sampling);
    let settings = surveillance_settings(req.surveillance.as_ref()).ok_or_else(|| {
        Status::from(ServiceError::invalid(
            "/surveillance",
            "missing field `surveillance`: give the sensor_range",
        ))
    })?;
    let wire = SurveillanceRequest {
        contour: convert::contour(req.contour.as_ref(), "/contour").map_err(Status::from)?,
        samples,
        spacing,
        vicinity: convert::vicinity(req.vicinity.as_ref()),
        chaos: convert::chaos(req.chaos.as_ref()),
        robot: robot(req.robot.as_ref()),
        end: end(req.end.as_ref()),
        surveillance: settings,
        profile: None,
    };
    let out = serve(state, call, wire, simulations::surveillance, |out| {
        Ok(render::simulation::surveillance_response(out))
    })
    .await
    .map_err(Status::from)?;
    Ok(Response::new(pb::SurveillanceResponse {
        surveillance: Some(surveillance_report(&out.surveillance)),
        laps: out.laps.iter().map(lap).collect(),
        summary: out.summary.as_ref().map(summary),
    }))
}

//! `POST /v1/simulations/stream`: the robot's sampled states as NDJSON, then
//! its lap metrics.
//!
//! As for waypoint streams: a producer on the blocking pool runs the
//! simulation and sends chunks of [`CHUNK`] states into a bounded channel
//! of `stream_buffer` chunks that the response body drains. A slow client
//! parks the producer (backpressure), a client that goes away stops it at
//! its next send, and on shutdown it ends with a problem-details line. Each
//! stream holds the simulation's O(1) state, one chunk and the channel,
//! whatever its length; its cost is capped by `max_steps`.

use std::sync::atomic::{AtomicBool, Ordering};

use axum::Extension;
use axum::body::Bytes;
use axum::extract::State;
use axum::response::Response;
use tokio::sync::mpsc;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call};
use crate::domain::simulation::{Output, SimulationSpec};
use crate::error::{Problem, ServiceError};
use crate::metrics::Metrics;
use crate::render::simulation::stream_end;
use crate::service::exec::blocking;
use crate::wire::simulation::{RobotSampleWire, SimulationRequest, SimulationStreamLine};

/// Sampled states per chunk sent to the client.
pub const CHUNK: usize = 64;

/// Streams a simulation: one sampled state per line
/// (`{"t","x","y","theta","v","omega","target_index"}`, with
/// `omega_left`/`omega_right` given a wheel geometry), then one last line:
/// the lap metrics `{"laps": [...], "summary": {...}, "report": {...}}`
/// when the run reaches its end condition, or problem details (with `type`
/// and `status`) when it stops early: the robot stalled or passed the
/// service's `max_steps` (422, naming the member to change), or the service
/// is shutting down (503). The request is that of `/v1/simulations`; a
/// stream has no cap on the states it sends.
#[utoipa::path(
    post,
    path = "/v1/simulations/stream",
    tag = "simulations",
    request_body(content = SimulationRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Sampled states, one JSON object per line, then the lap metrics or a problem", content(
            (SimulationStreamLine = "application/x-ndjson", example = json!({"t": 0.5, "x": 5.25574138878707, "y": 0.056965842916610984, "theta": -0.23167145566451347, "v": 0.6533033574597646, "omega": -1.320491613941893, "target_index": 0, "omega_left": 17.02754199102097, "omega_right": 9.104592307369614})),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, with a JSON pointer per invalid member", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many streams or requests, shutting down, or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(_ndjson): Accept<{ offers::STREAM }>,
    ApiJson(request): ApiJson<SimulationRequest>,
) -> Result<Response, ServiceError> {
    let limits = state.limits().clone();
    // Parsing builds the simulation (its boundary monitor can hold 200,000
    // points), so it runs off the async threads too.
    let spec = blocking(&call, move |_| {
        SimulationSpec::parse(&request, &limits, Output::Stream)
    })
    .await?;
    super::ndjson_stream(&state, move |tx, closing, metrics| {
        produce(&spec, tx, closing, metrics);
    })
}

/// Why a producer stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    /// The run reached its end; the last line is the lap metrics.
    Finished,
    /// The client went away.
    ClientGone,
    /// The service is shutting down; the last line says so.
    Closing,
    /// The run failed (a stall, the step budget); the last line says why.
    Failed,
}

/// Runs the simulation into `tx` until it ends, the receiver is gone, or
/// `closing` is set.
pub fn produce(
    spec: &SimulationSpec,
    tx: &mpsc::Sender<Bytes>,
    closing: &AtomicBool,
    metrics: &Metrics,
) -> Stopped {
    let mut sim = spec.simulation.clone();
    let mut chunk = Vec::with_capacity(CHUNK * 160);
    let mut counted = 0;
    let mut count_steps = |steps: u64| {
        metrics.add_simulation_steps(steps - counted);
        counted = steps;
    };
    loop {
        if closing.load(Ordering::Relaxed) {
            count_steps(sim.steps());
            let mut line = line(&SimulationStreamLine::Stopped(
                ServiceError::ShuttingDown.problem(),
            ));
            line.push(b'\n');
            let _ = tx.blocking_send(Bytes::from(line));
            tracing::info!(time = sim.time(), "simulation stream ended: shutting down");
            return Stopped::Closing;
        }
        chunk.clear();
        let mut stop = None;
        for _ in 0..CHUNK {
            let last = match sim.next() {
                Some(Ok(sample)) => SimulationStreamLine::Sample(RobotSampleWire::from(&sample)),
                Some(Err(e)) => {
                    stop = Some(Stopped::Failed);
                    SimulationStreamLine::Stopped(spec.run_error(&e).problem())
                }
                None => {
                    stop = Some(Stopped::Finished);
                    SimulationStreamLine::End(stream_end(
                        sim.laps(),
                        sim.lap_summary().as_ref(),
                        &sim.report(),
                        sim.output_interval(),
                    ))
                }
            };
            chunk.extend_from_slice(&line(&last));
            chunk.push(b'\n');
            if stop.is_some() {
                break;
            }
        }
        count_steps(sim.steps());
        if tx.blocking_send(Bytes::copy_from_slice(&chunk)).is_err() {
            tracing::debug!("simulation stream ended: client gone");
            return Stopped::ClientGone;
        }
        if let Some(stop) = stop {
            return stop;
        }
    }
}

fn line(value: &SimulationStreamLine) -> Vec<u8> {
    // A line of finite numbers and strings always serialises.
    serde_json::to_vec(value).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Limits;

    fn spec(json: &str) -> SimulationSpec {
        let req: SimulationRequest = serde_json::from_str(json).unwrap();
        SimulationSpec::parse(&req, &Limits::default(), Output::Stream).unwrap()
    }

    fn lines(rx: &mut mpsc::Receiver<Bytes>) -> Vec<serde_json::Value> {
        let mut lines = Vec::new();
        while let Ok(chunk) = rx.try_recv() {
            for l in String::from_utf8(chunk.to_vec()).unwrap().lines() {
                lines.push(serde_json::from_str(l).unwrap());
            }
        }
        lines
    }

    #[test]
    fn a_finished_run_ends_with_its_laps() {
        let spec = spec(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"robot":{"output_interval":1},"end":{"laps":1}}"#,
        );
        let (tx, mut rx) = mpsc::channel(1024);
        let metrics = Metrics::default();
        let stopped = produce(&spec, &tx, &AtomicBool::new(false), &metrics);
        assert_eq!(stopped, Stopped::Finished);
        let lines = lines(&mut rx);
        let (end, samples) = lines.split_last().unwrap();
        assert_eq!(end["laps"].as_array().unwrap().len(), 1);
        assert_eq!(end["summary"]["laps"], 1);
        assert_eq!(samples.last().unwrap()["target_index"], 40);
        assert_eq!(
            end["report"]["steps"].as_u64(),
            Some(metrics.simulation_steps())
        );
        assert!(samples.iter().all(|s| s.get("t").is_some()));
    }

    #[test]
    fn producer_stops_when_the_receiver_is_gone() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, rx) = mpsc::channel(2);
        drop(rx);
        let metrics = Metrics::default();
        assert_eq!(
            produce(&spec, &tx, &AtomicBool::new(false), &metrics),
            Stopped::ClientGone
        );
        // One chunk of states every 0.1 s: 63 intervals of 10 steps.
        assert_eq!(metrics.simulation_steps(), 630);
    }

    #[test]
    fn closing_ends_with_a_problem() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, mut rx) = mpsc::channel(4);
        assert_eq!(
            produce(&spec, &tx, &AtomicBool::new(true), &Metrics::default()),
            Stopped::Closing
        );
        let lines = lines(&mut rx);
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0]["status"], 503);
    }

    #[test]
    fn a_spent_budget_ends_with_a_problem_naming_the_end() {
        let req: SimulationRequest = serde_json::from_str(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"end":{"waypoints":1000}}"#,
        )
        .unwrap();
        let limits = Limits {
            max_steps: 2000,
            ..Limits::default()
        };
        let spec = SimulationSpec::parse(&req, &limits, Output::Stream).unwrap();
        let (tx, mut rx) = mpsc::channel(64);
        assert_eq!(
            produce(&spec, &tx, &AtomicBool::new(false), &Metrics::default()),
            Stopped::Failed
        );
        let lines = lines(&mut rx);
        let last = lines.last().unwrap();
        assert_eq!(last["status"], 422);
        assert_eq!(last["errors"][0]["pointer"], "/end/waypoints");
    }
}

//! `POST /v1/simulations/stream`: the robot's sampled states as NDJSON, then
//! its lap metrics.
//!
//! As for waypoint streams: a producer on the blocking pool runs the
//! simulation and sends chunks of [`CHUNK`] states into a bounded channel
//! of `stream_buffer` chunks that the response body drains. A slow client
//! parks the producer (backpressure), a client that goes away (or takes
//! nothing for `write_timeout_ms`) stops it at its next send, and on
//! shutdown it ends with a problem-details line. Each
//! stream holds the simulation's O(1) state, one chunk and the channel,
//! whatever its length; its cost is capped by `max_steps`.

use std::sync::atomic::AtomicBool;

use axum::Extension;
use axum::body::Bytes;
use axum::extract::State;
use axum::response::Response;

use super::extract::{Accept, ApiJson, offers};
use super::{AppState, Call};
use crate::domain::simulation::SimulationSpec;
use crate::error::{Problem, ServiceError};
use crate::metrics::Metrics;
use crate::render::simulation::stream_end;
use crate::service::simulations;
use crate::service::stream::{EndReason, Ending, Gone, Outbox, SimulationSource, Sink, drive};
use crate::wire::simulation::{RobotSampleWire, SimulationRequest, SimulationStreamLine};
use patrol_core::Simulation;
use patrol_core::robot::RobotSample;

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
    let spec = simulations::open_stream(&state, &call, request).await?;
    super::ndjson_stream(
        &state,
        &call,
        crate::render::Format::Ndjson,
        move |out, closing, metrics| {
            produce(&spec, out, closing, metrics);
        },
    )
}

/// Turns batches of robot states into NDJSON chunks on the response's
/// channel, counting the simulation's steps as they are taken.
struct NdjsonStates<'a> {
    out: &'a Outbox<Bytes>,
    metrics: &'a Metrics,
    chunk: Vec<u8>,
    counted: u64,
}

impl NdjsonStates<'_> {
    fn count_steps(&mut self, sim: &Simulation) {
        self.metrics
            .add_simulation_steps(sim.steps() - self.counted);
        self.counted = sim.steps();
    }
}

impl Sink<SimulationSource<'_>> for NdjsonStates<'_> {
    fn batch(
        &mut self,
        source: &SimulationSource<'_>,
        samples: &[RobotSample],
        ending: Option<&Ending>,
    ) -> Result<(), Gone> {
        let sim = source.simulation();
        self.chunk.clear();
        for sample in samples {
            self.chunk
                .extend_from_slice(&line(&SimulationStreamLine::Sample(RobotSampleWire::from(
                    sample,
                ))));
            self.chunk.push(b'\n');
        }
        let last = match ending {
            None => None,
            Some(Ending::Finished) => Some(SimulationStreamLine::End(stream_end(
                sim.laps(),
                sim.lap_summary().as_ref(),
                &sim.report(),
                sim.output_interval(),
            ))),
            Some(Ending::Failed(e)) => Some(SimulationStreamLine::Stopped(e.problem())),
        };
        if let Some(last) = last {
            self.chunk.extend_from_slice(&line(&last));
            self.chunk.push(b'\n');
        }
        self.count_steps(sim);
        self.out.send(Bytes::copy_from_slice(&self.chunk))
    }

    fn closing(&mut self, source: &SimulationSource<'_>) {
        let sim = source.simulation();
        self.count_steps(sim);
        let mut line = line(&SimulationStreamLine::Stopped(
            ServiceError::ShuttingDown.problem(),
        ));
        line.push(b'\n');
        let _ = self.out.send(Bytes::from(line));
        tracing::info!(time = sim.time(), "simulation stream ended: shutting down");
    }
}

/// Streams `spec`'s sampled states into `out` in chunks of [`CHUNK`], then
/// its lap metrics, until the run ends or fails, the client goes away or
/// stops reading, or the service closes (the stream then ends with a
/// problem).
pub fn produce(
    spec: &SimulationSpec,
    out: &Outbox<Bytes>,
    closing: &AtomicBool,
    metrics: &Metrics,
) -> EndReason {
    let mut sink = NdjsonStates {
        out,
        metrics,
        chunk: Vec::with_capacity(CHUNK * 160),
        counted: 0,
    };
    let end = drive(&mut SimulationSource::new(spec), &mut sink, CHUNK, closing);
    if end == EndReason::ClientGone {
        tracing::debug!("simulation stream ended: client gone");
    }
    end
}

fn line(value: &SimulationStreamLine) -> Vec<u8> {
    // A line of finite numbers and strings always serialises.
    serde_json::to_vec(value).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Limits;
    use crate::domain::simulation::Output;
    use std::sync::Arc;
    use std::time::Duration;
    use tokio::sync::mpsc;

    fn outbox(tx: mpsc::Sender<Bytes>) -> Outbox<Bytes> {
        Outbox::new(tx, Duration::from_secs(60), Arc::new(Metrics::default()))
    }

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
        let stopped = produce(&spec, &outbox(tx), &AtomicBool::new(false), &metrics);
        assert_eq!(stopped, EndReason::Finished);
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
            produce(&spec, &outbox(tx), &AtomicBool::new(false), &metrics),
            EndReason::ClientGone
        );
        // One chunk of states every 0.1 s: 63 intervals of 10 steps.
        assert_eq!(metrics.simulation_steps(), 630);
    }

    #[test]
    fn closing_ends_with_a_problem() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let (tx, mut rx) = mpsc::channel(4);
        assert_eq!(
            produce(
                &spec,
                &outbox(tx),
                &AtomicBool::new(true),
                &Metrics::default()
            ),
            EndReason::Closing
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
            produce(
                &spec,
                &outbox(tx),
                &AtomicBool::new(false),
                &Metrics::default()
            ),
            EndReason::Failed
        );
        let lines = lines(&mut rx);
        let last = lines.last().unwrap();
        assert_eq!(last["status"], 422);
        assert_eq!(last["errors"][0]["pointer"], "/end/waypoints");
    }
}

//! `POST /v1/fleet/simulations` and `POST /v1/fleet/simulations/stream`:
//! a fleet's robots under the Lee law on one clock.

use std::sync::atomic::AtomicBool;

use axum::Extension;
use axum::body::Bytes;
use axum::extract::State;
use axum::response::Response;
use patrol_core::robot::FleetSample;

use super::extract::{Accept, ApiJson, offers};
use super::stream::send_line;
use super::{AppState, Call, respond};
use crate::domain::simulation::FleetSimulationSpec;
use crate::error::{Problem, ServiceError};
use crate::metrics::Metrics;
use crate::render;
use crate::render::fleet::simulation_stream_end;
use crate::service::exec::serve;
use crate::service::fleets::{self, FleetSimulationSource};
use crate::service::stream::{EndReason, Ending, Gone, Outbox, Sink, drive};
use crate::wire::fleet::{
    FleetSampleWire, FleetSimulationRequest, FleetSimulationResponse, FleetSimulationStreamLine,
};
use crate::wire::simulation::RobotSampleWire;

/// Simulates a fleet: every robot of a fleet plan (`robots`, each on its
/// derived orbit from its offset) follows its waypoints under the Lee et
/// al. law on one clock, starting at rest on its first sample. Each
/// robot's run is the single-robot simulation of its plan, bit for bit,
/// unless `min_separation` is kept: then, whenever two robots would end an
/// RK4 step closer than it, the one behind along the contour is slowed to
/// ½ or ¼ of its command, or held for the step. The response gives each
/// robot's states, laps, report and waypoints; the closest two robots
/// came and when; the separation's violations (none when kept) and what
/// keeping it cost each robot; and, with a sensor, the boundary's coverage
/// and idleness under the whole team beside the ideal of k robots evenly
/// spaced at the team's mean speed.
///
/// A response holds at most `max_samples_out` states and `max_count`
/// waypoints over all robots; the robots share the service's `max_steps`.
/// The representation follows `Accept`: `application/json` (default),
/// `image/svg+xml` (the map: each robot's path in its own colour) or
/// `application/geo+json` (the contour, and each robot's path and reached
/// waypoints in WGS 84: for a run on the Earth).
#[utoipa::path(
    post,
    path = "/v1/fleet/simulations",
    tag = "fleets",
    request_body(content = FleetSimulationRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "Every robot's run and the fleet's figures", content(
            (FleetSimulationResponse = "application/json"),
            (String = "image/svg+xml"),
            (serde_json::Value = "application/geo+json", example = json!({"type": "FeatureCollection", "features": []})),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, robots that start closer than the separation they keep, a robot that stalls, or a run over the service's caps, with a JSON pointer per member at fault", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Overloaded, shutting down or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::FLEET_SIMULATION }>,
    ApiJson(request): ApiJson<FleetSimulationRequest>,
) -> Result<Response, ServiceError> {
    let rendered = serve(&state, &call, request, fleets::simulate, move |run| {
        render::fleet::render_simulation(format, &run.spec, &run.output)
    })
    .await?;
    Ok(respond(rendered))
}

/// States per chunk sent to the client.
const CHUNK: usize = 64;

/// Streams a fleet simulation: one state per line, `{"robot", "t", "x",
/// "y", "theta", "v", "omega", "target_index"}`, in time order (robots in
/// the request's order within a step), then one last line: every robot's
/// laps and report with the fleet's figures (`{"robots": [...], "time",
/// "steps", "closest_approach", ...}`) when every robot has ended, or
/// problem details when the run stops early (a robot stalled or spent its
/// share of `max_steps`: 422 naming the robot and the member; shutting
/// down: 503). The request is that of `/v1/fleet/simulations`, without
/// its caps.
#[utoipa::path(
    post,
    path = "/v1/fleet/simulations/stream",
    tag = "fleets",
    request_body(content = FleetSimulationRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "States, one JSON object per line, then the fleet's figures or a problem", content(
            (FleetSimulationStreamLine = "application/x-ndjson", example = json!({"robot": "alpha", "t": 0.5, "x": 5.25574138878707, "y": 0.056965842916610984, "theta": -0.23167145566451347, "v": 0.6533033574597646, "omega": -1.320491613941893, "target_index": 0})),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "No acceptable representation", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, with a JSON pointer per invalid member", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Too many streams or requests, shutting down, or timed out; retry", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn stream(
    State(state): State<AppState>,
    Extension(call): Extension<Call>,
    Accept(format): Accept<{ offers::STREAM }>,
    ApiJson(request): ApiJson<FleetSimulationRequest>,
) -> Result<Response, ServiceError> {
    let spec = fleets::open_simulation_stream(&state, &call, request).await?;
    super::ndjson_stream(&state, &call, format, move |out, closing, metrics| {
        produce(&spec, out, closing, metrics);
    })
}

/// Turns a fleet's batches of states into NDJSON chunks, counting the
/// robots' steps as they are taken.
struct NdjsonFleetStates<'a> {
    spec: &'a FleetSimulationSpec,
    out: &'a Outbox<Bytes>,
    metrics: &'a Metrics,
    chunk: Vec<u8>,
    counted: u64,
}

impl NdjsonFleetStates<'_> {
    fn count_steps(&mut self, source: &FleetSimulationSource<'_>) {
        let steps = source.simulation().robot_steps();
        self.metrics.add_simulation_steps(steps - self.counted);
        self.counted = steps;
    }

    fn push(&mut self, line: &FleetSimulationStreamLine) {
        // A line of finite numbers and strings always serialises.
        let _ = serde_json::to_writer(&mut self.chunk, line);
        self.chunk.push(b'\n');
    }
}

impl Sink<FleetSimulationSource<'_>> for NdjsonFleetStates<'_> {
    fn batch(
        &mut self,
        source: &FleetSimulationSource<'_>,
        samples: &[FleetSample],
        ending: Option<&Ending>,
    ) -> Result<(), Gone> {
        self.chunk.clear();
        for s in samples {
            self.push(&FleetSimulationStreamLine::Sample(FleetSampleWire {
                robot: self.spec.fleet.robots[s.robot].id.clone(),
                sample: RobotSampleWire::from(&s.sample),
            }));
        }
        match ending {
            None => {}
            Some(Ending::Finished) => self.push(&FleetSimulationStreamLine::End(
                simulation_stream_end(self.spec, source.simulation()),
            )),
            Some(Ending::Failed(e)) => {
                self.push(&FleetSimulationStreamLine::Stopped(e.problem()));
            }
        }
        self.count_steps(source);
        if self.chunk.is_empty() {
            return Ok(());
        }
        self.out.send(Bytes::copy_from_slice(&self.chunk))
    }

    fn closing(&mut self, source: &FleetSimulationSource<'_>) {
        self.count_steps(source);
        send_line(
            self.out,
            &FleetSimulationStreamLine::Stopped(ServiceError::ShuttingDown.problem()),
        );
        tracing::info!(
            time = source.simulation().time(),
            "fleet simulation stream ended: shutting down"
        );
    }
}

/// Streams `spec`'s states into `out` in chunks of [`CHUNK`], then the
/// fleet's figures, until the run ends or fails, the client goes away or
/// stops reading, or the service closes.
pub fn produce(
    spec: &FleetSimulationSpec,
    out: &Outbox<Bytes>,
    closing: &AtomicBool,
    metrics: &Metrics,
) -> EndReason {
    let mut sink = NdjsonFleetStates {
        spec,
        out,
        metrics,
        chunk: Vec::with_capacity(CHUNK * 180),
        counted: 0,
    };
    let end = drive(
        &mut FleetSimulationSource::new(spec),
        &mut sink,
        CHUNK,
        closing,
    );
    if end == EndReason::ClientGone {
        tracing::debug!("fleet simulation stream ended: client gone");
    }
    end
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Limits;
    use crate::domain::simulation::Output;
    use std::sync::Arc;
    use std::time::Duration;
    use tokio::sync::mpsc;

    fn spec(json: &str) -> FleetSimulationSpec {
        let req: FleetSimulationRequest = serde_json::from_str(json).unwrap();
        FleetSimulationSpec::parse(&req, &Limits::default(), Output::Stream).unwrap()
    }

    #[test]
    fn a_stream_is_the_response_in_time_order_then_the_figures() {
        let json = r#"{"contour":{"type":"circle","radius":5},"samples":40,"vicinity":{"diameter":1},"robots":[{"id":"a"},{"id":"b"},{"id":"c"}],"robot":{"output_interval":0.5},"end":{"laps":1},"min_separation":1}"#;
        let spec = spec(json);
        let (tx, mut rx) = mpsc::channel(4096);
        let metrics = Metrics::default();
        let out = Outbox::new(tx, Duration::from_secs(60), Arc::new(Metrics::default()));
        assert_eq!(
            produce(&spec, &out, &AtomicBool::new(false), &metrics),
            EndReason::Finished
        );
        let mut lines: Vec<serde_json::Value> = Vec::new();
        while let Ok(chunk) = rx.try_recv() {
            for l in String::from_utf8(chunk.to_vec()).unwrap().lines() {
                lines.push(serde_json::from_str(l).unwrap());
            }
        }
        let (end, states) = lines.split_last().unwrap();
        let whole = spec.compute().unwrap();
        for (i, id) in ["a", "b", "c"].iter().enumerate() {
            let mine: Vec<serde_json::Value> = states
                .iter()
                .filter(|s| s["robot"] == *id)
                .map(|s| {
                    let mut s = s.clone();
                    s.as_object_mut().unwrap().remove("robot");
                    s
                })
                .collect();
            let expected: Vec<serde_json::Value> = whole.samples[i]
                .iter()
                .map(|s| serde_json::to_value(RobotSampleWire::from(s)).unwrap())
                .collect();
            assert_eq!(mine, expected, "robot {id}");
            assert_eq!(end["robots"][i]["id"], *id);
            assert_eq!(end["robots"][i]["laps"].as_array().unwrap().len(), 1);
        }
        assert!(
            states
                .windows(2)
                .all(|w| w[0]["t"].as_f64() <= w[1]["t"].as_f64())
        );
        assert_eq!(end["separation"]["violation_count"], 0);
        assert!(end["closest_approach"]["distance"].as_f64().unwrap() >= 1.0);
        let steps: u64 = whole.report.robots.iter().map(|r| r.steps).sum();
        assert_eq!(metrics.simulation_steps(), steps);
    }
}

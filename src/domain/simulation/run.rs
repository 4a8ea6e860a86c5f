//! A simulation request: one robot under the Lee law along a plan, its states
//! collected into one response or streamed.

use patrol_core::contour::Contour;
use patrol_core::robot::{
    LapMetrics, LapSummary, RobotSample, Simulation, SimulationError, SimulationReport,
};
use patrol_core::{NoProgress, Progress, Waypoint};

use super::{DEFAULT_LAPS, RunRequest, SAMPLES_PER_REPORT, build_run, simulation_failure};
use crate::domain::{Limits, Problems, export_options};
use crate::error::ServiceError;
use crate::wire::simulation::SimulationRequest;

/// Whether a simulation's states are collected into one response or
/// streamed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// One response (`POST /v1/simulations`): the states, the waypoints
    /// reached, capped by `max_samples_out` and `max_count`.
    Response,
    /// A stream (`POST /v1/simulations/stream`): O(1) memory, capped only
    /// by `max_steps`.
    Stream,
}

/// A simulation request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct SimulationSpec {
    /// The contour curve (for drawing).
    pub curve: Contour,
    /// The simulation, validated and not started.
    pub simulation: Simulation,
    /// Where the local frame lies on the Earth, when it is known.
    pub frame: Option<crate::geo::LocalFrame>,
    /// How exports name frames, maps, orders and vehicles.
    pub export: crate::render::export::ExportOptions,
    /// Pointer of the end condition.
    end_pointer: &'static str,
    /// Most states and waypoints in a response.
    max_samples: u64,
    max_waypoints: u64,
}

/// A finished simulation.
#[derive(Debug, Clone)]
pub struct SimulationOutput {
    /// The sampled states.
    pub samples: Vec<RobotSample>,
    /// The completed laps (the first [`patrol_core::robot::MAX_LAP_RECORDS`]).
    pub laps: Vec<LapMetrics>,
    /// Figures over the completed laps.
    pub summary: Option<LapSummary>,
    /// Where the run ended.
    pub report: SimulationReport,
    /// The output interval used, seconds.
    pub output_interval: f64,
    /// The waypoints reached.
    pub waypoints: Vec<Waypoint>,
}

impl SimulationSpec {
    /// Parses a request against the service limits. For a response, what
    /// can be known before running is checked against the output caps: the
    /// waypoints a `laps` or `waypoints` end reaches, and the states a
    /// `duration` end samples.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(
        req: &SimulationRequest,
        limits: &Limits,
        output: Output,
    ) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        let export = export_options(req.export.as_ref(), None, &mut problems);
        problems.finish(Some(()))?;
        let (curve, simulation, end_pointer, frame) = build_run(
            RunRequest {
                contour: &req.contour,
                samples: req.samples,
                spacing: req.spacing,
                vicinity: req.vicinity.as_ref(),
                chaos: req.chaos.as_ref(),
                robot: req.robot.as_ref(),
                end: req.end.as_ref(),
                surveillance: req.surveillance.as_ref(),
                samples_states: true,
                origin: req.origin,
            },
            limits,
        )?;
        let spec = Self {
            curve,
            simulation,
            frame,
            export,
            end_pointer,
            max_samples: limits.max_samples_out,
            max_waypoints: limits.max_count,
        };
        if output == Output::Response {
            spec.check_caps(req, limits)?;
        }
        Ok(spec)
    }

    fn check_caps(&self, req: &SimulationRequest, limits: &Limits) -> Result<(), ServiceError> {
        let p = self.simulation.plan().contour().len() as u64;
        let stream_instead = "or stream it from /v1/simulations/stream";
        let end = req.end.unwrap_or_default();
        let waypoints = match (end.laps, end.waypoints) {
            (Some(laps), _) => Some(laps.saturating_mul(p)),
            (None, Some(n)) => Some(n),
            (None, None) if end.duration.is_none() => Some(DEFAULT_LAPS * p),
            (None, None) => None,
        };
        if let Some(n) = waypoints.filter(|&n| n > limits.max_count) {
            return Err(ServiceError::invalid(
                self.end_pointer,
                format!(
                    "the run reaches {n} waypoints, more than the {} a simulation response lists (the service's max_count): ask for less, {stream_instead}",
                    limits.max_count
                ),
            ));
        }
        if let Some(duration) = end.duration {
            let dt = self.simulation.params().dt();
            let every = (self.simulation.output_interval() / dt).round() as u64;
            // Steps 0, every, 2·every, … before the last step, and the last;
            // `Simulation::new` accepted the duration, so this is at least 1.
            let last = (duration / dt).ceil() as u64;
            let states = (last.max(1) - 1) / every.max(1) + 2;
            if states > limits.max_samples_out {
                return Err(ServiceError::invalid(
                    self.end_pointer,
                    format!(
                        "the run samples {states} states, more than the {} a simulation response holds (the service's max_samples_out): raise robot.output_interval, shorten it, {stream_instead}",
                        limits.max_samples_out
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Pointer of the end condition.
    pub fn end_pointer(&self) -> &'static str {
        self.end_pointer
    }

    /// Maps a failure of the run to the member at fault.
    pub fn run_error(&self, e: &SimulationError) -> ServiceError {
        simulation_failure(e, self.end_pointer)
    }

    /// Runs the simulation, collecting its states, within the output caps.
    /// CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] when the robot stalls, the step budget is
    /// spent, or the run would pass `max_samples_out` states or `max_count`
    /// waypoints (known only while running for `laps` and `waypoints` ends,
    /// so a run stops at the cap instead of computing past it).
    pub fn compute(&self) -> Result<SimulationOutput, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`SimulationSpec::compute`], reporting how far the run is towards its
    /// end ([`Simulation::progress`]) every [`SAMPLES_PER_REPORT`] samples.
    ///
    /// # Errors
    /// As [`SimulationSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<SimulationOutput, ServiceError> {
        progress.stage("simulation");
        let mut sim = self.simulation.clone();
        let mut samples = Vec::new();
        let over = |what: String| {
            ServiceError::invalid(
                self.end_pointer,
                format!(
                    "the run would {what}: raise robot.output_interval, ask for less, or stream it from /v1/simulations/stream"
                ),
            )
        };
        while let Some(sample) = sim.next_sample_with_progress(progress) {
            let sample = sample.map_err(|e| self.run_error(&e))?;
            if samples.len() as u64 == self.max_samples {
                return Err(over(format!(
                    "sample more than the {} states a simulation response holds (the service's max_samples_out) at output_interval = {} s",
                    self.max_samples,
                    sim.output_interval()
                )));
            }
            if sample.target_index > self.max_waypoints {
                return Err(over(format!(
                    "reach more than the {} waypoints a simulation response lists (the service's max_count)",
                    self.max_waypoints
                )));
            }
            samples.push(sample);
            if samples.len() % SAMPLES_PER_REPORT == 0 {
                let (done, total) = sim.progress();
                progress.report(done, total);
                if progress.should_stop() {
                    return Err(ServiceError::Cancelled);
                }
            }
        }
        let (done, total) = sim.progress();
        progress.report(done, total);
        let report = sim.report();
        let waypoints = sim
            .plan()
            .waypoints()
            .take(report.waypoints_reached as usize)
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| ServiceError::invalid("/chaos", e.to_string()))?;
        Ok(SimulationOutput {
            samples,
            laps: sim.laps().to_vec(),
            summary: sim.lap_summary(),
            report,
            output_interval: sim.output_interval(),
            waypoints,
        })
    }
}

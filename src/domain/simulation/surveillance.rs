//! A surveillance request: how well one robot's patrol watches the boundary.

use patrol_core::robot::{LapMetrics, LapSummary, PointIdleness, Simulation, SurveillanceReport};
use patrol_core::{NoProgress, Progress};

use super::{RunRequest, build_run, simulation_failure};
use crate::domain::Limits;
use crate::error::ServiceError;
use crate::wire::simulation::SurveillanceRequest;

/// A surveillance request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct SurveillanceSpec {
    simulation: Simulation,
    end_pointer: &'static str,
    lists_profile: bool,
}

/// The results of a surveillance analysis.
#[derive(Debug, Clone)]
pub struct SurveillanceOutput {
    /// The figures over the whole run.
    pub surveillance: SurveillanceReport,
    /// The completed laps, with their coverage.
    pub laps: Vec<LapMetrics>,
    /// Figures over the completed laps.
    pub summary: Option<LapSummary>,
    /// Each boundary point's idleness over the run, along the contour.
    pub profile: Vec<PointIdleness>,
    /// Whether the JSON response lists `profile` (the request's `profile`).
    pub lists_profile: bool,
    /// RK4 steps taken.
    pub steps: u64,
}

impl SurveillanceSpec {
    /// Parses a request against the service limits.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(req: &SurveillanceRequest, limits: &Limits) -> Result<Self, ServiceError> {
        let (_, simulation, end_pointer, _) = build_run(
            RunRequest {
                contour: &req.contour,
                samples: req.samples,
                spacing: req.spacing,
                vicinity: req.vicinity.as_ref(),
                chaos: req.chaos.as_ref(),
                robot: req.robot.as_ref(),
                end: req.end.as_ref(),
                surveillance: Some(&req.surveillance),
                samples_states: false,
                origin: None,
            },
            limits,
        )?;
        Ok(Self {
            simulation,
            end_pointer,
            lists_profile: req.profile.unwrap_or(false),
        })
    }

    /// Runs the patrol. CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] when the robot stalls or the step budget
    /// is spent.
    pub fn compute(&self) -> Result<SurveillanceOutput, ServiceError> {
        self.compute_with_progress(&mut NoProgress)
    }

    /// [`SurveillanceSpec::compute`], reporting how far the run is towards
    /// its end.
    ///
    /// # Errors
    /// As [`SurveillanceSpec::compute`]'s.
    pub fn compute_with_progress(
        &self,
        progress: &mut dyn Progress,
    ) -> Result<SurveillanceOutput, ServiceError> {
        progress.stage("surveillance");
        let mut sim = self.simulation.clone();
        let report = sim
            .run_to_end_with_progress(progress)
            .map_err(|e| simulation_failure(&e, self.end_pointer))?;
        let surveillance = report.surveillance.ok_or_else(|| {
            ServiceError::Internal("a watched run reported no surveillance".into())
        })?;
        Ok(SurveillanceOutput {
            surveillance,
            laps: sim.laps().to_vec(),
            summary: report.laps,
            profile: sim.surveillance_profile().unwrap_or_default(),
            lists_profile: self.lists_profile,
            steps: report.steps,
        })
    }
}

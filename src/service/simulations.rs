//! The simulation use cases: a robot following a plan under the Lee et al.
//! control law (the paper's §5, eqs. 11–12), the vicinity sweep of Fig. 11
//! and the boundary's surveillance, each from its wire request to the
//! core's result. `POST /v1/simulations`, `/v1/analyses/vicinity` and
//! `/v1/analyses/surveillance`, their gRPC twins and `patrol simulate` /
//! `patrol analyze` all call these, under [`super::exec::serve`] when served.
//!
//! Parsing builds the core objects (a surveillance monitor can hold 200,000
//! boundary points), so it belongs to the work, off the async threads.

use patrol_core::Progress;

use super::exec::{Effort, blocking};
use super::{AppState, Call};
use crate::domain::Limits;
use crate::domain::simulation::{
    Output, SimulationOutput, SimulationSpec, SurveillanceOutput, SurveillanceSpec, SweepOutput,
    SweepSpec,
};
use crate::error::ServiceError;
use crate::wire::simulation::{SimulationRequest, SurveillanceRequest, VicinitySweepRequest};

/// A simulation run to its end, as one response.
pub struct Simulated {
    /// The validated request.
    pub spec: SimulationSpec,
    /// The sampled trajectory, laps and report.
    pub output: SimulationOutput,
}

impl Effort for Simulated {
    fn simulated_steps(&self) -> u64 {
        self.output.report.steps
    }
}

impl Effort for SweepOutput {
    fn simulated_steps(&self) -> u64 {
        self.steps
    }
}

impl Effort for SurveillanceOutput {
    fn simulated_steps(&self) -> u64 {
        self.steps
    }
}

/// Simulates `request` to its end condition, within the response caps.
///
/// # Errors
/// The request's validation errors; a stalled robot, a spent step budget or
/// a passed cap, naming the member to change; [`ServiceError::Cancelled`]
/// when `progress` asks to stop.
pub fn simulate(
    request: &SimulationRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<Simulated, ServiceError> {
    let spec = SimulationSpec::parse(request, limits, Output::Response)?;
    let output = spec.compute_with_progress(progress)?;
    Ok(Simulated { spec, output })
}

/// Runs a vicinity sweep (Fig. 11): laps per diameter and the smallest
/// diameter meeting the lap time.
///
/// # Errors
/// As [`simulate`]'s, for the sweep's members.
pub fn sweep(
    request: &VicinitySweepRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<SweepOutput, ServiceError> {
    SweepSpec::parse(request, limits)?.compute_with_progress(progress)
}

/// Simulates the robot watching the boundary with its sensor: coverage and
/// idleness.
///
/// # Errors
/// As [`simulate`]'s, for the surveillance members.
pub fn surveillance(
    request: &SurveillanceRequest,
    limits: &Limits,
    progress: &mut dyn Progress,
) -> Result<SurveillanceOutput, ServiceError> {
    SurveillanceSpec::parse(request, limits)?.compute_with_progress(progress)
}

/// Validates a simulation to be streamed (no response caps), off the async
/// threads; the stream engine ([`super::stream::SimulationSource`]) runs it.
///
/// # Errors
/// The request's validation errors.
pub async fn open_stream(
    state: &AppState,
    call: &Call,
    request: SimulationRequest,
) -> Result<SimulationSpec, ServiceError> {
    let limits = state.limits().clone();
    blocking(call, move |_| {
        SimulationSpec::parse(&request, &limits, Output::Stream)
    })
    .await
}

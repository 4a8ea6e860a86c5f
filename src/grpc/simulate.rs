//! `Simulate`, `VicinitySweep` and `Surveillance`: the robot-following
//! resources.

use tonic::{Response, Status};

use super::pb;
use super::service::BoxStream;
use crate::http::AppState;

fn not_yet(what: &str) -> Status {
    Status::unimplemented(format!(
        "{what} is not served over gRPC by this version; use the HTTP resource"
    ))
}

/// `Simulate`.
pub async fn simulate(
    _state: &AppState,
    _req: pb::SimulateRequest,
) -> Result<Response<BoxStream<pb::SimulateResponse>>, Status> {
    Err(not_yet("Simulate"))
}

/// `VicinitySweep`.
pub async fn vicinity_sweep(
    _state: &AppState,
    _req: pb::VicinitySweepRequest,
) -> Result<Response<pb::VicinitySweepResponse>, Status> {
    Err(not_yet("VicinitySweep"))
}

/// `Surveillance`.
pub async fn surveillance(
    _state: &AppState,
    _req: pb::SurveillanceRequest,
) -> Result<Response<pb::SurveillanceResponse>, Status> {
    Err(not_yet("Surveillance"))
}

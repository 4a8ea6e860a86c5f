//! A fleet's plans: each robot's waypoints, containment and continuation,
//! with the contour and projection they share.

use super::plan::{containment_wire, contour_wire, projection, waypoint_wires};
use super::{Format, Rendered};
use crate::domain::fleet::FleetSpec;
use crate::domain::plan::PlanOutput;
use crate::error::ServiceError;
use crate::wire::StateWire;
use crate::wire::fleet::{FleetPlanResponse, RobotPlanWire};
use crate::wire::plan::NextWire;

/// The wire response of a computed fleet; `outputs` in the robots' order.
pub fn response(spec: &FleetSpec, outputs: &[PlanOutput]) -> FleetPlanResponse {
    let shared = &spec.shared;
    let contour = shared.plan.contour();
    FleetPlanResponse {
        robots: spec
            .robots
            .iter()
            .zip(outputs)
            .map(|(robot, out)| RobotPlanWire {
                id: robot.id.clone(),
                offset: robot.offset,
                start_index: robot.start.next_index,
                seed: robot.seed.map(|s| StateWire { x: s.x, y: s.y }),
                waypoints: waypoint_wires(shared, out),
                containment: containment_wire(out),
                next: NextWire {
                    cursor: out.cursor.clone(),
                    ..NextWire::new(out.next, &robot.plan)
                },
            })
            .collect(),
        contour: contour_wire(contour),
        projection: projection(shared.frame.as_ref(), &shared.curve, contour),
    }
}

/// Renders a computed fleet: JSON.
///
/// # Errors
/// [`ServiceError::Internal`] for a format fleets do not offer.
pub fn render(
    format: Format,
    spec: &FleetSpec,
    outputs: &[PlanOutput],
) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => serde_json::to_vec(&response(spec, outputs))
            .map_err(|e| ServiceError::Internal(format!("serialising a fleet: {e}")))?,
        other => {
            return Err(ServiceError::Internal(format!(
                "fleet plans are not offered as {other:?}"
            )));
        }
    };
    Ok(Rendered { format, body })
}

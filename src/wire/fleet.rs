//! Fleets: `POST /v1/fleet/plans` and `POST /v1/fleet/plans/stream`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::plan::{
    ContainmentWire, NextWire, PlanRequest, ProjectionWire, SampledContourWire, WaypointWire,
};
use super::{ChaosWire, ContourWire, PointWire, StateWire, VicinityWire};

/// A fleet plan request: one contour, vicinity and generator, and the
/// robots that patrol it. Each robot's chaos is derived from the fleet's
/// seed or secret and its id, and each robot starts at its `offset` along
/// the contour (default: spread evenly, L/k apart, in the order given).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "circle", "center": [0, 0], "radius": 5, "theta0": 0},
    "samples": 40,
    "vicinity": {"diameter": 1.6},
    "chaos": {"seed": {"secret": "9f3c1a7e5b2d4c6f8a0e1b3d5f7a9c2e4b6d8f0a1c3e5f7b9d2a4c6e8f0b1d3e"}},
    "robots": [{"id": "alpha"}, {"id": "bravo"}, {"id": "charlie", "offset": 12.5}],
    "count": 100
}))]
pub struct FleetPlanRequest {
    /// The closed contour the fleet patrols.
    pub contour: ContourWire,
    /// Samples per lap p, 2 to the configured `max_samples`.
    pub samples: Option<u64>,
    /// Target spacing of the samples along the contour, metres.
    pub spacing: Option<f64>,
    /// The vicinity. Omitted: adaptation `none`.
    pub vicinity: Option<VicinityWire>,
    /// The fleet's generator: each robot's seed (or, in keyed mode, its
    /// secret) is derived from this one's and the robot's id.
    pub chaos: Option<ChaosWire>,
    /// The robots, 1 to 64, with distinct ids.
    pub robots: Vec<FleetRobotWire>,
    /// Waypoints per robot; `count` × robots is at most the configured
    /// `max_count`.
    pub count: Option<u64>,
    /// Laps per robot: `laps × p` waypoints each.
    pub laps: Option<u64>,
    /// `[lon, lat]` in degrees of the local frame's (0, 0), as for a plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<[f64; 2]>, min_items = 2, max_items = 2, example = json!([2.2945, 48.8584]))]
    pub origin: Option<PointWire>,
    /// Give each waypoint its heading `yaw` toward the robot's next one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub headings: Option<bool>,
}

/// The body of `POST /v1/fleet/plans`: a fleet request with `count` or
/// `laps` (its stream may be endless). Described for the OpenAPI document;
/// the handler reads a [`FleetPlanRequest`].
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FleetPlanBody(pub FleetPlanRequest);

/// One robot of a fleet.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"id": "bravo", "offset": 12.5}))]
pub struct FleetRobotWire {
    /// The robot's id, 1 to 128 bytes, distinct within the fleet: its
    /// chaos is derived from it, and its cursors are bound to it.
    pub id: String,
    /// Where the robot starts: arc length along the contour from its first
    /// sample, metres, in [0, L). Default: i·L/k for the i-th of k robots.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

impl FleetPlanRequest {
    /// The plan request the fleet's robots share: everything but the
    /// robots, for one plan.
    pub fn shared_plan(&self) -> PlanRequest {
        PlanRequest {
            contour: self.contour.clone(),
            samples: self.samples,
            spacing: self.spacing,
            vicinity: self.vicinity.clone(),
            chaos: self.chaos.clone(),
            count: self.count,
            laps: self.laps,
            start_index: None,
            resume: None,
            robot_id: None,
            origin: self.origin,
            headings: self.headings,
            export: None,
        }
    }
}

/// A fleet's plans.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FleetPlanResponse {
    /// Each robot's plan, in the order of the request.
    pub robots: Vec<RobotPlanWire>,
    /// The sampled contour, shared by every robot.
    pub contour: SampledContourWire,
    /// Where the plans lie on the Earth: for a contour in WGS 84 or a
    /// request with an `origin`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projection: Option<ProjectionWire>,
}

/// One robot's plan in a fleet: the single-robot plan of its derived seed
/// from `start_index`, bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({
    "id": "alpha", "offset": 0.0, "start_index": 0,
    "seed": {"x": 0.5705973358092667, "y": 0.10649044529015318},
    "waypoints": [{"index": 0, "x": 5.654887492200856, "y": -0.14796495584556443}],
    "containment": {"waypoints": 1, "max_offset_from_sample": 0.66, "max_distance_to_curve": 0.65, "mean_distance_to_curve": 0.65},
    "next": {"index": 1, "state": {"x": 0.98, "y": 0.17}}
}))]
pub struct RobotPlanWire {
    /// The robot's id.
    pub id: String,
    /// Arc length of the robot's first sample along the contour, metres:
    /// the sample nearest the requested (or default) offset.
    pub offset: f64,
    /// Index of the robot's first waypoint, a plan's `start_index`.
    pub start_index: u64,
    /// The robot's derived seed h₀, to reproduce its plan with `POST
    /// /v1/plans`. Absent in keyed mode, whose derived secret is never
    /// handed out.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<StateWire>,
    /// The waypoints, in order.
    pub waypoints: Vec<WaypointWire>,
    /// Containment figures for these waypoints.
    pub containment: ContainmentWire,
    /// Where this robot's plan continues; the cursor is bound to the
    /// robot's id and continues its single-robot plan.
    pub next: NextWire,
}

/// One waypoint of a fleet's stream: which robot, and the waypoint.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[schema(example = json!({"robot": "alpha", "index": 0, "x": 5.654887492200856, "y": -0.14796495584556443}))]
pub struct FleetWaypointWire {
    /// The robot's id.
    pub robot: String,
    /// The waypoint.
    #[serde(flatten)]
    pub waypoint: WaypointWire,
}

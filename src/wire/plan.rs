//! Plans: `POST /v1/plans` and `POST /v1/plans/stream`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{ChaosWire, ContourWire, PointWire, StateWire, VicinityWire};

/// A plan request, the same on every transport.
///
/// Give the samples per lap as `samples` or as a `spacing` in metres, and the
/// length as `count` waypoints or `laps` (a finite plan needs one of them; a
/// stream without either is endless). To continue a plan, give `resume` (the
/// `next` of the previous response, bit-identical continuation) or
/// `start_index` (recomputed from the seed, costs one map step per index).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "circle", "center": [0, 0], "radius": 5, "theta0": 0},
    "samples": 40,
    "vicinity": {"diameter": 1.6, "adaptation": "fit", "orientation": "fixed"},
    "chaos": {"a": 1.4, "b": 0.3, "seed": {"x": 0.1, "y": 0.1}},
    "count": 400
}))]
pub struct PlanRequest {
    /// The closed contour to patrol.
    pub contour: ContourWire,
    /// Samples per lap p, 2 to the configured `max_samples`.
    pub samples: Option<u64>,
    /// Target spacing of the samples along the contour, metres; p is the
    /// perimeter over it, rounded.
    pub spacing: Option<f64>,
    /// The vicinity. Omitted: adaptation `none`.
    pub vicinity: Option<VicinityWire>,
    /// The chaotic generator. Omitted: a = 1.4, b = 0.3, seed (0.1, 0.1).
    pub chaos: Option<ChaosWire>,
    /// Number of waypoints, 1 to the configured `max_count`.
    pub count: Option<u64>,
    /// Number of laps: `laps × p` waypoints.
    pub laps: Option<u64>,
    /// Index of the first waypoint, reached by iterating from the seed.
    pub start_index: Option<u64>,
    /// Continue from a saved position: the `next` of an earlier plan.
    pub resume: Option<ResumeWire>,
    /// The robot the response's sealed `next.cursor` is bound to (1 to 128
    /// bytes). Default `anonymous`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_id: Option<String>,
    /// `[lon, lat]` in degrees of the local frame's (0, 0): x metres east, y
    /// metres north of it. Places a plan in metres on the Earth (for GeoJSON
    /// and the geographic exports); for a contour in WGS 84, the centre of
    /// its local plane (default: the contour's centre). Within 50 km of the
    /// contour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<[f64; 2]>, min_items = 2, max_items = 2, example = json!([2.2945, 48.8584]))]
    pub origin: Option<PointWire>,
    /// Give each waypoint its heading `yaw` toward the next one (REP 103:
    /// radians, 0 east, counter-clockwise). Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub headings: Option<bool>,
    /// How the robot-stack exports name frames, maps, orders and vehicles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export: Option<ExportWire>,
}

/// Names and sizes for the exports (Nav2, VDA 5050, QGroundControl,
/// Foxglove). Each member has a default.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"frame_id": "map", "map_id": "site-north", "order_id": "patrol-42", "manufacturer": "acme", "serial_number": "agv-7", "window": 16, "horizon": 16}))]
pub struct ExportWire {
    /// ROS `frame_id` of every pose. Default `map`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_id: Option<String>,
    /// VDA 5050 `mapId` of every node. Default `map`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_id: Option<String>,
    /// VDA 5050 `orderId`. Default `patrol`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order_id: Option<String>,
    /// VDA 5050 `manufacturer`. Default `patrol`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub manufacturer: Option<String>,
    /// VDA 5050 `serialNumber`. Default: `robot_id`, or `anonymous`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub serial_number: Option<String>,
    /// VDA 5050 `timestamp`, ISO 8601 in UTC (`2026-12-19T08:30:00.00Z`).
    /// Default `1970-01-01T00:00:00.000Z`, so that the same request gives
    /// the same bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timestamp: Option<String>,
    /// Order updates on a stream: nodes released by each, 1 to 1024.
    /// Default 16.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<u64>,
    /// Order updates on a stream: unreleased nodes after the released ones,
    /// 0 to 1024. Default 16.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<u64>,
}

/// The body of `POST /v1/plans`: a plan request, or a continuation (any body
/// with a `cursor` member). Described for the OpenAPI document; the handler
/// tells the two apart by the `cursor` member, so errors point into the
/// right one.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum PlanBody {
    /// A new plan.
    Plan(Box<PlanRequest>),
    /// A plan continued from a sealed cursor.
    Continue(ContinueRequest),
}

/// Continues a plan from a sealed cursor: the body of `POST /v1/plans` when
/// it has a `cursor` member. The cursor holds the plan and where it stopped.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"cursor": "AQAAAAEAAAAAAAAAAA…", "robot_id": "anonymous", "count": 400}))]
pub struct ContinueRequest {
    /// A `next.cursor` returned earlier (or a gRPC batch's cursor).
    pub cursor: String,
    /// The robot the cursor was sealed for. Default `anonymous`.
    #[serde(default)]
    pub robot_id: Option<String>,
    /// Number of waypoints, 1 to the configured `max_count`.
    pub count: Option<u64>,
    /// Number of laps: `laps × p` waypoints.
    pub laps: Option<u64>,
}

/// A position to continue a plan from.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"index": 400, "state": {"x": 0.5705973358092667, "y": 0.10649044529015318}}))]
pub struct ResumeWire {
    /// Index n of the next waypoint.
    pub index: u64,
    /// Hénon state h_n; the next waypoint uses H(h_n).
    pub state: StateWire,
    /// Ignored, so that an earlier plan's `next` can be sent back as it is;
    /// to continue from a cursor alone, send `{"cursor": …}` as the body.
    #[serde(default, skip_serializing)]
    #[schema(value_type = Option<String>)]
    pub cursor: Option<IgnoredString>,
}

/// A string read and set aside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IgnoredString;

impl<'de> Deserialize<'de> for IgnoredString {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(|_| Self)
    }
}

/// One waypoint W_n in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[schema(example = json!({"index": 0, "x": 5.654887492200856, "y": -0.14796495584556443}))]
pub struct WaypointWire {
    /// n, from 0 at the plan's first waypoint.
    pub index: u64,
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
    /// Longitude, degrees (WGS 84): for a plan placed on the Earth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    /// Latitude, degrees (WGS 84): for a plan placed on the Earth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    /// Heading toward the next waypoint (REP 103: radians, 0 east,
    /// counter-clockwise), when the request asks for `headings`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<f64>,
}

/// Where a plan's local frame lies on the Earth, and how true its lengths
/// are there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"origin": [2.2945, 48.8584], "max_scale_error": 1.2e-9, "max_length_error": 1.4e-6}))]
pub struct ProjectionWire {
    /// `[lon, lat]`, degrees, of the local (0, 0); x points east, y north.
    #[schema(value_type = [f64; 2])]
    pub origin: PointWire,
    /// The most a length in the local plane falls short of the same length
    /// on the ellipsoid, as a fraction, over the contour (about ρ²/2R² at ρ
    /// metres from the origin).
    pub max_scale_error: f64,
    /// The most any length along the contour, a lap included, differs
    /// between the plane and the ground, metres: the perimeter times
    /// `max_scale_error`.
    pub max_length_error: f64,
}

/// The sampled contour C[0..p).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SampledContourWire {
    /// p, the samples per lap.
    pub samples: u64,
    /// Length of one lap of the curve, metres.
    pub perimeter: f64,
    /// The samples `[x, y]`, metres, in order.
    #[schema(value_type = Vec<[f64; 2]>)]
    pub points: Vec<PointWire>,
}

/// How well the plan keeps to its vicinity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct ContainmentWire {
    /// Waypoints measured (all of the plan's).
    pub waypoints: u64,
    /// Largest distance from a waypoint to its contour sample, metres; at
    /// most d/2 with adaptation `fit`.
    pub max_offset_from_sample: f64,
    /// Largest distance from a waypoint to the contour curve, metres.
    pub max_distance_to_curve: f64,
    /// Mean distance from a waypoint to the contour curve, metres.
    pub mean_distance_to_curve: f64,
}

/// What is needed to continue the plan: send it back as `resume`.
// A sealed, opaque `cursor` (bound to a robot, hiding the state) joins this
// object with the gRPC sessions; `index` and `state` stay for allies.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct NextWire {
    /// Index of the next waypoint.
    pub index: u64,
    /// Hénon state h_index. Absent in keyed mode, whose state is never
    /// handed out: continue from `cursor`, or with `start_index` set to
    /// `index` (a seek that costs at most one epoch).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state: Option<StateWire>,
    /// The same position, sealed: opaque, bound to `robot_id`, and
    /// continued bit for bit by any replica holding the cursor key. Send it
    /// back as `{"cursor": …, "robot_id": …, "count": …}`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cursor: Option<String>,
}

/// A finite plan.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
// The response to {"contour": {"type": "polygon", "vertices": [[0, 0], [4, 0],
// [4, 3]]}, "samples": 4, "vicinity": {"diameter": 1}, "count": 3}; a test
// keeps it so.
#[schema(example = json!({
    "waypoints": [
        {"index": 0, "x": 0.40930468262553454, "y": -0.09247809740347776},
        {"index": 1, "x": 2.7688406222361808, "y": 0.01849561948069558},
        {"index": 2, "x": 4.29661799972253, "y": 1.8263564013638895}
    ],
    "contour": {"samples": 4, "perimeter": 12.0, "points": [[0.0, 0.0], [3.0, 0.0], [4.0, 2.0], [2.4, 1.7999999999999998]]},
    "containment": {"waypoints": 3, "max_offset_from_sample": 0.4196218794564419, "max_distance_to_curve": 0.29661799972253, "mean_distance_to_curve": 0.1358639055355678},
    "next": {"index": 3, "state": {"x": 0.7856340959048961, "y": -0.18634631999999998}, "cursor": "AQAAAAcAAAAAAAAAAOMkw802BJlJ2HQZ3h0z4IqVOKxPIUBjObC2kzx0jfrDCAsZJ8FoHLPDqrcE4_ByK0_Adbxpe85dJg-PDXEo-hMAlEwDD4oqCQIW8niwVPF01qir8GP3-fCv-x0PjtmLAZNFEUA9oZ18QsjX8EUQpKF4x33tVEtIjVN3BLu3I0-N0Ud3rKIAecLIK7sdO-L6vP8YmZ0GBjm3SLhu8YP2eqlspnUcyOs3SV2EtMxlk-ibKS1oTyCbMulhG7CraoN9lOfJckFA8yFv-eWbUGUTOyfG669mL-qXMJ5ItGqzTASpC5eL9RjZ_eA9w4M2qr0aT1Ztok5m008bOBOzC7HMl9UnJOljfoCG-vEIZHH_XNHhDtXHQX6ftkld8UlKtzaKo7XGJwJBd9c_vLvMo7HojRgpKLafyw"}
}))]
pub struct PlanResponse {
    /// The waypoints, in order.
    pub waypoints: Vec<WaypointWire>,
    /// The sampled contour.
    pub contour: SampledContourWire,
    /// Containment figures for these waypoints.
    pub containment: ContainmentWire,
    /// Where to continue.
    pub next: NextWire,
    /// Where the plan lies on the Earth: for a contour in WGS 84 or a
    /// request with an `origin`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projection: Option<ProjectionWire>,
}

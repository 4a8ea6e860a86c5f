//! Fleets: `POST /v1/fleet/plans`, `POST /v1/fleet/simulations` and their
//! streams.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::plan::{
    ContainmentWire, ExportWire, NextWire, PlanRequest, ProjectionWire, SampledContourWire,
    WaypointWire,
};
use super::simulation::{
    EndWire, LapSummaryWire, LapWire, RobotSampleWire, RobotWire, RunReportWire,
    SurveillanceReportWire, SurveillanceWire,
};
use super::{ChaosWire, ContourWire, PointWire, StateWire, VicinityWire};
use crate::error::Problem;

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
    /// The robot a one-robot export is for (Nav2, VDA 5050, QGroundControl,
    /// MCAP; GeoJSON holds every robot), and the names exports use.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export: Option<FleetExportWire>,
}

/// How a fleet's exports name things, and which robot a one-robot export
/// (Nav2, VDA 5050, QGroundControl, MCAP) is for: that robot's plan,
/// exported as `POST /v1/plans` exports its single-robot plan.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"robot": "bravo", "map_id": "yard"}))]
pub struct FleetExportWire {
    /// The robot, one of `robots[].id`: needed by every one-robot export.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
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
    /// VDA 5050 `serialNumber`. Default: the robot's id.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub serial_number: Option<String>,
    /// VDA 5050 `timestamp`, ISO 8601 in UTC. Default
    /// `1970-01-01T00:00:00.000Z`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timestamp: Option<String>,
}

impl FleetExportWire {
    /// The names, as a single plan's `export`.
    pub fn names(&self) -> ExportWire {
        ExportWire {
            frame_id: self.frame_id.clone(),
            map_id: self.map_id.clone(),
            order_id: self.order_id.clone(),
            manufacturer: self.manufacturer.clone(),
            serial_number: self.serial_number.clone(),
            timestamp: self.timestamp.clone(),
            window: None,
            horizon: None,
        }
    }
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
            export: self.export.as_ref().map(FleetExportWire::names),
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

/// A fleet simulation request: a fleet (as for `/v1/fleet/plans`, without
/// its length), the robot every member is, when to stop, a sensor, and how
/// far apart the robots must stay.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "circle", "center": [0, 0], "radius": 5},
    "samples": 40,
    "vicinity": {"diameter": 1.2},
    "chaos": {"seed": {"x": 0.1, "y": 0.1}},
    "robots": [{"id": "alpha"}, {"id": "bravo"}, {"id": "charlie"}],
    "robot": {"output_interval": 1.0},
    "end": {"laps": 1},
    "surveillance": {"sensor_range": 1.0},
    "min_separation": 1.0,
    "dropouts": [{"id": "bravo", "at": 20.0}]
}))]
pub struct FleetSimulationRequest {
    /// The closed contour the fleet patrols.
    pub contour: ContourWire,
    /// Samples per lap p, 2 to the configured `max_samples`.
    pub samples: Option<u64>,
    /// Target spacing of the samples along the contour, metres.
    pub spacing: Option<f64>,
    /// The vicinity. Omitted: adaptation `none`.
    pub vicinity: Option<VicinityWire>,
    /// The fleet's generator, from which each robot's is derived.
    pub chaos: Option<ChaosWire>,
    /// The robots, 1 to 64, with distinct ids; each starts at rest on the
    /// sample nearest its offset, heading along the contour.
    pub robots: Vec<FleetRobotWire>,
    /// The robot and controller every member of the fleet is (without
    /// `initial_pose`). Omitted: every default.
    pub robot: Option<RobotWire>,
    /// When each robot stops; the run ends when every robot has. Omitted:
    /// two laps each.
    pub end: Option<EndWire>,
    /// Every robot watches the boundary with a sensor of this range: the
    /// team's coverage and idleness.
    pub surveillance: Option<SurveillanceWire>,
    /// The smallest distance two robots may come to, metres, in (0, 1e7],
    /// checked at every RK4 step; each interval two robots spend closer is
    /// reported.
    pub min_separation: Option<f64>,
    /// Keep `min_separation` by slowing the robot behind (to ½, ¼ of its
    /// command, then holding it for a step). Default true; false only
    /// reports the violations. Needs `min_separation`.
    pub keep_separation: Option<bool>,
    /// Robots that drop out during the run, each at most once; at least
    /// one robot stays on duty. A robot that has ended by then does not
    /// drop out, and one due after the run's end never does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dropouts: Option<Vec<DropoutWire>>,
    /// After each drop-out, spread the robots still on duty evenly again:
    /// each holds still for the delay that puts it L/m behind the robot
    /// ahead (the plans are unchanged, only their timing). Default true;
    /// needs `dropouts`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub respread: Option<bool>,
    /// `[lon, lat]` of the local frame's (0, 0), as for plans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<[f64; 2]>, min_items = 2, max_items = 2, example = json!([2.2945, 48.8584]))]
    pub origin: Option<PointWire>,
}

/// A robot that drops out of the fleet.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"id": "bravo", "at": 120.0}))]
pub struct DropoutWire {
    /// The robot's id, one of `robots[].id`.
    pub id: String,
    /// When it drops out, seconds, positive: it stops where it is at the
    /// first step at or after this time and leaves the boundary.
    pub at: f64,
}

impl FleetSimulationRequest {
    /// The fleet plan request the simulated robots follow (endless).
    pub fn fleet_plan(&self) -> FleetPlanRequest {
        FleetPlanRequest {
            contour: self.contour.clone(),
            samples: self.samples,
            spacing: self.spacing,
            vicinity: self.vicinity.clone(),
            chaos: self.chaos.clone(),
            robots: self.robots.clone(),
            count: None,
            laps: None,
            origin: self.origin,
            headings: None,
            export: None,
        }
    }
}

/// A simulated fleet.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FleetSimulationResponse {
    /// Each robot's run, in the order of the request.
    pub robots: Vec<RobotRunWire>,
    /// The fleet's figures.
    #[serde(flatten)]
    pub fleet: FleetFiguresWire,
    /// The sampled contour, shared by every robot.
    pub contour: SampledContourWire,
}

/// The figures of a fleet's run as a whole.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FleetFiguresWire {
    /// Simulated time until the last robot ended, seconds.
    pub time: f64,
    /// Steps of the fleet's clock (each robot's RK4 steps are in its report).
    pub steps: u64,
    /// The closest two robots came, at any RK4 step; null for one robot.
    pub closest_approach: Option<ApproachWire>,
    /// With `min_separation`: its violations and what keeping it cost.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub separation: Option<SeparationWire>,
    /// With a sensor: the team's watch of the boundary beside the ideal
    /// (over the whole run, every robot counted for all of it: with
    /// drop-outs, see `phases`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surveillance: Option<TeamSurveillanceWire>,
    /// With `dropouts`: those that happened, and the team's re-spread.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropouts: Option<Vec<DropoutReportWire>>,
    /// With `dropouts`: the run in phases of the same robots on duty,
    /// split where a robot drops out or ends and where a re-spread begins
    /// or ends: the team before and after.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phases: Option<Vec<TeamPhaseWire>>,
}

/// A drop-out that happened.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"robot": "bravo", "at": 120.0, "holds": [{"robot": "alpha", "time": 31.45}, {"robot": "charlie", "time": 0.0}], "settled_at": 151.45}))]
pub struct DropoutReportWire {
    /// The robot's id.
    pub robot: String,
    /// When it left, seconds.
    pub at: f64,
    /// How long each robot still on duty was to hold to spread the team
    /// evenly again, in fleet order (empty with `respread: false`).
    pub holds: Vec<HoldWire>,
    /// When the last hold ended; null while one was under way at the end
    /// of the run, when a later drop-out replaced them, or without
    /// re-spreading.
    pub settled_at: Option<f64>,
}

/// One robot's hold for the team's re-spread.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct HoldWire {
    /// The robot's id.
    pub robot: String,
    /// Seconds it was to hold still (not counted toward its stall timeout).
    pub time: f64,
}

/// A stretch of the run with the same robots on duty.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TeamPhaseWire {
    /// Its start, seconds.
    pub start: f64,
    /// Its end, seconds.
    pub end: f64,
    /// The robots on duty at its start, in fleet order.
    pub robots: Vec<String>,
    /// Whether robots held to re-spread during it.
    pub respreading: bool,
    /// The largest along-track gap between two consecutive robots of
    /// `robots`, over L/m (1 when evenly spread), at its start.
    pub spread_at_start: f64,
    /// The same at its end.
    pub spread_at_end: f64,
    /// With a sensor: the team's watch during it (every point counted as
    /// watched at its start) beside the ideal for its robots.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surveillance: Option<TeamSurveillanceWire>,
}

/// One robot's run in a fleet.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RobotRunWire {
    /// The robot's id.
    pub id: String,
    /// Arc length of its first sample, metres.
    pub offset: f64,
    /// Index of its first waypoint.
    pub start_index: u64,
    /// Its derived seed, in the paper's mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<StateWire>,
    /// Its sampled states, every `output_interval` and at its end.
    pub samples: Vec<RobotSampleWire>,
    /// Its completed laps (the first 10,000).
    pub laps: Vec<LapWire>,
    /// Figures over its completed laps; null before the first.
    pub summary: Option<LapSummaryWire>,
    /// Where its run ended.
    pub report: RunReportWire,
    /// The waypoints it reached, in order (from `start_index`).
    pub waypoints: Vec<WaypointWire>,
    /// When it dropped out, seconds, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropped_out_at: Option<f64>,
}

/// Two robots at their closest.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"distance": 2.91, "time": 14.37, "robots": ["alpha", "bravo"]}))]
pub struct ApproachWire {
    /// Their distance, metres.
    pub distance: f64,
    /// When, seconds (the first time, if more than once).
    pub time: f64,
    /// The two robots' ids, in fleet order.
    pub robots: [String; 2],
}

/// The separation figures of a fleet's run.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SeparationWire {
    /// The minimum separation, metres.
    pub min_separation: f64,
    /// Whether it was kept (then `violations` is empty).
    pub kept: bool,
    /// Every interval two robots spent closer than `min_separation`, in the
    /// order they began (the first 1,000).
    pub violations: Vec<ViolationWire>,
    /// How many there were in all.
    pub violation_count: u64,
    /// What keeping the separation cost each robot, in fleet order.
    pub yielding: Vec<YieldingWire>,
}

/// Two robots too close, from `start` to `end`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ViolationWire {
    /// The two robots' ids, in fleet order.
    pub robots: [String; 2],
    /// The first step end at which they were too close, seconds.
    pub start: f64,
    /// The first step end at which they were far enough apart again (or
    /// the end of the run), seconds.
    pub end: f64,
    /// Their smallest distance meanwhile, metres.
    pub closest: f64,
    /// When, seconds.
    pub closest_at: f64,
}

/// What the separation keeper cost one robot.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct YieldingWire {
    /// The robot's id.
    pub robot: String,
    /// Time it spent slowed to ½ or ¼ of its command, seconds.
    pub slowed_time: f64,
    /// Time it spent held still, seconds.
    pub held_time: f64,
}

/// The team's watch of the boundary: a point is watched while any robot is
/// within the sensor range of it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TeamSurveillanceWire {
    /// Coverage and idleness under the whole team.
    #[serde(flatten)]
    pub report: SurveillanceReportWire,
    /// The team's mean speed: total path length over k·T, m/s.
    pub mean_speed: f64,
    /// How often k robots evenly spaced along the contour at that speed
    /// would pass each point, L / (k·v), seconds; null when the team did
    /// not move.
    pub ideal_period: Option<f64>,
    /// Their worst idleness, (L − 2rk) / (k·v) or 0, seconds: the figure
    /// to set `worst_idleness` beside; null when the team did not move.
    pub ideal_worst_idleness: Option<f64>,
}

/// One state of a fleet's stream: which robot, and its state.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"robot": "alpha", "t": 0.5, "x": 5.25574138878707, "y": 0.056965842916610984, "theta": -0.23167145566451347, "v": 0.6533033574597646, "omega": -1.320491613941893, "target_index": 0}))]
pub struct FleetSampleWire {
    /// The robot's id.
    pub robot: String,
    /// Its state.
    #[serde(flatten)]
    pub sample: RobotSampleWire,
}

/// The last line of a fleet simulation stream that ran to its end.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FleetSimulationEndWire {
    /// Each robot's laps and report, in fleet order.
    pub robots: Vec<RobotRunEndWire>,
    /// The fleet's figures.
    #[serde(flatten)]
    pub fleet: FleetFiguresWire,
}

/// One robot's laps and report at the end of a fleet stream.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RobotRunEndWire {
    /// The robot's id.
    pub id: String,
    /// Its completed laps (the first 10,000).
    pub laps: Vec<LapWire>,
    /// Figures over its completed laps.
    pub summary: Option<LapSummaryWire>,
    /// Where its run ended.
    pub report: RunReportWire,
    /// When it dropped out, seconds, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropped_out_at: Option<f64>,
}

/// One line of a fleet simulation stream: states in time order (robots in
/// fleet order within a step), then the figures of a run that ended, or
/// problem details for one that stopped early.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum FleetSimulationStreamLine {
    /// A robot's state.
    Sample(FleetSampleWire),
    /// The last line of a run that ended.
    End(FleetSimulationEndWire),
    /// The last line of a run that stopped early.
    Stopped(Problem),
}

/// A fleet's detection probability against an intruder who needs `tau`
/// seconds unseen at one boundary point: the fleet (as for
/// `/v1/fleet/simulations`) run `trials` times, each with its own secret
/// or seed derived from the fleet's, beside a deterministic sweep of the
/// same robots along the contour.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "circle", "radius": 5},
    "samples": 60,
    "vicinity": {"diameter": 1.5},
    "chaos": {"seed": {"key": "north-fence"}},
    "robots": [{"id": "alpha"}, {"id": "bravo"}, {"id": "charlie"}],
    "end": {"duration": 90},
    "surveillance": {"sensor_range": 0.8},
    "tau": 33.0,
    "trials": 64
}))]
pub struct FleetDetectionRequest {
    /// The closed contour the fleet patrols.
    pub contour: ContourWire,
    /// Samples per lap p, 2 to the configured `max_samples`.
    pub samples: Option<u64>,
    /// Target spacing of the samples along the contour, metres.
    pub spacing: Option<f64>,
    /// The vicinity. Omitted: adaptation `none`.
    pub vicinity: Option<VicinityWire>,
    /// The fleet's generator: trial n's is derived from it and n.
    pub chaos: Option<ChaosWire>,
    /// The robots, 1 to 64, with distinct ids.
    pub robots: Vec<FleetRobotWire>,
    /// The robot every member of the fleet is (without `initial_pose` and
    /// `output_interval`).
    pub robot: Option<RobotWire>,
    /// How long each trial runs: the horizon within which every window of
    /// `tau` must see a robot. Omitted: two laps each.
    pub end: Option<EndWire>,
    /// Every robot's sensor.
    pub surveillance: SurveillanceWire,
    /// The separation the robots keep in every trial, as for a fleet
    /// simulation.
    pub min_separation: Option<f64>,
    /// Keep `min_separation` (default) or only run beside it.
    pub keep_separation: Option<bool>,
    /// The time the intruder needs unseen at its point, seconds, positive.
    pub tau: f64,
    /// Runs of the chaotic fleet, each with its own derived secret or seed,
    /// 1 to 4,096; trials × boundary points at most 2²⁴, trials × robots at
    /// most 2¹⁶, and trials × the robots' start indices (the map iterations
    /// that reach them) at most the configured `max_iterations`. Default
    /// 64.
    pub trials: Option<u64>,
    /// `[lon, lat]` of the local frame's (0, 0), as for plans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<[f64; 2]>, min_items = 2, max_items = 2, example = json!([2.2945, 48.8584]))]
    pub origin: Option<PointWire>,
}

impl FleetDetectionRequest {
    /// The fleet simulation each trial runs (with the fleet's own
    /// generator; the trials replace it).
    pub fn simulation(&self) -> FleetSimulationRequest {
        FleetSimulationRequest {
            contour: self.contour.clone(),
            samples: self.samples,
            spacing: self.spacing,
            vicinity: self.vicinity.clone(),
            chaos: self.chaos.clone(),
            robots: self.robots.clone(),
            robot: self.robot,
            end: self.end,
            surveillance: Some(self.surveillance),
            min_separation: self.min_separation,
            keep_separation: self.keep_separation,
            dropouts: None,
            respread: None,
            origin: self.origin,
        }
    }
}

/// A fleet's detection probability, beside a deterministic sweep's.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FleetDetectionResponse {
    /// The intruder's time unseen, seconds.
    pub tau: f64,
    /// Sensor range, metres.
    pub sensor_range: f64,
    /// Boundary points watched.
    pub boundary_points: u64,
    /// Level of the intervals: 0.95.
    pub confidence: f64,
    /// The chaotic fleet over its trials.
    pub chaotic: ChaoticDetectionWire,
    /// The same robots sweeping the contour itself (a vicinity of 1 µm),
    /// from the same starts: one run, for it never changes.
    pub sweep: SweepDetectionWire,
    /// k robots evenly spaced along the contour at the chaotic fleet's mean
    /// speed: (L − 2rk)/(k·v) or 0, seconds.
    pub ideal_worst_idleness: f64,
}

/// The chaotic fleet's detection probability.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ChaoticDetectionWire {
    /// Runs, each with its own secret or seed.
    pub trials: u64,
    /// The weakest boundary point: where the intruder should go.
    pub weakest: PointDetectionWire,
    /// The probability averaged over the boundary.
    pub mean_probability: f64,
    /// The team's worst idleness, averaged over the trials, seconds.
    pub mean_worst_idleness: f64,
    /// The team's mean idleness, averaged over the trials, seconds.
    pub mean_idleness: f64,
    /// Every boundary point along the contour.
    pub profile: Vec<PointDetectionWire>,
}

/// Detection at one boundary point.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"arc_position": 12.25, "x": -4.6, "y": 1.9, "probability": 0.105, "interval": [0.074, 0.149]}))]
pub struct PointDetectionWire {
    /// Arc-length position from the contour's start, metres.
    pub arc_position: f64,
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
    /// Fraction of the trials in which every window of `tau` saw a robot
    /// within range of the point.
    pub probability: f64,
    /// Its Wilson score interval at `confidence`.
    pub interval: [f64; 2],
}

/// The deterministic sweep's figures.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SweepDetectionWire {
    /// Its worst idleness, seconds: it detects everywhere for `tau` at
    /// least this.
    pub worst_idleness: f64,
    /// Its mean idleness, seconds.
    pub mean_idleness: f64,
    /// Fraction of the boundary points at which it detects.
    pub detected_fraction: f64,
    /// Each point's worst idleness under the sweep, along the contour
    /// (the points of `chaotic.profile`), seconds.
    pub profile: Vec<f64>,
}

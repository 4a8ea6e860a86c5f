//! The robot following a plan: `POST /v1/simulations`,
//! `POST /v1/simulations/stream`, and the analyses that simulate it,
//! `POST /v1/analysis/vicinity` and `POST /v1/analysis/surveillance`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::plan::{ExportWire, SampledContourWire, WaypointWire};
use super::{ChaosWire, ContourWire, PointWire, VicinityWire};
use crate::error::Problem;

/// A simulation request: a plan (as for `/v1/plans`, without its length or
/// starting point: the robot follows it from waypoint 0), the robot, when to
/// stop, and optionally a sensor watching the boundary.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "circle", "center": [0, 0], "radius": 5},
    "samples": 40,
    "vicinity": {"diameter": 1.6},
    "chaos": {"seed": {"x": 0.1, "y": 0.1}},
    "robot": {"k1": 1.5, "k2": 4, "switch_radius": 0.05, "dt": 0.01, "output_interval": 0.5, "wheel_radius": 0.05, "track_width": 0.3},
    "end": {"laps": 2},
    "surveillance": {"sensor_range": 1.0}
}))]
pub struct SimulationRequest {
    /// The closed contour to patrol.
    pub contour: ContourWire,
    /// Samples per lap p, 2 to the configured `max_samples`.
    pub samples: Option<u64>,
    /// Target spacing of the samples along the contour, metres.
    pub spacing: Option<f64>,
    /// The vicinity. Omitted: adaptation `none`.
    pub vicinity: Option<VicinityWire>,
    /// The chaotic generator. Omitted: a = 1.4, b = 0.3, seed (0.1, 0.1).
    pub chaos: Option<ChaosWire>,
    /// The robot and its controller. Omitted: every default.
    pub robot: Option<RobotWire>,
    /// When to stop. Omitted: two laps.
    pub end: Option<EndWire>,
    /// Watch the boundary with a sensor of this range.
    pub surveillance: Option<SurveillanceWire>,
    /// `[lon, lat]` of the local frame's (0, 0), as for plans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<[f64; 2]>, min_items = 2, max_items = 2, example = json!([2.2945, 48.8584]))]
    pub origin: Option<PointWire>,
    /// How the exports name frames, as for plans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export: Option<ExportWire>,
}

/// A differential-drive robot under the Lee et al. control law (the paper's
/// §5.1, eq. 12), integrated by fixed-step RK4.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"k1": 1.5, "k2": 2.5, "switch_radius": 0.05, "dt": 0.01, "v_max": 0.5, "omega_max": 2.0}))]
pub struct RobotWire {
    /// Gain k1, 1/s, in (0, 100]. Default 1.5 (the paper).
    pub k1: Option<f64>,
    /// Gain k2, 1/s, in (0, 100]. Default 4 (the paper's circle and polygon;
    /// it used 2.5 for its spline).
    pub k2: Option<f64>,
    /// The target advances to the next waypoint once the robot is closer
    /// than this, metres, in [1e-6, 1e7]. Default 0.05.
    pub switch_radius: Option<f64>,
    /// RK4 step, seconds, in [1e-5, 1] with max(k1, k2)·dt ≤ 0.5. Default 0.01.
    pub dt: Option<f64>,
    /// Longest time allowed to reach one waypoint, seconds, in [dt, 1e6];
    /// a robot that takes longer has stalled (possible only with limits).
    /// Default 60.
    pub stall_timeout: Option<f64>,
    /// Time between sampled states, seconds, in [dt, 1e9], rounded to a
    /// whole number of steps. Default 0.1. Simulations and streams only.
    pub output_interval: Option<f64>,
    /// Largest |v|, m/s, in (0, 1e6]. Default: none.
    pub v_max: Option<f64>,
    /// Largest |ω|, rad/s, in (0, 1e6]. Default: none.
    pub omega_max: Option<f64>,
    /// Largest |dv/dt|, m/s², in (0, 1e6]. Default: none.
    pub linear_acceleration_max: Option<f64>,
    /// Largest |dω/dt|, rad/s², in (0, 1e6]. Default: none.
    pub angular_acceleration_max: Option<f64>,
    /// Wheel radius, metres, in [0.001, 1e3]; with `track_width`, the samples
    /// carry wheel speeds.
    pub wheel_radius: Option<f64>,
    /// Distance between the wheels, metres, in [0.001, 1e3]; with `wheel_radius`.
    pub track_width: Option<f64>,
    /// Where the robot starts, at rest. Default: on the first contour
    /// sample, heading along the contour.
    pub initial_pose: Option<PoseWire>,
}

/// A pose in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"x": 5.0, "y": 0.0, "theta": 2.0}))]
pub struct PoseWire {
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
    /// Heading, radians (a request's is wrapped to (−π, π]).
    pub theta: f64,
}

/// When a simulation ends: exactly one member.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"laps": 2}))]
pub struct EndWire {
    /// When this many laps are complete (laps × p waypoints reached).
    pub laps: Option<u64>,
    /// When this many waypoints have been reached.
    pub waypoints: Option<u64>,
    /// At the first step at or after this simulated time, seconds.
    pub duration: Option<f64>,
}

/// A sensor watching the boundary, for coverage and idleness figures.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"sensor_range": 1.0}))]
pub struct SurveillanceWire {
    /// Sensor range r, metres, in (0, 1e7]: a boundary point is watched
    /// while the robot is within r of it.
    pub sensor_range: f64,
    /// Spacing of the boundary points watched, metres. Default r/4 (8 to
    /// 200,000 points).
    pub spacing: Option<f64>,
}

/// One sampled state of the robot; also one line of a simulation stream.
// The example is the state at t = 0.5 s of the SimulationRequest example.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"t": 0.5, "x": 5.25574138878707, "y": 0.056965842916610984, "theta": -0.23167145566451347, "v": 0.6533033574597646, "omega": -1.320491613941893, "target_index": 0, "omega_left": 17.02754199102097, "omega_right": 9.104592307369614}))]
pub struct RobotSampleWire {
    /// Time, seconds.
    pub t: f64,
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
    /// Heading, radians, in (−π, π].
    pub theta: f64,
    /// Linear speed commanded at t, m/s (negative when reversing).
    pub v: f64,
    /// Turn rate commanded at t, rad/s.
    pub omega: f64,
    /// The waypoint tracked from t on; also the number reached so far.
    pub target_index: u64,
    /// Left wheel speed, rad/s, when the wheel geometry is given.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub omega_left: Option<f64>,
    /// Right wheel speed, rad/s, when the wheel geometry is given.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub omega_right: Option<f64>,
}

/// One completed lap: from the start (lap 0) or the end of the previous lap
/// to the moment the target index reaches the next multiple of p.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct LapWire {
    /// Lap number, from 0.
    pub lap: u64,
    /// When it began, seconds.
    pub start_time: f64,
    /// When it ended, seconds.
    pub end_time: f64,
    /// Its duration, seconds.
    pub time: f64,
    /// Path length travelled, metres.
    pub length: f64,
    /// length / time, m/s.
    pub mean_speed: f64,
    /// Largest distance from the robot to the contour curve, metres.
    pub max_distance_from_contour: f64,
    /// Fraction of the boundary watched during the lap, when a sensor is given.
    pub coverage: Option<f64>,
}

/// Figures over every completed lap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct LapSummaryWire {
    /// Completed laps.
    pub laps: u64,
    /// Their total length, metres.
    pub total_length: f64,
    /// Their total time, seconds.
    pub total_time: f64,
    /// Mean lap length, metres.
    pub mean_length: f64,
    /// Mean lap time, seconds.
    pub mean_time: f64,
    /// total_length / total_time, m/s.
    pub mean_speed: f64,
    /// Shortest lap, metres.
    pub min_length: f64,
    /// Longest lap, metres.
    pub max_length: f64,
    /// Largest distance from the contour in any lap, metres.
    pub max_distance_from_contour: f64,
    /// Mean of the laps' coverage, when a sensor is given.
    pub mean_coverage: Option<f64>,
}

/// How well the boundary was watched, over the whole run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct SurveillanceReportWire {
    /// Sensor range, metres.
    pub sensor_range: f64,
    /// Boundary points watched.
    pub boundary_points: u64,
    /// Observed duration, seconds.
    pub time: f64,
    /// Fraction of the boundary points watched at least once.
    pub watched_fraction: f64,
    /// Longest time any boundary point went unwatched, seconds (idleness
    /// counts from t = 0).
    pub worst_idleness: f64,
    /// Idleness averaged over the points and over time, seconds.
    pub mean_idleness: f64,
}

/// Where a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct RunReportWire {
    /// RK4 steps taken.
    pub steps: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// Waypoints reached.
    pub waypoints_reached: u64,
    /// Total path length, metres.
    pub path_length: f64,
    /// The final pose.
    pub pose: PoseWire,
    /// Time between samples actually used, seconds (a whole number of steps).
    pub output_interval: f64,
    /// Boundary surveillance figures, when a sensor is given.
    pub surveillance: Option<SurveillanceReportWire>,
}

/// A simulated patrol.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
// The response to {"contour": {"type": "polygon", "vertices": [[0, 0], [2, 0], [2, 1]]},
// "samples": 3, "robot": {"output_interval": 10}, "end": {"laps": 1}}; a test
// keeps it so.
#[schema(example = json!({
    "samples": [
        {
            "t": 0.0,
            "x": 0.0,
            "y": 0.0,
            "theta": 0.0,
            "v": 1.629,
            "omega": 0.15187401145760338,
            "target_index": 0
        },
        {
            "t": 5.76,
            "x": 2.2975389047382655,
            "y": 0.5984488933480487,
            "theta": -0.08603120899738351,
            "v": -3.4622109277916993,
            "omega": -11.263679931074897,
            "target_index": 3
        }
    ],
    "laps": [
        {
            "lap": 0,
            "start_time": 0.0,
            "end_time": 5.76,
            "time": 5.76,
            "length": 2.6420718229497324,
            "mean_speed": 0.4586930248176619,
            "max_distance_from_contour": 0.2975389047382655,
            "coverage": null
        }
    ],
    "summary": {
        "laps": 1,
        "total_length": 2.6420718229497324,
        "total_time": 5.76,
        "mean_length": 2.6420718229497324,
        "mean_time": 5.76,
        "mean_speed": 0.4586930248176619,
        "min_length": 2.6420718229497324,
        "max_length": 2.6420718229497324,
        "max_distance_from_contour": 0.2975389047382655,
        "mean_coverage": null
    },
    "report": {
        "steps": 576,
        "time": 5.76,
        "waypoints_reached": 3,
        "path_length": 2.6420718229497324,
        "pose": {"x": 2.2975389047382655, "y": 0.5984488933480487, "theta": -0.08603120899738351},
        "output_interval": 10.0,
        "surveillance": null
    },
    "waypoints": [
        {"index": 0, "x": 1.086, "y": 0.03},
        {"index": 1, "x": 1.12420159249993, "y": 0.32580000000000003},
        {"index": 2, "x": 2.3467279535714782, "y": 0.5942006088332912}
    ],
    "contour": {
        "samples": 3,
        "perimeter": 5.23606797749979,
        "points": [[0.0, 0.0], [1.74535599249993, 0.0], [1.5610938576665823, 0.7805469288332911]]
    }
}))]
pub struct SimulationResponse {
    /// The sampled states, every `output_interval` and at the end.
    pub samples: Vec<RobotSampleWire>,
    /// The completed laps (the first 10,000).
    pub laps: Vec<LapWire>,
    /// Figures over the completed laps; null before the first.
    pub summary: Option<LapSummaryWire>,
    /// Where the run ended.
    pub report: RunReportWire,
    /// The waypoints reached, in order.
    pub waypoints: Vec<WaypointWire>,
    /// The sampled contour.
    pub contour: SampledContourWire,
}

/// The last line of a simulation stream that ran to its end.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SimulationEndWire {
    /// The completed laps (the first 10,000).
    pub laps: Vec<LapWire>,
    /// Figures over the completed laps; null before the first.
    pub summary: Option<LapSummaryWire>,
    /// Where the run ended.
    pub report: RunReportWire,
}

/// One line of a simulation stream. Every line but the last is a sampled
/// state; the last is the lap metrics of a run that reached its end
/// condition, or problem details (with `type` and `status`) for a run that
/// stopped early: the robot stalled, the step budget was spent, or the
/// service is shutting down.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum SimulationStreamLine {
    /// A sampled state.
    Sample(RobotSampleWire),
    /// The last line of a run that ended: `{"laps", "summary", "report"}`.
    End(SimulationEndWire),
    /// The last line of a run that stopped early.
    Stopped(Problem),
}

/// A vicinity sweep (the paper's Fig. 11 and §5.3): the plan simulated at
/// diameters evenly spaced over `[diameter_min, diameter_max]`, and, given a
/// target lap time and the robot's mean speed, the diameter whose lap takes
/// that long.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "circle", "radius": 4},
    "samples": 50,
    "diameter_min": 0.3, "diameter_max": 1.5, "steps": 5, "laps": 1,
    "mean_speed": 0.3, "target_lap_time": 90
}))]
pub struct VicinitySweepRequest {
    /// The closed contour to patrol.
    pub contour: ContourWire,
    /// Samples per lap p.
    pub samples: Option<u64>,
    /// Target spacing of the samples, metres.
    pub spacing: Option<f64>,
    /// How the swept diameter enters the vicinity. Default `fit`, `fixed`.
    pub vicinity: Option<SweepVicinityWire>,
    /// The chaotic generator, the same at every diameter.
    pub chaos: Option<ChaosWire>,
    /// The robot (without `output_interval`).
    pub robot: Option<RobotWire>,
    /// Smallest diameter, metres, in [1e-6, 1e6].
    pub diameter_min: f64,
    /// Largest diameter, metres, above `diameter_min` (or equal with one step).
    pub diameter_max: f64,
    /// Diameters swept, 1 to 100. Default 10.
    pub steps: Option<u64>,
    /// Laps simulated at each diameter, 1 to 20; the lap figures are their
    /// means. Default 2.
    pub laps: Option<u64>,
    /// The robot's mean speed, m/s, for the paper's lap time
    /// (lap length / mean speed); required with `target_lap_time`.
    pub mean_speed: Option<f64>,
    /// Wanted lap time, seconds: asks for the recommended diameter within
    /// `[diameter_min, diameter_max]`.
    pub target_lap_time: Option<f64>,
    /// Accepted relative error of the recommended lap time, in (0, 0.5].
    /// Default 0.01.
    pub tolerance: Option<f64>,
}

/// How a sweep's diameter enters the vicinity.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"adaptation": "paper", "orientation": "fixed"}))]
pub struct SweepVicinityWire {
    /// `fit` (default) or `paper` (eq. 10, as in the paper's Fig. 11).
    pub adaptation: Option<SweepAdaptationWire>,
    /// Orientation of the mobile frame. Default `fixed`.
    pub orientation: Option<super::OrientationWire>,
}

/// Adaptations a sweep can vary the diameter of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SweepAdaptationWire {
    /// Scaled to fit the vicinity.
    Fit,
    /// Eq. (10) as printed.
    Paper,
}

/// What the robot achieves at one diameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct SweepPointWire {
    /// Diameter d, metres.
    pub diameter: f64,
    /// Mean lap length, metres.
    pub lap_length: f64,
    /// lap_length / mean_speed, seconds, when `mean_speed` is given (the
    /// paper's lap time).
    pub lap_time: Option<f64>,
    /// Mean lap time of the simulated robot, seconds.
    pub simulated_lap_time: f64,
    /// Mean speed of the simulated robot, m/s.
    pub simulated_mean_speed: f64,
    /// Largest distance from the contour in any lap, metres.
    pub max_distance_from_contour: f64,
}

/// The diameter that meets a target lap time.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RecommendationWire {
    /// The recommended diameter, metres.
    pub diameter: f64,
    /// Its mean lap length, metres.
    pub lap_length: f64,
    /// lap_length / mean_speed, seconds.
    pub lap_time: f64,
    /// lap_time / target_lap_time − 1.
    pub relative_error: f64,
    /// The simulated robot's own mean lap time there, seconds.
    pub simulated_lap_time: f64,
    /// The target, seconds.
    pub target_lap_time: f64,
    /// Every diameter simulated by the search, in the order tried.
    pub evaluations: Vec<SweepPointWire>,
}

/// A vicinity sweep.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
// The response to {"contour": {"type": "circle", "radius": 2}, "samples": 12,
// "diameter_min": 0.2, "diameter_max": 1.0, "steps": 2, "laps": 1,
// "mean_speed": 0.3, "target_lap_time": 40}; a test keeps it so.
#[schema(example = json!({
    "laps": 1,
    "mean_speed": 0.3,
    "points": [
        {
            "diameter": 0.2,
            "lap_length": 11.629806747636115,
            "lap_time": 38.766022492120385,
            "simulated_lap_time": 23.63,
            "simulated_mean_speed": 0.4921627908436782,
            "max_distance_from_contour": 0.10493102681625599
        },
        {
            "diameter": 1.0,
            "lap_length": 12.86981149835379,
            "lap_time": 42.8993716611793,
            "simulated_lap_time": 25.11,
            "simulated_mean_speed": 0.5125372958324886,
            "max_distance_from_contour": 0.4443850705770829
        }
    ],
    "recommendation": {
        "diameter": 0.43883344133940055,
        "lap_length": 11.926358588990912,
        "lap_time": 39.754528629969705,
        "relative_error": -0.0061367842507573656,
        "simulated_lap_time": 24.27,
        "target_lap_time": 40.0,
        "evaluations": [
            {
                "diameter": 0.2,
                "lap_length": 11.629806747636115,
                "lap_time": 38.766022492120385,
                "simulated_lap_time": 23.63,
                "simulated_mean_speed": 0.4921627908436782,
                "max_distance_from_contour": 0.10493102681625599
            },
            {
                "diameter": 1.0,
                "lap_length": 12.86981149835379,
                "lap_time": 42.8993716611793,
                "simulated_lap_time": 25.11,
                "simulated_mean_speed": 0.5125372958324886,
                "max_distance_from_contour": 0.4443850705770829
            },
            {
                "diameter": 0.43883344133940055,
                "lap_length": 11.926358588990912,
                "lap_time": 39.754528629969705,
                "simulated_lap_time": 24.27,
                "simulated_mean_speed": 0.491403320518785,
                "max_distance_from_contour": 0.2057941468805975
            }
        ]
    }
}))]
pub struct VicinitySweepResponse {
    /// Laps simulated per diameter.
    pub laps: u64,
    /// The mean speed lap times are computed with, m/s.
    pub mean_speed: Option<f64>,
    /// Lap length and time against d, by increasing d.
    pub points: Vec<SweepPointWire>,
    /// With `target_lap_time`: the diameter that meets it.
    pub recommendation: Option<RecommendationWire>,
}

/// A surveillance analysis: the robot patrols (by default two laps) with a
/// sensor of the given range; how well is the boundary watched?
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "contour": {"type": "polygon", "vertices": [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]]},
    "spacing": 0.5,
    "vicinity": {"diameter": 1.6},
    "robot": {"k1": 1.5, "k2": 4},
    "end": {"laps": 2},
    "surveillance": {"sensor_range": 0.8}
}))]
pub struct SurveillanceRequest {
    /// The closed contour to patrol.
    pub contour: ContourWire,
    /// Samples per lap p.
    pub samples: Option<u64>,
    /// Target spacing of the samples, metres.
    pub spacing: Option<f64>,
    /// The vicinity. Omitted: adaptation `none`.
    pub vicinity: Option<VicinityWire>,
    /// The chaotic generator.
    pub chaos: Option<ChaosWire>,
    /// The robot (without `output_interval`).
    pub robot: Option<RobotWire>,
    /// When to stop. Omitted: two laps.
    pub end: Option<EndWire>,
    /// The sensor.
    pub surveillance: SurveillanceWire,
    /// Whether the JSON response lists each boundary point's worst and
    /// mean idleness along the contour (`profile`). Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<bool>,
}

/// How well the boundary was watched.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
// The response to {"contour": {"type": "circle", "radius": 2}, "samples": 12,
// "end": {"laps": 2}, "surveillance": {"sensor_range": 0.5}}; a test keeps it so.
#[schema(example = json!({
    "surveillance": {
        "sensor_range": 0.5,
        "boundary_points": 101,
        "time": 54.480000000000004,
        "watched_fraction": 0.9504950495049505,
        "worst_idleness": 54.480000000000004,
        "mean_idleness": 12.017924245068759
    },
    "laps": [
        {
            "lap": 0,
            "start_time": 0.0,
            "end_time": 28.07,
            "time": 28.07,
            "length": 17.94395417927173,
            "mean_speed": 0.6392573629950742,
            "max_distance_from_contour": 1.1721929943724612,
            "coverage": 0.8712871287128713
        },
        {
            "lap": 1,
            "start_time": 28.07,
            "end_time": 54.480000000000004,
            "time": 26.410000000000004,
            "length": 17.303629178058276,
            "mean_speed": 0.6551923202596848,
            "max_distance_from_contour": 1.2057446221863417,
            "coverage": 0.9108910891089109
        }
    ],
    "summary": {
        "laps": 2,
        "total_length": 35.24758335733001,
        "total_time": 54.480000000000004,
        "mean_length": 17.623791678665004,
        "mean_time": 27.240000000000002,
        "mean_speed": 0.6469820733724303,
        "min_length": 17.303629178058276,
        "max_length": 17.94395417927173,
        "max_distance_from_contour": 1.2057446221863417,
        "mean_coverage": 0.8910891089108911
    }
}))]
pub struct SurveillanceResponse {
    /// Coverage, worst and mean idleness over the run.
    pub surveillance: SurveillanceReportWire,
    /// The completed laps, each with its coverage.
    pub laps: Vec<LapWire>,
    /// Figures over the completed laps, mean coverage included.
    pub summary: Option<LapSummaryWire>,
    /// Each boundary point's idleness, in order along the contour, when
    /// the request's `profile` is true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<Vec<BoundaryIdlenessWire>>,
}

/// The idleness of one boundary point over a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"arc_position": 0.25, "x": 1.98, "y": 0.25, "worst_idleness": 27.5, "mean_idleness": 9.1}))]
pub struct BoundaryIdlenessWire {
    /// Arc-length position from the contour's start, metres.
    pub arc_position: f64,
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
    /// Its longest time unseen, seconds (the run's duration if never seen).
    pub worst_idleness: f64,
    /// Its idleness averaged over time, Σ gap² / (2T), seconds.
    pub mean_idleness: f64,
}

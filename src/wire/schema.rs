//! The request schemas of the OpenAPI document, stated as exactly as the
//! validation is: what `ToSchema` derives from the wire types (members,
//! types, documentation), completed with what a derive cannot say: each
//! member's range, two-coordinate points, members that exclude or need one
//! another, and which members may be `null` (an optional member given as
//! `null` is left out). A request the schema allows is refused only for a
//! reason no JSON Schema can state: a seed outside the trapping region Ω,
//! an orbit that escapes or is not chaotic, a spacing or lap count that does
//! not suit the contour's length, a sum or product of members over a limit
//! of the service, a robot that stalls. Those are described in the members'
//! documentation and answered with 422 naming the member.
//!
//! The limits of the service's configuration (`max_count`, `max_samples`,
//! `max_points`, `max_iterations`, `max_steps`) are stated as configured:
//! at their defaults in the document `patrol openapi` prints, at the
//! service's own values in the one it serves.

use serde_json::{Value, json};
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::Schema;
use utoipa::{PartialSchema, ToSchema};

use patrol_core::analysis::bifurcation::{MAX_COLUMNS, MAX_POINTS_PER_COLUMN, MAX_TRANSIENT};
use patrol_core::analysis::predictability::{
    MAX_GRID_VALUES, MAX_HORIZON_CAP, MAX_NOISE, MAX_OBSERVATIONS, MAX_TRIALS,
};
use patrol_core::contour::{MAX_COORDINATE, MIN_SAMPLES};
use patrol_core::fleet::{MAX_ROBOT_ID_BYTES, MAX_ROBOTS};
use patrol_core::keyed::MAX_RESEED_EVERY;
use patrol_core::robot::control::MAX_GAIN;
use patrol_core::robot::limits::MAX_LIMIT;
use patrol_core::robot::params::{
    MAX_DT, MAX_INITIAL_HEADING, MAX_STALL_TIMEOUT, MIN_DT, MIN_SWITCH_RADIUS,
};
use patrol_core::robot::simulation::MAX_OUTPUT_INTERVAL;
use patrol_core::robot::sweep::{MAX_LAP_TIME, MAX_MEAN_SPEED};
use patrol_core::robot::wheels::{MAX_WHEEL_DIMENSION, MIN_WHEEL_DIMENSION};
use patrol_core::vicinity::{MAX_DIAMETER, MIN_DIAMETER};
use patrol_core::{HenonParams, chaos::MAX_SEED_KEY_BYTES};

use super::analysis::{BifurcationRequest, LyapunovRequest, ObserverWire, PredictabilityRequest};
use super::fleet::{
    DropoutWire, FleetDetectionRequest, FleetExportWire, FleetPlanBody, FleetPlanRequest,
    FleetRobotWire, FleetSimulationRequest,
};
use super::plan::ExportWire;
use super::plan::{ContinueRequest, PlanBody, PlanRequest, ResumeWire};
use super::simulation::{
    EndWire, RobotWire, SimulationRequest, SurveillanceRequest, SurveillanceWire,
    VicinitySweepRequest,
};
use super::{
    ChaosWire, CircleWire, ContourWire, GeoJsonContourWire, KeyWire, PolygonWire, SecretRefWire,
    SecretWire, SeedWire, SplineWire, StateWire, VicinityWire,
};
use crate::config::Config;
use crate::domain::MAX_INDEX;
use crate::domain::analysis::{MAX_ROBOT_SPEED, MIN_ROBOT_SPEED};
use crate::domain::simulation::{MAX_DETECTION_TRIALS, MAX_SWEEP_LAPS, MAX_SWEEP_STEPS};
use crate::geo::frame::{MAX_EXTENT, MAX_LATITUDE};

/// Largest |θ0| of a circle, radians (the core's bound).
const MAX_THETA0: f64 = 1e6;

/// The request schemas, by component name, for the default limits.
pub fn request_schemas() -> Vec<(String, RefOr<Schema>)> {
    request_schemas_for(&Config::default())
}

/// The request schemas, by component name, for the limits `c` sets.
pub fn request_schemas_for(c: &Config) -> Vec<(String, RefOr<Schema>)> {
    request_schema_values(c)
        .into_iter()
        .filter_map(|(name, value)| {
            // Built from literals above: a schema that did not convert is a
            // bug that the tests catch; the derived one stays in its place.
            serde_json::from_value(value).ok().map(|s| (name, s))
        })
        .collect()
}

/// [`request_schemas_for`] as JSON, before conversion.
pub(crate) fn request_schema_values(c: &Config) -> Vec<(String, Value)> {
    let max_samples = c.max_samples;
    let max_count = c.max_count;
    let max_points = c.max_points;
    let max_iterations = c.max_iterations;
    let max_steps = c.max_steps;
    let mut out = Vec::new();

    out.push(patched::<CircleWire>(|s| {
        replace_properties(
            s,
            json!({
                "type": {"type": "string", "enum": ["circle"]},
                "center": nullable_point(),
                "radius": {"type": "number", "exclusiveMinimum": 0, "maximum": MAX_COORDINATE},
                "theta0": {"type": ["number", "null"], "minimum": -MAX_THETA0, "maximum": MAX_THETA0},
                "direction": nullable_ref("DirectionWire"),
                "crs": nullable_ref("CrsWire"),
            }),
            &["type", "radius"],
        );
        // In WGS 84 the centre is a position, and the radius within the
        // extent of one local plane.
        geographic_variant(s, "center", json!({
            "center": geo_position(),
            "radius": {"type": "number", "exclusiveMinimum": 0, "maximum": MAX_EXTENT},
        }));
    }));
    out.push(patched::<PolygonWire>(|s| {
        replace_properties(
            s,
            json!({
                "type": {"type": "string", "enum": ["polygon"]},
                "vertices": {"type": "array", "items": point(), "minItems": 2, "maxItems": max_points},
                "crs": nullable_ref("CrsWire"),
            }),
            &["type", "vertices"],
        );
        geographic_variant(s, "vertices", json!({
            "vertices": {"type": "array", "items": geo_position(), "minItems": 2, "maxItems": max_points},
        }));
    }));
    out.push(patched::<SplineWire>(|s| {
        replace_properties(
            s,
            json!({
                "type": {"type": "string", "enum": ["spline"]},
                "points": {"type": "array", "items": point(), "minItems": 3, "maxItems": max_points},
                "boundary": nullable_ref("BoundaryWire"),
                "parametrization": nullable_ref("ParametrizationWire"),
                "spacing": nullable_ref("SplineSpacingWire"),
                "crs": nullable_ref("CrsWire"),
            }),
            &["type", "points"],
        );
        geographic_variant(s, "points", json!({
            "points": {"type": "array", "items": geo_position(), "minItems": 3, "maxItems": max_points},
        }));
    }));
    out.push(patched::<GeoJsonContourWire>(|s| {
        let ring = |positions_min: u64| {
            json!({"type": "array", "items": geo_position_with_altitude(), "minItems": positions_min, "maxItems": max_points + 1})
        };
        let polygon = json!({
            "type": "object",
            "required": ["type", "coordinates"],
            "properties": {
                "type": {"type": "string", "enum": ["Polygon"]},
                "coordinates": {"type": "array", "items": ring(4), "minItems": 1, "maxItems": 1},
            },
        });
        let line = json!({
            "type": "object",
            "required": ["type", "coordinates"],
            "properties": {
                "type": {"type": "string", "enum": ["LineString"]},
                "coordinates": ring(4),
            },
        });
        let geometry = json!({"oneOf": [polygon, line]});
        let feature = json!({
            "type": "object",
            "required": ["type", "geometry"],
            "properties": {
                "type": {"type": "string", "enum": ["Feature"]},
                "geometry": geometry,
                "properties": {"type": ["object", "null"]},
            },
        });
        replace_properties(
            s,
            json!({
                "type": {"type": "string", "enum": ["geojson"]},
                "geojson": {"oneOf": [polygon, line, feature]},
            }),
            &["type", "geojson"],
        );
    }));
    out.push(patched::<ContourWire>(|s| {
        let description = s.get("description").cloned();
        *s = json!({"oneOf": [
            {"$ref": "#/components/schemas/CircleWire"},
            {"$ref": "#/components/schemas/PolygonWire"},
            {"$ref": "#/components/schemas/SplineWire"},
            {"$ref": "#/components/schemas/GeoJsonContourWire"},
        ]});
        if let Some(d) = description {
            s["description"] = d;
        }
    }));
    out.push(patched::<ExportWire>(|s| {
        let name = json!({"minLength": 1, "maxLength": 128, "pattern": "^[^\\u0000-\\u001f\\u007f-\\u009f]+$"});
        members(
            s,
            json!({
                "frame_id": name, "map_id": name, "order_id": name,
                "manufacturer": name, "serial_number": name,
                "timestamp": {"pattern": "^[0-9]{4}-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])T([01][0-9]|2[0-3]):[0-5][0-9]:([0-5][0-9]|60)(\\.[0-9]+)?Z$"},
                "window": {"minimum": 1, "maximum": 1024},
                "horizon": {"minimum": 0, "maximum": 1024},
            }),
        );
    }));
    out.push(patched::<FleetExportWire>(|s| {
        let name = json!({"minLength": 1, "maxLength": 128, "pattern": "^[^\\u0000-\\u001f\\u007f-\\u009f]+$"});
        members(
            s,
            json!({
                "robot": {"minLength": 1, "maxLength": MAX_ROBOT_ID_BYTES},
                "frame_id": name, "map_id": name, "order_id": name,
                "manufacturer": name, "serial_number": name,
                "timestamp": {"pattern": "^[0-9]{4}-(0[1-9]|1[0-2])-(0[1-9]|[12][0-9]|3[01])T([01][0-9]|2[0-3]):[0-5][0-9]:([0-5][0-9]|60)(\\.[0-9]+)?Z$"},
            }),
        );
    }));
    out.push(patched::<VicinityWire>(|s| {
        members(
            s,
            json!({"diameter": {"minimum": MIN_DIAMETER, "maximum": MAX_DIAMETER}}),
        );
        all_of(
            s,
            vec![json!({"anyOf": [
                // Without an adaptation: `fit` with a diameter, `none` without.
                {"type": "object", "properties": {"adaptation": {"type": "null"}}},
                {"type": "object", "required": ["adaptation", "diameter"], "properties": {
                    "adaptation": {"type": "string", "enum": ["fit", "paper"]},
                    "diameter": {"type": "number"},
                }},
                {"type": "object", "required": ["adaptation"], "properties": {
                    "adaptation": {"type": "string", "enum": ["none"]},
                    "diameter": {"type": "null"},
                }},
            ]})],
        );
    }));
    out.push(patched::<ChaosWire>(|s| {
        let ab = json!({"minimum": -HenonParams::MAX_ABS, "maximum": HenonParams::MAX_ABS});
        members(
            s,
            json!({
                "a": ab,
                "b": ab,
                "reseed_every": {"minimum": 1, "maximum": MAX_RESEED_EVERY},
            }),
        );
        all_of(s, vec![chaos_modes()]);
    }));
    out.push(patched::<SeedWire>(|_| {}));
    out.push(patched::<StateWire>(|_| {}));
    out.push(patched::<KeyWire>(|s| {
        members(
            s,
            json!({"key": {"minLength": 1, "maxLength": MAX_SEED_KEY_BYTES}}),
        );
    }));
    out.push(patched::<SecretWire>(|s| {
        members(
            s,
            json!({"secret": {"pattern": "^([0-9a-fA-F]{2}){16,64}$"}}),
        );
    }));
    out.push(patched::<SecretRefWire>(|s| {
        members(
            s,
            json!({"secret_ref": {"pattern": "^[A-Za-z0-9._/-]{1,64}$"}}),
        );
    }));

    // Plans.
    let length = json!({
        "count": {"minimum": 1, "maximum": max_count},
        "laps": {"minimum": 1, "maximum": max_count / MIN_SAMPLES},
    });
    out.push(patched::<PlanRequest>(|s| {
        sampling_members(s, max_samples);
        members(s, length.clone());
        members(
            s,
            json!({
                "start_index": {"maximum": MAX_INDEX},
                "robot_id": {"minLength": 1, "maxLength": 128},
                "origin": nullable_geo_position(),
                "export": nullable_ref("ExportWire"),
            }),
        );
        all_of(
            s,
            vec![
                exactly_one(("samples", "integer"), ("spacing", "number")),
                at_most_one("count", "laps"),
                at_most_one("resume", "start_index"),
            ],
        );
    }));
    out.push(patched::<FleetPlanRequest>(|s| {
        sampling_members(s, max_samples);
        members(s, length.clone());
        members(
            s,
            json!({
                "robots": {"minItems": 1, "maxItems": MAX_ROBOTS},
                "origin": nullable_geo_position(),
            }),
        );
        all_of(
            s,
            vec![
                exactly_one(("samples", "integer"), ("spacing", "number")),
                at_most_one("count", "laps"),
            ],
        );
    }));
    out.push(patched::<FleetPlanBody>(|s| {
        let description = s.get("description").cloned();
        *s = json!({"allOf": [
            {"$ref": "#/components/schemas/FleetPlanRequest"},
            {"anyOf": [required("count", "integer"), required("laps", "integer")]},
        ]});
        if let Some(d) = description {
            s["description"] = d;
        }
    }));
    out.push(patched::<FleetRobotWire>(|s| {
        members(
            s,
            json!({
                "id": {"minLength": 1, "maxLength": MAX_ROBOT_ID_BYTES},
                "offset": {"minimum": 0},
            }),
        );
    }));
    out.push(patched::<FleetSimulationRequest>(|s| {
        sampling_members(s, max_samples);
        members(
            s,
            json!({
                "robots": {"minItems": 1, "maxItems": MAX_ROBOTS},
                "origin": nullable_geo_position(),
                "robot": robot_without_initial_pose(),
                "min_separation": {"exclusiveMinimum": 0, "maximum": MAX_COORDINATE},
                // One robot at least stays on duty.
                "dropouts": {"maxItems": MAX_ROBOTS - 1},
            }),
        );
        all_of(
            s,
            vec![
                exactly_one(("samples", "integer"), ("spacing", "number")),
                // `keep_separation` needs `min_separation`.
                json!({"anyOf": [
                    {"type": "object", "properties": {"keep_separation": {"type": "null"}}},
                    required("min_separation", "number"),
                ]}),
                // `respread` needs `dropouts`.
                json!({"anyOf": [
                    {"type": "object", "properties": {"respread": {"type": "null"}}},
                    required("dropouts", "array"),
                ]}),
            ],
        );
    }));
    out.push(patched::<DropoutWire>(|s| {
        members(
            s,
            json!({
                "id": {"minLength": 1, "maxLength": MAX_ROBOT_ID_BYTES},
                "at": {"exclusiveMinimum": 0},
            }),
        );
    }));
    out.push(patched::<FleetDetectionRequest>(|s| {
        sampling_members(s, max_samples);
        members(
            s,
            json!({
                "robots": {"minItems": 1, "maxItems": MAX_ROBOTS},
                "origin": nullable_geo_position(),
                "robot": fleet_robot_sampling_no_states(),
                "min_separation": {"exclusiveMinimum": 0, "maximum": MAX_COORDINATE},
                "tau": {"exclusiveMinimum": 0},
                "trials": {"minimum": 1, "maximum": MAX_DETECTION_TRIALS},
            }),
        );
        all_of(
            s,
            vec![
                exactly_one(("samples", "integer"), ("spacing", "number")),
                json!({"anyOf": [
                    {"type": "object", "properties": {"keep_separation": {"type": "null"}}},
                    required("min_separation", "number"),
                ]}),
            ],
        );
    }));
    out.push(patched::<ContinueRequest>(|s| {
        members(s, length.clone());
        members(s, json!({"robot_id": {"minLength": 1, "maxLength": 128}}));
        all_of(
            s,
            vec![exactly_one(("count", "integer"), ("laps", "integer"))],
        );
    }));
    out.push(patched::<PlanBody>(|s| {
        let description = s.get("description").cloned();
        *s = json!({"oneOf": [
            {"allOf": [
                {"$ref": "#/components/schemas/PlanRequest"},
                {"anyOf": [required("count", "integer"), required("laps", "integer")]},
            ], "description": "A new plan: `count` or `laps` is required."},
            {"$ref": "#/components/schemas/ContinueRequest"},
        ]});
        if let Some(d) = description {
            s["description"] = d;
        }
    }));
    out.push(patched::<ResumeWire>(|s| {
        members(s, json!({"index": {"maximum": MAX_INDEX}}));
    }));

    // Simulations and their analyses.
    out.push(patched::<SimulationRequest>(|s| {
        sampling_members(s, max_samples);
        members(
            s,
            json!({"origin": nullable_geo_position(), "export": nullable_ref("ExportWire")}),
        );
        all_of(
            s,
            vec![exactly_one(("samples", "integer"), ("spacing", "number"))],
        );
    }));
    out.push(patched::<RobotWire>(|s| {
        let positive = |max: f64| json!({"exclusiveMinimum": 0, "maximum": max});
        members(
            s,
            json!({
                "k1": positive(MAX_GAIN),
                "k2": positive(MAX_GAIN),
                "switch_radius": {"minimum": MIN_SWITCH_RADIUS, "maximum": MAX_COORDINATE},
                "dt": {"minimum": MIN_DT, "maximum": MAX_DT},
                "stall_timeout": {"minimum": MIN_DT, "maximum": MAX_STALL_TIMEOUT},
                "output_interval": {"minimum": MIN_DT, "maximum": MAX_OUTPUT_INTERVAL},
                "v_max": positive(MAX_LIMIT),
                "omega_max": positive(MAX_LIMIT),
                "linear_acceleration_max": positive(MAX_LIMIT),
                "angular_acceleration_max": positive(MAX_LIMIT),
                "wheel_radius": {"minimum": MIN_WHEEL_DIMENSION, "maximum": MAX_WHEEL_DIMENSION},
                "track_width": {"minimum": MIN_WHEEL_DIMENSION, "maximum": MAX_WHEEL_DIMENSION},
                // The ranges of a pose the robot starts from; `PoseWire` as
                // such also describes where a run ended, which may lie
                // beyond them.
                "initial_pose": {"oneOf": [
                    {"type": "null"},
                    {"allOf": [
                        {"$ref": "#/components/schemas/PoseWire"},
                        {"type": "object", "properties": {
                            "x": {"type": "number", "minimum": -MAX_COORDINATE, "maximum": MAX_COORDINATE},
                            "y": {"type": "number", "minimum": -MAX_COORDINATE, "maximum": MAX_COORDINATE},
                            "theta": {"type": "number", "minimum": -MAX_INITIAL_HEADING, "maximum": MAX_INITIAL_HEADING},
                        }},
                    ]},
                ]},
            }),
        );
        all_of(s, vec![together("wheel_radius", "track_width")]);
    }));
    out.push(patched::<EndWire>(|s| {
        members(
            s,
            json!({
                "laps": {"minimum": 1, "maximum": max_steps / MIN_SAMPLES},
                "waypoints": {"minimum": 1, "maximum": max_steps},
                "duration": {"exclusiveMinimum": 0},
            }),
        );
        all_of(
            s,
            vec![json!({"anyOf": [
                {"type": "object", "required": ["laps"], "properties": {
                    "laps": {"type": "integer"}, "waypoints": {"type": "null"}, "duration": {"type": "null"}}},
                {"type": "object", "required": ["waypoints"], "properties": {
                    "waypoints": {"type": "integer"}, "laps": {"type": "null"}, "duration": {"type": "null"}}},
                {"type": "object", "required": ["duration"], "properties": {
                    "duration": {"type": "number"}, "laps": {"type": "null"}, "waypoints": {"type": "null"}}},
            ]})],
        );
    }));
    out.push(patched::<SurveillanceWire>(|s| {
        members(
            s,
            json!({
                "sensor_range": {"exclusiveMinimum": 0, "maximum": MAX_COORDINATE},
                "spacing": {"exclusiveMinimum": 0},
            }),
        );
    }));
    out.push(patched::<VicinitySweepRequest>(|s| {
        sampling_members(s, max_samples);
        members(
            s,
            json!({
                "robot": robot_without_output_interval(),
                "diameter_min": {"minimum": MIN_DIAMETER, "maximum": MAX_DIAMETER},
                "diameter_max": {"minimum": MIN_DIAMETER, "maximum": MAX_DIAMETER},
                "steps": {"minimum": 1, "maximum": MAX_SWEEP_STEPS},
                "laps": {"minimum": 1, "maximum": MAX_SWEEP_LAPS},
                "mean_speed": {"exclusiveMinimum": 0, "maximum": MAX_MEAN_SPEED},
                "target_lap_time": {"exclusiveMinimum": 0, "maximum": MAX_LAP_TIME},
                "tolerance": {"exclusiveMinimum": 0, "maximum": 0.5},
            }),
        );
        all_of(
            s,
            vec![
                exactly_one(("samples", "integer"), ("spacing", "number")),
                // `target_lap_time` needs `mean_speed`; `tolerance` needs
                // `target_lap_time`.
                json!({"anyOf": [
                    {"type": "object", "properties": {
                        "target_lap_time": {"type": "null"}, "tolerance": {"type": "null"},
                    }},
                    {"type": "object", "required": ["target_lap_time", "mean_speed"], "properties": {
                        "target_lap_time": {"type": "number"}, "mean_speed": {"type": "number"},
                    }},
                ]}),
            ],
        );
    }));
    out.push(patched::<SurveillanceRequest>(|s| {
        sampling_members(s, max_samples);
        members(s, json!({"robot": robot_without_output_interval()}));
        all_of(
            s,
            vec![exactly_one(("samples", "integer"), ("spacing", "number"))],
        );
    }));

    // Analyses of the map.
    out.push(patched::<LyapunovRequest>(|s| {
        sampling_members(s, max_samples);
        members(
            s,
            json!({
                "chaos": {"oneOf": [{"type": "null"}, {"allOf": [
                    {"$ref": "#/components/schemas/ChaosWire"},
                    map_chaos(),
                ]}]},
                "transient": {"maximum": max_iterations},
                "iterations": {"minimum": 1, "maximum": max_iterations},
                "checkpoints": {"maximum": 1000},
            }),
        );
        all_of(s, vec![contour_geometry()]);
    }));
    out.push(patched::<BifurcationRequest>(|s| {
        sampling_members(s, max_samples);
        let ab = json!({"minimum": -HenonParams::MAX_ABS, "maximum": HenonParams::MAX_ABS});
        members(
            s,
            json!({
                "a_min": ab,
                "a_max": ab,
                "b": ab,
                "columns": {"minimum": 1, "maximum": MAX_COLUMNS},
                "transient": {"maximum": MAX_TRANSIENT},
                "points": {"minimum": 1, "maximum": MAX_POINTS_PER_COLUMN},
            }),
        );
        all_of(s, vec![contour_geometry()]);
    }));
    out.push(patched::<PredictabilityRequest>(|s| {
        sampling_members(s, max_samples);
        members(
            s,
            json!({"robot_speed": {"minimum": MIN_ROBOT_SPEED, "maximum": MAX_ROBOT_SPEED}}),
        );
        all_of(
            s,
            vec![exactly_one(("samples", "integer"), ("spacing", "number"))],
        );
    }));
    out.push(patched::<ObserverWire>(|s| {
        let grid = MAX_GRID_VALUES;
        members(
            s,
            json!({
                "noise": {"items": {"type": "number", "minimum": 0, "maximum": MAX_NOISE},
                          "minItems": 1, "maxItems": grid},
                "observations": {"items": {"type": "integer", "minimum": 1, "maximum": MAX_OBSERVATIONS},
                                 "minItems": 1, "maxItems": grid},
                "tolerance": {"exclusiveMinimum": 0},
                "trials": {"minimum": 1, "maximum": MAX_TRIALS},
                "horizon_cap": {"minimum": 1, "maximum": MAX_HORIZON_CAP},
                "seed": {"maximum": u64::MAX},
            }),
        );
    }));
    out
}

/// `T`'s derived schema as JSON, with `patch` applied.
fn patched<T: ToSchema + PartialSchema>(patch: impl FnOnce(&mut Value)) -> (String, Value) {
    let mut schema = serde_json::to_value(T::schema()).unwrap_or(Value::Null);
    patch(&mut schema);
    (T::name().into_owned(), schema)
}

/// A point `[x, y]` in metres.
fn point() -> Value {
    json!({
        "type": "array",
        "items": {"type": "number", "minimum": -MAX_COORDINATE, "maximum": MAX_COORDINATE},
        "minItems": 2,
        "maxItems": 2,
    })
}

/// A position `[lon, lat]` in degrees, within the latitudes planned.
fn geo_position() -> Value {
    json!({
        "type": "array",
        "prefixItems": [
            {"type": "number", "minimum": -180, "maximum": 180},
            {"type": "number", "minimum": -MAX_LATITUDE, "maximum": MAX_LATITUDE},
        ],
        "items": false,
        "minItems": 2,
        "maxItems": 2,
    })
}

/// A GeoJSON position: `[lon, lat]`, or `[lon, lat, altitude]`.
fn geo_position_with_altitude() -> Value {
    json!({
        "type": "array",
        "prefixItems": [
            {"type": "number", "minimum": -180, "maximum": 180},
            {"type": "number", "minimum": -MAX_LATITUDE, "maximum": MAX_LATITUDE},
            {"type": "number"},
        ],
        "items": false,
        "minItems": 2,
        "maxItems": 3,
    })
}

/// Makes a contour's schema `oneOf` its local form and its WGS 84 form,
/// where `crs` is `wgs84` and `geographic` replaces the members in metres.
fn geographic_variant(schema: &mut Value, first: &str, geographic: Value) {
    let mut local = schema.clone();
    local["properties"]["crs"] = json!({"type": ["string", "null"], "enum": ["local", null]});
    let mut wgs84 = schema.clone();
    wgs84["properties"]["crs"] = json!({"type": "string", "enum": ["wgs84"]});
    if let (Some(props), Value::Object(geo)) = (wgs84["properties"].as_object_mut(), geographic) {
        for (name, keys) in geo {
            let description = props.get(&name).and_then(description_of);
            let mut keys = keys;
            if let Some(d) = description {
                keys["description"] = d;
            }
            props.insert(name, keys);
        }
    }
    if let Some(required) = wgs84["required"].as_array_mut() {
        required.push(json!("crs"));
        if !required.contains(&json!(first)) {
            required.push(json!(first));
        }
    }
    let description = schema.get("description").cloned();
    let example = schema.get("example").cloned();
    for variant in [&mut local, &mut wgs84] {
        if let Some(object) = variant.as_object_mut() {
            object.remove("description");
            object.remove("example");
        }
    }
    *schema = json!({"oneOf": [local, wgs84]});
    if let Some(d) = description {
        schema["description"] = d;
    }
    if let Some(e) = example {
        schema["example"] = e;
    }
}

fn nullable_geo_position() -> Value {
    json!({"oneOf": [{"type": "null"}, geo_position()]})
}

fn nullable_point() -> Value {
    let mut p = point();
    p["type"] = json!(["array", "null"]);
    p
}

fn nullable_ref(name: &str) -> Value {
    json!({"oneOf": [{"type": "null"}, {"$ref": format!("#/components/schemas/{name}")}]})
}

/// Sets each member's keys in `patch` on the derived member, its
/// documentation kept; a member given as `oneOf` or `allOf` is replaced.
fn members(schema: &mut Value, patch: Value) {
    let Value::Object(patch) = patch else {
        return;
    };
    for (name, keys) in patch {
        let member = schema
            .get_mut("properties")
            .and_then(|p| p.get_mut(&name))
            .and_then(Value::as_object_mut);
        let (Some(member), Value::Object(keys)) = (member, keys) else {
            #[cfg(test)]
            tests::MISSING.with(|m| m.borrow_mut().push(name));
            continue;
        };
        if keys.contains_key("oneOf") || keys.contains_key("allOf") {
            let description = description_of(&Value::Object(member.clone()));
            member.clear();
            if let Some(d) = description {
                member.insert("description".to_owned(), d);
            }
        }
        member.extend(keys);
    }
}

/// Replaces the members of a schema-only type, each documentation kept.
fn replace_properties(schema: &mut Value, properties: Value, required: &[&str]) {
    let Value::Object(new) = properties else {
        return;
    };
    let old = schema
        .get("properties")
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default();
    let mut merged = serde_json::Map::new();
    for (name, mut member) in new {
        if let Some(d) = old.get(&name).and_then(description_of) {
            member["description"] = d;
        }
        merged.insert(name, member);
    }
    schema["properties"] = Value::Object(merged);
    schema["required"] = json!(required);
    schema["additionalProperties"] = json!(false);
}

fn description_of(member: &Value) -> Option<Value> {
    member.get("description").cloned().or_else(|| {
        member
            .get("oneOf")
            .and_then(Value::as_array)
            .and_then(|items| items.iter().find_map(|i| i.get("description").cloned()))
    })
}

/// Wraps an object schema as `allOf: [object, constraints…]`, its
/// description and example on the outside.
fn all_of(schema: &mut Value, constraints: Vec<Value>) {
    let mut inner = std::mem::take(schema);
    let mut outer = serde_json::Map::new();
    for key in ["description", "example"] {
        if let Some(v) = inner.as_object_mut().and_then(|o| o.remove(key)) {
            outer.insert(key.to_owned(), v);
        }
    }
    let mut items = vec![inner];
    items.extend(constraints);
    outer.insert("allOf".to_owned(), Value::Array(items));
    *schema = Value::Object(outer);
}

/// `name` is given and not null.
fn required(name: &str, kind: &str) -> Value {
    json!({"type": "object", "required": [name], "properties": {name: {"type": kind}}})
}

/// At most one of `a` and `b` is given (a `null` one is not).
fn at_most_one(a: &str, b: &str) -> Value {
    json!({"anyOf": [
        {"type": "object", "properties": {a: {"type": "null"}}},
        {"type": "object", "properties": {b: {"type": "null"}}},
    ]})
}

/// Exactly one of `a` and `b` is given.
fn exactly_one((a, a_kind): (&str, &str), (b, b_kind): (&str, &str)) -> Value {
    json!({"anyOf": [
        {"type": "object", "required": [a], "properties": {a: {"type": a_kind}, b: {"type": "null"}}},
        {"type": "object", "required": [b], "properties": {b: {"type": b_kind}, a: {"type": "null"}}},
    ]})
}

/// Both of `a` and `b`, or neither.
fn together(a: &str, b: &str) -> Value {
    json!({"anyOf": [
        {"type": "object", "required": [a, b], "properties": {a: {"type": "number"}, b: {"type": "number"}}},
        {"type": "object", "properties": {a: {"type": "null"}, b: {"type": "null"}}},
    ]})
}

/// `samples` and `spacing`, the samples per lap of a contour.
fn sampling_members(schema: &mut Value, max_samples: u64) {
    members(
        schema,
        json!({
            "samples": {"minimum": MIN_SAMPLES, "maximum": max_samples},
            "spacing": {"exclusiveMinimum": 0, "maximum": MAX_COORDINATE},
        }),
    );
}

/// The paper's modes (a state or key seed, no `reseed_every`), or keyed
/// mode (a secret, the classical map).
fn chaos_modes() -> Value {
    json!({"anyOf": [
        map_chaos(),
        {"type": "object", "required": ["seed"], "properties": {
            "seed": {"oneOf": [
                {"$ref": "#/components/schemas/SecretWire"},
                {"$ref": "#/components/schemas/SecretRefWire"},
            ]},
            "a": {"type": ["number", "null"], "enum": [HenonParams::CLASSICAL.a, null]},
            "b": {"type": ["number", "null"], "enum": [HenonParams::CLASSICAL.b, null]},
        }},
    ]})
}

/// A chaos object in the paper's mode.
fn map_chaos() -> Value {
    json!({"type": "object", "properties": {
        "seed": {"oneOf": [
            {"type": "null"},
            {"$ref": "#/components/schemas/StateWire"},
            {"$ref": "#/components/schemas/KeyWire"},
        ]},
        "reseed_every": {"type": "null"},
    }})
}

/// `samples`, `spacing` and `vicinity` only with a `contour`, which needs
/// one of the first two.
fn contour_geometry() -> Value {
    json!({"anyOf": [
        {"type": "object", "properties": {
            "contour": {"type": "null"}, "samples": {"type": "null"},
            "spacing": {"type": "null"}, "vicinity": {"type": "null"},
        }},
        {"type": "object", "required": ["contour", "samples"], "properties": {
            "contour": {"type": "object"}, "samples": {"type": "integer"}, "spacing": {"type": "null"},
        }},
        {"type": "object", "required": ["contour", "spacing"], "properties": {
            "contour": {"type": "object"}, "spacing": {"type": "number"}, "samples": {"type": "null"},
        }},
    ]})
}

/// A robot for an analysis that samples no states.
fn robot_without_output_interval() -> Value {
    json!({"oneOf": [{"type": "null"}, {"allOf": [
        {"$ref": "#/components/schemas/RobotWire"},
        {"type": "object", "properties": {"output_interval": {"type": "null"}}},
    ]}]})
}

/// The robot of a fleet analysis: its members start on their own samples,
/// and no state is sampled.
fn fleet_robot_sampling_no_states() -> Value {
    json!({"oneOf": [{"type": "null"}, {"allOf": [
        {"$ref": "#/components/schemas/RobotWire"},
        {"type": "object", "properties": {
            "initial_pose": {"type": "null"}, "output_interval": {"type": "null"},
        }},
    ]}]})
}

/// The robot of a fleet, whose members start on their own samples.
fn robot_without_initial_pose() -> Value {
    json!({"oneOf": [{"type": "null"}, {"allOf": [
        {"$ref": "#/components/schemas/RobotWire"},
        {"type": "object", "properties": {"initial_pose": {"type": "null"}}},
    ]}]})
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every refined schema converts to utoipa's types and back without
    /// losing a keyword.
    #[test]
    fn refinements_survive_conversion() {
        for (name, value) in request_schema_values(&Config::default()) {
            let schema: RefOr<Schema> = serde_json::from_value(value.clone())
                .unwrap_or_else(|e| panic!("{name}: {e}\n{value:#}"));
            let back = serde_json::to_value(&schema).unwrap();
            assert!(same(&value, &back), "{name}:\n{value:#}\n{back:#}");
        }
    }

    /// Equal as JSON Schema: numbers compared by value.
    fn same(a: &Value, b: &Value) -> bool {
        match (a, b) {
            (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
            (Value::Array(x), Value::Array(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same(x, y))
            }
            (Value::Object(x), Value::Object(y)) => {
                x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
            }
            _ => a == b,
        }
    }

    thread_local! {
        pub(super) static MISSING: std::cell::RefCell<Vec<String>> =
            const { std::cell::RefCell::new(Vec::new()) };
    }

    #[test]
    fn every_member_patched_exists() {
        MISSING.with(|m| m.borrow_mut().clear());
        let _ = request_schema_values(&Config::default());
        assert_eq!(MISSING.with(|m| m.borrow().clone()), Vec::<String>::new());
    }
}

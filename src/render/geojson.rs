//! GeoJSON FeatureCollections (RFC 7946) of plans and simulations, written
//! directly into a buffer of exactly their size.
//!
//! A plan of 100,000 waypoints is about 19 MB of GeoJSON, a Point feature
//! per waypoint. Members are in serde_json's order for a `Value` object,
//! sorted by name. The few members that are wire types (`next`, a run's
//! `report` and `summary`, a few hundred bytes each) go through a `Value`,
//! so that their order and their optional members follow the wire type.
//! Tests hold the bytes equal to those of the same collection built as a
//! `Value` tree.
//!
//! Coordinates are WGS 84 `[lon, lat]` in degrees, as RFC 7946 requires:
//! a plan in local metres needs the request's `origin` to be placed on the
//! Earth, and without one is refused (406).

use patrol_core::Waypoint;
use patrol_core::contour::SampledContour;
use patrol_core::robot::RobotSample;

use super::export::headings;
use super::writer::{Writer, exact};
use crate::domain::fleet::FleetSpec;
use crate::domain::plan::{PlanOutput, PlanSpec};
use crate::domain::simulation::{
    FleetSimulationOutput, FleetSimulationSpec, SimulationOutput, SimulationSpec,
};
use crate::error::ServiceError;
use crate::geo::LocalFrame;
use crate::geo::ring::twice_signed_area;
use crate::render::simulation::run_report;
use crate::wire::plan::NextWire;
use crate::wire::simulation::LapSummaryWire;

/// The media type, for the 406 of a plan that is not on the Earth.
const GEOJSON: &str = "application/geo+json";

/// A plan: the sampled contour as a closed LineString in the order of
/// travel and as a Polygon (its ring counter-clockwise), the path as a
/// LineString (with where to continue), and each waypoint as a Point with
/// its index and heading.
///
/// # Errors
/// [`ServiceError::NeedsOrigin`] for a plan in local metres without an
/// origin; [`ServiceError::Internal`] if `next` cannot be made a JSON value.
pub fn plan(spec: &PlanSpec, out: &PlanOutput) -> Result<Vec<u8>, ServiceError> {
    let frame = spec
        .frame
        .as_ref()
        .ok_or(ServiceError::NeedsOrigin { format: GEOJSON })?;
    let next = value(&NextWire {
        cursor: out.cursor.clone(),
        ..NextWire::new(out.next, &spec.plan)
    })?;
    let contour = spec.plan.contour();
    let diameter = spec.plan.vicinity().diameter();
    let yaws = super::plan::yaws(out);
    // Projected once: `exact` writes the body twice, and the path and the
    // points both need each waypoint.
    let ring = ring(frame, contour);
    let lon_lat = frame
        .to_geographic_all(out.waypoints.iter().map(|p| [p.x, p.y]))
        .collect::<Vec<_>>();
    Ok(exact(|w| {
        w.raw(b"{\"features\":[");
        contour_features(w, &ring, contour, diameter);
        path_feature(w, "path", None, &out.waypoints, &lon_lat, &next);
        robot_waypoint_features(w, None, &out.waypoints, &lon_lat, &yaws);
        w.raw(b"],\"type\":\"FeatureCollection\"}");
    }))
}

/// A simulation: the sampled contour (a closed LineString and a Polygon),
/// the robot's path (a LineString through the sampled positions, with their
/// times and the run's figures), and each waypoint reached (a Point with its
/// index and heading).
///
/// # Errors
/// [`ServiceError::NeedsOrigin`] for a run in local metres without an
/// origin; [`ServiceError::Internal`] if the run's figures cannot be made
/// JSON values.
pub fn simulation(spec: &SimulationSpec, out: &SimulationOutput) -> Result<Vec<u8>, ServiceError> {
    let frame = spec
        .frame
        .as_ref()
        .ok_or(ServiceError::NeedsOrigin { format: GEOJSON })?;
    let report = value(&run_report(&out.report, out.output_interval))?;
    let summary = value(&out.summary.as_ref().map(LapSummaryWire::from))?;
    let plan = spec.simulation.plan();
    let contour = plan.contour();
    let diameter = plan.vicinity().diameter();
    let yaws = headings(&out.waypoints, None);
    // Projected once: `exact` writes the body twice.
    let ring = ring(frame, contour);
    let path = frame
        .to_geographic_all(out.samples.iter().map(|s| [s.x, s.y]))
        .collect::<Vec<_>>();
    let lon_lat = frame
        .to_geographic_all(out.waypoints.iter().map(|p| [p.x, p.y]))
        .collect::<Vec<_>>();
    Ok(exact(|w| {
        w.raw(b"{\"features\":[");
        contour_features(w, &ring, contour, diameter);
        let run = RunPath {
            id: "robot_path",
            robot: None,
            path: &path,
            samples: &out.samples,
            report: &report,
            summary: &summary,
            dropped_out_at: None,
        };
        run_path_feature(w, &run);
        robot_waypoint_features(w, None, &out.waypoints, &lon_lat, &yaws);
        w.raw(b"],\"type\":\"FeatureCollection\"}");
    }))
}

/// A fleet's plans: the shared contour (a closed LineString and a
/// Polygon), then for each robot in the request's order its path (a
/// LineString `path:{id}` with `robot`, `first_index` and `next`) and its
/// waypoints (Points with `robot`, `index` and heading).
///
/// # Errors
/// As [`plan`]'s.
pub fn fleet_plan(spec: &FleetSpec, outputs: &[PlanOutput]) -> Result<Vec<u8>, ServiceError> {
    let shared = &spec.shared;
    let frame = shared
        .frame
        .as_ref()
        .ok_or(ServiceError::NeedsOrigin { format: GEOJSON })?;
    let contour = shared.plan.contour();
    let diameter = shared.plan.vicinity().diameter();
    let ring = ring(frame, contour);
    let robots = spec
        .robots
        .iter()
        .zip(outputs)
        .map(|(robot, out)| {
            let next = value(&NextWire {
                cursor: out.cursor.clone(),
                ..NextWire::new(out.next, &robot.plan)
            })?;
            let lon_lat = frame
                .to_geographic_all(out.waypoints.iter().map(|p| [p.x, p.y]))
                .collect::<Vec<_>>();
            Ok((next, lon_lat, super::plan::yaws(out)))
        })
        .collect::<Result<Vec<_>, ServiceError>>()?;
    Ok(exact(|w| {
        w.raw(b"{\"features\":[");
        contour_features(w, &ring, contour, diameter);
        for ((robot, out), (next, lon_lat, yaws)) in spec.robots.iter().zip(outputs).zip(&robots) {
            let id = format!("path:{}", robot.id);
            path_feature(w, &id, Some(&robot.id), &out.waypoints, lon_lat, next);
            robot_waypoint_features(w, Some(&robot.id), &out.waypoints, lon_lat, yaws);
        }
        w.raw(b"],\"type\":\"FeatureCollection\"}");
    }))
}

/// A fleet simulation: the shared contour, then for each robot its path (a
/// LineString `robot_path:{id}` through its sampled positions, with
/// `robot`, its `times`, `report`, `summary` and, if it dropped out,
/// `dropped_out_at`) and the waypoints it reached (Points with `robot`,
/// `index` and heading).
///
/// # Errors
/// As [`simulation`]'s.
pub fn fleet_simulation(
    spec: &FleetSimulationSpec,
    out: &FleetSimulationOutput,
) -> Result<Vec<u8>, ServiceError> {
    let shared = &spec.fleet.shared;
    let frame = shared
        .frame
        .as_ref()
        .ok_or(ServiceError::NeedsOrigin { format: GEOJSON })?;
    let contour = shared.plan.contour();
    let diameter = shared.plan.vicinity().diameter();
    let ring = ring(frame, contour);
    let robots = (0..spec.fleet.robots.len())
        .map(|i| {
            let report = value(&run_report(&out.report.robots[i], out.output_interval))?;
            let summary = value(&out.summaries[i].as_ref().map(LapSummaryWire::from))?;
            let path = frame
                .to_geographic_all(out.samples[i].iter().map(|s| [s.x, s.y]))
                .collect::<Vec<_>>();
            let waypoints = &out.waypoints[i];
            let lon_lat = frame
                .to_geographic_all(waypoints.iter().map(|p| [p.x, p.y]))
                .collect::<Vec<_>>();
            let dropped = out.report.dropouts.iter().find(|d| d.robot == i);
            Ok((
                report,
                summary,
                path,
                lon_lat,
                headings(waypoints, None),
                dropped.map(|d| d.time),
            ))
        })
        .collect::<Result<Vec<_>, ServiceError>>()?;
    Ok(exact(|w| {
        w.raw(b"{\"features\":[");
        contour_features(w, &ring, contour, diameter);
        for (i, (robot, (report, summary, path, lon_lat, yaws, dropped))) in
            spec.fleet.robots.iter().zip(&robots).enumerate()
        {
            let id = format!("robot_path:{}", robot.id);
            let run = RunPath {
                id: &id,
                robot: Some(&robot.id),
                path,
                samples: &out.samples[i],
                report,
                summary,
                dropped_out_at: *dropped,
            };
            run_path_feature(w, &run);
            robot_waypoint_features(w, Some(&robot.id), &out.waypoints[i], lon_lat, yaws);
        }
        w.raw(b"],\"type\":\"FeatureCollection\"}");
    }))
}

/// A small wire value as a JSON object with sorted members.
fn value<T: serde::Serialize>(wire: &T) -> Result<serde_json::Value, ServiceError> {
    serde_json::to_value(wire).map_err(|e| ServiceError::Internal(format!("serialising JSON: {e}")))
}

/// The sampled contour in lon/lat, closed back to its first sample, in the
/// order of travel, and whether that order is counter-clockwise.
fn ring(frame: &LocalFrame, contour: &SampledContour) -> (Vec<[f64; 2]>, bool) {
    let local: Vec<[f64; 2]> = contour
        .samples()
        .iter()
        .map(|s| [s.point.x, s.point.y])
        .collect();
    let ccw = twice_signed_area(&local) >= 0.0;
    let mut ring = frame
        .to_geographic_all(local.iter().copied())
        .collect::<Vec<_>>();
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    (ring, ccw)
}

/// The sampled contour as a closed LineString in the order of travel, then
/// (when it encloses an area) as a Polygon whose exterior ring runs
/// counter-clockwise (RFC 7946 §3.1.6).
fn contour_features(
    w: &mut Writer<'_>,
    (ring, ccw): &(Vec<[f64; 2]>, bool),
    contour: &SampledContour,
    diameter: Option<f64>,
) {
    line_feature(w, "contour", ring.iter().copied(), |w| {
        w.raw(b"{\"perimeter\":");
        w.number(contour.perimeter());
        w.raw(b",\"role\":\"contour\",\"samples\":");
        w.integer(contour.len() as u64);
        w.raw(b",\"vicinity_diameter\":");
        match diameter {
            Some(d) => w.number(d),
            None => w.raw(b"null"),
        }
        w.raw(b"}");
    });
    // Three samples at least make an area; a segment patrolled back and
    // forth does not.
    if ring.len() >= 4 {
        w.raw(b",{\"geometry\":{\"coordinates\":[[");
        let mut write = |i: usize, p: &[f64; 2]| {
            if i > 0 {
                w.raw(b",");
            }
            w.point(*p);
        };
        if *ccw {
            ring.iter().enumerate().for_each(|(i, p)| write(i, p));
        } else {
            ring.iter().rev().enumerate().for_each(|(i, p)| write(i, p));
        }
        w.raw(b"]],\"type\":\"Polygon\"},\"id\":\"area\",\"properties\":{\"role\":\"area\"},\"type\":\"Feature\"}");
    }
}

/// A LineString feature named `id`; `properties` writes its object.
fn line_feature(
    w: &mut Writer<'_>,
    id: &str,
    coordinates: impl Iterator<Item = [f64; 2]>,
    properties: impl FnOnce(&mut Writer<'_>),
) {
    w.raw(b"{\"geometry\":{\"coordinates\":[");
    for (i, point) in coordinates.enumerate() {
        if i > 0 {
            w.raw(b",");
        }
        w.point(point);
    }
    w.raw(b"],\"type\":\"LineString\"},\"id\":");
    w.string(id);
    w.raw(b",\"properties\":");
    properties(w);
    w.raw(b",\"type\":\"Feature\"}");
}

/// A plan's path, after a comma: a LineString `id` through the waypoints'
/// `lon_lat`, with its `first_index`, where it continues (`next`) and, in
/// a fleet, its `robot`.
fn path_feature(
    w: &mut Writer<'_>,
    id: &str,
    robot: Option<&str>,
    waypoints: &[Waypoint],
    lon_lat: &[[f64; 2]],
    next: &serde_json::Value,
) {
    w.raw(b",");
    line_feature(w, id, lon_lat.iter().copied(), |w| {
        w.raw(b"{\"first_index\":");
        match waypoints.first() {
            Some(first) => w.integer(first.index),
            None => w.raw(b"null"),
        }
        w.raw(b",\"next\":");
        w.serialize(next);
        if let Some(robot) = robot {
            w.raw(b",\"robot\":");
            w.string(robot);
        }
        w.raw(b",\"role\":\"path\"}");
    });
}

/// A simulated robot's path, as [`run_path_feature`] writes it.
struct RunPath<'a> {
    id: &'a str,
    /// Its id, in a fleet.
    robot: Option<&'a str>,
    /// Its sampled positions in lon/lat.
    path: &'a [[f64; 2]],
    samples: &'a [RobotSample],
    report: &'a serde_json::Value,
    summary: &'a serde_json::Value,
    dropped_out_at: Option<f64>,
}

/// A simulated robot's path, after a comma: a LineString through its
/// sampled positions with their `times`, its `report` and `summary`, and,
/// in a fleet, its `robot` and when it dropped out.
fn run_path_feature(w: &mut Writer<'_>, run: &RunPath<'_>) {
    w.raw(b",");
    line_feature(w, run.id, run.path.iter().copied(), |w| {
        w.raw(b"{");
        if let Some(t) = run.dropped_out_at {
            w.raw(b"\"dropped_out_at\":");
            w.number(t);
            w.raw(b",");
        }
        w.raw(b"\"report\":");
        w.serialize(run.report);
        if let Some(robot) = run.robot {
            w.raw(b",\"robot\":");
            w.string(robot);
        }
        w.raw(b",\"role\":\"robot_path\",\"summary\":");
        w.serialize(run.summary);
        w.raw(b",\"times\":[");
        for (n, s) in run.samples.iter().enumerate() {
            if n > 0 {
                w.raw(b",");
            }
            w.number(s.t);
        }
        w.raw(b"]}");
    });
}

/// A Point feature per waypoint at its `lon_lat`, each after a comma, with
/// its index and heading (REP 103, radians).
/// Each naming its `robot` when one is given (a fleet's).
fn robot_waypoint_features(
    w: &mut Writer<'_>,
    robot: Option<&str>,
    waypoints: &[Waypoint],
    lon_lat: &[[f64; 2]],
    yaws: &[f64],
) {
    for ((p, &point), yaw) in waypoints.iter().zip(lon_lat).zip(yaws) {
        w.raw(b",{\"geometry\":{\"coordinates\":");
        w.point(point);
        w.raw(b",\"type\":\"Point\"},\"properties\":{\"index\":");
        w.integer(p.index);
        if let Some(robot) = robot {
            w.raw(b",\"robot\":");
            w.string(robot);
        }
        w.raw(b",\"role\":\"waypoint\",\"yaw\":");
        w.number(*yaw);
        w.raw(b"},\"type\":\"Feature\"}");
    }
}

/// The contour features of the reference GeoJSON, as a `Value` tree: the
/// closed ring in the order of travel, and the counter-clockwise Polygon.
#[cfg(test)]
pub(crate) fn contour_features_value(
    frame: &crate::geo::LocalFrame,
    contour: &patrol_core::contour::SampledContour,
    diameter: Option<f64>,
) -> Vec<serde_json::Value> {
    use serde_json::json;
    let local: Vec<[f64; 2]> = contour
        .samples()
        .iter()
        .map(|s| [s.point.x, s.point.y])
        .collect();
    let mut ring = frame
        .to_geographic_all(local.iter().copied())
        .collect::<Vec<_>>();
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    let mut features = vec![json!({
        "type": "Feature",
        "id": "contour",
        "geometry": {"type": "LineString", "coordinates": ring},
        "properties": {
            "role": "contour",
            "samples": contour.len(),
            "perimeter": contour.perimeter(),
            "vicinity_diameter": diameter,
        }
    })];
    if ring.len() >= 4 {
        let mut area = ring.clone();
        if twice_signed_area(&local) < 0.0 {
            area.reverse();
        }
        features.push(json!({
            "type": "Feature",
            "id": "area",
            "geometry": {"type": "Polygon", "coordinates": [area]},
            "properties": {"role": "area"}
        }));
    }
    features
}

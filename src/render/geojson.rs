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
//! Coordinates are the plan's local metric frame (metres), not WGS 84.

use patrol_core::Waypoint;
use patrol_core::contour::SampledContour;

use super::writer::{Writer, exact};
use crate::domain::plan::{PlanOutput, PlanSpec};
use crate::domain::simulation::{SimulationOutput, SimulationSpec};
use crate::error::ServiceError;
use crate::render::simulation::run_report;
use crate::wire::plan::NextWire;
use crate::wire::simulation::LapSummaryWire;

/// A plan: the sampled contour as a closed LineString, the path as a
/// LineString (with where to continue), and each waypoint as a Point with
/// its index.
///
/// # Errors
/// [`ServiceError::Internal`] if `next` cannot be made a JSON value.
pub fn plan(spec: &PlanSpec, out: &PlanOutput) -> Result<Vec<u8>, ServiceError> {
    let next = value(&NextWire {
        cursor: out.cursor.clone(),
        ..NextWire::new(out.next, &spec.plan)
    })?;
    let contour = spec.plan.contour();
    let diameter = spec.plan.vicinity().diameter();
    Ok(exact(|w| {
        w.raw(b"{\"features\":[");
        contour_feature(w, contour, diameter);
        w.raw(b",");
        line_feature(w, b"path", out.waypoints.iter().map(|p| [p.x, p.y]), |w| {
            w.raw(b"{\"first_index\":");
            match out.waypoints.first() {
                Some(first) => w.integer(first.index),
                None => w.raw(b"null"),
            }
            w.raw(b",\"next\":");
            w.serialize(&next);
            w.raw(b",\"role\":\"path\"}");
        });
        waypoint_features(w, &out.waypoints);
        w.raw(b"],\"type\":\"FeatureCollection\"}");
    }))
}

/// A simulation: the sampled contour (a closed LineString), the robot's
/// path (a LineString through the sampled positions, with their times and
/// the run's figures), and each waypoint reached (a Point with its index).
///
/// # Errors
/// [`ServiceError::Internal`] if the run's figures cannot be made JSON
/// values.
pub fn simulation(spec: &SimulationSpec, out: &SimulationOutput) -> Result<Vec<u8>, ServiceError> {
    let report = value(&run_report(&out.report, out.output_interval))?;
    let summary = value(&out.summary.as_ref().map(LapSummaryWire::from))?;
    let plan = spec.simulation.plan();
    let contour = plan.contour();
    let diameter = plan.vicinity().diameter();
    Ok(exact(|w| {
        w.raw(b"{\"features\":[");
        contour_feature(w, contour, diameter);
        w.raw(b",");
        line_feature(
            w,
            b"robot_path",
            out.samples.iter().map(|s| [s.x, s.y]),
            |w| {
                w.raw(b"{\"report\":");
                w.serialize(&report);
                w.raw(b",\"role\":\"robot_path\",\"summary\":");
                w.serialize(&summary);
                w.raw(b",\"times\":[");
                for (i, s) in out.samples.iter().enumerate() {
                    if i > 0 {
                        w.raw(b",");
                    }
                    w.number(s.t);
                }
                w.raw(b"]}");
            },
        );
        waypoint_features(w, &out.waypoints);
        w.raw(b"],\"type\":\"FeatureCollection\"}");
    }))
}

/// A small wire value as a JSON object with sorted members.
fn value<T: serde::Serialize>(wire: &T) -> Result<serde_json::Value, ServiceError> {
    serde_json::to_value(wire).map_err(|e| ServiceError::Internal(format!("serialising JSON: {e}")))
}

/// The sampled contour, closed back to its first sample.
fn contour_feature(w: &mut Writer<'_>, contour: &SampledContour, diameter: Option<f64>) {
    let points = contour.samples().iter().map(|s| [s.point.x, s.point.y]);
    let first = contour.samples().first().map(|s| [s.point.x, s.point.y]);
    line_feature(w, b"contour", points.chain(first), |w| {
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
}

/// A LineString feature named `id`; `properties` writes its object.
fn line_feature(
    w: &mut Writer<'_>,
    id: &[u8],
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
    w.raw(b"],\"type\":\"LineString\"},\"id\":\"");
    w.raw(id);
    w.raw(b"\",\"properties\":");
    properties(w);
    w.raw(b",\"type\":\"Feature\"}");
}

/// A Point feature per waypoint, each after a comma.
fn waypoint_features(w: &mut Writer<'_>, waypoints: &[Waypoint]) {
    for p in waypoints {
        w.raw(b",{\"geometry\":{\"coordinates\":");
        w.point([p.x, p.y]);
        w.raw(b",\"type\":\"Point\"},\"properties\":{\"index\":");
        w.integer(p.index);
        w.raw(b",\"role\":\"waypoint\"},\"type\":\"Feature\"}");
    }
}

//! A finite plan as JSON, GeoJSON, CSV or SVG.

use std::fmt::Write as _;

use patrol_core::{Adaptation, PlanState, Waypoint};
use serde_json::json;

use super::svg::{Axis, Plot, Stroke, palette};
use super::{Format, Rendered, csv_number, json};
use crate::domain::plan::{PlanOutput, PlanSpec};
use crate::error::ServiceError;
use crate::wire::StateWire;
use crate::wire::plan::{
    ContainmentWire, NextWire, PlanResponse, SampledContourWire, WaypointWire,
};

/// Above this many waypoints the SVG shows them as dots only, without the
/// line joining them (which would be an unreadable scribble anyway).
const MAX_JOINED_WAYPOINTS: usize = 5_000;

impl From<&Waypoint> for WaypointWire {
    fn from(w: &Waypoint) -> Self {
        Self {
            index: w.index,
            x: w.x,
            y: w.y,
        }
    }
}

impl NextWire {
    /// Where `plan` continues after `s`; the state is left out of keyed
    /// plans, whose state is secret.
    pub fn new(s: PlanState, plan: &patrol_core::Plan) -> Self {
        Self {
            index: s.next_index,
            state: plan.reseed_every().is_none().then_some(StateWire {
                x: s.henon.x,
                y: s.henon.y,
            }),
            cursor: None,
        }
    }
}

/// The JSON response: the core's numbers, unchanged.
pub fn response(spec: &PlanSpec, out: &PlanOutput) -> PlanResponse {
    let contour = spec.plan.contour();
    PlanResponse {
        waypoints: out.waypoints.iter().map(WaypointWire::from).collect(),
        contour: SampledContourWire {
            samples: contour.len() as u64,
            perimeter: contour.perimeter(),
            points: contour
                .samples()
                .iter()
                .map(|s| [s.point.x, s.point.y])
                .collect(),
        },
        containment: ContainmentWire {
            waypoints: out.containment.waypoints,
            max_offset_from_sample: out.containment.max_offset_from_sample,
            max_distance_to_curve: out.containment.max_distance_to_curve,
            mean_distance_to_curve: out.containment.mean_distance_to_curve,
        },
        next: NextWire {
            cursor: out.cursor.clone(),
            ..NextWire::new(out.next, &spec.plan)
        },
    }
}

/// Renders a computed plan.
///
/// # Errors
/// [`ServiceError::Internal`] for a format plans do not offer.
pub fn render(format: Format, spec: &PlanSpec, out: &PlanOutput) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => super::plan_json::write(spec, out),
        Format::GeoJson => json(&geojson(spec, out))?,
        Format::Csv => csv(&out.waypoints).into_bytes(),
        Format::Svg => svg(spec, out).into_bytes(),
        Format::Ndjson => {
            return Err(ServiceError::Internal(
                "plans are not offered as NDJSON; streams are".into(),
            ));
        }
    };
    Ok(Rendered { format, body })
}

/// A FeatureCollection: the sampled contour as a closed LineString, the path
/// as a LineString, and each waypoint as a Point with its index.
/// Coordinates are the plan's local metric frame (metres), not WGS 84.
pub fn geojson(spec: &PlanSpec, out: &PlanOutput) -> serde_json::Value {
    let contour = spec.plan.contour();
    let mut ring: Vec<[f64; 2]> = contour
        .samples()
        .iter()
        .map(|s| [s.point.x, s.point.y])
        .collect();
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    let mut features = vec![
        json!({
            "type": "Feature",
            "id": "contour",
            "geometry": {"type": "LineString", "coordinates": ring},
            "properties": {
                "role": "contour",
                "samples": contour.len(),
                "perimeter": contour.perimeter(),
                "vicinity_diameter": spec.plan.vicinity().diameter(),
            }
        }),
        json!({
            "type": "Feature",
            "id": "path",
            "geometry": {
                "type": "LineString",
                "coordinates": out.waypoints.iter().map(|w| [w.x, w.y]).collect::<Vec<_>>(),
            },
            "properties": {
                "role": "path",
                "first_index": out.waypoints.first().map(|w| w.index),
                "next": NextWire { cursor: out.cursor.clone(), ..NextWire::new(out.next, &spec.plan) },
            }
        }),
    ];
    features.extend(out.waypoints.iter().map(|w| {
        json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [w.x, w.y]},
            "properties": {"role": "waypoint", "index": w.index}
        })
    }));
    json!({"type": "FeatureCollection", "features": features})
}

/// `index,x,y`, one row per waypoint.
pub fn csv(waypoints: &[Waypoint]) -> String {
    let mut s = String::with_capacity(16 + waypoints.len() * 44);
    s.push_str("index,x,y\n");
    for w in waypoints {
        let _ = writeln!(s, "{},{},{}", w.index, csv_number(w.x), csv_number(w.y));
    }
    s
}

/// The plan on a map: contour, vicinity band, contour samples, waypoints.
pub fn svg(spec: &PlanSpec, out: &PlanOutput) -> String {
    let contour = spec.plan.contour();
    let curve: Vec<[f64; 2]> = spec.curve.polyline().iter().map(|p| [p.x, p.y]).collect();
    let samples: Vec<[f64; 2]> = contour
        .samples()
        .iter()
        .map(|s| [s.point.x, s.point.y])
        .collect();
    let waypoints: Vec<[f64; 2]> = out.waypoints.iter().map(|w| [w.x, w.y]).collect();
    let margin = spec.plan.vicinity().diameter().unwrap_or(0.0) / 2.0;
    let xs = curve
        .iter()
        .chain(&waypoints)
        .flat_map(|p| [p[0] - margin, p[0] + margin]);
    let ys = curve
        .iter()
        .chain(&waypoints)
        .flat_map(|p| [p[1] - margin, p[1] + margin]);
    let mut plot = Plot::new(
        format!(
            "Patrol plan: {} waypoints from index {}",
            out.waypoints.len(),
            out.waypoints.first().map_or(0, |w| w.index)
        ),
        Axis::fit("x (m)", xs),
        Axis::fit("y (m)", ys),
    )
    .equal_aspect();
    let vicinity = spec.plan.vicinity();
    let adaptation = match vicinity.adaptation() {
        Adaptation::None => "none".to_owned(),
        Adaptation::Fit { diameter } => format!("fit, d = {diameter} m"),
        Adaptation::Paper { diameter } => format!("paper eq. (10), d = {diameter} m"),
    };
    plot.note(format!(
        "{} samples per lap, perimeter {:.3} m; adaptation {adaptation}; max offset from sample {:.4} m",
        contour.len(),
        contour.perimeter(),
        out.containment.max_offset_from_sample
    ));
    if let Some(d) = vicinity.diameter() {
        plot.band(
            curve.clone(),
            true,
            d,
            palette::SKY,
            Some(&format!("vicinity (d = {d} m)")),
        );
    }
    plot.line(
        curve,
        true,
        Stroke::solid(palette::INK, 1.2),
        Some("contour C"),
    );
    plot.scatter(samples, palette::INK, 3.0, Some("contour samples"));
    if waypoints.len() <= MAX_JOINED_WAYPOINTS {
        plot.line(
            waypoints.clone(),
            false,
            Stroke {
                opacity: 0.45,
                ..Stroke::solid(palette::ORANGE, 0.8)
            },
            Some("path"),
        );
    }
    plot.scatter(waypoints, palette::RED, 2.0, Some("waypoints"));
    plot.render()
}

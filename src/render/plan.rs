//! A finite plan as JSON, GeoJSON, CSV or SVG.

use std::fmt::Write as _;

use patrol_core::contour::{Contour, SampledContour};
use patrol_core::{Adaptation, PlanState, Waypoint};

use super::export::{Route, headings};
use super::svg::{Axis, Plot, Stroke, palette};
use super::writer::exact;
use super::{Format, Rendered};
use crate::domain::plan::{PlanOutput, PlanSpec};
use crate::error::ServiceError;
use crate::geo::LocalFrame;
use crate::wire::StateWire;
use crate::wire::plan::{
    ContainmentWire, NextWire, PlanResponse, ProjectionWire, SampledContourWire, WaypointWire,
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
            lon: None,
            lat: None,
            yaw: None,
        }
    }
}

/// Where a plan's frame lies on the Earth and how true its lengths are
/// there. The scale error grows with the distance from the origin, so it is
/// measured where the curve is farthest: at the samples, a polygon's
/// vertices, and a circle's point farthest from the origin (a spline keeps
/// within a few centimetres of its samples' hull at the spacings used, and
/// the error changes by parts in 10⁹ over such distances).
pub fn projection(
    frame: Option<&LocalFrame>,
    curve: &Contour,
    contour: &SampledContour,
) -> Option<ProjectionWire> {
    let frame = frame?;
    let extremes: Vec<[f64; 2]> = match curve {
        Contour::Polygon(p) => p.vertices().iter().map(|v| [v.x, v.y]).collect(),
        Contour::Circle(c) => {
            let centre = c.center();
            let distance = centre.x.hypot(centre.y);
            let (ux, uy) = if distance > 0.0 {
                (centre.x / distance, centre.y / distance)
            } else {
                (1.0, 0.0)
            };
            vec![[centre.x + c.radius() * ux, centre.y + c.radius() * uy]]
        }
        Contour::Spline(_) => Vec::new(),
    };
    let points = extremes
        .into_iter()
        .chain(contour.samples().iter().map(|s| [s.point.x, s.point.y]));
    let max_scale_error = points.map(|p| frame.scale_error(p)).fold(0.0, f64::max);
    Some(ProjectionWire {
        origin: frame.origin(),
        max_scale_error,
        max_length_error: contour.perimeter() * max_scale_error,
    })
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
        waypoints: waypoint_wires(spec, out),
        contour: contour_wire(contour),
        containment: containment_wire(out),
        next: NextWire {
            cursor: out.cursor.clone(),
            ..NextWire::new(out.next, &spec.plan)
        },
        projection: projection(spec.frame.as_ref(), &spec.curve, contour),
    }
}

/// The waypoints of a computed plan as the wire has them: with `lon`,
/// `lat` on the Earth and `yaw` when the spec asks for headings.
pub fn waypoint_wires(spec: &PlanSpec, out: &PlanOutput) -> Vec<WaypointWire> {
    let yaws = spec.headings.then(|| yaws(out));
    out.waypoints
        .iter()
        .zip(lon_lats(spec.frame.as_ref(), &out.waypoints))
        .enumerate()
        .map(|(i, (w, lon_lat))| WaypointWire {
            lon: lon_lat.map(|p| p[0]),
            lat: lon_lat.map(|p| p[1]),
            yaw: yaws.as_ref().map(|y| y[i]),
            ..WaypointWire::from(w)
        })
        .collect()
}

/// The sampled contour as the wire has it.
pub fn contour_wire(contour: &SampledContour) -> SampledContourWire {
    SampledContourWire {
        samples: contour.len() as u64,
        perimeter: contour.perimeter(),
        points: contour
            .samples()
            .iter()
            .map(|s| [s.point.x, s.point.y])
            .collect(),
    }
}

/// A computed plan's containment figures as the wire has them.
pub fn containment_wire(out: &PlanOutput) -> ContainmentWire {
    ContainmentWire {
        waypoints: out.containment.waypoints,
        max_offset_from_sample: out.containment.max_offset_from_sample,
        max_distance_to_curve: out.containment.max_distance_to_curve,
        mean_distance_to_curve: out.containment.mean_distance_to_curve,
    }
}

/// Renders a computed plan.
///
/// # Errors
/// [`ServiceError::Internal`] for a format plans do not offer.
pub fn render(format: Format, spec: &PlanSpec, out: &PlanOutput) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => super::plan_json::write(spec, out),
        Format::GeoJson => super::geojson::plan(spec, out)?,
        Format::Csv => csv(&out.waypoints),
        Format::Svg => svg(spec, out).into_bytes(),
        Format::Nav2(message, syntax) => {
            super::nav2::render(&route(spec, out, &yaws(out)), &spec.export, message, syntax)?
        }
        Format::Vda5050Order => super::vda5050::order(&route(spec, out, &yaws(out)), &spec.export)?,
        Format::QgcPlan => super::qgc::plan(&route(spec, out, &yaws(out)), &spec.export)?,
        Format::Mcap => super::mcap::plan(&route(spec, out, &yaws(out)), &spec.export)?,
        Format::Ndjson | Format::Vda5050OrderUpdates => {
            return Err(ServiceError::Internal(
                "plans are not offered as NDJSON; streams are".into(),
            ));
        }
    };
    Ok(Rendered { format, body })
}

/// The heading of each waypoint of a computed plan (REP 103).
pub fn yaws(out: &PlanOutput) -> Vec<f64> {
    headings(&out.waypoints, out.following.as_ref())
}

/// Each waypoint's `[lon, lat]` when `frame` places the plan on the Earth,
/// `None` for each otherwise, in the waypoints' order: projected a few at a
/// time as they are taken ([`LocalFrame::to_geographic_all`]).
pub(crate) fn lon_lats<'a>(
    frame: Option<&'a LocalFrame>,
    waypoints: &'a [Waypoint],
) -> impl Iterator<Item = Option<[f64; 2]>> + 'a {
    let mut projected = frame.map(|f| f.to_geographic_all(waypoints.iter().map(|w| [w.x, w.y])));
    waypoints
        .iter()
        .map(move |_| projected.as_mut().and_then(Iterator::next))
}

/// A computed plan as a route to export.
pub fn route<'a>(spec: &'a PlanSpec, out: &'a PlanOutput, yaws: &'a [f64]) -> Route<'a> {
    Route {
        waypoints: &out.waypoints,
        yaws,
        contour: spec.plan.contour(),
        vicinity_diameter: spec.plan.vicinity().diameter(),
        frame: spec.frame.as_ref(),
    }
}

/// `index,x,y`, one row per waypoint; numbers in the shortest text that
/// reads back to the same `f64` (Rust's `Display`).
pub fn csv(waypoints: &[Waypoint]) -> Vec<u8> {
    exact(|s| {
        s.raw(b"index,x,y\n");
        for w in waypoints {
            let _ = writeln!(s, "{},{},{}", w.index, w.x, w.y);
        }
    })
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

#[cfg(test)]
mod tests {
    use patrol_core::analysis::Containment;
    use patrol_core::{HenonState, PlanState, Waypoint};
    use proptest::prelude::*;
    use serde_json::json;

    use super::*;
    use crate::domain::Limits;
    use crate::domain::plan::Finiteness;
    use crate::wire::plan::PlanRequest;

    /// The GeoJSON built as a `Value` tree, the plainest statement of its
    /// shape: the reference for the bytes written directly.
    fn geojson_value(spec: &PlanSpec, out: &PlanOutput) -> serde_json::Value {
        let frame = spec.frame.as_ref().unwrap();
        let contour = spec.plan.contour();
        let mut features = crate::render::geojson::contour_features_value(
            frame,
            contour,
            spec.plan.vicinity().diameter(),
        );
        features.push(json!({
            "type": "Feature",
            "id": "path",
            "geometry": {
                "type": "LineString",
                "coordinates": out.waypoints.iter().map(|w| frame.to_geographic([w.x, w.y])).collect::<Vec<_>>(),
            },
            "properties": {
                "role": "path",
                "first_index": out.waypoints.first().map(|w| w.index),
                "next": NextWire { cursor: out.cursor.clone(), ..NextWire::new(out.next, &spec.plan) },
            }
        }));
        let yaws = yaws(out);
        features.extend(out.waypoints.iter().zip(&yaws).map(|(w, yaw)| {
            json!({
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": frame.to_geographic([w.x, w.y])},
                "properties": {"role": "waypoint", "index": w.index, "yaw": yaw}
            })
        }));
        json!({"type": "FeatureCollection", "features": features})
    }

    fn spec(json: &str) -> PlanSpec {
        let request: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&request, &Limits::default(), Finiteness::Finite).unwrap()
    }

    fn body(format: Format, spec: &PlanSpec, out: &PlanOutput) -> Vec<u8> {
        render(format, spec, out).unwrap().body
    }

    #[test]
    fn geojson_is_the_value_trees_bytes_for_every_contour_kind_with_and_without_a_cursor() {
        let requests = [
            r#"{"contour":{"type":"circle","center":[0,0],"radius":5},"samples":40,"vicinity":{"diameter":1.6,"adaptation":"fit"},"origin":[7.5,46.9],"count":1000}"#,
            r#"{"contour":{"type":"circle","center":[-3.5,1e-9],"radius":1e-3,"theta0":2},"samples":7,"vicinity":{"diameter":1e-4,"orientation":"tangent"},"origin":[7.5,46.9],"count":1}"#,
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":4,"origin":[7.5,46.9],"count":3}"#,
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0]]},"samples":2,"vicinity":{"diameter":0.5},"origin":[7.5,46.9],"count":9}"#,
            r#"{"contour":{"type":"spline","points":[[0,0],[10,0],[12,8],[1e3,1e3],[-4,7]]},"spacing":50,"vicinity":{"diameter":0.6,"adaptation":"paper"},"chaos":{"a":1.4,"b":0.3,"seed":{"x":-0.7,"y":0.2}},"origin":[7.5,46.9],"count":257}"#,
            r#"{"contour":{"type":"circle","radius":2},"samples":12,"chaos":{"a":1.2,"b":0.3,"seed":{"x":0.1,"y":0.1}},"start_index":1000,"origin":[7.5,46.9],"count":50}"#,
            // Keyed: `next` has no state.
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"vicinity":{"diameter":1.6},"chaos":{"seed":{"secret":"000102030405060708090a0b0c0d0e0f"}},"origin":[7.5,46.9],"count":100}"#,
        ];
        for json in requests {
            let spec = spec(json);
            let mut out = spec.compute().unwrap();
            let want = serde_json::to_vec(&geojson_value(&spec, &out)).unwrap();
            assert_eq!(body(Format::GeoJson, &spec, &out), want, "{json}");
            out.cursor = Some("AQAAAAEAAAAAAAAAAK0ps1h925aA-_".into());
            let want = serde_json::to_vec(&geojson_value(&spec, &out)).unwrap();
            let got = body(Format::GeoJson, &spec, &out);
            assert_eq!(got, want, "{json}");
            assert_eq!(got.capacity(), got.len(), "{json}");
        }
    }

    fn any_number() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>().prop_map(f64::from_bits),
            Just(0.0),
            Just(-0.0),
            Just(1e-7),
            Just(1e21),
            Just(f64::MIN_POSITIVE / 3.0),
            Just(f64::NAN),
            Just(f64::NEG_INFINITY),
        ]
    }

    proptest! {
        /// Any numbers, any cursor text and no waypoint at all come out as
        /// the `Value` tree wrote them; the CSV's numbers read back to the
        /// same bits.
        #[test]
        fn geojson_and_csv_hold_for_arbitrary_values(
            waypoints in prop::collection::vec((any::<u64>(), any_number(), any_number()), 0..20),
            next in (any::<u64>(), any_number(), any_number()),
            cursor in prop::option::of(any::<String>()),
        ) {
            let spec = spec(r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":4,"origin":[-70.6,-33.4],"count":1}"#);
            let out = PlanOutput {
                waypoints: waypoints.into_iter().map(|(index, x, y)| Waypoint { index, x, y }).collect(),
                containment: Containment {
                    waypoints: 0,
                    max_offset_from_sample: 0.0,
                    max_distance_to_curve: 0.0,
                    mean_distance_to_curve: 0.0,
                },
                next: PlanState { next_index: next.0, henon: HenonState::new(next.1, next.2) },
                following: None,
                cursor,
            };
            let want = serde_json::to_vec(&geojson_value(&spec, &out)).unwrap();
            prop_assert_eq!(body(Format::GeoJson, &spec, &out), want);

            let csv = String::from_utf8(body(Format::Csv, &spec, &out)).unwrap();
            let mut rows = csv.lines();
            prop_assert_eq!(rows.next(), Some("index,x,y"));
            for (row, w) in rows.zip(&out.waypoints) {
                let cells: Vec<&str> = row.split(',').collect();
                prop_assert_eq!(cells[0].parse::<u64>().unwrap(), w.index);
                for (cell, v) in cells[1..].iter().zip([w.x, w.y]) {
                    let read: f64 = cell.parse().unwrap();
                    prop_assert!(read.to_bits() == v.to_bits() || (read.is_nan() && v.is_nan()), "{} for {}", cell, v);
                }
            }
            prop_assert_eq!(csv.lines().count(), out.waypoints.len() + 1);
        }
    }
}

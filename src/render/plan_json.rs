//! The JSON of a finite plan, written directly.
//!
//! A 1,000-waypoint plan is some 62 kB of JSON, almost all of it numbers:
//! writing it through serde's map machinery (escaping every key, one small
//! copy per token) cost more than computing the plan. This writer emits the
//! same bytes as `serde_json::to_vec` of the [`PlanResponse`] wire type, with
//! the number formatting serde_json itself uses (shortest round-trip `f64`,
//! plain integers), into a buffer reserved up front for the longest the
//! plan can print, so that it never grows (the pages a shorter plan leaves
//! untouched are never resident). A test holds the two equal
//! for every contour kind and for arbitrary numbers, so the wire type stays
//! the one description of the shape (and of the OpenAPI schema).
//!
//! [`PlanResponse`]: crate::wire::plan::PlanResponse

use super::writer::{Record, Writer};
use crate::domain::plan::{PlanOutput, PlanSpec};
use crate::geo::LocalFrame;
use patrol_core::Waypoint;

/// Bytes reserved per waypoint: the longest `{"index":…,"x":…,"y":…},`, a
/// 16-digit index (indices stay below 2^53) and two 24-character numbers;
/// typically some 62.
const WAYPOINT_BYTES: usize = 85;

/// The longest waypoint object [`waypoint_object`] writes, with the comma
/// before it in a plan: a 20-digit index, five 24-character numbers and the
/// members' names and punctuation (182 bytes).
const WAYPOINT_RECORD_BYTES: usize = 192;

/// Bytes reserved per waypoint for each of `lon`, `lat` and `yaw`: the
/// member's name and a 24-character number.
const WAYPOINT_EXTRA_BYTES: usize = 32;

/// Bytes reserved per contour sample: the longest `[…,…],`.
const SAMPLE_BYTES: usize = 52;

/// Bytes reserved besides waypoints, samples and the cursor: the
/// containment figures and `next`.
const FIXED_BYTES: usize = 1024;

/// `serde_json::to_vec(&render::plan::response(spec, out))`, faster.
pub fn write(spec: &PlanSpec, out: &PlanOutput) -> Vec<u8> {
    let contour = spec.plan.contour();
    // A cursor's character escapes to at most six bytes, `\u001f`.
    let extras = 2 * usize::from(spec.frame.is_some()) + usize::from(spec.headings);
    let mut bytes = Vec::with_capacity(
        FIXED_BYTES
            + out.waypoints.len() * (WAYPOINT_BYTES + extras * WAYPOINT_EXTRA_BYTES)
            + contour.len() * SAMPLE_BYTES
            + out.cursor.as_ref().map_or(0, |c| 6 * c.len() + 2),
    );
    let mut w = Writer::new(&mut bytes);
    let frame = spec.frame.as_ref();
    let yaws = spec.headings.then(|| super::plan::yaws(out));
    w.raw(b"{\"waypoints\":[");
    let lon_lats = super::plan::lon_lats(frame, &out.waypoints);
    for (i, (waypoint, lon_lat)) in out.waypoints.iter().zip(lon_lats).enumerate() {
        w.record(|r| {
            if i > 0 {
                r.raw(b",");
            }
            waypoint_object(r, waypoint, lon_lat, yaws.as_ref().map(|y| y[i]));
        });
    }
    w.raw(b"],\"contour\":{\"samples\":");
    w.integer(contour.len() as u64);
    w.raw(b",\"perimeter\":");
    w.number(contour.perimeter());
    w.raw(b",\"points\":[");
    for (i, sample) in contour.samples().iter().enumerate() {
        w.record::<SAMPLE_BYTES>(|r| {
            if i > 0 {
                r.raw(b",");
            }
            r.raw(b"[");
            r.number(sample.point.x);
            r.raw(b",");
            r.number(sample.point.y);
            r.raw(b"]");
        });
    }
    let c = &out.containment;
    w.raw(b"]},\"containment\":{\"waypoints\":");
    w.integer(c.waypoints);
    w.raw(b",\"max_offset_from_sample\":");
    w.number(c.max_offset_from_sample);
    w.raw(b",\"max_distance_to_curve\":");
    w.number(c.max_distance_to_curve);
    w.raw(b",\"mean_distance_to_curve\":");
    w.number(c.mean_distance_to_curve);
    w.raw(b"},\"next\":{\"index\":");
    w.integer(out.next.next_index);
    // A keyed plan's state is secret (`NextWire::new`).
    if spec.plan.reseed_every().is_none() {
        w.raw(b",\"state\":{\"x\":");
        w.number(out.next.henon.x);
        w.raw(b",\"y\":");
        w.number(out.next.henon.y);
        w.raw(b"}");
    }
    if let Some(cursor) = &out.cursor {
        w.raw(b",\"cursor\":");
        w.string(cursor);
    }
    w.raw(b"}");
    if let Some(p) = super::plan::projection(frame, &spec.curve, contour) {
        w.raw(b",\"projection\":{\"origin\":");
        w.point(p.origin);
        w.raw(b",\"max_scale_error\":");
        w.number(p.max_scale_error);
        w.raw(b",\"max_length_error\":");
        w.number(p.max_length_error);
        w.raw(b"}");
    }
    w.raw(b"}");
    bytes
}

/// One waypoint's object, `{"index":…,"x":…,"y":…}` with `lon`, `lat` and
/// `yaw` when given, into a record: the bytes serde_json writes for its
/// [`WaypointWire`].
///
/// [`WaypointWire`]: crate::wire::plan::WaypointWire
#[inline(always)]
fn waypoint_object(
    r: &mut Record<'_, WAYPOINT_RECORD_BYTES>,
    waypoint: &Waypoint,
    lon_lat: Option<[f64; 2]>,
    yaw: Option<f64>,
) {
    r.raw(b"{\"index\":");
    r.integer(waypoint.index);
    r.raw(b",\"x\":");
    r.number(waypoint.x);
    r.raw(b",\"y\":");
    r.number(waypoint.y);
    if let Some([lon, lat]) = lon_lat {
        r.raw(b",\"lon\":");
        r.number(lon);
        r.raw(b",\"lat\":");
        r.number(lat);
    }
    if let Some(yaw) = yaw {
        r.raw(b",\"yaw\":");
        r.number(yaw);
    }
    r.raw(b"}");
}

/// Each of `waypoints` as a line of the NDJSON stream, its object
/// ([`waypoint_object`]) and a newline: with its longitude and latitude when
/// `frame` places the plan on the Earth, and its heading from `yaws` when
/// given.
pub(crate) fn push_waypoint_lines(
    out: &mut Vec<u8>,
    waypoints: &[Waypoint],
    frame: Option<&LocalFrame>,
    yaws: Option<&[f64]>,
) {
    let mut w = Writer::new(out);
    let lon_lats = super::plan::lon_lats(frame, waypoints);
    for (i, (waypoint, lon_lat)) in waypoints.iter().zip(lon_lats).enumerate() {
        w.record::<WAYPOINT_RECORD_BYTES>(|r| {
            waypoint_object(r, waypoint, lon_lat, yaws.map(|y| y[i]));
            r.raw(b"\n");
        });
    }
}

#[cfg(test)]
mod tests {
    use patrol_core::analysis::Containment;
    use patrol_core::{HenonState, PlanState, Waypoint};
    use proptest::prelude::*;

    use super::*;
    use crate::domain::Limits;
    use crate::domain::plan::Finiteness;
    use crate::render::plan::response;
    use crate::wire::plan::PlanRequest;

    fn spec(json: &str) -> PlanSpec {
        let request: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&request, &Limits::default(), Finiteness::Finite).unwrap()
    }

    fn serde_bytes(spec: &PlanSpec, out: &PlanOutput) -> Vec<u8> {
        serde_json::to_vec(&response(spec, out)).unwrap()
    }

    #[test]
    fn the_longest_waypoint_fits_its_record() {
        let longest = -2.2250738585072014e-308;
        let waypoint = Waypoint {
            index: u64::MAX,
            x: longest,
            y: longest,
        };
        // With the newline of a stream's line (or a plan's comma).
        let mut line = Vec::new();
        Writer::new(&mut line).record::<WAYPOINT_RECORD_BYTES>(|r| {
            waypoint_object(r, &waypoint, Some([longest; 2]), Some(longest));
            r.raw(b"\n");
        });
        assert_eq!(line.len(), 182);
        assert!(line.len() <= WAYPOINT_RECORD_BYTES);
    }

    #[test]
    fn equals_serde_for_every_contour_kind_with_and_without_a_cursor() {
        let requests = [
            r#"{"contour":{"type":"circle","center":[0,0],"radius":5},"samples":40,"vicinity":{"diameter":1.6,"adaptation":"fit"},"count":1000}"#,
            r#"{"contour":{"type":"circle","center":[-3.5,1e-9],"radius":1e-3,"theta0":2},"samples":7,"vicinity":{"diameter":1e-4,"orientation":"tangent"},"count":3}"#,
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":4,"vicinity":{"diameter":1},"count":3}"#,
            r#"{"contour":{"type":"spline","points":[[0,0],[10,0],[12,8],[1e3,1e3],[-4,7]]},"spacing":50,"vicinity":{"diameter":0.6,"adaptation":"paper"},"chaos":{"a":1.4,"b":0.3,"seed":{"x":-0.7,"y":0.2}},"count":257}"#,
            r#"{"contour":{"type":"circle","radius":2},"samples":12,"chaos":{"a":1.2,"b":0.3,"seed":{"x":0.1,"y":0.1}},"start_index":1000,"count":50}"#,
            // Placed on the Earth, with headings.
            r#"{"contour":{"type":"polygon","crs":"wgs84","vertices":[[2.2945,48.8584],[2.2960,48.8576],[2.2950,48.8566],[2.2932,48.8574]]},"samples":30,"vicinity":{"diameter":4},"headings":true,"count":90}"#,
            r#"{"contour":{"type":"geojson","geojson":{"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[-0.1,51.5],[-0.09,51.5],[-0.09,51.51],[-0.1,51.5]]}}},"spacing":25,"vicinity":{"diameter":6},"count":40}"#,
            r#"{"contour":{"type":"circle","radius":40},"origin":[-122.4,37.8],"samples":64,"vicinity":{"diameter":3},"headings":false,"count":70}"#,
        ];
        for json in requests {
            let spec = spec(json);
            let mut out = spec.compute().unwrap();
            assert_eq!(write(&spec, &out), serde_bytes(&spec, &out), "{json}");
            out.cursor = Some("AQAAAAEAAAAAAAAAAK0ps1h925aA-_".into());
            assert_eq!(write(&spec, &out), serde_bytes(&spec, &out), "{json}");
        }
    }

    fn any_number() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>().prop_map(f64::from_bits),
            Just(0.0),
            Just(-0.0),
            Just(1e-7),
            Just(1e21),
            Just(5.0),
            Just(f64::MIN_POSITIVE / 3.0),
            Just(f64::NAN),
            Just(f64::NEG_INFINITY),
        ]
    }

    proptest! {
        /// Any numbers and any cursor text (escapes, control characters,
        /// non-ASCII) come out as serde_json writes them.
        #[test]
        fn equals_serde_for_arbitrary_values(
            waypoints in prop::collection::vec((any::<u64>(), any_number(), any_number()), 0..20),
            figures in (any::<u64>(), any_number(), any_number(), any_number()),
            next in (any::<u64>(), any_number(), any_number()),
            cursor in prop::option::of(any::<String>()),
        ) {
            let spec = spec(r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":4,"count":1}"#);
            let out = PlanOutput {
                waypoints: waypoints.into_iter().map(|(index, x, y)| Waypoint { index, x, y }).collect(),
                containment: Containment {
                    waypoints: figures.0,
                    max_offset_from_sample: figures.1,
                    max_distance_to_curve: figures.2,
                    mean_distance_to_curve: figures.3,
                },
                next: PlanState { next_index: next.0, henon: HenonState::new(next.1, next.2) },
                following: None,
                cursor,
            };
            prop_assert_eq!(write(&spec, &out), serde_bytes(&spec, &out));
        }
    }
}

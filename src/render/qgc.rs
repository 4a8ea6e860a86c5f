//! QGroundControl mission plans (`.plan`) for a ground rover.
//!
//! The file is the JSON QGroundControl saves (its
//! `docs/en/qgc-dev-guide/file_formats/plan.md`, and what
//! `src/MissionManager` loads): `fileType` `Plan`, `version` 1, a `mission`
//! (version 2), a `geoFence` (version 2) and `rallyPoints` (version 2, the
//! version every QGroundControl release loads; there are none). Members are
//! sorted by name, as QGroundControl writes them.
//!
//! The mission is for `vehicleType` 10 (MAV_TYPE_GROUND_ROVER) and
//! `firmwareType` 0 (MAV_AUTOPILOT_GENERIC: nothing in it is particular to
//! PX4 or ArduPilot). Each waypoint is one `SimpleItem`, MAV_CMD_NAV_WAYPOINT
//! (16) in MAV_FRAME_GLOBAL_RELATIVE_ALT (3), with `params` hold time 0,
//! acceptance radius d/2 (0, the vehicle's default, without a vicinity),
//! pass radius 0, yaw `null` (NaN: the vehicle's choice), latitude,
//! longitude and altitude 0; `doJumpId` counts 1, 2, … as QGroundControl
//! numbers items after the home position. `plannedHomePosition` is the
//! first waypoint (the frame's origin for a plan without one): the rover
//! starts where the patrol does. `cruiseSpeed` and `hoverSpeed` are
//! QGroundControl's own defaults (15 and 5 m/s); they only time the
//! mission on its map and are not sent to the vehicle.
//!
//! The geofence is one inclusion polygon: the vicinity's outer edge, the
//! sampled contour offset outward (module `fence` below). Its vertices are
//! `[lat, lon]` pairs, clockwise on a north-up map, which is what
//! QGroundControl's `isClockwise` tests (Σ (lon₂ − lon₁)(lat₂ + lat₁) > 0)
//! and makes of any polygon it loads.

use super::export::{ExportOptions, Route};
use super::writer::exact;
use crate::error::ServiceError;

/// What a plan without an origin cannot be exported as, in its 406.
const FORMAT: &str = "QGroundControl .plan";

/// MAV_TYPE_GROUND_ROVER.
const VEHICLE_TYPE: u64 = 10;
/// MAV_AUTOPILOT_GENERIC.
const FIRMWARE_TYPE: u64 = 0;
/// MAV_CMD_NAV_WAYPOINT.
const NAV_WAYPOINT: u64 = 16;
/// MAV_FRAME_GLOBAL_RELATIVE_ALT.
const GLOBAL_RELATIVE_ALT: u64 = 3;

/// How far the geofence keeps beyond the farthest a waypoint may be from
/// the contour, metres. It covers what moves a point between this plan's
/// local frame and a vehicle's check of its fence: an edge straight in
/// latitude and longitude bows away from the same edge straight in metres
/// (up to about 1 cm on a 100 m edge at 89° of latitude, see
/// [`MAX_FENCE_EDGE`]), and MAVLink rounds every coordinate to 10⁻⁷° (up to
/// 0.6 cm).
pub const FENCE_MARGIN: f64 = 0.05;

/// The longest geofence edge, metres: longer edges are divided, so that
/// an edge straight in latitude and longitude keeps within a centimetre of
/// the same edge straight in metres.
pub const MAX_FENCE_EDGE: f64 = 100.0;

/// A plan as a QGroundControl `.plan` for a rover.
///
/// # Errors
/// [`ServiceError::NeedsOrigin`] for a plan without a frame.
pub fn plan(route: &Route<'_>, _options: &ExportOptions) -> Result<Vec<u8>, ServiceError> {
    let Some(frame) = route.frame else {
        return Err(ServiceError::NeedsOrigin { format: FORMAT });
    };
    // Converted once: `exact` writes the body twice.
    let waypoints: Vec<[f64; 2]> = frame
        .to_geographic_all(route.waypoints.iter().map(|w| [w.x, w.y]))
        .collect();
    // Counter-clockwise in metres east and north, so clockwise reversed.
    let polygon: Vec<[f64; 2]> = fence::in_local(route)
        .iter()
        .rev()
        .map(|&p| frame.to_geographic(p))
        .collect();
    let [home_lon, home_lat] = waypoints.first().copied().unwrap_or_else(|| frame.origin());
    let acceptance = route.vicinity_diameter.map_or(0.0, |d| d / 2.0);
    Ok(exact(|w| {
        w.raw(b"{\"fileType\":\"Plan\",\"geoFence\":{\"circles\":[],\"polygons\":[");
        w.raw(b"{\"inclusion\":true,\"polygon\":[");
        for (i, &[lon, lat]) in polygon.iter().enumerate() {
            if i > 0 {
                w.raw(b",");
            }
            w.point([lat, lon]);
        }
        w.raw(b"],\"version\":1}],\"version\":2},\"groundStation\":\"patrol\",");
        w.raw(b"\"mission\":{\"cruiseSpeed\":15,\"firmwareType\":");
        w.integer(FIRMWARE_TYPE);
        w.raw(b",\"hoverSpeed\":5,\"items\":[");
        for (i, &[lon, lat]) in waypoints.iter().enumerate() {
            if i > 0 {
                w.raw(b",");
            }
            w.raw(b"{\"autoContinue\":true,\"command\":");
            w.integer(NAV_WAYPOINT);
            w.raw(b",\"doJumpId\":");
            w.integer(i as u64 + 1);
            w.raw(b",\"frame\":");
            w.integer(GLOBAL_RELATIVE_ALT);
            w.raw(b",\"params\":[0,");
            w.number(acceptance);
            w.raw(b",0,null,");
            w.number(lat);
            w.raw(b",");
            w.number(lon);
            w.raw(b",0],\"type\":\"SimpleItem\"}");
        }
        w.raw(b"],\"plannedHomePosition\":[");
        w.number(home_lat);
        w.raw(b",");
        w.number(home_lon);
        w.raw(b",0],\"vehicleType\":");
        w.integer(VEHICLE_TYPE);
        w.raw(b",\"version\":2},\"rallyPoints\":{\"points\":[],\"version\":2},\"version\":1}");
    }))
}

mod fence {
    //! The geofence of a plan: the outer edge of its vicinity, as a simple
    //! polygon in the local frame that holds every waypoint.
    //!
    //! The sampled contour C[0..p) is the polygon offset. It is first made
    //! counter-clockwise by the sign of its area, so that "outward", the
    //! right-hand normal of each edge, is away from the inside whichever way
    //! the contour was given. Each edge moves outward by the clearance r;
    //! consecutive edges join at
    //!
    //! - a convex vertex (a left turn): where the two moved edges meet (the
    //!   miter), unless that is more than [`MITER_LIMIT`]·r from the vertex,
    //!   in which case the miter is cut square at [`MITER_LIMIT`]·r along the
    //!   bisector (a 180° turn, the end of a two-sample contour, gets a
    //!   square cap);
    //! - a concave vertex (a right turn): where the moved edges cross, when
    //!   both edges are long enough to reach it; otherwise through the
    //!   vertex itself (moved edge's end, vertex, next moved edge's start).
    //!
    //! As chains, that closed polyline is the contour plus, for every edge,
    //! the rectangle the edge sweeps moving out by r, plus, at every convex
    //! vertex, the wedge between the two moved edges; so its winding number
    //! is at least one on all of them, and they cover every point within r
    //! of the contour (the disc about a vertex lies in the rectangles of
    //! its edges and its wedge). Where the contour is concave on a scale
    //! under r, the polyline crosses itself; its outer boundary, traced
    //! keeping the outside on the right and turning right at every
    //! crossing, is the fence: simple, holding everything the polyline
    //! encloses. Should tracing fail (coincident edges the trace cannot
    //! order), the polyline's convex hull is the fence: coarser, and as
    //! sure to hold every waypoint.

    use super::{FENCE_MARGIN, MAX_FENCE_EDGE};
    use crate::render::export::Route;

    /// How far a cut miter reaches from its vertex, in units of the
    /// clearance r: 2, so a sharp corner's fence is at most about 2.2·r
    /// from it (√(1 + 2²)·r for a 180° turn). Above 1, or the cut would
    /// enter the disc about the vertex.
    pub(super) const MITER_LIMIT: f64 = 2.0;

    type Point = [f64; 2];

    /// The fence of `route`, counter-clockwise in the local frame
    /// (metres): the contour offset by the clearance, the farthest a
    /// waypoint lies from its contour sample or d/2 whichever is larger
    /// (with the paper's adaptation waypoints may leave d/2; with none the
    /// clearance is the Hénon orbit's reach), plus [`FENCE_MARGIN`]; no
    /// edge longer than [`MAX_FENCE_EDGE`].
    pub(super) fn in_local(route: &Route<'_>) -> Vec<Point> {
        let reach = route
            .waypoints
            .iter()
            .map(|w| {
                let c = route.contour.sample_for_index(w.index).point;
                (w.x - c.x).hypot(w.y - c.y)
            })
            .fold(0.0, f64::max);
        let half = route.vicinity_diameter.map_or(0.0, |d| d / 2.0);
        let samples: Vec<Point> = route
            .contour
            .samples()
            .iter()
            .map(|s| [s.point.x, s.point.y])
            .collect();
        divided(
            outer_edge(&samples, half.max(reach) + FENCE_MARGIN),
            MAX_FENCE_EDGE,
        )
    }

    /// The outer edge of everything within `clearance` (metres, > 0) of
    /// the closed polygon `points`, counter-clockwise, without repeated
    /// vertices.
    pub(super) fn outer_edge(points: &[Point], clearance: f64) -> Vec<Point> {
        let ring = ring(points);
        if ring.len() < 2 {
            return octagon(ring.first().copied().unwrap_or([0.0, 0.0]), clearance);
        }
        let raw = raw_offset(&ring, clearance);
        let area = signed_area(&ring);
        let fence = trace_outer(&raw)
            .filter(|f| f.len() >= 3 && signed_area(f) >= area && is_simple(f))
            .unwrap_or_else(|| convex_hull(&raw));
        without_repeats(fence, 1e-9)
    }

    /// The finite points of `points`, without consecutive repeats,
    /// counter-clockwise.
    fn ring(points: &[Point]) -> Vec<Point> {
        let finite: Vec<Point> = points
            .iter()
            .copied()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .collect();
        let extent = finite.iter().flatten().fold(0.0_f64, |m, c| m.max(c.abs()));
        let mut ring = without_repeats(finite, extent * 1e-12);
        if signed_area(&ring) < 0.0 {
            ring.reverse();
        }
        ring
    }

    /// `points` without a point within `tolerance` of the one before it
    /// (the last compared with the first too).
    fn without_repeats(points: Vec<Point>, tolerance: f64) -> Vec<Point> {
        let mut out: Vec<Point> = Vec::with_capacity(points.len());
        for p in points {
            if out.last().is_none_or(|&q| distance(p, q) > tolerance) {
                out.push(p);
            }
        }
        while out.len() > 1 && distance(out[0], out[out.len() - 1]) <= tolerance {
            out.pop();
        }
        out
    }

    /// The closed polyline of the moved edges and their joins (module
    /// doc), around a counter-clockwise ring of at least two points.
    fn raw_offset(ring: &[Point], r: f64) -> Vec<Point> {
        let n = ring.len();
        let edges: Vec<(Point, f64)> = (0..n)
            .map(|i| {
                let d = sub(ring[(i + 1) % n], ring[i]);
                let length = d[0].hypot(d[1]);
                ([d[0] / length, d[1] / length], length)
            })
            .collect();
        let mut out = Vec::with_capacity(2 * n);
        for (i, &p) in ring.iter().enumerate() {
            let (t0, length0) = edges[(i + n - 1) % n];
            let (t1, length1) = edges[i];
            let (n0, n1) = (outward(t0), outward(t1));
            let turn = cross(t0, t1);
            let cos = dot(t0, t1);
            if turn < 0.0 {
                // Concave: the moved edges cross r·tan(θ/2) before the
                // vertex on each, if both are that long.
                let trim = r * -turn / (1.0 + cos);
                if 1.0 + cos > 1e-9 && trim <= length0.min(length1) {
                    out.push(miter(p, n0, n1, r));
                } else {
                    out.push(add(p, scale(n0, r)));
                    out.push(p);
                    out.push(add(p, scale(n1, r)));
                }
            } else if (1.0 + cos) / 2.0 >= 1.0 / (MITER_LIMIT * MITER_LIMIT) {
                // Convex, the miter r / cos(θ/2) within the limit.
                out.push(miter(p, n0, n1, r));
            } else {
                // Convex and sharp: cut square at MITER_LIMIT·r along the
                // bisector m, on each moved edge.
                let sum = add(n0, n1);
                let norm = sum[0].hypot(sum[1]);
                let m = if norm > 1e-9 {
                    scale(sum, 1.0 / norm)
                } else {
                    t0
                };
                let s0 = r * (MITER_LIMIT - dot(n0, m)) / dot(t0, m);
                let s1 = r * (MITER_LIMIT - dot(n1, m)) / -dot(t1, m);
                out.push(add(add(p, scale(n0, r)), scale(t0, s0)));
                out.push(sub(add(p, scale(n1, r)), scale(t1, s1)));
            }
        }
        out
    }

    /// Where the edges moved out by `r` along `n0` and `n1` meet.
    fn miter(p: Point, n0: Point, n1: Point, r: f64) -> Point {
        add(p, scale(add(n0, n1), r / (1.0 + dot(n0, n1))))
    }

    /// Where segment `k` (from its start, at parameter `t` of it) meets
    /// segment `other` (at parameter `u` of that).
    #[derive(Debug, Clone, Copy)]
    struct Crossing {
        t: f64,
        other: usize,
        u: f64,
    }

    /// The outer boundary of the closed polyline `raw`, counter-clockwise,
    /// or `None` if it cannot be traced.
    fn trace_outer(raw: &[Point]) -> Option<Vec<Point>> {
        let m = raw.len();
        if m < 3 {
            return None;
        }
        let crossings = crossings(raw)?;
        let direction = |k: usize| sub(raw[(k + 1) % m], raw[k]);
        // The lowest of the leftmost vertices is on the convex hull, so on
        // the outer boundary, which turns left there.
        let start = (0..m).min_by(|&a, &b| raw[a].partial_cmp(&raw[b]).expect("finite points"))?;
        if cross(direction((start + m - 1) % m), direction(start)) <= 0.0 {
            return None;
        }
        let total: usize = crossings.iter().map(Vec::len).sum();
        let mut out = vec![raw[start]];
        let (mut k, mut t) = (start, f64::NEG_INFINITY);
        for _ in 0..m + total + 8 {
            let d = direction(k);
            // The first crossing ahead that turns right; from a vertex,
            // one at the vertex itself counts.
            let next = crossings[k]
                .iter()
                .find(|c| c.t > t && cross(d, direction(c.other)) < 0.0);
            match next {
                Some(c) => {
                    out.push(add(raw[k], scale(d, c.t)));
                    (k, t) = (c.other, c.u);
                }
                None => {
                    (k, t) = ((k + 1) % m, f64::NEG_INFINITY);
                    if k == start {
                        return Some(out);
                    }
                    out.push(raw[k]);
                }
            }
        }
        None
    }

    /// Every crossing of two segments of the closed polyline `points` that
    /// do not follow each other, listed for each segment in order along
    /// it; `None` if finding them would cost too much. Segments are binned
    /// in a grid of about one cell per segment, so that only segments
    /// sharing a cell are compared.
    fn crossings(points: &[Point]) -> Option<Vec<Vec<Crossing>>> {
        let m = points.len();
        let segment = |k: usize| (points[k], points[(k + 1) % m]);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        let side = ((m as f64).sqrt().ceil() as usize).clamp(1, 1024);
        let cells_along = |i: usize| if hi[i] > lo[i] { side } else { 1 };
        let (gx, gy) = (cells_along(0), cells_along(1));
        let cell_of = |value: f64, i: usize, count: usize| -> usize {
            let width = (hi[i] - lo[i]) / count as f64;
            if width > 0.0 {
                // Saturates below 0; clamped above.
                (((value - lo[i]) / width) as usize).min(count - 1)
            } else {
                0
            }
        };
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); gx * gy];
        let mut budget = 64 * m + 1_000_000;
        for k in 0..m {
            let (a, b) = segment(k);
            let (x0, x1) = (
                cell_of(a[0].min(b[0]), 0, gx),
                cell_of(a[0].max(b[0]), 0, gx),
            );
            let (y0, y1) = (
                cell_of(a[1].min(b[1]), 1, gy),
                cell_of(a[1].max(b[1]), 1, gy),
            );
            let count = (x1 - x0 + 1) * (y1 - y0 + 1);
            budget = budget.checked_sub(count)?;
            for y in y0..=y1 {
                for x in x0..=x1 {
                    cells[y * gx + x].push(k as u32);
                }
            }
        }
        let mut tests_left = 256 * m + 10_000_000;
        let mut found: Vec<(u32, u32, f64, f64)> = Vec::new();
        for cell in &cells {
            for (i, &k) in cell.iter().enumerate() {
                for &l in &cell[i + 1..] {
                    tests_left = tests_left.checked_sub(1)?;
                    // Cells list segments in increasing order: k < l.
                    let (ku, lu) = (k as usize, l as usize);
                    if lu == ku + 1 || (ku == 0 && lu == m - 1) {
                        continue;
                    }
                    let (a, b) = segment(ku);
                    let (c, d) = segment(lu);
                    if let Some((t, u)) = intersection(a, b, c, d) {
                        found.push((k, l, t, u));
                    }
                }
            }
        }
        found.sort_unstable_by_key(|&(k, l, _, _)| (k, l));
        found.dedup_by_key(|&mut (k, l, _, _)| (k, l));
        let mut along: Vec<Vec<Crossing>> = vec![Vec::new(); m];
        for (k, l, t, u) in found {
            let (k, l) = (k as usize, l as usize);
            along[k].push(Crossing { t, other: l, u });
            along[l].push(Crossing {
                t: u,
                other: k,
                u: t,
            });
        }
        for list in &mut along {
            list.sort_unstable_by(|a, b| a.t.total_cmp(&b.t));
        }
        Some(along)
    }

    /// Where segments [a, b) and [c, d) cross, as parameters along each; a
    /// segment's start counts, its end belongs to the next. Parallel
    /// segments do not cross.
    fn intersection(a: Point, b: Point, c: Point, d: Point) -> Option<(f64, f64)> {
        let (ab, cd, ac) = (sub(b, a), sub(d, c), sub(c, a));
        let denominator = cross(ab, cd);
        if denominator == 0.0 {
            return None;
        }
        let t = cross(ac, cd) / denominator;
        let u = cross(ac, ab) / denominator;
        ((0.0..1.0).contains(&t) && (0.0..1.0).contains(&u)).then_some((t, u))
    }

    /// Whether no two edges of the closed polygon `points` that do not
    /// follow each other meet (the check QGroundControl's
    /// `validatePolygon` makes), answered "no" when it would cost too much.
    fn is_simple(points: &[Point]) -> bool {
        crossings(points).is_some_and(|c| c.iter().all(Vec::is_empty))
    }

    /// The convex hull of `points`, counter-clockwise (Andrew's monotone
    /// chain).
    fn convex_hull(points: &[Point]) -> Vec<Point> {
        let mut sorted = points.to_vec();
        sorted.sort_unstable_by(|a, b| a.partial_cmp(b).expect("finite points"));
        sorted.dedup();
        if sorted.len() < 3 {
            return sorted;
        }
        let mut hull: Vec<Point> = Vec::with_capacity(sorted.len() + 1);
        for pass in [
            &sorted[..],
            &sorted.iter().rev().copied().collect::<Vec<_>>()[..],
        ] {
            let floor = hull.len();
            for &p in pass {
                while hull.len() >= floor + 2
                    && cross(
                        sub(hull[hull.len() - 1], hull[hull.len() - 2]),
                        sub(p, hull[hull.len() - 2]),
                    ) <= 0.0
                {
                    hull.pop();
                }
                hull.push(p);
            }
            hull.pop();
        }
        hull
    }

    /// Eight points about `centre`, counter-clockwise, their edges tangent
    /// to the circle of radius `r`.
    fn octagon(centre: Point, r: f64) -> Vec<Point> {
        let reach = r / (std::f64::consts::PI / 8.0).cos();
        (0..8)
            .map(|i| {
                let (s, c) = (f64::from(i) * std::f64::consts::FRAC_PI_4).sin_cos();
                [centre[0] + reach * c, centre[1] + reach * s]
            })
            .collect()
    }

    /// `polygon` with every edge longer than `longest` divided evenly.
    fn divided(polygon: Vec<Point>, longest: f64) -> Vec<Point> {
        let n = polygon.len();
        let mut out = Vec::with_capacity(n);
        for (i, &a) in polygon.iter().enumerate() {
            out.push(a);
            let b = polygon[(i + 1) % n];
            let pieces = (distance(a, b) / longest).ceil();
            if pieces > 1.0 && pieces.is_finite() {
                for j in 1..pieces as usize {
                    out.push(add(a, scale(sub(b, a), j as f64 / pieces)));
                }
            }
        }
        out
    }

    /// The signed area, positive counter-clockwise.
    pub(super) fn signed_area(points: &[Point]) -> f64 {
        let n = points.len();
        (0..n)
            .map(|i| cross(points[i], points[(i + 1) % n]))
            .sum::<f64>()
            / 2.0
    }

    fn outward(t: Point) -> Point {
        [t[1], -t[0]]
    }

    fn add(a: Point, b: Point) -> Point {
        [a[0] + b[0], a[1] + b[1]]
    }

    fn sub(a: Point, b: Point) -> Point {
        [a[0] - b[0], a[1] - b[1]]
    }

    fn scale(a: Point, s: f64) -> Point {
        [a[0] * s, a[1] * s]
    }

    fn dot(a: Point, b: Point) -> f64 {
        a[0] * b[0] + a[1] * b[1]
    }

    fn cross(a: Point, b: Point) -> f64 {
        a[0] * b[1] - a[1] * b[0]
    }

    fn distance(a: Point, b: Point) -> f64 {
        (a[0] - b[0]).hypot(a[1] - b[1])
    }
}

#[cfg(test)]
mod tests {
    use serde_json::{Value, json};

    use super::fence::{MITER_LIMIT, in_local, outer_edge, signed_area};
    use super::*;
    use crate::domain::Limits;
    use crate::domain::plan::{Finiteness, PlanOutput, PlanSpec};
    use crate::geo::LocalFrame;
    use crate::render::plan::{route, yaws};
    use crate::wire::plan::PlanRequest;

    /// A comb: a narrow slot (1 m, closed by a fence 1.3 m out) and a wide
    /// notch (4 m, left open), counter-clockwise.
    const COMB: &str =
        "[[0,0],[12,0],[12,10],[9,10],[9,2],[8,2],[8,10],[5,10],[5,4],[1,4],[1,10],[0,10]]";

    /// Plans of every kind of contour and vicinity: a circle; the comb
    /// both ways round; the paper's adaptation, whose waypoints leave
    /// d/2; no vicinity at all; a two-vertex contour; a kilometre square
    /// sampled at its corners.
    fn requests() -> Vec<String> {
        let comb_cw = {
            let mut vertices: Vec<[f64; 2]> = serde_json::from_str(COMB).unwrap();
            vertices.reverse();
            serde_json::to_string(&vertices).unwrap()
        };
        vec![
            r#"{"contour":{"type":"circle","center":[0,0],"radius":5},"samples":40,"vicinity":{"diameter":1.6},"count":1000}"#.into(),
            format!(r#"{{"contour":{{"type":"polygon","vertices":{COMB}}},"spacing":0.25,"vicinity":{{"diameter":2.5}},"count":3000}}"#),
            format!(r#"{{"contour":{{"type":"polygon","vertices":{comb_cw}}},"spacing":0.25,"vicinity":{{"diameter":2.5,"orientation":"tangent"}},"count":3000}}"#),
            r#"{"contour":{"type":"spline","points":[[0,0],[10,0],[12,8],[1e3,1e3],[-4,7]]},"spacing":50,"vicinity":{"diameter":0.6,"adaptation":"paper"},"count":257}"#.into(),
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":4,"count":30}"#.into(),
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0]]},"samples":2,"vicinity":{"diameter":0.5},"count":9}"#.into(),
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[1000,0],[1000,1000],[0,1000]]},"samples":4,"vicinity":{"diameter":2},"count":40}"#.into(),
        ]
    }

    /// Where each plan is put on the Earth: Zürich, Sydney, and near the
    /// pole where straight edges in latitude and longitude bow most.
    const ORIGINS: [[f64; 2]; 3] = [[8.545_594, 47.397_742], [151.2093, -33.8688], [-70.0, 88.0]];

    fn spec(json: &str) -> PlanSpec {
        let request: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&request, &Limits::default(), Finiteness::Finite).unwrap()
    }

    fn computed(json: &str) -> (PlanSpec, PlanOutput, Vec<f64>) {
        let spec = spec(json);
        let out = spec.compute().unwrap();
        let yaws = yaws(&out);
        (spec, out, yaws)
    }

    fn body(route: &Route<'_>) -> Value {
        let bytes = plan(route, &ExportOptions::default()).unwrap();
        assert_eq!(bytes.capacity(), bytes.len());
        serde_json::from_slice(&bytes).unwrap()
    }

    fn pairs(value: &Value) -> Vec<[f64; 2]> {
        value
            .as_array()
            .unwrap()
            .iter()
            .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
            .collect()
    }

    /// Whether `p` is inside `polygon` by the even-odd rule (crossings of
    /// a ray towards +x), the test autopilots make in latitude and
    /// longitude.
    fn inside(polygon: &[[f64; 2]], p: [f64; 2]) -> bool {
        let n = polygon.len();
        let mut odd = false;
        for i in 0..n {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if p[0] < x {
                    odd = !odd;
                }
            }
        }
        odd
    }

    /// QGroundControl's `isClockwise`: Σ (lon₂ − lon₁)(lat₂ + lat₁) > 0,
    /// over `[lat, lon]` pairs.
    fn qgc_clockwise(polygon: &[[f64; 2]]) -> bool {
        let n = polygon.len();
        let sum: f64 = (0..n)
            .map(|i| {
                let ([lat1, lon1], [lat2, lon2]) = (polygon[i], polygon[(i + 1) % n]);
                (lon2 - lon1) * (lat2 + lat1)
            })
            .sum();
        sum > 0.0
    }

    /// No two edges that do not follow each other meet, every pair tried.
    fn assert_simple(polygon: &[[f64; 2]]) {
        let n = polygon.len();
        let orientation = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
            ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).signum()
        };
        for i in 0..n {
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                let (a, b) = (polygon[i], polygon[(i + 1) % n]);
                let (c, d) = (polygon[j], polygon[(j + 1) % n]);
                let meet = orientation(a, b, c) != orientation(a, b, d)
                    && orientation(c, d, a) != orientation(c, d, b);
                assert!(!meet, "edges {i} and {j} of {n} meet");
            }
        }
    }

    /// The distance from `p` to the closed polygon `ring`'s edges.
    fn distance_to_ring(ring: &[[f64; 2]], p: [f64; 2]) -> f64 {
        let n = ring.len();
        (0..n)
            .map(|i| {
                let (a, b) = (ring[i], ring[(i + 1) % n]);
                let ab = [b[0] - a[0], b[1] - a[1]];
                let ap = [p[0] - a[0], p[1] - a[1]];
                let length = ab[0] * ab[0] + ab[1] * ab[1];
                let t = if length > 0.0 {
                    ((ap[0] * ab[0] + ap[1] * ab[1]) / length).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (ap[0] - t * ab[0]).hypot(ap[1] - t * ab[1])
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_plan_is_one_waypoint_item_per_waypoint_for_a_rover() {
        let (spec, out, yaws) = computed(&requests()[0]);
        let frame = LocalFrame::new(ORIGINS[0]);
        let mut route = route(&spec, &out, &yaws);
        route.frame = Some(&frame);
        let plan = body(&route);
        let keys: Vec<&String> = plan.as_object().unwrap().keys().collect();
        assert_eq!(
            keys,
            [
                "fileType",
                "geoFence",
                "groundStation",
                "mission",
                "rallyPoints",
                "version"
            ]
        );
        assert_eq!(plan["fileType"], "Plan");
        assert_eq!(plan["version"], 1);
        assert_eq!(plan["rallyPoints"], json!({"points": [], "version": 2}));
        let mission = &plan["mission"];
        assert_eq!(mission["version"], 2);
        assert_eq!(mission["vehicleType"], 10);
        assert_eq!(mission["firmwareType"], 0);
        let items = mission["items"].as_array().unwrap();
        assert_eq!(items.len(), out.waypoints.len());
        for (i, (item, w)) in items.iter().zip(&out.waypoints).enumerate() {
            let [lon, lat] = frame.to_geographic([w.x, w.y]);
            assert_eq!(
                item,
                &json!({
                    "autoContinue": true,
                    "command": 16,
                    "doJumpId": i + 1,
                    "frame": 3,
                    "params": [0, 0.8, 0, null, lat, lon, 0],
                    "type": "SimpleItem",
                })
            );
            assert_eq!(item["params"][4].as_f64().unwrap().to_bits(), lat.to_bits());
            assert_eq!(item["params"][5].as_f64().unwrap().to_bits(), lon.to_bits());
        }
        assert_eq!(
            mission["plannedHomePosition"],
            items[0]["params"].as_array().unwrap()[4..]
                .iter()
                .cloned()
                .collect::<Value>()
        );
        let fence = &plan["geoFence"];
        assert_eq!(fence["version"], 2);
        assert_eq!(fence["circles"], json!([]));
        let polygons = fence["polygons"].as_array().unwrap();
        assert_eq!(polygons.len(), 1);
        assert_eq!(polygons[0]["inclusion"], true);
        assert_eq!(polygons[0]["version"], 1);
    }

    #[test]
    fn the_fence_is_clockwise_simple_and_holds_every_waypoint_wherever_the_plan_is() {
        for json in requests() {
            let (spec, out, yaws) = computed(&json);
            for origin in ORIGINS {
                let frame = LocalFrame::new(origin);
                let mut route = route(&spec, &out, &yaws);
                route.frame = Some(&frame);
                let plan = body(&route);
                let polygon = pairs(&plan["geoFence"]["polygons"][0]["polygon"]);
                assert!(polygon.len() >= 3, "{json}");
                assert!(qgc_clockwise(&polygon), "{json} at {origin:?}");
                assert_simple(&polygon);
                for item in plan["mission"]["items"].as_array().unwrap() {
                    let (lat, lon) = (
                        item["params"][4].as_f64().unwrap(),
                        item["params"][5].as_f64().unwrap(),
                    );
                    assert!(
                        inside(&polygon, [lat, lon]),
                        "{json} at {origin:?}: [{lat}, {lon}] outside"
                    );
                }
            }
        }
    }

    #[test]
    fn the_fence_is_the_vicinitys_outer_edge_not_a_hull_of_it() {
        for json in requests() {
            let (spec, out, yaws) = computed(&json);
            let route = route(&spec, &out, &yaws);
            let ring: Vec<[f64; 2]> = spec
                .plan
                .contour()
                .samples()
                .iter()
                .map(|s| [s.point.x, s.point.y])
                .collect();
            let fence = in_local(&route);
            assert!(signed_area(&fence) > 0.0, "{json}");
            let reach = out
                .waypoints
                .iter()
                .map(|w| {
                    let c = spec.plan.contour().sample_for_index(w.index).point;
                    (w.x - c.x).hypot(w.y - c.y)
                })
                .fold(0.0, f64::max);
            let clearance =
                route.vicinity_diameter.map_or(0.0, |d| d / 2.0).max(reach) + FENCE_MARGIN;
            let farthest = clearance * (1.0 + MITER_LIMIT * MITER_LIMIT).sqrt();
            for (i, &p) in fence.iter().enumerate() {
                let d = distance_to_ring(&ring, p);
                assert!(
                    d >= clearance * (1.0 - 1e-9) && d <= farthest * (1.0 + 1e-9),
                    "{json}: vertex {i} {p:?} at {d} for {clearance}"
                );
                let q = fence[(i + 1) % fence.len()];
                assert!(
                    (p[0] - q[0]).hypot(p[1] - q[1]) <= MAX_FENCE_EDGE * (1.0 + 1e-12),
                    "{json}"
                );
            }
        }
    }

    #[test]
    fn the_fence_holds_the_whole_band_of_a_finely_sampled_comb() {
        let vertices: Vec<[f64; 2]> = serde_json::from_str(COMB).unwrap();
        let mut ring = Vec::new();
        for (i, &a) in vertices.iter().enumerate() {
            let b = vertices[(i + 1) % vertices.len()];
            let steps = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.1).round() as usize;
            for j in 0..steps {
                let t = j as f64 / steps as f64;
                ring.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        for r in [0.3, 1.3, 4.0] {
            for order in [false, true] {
                let mut points = ring.clone();
                if order {
                    points.reverse();
                }
                let fence = outer_edge(&points, r);
                assert!(signed_area(&fence) > 0.0);
                assert_simple(&fence);
                for &c in &points {
                    for k in 0..16 {
                        let (s, co) = (f64::from(k) * std::f64::consts::PI / 8.0).sin_cos();
                        let p = [c[0] + r * (1.0 - 1e-9) * co, c[1] + r * (1.0 - 1e-9) * s];
                        assert!(inside(&fence, p), "r {r}: {p:?} outside");
                    }
                }
                for &p in &fence {
                    let d = distance_to_ring(&points, p);
                    assert!(
                        d >= r * (1.0 - 1e-9) && d <= r * 2.24,
                        "r {r}: {p:?} at {d}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_segment_gets_square_caps_and_a_point_an_octagon() {
        let fence = outer_edge(&[[0.0, 0.0], [4.0, 0.0]], 0.5);
        assert_eq!(fence.len(), 4);
        for p in [[5.0, 0.5], [-1.0, 0.5], [-1.0, -0.5], [5.0, -0.5]] {
            assert!(
                fence
                    .iter()
                    .any(|q| (q[0] - p[0]).abs() < 1e-12 && (q[1] - p[1]).abs() < 1e-12),
                "{p:?} in {fence:?}"
            );
        }
        let octagon = outer_edge(&[[1.0, 2.0], [1.0, 2.0]], 1.0);
        assert_eq!(octagon.len(), 8);
        assert!(signed_area(&octagon) > 0.0);
        assert!(inside(&octagon, [1.99, 2.0]) && !inside(&octagon, [2.1, 2.0]));
    }

    #[test]
    fn without_a_frame_a_plan_needs_an_origin() {
        let (spec, out, yaws) = computed(&requests()[0]);
        let route = route(&spec, &out, &yaws);
        assert!(matches!(
            plan(&route, &ExportOptions::default()),
            Err(ServiceError::NeedsOrigin { format: FORMAT })
        ));
    }
}

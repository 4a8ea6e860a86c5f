//! Polylines in pixels: the SVG path of a polyline, its segments, and the
//! part of a segment near a box (Liang–Barsky clipping).

use std::fmt::Write as _;

pub(super) fn path(
    points: &[[f64; 2]],
    closed: bool,
    px: &impl Fn(f64) -> f64,
    py: &impl Fn(f64) -> f64,
) -> String {
    let mut d = String::with_capacity(points.len() * 14);
    for (i, p) in points.iter().enumerate() {
        let _ = write!(
            d,
            "{}{:.2} {:.2}",
            if i == 0 { 'M' } else { 'L' },
            px(p[0]),
            py(p[1])
        );
    }
    if closed && !points.is_empty() {
        d.push('Z');
    }
    d
}

/// Feeds the pixel segments of a polyline to `segment`, skipping points that
/// are not finite.
pub(super) fn polyline(
    points: &[[f64; 2]],
    closed: bool,
    radius: f64,
    pixel: &impl Fn(&[f64; 2]) -> [f64; 2],
    segment: &mut impl FnMut([f64; 2], [f64; 2], f64),
) {
    let finite: Vec<[f64; 2]> = points
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(pixel)
        .collect();
    for pair in finite.windows(2) {
        segment(pair[0], pair[1], radius);
    }
    if let [single] = finite.as_slice() {
        segment(*single, *single, radius);
    }
    if closed && finite.len() > 2 {
        segment(finite[finite.len() - 1], finite[0], radius);
    }
}

/// The part of segment a–b within `radius` of the box
/// `(left, top, right, bottom)` (Liang–Barsky), if any.
pub(super) fn clip_segment(
    a: [f64; 2],
    b: [f64; 2],
    (left, top, right, bottom): (f64, f64, f64, f64),
    radius: f64,
) -> Option<([f64; 2], [f64; 2])> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a[0] - (left - radius)),
        (dx, (right + radius) - a[0]),
        (-dy, a[1] - (top - radius)),
        (dy, (bottom + radius) - a[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1 && t0.is_finite() && t1.is_finite()).then(|| {
        (
            [a[0] + t0 * dx, a[1] + t0 * dy],
            [a[0] + t1 * dx, a[1] + t1 * dy],
        )
    })
}

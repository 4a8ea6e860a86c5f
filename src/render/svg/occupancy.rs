//! Which parts of the frame the marks cover, for
//! [`LegendPlacement::Clear`](super::LegendPlacement::Clear): a grid of
//! cells with a summed-area table, searched for the clearest spot for the
//! legend.

use super::Plot;
use super::frame::{Frame, LEFT};
use super::marks::{Anchor, Mark};
use super::path::{clip_segment, polyline};

/// Side of an [`Occupancy`] cell, pixels.
const CELL: f64 = 4.0;
/// Clearance beyond which a free legend spot counts as no better, pixels.
const CLEARANCE: f64 = 48.0;

/// Which cells of the frame some mark covers: lines along their whole
/// length (not only at their vertices), reference lines across the frame,
/// points and text boxes with their size.
pub(super) struct Occupancy {
    columns: usize,
    rows: usize,
    top: f64,
    /// Summed-area table, `(rows + 1) × (columns + 1)`: entry (r, c) counts
    /// the covered cells above row r and left of column c.
    summed: Vec<u32>,
}

impl Occupancy {
    pub(super) fn of(plot: &Plot, f: &Frame) -> Self {
        let columns = (f.width / CELL).ceil().max(1.0) as usize;
        let rows = (f.height / CELL).ceil().max(1.0) as usize;
        let mut covered = vec![false; columns * rows];
        let mut disc = |x: f64, y: f64, radius: f64| {
            let cell = |v: f64, n: usize| (v / CELL).floor().clamp(0.0, n as f64 - 1.0) as usize;
            let (x, y) = (x - LEFT, y - f.top);
            if x + radius < 0.0 || y + radius < 0.0 {
                return;
            }
            if x - radius > f.width || y - radius > f.height {
                return;
            }
            for r in cell(y - radius, rows)..=cell(y + radius, rows) {
                for c in cell(x - radius, columns)..=cell(x + radius, columns) {
                    covered[r * columns + c] = true;
                }
            }
        };
        let bounds = (LEFT, f.top, LEFT + f.width, f.top + f.height);
        let mut segment = |a: [f64; 2], b: [f64; 2], radius: f64| {
            let Some((a, b)) = clip_segment(a, b, bounds, radius) else {
                return;
            };
            let length = (b[0] - a[0]).hypot(b[1] - a[1]);
            let steps = (length / (0.5 * CELL)).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let t = k as f64 / steps as f64;
                disc(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), radius);
            }
        };
        let pixel = |p: &[f64; 2]| [f.px(p[0]), f.py(p[1])];
        for mark in &plot.marks {
            match mark {
                Mark::Line {
                    points,
                    closed,
                    stroke,
                } => polyline(points, *closed, 0.5 * stroke.width, &pixel, &mut segment),
                Mark::Band {
                    points,
                    closed,
                    width,
                    ..
                } => polyline(points, *closed, 0.5 * width * f.sx, &pixel, &mut segment),
                Mark::Scatter { points, size, .. } => {
                    for p in points
                        .iter()
                        .filter(|p| p[0].is_finite() && p[1].is_finite())
                    {
                        let [x, y] = pixel(p);
                        segment([x, y], [x, y], 0.5 * size);
                    }
                }
                Mark::Markers { points, radius, .. } => {
                    for p in points
                        .iter()
                        .filter(|p| p[0].is_finite() && p[1].is_finite())
                    {
                        let [x, y] = pixel(p);
                        segment([x, y], [x, y], *radius);
                    }
                }
                Mark::HLine { y, stroke } => {
                    let y = f.py(*y);
                    segment([LEFT, y], [LEFT + f.width, y], 0.5 * stroke.width);
                }
                Mark::VLine { x, stroke } => {
                    let x = f.px(*x);
                    segment([x, f.top], [x, f.top + f.height], 0.5 * stroke.width);
                }
                Mark::Text {
                    at,
                    text,
                    offset,
                    anchor,
                } => {
                    // 12-pixel text: about 6.6 pixels a character, the
                    // baseline 3 pixels above its bottom.
                    let width = 6.6 * text.chars().count() as f64;
                    let [x, y] = pixel(at);
                    let x = x + offset[0]
                        - match anchor {
                            Anchor::Start => 0.0,
                            Anchor::Middle => 0.5 * width,
                            Anchor::End => width,
                        };
                    let y = y + offset[1] - 4.0;
                    segment([x, y], [x + width, y], 7.0);
                }
            }
        }
        let mut summed = vec![0u32; (rows + 1) * (columns + 1)];
        for r in 0..rows {
            for c in 0..columns {
                summed[(r + 1) * (columns + 1) + c + 1] = u32::from(covered[r * columns + c])
                    + summed[r * (columns + 1) + c + 1]
                    + summed[(r + 1) * (columns + 1) + c]
                    - summed[r * (columns + 1) + c];
            }
        }
        Self {
            columns,
            rows,
            top: f.top,
            summed,
        }
    }

    /// Covered cells that a `w` × `h` box at pixel (x, y), grown by
    /// `margin` on every side, touches.
    fn hits(&self, x: f64, y: f64, w: f64, h: f64, margin: f64) -> u32 {
        let span = |lo: f64, hi: f64, n: usize| {
            let first = (lo / CELL).floor().clamp(0.0, n as f64) as usize;
            let last = (hi / CELL).ceil().clamp(0.0, n as f64) as usize;
            (first, last.max(first))
        };
        let (c0, c1) = span(x - LEFT - margin, x - LEFT + w + margin, self.columns);
        let (r0, r1) = span(y - self.top - margin, y - self.top + h + margin, self.rows);
        let at = |r: usize, c: usize| self.summed[r * (self.columns + 1) + c];
        at(r1, c1) + at(r0, c0) - at(r0, c1) - at(r1, c0)
    }

    /// The spot inside the frame for a `w` × `h` box that no mark touches,
    /// the farthest from every mark up to [`CLEARANCE`], the highest and
    /// then the rightmost among equals; `None` if every spot is touched.
    pub(super) fn clearest(&self, f: &Frame, w: f64, h: f64) -> Option<(f64, f64)> {
        let (x_min, x_max) = (LEFT + 8.0, LEFT + f.width - w - 8.0);
        let (y_min, y_max) = (f.top + 8.0, f.top + f.height - h - 8.0);
        if x_max < x_min || y_max < y_min {
            return None;
        }
        let steps = |lo: f64, hi: f64| ((hi - lo) / CELL).floor() as usize;
        let mut best: Option<(f64, (f64, f64))> = None;
        for j in 0..=steps(y_min, y_max) {
            let y = y_min + CELL * j as f64;
            // Right to left, so the rightmost spot wins a tie.
            for i in (0..=steps(x_min, x_max)).rev() {
                let x = x_min + CELL * i as f64;
                if self.hits(x, y, w, h, 0.0) > 0 {
                    continue;
                }
                let mut clearance = 0.0;
                while clearance < CLEARANCE && self.hits(x, y, w, h, clearance + CELL) == 0 {
                    clearance += CELL;
                }
                if best.is_none_or(|(c, _)| clearance > c) {
                    best = Some((clearance, (x, y)));
                }
            }
        }
        best.map(|(_, spot)| spot)
    }
}

//! Small planar-geometry helpers shared by contours and analyses.

use nalgebra::Point2;

use crate::contour::{Circle, Contour};

/// Distance from `q` to the segment `[a, b]` (a point when `a == b`).
pub fn distance_to_segment(q: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return (q - a).norm();
    }
    let t = ((q - a).dot(&ab) / len2).clamp(0.0, 1.0);
    (q - (a + ab * t)).norm()
}

/// Distance from `q` to the closed polyline through `vertices` (the last
/// vertex joined to the first).
pub fn distance_to_closed_polyline(q: Point2<f64>, vertices: &[Point2<f64>]) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|k| distance_to_segment(q, vertices[k], vertices[(k + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Nearest-distance queries against a contour's curve, answered from a
/// uniform grid of its polyline's segments (exactly, for circles).
#[derive(Debug, Clone)]
pub enum CurveIndex {
    /// A circle: `| |q − c| − R |`.
    Circle(Circle),
    /// A closed polyline bucketed into a grid.
    Grid(SegmentGrid),
}

impl CurveIndex {
    /// Indexes `contour`'s curve.
    pub fn new(contour: &Contour) -> Self {
        match contour {
            Contour::Circle(c) => Self::Circle(c.clone()),
            other => Self::Grid(SegmentGrid::new(&other.polyline())),
        }
    }

    /// Distance from `q` to the curve. `hint` is an upper bound of that
    /// distance (such as the distance to a known point of the curve); it only
    /// narrows the search.
    pub fn distance(&self, q: Point2<f64>, hint: f64) -> f64 {
        match self {
            Self::Circle(c) => ((q - c.center()).norm() - c.radius()).abs(),
            Self::Grid(g) => g.distance(q, hint),
        }
    }
}

/// The segments of a closed polyline in a uniform grid of square cells, each
/// cell listing the segments whose bounding box meets it.
#[derive(Debug, Clone)]
pub struct SegmentGrid {
    vertices: Vec<Point2<f64>>,
    origin: Point2<f64>,
    cell: f64,
    columns: usize,
    rows: usize,
    /// Segment indices per cell, row-major.
    cells: Vec<Vec<u32>>,
}

impl SegmentGrid {
    /// Buckets the closed polyline through `vertices` (at least one vertex);
    /// about one cell per segment.
    pub fn new(vertices: &[Point2<f64>]) -> Self {
        let n = vertices.len();
        let (mut lo, mut hi) = (vertices[0], vertices[0]);
        for v in vertices {
            lo = Point2::new(lo.x.min(v.x), lo.y.min(v.y));
            hi = Point2::new(hi.x.max(v.x), hi.y.max(v.y));
        }
        let extent = (hi.x - lo.x).max(hi.y - lo.y).max(f64::MIN_POSITIVE);
        let per_side = ((n as f64).sqrt().ceil() as usize).clamp(1, 1024);
        let cell = extent / per_side as f64;
        let columns = (((hi.x - lo.x) / cell).floor() as usize + 1).min(per_side + 1);
        let rows = (((hi.y - lo.y) / cell).floor() as usize + 1).min(per_side + 1);
        let mut grid = Self {
            vertices: vertices.to_vec(),
            origin: lo,
            cell,
            columns,
            rows,
            cells: vec![Vec::new(); columns * rows],
        };
        for k in 0..n {
            let (a, b) = (vertices[k], vertices[(k + 1) % n]);
            let (c0, r0) = grid.cell_of(Point2::new(a.x.min(b.x), a.y.min(b.y)));
            let (c1, r1) = grid.cell_of(Point2::new(a.x.max(b.x), a.y.max(b.y)));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    grid.cells[r * columns + c].push(k as u32);
                }
            }
        }
        grid
    }

    fn cell_of(&self, q: Point2<f64>) -> (usize, usize) {
        let clamp = |v: f64, count: usize| (v.max(0.0) as usize).min(count - 1);
        (
            clamp(((q.x - self.origin.x) / self.cell).floor(), self.columns),
            clamp(((q.y - self.origin.y) / self.cell).floor(), self.rows),
        )
    }

    /// Distance from `q` to the polyline, searching the cells within `hint`
    /// of `q` (and every segment if that box holds none).
    pub fn distance(&self, q: Point2<f64>, hint: f64) -> f64 {
        let n = self.vertices.len();
        let segment = |k: u32| {
            let k = k as usize;
            distance_to_segment(q, self.vertices[k], self.vertices[(k + 1) % n])
        };
        if hint.is_finite() {
            let (c0, r0) = self.cell_of(Point2::new(q.x - hint, q.y - hint));
            let (c1, r1) = self.cell_of(Point2::new(q.x + hint, q.y + hint));
            let mut best = f64::INFINITY;
            for r in r0..=r1 {
                for c in c0..=c1 {
                    for &k in &self.cells[r * self.columns + c] {
                        best = best.min(segment(k));
                    }
                }
            }
            if best <= hint {
                return best;
            }
        }
        (0..n as u32).map(segment).fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_covers_ends_and_interior() {
        let a = Point2::new(0.0, 0.0);
        let b = Point2::new(2.0, 0.0);
        assert_eq!(distance_to_segment(Point2::new(1.0, 3.0), a, b), 3.0);
        assert_eq!(distance_to_segment(Point2::new(5.0, 4.0), a, b), 5.0);
        assert_eq!(distance_to_segment(Point2::new(0.0, 2.0), a, a), 2.0);
    }

    #[test]
    fn closed_polyline_includes_closing_edge() {
        let square =
            [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(x, y)| Point2::new(x, y));
        assert_eq!(
            distance_to_closed_polyline(Point2::new(-0.5, 0.5), &square),
            0.5
        );
    }

    #[test]
    fn grid_agrees_with_brute_force() {
        // A self-intersecting star with many vertices.
        let vertices: Vec<Point2<f64>> = (0..500)
            .map(|k| {
                let t = k as f64 * std::f64::consts::TAU * 7.0 / 500.0;
                let r = 3.0 + (5.0 * t).sin();
                Point2::new(r * t.cos(), r * t.sin())
            })
            .collect();
        let grid = SegmentGrid::new(&vertices);
        for i in 0..400 {
            let q = Point2::new((i as f64 * 0.37).sin() * 5.0, (i as f64 * 0.71).cos() * 5.0);
            let exact = distance_to_closed_polyline(q, &vertices);
            let nearest_vertex = vertices
                .iter()
                .map(|v| (q - v).norm())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(grid.distance(q, nearest_vertex), exact);
            assert_eq!(grid.distance(q, f64::INFINITY), exact);
            assert_eq!(grid.distance(q, 1e-9_f64.min(exact / 2.0)), exact);
        }
    }
}

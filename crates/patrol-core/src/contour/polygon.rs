//! Closed polygon contours (the paper's concave polygon of §5.3, Figs. 8–9).

use nalgebra::Point2;

use super::{ContourSample, check_points};
use crate::error::ContourError;

/// A closed polygon through its vertices, the last joined to the first.
///
/// Two vertices make a segment patrolled back and forth; repeated vertices
/// are allowed (§3, remark ii) as long as the polygon has some length.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Point2<f64>>,
    /// `edge_starts[k]`: arc length from vertex 0 to vertex k.
    edge_starts: Vec<f64>,
    perimeter: f64,
}

impl Polygon {
    /// A validated polygon.
    ///
    /// # Errors
    /// [`ContourError::TooFewPoints`] under two vertices,
    /// [`ContourError::TooManyPoints`] over [`super::MAX_POINTS`],
    /// [`ContourError::InvalidNumber`] naming a bad coordinate
    /// (`vertices[i][0|1]`), [`ContourError::ZeroLength`] when every vertex
    /// coincides.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Point2;
    /// use patrol_core::contour::Polygon;
    /// let segment = Polygon::new(vec![Point2::new(0.0, 0.0), Point2::new(3.0, 4.0)]).unwrap();
    /// assert_eq!(segment.perimeter(), 10.0);
    /// assert!(Polygon::new(vec![Point2::new(0.0, 0.0)]).is_err());
    /// ```
    pub fn new(vertices: Vec<Point2<f64>>) -> Result<Self, ContourError> {
        check_points("vertices", &vertices, 2)?;
        let n = vertices.len();
        let mut edge_starts = Vec::with_capacity(n);
        let mut length = 0.0;
        for k in 0..n {
            edge_starts.push(length);
            length += (vertices[(k + 1) % n] - vertices[k]).norm();
        }
        if length <= 0.0 {
            return Err(ContourError::ZeroLength { field: "vertices" });
        }
        Ok(Self {
            vertices,
            edge_starts,
            perimeter: length,
        })
    }

    /// The vertices, in order.
    pub fn vertices(&self) -> &[Point2<f64>] {
        &self.vertices
    }

    /// Total edge length, closing edge included, metres.
    pub fn perimeter(&self) -> f64 {
        self.perimeter
    }

    /// p samples at equal arc length, sample 0 at vertex 0: sample `n` lies at
    /// arc length `perimeter·n/p` along the edges. A sample on a vertex takes
    /// the outgoing edge's direction as its tangent.
    pub(super) fn samples(&self, p: u64) -> Vec<ContourSample> {
        let n = self.vertices.len();
        let mut edge = 0;
        (0..p)
            .map(|i| {
                let s = self.perimeter * i as f64 / p as f64;
                // Samples are increasing, so the edge only moves forward; skip
                // edges that end at or before s (zero-length ones included).
                while edge + 1 < n && self.edge_starts[edge + 1] <= s {
                    edge += 1;
                }
                let a = self.vertices[edge];
                let b = self.vertices[(edge + 1) % n];
                let along = b - a;
                let len = along.norm();
                let t = ((s - self.edge_starts[edge]) / len).min(1.0);
                ContourSample {
                    point: a + along * t,
                    tangent: along / len,
                    arc_position: s,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    fn paper_polygon() -> Polygon {
        Polygon::new(
            [
                (-4.0, -4.0),
                (-2.0, 4.0),
                (4.0, 4.0),
                (2.0, 2.0),
                (4.0, 0.0),
            ]
            .map(|(x, y)| Point2::new(x, y))
            .to_vec(),
        )
        .unwrap()
    }

    #[test]
    fn perimeter_of_paper_polygon() {
        let expected = 68f64.sqrt() + 6.0 + 8f64.sqrt() + 8f64.sqrt() + 80f64.sqrt();
        assert_relative_eq!(paper_polygon().perimeter(), expected, epsilon = 1e-12);
    }

    #[test]
    fn samples_are_equally_spaced_and_on_edges() {
        let poly = paper_polygon();
        let s = poly.samples(100);
        assert_eq!(s[0].point, Point2::new(-4.0, -4.0));
        let step = poly.perimeter() / 100.0;
        for w in s.windows(2) {
            // Consecutive samples on the same edge are exactly `step` apart.
            if w[0].tangent == w[1].tangent {
                assert_relative_eq!((w[1].point - w[0].point).norm(), step, epsilon = 1e-9);
            }
            assert_relative_eq!(w[1].arc_position - w[0].arc_position, step, epsilon = 1e-9);
        }
        for sample in &s {
            assert_relative_eq!(sample.tangent.norm(), 1.0, epsilon = 1e-12);
            let d = crate::geometry::distance_to_closed_polyline(sample.point, poly.vertices());
            assert!(d < 1e-12, "sample off the polygon by {d}");
        }
    }

    #[test]
    fn segment_is_patrolled_back_and_forth() {
        let seg = Polygon::new(vec![Point2::new(0.0, 0.0), Point2::new(4.0, 0.0)]).unwrap();
        let s = seg.samples(4);
        let xs: Vec<f64> = s.iter().map(|s| s.point.x).collect();
        assert_eq!(xs, vec![0.0, 2.0, 4.0, 2.0]);
        assert_eq!(s[1].tangent, Vector2::new(1.0, 0.0));
        assert_eq!(s[3].tangent, Vector2::new(-1.0, 0.0));
    }

    #[test]
    fn repeated_vertices_are_skipped() {
        let tri = Polygon::new(
            [(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
                .map(|(x, y)| Point2::new(x, y))
                .to_vec(),
        )
        .unwrap();
        for s in tri.samples(50) {
            assert!(s.tangent.x.is_finite() && s.tangent.y.is_finite());
            assert_relative_eq!(s.tangent.norm(), 1.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn degenerate_polygons_are_refused() {
        let p = Point2::new(1.0, 1.0);
        assert_eq!(
            Polygon::new(vec![p, p, p]).unwrap_err(),
            ContourError::ZeroLength { field: "vertices" }
        );
        assert_eq!(
            Polygon::new(vec![p]).unwrap_err(),
            ContourError::TooFewPoints {
                field: "vertices",
                min: 2,
                got: 1
            }
        );
    }
}

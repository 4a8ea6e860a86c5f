//! Closed cubic-spline contours (the paper's smooth closed curve of §5.3,
//! Fig. 10: a natural cubic spline through six points).
//!
//! The spline interpolates its points in order and closes back to the first.
//! Each coordinate is a piecewise cubic in a parameter `t` whose knot spacing
//! is `|P_{i+1} − P_i|^α` (α = 1 chordal, ½ centripetal, 0 uniform). The
//! second derivatives `M_i` at the knots solve the usual tridiagonal system,
//! cyclic for the `periodic` boundary (C² everywhere) or with `M = 0` at the
//! joint for the `natural` boundary (the paper's; C⁰ at point 0).
//!
//! Arc length is integrated per segment by composite five-point
//! Gauss–Legendre quadrature over [`SUBINTERVALS`] pieces and inverted by a
//! safeguarded Newton iteration, all in plain binary64 arithmetic, so the
//! equal-arc-length samples are reproducible bit for bit.

use nalgebra::{Point2, Vector2};

use super::{ContourSample, check_points};
use crate::error::ContourError;

/// Pieces per spline segment for arc-length quadrature and lookup.
pub const SUBINTERVALS: usize = 16;

/// Points per segment of the polyline used for distance queries.
const POLYLINE_STEPS: usize = 32;

/// End conditions that close the spline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Boundary {
    /// Periodic: the curve is C² at every point, the joint included. Default.
    #[default]
    Periodic,
    /// Natural, as in the paper: the first point is repeated at the end and
    /// the second derivative vanishes there, leaving a corner at point 0.
    Natural,
}

/// Knot spacing `Δt_i = |P_{i+1} − P_i|^α`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parametrization {
    /// α = 1: knot spacing is the chord length. Default.
    #[default]
    Chordal,
    /// α = 0: unit knot spacing.
    Uniform,
    /// α = ½: square root of the chord length; avoids cusps and overshoot.
    Centripetal,
}

/// Where the p samples of a lap fall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SplineSpacing {
    /// Equal arc length: the mobile frame moves at constant speed. Default.
    #[default]
    ArcLength,
    /// Equal steps of the spline parameter.
    Parameter,
}

/// Cubic coefficients of one coordinate on one segment:
/// `c0 + c1·u + c2·u² + c3·u³` for `u ∈ [0, h]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cubic([f64; 4]);

impl Cubic {
    #[inline]
    fn value(&self, u: f64) -> f64 {
        let [c0, c1, c2, c3] = self.0;
        c0 + u * (c1 + u * (c2 + u * c3))
    }

    #[inline]
    fn derivative(&self, u: f64) -> f64 {
        let [_, c1, c2, c3] = self.0;
        c1 + u * (2.0 * c2 + u * (3.0 * c3))
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Segment {
    /// Parameter length `h_i` of the segment.
    h: f64,
    x: Cubic,
    y: Cubic,
}

impl Segment {
    fn point(&self, u: f64) -> Point2<f64> {
        Point2::new(self.x.value(u), self.y.value(u))
    }

    fn velocity(&self, u: f64) -> Vector2<f64> {
        Vector2::new(self.x.derivative(u), self.y.derivative(u))
    }

    fn speed(&self, u: f64) -> f64 {
        self.velocity(u).norm()
    }

    /// Arc length over `[u0, u1]` by five-point Gauss–Legendre.
    fn length(&self, u0: f64, u1: f64) -> f64 {
        const NODES: [f64; 5] = [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683_1,
            0.0,
            0.538_469_310_105_683_1,
            0.906_179_845_938_664,
        ];
        const WEIGHTS: [f64; 5] = [
            0.236_926_885_056_189_1,
            0.478_628_670_499_366_5,
            0.568_888_888_888_888_9,
            0.478_628_670_499_366_5,
            0.236_926_885_056_189_1,
        ];
        let half = 0.5 * (u1 - u0);
        let mid = 0.5 * (u0 + u1);
        let mut sum = 0.0;
        for k in 0..5 {
            sum += WEIGHTS[k] * self.speed(mid + half * NODES[k]);
        }
        half * sum
    }
}

/// A closed cubic spline through at least three points.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    points: Vec<Point2<f64>>,
    boundary: Boundary,
    parametrization: Parametrization,
    spacing: SplineSpacing,
    segments: Vec<Segment>,
    /// `knots[i]`: parameter at point i; `knots[n]` closes the lap.
    knots: Vec<f64>,
    /// Cumulative arc length at each sub-interval boundary,
    /// `segments.len() * SUBINTERVALS + 1` entries.
    cumulative_length: Vec<f64>,
}

impl Spline {
    /// A validated closed spline.
    ///
    /// # Errors
    /// [`ContourError::TooFewPoints`] under three points,
    /// [`ContourError::TooManyPoints`] over [`super::MAX_POINTS`],
    /// [`ContourError::InvalidNumber`] naming a bad coordinate
    /// (`points[i][0|1]`), [`ContourError::CoincidentPoints`] when two
    /// consecutive points (the last and the first included) coincide.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Point2;
    /// use patrol_core::contour::{Boundary, Parametrization, Spline, SplineSpacing};
    /// let pts = [(1.0, 1.0), (2.0, 1.0), (5.0, 2.0), (3.0, 5.0), (1.0, 5.0), (2.0, 3.0)]
    ///     .map(|(x, y)| Point2::new(x, y))
    ///     .to_vec();
    /// let s = Spline::new(pts, Boundary::Natural, Parametrization::Chordal, SplineSpacing::ArcLength)
    ///     .unwrap();
    /// assert!(s.perimeter() > 14.0 && s.perimeter() < 17.0);
    /// ```
    pub fn new(
        points: Vec<Point2<f64>>,
        boundary: Boundary,
        parametrization: Parametrization,
        spacing: SplineSpacing,
    ) -> Result<Self, ContourError> {
        check_points("points", &points, 3)?;
        let n = points.len();
        let mut intervals = Vec::with_capacity(n);
        for i in 0..n {
            let chord = (points[(i + 1) % n] - points[i]).norm();
            if chord == 0.0 {
                return Err(ContourError::CoincidentPoints {
                    first: i,
                    second: (i + 1) % n,
                });
            }
            intervals.push(match parametrization {
                Parametrization::Chordal => chord,
                Parametrization::Centripetal => chord.sqrt(),
                Parametrization::Uniform => 1.0,
            });
        }
        let second_derivatives = match boundary {
            Boundary::Periodic => periodic_second_derivatives(&points, &intervals),
            Boundary::Natural => natural_second_derivatives(&points, &intervals),
        };
        let segments: Vec<Segment> = (0..n)
            .map(|i| {
                let h = intervals[i];
                let (m0, m1) = (second_derivatives[i], second_derivatives[(i + 1) % n]);
                let (p0, p1) = (points[i], points[(i + 1) % n]);
                let coefficients = |y0: f64, y1: f64, m0: f64, m1: f64| {
                    Cubic([
                        y0,
                        (y1 - y0) / h - h * (2.0 * m0 + m1) / 6.0,
                        0.5 * m0,
                        (m1 - m0) / (6.0 * h),
                    ])
                };
                Segment {
                    h,
                    x: coefficients(p0.x, p1.x, m0.x, m1.x),
                    y: coefficients(p0.y, p1.y, m0.y, m1.y),
                }
            })
            .collect();
        let mut knots = Vec::with_capacity(n + 1);
        let mut t = 0.0;
        knots.push(t);
        for seg in &segments {
            t += seg.h;
            knots.push(t);
        }
        let mut cumulative_length = Vec::with_capacity(n * SUBINTERVALS + 1);
        let mut length = 0.0;
        cumulative_length.push(length);
        for seg in &segments {
            for k in 0..SUBINTERVALS {
                let (u0, u1) = sub_interval(seg.h, k);
                length += seg.length(u0, u1);
                cumulative_length.push(length);
            }
        }
        Ok(Self {
            points,
            boundary,
            parametrization,
            spacing,
            segments,
            knots,
            cumulative_length,
        })
    }

    /// The interpolated points, in order.
    pub fn points(&self) -> &[Point2<f64>] {
        &self.points
    }

    /// The end conditions.
    pub fn boundary(&self) -> Boundary {
        self.boundary
    }

    /// The knot spacing.
    pub fn parametrization(&self) -> Parametrization {
        self.parametrization
    }

    /// Arc length of one lap, metres (quadrature error below 1e-9 relative for
    /// well-conditioned splines).
    pub fn perimeter(&self) -> f64 {
        *self
            .cumulative_length
            .last()
            .expect("at least one sub-interval")
    }

    /// The point at parameter `t ∈ [0, T]`.
    pub fn point_at_parameter(&self, t: f64) -> Point2<f64> {
        let (seg, u) = self.locate_parameter(t);
        self.segments[seg].point(u)
    }

    fn locate_parameter(&self, t: f64) -> (usize, f64) {
        let n = self.segments.len();
        let seg = self.knots[1..].partition_point(|&k| k <= t).min(n - 1);
        (seg, t - self.knots[seg])
    }

    /// The segment and local parameter at arc length `s ∈ [0, perimeter)`.
    fn locate_arc_length(&self, s: f64) -> (usize, f64) {
        let pieces = self.cumulative_length.len() - 1;
        let j = self.cumulative_length[1..]
            .partition_point(|&c| c <= s)
            .min(pieces - 1);
        let (seg, k) = (j / SUBINTERVALS, j % SUBINTERVALS);
        let segment = &self.segments[seg];
        let (lo, hi) = sub_interval(segment.h, k);
        let target = s - self.cumulative_length[j];
        let piece_length = self.cumulative_length[j + 1] - self.cumulative_length[j];
        if piece_length <= 0.0 || target <= 0.0 {
            return (seg, lo);
        }
        // Newton on L(lo, u) = target, kept inside [a, b] by bisection.
        let (mut a, mut b) = (lo, hi);
        let mut u = lo + (hi - lo) * (target / piece_length).min(1.0);
        for _ in 0..50 {
            let residual = segment.length(lo, u) - target;
            if residual.abs() <= 1e-14 * piece_length.max(1.0) {
                break;
            }
            if residual > 0.0 {
                b = u;
            } else {
                a = u;
            }
            let speed = segment.speed(u);
            let newton = u - residual / speed;
            u = if speed > 0.0 && newton > a && newton < b {
                newton
            } else {
                0.5 * (a + b)
            };
        }
        (seg, u)
    }

    pub(super) fn samples(&self, p: u64) -> Vec<ContourSample> {
        let total_t = *self.knots.last().expect("n + 1 knots");
        let perimeter = self.perimeter();
        (0..p)
            .map(|i| {
                let fraction = i as f64 / p as f64;
                let (seg, u, arc_position) = match self.spacing {
                    SplineSpacing::ArcLength => {
                        let s = perimeter * fraction;
                        let (seg, u) = self.locate_arc_length(s);
                        (seg, u, s)
                    }
                    SplineSpacing::Parameter => {
                        let (seg, u) = self.locate_parameter(total_t * fraction);
                        (seg, u, self.arc_length_at(seg, u))
                    }
                };
                let segment = &self.segments[seg];
                let velocity = segment.velocity(u);
                let speed = velocity.norm();
                ContourSample {
                    point: segment.point(u),
                    // NaN marks a cusp; SampledContour fills it from the chord.
                    tangent: if speed > 0.0 {
                        velocity / speed
                    } else {
                        Vector2::new(f64::NAN, f64::NAN)
                    },
                    arc_position,
                }
            })
            .collect()
    }

    fn arc_length_at(&self, seg: usize, u: f64) -> f64 {
        let h = self.segments[seg].h;
        let k = ((u / h * SUBINTERVALS as f64) as usize).min(SUBINTERVALS - 1);
        let (lo, _) = sub_interval(h, k);
        self.cumulative_length[seg * SUBINTERVALS + k] + self.segments[seg].length(lo, u)
    }

    /// The curve as a closed polyline of 32 points per segment, at equal
    /// parameter steps (for distance queries).
    pub(super) fn polyline(&self) -> Vec<Point2<f64>> {
        self.segments
            .iter()
            .flat_map(|seg| {
                (0..POLYLINE_STEPS)
                    .map(move |k| seg.point(seg.h * k as f64 / POLYLINE_STEPS as f64))
            })
            .collect()
    }
}

fn sub_interval(h: f64, k: usize) -> (f64, f64) {
    let n = SUBINTERVALS as f64;
    (h * k as f64 / n, h * (k + 1) as f64 / n)
}

/// Right-hand side of the spline system at knot `i`:
/// `6·((P_{i+1} − P_i)/h_i − (P_i − P_{i−1})/h_{i−1})`.
fn curvature_rhs(
    prev: Point2<f64>,
    here: Point2<f64>,
    next: Point2<f64>,
    h_prev: f64,
    h: f64,
) -> Vector2<f64> {
    ((next - here) / h - (here - prev) / h_prev) * 6.0
}

/// Second derivatives of the C² closed spline: the cyclic tridiagonal system
/// `h_{i−1}·M_{i−1} + 2(h_{i−1} + h_i)·M_i + h_i·M_{i+1} = r_i`, indices mod
/// n, solved by the Sherman–Morrison form of the Thomas algorithm (the matrix
/// is strictly diagonally dominant, so no pivoting is needed).
fn periodic_second_derivatives(points: &[Point2<f64>], h: &[f64]) -> Vec<Vector2<f64>> {
    let n = points.len();
    let prev = |i: usize| (i + n - 1) % n;
    let sub: Vec<f64> = (0..n).map(|i| h[prev(i)]).collect();
    let sup: Vec<f64> = (0..n).map(|i| h[i]).collect();
    let mut diag: Vec<f64> = (0..n).map(|i| 2.0 * (h[prev(i)] + h[i])).collect();
    let rhs: Vec<Vector2<f64>> = (0..n)
        .map(|i| {
            curvature_rhs(
                points[prev(i)],
                points[i],
                points[(i + 1) % n],
                h[prev(i)],
                h[i],
            )
        })
        .collect();
    // A = T + u·vᵀ with u = (γ, 0, …, 0, α), v = (1, 0, …, 0, β/γ).
    let alpha = sup[n - 1]; // A[n-1][0]
    let beta = sub[0]; // A[0][n-1]
    let gamma = -diag[0];
    diag[0] -= gamma;
    diag[n - 1] -= alpha * beta / gamma;
    let x = thomas(&sub, &diag, &sup, &rhs);
    let mut u = vec![Vector2::zeros(); n];
    u[0] = Vector2::repeat(gamma);
    u[n - 1] = Vector2::repeat(alpha);
    let z = thomas(&sub, &diag, &sup, &u);
    let fact = (x[0] + x[n - 1] * (beta / gamma))
        .component_div(&(Vector2::repeat(1.0) + z[0] + z[n - 1] * (beta / gamma)));
    (0..n).map(|i| x[i] - z[i].component_mul(&fact)).collect()
}

/// Second derivatives of the natural closed spline: knots `P_0 … P_{n−1},
/// P_0`, with `M = 0` at both ends (the joint at point 0); interior unknowns
/// by the Thomas algorithm.
fn natural_second_derivatives(points: &[Point2<f64>], h: &[f64]) -> Vec<Vector2<f64>> {
    let n = points.len();
    let at = |i: usize| points[i % n];
    let m = n - 1; // interior knots 1..n-1
    let sub: Vec<f64> = (1..n).map(|i| h[i - 1]).collect();
    let sup: Vec<f64> = (1..n).map(|i| h[i]).collect();
    let diag: Vec<f64> = (1..n).map(|i| 2.0 * (h[i - 1] + h[i])).collect();
    let rhs: Vec<Vector2<f64>> = (1..n)
        .map(|i| curvature_rhs(at(i - 1), at(i), at(i + 1), h[i - 1], h[i]))
        .collect();
    let interior = thomas(&sub, &diag, &sup, &rhs);
    let mut second = Vec::with_capacity(n);
    second.push(Vector2::zeros());
    second.extend_from_slice(&interior[..m]);
    second
}

/// Solves a tridiagonal system (sub-diagonal `a[i]` multiplies `x[i−1]`,
/// `a[0]` unused; super-diagonal `c[i]` multiplies `x[i+1]`, `c[n−1]`
/// unused) for two right-hand sides at once.
fn thomas(a: &[f64], b: &[f64], c: &[f64], d: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let n = b.len();
    let mut c_prime = vec![0.0; n];
    let mut d_prime = vec![Vector2::zeros(); n];
    c_prime[0] = c[0] / b[0];
    d_prime[0] = d[0] / b[0];
    for i in 1..n {
        let denom = b[i] - a[i] * c_prime[i - 1];
        c_prime[i] = c[i] / denom;
        d_prime[i] = (d[i] - d_prime[i - 1] * a[i]) / denom;
    }
    let mut x = vec![Vector2::zeros(); n];
    x[n - 1] = d_prime[n - 1];
    for i in (0..n - 1).rev() {
        x[i] = d_prime[i] - x[i + 1] * c_prime[i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn paper_points() -> Vec<Point2<f64>> {
        [
            (1.0, 1.0),
            (2.0, 1.0),
            (5.0, 2.0),
            (3.0, 5.0),
            (1.0, 5.0),
            (2.0, 3.0),
        ]
        .map(|(x, y)| Point2::new(x, y))
        .to_vec()
    }

    fn spline(
        boundary: Boundary,
        parametrization: Parametrization,
        spacing: SplineSpacing,
    ) -> Spline {
        Spline::new(paper_points(), boundary, parametrization, spacing).unwrap()
    }

    #[test]
    fn interpolates_its_points_in_every_variant() {
        for boundary in [Boundary::Periodic, Boundary::Natural] {
            for param in [
                Parametrization::Chordal,
                Parametrization::Uniform,
                Parametrization::Centripetal,
            ] {
                let s = spline(boundary, param, SplineSpacing::ArcLength);
                for (i, p) in paper_points().iter().enumerate() {
                    let q = s.point_at_parameter(s.knots[i]);
                    assert_relative_eq!(q.x, p.x, epsilon = 1e-12);
                    assert_relative_eq!(q.y, p.y, epsilon = 1e-12);
                }
                let end = s.point_at_parameter(*s.knots.last().unwrap());
                assert_relative_eq!(end.x, 1.0, epsilon = 1e-12);
                assert_relative_eq!(end.y, 1.0, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn periodic_spline_is_c2_at_the_joint() {
        let s = spline(
            Boundary::Periodic,
            Parametrization::Chordal,
            SplineSpacing::ArcLength,
        );
        let last = s.segments.last().unwrap();
        let first = &s.segments[0];
        let v_end = last.velocity(last.h);
        let v_start = first.velocity(0.0);
        assert_relative_eq!(v_end.x, v_start.x, epsilon = 1e-9);
        assert_relative_eq!(v_end.y, v_start.y, epsilon = 1e-9);
        let acc = |c: &Cubic, u: f64| 2.0 * c.0[2] + 6.0 * c.0[3] * u;
        assert_relative_eq!(acc(&last.x, last.h), acc(&first.x, 0.0), epsilon = 1e-9);
    }

    #[test]
    fn natural_spline_has_zero_curvature_at_the_joint() {
        let s = spline(
            Boundary::Natural,
            Parametrization::Chordal,
            SplineSpacing::ArcLength,
        );
        assert_eq!(s.segments[0].x.0[2], 0.0);
        let last = s.segments.last().unwrap();
        let acc_end = 2.0 * last.x.0[2] + 6.0 * last.x.0[3] * last.h;
        assert_relative_eq!(acc_end, 0.0, epsilon = 1e-9);
    }

    #[test]
    fn perimeter_agrees_with_a_fine_polyline() {
        let s = spline(
            Boundary::Natural,
            Parametrization::Chordal,
            SplineSpacing::ArcLength,
        );
        let t_total = *s.knots.last().unwrap();
        let steps = 200_000;
        let mut length = 0.0;
        let mut prev = s.point_at_parameter(0.0);
        for k in 1..=steps {
            let q = s.point_at_parameter(t_total * k as f64 / steps as f64);
            length += (q - prev).norm();
            prev = q;
        }
        assert_relative_eq!(s.perimeter(), length, max_relative = 1e-8);
    }

    #[test]
    fn arc_length_samples_are_equally_spaced() {
        let s = spline(
            Boundary::Periodic,
            Parametrization::Centripetal,
            SplineSpacing::ArcLength,
        );
        let samples = s.samples(220);
        let step = s.perimeter() / 220.0;
        for (i, sample) in samples.iter().enumerate() {
            let (seg, u) = s.locate_arc_length(sample.arc_position);
            assert_relative_eq!(s.arc_length_at(seg, u), step * i as f64, epsilon = 1e-9);
            assert_relative_eq!(sample.tangent.norm(), 1.0, epsilon = 1e-12);
        }
        // Chords between samples are a little shorter than the arc step.
        for w in samples.windows(2) {
            let chord = (w[1].point - w[0].point).norm();
            assert!(
                chord <= step * (1.0 + 1e-9) && chord > 0.95 * step,
                "chord {chord} vs {step}"
            );
        }
    }

    #[test]
    fn parameter_spacing_uses_equal_parameter_steps() {
        let s = spline(
            Boundary::Periodic,
            Parametrization::Uniform,
            SplineSpacing::Parameter,
        );
        let samples = s.samples(12);
        // Uniform knots, 6 segments, 12 samples: every other sample is a point.
        for (i, p) in paper_points().iter().enumerate() {
            assert_relative_eq!(samples[2 * i].point.x, p.x, epsilon = 1e-12);
            assert_relative_eq!(samples[2 * i].point.y, p.y, epsilon = 1e-12);
        }
        assert!(
            samples
                .windows(2)
                .all(|w| w[1].arc_position > w[0].arc_position)
        );
    }

    #[test]
    fn coincident_consecutive_points_are_refused() {
        let mut pts = paper_points();
        pts[3] = pts[2];
        let err = Spline::new(
            pts,
            Boundary::Periodic,
            Parametrization::Chordal,
            SplineSpacing::ArcLength,
        )
        .unwrap_err();
        assert_eq!(
            err,
            ContourError::CoincidentPoints {
                first: 2,
                second: 3
            }
        );
        let mut pts = paper_points();
        pts[5] = pts[0];
        let err = Spline::new(
            pts,
            Boundary::Natural,
            Parametrization::Uniform,
            SplineSpacing::ArcLength,
        )
        .unwrap_err();
        assert_eq!(
            err,
            ContourError::CoincidentPoints {
                first: 5,
                second: 0
            }
        );
    }

    #[test]
    fn too_few_points_are_refused() {
        let err = Spline::new(
            paper_points()[..2].to_vec(),
            Boundary::Periodic,
            Parametrization::Chordal,
            SplineSpacing::ArcLength,
        )
        .unwrap_err();
        assert_eq!(
            err,
            ContourError::TooFewPoints {
                field: "points",
                min: 3,
                got: 2
            }
        );
    }

    #[test]
    fn three_collinear_points_make_a_finite_closed_curve() {
        let pts = vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 0.0),
        ];
        for boundary in [Boundary::Periodic, Boundary::Natural] {
            let s = Spline::new(
                pts.clone(),
                boundary,
                Parametrization::Chordal,
                SplineSpacing::ArcLength,
            )
            .unwrap();
            assert!(s.perimeter().is_finite() && s.perimeter() >= 4.0);
            for sample in s.samples(50) {
                assert!(sample.point.x.is_finite() && sample.point.y.is_finite());
            }
        }
    }
}

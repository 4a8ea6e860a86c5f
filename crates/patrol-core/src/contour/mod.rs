//! Closed contours C and their discretisation into the p points per lap along
//! which the mobile frame slides (the paper's step 1, eqs. 8–9 and 13).
//!
//! Every contour is closed and periodic; self-intersecting and degenerate ones
//! are allowed (§3, remark ii): a two-vertex polygon is a segment patrolled
//! back and forth. All coordinates are metres in the stationary (world) frame.

mod circle;
mod polygon;
mod spline;

pub use circle::{Circle, Direction};
pub use polygon::Polygon;
pub use spline::{Boundary, Parametrization, Spline, SplineSpacing};

use nalgebra::{Point2, Vector2};

use crate::error::ContourError;

/// Largest accepted magnitude of any coordinate or length, in metres
/// (10,000 km). Beyond it binary64 cannot resolve centimetre vicinities.
pub const MAX_COORDINATE: f64 = 1e7;

/// Fewest samples per lap.
pub const MIN_SAMPLES: u64 = 2;

/// Most samples per lap; a sampled contour then holds 40 MB.
pub const MAX_SAMPLES: u64 = 1_000_000;

/// Most vertices of a polygon or points of a spline.
pub const MAX_POINTS: usize = 100_000;

/// How many samples p a lap gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sampling {
    /// Exactly this many samples per lap, in `[MIN_SAMPLES, MAX_SAMPLES]`.
    Count(u64),
    /// A target spacing in metres along the contour: `p = round(perimeter /
    /// spacing)`, which must land in `[MIN_SAMPLES, MAX_SAMPLES]`.
    Spacing(f64),
}

impl Sampling {
    /// Resolves the number of samples for a contour of the given perimeter.
    ///
    /// # Errors
    /// [`ContourError::InvalidNumber`] for a spacing that is not a positive
    /// finite number; [`ContourError::SamplesOutOfRange`] when p falls outside
    /// `[MIN_SAMPLES, MAX_SAMPLES]`.
    pub fn resolve(self, perimeter: f64) -> Result<u64, ContourError> {
        let samples = match self {
            Self::Count(n) => n,
            Self::Spacing(spacing) => {
                if !(spacing.is_finite() && spacing > 0.0 && spacing <= MAX_COORDINATE) {
                    return Err(ContourError::InvalidNumber {
                        field: "spacing".into(),
                        value: spacing,
                        allowed: format!("a positive number of metres up to {MAX_COORDINATE:e}"),
                    });
                }
                let p = (perimeter / spacing).round();
                if p > MAX_SAMPLES as f64 {
                    u64::MAX
                } else {
                    p as u64
                }
            }
        };
        if !(MIN_SAMPLES..=MAX_SAMPLES).contains(&samples) {
            return Err(ContourError::SamplesOutOfRange {
                got: samples,
                min: MIN_SAMPLES,
                max: MAX_SAMPLES,
            });
        }
        Ok(samples)
    }
}

/// A closed contour of one of the three supported kinds.
#[derive(Debug, Clone, PartialEq)]
pub enum Contour {
    /// A circle (the paper's §5.2, eq. 13).
    Circle(Circle),
    /// A closed polygon (§5.3, Figs. 8–9).
    Polygon(Polygon),
    /// A closed cubic spline (§5.3, Fig. 10).
    Spline(Spline),
}

impl Contour {
    /// Length of one lap, in metres.
    pub fn perimeter(&self) -> f64 {
        match self {
            Self::Circle(c) => c.perimeter(),
            Self::Polygon(p) => p.perimeter(),
            Self::Spline(s) => s.perimeter(),
        }
    }

    /// Discretises the contour into p samples per lap, p from `sampling`.
    ///
    /// # Errors
    /// Those of [`Sampling::resolve`].
    pub fn sample(&self, sampling: Sampling) -> Result<SampledContour, ContourError> {
        let p = sampling.resolve(self.perimeter())?;
        let samples = match self {
            Self::Circle(c) => c.samples(p),
            Self::Polygon(poly) => poly.samples(p),
            Self::Spline(s) => s.samples(p),
        };
        Ok(SampledContour::from_samples(samples, self.perimeter()))
    }

    /// A polyline that follows the curve: exact for polygons; for circles the
    /// inscribed regular 4096-gon, for splines 32 points per segment at equal
    /// parameter steps. Closed: the last point joins the first.
    pub fn polyline(&self) -> Vec<Point2<f64>> {
        match self {
            Self::Circle(c) => c.polyline(),
            Self::Polygon(p) => p.vertices().to_vec(),
            Self::Spline(s) => s.polyline(),
        }
    }

    /// Euclidean distance from `point` to the curve: exact for circles and
    /// polygons, to the polyline of [`Contour::polyline`] for splines (built
    /// on each call). For many queries, [`crate::geometry::CurveIndex`]
    /// answers each in about constant time.
    pub fn distance_to_curve(&self, point: Point2<f64>) -> f64 {
        match self {
            Self::Circle(c) => c.distance_to_curve(point),
            Self::Polygon(p) => crate::geometry::distance_to_closed_polyline(point, p.vertices()),
            Self::Spline(s) => crate::geometry::distance_to_closed_polyline(point, &s.polyline()),
        }
    }
}

/// One sample `C[i]` of a contour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourSample {
    /// Position in the world frame, metres.
    pub point: Point2<f64>,
    /// Unit tangent in the direction of travel.
    pub tangent: Vector2<f64>,
    /// Arc-length position of the sample from the start of the lap, metres.
    pub arc_position: f64,
}

/// A contour discretised into the p samples of one lap, `C[0..p)`.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledContour {
    samples: Vec<ContourSample>,
    perimeter: f64,
}

impl SampledContour {
    fn from_samples(mut samples: Vec<ContourSample>, perimeter: f64) -> Self {
        fill_degenerate_tangents(&mut samples);
        Self { samples, perimeter }
    }

    /// The number of samples per lap, p.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Always false: a sampled contour has at least [`MIN_SAMPLES`] samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples of one lap, in order.
    pub fn samples(&self) -> &[ContourSample] {
        &self.samples
    }

    /// Sample `C[n mod p]` for waypoint `n` (eq. 13).
    #[inline]
    pub fn sample_for_index(&self, n: u64) -> &ContourSample {
        &self.samples[(n % self.samples.len() as u64) as usize]
    }

    /// Length of one lap of the underlying curve, metres.
    pub fn perimeter(&self) -> f64 {
        self.perimeter
    }

    /// The bits of every number of the contour (each sample's point,
    /// tangent and arc position, then the perimeter), in order: two
    /// contours with the same bits give the same waypoints, signs of zero
    /// included, which `==` on the numbers does not promise.
    pub fn bits(&self) -> impl Iterator<Item = u64> + '_ {
        self.samples
            .iter()
            .flat_map(|s| {
                [
                    s.point.x,
                    s.point.y,
                    s.tangent.x,
                    s.tangent.y,
                    s.arc_position,
                ]
            })
            .chain([self.perimeter])
            .map(f64::to_bits)
    }

    /// Whether `other` has the same [`bits`](Self::bits).
    pub fn same_bits(&self, other: &Self) -> bool {
        self.samples.len() == other.samples.len() && self.bits().eq(other.bits())
    }
}

/// A tangent is degenerate where the curve's derivative vanishes (a cusp);
/// there the chord through the neighbouring samples gives the direction.
fn fill_degenerate_tangents(samples: &mut [ContourSample]) {
    let p = samples.len();
    for i in 0..p {
        if samples[i].tangent.x.is_finite() && samples[i].tangent.y.is_finite() {
            continue;
        }
        let chord = samples[(i + 1) % p].point - samples[(i + p - 1) % p].point;
        let norm = chord.norm();
        samples[i].tangent = if norm > 0.0 {
            chord / norm
        } else {
            Vector2::new(1.0, 0.0)
        };
    }
}

/// Validates a world coordinate or length.
pub(crate) fn check_coordinate(
    field: impl Fn() -> String,
    value: f64,
) -> Result<f64, ContourError> {
    if value.is_finite() && value.abs() <= MAX_COORDINATE {
        Ok(value)
    } else {
        Err(ContourError::InvalidNumber {
            field: field(),
            value,
            allowed: format!("a finite number of metres within ±{MAX_COORDINATE:e}"),
        })
    }
}

/// Validates a list of points (polygon vertices or spline knots).
pub(crate) fn check_points(
    field: &'static str,
    points: &[Point2<f64>],
    min: usize,
) -> Result<(), ContourError> {
    if points.len() < min {
        return Err(ContourError::TooFewPoints {
            field,
            min,
            got: points.len(),
        });
    }
    if points.len() > MAX_POINTS {
        return Err(ContourError::TooManyPoints {
            field,
            max: MAX_POINTS,
            got: points.len(),
        });
    }
    for (i, p) in points.iter().enumerate() {
        check_coordinate(|| format!("{field}[{i}][0]"), p.x)?;
        check_coordinate(|| format!("{field}[{i}][1]"), p.y)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_resolves_by_rounding() {
        assert_eq!(Sampling::Spacing(0.5).resolve(10.2).unwrap(), 20);
        assert_eq!(Sampling::Count(7).resolve(1.0).unwrap(), 7);
    }

    #[test]
    fn samples_out_of_range_are_refused() {
        assert!(matches!(
            Sampling::Count(1).resolve(1.0),
            Err(ContourError::SamplesOutOfRange { got: 1, .. })
        ));
        assert!(matches!(
            Sampling::Count(MAX_SAMPLES + 1).resolve(1.0),
            Err(ContourError::SamplesOutOfRange { .. })
        ));
        assert!(matches!(
            Sampling::Spacing(1e-9).resolve(1e6),
            Err(ContourError::SamplesOutOfRange { .. })
        ));
        assert!(matches!(
            Sampling::Spacing(0.0).resolve(1.0),
            Err(ContourError::InvalidNumber { .. })
        ));
        assert!(matches!(
            Sampling::Spacing(f64::NAN).resolve(1.0),
            Err(ContourError::InvalidNumber { .. })
        ));
    }

    #[test]
    fn non_finite_and_huge_points_name_their_index() {
        let pts = [Point2::new(0.0, 0.0), Point2::new(1.0, f64::NAN)];
        let err = check_points("vertices", &pts, 2).unwrap_err();
        assert!(
            matches!(err, ContourError::InvalidNumber { ref field, .. } if field == "vertices[1][1]")
        );
        let pts = [Point2::new(2e7, 0.0), Point2::new(1.0, 0.0)];
        let err = check_points("vertices", &pts, 2).unwrap_err();
        assert!(
            matches!(err, ContourError::InvalidNumber { ref field, .. } if field == "vertices[0][0]")
        );
    }
}

//! Bifurcation diagrams: the abscissa against `a` at fixed `b`, for the plain
//! Hénon map (the paper's Fig. 2) and for the composite system sliding along
//! a contour (Fig. 7), whose diagram starts with one branch per distinct
//! sample abscissa (21 for the circle R = 5, p = 40, θ0 = 0) and turns
//! chaotic at the same `a` as the map's.

use super::{AnalysisError, AnalysisField, check_count};
use crate::chaos::BoundingCircle;
use crate::contour::SampledContour;
use crate::henon::{HenonParams, HenonState};
use crate::progress::{NoProgress, Progress, checkpoint};
use crate::vicinity::{Vicinity, VicinityTransform};

/// Most values of `a` in one diagram.
pub const MAX_COLUMNS: u64 = 10_000;
/// Most points recorded per value of `a`.
pub const MAX_POINTS_PER_COLUMN: u64 = 10_000;
/// Most transient steps per value of `a`.
pub const MAX_TRANSIENT: u64 = 1_000_000;

/// States farther than this from the origin count as escaped.
const ESCAPE_RADIUS: f64 = 1e6;

/// What to compute: `columns` values of `a` evenly spaced over
/// `[a_min, a_max]`, each run from `seed` for `transient` steps, then
/// `points` abscissae recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BifurcationSpec {
    /// Smallest `a` (dimensionless), finite, within ±10.
    pub a_min: f64,
    /// Largest `a`, at least `a_min`.
    pub a_max: f64,
    /// Fixed `b`, finite, within ±10. The paper uses 0.3.
    pub b: f64,
    /// Number of `a` values, 1 to [`MAX_COLUMNS`].
    pub columns: u64,
    /// Steps discarded per column, 0 to [`MAX_TRANSIENT`].
    pub transient: u64,
    /// Abscissae recorded per column, 1 to [`MAX_POINTS_PER_COLUMN`].
    pub points: u64,
    /// Initial state of every column.
    pub seed: HenonState,
}

impl BifurcationSpec {
    fn validate(&self) -> Result<(), AnalysisError> {
        check_count(AnalysisField::Columns, self.columns, 1, MAX_COLUMNS)?;
        check_count(AnalysisField::Transient, self.transient, 0, MAX_TRANSIENT)?;
        check_count(AnalysisField::Points, self.points, 1, MAX_POINTS_PER_COLUMN)?;
        for (field, value) in [
            (AnalysisField::AMin, self.a_min),
            (AnalysisField::AMax, self.a_max),
            (AnalysisField::B, self.b),
        ] {
            if !value.is_finite() || value.abs() > HenonParams::MAX_ABS {
                return Err(AnalysisError::InvalidNumber {
                    field,
                    value,
                    allowed: "a finite number in [-10, 10]",
                });
            }
        }
        if self.a_max < self.a_min {
            return Err(AnalysisError::InvalidNumber {
                field: AnalysisField::AMax,
                value: self.a_max,
                allowed: "a number at least a_min",
            });
        }
        for (field, value) in [
            (AnalysisField::SeedX, self.seed.x),
            (AnalysisField::SeedY, self.seed.y),
        ] {
            if !value.is_finite() {
                return Err(AnalysisError::InvalidNumber {
                    field,
                    value,
                    allowed: "a finite number",
                });
            }
        }
        Ok(())
    }

    fn a_at(&self, column: u64) -> f64 {
        if self.columns == 1 {
            self.a_min
        } else {
            self.a_min + (self.a_max - self.a_min) * column as f64 / (self.columns - 1) as f64
        }
    }
}

/// One column of a bifurcation diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct BifurcationColumn {
    /// The value of `a`.
    pub a: f64,
    /// The recorded abscissae, in order of iteration; empty if the orbit
    /// escaped.
    pub values: Vec<f64>,
    /// Whether the orbit escaped to infinity at this `a`.
    pub escaped: bool,
}

/// Fig. 2: the Hénon map's abscissa `x_n` against `a`.
///
/// # Errors
/// [`AnalysisError`] for settings out of range.
pub fn bifurcation_map(spec: &BifurcationSpec) -> Result<Vec<BifurcationColumn>, AnalysisError> {
    bifurcation_map_with_progress(spec, &mut NoProgress)
}

/// [`bifurcation_map`], reporting the columns computed of `spec.columns`
/// to `progress`.
///
/// # Errors
/// As [`bifurcation_map`]'s.
pub fn bifurcation_map_with_progress(
    spec: &BifurcationSpec,
    progress: &mut dyn Progress,
) -> Result<Vec<BifurcationColumn>, AnalysisError> {
    spec.validate()?;
    progress.stage("bifurcation diagram");
    run_columns(spec, progress, |_, h| h.x)
}

/// Fig. 7: the composite system's abscissa `x'_n = x̂'_n + x̃_n` (eq. 3),
/// the contour sample's abscissa plus the adapted Hénon offset's, against
/// `a`. The offset is adapted with `vicinity` (the paper uses none). For
/// `fit`, the scale is the classical Ω's, kept fixed across `a` so the
/// diagram shows the map, not a per-column rescaling.
///
/// # Errors
/// [`AnalysisError`] for settings out of range.
pub fn bifurcation_composite(
    spec: &BifurcationSpec,
    contour: &SampledContour,
    vicinity: Vicinity,
) -> Result<Vec<BifurcationColumn>, AnalysisError> {
    bifurcation_composite_with_progress(spec, contour, vicinity, &mut NoProgress)
}

/// [`bifurcation_composite`], reporting the columns computed of
/// `spec.columns` to `progress`.
///
/// # Errors
/// As [`bifurcation_composite`]'s.
pub fn bifurcation_composite_with_progress(
    spec: &BifurcationSpec,
    contour: &SampledContour,
    vicinity: Vicinity,
    progress: &mut dyn Progress,
) -> Result<Vec<BifurcationColumn>, AnalysisError> {
    spec.validate()?;
    let (center, radius) = crate::trapping::enclosing_circle();
    let transform: VicinityTransform = vicinity.transform(BoundingCircle { center, radius });
    let samples = contour.samples();
    progress.stage("bifurcation diagram");
    run_columns(spec, progress, |n, h| {
        let c = &samples[(n % samples.len() as u64) as usize];
        c.point.x + transform.offset_in_world(h, c.tangent).x
    })
}

/// Runs every column in order, reporting after each one.
fn run_columns(
    spec: &BifurcationSpec,
    progress: &mut dyn Progress,
    abscissa: impl Fn(u64, HenonState) -> f64,
) -> Result<Vec<BifurcationColumn>, AnalysisError> {
    (0..spec.columns)
        .map(|column| {
            let computed = run_column(spec, column, &abscissa);
            checkpoint(progress, column + 1, spec.columns)?;
            Ok(computed)
        })
        .collect()
}

/// Runs one column; `abscissa(n, h_{n+1})` gives the recorded value for
/// waypoint index n.
fn run_column(
    spec: &BifurcationSpec,
    column: u64,
    abscissa: impl Fn(u64, HenonState) -> f64,
) -> BifurcationColumn {
    let a = spec.a_at(column);
    let params = HenonParams { a, b: spec.b };
    let mut h = spec.seed;
    let escaped =
        |h: HenonState| !h.is_finite() || h.x.abs() > ESCAPE_RADIUS || h.y.abs() > ESCAPE_RADIUS;
    for _ in 0..spec.transient {
        h = params.step(h);
        if escaped(h) {
            return BifurcationColumn {
                a,
                values: Vec::new(),
                escaped: true,
            };
        }
    }
    let mut values = Vec::with_capacity(spec.points as usize);
    for k in 0..spec.points {
        h = params.step(h);
        if escaped(h) {
            return BifurcationColumn {
                a,
                values: Vec::new(),
                escaped: true,
            };
        }
        values.push(abscissa(spec.transient + k, h));
    }
    BifurcationColumn {
        a,
        values,
        escaped: false,
    }
}

/// The number of distinct values in `values`, two values being the same when
/// they differ by at most `tolerance` (after sorting, consecutive gaps above
/// `tolerance` separate clusters). Counts the branches of a column.
pub fn count_distinct(values: &[f64], tolerance: f64) -> usize {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut count = 0;
    let mut last = f64::NEG_INFINITY;
    for v in sorted {
        if count == 0 || v - last > tolerance {
            count += 1;
        }
        last = v;
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Circle, Contour, Direction, Sampling};
    use nalgebra::Point2;

    fn spec(a_min: f64, a_max: f64, columns: u64) -> BifurcationSpec {
        BifurcationSpec {
            a_min,
            a_max,
            b: 0.3,
            columns,
            transient: 2000,
            points: 400,
            seed: HenonState::new(0.1, 0.1),
        }
    }

    fn paper_circle() -> SampledContour {
        let circle =
            Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap();
        Contour::Circle(circle).sample(Sampling::Count(40)).unwrap()
    }

    #[test]
    fn map_diagram_doubles_then_turns_chaotic() {
        // a = 0.2: stable fixed point; a = 0.5: period 2; a = 1.4: chaos.
        let columns = bifurcation_map(&BifurcationSpec {
            points: 400,
            ..spec(0.2, 1.4, 3)
        })
        .unwrap();
        let counts: Vec<usize> = [0.2, 0.5, 1.4]
            .iter()
            .map(|&a| {
                let col = bifurcation_map(&spec(a, a, 1)).unwrap().remove(0);
                count_distinct(&col.values, 1e-6)
            })
            .collect();
        assert_eq!(counts[0], 1);
        assert_eq!(counts[1], 2);
        assert!(counts[2] > 300, "{}", counts[2]);
        assert_eq!(columns.len(), 3);
        assert!(columns.iter().all(|c| !c.escaped));
    }

    /// Fig. 7 starts with 21 branches for the circle R = 5, p = 40, θ0 = 0.
    #[test]
    fn composite_diagram_starts_with_21_branches() {
        let contour = paper_circle();
        for a in [0.1, 0.2, 0.3] {
            let col = bifurcation_composite(&spec(a, a, 1), &contour, Vicinity::NONE)
                .unwrap()
                .remove(0);
            assert_eq!(count_distinct(&col.values, 1e-6), 21, "a = {a}");
        }
        // Past the first period doubling (a = 0.5, period 2) the count stays
        // 21: p is even, so even samples always meet one point of the cycle
        // and odd samples the other (11 + 10 abscissae).
        let col = bifurcation_composite(&spec(0.5, 0.5, 1), &contour, Vicinity::NONE)
            .unwrap()
            .remove(0);
        assert_eq!(count_distinct(&col.values, 1e-6), 21);
        // In the chaotic regime the branches dissolve.
        let col = bifurcation_composite(&spec(1.4, 1.4, 1), &contour, Vicinity::NONE)
            .unwrap()
            .remove(0);
        assert!(count_distinct(&col.values, 1e-6) > 300);
    }

    #[test]
    fn escaping_columns_are_marked() {
        let col = bifurcation_map(&spec(1.6, 1.6, 1)).unwrap().remove(0);
        assert!(col.escaped && col.values.is_empty());
    }

    #[test]
    fn bad_settings_are_refused() {
        assert!(bifurcation_map(&spec(1.0, 0.5, 2)).is_err());
        assert!(bifurcation_map(&spec(f64::NAN, 0.5, 2)).is_err());
        assert!(bifurcation_map(&spec(0.5, 1.0, 0)).is_err());
        assert!(
            bifurcation_map(&BifurcationSpec {
                points: 0,
                ..spec(0.5, 1.0, 2)
            })
            .is_err()
        );
    }
}

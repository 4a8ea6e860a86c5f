//! Lyapunov spectrum of the Hénon map by the Benettin et al. (1980) QR
//! method: the tangent frame `Q` is pushed through the Jacobian each step and
//! re-orthonormalised (`J·Q = Q'·R`); the exponents are the mean logarithms
//! of the diagonal of `R`.
//!
//! Reference values for `a = 1.4`, `b = 0.3` (Sprott, *Chaos and Time-Series
//! Analysis*, 2003): λ1 ≈ 0.41922, λ2 ≈ −1.62319; the paper prints 0.408 and
//! −1.62. Since `det J = −b`, `λ1 + λ2 = ln |b|` exactly.

use nalgebra::{Matrix2, Vector2};

use super::{AnalysisError, AnalysisField, check_count};
use crate::henon::{HenonParams, HenonState};
use crate::progress::{NoProgress, Progress, REPORT_EVERY, checkpoint};

/// Most iterations of one Lyapunov computation.
pub const MAX_ITERATIONS: u64 = 100_000_000;

/// The Lyapunov spectrum of an orbit, with its convergence history.
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSpectrum {
    /// `[λ1, λ2]`, per step (natural log), largest first.
    pub exponents: [f64; 2],
    /// Iterations averaged over (after the transient).
    pub iterations: u64,
    /// Running estimates `(n, λ1, λ2)` at `checkpoints` roughly log-spaced
    /// points, the last at `n = iterations`.
    pub convergence: Vec<(u64, f64, f64)>,
}

/// Computes the Lyapunov spectrum of the orbit of `seed` under `params`.
///
/// * `transient`: steps discarded first so the orbit reaches the attractor
///   (typical 1,000), at most [`MAX_ITERATIONS`].
/// * `iterations`: steps averaged over, 1 to [`MAX_ITERATIONS`].
/// * `checkpoints`: number of convergence samples kept, 0 to 1,000.
///
/// Products of the `R` diagonals are accumulated and their logarithm taken
/// only when they near the edge of binary64's range, which keeps the loop
/// free of logarithms without changing the result beyond rounding.
///
/// # Errors
/// [`AnalysisError::CountOutOfRange`] for counts out of range;
/// [`AnalysisError::Escapes`] when the orbit escapes.
///
/// # Examples
/// ```
/// use patrol_core::analysis::lyapunov_spectrum;
/// use patrol_core::{HenonParams, HenonState};
/// let s = lyapunov_spectrum(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1), 1000, 200_000, 0).unwrap();
/// assert!((s.exponents[0] - 0.4192).abs() < 0.01);
/// ```
pub fn lyapunov_spectrum(
    params: HenonParams,
    seed: HenonState,
    transient: u64,
    iterations: u64,
    checkpoints: usize,
) -> Result<LyapunovSpectrum, AnalysisError> {
    lyapunov_spectrum_with_progress(
        params,
        seed,
        transient,
        iterations,
        checkpoints,
        &mut NoProgress,
    )
}

/// [`lyapunov_spectrum`], reporting the steps taken (transient and
/// averaged) of `transient + iterations` to `progress`.
///
/// # Errors
/// As [`lyapunov_spectrum`]'s.
pub fn lyapunov_spectrum_with_progress(
    params: HenonParams,
    seed: HenonState,
    transient: u64,
    iterations: u64,
    checkpoints: usize,
    progress: &mut dyn Progress,
) -> Result<LyapunovSpectrum, AnalysisError> {
    check_count(AnalysisField::Transient, transient, 0, MAX_ITERATIONS)?;
    check_count(AnalysisField::Iterations, iterations, 1, MAX_ITERATIONS)?;
    check_count(AnalysisField::Checkpoints, checkpoints as u64, 0, 1000)?;
    let total = transient + iterations;
    progress.stage("Lyapunov spectrum");
    let mut h = seed;
    for step in 0..transient {
        if step % REPORT_EVERY == 0 {
            checkpoint(progress, step, total)?;
        }
        h = params.step(h);
        if !h.is_finite() {
            return Err(AnalysisError::Escapes {
                after_steps: step + 1,
            });
        }
    }
    let marks = checkpoint_marks(iterations, checkpoints);
    let mut next_mark = 0;
    let mut convergence = Vec::with_capacity(marks.len());

    let mut q = Matrix2::<f64>::identity();
    let (mut growth1, mut growth2) = (1.0f64, 1.0f64);
    let (mut log1, mut log2) = (0.0f64, 0.0f64);
    // The next checkpoint or report, whichever comes first: one comparison
    // a step for both.
    let mut next_report = REPORT_EVERY;
    let next_stop = |next_mark: usize, next_report: u64| {
        marks
            .get(next_mark)
            .map_or(next_report, |&mark| mark.min(next_report))
    };
    let mut stop = next_stop(next_mark, next_report);
    for n in 1..=iterations {
        let j = params.jacobian(h);
        let jac = Matrix2::new(j[0][0], j[0][1], j[1][0], j[1][1]);
        h = params.step(h);
        let m = jac * q;
        // Gram–Schmidt QR of the 2×2 product.
        let c1: Vector2<f64> = m.column(0).into();
        let c2: Vector2<f64> = m.column(1).into();
        let r11 = c1.norm();
        let e1 = c1 / r11;
        let r12 = e1.dot(&c2);
        let w = c2 - e1 * r12;
        let r22 = w.norm();
        let e2 = w / r22;
        q = Matrix2::from_columns(&[e1, e2]);
        growth1 *= r11;
        growth2 *= r22;
        if !(1e-150..=1e150).contains(&growth1) || !(1e-150..=1e150).contains(&growth2) {
            if !h.is_finite() || !growth1.is_finite() || !growth2.is_finite() {
                return Err(AnalysisError::Escapes {
                    after_steps: transient + n,
                });
            }
            log1 += growth1.ln();
            log2 += growth2.ln();
            growth1 = 1.0;
            growth2 = 1.0;
        }
        if n == stop {
            if marks.get(next_mark) == Some(&n) {
                let nf = n as f64;
                convergence.push((n, (log1 + growth1.ln()) / nf, (log2 + growth2.ln()) / nf));
                next_mark += 1;
            }
            if n == next_report {
                checkpoint(progress, transient + n, total)?;
                next_report += REPORT_EVERY;
            }
            stop = next_stop(next_mark, next_report);
        }
    }
    if !h.is_finite() {
        return Err(AnalysisError::Escapes {
            after_steps: transient + iterations,
        });
    }
    progress.report(total, total);
    let nf = iterations as f64;
    let exponents = [(log1 + growth1.ln()) / nf, (log2 + growth2.ln()) / nf];
    Ok(LyapunovSpectrum {
        exponents,
        iterations,
        convergence,
    })
}

/// About `count` log-spaced iteration numbers in `1..=iterations`, distinct
/// and increasing, ending at `iterations`.
fn checkpoint_marks(iterations: u64, count: usize) -> Vec<u64> {
    if count == 0 {
        return Vec::new();
    }
    let mut marks: Vec<u64> = (1..=count)
        .map(|k| {
            let fraction = k as f64 / count as f64;
            (iterations as f64).powf(fraction).round().max(1.0) as u64
        })
        .collect();
    marks.dedup();
    if marks.last() != Some(&iterations) {
        marks.push(iterations);
    }
    // The loop waits for each mark in turn: one not above the last would
    // never be met, and neither would any checkpoint or report after it.
    debug_assert!(marks.windows(2).all(|w| w[0] < w[1]), "{marks:?}");
    marks
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Sprott's reference values, to ±0.003.
    #[test]
    fn classical_spectrum_matches_reference() {
        let s = lyapunov_spectrum(
            HenonParams::CLASSICAL,
            HenonState::new(0.1, 0.1),
            1000,
            2_000_000,
            20,
        )
        .unwrap();
        assert!(
            (s.exponents[0] - 0.4192).abs() < 0.003,
            "λ1 = {}",
            s.exponents[0]
        );
        assert!(
            (s.exponents[1] + 1.6232).abs() < 0.003,
            "λ2 = {}",
            s.exponents[1]
        );
    }

    #[test]
    fn exponents_sum_to_ln_b() {
        for b in [0.3, 0.2] {
            let params = HenonParams::new(1.4, b).unwrap();
            let s = lyapunov_spectrum(params, HenonState::new(0.1, 0.1), 1000, 100_000, 0).unwrap();
            assert_relative_eq!(s.exponents[0] + s.exponents[1], f64::ln(b), epsilon = 1e-9);
        }
    }

    #[test]
    fn convergence_history_ends_at_the_result() {
        let s = lyapunov_spectrum(
            HenonParams::CLASSICAL,
            HenonState::new(0.1, 0.1),
            100,
            10_000,
            10,
        )
        .unwrap();
        let &(n, l1, l2) = s.convergence.last().unwrap();
        assert_eq!(n, 10_000);
        assert_eq!([l1, l2], s.exponents);
        assert!(s.convergence.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn escaping_orbit_is_reported() {
        let err = lyapunov_spectrum(
            HenonParams::CLASSICAL,
            HenonState::new(3.0, 0.0),
            1000,
            1000,
            0,
        )
        .unwrap_err();
        assert!(matches!(err, AnalysisError::Escapes { .. }));
    }

    #[test]
    fn counts_are_checked() {
        let seed = HenonState::new(0.1, 0.1);
        assert!(lyapunov_spectrum(HenonParams::CLASSICAL, seed, 0, 0, 0).is_err());
        assert!(lyapunov_spectrum(HenonParams::CLASSICAL, seed, 0, MAX_ITERATIONS + 1, 0).is_err());
        assert!(lyapunov_spectrum(HenonParams::CLASSICAL, seed, 0, 10, 1001).is_err());
    }
}

//! Analyses as JSON, CSV or SVG.

use std::fmt::Write as _;

use patrol_core::analysis::BifurcationColumn;
use patrol_core::analysis::predictability::PredictabilityReport;

use super::svg::{Axis, LegendPlacement, Plot, Stroke, palette};
use super::writer::exact;
use super::{Format, Rendered, json};
use crate::domain::analysis::{LyapunovOutput, PredictabilitySpec};
use crate::error::ServiceError;
use crate::wire::analysis::{
    BifurcationColumnWire, BifurcationResponse, ConvergenceWire, FixedFrameWire, HorizonWire,
    LyapunovResponse, PredictabilityCellWire, PredictabilityResponse,
};

/// Accepted value of λ1 for the classical map (Sprott 2003), drawn for
/// reference.
const CLASSICAL_LAMBDA1: f64 = 0.41922;

/// The JSON response.
pub fn lyapunov_response(out: &LyapunovOutput) -> LyapunovResponse {
    let [l1, l2] = out.spectrum.exponents;
    LyapunovResponse {
        exponents: out.spectrum.exponents,
        sum: l1 + l2,
        ln_abs_b: out.params.b.abs().ln(),
        transient: out.transient,
        iterations: out.spectrum.iterations,
        convergence: out
            .spectrum
            .convergence
            .iter()
            .map(|&(n, lambda1, lambda2)| ConvergenceWire {
                n,
                lambda1,
                lambda2,
            })
            .collect(),
        fixed_frame: out.fixed_frame.map(|f| FixedFrameWire {
            exponent: f.exponent,
            steps: f.steps,
        }),
    }
}

/// Renders a Lyapunov result: JSON, CSV of the convergence history
/// (`n,lambda1,lambda2`), or its plot.
///
/// # Errors
/// [`ServiceError::Internal`] for a format analyses do not offer.
pub fn lyapunov(format: Format, out: &LyapunovOutput) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => json(&lyapunov_response(out))?,
        Format::Csv => exact(|s| {
            s.raw(b"n,lambda1,lambda2\n");
            for &(n, l1, l2) in &out.spectrum.convergence {
                let _ = writeln!(s, "{n},{l1},{l2}");
            }
        }),
        Format::Svg => lyapunov_svg(out).into_bytes(),
        _ => {
            return Err(ServiceError::Internal(format!(
                "analyses are not offered as {}",
                format.media_type()
            )));
        }
    };
    Ok(Rendered { format, body })
}

fn lyapunov_svg(out: &LyapunovOutput) -> String {
    let history = &out.spectrum.convergence;
    let [l1, l2] = out.spectrum.exponents;
    let n_max = history.last().map_or(1, |c| c.0).max(10) as f64;
    let values = history.iter().flat_map(|c| [c.1, c.2]).chain([l1, l2, 0.0]);
    let mut plot = Plot::new(
        format!(
            "Lyapunov exponents of the Hénon map (a = {}, b = {})",
            out.params.a, out.params.b
        ),
        Axis::log("iterations n", 1.0, n_max),
        Axis::fit("running estimate (per step)", values),
    )
    // The curves settle on λ1 and λ2 across the whole right-hand side, the
    // reference lines span the frame: no corner is reliably free.
    .legend_placement(LegendPlacement::Clear);
    plot.note(format!(
        "λ1 = {l1:.5}, λ2 = {l2:.5}, λ1 + λ2 = {:.5} (ln |b| = {:.5}) after {} iterations",
        l1 + l2,
        out.params.b.abs().ln(),
        out.spectrum.iterations
    ));
    if let Some(f) = out.fixed_frame {
        plot.note(format!(
            "waypoints in the stationary frame: λ1 = {:.5} over {} steps",
            f.exponent, f.steps
        ));
    }
    let series = |pick: fn(&(u64, f64, f64)) -> f64| -> Vec<[f64; 2]> {
        history.iter().map(|c| [c.0 as f64, pick(c)]).collect()
    };
    plot.hline(0.0, Stroke::solid(palette::INK, 0.8), None);
    if out.params.is_classical() {
        plot.hline(
            CLASSICAL_LAMBDA1,
            Stroke {
                dashed: true,
                ..Stroke::solid(palette::GREEN, 1.0)
            },
            Some("λ1 reference 0.41922"),
        );
    }
    if let Some(f) = out.fixed_frame {
        plot.hline(
            f.exponent,
            Stroke {
                dashed: true,
                ..Stroke::solid(palette::ORANGE, 1.2)
            },
            Some("λ1 in the stationary frame"),
        );
    }
    plot.line(
        series(|c| c.1),
        false,
        Stroke::solid(palette::BLUE, 1.8),
        Some("λ1"),
    );
    plot.line(
        series(|c| c.2),
        false,
        Stroke::solid(palette::RED, 1.8),
        Some("λ2"),
    );
    plot.scatter(series(|c| c.1), palette::BLUE, 3.0, None);
    plot.scatter(series(|c| c.2), palette::RED, 3.0, None);
    plot.render()
}

/// The JSON response.
pub fn bifurcation_response(
    b: f64,
    composite: bool,
    columns: &[BifurcationColumn],
) -> BifurcationResponse {
    BifurcationResponse {
        b,
        composite,
        columns: columns
            .iter()
            .map(|c| BifurcationColumnWire {
                a: c.a,
                values: c.values.clone(),
                escaped: c.escaped,
            })
            .collect(),
    }
}

/// Renders a bifurcation diagram: JSON, CSV rows `a,x` (escaped columns
/// have no rows), or its plot.
///
/// # Errors
/// [`ServiceError::Internal`] for a format analyses do not offer.
pub fn bifurcation(
    format: Format,
    b: f64,
    composite: bool,
    columns: &[BifurcationColumn],
) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => json(&bifurcation_response(b, composite, columns))?,
        Format::Csv => exact(|s| {
            s.raw(b"a,x\n");
            for c in columns {
                for &x in &c.values {
                    let _ = writeln!(s, "{},{x}", c.a);
                }
            }
        }),
        Format::Svg => bifurcation_svg(b, composite, columns).into_bytes(),
        _ => {
            return Err(ServiceError::Internal(format!(
                "analyses are not offered as {}",
                format.media_type()
            )));
        }
    };
    Ok(Rendered { format, body })
}

fn bifurcation_svg(b: f64, composite: bool, columns: &[BifurcationColumn]) -> String {
    let points: Vec<[f64; 2]> = columns
        .iter()
        .flat_map(|c| c.values.iter().map(move |&x| [c.a, x]))
        .collect();
    let escaped = columns.iter().filter(|c| c.escaped).count();
    let mut plot = Plot::new(
        if composite {
            format!("Bifurcation diagram of the composite system (b = {b})")
        } else {
            format!("Bifurcation diagram of the Hénon map (b = {b})")
        },
        Axis::fit("a", columns.iter().map(|c| c.a)),
        Axis::fit(
            if composite {
                "x′ = x̂′ + x̃ (m)"
            } else {
                "x"
            },
            points.iter().map(|p| p[1]),
        ),
    );
    plot.note(format!(
        "{} values of a, {} points; {escaped} columns escaped to infinity",
        columns.len(),
        points.len()
    ));
    plot.scatter(points, palette::BLUE, 1.0, None);
    plot.render()
}

/// The JSON response of a predictability analysis.
pub fn predictability_response(
    spec: &PredictabilitySpec,
    report: &PredictabilityReport,
) -> PredictabilityResponse {
    let seconds = report.mean_step / spec.robot_speed;
    PredictabilityResponse {
        mode: if report.reseed_every.is_some() {
            "keyed"
        } else {
            "paper"
        }
        .to_owned(),
        reseed_every: report.reseed_every,
        mean_step: report.mean_step,
        robot_speed: spec.robot_speed,
        cells: report
            .cells
            .iter()
            .map(|c| {
                let p95 = c.horizon_p95 as f64;
                let max = c.horizon_max as f64;
                PredictabilityCellWire {
                    noise: c.noise,
                    observations: c.observations,
                    trials: c.trials,
                    horizon_waypoints: HorizonWire {
                        mean: c.horizon_mean,
                        p95,
                        max,
                    },
                    horizon_seconds: HorizonWire {
                        mean: c.horizon_mean * seconds,
                        p95: p95 * seconds,
                        max: max * seconds,
                    },
                    lock_rate: c.lock_rate,
                    exact_forecast_rate: c.exact_forecast_rate,
                    phase_found_rate: c.phase_found_rate,
                    bound: c.bound_max,
                }
            })
            .collect(),
    }
}

/// Renders a predictability analysis: JSON, CSV (a row per cell), or the
/// forecast horizon against the observations, a line per noise level.
///
/// # Errors
/// [`ServiceError::Internal`] for a format analyses do not offer.
pub fn predictability(
    format: Format,
    spec: &PredictabilitySpec,
    report: &PredictabilityReport,
) -> Result<Rendered, ServiceError> {
    let response = predictability_response(spec, report);
    let body = match format {
        Format::Json => json(&response)?,
        Format::Csv => exact(|s| {
            s.raw(
                b"noise,observations,trials,horizon_mean,horizon_p95,horizon_max,\
                  horizon_mean_s,horizon_p95_s,horizon_max_s,lock_rate,exact_forecast_rate,\
                  phase_found_rate,bound\n",
            );
            for c in &response.cells {
                let (w, t) = (c.horizon_waypoints, c.horizon_seconds);
                let _ = write!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{},{},",
                    c.noise,
                    c.observations,
                    c.trials,
                    w.mean,
                    w.p95,
                    w.max,
                    t.mean,
                    t.p95,
                    t.max,
                    c.lock_rate,
                    c.exact_forecast_rate,
                    c.phase_found_rate,
                );
                if let Some(b) = c.bound {
                    let _ = write!(s, "{b}");
                }
                s.raw(b"\n");
            }
        }),
        Format::Svg => predictability_svg(spec, &response).into_bytes(),
        _ => {
            return Err(ServiceError::Internal(format!(
                "analyses are not offered as {}",
                format.media_type()
            )));
        }
    };
    Ok(Rendered { format, body })
}

fn predictability_svg(spec: &PredictabilitySpec, r: &PredictabilityResponse) -> String {
    // Log scales: horizons of 0 are drawn at 0.5, below the first tick.
    const FLOOR: f64 = 0.5;
    let n = r.cells.iter().map(|c| c.observations as f64);
    let (n_min, n_max) = n.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let cap = spec.observer.horizon_cap as f64;
    let mut plot = Plot::new(
        match r.reseed_every {
            Some(m) => format!("Forecast horizon of an observer, keyed plan (m = {m})"),
            None => "Forecast horizon of an observer, paper's mode".to_owned(),
        },
        Axis::log("waypoints observed N", n_min / 1.5, n_max * 1.5),
        Axis::log("forecast horizon (waypoints)", FLOOR / 1.5, cap * 1.5),
    );
    let colors = [
        palette::BLUE,
        palette::ORANGE,
        palette::GREEN,
        palette::RED,
        palette::SKY,
        palette::INK,
    ];
    for (i, noise) in spec.observer.noise.iter().enumerate() {
        let color = colors[i % colors.len()];
        let cells: Vec<&PredictabilityCellWire> =
            r.cells.iter().filter(|c| c.noise == *noise).collect();
        let mean: Vec<[f64; 2]> = cells
            .iter()
            .map(|c| [c.observations as f64, c.horizon_waypoints.mean.max(FLOOR)])
            .collect();
        let max: Vec<[f64; 2]> = cells
            .iter()
            .map(|c| [c.observations as f64, c.horizon_waypoints.max.max(FLOOR)])
            .collect();
        let label = format!("σ = {} m: mean (line), max (circles)", noise);
        plot.line(mean.clone(), false, Stroke::solid(color, 2.0), Some(&label));
        plot.markers(max, color, 3.5, true, None);
        plot.markers(mean, color, 2.5, false, None);
    }
    plot.hline(
        cap,
        Stroke {
            dashed: true,
            ..Stroke::solid(palette::INK, 1.0)
        },
        Some("horizon_cap: the whole future scored"),
    );
    if let Some(m) = r.reseed_every {
        plot.hline(
            m as f64,
            Stroke {
                dashed: true,
                ..Stroke::solid(palette::RED, 1.5)
            },
            Some("m: the keyed bound"),
        );
    }
    plot.note(format!(
        "{} trials per point, tolerance {} m; a step is {:.3} m, {:.2} s at {} m/s",
        spec.observer.trials,
        spec.observer.tolerance,
        r.mean_step,
        r.mean_step / r.robot_speed,
        r.robot_speed
    ));
    plot.render()
}

#[cfg(test)]
mod tests {
    use patrol_core::analysis::{FixedFrameEstimate, lyapunov_spectrum};
    use patrol_core::{HenonParams, HenonState};

    use super::*;
    use crate::render::svg::inspect;

    fn output(iterations: u64, checkpoints: usize, fixed: bool) -> LyapunovOutput {
        let params = HenonParams::CLASSICAL;
        let seed = HenonState::new(0.1, 0.1);
        LyapunovOutput {
            spectrum: lyapunov_spectrum(params, seed, 1000, iterations, checkpoints).unwrap(),
            transient: 1000,
            params,
            // The stationary frame's exponent, as measured on the circle.
            fixed_frame: fixed.then_some(FixedFrameEstimate {
                exponent: 0.41835,
                steps: 1_000_000,
            }),
        }
    }

    /// The curves settle on λ1 ≈ 0.42 and λ2 ≈ −1.62 across the right of
    /// the plot, where the corner rule put the legend, over λ1.
    #[test]
    fn the_legend_hides_no_curve_and_no_reference_line() {
        for (iterations, checkpoints, fixed) in [
            (100_000, 20, false),
            (1_000_000, 5, true),
            (50_000, 10, false),
            (200_000, 100, true),
        ] {
            let svg = lyapunov_svg(&output(iterations, checkpoints, fixed));
            let case = format!("{iterations} iterations, {checkpoints} checkpoints");
            assert_eq!(inspect::marks_under_legend(&svg), 0, "{case}");
            // Inside the frame, which keeps its width.
            let [x, y, w, h] = inspect::legend_box(&svg).unwrap();
            let [fx, fy, fw, fh] = inspect::clip_box(&svg).unwrap();
            assert_eq!(fw, 704.0, "{case}");
            assert!(
                x >= fx && x + w <= fx + fw && y >= fy && y + h <= fy + fh,
                "{case}"
            );
        }
    }
}

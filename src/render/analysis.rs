//! Analyses as JSON, CSV or SVG.

use std::fmt::Write as _;

use patrol_core::analysis::BifurcationColumn;

use super::svg::{Axis, Plot, Stroke, palette};
use super::{Format, Rendered, csv_number, json};
use crate::domain::analysis::LyapunovOutput;
use crate::error::ServiceError;
use crate::wire::analysis::{
    BifurcationColumnWire, BifurcationResponse, ConvergenceWire, FixedFrameWire, LyapunovResponse,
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
        Format::Csv => {
            let mut s = String::from("n,lambda1,lambda2\n");
            for &(n, l1, l2) in &out.spectrum.convergence {
                let _ = writeln!(s, "{n},{},{}", csv_number(l1), csv_number(l2));
            }
            s.into_bytes()
        }
        Format::Svg => lyapunov_svg(out).into_bytes(),
        Format::GeoJson | Format::Ndjson => {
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
    );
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
        Format::Csv => {
            let mut s = String::from("a,x\n");
            for c in columns {
                let a = csv_number(c.a);
                for &x in &c.values {
                    let _ = writeln!(s, "{a},{}", csv_number(x));
                }
            }
            s.into_bytes()
        }
        Format::Svg => bifurcation_svg(b, composite, columns).into_bytes(),
        Format::GeoJson | Format::Ndjson => {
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

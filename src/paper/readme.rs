//! `docs/paper/README.md`: a template (`README.template.md`) whose
//! `{{name}}` placeholders are filled from the numbers, so every number in
//! it comes from the same run as the figures.

use super::numbers::{Numbers, PAPER};
use super::{File, PaperError};

const TEMPLATE: &str = include_str!("README.template.md");

/// Fixed decimals.
fn fixed(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

/// A signed percentage with one decimal, `+1.2 %`.
fn percent(relative: f64) -> String {
    format!("{:+.1} %", 100.0 * relative)
}

/// An integer with thousands separated by commas.
pub(super) fn grouped(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Whether a distance is within half the diameter, in words.
fn within(distance: f64, diameter: Option<f64>) -> String {
    match diameter {
        Some(d) if distance <= d / 2.0 => format!("within d/2 = {} m", d / 2.0),
        Some(d) => format!("beyond d/2 = {} m", d / 2.0),
        None => "with no vicinity".to_owned(),
    }
}

fn values(n: &Numbers) -> Vec<(&'static str, String)> {
    let h = &n.henon;
    let lap = &n.spline_lap;
    let rec = &n.recommendation;
    let paper_sum = PAPER.lambda1 + PAPER.lambda2;
    let counts: Vec<String> = n.branches.at.iter().map(|(_, c)| c.to_string()).collect();
    let all_same = counts.windows(2).all(|w| w[0] == w[1]);
    let figure_branches = if n.branches.figure_min == n.branches.figure_max {
        n.branches.figure_min.to_string()
    } else {
        format!("{} to {}", n.branches.figure_min, n.branches.figure_max)
    };

    let mut radius_rows = String::new();
    for r in &lap.switch_radii {
        let ours = if r.switch_radius == lap.switch_radius {
            " (Δs, ours)"
        } else {
            ""
        };
        radius_rows.push_str(&format!(
            "| {}{ours} | {} | {} | {} |\n",
            fixed(r.switch_radius, 3),
            fixed(r.mean_length, 2),
            fixed(r.mean_time, 1),
            fixed(r.mean_speed, 3)
        ));
    }
    // Where the simulated lap time crosses the paper's, if it does.
    let crossing = lap.switch_radii.windows(2).find_map(|w| {
        let (t0, t1) = (
            w[0].mean_time - PAPER.lap_time,
            w[1].mean_time - PAPER.lap_time,
        );
        (t0.signum() != t1.signum()).then(|| {
            let s = t0 / (t0 - t1);
            (
                w[0].switch_radius + s * (w[1].switch_radius - w[0].switch_radius),
                w[0].mean_length + s * (w[1].mean_length - w[0].mean_length),
            )
        })
    });
    let time_match = match crossing {
        Some((radius, length)) => format!(
            "Interpolating the table, a simulated lap of {} s would need a switch radius of about {} m, and that radius gives a lap of about {} m, not {} m.",
            PAPER.lap_time,
            fixed(radius, 3),
            fixed(length, 1),
            PAPER.lap_length
        ),
        None => format!(
            "No radius in the table gives a simulated lap of {} s.",
            PAPER.lap_time
        ),
    };

    let mut sweep_rows = String::new();
    for p in &lap.sweep {
        sweep_rows.push_str(&format!(
            "| {} | {} | {} to {} | {} | {} |\n",
            fixed(p.diameter, 2),
            fixed(p.mean_length, 2),
            fixed(p.min_length, 2),
            fixed(p.max_length, 2),
            fixed(p.mean_time, 1),
            fixed(p.time_at_paper_speed, 1)
        ));
    }

    vec![
        ("paper_lambda1", fixed(PAPER.lambda1, 3)),
        ("paper_lambda1_accepted", fixed(PAPER.lambda1_accepted, 5)),
        ("paper_lambda2", fixed(PAPER.lambda2, 2)),
        ("paper_sum", fixed(paper_sum, 3)),
        ("paper_lambda1_from_sum", fixed(h.ln_b - PAPER.lambda2, 3)),
        ("paper_branches", PAPER.branches.to_string()),
        ("paper_lap_length", fixed(PAPER.lap_length, 2)),
        ("paper_lap_time", fixed(PAPER.lap_time, 2)),
        ("paper_diameter", fixed(PAPER.diameter, 1)),
        ("paper_speed", fixed(PAPER.lap_length / PAPER.lap_time, 4)),
        ("lyapunov_iterations", grouped(h.iterations)),
        ("lyapunov_transient", grouped(h.transient)),
        ("lambda1", fixed(h.lambda1, 5)),
        ("lambda2", fixed(h.lambda2, 5)),
        ("sum", fixed(h.sum, 5)),
        ("ln_b", fixed(h.ln_b, 5)),
        (
            "sum_gap",
            format!("{:.0e}", (h.sum - h.ln_b).abs().max(1e-16)),
        ),
        (
            "lambda1_gap",
            fixed((h.lambda1 - PAPER.lambda1_accepted).abs(), 5),
        ),
        (
            "lambda1_paper_gap",
            format!("{:.1} %", 100.0 * (PAPER.lambda1 / h.lambda1 - 1.0).abs()),
        ),
        (
            "lambda1_paper_side",
            (if PAPER.lambda1 < h.lambda1 {
                "below"
            } else {
                "above"
            })
            .to_owned(),
        ),
        ("fixed_frame", fixed(n.fixed_frame.lambda1, 5)),
        (
            "fixed_frame_gap",
            fixed((n.fixed_frame.lambda1 - h.lambda1).abs(), 5),
        ),
        ("fixed_frame_steps", grouped(n.fixed_frame.steps)),
        (
            "separation",
            format!(
                "{:.0e}",
                patrol_core::analysis::fixed_frame::INITIAL_SEPARATION
            ),
        ),
        (
            "omega_margin",
            format!("{:.1e}", n.trapping_region.image_margin),
        ),
        (
            "margin_points",
            grouped(n.trapping_region.boundary_points as u64),
        ),
        (
            "branches",
            if all_same {
                counts[0].clone()
            } else {
                counts.join(", ")
            },
        ),
        ("branch_counts", counts.join(", ")),
        ("figure_branches", figure_branches),
        ("figure_columns", n.branches.figure_columns.to_string()),
        (
            "figure_points",
            n.branches.figure_points_per_column.to_string(),
        ),
        (
            "period_doubling",
            fixed(0.75 * (1.0 - h.b) * (1.0 - h.b), 4),
        ),
        ("spline_laps", lap.laps.laps.to_string()),
        ("spline_perimeter", fixed(n.spline.perimeter, 3)),
        ("spline_switch_radius", fixed(lap.switch_radius, 4)),
        ("lap_mean", fixed(lap.laps.mean_length, 2)),
        ("lap_min", fixed(lap.laps.min_length, 2)),
        ("lap_max", fixed(lap.laps.max_length, 2)),
        ("lap_relative", percent(lap.relative_to_paper)),
        (
            "lap_relative_words",
            format!(
                "{:.1} % {}",
                100.0 * lap.relative_to_paper.abs(),
                if lap.relative_to_paper > 0.0 {
                    "longer"
                } else {
                    "shorter"
                }
            ),
        ),
        (
            "rec_side",
            (if rec.diameter < PAPER.diameter {
                "below"
            } else {
                "above"
            })
            .to_owned(),
        ),
        ("lap_time", fixed(lap.laps.mean_time, 1)),
        ("lap_speed", fixed(lap.laps.mean_speed, 3)),
        ("lap_at_speed", fixed(lap.time_at_paper_speed, 1)),
        (
            "lap_at_speed_relative",
            percent(lap.time_at_paper_speed / PAPER.lap_time - 1.0),
        ),
        ("switch_radius_rows", radius_rows),
        ("time_match", time_match),
        ("sweep_rows", sweep_rows),
        ("rec_diameter", fixed(rec.diameter, 3)),
        ("rec_lap", fixed(rec.lap_length, 2)),
        ("rec_lap_time", fixed(rec.lap_time, 1)),
        ("rec_relative", percent(rec.relative_error)),
        ("rec_simulated", fixed(rec.simulated_lap_time, 1)),
        ("rec_simulations", rec.simulations.to_string()),
        ("circle_max", fixed(n.circle.max_waypoint_distance, 2)),
        ("circle_laps", n.circle.run.laps.to_string()),
        ("circle_lap", fixed(n.circle.run.mean_length, 2)),
        ("polygon_max", fixed(n.polygon.max_waypoint_distance, 2)),
        (
            "polygon_within",
            within(n.polygon.max_waypoint_distance, n.polygon.diameter),
        ),
        (
            "spline_within",
            within(n.spline.max_waypoint_distance, n.spline.diameter),
        ),
        (
            "polygon_robot_max",
            fixed(n.polygon.run.max_robot_distance, 2),
        ),
        ("polygon_lap", fixed(n.polygon.run.mean_length, 2)),
        ("spline_max", fixed(n.spline.max_waypoint_distance, 2)),
        (
            "spline_robot_max",
            fixed(n.spline.run.max_robot_distance, 2),
        ),
    ]
}

/// Fills the template. Every placeholder must have a value and every value
/// must be used, and every figure the README shows must be one written.
pub fn render(numbers: &Numbers, files: &[File]) -> Result<String, PaperError> {
    let values = values(numbers);
    let mut used = vec![false; values.len()];
    let mut out = String::with_capacity(TEMPLATE.len() + 4096);
    let mut rest = TEMPLATE;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let end = after
            .find("}}")
            .ok_or_else(|| PaperError::new("the README", "an unclosed {{ in the template"))?;
        let name = &after[..end];
        let index = values
            .iter()
            .position(|(k, _)| *k == name)
            .ok_or_else(|| PaperError::new("the README", format!("no value for {{{{{name}}}}}")))?;
        used[index] = true;
        out.push_str(&values[index].1);
        rest = &after[end + 2..];
    }
    out.push_str(rest);
    if let Some(unused) = used.iter().position(|u| !u) {
        return Err(PaperError::new(
            "the README",
            format!("the template never uses {}", values[unused].0),
        ));
    }
    for figure in out.split("](").skip(1).filter_map(|s| s.split(')').next()) {
        if figure.ends_with(".svg") && !files.iter().any(|f| f.name == figure) {
            return Err(PaperError::new(
                "the README",
                format!("it shows {figure}, which is not written"),
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_formatted_for_reading() {
        assert_eq!(grouped(10_000_000), "10,000,000");
        assert_eq!(grouped(999), "999");
        assert_eq!(grouped(1_000), "1,000");
        assert_eq!(percent(0.01246), "+1.2 %");
        assert_eq!(percent(-0.2), "-20.0 %");
        assert_eq!(fixed(0.419_217, 5), "0.41922");
    }
}

//! A fleet's drawings: its simulation on the map, each robot's path in its
//! own colour, and its detection probability along the boundary, as a
//! strip on the map and as curves against arc length, beside the sweep's.

use super::svg::{Axis, Plot, Stroke, palette, stack};
use crate::domain::simulation::{DetectionOutput, FleetSimulationOutput, FleetSimulationSpec};

/// The robots' colours, in fleet order and then again (Okabe & Ito's
/// palette, distinguishable with every common colour vision deficiency).
const ROBOT_COLOURS: [&str; 8] = [
    palette::BLUE,
    palette::ORANGE,
    palette::GREEN,
    palette::RED,
    "#CC79A7",
    palette::SKY,
    "#F0E442",
    palette::INK,
];

/// The fleet on the map: contour, vicinity, each robot's path and start,
/// and where a robot dropped out.
pub fn simulation_svg(spec: &FleetSimulationSpec, out: &FleetSimulationOutput) -> String {
    let shared = &spec.fleet.shared;
    let curve: Vec<[f64; 2]> = shared.curve.polyline().iter().map(|p| [p.x, p.y]).collect();
    let paths: Vec<Vec<[f64; 2]>> = out
        .samples
        .iter()
        .map(|samples| samples.iter().map(|s| [s.x, s.y]).collect())
        .collect();
    let margin = shared.plan.vicinity().diameter().unwrap_or(0.0) / 2.0;
    let extent = || curve.iter().chain(paths.iter().flatten());
    let xs = extent().flat_map(|p| [p[0] - margin, p[0] + margin]);
    let ys = extent().flat_map(|p| [p[1] - margin, p[1] + margin]);
    let k = spec.fleet.robots.len();
    let mut plot = Plot::new(
        format!("Fleet patrol: {k} robots for {:.1} s", out.report.time),
        Axis::fit("x (m)", xs),
        Axis::fit("y (m)", ys),
    )
    .equal_aspect();
    if let Some(c) = &out.report.closest {
        plot.note(format!(
            "closest approach {:.3} m, robots {} and {}, at t = {:.2} s",
            c.distance, spec.fleet.robots[c.robots.0].id, spec.fleet.robots[c.robots.1].id, c.time
        ));
    }
    if let Some(s) = &out.report.separation {
        plot.note(format!(
            "min_separation {} m {}: {} violations",
            s.min_separation,
            if s.kept { "kept" } else { "watched" },
            s.violation_count
        ));
    }
    if let Some(t) = &out.report.surveillance {
        plot.note(format!(
            "team: worst idleness {:.2} s (ideal {:.2} s), mean idleness {:.2} s, {:.1} % watched",
            t.report.worst_idleness,
            t.ideal_worst_idleness,
            t.report.mean_idleness,
            100.0 * t.report.watched_fraction
        ));
    }
    for d in &out.report.dropouts {
        let mut note = format!(
            "{} out at t = {:.1} s",
            spec.fleet.robots[d.robot].id, d.time
        );
        if let Some(settled) = d.settled_at {
            note.push_str(&format!(", spread again by {settled:.1} s"));
        }
        // The first phase after the drop-out that is not re-spreading.
        let from = d.settled_at.unwrap_or(d.time);
        let after = out
            .report
            .phases
            .iter()
            .find(|p| p.start >= from && !p.respreading);
        if let Some(t) = after.and_then(|p| p.surveillance.as_ref()) {
            note.push_str(&format!(
                "; then worst idleness {:.2} s (ideal {:.2} s)",
                t.report.worst_idleness, t.ideal_worst_idleness
            ));
        }
        plot.note(note);
    }
    if let Some(d) = shared.plan.vicinity().diameter() {
        plot.band(
            curve.clone(),
            true,
            d,
            palette::SKY,
            Some(&format!("vicinity (d = {d} m)")),
        );
    }
    plot.line(
        curve,
        true,
        Stroke::solid(palette::GRID, 1.2),
        Some("contour C"),
    );
    let mut dropped_legend = false;
    for (i, (robot, path)) in spec.fleet.robots.iter().zip(paths).enumerate() {
        let colour = ROBOT_COLOURS[i % ROBOT_COLOURS.len()];
        let start = path.first().copied();
        let last = path.last().copied();
        // The legend names the first robots; past them, colours repeat.
        let label = (i < 2 * ROBOT_COLOURS.len()).then(|| format!("robot {}", robot.id));
        plot.line(path, false, Stroke::solid(colour, 1.0), label.as_deref());
        if let Some(start) = start {
            plot.markers(vec![start], colour, 4.0, false, None);
        }
        if let Some(last) = last.filter(|_| out.report.dropouts.iter().any(|d| d.robot == i)) {
            let legend = (!dropped_legend).then_some("where a robot dropped out");
            dropped_legend = true;
            plot.markers(vec![last], colour, 7.0, true, legend);
        }
    }
    plot.render()
}

/// Probability classes of the strip along the contour, from the least.
const CLASSES: [(f64, &str, &str); 4] = [
    (0.25, palette::RED, "detection below 25 %"),
    (0.5, palette::ORANGE, "25 to 50 %"),
    (0.75, palette::SKY, "50 to 75 %"),
    (f64::INFINITY, palette::BLUE, "75 % or more"),
];

/// The detection estimate: the probability as a strip along the contour,
/// and against arc length with its interval beside the sweep's; the
/// sweep's idleness against `tau`.
pub fn detection_svg(out: &DetectionOutput) -> String {
    let e = &out.estimate;
    let points = &e.points;
    // The strip on the map.
    let mut map = Plot::new(
        format!(
            "Detection of a {} s penetration, over {} secrets: weakest point {:.1} %",
            e.tau,
            e.runs,
            100.0 * e.weakest.probability
        ),
        Axis::fit("x (m)", points.iter().map(|p| p.point.x)),
        Axis::fit("y (m)", points.iter().map(|p| p.point.y)),
    )
    .equal_aspect();
    let mut lower = f64::NEG_INFINITY;
    for (upper, colour, label) in CLASSES {
        let class: Vec<[f64; 2]> = points
            .iter()
            .filter(|p| p.probability >= lower.max(0.0) && p.probability < upper)
            .map(|p| [p.point.x, p.point.y])
            .collect();
        if !class.is_empty() {
            map.scatter(class, colour, 3.0, Some(label));
        }
        lower = upper;
    }
    map.markers(
        vec![[e.weakest.point.x, e.weakest.point.y]],
        palette::INK,
        6.0,
        true,
        Some("weakest point"),
    );
    // Against arc length.
    let arc: Vec<f64> = points.iter().map(|p| p.arc_position).collect();
    let mut curves = Plot::new(
        "Detection probability along the boundary",
        Axis::fit("arc length (m)", arc.iter().copied()),
        Axis::fit("probability", [0.0, 1.0]),
    );
    curves.line(
        points
            .iter()
            .map(|p| [p.arc_position, p.interval.0])
            .collect(),
        false,
        Stroke {
            dashed: true,
            ..Stroke::solid(palette::SKY, 1.0)
        },
        Some("95 % interval"),
    );
    curves.line(
        points
            .iter()
            .map(|p| [p.arc_position, p.interval.1])
            .collect(),
        false,
        Stroke {
            dashed: true,
            ..Stroke::solid(palette::SKY, 1.0)
        },
        None,
    );
    curves.line(
        points
            .iter()
            .map(|p| [p.arc_position, p.probability])
            .collect(),
        false,
        Stroke::solid(palette::BLUE, 1.4),
        Some("chaotic fleet"),
    );
    curves.line(
        out.sweep_profile
            .iter()
            .map(|p| [p.arc_position, if p.worst <= e.tau { 1.0 } else { 0.0 }])
            .collect(),
        false,
        Stroke::solid(palette::ORANGE, 1.2),
        Some("deterministic sweep"),
    );
    // The sweep's idleness beside tau.
    let mut idleness = Plot::new(
        "Worst idleness along the boundary",
        Axis::fit("arc length (m)", arc.iter().copied()),
        Axis::fit(
            "seconds",
            out.sweep_profile.iter().map(|p| p.worst).chain([
                0.0,
                1.1 * e.tau,
                out.ideal_worst_idleness,
            ]),
        ),
    );
    idleness.line(
        out.sweep_profile
            .iter()
            .map(|p| [p.arc_position, p.worst])
            .collect(),
        false,
        Stroke::solid(palette::ORANGE, 1.2),
        Some("deterministic sweep"),
    );
    idleness.hline(e.tau, Stroke::solid(palette::INK, 1.0), Some("tau"));
    idleness.hline(
        out.ideal_worst_idleness,
        Stroke {
            dashed: true,
            ..Stroke::solid(palette::GREEN, 1.0)
        },
        Some("ideal (L − 2rk)/(k·v)"),
    );
    idleness.note(format!(
        "chaotic fleet: mean worst idleness {:.2} s, mean idleness {:.2} s over its trials",
        out.mean_worst_idleness, out.mean_idleness
    ));
    stack("Fleet detection probability", &[map, curves, idleness])
}

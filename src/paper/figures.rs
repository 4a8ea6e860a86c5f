//! The paper's figures drawn from our results, one SVG each.

use crate::render::svg::{self, Anchor, Axis, Plot, Stroke, palette};

use super::File;
use super::cases::{self, Diagram, Results, Run};
use super::numbers::PAPER;
use super::readme::grouped;

/// Reference lines: grey, dashed.
const REFERENCE: &str = "#777777";

/// Every figure, in the paper's order.
pub fn render(r: &Results) -> Vec<File> {
    [
        ("fig01-trapping-region.svg", fig1(r)),
        ("fig02-bifurcation.svg", fig2(&r.map_diagram)),
        ("fig06-circle.svg", fig6(&r.circle)),
        ("fig07-composite-bifurcation.svg", fig7(r)),
        ("fig09-polygon.svg", fig9(&r.polygon)),
        ("fig11-lap-length.svg", fig11(r)),
        ("fig12-spline.svg", fig12(&r.spline)),
    ]
    .into_iter()
    .map(|(name, svg)| File {
        name,
        body: svg.into_bytes(),
    })
    .collect()
}

fn closed(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    if let Some(&first) = points.first() {
        points.push(first);
    }
    points
}

fn exact(label: &str, min: f64, max: f64) -> Axis {
    Axis {
        min,
        max,
        label: label.to_owned(),
        log: false,
        integer: false,
    }
}

fn dashed(color: &'static str, width: f64) -> Stroke {
    Stroke {
        dashed: true,
        ..Stroke::solid(color, width)
    }
}

fn fig1(r: &Results) -> String {
    let all = || r.omega.iter().chain(&r.omega_image).chain(&r.attractor);
    let mut plot = Plot::new(
        "Fig. 1: trapping region Ω, its image H(Ω) and the Hénon attractor",
        Axis::fit("x", all().map(|p| p[0])),
        Axis::fit("y", all().map(|p| p[1])),
    )
    .equal_aspect()
    .size(900.0, 480.0);
    plot.note(format!(
        "a = 1.4, b = 0.3. {} points of the orbit of (0.1, 0.1) after {} steps. H(Ω) lies inside Ω, at least {:.1e} from its edge.",
        grouped(r.attractor.len() as u64),
        grouped(cases::LYAPUNOV_TRANSIENT),
        r.omega_margin
    ));
    let vertex = |i: usize| {
        format!(
            "{}({}; {})",
            ["A", "B", "C", "D"][i],
            r.omega[i][0],
            r.omega[i][1]
        )
    };
    plot.note(format!(
        "Ω = ABCD with {}, {}, {}, {}.",
        vertex(0),
        vertex(1),
        vertex(2),
        vertex(3)
    ));
    plot.line(
        closed(r.omega_image.clone()),
        false,
        Stroke::solid(palette::RED, 1.4),
        Some("H(Ω), the image of Ω"),
    );
    plot.line(
        closed(r.omega.clone()),
        false,
        Stroke::solid(palette::BLUE, 1.8),
        Some("Ω = ABCD (Hénon 1976)"),
    );
    plot.scatter_dense(
        r.attractor.clone(),
        palette::INK,
        1.0,
        Some("Hénon attractor"),
    );
    // A above-left, B right, C below-right, D below-left.
    let offsets = [
        ([-6.0, -4.0], Anchor::End),
        ([7.0, 0.0], Anchor::Start),
        ([6.0, 14.0], Anchor::Start),
        ([-6.0, 14.0], Anchor::End),
    ];
    for ((name, p), (offset, anchor)) in ["A", "B", "C", "D"].iter().zip(&r.omega).zip(offsets) {
        plot.text(*p, *name, offset, anchor);
    }
    plot.render()
}

fn diagram_note(d: &Diagram, what: &str) -> String {
    format!(
        "{} values of a from {} to {}, {} iterates each {what}after {} steps from (0.1, 0.1); {} escaped",
        grouped(d.spec.columns),
        d.spec.a_min,
        d.spec.a_max,
        d.spec.points,
        grouped(d.spec.transient),
        d.escaped()
    )
}

fn fig2(d: &Diagram) -> String {
    let points = d.points();
    let mut plot = Plot::new(
        "Fig. 2: bifurcation diagram of the Hénon map, x against a (b = 0.3)",
        exact("a", -0.02, 1.42),
        Axis::fit("x", points.iter().map(|p| p[1])),
    )
    .size(960.0, 640.0);
    plot.note(diagram_note(d, ""));
    plot.scatter_dense(points, palette::INK, 1.0, Some("x after the transient"));
    plot.render()
}

fn fig7(r: &Results) -> String {
    let d = &r.composite_diagram;
    let points = d.points();
    let mut plot = Plot::new(
        "Fig. 7: bifurcation diagram of the composite system on the circle, x′ against a (b = 0.3)",
        exact("a", -0.02, 1.42),
        Axis::fit("x′ = x̂′ + x (m)", points.iter().map(|p| p[1])),
    )
    .size(960.0, 640.0);
    plot.note(diagram_note(d, "(three laps of p = 40) "));
    let (lo, hi) = r.figure_branches;
    let branches = if lo == hi {
        format!("{lo}")
    } else {
        format!("{lo} to {hi}")
    };
    plot.note(format!(
        "Circle R = 5 m, p = 40, θ′0 = 0, no adaptation. {branches} branches in every column with a ≤ 0.3 (the paper: {}).",
        PAPER.branches
    ));
    plot.scatter_dense(points, palette::INK, 1.0, Some("x′ after the transient"));
    plot.render()
}

/// A map of a robot case: vicinity band, contour, waypoints, robot path.
fn map(title: &str, run: &Run, notes: &[String]) -> String {
    let curve: Vec<[f64; 2]> = run
        .case
        .contour
        .polyline()
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    let all = || curve.iter().chain(&run.waypoints).chain(&run.path);
    let pad = 0.3;
    let mut plot = Plot::new(
        title,
        Axis::fit("x (m)", all().flat_map(|p| [p[0] - pad, p[0] + pad])),
        Axis::fit("y (m)", all().flat_map(|p| [p[1] - pad, p[1] + pad])),
    )
    .equal_aspect()
    .size(800.0, 800.0);
    for note in notes {
        plot.note(note.clone());
    }
    if let Some(d) = run.case.vicinity.diameter() {
        plot.band(
            curve.clone(),
            true,
            d,
            palette::SKY,
            Some(&format!("vicinity, d = {d} m")),
        );
    }
    plot.line(
        curve,
        true,
        Stroke::solid(palette::INK, 1.4),
        Some("contour C"),
    );
    plot.line(
        run.path.clone(),
        false,
        Stroke {
            opacity: 0.85,
            ..Stroke::solid(palette::BLUE, 1.0)
        },
        Some("robot path"),
    );
    plot.markers(
        run.waypoints.clone(),
        palette::RED,
        1.8,
        false,
        Some("waypoints"),
    );
    if let Some(&start) = run.path.first() {
        plot.markers(vec![start], palette::GREEN, 5.0, true, Some("robot start"));
    }
    plot.render()
}

fn robot_note(run: &Run) -> String {
    let gains = run.case.robot.gains();
    format!(
        "k1 = {}, k2 = {}, switch radius {:.3} m, RK4 at {} s. {} laps: {:.2} m and {:.1} s a lap on average.",
        gains.k1(),
        gains.k2(),
        run.case.robot.switch_radius(),
        run.case.robot.dt(),
        run.laps.laps,
        run.laps.mean_length,
        run.laps.mean_time
    )
}

fn fig6(run: &Run) -> String {
    map(
        "Fig. 6: the circle, its waypoints and the robot's path",
        run,
        &[
            format!(
                "R = 5 m, p = 40, centre (0, 0), θ′0 = 0, no adaptation: waypoints up to {:.2} m from the circle.",
                run.containment.max_distance_to_curve
            ),
            robot_note(run),
        ],
    )
}

fn fig9(run: &Run) -> String {
    map(
        "Fig. 9: the concave polygon, its vicinity, waypoints and the robot's path",
        run,
        &[
            format!(
                "Vertices (−4, −4), (−2, 4), (4, 4), (2, 2), (4, 0); p = {}; d = 1.6 m with eq. (10).",
                run.case.sampled.len(),
            ),
            format!(
                "Waypoints up to {:.2} m from C, the robot up to {:.2} m.",
                run.containment.max_distance_to_curve, run.laps.max_distance_from_contour
            ),
            robot_note(run),
        ],
    )
}

fn fig12(run: &Run) -> String {
    map(
        "Fig. 12: the spline, its vicinity, waypoints and the robot's path",
        run,
        &[
            format!(
                "Natural cubic spline through (1, 1), (2, 1), (5, 2), (3, 5), (1, 5), (2, 3); p = {}.",
                run.case.sampled.len(),
            ),
            format!(
                "d = 0.6 m with eq. (10): waypoints up to {:.2} m from C, the robot up to {:.2} m.",
                run.containment.max_distance_to_curve, run.laps.max_distance_from_contour
            ),
            robot_note(run),
        ],
    )
}

fn fig11(r: &Results) -> String {
    let d_axis = || exact("vicinity diameter d (m)", 0.16, 1.04);
    let series = |pick: fn(&patrol_core::robot::SweepPoint) -> f64| -> Vec<[f64; 2]> {
        r.sweep.iter().map(|p| [p.diameter, pick(p)]).collect()
    };
    let mean = series(|p| p.laps.mean_length);
    let lows = series(|p| p.laps.min_length);
    let highs = series(|p| p.laps.max_length);
    let wanted = cases::TARGET_SPEED * cases::TARGET_LAP_TIME;
    let lengths = lows
        .iter()
        .chain(&highs)
        .map(|p| p[1])
        .chain([PAPER.lap_length, wanted]);
    let mut top = Plot::new(
        "Fig. 11: lap length against the vicinity diameter (the spline of Fig. 10)",
        d_axis(),
        Axis::fit("lap length (m)", lengths),
    )
    .size(800.0, 520.0);
    top.note(format!(
        "p = 220, eq. (10), k1 = 1.5, k2 = 2.5, switch radius {:.3} m; {} laps from (0.1, 0.1) at each d.",
        r.spline.case.robot.switch_radius(),
        cases::SPLINE_LAPS,
    ));
    top.note(format!(
        "At d = 0.6: {:.2} m on average, single laps from {:.2} to {:.2} m (the paper: {} m).",
        r.spline_lap.mean_length,
        r.spline_lap.min_length,
        r.spline_lap.max_length,
        PAPER.lap_length
    ));
    top.vline(0.6, dashed(REFERENCE, 0.8), None);
    top.hline(
        wanted,
        dashed(REFERENCE, 1.2),
        Some("0.3 m/s × 240 s = 72 m"),
    );
    top.line(
        lows,
        false,
        Stroke {
            opacity: 0.6,
            ..Stroke::solid(palette::SKY, 1.0)
        },
        Some("shortest and longest lap"),
    );
    top.line(
        highs,
        false,
        Stroke {
            opacity: 0.6,
            ..Stroke::solid(palette::SKY, 1.0)
        },
        None,
    );
    top.line(
        mean.clone(),
        false,
        Stroke::solid(palette::BLUE, 1.8),
        Some("mean lap length (ours)"),
    );
    top.markers(mean, palette::BLUE, 2.5, false, None);
    top.markers(
        vec![[0.6, r.spline_lap.mean_length]],
        palette::ORANGE,
        5.0,
        false,
        Some("ours at d = 0.6"),
    );
    top.markers(
        vec![[PAPER.diameter, PAPER.lap_length]],
        palette::RED,
        6.0,
        true,
        Some("the paper at d = 0.6: 73.13 m"),
    );

    let simulated = series(|p| p.laps.mean_time);
    let at_speed = series(|p| p.laps.mean_length / cases::TARGET_SPEED);
    let rec = &r.recommendation;
    let times = simulated
        .iter()
        .chain(&at_speed)
        .map(|p| p[1])
        .chain([PAPER.lap_time]);
    let mut bottom = Plot::new(
        "Lap time against the vicinity diameter",
        d_axis(),
        Axis::fit("lap time (s)", times),
    )
    .size(800.0, 480.0);
    bottom.note(format!(
        "For 240 s at 0.3 m/s the sweep recommends d = {:.3} m (lap {:.2} m); the simulated robot laps it in {:.1} s.",
        rec.diameter, rec.lap_length, rec.simulated_lap_time
    ));
    bottom.vline(
        rec.diameter,
        dashed(palette::ORANGE, 1.2),
        Some("recommended d for 240 s at 0.3 m/s"),
    );
    bottom.vline(0.6, dashed(REFERENCE, 0.8), None);
    bottom.hline(
        cases::TARGET_LAP_TIME,
        dashed(REFERENCE, 1.2),
        Some("240 s wanted"),
    );
    bottom.line(
        at_speed.clone(),
        false,
        Stroke::solid(palette::GREEN, 1.8),
        Some("lap length / 0.3 m/s (the paper's way)"),
    );
    bottom.markers(at_speed, palette::GREEN, 2.5, false, None);
    bottom.line(
        simulated.clone(),
        false,
        Stroke::solid(palette::BLUE, 1.8),
        Some("simulated lap time (ours)"),
    );
    bottom.markers(simulated, palette::BLUE, 2.5, false, None);
    bottom.markers(
        vec![[PAPER.diameter, PAPER.lap_time]],
        palette::RED,
        6.0,
        true,
        Some("the paper at d = 0.6: 243.18 s"),
    );
    svg::stack(
        "Fig. 11: lap length and lap time against the vicinity diameter",
        &[top, bottom],
    )
}

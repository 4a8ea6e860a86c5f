//! Simulations, surveillance analyses and vicinity sweeps as JSON, GeoJSON,
//! CSV or SVG.

use std::fmt::Write as _;

use patrol_core::Adaptation;
use patrol_core::contour::ContourSample;
use patrol_core::robot::{
    LapMetrics, LapSummary, Pose, RobotSample, SimulationReport, SurveillanceReport, SweepPoint,
};
use serde::Serialize;

use super::svg::{Anchor, Axis, LegendPlacement, Plot, Stroke, palette, stack};
use super::writer::{Each, exact};
use super::{Format, Rendered, json};
use crate::domain::simulation::{
    SimulationOutput, SimulationSpec, SurveillanceOutput, SweepOutput,
};
use crate::error::ServiceError;
use crate::wire::plan::{SampledContourWire, WaypointWire};
use crate::wire::simulation::{
    BoundaryIdlenessWire, LapSummaryWire, LapWire, PoseWire, RecommendationWire, RobotSampleWire,
    RunReportWire, SimulationEndWire, SimulationResponse, SurveillanceReportWire,
    SurveillanceResponse, SweepPointWire, VicinitySweepResponse,
};

impl From<&RobotSample> for RobotSampleWire {
    fn from(s: &RobotSample) -> Self {
        Self {
            t: s.t,
            x: s.x,
            y: s.y,
            theta: s.theta,
            v: s.v,
            omega: s.omega,
            target_index: s.target_index,
            omega_left: s.wheels.map(|w| w.left),
            omega_right: s.wheels.map(|w| w.right),
        }
    }
}

impl From<&LapMetrics> for LapWire {
    fn from(l: &LapMetrics) -> Self {
        Self {
            lap: l.lap,
            start_time: l.start_time,
            end_time: l.end_time,
            time: l.time,
            length: l.length,
            mean_speed: l.mean_speed,
            max_distance_from_contour: l.max_distance_from_contour,
            coverage: l.coverage,
        }
    }
}

impl From<&LapSummary> for LapSummaryWire {
    fn from(s: &LapSummary) -> Self {
        Self {
            laps: s.laps,
            total_length: s.total_length,
            total_time: s.total_time,
            mean_length: s.mean_length,
            mean_time: s.mean_time,
            mean_speed: s.mean_speed,
            min_length: s.min_length,
            max_length: s.max_length,
            max_distance_from_contour: s.max_distance_from_contour,
            mean_coverage: s.mean_coverage,
        }
    }
}

impl From<&SurveillanceReport> for SurveillanceReportWire {
    fn from(r: &SurveillanceReport) -> Self {
        Self {
            sensor_range: r.sensor_range,
            boundary_points: r.boundary_points,
            time: r.time,
            watched_fraction: r.watched_fraction,
            worst_idleness: r.worst_idleness,
            mean_idleness: r.mean_idleness,
        }
    }
}

impl From<Pose> for PoseWire {
    fn from(p: Pose) -> Self {
        Self {
            x: p.x,
            y: p.y,
            theta: p.theta,
        }
    }
}

/// Where a run ended, as sent.
pub fn run_report(report: &SimulationReport, output_interval: f64) -> RunReportWire {
    RunReportWire {
        steps: report.steps,
        time: report.time,
        waypoints_reached: report.waypoints_reached,
        path_length: report.path_length,
        pose: PoseWire::from(report.pose),
        output_interval,
        surveillance: report
            .surveillance
            .as_ref()
            .map(SurveillanceReportWire::from),
    }
}

/// The last line of a stream that ran to its end.
pub fn stream_end(
    laps: &[LapMetrics],
    summary: Option<&LapSummary>,
    report: &SimulationReport,
    output_interval: f64,
) -> SimulationEndWire {
    SimulationEndWire {
        laps: laps.iter().map(LapWire::from).collect(),
        summary: summary.map(LapSummaryWire::from),
        report: run_report(report, output_interval),
    }
}

/// The JSON response: the core's numbers, unchanged.
pub fn response(spec: &SimulationSpec, out: &SimulationOutput) -> SimulationResponse {
    let contour = spec.simulation.plan().contour();
    SimulationResponse {
        samples: out.samples.iter().map(RobotSampleWire::from).collect(),
        laps: out.laps.iter().map(LapWire::from).collect(),
        summary: out.summary.as_ref().map(LapSummaryWire::from),
        report: run_report(&out.report, out.output_interval),
        waypoints: out.waypoints.iter().map(WaypointWire::from).collect(),
        contour: SampledContourWire {
            samples: contour.len() as u64,
            perimeter: contour.perimeter(),
            points: contour
                .samples()
                .iter()
                .map(|s| [s.point.x, s.point.y])
                .collect(),
        },
    }
}

/// [`SimulationResponse`] borrowing the output: its states, laps, waypoints
/// and contour samples become wire values one at a time as they are
/// written. A test holds its bytes equal to the wire type's.
#[derive(Serialize)]
struct SimulationBody<'a> {
    samples: Each<'a, RobotSample, RobotSampleWire>,
    laps: Each<'a, LapMetrics, LapWire>,
    summary: Option<LapSummaryWire>,
    report: RunReportWire,
    waypoints: Each<'a, patrol_core::Waypoint, WaypointWire>,
    contour: ContourBody<'a>,
}

/// [`SampledContourWire`] borrowing the contour.
#[derive(Serialize)]
struct ContourBody<'a> {
    samples: u64,
    perimeter: f64,
    points: Each<'a, ContourSample, [f64; 2]>,
}

impl<'a> SimulationBody<'a> {
    fn new(spec: &'a SimulationSpec, out: &'a SimulationOutput) -> Self {
        let contour = spec.simulation.plan().contour();
        Self {
            samples: Each::new(&out.samples, |s| RobotSampleWire::from(s)),
            laps: Each::new(&out.laps, |l| LapWire::from(l)),
            summary: out.summary.as_ref().map(LapSummaryWire::from),
            report: run_report(&out.report, out.output_interval),
            waypoints: Each::new(&out.waypoints, |w| WaypointWire::from(w)),
            contour: ContourBody {
                samples: contour.len() as u64,
                perimeter: contour.perimeter(),
                points: Each::new(contour.samples(), |s| [s.point.x, s.point.y]),
            },
        }
    }
}

fn not_offered(what: &str, format: Format) -> ServiceError {
    ServiceError::Internal(format!("{what} are not offered as {}", format.media_type()))
}

/// Renders a finished simulation.
///
/// # Errors
/// [`ServiceError::Internal`] for a format simulations do not offer.
pub fn simulation(
    format: Format,
    spec: &SimulationSpec,
    out: &SimulationOutput,
) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => json(&SimulationBody::new(spec, out))?,
        Format::GeoJson => super::geojson::simulation(spec, out)?,
        Format::Csv => csv(&out.samples),
        Format::Svg => svg(spec, out).into_bytes(),
        Format::Mcap => {
            let plan = spec.simulation.plan();
            let yaws = super::export::headings(&out.waypoints, None);
            let run = super::export::Run {
                route: super::export::Route {
                    waypoints: &out.waypoints,
                    yaws: &yaws,
                    contour: plan.contour(),
                    vicinity_diameter: plan.vicinity().diameter(),
                    frame: spec.frame.as_ref(),
                },
                samples: &out.samples,
            };
            super::mcap::simulation(&run, &spec.export)?
        }
        _ => return Err(not_offered("simulation responses", format)),
    };
    Ok(Rendered { format, body })
}

/// `t,x,y,theta,v,omega,target_index`, one row per sampled state, with
/// `omega_left,omega_right` after them when the wheel geometry is given.
pub fn csv(samples: &[RobotSample]) -> Vec<u8> {
    let wheels = samples.first().is_some_and(|s| s.wheels.is_some());
    exact(|s| {
        s.raw(b"t,x,y,theta,v,omega,target_index");
        s.raw(if wheels {
            b",omega_left,omega_right\n"
        } else {
            b"\n"
        });
        for r in samples {
            let _ = write!(
                s,
                "{},{},{},{},{},{},{}",
                r.t, r.x, r.y, r.theta, r.v, r.omega, r.target_index
            );
            if let Some(w) = r.wheels {
                let _ = write!(s, ",{},{}", w.left, w.right);
            }
            s.raw(b"\n");
        }
    })
}

/// The patrol on a map: contour, vicinity band, the waypoints reached and
/// the robot's path.
pub fn svg(spec: &SimulationSpec, out: &SimulationOutput) -> String {
    let plan = spec.simulation.plan();
    let contour = plan.contour();
    let curve: Vec<[f64; 2]> = spec.curve.polyline().iter().map(|p| [p.x, p.y]).collect();
    let waypoints: Vec<[f64; 2]> = out.waypoints.iter().map(|w| [w.x, w.y]).collect();
    let path: Vec<[f64; 2]> = out.samples.iter().map(|s| [s.x, s.y]).collect();
    let margin = plan.vicinity().diameter().unwrap_or(0.0) / 2.0;
    let extent = || curve.iter().chain(&waypoints).chain(&path);
    let xs = extent().flat_map(|p| [p[0] - margin, p[0] + margin]);
    let ys = extent().flat_map(|p| [p[1] - margin, p[1] + margin]);
    let report = &out.report;
    let mut plot = Plot::new(
        format!(
            "Robot patrol: {} waypoints reached in {:.1} s",
            report.waypoints_reached, report.time
        ),
        Axis::fit("x (m)", xs),
        Axis::fit("y (m)", ys),
    )
    .equal_aspect();
    let adaptation = match plan.vicinity().adaptation() {
        Adaptation::None => "none".to_owned(),
        Adaptation::Fit { diameter } => format!("fit, d = {diameter} m"),
        Adaptation::Paper { diameter } => format!("paper eq. (10), d = {diameter} m"),
    };
    let gains = spec.simulation.params().gains();
    plot.note(format!(
        "{} samples per lap, perimeter {:.3} m; adaptation {adaptation}; k1 = {}, k2 = {}; path {:.3} m",
        contour.len(),
        contour.perimeter(),
        gains.k1(),
        gains.k2(),
        report.path_length
    ));
    if let Some(s) = &out.summary {
        plot.note(format!(
            "{} laps: mean length {:.3} m, mean time {:.2} s, mean speed {:.3} m/s, at most {:.3} m from the contour",
            s.laps, s.mean_length, s.mean_time, s.mean_speed, s.max_distance_from_contour
        ));
    }
    if let Some(d) = plan.vicinity().diameter() {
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
        Stroke::solid(palette::INK, 1.2),
        Some("contour C"),
    );
    plot.scatter(waypoints, palette::RED, 3.0, Some("waypoints reached"));
    plot.line(
        path,
        false,
        Stroke::solid(palette::BLUE, 1.0),
        Some("robot path"),
    );
    plot.render()
}

fn sweep_point(p: &SweepPoint, mean_speed: Option<f64>) -> SweepPointWire {
    SweepPointWire {
        diameter: p.diameter,
        lap_length: p.laps.mean_length,
        lap_time: mean_speed.map(|v| p.laps.mean_length / v),
        simulated_lap_time: p.laps.mean_time,
        simulated_mean_speed: p.laps.mean_speed,
        max_distance_from_contour: p.laps.max_distance_from_contour,
    }
}

/// The JSON response of a sweep.
pub fn sweep_response(out: &SweepOutput) -> VicinitySweepResponse {
    VicinitySweepResponse {
        laps: out.laps,
        mean_speed: out.mean_speed,
        points: out
            .points
            .iter()
            .map(|p| sweep_point(p, out.mean_speed))
            .collect(),
        recommendation: out
            .recommendation
            .as_ref()
            .zip(out.target_lap_time)
            .map(|(r, target)| RecommendationWire {
                diameter: r.diameter,
                lap_length: r.lap_length,
                lap_time: r.lap_time,
                relative_error: r.relative_error,
                simulated_lap_time: r.simulated_lap_time,
                target_lap_time: target,
                evaluations: r
                    .evaluations
                    .iter()
                    .map(|p| sweep_point(p, out.mean_speed))
                    .collect(),
            }),
    }
}

/// Renders a sweep: JSON; CSV with one row per simulated diameter
/// (`kind` is `sweep`, or `search` and `recommended` for the search's
/// evaluations); or two plots, lap length and lap time against d, the
/// recommendation marked.
///
/// # Errors
/// [`ServiceError::Internal`] for a format analyses do not offer.
pub fn sweep(format: Format, out: &SweepOutput) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => json(&sweep_response(out))?,
        Format::Csv => sweep_csv(out),
        Format::Svg => sweep_svg(out).into_bytes(),
        _ => return Err(not_offered("analyses", format)),
    };
    Ok(Rendered { format, body })
}

fn sweep_csv(out: &SweepOutput) -> Vec<u8> {
    exact(|s| {
        s.raw(b"kind,diameter,lap_length,lap_time,simulated_lap_time,simulated_mean_speed,max_distance_from_contour\n");
        let mut row = |kind: &str, p: &SweepPoint| {
            let w = sweep_point(p, out.mean_speed);
            let _ = write!(s, "{kind},{},{},", w.diameter, w.lap_length);
            if let Some(t) = w.lap_time {
                let _ = write!(s, "{t}");
            }
            let _ = writeln!(
                s,
                ",{},{},{}",
                w.simulated_lap_time, w.simulated_mean_speed, w.max_distance_from_contour
            );
        };
        for p in &out.points {
            row("sweep", p);
        }
        if let Some(r) = &out.recommendation {
            for p in &r.evaluations {
                let chosen = p.diameter == r.diameter && p.laps.mean_length == r.lap_length;
                row(if chosen { "recommended" } else { "search" }, p);
            }
        }
    })
}

fn sweep_svg(out: &SweepOutput) -> String {
    let diameters = out
        .points
        .iter()
        .chain(out.recommendation.iter().flat_map(|r| &r.evaluations))
        .map(|p| p.diameter);
    let x_axis = Axis::fit("vicinity diameter d (m)", diameters);
    let series = |pick: &dyn Fn(&SweepPoint) -> f64| -> Vec<[f64; 2]> {
        out.points.iter().map(|p| [p.diameter, pick(p)]).collect()
    };
    let lengths = series(&|p| p.laps.mean_length);
    let simulated = series(&|p| p.laps.mean_time);
    let at_speed = out.mean_speed.map(|v| series(&|p| p.laps.mean_length / v));
    let rec = out.recommendation.as_ref();

    let title = format!(
        "Vicinity sweep: lap length and lap time against d ({} laps per diameter)",
        out.laps
    );
    let mut top = Plot::new(
        title.clone(),
        x_axis.clone(),
        Axis::fit(
            "mean lap length (m)",
            lengths
                .iter()
                .map(|p| p[1])
                .chain(rec.map(|r| r.lap_length)),
        ),
    )
    .size(800.0, 420.0);
    match (rec, out.target_lap_time, out.mean_speed) {
        (Some(r), Some(target), Some(v)) => {
            top.note(format!(
                "recommended d = {:.4} m: a lap of {:.3} m, {:.2} s at {v} m/s (target {target} s, error {:+.2} %)",
                r.diameter,
                r.lap_length,
                r.lap_time,
                100.0 * r.relative_error
            ));
            top.note(format!(
                "the simulated robot itself takes {:.2} s a lap there; {} diameters simulated by the search",
                r.simulated_lap_time,
                r.evaluations.len()
            ));
        }
        _ => top.note(format!("{} diameters simulated", out.points.len())),
    }
    top.line(
        lengths.clone(),
        false,
        Stroke::solid(palette::BLUE, 1.8),
        Some("lap length"),
    );
    top.scatter(lengths, palette::BLUE, 4.0, None);

    let times = simulated
        .iter()
        .chain(at_speed.iter().flatten())
        .map(|p| p[1])
        .chain(out.target_lap_time)
        .chain(rec.map(|r| r.lap_time));
    let mut bottom = Plot::new(
        "lap time against d",
        x_axis,
        Axis::fit("mean lap time (s)", times),
    )
    .size(800.0, 420.0);
    if let (Some(points), Some(v)) = (at_speed, out.mean_speed) {
        bottom.line(
            points.clone(),
            false,
            Stroke::solid(palette::GREEN, 1.8),
            Some(&format!("lap length / {v} m/s")),
        );
        bottom.scatter(points, palette::GREEN, 4.0, None);
    }
    bottom.line(
        simulated.clone(),
        false,
        Stroke::solid(palette::ORANGE, 1.8),
        Some("simulated robot"),
    );
    bottom.scatter(simulated, palette::ORANGE, 4.0, None);
    if let Some(target) = out.target_lap_time {
        bottom.hline(
            target,
            Stroke {
                dashed: true,
                ..Stroke::solid(palette::INK, 1.0)
            },
            Some(&format!("target {target} s")),
        );
    }
    if let Some(r) = rec {
        let marker = Stroke {
            dashed: true,
            ..Stroke::solid(palette::RED, 1.2)
        };
        let label = format!("recommended d = {:.4} m", r.diameter);
        top.vline(r.diameter, marker, Some(&label));
        top.markers(
            vec![[r.diameter, r.lap_length]],
            palette::RED,
            5.0,
            false,
            None,
        );
        bottom.vline(r.diameter, marker, Some(&label));
        bottom.markers(
            vec![[r.diameter, r.lap_time]],
            palette::RED,
            5.0,
            false,
            None,
        );
    }
    stack(&title, &[top, bottom])
}

/// The JSON response of a surveillance analysis.
pub fn surveillance_response(out: &SurveillanceOutput) -> SurveillanceResponse {
    SurveillanceResponse {
        surveillance: SurveillanceReportWire::from(&out.surveillance),
        laps: out.laps.iter().map(LapWire::from).collect(),
        summary: out.summary.as_ref().map(LapSummaryWire::from),
        profile: out.lists_profile.then(|| {
            out.profile
                .iter()
                .map(|p| BoundaryIdlenessWire {
                    arc_position: p.arc_position,
                    x: p.point.x,
                    y: p.point.y,
                    worst_idleness: p.worst,
                    mean_idleness: p.mean,
                })
                .collect()
        }),
    }
}

/// Renders a surveillance analysis: JSON; CSV rows
/// `lap,start_time,end_time,time,length,coverage`; or a plot of the worst
/// and mean idleness (s) against each lap's time, the lap's coverage above
/// its point.
///
/// # Errors
/// [`ServiceError::Internal`] for a format analyses do not offer.
pub fn surveillance(format: Format, out: &SurveillanceOutput) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => json(&surveillance_response(out))?,
        Format::Csv => exact(|s| {
            s.raw(b"lap,start_time,end_time,time,length,coverage\n");
            for l in &out.laps {
                let _ = write!(
                    s,
                    "{},{},{},{},{},",
                    l.lap, l.start_time, l.end_time, l.time, l.length
                );
                if let Some(c) = l.coverage {
                    let _ = write!(s, "{c}");
                }
                s.raw(b"\n");
            }
        }),
        Format::Svg => surveillance_svg(out).into_bytes(),
        _ => return Err(not_offered("analyses", format)),
    };
    Ok(Rendered { format, body })
}

/// Two panels: each boundary point's worst and mean idleness against its
/// arc-length position, then the run's idleness against each lap's time.
fn surveillance_svg(out: &SurveillanceOutput) -> String {
    let r = &out.surveillance;
    let title = format!(
        "Boundary surveillance: sensor range {} m, {} boundary points",
        r.sensor_range, r.boundary_points
    );
    if out.profile.is_empty() {
        return laps_panel(out).render();
    }
    stack(&title, &[idleness_along_the_boundary(out), laps_panel(out)])
}

/// Worst and mean idleness of each boundary point against its position
/// along the contour.
fn idleness_along_the_boundary(out: &SurveillanceOutput) -> Plot {
    let r = &out.surveillance;
    let worst: Vec<[f64; 2]> = out
        .profile
        .iter()
        .map(|p| [p.arc_position, p.worst])
        .collect();
    let mean: Vec<[f64; 2]> = out
        .profile
        .iter()
        .map(|p| [p.arc_position, p.mean])
        .collect();
    let mut plot = Plot::new(
        "Idleness along the boundary".to_owned(),
        Axis::fit(
            "position along the contour from its start (m)",
            worst.iter().map(|p| p[0]),
        ),
        Axis::fit("idleness (s)", worst.iter().map(|p| p[1]).chain([0.0])),
    )
    .legend_placement(LegendPlacement::Clear);
    let (at, _) = out.profile.iter().map(|p| (p.arc_position, p.worst)).fold(
        (0.0, f64::NEG_INFINITY),
        |best, p| {
            if p.1 > best.1 { p } else { best }
        },
    );
    plot.note(format!(
        "longest unseen: {:.2} s, at {:.2} m along the contour; never seen: {:.1} % of the points",
        r.worst_idleness,
        at,
        100.0 * (1.0 - r.watched_fraction)
    ));
    plot.line(
        worst,
        false,
        Stroke::solid(palette::RED, 1.5),
        Some("worst idleness: the longest each point went unseen"),
    );
    plot.line(
        mean,
        false,
        Stroke::solid(palette::GREEN, 1.5),
        Some("mean idleness of each point over the run"),
    );
    plot
}

/// The run's idleness against each lap's time, the lap's coverage above its
/// point.
fn laps_panel(out: &SurveillanceOutput) -> Plot {
    let r = &out.surveillance;
    let lap_times: Vec<[f64; 2]> = out.laps.iter().map(|l| [l.lap as f64, l.time]).collect();
    let mut plot = Plot::new(
        format!(
            "Boundary surveillance: sensor range {} m, {} boundary points",
            r.sensor_range, r.boundary_points
        ),
        Axis::counts("lap", out.laps.iter().map(|l| l.lap)),
        Axis::fit(
            "time (s)",
            lap_times
                .iter()
                .map(|p| p[1])
                .chain([0.0, r.worst_idleness, r.mean_idleness]),
        ),
    )
    .legend_placement(LegendPlacement::Clear);
    plot.note(format!(
        "over {:.1} s: {:.1} % of the boundary watched; worst idleness {:.2} s, mean idleness {:.2} s",
        r.time,
        100.0 * r.watched_fraction,
        r.worst_idleness,
        r.mean_idleness
    ));
    let coverage: Vec<f64> = out.laps.iter().filter_map(|l| l.coverage).collect();
    match &out.summary {
        Some(s) if s.mean_time > 0.0 => {
            let (lo, hi) = coverage
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &c| {
                    (lo.min(c), hi.max(c))
                });
            plot.note(format!(
                "worst idleness {:.2} mean laps ({:.2} s a lap); coverage of the lap (above each point) {}",
                r.worst_idleness / s.mean_time,
                s.mean_time,
                if coverage.is_empty() {
                    "not measured".to_owned()
                } else if lo == hi {
                    format!("{:.1} % every lap", 100.0 * lo)
                } else {
                    format!("{:.1} to {:.1} %", 100.0 * lo, 100.0 * hi)
                }
            ));
        }
        _ => plot.note("no complete lap: coverage of the lap not measured"),
    }
    plot.hline(
        r.worst_idleness,
        Stroke {
            dashed: true,
            ..Stroke::solid(palette::RED, 1.5)
        },
        Some("worst idleness: the longest a boundary point went unseen"),
    );
    plot.hline(
        r.mean_idleness,
        Stroke {
            dashed: true,
            ..Stroke::solid(palette::GREEN, 1.5)
        },
        Some("mean idleness, over the points and the run"),
    );
    if !lap_times.is_empty() {
        plot.line(
            lap_times.clone(),
            false,
            Stroke::solid(palette::BLUE, 1.8),
            Some("time of the lap"),
        );
        plot.markers(lap_times.clone(), palette::BLUE, 4.0, false, None);
    }
    // Each lap's coverage above its point, while the labels have room.
    if out.laps.len() <= 16 {
        for (p, l) in lap_times.iter().zip(&out.laps) {
            if let Some(c) = l.coverage {
                plot.text(
                    *p,
                    format!("{:.0} %", 100.0 * c),
                    [0.0, -10.0],
                    Anchor::Middle,
                );
            }
        }
    }
    plot
}

#[cfg(test)]
mod tests {
    use patrol_core::robot::{LapMetrics, LapSummary, SurveillanceReport};
    use serde_json::json;

    use super::*;
    use crate::render::svg::inspect;

    /// Laps of the given times (s) and coverage, the run's idleness figures
    /// as given.
    fn output(laps: &[(f64, f64)], worst: f64, mean: f64) -> SurveillanceOutput {
        let mut start = 0.0;
        let laps: Vec<LapMetrics> = laps
            .iter()
            .enumerate()
            .map(|(k, &(time, coverage))| {
                start += time;
                LapMetrics {
                    lap: k as u64,
                    start_time: start - time,
                    end_time: start,
                    time,
                    length: 0.4 * time,
                    mean_speed: 0.4,
                    max_distance_from_contour: 0.7,
                    coverage: Some(coverage),
                }
            })
            .collect();
        let n = laps.len() as f64;
        let summary = (!laps.is_empty()).then(|| LapSummary {
            laps: laps.len() as u64,
            total_length: 0.4 * start,
            total_time: start,
            mean_length: 0.4 * start / n,
            mean_time: start / n,
            mean_speed: 0.4,
            min_length: 0.0,
            max_length: 0.0,
            max_distance_from_contour: 0.7,
            mean_coverage: Some(laps.iter().filter_map(|l| l.coverage).sum::<f64>() / n),
        });
        SurveillanceOutput {
            surveillance: SurveillanceReport {
                sensor_range: 0.3,
                boundary_points: 385,
                time: start.max(20.0),
                watched_fraction: 1.0,
                worst_idleness: worst,
                mean_idleness: mean,
            },
            laps,
            summary,
            profile: Vec::new(),
            lists_profile: false,
            steps: 0,
        }
    }

    /// The text of every `<text>` element, in order.
    fn texts(svg: &str) -> Vec<&str> {
        svg.split("<text ")
            .skip(1)
            .map(|t| &t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()])
            .collect()
    }

    #[test]
    fn idleness_is_set_against_the_lap_times() {
        let svg = surveillance_svg(&output(
            &[(112.0, 0.8), (118.0, 0.83), (115.0, 0.79)],
            506.0,
            75.8,
        ));
        let texts = texts(&svg);
        // Whole laps on the x axis, seconds on the y axis.
        let ticks: Vec<&str> = svg
            .split(r#"text-anchor="middle">"#)
            .skip(1)
            .map(|t| &t[..t.find('<').unwrap()])
            .collect();
        assert_eq!(&ticks[..3], ["0", "1", "2"]);
        assert!(texts.contains(&"lap") && texts.contains(&"time (s)"));
        // 506 s is 4.4 laps of 115 s; each lap's coverage above its point.
        assert!(texts.contains(
            &"worst idleness 4.40 mean laps (115.00 s a lap); coverage of the lap (above each point) 79.0 to 83.0 %"
        ));
        for label in ["80 %", "83 %", "79 %"] {
            assert!(texts.contains(&label), "{label}");
        }
        for label in [
            "worst idleness: the longest a boundary point went unseen",
            "mean idleness, over the points and the run",
            "time of the lap",
        ] {
            assert!(texts.contains(&label), "{label}");
        }
        assert_eq!(inspect::marks_under_legend(&svg), 0);
    }

    #[test]
    fn a_run_shorter_than_a_lap_shows_the_idleness_alone() {
        let svg = surveillance_svg(&output(&[], 20.0, 8.2));
        let texts = texts(&svg);
        assert!(texts.contains(&"no complete lap: coverage of the lap not measured"));
        assert!(!texts.contains(&"time of the lap"));
        assert!(texts.contains(&"worst idleness: the longest a boundary point went unseen"));
        assert_eq!(inspect::marks_under_legend(&svg), 0);
    }

    #[test]
    fn idleness_is_drawn_along_the_boundary() {
        use nalgebra::Point2;
        use patrol_core::robot::PointIdleness;
        let mut out = output(&[(112.0, 0.8), (118.0, 0.83)], 300.0, 75.8);
        out.profile = (0..100)
            .map(|i| {
                let s = f64::from(i) * 0.3;
                PointIdleness {
                    arc_position: s,
                    point: Point2::new(s, 0.0),
                    worst: if i == 60 { 300.0 } else { 100.0 + f64::from(i) },
                    mean: 50.0,
                }
            })
            .collect();
        let svg = surveillance_svg(&out);
        let texts = texts(&svg);
        for label in [
            "Idleness along the boundary",
            "position along the contour from its start (m)",
            "idleness (s)",
            "worst idleness: the longest each point went unseen",
            "mean idleness of each point over the run",
            "longest unseen: 300.00 s, at 18.00 m along the contour; never seen: 0.0 % of the points",
            // The lap panel below it.
            "time of the lap",
        ] {
            assert!(texts.contains(&label), "{label} in {texts:?}");
        }
    }

    /// The GeoJSON built as a `Value` tree, the plainest statement of its
    /// shape: the reference for the bytes written directly.
    fn geojson_value(spec: &SimulationSpec, out: &SimulationOutput) -> serde_json::Value {
        let frame = spec.frame.as_ref().unwrap();
        let plan = spec.simulation.plan();
        let mut features = crate::render::geojson::contour_features_value(
            frame,
            plan.contour(),
            plan.vicinity().diameter(),
        );
        features.push(json!({
            "type": "Feature",
            "id": "robot_path",
            "geometry": {
                "type": "LineString",
                "coordinates": out.samples.iter().map(|s| frame.to_geographic([s.x, s.y])).collect::<Vec<_>>(),
            },
            "properties": {
                "role": "robot_path",
                "times": out.samples.iter().map(|s| s.t).collect::<Vec<_>>(),
                "report": run_report(&out.report, out.output_interval),
                "summary": out.summary.as_ref().map(LapSummaryWire::from),
            }
        }));
        let yaws = crate::render::export::headings(&out.waypoints, None);
        features.extend(out.waypoints.iter().zip(&yaws).map(|(w, yaw)| {
            json!({
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": frame.to_geographic([w.x, w.y])},
                "properties": {"role": "waypoint", "index": w.index, "yaw": yaw}
            })
        }));
        json!({"type": "FeatureCollection", "features": features})
    }

    /// The CSV written into a `String` grown as it goes: the reference
    /// for the bytes written at their exact size.
    fn csv_reference(samples: &[RobotSample]) -> String {
        let wheels = samples.first().is_some_and(|s| s.wheels.is_some());
        let mut s = String::from("t,x,y,theta,v,omega,target_index");
        s.push_str(if wheels {
            ",omega_left,omega_right\n"
        } else {
            "\n"
        });
        for r in samples {
            s.push_str(&format!(
                "{},{},{},{},{},{},{}",
                r.t, r.x, r.y, r.theta, r.v, r.omega, r.target_index
            ));
            if let Some(w) = r.wheels {
                s.push_str(&format!(",{},{}", w.left, w.right));
            }
            s.push('\n');
        }
        s
    }

    #[test]
    fn simulation_bodies_keep_their_bytes() {
        use crate::domain::Limits;
        use crate::domain::simulation::Output;
        use crate::wire::simulation::SimulationRequest;

        let requests = [
            r#"{"contour":{"type":"circle","radius":2},"samples":12,"origin":[151.2,-33.9],"vicinity":{"diameter":0.5}}"#,
            r#"{"contour":{"type":"circle","center":[1,-2],"radius":3},"samples":20,"origin":[151.2,-33.9],"vicinity":{"diameter":0.8,"orientation":"tangent"},"robot":{"wheel_radius":0.05,"track_width":0.3,"output_interval":0.05},"end":{"waypoints":30}}"#,
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":9,"origin":[151.2,-33.9],"surveillance":{"sensor_range":0.3},"end":{"duration":8}}"#,
            r#"{"contour":{"type":"spline","points":[[0,0],[10,0],[12,8],[-4,7]]},"spacing":2,"origin":[151.2,-33.9],"vicinity":{"diameter":0.6},"chaos":{"seed":{"secret":"000102030405060708090a0b0c0d0e0f"}},"end":{"laps":1}}"#,
        ];
        for json in requests {
            let request: SimulationRequest = serde_json::from_str(json).unwrap();
            let spec =
                SimulationSpec::parse(&request, &Limits::default(), Output::Response).unwrap();
            let out = spec.compute().unwrap();
            assert!(
                !out.samples.is_empty() && !out.waypoints.is_empty(),
                "{json}"
            );
            let body = |format| simulation(format, &spec, &out).unwrap().body;
            let checks = [
                (
                    Format::Json,
                    serde_json::to_vec(&response(&spec, &out)).unwrap(),
                ),
                (
                    Format::GeoJson,
                    serde_json::to_vec(&geojson_value(&spec, &out)).unwrap(),
                ),
                (Format::Csv, csv_reference(&out.samples).into_bytes()),
            ];
            for (format, want) in checks {
                let got = body(format);
                assert_eq!(
                    String::from_utf8(got.clone()).unwrap(),
                    String::from_utf8(want).unwrap(),
                    "{format:?} of {json}"
                );
                assert_eq!(got.capacity(), got.len(), "{format:?} of {json}");
            }
        }
    }
}

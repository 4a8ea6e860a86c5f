//! A fleet's plans (each robot's waypoints, containment and continuation,
//! with the contour and projection they share) and its simulations (each
//! robot's run, and the fleet's figures).

use patrol_core::robot::detection::PointDetection;
use patrol_core::robot::{FleetReport, FleetSimulation, TeamSurveillance};

use super::export::Route;
use super::plan::{containment_wire, contour_wire, projection, waypoint_wires, yaws};
use super::simulation::run_report;
use super::{Format, Rendered};
use crate::domain::fleet::FleetSpec;
use crate::domain::plan::PlanOutput;
use crate::domain::simulation::{DetectionOutput, FleetSimulationOutput, FleetSimulationSpec};
use crate::error::ServiceError;
use crate::wire::StateWire;
use crate::wire::fleet::{
    ApproachWire, ChaoticDetectionWire, DropoutReportWire, FleetDetectionResponse,
    FleetFiguresWire, FleetPlanRequest, FleetPlanResponse, FleetSimulationEndWire,
    FleetSimulationResponse, HoldWire, PointDetectionWire, RobotPlanWire, RobotRunEndWire,
    RobotRunWire, SeparationWire, SweepDetectionWire, TeamPhaseWire, TeamSurveillanceWire,
    ViolationWire, YieldingWire,
};
use crate::wire::plan::{NextWire, WaypointWire};
use crate::wire::simulation::{LapSummaryWire, LapWire, RobotSampleWire, SurveillanceReportWire};

/// Whether `format` holds one robot's route (the robot stacks' formats).
fn is_one_robot(format: Format) -> bool {
    matches!(
        format,
        Format::Nav2(..) | Format::Vda5050Order | Format::QgcPlan | Format::Mcap
    )
}

/// The refusal of a one-robot format without `export.robot`.
fn robot_needed(format: Format) -> ServiceError {
    ServiceError::invalid(
        "/export/robot",
        format!(
            "{} holds one robot's route: name the robot in export.robot (one of robots[].id), or ask for application/geo+json, which holds every robot",
            format.media_type()
        ),
    )
}

/// Refuses, before any planning, a one-robot format asked of a fleet
/// request that names no robot.
///
/// # Errors
/// [`ServiceError::Invalid`] at `/export/robot`.
pub fn check_format(format: Format, request: &FleetPlanRequest) -> Result<(), ServiceError> {
    let named = request.export.as_ref().is_some_and(|e| e.robot.is_some());
    if is_one_robot(format) && !named {
        return Err(robot_needed(format));
    }
    Ok(())
}

/// The wire response of a computed fleet; `outputs` in the robots' order.
pub fn response(spec: &FleetSpec, outputs: &[PlanOutput]) -> FleetPlanResponse {
    let shared = &spec.shared;
    let contour = shared.plan.contour();
    FleetPlanResponse {
        robots: spec
            .robots
            .iter()
            .zip(outputs)
            .map(|(robot, out)| RobotPlanWire {
                id: robot.id.clone(),
                offset: robot.offset,
                start_index: robot.start.next_index,
                seed: robot.seed.map(|s| StateWire { x: s.x, y: s.y }),
                waypoints: waypoint_wires(shared, out),
                containment: containment_wire(out),
                next: NextWire {
                    cursor: out.cursor.clone(),
                    ..NextWire::new(out.next, &robot.plan)
                },
            })
            .collect(),
        contour: contour_wire(contour),
        projection: projection(shared.frame.as_ref(), &shared.curve, contour),
    }
}

/// Renders a computed fleet: JSON, GeoJSON (every robot), or one robot's
/// route (`export.robot`) as a plan's export.
///
/// # Errors
/// [`ServiceError::Internal`] for a format fleets do not offer.
pub fn render(
    format: Format,
    spec: &FleetSpec,
    outputs: &[PlanOutput],
) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => serde_json::to_vec(&response(spec, outputs))
            .map_err(|e| ServiceError::Internal(format!("serialising a fleet: {e}")))?,
        Format::GeoJson => super::geojson::fleet_plan(spec, outputs)?,
        Format::Nav2(..) | Format::Vda5050Order | Format::QgcPlan | Format::Mcap => {
            let Some((i, options)) = &spec.export else {
                return Err(robot_needed(format));
            };
            let out = &outputs[*i];
            let yaws = yaws(out);
            let shared = &spec.shared;
            let route = Route {
                waypoints: &out.waypoints,
                yaws: &yaws,
                contour: shared.plan.contour(),
                vicinity_diameter: shared.plan.vicinity().diameter(),
                frame: shared.frame.as_ref(),
            };
            match format {
                Format::Nav2(message, syntax) => {
                    super::nav2::render(&route, options, message, syntax)?
                }
                Format::Vda5050Order => super::vda5050::order(&route, options)?,
                Format::QgcPlan => super::qgc::plan(&route, options)?,
                _ => super::mcap::plan(&route, options)?,
            }
        }
        other => {
            return Err(ServiceError::Internal(format!(
                "fleet plans are not offered as {other:?}"
            )));
        }
    };
    Ok(Rendered { format, body })
}

/// A fleet's figures as a whole, with the robots named by id.
pub fn fleet_figures(spec: &FleetSimulationSpec, report: &FleetReport) -> FleetFiguresWire {
    let ids: Vec<&str> = spec.ids().collect();
    let pair = |(i, j): (usize, usize)| [ids[i].to_owned(), ids[j].to_owned()];
    let dt = spec.simulation.robots()[0].params().dt();
    FleetFiguresWire {
        time: report.time,
        steps: report.steps,
        closest_approach: report.closest.map(|a| ApproachWire {
            distance: a.distance,
            time: a.time,
            robots: pair(a.robots),
        }),
        separation: report.separation.as_ref().map(|s| SeparationWire {
            min_separation: s.min_separation,
            kept: s.kept,
            violations: s
                .violations
                .iter()
                .map(|v| ViolationWire {
                    robots: pair(v.robots),
                    start: v.start,
                    end: v.end,
                    closest: v.closest,
                    closest_at: v.closest_at,
                })
                .collect(),
            violation_count: s.violation_count,
            yielding: s
                .yielding
                .iter()
                .zip(&ids)
                .map(|(y, id)| YieldingWire {
                    robot: (*id).to_owned(),
                    slowed_time: y.slowed_steps as f64 * dt,
                    held_time: y.held_steps as f64 * dt,
                })
                .collect(),
        }),
        surveillance: report.surveillance.as_ref().map(team_surveillance),
        dropouts: spec.has_dropouts().then(|| {
            report
                .dropouts
                .iter()
                .map(|d| DropoutReportWire {
                    robot: ids[d.robot].to_owned(),
                    at: d.time,
                    holds: d
                        .holds
                        .iter()
                        .map(|&(i, time)| HoldWire {
                            robot: ids[i].to_owned(),
                            time,
                        })
                        .collect(),
                    settled_at: d.settled_at,
                })
                .collect()
        }),
        phases: spec.has_dropouts().then(|| {
            report
                .phases
                .iter()
                .map(|p| TeamPhaseWire {
                    start: p.start,
                    end: p.end,
                    robots: p.robots.iter().map(|&i| ids[i].to_owned()).collect(),
                    respreading: p.respreading,
                    spread_at_start: p.spread_at_start,
                    spread_at_end: p.spread_at_end,
                    surveillance: p.surveillance.as_ref().map(team_surveillance),
                })
                .collect()
        }),
    }
}

fn team_surveillance(t: &TeamSurveillance) -> TeamSurveillanceWire {
    TeamSurveillanceWire {
        report: SurveillanceReportWire::from(&t.report),
        mean_speed: t.mean_speed,
        ideal_period: Some(t.ideal_period).filter(|v| v.is_finite()),
        ideal_worst_idleness: Some(t.ideal_worst_idleness).filter(|v| v.is_finite()),
    }
}

/// When robot `i` dropped out, if it did.
fn dropped_out_at(report: &FleetReport, i: usize) -> Option<f64> {
    report
        .dropouts
        .iter()
        .find(|d| d.robot == i)
        .map(|d| d.time)
}

/// The wire response of a simulated fleet.
pub fn simulation_response(
    spec: &FleetSimulationSpec,
    out: &FleetSimulationOutput,
) -> FleetSimulationResponse {
    let shared = &spec.fleet.shared;
    FleetSimulationResponse {
        robots: spec
            .fleet
            .robots
            .iter()
            .enumerate()
            .map(|(i, robot)| RobotRunWire {
                id: robot.id.clone(),
                offset: robot.offset,
                start_index: robot.start.next_index,
                seed: robot.seed.map(|s| StateWire { x: s.x, y: s.y }),
                samples: out.samples[i].iter().map(RobotSampleWire::from).collect(),
                laps: out.laps[i].iter().map(LapWire::from).collect(),
                summary: out.summaries[i].as_ref().map(LapSummaryWire::from),
                report: run_report(&out.report.robots[i], out.output_interval),
                waypoints: out.waypoints[i].iter().map(WaypointWire::from).collect(),
                dropped_out_at: dropped_out_at(&out.report, i),
            })
            .collect(),
        fleet: fleet_figures(spec, &out.report),
        contour: contour_wire(shared.plan.contour()),
    }
}

/// The last line of a fleet stream that ran to its end.
pub fn simulation_stream_end(
    spec: &FleetSimulationSpec,
    sim: &FleetSimulation,
) -> FleetSimulationEndWire {
    let report = sim.report();
    let interval = sim.robots()[0].output_interval();
    FleetSimulationEndWire {
        robots: spec
            .ids()
            .enumerate()
            .map(|(i, id)| RobotRunEndWire {
                id: id.to_owned(),
                laps: sim.laps(i).iter().map(LapWire::from).collect(),
                summary: sim.lap_summary(i).as_ref().map(LapSummaryWire::from),
                report: run_report(&report.robots[i], interval),
                dropped_out_at: dropped_out_at(&report, i),
            })
            .collect(),
        fleet: fleet_figures(spec, &report),
    }
}

/// Renders a simulated fleet: JSON, SVG (the map), or GeoJSON.
///
/// # Errors
/// [`ServiceError::Internal`] for a format fleet simulations do not offer.
pub fn render_simulation(
    format: Format,
    spec: &FleetSimulationSpec,
    out: &FleetSimulationOutput,
) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => serde_json::to_vec(&simulation_response(spec, out))
            .map_err(|e| ServiceError::Internal(format!("serialising a fleet simulation: {e}")))?,
        Format::Svg => super::fleet_svg::simulation_svg(spec, out).into_bytes(),
        Format::GeoJson => super::geojson::fleet_simulation(spec, out)?,
        other => {
            return Err(ServiceError::Internal(format!(
                "fleet simulations are not offered as {other:?}"
            )));
        }
    };
    Ok(Rendered { format, body })
}

/// The wire response of a detection estimate.
pub fn detection_response(out: &DetectionOutput) -> FleetDetectionResponse {
    let point = |p: &PointDetection| PointDetectionWire {
        arc_position: p.arc_position,
        x: p.point.x,
        y: p.point.y,
        probability: p.probability,
        interval: [p.interval.0, p.interval.1],
    };
    let e = &out.estimate;
    let sweep = &out.sweep.report;
    let detected = out
        .sweep_profile
        .iter()
        .filter(|p| p.worst <= e.tau)
        .count();
    FleetDetectionResponse {
        tau: e.tau,
        sensor_range: sweep.sensor_range,
        boundary_points: sweep.boundary_points,
        confidence: 0.95,
        chaotic: ChaoticDetectionWire {
            trials: e.runs,
            weakest: point(&e.weakest),
            mean_probability: e.mean,
            mean_worst_idleness: out.mean_worst_idleness,
            mean_idleness: out.mean_idleness,
            profile: e.points.iter().map(point).collect(),
        },
        sweep: SweepDetectionWire {
            worst_idleness: sweep.worst_idleness,
            mean_idleness: sweep.mean_idleness,
            detected_fraction: detected as f64 / out.sweep_profile.len().max(1) as f64,
            profile: out.sweep_profile.iter().map(|p| p.worst).collect(),
        },
        ideal_worst_idleness: out.ideal_worst_idleness,
    }
}

/// Renders a detection estimate: JSON, or SVG (the strip and the curves).
///
/// # Errors
/// [`ServiceError::Internal`] for a format detection estimates do not offer.
pub fn render_detection(format: Format, out: &DetectionOutput) -> Result<Rendered, ServiceError> {
    let body = match format {
        Format::Json => serde_json::to_vec(&detection_response(out)).map_err(|e| {
            ServiceError::Internal(format!("serialising a detection estimate: {e}"))
        })?,
        Format::Svg => super::fleet_svg::detection_svg(out).into_bytes(),
        other => {
            return Err(ServiceError::Internal(format!(
                "detection estimates are not offered as {other:?}"
            )));
        }
    };
    Ok(Rendered { format, body })
}

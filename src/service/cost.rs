//! What a heavy request will cost, estimated from the request alone before
//! anything runs, in the units of its kind ([`Cost`]): RK4 steps for the
//! robot's runs, map iterations for the analyses. The heavy-work budget
//! ([`super::budget`]) multiplies it by the seconds a unit of that kind took
//! lately, so only how the cost of two requests of a kind compares matters,
//! not its scale.
//!
//! A robot run's steps are its simulated time over `dt`. With an end
//! `duration` that time is known; with laps or waypoints it is the number of
//! waypoints times the time to reach one. Under the Lee et al. law
//! (eqs. 11–12) the speed towards a target is `k1·ρ`, so the distance ρ
//! decays as `e^(−k1·t)` and a waypoint a spacing `s` away is within the
//! switch radius `r` after about `ln(s/r)/k1` seconds; at a speed limit
//! `v_max` it takes at least `s/v_max`. Every estimate is capped by the
//! service's own bound on the work (`max_steps`, `max_iterations`,
//! `max_attack_cost`), which the run cannot pass.

use patrol_core::robot::params::{DEFAULT_DT, DEFAULT_SWITCH_RADIUS};

use super::budget::{Cost, WorkKind};
use crate::domain::Limits;
use crate::domain::analysis::observer_of;
use crate::domain::simulation::{
    DEFAULT_DETECTION_TRIALS, DEFAULT_LAPS, DEFAULT_SWEEP_LAPS, DEFAULT_SWEEP_STEPS,
};
use crate::wire::analysis::{BifurcationRequest, LyapunovRequest, PredictabilityRequest};
use crate::wire::fleet::{FleetDetectionRequest, FleetPlanRequest, FleetSimulationRequest};
use crate::wire::plan::PlanRequest;
use crate::wire::simulation::{
    RobotWire, SimulationRequest, SurveillanceRequest, VicinitySweepRequest,
};
use crate::wire::{ContourWire, CrsWire, PointWire};

/// The paper's gain k1 (1/s), the default.
const DEFAULT_K1: f64 = 1.5;

/// A heavy request whose cost can be told before it runs.
pub trait Estimate {
    /// The request's kind and estimated size; a request that will be
    /// refused as invalid may get any cost (its parsing refuses it first).
    fn cost(&self, limits: &Limits) -> Cost;
}

/// The contour's length, metres: exact for circles and polygons, the
/// control polygon's for splines (a lower bound within a few per cent for
/// smooth ones).
fn perimeter(contour: &ContourWire) -> f64 {
    fn closed_length(points: &[PointWire]) -> f64 {
        let n = points.len();
        (0..n)
            .map(|i| {
                let [x0, y0] = points[i];
                let [x1, y1] = points[(i + 1) % n];
                (x1 - x0).hypot(y1 - y0)
            })
            .sum()
    }
    /// A closed ring of `[lon, lat]` positions, metres, near enough for a
    /// cost (a degree of latitude is about 111 km, of longitude that times
    /// the cosine of the latitude).
    fn geographic_length(points: &[PointWire]) -> f64 {
        const METRES_PER_DEGREE: f64 = 111_320.0;
        let metric: Vec<PointWire> = points
            .iter()
            .map(|&[lon, lat]| {
                let x = lon * lat.to_radians().cos() * METRES_PER_DEGREE;
                [x, lat * METRES_PER_DEGREE]
            })
            .collect();
        closed_length(&metric)
    }
    let length = |points: &[PointWire], crs: CrsWire| match crs {
        CrsWire::Local => closed_length(points),
        CrsWire::Wgs84 => geographic_length(points),
    };
    match contour {
        ContourWire::Circle(c) => std::f64::consts::TAU * c.radius.abs(),
        ContourWire::Polygon(p) => length(&p.vertices, p.crs),
        ContourWire::Spline(s) => length(&s.points, s.crs),
        ContourWire::Geojson(g) => crate::geo::geojson::ring(&g.geojson)
            .map_or(0.0, |ring| geographic_length(&ring.positions)),
    }
}

/// The samples a lap of `contour` gets from `samples` or `spacing`.
fn samples_per_lap(contour: &ContourWire, samples: Option<u64>, spacing: Option<f64>) -> f64 {
    match (samples, spacing) {
        (Some(n), _) => n as f64,
        (None, Some(s)) if s > 0.0 => perimeter(contour) / s,
        _ => 1.0,
    }
}

/// The robot's settings that set how long a waypoint takes.
struct Pace {
    k1: f64,
    dt: f64,
    switch_radius: f64,
    v_max: Option<f64>,
}

impl Pace {
    fn of(robot: Option<&RobotWire>) -> Self {
        let positive = |v: Option<f64>, default: f64| v.filter(|v| *v > 0.0).unwrap_or(default);
        Self {
            k1: positive(robot.and_then(|r| r.k1), DEFAULT_K1),
            dt: positive(robot.and_then(|r| r.dt), DEFAULT_DT),
            switch_radius: positive(robot.and_then(|r| r.switch_radius), DEFAULT_SWITCH_RADIUS),
            v_max: robot.and_then(|r| r.v_max).filter(|v| *v > 0.0),
        }
    }

    /// Seconds to reach a waypoint `spacing` metres away.
    fn seconds_per_waypoint(&self, spacing: f64) -> f64 {
        let decay = (spacing / self.switch_radius).max(std::f64::consts::E).ln() / self.k1;
        self.v_max.map_or(decay, |v| decay.max(spacing / v))
    }

    /// RK4 steps to reach `waypoints` waypoints `spacing` apart.
    fn steps(&self, waypoints: f64, spacing: f64) -> f64 {
        waypoints * self.seconds_per_waypoint(spacing) / self.dt
    }
}

/// The RK4 steps of a run on `contour`, ending as `end` says.
fn run_steps(
    contour: &ContourWire,
    samples: Option<u64>,
    spacing: Option<f64>,
    robot: Option<&RobotWire>,
    end: Option<&crate::wire::simulation::EndWire>,
    limits: &Limits,
) -> f64 {
    let pace = Pace::of(robot);
    let per_lap = samples_per_lap(contour, samples, spacing).max(1.0);
    let gap = perimeter(contour) / per_lap;
    let laps = |laps: u64| pace.steps(laps as f64 * per_lap, gap);
    let steps = match end {
        Some(end) => [
            end.duration.map(|d| d / pace.dt),
            end.waypoints.map(|w| pace.steps(w as f64, gap)),
            end.laps.map(laps),
        ]
        .into_iter()
        .flatten()
        .fold(None, |least: Option<f64>, s| {
            Some(least.map_or(s, |l| l.min(s)))
        })
        .unwrap_or_else(|| laps(DEFAULT_LAPS)),
        None => laps(DEFAULT_LAPS),
    };
    steps.min(limits.max_steps as f64)
}

/// A robot run's request costs its [`run_steps`].
macro_rules! run_estimate {
    ($request:ty, $kind:expr) => {
        impl Estimate for $request {
            fn cost(&self, limits: &Limits) -> Cost {
                let steps = run_steps(
                    &self.contour,
                    self.samples,
                    self.spacing,
                    self.robot.as_ref(),
                    self.end.as_ref(),
                    limits,
                );
                Cost::new($kind, steps)
            }
        }
    };
}

run_estimate!(SimulationRequest, WorkKind::Simulation);

/// The RK4 steps of one run of a fleet of `robots`: each robot's
/// [`run_steps`], together.
fn fleet_steps(
    contour: &ContourWire,
    samples: Option<u64>,
    spacing: Option<f64>,
    robot: Option<&RobotWire>,
    end: Option<&crate::wire::simulation::EndWire>,
    robots: usize,
    limits: &Limits,
) -> f64 {
    run_steps(contour, samples, spacing, robot, end, limits) * robots.max(1) as f64
}

/// A detection estimate costs its trials' and its sweep's fleet runs.
impl Estimate for FleetDetectionRequest {
    fn cost(&self, limits: &Limits) -> Cost {
        let each = fleet_steps(
            &self.contour,
            self.samples,
            self.spacing,
            self.robot.as_ref(),
            self.end.as_ref(),
            self.robots.len(),
            limits,
        );
        let runs = self.trials.unwrap_or(DEFAULT_DETECTION_TRIALS) as f64 + 1.0;
        Cost::new(
            WorkKind::Surveillance,
            (each * runs).min(limits.max_steps as f64),
        )
    }
}

/// A fleet simulation costs its robots' [`run_steps`] together.
impl Estimate for FleetSimulationRequest {
    fn cost(&self, limits: &Limits) -> Cost {
        let steps = fleet_steps(
            &self.contour,
            self.samples,
            self.spacing,
            self.robot.as_ref(),
            self.end.as_ref(),
            self.robots.len(),
            limits,
        );
        Cost::new(WorkKind::Simulation, steps.min(limits.max_steps as f64))
    }
}
run_estimate!(SurveillanceRequest, WorkKind::Surveillance);

impl Estimate for VicinitySweepRequest {
    fn cost(&self, limits: &Limits) -> Cost {
        let pace = Pace::of(self.robot.as_ref());
        let per_lap = samples_per_lap(&self.contour, self.samples, self.spacing).max(1.0);
        let gap = perimeter(&self.contour) / per_lap;
        let runs = self.steps.unwrap_or(DEFAULT_SWEEP_STEPS) as f64;
        let laps = self.laps.unwrap_or(DEFAULT_SWEEP_LAPS) as f64;
        // A lap-time target adds a search of a few more runs.
        let searched = if self.target_lap_time.is_some() {
            runs + 4.0
        } else {
            runs
        };
        let steps = searched * pace.steps(laps * per_lap, gap);
        Cost::new(WorkKind::Sweep, steps.min(limits.max_steps as f64))
    }
}

impl Estimate for LyapunovRequest {
    fn cost(&self, limits: &Limits) -> Cost {
        let iterations =
            self.transient.unwrap_or(1000) as f64 + self.iterations.unwrap_or(100_000) as f64;
        // The composite map also projects every iterate onto the contour.
        let composite = if self.contour.is_some() { 2.0 } else { 1.0 };
        let units = (iterations * composite).min(2.0 * limits.max_iterations as f64);
        Cost::new(WorkKind::Lyapunov, units)
    }
}

impl Estimate for BifurcationRequest {
    fn cost(&self, limits: &Limits) -> Cost {
        let columns = self.columns.unwrap_or(200) as f64;
        let per_column = self.transient.unwrap_or(1000) as f64 + self.points.unwrap_or(100) as f64;
        let units = (columns * per_column).min(limits.max_iterations as f64);
        Cost::new(WorkKind::Bifurcation, units)
    }
}

impl Estimate for PredictabilityRequest {
    fn cost(&self, limits: &Limits) -> Cost {
        let observer = observer_of(self.observer.as_ref());
        let units = (observer.cost() as f64).min(limits.max_attack_cost as f64);
        Cost::new(WorkKind::Predictability, units)
    }
}

/// Waypoints from which a plan is heavy work: some 10 ms or more of
/// planning and rendering (a light plan, see
/// [`crate::domain::plan::is_light`], is at most 1,000).
pub const LARGE_PLAN_WAYPOINTS: u64 = 10_000;

/// The cost of a plan of [`LARGE_PLAN_WAYPOINTS`] or more, in waypoints;
/// `None` for a smaller one, which is not counted against the heavy-work
/// budget.
pub fn large_plan(request: &PlanRequest, limits: &Limits) -> Option<Cost> {
    let waypoints = match (request.count, request.laps) {
        (Some(n), _) => n as f64,
        (None, Some(laps)) => {
            laps as f64 * samples_per_lap(&request.contour, request.samples, request.spacing)
        }
        (None, None) => return None,
    };
    let waypoints = waypoints.min(limits.max_count as f64);
    (waypoints >= LARGE_PLAN_WAYPOINTS as f64).then(|| Cost::new(WorkKind::Plan, waypoints))
}

/// The cost of a fleet plan of [`LARGE_PLAN_WAYPOINTS`] waypoints or more in
/// all, in waypoints; `None` for a smaller one.
pub fn large_fleet(request: &FleetPlanRequest, limits: &Limits) -> Option<Cost> {
    let per_robot = match (request.count, request.laps) {
        (Some(n), _) => n as f64,
        (None, Some(laps)) => {
            laps as f64 * samples_per_lap(&request.contour, request.samples, request.spacing)
        }
        (None, None) => return None,
    };
    let waypoints = (per_robot * request.robots.len() as f64).min(limits.max_count as f64);
    (waypoints >= LARGE_PLAN_WAYPOINTS as f64).then(|| Cost::new(WorkKind::Plan, waypoints))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::json::parse_json;

    fn limits() -> Limits {
        Limits::default()
    }

    fn simulation(end: &str) -> f64 {
        let request: SimulationRequest = parse_json(
            format!(
                r#"{{"contour": {{"type": "circle", "radius": 5}}, "samples": 40,
                    "vicinity": {{"diameter": 1.6}}, "end": {end}}}"#
            )
            .as_bytes(),
        )
        .unwrap();
        request.cost(&limits()).units
    }

    #[test]
    fn a_run_costs_in_proportion_to_how_far_it_goes() {
        let two = simulation(r#"{"laps": 2}"#);
        let ten = simulation(r#"{"laps": 10}"#);
        assert!((ten / two - 5.0).abs() < 1e-9, "{two} {ten}");
        // 80 waypoints are two laps of 40.
        assert_eq!(simulation(r#"{"waypoints": 80}"#), two);
        // 60 s at dt = 0.01 s.
        assert_eq!(simulation(r#"{"duration": 60}"#), 6000.0);
        // The first end condition met ends the run.
        assert_eq!(
            simulation(r#"{"laps": 10, "duration": 60}"#),
            6000.0_f64.min(ten)
        );
    }

    #[test]
    fn no_estimate_passes_the_services_bound_on_work() {
        let limits = limits();
        assert_eq!(simulation(r#"{"duration": 1e12}"#), limits.max_steps as f64);
        let sweep: VicinitySweepRequest = parse_json(
            br#"{"contour": {"type": "circle", "radius": 5}, "samples": 40,
                "diameter_min": 0.2, "diameter_max": 1.6, "steps": 50, "laps": 100}"#,
        )
        .unwrap();
        assert_eq!(sweep.cost(&limits).units, limits.max_steps as f64);
    }

    #[test]
    fn only_large_plans_are_heavy_work() {
        let limits = limits();
        let plan = |members: &str| -> Option<Cost> {
            let request: PlanRequest = parse_json(
                format!(r#"{{"contour": {{"type": "circle", "radius": 5}}, {members}}}"#)
                    .as_bytes(),
            )
            .unwrap();
            large_plan(&request, &limits)
        };
        assert_eq!(plan(r#""samples": 40, "count": 1000"#), None);
        assert_eq!(plan(r#""samples": 40"#), None);
        assert_eq!(
            plan(r#""samples": 40, "count": 100000"#).map(|c| c.units),
            Some(100_000.0)
        );
        // 100 laps of about 31.4 m at 0.1 m: some 31,416 waypoints.
        let laps = plan(r#""spacing": 0.1, "laps": 100"#).unwrap();
        assert!((laps.units - 31_415.9).abs() < 1.0, "{laps:?}");
        assert_eq!(laps.kind, WorkKind::Plan);
        // Never more than max_count.
        let most = plan(r#""spacing": 0.1, "laps": 1000"#).unwrap();
        assert_eq!(most.units, limits.max_count as f64);
    }

    #[test]
    fn analyses_cost_their_iterations() {
        let limits = limits();
        let lyapunov: LyapunovRequest = parse_json(br#"{"iterations": 9000}"#).unwrap();
        assert_eq!(lyapunov.cost(&limits).units, 10_000.0);
        let diagram: BifurcationRequest =
            parse_json(br#"{"columns": 10, "transient": 90, "points": 10}"#).unwrap();
        assert_eq!(diagram.cost(&limits).units, 1000.0);
        assert_eq!(diagram.cost(&limits).kind, WorkKind::Bifurcation);
    }
}

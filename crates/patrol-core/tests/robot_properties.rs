//! The control law's stability claim, the actuator limits, and properties of
//! the simulation: determinism to the bit, no NaN, bounded heading.

use std::f64::consts::{PI, TAU};

use nalgebra::Point2;
use patrol_core::contour::{Circle, Contour, Direction, Polygon, Sampling};
use patrol_core::robot::{
    EndCondition, LeeGains, Pose, RobotConfig, RobotParams, RobotSample, RunConfig, Simulation,
    SimulationError, TrackingError, Unicycle,
};
use patrol_core::{Adaptation, ChaosSpec, HenonParams, HenonState, Orientation, Plan, Vicinity};
use proptest::prelude::*;

/// Eq. (12) with one fixed target makes `φ̇ = −k2·φ` and
/// `ρ̇ = −k1·ρ·cos²φ`: from every starting heading, the integrated heading
/// error follows `φ0·e^(−k2·t)`, the distance never grows from one step to
/// the next, and it falls below a 5 cm switch radius.
#[test]
fn one_target_rho_decreases_monotonically_and_phi_vanishes() {
    for (k1, k2) in [(1.5, 4.0), (1.5, 2.5)] {
        let gains = LeeGains::new(k1, k2).unwrap();
        let target = Point2::new(2.0, 1.0);
        let dt = 0.01;
        for k in 0..72 {
            let theta0 = -PI + TAU * (k as f64 + 1.0) / 72.0; // up to and including π
            let mut robot = Unicycle::new(Pose::new(0.0, 0.0, theta0));
            let start = TrackingError::new(robot.pose(), target);
            let (mut rho, mut phi) = (start.rho, start.phi);
            let mut steps = 0;
            while rho >= 0.05 {
                let now = gains.command(&robot, target);
                robot = robot
                    .step(now, dt, |u, _| gains.command(u, target))
                    .unicycle;
                steps += 1;
                let e = TrackingError::new(robot.pose(), target);
                assert!(
                    e.rho <= rho,
                    "ρ grew at heading {theta0}: {} > {rho}",
                    e.rho
                );
                let exact = start.phi * (-k2 * steps as f64 * dt).exp();
                assert!((e.phi - exact).abs() < 1e-6, "φ = {} ≠ {exact}", e.phi);
                (rho, phi) = (e.rho, e.phi);
                assert!(steps < 10_000, "no convergence from heading {theta0}");
            }
            // Facing the target on arrival (|φ| ≤ π·e^(−k2·t)).
            assert!(phi.abs() < 0.05, "φ = {phi} at heading {theta0}");
        }
    }
}

/// With a fixed heading error the distance follows
/// `ρ(t) = ρ0·exp(−k1·∫cos²(φ0·e^(−k2·s)) ds)`; checked against a fine
/// quadrature.
#[test]
fn one_target_rho_follows_the_closed_form() {
    let (k1, k2) = (1.5, 4.0);
    let gains = LeeGains::new(k1, k2).unwrap();
    let target = Point2::new(3.0, 0.0);
    let phi0: f64 = 2.5;
    let dt = 0.01;
    let mut robot = Unicycle::new(Pose::new(0.0, 0.0, phi0)); // bearing 0, so φ0 = θ0
    let mut integral = 0.0;
    let substeps = 100;
    for n in 0..300 {
        let now = gains.command(&robot, target);
        robot = robot
            .step(now, dt, |u, _| gains.command(u, target))
            .unicycle;
        for j in 0..substeps {
            // Midpoint rule on the step's sub-intervals.
            let s = (n as f64 + (j as f64 + 0.5) / substeps as f64) * dt;
            integral += (phi0 * (-k2 * s).exp()).cos().powi(2) * dt / substeps as f64;
        }
        let rho = TrackingError::new(robot.pose(), target).rho;
        let exact = 3.0 * (-k1 * integral).exp();
        assert!(
            (rho / exact - 1.0).abs() < 1e-5,
            "step {n}: {rho} vs {exact}"
        );
    }
}

fn paper_polygon_case(config: RobotConfig) -> (Plan, Contour, RobotParams) {
    let polygon = Contour::Polygon(
        Polygon::new(
            [
                (-4.0, -4.0),
                (-2.0, 4.0),
                (4.0, 4.0),
                (2.0, 2.0),
                (4.0, 0.0),
            ]
            .map(|(x, y)| Point2::new(x, y))
            .to_vec(),
        )
        .unwrap(),
    );
    let plan = Plan::new(
        polygon.sample(Sampling::Count(100)).unwrap(),
        Vicinity::new(Adaptation::Paper { diameter: 1.6 }, Orientation::Fixed).unwrap(),
        ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
    );
    (plan, polygon, RobotParams::try_from(config).unwrap())
}

fn every_step(
    plan: Plan,
    contour: &Contour,
    robot: RobotParams,
    end: EndCondition,
) -> Vec<RobotSample> {
    let mut run = RunConfig::new(end);
    run.output_interval = robot.dt();
    Simulation::new(plan, contour, robot, run)
        .unwrap()
        .map(|s| s.unwrap())
        .collect()
}

/// With v_max and ω_max set, no sample exceeds them (the unlimited robot
/// reaches 2.2 m/s and 12.5 rad/s on this plan).
#[test]
fn speed_and_turn_rate_limits_hold() {
    let (v_max, omega_max) = (0.4, 1.5);
    let (plan, polygon, robot) = paper_polygon_case(RobotConfig {
        v_max: Some(v_max),
        omega_max: Some(omega_max),
        wheel_radius: Some(0.05),
        track_width: Some(0.3),
        ..Default::default()
    });
    let samples = every_step(plan, &polygon, robot, EndCondition::Laps(2));
    assert!(samples.len() > 10_000);
    let (mut top_v, mut top_omega): (f64, f64) = (0.0, 0.0);
    for s in &samples {
        assert!(s.v.abs() <= v_max && s.omega.abs() <= omega_max, "{s:?}");
        top_v = top_v.max(s.v.abs());
        top_omega = top_omega.max(s.omega.abs());
        // Wheel speeds follow the (limited) command.
        let w = s.wheels.unwrap();
        assert!((0.5 * 0.05 * (w.left + w.right) - s.v).abs() < 1e-12);
    }
    // The limits are active, not idle.
    assert_eq!((top_v, top_omega), (v_max, omega_max));
}

/// With acceleration limits the robot starts from rest and consecutive steps
/// differ by at most a·dt.
#[test]
fn acceleration_limits_hold_between_steps() {
    let (a, alpha) = (0.5, 3.0);
    let (plan, polygon, robot) = paper_polygon_case(RobotConfig {
        v_max: Some(0.6),
        linear_acceleration: Some(a),
        angular_acceleration: Some(alpha),
        ..Default::default()
    });
    let dt = robot.dt();
    let samples = every_step(plan, &polygon, robot, EndCondition::Laps(1));
    assert_eq!((samples[0].v, samples[0].omega), (0.0, 0.0));
    let (mut top_dv, mut top_domega): (f64, f64) = (0.0, 0.0);
    for w in samples.windows(2) {
        let dv = (w[1].v - w[0].v).abs();
        let domega = (w[1].omega - w[0].omega).abs();
        assert!(dv <= a * dt * (1.0 + 1e-12), "{dv}");
        assert!(domega <= alpha * dt * (1.0 + 1e-12), "{domega}");
        top_dv = top_dv.max(dv);
        top_domega = top_domega.max(domega);
    }
    assert!(top_dv > 0.99 * a * dt && top_domega > 0.99 * alpha * dt);
}

/// A robot that cannot turn tightly enough to reach a waypoint is reported,
/// not looped on: here it turns at most 0.05 rad/s, a 20 m turning circle at
/// full speed, and must come within 1 cm of each waypoint.
#[test]
fn a_robot_that_cannot_reach_its_target_is_reported() {
    let (plan, polygon, robot) = paper_polygon_case(RobotConfig {
        v_max: Some(1.0),
        omega_max: Some(0.05),
        stall_timeout: 20.0,
        switch_radius: 0.01,
        ..Default::default()
    });
    let mut sim =
        Simulation::new(plan, &polygon, robot, RunConfig::new(EndCondition::Laps(1))).unwrap();
    match sim.run_to_end() {
        Err(SimulationError::Stalled {
            stall_timeout,
            closest_approach,
            switch_radius,
            ..
        }) => {
            assert_eq!(stall_timeout, 20.0);
            assert!(closest_approach >= switch_radius);
        }
        other => panic!("{other:?}"),
    }
    assert!(sim.next().is_none());
}

fn arbitrary_run()
-> impl Strategy<Value = (String, f64, f64, f64, u64, Option<f64>, Option<f64>, f64)> {
    (
        "[a-z]{1,12}",
        0.2..5.0f64,                    // k1
        0.2..8.0f64,                    // k2
        0.01..0.5f64,                   // switch radius
        3u64..80,                       // samples per lap
        prop::option::of(0.05..2.0f64), // v_max
        prop::option::of(0.1..5.0f64),  // linear acceleration
        0.1..3.0f64,                    // diameter
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The same inputs give bit-identical samples; no sample has a NaN or an
    /// infinity; headings stay in (−π, π]; speeds respect v_max.
    #[test]
    fn simulation_is_deterministic_finite_and_bounded(
        (key, k1, k2, switch_radius, samples, v_max, accel, d) in arbitrary_run()
    ) {
        let circle = Contour::Circle(Circle::new(Point2::new(1.0, -2.0), 3.0, 0.4, Direction::Clockwise).unwrap());
        let plan = Plan::new(
            circle.sample(Sampling::Count(samples)).unwrap(),
            Vicinity::new(Adaptation::Fit { diameter: d }, Orientation::Tangent).unwrap(),
            ChaosSpec::from_key(&key).unwrap(),
        );
        let robot = RobotParams::try_from(RobotConfig {
            k1, k2, switch_radius, v_max,
            linear_acceleration: accel,
            stall_timeout: 30.0,
            ..Default::default()
        }).unwrap();
        let mut run = RunConfig::new(EndCondition::Duration(40.0));
        run.output_interval = 0.05;
        let a: Vec<Result<RobotSample, SimulationError>> = Simulation::new(plan.clone(), &circle, robot, run).unwrap().collect();
        let b: Vec<Result<RobotSample, SimulationError>> = Simulation::new(plan, &circle, robot, run).unwrap().collect();
        prop_assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            match (x, y) {
                (Ok(x), Ok(y)) => {
                    for (p, q) in [(x.t, y.t), (x.x, y.x), (x.y, y.y), (x.theta, y.theta), (x.v, y.v), (x.omega, y.omega)] {
                        prop_assert!(p.is_finite());
                        prop_assert_eq!(p.to_bits(), q.to_bits());
                    }
                    prop_assert_eq!(x.target_index, y.target_index);
                    prop_assert!(x.theta > -PI && x.theta <= PI);
                    if let Some(m) = v_max {
                        prop_assert!(x.v.abs() <= m);
                    }
                }
                // A limited robot may stall; identically in both runs.
                (Err(e), Err(f)) => prop_assert_eq!(e, f),
                _ => prop_assert!(false, "runs diverged"),
            }
        }
    }
}

//! The fleet's separation keeper over random fleets: with it on, no two
//! robots ever end an RK4 step closer than `min_separation`, whatever the
//! contour, vicinity, limits, starts and drop-outs; with it off, every
//! robot is its simulation alone. Closed forms of a team's idleness, with
//! and without a drop-out, and its detection probability.

use std::collections::BTreeMap;
use std::sync::Arc;

use nalgebra::Point2;
use patrol_core::contour::{Circle, Contour, Direction, Polygon, Sampling};
use patrol_core::robot::{
    Dropout, EndCondition, FleetSimulation, FleetSimulationError, RobotConfig, RobotParams,
    RobotSample, RunConfig, SeparationConfig, Simulation,
};
use patrol_core::{Adaptation, ChaosSpec, Orientation, Plan, Planner, Vicinity};
use proptest::prelude::*;

fn contour() -> impl Strategy<Value = Contour> {
    prop_oneof![
        (3.0..12.0f64).prop_map(|r| Contour::Circle(
            Circle::new(Point2::new(0.0, 0.0), r, 0.3, Direction::CounterClockwise).unwrap()
        )),
        (4.0..15.0f64, 3.0..10.0f64).prop_map(|(w, h)| Contour::Polygon(
            Polygon::new(vec![
                Point2::new(0.0, 0.0),
                Point2::new(w, 0.0),
                Point2::new(w, h),
                Point2::new(0.0, h),
            ])
            .unwrap()
        )),
    ]
}

/// A fleet's robots: each on its own keyed orbit from its own start.
fn planners(contour: &Contour, samples: u64, diameter: f64, starts: &[u64]) -> Vec<Planner> {
    let sampled = Arc::new(contour.sample(Sampling::Count(samples)).unwrap());
    let vicinity = Vicinity::new(Adaptation::Paper { diameter }, Orientation::Fixed).unwrap();
    starts
        .iter()
        .enumerate()
        .map(|(i, &start)| {
            let chaos = ChaosSpec::from_key(&format!("robot {i}")).unwrap();
            let plan = Plan::new(Arc::clone(&sampled), vicinity, chaos);
            plan.waypoints_from(plan.state_at(start).unwrap())
        })
        .collect()
}

fn robot(v_max: Option<f64>, acceleration: Option<f64>) -> RobotParams {
    RobotParams::try_from(RobotConfig {
        v_max,
        linear_acceleration: acceleration,
        ..RobotConfig::default()
    })
    .unwrap()
}

/// Every state of a run, by step time (output every step).
fn states_by_time(fleet: &mut FleetSimulation) -> BTreeMap<u64, Vec<(usize, RobotSample)>> {
    let mut by_time: BTreeMap<u64, Vec<(usize, RobotSample)>> = BTreeMap::new();
    for sample in fleet.by_ref() {
        // A deadlocked run fails with a stall: the states before it count.
        let Ok(s) = sample else { break };
        by_time
            .entry((s.sample.t * 100.0).round() as u64)
            .or_default()
            .push((s.robot, s.sample));
    }
    by_time
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn the_keeper_never_lets_two_robots_closer_than_min_separation(
        contour in contour(),
        samples in 20u64..80,
        diameter in 0.05..2.0f64,
        min_separation in 0.2..1.5f64,
        starts in prop::collection::btree_set(0u64..80, 2..6),
        v_max in prop::option::of(0.3..2.0f64),
        acceleration in prop::option::of(0.5..4.0f64),
        duration in 20.0..80.0f64,
        dropout in prop::option::of((0usize..6, 1.0..60.0f64, any::<bool>())),
    ) {
        let starts: Vec<u64> = starts.into_iter().map(|s| s % samples).collect();
        let mut run = RunConfig::new(EndCondition::Duration(duration));
        run.output_interval = 0.01;
        let keep = SeparationConfig { min_separation, keep: true };
        // A robot may drop out, and the others hold to spread again: held
        // robots are obstacles like any other.
        let k = starts.len();
        let fleet = FleetSimulation::new(
            planners(&contour, samples, diameter, &starts),
            &contour,
            robot(v_max, acceleration),
            run,
            Some(keep),
        )
        .and_then(|fleet| match dropout {
            Some((robot, time, respread)) => {
                fleet.with_dropouts(&[Dropout { robot: robot % k, time }], respread)
            }
            None => Ok(fleet),
        });
        let mut fleet = match fleet {
            Ok(fleet) => fleet,
            // Starts closer than the separation (or on one sample) are
            // refused up front.
            Err(FleetSimulationError::StartTooClose { distance, .. }) => {
                prop_assert!(distance < min_separation);
                return Ok(());
            }
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        let by_time = states_by_time(&mut fleet);
        prop_assert!(!by_time.is_empty());
        for (t, states) in &by_time {
            for (a, (i, p)) in states.iter().enumerate() {
                for (j, q) in &states[a + 1..] {
                    let d = (p.x - q.x).hypot(p.y - q.y);
                    prop_assert!(
                        d >= min_separation,
                        "robots {i} and {j} {d} m apart at t = {} s (min {min_separation})",
                        *t as f64 / 100.0
                    );
                }
            }
        }
        let report = fleet.report();
        prop_assert!(report.closest.unwrap().distance >= min_separation);
        prop_assert_eq!(report.separation.unwrap().violation_count, 0);
    }

    #[test]
    fn without_a_keeper_every_robot_is_its_simulation_alone(
        contour in contour(),
        samples in 20u64..60,
        diameter in 0.05..2.0f64,
        starts in prop::collection::btree_set(0u64..60, 1..5),
        v_max in prop::option::of(0.3..2.0f64),
        laps in 1u64..3,
    ) {
        let starts: Vec<u64> = starts.into_iter().map(|s| s % samples).collect();
        let robot = robot(v_max, None);
        let run = RunConfig::new(EndCondition::Laps(laps));
        let k = starts.len() as u64;
        let each = RunConfig { max_steps: run.max_steps / k, ..run };
        let fleet_planners = planners(&contour, samples, diameter, &starts);
        let alone: Vec<Vec<RobotSample>> = fleet_planners
            .iter()
            .map(|p| {
                Simulation::following(p.clone(), &contour, robot, each)
                    .unwrap()
                    .map(Result::unwrap)
                    .collect()
            })
            .collect();
        let monitored = SeparationConfig { min_separation: 0.5, keep: false };
        let fleet = FleetSimulation::new(fleet_planners, &contour, robot, run, Some(monitored)).unwrap();
        let mut together = vec![Vec::new(); starts.len()];
        for s in fleet {
            let s = s.unwrap();
            together[s.robot].push(s.sample);
        }
        prop_assert_eq!(together, alone);
    }
}

/// Perimeter patrol's closed form (Czyzowicz et al.): k robots evenly
/// spaced on a circle of perimeter L, sweeping it at speed v with sensors
/// of range r, leave each point unseen for at most (L − 2rk)/(k·v). The
/// robots here are the deterministic sweep (no vicinity: every waypoint on
/// the contour), at the team's measured mean speed; the estimate's error
/// comes from the sensor's footprint on the curve (a chord of 2r spans an
/// arc of 4R·asin(r/2R), longer by r³/(12R²)), the boundary points r/4
/// apart, the robots cutting inside the circle between waypoints and their
/// speed varying along each sample interval, together well under 1 %
/// here (0.03 % for one robot, 0.4 % for eight).
/// A circle of R = 10 m about the origin, for the sweepers.
fn sweepers_circle() -> Contour {
    Contour::Circle(
        Circle::new(
            Point2::new(0.0, 0.0),
            10.0,
            0.0,
            Direction::CounterClockwise,
        )
        .unwrap(),
    )
}

/// `k` robots sweeping `circle` (sampled `samples` times) from samples
/// `samples / k` apart: a vicinity of a micrometre puts every waypoint on
/// the contour.
fn sweepers(circle: &Contour, samples: u64, k: u64) -> Vec<Planner> {
    let sampled = Arc::new(circle.sample(Sampling::Count(samples)).unwrap());
    let vicinity = Vicinity::new(
        Adaptation::Fit {
            diameter: patrol_core::vicinity::MIN_DIAMETER,
        },
        Orientation::Fixed,
    )
    .unwrap();
    (0..k)
        .map(|i| {
            let plan = Plan::new(
                Arc::clone(&sampled),
                vicinity,
                ChaosSpec::from_key("sweep").unwrap(),
            );
            plan.waypoints_from(plan.state_at(i * samples / k).unwrap())
        })
        .collect()
}

#[test]
fn evenly_spaced_sweepers_on_a_circle_meet_the_closed_form_idleness() {
    let circle = sweepers_circle();
    let perimeter = circle.perimeter();
    for (k, r) in [(1usize, 1.0), (2, 1.0), (4, 0.5), (4, 2.0), (8, 1.0)] {
        let planners = sweepers(&circle, 400, k as u64);
        let mut run = RunConfig::new(EndCondition::Laps(3));
        run.surveillance = Some(patrol_core::robot::SurveillanceConfig {
            sensor_range: r,
            spacing: None,
        });
        let robot = RobotParams::default();
        let full = FleetSimulation::new(planners, &circle, robot, run, None)
            .unwrap()
            .run_to_end()
            .unwrap();
        let team = full.surveillance.unwrap();
        let closed = (perimeter - 2.0 * r * k as f64) / (k as f64 * team.mean_speed);
        assert_eq!(team.ideal_worst_idleness, closed);
        let error = team.report.worst_idleness / closed - 1.0;
        assert!(
            error.abs() < 0.01,
            "k = {k}, r = {r}: worst idleness {} s against the closed form's {closed} s",
            team.report.worst_idleness
        );
    }
}

/// A team of three on a circle, each robot with a sensor: the boundary's
/// idleness profile of one run.
fn team_profile(
    contour: &Contour,
    vicinity: Vicinity,
    fleet_chaos: &ChaosSpec,
) -> (Vec<patrol_core::robot::PointIdleness>, f64) {
    let sampled = Arc::new(contour.sample(Sampling::Count(60)).unwrap());
    let seeds = patrol_core::ValidatedSeeds::default();
    let planners = ["alpha", "bravo", "charlie"]
        .iter()
        .enumerate()
        .map(|(i, id)| {
            let chaos = patrol_core::fleet::robot_chaos(fleet_chaos, id, &seeds).unwrap();
            let plan = Plan::new(Arc::clone(&sampled), vicinity, chaos);
            plan.waypoints_from(plan.state_at(i as u64 * 20).unwrap())
        })
        .collect();
    let mut run = RunConfig::new(EndCondition::Duration(90.0));
    run.surveillance = Some(patrol_core::robot::SurveillanceConfig {
        sensor_range: 0.8,
        spacing: None,
    });
    let mut fleet =
        FleetSimulation::new(planners, contour, RobotParams::default(), run, None).unwrap();
    let report = fleet.run_to_end().unwrap();
    (
        fleet.surveillance_profile().unwrap(),
        report.surveillance.unwrap().report.worst_idleness,
    )
}

/// Detection probability (Agmon, Kraus & Kaminka 2008): a deterministic
/// sweep detects everywhere once τ reaches its worst idleness and nowhere
/// at its weakest point below it; a chaotic fleet's estimate over n
/// secrets converges, its Wilson intervals narrowing as n grows.
#[test]
fn detection_probability_of_a_sweep_and_of_a_chaotic_fleet() {
    use patrol_core::robot::detection::{DetectionTally, Z_95};
    let circle = Contour::Circle(
        Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap(),
    );
    let micrometre = Vicinity::new(
        Adaptation::Fit {
            diameter: patrol_core::vicinity::MIN_DIAMETER,
        },
        Orientation::Fixed,
    )
    .unwrap();
    let (sweep, sweep_worst) =
        team_profile(&circle, micrometre, &ChaosSpec::from_key("sweep").unwrap());
    let mut at_worst = DetectionTally::new(sweep_worst).unwrap();
    at_worst.add(&sweep).unwrap();
    let e = at_worst.estimate(Z_95).unwrap();
    assert_eq!(e.weakest.probability, 1.0);
    assert_eq!(e.mean, 1.0);
    let mut below = DetectionTally::new(sweep_worst - 0.5).unwrap();
    below.add(&sweep).unwrap();
    assert_eq!(below.estimate(Z_95).unwrap().weakest.probability, 0.0);

    // The chaotic fleet over 256 secrets: at the sweep's worst idleness it
    // almost never detects at its weakest point (unpredictable patrols are
    // slower along the boundary); at 1.2 times it, it sometimes does.
    let fleet = ChaosSpec::keyed(
        patrol_core::HenonParams::CLASSICAL,
        patrol_core::Reseeding::new(
            patrol_core::ChaosSecret::from_hex(
                "6c1f0e9d8b7a65432f1e0d9c8b7a6f5e4d3c2b1a0f9e8d7c6b5a493827161504",
            )
            .unwrap(),
            8,
        )
        .unwrap(),
    )
    .unwrap();
    let vicinity = Vicinity::new(Adaptation::Fit { diameter: 1.5 }, Orientation::Fixed).unwrap();
    let seeds = patrol_core::ValidatedSeeds::default();
    let mut at_sweep_worst = DetectionTally::new(sweep_worst).unwrap();
    let mut tally = DetectionTally::new(1.2 * sweep_worst).unwrap();
    let mut estimates = Vec::new();
    for n in 0..256u64 {
        let trial = patrol_core::fleet::trial_chaos(&fleet, n, &seeds).unwrap();
        let profile = team_profile(&circle, vicinity, &trial).0;
        at_sweep_worst.add(&profile).unwrap();
        tally.add(&profile).unwrap();
        if [16, 64, 256].contains(&tally.runs()) {
            estimates.push(tally.estimate(Z_95).unwrap());
        }
    }
    assert!(at_sweep_worst.estimate(Z_95).unwrap().weakest.probability < 0.05);
    let [few, some, many] = [&estimates[0], &estimates[1], &estimates[2]];
    // Secrets differ: some runs detect where others do not.
    assert!(
        many.points
            .iter()
            .any(|p| p.detected > 0 && p.detected < 256)
    );
    let width = |e: &patrol_core::robot::detection::DetectionEstimate| {
        e.points
            .iter()
            .map(|p| p.interval.1 - p.interval.0)
            .fold(0.0, f64::max)
    };
    assert!(width(many) < width(some) && width(some) < width(few));
    assert!(width(many) < 0.13, "{}", width(many));
    // The estimate at 256 secrets lies within the 64-secret interval at
    // nearly every point.
    let inside = some
        .points
        .iter()
        .zip(&many.points)
        .filter(|(s, m)| s.interval.0 <= m.probability && m.probability <= s.interval.1)
        .count();
    assert!(inside as f64 >= 0.9 * many.points.len() as f64, "{inside}");
    let weakest = many.weakest;
    assert!(weakest.probability > 0.0 && weakest.probability < many.mean);
    assert!(weakest.interval.0 < weakest.probability && weakest.probability < weakest.interval.1);
}

/// Four sweepers evenly spread on a circle of R = 10 m (sensor 1 m); the
/// robot at `dropping` drops out at `at` seconds, and the others spread
/// again (or not).
fn sweepers_with_a_dropout(
    respread: bool,
    at: f64,
    stall_timeout: f64,
) -> patrol_core::robot::FleetReport {
    let circle = sweepers_circle();
    let planners = sweepers(&circle, 400, 4);
    let mut run = RunConfig::new(EndCondition::Laps(6));
    run.surveillance = Some(patrol_core::robot::SurveillanceConfig {
        sensor_range: 1.0,
        spacing: None,
    });
    let robot = RobotParams::try_from(RobotConfig {
        stall_timeout,
        ..RobotConfig::default()
    })
    .unwrap();
    FleetSimulation::new(planners, &circle, robot, run, None)
        .unwrap()
        .with_dropouts(&[Dropout { robot: 2, time: at }], respread)
        .unwrap()
        .run_to_end()
        .unwrap()
}

#[test]
fn a_robot_drops_out_and_the_others_spread_again_to_the_closed_form() {
    let perimeter = std::f64::consts::TAU * 10.0;
    let r = 1.0;
    let stall_timeout = 30.0;
    let kept = sweepers_with_a_dropout(true, 100.0, stall_timeout);
    let [dropout] = kept.dropouts.as_slice() else {
        panic!("{:?}", kept.dropouts)
    };
    assert_eq!((dropout.robot, dropout.time), (2, 100.0));
    assert_eq!(
        kept.robots[2].time, 100.0,
        "robot 2 stops where it drops out"
    );
    let holders: Vec<usize> = dropout.holds.iter().map(|&(i, _)| i).collect();
    assert_eq!(holders, [0, 1, 3]);
    // Robots a quarter lap apart with one gone: one waits none, the
    // others L/12 and L/6 of travel, longer than their stall timeout.
    let mut holds: Vec<f64> = dropout.holds.iter().map(|&(_, h)| h).collect();
    holds.sort_by(f64::total_cmp);
    assert_eq!(holds[0], 0.0);
    assert!((holds[2] / holds[1] - 2.0).abs() < 0.01, "{holds:?}");
    assert!(holds[2] > stall_timeout);
    let settled = dropout.settled_at.unwrap();
    assert!((settled - (100.0 + holds[2])).abs() < 1e-9, "{settled}");

    let [before, respreading, after, ..] = kept.phases.as_slice() else {
        panic!("{:?}", kept.phases)
    };
    assert_eq!(before.robots, [0, 1, 2, 3]);
    assert!((before.spread_at_start - 1.0).abs() < 1e-3);
    assert!(respreading.respreading && !after.respreading);
    assert_eq!((respreading.start, respreading.end), (100.0, settled));
    assert!((respreading.spread_at_start - 1.5).abs() < 0.01);
    assert!(respreading.spread_at_end < 1.01, "{respreading:?}");
    assert_eq!(after.robots, [0, 1, 3]);
    // Evenly spread again: three sweepers' worst idleness (L − 2rk)/(k·v).
    let team = after.surveillance.unwrap();
    let closed = (perimeter - 2.0 * r * 3.0) / (3.0 * team.mean_speed);
    assert_eq!(team.ideal_worst_idleness, closed);
    let error = team.report.worst_idleness / closed - 1.0;
    assert!(error.abs() < 0.01, "{team:?} against {closed} s");
    // Later phases: robots ending their six laps one after the other.
    assert!(kept.phases[3..].iter().all(|p| p.robots.len() < 3));

    // Not re-spread, the three keep the dropped robot's gap of L/2.
    let left = sweepers_with_a_dropout(false, 100.0, stall_timeout);
    assert!(left.dropouts[0].holds.is_empty() && left.dropouts[0].settled_at.is_none());
    let after = &left.phases[1];
    assert!(!after.respreading);
    assert!((after.spread_at_start - 1.5).abs() < 0.01);
    let team = after.surveillance.unwrap();
    let gap = (0.5 * perimeter - 2.0 * r) / team.mean_speed;
    let error = team.report.worst_idleness / gap - 1.0;
    assert!(error.abs() < 0.01, "{team:?} against {gap} s");
    // The runs are one until the drop-out.
    assert_eq!(left.phases[0], kept.phases[0]);
}

//! The paper's robot experiments (§5): the three case studies run and stay
//! bounded, the spline's lap length against the paper's 73.13 m and Fig. 11,
//! and the diameter recommendation of §5.3.

use nalgebra::Point2;
use patrol_core::contour::{Contour, Sampling};
use patrol_core::robot::{
    DiameterAdaptation, EndCondition, RobotParams, RunConfig, Simulation, SweepConfig,
    VicinitySweep,
};
use patrol_core::{Adaptation, Orientation, Plan, Vicinity, paper};

/// The paper's lap length at d = 0.6 (§5.3), metres.
const PAPER_LAP_LENGTH: f64 = 73.13;

/// The spline of Fig. 10 sampled at p = 220, with eq. (10) at diameter `d`.
fn spline_plan(spline: &Contour, d: f64) -> Plan {
    Plan::new(
        spline
            .sample(Sampling::Count(paper::SPLINE_SAMPLES))
            .unwrap(),
        Vicinity::new(Adaptation::Paper { diameter: d }, Orientation::Fixed).unwrap(),
        paper::chaos(),
    )
}

/// Runs to the end, sampling every step, and checks every sample is finite
/// and within `bound` of the contour; returns the simulation.
fn run_bounded(
    plan: Plan,
    contour: &Contour,
    robot: RobotParams,
    laps: u64,
    bound: f64,
) -> Simulation {
    let mut run = RunConfig::new(EndCondition::Laps(laps));
    run.output_interval = robot.dt();
    let mut sim = Simulation::new(plan, contour, robot, run).unwrap();
    let mut farthest: f64 = 0.0;
    for sample in sim.by_ref() {
        let s = sample.unwrap();
        for value in [s.t, s.x, s.y, s.theta, s.v, s.omega] {
            assert!(value.is_finite());
        }
        farthest = farthest.max(contour.distance_to_curve(Point2::new(s.x, s.y)));
    }
    assert!(
        farthest < bound,
        "the robot strayed {farthest} m from the contour"
    );
    assert_eq!(sim.laps().len() as u64, laps);
    // The lap metric measures the same thing over the same positions.
    let lap_max = sim.lap_summary().unwrap().max_distance_from_contour;
    approx::assert_relative_eq!(lap_max, farthest, max_relative = 1e-9);
    sim
}

/// §5.2: R = 5, p = 40, no adaptation, k1 = 1.5, k2 = 4 (Fig. 6). The Hénon
/// offsets reach 1.19 m from the circle; the robot, which cuts corners, about
/// 1.14 m.
#[test]
fn paper_circle_runs_and_stays_bounded() {
    let circle = paper::circle();
    let plan = Plan::new(
        circle
            .sample(Sampling::Count(paper::CIRCLE_SAMPLES))
            .unwrap(),
        Vicinity::NONE,
        paper::chaos(),
    );
    let sim = run_bounded(plan, &circle, RobotParams::default(), 5, 1.25);
    let summary = sim.lap_summary().unwrap();
    // The attractor spreads the waypoints well out from the circle…
    assert!(summary.max_distance_from_contour > 1.0);
    // …so a lap is far longer than the 31.4 m circle.
    assert!(
        summary.min_length > 45.0 && summary.max_length < 60.0,
        "{summary:?}"
    );
}

/// Fig. 9: the concave polygon, d = 1.6 with eq. (10), k1 = 1.5, k2 = 4,
/// five laps. The paper does not give p; 100 samples (0.29 m apart) is used.
/// Eq. (10) keeps waypoints within 0.78 m of the polygon here.
#[test]
fn paper_polygon_runs_five_laps_and_stays_bounded() {
    let polygon = paper::polygon();
    let plan = Plan::new(
        polygon
            .sample(Sampling::Count(paper::POLYGON_SAMPLES))
            .unwrap(),
        Vicinity::new(
            Adaptation::Paper {
                diameter: paper::POLYGON_DIAMETER,
            },
            Orientation::Fixed,
        )
        .unwrap(),
        paper::chaos(),
    );
    let sim = run_bounded(plan, &polygon, RobotParams::default(), 5, 0.8);
    assert!(sim.lap_summary().unwrap().max_distance_from_contour > 0.6);
}

/// Fig. 12: the spline, 220 samples, d = 0.6 with eq. (10), k1 = 1.5,
/// k2 = 2.5, two laps. Waypoints lie within 0.42 m of the curve.
#[test]
fn paper_spline_runs_two_laps_and_stays_bounded() {
    let spline = paper::spline();
    let plan = spline_plan(&spline, paper::SPLINE_DIAMETER);
    let sim = run_bounded(plan, &spline, paper::spline_robot(), 2, 0.42);
    assert!(sim.lap_summary().unwrap().max_distance_from_contour > 0.3);
}

/// §5.3: at d = 0.6 the paper's lap is 73.13 m. Ten laps of the spline robot
/// from seed (0.1, 0.1) average 74.04 m (+1.2 %; laps range from 70.3 to
/// 78.2 m).
///
/// **Switch radius.** The paper does not state one, and it is what the lap
/// length depends on most: a wider radius cuts more of each corner. We use
/// the contour's sample spacing, Δs = perimeter / p = 14.97 / 220 = 0.068 m:
/// the plan resolves the boundary at Δs (the mobile frame advances Δs per
/// waypoint), so a robot within Δs of a waypoint is there at the plan's own
/// resolution. Mean lap over ten laps at d = 0.6 against the radius:
///
/// | switch radius (m) | 0.05 | 0.06 | Δs = 0.068 | 0.07 | 0.08 | 0.09 | 0.10 |
/// |---|---|---|---|---|---|---|---|
/// | lap length (m)    | 79.84 | 76.61 | 74.04 | 73.43 | 70.37 | 67.42 | 64.55 |
/// | lap time (s)      | 344.5 | 315.3 | 294.7 | 290.1 | 268.8 | 249.7 | 232.8 |
///
/// so every radius from 0.05 m (the default) to 0.09 m lands within 10 %;
/// 73.13 m itself falls near 0.071 m. Counting waypoint-to-waypoint
/// distances instead gives 83.61 m (+14 %): the robot path is not the
/// waypoint polygon (it cuts corners, and curves and reverses while turning).
///
/// **Initial pose.** The default, on `C[0]` heading along the tangent. It
/// matters only for lap 0: starting at the origin instead changes the
/// ten-lap mean by 0.15 m.
///
/// **Lap time.** The paper's 243.18 s (0.30 m/s) is not reproduced by the
/// same robot: with k1 = 1.5 the law slows as `v = k1·ρ` near every waypoint
/// and the simulated lap takes 294.7 s (0.25 m/s). A radius of about 0.094 m
/// would match the time but give a 66 m lap, so no single radius matches
/// both; the paper's lap time is better read, as its procedure does, as the
/// lap length at the robot's mean speed (73.13 m / 0.3 m/s ≈ 244 s).
///
/// dt = 10 ms (the default); at dt = 1 ms the mean is 73.88 m (the target
/// switches up to one step late).
#[test]
fn spline_lap_length_is_within_ten_percent_of_the_paper() {
    let spline = paper::spline();
    let plan = spline_plan(&spline, paper::SPLINE_DIAMETER);
    let mut sim = Simulation::new(
        plan,
        &spline,
        paper::spline_robot(),
        RunConfig::new(EndCondition::Laps(10)),
    )
    .unwrap();
    let summary = sim.run_to_end().unwrap().laps.unwrap();
    assert_eq!(summary.laps, 10);
    let relative = summary.mean_length / PAPER_LAP_LENGTH - 1.0;
    assert!(relative.abs() < 0.10, "mean lap {} m", summary.mean_length);
    assert!(relative.abs() < 0.02, "mean lap {} m", summary.mean_length);
    assert!(
        summary.min_length > 69.0 && summary.max_length < 80.0,
        "{summary:?}"
    );
}

fn spline_sweep(laps: u64) -> VicinitySweep {
    let spline = paper::spline();
    let sampled = spline
        .sample(Sampling::Count(paper::SPLINE_SAMPLES))
        .unwrap();
    VicinitySweep::new(
        spline,
        sampled,
        paper::chaos(),
        SweepConfig {
            adaptation: DiameterAdaptation::Paper,
            robot: paper::spline_robot(),
            laps,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Fig. 11: lap length grows with d over 0.2…1.0 (59 m to 97 m over five
/// laps), and d = 0.6 is the one nearest the paper's lap.
#[test]
fn lap_length_grows_with_the_diameter() {
    let points = spline_sweep(5).sweep(0.2, 1.0, 9).unwrap();
    let lengths: Vec<f64> = points.iter().map(|p| p.laps.mean_length).collect();
    assert!(lengths.windows(2).all(|w| w[1] > w[0]), "{lengths:?}");
    assert!(lengths[0] > 55.0 && lengths[0] < 62.0, "{lengths:?}");
    assert!(lengths[8] > 92.0 && lengths[8] < 100.0, "{lengths:?}");
    let nearest = points
        .iter()
        .min_by(|a, b| {
            (a.laps.mean_length - PAPER_LAP_LENGTH)
                .abs()
                .total_cmp(&(b.laps.mean_length - PAPER_LAP_LENGTH).abs())
        })
        .unwrap();
    approx::assert_relative_eq!(nearest.diameter, paper::SPLINE_DIAMETER, epsilon = 1e-12);
    // Lap time grows too, and more slowly: the robot is faster on longer legs.
    assert!(
        points
            .windows(2)
            .all(|w| w[1].laps.mean_time > w[0].laps.mean_time)
    );
    assert!(points[8].laps.mean_speed > points[0].laps.mean_speed);
}

/// §5.3 by program: 0.3 m/s and 4 minutes. The recommended d, simulated
/// afresh, gives a lap that at 0.3 m/s takes 240 s within 5 %, and lies near
/// the paper's 0.6.
#[test]
fn recommendation_meets_the_lap_time_at_the_mean_speed() {
    let sweep = spline_sweep(5);
    let rec = sweep.recommend(paper::lap_time_target()).unwrap();
    assert!(rec.diameter > 0.5 && rec.diameter < 0.65, "{rec:?}");
    assert!(rec.relative_error.abs() <= 0.01);

    // An independent simulation of the recommended diameter.
    let spline = paper::spline();
    let plan = spline_plan(&spline, rec.diameter);
    let mut sim = Simulation::new(
        plan,
        &spline,
        paper::spline_robot(),
        RunConfig::new(EndCondition::Laps(5)),
    )
    .unwrap();
    let lap = sim.run_to_end().unwrap().laps.unwrap().mean_length;
    let lap_time = lap / paper::TARGET_SPEED;
    assert!(
        (lap_time / paper::TARGET_LAP_TIME - 1.0).abs() < 0.05,
        "{lap_time} s"
    );
    assert_eq!(lap, rec.lap_length);
}

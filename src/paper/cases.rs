//! The paper's case studies (§5) and the facts about the map it quotes (§2),
//! each computed once by `patrol-core`; the figures and the numbers read
//! them.
//!
//! The cases themselves (contours, seed, sample counts, diameters, the
//! spline robot) are [`patrol_core::paper`]'s, with the settings the paper
//! leaves open; the robot is integrated by RK4 at 10 ms from `C[0]`, heading
//! along the contour (the defaults). What is here is how `patrol paper` runs
//! them.

use std::sync::Arc;

use patrol_core::analysis::bifurcation::count_distinct;
use patrol_core::analysis::{
    BifurcationColumn, BifurcationSpec, Containment, FixedFrameEstimate, LyapunovSpectrum,
    bifurcation_composite, bifurcation_map, containment, fixed_frame_exponent, lyapunov_spectrum,
};
use patrol_core::contour::{Contour, SampledContour, Sampling};
use patrol_core::paper;
use patrol_core::robot::{
    DiameterAdaptation, EndCondition, LapSummary, Recommendation, RobotConfig, RobotParams,
    RunConfig, Simulation, SweepConfig, SweepPoint, VicinitySweep,
};
use patrol_core::trapping::{OMEGA_VERTICES, signed_distance_to_boundary};
use patrol_core::{Adaptation, HenonParams, HenonState, Orientation, Plan, Vicinity};

use super::{At as _, PaperError};

pub use patrol_core::paper::{SEED, TARGET_LAP_TIME, TARGET_SPEED};

/// Steps discarded before the Lyapunov average.
pub const LYAPUNOV_TRANSIENT: u64 = 1_000;
/// Steps of the Lyapunov average.
pub const LYAPUNOV_ITERATIONS: u64 = 10_000_000;
/// Waypoints of the stationary-frame estimate on the circle.
pub const FIXED_FRAME_STEPS: u64 = 1_000_000;
/// Attractor points drawn in Fig. 1 (after the transient).
pub const ATTRACTOR_POINTS: usize = 30_000;
/// Points per edge of ∂Ω whose images draw H(Ω) in Fig. 1.
pub const IMAGE_POINTS_PER_EDGE: usize = 200;
/// Points per edge of ∂Ω whose images measure the margin of H(Ω) in Ω.
pub const MARGIN_POINTS_PER_EDGE: usize = 25_000;
/// The values of `a` at which the composite diagram's branches are counted.
pub const BRANCH_COUNT_AT: [f64; 3] = [0.1, 0.2, 0.3];
/// Two abscissae closer than this are one branch.
pub const BRANCH_TOLERANCE: f64 = 1e-6;
/// Laps of the spline robot averaged for the lap length at each d.
pub const SPLINE_LAPS: u64 = 10;
/// Switch radii tried on the spline at d = 0.6, metres, besides the sample
/// spacing.
pub const SWITCH_RADII: [f64; 6] = [0.05, 0.06, 0.07, 0.08, 0.09, 0.10];
/// The diameters of Fig. 11: 0.20, 0.25, …, 1.00 m.
pub fn sweep_diameters() -> impl Iterator<Item = f64> {
    (4..=20).map(|k| f64::from(k) / 20.0)
}

/// A bifurcation diagram and how it was computed.
#[derive(Debug, Clone)]
pub struct Diagram {
    pub spec: BifurcationSpec,
    pub columns: Vec<BifurcationColumn>,
}

impl Diagram {
    /// Every recorded point `(a, x)`.
    pub fn points(&self) -> Vec<[f64; 2]> {
        self.columns
            .iter()
            .flat_map(|c| c.values.iter().map(move |&x| [c.a, x]))
            .collect()
    }

    pub fn escaped(&self) -> usize {
        self.columns.iter().filter(|c| c.escaped).count()
    }
}

/// One robot case: the contour, its samples, the vicinity and the robot.
#[derive(Debug, Clone)]
pub struct Case {
    pub contour: Contour,
    pub sampled: Arc<SampledContour>,
    pub vicinity: Vicinity,
    pub robot: RobotParams,
    pub laps: u64,
}

impl Case {
    fn plan(&self) -> Plan {
        Plan::new(Arc::clone(&self.sampled), self.vicinity, paper::chaos())
    }
}

/// A case simulated: the robot's path, the waypoints it was given, its laps,
/// and how far the waypoints stray.
#[derive(Debug, Clone)]
pub struct Run {
    pub case: Case,
    pub path: Vec<[f64; 2]>,
    pub waypoints: Vec<[f64; 2]>,
    pub laps: LapSummary,
    pub containment: Containment,
}

/// Everything the figures and the numbers need.
#[derive(Debug, Clone)]
pub struct Results {
    pub spectrum: LyapunovSpectrum,
    pub fixed_frame: FixedFrameEstimate,
    /// Ω's boundary, closed.
    pub omega: Vec<[f64; 2]>,
    /// H(∂Ω), closed.
    pub omega_image: Vec<[f64; 2]>,
    /// Least distance from H(∂Ω) to ∂Ω (positive: inside).
    pub omega_margin: f64,
    pub attractor: Vec<[f64; 2]>,
    pub map_diagram: Diagram,
    pub composite_diagram: Diagram,
    /// `(a, branches)` at [`BRANCH_COUNT_AT`].
    pub branches: Vec<(f64, usize)>,
    /// Least and most branches over Fig. 7's columns with `a ≤ 0.3`.
    pub figure_branches: (usize, usize),
    pub circle: Run,
    pub polygon: Run,
    pub spline: Run,
    /// Lap figures of the spline robot at d = 0.6 over [`SPLINE_LAPS`] laps.
    pub spline_lap: LapSummary,
    /// Fig. 11.
    pub sweep: Vec<SweepPoint>,
    /// The d whose lap at 0.3 m/s takes 240 s.
    pub recommendation: Recommendation,
    /// `(switch radius, laps)` of the spline robot at d = 0.6.
    pub switch_radii: Vec<(f64, LapSummary)>,
}

fn case(
    contour: Contour,
    samples: u64,
    adaptation: Adaptation,
    robot: RobotParams,
    laps: u64,
) -> Result<Case, PaperError> {
    let sampled = Arc::new(contour.sample(Sampling::Count(samples)).at("sampling")?);
    Ok(Case {
        contour,
        sampled,
        vicinity: Vicinity::new(adaptation, Orientation::Fixed).at("the vicinity")?,
        robot,
        laps,
    })
}

fn simulate(case: Case) -> Result<Run, PaperError> {
    let plan = case.plan();
    let count = case.laps * case.sampled.len() as u64;
    let waypoints = plan
        .waypoints()
        .take(count as usize)
        .map(|w| w.map(|w| [w.x, w.y]))
        .collect::<Result<Vec<_>, _>>()
        .at("the waypoints")?;
    let measured = containment(&plan, &case.contour, plan.initial_state(), count)
        .at("containment")?
        .at("containment")?;
    let mut run = RunConfig::new(EndCondition::Laps(case.laps));
    run.output_interval = 0.05;
    let mut sim = Simulation::new(plan, &case.contour, case.robot, run).at("the simulation")?;
    let path = sim
        .by_ref()
        .map(|s| s.map(|s| [s.x, s.y]))
        .collect::<Result<Vec<_>, _>>()
        .at("the simulation")?;
    let laps = sim
        .lap_summary()
        .ok_or_else(|| PaperError::new("the simulation", "no lap completed"))?;
    Ok(Run {
        case,
        path,
        waypoints,
        laps,
        containment: measured,
    })
}

fn trapping_region() -> (Vec<[f64; 2]>, Vec<[f64; 2]>, f64) {
    let map = HenonParams::CLASSICAL;
    let on_edge = |i: usize, t: f64| {
        let (p, q) = (OMEGA_VERTICES[i], OMEGA_VERTICES[(i + 1) % 4]);
        HenonState::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y))
    };
    let omega = OMEGA_VERTICES.iter().map(|v| [v.x, v.y]).collect();
    let image = (0..4)
        .flat_map(|i| {
            (0..IMAGE_POINTS_PER_EDGE).map(move |k| {
                let h = map.step(on_edge(i, k as f64 / IMAGE_POINTS_PER_EDGE as f64));
                [h.x, h.y]
            })
        })
        .collect();
    let margin = (0..4)
        .flat_map(|i| (0..=MARGIN_POINTS_PER_EDGE).map(move |k| (i, k)))
        .map(|(i, k)| {
            let h = map.step(on_edge(i, k as f64 / MARGIN_POINTS_PER_EDGE as f64));
            signed_distance_to_boundary(h)
        })
        .fold(f64::INFINITY, f64::min);
    (omega, image, margin)
}

/// Fig. 2 and Fig. 7 share `a` ∈ [0, 1.4] at b = 0.3. The diagrams keep at
/// most about 140,000 points each; the renderer bins them to pixels.
fn diagram_spec(columns: u64, points: u64) -> BifurcationSpec {
    BifurcationSpec {
        a_min: 0.0,
        a_max: 1.4,
        b: 0.3,
        columns,
        transient: 2_000,
        points,
        seed: SEED,
    }
}

pub fn compute() -> Result<Results, PaperError> {
    let spectrum = lyapunov_spectrum(
        HenonParams::CLASSICAL,
        SEED,
        LYAPUNOV_TRANSIENT,
        LYAPUNOV_ITERATIONS,
        0,
    )
    .at("the Lyapunov spectrum")?;

    let circle_case = case(
        paper::circle(),
        paper::CIRCLE_SAMPLES,
        Adaptation::None,
        RobotParams::default(),
        3,
    )?;
    let fixed_frame =
        fixed_frame_exponent(&circle_case.plan(), LYAPUNOV_TRANSIENT, FIXED_FRAME_STEPS)
            .at("the stationary-frame exponent")?;

    let (omega, omega_image, omega_margin) = trapping_region();
    let attractor = HenonParams::CLASSICAL
        .orbit(SEED)
        .skip(LYAPUNOV_TRANSIENT as usize)
        .take(ATTRACTOR_POINTS)
        .map(|h| [h.x, h.y])
        .collect();

    // 1401 values of a (a step of 0.001), 100 points each.
    let spec = diagram_spec(1401, 100);
    let map_diagram = Diagram {
        spec,
        columns: bifurcation_map(&spec).at("the bifurcation diagram")?,
    };
    // 1121 values of a (0.00125 apart), three laps of 40 samples each, so
    // every sample, hence every branch, appears in every column.
    let spec = diagram_spec(1121, 120);
    let composite_diagram = Diagram {
        spec,
        columns: bifurcation_composite(&spec, &circle_case.sampled, Vicinity::NONE)
            .at("the composite bifurcation diagram")?,
    };
    let branches = BRANCH_COUNT_AT
        .iter()
        .map(|&a| {
            let spec = BifurcationSpec {
                a_min: a,
                a_max: a,
                columns: 1,
                points: 400,
                ..diagram_spec(1, 1)
            };
            let column = bifurcation_composite(&spec, &circle_case.sampled, Vicinity::NONE)
                .at("counting branches")?;
            Ok((a, count_distinct(&column[0].values, BRANCH_TOLERANCE)))
        })
        .collect::<Result<Vec<_>, PaperError>>()?;
    let figure_branches = composite_diagram
        .columns
        .iter()
        .filter(|c| c.a <= 0.3)
        .map(|c| count_distinct(&c.values, BRANCH_TOLERANCE))
        .fold((usize::MAX, 0), |(lo, hi), n| (lo.min(n), hi.max(n)));

    let circle = simulate(circle_case)?;
    let polygon = simulate(case(
        paper::polygon(),
        paper::POLYGON_SAMPLES,
        Adaptation::Paper {
            diameter: paper::POLYGON_DIAMETER,
        },
        RobotParams::default(),
        5,
    )?)?;
    let spline_contour = paper::spline();
    let robot = paper::spline_robot();
    let spline = simulate(case(
        spline_contour.clone(),
        paper::SPLINE_SAMPLES,
        Adaptation::Paper {
            diameter: paper::SPLINE_DIAMETER,
        },
        robot,
        2,
    )?)?;

    let sweeper = VicinitySweep::new(
        spline_contour,
        Arc::clone(&spline.case.sampled),
        paper::chaos(),
        SweepConfig {
            adaptation: DiameterAdaptation::Paper,
            robot,
            laps: SPLINE_LAPS,
            ..Default::default()
        },
    )
    .at("the vicinity sweep")?;
    let sweep = sweep_diameters()
        .map(|d| sweeper.evaluate(d))
        .collect::<Result<Vec<_>, _>>()
        .at("the vicinity sweep")?;
    let spline_lap = sweep
        .iter()
        .find(|p| p.diameter == paper::SPLINE_DIAMETER)
        .map(|p| p.laps)
        .ok_or_else(|| PaperError::new("the vicinity sweep", "d = 0.6 is not swept"))?;
    let recommendation = sweeper
        .recommend(paper::lap_time_target())
        .at("the recommendation")?;
    let mut radii = SWITCH_RADII.to_vec();
    radii.push(robot.switch_radius());
    radii.sort_by(f64::total_cmp);
    let switch_radii = radii
        .into_iter()
        .map(|radius| {
            let robot = RobotParams::try_from(RobotConfig {
                switch_radius: radius,
                ..robot.to_config()
            })
            .at("the switch radii")?;
            let sweep = VicinitySweep::new(
                spline.case.contour.clone(),
                Arc::clone(&spline.case.sampled),
                paper::chaos(),
                SweepConfig {
                    robot,
                    ..*sweeper.config()
                },
            )
            .at("the switch radii")?;
            let point = sweep
                .evaluate(paper::SPLINE_DIAMETER)
                .at("the switch radii")?;
            Ok((radius, point.laps))
        })
        .collect::<Result<Vec<_>, PaperError>>()?;

    Ok(Results {
        spectrum,
        fixed_frame,
        omega,
        omega_image,
        omega_margin,
        attractor,
        map_diagram,
        composite_diagram,
        branches,
        figure_branches,
        circle,
        polygon,
        spline,
        spline_lap,
        sweep,
        recommendation,
        switch_radii,
    })
}

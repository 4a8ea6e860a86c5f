//! The numbers the paper quotes, ours beside its own, as written to
//! `docs/paper/numbers.json`. Ours are full binary64 values; the README
//! rounds them.

use patrol_core::robot::LapSummary;
use serde::Serialize;

use super::cases::{self, Results, Run};

/// What the paper prints (§2, §5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperValues {
    /// λ1 as printed.
    pub lambda1: f64,
    /// The accepted λ1 for a = 1.4, b = 0.3 (Sprott 2003).
    pub lambda1_accepted: f64,
    /// λ2 as printed.
    pub lambda2: f64,
    /// Branches at the start of Fig. 7.
    pub branches: usize,
    /// Lap length of the spline at d = 0.6, metres.
    pub lap_length: f64,
    /// Its lap time, seconds.
    pub lap_time: f64,
    /// The chosen diameter, metres.
    pub diameter: f64,
    /// The robot's mean speed, m/s.
    pub mean_speed: f64,
    /// The wanted lap time, seconds.
    pub wanted_lap_time: f64,
}

/// The paper's values.
pub const PAPER: PaperValues = PaperValues {
    lambda1: 0.408,
    lambda1_accepted: 0.41922,
    lambda2: -1.62,
    branches: 21,
    lap_length: 73.13,
    lap_time: 243.18,
    diameter: 0.6,
    mean_speed: 0.3,
    wanted_lap_time: 240.0,
};

/// Lyapunov exponents of the Hénon map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Henon {
    pub a: f64,
    pub b: f64,
    pub seed: [f64; 2],
    pub transient: u64,
    pub iterations: u64,
    pub lambda1: f64,
    pub lambda2: f64,
    /// λ1 + λ2.
    pub sum: f64,
    /// ln |b|, which λ1 + λ2 equals since det J = −b.
    pub ln_b: f64,
}

/// λ1 of the composite system measured on the waypoints in the stationary
/// frame (the Lemma, eqs. 4–7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FixedFrame {
    pub contour: &'static str,
    pub steps: u64,
    pub lambda1: f64,
}

/// Ω and its image (Fig. 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trapping {
    /// Least distance from H(∂Ω) to ∂Ω, inward.
    pub image_margin: f64,
    pub boundary_points: usize,
}

/// Branches of the composite diagram (Fig. 7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Branches {
    /// `[a, count]` from 400 points after 2,000 steps.
    pub at: Vec<(f64, usize)>,
    pub tolerance: f64,
    /// Least and most over the figure's columns with a ≤ 0.3.
    pub figure_min: usize,
    pub figure_max: usize,
    pub figure_columns: usize,
    pub figure_points_per_column: u64,
}

/// Lap figures of a simulated case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Laps {
    pub laps: u64,
    pub mean_length: f64,
    pub min_length: f64,
    pub max_length: f64,
    pub mean_time: f64,
    pub mean_speed: f64,
    /// Largest distance of the robot from the contour, metres.
    pub max_robot_distance: f64,
}

impl From<LapSummary> for Laps {
    fn from(s: LapSummary) -> Self {
        Self {
            laps: s.laps,
            mean_length: s.mean_length,
            min_length: s.min_length,
            max_length: s.max_length,
            mean_time: s.mean_time,
            mean_speed: s.mean_speed,
            max_robot_distance: s.max_distance_from_contour,
        }
    }
}

/// One of the figures' robot cases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Case {
    pub samples: usize,
    pub perimeter: f64,
    pub diameter: Option<f64>,
    pub k1: f64,
    pub k2: f64,
    pub switch_radius: f64,
    pub dt: f64,
    /// Largest distance of a waypoint from the contour, metres.
    pub max_waypoint_distance: f64,
    pub run: Laps,
}

impl From<&Run> for Case {
    fn from(run: &Run) -> Self {
        let gains = run.case.robot.gains();
        Self {
            samples: run.case.sampled.len(),
            perimeter: run.case.sampled.perimeter(),
            diameter: run.case.vicinity.diameter(),
            k1: gains.k1(),
            k2: gains.k2(),
            switch_radius: run.case.robot.switch_radius(),
            dt: run.case.robot.dt(),
            max_waypoint_distance: run.containment.max_distance_to_curve,
            run: Laps::from(run.laps),
        }
    }
}

/// One diameter of Fig. 11.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepPoint {
    pub diameter: f64,
    pub mean_length: f64,
    pub min_length: f64,
    pub max_length: f64,
    pub mean_time: f64,
    /// `mean_length / 0.3 m/s`: the paper's way to a lap time.
    pub time_at_paper_speed: f64,
}

/// The spline case of §5.3 and Figs. 11–12.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplineLap {
    pub diameter: f64,
    pub switch_radius: f64,
    pub laps: Laps,
    /// `mean_length / 0.3 m/s`.
    pub time_at_paper_speed: f64,
    /// `mean_length / 73.13 − 1`.
    pub relative_to_paper: f64,
    pub sweep: Vec<SweepPoint>,
    /// The lap at d = 0.6 against the switch radius.
    pub switch_radii: Vec<SwitchRadius>,
}

/// The spline lap at d = 0.6 with another switch radius.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwitchRadius {
    pub switch_radius: f64,
    pub mean_length: f64,
    pub mean_time: f64,
    pub mean_speed: f64,
}

/// The d whose lap, at 0.3 m/s, takes 240 s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Recommendation {
    pub mean_speed: f64,
    pub lap_time_wanted: f64,
    pub diameter: f64,
    pub lap_length: f64,
    /// `lap_length / mean_speed`.
    pub lap_time: f64,
    pub relative_error: f64,
    pub simulated_lap_time: f64,
    pub simulations: usize,
}

/// Everything `docs/paper/README.md` quotes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Numbers {
    pub paper: PaperValues,
    pub henon: Henon,
    pub fixed_frame: FixedFrame,
    pub trapping_region: Trapping,
    pub branches: Branches,
    pub circle: Case,
    pub polygon: Case,
    pub spline: Case,
    pub spline_lap: SplineLap,
    pub recommendation: Recommendation,
}

impl From<&Results> for Numbers {
    fn from(r: &Results) -> Self {
        let [lambda1, lambda2] = r.spectrum.exponents;
        let params = patrol_core::HenonParams::CLASSICAL;
        let rec = &r.recommendation;
        Self {
            paper: PAPER,
            henon: Henon {
                a: params.a,
                b: params.b,
                seed: [cases::SEED.x, cases::SEED.y],
                transient: cases::LYAPUNOV_TRANSIENT,
                iterations: r.spectrum.iterations,
                lambda1,
                lambda2,
                sum: lambda1 + lambda2,
                ln_b: params.b.abs().ln(),
            },
            fixed_frame: FixedFrame {
                contour: "circle R = 5 m, p = 40, no adaptation",
                steps: r.fixed_frame.steps,
                lambda1: r.fixed_frame.exponent,
            },
            trapping_region: Trapping {
                image_margin: r.omega_margin,
                boundary_points: 4 * (cases::MARGIN_POINTS_PER_EDGE + 1),
            },
            branches: Branches {
                at: r.branches.clone(),
                tolerance: cases::BRANCH_TOLERANCE,
                figure_min: r.figure_branches.0,
                figure_max: r.figure_branches.1,
                figure_columns: r
                    .composite_diagram
                    .columns
                    .iter()
                    .filter(|c| c.a <= 0.3)
                    .count(),
                figure_points_per_column: r.composite_diagram.spec.points,
            },
            circle: Case::from(&r.circle),
            polygon: Case::from(&r.polygon),
            spline: Case::from(&r.spline),
            spline_lap: SplineLap {
                diameter: 0.6,
                switch_radius: r.spline.case.robot.switch_radius(),
                laps: Laps::from(r.spline_lap),
                time_at_paper_speed: r.spline_lap.mean_length / PAPER.mean_speed,
                relative_to_paper: r.spline_lap.mean_length / PAPER.lap_length - 1.0,
                sweep: r
                    .sweep
                    .iter()
                    .map(|p| SweepPoint {
                        diameter: p.diameter,
                        mean_length: p.laps.mean_length,
                        min_length: p.laps.min_length,
                        max_length: p.laps.max_length,
                        mean_time: p.laps.mean_time,
                        time_at_paper_speed: p.laps.mean_length / PAPER.mean_speed,
                    })
                    .collect(),
                switch_radii: r
                    .switch_radii
                    .iter()
                    .map(|(radius, laps)| SwitchRadius {
                        switch_radius: *radius,
                        mean_length: laps.mean_length,
                        mean_time: laps.mean_time,
                        mean_speed: laps.mean_speed,
                    })
                    .collect(),
            },
            recommendation: Recommendation {
                mean_speed: cases::TARGET_SPEED,
                lap_time_wanted: cases::TARGET_LAP_TIME,
                diameter: rec.diameter,
                lap_length: rec.lap_length,
                lap_time: rec.lap_time,
                relative_error: rec.relative_error,
                simulated_lap_time: rec.simulated_lap_time,
                simulations: rec.evaluations.len(),
            },
        }
    }
}

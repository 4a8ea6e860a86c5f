//! Robot simulation and patrol-quality metrics (the paper's §5).
//!
//! A differential-drive robot, modelled as a unicycle ([`unicycle`]), follows
//! a plan's waypoints under the Lee et al. (2000) control law ([`control`],
//! eqs. 11–12), integrated by fixed-step RK4 with optional actuator limits
//! ([`limits`]) and wheel speeds ([`wheels`]). [`Simulation`] streams its
//! sampled states and keeps per-lap figures ([`laps`]) and, for a given
//! sensor range, how well the boundary is watched ([`surveillance`]).
//! [`sweep`] runs it across vicinity diameters (Fig. 11) and finds the
//! diameter that gives a wanted lap time (§5.3).
//!
//! Pure and synchronous, like the rest of the core.
//!
//! # Reproducing the paper
//!
//! The paper leaves the switch radius, the initial pose and the integration
//! scheme open. With RK4 at the default 10 ms, the default start on `C[0]`
//! heading along the contour, and the switch radius set to the contour's
//! sample spacing `Δs = perimeter / p`, ten laps of the Fig. 12 spline at
//! d = 0.6 average 74.0 m against the paper's 73.13 m (the default 5 cm
//! radius gives 79.8 m). The lap length depends mostly on that radius, since
//! a wider one cuts more of every corner; the table and the reasoning are in
//! the test `spline_lap_length_is_within_ten_percent_of_the_paper`
//! (`tests/robot_paper.rs`).
//!
//! # Examples
//! ```
//! use nalgebra::Point2;
//! use patrol_core::contour::{Boundary, Contour, Parametrization, Sampling, Spline, SplineSpacing};
//! use patrol_core::robot::{EndCondition, RobotConfig, RobotParams, RunConfig, Simulation};
//! use patrol_core::{Adaptation, ChaosSpec, HenonParams, HenonState, Orientation, Plan, Vicinity};
//!
//! // The paper's Fig. 12: its spline, 220 samples, d = 0.6, k1 = 1.5, k2 = 2.5.
//! let points = [(1.0, 1.0), (2.0, 1.0), (5.0, 2.0), (3.0, 5.0), (1.0, 5.0), (2.0, 3.0)]
//!     .map(|(x, y)| Point2::new(x, y))
//!     .to_vec();
//! let spline = Contour::Spline(Spline::new(points, Boundary::Natural, Parametrization::Chordal, SplineSpacing::ArcLength)?);
//! let plan = Plan::new(
//!     spline.sample(Sampling::Count(220))?,
//!     Vicinity::new(Adaptation::Paper { diameter: 0.6 }, Orientation::Fixed)?,
//!     ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1))?,
//! );
//! let robot = RobotParams::try_from(RobotConfig { k2: 2.5, ..Default::default() })?;
//! let mut sim = Simulation::new(plan, &spline, robot, RunConfig::new(EndCondition::Laps(1)))?;
//! let report = sim.run_to_end()?;
//! let lap = sim.laps()[0];
//! assert!(lap.length > 60.0 && lap.length < 90.0);
//! assert_eq!(report.laps.unwrap().laps, 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod control;
pub mod detection;
pub mod error;
pub mod fleet;
pub mod laps;
pub mod limits;
pub mod params;
pub mod simulation;
pub mod surveillance;
pub mod sweep;
pub mod unicycle;
pub mod wheels;

pub use control::{Command, LeeGains, TrackingError, wrap_angle};
pub use error::{SimulationError, SimulationField, SweepError, SweepField};
pub use fleet::{
    Approach, Dropout, DropoutReport, FleetReport, FleetSample, FleetSimulation,
    FleetSimulationError, SeparationConfig, SeparationReport, TeamPhase, TeamSurveillance,
    Violation, Yielding,
};
pub use laps::{LapMetrics, LapSummary, MAX_LAP_RECORDS};
pub use limits::Limits;
pub use params::{InitialPose, RobotConfig, RobotParams};
pub use simulation::{
    EndCondition, MAX_STEPS, RobotSample, RunConfig, Simulation, SimulationReport,
};
pub use surveillance::{
    PointIdleness, SurveillanceConfig, SurveillanceMonitor, SurveillanceReport,
};
pub use sweep::{
    DiameterAdaptation, LapTimeTarget, Recommendation, SweepConfig, SweepPoint, VicinitySweep,
};
pub use unicycle::{Pose, Rk4Step, Unicycle};
pub use wheels::{WheelGeometry, WheelSpeeds};

//! A fleet of robots on one boundary and one clock: each robot follows its
//! own plan under the Lee law exactly as [`Simulation`] would alone, all of
//! them stepped together, so that the fleet can be measured as a team (the
//! closest two robots ever came, the boundary's idleness under every
//! sensor) and, optionally, kept apart.
//!
//! # One step of the fleet
//!
//! At `t_n = n·dt`, every robot still running takes steps 1–3 of its own
//! step ([`super::simulation`]: switch, end, command). Then:
//!
//! 1. **Keep apart** (when a [`SeparationConfig`] keeps a minimum
//!    separation `s`). Every robot's RK4 step is proposed at its full
//!    command. First the robot behind gives way early: while two robots
//!    would end the step closer than `2s` and closer than they began it,
//!    the one behind along the contour is slowed (its command scaled by ½,
//!    then ¼ at every RK4 stage, then held for the step: zero command),
//!    which leaves the one ahead room to weave across the vicinity. Then
//!    the rule itself: while two robots would end the step closer than
//!    `s`, the one behind is slowed, or the other one if the one behind
//!    is already held. Robots that all hold cannot come closer, so this
//!    ends, and if no two robots start closer than `s` none ever ends a
//!    step closer than `s`. A slowed robot's next step starts its rate
//!    limits from the command it actually applied. Which robot is behind:
//!    the one whose along-track position (its target sample's arc length
//!    less its distance to that sample) is less than half a lap behind the
//!    other's. A robot that has ended has left the boundary: it is no
//!    longer in anyone's way, nor watching.
//! 2. **Sample.** Every `output_interval`, and at a robot's last step, its
//!    state is emitted ([`FleetSample`], robots in order within a step).
//! 3. **Integrate** every running robot with the step chosen in 1.
//! 4. **Measure** at `t_{n+1}`: every pair's distance (the closest
//!    approach, and each interval two robots spend closer than `s`: a
//!    [`Violation`]), and, with a sensor, the boundary watched by the team:
//!    a point is watched when any robot is within range; robots that have
//!    ended are left out.
//!
//! The keeper can deadlock: two robots each waiting for the other to move
//! away, when the waypoints of each lie within `s` of the other. The one
//! that waits longer than its stall timeout then fails the run, and its
//! error says how long the keeper held it.
//!
//! # Drop-outs
//!
//! A robot may be scheduled to drop out ([`Dropout`]): at the first step
//! at or after its time it stops where it is and leaves the boundary, as
//! a robot that has ended. With re-spreading on, the robots still on duty
//! then spread evenly again without leaving their plans: robot i's
//! along-track position `a_i` (sorted along the contour) is set against an
//! even spread `c + i·L/m` of the m robots: with `e_i = a_i − i·L/m`,
//! robot i is `e_i − min e` metres ahead of its place relative to the
//! robot r with the least `e`, so it holds still until r has advanced that
//! far along the contour (measured, not estimated from a speed: whatever
//! slows r lengthens the hold with it); r does not wait. Only delays are
//! needed, no robot overtakes another, and every
//! robot goes on through its own waypoints bit for bit: the plan is the
//! allies' to reproduce, only its timing changes. A robot holding for the
//! team is an obstacle to the keeper like a held one, and its hold does
//! not count toward its stall timeout. The run is reported in
//! [`TeamPhase`]s: before a drop-out, while re-spreading, and after it,
//! each with the team's surveillance beside the ideal for the robots then
//! on duty, and how evenly they were spread at its start and end.
//!
//! Without a keeper every robot's samples, laps and report are those of
//! [`Simulation::following`] with its planner alone, bit for bit. The step
//! budget `max_steps` is shared: each of k robots may take
//! `max_steps / k` steps.
//!
//! # On several threads
//!
//! Without a keeper and without drop-outs no robot's step depends on
//! another's, only the measures of step 4 join them. The fleet then runs in
//! blocks of [`BLOCK`] steps, and before each asks how many threads it may
//! use: [`FleetSimulation::run_to_end_on`] is given a number,
//! [`FleetSimulation::run_to_end_with_progress`] asks its
//! [`Progress::threads`] (one, unless the caller lends more). On more than
//! one, groups of robots take the block's steps each on their own thread,
//! recording where every step ends, and the block's steps are measured in
//! order from those positions: the same figures, bit for bit, as the robots
//! stepped together.

use std::collections::VecDeque;
use std::num::NonZeroUsize;
use std::sync::{Mutex, PoisonError};

use nalgebra::Point2;
use thiserror::Error;

use super::control::Command;
use super::error::SimulationError;
use super::laps::{LapMetrics, LapSummary};
use super::params::{InitialPose, RobotParams};
use super::simulation::{RobotSample, RunConfig, Simulation, SimulationReport};
use super::surveillance::{PointIdleness, SurveillanceMonitor, SurveillanceReport};
use super::unicycle::Rk4Step;
use crate::contour::{Contour, MAX_COORDINATE};
use crate::fleet::MAX_ROBOTS;
use crate::plan::Planner;
use crate::progress::{Progress, REPORT_EVERY, checkpoint};

/// Most separation violations a fleet keeps individually (all are counted).
pub const MAX_VIOLATION_RECORDS: usize = 1_000;

/// The command scales tried before a robot is held for a step.
const SLOWER: [f64; 2] = [0.5, 0.25];
/// The robot behind gives way (is slowed while it closes in) within this
/// many minimum separations, leaving the one ahead room to move.
const YIELD_FACTOR: f64 = 2.0;
/// The level at which a robot holds: past every scale of [`SLOWER`].
const HELD: u8 = SLOWER.len() as u8 + 1;
/// Fleet steps each robot takes on its own between two rounds of measures,
/// when robots are spread over threads, and the steps between two questions
/// of how many threads to use: a divisor of [`REPORT_EVERY`], so that
/// progress is asked at the same steps.
pub const BLOCK: u64 = 2048;
const _: () = assert!(REPORT_EVERY % BLOCK == 0);

/// How closely the fleet's robots may come.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationConfig {
    /// The smallest distance allowed between two robots at the end of any
    /// step, metres, in `(0, 1e7]`.
    pub min_separation: f64,
    /// Whether to keep it by slowing the robot behind (otherwise only
    /// report the violations).
    pub keep: bool,
}

/// One robot's sampled state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetSample {
    /// The robot, by its position in the fleet.
    pub robot: usize,
    /// Its state.
    pub sample: RobotSample,
}

/// The closest two robots came, at a step end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Their distance, metres.
    pub distance: f64,
    /// When, seconds (the first time if it happened more than once).
    pub time: f64,
    /// The two robots, by position in the fleet, the lower first.
    pub robots: (usize, usize),
}

/// An interval during which two robots were closer than the minimum
/// separation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// The two robots, the lower first.
    pub robots: (usize, usize),
    /// The first step end at which they were too close, seconds.
    pub start: f64,
    /// The first step end at which they were again far enough apart, or the
    /// end of the run if they never were.
    pub end: f64,
    /// Their smallest distance during it, metres.
    pub closest: f64,
    /// When it happened, seconds.
    pub closest_at: f64,
}

/// What keeping the separation cost one robot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Yielding {
    /// Steps it took slowed (at half or a quarter of its command).
    pub slowed_steps: u64,
    /// Steps it was held still.
    pub held_steps: u64,
}

/// The separation figures of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SeparationReport {
    /// The minimum separation, metres.
    pub min_separation: f64,
    /// Whether it was kept.
    pub kept: bool,
    /// The violations, in the order they began (the first
    /// [`MAX_VIOLATION_RECORDS`]).
    pub violations: Vec<Violation>,
    /// How many there were in all.
    pub violation_count: u64,
    /// What the keeper cost each robot, in fleet order.
    pub yielding: Vec<Yielding>,
}

/// How well the team watched the boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamSurveillance {
    /// Coverage and idleness with every robot's sensor.
    pub report: SurveillanceReport,
    /// The team's mean speed: the robots' total path length over k·T, m/s.
    pub mean_speed: f64,
    /// The ideal's revisit period L / (k·v̄): how often k robots evenly
    /// spaced on the contour at the team's mean speed pass any point,
    /// seconds.
    pub ideal_period: f64,
    /// The ideal's worst idleness (L − 2rk)⁺ / (k·v̄): each of those robots
    /// watches 2r of the boundary at a time, seconds.
    pub ideal_worst_idleness: f64,
}

/// A robot scheduled to drop out of the fleet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dropout {
    /// The robot, by its position in the fleet.
    pub robot: usize,
    /// When, seconds, positive: it leaves at the first step at or after it.
    pub time: f64,
}

/// A drop-out that happened, and the team's re-spread.
#[derive(Debug, Clone, PartialEq)]
pub struct DropoutReport {
    /// The robot that dropped out.
    pub robot: usize,
    /// When it left, seconds (a step time).
    pub time: f64,
    /// How long each robot still on duty was to hold to spread the team
    /// again, seconds, in fleet order (empty without re-spreading).
    pub holds: Vec<(usize, f64)>,
    /// When the last of those holds ended; none without re-spreading,
    /// while one is under way, when the run (or a holding robot's own run)
    /// ended first, when a later drop-out replaced them, or when another
    /// robot leaving at the same step carries the plan.
    pub settled_at: Option<f64>,
}

/// A stretch of the run with the same robots on duty: phases end where a
/// robot drops out or ends, and where a re-spread begins or ends.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamPhase {
    /// Its start, seconds.
    pub start: f64,
    /// Its end, seconds.
    pub end: f64,
    /// The robots on duty at its start, in fleet order.
    pub robots: Vec<usize>,
    /// Whether robots were holding to re-spread during it.
    pub respreading: bool,
    /// The largest along-track gap between two consecutive robots on duty,
    /// over L/m (1 when evenly spread), at its start.
    pub spread_at_start: f64,
    /// The same at its end.
    pub spread_at_end: f64,
    /// The team's watch of the boundary during it (from its start: every
    /// point counts as watched then), with a sensor.
    pub surveillance: Option<TeamSurveillance>,
}

/// The phase under way.
#[derive(Debug, Clone)]
struct OpenPhase {
    start: f64,
    robots: Vec<usize>,
    respreading: bool,
    spread_at_start: f64,
    monitor: Option<SurveillanceMonitor>,
    /// The on-duty robots' path lengths at its start.
    lengths: Vec<f64>,
}

/// A re-spread under way: the robots that hold, each until the reference
/// robot (the one that needs no delay) has advanced far enough along the
/// contour.
#[derive(Debug, Clone)]
struct Respread {
    /// The robot the others wait for.
    reference: usize,
    /// Per robot: the reference's along-track advance (metres since t = 0)
    /// at which its hold ends; none once it moves.
    until: Vec<Option<f64>>,
    /// Per robot: steps it has held so far.
    held: Vec<u64>,
    /// Its drop-out report, by position in the fleet's list.
    report: usize,
}

/// Why a fleet simulation was refused or stopped.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FleetSimulationError {
    /// A fleet has 1 to [`MAX_ROBOTS`] robots.
    #[error("a fleet has 1 to {MAX_ROBOTS} robots, not {0}")]
    RobotCount(usize),
    /// The minimum separation is not a positive distance.
    #[error(
        "min_separation = {0} is not allowed: expected a positive number of metres up to {MAX_COORDINATE:e}"
    )]
    Separation(f64),
    /// The robots of a fleet start on their own samples.
    #[error("the robots of a fleet start on their own samples: an initial pose cannot be given")]
    InitialPose,
    /// Two robots start closer than the separation they are to keep.
    #[error("robots {} and {} start {distance} m apart, closer than min_separation = {min_separation} m", robots.0, robots.1)]
    StartTooClose {
        /// The two robots, the lower first.
        robots: (usize, usize),
        /// Their distance at t = 0, metres.
        distance: f64,
        /// The separation asked for, metres.
        min_separation: f64,
    },
    /// One robot's run was refused or failed.
    #[error("robot {robot}: {error}")]
    Robot {
        /// The robot, by position in the fleet.
        robot: usize,
        /// Its error.
        error: SimulationError,
        /// Steps it was held by the separation keeper before it failed.
        held_steps: u64,
    },
    /// The team's sensor settings are refused (range or spacing).
    #[error("{0}")]
    Surveillance(SimulationError),
    /// A drop-out names a robot the fleet does not have.
    #[error("dropouts[{index}]: the fleet has no robot {robot}")]
    DropoutRobot {
        /// The drop-out, by its position in the list.
        index: usize,
        /// The robot it names.
        robot: usize,
    },
    /// A robot drops out more than once.
    #[error("dropouts[{index}]: robot {robot} already drops out")]
    DropoutTwice {
        /// The drop-out, by its position in the list.
        index: usize,
        /// The robot.
        robot: usize,
    },
    /// A drop-out's time is not a positive number of seconds.
    #[error("dropouts[{index}].at = {time} is not allowed: expected a positive number of seconds")]
    DropoutTime {
        /// The drop-out, by its position in the list.
        index: usize,
        /// Its time.
        time: f64,
    },
    /// Every robot would drop out.
    #[error("all {0} robots drop out: at least one stays on duty")]
    EveryRobotDropsOut(usize),
    /// The caller's [`Progress`] asked the run to stop.
    #[error(transparent)]
    Stopped(#[from] crate::progress::Stopped),
}

/// Robots following their plans together: an iterator of sampled states in
/// time order.
///
/// # Examples
/// ```
/// use nalgebra::Point2;
/// use patrol_core::contour::{Circle, Contour, Direction, Sampling};
/// use patrol_core::robot::{EndCondition, FleetSimulation, RobotParams, RunConfig, SeparationConfig};
/// use patrol_core::{ChaosSpec, Plan, Vicinity};
///
/// let circle = Contour::Circle(Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise)?);
/// let sampled = std::sync::Arc::new(circle.sample(Sampling::Count(40))?);
/// let planners = ["north", "south"].iter().zip([0, 20]).map(|(key, start)| {
///     let plan = Plan::new(sampled.clone(), Vicinity::NONE, ChaosSpec::from_key(key).unwrap());
///     plan.waypoints_from(plan.state_at(start).unwrap())
/// }).collect();
/// let keep = SeparationConfig { min_separation: 1.0, keep: true };
/// let mut fleet = FleetSimulation::new(planners, &circle, RobotParams::default(), RunConfig::new(EndCondition::Laps(1)), Some(keep))?;
/// let report = fleet.run_to_end()?;
/// assert!(report.closest.unwrap().distance >= 1.0);
/// assert_eq!(report.robots[1].laps.unwrap().laps, 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct FleetSimulation {
    robots: Vec<Simulation>,
    /// The contour's perimeter L, metres.
    perimeter: f64,
    separation: Option<SeparationConfig>,
    monitor: Option<SurveillanceMonitor>,
    dt: f64,
    step: u64,
    closest: Option<Approach>,
    /// Per pair (i < j, in `pair_index` order): the violation under way.
    open: Vec<Option<Violation>>,
    violations: Vec<Violation>,
    violation_count: u64,
    yielding: Vec<Yielding>,
    pending: VecDeque<FleetSample>,
    /// Per robot: the command it applies this step and the step itself.
    chosen: Vec<Option<(Command, Rk4Step)>>,
    scratch: Scratch,
    /// Per robot, during a block stepped on several threads: where its
    /// steps ended.
    tracks: Vec<Track>,
    /// Where each robot stands, for the measures (none once it has ended).
    positions: Vec<Option<Point2<f64>>>,
    done: bool,
    failure: Option<FleetSimulationError>,
    /// Drop-outs still to come, by step, the earliest first.
    dropouts: VecDeque<(u64, usize)>,
    respread: bool,
    /// The re-spread under way, if any.
    respreading: Option<Respread>,
    /// Per robot: its along-track position at t = 0.
    start_along: Vec<f64>,
    dropped: Vec<DropoutReport>,
    /// The phases that have ended, and the one under way (with drop-outs).
    phases: Vec<TeamPhase>,
    phase: Option<OpenPhase>,
}

impl FleetSimulation {
    /// A fleet of `planners.len()` robots on `contour`, robot i following
    /// `planners[i]` from its next waypoint and starting at rest on that
    /// waypoint's sample, heading along the contour. `robot` and `run` are
    /// every robot's; `run.surveillance` watches the boundary with every
    /// robot's sensor together, and `run.max_steps` is shared among the
    /// robots.
    ///
    /// # Errors
    /// [`FleetSimulationError::RobotCount`], [`FleetSimulationError::Separation`],
    /// [`FleetSimulationError::InitialPose`] for an explicit initial pose,
    /// [`FleetSimulationError::Robot`] for a run a robot could not make
    /// alone, [`FleetSimulationError::StartTooClose`] when a kept
    /// separation is broken at t = 0, and
    /// [`FleetSimulationError::Surveillance`] for the sensor's settings.
    pub fn new(
        planners: Vec<Planner>,
        contour: &Contour,
        robot: RobotParams,
        run: RunConfig,
        separation: Option<SeparationConfig>,
    ) -> Result<Self, FleetSimulationError> {
        let k = planners.len();
        if !(1..=MAX_ROBOTS).contains(&k) {
            return Err(FleetSimulationError::RobotCount(k));
        }
        if let Some(s) = separation {
            let d = s.min_separation;
            if !(d.is_finite() && d > 0.0 && d <= MAX_COORDINATE) {
                return Err(FleetSimulationError::Separation(d));
            }
        }
        if robot.initial_pose() != InitialPose::ContourStart {
            return Err(FleetSimulationError::InitialPose);
        }
        let each = RunConfig {
            max_steps: (run.max_steps / k as u64).max(1),
            surveillance: None,
            ..run
        };
        let robots = planners
            .into_iter()
            .enumerate()
            .map(|(i, planner)| {
                Simulation::following(planner, contour, robot, each).map_err(|error| {
                    FleetSimulationError::Robot {
                        robot: i,
                        error,
                        held_steps: 0,
                    }
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let monitor = run
            .surveillance
            .map(|config| SurveillanceMonitor::new(contour, config))
            .transpose()
            .map_err(FleetSimulationError::Surveillance)?;
        let mut fleet = Self {
            perimeter: contour.perimeter(),
            separation,
            monitor,
            dt: robot.dt(),
            step: 0,
            closest: None,
            open: vec![None; k * (k - 1) / 2],
            violations: Vec::new(),
            violation_count: 0,
            yielding: vec![Yielding::default(); k],
            pending: VecDeque::new(),
            chosen: vec![None; k],
            scratch: Scratch::default(),
            tracks: Vec::new(),
            positions: Vec::with_capacity(k),
            done: false,
            failure: None,
            dropouts: VecDeque::new(),
            respread: false,
            respreading: None,
            start_along: Vec::new(),
            dropped: Vec::new(),
            phases: Vec::new(),
            phase: None,
            robots,
        };
        if let Some(s) = separation.filter(|s| s.keep)
            && let Some((i, j, distance)) = fleet.pairs_closer_than(s.min_separation).next()
        {
            return Err(FleetSimulationError::StartTooClose {
                robots: (i, j),
                distance,
                min_separation: s.min_separation,
            });
        }
        fleet.start_along = fleet.robots.iter().map(Simulation::along_track).collect();
        fleet.measure();
        Ok(fleet)
    }

    /// Schedules robots to drop out, before the run starts; with
    /// `respread`, the robots still on duty spread evenly again after each
    /// (see the module documentation). A robot that has ended by then does
    /// not drop out, and one scheduled after the run's end never does.
    ///
    /// # Errors
    /// [`FleetSimulationError::DropoutRobot`],
    /// [`FleetSimulationError::DropoutTwice`],
    /// [`FleetSimulationError::DropoutTime`] and
    /// [`FleetSimulationError::EveryRobotDropsOut`].
    pub fn with_dropouts(
        mut self,
        dropouts: &[Dropout],
        respread: bool,
    ) -> Result<Self, FleetSimulationError> {
        debug_assert_eq!(self.step, 0, "drop-outs are scheduled before the run");
        let k = self.robots.len();
        let mut seen = vec![false; k];
        let mut scheduled = Vec::with_capacity(dropouts.len());
        for (index, d) in dropouts.iter().enumerate() {
            if d.robot >= k {
                return Err(FleetSimulationError::DropoutRobot {
                    index,
                    robot: d.robot,
                });
            }
            if std::mem::replace(&mut seen[d.robot], true) {
                return Err(FleetSimulationError::DropoutTwice {
                    index,
                    robot: d.robot,
                });
            }
            if !(d.time.is_finite() && d.time > 0.0) {
                return Err(FleetSimulationError::DropoutTime {
                    index,
                    time: d.time,
                });
            }
            scheduled.push(((d.time / self.dt).ceil().max(1.0) as u64, d.robot));
        }
        if !dropouts.is_empty() && seen.iter().all(|&s| s) {
            return Err(FleetSimulationError::EveryRobotDropsOut(k));
        }
        scheduled.sort_by_key(|&(step, _)| step);
        self.dropouts = scheduled.into();
        self.respread = respread;
        if !dropouts.is_empty() {
            self.phase = Some(self.open_phase());
        }
        Ok(self)
    }

    /// The robots' simulations, in fleet order.
    pub fn robots(&self) -> &[Simulation] {
        &self.robots
    }

    /// Fleet steps taken: the clock, in steps of `dt`.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// RK4 steps taken by all robots together (a held robot's steps count).
    pub fn robot_steps(&self) -> u64 {
        self.robots.iter().map(Simulation::steps).sum()
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Whether every robot has ended (or one has failed).
    pub fn is_done(&self) -> bool {
        self.done && self.pending.is_empty()
    }

    /// How far the run is, `(done, total)` summed over the robots' own
    /// [`Simulation::progress`].
    pub fn progress(&self) -> (u64, u64) {
        // A robot that has ended (or dropped out) has done all it will.
        self.robots.iter().fold((0, 0), |(d, t), sim| {
            let (done, total) = sim.progress();
            (d + done, t + if sim.is_done() { done } else { total })
        })
    }

    /// Robot `i`'s completed laps.
    pub fn laps(&self, i: usize) -> &[LapMetrics] {
        self.robots[i].laps()
    }

    /// Robot `i`'s figures over its completed laps.
    pub fn lap_summary(&self, i: usize) -> Option<LapSummary> {
        self.robots[i].lap_summary()
    }

    /// The closest two robots have come so far (none for one robot).
    pub fn closest(&self) -> Option<Approach> {
        self.closest
    }

    /// The separation figures so far, when a separation is given; the
    /// violations under way are reported up to now.
    pub fn separation(&self) -> Option<SeparationReport> {
        let config = self.separation?;
        let now = self.time();
        let mut violations = self.violations.clone();
        let mut count = self.violation_count;
        for open in self.open.iter().flatten() {
            count += 1;
            if violations.len() < MAX_VIOLATION_RECORDS {
                violations.push(Violation { end: now, ..*open });
            }
        }
        violations.sort_by(|a, b| a.start.total_cmp(&b.start));
        Some(SeparationReport {
            min_separation: config.min_separation,
            kept: config.keep,
            violations,
            violation_count: count,
            yielding: self.yielding.clone(),
        })
    }

    /// How well the team has watched the boundary so far, with a sensor
    /// (O(M)).
    pub fn surveillance(&self) -> Option<TeamSurveillance> {
        let monitor = self.monitor.as_ref()?;
        let time = self.time();
        let length: f64 = self.robots.iter().map(Simulation::path_length).sum();
        Some(team_figures(
            self.perimeter,
            monitor.report(time),
            self.robots.len(),
            length,
            time,
        ))
    }

    /// The drop-outs so far, in the order they happened.
    pub fn dropouts(&self) -> &[DropoutReport] {
        &self.dropped
    }

    /// The run's phases so far, the one under way ending now; empty
    /// without drop-outs (O(M) with a sensor).
    pub fn phases(&self) -> Vec<TeamPhase> {
        let mut phases = self.phases.clone();
        if let Some(open) = self.phase.as_ref().filter(|p| p.start < self.time()) {
            phases.push(self.close_phase(open));
        }
        phases
    }

    /// Each boundary point's idleness under the team so far, along the
    /// contour, with a sensor (O(M log M)).
    pub fn surveillance_profile(&self) -> Option<Vec<PointIdleness>> {
        self.monitor.as_ref().map(|m| m.profile(self.time()))
    }

    /// Where every robot stands, in fleet order.
    pub fn reports(&self) -> Vec<SimulationReport> {
        self.robots.iter().map(Simulation::report).collect()
    }

    /// Runs to the end without building samples.
    ///
    /// # Errors
    /// The error that ended the run.
    pub fn run_to_end(&mut self) -> Result<FleetReport, FleetSimulationError> {
        self.run_to_end_with_progress(&mut crate::progress::NoProgress)
    }

    /// [`FleetSimulation::run_to_end`], reporting [`FleetSimulation::progress`]
    /// every [`REPORT_EVERY`] fleet steps and at the end.
    ///
    /// # Errors
    /// As [`FleetSimulation::run_to_end`]'s, and
    /// [`FleetSimulationError::Stopped`].
    pub fn run_to_end_with_progress(
        &mut self,
        progress: &mut dyn Progress,
    ) -> Result<FleetReport, FleetSimulationError> {
        self.run_blocks(None, progress)
    }

    /// [`FleetSimulation::run_to_end_with_progress`] on up to `threads`
    /// threads (the caller's and `threads − 1` more) whatever
    /// [`Progress::threads`] answers, with the same result bit for bit.
    /// Only robots that are independent of one another are spread: without
    /// a keeper and without drop-outs, each robot takes [`BLOCK`] steps on
    /// its own, then the fleet measures every step of the block in order
    /// from the positions they recorded. Otherwise, or with one thread, the
    /// robots are stepped together.
    ///
    /// # Errors
    /// As [`FleetSimulation::run_to_end_with_progress`].
    pub fn run_to_end_on(
        &mut self,
        threads: NonZeroUsize,
        progress: &mut dyn Progress,
    ) -> Result<FleetReport, FleetSimulationError> {
        self.run_blocks(Some(threads), progress)
    }

    /// Runs to the end a block at a time, each block on `threads` threads,
    /// or on as many as `progress` allows before it.
    fn run_blocks(
        &mut self,
        threads: Option<NonZeroUsize>,
        progress: &mut dyn Progress,
    ) -> Result<FleetReport, FleetSimulationError> {
        // One robot has nothing to share a thread with: no worker is asked
        // for.
        let independent = self.robots_are_independent() && self.robots.len() > 1;
        while !self.done {
            let threads = if independent {
                threads.unwrap_or_else(|| progress.threads()).get()
            } else {
                1
            };
            if threads > 1 {
                self.advance_block(threads.min(self.robots.len()))?;
            } else {
                self.advance_steps(BLOCK - self.step % BLOCK)?;
            }
            if self.step % REPORT_EVERY == 0 && !self.done {
                let (done, total) = self.progress();
                checkpoint(progress, done, total)?;
            }
        }
        let (done, total) = self.progress();
        progress.report(done, total);
        match &self.failure {
            Some(e) => Err(e.clone()),
            None => Ok(self.report()),
        }
    }

    /// The next sample, as [`Iterator::next`] gives it, asking `progress`
    /// every [`REPORT_EVERY`] fleet steps while no sample is due.
    ///
    /// # Errors
    /// The iterator's, and [`FleetSimulationError::Stopped`].
    pub fn next_sample_with_progress(
        &mut self,
        progress: &mut dyn Progress,
    ) -> Option<Result<FleetSample, FleetSimulationError>> {
        loop {
            if let Some(sample) = self.pending.pop_front() {
                return Some(Ok(sample));
            }
            if self.done {
                return None;
            }
            if let Err(e) = self.advance() {
                return Some(Err(e));
            }
            if self.step % REPORT_EVERY == 0 && !self.done {
                let (done, total) = self.progress();
                if let Err(stopped) = checkpoint(progress, done, total) {
                    let e = FleetSimulationError::from(stopped);
                    self.fail(e.clone());
                    return Some(Err(e));
                }
            }
        }
    }

    /// The run's figures now.
    pub fn report(&self) -> FleetReport {
        FleetReport {
            steps: self.step,
            time: self.time(),
            robots: self.reports(),
            closest: self.closest,
            separation: self.separation(),
            surveillance: self.surveillance(),
            dropouts: self.dropped.clone(),
            phases: self.phases(),
        }
    }

    fn fail(&mut self, e: FleetSimulationError) {
        self.done = true;
        self.pending.clear();
        self.failure = Some(e);
    }

    /// Whether each robot's steps depend on its own state only: no keeper
    /// chooses them and no drop-out holds anyone for the team.
    fn robots_are_independent(&self) -> bool {
        !self.separation.is_some_and(|s| s.keep)
            && self.dropouts.is_empty()
            && self.phase.is_none()
            && self.respreading.is_none()
    }

    /// Fleet steps up to the next multiple of [`BLOCK`] for robots that are
    /// independent: each group of robots on its own thread takes its steps
    /// exactly as [`FleetSimulation::advance`] would (arrive, propose,
    /// take), recording where each step ends; then every step of the block
    /// is measured in order. A robot that fails sends the fleet back to the
    /// block's start, to step it together up to the failure, so that the
    /// error and the state it leaves are the sequential run's.
    fn advance_block(&mut self, threads: usize) -> Result<(), FleetSimulationError> {
        debug_assert!(self.robots_are_independent());
        let steps = (BLOCK - self.step % BLOCK) as usize;
        let start = self.robots.clone();
        let mut tracks = std::mem::take(&mut self.tracks);
        tracks.resize_with(self.robots.len(), Track::default);
        // Every other thread's robots and tracks are moved into vectors of
        // their own: robots side by side in one would share the cache lines
        // between them, written at every step.
        let k = self.robots.len();
        let per_thread = k.div_ceil(threads);
        let mut groups = Vec::with_capacity(threads - 1);
        for first in (per_thread..k).step_by(per_thread).rev() {
            groups.push((self.robots.split_off(first), tracks.split_off(first)));
        }
        let groups: Vec<_> = groups.into_iter().rev().map(Mutex::new).collect();
        std::thread::scope(|scope| {
            let mut others = Vec::with_capacity(groups.len());
            for group in &groups {
                let step_group = move || {
                    let mut group = group.lock().unwrap_or_else(PoisonError::into_inner);
                    let (robots, tracks) = &mut *group;
                    step_alone(robots, tracks, steps);
                };
                match std::thread::Builder::new().spawn_scoped(scope, step_group) {
                    Ok(other) => others.push(other),
                    // No thread to be had: the group steps on this one.
                    Err(_) => step_group(),
                }
            }
            step_alone(&mut self.robots, &mut tracks, steps);
            for other in others {
                other
                    .join()
                    .unwrap_or_else(|p| std::panic::resume_unwind(p));
            }
        });
        for group in groups {
            let (robots, group_tracks) = group.into_inner().unwrap_or_else(PoisonError::into_inner);
            self.robots.extend(robots);
            tracks.extend(group_tracks);
        }
        if tracks.iter().any(|t| t.failed) {
            self.tracks = tracks;
            self.robots = start;
            return self.advance_steps(steps as u64);
        }
        let mut positions = std::mem::take(&mut self.positions);
        for s in 0..steps {
            positions.clear();
            positions.extend(tracks.iter().map(|t| t.positions.get(s).copied()));
            if positions.iter().all(Option::is_none) {
                // Every robot has ended: the run ends at this step.
                self.done = true;
                break;
            }
            self.step += 1;
            self.measure_at(&positions);
        }
        self.positions = positions;
        self.tracks = tracks;
        Ok(())
    }

    /// Up to `steps` fleet steps together, fewer if the run ends, without
    /// keeping their samples.
    fn advance_steps(&mut self, steps: u64) -> Result<(), FleetSimulationError> {
        for _ in 0..steps {
            self.advance()?;
            self.pending.clear();
            if self.done {
                break;
            }
        }
        Ok(())
    }

    /// One fleet step: arrive, keep apart, sample, integrate, measure.
    fn advance(&mut self) -> Result<(), FleetSimulationError> {
        debug_assert!(!self.done);
        self.drop_out_due();
        let mut running = false;
        let mut ended = false;
        for (i, sim) in self.robots.iter_mut().enumerate() {
            if sim.is_done() {
                continue;
            }
            match sim.arrive_in_fleet() {
                Err(error) => {
                    let e = FleetSimulationError::Robot {
                        robot: i,
                        error,
                        held_steps: self.yielding[i].held_steps,
                    };
                    self.fail(e.clone());
                    return Err(e);
                }
                Ok(finished) => {
                    if finished {
                        self.pending.push_back(FleetSample {
                            robot: i,
                            sample: sim.sample_now(),
                        });
                    }
                    running |= !finished;
                    ended |= finished;
                }
            }
        }
        if ended && self.phase.is_some() {
            // Fewer robots on duty: a new phase.
            self.begin_phase();
        }
        if !running {
            self.done = true;
            return Ok(());
        }
        if !self.separation.is_some_and(|s| s.keep) {
            // Nothing to choose: every robot takes its own step, as alone.
            for (i, sim) in self.robots.iter_mut().enumerate() {
                if sim.is_done() {
                    continue;
                }
                let holding = holds(self.respreading.as_ref(), i);
                if holding {
                    sim.apply_in_fleet(Command::STOP);
                }
                if sim.is_output_step() {
                    self.pending.push_back(FleetSample {
                        robot: i,
                        sample: sim.sample_now(),
                    });
                }
                let step = if holding { sim.hold() } else { sim.propose() };
                sim.take_in_fleet(step);
            }
            self.end_step();
            return Ok(());
        }
        self.choose_steps();
        for (i, chosen) in self.chosen.iter().enumerate() {
            let Some((command, _)) = chosen else { continue };
            let sim = &mut self.robots[i];
            sim.apply_in_fleet(*command);
            if sim.is_output_step() {
                self.pending.push_back(FleetSample {
                    robot: i,
                    sample: sim.sample_now(),
                });
            }
        }
        for (sim, chosen) in self.robots.iter_mut().zip(&mut self.chosen) {
            if let Some((_, step)) = chosen.take() {
                sim.take_in_fleet(step);
            }
        }
        self.end_step();
        Ok(())
    }

    /// After the robots' steps: the clock, the holds for the team, the
    /// measures, and the end of a re-spread.
    fn end_step(&mut self) {
        self.step += 1;
        if let Some(mut plan) = self.respreading.take() {
            let reference_done = self.robots[plan.reference].is_done();
            let reached = self.along_track_advance(plan.reference);
            let mut served = false;
            for (i, until) in plan.until.iter_mut().enumerate() {
                let Some(target) = *until else { continue };
                let sim = &mut self.robots[i];
                if sim.is_done() || reference_done {
                    // It, or the robot it waits for, ended first: the
                    // spread it was holding for will not be reached.
                    *until = None;
                    continue;
                }
                sim.excuse_step();
                plan.held[i] += 1;
                if let Some(hold) = self.dropped[plan.report]
                    .holds
                    .iter_mut()
                    .find(|(robot, _)| *robot == i)
                {
                    hold.1 = plan.held[i] as f64 * self.dt;
                }
                if reached >= target {
                    *until = None;
                    served = true;
                }
            }
            if plan.until.iter().all(Option::is_none) {
                self.measure();
                if served {
                    self.dropped[plan.report].settled_at = Some(self.time());
                }
                self.begin_phase();
                return;
            }
            self.respreading = Some(plan);
        }
        self.measure();
    }

    /// Takes out the robots due to drop out at this step, and plans one
    /// re-spread of the others once they have all left.
    fn drop_out_due(&mut self) {
        let mut left = Vec::new();
        while let Some(&(step, robot)) = self.dropouts.front() {
            if step > self.step {
                break;
            }
            self.dropouts.pop_front();
            let sim = &mut self.robots[robot];
            if sim.is_done() {
                continue;
            }
            sim.leave_in_fleet();
            self.pending.push_back(FleetSample {
                robot,
                sample: sim.sample_now(),
            });
            left.push(robot);
        }
        let Some(&last) = left.last() else { return };
        let now = self.time();
        let report = self.dropped.len() + left.len() - 1;
        self.respreading = if self.respread {
            self.plan_respread(report)
        } else {
            None
        };
        for robot in left {
            // The last robot to leave carries the plan.
            let planned = robot == last;
            let holds = match (&self.respreading, planned) {
                (Some(plan), true) => (0..self.robots.len())
                    .filter(|&i| !self.robots[i].is_done())
                    .map(|i| (i, 0.0))
                    .filter(|&(i, _)| i == plan.reference || plan.until[i].is_some())
                    .collect(),
                _ => Vec::new(),
            };
            self.dropped.push(DropoutReport {
                robot,
                time: now,
                holds,
                settled_at: None,
            });
        }
        if self.respread && self.respreading.is_none() {
            // Nothing to wait for: already evenly spread, or one robot.
            self.dropped[report].settled_at = Some(now);
        }
        self.begin_phase();
    }

    /// How far robot `i` has advanced along the contour since t = 0,
    /// metres: its along-track position's change, with as many laps as
    /// make it nearest to a sample per waypoint reached.
    fn along_track_advance(&self, i: usize) -> f64 {
        let sim = &self.robots[i];
        let moved = sim.along_track() - self.start_along[i];
        let counted = sim.along_track_progress();
        moved + self.perimeter * ((counted - moved) / self.perimeter).round()
    }

    /// The re-spread of the robots on duty (the module documentation's
    /// delays `e_i − min e`): each holds until the robot with the least `e`
    /// has advanced its delay; none when no robot needs to wait.
    fn plan_respread(&self, report: usize) -> Option<Respread> {
        let mut on_duty: Vec<(f64, usize)> = self
            .robots
            .iter()
            .enumerate()
            .filter(|(_, r)| !r.is_done())
            .map(|(i, r)| (r.along_track(), i))
            .collect();
        let m = on_duty.len();
        if m < 2 {
            return None;
        }
        on_duty.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let slot = self.perimeter / m as f64;
        let excess: Vec<(f64, usize)> = on_duty
            .iter()
            .enumerate()
            .map(|(n, &(a, i))| (a - n as f64 * slot, i))
            .collect();
        let &(least, reference) = excess
            .iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("two robots at least");
        let base = self.along_track_advance(reference);
        let mut until = vec![None; self.robots.len()];
        for &(e, i) in &excess {
            let delay = e - least;
            // Below a micrometre the spread is already even.
            if i != reference && delay > 1e-6 {
                until[i] = Some(base + delay);
            }
        }
        until.iter().any(Option::is_some).then(|| Respread {
            reference,
            held: vec![0; until.len()],
            until,
            report,
        })
    }

    /// Whether robot `i` is holding for the team's re-spread.
    fn is_holding(&self, i: usize) -> bool {
        holds(self.respreading.as_ref(), i)
    }

    /// The largest along-track gap between consecutive robots of `robots`,
    /// over L/m: 1 when evenly spread (1 for one robot, 0 for none).
    fn spread(&self, robots: &[usize]) -> f64 {
        let mut along: Vec<f64> = robots
            .iter()
            .map(|&i| self.robots[i].along_track())
            .collect();
        let m = along.len();
        if m == 0 {
            return 0.0;
        }
        along.sort_by(f64::total_cmp);
        let wrap = along[0] + self.perimeter - along[m - 1];
        let largest = along.windows(2).map(|w| w[1] - w[0]).fold(wrap, f64::max);
        largest * m as f64 / self.perimeter
    }

    /// A phase that starts now with the robots on duty, re-spreading while
    /// a re-spread is under way.
    fn open_phase(&self) -> OpenPhase {
        let now = self.time();
        let robots: Vec<usize> = (0..self.robots.len())
            .filter(|&i| !self.robots[i].is_done())
            .collect();
        OpenPhase {
            start: now,
            lengths: robots
                .iter()
                .map(|&i| self.robots[i].path_length())
                .collect(),
            spread_at_start: self.spread(&robots),
            robots,
            respreading: self.respreading.is_some(),
            monitor: self.monitor.as_ref().map(|m| {
                let mut fresh = m.restarted(now);
                for sim in self.robots.iter().filter(|r| !r.is_done()) {
                    fresh.observe(now, sim.position());
                }
                fresh
            }),
        }
    }

    /// `open`'s figures, ending now.
    fn close_phase(&self, open: &OpenPhase) -> TeamPhase {
        let now = self.time();
        let length: f64 = open
            .robots
            .iter()
            .zip(&open.lengths)
            .map(|(&i, &start)| self.robots[i].path_length() - start)
            .sum();
        TeamPhase {
            start: open.start,
            end: now,
            robots: open.robots.clone(),
            respreading: open.respreading,
            spread_at_start: open.spread_at_start,
            spread_at_end: self.spread(&open.robots),
            surveillance: open.monitor.as_ref().map(|m| {
                team_figures(
                    self.perimeter,
                    m.report(now),
                    open.robots.len(),
                    length,
                    now - open.start,
                )
            }),
        }
    }

    /// Ends the phase under way now (kept if it lasted) and starts the next,
    /// if any robot is still on duty.
    fn begin_phase(&mut self) {
        if let Some(open) = self.phase.take()
            && open.start < self.time()
        {
            let closed = self.close_phase(&open);
            self.phases.push(closed);
        }
        if self.robots.iter().any(|r| !r.is_done()) {
            self.phase = Some(self.open_phase());
        }
    }

    /// Fills `self.chosen` with each running robot's step, keeping the
    /// separation: its full command, or slowed as the module documentation
    /// says.
    fn choose_steps(&mut self) {
        for (i, (sim, chosen)) in self.robots.iter().zip(&mut self.chosen).enumerate() {
            let hold = holds(self.respreading.as_ref(), i);
            *chosen = (!sim.is_done()).then(|| {
                if hold {
                    (Command::STOP, sim.hold())
                } else {
                    (sim.command(), sim.propose())
                }
            });
        }
        let Some(min) = self.separation.filter(|s| s.keep).map(|s| s.min_separation) else {
            return;
        };
        let min2 = min * min;
        // Buffers kept between steps: this runs at every step.
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.fill(self);
        let Scratch { level, now, next } = &mut scratch;
        let soft2 = (YIELD_FACTOR * min) * (YIELD_FACTOR * min);
        // Soft: the robot behind gives way early while it closes in.
        loop {
            let yielding = closing_pairs(now, next, soft2).find_map(|(i, j)| {
                let behind = if self.is_behind(i, j) { i } else { j };
                (level[behind] < HELD).then_some(behind)
            });
            let Some(slow) = yielding else { break };
            self.slow_down(slow, level);
            next[slow] = self.next_position(slow);
        }
        // Hard: no two robots end the step closer than `min`.
        while let Some((i, j)) = first_pair_within(next, min2) {
            let (behind, ahead) = if self.is_behind(i, j) { (i, j) } else { (j, i) };
            let slow = if level[behind] < HELD { behind } else { ahead };
            if level[slow] >= HELD {
                // Both hold at their positions, which were far enough apart.
                debug_assert!(false, "two held robots too close");
                break;
            }
            self.slow_down(slow, level);
            next[slow] = self.next_position(slow);
        }
        for (i, &l) in level.iter().enumerate() {
            if self.robots[i].is_done() || self.is_holding(i) {
                continue;
            }
            match l {
                0 => {}
                HELD => self.yielding[i].held_steps += 1,
                _ => self.yielding[i].slowed_steps += 1,
            }
        }
        self.scratch = scratch;
    }

    /// Slows robot `i` one level more: ½, ¼ of its command, then held.
    fn slow_down(&mut self, i: usize, level: &mut [u8]) {
        level[i] += 1;
        let sim = &self.robots[i];
        self.chosen[i] = Some(match SLOWER.get(usize::from(level[i]) - 1) {
            Some(&scale) => (sim.command().scaled(scale), sim.propose_slowed(scale)),
            None => (Command::STOP, sim.hold()),
        });
    }

    /// Where robot `i` will be after the step chosen for it; none once it
    /// has ended.
    fn next_position(&self, i: usize) -> Option<Point2<f64>> {
        self.chosen[i].map(|(_, step)| step.unicycle.position())
    }

    /// Whether robot `i` is behind robot `j` along the contour: `j` is less
    /// than half a lap ahead of it (ties: the higher index is behind).
    fn is_behind(&self, i: usize, j: usize) -> bool {
        let a = self.robots[i].along_track();
        let b = self.robots[j].along_track();
        let gap = (b - a).rem_euclid(self.perimeter);
        if gap == 0.0 {
            i > j
        } else {
            gap < 0.5 * self.perimeter
        }
    }

    /// The pairs closer than `min` now, with their distance.
    fn pairs_closer_than(&self, min: f64) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        let k = self.robots.len();
        (0..k).flat_map(move |i| {
            (i + 1..k).filter_map(move |j| {
                let d = (self.robots[i].position() - self.robots[j].position()).norm();
                (d < min).then_some((i, j, d))
            })
        })
    }

    /// Step 4 at the current time.
    fn measure(&mut self) {
        let mut positions = std::mem::take(&mut self.positions);
        positions.clear();
        positions.extend(
            self.robots
                .iter()
                .map(|r| (!r.is_done()).then(|| r.position())),
        );
        self.measure_at(&positions);
        self.positions = positions;
    }

    /// Step 4 at the current time, the robots at `positions` (none for a
    /// robot that has ended).
    fn measure_at(&mut self, positions: &[Option<Point2<f64>>]) {
        let t = self.time();
        if let Some(m) = &mut self.monitor {
            for &p in positions.iter().flatten() {
                m.observe(t, p);
            }
        }
        if let Some(m) = self.phase.as_mut().and_then(|p| p.monitor.as_mut()) {
            for &p in positions.iter().flatten() {
                m.observe(t, p);
            }
        }
        let k = positions.len();
        let min2 = self.separation.map(|s| s.min_separation * s.min_separation);
        let mut pair = 0;
        for i in 0..k {
            for j in i + 1..k {
                let (Some(p), Some(q)) = (positions[i], positions[j]) else {
                    // A robot that has ended has left the boundary: its
                    // pairs' violations under way end now.
                    self.track_violation(pair, (i, j), f64::INFINITY, 0.0, t);
                    pair += 1;
                    continue;
                };
                let d2 = (p - q).norm_squared();
                if self.closest.is_none_or(|c| d2 < c.distance * c.distance) {
                    self.closest = Some(Approach {
                        distance: d2.sqrt(),
                        time: t,
                        robots: (i, j),
                    });
                }
                if let Some(min2) = min2 {
                    self.track_violation(pair, (i, j), d2, min2, t);
                }
                pair += 1;
            }
        }
    }

    fn track_violation(&mut self, pair: usize, robots: (usize, usize), d2: f64, min2: f64, t: f64) {
        let open = &mut self.open[pair];
        match open {
            Some(v) if d2 < min2 => {
                let d = d2.sqrt();
                if d < v.closest {
                    v.closest = d;
                    v.closest_at = t;
                }
            }
            Some(v) => {
                let ended = Violation { end: t, ..*v };
                *open = None;
                self.violation_count += 1;
                if self.violations.len() < MAX_VIOLATION_RECORDS {
                    self.violations.push(ended);
                }
            }
            None if d2 < min2 => {
                *open = Some(Violation {
                    robots,
                    start: t,
                    end: t,
                    closest: d2.sqrt(),
                    closest_at: t,
                });
            }
            None => {}
        }
    }
}

/// The pairs (in `(i, j)`, `i < j` order) that end the step closer than
/// `√within2` and closer than they began it.
fn closing_pairs<'a>(
    now: &'a [Option<Point2<f64>>],
    next: &'a [Option<Point2<f64>>],
    within2: f64,
) -> impl Iterator<Item = (usize, usize)> + 'a {
    let k = now.len();
    (0..k).flat_map(move |i| {
        (i + 1..k)
            .filter(move |&j| match (now[i], now[j], next[i], next[j]) {
                (Some(a), Some(b), Some(c), Some(d)) => {
                    let after = (c - d).norm_squared();
                    after < within2 && after < (a - b).norm_squared()
                }
                _ => false,
            })
            .map(move |j| (i, j))
    })
}

/// The first pair (in `(i, j)`, `i < j` order) of `points` closer than
/// `√min2`, among the robots on duty.
fn first_pair_within(points: &[Option<Point2<f64>>], min2: f64) -> Option<(usize, usize)> {
    for (i, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        for (j, q) in points.iter().enumerate().skip(i + 1) {
            if q.is_some_and(|q| (p - q).norm_squared() < min2) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Where one robot's steps of a block ended, in order: as many as it took
/// before it ended (none if it had already), and whether it failed.
#[derive(Debug, Clone, Default)]
struct Track {
    positions: Vec<Point2<f64>>,
    failed: bool,
}

/// Up to `steps` steps of each robot of `robots`, as
/// [`FleetSimulation::advance`] takes them for robots that do not depend on
/// one another, recorded in `tracks`. The robots still take their steps in
/// turn, a step each: one robot's step is a chain of dependent operations
/// (the law's arctangents), which the processor overlaps with the next
/// robot's. A robot stops at its end or its first error (marked, and
/// retaken by the caller).
fn step_alone(robots: &mut [Simulation], tracks: &mut [Track], steps: usize) {
    for track in tracks.iter_mut() {
        track.positions.clear();
        track.failed = false;
    }
    for _ in 0..steps {
        let mut running = false;
        for (sim, track) in robots.iter_mut().zip(tracks.iter_mut()) {
            if sim.is_done() {
                continue;
            }
            match sim.arrive_in_fleet() {
                Ok(false) => {
                    let step = sim.propose();
                    sim.take_in_fleet(step);
                    track.positions.push(Simulation::position(sim));
                    running = true;
                }
                Ok(true) => {}
                Err(_) => track.failed = true,
            }
        }
        if !running {
            break;
        }
    }
}

/// The keeper's working state for one step, per robot: how much it is
/// slowed, where it is, and where its chosen step takes it (none once it
/// has ended).
#[derive(Debug, Clone, Default)]
struct Scratch {
    level: Vec<u8>,
    now: Vec<Option<Point2<f64>>>,
    next: Vec<Option<Point2<f64>>>,
}

impl Scratch {
    fn fill(&mut self, fleet: &FleetSimulation) {
        let robots = &fleet.robots;
        self.level.clear();
        self.level.extend(robots.iter().enumerate().map(|(i, r)| {
            if r.is_done() || fleet.is_holding(i) {
                HELD
            } else {
                0
            }
        }));
        self.now.clear();
        self.now
            .extend(robots.iter().map(|r| (!r.is_done()).then(|| r.position())));
        self.next.clear();
        self.next
            .extend((0..robots.len()).map(|i| fleet.next_position(i)));
    }
}

/// A fleet run's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetReport {
    /// Fleet steps: the clock, in steps of `dt`.
    pub steps: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// Every robot's own report, in fleet order.
    pub robots: Vec<SimulationReport>,
    /// The closest two robots came (none for one robot).
    pub closest: Option<Approach>,
    /// The separation figures, when one is given.
    pub separation: Option<SeparationReport>,
    /// The team's watch of the boundary, with a sensor (over the whole run:
    /// its mean speed and ideal count every robot for all of it, dropped
    /// out or not; see `phases`).
    pub surveillance: Option<TeamSurveillance>,
    /// The drop-outs that happened, in order.
    pub dropouts: Vec<DropoutReport>,
    /// The run in phases of the same robots on duty; empty without
    /// drop-outs.
    pub phases: Vec<TeamPhase>,
}

/// Whether robot `i` holds for the re-spread `plan` (none: no one holds).
fn holds(plan: Option<&Respread>, i: usize) -> bool {
    plan.is_some_and(|r| r.until[i].is_some())
}

/// The team's figures from a monitor's `report` for `k` robots that went
/// `length` metres in all over `duration` seconds.
fn team_figures(
    perimeter: f64,
    report: SurveillanceReport,
    k: usize,
    length: f64,
    duration: f64,
) -> TeamSurveillance {
    let k = k as f64;
    let mean_speed = if duration > 0.0 {
        length / (k * duration)
    } else {
        0.0
    };
    let ideal_period = perimeter / (k * mean_speed);
    let uncovered = (perimeter - 2.0 * report.sensor_range * k).max(0.0);
    TeamSurveillance {
        report,
        mean_speed,
        ideal_period,
        ideal_worst_idleness: uncovered / (k * mean_speed),
    }
}

impl Iterator for FleetSimulation {
    type Item = Result<FleetSample, FleetSimulationError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(sample) = self.pending.pop_front() {
                return Some(Ok(sample));
            }
            if self.done {
                return None;
            }
            if let Err(e) = self.advance() {
                return Some(Err(e));
            }
        }
    }
}

impl std::iter::FusedIterator for FleetSimulation {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Circle, Direction, Sampling};
    use crate::progress::{NoProgress, Stopped};
    use crate::robot::EndCondition;
    use crate::{ChaosSpec, Plan, Vicinity};
    use std::sync::Arc;

    fn circle(radius: f64) -> Contour {
        Contour::Circle(
            Circle::new(
                Point2::new(0.0, 0.0),
                radius,
                0.0,
                Direction::CounterClockwise,
            )
            .unwrap(),
        )
    }

    fn planners(contour: &Contour, samples: u64, starts: &[u64], diameter: f64) -> Vec<Planner> {
        let sampled = Arc::new(contour.sample(Sampling::Count(samples)).unwrap());
        let vicinity = if diameter > 0.0 {
            Vicinity::new(
                crate::Adaptation::Paper { diameter },
                crate::Orientation::Fixed,
            )
            .unwrap()
        } else {
            Vicinity::NONE
        };
        starts
            .iter()
            .enumerate()
            .map(|(i, &start)| {
                let plan = Plan::new(
                    Arc::clone(&sampled),
                    vicinity,
                    ChaosSpec::from_key(&format!("robot {i}")).unwrap(),
                );
                plan.waypoints_from(plan.state_at(start).unwrap())
            })
            .collect()
    }

    #[test]
    fn without_a_keeper_each_robot_is_its_simulation_alone() {
        let c = circle(5.0);
        let fleet_planners = planners(&c, 40, &[0, 13, 27], 1.2);
        let run = RunConfig::new(EndCondition::Laps(2));
        let alone: Vec<(Vec<RobotSample>, SimulationReport, Vec<LapMetrics>)> = fleet_planners
            .iter()
            .map(|planner| {
                let each = RunConfig {
                    max_steps: run.max_steps / 3,
                    ..run
                };
                let mut sim =
                    Simulation::following(planner.clone(), &c, RobotParams::default(), each)
                        .unwrap();
                let samples = sim.by_ref().map(Result::unwrap).collect();
                (samples, sim.report(), sim.laps().to_vec())
            })
            .collect();
        let mut fleet = FleetSimulation::new(
            fleet_planners,
            &c,
            RobotParams::default(),
            run,
            Some(SeparationConfig {
                min_separation: 0.5,
                keep: false,
            }),
        )
        .unwrap();
        let mut per_robot: Vec<Vec<RobotSample>> = vec![Vec::new(); 3];
        let mut last_t = 0.0;
        for s in fleet.by_ref() {
            let s = s.unwrap();
            assert!(s.sample.t >= last_t, "time order");
            last_t = s.sample.t;
            per_robot[s.robot].push(s.sample);
        }
        for (i, (samples, report, laps)) in alone.iter().enumerate() {
            assert_eq!(&per_robot[i], samples, "robot {i}");
            assert_eq!(&fleet.robots()[i].report(), report);
            assert_eq!(fleet.laps(i), laps.as_slice());
        }
        // Robot 1 starts on sample 13: its first target is waypoint 13.
        assert_eq!(per_robot[1][0].target_index, 13);
        assert_eq!(alone[1].1.waypoints_reached, 80);
        let report = fleet.report();
        assert_eq!(report.time, fleet.time());
        assert!(report.closest.is_some());
    }

    /// A fleet of robots on different vicinities and starts, so that they
    /// end at different steps, with the team watching and violations
    /// reported.
    fn spread_fleet(run: RunConfig) -> FleetSimulation {
        let c = circle(5.0);
        let mut fleet_planners = planners(&c, 40, &[0, 7, 13, 22, 27], 1.2);
        fleet_planners.extend(planners(&c, 40, &[3, 31], 0.4));
        let run = RunConfig {
            surveillance: Some(crate::robot::SurveillanceConfig {
                sensor_range: 0.8,
                spacing: None,
            }),
            ..run
        };
        let violations = Some(SeparationConfig {
            min_separation: 1.5,
            keep: false,
        });
        FleetSimulation::new(fleet_planners, &c, RobotParams::default(), run, violations).unwrap()
    }

    fn stepped_on(
        threads: usize,
        mut fleet: FleetSimulation,
        progress: &mut dyn Progress,
    ) -> (Result<FleetReport, FleetSimulationError>, FleetSimulation) {
        let threads = NonZeroUsize::new(threads).unwrap();
        (fleet.run_to_end_on(threads, progress), fleet)
    }

    #[test]
    fn robots_spread_over_threads_give_the_fleet_stepped_together() {
        let fleet = spread_fleet(RunConfig::new(EndCondition::Laps(2)));
        let (together, alone) = stepped_on(1, fleet.clone(), &mut NoProgress);
        let together = together.unwrap();
        assert!(
            together.steps > 3 * BLOCK,
            "several blocks: {}",
            together.steps
        );
        let ends: std::collections::BTreeSet<u64> =
            together.robots.iter().map(|r| r.steps).collect();
        assert!(ends.len() > 1, "robots end at different steps");
        assert!(together.separation.as_ref().unwrap().violation_count > 0);
        for threads in [2, 3, 7, 64] {
            let (spread, fleet) = stepped_on(threads, fleet.clone(), &mut NoProgress);
            assert_eq!(spread.unwrap(), together, "{threads} threads");
            for i in 0..7 {
                assert_eq!(fleet.laps(i), alone.laps(i), "robot {i}");
            }
            assert_eq!(fleet.surveillance_profile(), alone.surveillance_profile());
        }
        // Threads as the progress allows them, changing from block to block.
        struct Varying(Vec<usize>);
        impl Progress for Varying {
            fn report(&mut self, _: u64, _: u64) {}
            fn threads(&mut self) -> NonZeroUsize {
                let n = [2, 1, 3][self.0.len() % 3];
                self.0.push(n);
                NonZeroUsize::new(n).unwrap()
            }
        }
        let mut varying = Varying(Vec::new());
        let mut fleet = fleet.clone();
        assert_eq!(fleet.run_to_end_with_progress(&mut varying), Ok(together));
        assert_eq!(varying.0.len() as u64, alone.steps().div_ceil(BLOCK));
    }

    #[test]
    fn a_robot_failing_on_a_thread_fails_the_fleet_where_it_would_together() {
        // Each robot may take 2,500 steps: every one runs out in the second
        // block.
        let run = RunConfig {
            max_steps: 7 * 2_500,
            ..RunConfig::new(EndCondition::Laps(2))
        };
        let (together, alone) = stepped_on(1, spread_fleet(run), &mut NoProgress);
        let error = together.unwrap_err();
        assert!(
            matches!(error, FleetSimulationError::Robot { robot: 0, .. }),
            "{error:?}"
        );
        let (spread, fleet) = stepped_on(2, spread_fleet(run), &mut NoProgress);
        assert_eq!(spread.unwrap_err(), error);
        assert_eq!(fleet.report(), alone.report());
    }

    #[test]
    fn a_spread_fleet_is_asked_whether_to_stop_at_the_same_steps() {
        struct StopAfter {
            asked: Vec<(u64, u64)>,
            answers: usize,
        }
        impl Progress for StopAfter {
            fn report(&mut self, done: u64, total: u64) {
                self.asked.push((done, total));
            }
            fn should_stop(&self) -> bool {
                self.asked.len() > self.answers
            }
        }
        let run = RunConfig::new(EndCondition::Laps(8));
        let mut reports = Vec::new();
        for threads in [1, 2] {
            let mut progress = StopAfter {
                asked: Vec::new(),
                answers: 2,
            };
            let (result, fleet) = stepped_on(threads, spread_fleet(run), &mut progress);
            assert_eq!(result.unwrap_err(), FleetSimulationError::Stopped(Stopped));
            assert_eq!(fleet.steps(), 3 * REPORT_EVERY);
            reports.push((progress.asked, fleet.report()));
        }
        assert_eq!(reports[0], reports[1]);
    }

    #[test]
    fn the_keeper_keeps_robots_apart_where_they_would_meet() {
        // Two robots three samples (2.33 m) apart, each wandering ±0.75 m
        // across the contour: left alone they come within 0.24 m of each
        // other in the fourth lap.
        let c = circle(5.0);
        let min = 1.0;
        let run = RunConfig::new(EndCondition::Laps(4));
        let make = |keep| {
            FleetSimulation::new(
                planners(&c, 40, &[0, 3], 1.5),
                &c,
                RobotParams::default(),
                run,
                Some(SeparationConfig {
                    min_separation: min,
                    keep,
                }),
            )
            .unwrap()
        };
        let free = make(false).run_to_end().unwrap();
        assert!(free.closest.unwrap().distance < min, "{:?}", free.closest);
        let sep = free.separation.unwrap();
        assert!(sep.violation_count > 0);
        assert!(
            sep.violations
                .iter()
                .all(|v| v.closest < min && v.end >= v.start)
        );
        let kept = make(true).run_to_end().unwrap();
        assert!(kept.closest.unwrap().distance >= min, "{:?}", kept.closest);
        let sep = kept.separation.unwrap();
        assert_eq!(sep.violation_count, 0);
        assert!(
            sep.yielding
                .iter()
                .any(|y| y.slowed_steps + y.held_steps > 0)
        );
        assert_eq!(kept.robots[0].laps.unwrap().laps, 4);
        assert_eq!(kept.robots[1].laps.unwrap().laps, 4);
    }

    #[test]
    fn bad_fleets_are_refused() {
        let c = circle(5.0);
        let run = RunConfig::new(EndCondition::Laps(1));
        let robot = RobotParams::default();
        assert_eq!(
            FleetSimulation::new(Vec::new(), &c, robot, run, None).err(),
            Some(FleetSimulationError::RobotCount(0))
        );
        let keep = |d| {
            Some(SeparationConfig {
                min_separation: d,
                keep: true,
            })
        };
        assert_eq!(
            FleetSimulation::new(planners(&c, 40, &[0, 20], 0.0), &c, robot, run, keep(-1.0)).err(),
            Some(FleetSimulationError::Separation(-1.0))
        );
        // Samples 0 and 1 are 0.785 m apart.
        match FleetSimulation::new(planners(&c, 40, &[0, 1], 0.0), &c, robot, run, keep(1.0)) {
            Err(FleetSimulationError::StartTooClose {
                robots, distance, ..
            }) => {
                assert_eq!(robots, (0, 1));
                assert!((distance - 0.785).abs() < 1e-3);
            }
            other => panic!("{other:?}"),
        }
        let posed = RobotParams::try_from(crate::robot::RobotConfig {
            initial_pose: InitialPose::At(crate::robot::Pose::new(0.0, 0.0, 0.0)),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(
            FleetSimulation::new(planners(&c, 40, &[0], 0.0), &c, posed, run, None).err(),
            Some(FleetSimulationError::InitialPose)
        );
        let two = || FleetSimulation::new(planners(&c, 40, &[0, 20], 0.0), &c, robot, run, None);
        let at = |robot, time| Dropout { robot, time };
        for (dropouts, expected) in [
            (
                vec![at(2, 1.0)],
                FleetSimulationError::DropoutRobot { index: 0, robot: 2 },
            ),
            (
                vec![at(0, 1.0), at(0, 2.0)],
                FleetSimulationError::DropoutTwice { index: 1, robot: 0 },
            ),
            (
                vec![at(1, 0.0)],
                FleetSimulationError::DropoutTime {
                    index: 0,
                    time: 0.0,
                },
            ),
            (
                vec![at(1, 1.0), at(0, 5.0)],
                FleetSimulationError::EveryRobotDropsOut(2),
            ),
        ] {
            assert_eq!(
                two().unwrap().with_dropouts(&dropouts, true).err(),
                Some(expected)
            );
        }
        assert!(matches!(
            two().unwrap().with_dropouts(&[at(1, f64::NAN)], true),
            Err(FleetSimulationError::DropoutTime { index: 0, .. })
        ));
    }

    #[test]
    fn a_drop_out_changes_nothing_before_it_and_after_the_end_never_happens() {
        let c = circle(5.0);
        let run = RunConfig::new(EndCondition::Laps(2));
        let fleet = || {
            FleetSimulation::new(
                planners(&c, 40, &[0, 13, 27], 1.2),
                &c,
                RobotParams::default(),
                run,
                None,
            )
            .unwrap()
        };
        let states =
            |fleet: FleetSimulation| -> Vec<FleetSample> { fleet.map(Result::unwrap).collect() };
        let alone = states(fleet());
        let end = alone.last().unwrap().sample.t;
        let late = fleet()
            .with_dropouts(
                &[Dropout {
                    robot: 1,
                    time: 2.0 * end,
                }],
                true,
            )
            .unwrap();
        let mut late_run = late.clone();
        assert_eq!(states(late), alone);
        let report = late_run.run_to_end().unwrap();
        assert!(report.dropouts.is_empty());
        // Phases split where each robot ends its laps.
        assert_eq!(report.phases[0].robots, [0, 1, 2]);
        assert!(report.phases.windows(2).all(|w| w[0].end == w[1].start));
        let early = states(
            fleet()
                .with_dropouts(
                    &[Dropout {
                        robot: 1,
                        time: 10.0,
                    }],
                    true,
                )
                .unwrap(),
        );
        let before = |s: &&FleetSample| s.sample.t < 10.0;
        assert_eq!(
            early.iter().filter(before).collect::<Vec<_>>(),
            alone.iter().filter(before).collect::<Vec<_>>()
        );
        // Robot 1's last state is where it dropped out, at rest.
        let last = early.iter().rfind(|s| s.robot == 1).unwrap();
        assert_eq!(
            (last.sample.t, last.sample.v, last.sample.omega),
            (10.0, 0.0, 0.0)
        );
    }

    #[test]
    fn robots_leaving_at_one_step_share_one_re_spread() {
        let c = circle(5.0);
        let run = RunConfig::new(EndCondition::Laps(2));
        let report = FleetSimulation::new(
            planners(&c, 40, &[0, 10, 20, 30], 0.0),
            &c,
            RobotParams::default(),
            run,
            None,
        )
        .unwrap()
        .with_dropouts(
            &[
                Dropout {
                    robot: 2,
                    time: 10.0,
                },
                Dropout {
                    robot: 1,
                    time: 10.0,
                },
            ],
            true,
        )
        .unwrap()
        .run_to_end()
        .unwrap();
        let [first, second] = report.dropouts.as_slice() else {
            panic!("{:?}", report.dropouts)
        };
        assert_eq!((first.robot, second.robot), (2, 1));
        assert!(first.holds.is_empty() && first.settled_at.is_none());
        // Robots 0 and 3, three quarters of a lap apart, hold to be half a
        // lap apart: one of them a quarter lap's worth, the other none.
        let holders: Vec<usize> = second.holds.iter().map(|&(i, _)| i).collect();
        assert_eq!(holders, [0, 3]);
        assert!(second.settled_at.is_some());
        let after = report
            .phases
            .iter()
            .find(|p| Some(p.start) == second.settled_at)
            .unwrap();
        assert_eq!(after.robots, [0, 3]);
        assert!(after.spread_at_start < 1.05, "{after:?}");
    }

    #[test]
    fn the_team_watches_the_boundary_together() {
        let c = circle(5.0);
        let mut run = RunConfig::new(EndCondition::Laps(2));
        run.surveillance = Some(crate::robot::SurveillanceConfig {
            sensor_range: 1.0,
            spacing: None,
        });
        let one = FleetSimulation::new(
            planners(&c, 40, &[0], 0.0),
            &c,
            RobotParams::default(),
            run,
            None,
        )
        .unwrap()
        .run_to_end()
        .unwrap()
        .surveillance
        .unwrap();
        let four = FleetSimulation::new(
            planners(&c, 40, &[0, 10, 20, 30], 0.0),
            &c,
            RobotParams::default(),
            run,
            None,
        )
        .unwrap()
        .run_to_end()
        .unwrap()
        .surveillance
        .unwrap();
        assert!(four.report.worst_idleness < 0.5 * one.report.worst_idleness);
        assert!(four.ideal_period < 0.3 * one.ideal_period);
        assert_eq!(four.report.watched_fraction, 1.0);
        assert!(four.mean_speed > 0.0);
    }
}

//! The robot following a plan, as a stream of sampled states (the paper's
//! §5: Figs. 6, 9 and 12).
//!
//! [`Simulation`] owns everything it needs (a clone of the [`Plan`], whose
//! contour is shared, the contour's distance index and the optional
//! surveillance monitor), so it is `Send + 'static` and can be driven from a
//! worker thread feeding a stream. It holds O(1) state whatever the length
//! of the run (the boundary monitor is sized by the boundary; at most
//! [`super::MAX_LAP_RECORDS`] laps are kept individually).
//!
//! # One step
//!
//! At `t_n = n·dt`, with the robot in state `s_n`:
//!
//! 1. **Switch.** If `ρ < switch_radius` the target advances to the next
//!    waypoint (at most one per step); a lap completes when the target index
//!    reaches a multiple of p ([`super::laps`]).
//! 2. **End.** The run ends here if its [`EndCondition`] is met; otherwise it
//!    fails if the robot has chased its target for longer than the stall
//!    timeout, or if `max_steps` steps have been taken.
//! 3. **Command.** `u_n`: the law of eq. (12) at `s_n`, through the
//!    [`super::Limits`] (the robot starts at rest: `u_{−1} = 0`).
//! 4. **Sample.** Every `output_interval` (and at the end) the state is
//!    emitted: `(t_n, s_n, u_n, target index)`.
//! 5. **Integrate.** One RK4 step of the closed loop, the law evaluated at
//!    every stage ([`super::Unicycle::step`]); path length, distance to the
//!    contour and surveillance are updated at `s_{n+1}`.
//!
//! Everything is plain binary64 arithmetic in a fixed order with `libm`
//! trigonometry: the same inputs give bit-identical samples on every
//! platform.

use std::num::NonZeroU64;

use nalgebra::Point2;

use super::control::{Command, Tracking, wrap_angle};
use super::error::{SimulationError, SimulationField};
use super::laps::{LapMetrics, LapSummary, LapTracker};
use super::limits::Limits;
use super::params::{InitialPose, RobotParams};
use super::surveillance::{
    PointIdleness, SurveillanceConfig, SurveillanceMonitor, SurveillanceReport,
};
use super::unicycle::{Pose, Rk4Step, Unicycle};
use super::wheels::WheelSpeeds;
use crate::contour::Contour;
use crate::geometry::CurveIndex;
use crate::plan::{Plan, Planner, Waypoint};
use crate::progress::{Progress, REPORT_EVERY, checkpoint};

/// Most RK4 steps of one simulation (and of one sweep, all runs together):
/// about 10 to 20 s of one core. With the default `dt` it is 11.6 days of
/// simulated time.
pub const MAX_STEPS: u64 = 100_000_000;

/// Default output interval, seconds.
pub const DEFAULT_OUTPUT_INTERVAL: f64 = 0.1;

/// Largest accepted output interval, seconds.
pub const MAX_OUTPUT_INTERVAL: f64 = 1e9;

/// When a simulation ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EndCondition {
    /// When this many waypoints have been reached (the target index reaches
    /// it); at least 1.
    Waypoints(u64),
    /// When this many laps are complete, i.e. `laps·p` waypoints reached; at
    /// least 1.
    Laps(u64),
    /// At the first step end at or after this time, seconds; positive, at
    /// most `max_steps·dt`.
    Duration(f64),
}

/// How to run a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunConfig {
    /// When to stop.
    pub end: EndCondition,
    /// Time between emitted samples, seconds, in `[dt, MAX_OUTPUT_INTERVAL]`;
    /// rounded to a whole number of steps. Default
    /// [`DEFAULT_OUTPUT_INTERVAL`].
    pub output_interval: f64,
    /// Step budget, in `[1, MAX_STEPS]`; default [`MAX_STEPS`]. A run that
    /// has not met its end condition by then fails with
    /// [`SimulationError::StepLimit`].
    pub max_steps: u64,
    /// Watch the boundary with this sensor; none by default.
    pub surveillance: Option<SurveillanceConfig>,
}

impl RunConfig {
    /// The defaults with the given end.
    pub fn new(end: EndCondition) -> Self {
        Self {
            end,
            output_interval: DEFAULT_OUTPUT_INTERVAL,
            max_steps: MAX_STEPS,
            surveillance: None,
        }
    }
}

/// One sampled state of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSample {
    /// Time, seconds (`n·dt`).
    pub t: f64,
    /// Abscissa, metres.
    pub x: f64,
    /// Ordinate, metres.
    pub y: f64,
    /// Heading, radians, in (−π, π].
    pub theta: f64,
    /// Linear speed commanded at `t`, m/s (negative when reversing).
    pub v: f64,
    /// Turn rate commanded at `t`, rad/s.
    pub omega: f64,
    /// Index of the waypoint being tracked from `t` on; for a plan
    /// followed from waypoint 0, also the number of waypoints reached so far.
    pub target_index: u64,
    /// Wheel speeds realising `(v, ω)`, when the wheel geometry is given.
    pub wheels: Option<WheelSpeeds>,
}

/// Where a run stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationReport {
    /// RK4 steps taken.
    pub steps: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// Waypoints reached.
    pub waypoints_reached: u64,
    /// Total path length, metres.
    pub path_length: f64,
    /// The robot's pose now.
    pub pose: Pose,
    /// Figures over the completed laps, if any.
    pub laps: Option<LapSummary>,
    /// Surveillance figures, when the boundary is watched.
    pub surveillance: Option<SurveillanceReport>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    Waypoints(u64),
    Steps(u64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// The switch/end checks for the current step are due.
    Arrive,
    /// Checks done (and perhaps a sample emitted): integrate next.
    Integrate,
    /// Ended or failed.
    Done,
}

/// A robot following a plan: an iterator of sampled states.
///
/// Items are `Ok` samples until the end condition, the last one at the end;
/// an `Err` item reports a stall, the step budget or a plan error, and ends
/// the stream. Lap metrics and surveillance figures are available at any
/// time, during or after iteration.
///
/// # Examples
/// ```
/// use nalgebra::Point2;
/// use patrol_core::contour::{Circle, Contour, Direction, Sampling};
/// use patrol_core::robot::{EndCondition, RobotParams, RunConfig, Simulation};
/// use patrol_core::{ChaosSpec, Plan, Vicinity};
///
/// let circle = Contour::Circle(Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise)?);
/// let plan = Plan::new(circle.sample(Sampling::Count(40))?, Vicinity::NONE, ChaosSpec::from_key("north")?);
/// let mut sim = Simulation::new(plan, &circle, RobotParams::default(), RunConfig::new(EndCondition::Laps(2)))?;
/// let mut samples = 0;
/// for sample in sim.by_ref() {
///     let s = sample?;
///     assert!(s.x.hypot(s.y) < 5.0 + 2.5);
///     samples += 1;
/// }
/// assert!(samples > 10);
/// assert_eq!(sim.laps().len(), 2);
/// assert!(sim.laps()[1].length > 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Simulation {
    planner: Planner,
    samples_per_lap: u64,
    params: RobotParams,
    limits: Limits,
    dt: f64,
    switch_radius2: f64,
    curve: CurveIndex,
    monitor: Option<SurveillanceMonitor>,
    stop: Stop,
    max_steps: u64,
    output_every: NonZeroU64,

    /// Index of the first waypoint followed: 0 unless the planner started
    /// further on ([`Simulation::following`]).
    first_index: u64,
    robot: Unicycle,
    /// `u_n`, the command in effect at the current step.
    velocity: Command,
    step: u64,
    target: Point2<f64>,
    target_index: u64,
    target_since: u64,
    closest2: f64,
    path_length: f64,
    laps: LapTracker,
    /// Distance to the contour at the last exact query, and the path length
    /// travelled since: their sum bounds the distance now.
    anchor_distance: f64,
    travelled: f64,
    phase: Phase,
    failure: Option<SimulationError>,
}

impl Simulation {
    /// A simulation of `robot` following `plan` from its first waypoint
    /// (index 0), starting at rest at the robot's initial pose.
    ///
    /// `contour` must be the curve the plan was sampled from: distances to it
    /// and the surveillance boundary are measured on it.
    ///
    /// # Errors
    /// [`SimulationError::CountOutOfRange`] for `max_steps`, `end.waypoints`
    /// or `end.laps` out of range; [`SimulationError::InvalidParameter`] for
    /// `output_interval`, `end.duration` or the surveillance settings;
    /// [`SimulationError::Plan`] if the plan cannot give its first waypoint.
    pub fn new(
        plan: Plan,
        contour: &Contour,
        robot: RobotParams,
        run: RunConfig,
    ) -> Result<Self, SimulationError> {
        Self::following(plan.waypoints(), contour, robot, run)
    }

    /// A simulation of `robot` following `planner` from its next waypoint,
    /// which may be any index i (a fleet's robot starts at its own sample):
    /// the default initial pose is then on sample `C[i mod p]`, heading
    /// along the contour, and laps, the end condition and
    /// [`SimulationReport::waypoints_reached`] count the waypoints reached
    /// from i on. From index 0 it is [`Simulation::new`], bit for bit.
    ///
    /// # Errors
    /// As [`Simulation::new`]'s.
    pub fn following(
        mut planner: Planner,
        contour: &Contour,
        robot: RobotParams,
        run: RunConfig,
    ) -> Result<Self, SimulationError> {
        let dt = robot.dt();
        if !(1..=MAX_STEPS).contains(&run.max_steps) {
            return Err(SimulationError::CountOutOfRange {
                field: SimulationField::MaxSteps,
                got: run.max_steps,
                min: 1,
                max: MAX_STEPS,
            });
        }
        let interval = run.output_interval;
        if !(interval.is_finite() && interval >= dt && interval <= MAX_OUTPUT_INTERVAL) {
            return Err(SimulationError::InvalidParameter {
                field: SimulationField::OutputInterval,
                value: interval,
                allowed: format!("a number of seconds in [dt = {dt}, {MAX_OUTPUT_INTERVAL:e}]"),
            });
        }
        let output_every =
            NonZeroU64::new((interval / dt).round() as u64).unwrap_or(NonZeroU64::MIN);
        let samples_per_lap = planner.plan().contour().len() as u64;
        let stop = match run.end {
            EndCondition::Waypoints(n) => {
                if !(1..=run.max_steps).contains(&n) {
                    return Err(SimulationError::CountOutOfRange {
                        field: SimulationField::EndWaypoints,
                        got: n,
                        min: 1,
                        max: run.max_steps,
                    });
                }
                Stop::Waypoints(n)
            }
            EndCondition::Laps(laps) => {
                let max = run.max_steps / samples_per_lap;
                if !(1..=max).contains(&laps) {
                    return Err(SimulationError::CountOutOfRange {
                        field: SimulationField::EndLaps,
                        got: laps,
                        min: 1,
                        max,
                    });
                }
                Stop::Waypoints(laps * samples_per_lap)
            }
            EndCondition::Duration(duration) => {
                let steps = (duration / dt).ceil();
                if !(duration.is_finite() && duration > 0.0 && steps <= run.max_steps as f64) {
                    return Err(SimulationError::InvalidParameter {
                        field: SimulationField::EndDuration,
                        value: duration,
                        allowed: format!(
                            "a positive number of seconds up to max_steps·dt = {} s",
                            run.max_steps as f64 * dt
                        ),
                    });
                }
                Stop::Steps(steps as u64)
            }
        };
        let monitor = run
            .surveillance
            .map(|config| SurveillanceMonitor::new(contour, config))
            .transpose()?;
        let first = next_waypoint(&mut planner)?;
        let pose = match robot.initial_pose() {
            InitialPose::ContourStart => {
                let c0 = planner.plan().contour().sample_for_index(first.index);
                Pose::new(
                    c0.point.x,
                    c0.point.y,
                    wrap_angle(libm::atan2(c0.tangent.y, c0.tangent.x)),
                )
            }
            InitialPose::At(pose) => pose,
        };
        let mut sim = Self {
            planner,
            samples_per_lap,
            params: robot,
            limits: robot.limits(),
            dt,
            switch_radius2: robot.switch_radius() * robot.switch_radius(),
            curve: CurveIndex::new(contour),
            monitor,
            stop,
            max_steps: run.max_steps,
            output_every,
            first_index: first.index,
            robot: Unicycle::new(pose),
            velocity: Command::STOP,
            step: 0,
            target: Point2::new(first.x, first.y),
            target_index: first.index,
            target_since: 0,
            closest2: f64::INFINITY,
            path_length: 0.0,
            laps: LapTracker::new(),
            anchor_distance: 0.0,
            travelled: 0.0,
            phase: Phase::Arrive,
            failure: None,
        };
        sim.measure_distance();
        if let Some(m) = &mut sim.monitor {
            m.observe(0.0, Point2::new(pose.x, pose.y));
        }
        Ok(sim)
    }

    /// Runs to the end without building samples, and reports.
    ///
    /// # Errors
    /// The error that ended the run (again, if iteration already met it).
    pub fn run_to_end(&mut self) -> Result<SimulationReport, SimulationError> {
        while let Some(event) = self.next_event(None) {
            event?;
        }
        self.outcome()
    }

    /// [`Simulation::run_to_end`], reporting [`Simulation::progress`] to
    /// `progress` every [`REPORT_EVERY`] steps and at the end.
    ///
    /// # Errors
    /// As [`Simulation::run_to_end`]'s.
    pub fn run_to_end_with_progress(
        &mut self,
        progress: &mut dyn Progress,
    ) -> Result<SimulationReport, SimulationError> {
        while let Some(event) = self.next_event(NonZeroU64::new(REPORT_EVERY)) {
            event?;
            let (done, total) = self.progress();
            if self.is_done() {
                progress.report(done, total);
            } else {
                checkpoint(progress, done, total)?;
            }
        }
        self.outcome()
    }

    /// The next sample, as [`Iterator::next`] gives it, reporting
    /// [`Simulation::progress`] to `progress` every [`REPORT_EVERY`] steps
    /// while the next sample is further away than that, so that a sparse
    /// output (one state a minute, or only the last) can still be stopped.
    /// The samples are the iterator's, bit for bit.
    ///
    /// # Errors
    /// The iterator's, and [`SimulationError::Stopped`] when `progress`
    /// asks to stop.
    pub fn next_sample_with_progress(
        &mut self,
        progress: &mut dyn Progress,
    ) -> Option<Result<RobotSample, SimulationError>> {
        let every = self.output_every.get();
        loop {
            if every - self.step % every <= REPORT_EVERY {
                return self.next();
            }
            // The next multiple of REPORT_EVERY comes before the next sample.
            match self.next_event(NonZeroU64::new(REPORT_EVERY))? {
                Err(e) => return Some(Err(e)),
                Ok(()) if self.is_done() => return Some(Ok(self.sample())),
                Ok(()) => {
                    let (done, total) = self.progress();
                    if let Err(stopped) = checkpoint(progress, done, total) {
                        return Some(Err(stopped.into()));
                    }
                }
            }
        }
    }

    fn outcome(&self) -> Result<SimulationReport, SimulationError> {
        match &self.failure {
            Some(e) => Err(e.clone()),
            None => Ok(self.report()),
        }
    }

    /// How far the run is towards its end condition, `(done, total)`: in
    /// waypoints reached for a waypoint or lap end, in steps for a duration.
    /// `done` reaches `total` when the run ends normally.
    pub fn progress(&self) -> (u64, u64) {
        match self.stop {
            Stop::Waypoints(n) => (self.waypoints_reached().min(n), n),
            Stop::Steps(n) => (self.step.min(n), n),
        }
    }

    /// The completed laps, in order (the first [`super::MAX_LAP_RECORDS`]).
    pub fn laps(&self) -> &[LapMetrics] {
        self.laps.records()
    }

    /// How many laps are complete (possibly more than [`Simulation::laps`]
    /// keeps).
    pub fn laps_completed(&self) -> u64 {
        self.laps.completed()
    }

    /// Figures over every completed lap, if any.
    pub fn lap_summary(&self) -> Option<LapSummary> {
        self.laps.summary()
    }

    /// The lap in progress, up to now.
    pub fn current_lap(&self) -> LapMetrics {
        self.laps
            .current(self.time(), self.monitor.as_ref().map(|m| m.lap_coverage()))
    }

    /// Surveillance figures up to now, when the boundary is watched (O(M)).
    pub fn surveillance(&self) -> Option<SurveillanceReport> {
        self.monitor.as_ref().map(|m| m.report(self.time()))
    }

    /// Each boundary point's idleness up to now, along the contour, when the
    /// boundary is watched (O(M log M)).
    pub fn surveillance_profile(&self) -> Option<Vec<PointIdleness>> {
        self.monitor.as_ref().map(|m| m.profile(self.time()))
    }

    /// Where the run stands.
    pub fn report(&self) -> SimulationReport {
        SimulationReport {
            steps: self.step,
            time: self.time(),
            waypoints_reached: self.waypoints_reached(),
            path_length: self.path_length,
            pose: self.robot.pose(),
            laps: self.laps.summary(),
            surveillance: self.surveillance(),
        }
    }

    /// RK4 steps taken so far (O(1), unlike [`Simulation::report`]).
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// The robot's pose.
    pub fn pose(&self) -> Pose {
        self.robot.pose()
    }

    /// Index of the waypoint being tracked.
    pub fn target_index(&self) -> u64 {
        self.target_index
    }

    /// Total path length so far, metres.
    pub fn path_length(&self) -> f64 {
        self.path_length
    }

    /// Waypoints reached so far.
    pub fn waypoints_reached(&self) -> u64 {
        self.target_index - self.first_index
    }

    /// The robot parameters.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// The plan being followed.
    pub fn plan(&self) -> &Plan {
        self.planner.plan()
    }

    /// The output interval actually used, seconds: a whole number of steps.
    pub fn output_interval(&self) -> f64 {
        self.output_every.get() as f64 * self.dt
    }

    /// Whether the run has ended (normally or not).
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Advances to the next step that is due: every `every` steps, and the
    /// final one (only the final one when `every` is `None`). `Some(Ok(()))`
    /// with the state to sample in `self`, `Some(Err(_))` on failure, `None`
    /// once done.
    fn next_event(&mut self, every: Option<NonZeroU64>) -> Option<Result<(), SimulationError>> {
        loop {
            match self.phase {
                Phase::Done => return None,
                Phase::Integrate => {
                    self.integrate();
                    self.phase = Phase::Arrive;
                }
                Phase::Arrive => match self.arrive() {
                    Err(e) => {
                        self.phase = Phase::Done;
                        self.failure = Some(e.clone());
                        return Some(Err(e));
                    }
                    Ok(true) => {
                        self.phase = Phase::Done;
                        return Some(Ok(()));
                    }
                    Ok(false) => {
                        self.phase = Phase::Integrate;
                        if every.is_some_and(|n| self.step % n == 0) {
                            return Some(Ok(()));
                        }
                    }
                },
            }
        }
    }

    /// Steps 1–3 at the current step; `Ok(true)` when the run ends here.
    #[inline]
    fn arrive(&mut self) -> Result<bool, SimulationError> {
        let mut tracking = Tracking::new(&self.robot, self.target);
        let mut finished = false;
        if tracking.rho2 < self.switch_radius2 {
            self.target_index += 1;
            if self.waypoints_reached() % self.samples_per_lap == 0 {
                let coverage = self.monitor.as_mut().map(|m| m.end_lap());
                self.laps.complete(self.time(), coverage);
                // The position at the boundary belongs to the new lap too.
                self.measure_distance();
            }
            if let Stop::Waypoints(n) = self.stop {
                finished = self.waypoints_reached() >= n;
            }
            let next = next_waypoint(&mut self.planner)?;
            self.target = Point2::new(next.x, next.y);
            self.target_since = self.step;
            self.closest2 = f64::INFINITY;
            tracking = Tracking::new(&self.robot, self.target);
        }
        if tracking.rho2 < self.closest2 {
            self.closest2 = tracking.rho2;
        }
        if let Stop::Steps(n) = self.stop {
            finished |= self.step >= n;
        }
        if !finished {
            let chasing = (self.step - self.target_since) as f64 * self.dt;
            if chasing > self.params.stall_timeout() {
                return Err(SimulationError::Stalled {
                    target_index: self.target_index,
                    time: self.time(),
                    stall_timeout: self.params.stall_timeout(),
                    closest_approach: self.closest2.sqrt(),
                    switch_radius: self.params.switch_radius(),
                });
            }
            if self.step >= self.max_steps {
                return Err(SimulationError::StepLimit {
                    max_steps: self.max_steps,
                });
            }
        }
        let (start, elapsed) = if self.step == 0 {
            (Command::STOP, 0.0)
        } else {
            (self.velocity, self.dt)
        };
        let command = self.params.gains().command_from(&tracking);
        self.velocity = self.limits.apply(command, start, elapsed);
        Ok(finished)
    }

    /// Step 5.
    #[inline]
    fn integrate(&mut self) {
        let step = self.propose();
        self.commit(step);
    }

    /// Step 5's RK4 step, not yet taken.
    #[inline]
    pub(super) fn propose(&self) -> Rk4Step {
        let gains = self.params.gains();
        let limits = self.limits;
        let target = self.target;
        let start = self.velocity;
        self.robot.step(start, self.dt, |stage, elapsed| {
            limits.apply(gains.command(stage, target), start, elapsed)
        })
    }

    /// Step 5's RK4 step with the command scaled by `scale` in (0, 1) at
    /// every stage: the robot slowed, not yet taken.
    pub(super) fn propose_slowed(&self, scale: f64) -> Rk4Step {
        let gains = self.params.gains();
        let limits = self.limits;
        let target = self.target;
        let start = self.velocity;
        self.robot
            .step(start.scaled(scale), self.dt, |stage, elapsed| {
                limits
                    .apply(gains.command(stage, target), start, elapsed)
                    .scaled(scale)
            })
    }

    /// The step that holds the robot where it is.
    pub(super) fn hold(&self) -> Rk4Step {
        Rk4Step {
            unicycle: self.robot,
            path_length: 0.0,
        }
    }

    /// Sets the command the robot applies this step, after a fleet's
    /// [`Simulation::arrive_in_fleet`]: the law's own, or slowed by a
    /// separation keeper. The sample of this step shows it, and the next
    /// step's rate limits start from it.
    pub(super) fn apply_in_fleet(&mut self, command: Command) {
        debug_assert_eq!(self.phase, Phase::Integrate);
        self.velocity = command;
    }

    /// Takes a step that [`Simulation::propose`], [`Simulation::propose_slowed`]
    /// or [`Simulation::hold`] gave for the command set by
    /// [`Simulation::apply_in_fleet`].
    pub(super) fn take_in_fleet(&mut self, step: Rk4Step) {
        debug_assert_eq!(self.phase, Phase::Integrate);
        self.commit(step);
        self.phase = Phase::Arrive;
    }

    /// The robot's along-track position, metres in [0, L): the arc length
    /// of its target's contour sample less its distance to that sample.
    pub(super) fn along_track(&self) -> f64 {
        let contour = self.planner.plan().contour();
        let sample = contour.sample_for_index(self.target_index);
        let behind = (self.robot.position() - sample.point).norm();
        (sample.arc_position - behind).rem_euclid(contour.perimeter())
    }

    /// Ends the run here, at the start of a step: the robot drops out of
    /// its fleet and stops where it is (its last sample shows it at rest).
    /// Its report stands as it is now.
    pub(super) fn leave_in_fleet(&mut self) {
        debug_assert_eq!(self.phase, Phase::Arrive);
        self.velocity = Command::STOP;
        self.phase = Phase::Done;
    }

    /// Excuses the step just taken from the stall timeout: the robot was
    /// told to hold, not failing to reach its target.
    pub(super) fn excuse_step(&mut self) {
        self.target_since = (self.target_since + 1).min(self.step);
    }

    /// How far the robot has advanced along the contour, metres: one
    /// sample per waypoint reached, L/p each on average.
    pub(super) fn along_track_progress(&self) -> f64 {
        let contour = self.planner.plan().contour();
        self.waypoints_reached() as f64 * contour.perimeter() / contour.len() as f64
    }

    /// The command in effect at the current step.
    pub(super) fn command(&self) -> Command {
        self.velocity
    }

    /// Steps 1–3 of the current step, for a fleet that integrates its
    /// robots together: `Ok(true)` when the run ends here (the robot then
    /// stays where it is), `Ok(false)` when a step is to be taken with
    /// [`Simulation::take_in_fleet`].
    pub(super) fn arrive_in_fleet(&mut self) -> Result<bool, SimulationError> {
        debug_assert_eq!(self.phase, Phase::Arrive);
        match self.arrive() {
            Err(e) => {
                self.phase = Phase::Done;
                self.failure = Some(e.clone());
                Err(e)
            }
            Ok(true) => {
                self.phase = Phase::Done;
                Ok(true)
            }
            Ok(false) => {
                self.phase = Phase::Integrate;
                Ok(false)
            }
        }
    }

    /// The sampled state now.
    pub(super) fn sample_now(&self) -> RobotSample {
        self.sample()
    }

    /// Whether the current step is one to sample (every `output_interval`).
    pub(super) fn is_output_step(&self) -> bool {
        self.step % self.output_every == 0
    }

    /// The robot's position now.
    pub(super) fn position(&self) -> Point2<f64> {
        self.robot.position()
    }

    fn commit(&mut self, step: Rk4Step) {
        self.robot = step.unicycle;
        self.step += 1;
        self.path_length += step.path_length;
        self.laps.add_length(step.path_length);
        // The distance to the curve is 1-Lipschitz in position and the
        // displacement never exceeds the path length, so it cannot exceed
        // the lap's maximum before `anchor + travelled` does.
        self.travelled += step.path_length;
        if (self.anchor_distance + self.travelled) * (1.0 + 1e-9)
            >= self.laps.current_max_distance()
        {
            self.measure_distance();
        }
        if let Some(m) = &mut self.monitor {
            m.observe(self.step as f64 * self.dt, self.robot.position());
        }
    }

    fn measure_distance(&mut self) {
        let q = self.robot.position();
        let sample = self
            .planner
            .plan()
            .contour()
            .sample_for_index(self.target_index);
        let hint = (q - sample.point).norm();
        let distance = self.curve.distance(q, hint).min(hint);
        self.laps.note_distance(distance);
        self.anchor_distance = distance;
        self.travelled = 0.0;
    }

    fn sample(&self) -> RobotSample {
        let pose = self.robot.pose();
        RobotSample {
            t: self.time(),
            x: pose.x,
            y: pose.y,
            theta: pose.theta,
            v: self.velocity.v,
            omega: self.velocity.omega,
            target_index: self.target_index,
            wheels: self.params.wheels().map(|g| g.wheel_speeds(self.velocity)),
        }
    }
}

fn next_waypoint(planner: &mut Planner) -> Result<Waypoint, SimulationError> {
    // The planner is endless: it yields waypoints until it yields an error,
    // and the simulation stops at the first error.
    planner
        .next()
        .expect("a planner yields until its first error")
        .map_err(SimulationError::from)
}

impl Iterator for Simulation {
    type Item = Result<RobotSample, SimulationError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_event(Some(self.output_every))
            .map(|event| event.map(|()| self.sample()))
    }
}

impl std::iter::FusedIterator for Simulation {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Circle, Direction, Sampling};
    use crate::{ChaosSpec, HenonParams, HenonState, Vicinity};

    fn circle_case() -> (Plan, Contour) {
        let circle = Contour::Circle(
            Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap(),
        );
        let plan = Plan::new(
            circle.sample(Sampling::Count(40)).unwrap(),
            Vicinity::NONE,
            ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
        );
        (plan, circle)
    }

    #[test]
    fn waypoint_end_emits_the_final_state_once() {
        let (plan, circle) = circle_case();
        let mut sim = Simulation::new(
            plan,
            &circle,
            RobotParams::default(),
            RunConfig::new(EndCondition::Waypoints(5)),
        )
        .unwrap();
        let samples: Vec<RobotSample> = sim.by_ref().map(Result::unwrap).collect();
        let last = samples.last().unwrap();
        assert_eq!(last.target_index, 5);
        assert_eq!(samples[0].t, 0.0);
        assert_eq!(samples[0].target_index, 0);
        // Samples every 10 steps, then the end.
        assert_eq!(samples[1].t, 0.1);
        assert!(samples.windows(2).all(|w| w[0].t < w[1].t));
        assert!(sim.next().is_none());
        assert!(sim.is_done());
        assert_eq!(sim.report().waypoints_reached, 5);
        assert!(sim.lap_summary().is_none());
    }

    #[test]
    fn duration_end_stops_on_the_step_at_or_after_it() {
        let (plan, circle) = circle_case();
        let mut run = RunConfig::new(EndCondition::Duration(1.234));
        run.output_interval = 0.5;
        let mut sim = Simulation::new(plan, &circle, RobotParams::default(), run).unwrap();
        let times: Vec<f64> = sim.by_ref().map(|s| s.unwrap().t).collect();
        assert_eq!(times, [0.0, 0.5, 1.0, 124.0 * 0.01]);
        assert_eq!(sim.output_interval(), 0.5);
    }

    #[test]
    fn run_to_end_agrees_with_iteration() {
        let (plan, circle) = circle_case();
        let run = RunConfig::new(EndCondition::Laps(2));
        let mut a = Simulation::new(plan.clone(), &circle, RobotParams::default(), run).unwrap();
        let mut b = Simulation::new(plan, &circle, RobotParams::default(), run).unwrap();
        let last = a.by_ref().last().unwrap().unwrap();
        let report = b.run_to_end().unwrap();
        assert_eq!(report, a.report());
        assert_eq!((last.x, last.y), (report.pose.x, report.pose.y));
        assert_eq!(a.laps(), b.laps());
        assert_eq!(report.laps.unwrap().laps, 2);
    }

    #[test]
    fn step_budget_is_reported() {
        let (plan, circle) = circle_case();
        let mut run = RunConfig::new(EndCondition::Waypoints(1000));
        run.max_steps = 1000;
        let mut sim = Simulation::new(plan, &circle, RobotParams::default(), run).unwrap();
        assert_eq!(
            sim.run_to_end(),
            Err(SimulationError::StepLimit { max_steps: 1000 })
        );
        assert_eq!(sim.report().steps, 1000);
        assert_eq!(sim.steps(), 1000);
        assert!(sim.next().is_none());
    }

    #[test]
    fn bad_run_settings_name_their_field() {
        let (plan, circle) = circle_case();
        let robot = RobotParams::default();
        let field = |run: RunConfig| match Simulation::new(plan.clone(), &circle, robot, run) {
            Err(SimulationError::InvalidParameter { field, .. })
            | Err(SimulationError::CountOutOfRange { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let base = RunConfig::new(EndCondition::Laps(1));
        assert_eq!(
            field(RunConfig {
                output_interval: 0.001,
                ..base
            }),
            SimulationField::OutputInterval
        );
        assert_eq!(
            field(RunConfig {
                output_interval: f64::NAN,
                ..base
            }),
            SimulationField::OutputInterval
        );
        assert_eq!(
            field(RunConfig {
                max_steps: 0,
                ..base
            }),
            SimulationField::MaxSteps
        );
        assert_eq!(
            field(RunConfig {
                end: EndCondition::Laps(0),
                ..base
            }),
            SimulationField::EndLaps
        );
        assert_eq!(
            field(RunConfig {
                end: EndCondition::Laps(MAX_STEPS),
                ..base
            }),
            SimulationField::EndLaps
        );
        assert_eq!(
            field(RunConfig {
                end: EndCondition::Waypoints(0),
                ..base
            }),
            SimulationField::EndWaypoints
        );
        assert_eq!(
            field(RunConfig {
                end: EndCondition::Duration(-1.0),
                ..base
            }),
            SimulationField::EndDuration
        );
        assert_eq!(
            field(RunConfig {
                end: EndCondition::Duration(1e9),
                ..base
            }),
            SimulationField::EndDuration
        );
        assert_eq!(
            field(RunConfig {
                surveillance: Some(SurveillanceConfig {
                    sensor_range: -1.0,
                    spacing: None
                }),
                ..base
            }),
            SimulationField::SensorRange
        );
    }

    #[test]
    fn simulation_is_send_and_static() {
        fn check<T: Send + 'static>() {}
        check::<Simulation>();
    }
}

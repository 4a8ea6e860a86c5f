//! How well the boundary is watched: coverage per lap and idleness.
//!
//! The boundary is sampled finely, at equal arc length for polygons and
//! splines (equal angles for circles), into M points. A boundary point is
//! *watched* at an instant when the robot is within the sensor range `r` of
//! it (`|robot − point| ≤ r`); the robot's position is observed at the end of
//! every RK4 step.
//!
//! * **Coverage of a lap**: the fraction of the M points watched at least
//!   once during the lap.
//! * **Idleness** of a point at time t: the time since it was last watched,
//!   or since t = 0 if it has not been yet (every point starts idle at 0, the
//!   convention of Machado et al. 2002).
//! * **Worst idleness**: the largest idleness of any point at any time up to
//!   now, the boundary-patrolling measure of Czyzowicz et al. (2011): the
//!   longest an opponent can act at some point of the boundary unseen.
//! * **Mean idleness**: the idleness averaged over the points and over time,
//!   `Σ gaps² / (2·M·T)`, the gaps being each point's unwatched intervals in
//!   `[0, T]` (Chevaleyre 2004's average idleness).
//!
//! For a robot going round a circle of radius R at speed u on the circle
//! itself, each point is watched for `w = 4R·asin(r / 2R) / u` every lap of
//! `P = 2πR / u`: the worst idleness is `P − w` and, over many laps, the mean
//! idleness tends to `(P − w)² / (2P)`.

use nalgebra::Point2;

use super::error::{SimulationError, SimulationField};
use crate::contour::{Contour, MAX_COORDINATE, Sampling};

/// Most boundary points a monitor keeps (about 3 MB).
pub const MAX_BOUNDARY_POINTS: u64 = 200_000;
/// Fewest boundary points.
pub const MIN_BOUNDARY_POINTS: u64 = 8;
/// Most grid cells along a side of the monitor's spatial index.
const MAX_CELLS_PER_SIDE: f64 = 512.0;

/// What the robot watches with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveillanceConfig {
    /// Sensor range r, metres, in `(0, 1e7]`.
    pub sensor_range: f64,
    /// Spacing of the boundary points, metres. Default (`None`): `r / 4`,
    /// widened if needed to keep at most [`MAX_BOUNDARY_POINTS`] and narrowed
    /// to keep at least [`MIN_BOUNDARY_POINTS`]. An explicit spacing must give
    /// `round(perimeter / spacing)` within those bounds.
    pub spacing: Option<f64>,
}

/// Surveillance figures up to some instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveillanceReport {
    /// Sensor range, metres.
    pub sensor_range: f64,
    /// Boundary points M.
    pub boundary_points: u64,
    /// Observed duration T, seconds.
    pub time: f64,
    /// Fraction of the boundary points watched at least once, in [0, 1].
    pub watched_fraction: f64,
    /// Worst idleness, seconds (T for a point never watched).
    pub worst_idleness: f64,
    /// Mean idleness, seconds (0 when T = 0).
    pub mean_idleness: f64,
}

/// The idleness of one boundary point over a run: how long it went unseen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointIdleness {
    /// Arc-length position of the point from the contour's start, metres.
    pub arc_position: f64,
    /// The point, metres.
    pub point: Point2<f64>,
    /// Its longest time unseen, seconds (T if never watched).
    pub worst: f64,
    /// Its mean idleness over the run, Σ gap² / (2T), seconds (0 when T = 0).
    pub mean: f64,
}

/// Watches the boundary from a stream of robot positions, in memory
/// proportional to M (never to the length of the stream).
#[derive(Debug, Clone)]
pub struct SurveillanceMonitor {
    range: f64,
    range2: f64,
    /// Points, ordered by grid cell.
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// When each point was last watched (0 before its first watch).
    last: Vec<f64>,
    /// Each point's arc-length position along the contour.
    arc: Vec<f64>,
    /// Each point's longest gap between watches so far, seconds.
    point_worst: Vec<f64>,
    /// Each point's sum of squared gaps between watches so far, s².
    point_sum2: Vec<f64>,
    /// 1 + the last lap in which each point was watched; 0 if never.
    stamp: Vec<u64>,
    /// Points of cell c are `cell_start[c]..cell_start[c + 1]`.
    cell_start: Vec<u32>,
    origin: Point2<f64>,
    upper: Point2<f64>,
    cell: f64,
    columns: usize,
    rows: usize,
    lap_stamp: u64,
    lap_watched: u64,
    ever_watched: u64,
    worst_gap: f64,
    sum_gap2: f64,
    /// When the watch began, seconds: every point counts as watched then.
    start: f64,
}

impl SurveillanceMonitor {
    /// A monitor of `contour`'s boundary for the given sensor.
    ///
    /// # Errors
    /// [`SimulationError::InvalidParameter`] naming
    /// `surveillance.sensor_range` or `surveillance.spacing`.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Point2;
    /// use patrol_core::contour::{Circle, Contour, Direction};
    /// use patrol_core::robot::{SurveillanceConfig, SurveillanceMonitor};
    /// let circle = Contour::Circle(Circle::new(Point2::new(0.0, 0.0), 1.0, 0.0, Direction::CounterClockwise)?);
    /// let config = SurveillanceConfig { sensor_range: 0.5, spacing: Some(0.01) };
    /// let mut monitor = SurveillanceMonitor::new(&circle, config)?;
    /// // Standing at the centre sees nothing; standing on the rim sees an arc
    /// // of 4·asin(1/4) rad, a sixth of the circle.
    /// monitor.observe(0.0, Point2::new(0.0, 0.0));
    /// assert_eq!(monitor.lap_coverage(), 0.0);
    /// monitor.observe(1.0, Point2::new(1.0, 0.0));
    /// assert!((monitor.lap_coverage() - 4.0 * 0.25f64.asin() / std::f64::consts::TAU).abs() < 0.01);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(contour: &Contour, config: SurveillanceConfig) -> Result<Self, SimulationError> {
        let r = config.sensor_range;
        if !(r.is_finite() && r > 0.0 && r <= MAX_COORDINATE) {
            return Err(SimulationError::InvalidParameter {
                field: SimulationField::SensorRange,
                value: r,
                allowed: format!("a positive number of metres up to {MAX_COORDINATE:e}"),
            });
        }
        let perimeter = contour.perimeter();
        let count = match config.spacing {
            None => ((perimeter / (0.25 * r)).ceil())
                .clamp(MIN_BOUNDARY_POINTS as f64, MAX_BOUNDARY_POINTS as f64)
                as u64,
            Some(s) => {
                let count = (perimeter / s).round();
                if !(s.is_finite()
                    && s > 0.0
                    && (MIN_BOUNDARY_POINTS as f64..=MAX_BOUNDARY_POINTS as f64).contains(&count))
                {
                    return Err(SimulationError::InvalidParameter {
                        field: SimulationField::BoundarySpacing,
                        value: s,
                        allowed: format!(
                            "a number of metres giving {MIN_BOUNDARY_POINTS} to {MAX_BOUNDARY_POINTS} \
                             points on this {perimeter} m boundary"
                        ),
                    });
                }
                count as u64
            }
        };
        let sampled = contour
            .sample(Sampling::Count(count))
            // MIN_BOUNDARY_POINTS..=MAX_BOUNDARY_POINTS lies within the
            // contour's accepted sample counts.
            .expect("boundary point count within the contour's sample bounds");
        let points = sampled.samples().iter().map(|s| s.point).collect();
        let arc = sampled.samples().iter().map(|s| s.arc_position).collect();
        Ok(Self::index(points, arc, r))
    }

    fn index(points: Vec<Point2<f64>>, arc: Vec<f64>, range: f64) -> Self {
        let (mut lo, mut hi) = (points[0], points[0]);
        for p in &points {
            lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let extent = (hi.x - lo.x).max(hi.y - lo.y);
        let cell = range
            .max(extent / MAX_CELLS_PER_SIDE)
            .max(f64::MIN_POSITIVE);
        let columns =
            (((hi.x - lo.x) / cell).floor() as usize + 1).min(MAX_CELLS_PER_SIDE as usize + 1);
        let rows =
            (((hi.y - lo.y) / cell).floor() as usize + 1).min(MAX_CELLS_PER_SIDE as usize + 1);
        let cell_of = |p: &Point2<f64>| {
            let c = (((p.x - lo.x) / cell).floor().max(0.0) as usize).min(columns - 1);
            let r = (((p.y - lo.y) / cell).floor().max(0.0) as usize).min(rows - 1);
            r * columns + c
        };
        let mut order: Vec<(usize, usize)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (cell_of(p), i))
            .collect();
        order.sort_unstable();
        let mut cell_start = vec![0u32; columns * rows + 1];
        for &(c, _) in &order {
            cell_start[c + 1] += 1;
        }
        for c in 0..columns * rows {
            cell_start[c + 1] += cell_start[c];
        }
        let m = points.len();
        Self {
            range,
            range2: range * range,
            xs: order.iter().map(|&(_, i)| points[i].x).collect(),
            ys: order.iter().map(|&(_, i)| points[i].y).collect(),
            last: vec![0.0; m],
            arc: order.iter().map(|&(_, i)| arc[i]).collect(),
            point_worst: vec![0.0; m],
            point_sum2: vec![0.0; m],
            stamp: vec![0; m],
            cell_start,
            origin: lo,
            upper: hi,
            cell,
            columns,
            rows,
            lap_stamp: 1,
            lap_watched: 0,
            ever_watched: 0,
            worst_gap: 0.0,
            sum_gap2: 0.0,
            start: 0.0,
        }
    }

    /// A monitor of the same boundary and sensor whose watch begins at
    /// `start` (seconds): every point counts as watched then, and its
    /// figures cover `start` to the time they are asked for.
    pub fn restarted(&self, start: f64) -> Self {
        let m = self.xs.len();
        Self {
            last: vec![start; m],
            point_worst: vec![0.0; m],
            point_sum2: vec![0.0; m],
            stamp: vec![0; m],
            lap_stamp: 1,
            lap_watched: 0,
            ever_watched: 0,
            worst_gap: 0.0,
            sum_gap2: 0.0,
            start,
            ..self.clone()
        }
    }

    /// Number of boundary points M.
    pub fn boundary_points(&self) -> u64 {
        self.xs.len() as u64
    }

    /// The sensor range, metres.
    pub fn sensor_range(&self) -> f64 {
        self.range
    }

    /// Records the robot at `position` at `time` (seconds, never decreasing).
    #[inline]
    pub fn observe(&mut self, time: f64, position: Point2<f64>) {
        let r = self.range;
        if position.x < self.origin.x - r
            || position.x > self.upper.x + r
            || position.y < self.origin.y - r
            || position.y > self.upper.y + r
        {
            return;
        }
        let column = |x: f64| {
            (((x - self.origin.x) / self.cell).floor().max(0.0) as usize).min(self.columns - 1)
        };
        let row = |y: f64| {
            (((y - self.origin.y) / self.cell).floor().max(0.0) as usize).min(self.rows - 1)
        };
        let (c0, c1) = (column(position.x - r), column(position.x + r));
        let (r0, r1) = (row(position.y - r), row(position.y + r));
        for row in r0..=r1 {
            let start = self.cell_start[row * self.columns + c0] as usize;
            let end = self.cell_start[row * self.columns + c1 + 1] as usize;
            for j in start..end {
                let dx = self.xs[j] - position.x;
                let dy = self.ys[j] - position.y;
                if dx * dx + dy * dy <= self.range2 {
                    let gap = time - self.last[j];
                    self.sum_gap2 += gap * gap;
                    if gap > self.worst_gap {
                        self.worst_gap = gap;
                    }
                    self.point_sum2[j] += gap * gap;
                    if gap > self.point_worst[j] {
                        self.point_worst[j] = gap;
                    }
                    self.last[j] = time;
                    if self.stamp[j] != self.lap_stamp {
                        if self.stamp[j] == 0 {
                            self.ever_watched += 1;
                        }
                        self.stamp[j] = self.lap_stamp;
                        self.lap_watched += 1;
                    }
                }
            }
        }
    }

    /// Fraction of the boundary watched so far in the current lap.
    pub fn lap_coverage(&self) -> f64 {
        self.lap_watched as f64 / self.xs.len() as f64
    }

    /// Ends the current lap: returns its coverage and starts the next.
    pub fn end_lap(&mut self) -> f64 {
        let coverage = self.lap_coverage();
        self.lap_stamp += 1;
        self.lap_watched = 0;
        coverage
    }

    /// The figures from the watch's start (0 unless
    /// [`SurveillanceMonitor::restarted`]) up to `time` (seconds, not
    /// before the last observation), in O(M).
    pub fn report(&self, time: f64) -> SurveillanceReport {
        let mut worst = self.worst_gap;
        let mut sum = self.sum_gap2;
        for &last in &self.last {
            let gap = time - last;
            sum += gap * gap;
            worst = worst.max(gap);
        }
        let m = self.xs.len() as f64;
        SurveillanceReport {
            sensor_range: self.range,
            boundary_points: self.xs.len() as u64,
            time,
            watched_fraction: self.ever_watched as f64 / m,
            worst_idleness: worst,
            mean_idleness: if time > self.start {
                sum / (2.0 * m * (time - self.start))
            } else {
                0.0
            },
        }
    }
}

impl SurveillanceMonitor {
    /// Each boundary point's idleness up to `time` (seconds, not before the
    /// last observation), in the contour's order from its start, in
    /// O(M log M).
    /// Its largest `worst` is [`SurveillanceReport::worst_idleness`] and the
    /// mean of its `mean`s is [`SurveillanceReport::mean_idleness`].
    pub fn profile(&self, time: f64) -> Vec<PointIdleness> {
        let mut profile: Vec<PointIdleness> = (0..self.xs.len())
            .map(|j| {
                let open = time - self.last[j];
                PointIdleness {
                    arc_position: self.arc[j],
                    point: Point2::new(self.xs[j], self.ys[j]),
                    worst: self.point_worst[j].max(open),
                    mean: if time > self.start {
                        (self.point_sum2[j] + open * open) / (2.0 * (time - self.start))
                    } else {
                        0.0
                    },
                }
            })
            .collect();
        profile.sort_by(|a, b| a.arc_position.total_cmp(&b.arc_position));
        profile
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::{Circle, Direction, Polygon};
    use approx::assert_relative_eq;
    use std::f64::consts::TAU;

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

    /// A robot circling on the contour itself at constant speed: coverage 1
    /// per lap, worst idleness P − w, mean idleness as computed below.
    #[test]
    fn circling_robot_matches_the_hand_computation() {
        let (radius, r, u) = (5.0, 0.8, 0.5);
        let boundary = circle(radius);
        let mut m = SurveillanceMonitor::new(
            &boundary,
            SurveillanceConfig {
                sensor_range: r,
                spacing: Some(0.01),
            },
        )
        .unwrap();
        let period = TAU * radius / u;
        let watch = 4.0 * radius * (r / (2.0 * radius)).asin() / u;
        let gap = period - watch;
        let laps = 4;
        let dt = 0.005;
        let steps = (laps as f64 * period / dt).round() as u64;
        let mut coverage = Vec::new();
        let mut lap = 0;
        for n in 0..=steps {
            let t = n as f64 * dt;
            let angle = u / radius * t;
            m.observe(t, Point2::new(radius * angle.cos(), radius * angle.sin()));
            if t >= (lap + 1) as f64 * period - 0.5 * dt {
                coverage.push(m.end_lap());
                lap += 1;
            }
        }
        assert_eq!(coverage.len(), laps);
        for c in coverage {
            assert_eq!(c, 1.0);
        }
        let report = m.report(steps as f64 * dt);
        assert_relative_eq!(report.worst_idleness, gap, max_relative = 2e-3);
        // Σ gaps² over N laps, averaged over the starting angle of a point:
        // a fraction w/P of points are watched at t = 0 and have N full gaps;
        // the others have N − 1 full gaps and a first and last gap that sum to
        // P − w, uniformly split (E[g0² + g_f²] = 2(P − w)²/3).
        let n = laps as f64;
        let expected = ((watch / period) * n * gap * gap
            + (1.0 - watch / period) * ((n - 1.0) * gap * gap + 2.0 * gap * gap / 3.0))
            / (2.0 * n * period);
        assert_relative_eq!(report.mean_idleness, expected, max_relative = 5e-3);
        assert_eq!(report.watched_fraction, 1.0);
        // Over many laps it tends to (P − w)² / 2P.
        assert!((expected - gap * gap / (2.0 * period)).abs() < 0.15 * expected);
    }

    /// A square of half-side a, the robot on its inscribed circle: a point
    /// (a, y) is within r of the circle when |y| ≤ √(2ar + r²).
    #[test]
    fn partial_coverage_of_a_square_from_its_inscribed_circle() {
        let a = 2.0;
        let square = Contour::Polygon(
            Polygon::new(
                [(-a, -a), (a, -a), (a, a), (-a, a)]
                    .map(|(x, y)| Point2::new(x, y))
                    .to_vec(),
            )
            .unwrap(),
        );
        for r in [0.25, 0.5, 0.75] {
            let mut m = SurveillanceMonitor::new(
                &square,
                SurveillanceConfig {
                    sensor_range: r,
                    spacing: Some(0.002),
                },
            )
            .unwrap();
            for k in 0..=20_000 {
                let angle = TAU * k as f64 / 20_000.0;
                m.observe(k as f64, Point2::new(a * angle.cos(), a * angle.sin()));
            }
            let expected = (2.0 * a * r + r * r).sqrt() / a;
            assert_relative_eq!(m.end_lap(), expected, epsilon = 2e-3);
            let report = m.report(20_000.0);
            assert_relative_eq!(report.watched_fraction, expected, epsilon = 2e-3);
            // The corners are never watched: idle all along.
            assert_eq!(report.worst_idleness, 20_000.0);
        }
    }

    #[test]
    fn far_away_robot_sees_nothing_and_idleness_grows() {
        let mut m = SurveillanceMonitor::new(
            &circle(1.0),
            SurveillanceConfig {
                sensor_range: 0.1,
                spacing: None,
            },
        )
        .unwrap();
        assert_eq!(m.boundary_points(), (TAU / 0.025).ceil() as u64);
        m.observe(0.0, Point2::new(100.0, 0.0));
        m.observe(3.0, Point2::new(0.0, 0.0));
        let r = m.report(3.0);
        assert_eq!((r.watched_fraction, r.worst_idleness), (0.0, 3.0));
        assert_relative_eq!(r.mean_idleness, 1.5);
        assert_eq!(m.report(0.0).mean_idleness, 0.0);
    }

    #[test]
    fn bad_settings_name_their_field() {
        let c = circle(1.0);
        let field = |config| match SurveillanceMonitor::new(&c, config) {
            Err(SimulationError::InvalidParameter { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            field(SurveillanceConfig {
                sensor_range: 0.0,
                spacing: None
            }),
            SimulationField::SensorRange
        );
        assert_eq!(
            field(SurveillanceConfig {
                sensor_range: f64::NAN,
                spacing: None
            }),
            SimulationField::SensorRange
        );
        assert_eq!(
            field(SurveillanceConfig {
                sensor_range: 1.0,
                spacing: Some(1.0)
            }),
            SimulationField::BoundarySpacing
        );
        assert_eq!(
            field(SurveillanceConfig {
                sensor_range: 1.0,
                spacing: Some(1e-9)
            }),
            SimulationField::BoundarySpacing
        );
        assert_eq!(
            field(SurveillanceConfig {
                sensor_range: 1.0,
                spacing: Some(-0.1)
            }),
            SimulationField::BoundarySpacing
        );
        // A tiny range on a big boundary is capped, not refused.
        let big = circle(1e5);
        let m = SurveillanceMonitor::new(
            &big,
            SurveillanceConfig {
                sensor_range: 1e-3,
                spacing: None,
            },
        )
        .unwrap();
        assert_eq!(m.boundary_points(), MAX_BOUNDARY_POINTS);
    }

    #[test]
    fn the_profile_is_the_report_point_by_point() {
        let contour = circle(2.0);
        let config = SurveillanceConfig {
            sensor_range: 0.6,
            spacing: Some(0.05),
        };
        let mut monitor = SurveillanceMonitor::new(&contour, config).unwrap();
        // A robot a third of the way round in ten steps, then waiting, and
        // a point of the boundary it never comes near.
        for k in 0..=10 {
            let angle = TAU / 3.0 * f64::from(k) / 10.0;
            monitor.observe(
                f64::from(k),
                Point2::new(2.0 * angle.cos(), 2.0 * angle.sin()),
            );
        }
        let time = 25.0;
        let report = monitor.report(time);
        let profile = monitor.profile(time);
        assert_eq!(profile.len() as u64, report.boundary_points);
        assert!(
            profile
                .windows(2)
                .all(|w| w[0].arc_position < w[1].arc_position),
            "in contour order"
        );
        let worst = profile.iter().map(|p| p.worst).fold(0.0, f64::max);
        assert_relative_eq!(worst, report.worst_idleness);
        let mean = profile.iter().map(|p| p.mean).sum::<f64>() / profile.len() as f64;
        assert_relative_eq!(mean, report.mean_idleness, max_relative = 1e-12);
        // The start is within 0.6 m of the robot at t = 0 and 1 (a chord of
        // 0.42 m), not from t = 2 (0.83 m): unseen for the last 24 s. The
        // far side is never seen.
        assert_relative_eq!(profile[0].worst, time - 1.0);
        let far = profile
            .iter()
            .min_by(|a, b| (a.point.x + 2.0).abs().total_cmp(&(b.point.x + 2.0).abs()))
            .unwrap();
        assert_relative_eq!(far.worst, time);
        assert_relative_eq!(far.mean, time / 2.0);
        // A point seen in the middle waited less than the whole run.
        let middle = profile
            .iter()
            .find(|p| (p.point.y.atan2(p.point.x) - TAU / 6.0).abs() < 0.02)
            .unwrap();
        assert!(middle.worst < time, "{middle:?}");
    }
}

//! Lap metrics (the paper's §5.3: lap length and lap time, Fig. 11).
//!
//! With p contour samples per lap, the robot has completed lap k (k = 0, 1,
//! …) at the moment its target index reaches `(k + 1)·p`, that is when it
//! comes within the switch radius of waypoint `(k + 1)·p − 1`. Lap 0 runs
//! from the start of the simulation (t = 0, the initial pose) to that moment;
//! lap k > 0 from the end of lap k − 1. A lap's length is the path length the
//! robot travelled in between, `∫|v| dt` (reversing counts), and its time the
//! time elapsed.

/// Most completed laps kept individually by a simulation; beyond it only
/// the [`LapSummary`] grows (about 64 bytes a lap, so at most 640 kB).
pub const MAX_LAP_RECORDS: usize = 10_000;

/// One lap of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LapMetrics {
    /// Lap number k, from 0.
    pub lap: u64,
    /// When the lap began, seconds.
    pub start_time: f64,
    /// When it ended (or the time so far, for a lap in progress), seconds.
    pub end_time: f64,
    /// `end_time − start_time`, seconds.
    pub time: f64,
    /// Path length travelled during the lap, metres.
    pub length: f64,
    /// `length / time`, m/s (0 for a lap of zero duration).
    pub mean_speed: f64,
    /// Largest distance from the robot to the contour curve during the lap,
    /// metres, over the positions at the ends of the RK4 steps.
    pub max_distance_from_contour: f64,
    /// Fraction of the boundary watched during the lap, in [0, 1], when the
    /// simulation watches the boundary (see
    /// [`super::surveillance::SurveillanceMonitor`]).
    pub coverage: Option<f64>,
}

/// Aggregate figures over every completed lap, kept in O(1) memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LapSummary {
    /// Completed laps.
    pub laps: u64,
    /// Sum of their lengths, metres.
    pub total_length: f64,
    /// Sum of their times, seconds.
    pub total_time: f64,
    /// Mean lap length, metres.
    pub mean_length: f64,
    /// Mean lap time, seconds.
    pub mean_time: f64,
    /// `total_length / total_time`, m/s.
    pub mean_speed: f64,
    /// Shortest lap, metres.
    pub min_length: f64,
    /// Longest lap, metres.
    pub max_length: f64,
    /// Largest distance from the contour in any completed lap, metres.
    pub max_distance_from_contour: f64,
    /// Mean of the laps' coverage, when the boundary is watched.
    pub mean_coverage: Option<f64>,
}

/// Accumulates the lap in progress and the completed ones.
#[derive(Debug, Clone)]
pub(crate) struct LapTracker {
    lap: u64,
    start_time: f64,
    length: f64,
    max_distance: f64,
    records: Vec<LapMetrics>,
    total_length: f64,
    total_time: f64,
    min_length: f64,
    max_length: f64,
    max_distance_all: f64,
    coverage_sum: f64,
    coverage_laps: u64,
}

impl LapTracker {
    pub(crate) fn new() -> Self {
        Self {
            lap: 0,
            start_time: 0.0,
            length: 0.0,
            max_distance: 0.0,
            records: Vec::new(),
            total_length: 0.0,
            total_time: 0.0,
            min_length: f64::INFINITY,
            max_length: 0.0,
            max_distance_all: 0.0,
            coverage_sum: 0.0,
            coverage_laps: 0,
        }
    }

    #[inline]
    pub(crate) fn add_length(&mut self, length: f64) {
        self.length += length;
    }

    #[inline]
    pub(crate) fn note_distance(&mut self, distance: f64) {
        if distance > self.max_distance {
            self.max_distance = distance;
        }
    }

    /// The largest distance from the contour noted in the current lap.
    #[inline]
    pub(crate) fn current_max_distance(&self) -> f64 {
        self.max_distance
    }

    /// The lap in progress, as if it ended at `now`.
    pub(crate) fn current(&self, now: f64, coverage: Option<f64>) -> LapMetrics {
        let time = now - self.start_time;
        LapMetrics {
            lap: self.lap,
            start_time: self.start_time,
            end_time: now,
            time,
            length: self.length,
            mean_speed: if time > 0.0 { self.length / time } else { 0.0 },
            max_distance_from_contour: self.max_distance,
            coverage,
        }
    }

    /// Closes the lap in progress at `now` and starts the next.
    pub(crate) fn complete(&mut self, now: f64, coverage: Option<f64>) -> LapMetrics {
        let lap = self.current(now, coverage);
        self.total_length += lap.length;
        self.total_time += lap.time;
        self.min_length = self.min_length.min(lap.length);
        self.max_length = self.max_length.max(lap.length);
        self.max_distance_all = self.max_distance_all.max(lap.max_distance_from_contour);
        if let Some(c) = coverage {
            self.coverage_sum += c;
            self.coverage_laps += 1;
        }
        if self.records.len() < MAX_LAP_RECORDS {
            self.records.push(lap);
        }
        self.lap += 1;
        self.start_time = now;
        self.length = 0.0;
        self.max_distance = 0.0;
        lap
    }

    pub(crate) fn records(&self) -> &[LapMetrics] {
        &self.records
    }

    pub(crate) fn completed(&self) -> u64 {
        self.lap
    }

    pub(crate) fn summary(&self) -> Option<LapSummary> {
        if self.lap == 0 {
            return None;
        }
        let laps = self.lap as f64;
        Some(LapSummary {
            laps: self.lap,
            total_length: self.total_length,
            total_time: self.total_time,
            mean_length: self.total_length / laps,
            mean_time: self.total_time / laps,
            mean_speed: if self.total_time > 0.0 {
                self.total_length / self.total_time
            } else {
                0.0
            },
            min_length: self.min_length,
            max_length: self.max_length,
            max_distance_from_contour: self.max_distance_all,
            mean_coverage: (self.coverage_laps > 0)
                .then(|| self.coverage_sum / self.coverage_laps as f64),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn laps_split_length_time_and_distance() {
        let mut t = LapTracker::new();
        assert!(t.summary().is_none());
        t.add_length(3.0);
        t.note_distance(0.2);
        t.add_length(1.0);
        let first = t.complete(2.0, Some(0.5));
        assert_eq!(first.lap, 0);
        assert_eq!(
            (first.length, first.time, first.mean_speed),
            (4.0, 2.0, 2.0)
        );
        assert_eq!(first.max_distance_from_contour, 0.2);
        t.add_length(6.0);
        t.note_distance(0.1);
        assert_eq!(t.current_max_distance(), 0.1);
        let second = t.complete(5.0, Some(1.0));
        assert_eq!(
            (second.start_time, second.time, second.length),
            (2.0, 3.0, 6.0)
        );
        let s = t.summary().unwrap();
        assert_eq!(s.laps, 2);
        assert_eq!((s.mean_length, s.mean_time), (5.0, 2.5));
        assert_relative_eq!(s.mean_speed, 2.0);
        assert_eq!((s.min_length, s.max_length), (4.0, 6.0));
        assert_eq!(s.max_distance_from_contour, 0.2);
        assert_eq!(s.mean_coverage, Some(0.75));
        assert_eq!(t.records().len(), 2);
        assert_eq!(t.completed(), 2);
    }

    #[test]
    fn records_are_capped_but_the_summary_is_not() {
        let mut t = LapTracker::new();
        for k in 0..MAX_LAP_RECORDS + 5 {
            t.add_length(1.0);
            t.complete(k as f64 + 1.0, None);
        }
        assert_eq!(t.records().len(), MAX_LAP_RECORDS);
        assert_eq!(t.summary().unwrap().laps, MAX_LAP_RECORDS as u64 + 5);
        assert_eq!(t.summary().unwrap().mean_coverage, None);
    }
}

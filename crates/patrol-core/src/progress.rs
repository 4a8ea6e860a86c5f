//! Progress of long computations, for callers that show it (the command
//! line's progress bar). The core's long computations take a [`Progress`]
//! in their `*_with_progress` forms: simulations and vicinity sweeps report
//! waypoints reached (steps for a `duration` end) every [`REPORT_EVERY`]
//! steps, Lyapunov spectra and fixed-frame exponents their iterations every
//! [`REPORT_EVERY`], bifurcation diagrams each column; each ends with a
//! report of its total. The plain forms report to [`NoProgress`]. Reporting
//! never changes a result: the only thing that flows back in is
//! [`Progress::should_stop`], asked after each report in a loop, which ends
//! the computation early with its error type's `Stopped` (a service stops
//! work whose caller has gone or whose deadline has passed).

use std::num::NonZeroUsize;

/// Steps of an inner loop between two reports: rare enough to cost nothing
/// measurable, frequent enough for a bar that moves several times a second.
pub const REPORT_EVERY: u64 = 1 << 14;

/// Where a computation says how far it has got.
pub trait Progress {
    /// A new stage of the work begins, named for a person (`"sweep"`,
    /// `"search, simulation 3"`); later reports count within it.
    fn stage(&mut self, name: &str) {
        let _ = name;
    }

    /// `done` of `total` units of the current stage are complete
    /// (`done ≤ total`; the units are the computation's own: steps,
    /// waypoints, columns).
    fn report(&mut self, done: u64, total: u64);

    /// Whether the computation should end now, asked after each report in
    /// its loops: `true` ends it with [`Stopped`] (inside its own error
    /// type). Never asked by the final report, so a computation that has
    /// finished returns its result.
    fn should_stop(&self) -> bool {
        false
    }

    /// How many threads the computation may spread its next part over (the
    /// caller's own included), asked between parts by computations that
    /// can (a fleet of independent robots: every
    /// [`BLOCK`](crate::robot::fleet::BLOCK) steps). The answer never
    /// changes a result, only how fast it comes; one by default.
    fn threads(&mut self) -> NonZeroUsize {
        NonZeroUsize::MIN
    }
}

/// A computation ended early because its [`Progress`] asked it to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the computation was stopped by its caller")]
pub struct Stopped;

/// Reports `done` of `total` to `progress`, then asks whether to go on.
///
/// # Errors
/// [`Stopped`] when [`Progress::should_stop`] answers `true`.
pub(crate) fn checkpoint(
    progress: &mut dyn Progress,
    done: u64,
    total: u64,
) -> Result<(), Stopped> {
    progress.report(done, total);
    if progress.should_stop() {
        Err(Stopped)
    } else {
        Ok(())
    }
}

/// Forwards reports to `inner` with `offset` added and `total` as the total,
/// for a computation made of several runs that reports over all of them;
/// [`Progress::should_stop`] is `inner`'s.
pub(crate) struct Offset<'a> {
    pub inner: &'a mut dyn Progress,
    pub offset: u64,
    pub total: u64,
}

impl Progress for Offset<'_> {
    fn report(&mut self, done: u64, _of_run: u64) {
        self.inner.report(self.offset + done, self.total);
    }

    fn should_stop(&self) -> bool {
        self.inner.should_stop()
    }

    fn threads(&mut self) -> NonZeroUsize {
        self.inner.threads()
    }
}

/// Reports nowhere.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn report(&mut self, _done: u64, _total: u64) {}
}

/// Any `FnMut(done, total)` is a [`Progress`] that ignores stages.
impl<F: FnMut(u64, u64)> Progress for F {
    fn report(&mut self, done: u64, total: u64) {
        self(done, total);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closures_receive_reports() {
        let mut seen = Vec::new();
        let mut record = |done, total| seen.push((done, total));
        let progress: &mut dyn Progress = &mut record;
        progress.stage("ignored");
        progress.report(1, 4);
        progress.report(4, 4);
        assert_eq!(seen, [(1, 4), (4, 4)]);
        NoProgress.report(1, 2);
        assert!(!NoProgress.should_stop());
    }

    struct StopAfter(u64);

    impl Progress for StopAfter {
        fn report(&mut self, done: u64, _total: u64) {
            self.0 = self.0.saturating_sub(done.min(1));
        }

        fn should_stop(&self) -> bool {
            self.0 == 0
        }
    }

    #[test]
    fn checkpoints_stop_when_asked() {
        let mut progress = StopAfter(2);
        assert_eq!(checkpoint(&mut progress, 1, 10), Ok(()));
        assert_eq!(checkpoint(&mut progress, 2, 10), Err(Stopped));
        let mut offset = Offset {
            inner: &mut progress,
            offset: 5,
            total: 20,
        };
        assert!(offset.should_stop());
        offset.report(1, 10);
    }
}

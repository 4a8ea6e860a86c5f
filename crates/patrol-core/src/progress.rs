//! Progress of long computations, for callers that show it (the command
//! line's progress bar). The core's long computations take a [`Progress`]
//! in their `*_with_progress` forms: simulations and vicinity sweeps report
//! waypoints reached (steps for a `duration` end) every [`REPORT_EVERY`]
//! steps, Lyapunov spectra and fixed-frame exponents their iterations every
//! [`REPORT_EVERY`], bifurcation diagrams each column; each ends with a
//! report of its total. The plain forms report to [`NoProgress`]. Reporting
//! never changes a result: it is a call out of the loop, nothing flows back
//! in.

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
    }
}

//! The progress bar of the offline commands: the core's long loops report
//! through [`Progress`] to a [`Reporter`]; a drawing thread redraws one line
//! on standard error ten times a second from what was last reported, and
//! erases it when the work ends.
//!
//! Shown only when standard output and standard error are both terminals
//! (piped output stays clean) and only after half a second (quick work shows
//! nothing). With a total known: the stage, a bar, the percentage, the
//! elapsed time and an estimate of the time the stage has left; before the
//! first report of a stage, a spinner. The line stays within 79 characters.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use patrol_core::Progress;

/// How long work runs before the bar appears.
const QUIET_FOR: Duration = Duration::from_millis(500);
/// Time between two redraws.
const REDRAW_EVERY: Duration = Duration::from_millis(100);
/// Characters of the bar itself.
const BAR_WIDTH: usize = 20;
/// Most characters of the line: it must not wrap on an 80-column terminal,
/// or each redraw would leave a row behind (`\r` and erase-line reach back
/// to the start of the last row only).
const MAX_LINE: usize = 79;
/// The stage shown when the work has named none.
const DEFAULT_STAGE: &str = "working";

/// What the work last reported.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
struct Snapshot {
    stage: String,
    done: u64,
    /// Zero until the stage's first report.
    total: u64,
    /// When the stage began; `None` for work that names no stage.
    stage_began: Option<Instant>,
}

/// The [`Progress`] the work reports to.
#[derive(Debug, Clone, Default)]
pub struct Reporter {
    last: Arc<Mutex<Snapshot>>,
}

impl Reporter {
    fn snapshot(&self) -> Snapshot {
        self.last
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

impl Progress for Reporter {
    fn stage(&mut self, name: &str) {
        let mut last = self.last.lock().unwrap_or_else(PoisonError::into_inner);
        name.clone_into(&mut last.stage);
        last.done = 0;
        last.total = 0;
        last.stage_began = Some(Instant::now());
    }

    fn report(&mut self, done: u64, total: u64) {
        let mut last = self.last.lock().unwrap_or_else(PoisonError::into_inner);
        last.done = done.min(total);
        last.total = total;
    }
}

/// One line of the display: the work as `snapshot` says, `elapsed` since
/// the work began and `in_stage` since its stage did (the time left is the
/// stage's, estimated from its own rate); `frame` turns the spinner.
fn line(snapshot: &Snapshot, elapsed: Duration, in_stage: Duration, frame: usize) -> String {
    let stage = if snapshot.stage.is_empty() {
        DEFAULT_STAGE
    } else {
        &snapshot.stage
    };
    let seconds = elapsed.as_secs_f64();
    if snapshot.total == 0 {
        let spinner = ['|', '/', '-', '\\'][frame % 4];
        return format!("{spinner} {stage}… {seconds:.1} s");
    }
    let fraction = snapshot.done as f64 / snapshot.total as f64;
    let filled = ((fraction * BAR_WIDTH as f64).floor() as usize).min(BAR_WIDTH);
    let bar = format!("{}{}", "#".repeat(filled), ".".repeat(BAR_WIDTH - filled));
    let percent = (fraction * 100.0).floor();
    let mut text = format!("{stage} [{bar}] {percent:>3}% {seconds:.1} s");
    // An estimate once the rate has had time to settle.
    if (0.02..1.0).contains(&fraction) {
        let left = in_stage.as_secs_f64() * (1.0 - fraction) / fraction;
        if left < 1.0 {
            text.push_str(", <1 s left");
        } else {
            text.push_str(&format!(", ~{} left", human_duration(left)));
        }
    }
    fit(text)
}

/// `text` cut to [`MAX_LINE`] characters, ending in `…` when cut.
fn fit(text: String) -> String {
    if text.chars().count() <= MAX_LINE {
        return text;
    }
    let mut cut: String = text.chars().take(MAX_LINE - 1).collect();
    cut.push('…');
    cut
}

/// `left` seconds rounded for a person: `8 s`, `3 min 20 s`, `2 h 5 min`.
fn human_duration(left: f64) -> String {
    let s = left.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, (s % 3600) / 60),
    }
}

/// Redraws `line` over the previous one.
fn draw(out: &mut impl Write, line: &str) {
    // A failed write to the terminal is not worth stopping the work for.
    let _ = write!(out, "\r\x1b[2K{line}");
    let _ = out.flush();
}

/// Erases the line.
fn erase(out: &mut impl Write) {
    let _ = write!(out, "\r\x1b[2K");
    let _ = out.flush();
}

/// The bar on standard error while it lives; dropping it erases the line.
#[derive(Debug)]
pub struct ProgressBar {
    reporter: Reporter,
    finished: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ProgressBar {
    /// A bar when standard output and standard error are terminals.
    pub fn start_if_interactive() -> Option<Self> {
        use std::io::IsTerminal as _;
        if !std::io::stdout().is_terminal() || !std::io::stderr().is_terminal() {
            return None;
        }
        let reporter = Reporter::default();
        let finished = Arc::new(AtomicBool::new(false));
        let thread = {
            let reporter = reporter.clone();
            let finished = Arc::clone(&finished);
            // Without a thread for it, the work runs without a bar.
            std::thread::Builder::new()
                .name("progress".into())
                .spawn(move || {
                    let start = Instant::now();
                    let mut shown = false;
                    let mut frame = 0;
                    while !finished.load(Ordering::Relaxed) {
                        std::thread::park_timeout(REDRAW_EVERY);
                        let elapsed = start.elapsed();
                        if elapsed < QUIET_FOR || finished.load(Ordering::Relaxed) {
                            continue;
                        }
                        shown = true;
                        frame += 1;
                        let last = reporter.snapshot();
                        let in_stage = last.stage_began.map_or(elapsed, |t| t.elapsed());
                        draw(
                            &mut std::io::stderr(),
                            &line(&last, elapsed, in_stage, frame),
                        );
                    }
                    if shown {
                        erase(&mut std::io::stderr());
                    }
                })
        }
        .ok()?;
        Some(Self {
            reporter,
            finished,
            thread: Some(thread),
        })
    }

    /// What the work reports to.
    pub fn reporter(&self) -> Reporter {
        self.reporter.clone()
    }
}

impl Drop for ProgressBar {
    fn drop(&mut self) {
        self.finished.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            thread.thread().unpark();
            let _ = thread.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snapshot(stage: &str, done: u64, total: u64) -> Snapshot {
        Snapshot {
            stage: stage.into(),
            done,
            total,
            stage_began: None,
        }
    }

    /// What the reporter holds, without the stage's start.
    fn reported(reporter: &Reporter) -> Snapshot {
        Snapshot {
            stage_began: None,
            ..reporter.snapshot()
        }
    }

    #[test]
    fn a_stage_without_a_total_spins() {
        let t = Duration::from_millis(1500);
        let text = line(&Snapshot::default(), t, t, 1);
        assert_eq!(text, "/ working… 1.5 s");
        let t = Duration::from_secs(2);
        let text = line(&snapshot("vicinity sweep", 0, 0), t, t, 2);
        assert_eq!(text, "- vicinity sweep… 2.0 s");
    }

    #[test]
    fn a_total_draws_a_bar_with_the_time_left() {
        // A quarter of a stage that began 10 s into the work, 4 s ago.
        let text = line(
            &snapshot("fixed-frame exponent", 25, 100),
            Duration::from_secs(14),
            Duration::from_secs(4),
            0,
        );
        assert_eq!(
            text,
            "fixed-frame exponent [#####...............]  25% 14.0 s, ~12 s left"
        );
        let t = Duration::from_secs(3);
        let text = line(&snapshot("sweep", 7, 7), t, t, 0);
        assert_eq!(text, "sweep [####################] 100% 3.0 s");
        let text = line(&snapshot("sweep", 95, 100), t, t, 0);
        assert!(text.ends_with(" 95% 3.0 s, <1 s left"), "{text}");
        // Too early for an estimate.
        let t = Duration::from_secs(1);
        let text = line(&snapshot("sweep", 1, 100), t, t, 0);
        assert!(text.ends_with("  1% 1.0 s"), "{text}");
    }

    #[test]
    fn the_line_fits_an_80_column_terminal() {
        // The longest stage the core names, hours in, minutes left.
        let text = line(
            &snapshot("search, simulation 40", 1, 50),
            Duration::from_secs(9999),
            Duration::from_secs(4000),
            0,
        );
        assert!(text.chars().count() <= MAX_LINE, "{text}");
        assert!(text.ends_with("~54 h 26 min left"), "{text}");
        // A stage named at length is cut, visibly.
        let long = "x".repeat(200);
        let text = line(&snapshot(&long, 1, 2), Duration::ZERO, Duration::ZERO, 0);
        assert_eq!(text.chars().count(), MAX_LINE);
        assert!(text.ends_with('…'));
    }

    #[test]
    fn the_time_left_reads_as_a_person_would_say_it() {
        assert_eq!(human_duration(8.4), "8 s");
        assert_eq!(human_duration(200.0), "3 min 20 s");
        assert_eq!(human_duration(7500.0), "2 h 5 min");
    }

    #[test]
    fn reports_reach_the_drawn_line_and_stages_restart_it() {
        let mut reporter = Reporter::default();
        let progress: &mut dyn Progress = &mut reporter;
        progress.stage("search, simulation 1");
        progress.report(40, 80);
        assert_eq!(
            reported(&reporter),
            snapshot("search, simulation 1", 40, 80)
        );
        assert!(reporter.snapshot().stage_began.is_some());
        reporter.stage("search, simulation 2");
        assert_eq!(reported(&reporter), snapshot("search, simulation 2", 0, 0));
        // A report past its total is drawn full, not beyond.
        reporter.report(90, 80);
        assert_eq!(reporter.snapshot().done, 80);

        let mut out = Vec::new();
        let t = Duration::from_secs(1);
        draw(&mut out, &line(&reporter.snapshot(), t, t, 0));
        erase(&mut out);
        let text = String::from_utf8(out).unwrap();
        assert!(
            text.starts_with("\r\x1b[2Ksearch, simulation 2 [###"),
            "{text:?}"
        );
        assert!(text.ends_with("\r\x1b[2K"));
    }

    #[test]
    fn the_offline_analyses_report_to_it() {
        let mut reporter = Reporter::default();
        let body = br#"{"iterations": 50000, "transient": 100}"#;
        super::super::lyapunov(
            body,
            &crate::domain::Limits::default(),
            crate::render::Format::Json,
            &mut reporter,
        )
        .unwrap();
        assert_eq!(
            reported(&reporter),
            snapshot("Lyapunov spectrum", 50_100, 50_100)
        );
    }
}

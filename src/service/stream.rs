//! The one streaming engine under every stream of the service: NDJSON
//! waypoints and robot states on HTTP, waypoint batches and simulation
//! batches on gRPC.
//!
//! A [`BatchSource`] fills batches (waypoints from a planner, states from a
//! simulation) and says when it has ended; a [`Sink`] turns each batch into
//! the transport's bytes or messages and sends them through an [`Outlet`].
//! One [`turn`] of the engine makes one batch: before it, the service's
//! closing flag is checked (the stream then ends with the sink's resume
//! point), and the stream stops as soon as a send fails: the client went
//! away, or took nothing for `write_timeout_ms` (a client that stops
//! reading would otherwise hold its stream slot for as long as it keeps the
//! connection open).
//!
//! The turns run in one of two places. [`drive`] loops over them on a
//! blocking thread, sending into an [`Outbox`] (a bounded channel the
//! transport drains): for heavy batches, produced while the transport
//! encodes the previous ones. [`Inline`] takes one turn each time the
//! transport asks for a message, on the transport's own task, with a
//! [`ReadWatch`] in place of the channel's write timeout: for light batches,
//! where handing each one to another thread would cost more than making it.
//! The transports differ only in their sinks.

use std::collections::VecDeque;
use std::future::Future;
use std::pin::{Pin, pin};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll, Wake, Waker};
use std::time::{Duration, Instant};

use patrol_core::Planner;
use tokio::sync::mpsc;
use tokio::sync::mpsc::error::TrySendError;
use tracing::Instrument as _;

use crate::domain::MAX_INDEX;
use crate::domain::plan::{Length, PlanSpec};
use crate::domain::simulation::SimulationSpec;
use crate::error::ServiceError;
use crate::metrics::{Metrics, Stalled};
use patrol_core::Waypoint;
use patrol_core::robot::{RobotSample, Simulation};

/// How a source ended, with its last batch.
#[derive(Debug)]
pub enum Ending {
    /// Everything asked for was produced.
    Finished,
    /// The source cannot go on; the error says why, naming the member at
    /// fault.
    Failed(ServiceError),
}

/// Why a stream ended.
#[derive(Debug, PartialEq, Eq)]
pub enum EndReason {
    /// The source finished.
    Finished,
    /// The source failed, after telling the client.
    Failed,
    /// A send failed: the client went away.
    ClientGone,
    /// The client took nothing for `write_timeout_ms`.
    Stalled,
    /// The service is closing; the client was told where to resume.
    Closing,
}

/// A send that failed: the client is gone, or as good as gone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gone {
    /// The receiver was dropped: the client went away.
    Left,
    /// The client took nothing for the write timeout.
    Stalled,
}

/// The sending end of a stream: a bounded channel to the transport, and
/// how long the client may take to make room in it. The channel's only
/// sender.
#[derive(Debug)]
pub struct Outbox<T> {
    tx: mpsc::Sender<T>,
    write_timeout: Duration,
    metrics: Arc<Metrics>,
}

impl<T> Outbox<T> {
    /// Sends into `tx`, giving the client `write_timeout` to take each
    /// item once the channel is full; stalls are counted in `metrics`.
    pub fn new(tx: mpsc::Sender<T>, write_timeout: Duration, metrics: Arc<Metrics>) -> Self {
        Self {
            tx,
            write_timeout,
            metrics,
        }
    }

    /// Sends `item`, waiting while the channel is full until the client
    /// takes earlier items, for at most the write timeout. Blocks the
    /// thread: for producers on the blocking pool.
    ///
    /// A full channel is waited on until the client has taken half of it,
    /// not one item: a producer faster than its client then sleeps and is
    /// woken once per half channel instead of once per item, while the
    /// client still has the other half to read. A client that took less
    /// than that within the write timeout, but something, is not stalled:
    /// the item goes into the room it made.
    ///
    /// # Errors
    /// [`Gone::Left`] when the receiver is gone; [`Gone::Stalled`] (logged
    /// and counted) when the client took nothing for the write timeout.
    pub fn send(&self, item: T) -> Result<(), Gone> {
        let item = match self.tx.try_send(item) {
            Ok(()) => return Ok(()),
            Err(TrySendError::Closed(_)) => return Err(Gone::Left),
            Err(TrySendError::Full(item)) => item,
        };
        let half = (self.tx.max_capacity() / 2).max(1);
        // The room is reserved only to wait for it: released at once, it
        // stays free for this, the channel's only producer.
        match block_on_within(self.tx.reserve_many(half), self.write_timeout) {
            Some(Ok(room)) => drop(room),
            Some(Err(_)) => return Err(Gone::Left),
            // Less than half taken: the try below tells whether any was.
            None => {}
        }
        match self.tx.try_send(item) {
            Ok(()) => Ok(()),
            Err(TrySendError::Closed(_)) => Err(Gone::Left),
            Err(TrySendError::Full(_)) => {
                self.metrics.add_write_timeout(Stalled::Stream);
                tracing::info!(
                    write_timeout_ms = self.write_timeout.as_millis() as u64,
                    "stream ended: the client took nothing for write_timeout_ms"
                );
                Err(Gone::Stalled)
            }
        }
    }
}

/// Where a sink's messages go.
pub trait Outlet<T> {
    /// Sends `item` on its way to the client.
    ///
    /// # Errors
    /// [`Gone`] when the client has gone away or stopped reading.
    fn send(&mut self, item: T) -> Result<(), Gone>;
}

/// A producer on the blocking pool sends into the transport's channel.
impl<T> Outlet<T> for &Outbox<T> {
    fn send(&mut self, item: T) -> Result<(), Gone> {
        Outbox::send(self, item)
    }
}

/// A stream produced on the transport's task queues its messages for the
/// transport to take ([`Inline`]).
impl<T> Outlet<T> for VecDeque<T> {
    fn send(&mut self, item: T) -> Result<(), Gone> {
        self.push_back(item);
        Ok(())
    }
}

/// Polls `future` on this thread until it is ready, or `None` once
/// `timeout` has passed; the thread sleeps between wake-ups.
fn block_on_within<F: Future>(future: F, timeout: Duration) -> Option<F::Output> {
    struct Unpark(std::thread::Thread);
    impl Wake for Unpark {
        fn wake(self: Arc<Self>) {
            self.0.unpark();
        }
    }
    let deadline = Instant::now() + timeout;
    let waker = Waker::from(Arc::new(Unpark(std::thread::current())));
    let mut cx = Context::from_waker(&waker);
    let mut future = pin!(future);
    loop {
        if let Poll::Ready(output) = future.as_mut().poll(&mut cx) {
            return Some(output);
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return None;
        }
        // Woken early by the future or spuriously: poll again.
        std::thread::park_timeout(left);
    }
}

/// Where a stream's items come from.
pub trait BatchSource {
    /// One item of a batch.
    type Item;

    /// Appends up to `max` items to `batch` (empty on entry); `Some` when
    /// the source has ended with them.
    fn fill(&mut self, batch: &mut Vec<Self::Item>, max: usize) -> Option<Ending>;
}

/// Where a stream's batches go.
pub trait Sink<S: BatchSource> {
    /// Sends one batch; `ending` is set on the last one (which may hold no
    /// item), so that the transport can close the stream with it.
    ///
    /// # Errors
    /// [`Gone`] when the client has gone away or stopped reading.
    fn batch(&mut self, source: &S, items: &[S::Item], ending: Option<&Ending>)
    -> Result<(), Gone>;

    /// The service is closing: tells the client, if it can, where to
    /// resume.
    fn closing(&mut self, source: &S);
}

/// One turn of the engine: checks the closing flag, then fills one batch
/// of up to `batch_size` items (into `items`, cleared first) from `source`
/// and hands it to `sink`. `Some` when the stream has ended, and why.
pub fn turn<S: BatchSource, K: Sink<S>>(
    source: &mut S,
    sink: &mut K,
    items: &mut Vec<S::Item>,
    batch_size: usize,
    closing: &AtomicBool,
) -> Option<EndReason> {
    if closing.load(Ordering::Relaxed) {
        sink.closing(source);
        return Some(EndReason::Closing);
    }
    items.clear();
    let ending = source.fill(items, batch_size);
    if items.is_empty() && ending.is_none() {
        // A source with nothing to give has ended.
        return Some(EndReason::Finished);
    }
    match sink.batch(source, items, ending.as_ref()) {
        Ok(()) => {}
        Err(Gone::Left) => return Some(EndReason::ClientGone),
        Err(Gone::Stalled) => return Some(EndReason::Stalled),
    }
    match ending {
        None => None,
        Some(Ending::Finished) => Some(EndReason::Finished),
        Some(Ending::Failed(_)) => Some(EndReason::Failed),
    }
}

/// Runs a stream to its end on this thread: [`turn`] after turn, until the
/// source ends, a send fails (the client left or stalled), or `closing` is
/// set.
pub fn drive<S: BatchSource, K: Sink<S>>(
    source: &mut S,
    sink: &mut K,
    batch_size: usize,
    closing: &AtomicBool,
) -> EndReason {
    let mut items = Vec::with_capacity(batch_size);
    loop {
        if let Some(end) = turn(source, sink, &mut items, batch_size, closing) {
            return end;
        }
    }
}

/// A sink whose messages wait in a queue for the transport to take them
/// (its [`Outlet`] is a [`VecDeque`]).
pub trait Queued {
    /// What the transport takes.
    type Message;

    /// The oldest message not yet taken.
    fn take(&mut self) -> Option<Self::Message>;

    /// The stream was given up (its client took nothing for the write
    /// timeout): queues what the client should read if it ever reads again.
    fn abandoned(&mut self) {}
}

/// A stream produced on the transport's task, one [`turn`] each time the
/// transport asks for a message and none is queued. Nothing waits in a
/// channel and no thread is woken: for batches cheap enough to make
/// between two of the transport's own messages.
///
/// The transport asks only while its client makes room for more, so a
/// client that stops reading stops the stream without a send failing; the
/// [`ReadWatch`] the stream holds frees its slot then. A client that reads
/// as fast as the stream is made would keep the transport's task asking:
/// each batch spends a unit of the task's Tokio budget, so that the task
/// yields to the others on its worker once its budget is spent.
pub struct Inline<S: BatchSource, K> {
    source: S,
    sink: K,
    items: Vec<S::Item>,
    batch_size: usize,
    closing: Arc<AtomicBool>,
    watch: ReadWatch,
    ended: bool,
}

impl<S: BatchSource, K> Inline<S, K> {
    /// Batches of up to `batch_size` items from `source` into `sink`,
    /// watched by `watch`, until the source ends or `closing` is set.
    pub fn new(
        source: S,
        sink: K,
        batch_size: usize,
        closing: Arc<AtomicBool>,
        watch: ReadWatch,
    ) -> Self {
        Self {
            source,
            sink,
            items: Vec::with_capacity(batch_size),
            batch_size,
            closing,
            watch,
            ended: false,
        }
    }
}

impl<S, K> tokio_stream::Stream for Inline<S, K>
where
    S: BatchSource + Unpin,
    S::Item: Unpin,
    K: Sink<S> + Queued + Unpin,
{
    type Item = K::Message;

    fn poll_next(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<K::Message>> {
        let this = self.get_mut();
        this.watch.read();
        loop {
            if let Some(message) = this.sink.take() {
                return Poll::Ready(Some(message));
            }
            if this.ended {
                this.watch.release();
                return Poll::Ready(None);
            }
            if this.watch.given_up() {
                // The client reads again after all: it learns why the
                // stream ended.
                this.ended = true;
                this.sink.abandoned();
                continue;
            }
            let budget = std::task::ready!(tokio::task::coop::poll_proceed(cx));
            let end = turn(
                &mut this.source,
                &mut this.sink,
                &mut this.items,
                this.batch_size,
                &this.closing,
            );
            budget.made_progress();
            this.ended = end.is_some();
        }
    }
}

/// The write timeout of a stream produced on the transport's task: the
/// stream counts each time the transport asks it for a message, and a
/// watchdog task frees what the stream holds (its slot, its gauge) once the
/// count has not moved for the write timeout, as a producer's send would
/// have failed. The stream then ends at the transport's next request, if
/// the client ever reads again. Dropping the watch stops the watchdog.
#[derive(Debug)]
pub struct ReadWatch {
    shared: Arc<WatchShared>,
    _stop: tokio::sync::oneshot::Sender<()>,
}

#[derive(Debug)]
struct WatchShared {
    reads: AtomicU64,
    given_up: AtomicBool,
    held: Mutex<Option<Box<dyn std::any::Any + Send>>>,
}

/// Checks of a [`ReadWatch`] per write timeout.
const WATCH_CHECKS: u32 = 4;

impl ReadWatch {
    /// Watches a stream holding `held` (dropped when the stream ends or is
    /// given up), with the client's `write_timeout`; a give-up is logged
    /// and counted in `metrics`. Spawns the watchdog on the current Tokio
    /// runtime.
    pub fn start(
        held: impl std::any::Any + Send,
        write_timeout: Duration,
        metrics: Arc<Metrics>,
    ) -> Self {
        let shared = Arc::new(WatchShared {
            reads: AtomicU64::new(0),
            given_up: AtomicBool::new(false),
            held: Mutex::new(Some(Box::new(held))),
        });
        let (stop, mut stopped) = tokio::sync::oneshot::channel::<()>();
        let watched = Arc::clone(&shared);
        // In the stream's span, so that a give-up is logged with its request.
        let span = tracing::Span::current();
        tokio::spawn(
            async move {
                let period = write_timeout / WATCH_CHECKS;
                let mut ticks =
                    tokio::time::interval_at(tokio::time::Instant::now() + period, period);
                ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
                let (mut seen, mut still) = (watched.reads.load(Ordering::Relaxed), 0);
                loop {
                    tokio::select! {
                        _ = &mut stopped => return,
                        _ = ticks.tick() => {}
                    }
                    let reads = watched.reads.load(Ordering::Relaxed);
                    if reads != seen {
                        (seen, still) = (reads, 0);
                        continue;
                    }
                    still += 1;
                    if still == WATCH_CHECKS {
                        watched.given_up.store(true, Ordering::Relaxed);
                        watched.take_held();
                        metrics.add_write_timeout(Stalled::Stream);
                        tracing::info!(
                            write_timeout_ms = write_timeout.as_millis() as u64,
                            "stream ended: the client took nothing for write_timeout_ms"
                        );
                        return;
                    }
                }
            }
            .instrument(span),
        );
        Self {
            shared,
            _stop: stop,
        }
    }

    /// The transport asked for a message: the client is reading.
    fn read(&self) {
        self.shared.reads.fetch_add(1, Ordering::Relaxed);
    }

    /// Whether the watchdog gave the stream up.
    fn given_up(&self) -> bool {
        self.shared.given_up.load(Ordering::Relaxed)
    }

    /// The stream has ended: what it held goes now.
    fn release(&self) {
        self.shared.take_held();
    }
}

impl Drop for ReadWatch {
    fn drop(&mut self) {
        self.shared.take_held();
    }
}

impl WatchShared {
    fn take_held(&self) {
        let held = self
            .held
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take();
        drop(held);
    }
}

/// Waypoints of a plan from its start, `count` of them or endless.
#[derive(Debug)]
pub struct PlanSource {
    planner: Planner,
    remaining: Option<u64>,
}

impl PlanSource {
    /// The waypoints `spec` asks for.
    pub fn new(spec: &PlanSpec) -> Self {
        Self {
            planner: spec.plan.waypoints_from(spec.start),
            remaining: match spec.length {
                Length::Count(n) => Some(n),
                Length::Endless => None,
            },
        }
    }

    /// The planner, positioned after the last waypoint produced.
    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// The waypoint after those produced so far, without moving on: the
    /// one the last waypoint's heading faces (the plan's `following`), also
    /// past the end of a finite plan. `None` where the plan can go no
    /// further.
    pub fn following(&self) -> Option<Waypoint> {
        self.planner.following()
    }

    /// The waypoints still to produce (`None`: endless).
    pub fn remaining(&self) -> Option<u64> {
        self.remaining
    }
}

impl BatchSource for PlanSource {
    type Item = Waypoint;

    fn fill(&mut self, batch: &mut Vec<Waypoint>, max: usize) -> Option<Ending> {
        let wanted = self
            .remaining
            .map_or(max, |left| left.min(max as u64) as usize);
        // Waypoints up to MAX_INDEX (included) may still be numbered.
        let numbered = (MAX_INDEX + 1).saturating_sub(self.planner.state().next_index);
        let n = wanted.min(usize::try_from(numbered).unwrap_or(usize::MAX));
        let produced = match self.planner.extend_into(n, batch) {
            Ok(produced) => produced,
            Err(e) => {
                return Some(Ending::Failed(ServiceError::invalid(
                    "/chaos",
                    e.to_string(),
                )));
            }
        };
        if produced < n {
            return Some(Ending::Finished);
        }
        if n < wanted {
            return Some(Ending::Failed(ServiceError::invalid(
                "/start_index",
                format!(
                    "the stream reached waypoint index {MAX_INDEX}, the largest a plan numbers exactly; start a new plan"
                ),
            )));
        }
        if let Some(left) = self.remaining.as_mut() {
            *left -= batch.len() as u64;
            if *left == 0 {
                return Some(Ending::Finished);
            }
        }
        None
    }
}

/// The sampled states of a robot simulation, to its end condition.
#[derive(Debug)]
pub struct SimulationSource<'a> {
    spec: &'a SimulationSpec,
    simulation: Simulation,
}

impl<'a> SimulationSource<'a> {
    /// The run `spec` describes.
    pub fn new(spec: &'a SimulationSpec) -> Self {
        Self {
            spec,
            simulation: spec.simulation.clone(),
        }
    }

    /// The simulation, after the last state produced.
    pub fn simulation(&self) -> &Simulation {
        &self.simulation
    }
}

impl BatchSource for SimulationSource<'_> {
    type Item = RobotSample;

    fn fill(&mut self, batch: &mut Vec<RobotSample>, max: usize) -> Option<Ending> {
        while batch.len() < max {
            match self.simulation.next() {
                Some(Ok(sample)) => batch.push(sample),
                Some(Err(e)) => return Some(Ending::Failed(self.spec.run_error(&e))),
                None => return Some(Ending::Finished),
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Limits;
    use crate::domain::plan::Finiteness;
    use crate::wire::plan::PlanRequest;

    fn spec(json: &str) -> PlanSpec {
        let req: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&req, &Limits::default(), Finiteness::MayBeEndless).unwrap()
    }

    /// Records what the engine sends; `refusal` after `accept` batches.
    #[derive(Default)]
    struct Recorder {
        batches: Vec<(usize, bool)>,
        accept: Option<usize>,
        refusal: Option<Gone>,
        closed: bool,
    }

    impl<S: BatchSource> Sink<S> for Recorder {
        fn batch(&mut self, _: &S, items: &[S::Item], ending: Option<&Ending>) -> Result<(), Gone> {
            if self.accept == Some(self.batches.len()) {
                return Err(self.refusal.unwrap_or(Gone::Left));
            }
            self.batches.push((items.len(), ending.is_some()));
            Ok(())
        }

        fn closing(&mut self, _: &S) {
            self.closed = true;
        }
    }

    #[test]
    fn a_finite_plan_ends_with_its_last_batch() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":130}"#);
        let mut source = PlanSource::new(&spec);
        let mut sink = Recorder::default();
        let end = drive(&mut source, &mut sink, 64, &AtomicBool::new(false));
        assert_eq!(end, EndReason::Finished);
        assert_eq!(sink.batches, [(64, false), (64, false), (2, true)]);
        assert_eq!(source.planner().state().next_index, 130);
        assert_eq!(source.remaining(), Some(0));
    }

    #[test]
    fn a_count_of_whole_batches_ends_on_its_last_one() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":128}"#);
        let mut sink = Recorder::default();
        drive(
            &mut PlanSource::new(&spec),
            &mut sink,
            64,
            &AtomicBool::new(false),
        );
        assert_eq!(sink.batches, [(64, false), (64, true)]);
    }

    #[test]
    fn streams_stop_when_the_client_goes_or_the_service_closes() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40}"#);
        let mut sink = Recorder {
            accept: Some(3),
            ..Recorder::default()
        };
        let end = drive(
            &mut PlanSource::new(&spec),
            &mut sink,
            16,
            &AtomicBool::new(false),
        );
        assert_eq!(end, EndReason::ClientGone);
        assert_eq!(sink.batches.len(), 3);

        let mut sink = Recorder {
            accept: Some(2),
            refusal: Some(Gone::Stalled),
            ..Recorder::default()
        };
        let end = drive(
            &mut PlanSource::new(&spec),
            &mut sink,
            16,
            &AtomicBool::new(false),
        );
        assert_eq!(end, EndReason::Stalled);
        assert_eq!(sink.batches.len(), 2);

        let mut sink = Recorder::default();
        let end = drive(
            &mut PlanSource::new(&spec),
            &mut sink,
            16,
            &AtomicBool::new(true),
        );
        assert_eq!(end, EndReason::Closing);
        assert!(sink.closed && sink.batches.is_empty());
    }

    fn outbox(
        capacity: usize,
        timeout: Duration,
    ) -> (Outbox<u32>, mpsc::Receiver<u32>, Arc<Metrics>) {
        let (tx, rx) = mpsc::channel(capacity);
        let metrics = Arc::new(Metrics::default());
        (Outbox::new(tx, timeout, Arc::clone(&metrics)), rx, metrics)
    }

    #[test]
    fn a_client_that_takes_nothing_stalls_the_outbox() {
        let (out, rx, metrics) = outbox(2, Duration::from_millis(20));
        assert_eq!(out.send(1), Ok(()));
        assert_eq!(out.send(2), Ok(()));
        assert_eq!(out.send(3), Err(Gone::Stalled));
        assert_eq!(metrics.write_timeouts(Stalled::Stream), 1);
        drop(rx);
        assert_eq!(out.send(4), Err(Gone::Left));
        assert_eq!(metrics.write_timeouts(Stalled::Stream), 1);
    }

    #[test]
    fn a_client_that_reads_keeps_the_outbox_going() {
        // A write timeout no test run reaches: each send waits for the
        // reader, which takes every item.
        let (out, mut rx, metrics) = outbox(1, Duration::from_secs(60));
        let reader = std::thread::spawn(move || {
            let mut got = Vec::new();
            while let Some(n) = rx.blocking_recv() {
                got.push(n);
                std::thread::sleep(Duration::from_millis(1));
            }
            got
        });
        for n in 0..50 {
            assert_eq!(out.send(n), Ok(()));
        }
        drop(out);
        assert_eq!(reader.join().unwrap(), (0..50).collect::<Vec<_>>());
        assert_eq!(metrics.write_timeouts(Stalled::Stream), 0);
    }

    #[test]
    fn a_full_outbox_waits_for_its_client_to_take_half_of_it() {
        let (out, mut rx, metrics) = outbox(4, Duration::from_secs(60));
        for n in 0..4 {
            out.send(n).unwrap();
        }
        // How many items the reader has started to take.
        let taking = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let reader = {
            let taking = Arc::clone(&taking);
            std::thread::spawn(move || {
                let mut got = Vec::new();
                loop {
                    taking.fetch_add(1, Ordering::SeqCst);
                    let Some(n) = rx.blocking_recv() else {
                        return got;
                    };
                    got.push(n);
                    std::thread::sleep(Duration::from_millis(20));
                }
            })
        };
        assert_eq!(out.send(4), Ok(()));
        // Woken once two items (half the channel) were taken, not one.
        assert!(taking.load(Ordering::SeqCst) >= 2);
        drop(out);
        assert_eq!(reader.join().unwrap(), (0..5).collect::<Vec<_>>());
        assert_eq!(metrics.write_timeouts(Stalled::Stream), 0);
    }

    #[test]
    fn a_client_that_took_less_than_half_is_not_stalled() {
        let (out, mut rx, metrics) = outbox(4, Duration::from_millis(300));
        for n in 0..4 {
            out.send(n).unwrap();
        }
        // The reader takes one item, then nothing until told.
        let (go_on, wait) = std::sync::mpsc::channel::<()>();
        let reader = std::thread::spawn(move || {
            // Most likely while the producer already waits.
            std::thread::sleep(Duration::from_millis(50));
            let mut got = vec![rx.blocking_recv().unwrap()];
            wait.recv().unwrap();
            while let Some(n) = rx.blocking_recv() {
                got.push(n);
            }
            got
        });
        // Room for one item came within the write timeout, not for two.
        assert_eq!(out.send(4), Ok(()));
        assert_eq!(metrics.write_timeouts(Stalled::Stream), 0);
        // Nothing more taken: the next send stalls.
        assert_eq!(out.send(5), Err(Gone::Stalled));
        go_on.send(()).unwrap();
        drop(out);
        assert_eq!(reader.join().unwrap(), (0..5).collect::<Vec<_>>());
    }

    #[test]
    fn a_receiver_dropped_during_the_wait_ends_it_at_once() {
        let (out, mut rx, _) = outbox(1, Duration::from_secs(60));
        out.send(0).unwrap();
        let dropper = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            rx.close();
        });
        assert_eq!(out.send(1), Err(Gone::Left));
        dropper.join().unwrap();
    }

    #[test]
    fn the_batches_are_the_plan() {
        let spec = spec(r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":100}"#);
        let mut source = PlanSource::new(&spec);
        let mut all = Vec::new();
        let mut batch = Vec::new();
        while {
            batch.clear();
            let end = source.fill(&mut batch, 7);
            all.extend(batch.iter().copied());
            end.is_none()
        } {}
        let direct: Vec<Waypoint> = spec
            .plan
            .waypoints()
            .take(100)
            .map(Result::unwrap)
            .collect();
        assert_eq!(all, direct);
    }
}

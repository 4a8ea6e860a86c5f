//! Admission of heavy work by cost: simulations, sweeps, surveillance runs,
//! analyses and large plans run at most one per worker (the machine's cores by
//! default), so that what is admitted runs at its unloaded speed; a short
//! bounded queue absorbs bursts, and work that would not finish within its
//! caller's deadline is refused at once instead of being started and timed
//! out with everything else.
//!
//! A request's cost is estimated before it runs ([`super::cost`]): its size in the units of
//! its kind (RK4 steps, map iterations, waypoints: [`Cost`]), times the
//! seconds a unit took in the work of that kind completed so far (a moving
//! average, [`WorkBudget::finish`]). The first request of a kind is
//! admitted on the slots and the queue alone, and teaches the estimate.
//!
//! A worker no request waits for may be lent to work already running
//! ([`WorkBudget::lend`]): a fleet of independent robots then steps on two
//! threads, and gives the worker back at its next block of steps once a
//! request waits. While it is lent, a request that arrives finds no worker
//! free and waits for that block in the queue (or is refused when the queue
//! is full). The estimates count the lent worker's time as the work's own
//! ([`Worker::returned`]): one worker's seconds, or somewhat more where two
//! threads were less than twice as fast, so that a loan never makes work
//! look cheaper than it is on the one worker it has under load.

use std::cell::Cell;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::error::ServiceError;

/// What kind of heavy work a request is: each has its own estimate of the
/// seconds a unit of its size takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorkKind {
    /// A simulation run as one response.
    Simulation,
    /// A vicinity sweep.
    Sweep,
    /// A surveillance run.
    Surveillance,
    /// A Lyapunov spectrum.
    Lyapunov,
    /// A bifurcation diagram.
    Bifurcation,
    /// A predictability attack.
    Predictability,
    /// A plan of many waypoints ([`super::cost::LARGE_PLAN_WAYPOINTS`] or
    /// more).
    Plan,
}

impl WorkKind {
    /// Every kind, in the order of their estimates.
    pub const ALL: [Self; 7] = [
        Self::Simulation,
        Self::Sweep,
        Self::Surveillance,
        Self::Lyapunov,
        Self::Bifurcation,
        Self::Predictability,
        Self::Plan,
    ];

    fn slot(self) -> usize {
        self as usize
    }

    /// The kind's name in metrics and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Simulation => "simulation",
            Self::Sweep => "sweep",
            Self::Surveillance => "surveillance",
            Self::Lyapunov => "lyapunov",
            Self::Bifurcation => "bifurcation",
            Self::Predictability => "predictability",
            Self::Plan => "plan",
        }
    }
}

/// A request's estimated size: its kind and how many units of it (at least
/// one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// The kind of work.
    pub kind: WorkKind,
    /// Its size in the kind's units.
    pub units: f64,
}

impl Cost {
    /// `units` of `kind`, at least one.
    pub fn new(kind: WorkKind, units: f64) -> Self {
        let units = if units.is_finite() && units >= 1.0 {
            units
        } else {
            1.0
        };
        Self { kind, units }
    }
}

/// Weight of the newest observation in a kind's moving average.
const SMOOTHING: f64 = 0.2;

#[derive(Debug)]
struct Ledger {
    /// Seconds per unit of each kind, once one has finished.
    seconds_per_unit: [Option<f64>; WorkKind::ALL.len()],
    /// Requests waiting for a worker.
    waiting: usize,
    /// Estimated seconds of the work running and waiting.
    backlog: f64,
}

/// The workers heavy work runs on and the queue before them.
#[derive(Debug)]
pub struct WorkBudget {
    workers: usize,
    queue: usize,
    slots: Arc<Semaphore>,
    ledger: Arc<Mutex<Ledger>>,
}

/// A worker held by one heavy request; give it back with
/// [`WorkBudget::finish`] to teach the estimate. Dropping it (a panic
/// unwinding included) frees the worker and its share of the backlog
/// without.
#[derive(Debug)]
pub struct Worker {
    _permit: OwnedSemaphorePermit,
    ledger: Arc<Mutex<Ledger>>,
    cost: Cost,
    expected: f64,
    started: Instant,
    /// The time workers lent to this work were held, returned so far.
    lent: Cell<Duration>,
}

impl Worker {
    /// Gives back a worker lent to this work, counting the time it was held
    /// as this work's own when the estimate learns from it.
    pub fn returned(&self, loan: Loan) {
        self.lent.set(self.lent.get() + loan.since.elapsed());
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let mut ledger = lock(&self.ledger);
        ledger.backlog = (ledger.backlog - self.expected).max(0.0);
    }
}

/// A worker lent by [`WorkBudget::lend`]; [`Worker::returned`] (or dropping
/// it) gives it back. It carries no estimate: the work it speeds up was
/// admitted on its own worker.
#[derive(Debug)]
pub struct Loan {
    _permit: OwnedSemaphorePermit,
    since: Instant,
}

/// A request's place in the queue. Leaving it for a worker, the request no
/// longer waits and its estimate stays in the backlog, carried by the
/// [`Worker`]; dropped (at the deadline, or with the caller's request), its
/// estimate leaves the backlog too.
struct InQueue<'a> {
    ledger: &'a Mutex<Ledger>,
    expected: f64,
}

impl InQueue<'_> {
    fn leave_for_worker(self) {
        lock(self.ledger).waiting -= 1;
        std::mem::forget(self);
    }
}

impl Drop for InQueue<'_> {
    fn drop(&mut self) {
        let mut ledger = lock(self.ledger);
        ledger.waiting -= 1;
        ledger.backlog = (ledger.backlog - self.expected).max(0.0);
    }
}

fn lock(ledger: &Mutex<Ledger>) -> std::sync::MutexGuard<'_, Ledger> {
    ledger.lock().unwrap_or_else(PoisonError::into_inner)
}

impl WorkBudget {
    /// `workers` heavy requests at once, `queue` more waiting.
    pub fn new(workers: usize, queue: usize) -> Self {
        let workers = workers.max(1);
        Self {
            workers,
            queue,
            slots: Arc::new(Semaphore::new(workers)),
            ledger: Arc::new(Mutex::new(Ledger {
                seconds_per_unit: [None; WorkKind::ALL.len()],
                waiting: 0,
                backlog: 0.0,
            })),
        }
    }

    /// Workers, as configured.
    pub fn workers(&self) -> usize {
        self.workers
    }

    fn ledger(&self) -> std::sync::MutexGuard<'_, Ledger> {
        lock(&self.ledger)
    }

    /// The seconds `cost` is expected to take on one worker; zero while
    /// its kind has no estimate.
    pub fn expected_seconds(&self, cost: Cost) -> f64 {
        self.ledger().seconds_per_unit[cost.kind.slot()].map_or(0.0, |s| s * cost.units)
    }

    /// Takes a worker for work of `cost` that must end within `remaining`:
    /// at once when one is free; else, when the queue has room and the work
    /// ahead and this work's own estimate fit in `remaining`, after
    /// waiting in turn.
    ///
    /// # Errors
    /// [`ServiceError::Overloaded`] when the queue is full, or when the
    /// work is expected to finish past its deadline (refused at once; the
    /// caller retries later or elsewhere); [`ServiceError::Timeout`] when
    /// the deadline passes while waiting.
    pub async fn enter(
        &self,
        cost: Cost,
        remaining: Duration,
        budget: Duration,
    ) -> Result<Worker, ServiceError> {
        let expected = self.expected_seconds(cost);
        if let Ok(permit) = Arc::clone(&self.slots).try_acquire_owned() {
            self.ledger().backlog += expected;
            return Ok(self.worker(permit, cost, expected));
        }
        {
            let mut ledger = self.ledger();
            if ledger.waiting >= self.queue {
                return Err(ServiceError::Overloaded {
                    what: "heavy requests (running and queued)",
                    limit: self.workers + self.queue,
                });
            }
            // The work ahead shares the workers; this work starts when its
            // share is done, and must then finish before its deadline.
            let wait = ledger.backlog / self.workers as f64;
            if wait + expected > remaining.as_secs_f64() {
                return Err(ServiceError::Overloaded {
                    what: "heavy requests that can finish within their deadline",
                    limit: self.workers + ledger.waiting,
                });
            }
            ledger.waiting += 1;
            ledger.backlog += expected;
        }
        // Counted out of the queue however the wait ends: with a worker, at
        // the deadline, or dropped with its caller's request.
        let place = InQueue {
            ledger: &self.ledger,
            expected,
        };
        let waited = tokio::time::timeout(remaining, Arc::clone(&self.slots).acquire_owned()).await;
        match waited {
            Ok(Ok(permit)) => {
                place.leave_for_worker();
                Ok(self.worker(permit, cost, expected))
            }
            _ => Err(ServiceError::Timeout { after: budget }),
        }
    }

    /// A free worker lent to work already running on one, for as long as
    /// no request waits: `None` when none is free, when a request waits,
    /// or when there is no queue (a request finding every worker taken
    /// would then be refused, not served once the loan is returned). The
    /// borrower gives it back as soon as [`WorkBudget::is_wanted`].
    pub fn lend(&self) -> Option<Loan> {
        if self.queue == 0 {
            return None;
        }
        // A request counts as waiting only once it found every worker taken,
        // so one may take the last free worker here and wait for a block:
        // the borrower returns it at its next question.
        if self.is_wanted() {
            return None;
        }
        let permit = Arc::clone(&self.slots).try_acquire_owned().ok()?;
        Some(Loan {
            _permit: permit,
            since: Instant::now(),
        })
    }

    /// Whether a request waits for a worker: a lent one is to be returned.
    pub fn is_wanted(&self) -> bool {
        self.ledger().waiting > 0
    }

    fn worker(&self, permit: OwnedSemaphorePermit, cost: Cost, expected: f64) -> Worker {
        Worker {
            _permit: permit,
            ledger: Arc::clone(&self.ledger),
            cost,
            expected,
            started: Instant::now(),
            lent: Cell::new(Duration::ZERO),
        }
    }

    /// Frees `worker` and, when its work `completed`, learns from the time
    /// it took, with the time of the workers lent to it and returned.
    pub fn finish(&self, worker: Worker, completed: bool) {
        let took = (worker.started.elapsed() + worker.lent.get()).as_secs_f64();
        let mut ledger = self.ledger();
        if completed {
            let observed = took / worker.cost.units;
            let estimate = &mut ledger.seconds_per_unit[worker.cost.kind.slot()];
            *estimate = Some(match *estimate {
                Some(s) => s + SMOOTHING * (observed - s),
                None => observed,
            });
        }
        drop(ledger);
        drop(worker);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEADLINE: Duration = Duration::from_secs(10);

    fn cost(units: f64) -> Cost {
        Cost::new(WorkKind::Simulation, units)
    }

    #[tokio::test]
    async fn free_workers_are_taken_at_once_and_a_full_queue_refuses() {
        let budget = Arc::new(WorkBudget::new(2, 1));
        let a = budget.enter(cost(1.0), DEADLINE, DEADLINE).await.unwrap();
        let _b = budget.enter(cost(1.0), DEADLINE, DEADLINE).await.unwrap();
        let queued = {
            let budget = Arc::clone(&budget);
            tokio::spawn(async move { budget.enter(cost(1.0), DEADLINE, DEADLINE).await })
        };
        tokio::task::yield_now().await;
        while budget.ledger().waiting == 0 {
            tokio::task::yield_now().await;
        }
        let refused = budget.enter(cost(1.0), DEADLINE, DEADLINE).await;
        assert!(
            matches!(refused, Err(ServiceError::Overloaded { limit: 3, .. })),
            "{refused:?}"
        );
        budget.finish(a, true);
        assert!(
            queued.await.unwrap().is_ok(),
            "the queued request runs next"
        );
    }

    #[tokio::test]
    async fn work_that_cannot_meet_its_deadline_is_refused_at_once() {
        let budget = WorkBudget::new(1, 8);
        // Teach the estimate: a unit takes about 10 ms.
        let w = budget.enter(cost(1.0), DEADLINE, DEADLINE).await.unwrap();
        std::thread::sleep(Duration::from_millis(10));
        budget.finish(w, true);
        let expected = budget.expected_seconds(cost(100.0));
        assert!(expected >= 1.0, "{expected}");
        let _running = budget.enter(cost(100.0), DEADLINE, DEADLINE).await.unwrap();
        // A second one would wait about `expected` and then take as long.
        let short = Duration::from_secs_f64(expected * 1.5);
        let refused = budget.enter(cost(100.0), short, short).await;
        assert!(
            matches!(refused, Err(ServiceError::Overloaded { .. })),
            "{refused:?}"
        );
        assert_eq!(budget.ledger().waiting, 0);
    }

    #[tokio::test]
    async fn a_deadline_passing_in_the_queue_is_a_timeout_and_leaves_no_backlog() {
        let budget = WorkBudget::new(1, 8);
        let _running = budget.enter(cost(1.0), DEADLINE, DEADLINE).await.unwrap();
        let short = Duration::from_millis(20);
        let waited = budget.enter(cost(1.0), short, short).await;
        assert!(
            matches!(waited, Err(ServiceError::Timeout { .. })),
            "{waited:?}"
        );
        let ledger = budget.ledger();
        assert_eq!(ledger.waiting, 0);
        assert_eq!(ledger.backlog, 0.0);
    }

    #[tokio::test]
    async fn a_worker_dropped_without_finishing_frees_its_slot_and_backlog() {
        let budget = WorkBudget::new(1, 0);
        let w = budget.enter(cost(1.0), DEADLINE, DEADLINE).await.unwrap();
        budget.finish(w, true);
        let w = budget.enter(cost(5.0), DEADLINE, DEADLINE).await.unwrap();
        assert!(budget.ledger().backlog > 0.0);
        assert!(budget.enter(cost(1.0), DEADLINE, DEADLINE).await.is_err());
        drop(w); // as when its work panics
        assert_eq!(budget.ledger().backlog, 0.0);
        assert!(budget.enter(cost(1.0), DEADLINE, DEADLINE).await.is_ok());
    }

    #[tokio::test]
    async fn a_request_dropped_while_queued_leaves_the_queue() {
        let budget = Arc::new(WorkBudget::new(1, 1));
        let _running = budget.enter(cost(1.0), DEADLINE, DEADLINE).await.unwrap();
        let queued = {
            let budget = Arc::clone(&budget);
            tokio::spawn(async move { budget.enter(cost(1.0), DEADLINE, DEADLINE).await })
        };
        while budget.ledger().waiting == 0 {
            tokio::task::yield_now().await;
        }
        queued.abort();
        let _ = queued.await;
        assert_eq!(budget.ledger().waiting, 0);
        assert_eq!(budget.ledger().backlog, 0.0);
    }

    #[tokio::test]
    async fn a_free_worker_is_lent_until_a_request_waits() {
        let budget = Arc::new(WorkBudget::new(2, 1));
        let running = budget.enter(cost(1.0), DEADLINE, DEADLINE).await.unwrap();
        let loan = budget.lend().expect("one worker is free");
        assert!(budget.lend().is_none(), "and only one");
        assert!(!budget.is_wanted());
        let waiting = {
            let budget = Arc::clone(&budget);
            tokio::spawn(async move { budget.enter(cost(1.0), DEADLINE, DEADLINE).await })
        };
        while !budget.is_wanted() {
            tokio::task::yield_now().await;
        }
        assert!(
            budget.lend().is_none(),
            "nothing is lent while a request waits"
        );
        running.returned(loan);
        let served = waiting.await.unwrap().unwrap();
        assert!(!budget.is_wanted());
        drop((running, served));
        assert!(
            WorkBudget::new(2, 0).lend().is_none(),
            "without a queue a loan would turn requests away"
        );
    }

    #[tokio::test]
    async fn a_lent_worker_s_time_counts_as_the_work_s_own() {
        let budget = WorkBudget::new(2, 1);
        let units = cost(1_000.0);
        let worker = budget.enter(units, DEADLINE, DEADLINE).await.unwrap();
        let loan = budget.lend().expect("one worker is free");
        let held = Duration::from_millis(30);
        std::thread::sleep(held);
        worker.returned(loan);
        budget.finish(worker, true);
        // 30 ms on the worker and 30 ms on the loan, at the least.
        assert!(
            budget.expected_seconds(units) >= 2.0 * held.as_secs_f64(),
            "{} s",
            budget.expected_seconds(units)
        );
    }

    #[test]
    fn costs_are_at_least_one_unit() {
        assert_eq!(cost(0.0).units, 1.0);
        assert_eq!(cost(f64::NAN).units, 1.0);
        assert_eq!(cost(f64::INFINITY).units, 1.0);
        assert_eq!(cost(12.5).units, 12.5);
    }
}

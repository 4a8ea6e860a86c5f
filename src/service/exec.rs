//! Execution: light work inline, heavy work on the blocking pool, both
//! under the request's [`Call`].
//!
//! Heavy work receives the call as its [`Progress`](patrol_core::Progress):
//! the core's long loops ask it whether to go on, and stop soon after the
//! deadline passes or the caller goes away (the awaiting future is dropped:
//! a timeout, a cancelled gRPC call, a client that hung up). The work holds
//! a clone of the call, and with it the request permit, until it returns.

use std::num::NonZeroUsize;

use patrol_core::Progress;
use tracing::Span;

use super::admission::Call;
use super::budget::{Cost, Loan, WorkBudget, Worker};
use super::cost::Estimate;
use super::state::AppState;
use crate::domain::Limits;
use crate::domain::plan::{Finiteness, PlanSpec, is_light};
use crate::error::ServiceError;
use crate::wire::plan::PlanRequest;

/// Runs CPU-bound `work` on the blocking pool, inside the caller's span,
/// handing it a clone of `call` to report to and to ask whether to stop.
/// Dropping the returned future stops the work at its next check.
///
/// # Errors
/// `work`'s; [`ServiceError::Internal`] if it panicked.
pub async fn blocking<T: Send + 'static>(
    call: &Call,
    work: impl FnOnce(&mut Call) -> Result<T, ServiceError> + Send + 'static,
) -> Result<T, ServiceError> {
    let span = Span::current();
    let mut held = call.clone();
    let stop_on_drop = call.stop_on_drop();
    let joined = tokio::task::spawn_blocking(move || span.in_scope(|| work(&mut held))).await;
    stop_on_drop.disarm();
    let result =
        joined.map_err(|e| ServiceError::Internal(format!("blocking task failed: {e}")))?;
    timed_out(call, result)
}

/// Work that stopped because its deadline passed (it may notice before the
/// transport's timer does) answers as a timeout.
fn timed_out<T>(call: &Call, result: Result<T, ServiceError>) -> Result<T, ServiceError> {
    match result {
        Err(ServiceError::Cancelled) if call.remaining().is_zero() => Err(ServiceError::Timeout {
            after: call.budget(),
        }),
        other => other,
    }
}

/// Runs CPU-bound `work` on the calling thread when `light` (a light plan
/// costs less than handing it to another thread and back), else on the
/// blocking pool as [`blocking`] does.
///
/// # Errors
/// `work`'s.
pub async fn blocking_unless<T: Send + 'static>(
    light: bool,
    call: &Call,
    work: impl FnOnce(&mut Call) -> Result<T, ServiceError> + Send + 'static,
) -> Result<T, ServiceError> {
    if light {
        timed_out(call, work(&mut call.clone()))
    } else {
        blocking(call, work).await
    }
}

/// Validates a plan request: on the calling thread when it
/// [is light](crate::domain::plan::is_light), else on the blocking pool (a
/// spline's arc-length sampling may take milliseconds).
///
/// # Errors
/// As [`PlanSpec::parse`].
pub async fn parse_plan(
    call: &Call,
    request: PlanRequest,
    limits: Limits,
    finiteness: Finiteness,
) -> Result<(PlanSpec, PlanRequest), ServiceError> {
    let light = is_light(&request);
    blocking_unless(light, call, move |_| {
        Ok((PlanSpec::parse(&request, &limits, finiteness)?, request))
    })
    .await
}

/// Runs `work` for a plan, as [`blocking_unless`] does; a large plan, one
/// with a `cost` ([`super::cost::large_plan`]), first takes a worker of the
/// heavy-work budget, held until `work` has stopped.
///
/// # Errors
/// The budget's refusals ([`ServiceError::Overloaded`],
/// [`ServiceError::Timeout`]); `work`'s.
pub async fn plan_work<T: Send + 'static>(
    state: &AppState,
    call: &Call,
    cost: Option<Cost>,
    light: bool,
    work: impl FnOnce(&mut Call) -> Result<T, ServiceError> + Send + 'static,
) -> Result<T, ServiceError> {
    match cost {
        Some(cost) => on_worker(state, call, cost, |call, _| work(call)).await,
        None => blocking_unless(light, call, work).await,
    }
}

/// Runs `work` of `cost` on the blocking pool under the call, once a worker
/// of the [heavy-work budget](super::budget) is free; the worker is held
/// until `work` has stopped (which may return workers lent to it,
/// [`Worker::returned`]), and learns from it when it succeeded.
///
/// # Errors
/// The budget's refusals ([`ServiceError::Overloaded`],
/// [`ServiceError::Timeout`]); `work`'s, and [`blocking`]'s.
async fn on_worker<T: Send + 'static>(
    state: &AppState,
    call: &Call,
    cost: Cost,
    work: impl FnOnce(&mut Call, &Worker) -> Result<T, ServiceError> + Send + 'static,
) -> Result<T, ServiceError> {
    let worker = state
        .budget()
        .enter(cost, call.remaining(), call.budget())
        .await?;
    let state = state.clone();
    blocking(call, move |call| {
        let done = work(call, &worker);
        state.budget().finish(worker, done.is_ok());
        done
    })
    .await
}

/// What a heavy use case's result tells the metrics about the work done.
pub trait Effort {
    /// RK4 steps simulated, counted in `patrol_simulation_steps_total`.
    fn simulated_steps(&self) -> u64 {
        0
    }
}

/// Serves a heavy use case (a simulation, a sweep, an analysis) for a
/// transport: once a worker of the [heavy-work budget](super::budget) is
/// free, `use_case` runs on the blocking pool under the call with the
/// service's limits, its work is counted, and `present` turns the result
/// into the transport's response there too (a large SVG or CSV is CPU-bound
/// as well). The worker is held until the work has stopped.
///
/// # Errors
/// The budget's refusals ([`ServiceError::Overloaded`],
/// [`ServiceError::Timeout`]); `use_case`'s and `present`'s, and
/// [`blocking`]'s.
pub async fn serve<Request, Output, Response>(
    state: &AppState,
    call: &Call,
    request: Request,
    use_case: fn(&Request, &Limits, &mut dyn patrol_core::Progress) -> Result<Output, ServiceError>,
    present: impl FnOnce(&Output) -> Result<Response, ServiceError> + Send + 'static,
) -> Result<Response, ServiceError>
where
    Request: Estimate + Send + 'static,
    Output: Effort + 'static,
    Response: Send + 'static,
{
    let cost = request.cost(state.limits());
    let shared = state.clone();
    on_worker(state, call, cost, move |call, worker| {
        let mut progress = Spreading {
            call,
            budget: shared.budget(),
            worker,
            loan: None,
        };
        let output = use_case(&request, shared.limits(), &mut progress)?;
        drop(progress);
        shared
            .metrics()
            .add_simulation_steps(output.simulated_steps());
        present(&output)
    })
    .await
}

/// A heavy use case's progress: its call, and a second thread while the
/// [heavy-work budget](super::budget) has a worker no request waits for
/// (borrowed when the computation asks, [`Progress::threads`], and given
/// back to the budget through the work's own `worker`, whose estimate
/// counts its time, at the next question once a request waits, or when the
/// work ends).
struct Spreading<'a> {
    call: &'a mut Call,
    budget: &'a WorkBudget,
    worker: &'a Worker,
    loan: Option<Loan>,
}

impl Spreading<'_> {
    fn give_back(&mut self) {
        if let Some(loan) = self.loan.take() {
            self.worker.returned(loan);
        }
    }
}

impl Drop for Spreading<'_> {
    fn drop(&mut self) {
        self.give_back();
    }
}

impl Progress for Spreading<'_> {
    fn stage(&mut self, name: &str) {
        self.call.stage(name);
    }

    fn report(&mut self, done: u64, total: u64) {
        self.call.report(done, total);
    }

    fn should_stop(&self) -> bool {
        self.call.should_stop()
    }

    fn threads(&mut self) -> NonZeroUsize {
        if self.loan.is_some() && self.budget.is_wanted() {
            self.give_back();
        } else if self.loan.is_none() {
            self.loan = self.budget.lend();
        }
        if self.loan.is_some() {
            NonZeroUsize::new(2).expect("two is not zero")
        } else {
            NonZeroUsize::MIN
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::time::Duration;

    use patrol_core::Progress as _;

    use super::*;
    use crate::metrics::Metrics;
    use crate::service::admission::Admission;

    /// Work that spins until its call says stop, counting its checks.
    fn spin(checks: Arc<AtomicU64>) -> impl FnOnce(&mut Call) -> Result<(), ServiceError> {
        move |call| {
            while !call.should_stop() {
                checks.fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(Duration::from_millis(1));
            }
            Err(ServiceError::Cancelled)
        }
    }

    #[tokio::test]
    async fn dropping_the_future_stops_the_work_and_frees_the_permit() {
        let metrics = Arc::new(Metrics::default());
        let admission = Admission::new(1, 1, 1, Duration::from_secs(60));
        let call = admission.admit(None, &metrics).unwrap();
        let checks = Arc::new(AtomicU64::new(0));
        let timed_out = tokio::time::timeout(
            Duration::from_millis(20),
            blocking(&call, spin(Arc::clone(&checks))),
        )
        .await;
        assert!(timed_out.is_err());
        drop(call);
        // The work still holds the permit until it notices the stop.
        let mut admitted = admission.admit(None, &metrics);
        for _ in 0..1000 {
            if admitted.is_ok() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(2)).await;
            admitted = admission.admit(None, &metrics);
        }
        assert!(
            admitted.is_ok(),
            "the permit came back once the work stopped"
        );
        let after = checks.load(Ordering::Relaxed);
        tokio::time::sleep(Duration::from_millis(20)).await;
        assert_eq!(
            checks.load(Ordering::Relaxed),
            after,
            "the work has stopped"
        );
    }

    #[tokio::test]
    async fn finished_work_leaves_the_call_running() {
        let metrics = Arc::new(Metrics::default());
        let admission = Admission::new(1, 1, 1, Duration::from_secs(60));
        let call = admission.admit(None, &metrics).unwrap();
        assert_eq!(blocking(&call, |_| Ok(7)).await.unwrap(), 7);
        assert!(
            !call.is_stopped(),
            "a second step of the same request may run"
        );
        assert_eq!(blocking_unless(true, &call, |_| Ok(8)).await.unwrap(), 8);
    }

    #[tokio::test]
    async fn spreading_borrows_a_free_worker_and_gives_it_back_to_a_waiting_request() {
        use crate::service::budget::WorkKind;
        let metrics = Arc::new(Metrics::default());
        let admission = Admission::new(4, 1, 1, Duration::from_secs(60));
        let mut call = admission.admit(None, &metrics).unwrap();
        let budget = Arc::new(WorkBudget::new(2, 1));
        let cost = Cost::new(WorkKind::Simulation, 1.0);
        let deadline = Duration::from_secs(10);
        let worker = budget.enter(cost, deadline, deadline).await.unwrap();
        let mut progress = Spreading {
            call: &mut call,
            budget: &budget,
            worker: &worker,
            loan: None,
        };
        assert_eq!(progress.threads().get(), 2, "the other worker is free");
        assert_eq!(progress.threads().get(), 2, "and stays lent");
        let waiting = {
            let budget = Arc::clone(&budget);
            tokio::spawn(async move { budget.enter(cost, deadline, deadline).await })
        };
        while !budget.is_wanted() {
            tokio::task::yield_now().await;
        }
        assert_eq!(progress.threads().get(), 1, "a request waits");
        let served = waiting.await.unwrap();
        assert!(served.is_ok(), "the request has the worker given back");
        assert_eq!(progress.threads().get(), 1, "none is free");
        drop(served);
        assert_eq!(progress.threads().get(), 2, "one is free again");
        drop(progress);
        assert!(budget.lend().is_some(), "the loan ended with the work");
    }
}

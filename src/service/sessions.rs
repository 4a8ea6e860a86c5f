//! The session use case: one robot's patrol over a stream.
//!
//! The robot's first message starts a session (plan, robot id, window) or
//! resumes one (cursor, robot id, window); later messages report the index
//! of the last waypoint reached. The service hands out waypoints so that
//! never more than `window` are unacknowledged ahead of the robot, and every
//! batch carries a cursor sealed for that robot, from which any replica
//! holding the key continues the session bit for bit. A finite session ends
//! once its last waypoint is handed out; on shutdown a session ends with
//! [`ServiceError::ShuttingDown`] and the robot resumes elsewhere from its
//! last cursor.
//!
//! A session may also send VDA 5050 order updates of one order (as the
//! NDJSON stream does with `application/vnd.vda5050.order+x-ndjson`): each
//! batch then carries the updates it completed, and its cursor resumes at
//! the last update's decision point with the order's progress, so that a
//! resumed session writes the same updates from there.
//!
//! The transport reads the robot's messages into [`RobotMessage`]s and
//! turns each batch into its own message; everything between is here.

use std::collections::VecDeque;
use std::time::SystemTime;

use patrol_core::Waypoint;
use tokio::sync::{OwnedSemaphorePermit, mpsc};
use tokio_stream::{Stream, StreamExt as _};

use super::exec::parse_plan;
use super::{AppState, Call, Phase};
use crate::cursor::MAX_ROBOT_ID_LEN;
use crate::domain::plan::{Finiteness, Length, PlanSpec};
use crate::error::ServiceError;
use crate::geo::LocalFrame;
use crate::render::vda5050::OrderUpdates;
use crate::session::{self, MAX_WINDOW, OrderProgress, Resumption, Session, SessionCursor};
use crate::wire::plan::PlanRequest;

/// Where a session's own members are in its first message (`start` or
/// `resume`), for the pointers of errors found later in the session.
#[derive(Debug, Clone, Copy)]
struct Members {
    chaos: &'static str,
    robot_id: &'static str,
}

const STARTED: Members = Members {
    chaos: "/start/plan/chaos",
    robot_id: "/start/robot_id",
};

const RESUMED: Members = Members {
    chaos: "/resume/cursor",
    robot_id: "/resume/robot_id",
};

/// A first message's robot and window, checked.
#[derive(Debug, Clone)]
pub struct Opening {
    robot_id: String,
    window: u32,
    members: Members,
}

impl Opening {
    /// The robot and window of a `start` message.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] at `/start/robot_id` or `/start/window`.
    pub fn start(robot_id: String, window: u32) -> Result<Self, ServiceError> {
        Self::checked(robot_id, window, STARTED, "/start/window")
    }

    /// The robot and window of a `resume` message.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] at `/resume/robot_id` or `/resume/window`.
    pub fn resume(robot_id: String, window: u32) -> Result<Self, ServiceError> {
        Self::checked(robot_id, window, RESUMED, "/resume/window")
    }

    fn checked(
        robot_id: String,
        window: u32,
        members: Members,
        window_pointer: &'static str,
    ) -> Result<Self, ServiceError> {
        if robot_id.is_empty() || robot_id.len() > MAX_ROBOT_ID_LEN {
            return Err(ServiceError::invalid(
                members.robot_id,
                format!(
                    "robot_id must be 1 to {MAX_ROBOT_ID_LEN} bytes long, got {}",
                    robot_id.len()
                ),
            ));
        }
        if !(1..=MAX_WINDOW).contains(&window) {
            return Err(ServiceError::invalid(
                window_pointer,
                format!("window = {window} is out of range: expected 1 to {MAX_WINDOW} waypoints"),
            ));
        }
        Ok(Self {
            robot_id,
            window,
            members,
        })
    }

    /// The robot the session's cursors are sealed for.
    pub fn robot_id(&self) -> &str {
        &self.robot_id
    }
}

/// A session ready to run: its plan position, its robot and its permit.
pub struct OpenSession {
    session: Session,
    opening: Opening,
    frame: Option<LocalFrame>,
    headings: bool,
    orders: Option<SessionOrders>,
    _permit: OwnedSemaphorePermit,
}

impl OpenSession {
    fn new(
        state: &AppState,
        spec: &PlanSpec,
        cursor: SessionCursor,
        opening: Opening,
        orders: Option<SessionOrders>,
        permit: OwnedSemaphorePermit,
    ) -> Self {
        let plan = state.contours().share(spec.plan.clone());
        Self {
            session: Session::new(&plan, cursor, opening.window),
            opening,
            frame: spec.frame,
            headings: spec.headings,
            orders,
            _permit: permit,
        }
    }

    /// The robot the session is for.
    pub fn robot_id(&self) -> &str {
        &self.opening.robot_id
    }

    /// Where the plan's local frame lies on the Earth, if it does: the
    /// batches then carry longitudes and latitudes.
    pub fn frame(&self) -> Option<LocalFrame> {
        self.frame
    }

    /// Whether the batches carry headings.
    pub fn headings(&self) -> bool {
        self.headings
    }
}

/// A session's VDA 5050 order updates, and where its cursors resume them:
/// before the first waypoint the updates still hold (the last decision
/// point), so that a resumed session writes the same updates from there.
#[derive(Debug)]
struct SessionOrders {
    updates: OrderUpdates,
    /// Where the session resumes at each waypoint `updates` holds, oldest
    /// first.
    held: VecDeque<Resumption>,
}

impl SessionOrders {
    /// Updates for `spec`'s order, continuing from `progress` when the
    /// session resumes.
    fn new(spec: &PlanSpec, progress: OrderProgress) -> Result<Self, ServiceError> {
        let export = &spec.export;
        Ok(Self {
            updates: OrderUpdates::resumed(
                export.clone(),
                export.window,
                export.horizon,
                spec.plan.vicinity().diameter(),
                progress,
            )?,
            held: VecDeque::new(),
        })
    }

    /// Takes the next waypoint, handed out at `at`; an update it completes
    /// goes to `out`.
    fn push(&mut self, waypoint: Waypoint, at: Resumption, out: &mut Vec<String>) {
        self.held.push_back(at);
        if let Some(update) = self.updates.push(waypoint) {
            // The writer emits JSON, which is UTF-8.
            out.push(String::from_utf8_lossy(&update).into_owned());
            let first = self.updates.first_held().unwrap_or(u64::MAX);
            while self
                .held
                .front()
                .is_some_and(|r| r.state.next_index < first)
            {
                self.held.pop_front();
            }
        }
    }

    /// The cursor resuming the order: at the first waypoint held, or, when
    /// none is, where `session` stands.
    fn cursor(&self, session: &Session) -> SessionCursor {
        let progress = Some(self.updates.progress());
        match self.held.front() {
            Some(at) => session.cursor_at(*at, progress),
            None => SessionCursor {
                orders: progress,
                ..session.cursor()
            },
        }
    }

    /// The last update of a finished session, into `out`, and the order's
    /// progress after it.
    fn finish(self, out: &mut Vec<String>) -> OrderProgress {
        let mut progress = self.updates.progress();
        if let Some(update) = self.updates.finish() {
            out.push(String::from_utf8_lossy(&update).into_owned());
            progress.sent += 1;
        }
        progress
    }
}

/// One batch a session hands out, for the transport to send.
#[derive(Debug)]
pub struct SessionBatch<'a> {
    /// The waypoints.
    pub waypoints: &'a [Waypoint],
    /// The waypoint after them, which the last one's heading faces: looked
    /// up only when the plan asks for headings.
    pub following: Option<Waypoint>,
    /// The sealed cursor resuming the session after them (with VDA 5050
    /// orders, at the last update's decision point).
    pub cursor: String,
    /// With VDA 5050 orders, the order updates the batch completed, each a
    /// JSON `order` message.
    pub order_updates: Vec<String>,
}

/// A session permit, refused at once beyond `max_sessions` or while the
/// service closes.
///
/// # Errors
/// [`ServiceError::ShuttingDown`]; [`ServiceError::Overloaded`].
pub fn admit(state: &AppState) -> Result<OwnedSemaphorePermit, ServiceError> {
    if state.is_closing() {
        return Err(ServiceError::ShuttingDown);
    }
    state.admission().admit_session()
}

/// Opens a session on `plan`, the wire request a `start` message stands
/// for.
///
/// # Errors
/// The plan's validation errors.
pub async fn start(
    call: &Call,
    state: &AppState,
    permit: OwnedSemaphorePermit,
    opening: Opening,
    mut plan: PlanRequest,
    vda5050: bool,
) -> Result<OpenSession, ServiceError> {
    if vda5050 {
        // The vehicle is the robot: its name goes into the cursor's plan, so
        // that a resumed session's updates name it too.
        let export = plan.export.get_or_insert_with(Default::default);
        export
            .serial_number
            .get_or_insert_with(|| opening.robot_id.clone());
    }
    let (spec, wire) =
        parse_plan(call, plan, state.limits().clone(), Finiteness::MayBeEndless).await?;
    let orders = if vda5050 {
        check_orders_window(&opening, &spec, "/start/window")?;
        Some(SessionOrders::new(&spec, OrderProgress::default())?)
    } else {
        None
    };
    let cursor = SessionCursor {
        state: spec.start,
        remaining: remaining(&spec),
        plan: session::plan_bytes(&wire),
        orders: None,
    };
    Ok(OpenSession::new(
        state, &spec, cursor, opening, orders, permit,
    ))
}

/// Opens a session from the cursor of a `resume` message.
///
/// # Errors
/// The cursor's errors at `/resume/cursor`.
pub async fn resume(
    call: &Call,
    state: &AppState,
    permit: OwnedSemaphorePermit,
    opening: Opening,
    cursor: &str,
) -> Result<OpenSession, ServiceError> {
    let (mut wire, left, progress) = session::open_session_cursor(
        state.keys(),
        &opening.robot_id,
        cursor,
        "/resume/cursor",
        SystemTime::now(),
    )?;
    wire.count = left;
    let finished = left == Some(0);
    if finished {
        // Parsing refuses a zero count; a finished session resumes into an
        // empty one.
        wire.count = None;
    }
    let (spec, wire) =
        parse_plan(call, wire, state.limits().clone(), Finiteness::MayBeEndless).await?;
    let cursor = SessionCursor {
        state: spec.start,
        remaining: if finished { Some(0) } else { left },
        plan: session::plan_bytes(&wire),
        orders: None,
    };
    let orders = match progress {
        Some(progress) => {
            check_orders_window(&opening, &spec, "/resume/window")?;
            Some(SessionOrders::new(&spec, progress)?)
        }
        None => None,
    };
    Ok(OpenSession::new(
        state, &spec, cursor, opening, orders, permit,
    ))
}

/// Refuses a window too small for order updates: each needs `window +
/// horizon + 1` waypoints past the last decision point, and one more keeps
/// it out before the vehicle gets there.
fn check_orders_window(
    opening: &Opening,
    spec: &PlanSpec,
    pointer: &'static str,
) -> Result<(), ServiceError> {
    let needed = spec.export.window as u64 + spec.export.horizon as u64 + 2;
    if u64::from(opening.window) < needed {
        return Err(ServiceError::invalid(
            pointer,
            format!(
                "window = {} is too small for VDA 5050 order updates of {} released and {} \
                 unreleased nodes: expected at least {needed}, so that each update is out \
                 before the vehicle reaches the decision point of the one before",
                opening.window, spec.export.window, spec.export.horizon
            ),
        ));
    }
    Ok(())
}

fn remaining(spec: &PlanSpec) -> Option<u64> {
    match spec.length {
        Length::Count(n) => Some(n),
        Length::Endless => None,
    }
}

/// What a robot says after its first message, as the transport read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotMessage {
    /// The index of the last waypoint the robot reached.
    Reached(u64),
    /// A message other than a progress report: a protocol error.
    Unexpected,
    /// The robot closed its side or the call failed.
    Gone,
}

/// Runs a session: hands out what the window allows as messages made by
/// `message` from each [`SessionBatch`], then waits for the robot's
/// progress, its end of the stream, or shutdown.
///
/// Returns `Ok` when the session is finished, the robot has gone, or the
/// transport stopped taking messages.
///
/// # Errors
/// [`ServiceError::ShuttingDown`] when the service closes (the last cursor
/// resumes the session elsewhere); [`ServiceError::ProgressOutOfRange`] and
/// [`ServiceError::SessionProtocol`] for a robot that breaks the protocol;
/// a plan that can go no further, at the chaos member of the first message.
///
/// The session stays where `open` put it, on the heap, for the whole run:
/// an idle session is mostly this future, waiting for its robot, and every
/// byte of it counts ten thousand times on a busy replica.
pub async fn run<T>(
    state: &AppState,
    mut open: Box<OpenSession>,
    mut inbound: impl Stream<Item = RobotMessage> + Unpin,
    tx: &mpsc::Sender<T>,
    message: impl Fn(SessionBatch<'_>) -> T,
) -> Result<(), ServiceError> {
    let OpenSession {
        session,
        opening,
        headings,
        orders,
        ..
    } = &mut *open;
    let _open = state.metrics().open_session();
    let mut phase = state.phase();
    loop {
        while session.allowance() > 0 {
            let mut order_updates = Vec::new();
            let (batch, cursor) = match orders.as_mut() {
                None => session.next_batch(u64::from(MAX_WINDOW)),
                Some(o) => session.next_batch_with(u64::from(MAX_WINDOW), |w, at| {
                    o.push(w, at, &mut order_updates);
                }),
            }
            .map_err(|e| ServiceError::invalid(opening.members.chaos, e.to_string()))?;
            let cursor = match orders.take() {
                None => cursor,
                Some(o) if session.is_finished() => SessionCursor {
                    orders: Some(o.finish(&mut order_updates)),
                    ..cursor
                },
                Some(o) => {
                    let resumes = o.cursor(session);
                    *orders = Some(o);
                    resumes
                }
            };
            let sealed = cursor
                .seal(state.keys(), &opening.robot_id, SystemTime::now())
                .map_err(|reason| ServiceError::Cursor {
                    pointer: opening.members.robot_id,
                    reason,
                })?;
            state.metrics().add_waypoints(batch.len() as u64);
            let batch = SessionBatch {
                waypoints: &batch,
                following: if *headings { session.following() } else { None },
                cursor: sealed,
                order_updates,
            };
            if tx.send(message(batch)).await.is_err() {
                return Ok(());
            }
        }
        if session.is_finished() {
            return Ok(());
        }
        tokio::select! {
            said = inbound.next() => match said {
                Some(RobotMessage::Reached(index)) => {
                    session
                        .reached(index)
                        .map_err(|e| ServiceError::ProgressOutOfRange(e.to_string()))?;
                }
                Some(RobotMessage::Unexpected) => {
                    return Err(ServiceError::SessionProtocol(
                        "after the first message a robot sends only `progress`".into(),
                    ));
                }
                Some(RobotMessage::Gone) | None => return Ok(()),
            },
            _ = phase.wait_for(|p| *p == Phase::Closing) => {
                return Err(ServiceError::ShuttingDown);
            }
            () = tx.closed() => return Ok(()),
        }
    }
}

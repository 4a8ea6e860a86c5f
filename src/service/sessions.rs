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
//! The transport reads the robot's messages into [`RobotMessage`]s and
//! turns each batch into its own message; everything between is here.

use std::time::SystemTime;

use patrol_core::Waypoint;
use tokio::sync::{OwnedSemaphorePermit, mpsc};
use tokio_stream::{Stream, StreamExt as _};

use super::exec::parse_plan;
use super::{AppState, Call, Phase};
use crate::cursor::MAX_ROBOT_ID_LEN;
use crate::domain::plan::{Finiteness, Length, PlanSpec};
use crate::error::ServiceError;
use crate::session::{self, MAX_WINDOW, Session, SessionCursor};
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
    _permit: OwnedSemaphorePermit,
}

impl OpenSession {
    /// The robot the session is for.
    pub fn robot_id(&self) -> &str {
        &self.opening.robot_id
    }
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
    plan: PlanRequest,
) -> Result<OpenSession, ServiceError> {
    let (spec, wire) =
        parse_plan(call, plan, state.limits().clone(), Finiteness::MayBeEndless).await?;
    let cursor = SessionCursor {
        state: spec.start,
        remaining: remaining(&spec),
        plan: session::plan_bytes(&wire),
    };
    Ok(OpenSession {
        session: Session::new(&spec.plan, cursor, opening.window),
        opening,
        _permit: permit,
    })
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
    let (mut wire, left) = session::open_plan_cursor(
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
    };
    Ok(OpenSession {
        session: Session::new(&spec.plan, cursor, opening.window),
        opening,
        _permit: permit,
    })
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
/// `message` from a batch and the cursor sealed after it, then waits for
/// the robot's progress, its end of the stream, or shutdown.
///
/// Returns `Ok` when the session is finished, the robot has gone, or the
/// transport stopped taking messages.
///
/// # Errors
/// [`ServiceError::ShuttingDown`] when the service closes (the last cursor
/// resumes the session elsewhere); [`ServiceError::ProgressOutOfRange`] and
/// [`ServiceError::SessionProtocol`] for a robot that breaks the protocol;
/// a plan that can go no further, at the chaos member of the first message.
pub async fn run<T>(
    state: &AppState,
    open: OpenSession,
    mut inbound: impl Stream<Item = RobotMessage> + Unpin,
    tx: &mpsc::Sender<T>,
    message: impl Fn(&[Waypoint], String) -> T,
) -> Result<(), ServiceError> {
    let OpenSession {
        mut session,
        opening,
        _permit,
    } = open;
    let _open = state.metrics().open_session();
    let mut phase = state.phase();
    loop {
        while session.allowance() > 0 {
            let (batch, cursor) = session
                .next_batch(u64::from(MAX_WINDOW))
                .map_err(|e| ServiceError::invalid(opening.members.chaos, e.to_string()))?;
            let sealed = cursor
                .seal(state.keys(), &opening.robot_id, SystemTime::now())
                .map_err(|reason| ServiceError::Cursor {
                    pointer: opening.members.robot_id,
                    reason,
                })?;
            state.metrics().add_waypoints(batch.len() as u64);
            if tx.send(message(&batch, sealed)).await.is_err() {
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

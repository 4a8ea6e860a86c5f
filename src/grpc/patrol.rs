//! `Patrol`: one robot's session over a bidirectional stream.
//!
//! The robot's first message starts a session (plan, robot id, window) or
//! resumes one (cursor, robot id, window); later messages report the index
//! of the last waypoint reached. The service hands out waypoints so that
//! never more than `window` are unacknowledged ahead of the robot, and every
//! batch carries a cursor sealed for that robot, from which any replica
//! holding the key continues the session bit for bit. A finite session's
//! stream ends once its last waypoint is handed out; on shutdown sessions end
//! with UNAVAILABLE and the robot resumes elsewhere from its last cursor.

use std::time::SystemTime;

use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Response, Status, Streaming};
use tracing::Instrument as _;

use super::convert;
use super::pb;
use super::service::resolve_plan;
use crate::domain::plan::{Finiteness, Length, PlanSpec};
use crate::error::ServiceError;
use crate::service::exec::parse_plan;
use crate::service::{AppState, Call, Phase};
use crate::session::{self, MAX_WINDOW, Session, SessionCursor};

/// Messages buffered towards a robot.
const OUTBOUND_BUFFER: usize = 4;

type Outbound = mpsc::Sender<Result<pb::PatrolResponse, Status>>;

fn check_window(window: u32, pointer: &'static str) -> Result<u32, ServiceError> {
    if (1..=MAX_WINDOW).contains(&window) {
        Ok(window)
    } else {
        Err(ServiceError::invalid(
            pointer,
            format!("window = {window} is out of range: expected 1 to {MAX_WINDOW} waypoints"),
        ))
    }
}

fn check_robot_id(robot_id: &str, pointer: &'static str) -> Result<(), ServiceError> {
    if robot_id.is_empty() || robot_id.len() > crate::cursor::MAX_ROBOT_ID_LEN {
        Err(ServiceError::invalid(
            pointer,
            format!(
                "robot_id must be 1 to {} bytes long, got {}",
                crate::cursor::MAX_ROBOT_ID_LEN,
                robot_id.len()
            ),
        ))
    } else {
        Ok(())
    }
}

/// Where a session's own fields are in its first message: `start` or
/// `resume`, for the pointers of errors found later in the session.
#[derive(Debug, Clone, Copy)]
struct Opened {
    chaos: &'static str,
    robot_id: &'static str,
}

const STARTED: Opened = Opened {
    chaos: "/start/plan/chaos",
    robot_id: "/start/robot_id",
};

const RESUMED: Opened = Opened {
    chaos: "/resume/cursor",
    robot_id: "/resume/robot_id",
};

/// Opens a session from its first message.
async fn open_session(
    state: &AppState,
    call: &Call,
    first: pb::PatrolRequest,
) -> Result<(Session, String, Opened), ServiceError> {
    use pb::patrol_request::Message;
    match first.message {
        Some(Message::Start(start)) => {
            check_robot_id(&start.robot_id, "/start/robot_id")?;
            let window = check_window(start.window, "/start/window")?;
            let plan = start.plan.unwrap_or_default();
            let resolved = resolve_plan(
                state,
                call,
                &plan,
                &start.robot_id,
                Finiteness::MayBeEndless,
            )
            .await?;
            let cursor = SessionCursor {
                state: resolved.spec.start,
                remaining: remaining(&resolved.spec),
                plan: resolved.plan_bytes,
            };
            Ok((
                Session::new(&resolved.spec.plan, cursor, window),
                start.robot_id,
                STARTED,
            ))
        }
        Some(Message::Resume(resume)) => {
            check_robot_id(&resume.robot_id, "/resume/robot_id")?;
            let window = check_window(resume.window, "/resume/window")?;
            let (mut wire, left) = session::open_plan_cursor(
                state.keys(),
                &resume.robot_id,
                &resume.cursor,
                "/resume/cursor",
                SystemTime::now(),
            )?;
            wire.count = left;
            let finished = left == Some(0);
            if finished {
                // Parsing refuses a zero count; a finished session resumes
                // into an empty one.
                wire.count = None;
            }
            let (spec, wire) =
                parse_plan(call, wire, state.limits().clone(), Finiteness::MayBeEndless).await?;
            let cursor = SessionCursor {
                state: spec.start,
                remaining: if finished { Some(0) } else { left },
                plan: session::plan_bytes(&wire),
            };
            Ok((
                Session::new(&spec.plan, cursor, window),
                resume.robot_id,
                RESUMED,
            ))
        }
        Some(Message::Progress(_)) | None => Err(ServiceError::SessionProtocol(
            "the first message of a session must be `start` or `resume`".into(),
        )),
    }
}

fn remaining(spec: &PlanSpec) -> Option<u64> {
    match spec.length {
        Length::Count(n) => Some(n),
        Length::Endless => None,
    }
}

/// Starts a session: reads the first message, then runs the session in its
/// own task.
///
/// # Errors
/// RESOURCE_EXHAUSTED beyond `max_sessions`; UNAVAILABLE while shutting
/// down; the first message's validation errors.
pub async fn start(
    state: &AppState,
    call: &Call,
    mut inbound: Streaming<pb::PatrolRequest>,
) -> Result<Response<ReceiverStream<Result<pb::PatrolResponse, Status>>>, Status> {
    if state.is_closing() {
        return Err(Status::from(ServiceError::ShuttingDown));
    }
    let permit = state.admission().admit_session().map_err(Status::from)?;
    let first = inbound.message().await?.ok_or_else(|| {
        Status::from(ServiceError::SessionProtocol(
            "the session ended before its first message".into(),
        ))
    })?;
    let (session, robot_id, opened) = open_session(state, call, first)
        .await
        .map_err(Status::from)?;
    let (tx, rx) = mpsc::channel(OUTBOUND_BUFFER);
    let state = state.clone();
    let span = tracing::info_span!("patrol.session", robot_id = %robot_id);
    tokio::spawn(
        async move {
            let _permit = permit;
            let _open = state.metrics().open_session();
            if let Err(e) = run(&state, session, &robot_id, opened, inbound, &tx).await {
                let _ = tx.send(Err(Status::from(e))).await;
            }
        }
        .instrument(span),
    );
    Ok(Response::new(ReceiverStream::new(rx)))
}

/// The session loop: hand out what the window allows, then wait for
/// progress, the robot's end of the stream, or shutdown.
async fn run(
    state: &AppState,
    mut session: Session,
    robot_id: &str,
    opened: Opened,
    mut inbound: Streaming<pb::PatrolRequest>,
    tx: &Outbound,
) -> Result<(), ServiceError> {
    use pb::patrol_request::Message;
    let mut phase = state.phase();
    loop {
        while session.allowance() > 0 {
            let (batch, cursor) = session
                .next_batch(u64::from(MAX_WINDOW))
                .map_err(|e| ServiceError::invalid(opened.chaos, e.to_string()))?;
            let sealed = cursor
                .seal(state.keys(), robot_id, SystemTime::now())
                .map_err(|reason| ServiceError::Cursor {
                    pointer: opened.robot_id,
                    reason,
                })?;
            state.metrics().add_waypoints(batch.len() as u64);
            let message = pb::PatrolResponse {
                batch: Some(convert::batch(&batch)),
                cursor: sealed,
            };
            if tx.send(Ok(message)).await.is_err() {
                return Ok(());
            }
        }
        if session.is_finished() {
            return Ok(());
        }
        tokio::select! {
            message = inbound.message() => match message {
                Ok(Some(pb::PatrolRequest { message: Some(Message::Progress(p)) })) => {
                    session
                        .reached(p.reached_index)
                        .map_err(|e| ServiceError::ProgressOutOfRange(e.to_string()))?;
                }
                Ok(Some(_)) => {
                    return Err(ServiceError::SessionProtocol(
                        "after the first message a robot sends only `progress`".into(),
                    ));
                }
                // The robot closed its side, or the call was cancelled.
                Ok(None) | Err(_) => return Ok(()),
            },
            _ = phase.wait_for(|p| *p == Phase::Closing) => {
                return Err(ServiceError::ShuttingDown);
            }
            () = tx.closed() => return Ok(()),
        }
    }
}

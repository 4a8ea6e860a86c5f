//! `Patrol`: one robot's session over a bidirectional stream, the gRPC face
//! of [`crate::service::sessions`].
//!
//! The robot's first message starts or resumes the session; later messages
//! report the last waypoint reached, and every response carries a batch and
//! the cursor sealed after it (and, with `orders` = VDA5050, the order
//! updates the batch completed). On shutdown sessions end with UNAVAILABLE
//! and the robot resumes elsewhere from its last cursor.

use tokio::sync::mpsc;
use tokio_stream::StreamExt as _;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Response, Status, Streaming};
use tracing::Instrument as _;

use super::convert;
use super::pb;
use super::service::{BoxStream, plan_wire};
use crate::error::ServiceError;
use crate::service::sessions::{self, OpenSession, Opening, RobotMessage, SessionBatch};
use crate::service::{AppState, Call};

/// Messages buffered towards a robot.
const OUTBOUND_BUFFER: usize = 4;

/// One message towards a robot, boxed in the channel: the channel's first
/// block holds 32 slots whatever its capacity, 6 KiB of messages but a
/// quarter of a KiB of boxes, for every idle session.
type Outbound = Box<Result<pb::PatrolResponse, Status>>;

/// Opens a session from its first message.
async fn open_session(
    state: &AppState,
    call: &Call,
    permit: tokio::sync::OwnedSemaphorePermit,
    first: pb::PatrolRequest,
) -> Result<OpenSession, ServiceError> {
    use pb::patrol_request::Message;
    match first.message {
        Some(Message::Start(start)) => {
            let vda5050 = start.orders() == pb::PatrolOrders::Vda5050;
            let opening = Opening::start(start.robot_id, start.window)?;
            let plan = start.plan.unwrap_or_default();
            let (wire, _) = plan_wire(state, &plan, opening.robot_id())?;
            sessions::start(call, state, permit, opening, wire, vda5050).await
        }
        Some(Message::Resume(resume)) => {
            let opening = Opening::resume(resume.robot_id, resume.window)?;
            sessions::resume(call, state, permit, opening, &resume.cursor).await
        }
        Some(Message::Progress(_)) | None => Err(ServiceError::SessionProtocol(
            "the first message of a session must be `start` or `resume`".into(),
        )),
    }
}

/// A robot's message as the session reads it.
fn robot_message(message: Result<pb::PatrolRequest, Status>) -> RobotMessage {
    use pb::patrol_request::Message;
    match message {
        Ok(pb::PatrolRequest {
            message: Some(Message::Progress(p)),
        }) => RobotMessage::Reached(p.reached_index),
        Ok(_) => RobotMessage::Unexpected,
        // The call was cancelled or broke.
        Err(_) => RobotMessage::Gone,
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
) -> Result<Response<BoxStream<pb::PatrolResponse>>, Status> {
    let permit = sessions::admit(state).map_err(Status::from)?;
    let first = inbound.message().await?.ok_or_else(|| {
        Status::from(ServiceError::SessionProtocol(
            "the session ended before its first message".into(),
        ))
    })?;
    let open = open_session(state, call, permit, first)
        .await
        .map_err(Status::from)?;
    // The session's task holds the session, its robot's messages and how
    // its batches are placed through boxes: a few words a session, instead
    // of copies of each in the task's future.
    let placement = Box::new(convert::Placement {
        frame: open.frame(),
        headings: open.headings(),
    });
    let inbound = Box::new(inbound.map(robot_message));
    let open = Box::new(open);
    let (tx, rx) = mpsc::channel::<Outbound>(OUTBOUND_BUFFER);
    let state = state.clone();
    let span = tracing::info_span!("patrol.session", robot_id = %open.robot_id());
    tokio::spawn(
        async move {
            let response = |batch: SessionBatch<'_>| {
                Box::new(Ok(pb::PatrolResponse {
                    batch: Some(placement.batch(batch.waypoints, || batch.following)),
                    cursor: batch.cursor,
                    vda5050_order_updates: batch.order_updates,
                }))
            };
            if let Err(e) = sessions::run(&state, open, inbound, &tx, response).await {
                let _ = tx.send(Box::new(Err(Status::from(e)))).await;
            }
        }
        .instrument(span),
    );
    Ok(Response::new(Box::pin(ReceiverStream::new(rx).map(|m| *m))))
}

//! Per-robot patrol sessions, transport-neutral.
//!
//! A session follows one robot along a plan: it hands out waypoints in
//! batches, never more than `window` ahead of the last waypoint the robot
//! reported reaching, and seals after every batch a cursor from which any
//! replica holding the key continues the plan bit for bit. The server keeps
//! nothing between connections: everything needed to continue is in the
//! cursor.

use std::time::SystemTime;

use patrol_core::{HenonState, Plan, PlanError, PlanState, Waypoint};
use thiserror::Error;

use crate::cursor::{CursorError, KeyRing};
use crate::error::ServiceError;
use crate::wire::StateWire;
use crate::wire::plan::{PlanRequest, ResumeWire};

/// The robot a cursor is sealed for when the request names none.
pub const DEFAULT_ROBOT_ID: &str = "anonymous";

/// The canonical bytes of a plan for a cursor: the request's JSON without
/// where it starts, how long it runs and whom it is for. JSON numbers are
/// written in the shortest form that reads back to the same bits, so the plan
/// a cursor restores is the plan it was sealed from.
pub fn plan_bytes(request: &PlanRequest) -> Vec<u8> {
    let base = PlanRequest {
        count: None,
        laps: None,
        start_index: None,
        resume: None,
        robot_id: None,
        ..request.clone()
    };
    // Serialising plain data with string keys cannot fail.
    serde_json::to_vec(&base).expect("a plan request serialises to JSON")
}

/// Opens a sealed cursor into the plan request it continues (resuming at the
/// cursor's state, with no length set) and the waypoints it had left.
///
/// # Errors
/// [`ServiceError::Cursor`] at `pointer` for a cursor that does not open.
pub fn open_plan_cursor(
    keys: &KeyRing,
    robot_id: &str,
    cursor: &str,
    pointer: &'static str,
    now: SystemTime,
) -> Result<(PlanRequest, Option<u64>), ServiceError> {
    open_session_cursor(keys, robot_id, cursor, pointer, now)
        .map(|(request, remaining, _)| (request, remaining))
}

/// [`open_plan_cursor`], with the progress of the order a session sent
/// when it sent VDA 5050 order updates.
///
/// # Errors
/// [`ServiceError::Cursor`] at `pointer` for a cursor that does not open.
pub fn open_session_cursor(
    keys: &KeyRing,
    robot_id: &str,
    cursor: &str,
    pointer: &'static str,
    now: SystemTime,
) -> Result<(PlanRequest, Option<u64>, Option<OrderProgress>), ServiceError> {
    let opened = SessionCursor::open(keys, robot_id, cursor, now)
        .map_err(|reason| ServiceError::Cursor { pointer, reason })?;
    let mut request: PlanRequest = serde_json::from_slice(&opened.plan).map_err(|e| {
        ServiceError::Internal(format!("an authenticated cursor holds no plan: {e}"))
    })?;
    request.resume = Some(ResumeWire {
        index: opened.state.next_index,
        state: StateWire {
            x: opened.state.henon.x,
            y: opened.state.henon.y,
        },
        cursor: None,
    });
    Ok((request, opened.remaining, opened.orders))
}

/// Seals where a plan continues: the cursor [`SessionCursor::seal`] gives
/// for the same fields, from a borrowed plan.
///
/// # Errors
/// [`ServiceError::Cursor`] at `/robot_id` for an empty or over-long id.
pub fn seal_plan_cursor(
    keys: &KeyRing,
    robot_id: &str,
    plan: &[u8],
    state: PlanState,
    remaining: Option<u64>,
    now: SystemTime,
) -> Result<String, ServiceError> {
    keys.seal_parts(robot_id, &[&payload_header(state, remaining), plan], now)
        .map_err(|reason| ServiceError::Cursor {
            pointer: "/robot_id",
            reason,
        })
}

/// Most waypoints a session may keep unacknowledged ahead of its robot.
pub const MAX_WINDOW: u32 = 65_536;

/// Layout version of a session cursor's payload.
const PAYLOAD_VERSION: u8 = 1;
/// Layout version of a payload that also holds an order's progress: the
/// header, then the progress, then the plan.
const PAYLOAD_VERSION_ORDERS: u8 = 2;
/// version, next index, h.x, h.y, remaining (`u64::MAX` for endless).
const PAYLOAD_HEADER_LEN: usize = 1 + 8 + 8 + 8 + 8;
/// Messages sent, position of the first node held.
const ORDER_PROGRESS_LEN: usize = 8 + 8;

/// The fixed header of a payload: big-endian integers, IEEE bit patterns
/// for the state.
fn payload_header(state: PlanState, remaining: Option<u64>) -> [u8; PAYLOAD_HEADER_LEN] {
    payload_header_versioned(PAYLOAD_VERSION, state, remaining)
}

fn payload_header_versioned(
    version: u8,
    state: PlanState,
    remaining: Option<u64>,
) -> [u8; PAYLOAD_HEADER_LEN] {
    let mut header = [0u8; PAYLOAD_HEADER_LEN];
    header[0] = version;
    header[1..9].copy_from_slice(&state.next_index.to_be_bytes());
    header[9..17].copy_from_slice(&state.henon.x.to_bits().to_be_bytes());
    header[17..25].copy_from_slice(&state.henon.y.to_bits().to_be_bytes());
    header[25..33].copy_from_slice(&remaining.unwrap_or(u64::MAX).to_be_bytes());
    header
}

/// What a sealed session cursor holds: where the plan continues, how much of
/// it is left, and the plan itself in the service's canonical encoding.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionCursor {
    /// The state after the last waypoint handed out.
    pub state: PlanState,
    /// Waypoints left before the session ends; `None` for endless.
    pub remaining: Option<u64>,
    /// The plan request, canonically encoded by the transport layer.
    pub plan: Vec<u8>,
    /// For a session that sends VDA 5050 order updates: how far the order
    /// has gone at `state`. `None` otherwise (and the payload is the one
    /// cursors without orders always had).
    pub orders: Option<OrderProgress>,
}

impl SessionCursor {
    /// The payload bytes: a fixed header (big-endian integers, IEEE bit
    /// patterns for the state), the order's progress when there is one,
    /// then the plan bytes.
    pub fn encode(&self) -> Vec<u8> {
        let (head, len) = self.head();
        let mut bytes = Vec::with_capacity(len + self.plan.len());
        bytes.extend_from_slice(&head[..len]);
        bytes.extend_from_slice(&self.plan);
        bytes
    }

    /// The payload's bytes before the plan, and how many there are: the
    /// fixed header, then the order's progress when there is one.
    fn head(&self) -> ([u8; PAYLOAD_HEADER_LEN + ORDER_PROGRESS_LEN], usize) {
        let mut head = [0u8; PAYLOAD_HEADER_LEN + ORDER_PROGRESS_LEN];
        match self.orders {
            None => {
                head[..PAYLOAD_HEADER_LEN]
                    .copy_from_slice(&payload_header(self.state, self.remaining));
                (head, PAYLOAD_HEADER_LEN)
            }
            Some(progress) => {
                head[..PAYLOAD_HEADER_LEN].copy_from_slice(&payload_header_versioned(
                    PAYLOAD_VERSION_ORDERS,
                    self.state,
                    self.remaining,
                ));
                head[PAYLOAD_HEADER_LEN..PAYLOAD_HEADER_LEN + 8]
                    .copy_from_slice(&progress.sent.to_be_bytes());
                head[PAYLOAD_HEADER_LEN + 8..].copy_from_slice(&progress.position.to_be_bytes());
                (head, head.len())
            }
        }
    }

    /// Reads payload bytes written by [`SessionCursor::encode`].
    pub fn decode(bytes: &[u8]) -> Result<Self, CursorError> {
        if bytes.len() < PAYLOAD_HEADER_LEN {
            return Err(CursorError::Malformed("payload too short"));
        }
        let with_orders = match bytes[0] {
            PAYLOAD_VERSION => false,
            PAYLOAD_VERSION_ORDERS if bytes.len() >= PAYLOAD_HEADER_LEN + ORDER_PROGRESS_LEN => {
                true
            }
            PAYLOAD_VERSION_ORDERS => return Err(CursorError::Malformed("payload too short")),
            _ => return Err(CursorError::Malformed("unknown payload version")),
        };
        let word =
            |i: usize| u64::from_be_bytes(bytes[1 + 8 * i..9 + 8 * i].try_into().expect("8 bytes"));
        let remaining = match word(3) {
            u64::MAX => None,
            n => Some(n),
        };
        let (orders, plan) = if with_orders {
            let progress = OrderProgress {
                sent: word(4),
                position: word(5),
            };
            (
                Some(progress),
                &bytes[PAYLOAD_HEADER_LEN + ORDER_PROGRESS_LEN..],
            )
        } else {
            (None, &bytes[PAYLOAD_HEADER_LEN..])
        };
        Ok(Self {
            state: PlanState {
                next_index: word(0),
                henon: HenonState::new(f64::from_bits(word(1)), f64::from_bits(word(2))),
            },
            remaining,
            plan: plan.to_vec(),
            orders,
        })
    }

    /// Seals the cursor for `robot_id`.
    pub fn seal(
        &self,
        keys: &KeyRing,
        robot_id: &str,
        now: SystemTime,
    ) -> Result<String, CursorError> {
        let (head, len) = self.head();
        keys.seal_parts(robot_id, &[&head[..len], &self.plan], now)
    }

    /// Opens a cursor sealed for `robot_id`.
    pub fn open(
        keys: &KeyRing,
        robot_id: &str,
        cursor: &str,
        now: SystemTime,
    ) -> Result<Self, CursorError> {
        Self::decode(&keys.open(robot_id, cursor, now)?)
    }
}

/// How far a session's VDA 5050 order has gone: what its order updates
/// continue from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OrderProgress {
    /// Messages sent so far: the next `headerId` and `orderUpdateId`.
    pub sent: u64,
    /// k of the first node still held (the stitching node once an update
    /// has been sent): its `sequenceId` is 2k.
    pub position: u64,
}

/// Why a robot's progress report was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ProgressError {
    /// The robot reports a waypoint it was never sent.
    #[error("reached_index {reached} has not been sent yet: {}", match last_sent {
        Some(last) => format!("the last waypoint sent is {last}"),
        None => "no waypoint has been sent".to_owned(),
    })]
    NotYetSent {
        /// The index reported.
        reached: u64,
        /// The last index sent, if any.
        last_sent: Option<u64>,
    },
}

/// Where a session can resume: a plan state and the waypoints left from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resumption {
    /// The state before the next waypoint.
    pub state: PlanState,
    /// Waypoints left from there; `None` for endless.
    pub remaining: Option<u64>,
}

/// One robot's session.
#[derive(Debug)]
pub struct Session {
    plan_bytes: Vec<u8>,
    planner: patrol_core::Planner,
    window: u64,
    /// Index of the first waypoint the robot has not yet reported reaching.
    acknowledged: u64,
    /// Waypoints left to hand out; `None` for endless.
    remaining: Option<u64>,
}

impl Session {
    /// A session on `plan` from `cursor.state` (the plan's own state for a
    /// new session), keeping at most `window` waypoints ahead of the robot.
    ///
    /// `plan` must be the plan that `cursor.plan` encodes.
    pub fn new(plan: &Plan, cursor: SessionCursor, window: u32) -> Self {
        let start = cursor.state;
        Self {
            plan_bytes: cursor.plan,
            planner: plan.waypoints_from(start),
            window: u64::from(window.clamp(1, MAX_WINDOW)),
            acknowledged: start.next_index,
            remaining: cursor.remaining,
        }
    }

    /// Index of the next waypoint to hand out.
    pub fn next_index(&self) -> u64 {
        self.planner.state().next_index
    }

    /// Whether every waypoint of a finite session has been handed out.
    pub fn is_finished(&self) -> bool {
        self.remaining == Some(0)
    }

    /// How many waypoints may be handed out now without running more than
    /// `window` ahead of the robot.
    pub fn allowance(&self) -> u64 {
        let in_flight = self.next_index() - self.acknowledged;
        let room = self.window.saturating_sub(in_flight);
        match self.remaining {
            Some(left) => room.min(left),
            None => room,
        }
    }

    /// Records that the robot reached waypoint `reached`. Reports older than
    /// an earlier one change nothing.
    pub fn reached(&mut self, reached: u64) -> Result<(), ProgressError> {
        let next = self.next_index();
        if reached >= next {
            return Err(ProgressError::NotYetSent {
                reached,
                last_sent: next.checked_sub(1),
            });
        }
        self.acknowledged = self.acknowledged.max(reached + 1);
        Ok(())
    }

    /// Hands out up to `max` waypoints within the allowance, and the cursor
    /// (unsealed) continuing after them.
    pub fn next_batch(&mut self, max: u64) -> Result<(Vec<Waypoint>, SessionCursor), PlanError> {
        self.next_batch_with(max, |_, _| {})
    }

    /// [`Session::next_batch`], calling `each` with every waypoint handed
    /// out and the cursor that resumes at it (the state before it, the
    /// waypoints left from it), without the plan bytes.
    ///
    /// # Errors
    /// The plan's error where it can go no further.
    pub fn next_batch_with(
        &mut self,
        max: u64,
        mut each: impl FnMut(Waypoint, Resumption),
    ) -> Result<(Vec<Waypoint>, SessionCursor), PlanError> {
        let n = self.allowance().min(max);
        let mut batch = Vec::with_capacity(n as usize);
        for _ in 0..n {
            let at = Resumption {
                state: self.planner.state(),
                remaining: self.remaining,
            };
            let Some(waypoint) = self.planner.next() else {
                break;
            };
            let waypoint = waypoint?;
            if let Some(left) = self.remaining.as_mut() {
                *left -= 1;
            }
            batch.push(waypoint);
            each(waypoint, at);
        }
        Ok((batch, self.cursor()))
    }

    /// The waypoint after the last one handed out, without handing it out:
    /// the one the last waypoint's heading faces. `None` where the plan can
    /// go no further.
    pub fn following(&self) -> Option<Waypoint> {
        self.planner.following()
    }

    /// The cursor resuming at `at`, with the order's progress there.
    pub fn cursor_at(&self, at: Resumption, orders: Option<OrderProgress>) -> SessionCursor {
        SessionCursor {
            state: at.state,
            remaining: at.remaining,
            plan: self.plan_bytes.clone(),
            orders,
        }
    }

    /// The cursor continuing after the last waypoint handed out.
    pub fn cursor(&self) -> SessionCursor {
        SessionCursor {
            state: self.planner.state(),
            remaining: self.remaining,
            plan: self.plan_bytes.clone(),
            orders: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;
    use patrol_core::contour::{Circle, Contour, Direction, Sampling};
    use patrol_core::{ChaosSpec, HenonParams, Vicinity};
    use std::time::{Duration, UNIX_EPOCH};

    fn plan() -> Plan {
        let circle =
            Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap();
        Plan::new(
            Contour::Circle(circle).sample(Sampling::Count(40)).unwrap(),
            Vicinity::NONE,
            ChaosSpec::new(HenonParams::CLASSICAL, HenonState::new(0.1, 0.1)).unwrap(),
        )
    }

    fn fresh(plan: &Plan, remaining: Option<u64>) -> SessionCursor {
        SessionCursor {
            state: plan.initial_state(),
            remaining,
            plan: b"plan".to_vec(),
            orders: None,
        }
    }

    #[test]
    fn payload_round_trips_bit_for_bit() {
        let c = SessionCursor {
            state: PlanState {
                next_index: 123_456_789,
                henon: HenonState::new(-0.0, f64::from_bits(0x3fb9_9999_9999_999a)),
            },
            remaining: Some(7),
            plan: vec![1, 2, 3],
            orders: None,
        };
        let back = SessionCursor::decode(&c.encode()).unwrap();
        assert_eq!(back.state.henon.x.to_bits(), (-0.0f64).to_bits());
        assert_eq!(back, c);
        let endless = SessionCursor {
            remaining: None,
            ..c.clone()
        };
        assert_eq!(SessionCursor::decode(&endless.encode()).unwrap(), endless);
        assert!(SessionCursor::decode(&[1, 2]).is_err());
        let ordered = SessionCursor {
            orders: Some(OrderProgress {
                sent: 3,
                position: 47,
            }),
            ..c
        };
        let bytes = ordered.encode();
        assert_eq!(bytes[0], PAYLOAD_VERSION_ORDERS);
        assert_eq!(SessionCursor::decode(&bytes).unwrap(), ordered);
        // A version-2 payload cut inside its progress is refused.
        assert!(SessionCursor::decode(&bytes[..PAYLOAD_HEADER_LEN + 4]).is_err());
    }

    /// The exact text of a sealed session cursor.
    #[test]
    fn sealed_session_cursor_is_pinned() {
        let keys = KeyRing::new(vec![(1, [9; 32])], None).unwrap();
        let now = UNIX_EPOCH + Duration::from_secs(1_000);
        let state = PlanState {
            next_index: 1_234,
            henon: HenonState::new(0.25, -0.125),
        };
        let plan = br#"{"contour":{"type":"circle","radius":5}}"#.to_vec();
        let sealed = seal_plan_cursor(&keys, "robot-1", &plan, state, Some(66), now).unwrap();
        assert_eq!(
            sealed,
            "AQAAAAEAAAAAAAAAAJjQpWJZTULHe_N1EplNdEaHeuQF2O8xutvgBmJNkVLtyyHktQQ_AeYD4i2BTS-26ti4_hrY4LnWMRMMTeurKpCWal1-dFAs94r1OYYKyzDTA5NU23tS2Ik4Uw7OTWWlsaG88wXImz0AJ2nStfu-mFUq"
        );
        let cursor = SessionCursor {
            state,
            remaining: Some(66),
            plan,
            orders: None,
        };
        assert_eq!(cursor.seal(&keys, "robot-1", now).unwrap(), sealed);
        assert_eq!(keys.seal("robot-1", &cursor.encode(), now).unwrap(), sealed);
        assert_eq!(
            SessionCursor::open(&keys, "robot-1", &sealed, now).unwrap(),
            cursor
        );
    }

    #[test]
    fn never_runs_more_than_the_window_ahead() {
        let plan = plan();
        let mut s = Session::new(&plan, fresh(&plan, None), 10);
        let (batch, _) = s.next_batch(64).unwrap();
        assert_eq!(batch.len(), 10);
        assert_eq!(s.allowance(), 0);
        assert!(s.next_batch(64).unwrap().0.is_empty());
        s.reached(3).unwrap();
        assert_eq!(s.allowance(), 4);
        let (batch, _) = s.next_batch(64).unwrap();
        assert_eq!(batch.first().unwrap().index, 10);
        assert_eq!(batch.len(), 4);
        // Stale reports change nothing; unsent ones are refused.
        s.reached(1).unwrap();
        assert_eq!(s.allowance(), 0);
        assert_eq!(
            s.reached(14),
            Err(ProgressError::NotYetSent {
                reached: 14,
                last_sent: Some(13)
            })
        );
    }

    #[test]
    fn finite_sessions_end() {
        let plan = plan();
        let mut s = Session::new(&plan, fresh(&plan, Some(5)), 100);
        let (batch, cursor) = s.next_batch(64).unwrap();
        assert_eq!(batch.len(), 5);
        assert!(s.is_finished());
        assert_eq!(cursor.remaining, Some(0));
    }

    #[test]
    fn resumed_session_continues_bit_identically() {
        let plan = plan();
        let keys = KeyRing::new(vec![(1, [9; 32])], None).unwrap();
        let now = UNIX_EPOCH + Duration::from_secs(1_000);
        let uninterrupted: Vec<Waypoint> = plan.waypoints().take(50).map(Result::unwrap).collect();

        let mut first = Session::new(&plan, fresh(&plan, Some(50)), 8);
        let mut received = Vec::new();
        let mut sealed = String::new();
        while received.len() < 20 {
            let (batch, cursor) = first.next_batch(3).unwrap();
            if let Some(last) = batch.last() {
                first.reached(last.index).unwrap();
            }
            received.extend(batch);
            sealed = cursor.seal(&keys, "robot-1", now).unwrap();
        }
        let opened = SessionCursor::open(&keys, "robot-1", &sealed, now).unwrap();
        assert_eq!(opened.plan, b"plan");
        let mut second = Session::new(&plan, opened, 8);
        while !second.is_finished() {
            let (batch, _) = second.next_batch(5).unwrap();
            second.reached(batch.last().unwrap().index).unwrap();
            received.extend(batch);
        }
        assert_eq!(received.len(), 50);
        for (a, b) in uninterrupted.iter().zip(&received) {
            assert_eq!(
                (a.index, a.x.to_bits(), a.y.to_bits()),
                (b.index, b.x.to_bits(), b.y.to_bits())
            );
        }
        assert!(SessionCursor::open(&keys, "robot-2", &sealed, now).is_err());
    }
}

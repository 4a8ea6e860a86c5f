//! A validated fleet request, and the finite plans computed from it.
//!
//! A fleet is k single-robot plans on one contour ([`patrol_core::fleet`]):
//! robot `id`'s plan is the one `POST /v1/plans` gives for
//! [`FleetRobot::request`] (the fleet's request with the robot's derived
//! seed or secret and its `start_index`), bit for bit.

use std::collections::HashSet;
use std::sync::Arc;

use patrol_core::analysis::containment_of;
use patrol_core::fleet::{
    FleetPlanner, MAX_ROBOT_ID_BYTES, MAX_ROBOTS, default_offset, robot_chaos, robot_secret,
    start_index,
};
use patrol_core::{HenonState, Plan, PlanState, Waypoint};

use super::plan::{Finiteness, Length, PlanOutput, PlanSpec};
use super::{Limits, Problems, chaos_error};
use crate::error::ServiceError;
use crate::render::export::ExportOptions;
use crate::wire::fleet::FleetPlanRequest;
use crate::wire::plan::PlanRequest;
use crate::wire::{ChaosWire, SecretHex, SecretWire, SeedWire, StateWire};

/// A fleet request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct FleetSpec {
    /// What the robots share: contour, vicinity, frame, length, headings;
    /// its plan carries the fleet's own generator, which no robot follows.
    pub shared: PlanSpec,
    /// The robots, in the order of the request.
    pub robots: Vec<FleetRobot>,
    /// The robot a one-robot export is for (`export.robot`), and its
    /// export names (`serial_number` its id unless one is given).
    pub export: Option<(usize, ExportOptions)>,
}

/// One robot of a fleet.
#[derive(Debug, Clone)]
pub struct FleetRobot {
    /// The robot's id.
    pub id: String,
    /// Arc length of its first sample, metres.
    pub offset: f64,
    /// Its plan: the shared contour and vicinity, its derived generator.
    pub plan: Plan,
    /// Where its plan starts (index `start_index`).
    pub start: PlanState,
    /// Its derived seed, in the paper's mode.
    pub seed: Option<HenonState>,
    /// The single-robot plan request whose plan this robot's is: what its
    /// cursors seal.
    pub request: PlanRequest,
}

impl FleetSpec {
    /// Parses a request against the service limits, reporting every invalid
    /// input with its JSON pointer: the shared members as a plan's, the
    /// robots at `/robots/{i}/id` and `/robots/{i}/offset`.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(
        req: &FleetPlanRequest,
        limits: &Limits,
        finiteness: Finiteness,
    ) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        check_robots(req, &mut problems);
        let template = req.shared_plan();
        let shared = match PlanSpec::parse(&template, limits, finiteness) {
            Ok(spec) => Some(spec),
            Err(ServiceError::Invalid(errors)) => {
                problems.part("", Err::<(), _>(errors));
                None
            }
            Err(other) => return Err(other),
        };
        if let Some(shared) = &shared {
            let k = req.robots.len() as u64;
            if let Length::Count(n) = shared.length
                && k > 0
                && n.saturating_mul(k) > limits.max_count
            {
                problems.push(
                    if req.count.is_some() { "/count" } else { "/laps" },
                    format!(
                        "{k} robots of {n} waypoints are {} waypoints; a fleet plan holds at most {} (the configured `max_count`)",
                        n.saturating_mul(k),
                        limits.max_count
                    ),
                );
            }
            let perimeter = shared.plan.contour().perimeter();
            for (i, robot) in req.robots.iter().enumerate() {
                if let Some(offset) = robot.offset
                    && !(offset.is_finite() && (0.0..perimeter).contains(&offset))
                {
                    problems.push(
                        format!("/robots/{i}/offset"),
                        format!(
                            "offset = {offset} is outside [0, L): the contour's perimeter L is {perimeter} m"
                        ),
                    );
                }
            }
        }
        let Some(shared) = shared else {
            return problems.finish(None);
        };
        if !problems.is_empty() {
            return problems.finish(None);
        }
        let export = match req.export.as_ref().and_then(|e| e.robot.as_deref()) {
            None => None,
            Some(id) => {
                let Some(i) = req.robots.iter().position(|r| r.id == id) else {
                    return Err(ServiceError::invalid(
                        "/export/robot",
                        format!(
                            "the fleet has no robot {id:?}: export.robot names one of robots[].id"
                        ),
                    ));
                };
                let mut options = shared.export.clone();
                if req
                    .export
                    .as_ref()
                    .is_some_and(|e| e.serial_number.is_none())
                {
                    options.serial_number = id.to_owned();
                }
                Some((i, options))
            }
        };
        let robots = robots(req, &template, &shared, limits)?;
        Ok(Self {
            shared,
            robots,
            export,
        })
    }

    /// Computes every robot's finite plan, stepping the robots' orbits side
    /// by side. CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] at `/chaos` if a non-classical orbit leaves
    /// the region it was validated in; [`ServiceError::Internal`] for an
    /// endless spec.
    pub fn compute(&self) -> Result<Vec<PlanOutput>, ServiceError> {
        let Length::Count(count) = self.shared.length else {
            return Err(ServiceError::Internal(
                "compute called on an endless fleet".into(),
            ));
        };
        let mut fleet = FleetPlanner::new(
            self.robots
                .iter()
                .map(|r| r.plan.waypoints_from(r.start))
                .collect(),
        );
        let mut rows: Vec<Vec<Waypoint>> = vec![Vec::new(); self.robots.len()];
        fleet
            .fill(count as usize, &mut rows)
            .map_err(|(robot, e)| {
                ServiceError::invalid("/chaos", format!("robot {}: {e}", self.robots[robot].id))
            })?;
        rows.into_iter()
            .zip(fleet.planners())
            .zip(&self.robots)
            .map(|((waypoints, planner), robot)| {
                let containment = containment_of(&robot.plan, &self.shared.curve, &waypoints)
                    .map_err(|e| ServiceError::Internal(format!("containment settings: {e}")))?;
                Ok(PlanOutput {
                    waypoints,
                    containment,
                    next: planner.state(),
                    following: planner.following(),
                    cursor: None,
                })
            })
            .collect()
    }
}

/// The number of robots, their ids and their offsets' form.
fn check_robots(req: &FleetPlanRequest, problems: &mut Problems) {
    let k = req.robots.len();
    if k == 0 || k > MAX_ROBOTS {
        problems.push(
            "/robots",
            format!("a fleet has 1 to {MAX_ROBOTS} robots, not {k}"),
        );
    }
    let mut seen = HashSet::with_capacity(k);
    for (i, robot) in req.robots.iter().enumerate() {
        if robot.id.is_empty() || robot.id.len() > MAX_ROBOT_ID_BYTES {
            problems.push(
                format!("/robots/{i}/id"),
                format!(
                    "a robot id is 1 to {MAX_ROBOT_ID_BYTES} bytes, not {}",
                    robot.id.len()
                ),
            );
        } else if !seen.insert(robot.id.as_str()) {
            let first = req
                .robots
                .iter()
                .position(|r| r.id == robot.id)
                .unwrap_or_default();
            problems.push(
                format!("/robots/{i}/id"),
                format!(
                    "robot id {:?} is already robot {first}'s: ids are distinct within a fleet",
                    robot.id
                ),
            );
        }
    }
}

/// Each robot's derived generator, start and single-robot request.
fn robots(
    req: &FleetPlanRequest,
    template: &PlanRequest,
    shared: &PlanSpec,
    limits: &Limits,
) -> Result<Vec<FleetRobot>, ServiceError> {
    let contour = shared.plan.shared_contour();
    let k = req.robots.len();
    let fleet_chaos = shared.plan.chaos();
    req.robots
        .iter()
        .enumerate()
        .map(|(i, robot)| {
            let chaos = robot_chaos(fleet_chaos, &robot.id, &limits.seeds).map_err(|e| {
                let error = chaos_error(&e);
                ServiceError::invalid(
                    format!("/robots/{i}/id"),
                    format!(
                        "this robot's seed, derived from the fleet's and its id, {}",
                        error.detail
                    ),
                )
            })?;
            let offset = robot
                .offset
                .unwrap_or_else(|| default_offset(contour, i, k));
            let first = start_index(contour, offset);
            let plan = Plan::new(Arc::clone(contour), shared.plan.vicinity(), chaos);
            let start = plan
                .state_at(first)
                .map_err(|e| ServiceError::Internal(format!("a robot's start: {e}")))?;
            let seed = plan.reseed_every().is_none().then(|| plan.chaos().seed());
            let request = robot_request(template, fleet_chaos, &robot.id, seed, first);
            Ok(FleetRobot {
                id: robot.id.clone(),
                offset: contour.samples()[first as usize].arc_position,
                plan,
                start,
                seed,
                request,
            })
        })
        .collect()
}

/// The single-robot request of robot `id`: the fleet's, seeded with the
/// robot's `seed` (paper's mode) or keyed with its derived secret, from
/// `start_index`, for `id`.
fn robot_request(
    template: &PlanRequest,
    fleet_chaos: &patrol_core::ChaosSpec,
    id: &str,
    seed: Option<HenonState>,
    start_index: u64,
) -> PlanRequest {
    let params = fleet_chaos.params();
    let (seed, reseed_every) = match (fleet_chaos.reseeding(), seed) {
        (Some(reseeding), _) => (
            SeedWire::Secret(SecretWire {
                secret: SecretHex(hex(robot_secret(reseeding.secret(), id).expose())),
            }),
            Some(u64::from(reseeding.every())),
        ),
        (None, Some(seed)) => (
            SeedWire::State(StateWire {
                x: seed.x,
                y: seed.y,
            }),
            None,
        ),
        (None, None) => unreachable!("a robot in the paper's mode has a seed"),
    };
    PlanRequest {
        chaos: Some(ChaosWire {
            a: Some(params.a),
            b: Some(params.b),
            seed: Some(seed),
            reseed_every,
        }),
        start_index: Some(start_index),
        robot_id: Some(id.to_owned()),
        ..template.clone()
    }
}

/// Lower-case hex digits of `bytes`.
fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut text = String::with_capacity(2 * bytes.len());
    for b in bytes {
        text.push(DIGITS[(b >> 4) as usize] as char);
        text.push(DIGITS[(b & 15) as usize] as char);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::json::parse_json;

    fn parse(json: &str) -> Result<FleetSpec, ServiceError> {
        let req: FleetPlanRequest = parse_json(json.as_bytes()).unwrap();
        FleetSpec::parse(&req, &Limits::default(), Finiteness::Finite)
    }

    fn pointers(e: ServiceError) -> Vec<String> {
        match e {
            ServiceError::Invalid(errors) => errors.into_iter().map(|e| e.pointer).collect(),
            other => panic!("{other:?}"),
        }
    }

    const CIRCLE: &str =
        r#""contour":{"type":"circle","radius":5},"samples":40,"vicinity":{"diameter":1.6}"#;

    #[test]
    fn robots_are_spread_and_each_is_its_single_robot_plan() {
        let spec = parse(&format!(
            r#"{{{CIRCLE},"robots":[{{"id":"a"}},{{"id":"b"}},{{"id":"c"}},{{"id":"d","offset":1.0}}],"count":50}}"#
        ))
        .unwrap();
        let starts: Vec<u64> = spec.robots.iter().map(|r| r.start.next_index).collect();
        // 40 samples, 4 robots: 0, 10, 20, and the sample nearest 1 m
        // (0.785 m apart).
        assert_eq!(starts, [0, 10, 20, 1]);
        let outputs = spec.compute().unwrap();
        for (robot, out) in spec.robots.iter().zip(&outputs) {
            let single = PlanSpec::parse(&robot.request, &Limits::default(), Finiteness::Finite)
                .unwrap()
                .compute()
                .unwrap();
            assert_eq!(out.waypoints, single.waypoints, "robot {}", robot.id);
            assert_eq!(out.next, single.next);
            assert_eq!(out.containment, single.containment);
        }
    }

    #[test]
    fn keyed_robots_are_their_single_robot_plans() {
        let spec = parse(&format!(
            r#"{{{CIRCLE},"chaos":{{"seed":{{"secret":"5a1e2f9c7b3d8e4a6c0f1b2d3e4f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4c5"}},"reseed_every":8}},"robots":[{{"id":"a"}},{{"id":"b"}}],"count":40}}"#
        ))
        .unwrap();
        assert!(spec.robots.iter().all(|r| r.seed.is_none()));
        let outputs = spec.compute().unwrap();
        for (robot, out) in spec.robots.iter().zip(&outputs) {
            let single = PlanSpec::parse(&robot.request, &Limits::default(), Finiteness::Finite)
                .unwrap()
                .compute()
                .unwrap();
            assert_eq!(out.waypoints, single.waypoints);
        }
        assert_ne!(outputs[0].waypoints[0].x, outputs[1].waypoints[0].x);
    }

    #[test]
    fn bad_fleets_are_refused_at_the_field() {
        let robots = |list: &str| format!(r#"{{{CIRCLE},"robots":[{list}],"count":10}}"#);
        assert_eq!(pointers(parse(&robots("")).err().unwrap()), ["/robots"]);
        let many: Vec<String> = (0..65).map(|i| format!(r#"{{"id":"r{i}"}}"#)).collect();
        assert_eq!(
            pointers(parse(&robots(&many.join(","))).err().unwrap()),
            ["/robots"]
        );
        assert_eq!(
            pointers(
                parse(&robots(r#"{"id":"a"},{"id":"b"},{"id":"a"}"#))
                    .err()
                    .unwrap()
            ),
            ["/robots/2/id"]
        );
        assert_eq!(
            pointers(parse(&robots(r#"{"id":""}"#)).err().unwrap()),
            ["/robots/0/id"]
        );
        // The perimeter is 10π ≈ 31.4 m.
        assert_eq!(
            pointers(
                parse(&robots(
                    r#"{"id":"a","offset":-0.5},{"id":"b","offset":31.5},{"id":"c","offset":31.4}"#
                ))
                .err()
                .unwrap()
            ),
            ["/robots/0/offset", "/robots/1/offset"]
        );
        // Shared members keep a plan's pointers, reported with the robots'.
        let e = parse(r#"{"contour":{"type":"circle","radius":-5},"robots":[{"id":"a"},{"id":"a"}],"count":10}"#)
            .err()
            .unwrap();
        let p = pointers(e);
        assert!(p.contains(&"/robots/1/id".to_owned()), "{p:?}");
        assert!(p.contains(&"/contour/radius".to_owned()), "{p:?}");
        // count × robots over max_count.
        let max = Limits::default().max_count;
        let e = parse(&format!(
            r#"{{{CIRCLE},"robots":[{{"id":"a"}},{{"id":"b"}}],"count":{max}}}"#
        ))
        .err()
        .unwrap();
        assert_eq!(pointers(e), ["/count"]);
    }
}

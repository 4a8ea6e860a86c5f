//! A validated plan request, and the finite plan computed from it.

use patrol_core::analysis::{Containment, containment_of};
use patrol_core::contour::Contour;
use patrol_core::{ChaosSpec, HenonState, Plan, PlanState, Waypoint, trapping};

use super::{Limits, MAX_INDEX, Problems, chaos_spec, export_options, placed_geometry};
use crate::error::ServiceError;
use crate::geo::LocalFrame;
use crate::render::export::ExportOptions;
use crate::wire::plan::PlanRequest;

/// How many waypoints a plan yields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Length {
    /// Exactly this many (at least one).
    Count(u64),
    /// Until the client stops reading (streams only).
    Endless,
}

/// A plan request that cannot be invalid.
#[derive(Debug, Clone)]
pub struct PlanSpec {
    /// The contour curve (for containment and drawing).
    pub curve: Contour,
    /// The plan: sampled contour, vicinity, chaos.
    pub plan: Plan,
    /// Where the plan starts.
    pub start: PlanState,
    /// How many waypoints.
    pub length: Length,
    /// Where the local frame lies on the Earth: set for a contour in
    /// WGS 84, or a request with an `origin`.
    pub frame: Option<LocalFrame>,
    /// How exports name frames, maps, orders and vehicles.
    pub export: ExportOptions,
    /// Whether the JSON plan gives each waypoint its heading.
    pub headings: bool,
}

/// Whether a plan may be endless.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Finiteness {
    /// A count or laps is required (`POST /v1/plans`).
    Finite,
    /// Without count or laps the plan never ends (`POST /v1/plans/stream`).
    MayBeEndless,
}

impl PlanSpec {
    /// Parses a request against the service limits, reporting every invalid
    /// input with its JSON pointer.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`].
    pub fn parse(
        req: &PlanRequest,
        limits: &Limits,
        finiteness: Finiteness,
    ) -> Result<Self, ServiceError> {
        let mut problems = Problems::default();
        let geometry = placed_geometry(
            &req.contour,
            req.origin,
            req.samples,
            req.spacing,
            req.vicinity.as_ref(),
            limits,
            &mut problems,
        );
        let chaos = problems.part("/chaos", chaos_spec(req.chaos.as_ref(), limits));
        // Each member is checked as far as the others allow, so one answer
        // lists every invalid member.
        let p = geometry
            .as_ref()
            .map(|(_, sampled, _, _)| sampled.len() as u64);
        let export = export_options(req.export.as_ref(), req.robot_id.as_deref(), &mut problems);
        let length = parse_length(req, p, limits, finiteness, &mut problems);
        let start = parse_start(req, chaos.as_ref(), limits, &mut problems);
        let first_index = match start {
            Some(Start::Resume(state)) => Some(state.next_index),
            Some(Start::Index(index)) => Some(index),
            None => None,
        };
        if let (Some(Length::Count(n)), Some(first)) = (length, first_index) {
            if first.saturating_add(n) > MAX_INDEX {
                problems.push(
                    "/count",
                    format!("the plan would pass the largest index {MAX_INDEX}"),
                );
            }
        }
        let (Some((curve, sampled, vicinity, frame)), Some(chaos), Some(length), Some(start)) =
            (geometry, chaos, length, start)
        else {
            return problems.finish(None);
        };
        if !problems.is_empty() {
            return problems.finish(None);
        }
        let plan = Plan::new(sampled, vicinity, chaos);
        let start = match start {
            Start::Resume(state) => state,
            // Within `max_iterations`, checked above; the core's own limit
            // is larger.
            Start::Index(index) => plan
                .state_at(index)
                .map_err(|e| ServiceError::invalid("/start_index", e.to_string()))?,
        };
        Ok(Self {
            curve,
            plan,
            start,
            length,
            frame,
            export,
            headings: req.headings.unwrap_or(false),
        })
    }

    /// Computes a finite plan: its waypoints, containment figures and where
    /// to continue. CPU-bound: call it off the async threads.
    ///
    /// # Errors
    /// [`ServiceError::Invalid`] at `/chaos` if a non-classical orbit leaves
    /// the region it was validated in (no waypoint outside the vicinity is
    /// ever returned); [`ServiceError::Internal`] for an endless spec.
    pub fn compute(&self) -> Result<PlanOutput, ServiceError> {
        let Length::Count(count) = self.length else {
            return Err(ServiceError::Internal(
                "compute called on an endless plan".into(),
            ));
        };
        let mut planner = self.plan.waypoints_from(self.start);
        let mut waypoints = Vec::with_capacity(count as usize);
        planner
            .extend_into(count as usize, &mut waypoints)
            .map_err(|e| ServiceError::invalid("/chaos", e.to_string()))?;
        // Measured on the waypoints just computed, not on a second pass.
        let containment = containment_of(&self.plan, &self.curve, &waypoints)
            .map_err(|e| ServiceError::Internal(format!("containment settings: {e}")))?;
        let next = planner.state();
        // Without one, the last heading repeats the one before.
        let following = planner.following();
        Ok(PlanOutput {
            waypoints,
            containment,
            next,
            following,
            cursor: None,
        })
    }
}

/// Most polygon vertices of a light plan.
const LIGHT_MAX_VERTICES: usize = 64;
/// Most samples per lap of a light plan.
const LIGHT_MAX_SAMPLES: u64 = 256;
/// Most waypoints of a light plan.
const LIGHT_MAX_WAYPOINTS: u64 = 1_000;
/// Largest `start_index` of a light plan (the seek iterates from the seed).
const LIGHT_MAX_START_INDEX: u64 = 4_096;

/// Whether `req` is light: cheap enough, whatever its other members, to
/// compute on the async thread that received it rather than on the blocking
/// pool: a circle, or a polygon of at most [`LIGHT_MAX_VERTICES`] vertices
/// (a spline's arc-length sampling and its distance to each waypoint cost
/// far more), at most [`LIGHT_MAX_SAMPLES`] samples given by `samples` (a
/// `spacing` is only resolved into a count once the contour is measured), at
/// most [`LIGHT_MAX_WAYPOINTS`] waypoints and a `start_index` of at most
/// [`LIGHT_MAX_START_INDEX`]. With the seed's validation
/// ([`patrol_core::chaos::VALIDATION_STEPS`] map steps), the containment
/// figures, the cursor and the JSON, the heaviest such plan takes about
/// 0.2 ms (`cargo bench --bench plan_request`). Invalid requests may be
/// light: they fail fast.
pub fn is_light(req: &PlanRequest) -> bool {
    use crate::wire::ContourWire;
    let vertices = match &req.contour {
        ContourWire::Circle(c) if c.crs.is_local() => 0,
        ContourWire::Polygon(p) if p.crs.is_local() => p.vertices.len(),
        // Geographic contours are projected and checked for simplicity.
        _ => return false,
    };
    let (Some(samples), None) = (req.samples, req.spacing) else {
        return false;
    };
    let waypoints = match (req.count, req.laps) {
        (Some(n), None) => n,
        (None, Some(laps)) => laps.saturating_mul(samples),
        _ => return false,
    };
    vertices <= LIGHT_MAX_VERTICES
        && samples <= LIGHT_MAX_SAMPLES
        && waypoints <= LIGHT_MAX_WAYPOINTS
        && req.start_index.unwrap_or(0) <= LIGHT_MAX_START_INDEX
}

/// Where a plan starts, before the plan is built.
#[derive(Debug, Clone, Copy)]
enum Start {
    /// A state to continue from (the seed, or a `resume`).
    Resume(PlanState),
    /// An index to seek to from the seed.
    Index(u64),
}

/// `count` or `laps` (`p` is the samples per lap, when the contour is valid).
fn parse_length(
    req: &PlanRequest,
    p: Option<u64>,
    limits: &Limits,
    finiteness: Finiteness,
    problems: &mut Problems,
) -> Option<Length> {
    match (req.count, req.laps) {
        (Some(_), Some(_)) => {
            problems.push("/laps", "give either `count` or `laps`, not both");
            None
        }
        (Some(n), None) => check_count(n, "/count", "count", limits, problems),
        (None, Some(0)) => {
            problems.push("/laps", "laps must be at least 1");
            None
        }
        (None, Some(laps)) => {
            let p = p?;
            match laps.checked_mul(p) {
                Some(n) => check_count(n, "/laps", "laps × samples", limits, problems),
                None => {
                    problems.push(
                        "/laps",
                        format!(
                            "laps = {laps} is out of range: expected 1 to {} laps of {p} samples",
                            (limits.max_count / p).max(1)
                        ),
                    );
                    None
                }
            }
        }
        (None, None) => match finiteness {
            Finiteness::MayBeEndless => Some(Length::Endless),
            Finiteness::Finite => {
                problems.push(
                    "/count",
                    "missing field `count`: give the number of waypoints, or `laps`",
                );
                None
            }
        },
    }
}

/// `resume` or `start_index` (`chaos` is the generator, when valid).
fn parse_start(
    req: &PlanRequest,
    chaos: Option<&ChaosSpec>,
    limits: &Limits,
    problems: &mut Problems,
) -> Option<Start> {
    match (req.resume, req.start_index) {
        (Some(_), Some(_)) => {
            problems.push(
                "/start_index",
                "give either `resume` or `start_index`, not both",
            );
            None
        }
        (None, None) => chaos.map(|c| {
            Start::Resume(PlanState {
                next_index: 0,
                henon: c.seed(),
            })
        }),
        // A keyed plan seeks from the start of the index's epoch: at most
        // m + 31 map steps, whatever the index.
        (None, Some(index)) if chaos.is_some_and(|c| c.reseeding().is_some()) => {
            if index > MAX_INDEX {
                problems.push(
                    "/start_index",
                    format!("start_index = {index} is beyond the largest index {MAX_INDEX}"),
                );
                return None;
            }
            Some(Start::Index(index))
        }
        (None, Some(index)) if index > limits.max_iterations => {
            problems.push(
                "/start_index",
                format!(
                    "start_index = {index} is beyond the {} reachable here by iterating from the seed; continue with `resume` instead",
                    limits.max_iterations
                ),
            );
            None
        }
        (None, Some(index)) => Some(Start::Index(index)),
        (Some(resume), None) => {
            if resume.index > MAX_INDEX {
                problems.push(
                    "/resume/index",
                    format!(
                        "index = {} is beyond the largest index {MAX_INDEX}",
                        resume.index
                    ),
                );
                return None;
            }
            let state = HenonState::new(resume.state.x, resume.state.y);
            let chaos = chaos?;
            // The classical map's bound is proven for Ω, so the planner does
            // not check iterates: a resumed state must be in Ω.
            let inside = if chaos.bound_is_proven() {
                trapping::contains(state)
            } else {
                chaos.bound().contains(state)
            };
            if !inside {
                problems.push(
                    "/resume/state",
                    format!(
                        "state ({}, {}) is not on a bounded orbit of this map: outside {}",
                        state.x,
                        state.y,
                        if chaos.bound_is_proven() {
                            "the trapping region Ω"
                        } else {
                            "the region the orbit was validated in"
                        }
                    ),
                );
                return None;
            }
            Some(Start::Resume(PlanState {
                next_index: resume.index,
                henon: state,
            }))
        }
    }
}

fn check_count(
    n: u64,
    pointer: &str,
    what: &str,
    limits: &Limits,
    problems: &mut Problems,
) -> Option<Length> {
    if (1..=limits.max_count).contains(&n) {
        Some(Length::Count(n))
    } else {
        problems.push(
            pointer,
            format!(
                "{what} = {n} is out of range: expected 1 to {} waypoints (the service's max_count)",
                limits.max_count
            ),
        );
        None
    }
}

/// A computed finite plan.
#[derive(Debug, Clone)]
pub struct PlanOutput {
    /// The waypoints, in order.
    pub waypoints: Vec<Waypoint>,
    /// How well they keep to the vicinity.
    pub containment: Containment,
    /// Where to continue.
    pub next: PlanState,
    /// The waypoint after the last one, which the last one's heading faces.
    pub following: Option<Waypoint>,
    /// `next`, sealed for the requesting robot; set by the transport, which
    /// holds the keys.
    pub cursor: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str, finiteness: Finiteness) -> Result<PlanSpec, ServiceError> {
        let req: PlanRequest = serde_json::from_str(json).unwrap();
        PlanSpec::parse(&req, &Limits::default(), finiteness)
    }

    fn pointers(e: ServiceError) -> Vec<String> {
        match e {
            ServiceError::Invalid(errors) => errors.into_iter().map(|e| e.pointer).collect(),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn light_plans_are_small_circles_and_polygons_with_a_sample_count() {
        let light = |json: &str| is_light(&serde_json::from_str::<PlanRequest>(json).unwrap());
        let circle = r#"{"contour":{"type":"circle","radius":5},"samples":40"#;
        assert!(light(&format!(r#"{circle},"count":1000}}"#)));
        assert!(light(&format!(r#"{circle},"laps":25}}"#)));
        assert!(light(&format!(
            r#"{circle},"count":10,"start_index":4096}}"#
        )));
        assert!(!light(&format!(r#"{circle},"count":1001}}"#)));
        assert!(!light(&format!(r#"{circle},"laps":26}}"#)));
        assert!(!light(&format!(
            r#"{circle},"count":10,"start_index":4097}}"#
        )));
        assert!(!light(&format!(r#"{circle},"count":10,"laps":1}}"#)));
        assert!(!light(
            r#"{"contour":{"type":"circle","radius":5},"spacing":1,"count":10}"#
        ));
        assert!(!light(
            r#"{"contour":{"type":"circle","radius":5},"samples":257,"count":10}"#
        ));
        assert!(light(
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":4,"count":10}"#
        ));
        let many: Vec<String> = (0..65).map(|i| format!("[{i},{}]", i % 2)).collect();
        assert!(!light(&format!(
            r#"{{"contour":{{"type":"polygon","vertices":[{}]}},"samples":4,"count":10}}"#,
            many.join(",")
        )));
        assert!(!light(
            r#"{"contour":{"type":"spline","points":[[0,0],[4,0],[4,3]]},"samples":4,"count":10}"#
        ));
    }

    #[test]
    fn every_invalid_input_is_reported() {
        let e = parse(
            r#"{"contour":{"type":"circle","radius":0},"samples":1,"chaos":{"seed":{"x":5,"y":5}},"count":0}"#,
            Finiteness::Finite,
        )
        .unwrap_err();
        let p = pointers(e);
        assert_eq!(p, ["/contour/radius", "/chaos/seed", "/count"]);
    }

    #[test]
    fn finite_plans_need_a_length() {
        let json = r#"{"contour":{"type":"circle","radius":5},"samples":40}"#;
        assert_eq!(
            pointers(parse(json, Finiteness::Finite).unwrap_err()),
            ["/count"]
        );
        assert_eq!(
            parse(json, Finiteness::MayBeEndless).unwrap().length,
            Length::Endless
        );
        let laps = r#"{"contour":{"type":"circle","radius":5},"samples":40,"laps":3}"#;
        assert_eq!(
            parse(laps, Finiteness::Finite).unwrap().length,
            Length::Count(120)
        );
    }

    #[test]
    fn resume_continues_bit_identically() {
        let whole = parse(
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":25,"vicinity":{"diameter":0.5},"count":300}"#,
            Finiteness::Finite,
        )
        .unwrap()
        .compute()
        .unwrap();
        let first = parse(
            r#"{"contour":{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]},"samples":25,"vicinity":{"diameter":0.5},"count":100}"#,
            Finiteness::Finite,
        )
        .unwrap()
        .compute()
        .unwrap();
        let resume = format!(
            r#"{{"contour":{{"type":"polygon","vertices":[[0,0],[4,0],[4,3]]}},"samples":25,"vicinity":{{"diameter":0.5}},"count":200,"resume":{{"index":{},"state":{{"x":{:?},"y":{:?}}}}}}}"#,
            first.next.next_index, first.next.henon.x, first.next.henon.y
        );
        let rest = parse(&resume, Finiteness::Finite)
            .unwrap()
            .compute()
            .unwrap();
        let joined: Vec<_> = first.waypoints.iter().chain(&rest.waypoints).collect();
        assert_eq!(joined.len(), whole.waypoints.len());
        for (a, b) in joined.iter().zip(&whole.waypoints) {
            assert_eq!(
                (a.index, a.x.to_bits(), a.y.to_bits()),
                (b.index, b.x.to_bits(), b.y.to_bits())
            );
        }
    }

    #[test]
    fn resume_outside_omega_is_refused() {
        let e = parse(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":1,"resume":{"index":3,"state":{"x":3,"y":0}}}"#,
            Finiteness::Finite,
        )
        .unwrap_err();
        assert_eq!(pointers(e), ["/resume/state"]);
    }

    #[test]
    fn counts_above_the_cap_are_refused() {
        let e = parse(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"count":100001}"#,
            Finiteness::Finite,
        )
        .unwrap_err();
        assert_eq!(pointers(e), ["/count"]);
        let e = parse(
            r#"{"contour":{"type":"circle","radius":5},"samples":40,"laps":18446744073709551615}"#,
            Finiteness::Finite,
        )
        .unwrap_err();
        assert_eq!(pointers(e), ["/laps"]);
    }
}

//! Protobuf messages to the JSON wire types and back.
//!
//! Requests are translated into the same wire types the HTTP transport
//! parses, so both transports validate through one path
//! ([`crate::domain`]) and name invalid fields with the same JSON pointers.
//! Proto3 leaves unset scalars at zero, so members that have a default are
//! `optional` in the proto and stay unset here; enums map their
//! `*_UNSPECIFIED` value to the JSON default.

use patrol_core::Waypoint;

use super::pb;
use crate::domain::fleet::FleetSpec;
use crate::domain::plan::{PlanOutput, PlanSpec};
use crate::error::{FieldError, ServiceError};
use crate::geo::LocalFrame;
use crate::render::export::headings;
use crate::wire::analysis::{
    BifurcationRequest, BifurcationResponse, HorizonWire, LyapunovRequest, LyapunovResponse,
    ObserverWire, PredictabilityRequest, PredictabilityResponse,
};
use crate::wire::fleet::{FleetPlanRequest, FleetPlanResponse, FleetRobotWire};
use crate::wire::plan::{
    ContainmentWire, ExportWire, PlanRequest, ProjectionWire, ResumeWire, WaypointWire,
};
use crate::wire::{
    AdaptationWire, BoundaryWire, ChaosWire, CircleWire, ContourWire, CrsWire, DirectionWire,
    GeoJsonContourWire, KeyWire, OrientationWire, ParametrizationWire, PointWire, PolygonWire,
    SecretHex, SecretRefWire, SecretWire, SeedWire, SplineSpacingWire, SplineWire, StateWire,
    VicinityWire,
};

/// Where a plan request starts, beyond what the JSON `PlanRequest` holds: a
/// sealed cursor is opened by the caller.
#[derive(Debug, Clone, PartialEq)]
pub enum ResumeFrom {
    /// From the seed, a state or an index: already in the wire request.
    Plain,
    /// From a sealed cursor.
    Cursor(String),
}

fn point(p: Option<&pb::Point>) -> PointWire {
    p.map_or([0.0, 0.0], |p| [p.x, p.y])
}

fn points(ps: &[pb::Point]) -> Vec<PointWire> {
    ps.iter().map(|p| [p.x, p.y]).collect()
}

fn crs(crs: pb::Crs) -> CrsWire {
    match crs {
        pb::Crs::Unspecified | pb::Crs::Local => CrsWire::Local,
        pb::Crs::Wgs84 => CrsWire::Wgs84,
    }
}

/// The contour, or the error a missing one gets on HTTP.
///
/// # Errors
/// [`ServiceError::Invalid`] at `pointer` for a missing contour, and at its
/// `/geojson` for GeoJSON text that is not JSON.
pub fn contour(c: Option<&pb::Contour>, pointer: &str) -> Result<ContourWire, ServiceError> {
    use pb::contour::Shape;
    let missing = || {
        ServiceError::invalid(
            pointer,
            "missing field `contour`: set one of `circle`, `polygon`, `spline`, `geojson`",
        )
    };
    let shape = c.and_then(|c| c.shape.as_ref()).ok_or_else(missing)?;
    Ok(match shape {
        Shape::Circle(c) => ContourWire::Circle(CircleWire {
            center: point(c.center.as_ref()),
            radius: c.radius,
            theta0: c.theta0,
            direction: match c.direction() {
                pb::Direction::Unspecified | pb::Direction::CounterClockwise => DirectionWire::Ccw,
                pb::Direction::Clockwise => DirectionWire::Cw,
            },
            crs: crs(c.crs()),
        }),
        Shape::Polygon(p) => ContourWire::Polygon(PolygonWire {
            vertices: points(&p.vertices),
            crs: crs(p.crs()),
        }),
        Shape::Spline(s) => ContourWire::Spline(SplineWire {
            points: points(&s.points),
            boundary: match s.boundary() {
                pb::SplineBoundary::Unspecified | pb::SplineBoundary::Periodic => {
                    BoundaryWire::Periodic
                }
                pb::SplineBoundary::Natural => BoundaryWire::Natural,
            },
            parametrization: match s.parametrization() {
                pb::SplineParametrization::Unspecified | pb::SplineParametrization::Chordal => {
                    ParametrizationWire::Chordal
                }
                pb::SplineParametrization::Uniform => ParametrizationWire::Uniform,
                pb::SplineParametrization::Centripetal => ParametrizationWire::Centripetal,
            },
            spacing: match s.spacing() {
                pb::SplineSpacing::Unspecified | pb::SplineSpacing::ArcLength => {
                    SplineSpacingWire::ArcLength
                }
                pb::SplineSpacing::Parameter => SplineSpacingWire::Parameter,
            },
            crs: crs(s.crs()),
        }),
        Shape::Geojson(text) => ContourWire::Geojson(GeoJsonContourWire {
            geojson: serde_json::from_str(text).map_err(|e| {
                ServiceError::invalid(
                    format!("{pointer}/geojson"),
                    format!("geojson is not JSON: {e}"),
                )
            })?,
        }),
    })
}

/// The export names and sizes, unset members left to their defaults.
pub fn export(e: Option<&pb::Export>) -> Option<ExportWire> {
    e.map(|e| ExportWire {
        frame_id: e.frame_id.clone(),
        map_id: e.map_id.clone(),
        order_id: e.order_id.clone(),
        manufacturer: e.manufacturer.clone(),
        serial_number: e.serial_number.clone(),
        timestamp: e.timestamp.clone(),
        window: e.window,
        horizon: e.horizon,
    })
}

/// The vicinity, unset members left to the JSON defaults.
pub fn vicinity(v: Option<&pb::Vicinity>) -> Option<VicinityWire> {
    v.map(|v| VicinityWire {
        diameter: v.diameter,
        adaptation: match v.adaptation() {
            pb::Adaptation::Unspecified => None,
            pb::Adaptation::None => Some(AdaptationWire::None),
            pb::Adaptation::Paper => Some(AdaptationWire::Paper),
            pb::Adaptation::Fit => Some(AdaptationWire::Fit),
        },
        orientation: match v.orientation() {
            pb::Orientation::Unspecified => None,
            pb::Orientation::Fixed => Some(OrientationWire::Fixed),
            pb::Orientation::Tangent => Some(OrientationWire::Tangent),
        },
    })
}

/// The chaotic generator, unset members left to the JSON defaults.
pub fn chaos(c: Option<&pb::Chaos>) -> Option<ChaosWire> {
    use pb::seed::Source;
    c.map(|c| ChaosWire {
        a: c.a,
        b: c.b,
        seed: c
            .seed
            .as_ref()
            .and_then(|s| s.source.as_ref())
            .map(|source| match source {
                Source::State(h) => SeedWire::State(StateWire { x: h.x, y: h.y }),
                Source::Key(key) => SeedWire::Key(KeyWire { key: key.clone() }),
                Source::Secret(secret) => SeedWire::Secret(SecretWire {
                    secret: SecretHex(secret.clone()),
                }),
                Source::SecretRef(name) => SeedWire::SecretRef(SecretRefWire {
                    secret_ref: name.clone(),
                }),
            }),
        reseed_every: c.reseed_every,
    })
}

fn sampling_plan(s: Option<&pb::plan_request::Sampling>) -> (Option<u64>, Option<f64>) {
    use pb::plan_request::Sampling;
    match s {
        Some(Sampling::Samples(n)) => (Some(*n), None),
        Some(Sampling::Spacing(d)) => (None, Some(*d)),
        None => (None, None),
    }
}

/// A plan request, and whether it resumes from a cursor.
///
/// # Errors
/// [`ServiceError::Invalid`] for a missing contour.
pub fn plan_request(req: &pb::PlanRequest) -> Result<(PlanRequest, ResumeFrom), ServiceError> {
    use pb::plan_request::Extent;
    use pb::resume::From;
    let (samples, spacing) = sampling_plan(req.sampling.as_ref());
    let (count, laps) = match req.extent {
        Some(Extent::Count(n)) => (Some(n), None),
        Some(Extent::Laps(n)) => (None, Some(n)),
        None => (None, None),
    };
    let mut resume_from = ResumeFrom::Plain;
    let (mut start_index, mut resume) = (None, None);
    match req.resume.as_ref().and_then(|r| r.from.as_ref()) {
        None => {}
        Some(From::StartIndex(i)) => start_index = Some(*i),
        Some(From::State(s)) => {
            let h = s.state.unwrap_or_default();
            resume = Some(ResumeWire {
                index: s.index,
                state: StateWire { x: h.x, y: h.y },
                cursor: None,
            });
        }
        Some(From::Cursor(c)) => resume_from = ResumeFrom::Cursor(c.clone()),
    }
    let wire = PlanRequest {
        contour: contour(req.contour.as_ref(), "/contour")?,
        samples,
        spacing,
        vicinity: vicinity(req.vicinity.as_ref()),
        chaos: chaos(req.chaos.as_ref()),
        count,
        laps,
        start_index,
        resume,
        robot_id: (!req.robot_id.is_empty()).then(|| req.robot_id.clone()),
        origin: req.origin.map(|o| [o.lon, o.lat]),
        headings: req.headings.then_some(true),
        export: export(req.export.as_ref()),
    };
    Ok((wire, resume_from))
}

/// A Lyapunov request.
///
/// # Errors
/// None today; fallible like its siblings so a new required member can be
/// added without changing callers.
pub fn lyapunov_request(req: &pb::LyapunovRequest) -> Result<LyapunovRequest, ServiceError> {
    use pb::lyapunov_request::Sampling;
    let (samples, spacing) = match req.sampling {
        Some(Sampling::Samples(n)) => (Some(n), None),
        Some(Sampling::Spacing(d)) => (None, Some(d)),
        None => (None, None),
    };
    Ok(LyapunovRequest {
        chaos: chaos(req.chaos.as_ref()),
        contour: match req.contour {
            Some(ref c) => Some(contour(Some(c), "/contour")?),
            None => None,
        },
        samples,
        spacing,
        vicinity: vicinity(req.vicinity.as_ref()),
        transient: req.transient,
        iterations: req.iterations,
        checkpoints: req.checkpoints,
    })
}

/// A predictability request.
///
/// # Errors
/// [`ServiceError::Invalid`] for a missing contour or one without a shape.
pub fn predictability_request(
    req: &pb::PredictabilityRequest,
) -> Result<PredictabilityRequest, ServiceError> {
    use pb::predictability_request::Sampling;
    let (samples, spacing) = match req.sampling {
        Some(Sampling::Samples(n)) => (Some(n), None),
        Some(Sampling::Spacing(d)) => (None, Some(d)),
        None => (None, None),
    };
    Ok(PredictabilityRequest {
        contour: contour(req.contour.as_ref(), "/contour")?,
        samples,
        spacing,
        vicinity: vicinity(req.vicinity.as_ref()),
        chaos: chaos(req.chaos.as_ref()),
        observer: req.observer.as_ref().map(|o| ObserverWire {
            noise: (!o.noise.is_empty()).then(|| o.noise.clone()),
            observations: (!o.observations.is_empty()).then(|| o.observations.clone()),
            tolerance: o.tolerance,
            trials: o.trials,
            horizon_cap: o.horizon_cap,
            seed: o.seed,
        }),
        robot_speed: req.robot_speed,
    })
}

/// A predictability response.
pub fn predictability_response(r: &PredictabilityResponse) -> pb::PredictabilityResponse {
    let horizon = |h: &HorizonWire| pb::Horizon {
        mean: h.mean,
        p95: h.p95,
        max: h.max,
    };
    pb::PredictabilityResponse {
        mode: r.mode.clone(),
        reseed_every: r.reseed_every,
        mean_step: r.mean_step,
        robot_speed: r.robot_speed,
        cells: r
            .cells
            .iter()
            .map(|c| pb::PredictabilityCell {
                noise: c.noise,
                observations: c.observations,
                trials: c.trials,
                horizon_waypoints: Some(horizon(&c.horizon_waypoints)),
                horizon_seconds: Some(horizon(&c.horizon_seconds)),
                lock_rate: c.lock_rate,
                exact_forecast_rate: c.exact_forecast_rate,
                phase_found_rate: c.phase_found_rate,
                bound: c.bound,
            })
            .collect(),
    }
}

/// A bifurcation request.
///
/// # Errors
/// [`ServiceError::Invalid`] for a contour without a shape.
pub fn bifurcation_request(
    req: &pb::BifurcationRequest,
) -> Result<BifurcationRequest, ServiceError> {
    use pb::bifurcation_request::Sampling;
    let (samples, spacing) = match req.sampling {
        Some(Sampling::Samples(n)) => (Some(n), None),
        Some(Sampling::Spacing(d)) => (None, Some(d)),
        None => (None, None),
    };
    Ok(BifurcationRequest {
        a_min: req.a_min,
        a_max: req.a_max,
        b: req.b,
        columns: req.columns,
        transient: req.transient,
        points: req.points,
        seed: req.seed.map(|h| StateWire { x: h.x, y: h.y }),
        contour: match req.contour {
            Some(ref c) => Some(contour(Some(c), "/contour")?),
            None => None,
        },
        samples,
        spacing,
        vicinity: vicinity(req.vicinity.as_ref()),
    })
}

/// Consecutive waypoints as a column-wise batch, without longitudes,
/// latitudes or headings.
pub fn batch(waypoints: &[Waypoint]) -> pb::WaypointBatch {
    pb::WaypointBatch {
        first_index: waypoints.first().map_or(0, |w| w.index),
        x: waypoints.iter().map(|w| w.x).collect(),
        y: waypoints.iter().map(|w| w.y).collect(),
        lon: Vec::new(),
        lat: Vec::new(),
        yaw: Vec::new(),
    }
}

/// What a plan's waypoint batches carry besides x and y: longitudes and
/// latitudes for a plan placed on the Earth, headings when asked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Where the local frame lies on the Earth, if it does.
    pub frame: Option<LocalFrame>,
    /// Whether each waypoint gets its yaw.
    pub headings: bool,
}

impl Placement {
    /// What `spec`'s batches carry.
    pub fn of(spec: &PlanSpec) -> Self {
        Self {
            frame: spec.frame,
            headings: spec.headings,
        }
    }

    /// Whether batches carry nothing but x and y.
    fn is_bare(&self) -> bool {
        self.frame.is_none() && !self.headings
    }

    /// `waypoints` as a column-wise batch; `following` gives the waypoint
    /// after them, toward which the last one's heading points (asked only
    /// with headings).
    pub fn batch(
        &self,
        waypoints: &[Waypoint],
        following: impl FnOnce() -> Option<Waypoint>,
    ) -> pb::WaypointBatch {
        let mut columns = batch(waypoints);
        if self.is_bare() {
            return columns;
        }
        if let Some(frame) = &self.frame {
            (columns.lon, columns.lat) = frame
                .to_geographic_all(waypoints.iter().map(|w| [w.x, w.y]))
                .map(|[lon, lat]| (lon, lat))
                .unzip();
        }
        if self.headings {
            columns.yaw = headings(waypoints, following().as_ref());
        }
        columns
    }
}

/// One waypoint of a finite plan's response.
pub fn waypoint(w: &WaypointWire) -> pb::Waypoint {
    pb::Waypoint {
        index: w.index,
        x: w.x,
        y: w.y,
        lon: w.lon,
        lat: w.lat,
        yaw: w.yaw,
    }
}

/// Where a plan lies on the Earth.
pub fn projection(p: &ProjectionWire) -> pb::Projection {
    pb::Projection {
        origin: Some(pb::LonLat {
            lon: p.origin[0],
            lat: p.origin[1],
        }),
        max_scale_error: p.max_scale_error,
        max_length_error: p.max_length_error,
    }
}

/// A plan state of `plan`; the Hénon state is left out of keyed plans,
/// whose state is secret.
pub fn plan_state(s: patrol_core::PlanState, plan: &patrol_core::Plan) -> pb::PlanState {
    pb::PlanState {
        index: s.next_index,
        state: plan.reseed_every().is_none().then_some(pb::HenonState {
            x: s.henon.x,
            y: s.henon.y,
        }),
    }
}

/// A Lyapunov response.
pub fn lyapunov_response(r: &LyapunovResponse) -> pb::LyapunovResponse {
    pb::LyapunovResponse {
        lambda1: r.exponents[0],
        lambda2: r.exponents[1],
        sum: r.sum,
        ln_abs_b: r.ln_abs_b,
        transient: r.transient,
        iterations: r.iterations,
        convergence: r
            .convergence
            .iter()
            .map(|c| pb::LyapunovCheckpoint {
                n: c.n,
                lambda1: c.lambda1,
                lambda2: c.lambda2,
            })
            .collect(),
        fixed_frame: r.fixed_frame.map(|f| pb::FixedFrameEstimate {
            exponent: f.exponent,
            steps: f.steps,
        }),
    }
}

/// A bifurcation response.
pub fn bifurcation_response(r: &BifurcationResponse) -> pb::BifurcationResponse {
    pb::BifurcationResponse {
        b: r.b,
        composite: r.composite,
        columns: r
            .columns
            .iter()
            .map(|c| pb::BifurcationColumn {
                a: c.a,
                values: c.values.clone(),
                escaped: c.escaped,
            })
            .collect(),
    }
}

/// A fleet request: the shared plan's members and the robots. A fleet's
/// robots start at their offsets and their cursors are bound to their ids,
/// so `resume`, `robot_id` and `export` are refused.
///
/// # Errors
/// As [`plan_request`]; [`ServiceError::Invalid`] at `/resume`,
/// `/robot_id` or `/export` when one is set.
pub fn fleet_request(req: &pb::PlanFleetRequest) -> Result<FleetPlanRequest, ServiceError> {
    let plan = req.plan.clone().unwrap_or_default();
    let mut refused = Vec::new();
    if plan.resume.is_some() {
        refused.push(FieldError::new(
            "/resume",
            "a fleet's robots start at their offsets (`robots[].offset`); continue a robot from its cursor with Plan",
        ));
    }
    if !plan.robot_id.is_empty() {
        refused.push(FieldError::new(
            "/robot_id",
            "a fleet's cursors are bound to each robot's id (`robots[].id`)",
        ));
    }
    if plan.export.is_some() {
        refused.push(FieldError::new(
            "/export",
            "fleet plans have no exports; ask for each robot's plan with Plan",
        ));
    }
    if !refused.is_empty() {
        return Err(ServiceError::Invalid(refused));
    }
    let (wire, _) = plan_request(&plan)?;
    Ok(FleetPlanRequest {
        contour: wire.contour,
        samples: wire.samples,
        spacing: wire.spacing,
        vicinity: wire.vicinity,
        chaos: wire.chaos,
        robots: req
            .robots
            .iter()
            .map(|r| FleetRobotWire {
                id: r.id.clone(),
                offset: r.offset,
            })
            .collect(),
        count: wire.count,
        laps: wire.laps,
        origin: wire.origin,
        headings: wire.headings,
        export: None,
    })
}

/// A plan's containment figures.
pub fn containment(c: &ContainmentWire) -> pb::Containment {
    pb::Containment {
        max_offset_from_sample: c.max_offset_from_sample,
        max_distance_to_curve: c.max_distance_to_curve,
        mean_distance_to_curve: c.mean_distance_to_curve,
    }
}

/// A fleet's plans as the wire has them, in gRPC's messages.
pub fn fleet_response(
    wire: &FleetPlanResponse,
    spec: &FleetSpec,
    outputs: &[PlanOutput],
) -> pb::PlanFleetResponse {
    pb::PlanFleetResponse {
        robots: wire
            .robots
            .iter()
            .zip(&spec.robots)
            .zip(outputs)
            .map(|((r, robot), out)| pb::RobotPlan {
                id: r.id.clone(),
                offset: r.offset,
                start_index: r.start_index,
                seed: r.seed.map(|s| pb::HenonState { x: s.x, y: s.y }),
                waypoints: r.waypoints.iter().map(waypoint).collect(),
                containment: Some(containment(&r.containment)),
                next: Some(pb::Continuation {
                    state: Some(plan_state(out.next, &robot.plan)),
                    cursor: r.next.cursor.clone().unwrap_or_default(),
                }),
            })
            .collect(),
        contour: wire
            .contour
            .points
            .iter()
            .map(|p| pb::Point { x: p[0], y: p[1] })
            .collect(),
        projection: wire.projection.as_ref().map(projection),
    }
}

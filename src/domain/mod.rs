//! Validated domain specs, parsed from the wire types once, at the edge
//! ("parse, don't validate"). Past this module a request cannot be invalid:
//! every core error has been mapped to a JSON pointer into the request.
//!
//! Conversions of the parts that need no service limits are `TryFrom`
//! impls whose errors point relative to the part (`/radius`); the request
//! conversions add the part's prefix (`/contour/radius`) and check the
//! configured limits.

pub mod analysis;
pub mod fleet;
pub mod plan;
pub mod simulation;

use nalgebra::Point2;
use patrol_core::contour::{
    Boundary, Circle, Contour, Direction, MIN_SAMPLES, Parametrization, Polygon, SampledContour,
    Sampling, Spline, SplineSpacing,
};
use patrol_core::{
    Adaptation, ChaosError, ChaosSpec, ContourError, HenonParams, HenonState, Orientation,
    Vicinity, VicinityError, seed_from_key,
};

use std::sync::Arc;

use patrol_core::ValidatedSeeds;
use patrol_core::keyed::{ChaosSecret, DEFAULT_RESEED_EVERY, Reseeding};

use crate::chaos_secrets::ChaosSecrets;
use crate::config::Config;
use crate::error::{FieldError, ServiceError};
use crate::geo::LocalFrame;
use crate::render::export::ExportOptions;
use crate::wire::plan::ExportWire;
use crate::wire::{
    AdaptationWire, BoundaryWire, ChaosWire, CircleWire, ContourWire, CrsWire, DirectionWire,
    OrientationWire, ParametrizationWire, PointWire, PolygonWire, SecretRefWire, SecretWire,
    SeedWire, SplineSpacingWire, SplineWire, StateWire, VicinityWire,
};

/// The largest waypoint index a plan may reach: 2⁵³ − 1, so every index is
/// exact in a JSON reader that holds numbers as binary64.
pub const MAX_INDEX: u64 = (1 << 53) - 1;

/// The default seed when a request gives none.
pub const DEFAULT_SEED: HenonState = HenonState::new(0.1, 0.1);

/// The service limits a request is checked against, and the named chaos
/// secrets it may refer to.
#[derive(Debug, Clone)]
pub struct Limits {
    /// Most waypoints in a finite plan, most points in a diagram.
    pub max_count: u64,
    /// Most samples per lap.
    pub max_samples: u64,
    /// Most polygon vertices or spline points.
    pub max_points: usize,
    /// Most map iterations one request may cost.
    pub max_iterations: u64,
    /// Most robot states in one simulation response.
    pub max_samples_out: u64,
    /// Most RK4 steps one simulation, surveillance analysis or sweep may cost.
    pub max_steps: u64,
    /// Most work one predictability analysis may cost (its bound, in map
    /// steps with their waypoints).
    pub max_attack_cost: u64,
    /// The secrets `chaos.seed.secret_ref` may name.
    pub secrets: Arc<ChaosSecrets>,
    /// The seeds whose orbits passed validation, so that a plan continued
    /// or asked again is not examined again.
    pub seeds: Arc<ValidatedSeeds>,
}

impl Limits {
    /// The limits `c` sets, and the chaos secrets it names.
    ///
    /// # Errors
    /// As [`ChaosSecrets::from_config`] (which [`Config::validate`] runs
    /// first, so a validated configuration never fails here).
    pub fn from_config(c: &Config) -> Result<Self, String> {
        Ok(Self::new(c, Arc::new(ChaosSecrets::from_config(c)?)))
    }

    /// The limits `c` sets, with chaos secrets already parsed.
    pub fn new(c: &Config, secrets: Arc<ChaosSecrets>) -> Self {
        Self {
            max_count: c.max_count,
            max_samples: c.max_samples,
            max_points: c.max_points,
            max_iterations: c.max_iterations,
            max_samples_out: c.max_samples_out,
            max_steps: c.max_steps,
            max_attack_cost: c.max_attack_cost,
            secrets,
            seeds: Arc::default(),
        }
    }
}

impl Default for Limits {
    /// The default limits, holding no named secret.
    fn default() -> Self {
        Self::new(&Config::default(), Arc::default())
    }
}

/// Field errors found while converting a request; turned into one
/// [`ServiceError::Invalid`] listing them all.
#[derive(Debug, Default)]
pub(crate) struct Problems(Vec<FieldError>);

impl Problems {
    pub(crate) fn push(&mut self, pointer: impl Into<String>, detail: impl Into<String>) {
        self.0.push(FieldError::new(pointer, detail));
    }

    /// Records the errors of a part converted relative to `prefix`.
    pub(crate) fn part<T>(&mut self, prefix: &str, r: Result<T, Vec<FieldError>>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(errors) => {
                self.0.extend(
                    errors
                        .into_iter()
                        .map(|e| FieldError::new(format!("{prefix}{}", e.pointer), e.detail)),
                );
                None
            }
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub(crate) fn len(&self) -> usize {
        self.0.len()
    }

    /// `Ok(value)` if nothing was recorded.
    pub(crate) fn finish<T>(self, value: Option<T>) -> Result<T, ServiceError> {
        match value {
            Some(v) if self.0.is_empty() => Ok(v),
            _ if self.0.is_empty() => Err(ServiceError::Internal(
                "a conversion failed without recording why".into(),
            )),
            _ => Err(ServiceError::Invalid(self.0)),
        }
    }
}

/// A contour error's field name (`vertices[3][1]`, `center[0]`, `radius`) as
/// a JSON pointer (`/vertices/3/1`, `/center/0`, `/radius`).
pub fn pointer_from_field(field: &str) -> String {
    let mut pointer = String::with_capacity(field.len() + 2);
    for part in field.split(['[', ']', '.']).filter(|p| !p.is_empty()) {
        pointer.push('/');
        // RFC 6901 escapes; core names never need them, but keys might.
        pointer.push_str(&part.replace('~', "~0").replace('/', "~1"));
    }
    pointer
}

fn point(p: PointWire) -> Point2<f64> {
    Point2::new(p[0], p[1])
}

/// Pointer (relative to the contour) of the input a contour error is about.
fn contour_error(e: &ContourError) -> FieldError {
    let pointer = match e {
        ContourError::InvalidNumber { field, .. } => pointer_from_field(field),
        ContourError::TooFewPoints { field, .. }
        | ContourError::TooManyPoints { field, .. }
        | ContourError::ZeroLength { field } => format!("/{field}"),
        ContourError::CoincidentPoints { second, .. } => format!("/points/{second}"),
        // Sampling errors belong to `samples`/`spacing`, outside the contour;
        // callers map them with `sampling_error`. Pointing at the contour is
        // still the honest fallback.
        ContourError::SamplesOutOfRange { .. } => String::new(),
    };
    FieldError::new(pointer, e.to_string())
}

impl TryFrom<&ContourWire> for Contour {
    type Error = Vec<FieldError>;

    /// Builds a contour in local metres; a geographic one is first placed
    /// with [`crate::geo::place`] (here it is refused at its `crs`).
    fn try_from(wire: &ContourWire) -> Result<Self, Self::Error> {
        let unplaced = || {
            vec![FieldError::new(
                "",
                "a geographic contour must be placed in a local frame before it is sampled",
            )]
        };
        let built = match wire {
            ContourWire::Geojson(_) => return Err(unplaced()),
            ContourWire::Circle(CircleWire { crs, .. })
            | ContourWire::Polygon(PolygonWire { crs, .. })
            | ContourWire::Spline(SplineWire { crs, .. })
                if *crs == CrsWire::Wgs84 =>
            {
                return Err(unplaced());
            }
            ContourWire::Circle(c) => Circle::new(
                point(c.center),
                c.radius,
                c.theta0,
                match c.direction {
                    DirectionWire::Ccw => Direction::CounterClockwise,
                    DirectionWire::Cw => Direction::Clockwise,
                },
            )
            .map(Contour::Circle),
            ContourWire::Polygon(p) => {
                Polygon::new(p.vertices.iter().copied().map(point).collect()).map(Contour::Polygon)
            }
            ContourWire::Spline(s) => Spline::new(
                s.points.iter().copied().map(point).collect(),
                match s.boundary {
                    BoundaryWire::Periodic => Boundary::Periodic,
                    BoundaryWire::Natural => Boundary::Natural,
                },
                match s.parametrization {
                    ParametrizationWire::Chordal => Parametrization::Chordal,
                    ParametrizationWire::Uniform => Parametrization::Uniform,
                    ParametrizationWire::Centripetal => Parametrization::Centripetal,
                },
                match s.spacing {
                    SplineSpacingWire::ArcLength => SplineSpacing::ArcLength,
                    SplineSpacingWire::Parameter => SplineSpacing::Parameter,
                },
            )
            .map(Contour::Spline),
        };
        built.map_err(|e| vec![contour_error(&e)])
    }
}

impl TryFrom<&VicinityWire> for Vicinity {
    type Error = Vec<FieldError>;

    fn try_from(wire: &VicinityWire) -> Result<Self, Self::Error> {
        let orientation = match wire.orientation.unwrap_or_default() {
            OrientationWire::Fixed => Orientation::Fixed,
            OrientationWire::Tangent => Orientation::Tangent,
        };
        let adaptation = match (wire.adaptation, wire.diameter) {
            (None | Some(AdaptationWire::Fit), Some(diameter)) => Adaptation::Fit { diameter },
            (Some(AdaptationWire::Paper), Some(diameter)) => Adaptation::Paper { diameter },
            (Some(AdaptationWire::None) | None, None) => Adaptation::None,
            (Some(AdaptationWire::Fit | AdaptationWire::Paper), None) => {
                return Err(vec![FieldError::new(
                    "/diameter",
                    "missing field `diameter`: adaptations `fit` and `paper` need the vicinity's diameter in metres",
                )]);
            }
            (Some(AdaptationWire::None), Some(_)) => {
                return Err(vec![FieldError::new(
                    "/diameter",
                    "adaptation `none` uses no diameter: drop it, or choose `fit` or `paper`",
                )]);
            }
        };
        Vicinity::new(adaptation, orientation).map_err(|e| match e {
            VicinityError::InvalidDiameter { .. } => {
                vec![FieldError::new("/diameter", e.to_string())]
            }
        })
    }
}

/// Pointer (relative to the chaos object) of the input a chaos error is about.
pub(crate) fn chaos_error(e: &ChaosError) -> FieldError {
    let pointer = match e {
        ChaosError::InvalidParameter { name, .. } => format!("/{name}"),
        ChaosError::NonFiniteSeed { axis } => format!("/seed/{axis}"),
        ChaosError::SeedOutsideTrappingRegion { .. } => "/seed".to_owned(),
        ChaosError::InvalidSeedKey { .. } => "/seed/key".to_owned(),
        ChaosError::InvalidSecret(_) => "/seed/secret".to_owned(),
        ChaosError::ReseedEveryOutOfRange { .. } => "/reseed_every".to_owned(),
        // Keyed mode needs a and b left at their defaults.
        ChaosError::KeyedNeedsClassicalMap { a, .. } if *a != HenonParams::CLASSICAL.a => {
            "/a".to_owned()
        }
        ChaosError::KeyedNeedsClassicalMap { .. } => "/b".to_owned(),
        // The combination of a, b and seed is at fault.
        ChaosError::Escapes { .. }
        | ChaosError::Periodic { .. }
        | ChaosError::NotChaotic { .. } => String::new(),
    };
    FieldError::new(pointer, e.to_string())
}

/// The Hénon parameters and seed of a chaos object, checked only for range
/// (not for boundedness or chaos): what an analysis of any orbit needs.
pub(crate) fn chaos_parts(
    wire: Option<&ChaosWire>,
) -> Result<(HenonParams, HenonState), Vec<FieldError>> {
    let params = chaos_params(wire)?;
    let seed = match wire.and_then(|w| w.seed.as_ref()) {
        None => DEFAULT_SEED,
        Some(SeedWire::State(StateWire { x, y })) => HenonState::new(*x, *y),
        Some(SeedWire::Key(k)) => seed_from_key(&k.key).map_err(|e| vec![chaos_error(&e)])?,
        Some(SeedWire::Secret(_) | SeedWire::SecretRef(_)) => {
            return Err(vec![FieldError::new(
                "/seed",
                "a keyed seed (`secret`, `secret_ref`) applies to plans, simulations and their \
                 analyses; this analysis of the map takes a state (`x`, `y`) or a `key`",
            )]);
        }
    };
    if wire.is_some_and(|w| w.reseed_every.is_some()) {
        return Err(vec![reseed_without_secret()]);
    }
    Ok((params, seed))
}

fn reseed_without_secret() -> FieldError {
    FieldError::new(
        "/reseed_every",
        "reseed_every applies to keyed mode: give `seed.secret` or `seed.secret_ref` with it",
    )
}

/// The map's `a` and `b`, 1.4 and 0.3 when unset, checked for range.
fn chaos_params(wire: Option<&ChaosWire>) -> Result<HenonParams, Vec<FieldError>> {
    let a = wire.and_then(|w| w.a).unwrap_or(HenonParams::CLASSICAL.a);
    let b = wire.and_then(|w| w.b).unwrap_or(HenonParams::CLASSICAL.b);
    HenonParams::new(a, b).map_err(|e| vec![chaos_error(&e)])
}

/// A validated generator: the seed's orbit is bounded and chaotic, or, with
/// a secret (inline or named in `secrets`), the keyed classical map.
pub(crate) fn chaos_spec(
    wire: Option<&ChaosWire>,
    limits: &Limits,
) -> Result<ChaosSpec, Vec<FieldError>> {
    let secrets = &limits.secrets;
    let secret = match wire.and_then(|w| w.seed.as_ref()) {
        Some(SeedWire::Secret(SecretWire { secret })) => {
            ChaosSecret::from_hex(&secret.0).map_err(|e| vec![chaos_error(&e)])?
        }
        Some(SeedWire::SecretRef(SecretRefWire { secret_ref })) => {
            let unknown = || {
                FieldError::new(
                    "/seed/secret_ref",
                    if secrets.is_empty() {
                        "this service holds no named chaos secrets (setting `chaos_secrets`); \
                         send the secret inline as `secret`"
                            .to_owned()
                    } else {
                        "no chaos secret of this name is configured on the service".to_owned()
                    },
                )
            };
            crate::chaos_secrets::check_name(secret_ref)
                .map_err(|e| vec![FieldError::new("/seed/secret_ref", e)])?;
            *secrets.get(secret_ref).ok_or_else(|| vec![unknown()])?
        }
        _ => {
            let (params, seed) = chaos_parts(wire)?;
            return ChaosSpec::new_remembered(params, seed, &limits.seeds)
                .map_err(|e| vec![chaos_error(&e)]);
        }
    };
    let params = chaos_params(wire)?;
    let every = wire
        .and_then(|w| w.reseed_every)
        .unwrap_or(u64::from(DEFAULT_RESEED_EVERY));
    let reseeding = Reseeding::new(secret, every).map_err(|e| vec![chaos_error(&e)])?;
    ChaosSpec::keyed(params, reseeding).map_err(|e| vec![chaos_error(&e)])
}

/// Longest name an export takes (`frame_id`, `order_id`, …), bytes.
const MAX_EXPORT_NAME: usize = 128;
/// Most nodes an order update releases, or holds unreleased.
const MAX_ORDER_WINDOW: u64 = 1024;

/// The export names and sizes of a request, checked; errors at
/// `/export/...`.
pub(crate) fn export_options(
    wire: Option<&ExportWire>,
    robot_id: Option<&str>,
    problems: &mut Problems,
) -> ExportOptions {
    let mut options = ExportOptions {
        serial_number: robot_id
            .unwrap_or(crate::session::DEFAULT_ROBOT_ID)
            .to_owned(),
        ..ExportOptions::default()
    };
    let Some(wire) = wire else {
        return options;
    };
    let mut name = |member: &str, value: &Option<String>, into: &mut String| {
        let Some(value) = value else { return };
        if value.is_empty() || value.len() > MAX_EXPORT_NAME || value.chars().any(char::is_control)
        {
            problems.push(
                format!("/export/{member}"),
                format!(
                    "{member} must be 1 to {MAX_EXPORT_NAME} bytes of text without control characters"
                ),
            );
        } else {
            *into = value.clone();
        }
    };
    name("frame_id", &wire.frame_id, &mut options.frame_id);
    name("map_id", &wire.map_id, &mut options.map_id);
    name("order_id", &wire.order_id, &mut options.order_id);
    name(
        "manufacturer",
        &wire.manufacturer,
        &mut options.manufacturer,
    );
    name(
        "serial_number",
        &wire.serial_number,
        &mut options.serial_number,
    );
    if let Some(t) = &wire.timestamp {
        if is_utc_timestamp(t) {
            options.timestamp = t.clone();
        } else {
            problems.push(
                "/export/timestamp",
                "expected an ISO 8601 time in UTC, as YYYY-MM-DDTHH:MM:SS.ffZ (fraction optional)",
            );
        }
    }
    for (member, value, into) in [
        ("window", wire.window, &mut options.window),
        ("horizon", wire.horizon, &mut options.horizon),
    ] {
        let Some(v) = value else { continue };
        let least = u64::from(member == "window");
        if (least..=MAX_ORDER_WINDOW).contains(&v) {
            *into = v as usize;
        } else {
            problems.push(
                format!("/export/{member}"),
                format!(
                    "{member} = {v} is out of range: expected {least} to {MAX_ORDER_WINDOW} nodes"
                ),
            );
        }
    }
    options
}

/// Whether `t` is `YYYY-MM-DDTHH:MM:SS[.f…]Z` with fields in range.
fn is_utc_timestamp(t: &str) -> bool {
    let b = t.as_bytes();
    let digits = |r: std::ops::Range<usize>| {
        b.get(r.clone())
            .filter(|d| d.iter().all(u8::is_ascii_digit))
            .map(|d| d.iter().fold(0u32, |n, c| n * 10 + u32::from(c - b'0')))
    };
    let (Some(_), Some(month), Some(day), Some(hour), Some(minute), Some(second)) = (
        digits(0..4),
        digits(5..7),
        digits(8..10),
        digits(11..13),
        digits(14..16),
        digits(17..19),
    ) else {
        return false;
    };
    let separators = b.len() >= 20
        && b[4] == b'-'
        && b[7] == b'-'
        && b[10] == b'T'
        && b[13] == b':'
        && b[16] == b':';
    let tail = &b[19.min(b.len())..];
    let tail_ok = match tail {
        [b'Z'] => true,
        [b'.', fraction @ .., b'Z'] => {
            !fraction.is_empty() && fraction.iter().all(u8::is_ascii_digit)
        }
        _ => false,
    };
    separators
        && tail_ok
        && (1..=12).contains(&month)
        && (1..=31).contains(&day)
        && hour < 24
        && minute < 60
        && second < 61
}

/// A contour, sampled, with its vicinity: the geometry shared by plans and
/// analyses. Errors point at `/contour/...`, `/samples`, `/spacing` and
/// `/vicinity/...`. A geographic contour is placed about its own centre.
pub(crate) fn geometry(
    contour: &ContourWire,
    samples: Option<u64>,
    spacing: Option<f64>,
    vicinity: Option<&VicinityWire>,
    limits: &Limits,
    problems: &mut Problems,
) -> Option<(Contour, SampledContour, Vicinity)> {
    placed_geometry(contour, None, samples, spacing, vicinity, limits, problems)
        .map(|(curve, sampled, vicinity, _)| (curve, sampled, vicinity))
}

/// [`geometry`] for a request with an `origin`: also where the local frame
/// lies on the Earth, when the contour is geographic or the origin given.
pub(crate) fn placed_geometry(
    contour: &ContourWire,
    origin: Option<PointWire>,
    samples: Option<u64>,
    spacing: Option<f64>,
    vicinity: Option<&VicinityWire>,
    limits: &Limits,
    problems: &mut Problems,
) -> Option<(Contour, SampledContour, Vicinity, Option<LocalFrame>)> {
    let points = match contour {
        ContourWire::Circle(_) | ContourWire::Geojson(_) => 0,
        ContourWire::Polygon(p) => p.vertices.len(),
        ContourWire::Spline(s) => s.points.len(),
    };
    // How far waypoints may stray from the contour: a vicinity's diameter,
    // or the Hénon state itself (within 2 m) without one.
    let margin = vicinity
        .and_then(|v| v.diameter)
        .filter(|d| d.is_finite())
        .map_or(2.0, f64::abs);
    let mut frame = None;
    let curve = if points > limits.max_points {
        let field = match contour {
            ContourWire::Spline(_) => "points",
            _ => "vertices",
        };
        problems.push(
            format!("/contour/{field}"),
            format!(
                "{field} accepts at most {} points here, got {points}",
                limits.max_points
            ),
        );
        None
    } else {
        match crate::geo::place(contour, origin, margin) {
            Err(errors) => {
                for e in errors {
                    problems.push(e.pointer, e.detail);
                }
                None
            }
            Ok(placed) => {
                frame = placed.frame;
                if let Some(ring) = placed.ring_pointer.as_deref()
                    && let ContourWire::Polygon(p) = placed.contour.as_ref()
                    && p.vertices.len() > limits.max_points
                {
                    problems.push(
                        ring,
                        format!(
                            "a ring accepts at most {} positions here, got {}",
                            limits.max_points,
                            p.vertices.len() + 1
                        ),
                    );
                    None
                } else {
                    match Contour::try_from(placed.contour.as_ref()) {
                        Ok(curve) => Some(curve),
                        Err(errors) => {
                            for e in errors {
                                let pointer = match placed.ring_pointer.as_deref() {
                                    // A GeoJSON ring's positions are the polygon's vertices.
                                    Some(ring) => match e.pointer.strip_prefix("/vertices") {
                                        Some(rest) => format!("{ring}{rest}"),
                                        None => ring.to_owned(),
                                    },
                                    None => format!("/contour{}", e.pointer),
                                };
                                problems.push(pointer, e.detail);
                            }
                            None
                        }
                    }
                }
            }
        }
    };
    let vicinity = match vicinity {
        Some(v) => problems.part("/vicinity", Vicinity::try_from(v)),
        None => Some(Vicinity::NONE),
    };
    let sampling = match (samples, spacing) {
        (Some(n), None) => Some((Sampling::Count(n), "/samples")),
        (None, Some(s)) => Some((Sampling::Spacing(s), "/spacing")),
        (Some(_), Some(_)) => {
            problems.push("/spacing", "give either `samples` or `spacing`, not both");
            None
        }
        (None, None) => {
            problems.push(
                "/samples",
                "missing field `samples`: give the samples per lap, or a `spacing` in metres",
            );
            None
        }
    };
    let (curve, (sampling, pointer)) = (curve?, sampling?);
    let perimeter = curve.perimeter();
    let p = match sampling.resolve(perimeter) {
        Ok(p) if p <= limits.max_samples => p,
        Ok(_) | Err(ContourError::SamplesOutOfRange { .. }) => {
            let asked = match sampling {
                Sampling::Count(n) => format!("samples = {n}"),
                Sampling::Spacing(s) => format!(
                    "spacing = {s} m gives {} samples per lap of {perimeter} m, which",
                    (perimeter / s).round()
                ),
            };
            problems.push(
                pointer,
                format!(
                    "{asked} is out of range: expected {MIN_SAMPLES} to {} samples per lap",
                    limits.max_samples
                ),
            );
            return None;
        }
        Err(e) => {
            problems.push(pointer, e.to_string());
            return None;
        }
    };
    let sampled = match curve.sample(Sampling::Count(p)) {
        Ok(s) => s,
        Err(e) => {
            problems.push(pointer, e.to_string());
            return None;
        }
    };
    Some((curve, sampled, vicinity?, frame))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn core_fields_become_pointers() {
        assert_eq!(pointer_from_field("vertices[3][1]"), "/vertices/3/1");
        assert_eq!(pointer_from_field("center[0]"), "/center/0");
        assert_eq!(pointer_from_field("seed.x"), "/seed/x");
        assert_eq!(pointer_from_field("radius"), "/radius");
        assert_eq!(pointer_from_field("a/b"), "/a~1b");
    }

    #[test]
    fn contour_errors_point_at_the_member() {
        let wire: ContourWire =
            serde_json::from_str(r#"{"type":"polygon","vertices":[[0,0],[1,0],[2,0],[3,1e300]]}"#)
                .unwrap();
        let err = Contour::try_from(&wire).unwrap_err();
        assert_eq!(err[0].pointer, "/vertices/3/1");
        let wire: ContourWire =
            serde_json::from_str(r#"{"type":"spline","points":[[0,0],[1,0],[1,0]]}"#).unwrap();
        assert_eq!(
            Contour::try_from(&wire).unwrap_err()[0].pointer,
            "/points/2"
        );
        let wire: ContourWire = serde_json::from_str(r#"{"type":"circle","radius":0}"#).unwrap();
        assert_eq!(Contour::try_from(&wire).unwrap_err()[0].pointer, "/radius");
    }

    #[test]
    fn vicinity_defaults_to_fit_with_a_diameter() {
        let v: VicinityWire = serde_json::from_str(r#"{"diameter":1.6}"#).unwrap();
        let v = Vicinity::try_from(&v).unwrap();
        assert_eq!(v.adaptation(), Adaptation::Fit { diameter: 1.6 });
        let v: VicinityWire = serde_json::from_str(r#"{"adaptation":"paper"}"#).unwrap();
        assert_eq!(Vicinity::try_from(&v).unwrap_err()[0].pointer, "/diameter");
        let v: VicinityWire = serde_json::from_str(r#"{"diameter":0}"#).unwrap();
        assert_eq!(Vicinity::try_from(&v).unwrap_err()[0].pointer, "/diameter");
    }

    const SECRET: &str = "3f8e1c9a7b5d2e4f6a8c0b1d3e5f7a9c2b4d6e8f0a1c3e5b7d9f1a2c4e6b8d0f";

    fn keyed(json: &str) -> Result<ChaosSpec, Vec<FieldError>> {
        let w: ChaosWire = serde_json::from_str(json).unwrap();
        chaos_spec(Some(&w), &Limits::default())
    }

    #[test]
    fn keyed_chaos_and_its_errors() {
        let spec = keyed(&format!(r#"{{"seed":{{"secret":"{SECRET}"}}}}"#)).unwrap();
        assert_eq!(spec.reseeding().map(|r| r.every()), Some(16));
        let spec = keyed(&format!(
            r#"{{"seed":{{"secret":"{SECRET}"}},"reseed_every":1}}"#
        ))
        .unwrap();
        assert_eq!(spec.reseeding().map(|r| r.every()), Some(1));
        let pointer = |json: String| keyed(&json).unwrap_err()[0].pointer.clone();
        assert_eq!(
            pointer(r#"{"seed":{"secret":"00ff"}}"#.into()),
            "/seed/secret"
        );
        assert_eq!(
            pointer(format!(
                r#"{{"seed":{{"secret":"{SECRET}"}},"reseed_every":0}}"#
            )),
            "/reseed_every"
        );
        assert_eq!(
            pointer(format!(
                r#"{{"seed":{{"secret":"{SECRET}"}},"reseed_every":4097}}"#
            )),
            "/reseed_every"
        );
        assert_eq!(
            pointer(format!(r#"{{"seed":{{"secret":"{SECRET}"}},"a":1.3}}"#)),
            "/a"
        );
        assert_eq!(
            pointer(r#"{"seed":{"secret_ref":"night"}}"#.into()),
            "/seed/secret_ref"
        );
        assert_eq!(pointer(r#"{"reseed_every":16}"#.into()), "/reseed_every");
        for e in [
            keyed(r#"{"seed":{"secret":"00ff"}}"#).unwrap_err(),
            keyed(r#"{"seed":{"secret_ref":"night"}}"#).unwrap_err(),
        ] {
            assert!(!e[0].detail.contains("00ff"), "{}", e[0].detail);
        }
    }

    #[test]
    fn chaos_defaults_and_errors() {
        let chaos_spec = |w| chaos_spec(w, &Limits::default());
        let spec = chaos_spec(None).unwrap();
        assert_eq!(spec.seed(), DEFAULT_SEED);
        assert!(spec.params().is_classical());
        let w: ChaosWire = serde_json::from_str(r#"{"seed":{"x":0,"y":2}}"#).unwrap();
        assert_eq!(chaos_spec(Some(&w)).unwrap_err()[0].pointer, "/seed");
        let w: ChaosWire = serde_json::from_str(r#"{"a":11}"#).unwrap();
        assert_eq!(chaos_spec(Some(&w)).unwrap_err()[0].pointer, "/a");
        let w: ChaosWire = serde_json::from_str(r#"{"seed":{"key":""}}"#).unwrap();
        assert_eq!(chaos_spec(Some(&w)).unwrap_err()[0].pointer, "/seed/key");
        let w: ChaosWire = serde_json::from_str(r#"{"a":1.0}"#).unwrap();
        assert_eq!(chaos_spec(Some(&w)).unwrap_err()[0].pointer, "");
    }
}

//! The JSON wire format: serde request and response types, shared by every
//! transport that speaks JSON (HTTP now, the command line's files too).
//!
//! Conventions: snake_case members; points are `[x, y]` arrays in metres;
//! waypoints are `{"index", "x", "y"}`; unknown members are refused, so a
//! typo is an error rather than a silently ignored setting. These types only
//! describe shapes; [`crate::domain`] turns them into validated specs.

pub mod analysis;
pub mod plan;
pub mod simulation;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A point `[x, y]` in metres, in the world frame.
pub type PointWire = [f64; 2];

/// A closed contour C, tagged by `type`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
// Deserialised through a flat struct so that errors inside a contour keep
// their exact field path (serde loses it inside internally tagged enums).
#[serde(try_from = "RawContour", tag = "type", rename_all = "snake_case")]
pub enum ContourWire {
    /// A circle (eq. 13).
    Circle(CircleWire),
    /// A closed polygon, implicitly closed; two vertices make a segment
    /// patrolled back and forth.
    Polygon(PolygonWire),
    /// A closed cubic spline through its points.
    Spline(SplineWire),
}

/// A circle: sample n lies at angle `theta0 ± 2πn/p`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"type": "circle", "center": [0, 0], "radius": 5, "theta0": 0, "direction": "ccw"}))]
pub struct CircleWire {
    /// Centre `[x, y]`, metres. Default `[0, 0]`.
    #[schema(value_type = [f64; 2], min_items = 2, max_items = 2, required = false, example = json!([0.0, 0.0]))]
    pub center: PointWire,
    /// Radius, metres, in `(0, 1e7]`.
    #[schema(example = 5.0)]
    pub radius: f64,
    /// Angle of sample 0, radians, within ±1e6. Default 0.
    #[schema(required = false, default = 0.0)]
    pub theta0: f64,
    /// Sense of travel. Default `ccw`.
    #[schema(required = false)]
    pub direction: DirectionWire,
}

/// A closed polygon: samples at equal arc length from vertex 0.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"type": "polygon", "vertices": [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]]}))]
pub struct PolygonWire {
    /// At least two vertices `[x, y]`, metres.
    #[schema(value_type = Vec<[f64; 2]>, min_items = 2)]
    pub vertices: Vec<PointWire>,
}

/// A closed cubic spline through at least three points.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"type": "spline", "points": [[1, 1], [2, 1], [5, 2], [3, 5], [1, 5], [2, 3]], "boundary": "natural"}))]
pub struct SplineWire {
    /// At least three points `[x, y]`, metres; consecutive points must differ.
    #[schema(value_type = Vec<[f64; 2]>, min_items = 3)]
    pub points: Vec<PointWire>,
    /// End conditions. Default `periodic`.
    #[schema(required = false)]
    pub boundary: BoundaryWire,
    /// Knot spacing. Default `chordal`.
    #[schema(required = false)]
    pub parametrization: ParametrizationWire,
    /// Where the samples fall. Default `arc_length`.
    #[schema(required = false)]
    pub spacing: SplineSpacingWire,
}

/// Sense of travel along a circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DirectionWire {
    /// Counter-clockwise (the angle grows).
    #[default]
    Ccw,
    /// Clockwise.
    Cw,
}

/// End conditions of a closed spline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryWire {
    /// C² everywhere, the joint included.
    #[default]
    Periodic,
    /// Natural, as in the paper: a corner at point 0.
    Natural,
}

/// Knot spacing of a spline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ParametrizationWire {
    /// Chord length.
    #[default]
    Chordal,
    /// Unit spacing.
    Uniform,
    /// Square root of the chord length.
    Centripetal,
}

/// Where a spline's samples fall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SplineSpacingWire {
    /// Equal arc length: the frame moves at constant speed.
    #[default]
    ArcLength,
    /// Equal parameter steps.
    Parameter,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum ContourKind {
    Circle,
    Polygon,
    Spline,
}

/// Every member any contour may have; [`ContourWire`]'s `TryFrom` checks
/// that a contour has exactly the members of its type.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContour {
    #[serde(rename = "type")]
    kind: ContourKind,
    center: Option<PointWire>,
    radius: Option<f64>,
    theta0: Option<f64>,
    direction: Option<DirectionWire>,
    vertices: Option<Vec<PointWire>>,
    points: Option<Vec<PointWire>>,
    boundary: Option<BoundaryWire>,
    parametrization: Option<ParametrizationWire>,
    spacing: Option<SplineSpacingWire>,
}

impl TryFrom<RawContour> for ContourWire {
    // serde reports it at the contour's path; the message names the member
    // in serde's own words, which the extractor turns into a pointer.
    type Error = String;

    fn try_from(raw: RawContour) -> Result<Self, String> {
        let present = [
            ("center", raw.center.is_some()),
            ("radius", raw.radius.is_some()),
            ("theta0", raw.theta0.is_some()),
            ("direction", raw.direction.is_some()),
            ("vertices", raw.vertices.is_some()),
            ("points", raw.points.is_some()),
            ("boundary", raw.boundary.is_some()),
            ("parametrization", raw.parametrization.is_some()),
            ("spacing", raw.spacing.is_some()),
        ];
        let (kind, allowed): (&str, &[&str]) = match raw.kind {
            ContourKind::Circle => ("circle", &["center", "radius", "theta0", "direction"]),
            ContourKind::Polygon => ("polygon", &["vertices"]),
            ContourKind::Spline => (
                "spline",
                &["points", "boundary", "parametrization", "spacing"],
            ),
        };
        if let Some((name, _)) = present
            .iter()
            .find(|(name, is_set)| *is_set && !allowed.contains(name))
        {
            return Err(format!(
                "unknown field `{name}` for a {kind}, expected {}",
                allowed
                    .iter()
                    .map(|a| format!("`{a}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let missing = |name: &str| format!("missing field `{name}`");
        Ok(match raw.kind {
            ContourKind::Circle => Self::Circle(CircleWire {
                center: raw.center.unwrap_or([0.0, 0.0]),
                radius: raw.radius.ok_or_else(|| missing("radius"))?,
                theta0: raw.theta0.unwrap_or(0.0),
                direction: raw.direction.unwrap_or_default(),
            }),
            ContourKind::Polygon => Self::Polygon(PolygonWire {
                vertices: raw.vertices.ok_or_else(|| missing("vertices"))?,
            }),
            ContourKind::Spline => Self::Spline(SplineWire {
                points: raw.points.ok_or_else(|| missing("points"))?,
                boundary: raw.boundary.unwrap_or_default(),
                parametrization: raw.parametrization.unwrap_or_default(),
                spacing: raw.spacing.unwrap_or_default(),
            }),
        })
    }
}

/// The vicinity: a circle of diameter d around each contour sample that the
/// waypoints keep to. Omitted: adaptation `none` (the Hénon state is the
/// offset, in metres).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"diameter": 1.6, "adaptation": "fit", "orientation": "fixed"}))]
pub struct VicinityWire {
    /// Diameter d, metres, in `[1e-6, 1e6]`. Required by `fit` and `paper`.
    pub diameter: Option<f64>,
    /// How the Hénon state is fitted: `fit` (the default when a diameter is
    /// given; every waypoint within d/2 of its sample), `paper` (eq. 10 as
    /// printed) or `none`.
    pub adaptation: Option<AdaptationWire>,
    /// Whether the frame turns with the contour. Default `fixed`.
    pub orientation: Option<OrientationWire>,
}

/// Vicinity adaptation T.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum AdaptationWire {
    /// `T(h) = s·(h − c)`: scaled to fit the vicinity.
    Fit,
    /// Eq. (10) as printed: `x̃ = 0.3225·d·x + 0.0875·d`, `ỹ = y`.
    Paper,
    /// `T(h) = h`.
    None,
}

/// Orientation of the mobile frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum OrientationWire {
    /// The frame translates and never rotates (the paper).
    #[default]
    Fixed,
    /// The frame's x axis follows the contour tangent.
    Tangent,
}

/// The chaotic generator: Hénon parameters and a seed. Omitted: a = 1.4,
/// b = 0.3 and the seed (0.1, 0.1) — fine for trying the service and for
/// reproducing the paper, but public: a patrol that must stay unpredictable
/// supplies its own secret seed or key.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"a": 1.4, "b": 0.3, "seed": {"x": 0.1, "y": 0.1}}))]
pub struct ChaosWire {
    /// Hénon `a`, within ±10. Default 1.4.
    pub a: Option<f64>,
    /// Hénon `b`, within ±10. Default 0.3.
    pub b: Option<f64>,
    /// The seed h₀. Default `{"x": 0.1, "y": 0.1}`.
    pub seed: Option<SeedWire>,
}

/// A seed: an explicit state (inside the trapping region Ω for the classical
/// map) or a key string hashed to a point of Ω (SHA-256, documented in
/// `patrol_core::seed_from_key`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(try_from = "RawSeed", untagged)]
pub enum SeedWire {
    /// An explicit state.
    State(StateWire),
    /// A key, 1 to 1024 bytes of UTF-8.
    Key(KeyWire),
}

/// A seed derived from a key.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"key": "north-fence/night"}))]
pub struct KeyWire {
    /// The key.
    pub key: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSeed {
    x: Option<f64>,
    y: Option<f64>,
    key: Option<String>,
}

impl TryFrom<RawSeed> for SeedWire {
    type Error = String;

    fn try_from(raw: RawSeed) -> Result<Self, String> {
        match (raw.x, raw.y, raw.key) {
            (Some(x), Some(y), None) => Ok(Self::State(StateWire { x, y })),
            (None, None, Some(key)) => Ok(Self::Key(KeyWire { key })),
            (_, _, Some(_)) => Err("unknown field `key`: give either `x` and `y`, or `key`".into()),
            (None, _, None) => Err("missing field `x`".into()),
            (_, None, None) => Err("missing field `y`".into()),
        }
    }
}

/// A Hénon state `(x, y)`, dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"x": 0.1, "y": 0.1}))]
pub struct StateWire {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contours_parse_with_defaults() {
        let c: ContourWire = serde_json::from_str(r#"{"type":"circle","radius":5}"#).unwrap();
        assert_eq!(
            c,
            ContourWire::Circle(CircleWire {
                center: [0.0, 0.0],
                radius: 5.0,
                theta0: 0.0,
                direction: DirectionWire::Ccw
            })
        );
        let c: ContourWire =
            serde_json::from_str(r#"{"vertices":[[0,0],[1,0]],"type":"polygon"}"#).unwrap();
        assert!(matches!(c, ContourWire::Polygon(ref p) if p.vertices.len() == 2));
    }

    #[test]
    fn contour_members_of_another_type_are_refused() {
        let err = serde_json::from_str::<ContourWire>(
            r#"{"type":"circle","radius":5,"vertices":[[0,0]]}"#,
        )
        .unwrap_err();
        assert!(
            err.to_string().starts_with("unknown field `vertices`"),
            "{err}"
        );
        let err = serde_json::from_str::<ContourWire>(r#"{"type":"spline"}"#).unwrap_err();
        assert!(
            err.to_string().starts_with("missing field `points`"),
            "{err}"
        );
    }

    #[test]
    fn seeds_are_a_state_or_a_key() {
        let s: SeedWire = serde_json::from_str(r#"{"x":0.1,"y":0.2}"#).unwrap();
        assert_eq!(s, SeedWire::State(StateWire { x: 0.1, y: 0.2 }));
        let s: SeedWire = serde_json::from_str(r#"{"key":"k"}"#).unwrap();
        assert_eq!(s, SeedWire::Key(KeyWire { key: "k".into() }));
        assert!(serde_json::from_str::<SeedWire>(r#"{"x":0.1,"key":"k"}"#).is_err());
        assert!(serde_json::from_str::<SeedWire>(r#"{"x":0.1}"#).is_err());
    }
}

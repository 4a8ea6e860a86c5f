//! The JSON wire format: serde request and response types, shared by every
//! transport that speaks JSON (HTTP now, the command line's files too).
//!
//! Conventions: snake_case members; points are `[x, y]` arrays in metres;
//! waypoints are `{"index", "x", "y"}`; unknown members are refused, so a
//! typo is an error rather than a silently ignored setting. These types only
//! describe shapes; [`crate::domain`] turns them into validated specs.

pub mod analysis;
pub mod fleet;
pub mod json;
pub mod plan;
pub mod schema;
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
    /// A GeoJSON geometry or Feature in WGS 84 (RFC 7946): a Polygon's
    /// exterior ring, or a closed LineString, patrolled as a polygon in the
    /// order of its positions.
    Geojson(GeoJsonContourWire),
}

/// The coordinate reference system of a contour's points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CrsWire {
    /// Metres in the plan's local frame (east and north of `origin` when
    /// the request gives one).
    #[default]
    Local,
    /// WGS 84: points are `[lon, lat]` in degrees; radii, spacings and the
    /// vicinity stay in metres. The plan is made in the local east-north-up
    /// plane about the request's `origin` (default: the contour's centre).
    Wgs84,
}

impl CrsWire {
    /// Whether this is the default, local metres.
    pub fn is_local(&self) -> bool {
        *self == Self::Local
    }
}

/// A contour given as GeoJSON.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"type": "geojson", "geojson": {"type": "Polygon", "coordinates": [[[2.2945, 48.8584], [2.2960, 48.8576], [2.2950, 48.8566], [2.2932, 48.8574], [2.2945, 48.8584]]]}}))]
pub struct GeoJsonContourWire {
    /// A GeoJSON Polygon (its exterior ring; no holes), a closed
    /// LineString, or a Feature with one of them as its geometry; positions
    /// `[lon, lat]` or `[lon, lat, altitude]` in degrees (the altitude is
    /// ignored).
    #[schema(value_type = Object)]
    pub geojson: serde_json::Value,
}

/// A circle: sample n lies at angle `theta0 ± 2πn/p`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"type": "circle", "center": [0, 0], "radius": 5, "theta0": 0, "direction": "ccw"}))]
pub struct CircleWire {
    /// Centre `[x, y]`, metres, default `[0, 0]`; in WGS 84 `[lon, lat]`,
    /// degrees, and required.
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
    /// What `center` is in. Default `local`.
    #[serde(skip_serializing_if = "CrsWire::is_local")]
    #[schema(required = false)]
    pub crs: CrsWire,
}

/// A closed polygon: samples at equal arc length from vertex 0.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[schema(example = json!({"type": "polygon", "vertices": [[-4, -4], [-2, 4], [4, 4], [2, 2], [4, 0]]}))]
pub struct PolygonWire {
    /// At least two vertices `[x, y]`, metres.
    #[schema(value_type = Vec<[f64; 2]>, min_items = 2)]
    pub vertices: Vec<PointWire>,
    /// What the vertices are in. Default `local`.
    #[serde(skip_serializing_if = "CrsWire::is_local")]
    #[schema(required = false)]
    pub crs: CrsWire,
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
    /// What the points are in. Default `local`.
    #[serde(skip_serializing_if = "CrsWire::is_local")]
    #[schema(required = false)]
    pub crs: CrsWire,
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
    Geojson,
}

/// Every member any contour may have; [`ContourWire`]'s `TryFrom` checks
/// that a contour has exactly the members of its type. A member given as
/// `null` counts as given: a circle with `"vertices": null` is refused like
/// one with vertices.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContour {
    #[serde(rename = "type")]
    kind: ContourKind,
    #[serde(default, deserialize_with = "given")]
    center: Option<Option<PointWire>>,
    #[serde(default, deserialize_with = "given")]
    radius: Option<Option<f64>>,
    #[serde(default, deserialize_with = "given")]
    theta0: Option<Option<f64>>,
    #[serde(default, deserialize_with = "given")]
    direction: Option<Option<DirectionWire>>,
    #[serde(default, deserialize_with = "given")]
    vertices: Option<Option<Vec<PointWire>>>,
    #[serde(default, deserialize_with = "given")]
    points: Option<Option<Vec<PointWire>>>,
    #[serde(default, deserialize_with = "given")]
    boundary: Option<Option<BoundaryWire>>,
    #[serde(default, deserialize_with = "given")]
    parametrization: Option<Option<ParametrizationWire>>,
    #[serde(default, deserialize_with = "given")]
    spacing: Option<Option<SplineSpacingWire>>,
    #[serde(default, deserialize_with = "given")]
    crs: Option<Option<CrsWire>>,
    #[serde(default, deserialize_with = "given")]
    geojson: Option<Option<serde_json::Value>>,
}

/// A member that is present, `null` or not: `Some(None)` for `null`.
fn given<'de, D, T>(d: D) -> Result<Option<Option<T>>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<T>::deserialize(d).map(Some)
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
            ("crs", raw.crs.is_some()),
            ("geojson", raw.geojson.is_some()),
        ];
        let (kind, allowed): (&str, &[&str]) = match raw.kind {
            ContourKind::Circle => (
                "circle",
                &["center", "radius", "theta0", "direction", "crs"],
            ),
            ContourKind::Polygon => ("polygon", &["vertices", "crs"]),
            ContourKind::Spline => (
                "spline",
                &["points", "boundary", "parametrization", "spacing", "crs"],
            ),
            ContourKind::Geojson => ("geojson contour", &["geojson"]),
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
        let crs = raw.crs.flatten().unwrap_or_default();
        Ok(match raw.kind {
            // The default centre is the local origin; on the Earth it would
            // be 0° N 0° E, which no caller means.
            ContourKind::Circle if crs == CrsWire::Wgs84 && raw.center.flatten().is_none() => {
                return Err(
                    "missing field `center`: a circle in WGS 84 needs its centre, [lon, lat] in degrees"
                        .into(),
                );
            }
            ContourKind::Circle => Self::Circle(CircleWire {
                center: raw.center.flatten().unwrap_or([0.0, 0.0]),
                radius: raw.radius.flatten().ok_or_else(|| missing("radius"))?,
                theta0: raw.theta0.flatten().unwrap_or(0.0),
                direction: raw.direction.flatten().unwrap_or_default(),
                crs,
            }),
            ContourKind::Polygon => Self::Polygon(PolygonWire {
                vertices: raw.vertices.flatten().ok_or_else(|| missing("vertices"))?,
                crs,
            }),
            ContourKind::Spline => Self::Spline(SplineWire {
                points: raw.points.flatten().ok_or_else(|| missing("points"))?,
                boundary: raw.boundary.flatten().unwrap_or_default(),
                parametrization: raw.parametrization.flatten().unwrap_or_default(),
                spacing: raw.spacing.flatten().unwrap_or_default(),
                crs,
            }),
            ContourKind::Geojson => Self::Geojson(GeoJsonContourWire {
                geojson: raw.geojson.flatten().ok_or_else(|| missing("geojson"))?,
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
/// reproducing the paper, but public. A state or key seed is the paper's
/// mode: an observer holding a few exact waypoints recovers the state and
/// forecasts the rest of the patrol. A patrol that must stay unpredictable
/// gives a `secret` (or a `secret_ref`): keyed mode, re-seeded every
/// `reseed_every` waypoints.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"a": 1.4, "b": 0.3, "seed": {"x": 0.1, "y": 0.1}}))]
pub struct ChaosWire {
    /// Hénon `a`, within ±10. Default 1.4 (keyed mode: must be 1.4).
    pub a: Option<f64>,
    /// Hénon `b`, within ±10. Default 0.3 (keyed mode: must be 0.3).
    pub b: Option<f64>,
    /// The seed h₀. Default `{"x": 0.1, "y": 0.1}`.
    pub seed: Option<SeedWire>,
    /// Keyed mode only: the epoch length m, 1 to 4096 waypoints. Default 16.
    /// An observer without the secret forecasts at most to the end of the
    /// current epoch: m − (n mod m) waypoints from index n.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reseed_every: Option<u64>,
}

/// A seed: an explicit state (inside the trapping region Ω for the classical
/// map), a key string hashed to a point of Ω (SHA-256, documented in
/// `patrol_core::seed_from_key`), or, for keyed mode, a secret given inline
/// or named.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(try_from = "RawSeed", untagged)]
pub enum SeedWire {
    /// An explicit state.
    State(StateWire),
    /// A key, 1 to 1024 bytes of UTF-8.
    Key(KeyWire),
    /// Keyed mode: a secret of 16 to 64 random bytes.
    Secret(SecretWire),
    /// Keyed mode: a secret the service holds, by name.
    SecretRef(SecretRefWire),
}

/// A keyed-mode secret, inline.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"secret": "3f8e1c9a7b5d2e4f6a8c0b1d3e5f7a9c2b4d6e8f0a1c3e5b7d9f1a2c4e6b8d0f"}))]
pub struct SecretWire {
    /// 16 to 64 random bytes as 32 to 128 hex digits; make one with
    /// `openssl rand -hex 32`. Never echoed, logged or counted.
    #[schema(value_type = String, min_length = 32, max_length = 128, pattern = "^[0-9a-fA-F]+$")]
    pub secret: SecretHex,
}

/// A keyed-mode secret, by the name the service's `chaos_secrets` gives it.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"secret_ref": "fleet/north"}))]
pub struct SecretRefWire {
    /// The name: 1 to 64 ASCII letters, digits, `-`, `_`, `.`, `/`.
    pub secret_ref: String,
}

/// Secret text from a request: serialised as it is (a sealed cursor holds
/// it), never shown by `Debug`.
#[derive(Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(transparent)]
pub struct SecretHex(pub String);

impl std::fmt::Debug for SecretHex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("(secret)")
    }
}

/// A seed derived from a key.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"key": "north-fence/night"}))]
pub struct KeyWire {
    /// The key.
    pub key: String,
}

/// Every member any seed may have. As for contours, a member given as
/// `null` counts as given.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSeed {
    #[serde(default, deserialize_with = "given")]
    x: Option<Option<f64>>,
    #[serde(default, deserialize_with = "given")]
    y: Option<Option<f64>>,
    #[serde(default, deserialize_with = "given")]
    key: Option<Option<String>>,
    #[serde(default, deserialize_with = "given")]
    secret: Option<Option<SecretHex>>,
    #[serde(default, deserialize_with = "given")]
    secret_ref: Option<Option<String>>,
}

impl TryFrom<RawSeed> for SeedWire {
    type Error = String;

    fn try_from(raw: RawSeed) -> Result<Self, String> {
        let state = raw.x.is_some() || raw.y.is_some();
        let given = [
            ("x", state),
            ("key", raw.key.is_some()),
            ("secret", raw.secret.is_some()),
            ("secret_ref", raw.secret_ref.is_some()),
        ];
        let mut present = given
            .iter()
            .filter(|(_, is_set)| *is_set)
            .map(|(name, _)| *name);
        if let (Some(_), Some(second)) = (present.next(), present.next()) {
            return Err(format!(
                "unknown field `{second}`: give one seed source, either `x` and `y`, `key`, \
                 `secret` or `secret_ref`"
            ));
        }
        let (x, y) = (raw.x.flatten(), raw.y.flatten());
        match (x, y, raw.key, raw.secret, raw.secret_ref) {
            (Some(x), Some(y), ..) => Ok(Self::State(StateWire { x, y })),
            (_, _, Some(Some(key)), ..) => Ok(Self::Key(KeyWire { key })),
            (.., Some(Some(secret)), _) => Ok(Self::Secret(SecretWire { secret })),
            (.., Some(Some(secret_ref))) => Ok(Self::SecretRef(SecretRefWire { secret_ref })),
            (_, _, Some(None), ..) => Err("missing field `key`".into()),
            (.., Some(None), _) => Err("missing field `secret`".into()),
            (.., Some(None)) => Err("missing field `secret_ref`".into()),
            (None, ..) => Err("missing field `x`".into()),
            (_, None, ..) => Err("missing field `y`".into()),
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
                direction: DirectionWire::Ccw,
                crs: CrsWire::Local,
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
        let s: SeedWire = serde_json::from_str(r#"{"secret_ref":"fleet/north"}"#).unwrap();
        assert_eq!(
            s,
            SeedWire::SecretRef(SecretRefWire {
                secret_ref: "fleet/north".into()
            })
        );
        let e = serde_json::from_str::<SeedWire>(r#"{"x":0.1,"y":0.2,"secret":"00"}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("unknown field `secret`: give one seed source"),
            "{e}"
        );
        let s: SeedWire = serde_json::from_str(r#"{"secret":"abcdef"}"#).unwrap();
        assert_eq!(format!("{s:?}"), "Secret(SecretWire { secret: (secret) })");
    }
}

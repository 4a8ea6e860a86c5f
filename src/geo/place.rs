//! Placing a contour: a geographic contour (`crs: wgs84`, or GeoJSON) is
//! projected into the local east-north-up plane about the request's
//! `origin` (default: its centre); a local contour with an `origin` keeps
//! its metres and gains a place on the Earth.
//!
//! What one tangent plane cannot carry is refused, never distorted: a
//! contour (with its vicinity) reaching more than [`MAX_EXTENT`] from the
//! origin, within a degree of a pole, or across the antimeridian, where
//! longitudes jump and a GeoJSON answer would have to be cut in two; and,
//! for rings, one that crosses itself.

use std::borrow::Cow;

use super::frame::{LocalFrame, MAX_EXTENT, MAX_LATITUDE};
use super::geojson;
use super::ring::self_intersection;
use crate::error::FieldError;
use crate::wire::{
    CircleWire, ContourWire, CrsWire, GeoJsonContourWire, PointWire, PolygonWire, SplineWire,
};

/// A contour in local metres, and where its frame lies on the Earth.
#[derive(Debug, Clone)]
pub struct Placed<'a> {
    /// The contour, in metres of the local frame.
    pub contour: Cow<'a, ContourWire>,
    /// The frame, when the request placed the contour on the Earth.
    pub frame: Option<LocalFrame>,
    /// For a contour read from GeoJSON: the pointer (from the request's
    /// root) of its ring's positions, which errors about the polygon's
    /// vertices are moved to.
    pub ring_pointer: Option<String>,
}

/// Places `contour` with the request's `origin`. `margin` is how far beyond
/// the contour the waypoints may go, metres (the vicinity's reach).
///
/// # Errors
/// The field errors, with pointers from the request's root (`/origin/1`,
/// `/contour/vertices/3/0`, `/contour/geojson/coordinates/0/4`).
pub fn place(
    contour: &ContourWire,
    origin: Option<PointWire>,
    margin: f64,
) -> Result<Placed<'_>, Vec<FieldError>> {
    let mut errors = Vec::new();
    let origin = origin.and_then(|o| check_position(o, "/origin", &mut errors));
    let geographic = geographic_points(contour, &mut errors);
    if !errors.is_empty() {
        return Err(errors);
    }
    let Some(points) = geographic else {
        // Local metres: unchanged, placed on the Earth by the origin if any.
        let Some(origin) = origin else {
            return Ok(Placed {
                contour: Cow::Borrowed(contour),
                frame: None,
                ring_pointer: None,
            });
        };
        let frame = LocalFrame::new(origin);
        let reach = local_reach(contour) + margin;
        check_reach(
            &frame,
            reach,
            "/origin",
            "the contour, in metres about the origin,",
        )?;
        return Ok(Placed {
            contour: Cow::Borrowed(contour),
            frame: Some(frame),
            ring_pointer: None,
        });
    };
    let given_origin = origin.is_some();
    let origin = origin.unwrap_or_else(|| match contour {
        ContourWire::Circle(c) => c.center,
        _ => centre(&points.positions),
    });
    let frame = LocalFrame::new(origin);
    // Every point near the origin, on its side of the Earth.
    let mut reach: f64 = 0.0;
    for (k, p) in points.positions.iter().enumerate() {
        let d = frame.chord(*p);
        if d > MAX_EXTENT {
            let at = points.pointer_of(k);
            let (pointer, what) = if given_origin {
                (
                    "/origin".to_owned(),
                    format!("the origin is {:.1} km from {at}", d / 1e3),
                )
            } else {
                (
                    at.clone(),
                    format!("this point is {:.1} km from the contour's centre", d / 1e3),
                )
            };
            return Err(vec![FieldError::new(
                pointer,
                format!(
                    "{what}; one local plane serves contours within {} km of its origin (lengths \
                     in it are then true to 3 cm a kilometre): {}",
                    MAX_EXTENT / 1e3,
                    if given_origin {
                        "move the origin nearer the contour, or leave it out"
                    } else {
                        "split the boundary into parts"
                    }
                ),
            )]);
        }
        reach = reach.max(d);
    }
    if let ContourWire::Circle(c) = contour {
        reach += c.radius.abs();
    }
    let local: Vec<PointWire> = points
        .positions
        .iter()
        .map(|p| frame.to_local(*p))
        .collect();
    let crossing_pointer = points.antimeridian_crossing();
    if let Some(pointer) = crossing_pointer {
        return Err(vec![antimeridian(pointer)]);
    }
    let reach_pointer = if given_origin {
        "/origin".to_owned()
    } else {
        "/contour".to_owned()
    };
    check_reach(&frame, reach + margin, &reach_pointer, "the contour")?;
    let placed = match contour {
        ContourWire::Circle(c) => ContourWire::Circle(CircleWire {
            center: local[0],
            crs: CrsWire::Local,
            ..c.clone()
        }),
        ContourWire::Polygon(_) | ContourWire::Geojson(_) => {
            if let Some((i, j)) = self_intersection(&local) {
                let n = local.len();
                return Err(vec![FieldError::new(
                    points.pointer.clone(),
                    format!(
                        "the ring crosses itself: the edge from position {i} to {} meets the edge \
                         from position {j} to {}; a boundary must be a simple ring",
                        (i + 1) % n,
                        (j + 1) % n
                    ),
                )]);
            }
            ContourWire::Polygon(PolygonWire {
                vertices: local,
                crs: CrsWire::Local,
            })
        }
        ContourWire::Spline(s) => ContourWire::Spline(SplineWire {
            points: local,
            crs: CrsWire::Local,
            ..s.clone()
        }),
    };
    Ok(Placed {
        contour: Cow::Owned(placed),
        frame: Some(frame),
        ring_pointer: matches!(contour, ContourWire::Geojson(_)).then(|| points.pointer.clone()),
    })
}

/// A contour's geographic positions and where they are in the request.
struct GeoPoints {
    positions: Vec<[f64; 2]>,
    /// Pointer of the position array (or of the circle's centre).
    pointer: String,
    /// Whether `pointer` names one position (a circle's centre).
    single: bool,
}

impl GeoPoints {
    fn pointer_of(&self, k: usize) -> String {
        if self.single {
            self.pointer.clone()
        } else {
            format!("{}/{k}", self.pointer)
        }
    }

    /// The position at which the ring (closed) jumps across ±180°.
    fn antimeridian_crossing(&self) -> Option<String> {
        let n = self.positions.len();
        (0..n)
            .find(|&k| (self.positions[(k + 1) % n][0] - self.positions[k][0]).abs() > 180.0)
            .map(|k| self.pointer_of((k + 1) % n))
    }
}

/// The positions of a geographic contour, checked for range; `None` for a
/// contour in local metres.
fn geographic_points(contour: &ContourWire, errors: &mut Vec<FieldError>) -> Option<GeoPoints> {
    let (positions, pointer, single) = match contour {
        ContourWire::Circle(c) if c.crs == CrsWire::Wgs84 => {
            (vec![c.center], "/contour/center".to_owned(), true)
        }
        ContourWire::Polygon(p) if p.crs == CrsWire::Wgs84 => {
            (p.vertices.clone(), "/contour/vertices".to_owned(), false)
        }
        ContourWire::Spline(s) if s.crs == CrsWire::Wgs84 => {
            (s.points.clone(), "/contour/points".to_owned(), false)
        }
        ContourWire::Geojson(GeoJsonContourWire { geojson }) => match geojson::ring(geojson) {
            Ok(ring) => (
                ring.positions,
                format!("/contour/geojson{}", ring.pointer),
                false,
            ),
            Err(e) => {
                errors.push(FieldError::new(
                    format!("/contour/geojson{}", e.pointer),
                    e.detail,
                ));
                return None;
            }
        },
        _ => return None,
    };
    let before = errors.len();
    let checked: Vec<[f64; 2]> = positions
        .iter()
        .enumerate()
        .filter_map(|(k, p)| {
            let at = if single {
                pointer.clone()
            } else {
                format!("{pointer}/{k}")
            };
            check_position(*p, &at, errors)
        })
        .collect();
    (errors.len() == before).then_some(GeoPoints {
        positions: checked,
        pointer,
        single,
    })
}

/// A `[lon, lat]` within range, or its error.
fn check_position(p: [f64; 2], at: &str, errors: &mut Vec<FieldError>) -> Option<[f64; 2]> {
    let [lon, lat] = p;
    let before = errors.len();
    if !(-180.0..=180.0).contains(&lon) {
        errors.push(FieldError::new(
            format!("{at}/0"),
            format!(
                "longitude {lon} is out of range: expected degrees within ±180 ([lon, lat] order)"
            ),
        ));
    }
    if !(-90.0..=90.0).contains(&lat) {
        errors.push(FieldError::new(
            format!("{at}/1"),
            format!(
                "latitude {lat} is out of range: expected degrees within ±90 ([lon, lat] order)"
            ),
        ));
    } else if lat.abs() > MAX_LATITUDE {
        errors.push(FieldError::new(
            format!("{at}/1"),
            format!(
                "latitude {lat} is within {}° of a pole, where east and north turn too fast for one \
                 local plane: this service plans within ±{MAX_LATITUDE}°",
                90.0 - MAX_LATITUDE
            ),
        ));
    }
    (errors.len() == before).then_some(p)
}

/// The farthest a local contour reaches from (0, 0), metres.
fn local_reach(contour: &ContourWire) -> f64 {
    let far = |points: &[PointWire]| points.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    match contour {
        ContourWire::Circle(c) => c.center[0].hypot(c.center[1]) + c.radius.abs(),
        ContourWire::Polygon(p) => far(&p.vertices),
        ContourWire::Spline(s) => far(&s.points),
        ContourWire::Geojson(_) => 0.0,
    }
}

/// The disc of radius `reach` about the frame's origin must fit one plane,
/// stay a degree from the poles and keep to one side of the antimeridian.
fn check_reach(
    frame: &LocalFrame,
    reach: f64,
    pointer: &str,
    what: &str,
) -> Result<(), Vec<FieldError>> {
    if !reach.is_finite() || reach > MAX_EXTENT {
        return Err(vec![FieldError::new(
            pointer,
            format!(
                "{what} and its vicinity reach {:.1} km from the origin; one local plane serves up \
                 to {} km",
                reach / 1e3,
                MAX_EXTENT / 1e3
            ),
        )]);
    }
    // A little beyond the reach, so that no waypoint lands across a limit.
    let r = reach * 1.01 + 1.0;
    let [lon0, _] = frame.origin();
    for local in [[r, 0.0], [-r, 0.0], [0.0, r], [0.0, -r]] {
        let [lon, lat] = frame.to_geographic(local);
        if lat.abs() > MAX_LATITUDE + 0.5 {
            return Err(vec![FieldError::new(
                pointer,
                format!("{what} and its vicinity come within half a degree of a pole"),
            )]);
        }
        let mut dlon = lon - lon0;
        if dlon > 180.0 {
            dlon -= 360.0;
        } else if dlon < -180.0 {
            dlon += 360.0;
        }
        if (lon0 + dlon).abs() > 180.0 {
            return Err(vec![antimeridian(pointer.to_owned())]);
        }
    }
    Ok(())
}

fn antimeridian(pointer: String) -> FieldError {
    FieldError::new(
        pointer,
        "the contour or its vicinity crosses the antimeridian (longitude ±180°), where longitudes \
         jump and its GeoJSON would have to be cut in two; this service plans boundaries that keep \
         to one side of it",
    )
}

/// The centre of a set of positions: the mean of their directions, with
/// longitude and latitude taken as on a sphere (no trouble at ±180°). Any
/// point near the contour serves as an origin; this one is reproducible.
fn centre(positions: &[[f64; 2]]) -> [f64; 2] {
    let mut sum = [0.0; 3];
    for &[lon, lat] in positions {
        let (lon, lat) = (lon.to_radians(), lat.to_radians());
        sum[0] += lat.cos() * lon.cos();
        sum[1] += lat.cos() * lon.sin();
        sum[2] += lat.sin();
    }
    let lon = sum[1].atan2(sum[0]).to_degrees();
    let lat = sum[2].atan2(sum[0].hypot(sum[1])).to_degrees();
    [lon, lat]
}

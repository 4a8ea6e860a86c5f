//! GeoJSON contours (RFC 7946): the ring a Polygon, a closed LineString or
//! a Feature holding one of them describes.

use serde_json::Value;

use crate::error::FieldError;

/// A ring read from GeoJSON: its positions `[lon, lat]` without the closing
/// repeat, and the pointer (relative to the GeoJSON object) of its
/// coordinate array, under which position k is at `/k`.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoRing {
    /// The positions, the last one different from the first.
    pub positions: Vec<[f64; 2]>,
    /// Pointer of the coordinate array, e.g. `/geometry/coordinates/0`.
    pub pointer: String,
}

/// Reads the ring of a GeoJSON Polygon, closed LineString or Feature.
/// Ranges of longitude and latitude are checked by the caller, with the
/// other geographic inputs.
///
/// # Errors
/// One field error, its pointer relative to the GeoJSON object.
pub fn ring(geojson: &Value) -> Result<GeoRing, FieldError> {
    let kind = member_type(geojson, "")?;
    match kind {
        "Feature" => {
            let geometry = geojson.get("geometry").ok_or_else(|| {
                FieldError::new(
                    "",
                    "missing field `geometry`: a Feature needs a Polygon or LineString geometry",
                )
            })?;
            if geometry.is_null() {
                return Err(FieldError::new(
                    "/geometry",
                    "this Feature has no geometry (null): give a Polygon or a closed LineString",
                ));
            }
            geometry_ring(geometry, "/geometry")
        }
        _ => geometry_ring(geojson, ""),
    }
}

fn member_type<'a>(object: &'a Value, at: &str) -> Result<&'a str, FieldError> {
    let Some(map) = object.as_object() else {
        return Err(FieldError::new(at, "expected a GeoJSON object"));
    };
    map.get("type").and_then(Value::as_str).ok_or_else(|| {
        FieldError::new(
            at.to_owned(),
            "missing field `type`: a GeoJSON object names its type (Polygon, LineString or Feature)",
        )
    })
}

fn geometry_ring(geometry: &Value, at: &str) -> Result<GeoRing, FieldError> {
    let kind = member_type(geometry, at)?;
    let coordinates = geometry
        .get("coordinates")
        .ok_or_else(|| FieldError::new(at.to_owned(), "missing field `coordinates`"))?;
    let at_coordinates = format!("{at}/coordinates");
    match kind {
        "Polygon" => {
            let rings = coordinates.as_array().ok_or_else(|| {
                FieldError::new(at_coordinates.clone(), "expected an array of linear rings")
            })?;
            match rings.len() {
                0 => Err(FieldError::new(
                    at_coordinates,
                    "a Polygon needs its exterior ring",
                )),
                1 => closed_ring(&rings[0], format!("{at_coordinates}/0")),
                n => Err(FieldError::new(
                    format!("{at_coordinates}/1"),
                    format!(
                        "this Polygon has {} holes; a patrol follows one boundary: give the exterior ring alone",
                        n - 1
                    ),
                )),
            }
        }
        "LineString" => closed_ring(coordinates, at_coordinates),
        other => Err(FieldError::new(
            format!("{at}/type"),
            format!(
                "a contour is a Polygon, a closed LineString or a Feature holding one; got a {other}"
            ),
        )),
    }
}

/// A linear ring: at least four positions, the last equal to the first
/// (RFC 7946 §3.1.6).
fn closed_ring(ring: &Value, pointer: String) -> Result<GeoRing, FieldError> {
    let items = ring
        .as_array()
        .ok_or_else(|| FieldError::new(pointer.clone(), "expected an array of positions"))?;
    let mut positions = Vec::with_capacity(items.len());
    for (k, item) in items.iter().enumerate() {
        positions.push(position(item, &format!("{pointer}/{k}"))?);
    }
    if positions.len() < 4 {
        return Err(FieldError::new(
            pointer,
            format!(
                "a closed ring needs at least 4 positions, the last repeating the first; got {}",
                positions.len()
            ),
        ));
    }
    if positions.first() != positions.last() {
        return Err(FieldError::new(
            format!("{pointer}/{}", positions.len() - 1),
            "the ring does not close: its last position must repeat its first (RFC 7946 §3.1.6)",
        ));
    }
    positions.pop();
    Ok(GeoRing { positions, pointer })
}

/// `[lon, lat]` or `[lon, lat, altitude]`; the altitude is ignored.
fn position(item: &Value, pointer: &str) -> Result<[f64; 2], FieldError> {
    let numbers = item.as_array().ok_or_else(|| {
        FieldError::new(
            pointer.to_owned(),
            "expected a position [lon, lat] or [lon, lat, altitude]",
        )
    })?;
    if !(2..=3).contains(&numbers.len()) {
        return Err(FieldError::new(
            pointer.to_owned(),
            format!(
                "a position has 2 or 3 numbers ([lon, lat] or [lon, lat, altitude]); got {}",
                numbers.len()
            ),
        ));
    }
    let number = |i: usize| {
        numbers[i]
            .as_f64()
            .ok_or_else(|| FieldError::new(format!("{pointer}/{i}"), "expected a number"))
    };
    Ok([number(0)?, number(1)?])
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    const SQUARE: [[f64; 2]; 5] = [
        [0.0, 0.0],
        [0.01, 0.0],
        [0.01, 0.01],
        [0.0, 0.01],
        [0.0, 0.0],
    ];

    #[test]
    fn polygons_linestrings_and_features_give_their_ring() {
        let polygon = json!({"type": "Polygon", "coordinates": [SQUARE]});
        let r = ring(&polygon).unwrap();
        assert_eq!(r.positions, SQUARE[..4].to_vec());
        assert_eq!(r.pointer, "/coordinates/0");
        let line = json!({"type": "LineString", "coordinates": SQUARE});
        assert_eq!(ring(&line).unwrap().pointer, "/coordinates");
        let feature =
            json!({"type": "Feature", "properties": {"name": "fence"}, "geometry": polygon});
        assert_eq!(ring(&feature).unwrap().pointer, "/geometry/coordinates/0");
        let with_altitude = json!({"type": "LineString", "coordinates": [[0, 0, 5], [1, 0, 5], [1, 1, 5], [0, 0, 5]]});
        assert_eq!(ring(&with_altitude).unwrap().positions.len(), 3);
    }

    #[test]
    fn bad_rings_are_refused_where_they_are_wrong() {
        let open = json!({"type": "LineString", "coordinates": [[0, 0], [1, 0], [1, 1], [0, 1]]});
        let e = ring(&open).unwrap_err();
        assert_eq!(e.pointer, "/coordinates/3");
        assert!(e.detail.contains("does not close"), "{}", e.detail);
        let holes = json!({"type": "Polygon", "coordinates": [SQUARE, SQUARE]});
        assert_eq!(ring(&holes).unwrap_err().pointer, "/coordinates/1");
        let point = json!({"type": "Point", "coordinates": [0, 0]});
        assert_eq!(ring(&point).unwrap_err().pointer, "/type");
        let four =
            json!({"type": "LineString", "coordinates": [[0, 0], [1, 0], [1, 1], [0, 0, 1, 2]]});
        assert_eq!(ring(&four).unwrap_err().pointer, "/coordinates/3");
        let text = json!({"type": "LineString", "coordinates": [[0, 0], [1, "x"], [1, 1], [0, 0]]});
        assert_eq!(ring(&text).unwrap_err().pointer, "/coordinates/1/1");
        let empty = json!({"type": "Feature", "geometry": null});
        assert_eq!(ring(&empty).unwrap_err().pointer, "/geometry");
    }
}

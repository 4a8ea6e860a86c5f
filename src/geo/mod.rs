//! Geography: contours on the Earth, planned in a local tangent plane.
//!
//! A contour may be given in WGS 84 (`"crs": "wgs84"`, points `[lon, lat]`
//! in degrees) or as GeoJSON; [`place`] projects it into the east-north-up
//! plane of the request's `origin` ([`LocalFrame`]), where the core plans
//! in metres as for any contour, and the answers carry each waypoint's
//! longitude and latitude back.

pub mod frame;
pub mod geojson;
pub mod place;
pub mod ring;

pub use frame::{LocalFrame, ToGeographic};
pub use place::{Placed, place};

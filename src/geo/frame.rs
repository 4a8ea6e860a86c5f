//! The local east-north-up tangent plane of the WGS 84 ellipsoid about an
//! origin: where geographic contours are planned.
//!
//! A point of the ellipsoid (height 0) at longitude λ and latitude φ goes to
//! Earth-centred, Earth-fixed coordinates, then into the frame of the
//! origin's tangent plane, east and north; its height above that plane is
//! dropped (an orthographic projection onto the plane). The way back is
//! exact: the point of the ellipsoid under plane point (e, n) is where the
//! plane's normal through it meets the ellipsoid, a quadratic in the height,
//! then back to longitude and latitude. Both directions are closed forms
//! (the latitude of a point on the ellipsoid is one arctangent), so a round trip returns
//! the same point to well under a micrometre anywhere within
//! [`MAX_EXTENT`] of the origin.
//!
//! Lengths in the plane are those on the ground times the cosine of the
//! angle between the two surfaces' normals, along the direction that tilts
//! most: the plane shortens, never lengthens, by at most
//! [`LocalFrame::scale_error`], about ρ²/(2R²) at ρ metres from the origin
//! (1.2 × 10⁻⁶ at 10 km, 3.1 × 10⁻⁵ at 50 km).

/// WGS 84 semi-major axis a, metres.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS 84 flattening f.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared, e² = f(2 − f).
const E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// Semi-minor axis b = a(1 − f), metres.
const WGS84_B: f64 = WGS84_A * (1.0 - WGS84_F);

/// How far from the origin a geographic contour may reach, metres. Beyond
/// it one tangent plane would shorten lengths by more than 3 × 10⁻⁵ (3 cm a
/// kilometre), and the ground would drop more than 196 m below the plane.
pub const MAX_EXTENT: f64 = 50_000.0;

/// Largest absolute latitude of an origin or a contour point, degrees: the
/// frame's east and north turn quickly near a pole, and longitudes there
/// say little.
pub const MAX_LATITUDE: f64 = 89.0;

/// A local east-north-up frame on the WGS 84 ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// The origin, `[lon, lat]` in degrees.
    origin: [f64; 2],
    /// The origin in Earth-centred, Earth-fixed coordinates, metres.
    centre: [f64; 3],
    /// Unit vectors east, north and up at the origin, in ECEF.
    east: [f64; 3],
    north: [f64; 3],
    up: [f64; 3],
}

impl LocalFrame {
    /// The frame about `origin`, `[lon, lat]` in degrees; the caller has
    /// checked that both are finite and the latitude within
    /// ±[`MAX_LATITUDE`].
    pub fn new(origin: [f64; 2]) -> Self {
        let (lon, lat) = (origin[0].to_radians(), origin[1].to_radians());
        let (sl, cl) = lon.sin_cos();
        let (sp, cp) = lat.sin_cos();
        Self {
            origin,
            centre: ecef(lon, lat),
            east: [-sl, cl, 0.0],
            north: [-sp * cl, -sp * sl, cp],
            up: [cp * cl, cp * sl, sp],
        }
    }

    /// The origin, `[lon, lat]` in degrees.
    pub const fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// Metres east and north of the origin of the point at `[lon, lat]`
    /// (degrees) on the ellipsoid.
    pub fn to_local(&self, lon_lat: [f64; 2]) -> [f64; 2] {
        let p = ecef(lon_lat[0].to_radians(), lon_lat[1].to_radians());
        let d = sub(p, self.centre);
        [dot(d, self.east), dot(d, self.north)]
    }

    /// `[lon, lat]` in degrees of the point of the ellipsoid under `local`
    /// (metres east and north of the origin), longitude in [−180, 180].
    pub fn to_geographic(&self, local: [f64; 2]) -> [f64; 2] {
        // P(h) = c + e·E + n·N + h·U on the ellipsoid x²/a² + y²/a² + z²/b² = 1.
        let base = [
            self.centre[0] + local[0] * self.east[0] + local[1] * self.north[0],
            self.centre[1] + local[0] * self.east[1] + local[1] * self.north[1],
            self.centre[2] + local[0] * self.east[2] + local[1] * self.north[2],
        ];
        let w = [
            1.0 / (WGS84_A * WGS84_A),
            1.0 / (WGS84_A * WGS84_A),
            1.0 / (WGS84_B * WGS84_B),
        ];
        let qa: f64 = (0..3).map(|i| w[i] * self.up[i] * self.up[i]).sum();
        let qb: f64 = (0..3).map(|i| 2.0 * w[i] * base[i] * self.up[i]).sum();
        let qc: f64 = (0..3).map(|i| w[i] * base[i] * base[i]).sum::<f64>() - 1.0;
        // The root nearest the plane; written to keep precision when the
        // height is small against the Earth's radius.
        let disc = (qb * qb - 4.0 * qa * qc).max(0.0).sqrt();
        let h = if qb >= 0.0 {
            (-2.0 * qc) / (qb + disc)
        } else {
            (-qb + disc) / (2.0 * qa)
        };
        let p = [
            base[0] + h * self.up[0],
            base[1] + h * self.up[1],
            base[2] + h * self.up[2],
        ];
        geodetic(p)
    }

    /// The straight-line distance, metres, from the origin to the point at
    /// `[lon, lat]` on the ellipsoid: within [`MAX_EXTENT`] only for points
    /// on the origin's side of the Earth, near it.
    pub fn chord(&self, lon_lat: [f64; 2]) -> f64 {
        let d = sub(
            ecef(lon_lat[0].to_radians(), lon_lat[1].to_radians()),
            self.centre,
        );
        dot(d, d).sqrt()
    }

    /// How much the plane shortens lengths at `local`, at most: 1 − cos of
    /// the angle between the ellipsoid's normal there and at the origin.
    pub fn scale_error(&self, local: [f64; 2]) -> f64 {
        let [lon, lat] = self.to_geographic(local);
        let (lon, lat) = (lon.to_radians(), lat.to_radians());
        let (sl, cl) = lon.sin_cos();
        let (sp, cp) = lat.sin_cos();
        let normal = [cp * cl, cp * sl, sp];
        (1.0 - dot(normal, self.up)).max(0.0)
    }
}

/// ECEF coordinates of the point at longitude `lon`, latitude `lat`
/// (radians), height 0.
fn ecef(lon: f64, lat: f64) -> [f64; 3] {
    let (sl, cl) = lon.sin_cos();
    let (sp, cp) = lat.sin_cos();
    let n = WGS84_A / (1.0 - E2 * sp * sp).sqrt();
    [n * cp * cl, n * cp * sl, n * (1.0 - E2) * sp]
}

/// `[lon, lat]` in degrees of an ECEF point on the ellipsoid. There the
/// normal's slope gives the latitude in closed form: a point at latitude φ
/// is `(N cos φ cos λ, N cos φ sin λ, N (1 − e²) sin φ)`, so
/// tan φ = z / ((1 − e²) ρ) with ρ the distance from the axis.
fn geodetic(p: [f64; 3]) -> [f64; 2] {
    let lon = p[1].atan2(p[0]);
    // ρ never comes near overflow or underflow here (it is at most the
    // semi-major axis), so the plain square root serves for `hypot`, at a
    // fraction of its cost.
    let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let lat = p[2].atan2((1.0 - E2) * rho);
    [lon.to_degrees(), lat.to_degrees()]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_origin_is_the_frame_centre() {
        let frame = LocalFrame::new([2.35, 48.85]);
        let local = frame.to_local([2.35, 48.85]);
        assert!(local[0].abs() < 1e-9 && local[1].abs() < 1e-9, "{local:?}");
        let back = frame.to_geographic([0.0, 0.0]);
        assert!((back[0] - 2.35).abs() < 1e-12 && (back[1] - 48.85).abs() < 1e-12);
    }

    #[test]
    fn round_trips_are_exact_to_a_micrometre_at_the_extent() {
        for origin in [
            [0.0, 0.0],
            [-122.4, 37.8],
            [151.2, -33.9],
            [179.9, 65.0],
            [10.0, 88.9],
        ] {
            let frame = LocalFrame::new(origin);
            for k in 0..16 {
                let angle = f64::from(k) * std::f64::consts::TAU / 16.0;
                let local = [MAX_EXTENT * angle.cos(), MAX_EXTENT * angle.sin()];
                let back = frame.to_local(frame.to_geographic(local));
                let err = (back[0] - local[0]).hypot(back[1] - local[1]);
                assert!(err < 1e-6, "{origin:?} {angle}: {err} m");
            }
        }
    }

    #[test]
    fn east_and_north_point_east_and_north() {
        let frame = LocalFrame::new([10.0, 45.0]);
        let east = frame.to_local([10.001, 45.0]);
        let north = frame.to_local([10.0, 45.001]);
        assert!(
            east[0] > 78.0 && east[0] < 80.0 && east[1].abs() < 0.01,
            "{east:?}"
        );
        assert!(
            north[1] > 111.0 && north[1] < 111.3 && north[0].abs() < 1e-9,
            "{north:?}"
        );
    }

    #[test]
    fn the_scale_error_grows_as_the_square_of_the_distance() {
        let frame = LocalFrame::new([10.0, 45.0]);
        let at_10km = frame.scale_error([10_000.0, 0.0]);
        assert!((1.1e-6..1.4e-6).contains(&at_10km), "{at_10km}");
        let at_50km = frame.scale_error([0.0, MAX_EXTENT]);
        assert!((2.8e-5..3.3e-5).contains(&at_50km), "{at_50km}");
        assert_eq!(frame.scale_error([0.0, 0.0]), 0.0);
    }
}

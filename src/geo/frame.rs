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
//! The way back measures both angles from the origin's: the longitude
//! from its meridian, the latitude from its parallel, each the arctangent
//! of a small number t (|t| < 0.008 for the latitude within 50 km; the
//! longitude's grows as 1/cos φ). For |t| ≤ [`SERIES_LIMIT`] the
//! arctangent's series to t⁹ is exact to the last bit (the next term is
//! below 2 × 10⁻¹⁸ of t), and costs a fraction of a library arctangent; a
//! larger t, near a pole, takes the library's.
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

/// Largest |t| whose arctangent the way back takes from its series.
const SERIES_LIMIT: f64 = 0.02;

/// Points [`LocalFrame::to_geographic_all`] takes side by side.
const LANES: usize = 4;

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
    /// sin and cos of the origin's longitude and latitude.
    lon_sin_cos: (f64, f64),
    lat_sin_cos: (f64, f64),
    /// The ellipsoid's quadratic form applied to `up` (`W·U`, with W the
    /// diagonal 1/a², 1/a², 1/b²), and U·W·U: the height's quadratic
    /// coefficients that do not depend on the point.
    weighted_up: [f64; 3],
    up_weight: f64,
}

impl LocalFrame {
    /// The frame about `origin`, `[lon, lat]` in degrees; the caller has
    /// checked that both are finite and the latitude within
    /// ±[`MAX_LATITUDE`].
    pub fn new(origin: [f64; 2]) -> Self {
        let (lon, lat) = (origin[0].to_radians(), origin[1].to_radians());
        let (sl, cl) = lon.sin_cos();
        let (sp, cp) = lat.sin_cos();
        let up = [cp * cl, cp * sl, sp];
        let weighted_up = [0, 1, 2].map(|i| ELLIPSOID_WEIGHTS[i] * up[i]);
        Self {
            origin,
            centre: ecef(lon, lat),
            east: [-sl, cl, 0.0],
            north: [-sp * cl, -sp * sl, cp],
            up,
            lon_sin_cos: (sl, cl),
            lat_sin_cos: (sp, cp),
            weighted_up,
            up_weight: dot(weighted_up, up),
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
        self.inverse([local])[0]
    }

    /// [`LocalFrame::to_geographic`] of each of `local`, in one pass,
    /// [`LANES`] points at a time: the inverse is a chain of divisions and
    /// square roots, and the points' chains side by side, free of branches
    /// between them, overlap in the processor's pipelines. The same
    /// operations on each point as [`LocalFrame::to_geographic`], so the
    /// same bits.
    pub fn to_geographic_all(&self, local: impl Iterator<Item = [f64; 2]>) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(local.size_hint().0);
        let (mut lanes, mut filled) = ([[0.0; 2]; LANES], 0);
        for point in local {
            lanes[filled] = point;
            filled += 1;
            if filled == LANES {
                out.extend_from_slice(&self.inverse(lanes));
                filled = 0;
            }
        }
        out.extend(lanes[..filled].iter().map(|&p| self.to_geographic(p)));
        out
    }

    /// The way back for `N` points side by side, lane by lane the same
    /// operations. P(h) = c + e·E + n·N + h·U on the ellipsoid
    /// x²/a² + y²/a² + z²/b² = 1 is a quadratic in the height h, whose root
    /// nearest the plane is taken in the form that keeps its precision when
    /// h is small against the Earth's radius; then [`LocalFrame::geodetic`].
    fn inverse<const N: usize>(&self, local: [[f64; 2]; N]) -> [[f64; 2]; N] {
        let base: [[f64; N]; 3] = std::array::from_fn(|k| {
            lanes(|i| self.centre[k] + local[i][0] * self.east[k] + local[i][1] * self.north[k])
        });
        let qa = self.up_weight;
        let qb: [f64; N] = lanes(|i| {
            2.0 * (self.weighted_up[0] * base[0][i]
                + self.weighted_up[1] * base[1][i]
                + self.weighted_up[2] * base[2][i])
        });
        let qc: [f64; N] = lanes(|i| {
            ELLIPSOID_WEIGHTS[0] * base[0][i] * base[0][i]
                + ELLIPSOID_WEIGHTS[1] * base[1][i] * base[1][i]
                + ELLIPSOID_WEIGHTS[2] * base[2][i] * base[2][i]
                - 1.0
        });
        let h: [f64; N] = lanes(|i| {
            let disc = (qb[i] * qb[i] - 4.0 * qa * qc[i]).max(0.0).sqrt();
            // One division for either form of the root, chosen by a select.
            let (num, den) = if qb[i] >= 0.0 {
                (-2.0 * qc[i], qb[i] + disc)
            } else {
                (-qb[i] + disc, 2.0 * qa)
            };
            num / den
        });
        let p: [[f64; N]; 3] = std::array::from_fn(|k| lanes(|i| base[k][i] + h[i] * self.up[k]));
        self.geodetic(p)
    }

    /// `[lon, lat]` in degrees of ECEF points on the ellipsoid (`p[axis][lane]`),
    /// each angle measured from the origin's. A point at latitude φ is
    /// `(N cos φ cos λ, N cos φ sin λ, N (1 − e²) sin φ)`, so with ρ its
    /// distance from the axis, tan φ = z / w where w = (1 − e²) ρ, and
    /// tan(φ − φ₀) = (z cos φ₀ − w sin φ₀) / (w cos φ₀ + z sin φ₀); in the
    /// origin's meridian frame, u toward it and v east of it,
    /// tan(λ − λ₀) = v / u, with u > 0 within [`MAX_EXTENT`].
    fn geodetic<const N: usize>(&self, p: [[f64; N]; 3]) -> [[f64; 2]; N] {
        let (sl, cl) = self.lon_sin_cos;
        let (sp, cp) = self.lat_sin_cos;
        let u: [f64; N] = lanes(|i| p[0][i] * cl + p[1][i] * sl);
        let v: [f64; N] = lanes(|i| p[1][i] * cl - p[0][i] * sl);
        // ρ never comes near overflow or underflow here (it is at most the
        // semi-major axis), so the plain square root serves for `hypot`.
        let w: [f64; N] = lanes(|i| (1.0 - E2) * (u[i] * u[i] + v[i] * v[i]).sqrt());
        let t_lon: [f64; N] = lanes(|i| v[i] / u[i]);
        let t_lat: [f64; N] = lanes(|i| (p[2][i] * cp - w[i] * sp) / (w[i] * cp + p[2][i] * sp));
        let mut d_lon: [f64; N] = lanes(|i| atan_series(t_lon[i]));
        let mut d_lat: [f64; N] = lanes(|i| atan_series(t_lat[i]));
        // Near a pole the series' range is left: the library's arctangent.
        for i in 0..N {
            if t_lon[i].abs() > SERIES_LIMIT {
                d_lon[i] = t_lon[i].atan();
            }
            if t_lat[i].abs() > SERIES_LIMIT {
                d_lat[i] = t_lat[i].atan();
            }
        }
        std::array::from_fn(|i| {
            let lon = self.origin[0] + d_lon[i].to_degrees();
            // Back into [−180, 180] past the antimeridian.
            let lon = if lon > 180.0 {
                lon - 360.0
            } else if lon < -180.0 {
                lon + 360.0
            } else {
                lon
            };
            [lon, self.origin[1] + d_lat[i].to_degrees()]
        })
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

/// The diagonal of the ellipsoid's quadratic form: x²/a² + y²/a² + z²/b².
const ELLIPSOID_WEIGHTS: [f64; 3] = [
    1.0 / (WGS84_A * WGS84_A),
    1.0 / (WGS84_A * WGS84_A),
    1.0 / (WGS84_B * WGS84_B),
];

/// arctan t, radians, for |t| ≤ [`SERIES_LIMIT`]: the series
/// t − t³/3 + t⁵/5 − t⁷/7 + t⁹/9, where the first term left out, t¹¹/11, is
/// below 2 × 10⁻¹⁸ |t| (a hundredth of an ulp). The way back takes the
/// library's arctangent beyond.
fn atan_series(t: f64) -> f64 {
    let s = t * t;
    let tail = s * (-1.0 / 3.0 + s * (1.0 / 5.0 + s * (-1.0 / 7.0 + s * (1.0 / 9.0))));
    t + t * tail
}

/// `N` lanes, the `i`-th `f(i)`.
fn lanes<const N: usize>(f: impl Fn(usize) -> f64) -> [f64; N] {
    std::array::from_fn(f)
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
    fn the_arctangent_series_agrees_with_the_library_to_an_ulp() {
        let mut t = -SERIES_LIMIT;
        while t <= SERIES_LIMIT {
            let (series, library) = (atan_series(t), t.atan());
            assert!(
                (series - library).abs() <= 2.0 * f64::EPSILON * library.abs(),
                "{t}: {series} against {library}"
            );
            t += 1.3e-5;
        }
        assert_eq!(atan_series(0.0), 0.0);
    }

    #[test]
    fn points_side_by_side_go_back_as_each_alone_to_the_bit() {
        // At 88.9° the longitude's arctangent leaves the series' range some
        // way out from the origin, so lanes of one pass take both forms.
        for origin in [[21.2265, 45.747], [-179.99, -10.0], [10.0, 88.9]] {
            let frame = LocalFrame::new(origin);
            for count in [0, 1, 3, 4, 5, 37] {
                let local: Vec<[f64; 2]> = (0..count)
                    .map(|k| {
                        let angle = f64::from(k) * 2.4;
                        let radius = MAX_EXTENT * f64::from(k % 7) / 6.0;
                        [radius * angle.cos(), radius * angle.sin()]
                    })
                    .collect();
                let all = frame.to_geographic_all(local.iter().copied());
                assert_eq!(all.len(), local.len());
                for (p, q) in local.iter().zip(&all) {
                    let alone = frame.to_geographic(*p);
                    assert_eq!(
                        alone.map(f64::to_bits),
                        q.map(f64::to_bits),
                        "{origin:?} {p:?}"
                    );
                }
            }
        }
        let frame = LocalFrame::new([10.0, 88.9]);
        let [lon, _] = frame.to_geographic([MAX_EXTENT, 0.0]);
        assert!((lon - 10.0).abs() > SERIES_LIMIT.to_degrees(), "{lon}");
    }

    #[test]
    fn longitudes_stay_within_the_antimeridian() {
        for origin in [
            [179.99, 10.0],
            [-179.99, -10.0],
            [180.0, 0.0],
            [-180.0, 0.0],
        ] {
            let frame = LocalFrame::new(origin);
            for east in [-5_000.0, 5_000.0] {
                let [lon, _] = frame.to_geographic([east, 0.0]);
                assert!((-180.0..=180.0).contains(&lon), "{origin:?} {east}: {lon}");
                let back = frame.to_local([lon, frame.to_geographic([east, 0.0])[1]]);
                assert!((back[0] - east).abs() < 1e-6, "{origin:?}: {back:?}");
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

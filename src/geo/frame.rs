//! The local east-north-up tangent plane of the WGS 84 ellipsoid about an
//! origin: where geographic contours are planned.
//!
//! A point of the ellipsoid (height 0) at longitude λ and latitude φ goes to
//! Earth-centred, Earth-fixed coordinates, then into the frame of the
//! origin's tangent plane, east and north; its height above that plane is
//! dropped (an orthographic projection onto the plane). The way back is
//! exact: the point of the ellipsoid under plane point (e, n) is where the
//! plane's normal through it meets the ellipsoid, a quadratic in the height,
//! then back to longitude and latitude (the latitude of a point on the
//! ellipsoid is one arctangent), so a round trip returns the same point to
//! well under a micrometre anywhere within [`MAX_EXTENT`] of the origin.
//!
//! The way back measures both angles from the origin's: the longitude
//! from its meridian, the latitude from its parallel, each the arctangent
//! of a small number t (|t| < 0.008 for the latitude within 50 km; the
//! longitude's grows as 1/cos φ). For |t| ≤ [`SERIES_LIMIT`] the
//! arctangent's series to t⁹ is exact to the last bit (the next term is
//! below 2 × 10⁻¹⁸ of t), and costs a fraction of a library arctangent; a
//! larger t, near a pole, takes the library's. The height's root likewise
//! comes from its series within [`HEIGHT_SERIES_LIMIT`] (about 64 km), and
//! from the quadratic's closed form beyond.
//!
//! Lengths in the plane are those on the ground times the cosine of the
//! angle between the two surfaces' normals, along the direction that tilts
//! most: the plane shortens, never lengthens, by at most
//! [`LocalFrame::scale_error`], about ρ²/(2R²) at ρ metres from the origin
//! (1.2 × 10⁻⁶ at 10 km, 3.1 × 10⁻⁵ at 50 km).

use std::iter::FusedIterator;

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

/// Largest |x| = |qa·qc/qb²| for which the way back takes the height from
/// its series (x is about d²/(4R²) at d metres from the origin,
/// 1.5 × 10⁻⁵ at [`MAX_EXTENT`]): the terms left out, from 14x⁴ on, are
/// then below 6 × 10⁻¹⁸ of the series' sum.
const HEIGHT_SERIES_LIMIT: f64 = 2.5e-5;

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
    /// sin and cos of the origin's latitude.
    lat_sin_cos: (f64, f64),
    /// The origin's distance from the Earth's axis, N₀ cos φ₀, and from
    /// the equator's plane, N₀ (1 − e²) sin φ₀, metres, with
    /// N₀ = a / √(1 − e² sin² φ₀) the prime vertical radius there.
    meridian: [f64; 2],
    /// The height's quadratic qa·h² + qb·h + qc = 0 under plane point
    /// (e, n): qa, qb = `qb[0]` + n·`qb[1]`, qc = e²·`qc[0]` + n²·`qc[1]`.
    qa: f64,
    qb: [f64; 2],
    qc: [f64; 2],
}

impl LocalFrame {
    /// The frame about `origin`, `[lon, lat]` in degrees; the caller has
    /// checked that both are finite and the latitude within
    /// ±[`MAX_LATITUDE`].
    pub fn new(origin: [f64; 2]) -> Self {
        let (lon, lat) = (origin[0].to_radians(), origin[1].to_radians());
        let (sl, cl) = lon.sin_cos();
        let (sp, cp) = lat.sin_cos();
        let prime_vertical = WGS84_A / (1.0 - E2 * sp * sp).sqrt();
        let (a2, b2) = (WGS84_A * WGS84_A, WGS84_B * WGS84_B);
        Self {
            origin,
            centre: ecef(lon, lat),
            east: [-sl, cl, 0.0],
            north: [-sp * cl, -sp * sl, cp],
            up: [cp * cl, cp * sl, sp],
            lat_sin_cos: (sp, cp),
            meridian: [prime_vertical * cp, prime_vertical * (1.0 - E2) * sp],
            qa: cp * cp / a2 + sp * sp / b2,
            qb: [
                2.0 * prime_vertical / a2,
                2.0 * sp * cp * (1.0 / b2 - 1.0 / a2),
            ],
            qc: [1.0 / a2, sp * sp / a2 + cp * cp / b2],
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

    /// [`LocalFrame::to_geographic`] of each of `local`, lazily, in
    /// passes of [`LANES`] points (the last one to three alone): the
    /// inverse is a chain of divisions and a square root, and the points'
    /// chains side by side, with no branch before the arctangents' range
    /// checks, overlap in the processor's pipelines. The same operations on each point as
    /// [`LocalFrame::to_geographic`], so the same bits; nothing is
    /// allocated.
    pub fn to_geographic_all<I>(&self, local: I) -> ToGeographic<'_, I::IntoIter>
    where
        I: IntoIterator<Item = [f64; 2]>,
    {
        ToGeographic {
            frame: self,
            local: local.into_iter(),
            pass: [[0.0; 2]; LANES],
            taken: 0,
            filled: 0,
            ended: false,
        }
    }

    /// The way back for `N` points side by side, lane by lane the same
    /// operations, all in the origin's meridian plane; the lanes whose
    /// height leaves its series ([`LocalFrame::solve`]) are solved again one
    /// by one.
    ///
    /// Plane point (e, n) at height h above the plane is
    /// P = C + e·E + n·N + h·U, with C the origin and E, N, U its east,
    /// north and up. With the ellipsoid's form W = diag(1/a², 1/a², 1/b²),
    /// W·C = (N₀/a²)·U (the normal at C), so C·W·C = 1 and
    /// C·W·E = C·W·N = 0; U·W·E = E·W·N = 0 and
    /// U·W·N = sin φ₀ cos φ₀ (1/b² − 1/a²). P is on the ellipsoid where
    /// qa·h² + qb·h + qc = 0, with qa = U·W·U,
    /// qb = 2(N₀/a² + n sin φ₀ cos φ₀ (1/b² − 1/a²)) and
    /// qc = e²/a² + n² (sin² φ₀/a² + cos² φ₀/b²): coefficients free of
    /// large coordinates and of differences of nearly equal numbers. The
    /// root nearest the plane is h = −(qc/qb)·C(x) with x = qa·qc/qb²
    /// (about d²/(4R²) at d metres from the origin), and
    /// C(x) = (1 − √(1 − 4x))/(2x) = 1 + x + 2x² + 5x³ + … (Catalan's
    /// numbers): one division, no square root; beyond
    /// [`HEIGHT_SERIES_LIMIT`] the closed form.
    ///
    /// Measured toward the origin's meridian P is at
    /// u = N₀ cos φ₀ − n sin φ₀ + h cos φ₀, east of it at v = e, and above
    /// the equator at z = N₀ (1 − e²) sin φ₀ + n cos φ₀ + h sin φ₀. A point
    /// at latitude φ is `(N cos φ cos λ, N cos φ sin λ, N (1 − e²) sin φ)`,
    /// so with ρ = √(u² + v²) its distance from the axis, tan φ = z / w
    /// where w = (1 − e²) ρ (here e² is the eccentricity's square), and
    /// tan(φ − φ₀) = (z cos φ₀ − w sin φ₀) / (w cos φ₀ + z sin φ₀);
    /// tan(λ − λ₀) = v / u, with u > 0 within [`MAX_EXTENT`]. Both tangents
    /// come from one reciprocal.
    fn inverse<const N: usize>(&self, local: [[f64; 2]; N]) -> [[f64; 2]; N] {
        let (mut out, held) = self.solve::<N, false>(local);
        for i in 0..N {
            if !held[i] {
                out[i] = self.solve::<1, true>([local[i]]).0[0];
            }
        }
        out
    }

    /// The steps of [`LocalFrame::inverse`]. Without `EXACT` every lane
    /// takes the height's series whatever its range, with no branch, and
    /// says whether it held (the lanes where it did not are solved again);
    /// with `EXACT` a lane takes the closed form of the root beyond
    /// [`HEIGHT_SERIES_LIMIT`]. Either way a lane takes the library's
    /// arctangent beyond [`SERIES_LIMIT`]. Where the height's series holds,
    /// the same operations either way.
    #[inline(always)]
    fn solve<const N: usize, const EXACT: bool>(
        &self,
        local: [[f64; 2]; N],
    ) -> ([[f64; 2]; N], [bool; N]) {
        let (sp, cp) = self.lat_sin_cos;
        let e: [f64; N] = lanes(|i| local[i][0]);
        let n: [f64; N] = lanes(|i| local[i][1]);
        let qa = self.qa;
        let qb: [f64; N] = lanes(|i| self.height_qb(n[i]));
        let qc: [f64; N] = lanes(|i| self.height_qc(e[i], n[i]));
        let r: [f64; N] = lanes(|i| 1.0 / qb[i]);
        let x: [f64; N] = lanes(|i| series_argument(qa, qc[i], r[i]));
        let height_held: [bool; N] =
            std::array::from_fn(|i| qb[i] > 0.0 && x[i].abs() <= HEIGHT_SERIES_LIMIT);
        let mut h: [f64; N] = lanes(|i| height_series(qc[i], r[i], x[i]));
        if EXACT {
            for i in 0..N {
                if !height_held[i] {
                    h[i] = nearest_root(qa, qb[i], qc[i]);
                }
            }
        }
        let u: [f64; N] = lanes(|i| self.meridian[0] - n[i] * sp + h[i] * cp);
        let z: [f64; N] = lanes(|i| self.meridian[1] + n[i] * cp + h[i] * sp);
        // ρ never comes near overflow or underflow here (it is at most the
        // semi-major axis), so the plain square root serves for `hypot`.
        let w: [f64; N] = lanes(|i| (1.0 - E2) * (u[i] * u[i] + e[i] * e[i]).sqrt());
        let den: [f64; N] = lanes(|i| w[i] * cp + z[i] * sp);
        let r: [f64; N] = lanes(|i| 1.0 / (u[i] * den[i]));
        let t_lon: [f64; N] = lanes(|i| e[i] * den[i] * r[i]);
        let t_lat: [f64; N] = lanes(|i| (z[i] * cp - w[i] * sp) * u[i] * r[i]);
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
        let out = std::array::from_fn(|i| {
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
        });
        (out, height_held)
    }

    /// qb of the height's quadratic under plane point (·, `n`).
    #[inline(always)]
    fn height_qb(&self, n: f64) -> f64 {
        self.qb[0] + n * self.qb[1]
    }

    /// qc of the height's quadratic under plane point (`e`, `n`).
    #[inline(always)]
    fn height_qc(&self, e: f64, n: f64) -> f64 {
        e * e * self.qc[0] + n * n * self.qc[1]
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

/// The iterator of [`LocalFrame::to_geographic_all`]: `[lon, lat]` of each
/// local point, projected [`LANES`] at a time. It ends with the first end of
/// its points, and stays ended.
#[derive(Debug, Clone)]
#[must_use = "iterators are lazy and project nothing unless consumed"]
pub struct ToGeographic<'a, I> {
    frame: &'a LocalFrame,
    local: I,
    /// The current pass's `[lon, lat]`: `pass[taken..filled]` are still to
    /// be yielded.
    pass: [[f64; 2]; LANES],
    taken: usize,
    filled: usize,
    /// Whether the points have ended: no more are asked for.
    ended: bool,
}

impl<I: Iterator<Item = [f64; 2]>> Iterator for ToGeographic<'_, I> {
    type Item = [f64; 2];

    #[inline]
    fn next(&mut self) -> Option<[f64; 2]> {
        if self.taken == self.filled {
            if self.ended {
                return None;
            }
            let mut points = [[0.0; 2]; LANES];
            let mut filled = 0;
            for point in self.local.by_ref().take(LANES) {
                points[filled] = point;
                filled += 1;
            }
            self.ended = filled < LANES;
            if filled == LANES {
                self.pass = self.frame.inverse(points);
            } else {
                for (out, &point) in self.pass.iter_mut().zip(&points[..filled]) {
                    *out = self.frame.to_geographic(point);
                }
            }
            (self.taken, self.filled) = (0, filled);
            if filled == 0 {
                return None;
            }
        }
        self.taken += 1;
        Some(self.pass[self.taken - 1])
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let ready = self.filled - self.taken;
        if self.ended {
            return (ready, Some(ready));
        }
        let (low, high) = self.local.size_hint();
        (
            low.saturating_add(ready),
            high.and_then(|h| h.checked_add(ready)),
        )
    }
}

impl<I: ExactSizeIterator<Item = [f64; 2]>> ExactSizeIterator for ToGeographic<'_, I> {}

impl<I: Iterator<Item = [f64; 2]>> FusedIterator for ToGeographic<'_, I> {}

/// ECEF coordinates of the point at longitude `lon`, latitude `lat`
/// (radians), height 0.
fn ecef(lon: f64, lat: f64) -> [f64; 3] {
    let (sl, cl) = lon.sin_cos();
    let (sp, cp) = lat.sin_cos();
    let n = WGS84_A / (1.0 - E2 * sp * sp).sqrt();
    [n * cp * cl, n * cp * sl, n * (1.0 - E2) * sp]
}

/// arctan t, radians, for |t| ≤ [`SERIES_LIMIT`]: the series
/// t − t³/3 + t⁵/5 − t⁷/7 + t⁹/9, where the first term left out, t¹¹/11, is
/// below 2 × 10⁻¹⁸ |t| (a hundredth of an ulp). The way back takes the
/// library's arctangent beyond.
fn atan_series(t: f64) -> f64 {
    let s = t * t;
    let tail = s * (-1.0 / 3.0 + s * (1.0 / 5.0 + s * (-1.0 / 7.0 + s * (1.0 / 9.0))));
    t + t * tail
}

/// x = qa·qc/qb² of the height's series, from r = 1/qb.
#[inline(always)]
fn series_argument(qa: f64, qc: f64, r: f64) -> f64 {
    qa * (qc * r) * r
}

/// The root of qa·h² + qb·h + qc = 0 nearest 0 from its series,
/// −(qc/qb)·(1 + x + 2x² + 5x³), from r = 1/qb and x
/// ([`series_argument`]); within [`HEIGHT_SERIES_LIMIT`] only.
#[inline(always)]
fn height_series(qc: f64, r: f64, x: f64) -> f64 {
    -(qc * r) * (1.0 + x * (1.0 + x * (2.0 + 5.0 * x)))
}

/// The root of qa·h² + qb·h + qc = 0 nearest 0, in the form that keeps its
/// precision when it is small: one division for either form, chosen by the
/// sign of qb.
fn nearest_root(qa: f64, qb: f64, qc: f64) -> f64 {
    let disc = (qb * qb - 4.0 * qa * qc).max(0.0).sqrt();
    if qb >= 0.0 {
        -2.0 * qc / (qb + disc)
    } else {
        (-qb + disc) / (2.0 * qa)
    }
}

/// `N` lanes, the `i`-th `f(i)`.
#[inline(always)]
fn lanes<const N: usize>(f: impl Fn(usize) -> f64) -> [f64; N] {
    let mut out = [0.0; N];
    for (i, lane) in out.iter_mut().enumerate() {
        *lane = f(i);
    }
    out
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
    fn the_heights_series_agrees_with_the_quadratics_root() {
        for origin in [[0.0, 0.0], [21.2265, 45.747], [10.0, 88.9]] {
            let frame = LocalFrame::new(origin);
            let mut far = 0.0_f64;
            for k in 0..400 {
                let angle = f64::from(k) * 0.7;
                let radius = 64_000.0 * f64::from(k) / 399.0;
                let (e, n) = (radius * angle.cos(), radius * angle.sin());
                let (qb, qc) = (frame.height_qb(n), frame.height_qc(e, n));
                let exact = nearest_root(frame.qa, qb, qc);
                let r = 1.0 / qb;
                let x = series_argument(frame.qa, qc, r);
                let series = height_series(qc, r, x);
                if x <= HEIGHT_SERIES_LIMIT {
                    far = far.max(radius);
                    assert!(
                        (series - exact).abs() <= 4.0 * f64::EPSILON * exact.abs(),
                        "{origin:?} ({e}, {n}): {series} against {exact}"
                    );
                }
            }
            // The series serves beyond the largest extent a contour may have.
            assert!(far > 1.2 * MAX_EXTENT, "{origin:?}: {far}");
        }
    }

    #[test]
    fn points_side_by_side_go_back_as_each_alone_to_the_bit() {
        // Out to 400 km (70 km by the pole, where the longitude's
        // arctangent leaves its series' range some way out), past both
        // series' ranges, so that lanes of one pass take either form.
        for (origin, reach) in [
            ([21.2265, 45.747], 8.0 * MAX_EXTENT),
            ([-179.99, -10.0], 8.0 * MAX_EXTENT),
            ([10.0, 88.9], 1.4 * MAX_EXTENT),
        ] {
            let frame = LocalFrame::new(origin);
            for count in [0, 1, 3, 4, 5, 37] {
                let local: Vec<[f64; 2]> = (0..count)
                    .map(|k| {
                        let angle = f64::from(k) * 2.4;
                        let radius = reach * f64::from(k % 7) / 6.0;
                        [radius * angle.cos(), radius * angle.sin()]
                    })
                    .collect();
                let all: Vec<_> = frame.to_geographic_all(local.iter().copied()).collect();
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
        // A pass that mixes points near the origin with points 600 km out,
        // beyond both series' ranges, in every order.
        let frame = LocalFrame::new([21.2265, 45.747]);
        let mixed = [[0.0, 0.0], [6e5, 0.0], [10.0, -10.0], [-4e5, 4.5e5]];
        for turn in 0..mixed.len() {
            let mut pass = mixed;
            pass.rotate_left(turn);
            let all: Vec<_> = frame.to_geographic_all(pass).collect();
            for (p, q) in pass.iter().zip(&all) {
                let alone = frame.to_geographic(*p);
                assert_eq!(alone.map(f64::to_bits), q.map(f64::to_bits), "{p:?}");
            }
        }
        let frame = LocalFrame::new([10.0, 88.9]);
        let [lon, _] = frame.to_geographic([MAX_EXTENT, 0.0]);
        assert!((lon - 10.0).abs() > SERIES_LIMIT.to_degrees(), "{lon}");
    }

    #[test]
    fn the_projected_points_count_down_and_stay_ended() {
        let frame = LocalFrame::new([21.2265, 45.747]);
        let mut all = frame.to_geographic_all([[1.0, 2.0]; 9]);
        for left in (1..=9).rev() {
            assert_eq!(all.len(), left);
            assert!(all.next().is_some());
        }
        assert_eq!(all.len(), 0);
        assert!(all.next().is_none() && all.next().is_none());
        // Points that come again after their end are not read.
        let mut calls = 0;
        let restarting = std::iter::from_fn(|| {
            calls += 1;
            (calls != 4).then_some([0.0, 0.0])
        })
        .take(6);
        assert_eq!(frame.to_geographic_all(restarting).count(), 3);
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

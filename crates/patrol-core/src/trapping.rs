//! The trapping region Ω of the classical Hénon map (Hénon 1976; the paper's
//! Fig. 1).
//!
//! Ω is the quadrilateral A(−1.33, 0.42), B(1.32, 0.133), C(1.245, −0.14),
//! D(−1.06, −0.5). For `a = 1.4`, `b = 0.3` the image of Ω lies inside Ω with
//! a margin of about 7e-4, so an orbit that starts in Ω never leaves it; this
//! is what makes the planner's containment guarantee hold for every seed in Ω.

use crate::henon::HenonState;

/// The vertices of Ω in the order A, B, C, D (clockwise).
pub const OMEGA_VERTICES: [HenonState; 4] = [
    HenonState::new(-1.33, 0.42),
    HenonState::new(1.32, 0.133),
    HenonState::new(1.245, -0.14),
    HenonState::new(-1.06, -0.5),
];

/// Whether `h` lies in the closed quadrilateral Ω.
///
/// Ω is convex and its vertices run clockwise, so `h` is inside exactly when
/// it lies on the right of (or on) every directed edge.
///
/// # Examples
/// ```
/// use patrol_core::{HenonState, trapping::contains};
/// assert!(contains(HenonState::new(0.1, 0.1)));
/// assert!(!contains(HenonState::new(0.0, 1.0)));
/// assert!(!contains(HenonState::new(f64::NAN, 0.0)));
/// ```
pub fn contains(h: HenonState) -> bool {
    if !h.is_finite() {
        return false;
    }
    (0..4).all(|i| edge_cross(i, h) <= 0.0)
}

/// Signed distance from `h` to Ω's boundary: positive inside, negative
/// outside (for points outside, the distance to the nearest edge line, a lower
/// bound of the true distance). Used by tests and diagnostics.
pub fn signed_distance_to_boundary(h: HenonState) -> f64 {
    (0..4)
        .map(|i| {
            let (p, q) = edge(i);
            let len = ((q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y)).sqrt();
            -edge_cross(i, h) / len
        })
        .fold(f64::INFINITY, f64::min)
}

/// The vertices of Ω's minimal enclosing circle: its centre `c` and radius
/// `r`, the midpoint of A and B and half their distance (C and D lie strictly
/// inside). `c ≈ (−0.005, 0.2765)`, `r ≈ 1.332748`. The `fit` adaptation of
/// [`crate::vicinity`] scales this circle to the vicinity.
pub fn enclosing_circle() -> (HenonState, f64) {
    let [a, b, _, _] = OMEGA_VERTICES;
    let center = HenonState::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y));
    let dx = b.x - a.x;
    let dy = b.y - a.y;
    (center, 0.5 * (dx * dx + dy * dy).sqrt())
}

fn edge(i: usize) -> (HenonState, HenonState) {
    (OMEGA_VERTICES[i], OMEGA_VERTICES[(i + 1) % 4])
}

/// z-component of `(q − p) × (h − p)` for edge `i = (p, q)`.
fn edge_cross(i: usize, h: HenonState) -> f64 {
    let (p, q) = edge(i);
    (q.x - p.x) * (h.y - p.y) - (q.y - p.y) * (h.x - p.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::henon::HenonParams;
    use approx::assert_relative_eq;

    #[test]
    fn omega_is_convex_and_clockwise() {
        for i in 0..4 {
            let (p, q) = edge(i);
            let r = OMEGA_VERTICES[(i + 2) % 4];
            let cross = (q.x - p.x) * (r.y - q.y) - (q.y - p.y) * (r.x - q.x);
            assert!(
                cross < 0.0,
                "turn at vertex {} is not clockwise",
                (i + 1) % 4
            );
        }
    }

    #[test]
    fn vertices_are_inside_and_outside_points_are_not() {
        for v in OMEGA_VERTICES {
            assert!(contains(v));
        }
        assert!(!contains(HenonState::new(-1.34, 0.42)));
        assert!(!contains(HenonState::new(0.0, -0.6)));
        assert!(!contains(HenonState::new(1.3, 0.5)));
    }

    /// Ω is mapped into itself: the image of a dense sampling of ∂Ω lies in
    /// Ω, at least 6e-4 inside. Since the map is a diffeomorphism, the image of
    /// the boundary bounds the image of the region.
    #[test]
    fn image_of_boundary_lies_inside_omega() {
        let map = HenonParams::CLASSICAL;
        let mut smallest_margin = f64::INFINITY;
        for i in 0..4 {
            let (p, q) = edge(i);
            let steps = 100_000;
            for k in 0..=steps {
                let t = k as f64 / steps as f64;
                let on_edge = HenonState::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y));
                let image = map.step(on_edge);
                assert!(contains(image), "H({on_edge:?}) = {image:?} leaves Ω");
                smallest_margin = smallest_margin.min(signed_distance_to_boundary(image));
            }
        }
        assert!(smallest_margin > 6e-4, "margin {smallest_margin}");
        assert!(smallest_margin < 1e-3, "margin {smallest_margin}");
    }

    #[test]
    fn enclosing_circle_holds_every_vertex_and_touches_a_and_b() {
        let (c, r) = enclosing_circle();
        assert_relative_eq!(c.x, -0.005, epsilon = 1e-15);
        assert_relative_eq!(c.y, 0.2765, epsilon = 1e-15);
        assert_relative_eq!(r, 1.332_748_007, epsilon = 1e-9);
        let dist = |v: HenonState| ((v.x - c.x).powi(2) + (v.y - c.y).powi(2)).sqrt();
        assert_relative_eq!(dist(OMEGA_VERTICES[0]), r, epsilon = 1e-12);
        assert_relative_eq!(dist(OMEGA_VERTICES[1]), r, epsilon = 1e-12);
        assert!(dist(OMEGA_VERTICES[2]) < r - 0.01);
        assert!(dist(OMEGA_VERTICES[3]) < r - 0.01);
    }
}

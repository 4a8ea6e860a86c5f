//! Plane rings: orientation and simplicity.

/// Twice the signed area of a closed ring (positive when counter-clockwise).
pub fn twice_signed_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let [x0, y0] = points[i];
            let [x1, y1] = points[(i + 1) % n];
            x0 * y1 - x1 * y0
        })
        .sum()
}

/// The first pair of edges of a closed ring that meet other than at the
/// vertex two neighbouring edges share: `(i, j)` with `i < j`, edge `k`
/// joining vertex `k` to vertex `k + 1` (the last one back to vertex 0).
///
/// Edges are swept in order of their leftmost x, each compared only with the
/// earlier edges whose x range still overlaps it: O(n log n) plus the pairs
/// that overlap in x, which for a boundary drawn on a map is a few per edge.
pub fn self_intersection(points: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = points.len();
    if n < 4 {
        // A triangle or less cannot cross itself; a two-vertex ring is a
        // segment patrolled back and forth.
        return None;
    }
    let edge = |k: usize| (points[k], points[(k + 1) % n]);
    let x_range = |k: usize| {
        let (a, b) = edge(k);
        (a[0].min(b[0]), a[0].max(b[0]))
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x_range(a).0.total_cmp(&x_range(b).0));
    let mut active: Vec<usize> = Vec::new();
    let mut found: Option<(usize, usize)> = None;
    for &k in &order {
        let (lo, _) = x_range(k);
        active.retain(|&a| x_range(a).1 >= lo);
        for &a in &active {
            let adjacent = (a + 1) % n == k || (k + 1) % n == a;
            if !adjacent && segments_meet(edge(a), edge(k)) {
                let pair = (a.min(k), a.max(k));
                if found.is_none_or(|f| pair < f) {
                    found = Some(pair);
                }
            }
        }
        active.push(k);
    }
    found
}

/// Whether two closed segments share a point.
fn segments_meet(p: ([f64; 2], [f64; 2]), q: ([f64; 2], [f64; 2])) -> bool {
    let d1 = orient(q.0, q.1, p.0);
    let d2 = orient(q.0, q.1, p.1);
    let d3 = orient(p.0, p.1, q.0);
    let d4 = orient(p.0, p.1, q.1);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(q, p.0))
        || (d2 == 0.0 && on_segment(q, p.1))
        || (d3 == 0.0 && on_segment(p, q.0))
        || (d4 == 0.0 && on_segment(p, q.1))
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether `c`, collinear with the segment, lies within its bounding box.
fn on_segment(s: ([f64; 2], [f64; 2]), c: [f64; 2]) -> bool {
    c[0] >= s.0[0].min(s.1[0])
        && c[0] <= s.0[0].max(s.1[0])
        && c[1] >= s.0[1].min(s.1[1])
        && c[1] <= s.0[1].max(s.1[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_follows_the_sign_of_the_area() {
        let ccw = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(twice_signed_area(&ccw), 2.0);
        let mut cw = ccw;
        cw.reverse();
        assert_eq!(twice_signed_area(&cw), -2.0);
    }

    #[test]
    fn a_bow_tie_crosses_itself_and_a_concave_ring_does_not() {
        let bow_tie = [[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]];
        assert_eq!(self_intersection(&bow_tie), Some((0, 2)));
        let concave = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [2.0, 1.0], [0.0, 4.0]];
        assert_eq!(self_intersection(&concave), None);
        // A vertex touching a non-adjacent edge counts.
        let touching = [[0.0, 0.0], [4.0, 0.0], [2.0, 0.0], [2.0, 3.0]];
        assert!(self_intersection(&touching).is_some());
    }

    #[test]
    fn a_fine_circle_is_simple() {
        let ring: Vec<[f64; 2]> = (0..2000)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 2000.0;
                [a.cos() * 1000.0, a.sin() * 1000.0]
            })
            .collect();
        assert_eq!(self_intersection(&ring), None);
    }
}

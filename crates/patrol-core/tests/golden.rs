//! Bit-exact sequences: the Hénon orbit against an independent reference and
//! the planner's waypoints for a circle, a polygon and a spline against
//! committed golden files. Allies reproduce these on any platform.

mod common;

use common::{check_golden, golden_path, hex, parse_hex};
use patrol_core::contour::{Contour, Sampling};
use patrol_core::{Adaptation, HenonParams, Orientation, Plan, Vicinity, paper};

#[test]
fn hex_format_round_trips() {
    for v in [
        0.0,
        -0.0,
        1.0,
        -1.5,
        0.1,
        1e-310,
        f64::MAX,
        f64::MIN_POSITIVE,
        1.086,
    ] {
        assert_eq!(parse_hex(&hex(v)).to_bits(), v.to_bits(), "{v}");
    }
    assert_eq!(hex(1.0), "0x1.0000000000000p+0");
    assert_eq!(hex(0.1), "0x1.999999999999ap-4");
}

/// The first 1,000 iterates from (0.1, 0.1) equal the reference file, which
/// was produced by a separate implementation of eq. (1) in the contract's
/// evaluation order.
#[test]
fn henon_orbit_matches_reference_bit_for_bit() {
    let text = std::fs::read_to_string(golden_path("henon_0.1_0.1.txt")).unwrap();
    let expected: Vec<(u64, f64, f64)> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let mut f = l.split_whitespace();
            let n = f.next().unwrap().parse().unwrap();
            (
                n,
                parse_hex(f.next().unwrap()),
                parse_hex(f.next().unwrap()),
            )
        })
        .collect();
    assert_eq!(expected.len(), 1000);
    let orbit = HenonParams::CLASSICAL.orbit(paper::SEED);
    for ((n, x, y), h) in expected.into_iter().zip(orbit) {
        assert_eq!(h.x.to_bits(), x.to_bits(), "x_{n}");
        assert_eq!(h.y.to_bits(), y.to_bits(), "y_{n}");
    }
}

fn waypoint_lines(
    contour: &Contour,
    samples: u64,
    vicinity: Vicinity,
    count: usize,
) -> Vec<String> {
    let plan = Plan::new(
        contour.sample(Sampling::Count(samples)).unwrap(),
        vicinity,
        paper::chaos(),
    );
    plan.waypoints()
        .take(count)
        .map(|w| {
            let w = w.unwrap();
            format!("{} {} {}", w.index, hex(w.x), hex(w.y))
        })
        .collect()
}

#[test]
fn circle_waypoints_match_golden() {
    // The paper's §5.2: R = 5, p = 40, no adaptation; ten laps.
    check_golden(
        "plan_circle.txt",
        "circle R = 5, p = 40, theta0 = 0, adaptation none, seed (0.1, 0.1): index, x, y as hex floats",
        &waypoint_lines(&paper::circle(), paper::CIRCLE_SAMPLES, Vicinity::NONE, 400),
    );
}

#[test]
fn polygon_waypoints_match_golden() {
    let vicinity = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Tangent).unwrap();
    check_golden(
        "plan_polygon.txt",
        "paper polygon, p = 100, fit d = 1.6, tangent, seed (0.1, 0.1): index, x, y as hex floats",
        &waypoint_lines(&paper::polygon(), paper::POLYGON_SAMPLES, vicinity, 500),
    );
}

#[test]
fn spline_waypoints_match_golden() {
    let vicinity = Vicinity::new(
        Adaptation::Paper {
            diameter: paper::SPLINE_DIAMETER,
        },
        Orientation::Fixed,
    )
    .unwrap();
    check_golden(
        "plan_spline.txt",
        "paper spline (natural, chordal, arc length), p = 220, paper d = 0.6, fixed, seed (0.1, 0.1): index, x, y",
        &waypoint_lines(&paper::spline(), paper::SPLINE_SAMPLES, vicinity, 440),
    );
}

/// Seeds derived from keys are pinned too: the hash is part of the contract.
#[test]
fn key_seeds_match_golden() {
    let lines: Vec<String> = ["patrol", "robot-7/night-shift", "Ω-fence", "a"]
        .iter()
        .map(|key| {
            let s = patrol_core::seed_from_key(key).unwrap();
            format!("{key} {} {}", hex(s.x), hex(s.y))
        })
        .collect();
    check_golden(
        "seed_keys.txt",
        "seed_from_key: key, x, y as hex floats",
        &lines,
    );
}

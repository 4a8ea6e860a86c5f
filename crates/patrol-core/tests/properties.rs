//! Invariants over random inputs: for seeds in Ω, random circles, polygons
//! and splines, d from 0.01 to 1,000 and both orientations, 10,000 steps:
//! every `fit` waypoint lies within d/2 of its contour sample, nothing is NaN
//! or infinite, and resuming from any saved state reproduces the sequence.

use nalgebra::Point2;
use patrol_core::contour::{
    Boundary, Circle, Contour, Direction, Parametrization, Polygon, Sampling, Spline, SplineSpacing,
};
use patrol_core::{
    Adaptation, ChaosSpec, HenonParams, HenonState, Orientation, Plan, PlanState, Vicinity,
    trapping,
};
use proptest::prelude::*;

const STEPS: usize = 10_000;

fn seed_in_omega() -> impl Strategy<Value = HenonState> {
    (-1.33f64..=1.32, -0.5f64..=0.42)
        .prop_map(|(x, y)| HenonState::new(x, y))
        .prop_filter("seed in Ω", |h| trapping::contains(*h))
}

fn point(range: f64) -> impl Strategy<Value = Point2<f64>> {
    (-range..range, -range..range).prop_map(|(x, y)| Point2::new(x, y))
}

fn circle() -> impl Strategy<Value = Contour> {
    (point(1e3), 0.01f64..1e3, -10.0f64..10.0, any::<bool>()).prop_map(|(c, r, theta0, ccw)| {
        let direction = if ccw {
            Direction::CounterClockwise
        } else {
            Direction::Clockwise
        };
        Contour::Circle(Circle::new(c, r, theta0, direction).unwrap())
    })
}

fn polygon() -> impl Strategy<Value = Contour> {
    prop::collection::vec(point(100.0), 2..12).prop_filter_map("polygon with length", |v| {
        Polygon::new(v).ok().map(Contour::Polygon)
    })
}

fn spline() -> impl Strategy<Value = Contour> {
    (
        prop::collection::vec(point(100.0), 3..10),
        prop_oneof![Just(Boundary::Periodic), Just(Boundary::Natural)],
        prop_oneof![
            Just(Parametrization::Chordal),
            Just(Parametrization::Uniform),
            Just(Parametrization::Centripetal)
        ],
        prop_oneof![
            Just(SplineSpacing::ArcLength),
            Just(SplineSpacing::Parameter)
        ],
    )
        .prop_filter_map("distinct consecutive points", |(v, b, p, s)| {
            Spline::new(v, b, p, s).ok().map(Contour::Spline)
        })
}

fn any_contour() -> impl Strategy<Value = Contour> {
    prop_oneof![circle(), polygon(), spline()]
}

/// d log-uniform in [0.01, 1000].
fn diameter() -> impl Strategy<Value = f64> {
    (-2.0f64..=3.0).prop_map(|e| 10f64.powf(e))
}

/// Each adaptation, with a diameter from [`diameter`].
fn adaptation() -> impl Strategy<Value = Adaptation> {
    prop_oneof![
        Just(Adaptation::None),
        diameter().prop_map(|d| Adaptation::Paper { diameter: d }),
        diameter().prop_map(|d| Adaptation::Fit { diameter: d }),
    ]
}

fn orientation() -> impl Strategy<Value = Orientation> {
    prop_oneof![Just(Orientation::Fixed), Just(Orientation::Tangent)]
}

fn plan(
    contour: &Contour,
    samples: u64,
    adaptation: Adaptation,
    orientation: Orientation,
    seed: HenonState,
) -> Plan {
    Plan::new(
        contour.sample(Sampling::Count(samples)).unwrap(),
        Vicinity::new(adaptation, orientation).unwrap(),
        ChaosSpec::new(HenonParams::CLASSICAL, seed).unwrap(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn fit_waypoints_stay_within_half_the_diameter(
        contour in any_contour(),
        samples in 2u64..500,
        d in diameter(),
        orientation in orientation(),
        seed in seed_in_omega(),
    ) {
        let plan = plan(&contour, samples, Adaptation::Fit { diameter: d }, orientation, seed);
        for w in plan.waypoints().take(STEPS) {
            let w = w.unwrap();
            prop_assert!(w.x.is_finite() && w.y.is_finite());
            let c = plan.contour().sample_for_index(w.index).point;
            let offset = ((w.x - c.x).powi(2) + (w.y - c.y).powi(2)).sqrt();
            prop_assert!(offset <= d / 2.0, "waypoint {} is {} from its sample, d/2 = {}", w.index, offset, d / 2.0);
        }
    }

    #[test]
    fn every_adaptation_gives_finite_waypoints(
        contour in any_contour(),
        samples in 2u64..500,
        adaptation in adaptation(),
        orientation in orientation(),
        seed in seed_in_omega(),
    ) {
        let plan = plan(&contour, samples, adaptation, orientation, seed);
        for w in plan.waypoints().take(STEPS) {
            let w = w.unwrap();
            prop_assert!(w.x.is_finite() && w.y.is_finite(), "waypoint {} = ({}, {})", w.index, w.x, w.y);
        }
    }

    #[test]
    fn waypoints_extended_in_chunks_are_the_iterator_s(
        contour in any_contour(),
        samples in 2u64..500,
        adaptation in adaptation(),
        orientation in orientation(),
        seed in seed_in_omega(),
        start in 0u64..1_000,
        chunks in prop::collection::vec(0usize..700, 1..8),
    ) {
        let plan = plan(&contour, samples, adaptation, orientation, seed);
        let total: usize = chunks.iter().sum();
        let one_by_one: Vec<_> = plan
            .waypoints_from(plan.state_at(start).unwrap())
            .take(total)
            .map(Result::unwrap)
            .collect();
        let mut planner = plan.waypoints_from(plan.state_at(start).unwrap());
        let mut extended = Vec::new();
        for &count in &chunks {
            prop_assert_eq!(planner.extend_into(count, &mut extended).unwrap(), count);
        }
        prop_assert_eq!(extended.len(), total);
        for (a, b) in one_by_one.iter().zip(&extended) {
            prop_assert_eq!(a.index, b.index);
            prop_assert_eq!(a.x.to_bits(), b.x.to_bits());
            prop_assert_eq!(a.y.to_bits(), b.y.to_bits());
        }
        let mut reference = plan.waypoints_from(plan.state_at(start).unwrap());
        reference.by_ref().take(total).for_each(drop);
        prop_assert_eq!(planner.state(), reference.state());
        prop_assert_eq!(planner.next().map(Result::unwrap), reference.next().map(Result::unwrap));
    }

    #[test]
    fn resuming_from_any_saved_state_reproduces_the_sequence(
        contour in any_contour(),
        samples in 2u64..500,
        d in diameter(),
        orientation in orientation(),
        seed in seed_in_omega(),
        cut in 0usize..STEPS,
    ) {
        let plan = plan(&contour, samples, Adaptation::Fit { diameter: d }, orientation, seed);
        let full: Vec<_> = plan.waypoints().take(STEPS).map(Result::unwrap).collect();
        let mut first = plan.waypoints();
        let head: Vec<_> = first.by_ref().take(cut).map(Result::unwrap).collect();
        let saved: PlanState = first.state();
        // The saved state alone (as a client would store it) continues the plan.
        let resumed = plan.waypoints_from(PlanState { next_index: saved.next_index, henon: saved.henon });
        let tail: Vec<_> = resumed.take(STEPS - cut).map(Result::unwrap).collect();
        prop_assert_eq!(head.len() + tail.len(), STEPS);
        for (a, b) in full.iter().zip(head.iter().chain(tail.iter())) {
            prop_assert_eq!(a.index, b.index);
            prop_assert_eq!(a.x.to_bits(), b.x.to_bits());
            prop_assert_eq!(a.y.to_bits(), b.y.to_bits());
        }
        // Seeking by iteration from the seed lands on the same state.
        prop_assert_eq!(plan.state_at(cut as u64).unwrap(), saved);
    }

    #[test]
    fn key_seeds_always_land_in_omega(key in "\\PC{1,64}") {
        let seed = patrol_core::seed_from_key(&key).unwrap();
        prop_assert!(trapping::contains(seed));
        prop_assert!(ChaosSpec::new(HenonParams::CLASSICAL, seed).is_ok());
    }

    #[test]
    fn contour_constructors_never_panic(
        coords in prop::collection::vec(prop_oneof![
            any::<f64>(), -1e8f64..1e8, Just(0.0), Just(f64::NAN), Just(f64::INFINITY)
        ], 0..24),
        samples in any::<u64>(),
        spacing in prop_oneof![any::<f64>(), 1e-6f64..10.0],
    ) {
        let points: Vec<Point2<f64>> = coords.chunks_exact(2).map(|c| Point2::new(c[0], c[1])).collect();
        let mut contours = Vec::new();
        if let Ok(p) = Polygon::new(points.clone()) { contours.push(Contour::Polygon(p)); }
        if let Ok(s) = Spline::new(points.clone(), Boundary::Periodic, Parametrization::Centripetal, SplineSpacing::ArcLength) {
            contours.push(Contour::Spline(s));
        }
        if let Some(c) = points.first() {
            if let Ok(circle) = Circle::new(*c, coords.get(2).copied().unwrap_or(1.0), 0.0, Direction::Clockwise) {
                contours.push(Contour::Circle(circle));
            }
        }
        for contour in contours {
            for sampling in [Sampling::Count(samples % 5000), Sampling::Spacing(spacing)] {
                if let Ok(sampled) = contour.sample(sampling) {
                    for s in sampled.samples() {
                        prop_assert!(s.point.x.is_finite() && s.point.y.is_finite());
                        prop_assert!(s.tangent.x.is_finite() && s.tangent.y.is_finite());
                    }
                }
            }
        }
    }
}

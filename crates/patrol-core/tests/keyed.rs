//! Keyed plans keep every property of the paper's: containment within d/2,
//! the Lyapunov exponent within epochs, the attractor's distribution of
//! waypoints; and they are reproducible from any index.

use nalgebra::Point2;
use patrol_core::contour::{Circle, Contour, Direction, Polygon, Sampling};
use patrol_core::{
    Adaptation, ChaosSecret, ChaosSpec, HenonParams, HenonState, Orientation, Plan, Reseeding,
    Vicinity,
};
use proptest::prelude::*;

const SECRET: &str = "5a1e2f9c7b3d8e4a6c0f1b2d3e4f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4c5";

fn circle() -> Contour {
    Contour::Circle(
        Circle::new(Point2::new(0.0, 0.0), 5.0, 0.0, Direction::CounterClockwise).unwrap(),
    )
}

fn keyed(contour: &Contour, samples: u64, vicinity: Vicinity, secret: ChaosSecret, m: u64) -> Plan {
    Plan::new(
        contour.sample(Sampling::Count(samples)).unwrap(),
        vicinity,
        ChaosSpec::keyed(HenonParams::CLASSICAL, Reseeding::new(secret, m).unwrap()).unwrap(),
    )
}

fn fit(d: f64, orientation: Orientation) -> Vicinity {
    Vicinity::new(Adaptation::Fit { diameter: d }, orientation).unwrap()
}

fn secret() -> ChaosSecret {
    ChaosSecret::from_hex(SECRET).unwrap()
}

/// Random secrets: 16 to 64 random bytes (the few that look typed are
/// skipped).
fn any_secret() -> impl Strategy<Value = ChaosSecret> {
    prop::collection::vec(any::<u8>(), 16..=64).prop_filter_map("a random-looking secret", |b| {
        ChaosSecret::from_bytes(&b).ok()
    })
}

fn polygon() -> impl Strategy<Value = Contour> {
    prop::collection::vec((-100.0f64..100.0, -100.0f64..100.0), 2..10).prop_filter_map(
        "polygon with length",
        |v| {
            Polygon::new(v.into_iter().map(|(x, y)| Point2::new(x, y)).collect())
                .ok()
                .map(Contour::Polygon)
        },
    )
}

fn bits(plan: &Plan, from: u64, count: usize) -> Vec<(u64, u64, u64)> {
    plan.waypoints_from(plan.state_at(from).unwrap())
        .take(count)
        .map(|w| {
            let w = w.unwrap();
            (w.index, w.x.to_bits(), w.y.to_bits())
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn keyed_fit_waypoints_stay_within_half_the_diameter(
        contour in prop_oneof![Just(circle()), polygon()],
        samples in 2u64..300,
        d in (-2.0f64..=3.0).prop_map(|e| 10f64.powf(e)),
        tangent in any::<bool>(),
        secret in any_secret(),
        m in prop_oneof![Just(1u64), 2u64..64, Just(4096u64)],
    ) {
        let orientation = if tangent { Orientation::Tangent } else { Orientation::Fixed };
        let plan = keyed(&contour, samples, fit(d, orientation), secret, m);
        for w in plan.waypoints().take(5_000) {
            let w = w.unwrap();
            prop_assert!(w.x.is_finite() && w.y.is_finite());
            let c = plan.contour().sample_for_index(w.index).point;
            let offset = ((w.x - c.x).powi(2) + (w.y - c.y).powi(2)).sqrt();
            prop_assert!(offset <= d / 2.0, "waypoint {} is {} from its sample, d/2 = {}", w.index, offset, d / 2.0);
        }
    }

    #[test]
    fn keyed_waypoints_extended_in_chunks_are_the_iterator_s(
        secret in any_secret(),
        m in prop_oneof![Just(1u64), 2u64..300, Just(4096u64)],
        tangent in any::<bool>(),
        start in 0u64..1_000,
        chunks in prop::collection::vec(0usize..700, 1..8),
    ) {
        let orientation = if tangent { Orientation::Tangent } else { Orientation::Fixed };
        let plan = keyed(&circle(), 40, fit(1.6, orientation), secret, m);
        let total: usize = chunks.iter().sum();
        let mut planner = plan.waypoints_from(plan.state_at(start).unwrap());
        let mut extended = Vec::new();
        for &count in &chunks {
            prop_assert_eq!(planner.extend_into(count, &mut extended).unwrap(), count);
        }
        let extended: Vec<_> = extended.iter().map(|w| (w.index, w.x.to_bits(), w.y.to_bits())).collect();
        prop_assert_eq!(extended, bits(&plan, start, total));
        let mut reference = plan.waypoints_from(plan.state_at(start).unwrap());
        reference.by_ref().take(total).for_each(drop);
        prop_assert_eq!(planner.state(), reference.state());
    }

    #[test]
    fn a_keyed_plan_resumes_bit_identically_from_any_index_or_state(
        secret in any_secret(),
        m in 1u64..300,
        cut in 0u64..2_000,
        far in 0u64..(1u64 << 53) - 4_000,
    ) {
        let plan = keyed(&circle(), 40, fit(1.6, Orientation::Fixed), secret, m);
        let whole = bits(&plan, 0, 2_000);
        // By seeking (O(m), any index) and from the planner's own state.
        prop_assert_eq!(&bits(&plan, cut, 2_000 - cut as usize), &whole[cut as usize..]);
        let mut planner = plan.waypoints();
        planner.by_ref().take(cut as usize).for_each(drop);
        let resumed: Vec<_> = plan
            .waypoints_from(planner.state())
            .take(2_000 - cut as usize)
            .map(|w| { let w = w.unwrap(); (w.index, w.x.to_bits(), w.y.to_bits()) })
            .collect();
        prop_assert_eq!(&resumed, &whole[cut as usize..]);
        // Far into the plan, seeking costs at most one epoch.
        prop_assert_eq!(bits(&plan, far + 3, 500), bits(&plan, far, 503)[3..].to_vec());
    }
}

#[test]
fn the_same_secret_and_plan_give_the_same_bits_others_do_not() {
    let plan = || keyed(&circle(), 40, fit(1.6, Orientation::Fixed), secret(), 16);
    assert_eq!(bits(&plan(), 0, 1_000), bits(&plan(), 0, 1_000));
    let other = ChaosSecret::from_hex("c4a1e7f3b9d5028e6a4c1f7b3d9e5a2c").unwrap();
    let others = [
        keyed(&circle(), 40, fit(1.6, Orientation::Fixed), other, 16),
        keyed(&circle(), 41, fit(1.6, Orientation::Fixed), secret(), 16),
        keyed(&circle(), 40, fit(1.6, Orientation::Tangent), secret(), 16),
        keyed(&circle(), 40, fit(1.6, Orientation::Fixed), secret(), 17),
    ];
    let base = bits(&plan(), 0, 1_000);
    for other in &others {
        let shared = bits(other, 0, 1_000)
            .iter()
            .zip(&base)
            .filter(|(a, b)| a.1 == b.1)
            .count();
        assert_eq!(shared, 0);
    }
}

/// The finite-time largest Lyapunov exponent measured inside epochs only:
/// each epoch of m = 256 waypoints from its start, the tangent vector
/// renormalised every step (Benettin), nothing counted across a boundary.
#[test]
fn the_lyapunov_exponent_within_epochs_is_the_maps() {
    let m = 256;
    let plan = keyed(&circle(), 40, fit(1.6, Orientation::Fixed), secret(), m);
    let params = HenonParams::CLASSICAL;
    let (mut log_growth, mut steps) = (0.0, 0u64);
    for epoch in 0..400 {
        let mut h = plan.state_at(epoch * m).unwrap().henon;
        let (mut tx, mut ty) = (1.0f64, 1.0f64);
        for k in 0..m {
            let j = params.jacobian(h);
            (tx, ty) = (j[0][0] * tx + j[0][1] * ty, j[1][0] * tx + j[1][1] * ty);
            let norm = (tx * tx + ty * ty).sqrt();
            (tx, ty) = (tx / norm, ty / norm);
            h = params.step(h);
            // The first steps align the vector with the unstable direction.
            if k >= 16 {
                log_growth += norm.ln();
                steps += 1;
            }
        }
    }
    let exponent = log_growth / steps as f64;
    assert!(
        (exponent - 0.4192).abs() < 0.01,
        "λ₁ within epochs = {exponent}"
    );
}

/// Total-variation distance between the 2-D histograms of the offsets
/// `W_n − C[n mod p]` of two runs, on a 64 × 64 grid over the vicinity.
fn tv_distance(a: &[(f64, f64)], b: &[(f64, f64)], half_width: f64) -> f64 {
    const BINS: usize = 64;
    let histogram = |points: &[(f64, f64)]| {
        let mut counts = vec![0u32; BINS * BINS];
        for &(x, y) in points {
            let cell = |v: f64| {
                (((v + half_width) / (2.0 * half_width) * BINS as f64) as usize).min(BINS - 1)
            };
            counts[cell(x) * BINS + cell(y)] += 1;
        }
        counts
    };
    let (ha, hb) = (histogram(a), histogram(b));
    0.5 * ha
        .iter()
        .zip(&hb)
        .map(|(&p, &q)| (p as f64 / a.len() as f64 - q as f64 / b.len() as f64).abs())
        .sum::<f64>()
}

fn offsets(plan: &Plan, count: usize) -> Vec<(f64, f64)> {
    plan.waypoints()
        .take(count)
        .map(|w| {
            let w = w.unwrap();
            let c = plan.contour().sample_for_index(w.index).point;
            (w.x - c.x, w.y - c.y)
        })
        .collect()
}

/// Keyed waypoints are distributed as a long pure orbit's: the TV distance
/// of their histograms is below 0.02, the level two pure orbits from
/// different seeds reach (about 0.01 at 10⁶ waypoints each). Epochs that
/// skipped the burn-in, starting anywhere in Ω, would be far off: their
/// first waypoints alone are at a distance above 0.5.
#[test]
fn keyed_waypoints_follow_the_attractors_distribution() {
    const COUNT: usize = 1_000_000;
    let vicinity = fit(1.6, Orientation::Fixed);
    let sampled = circle().sample(Sampling::Count(40)).unwrap();
    let pure = |seed: HenonState| {
        Plan::new(
            sampled.clone(),
            vicinity,
            ChaosSpec::new(HenonParams::CLASSICAL, seed).unwrap(),
        )
    };
    let reference = offsets(&pure(HenonState::new(0.1, 0.1)), COUNT);
    let other_pure = offsets(&pure(HenonState::new(-0.3, 0.05)), COUNT);
    let baseline = tv_distance(&reference, &other_pure, 0.8);
    for m in [1, 16, 256] {
        let plan = keyed(&circle(), 40, vicinity, secret(), m);
        let distance = tv_distance(&reference, &offsets(&plan, COUNT), 0.8);
        assert!(
            distance < 0.02,
            "m = {m}: TV distance {distance} (two pure orbits: {baseline})"
        );
    }
    assert!(baseline < 0.02, "two pure orbits: {baseline}");
    // The burn-in matters: unburnt candidates are spread over all of Ω.
    let seeder =
        patrol_core::keyed::EpochSeeder::new(&Reseeding::new(secret(), 16).unwrap(), &[0; 32]);
    let transform = pure(HenonState::new(0.1, 0.1)).transform().to_owned();
    let unburnt: Vec<(f64, f64)> = (0..200_000)
        .map(|j| {
            let o =
                transform.offset_in_world(seeder.candidate(j), nalgebra::Vector2::new(1.0, 0.0));
            (o.x, o.y)
        })
        .collect();
    let far = tv_distance(&reference, &unburnt, 0.8);
    assert!(far > 0.5, "unburnt candidates: {far}");
}

//! Every invalid input the core accepts from a caller returns its error,
//! naming the input at fault; none panics.

use nalgebra::Point2;
use patrol_core::contour::{
    Boundary, Circle, Contour, Direction, MAX_POINTS, MAX_SAMPLES, Parametrization, Polygon,
    Sampling, Spline, SplineSpacing,
};
use patrol_core::{
    Adaptation, ChaosError, ChaosSpec, ContourError, HenonParams, HenonState, Orientation,
    Vicinity, VicinityError,
};

fn field_of(err: ContourError) -> String {
    match err {
        ContourError::InvalidNumber { field, .. } => field,
        other => panic!("expected InvalidNumber, got {other:?}"),
    }
}

#[test]
fn non_finite_or_absurd_coordinates_name_the_point() {
    for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e8, -1e300] {
        let mut v = vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
        ];
        v[2].y = bad;
        assert_eq!(
            field_of(Polygon::new(v.clone()).unwrap_err()),
            "vertices[2][1]"
        );
        let err = Spline::new(
            v,
            Boundary::Natural,
            Parametrization::Chordal,
            SplineSpacing::ArcLength,
        )
        .unwrap_err();
        assert_eq!(field_of(err), "points[2][1]");
        let err = Circle::new(Point2::new(bad, 0.0), 1.0, 0.0, Direction::Clockwise).unwrap_err();
        assert_eq!(field_of(err), "center[0]");
    }
}

#[test]
fn too_few_and_too_many_points() {
    assert_eq!(
        Polygon::new(vec![Point2::new(0.0, 0.0)]).unwrap_err(),
        ContourError::TooFewPoints {
            field: "vertices",
            min: 2,
            got: 1
        }
    );
    assert_eq!(
        Polygon::new(vec![]).unwrap_err(),
        ContourError::TooFewPoints {
            field: "vertices",
            min: 2,
            got: 0
        }
    );
    let many: Vec<_> = (0..=MAX_POINTS)
        .map(|i| Point2::new(i as f64, 0.0))
        .collect();
    assert!(matches!(
        Polygon::new(many).unwrap_err(),
        ContourError::TooManyPoints {
            field: "vertices",
            ..
        }
    ));
}

#[test]
fn zero_length_contours() {
    let p = Point2::new(3.0, 3.0);
    assert_eq!(
        Polygon::new(vec![p, p]).unwrap_err(),
        ContourError::ZeroLength { field: "vertices" }
    );
    assert_eq!(
        field_of(Circle::new(p, 0.0, 0.0, Direction::CounterClockwise).unwrap_err()),
        "radius"
    );
}

#[test]
fn coincident_consecutive_spline_points() {
    let v = vec![
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(0.0, 1.0),
    ];
    let err = Spline::new(
        v,
        Boundary::Periodic,
        Parametrization::Uniform,
        SplineSpacing::Parameter,
    )
    .unwrap_err();
    assert_eq!(
        err,
        ContourError::CoincidentPoints {
            first: 1,
            second: 2
        }
    );
}

#[test]
fn samples_out_of_range() {
    let circle = Contour::Circle(
        Circle::new(Point2::new(0.0, 0.0), 1.0, 0.0, Direction::Clockwise).unwrap(),
    );
    for p in [0, 1, MAX_SAMPLES + 1, u64::MAX] {
        assert!(
            matches!(circle.sample(Sampling::Count(p)), Err(ContourError::SamplesOutOfRange { got, .. }) if got == p),
            "p = {p}"
        );
    }
    assert!(matches!(
        circle.sample(Sampling::Spacing(1e-12)),
        Err(ContourError::SamplesOutOfRange { .. })
    ));
    assert!(matches!(
        circle.sample(Sampling::Spacing(100.0)),
        Err(ContourError::SamplesOutOfRange { got: 0, .. })
    ));
    assert_eq!(
        field_of(circle.sample(Sampling::Spacing(-1.0)).unwrap_err()),
        "spacing"
    );
}

#[test]
fn seeds_and_parameters() {
    let classical = HenonParams::CLASSICAL;
    assert_eq!(
        ChaosSpec::new(classical, HenonState::new(f64::INFINITY, 0.0)).unwrap_err(),
        ChaosError::NonFiniteSeed { axis: "x" }
    );
    assert!(matches!(
        ChaosSpec::new(classical, HenonState::new(1.32, 0.42)).unwrap_err(),
        ChaosError::SeedOutsideTrappingRegion { .. }
    ));
    assert!(matches!(
        HenonParams::new(f64::NAN, 0.3),
        Err(ChaosError::InvalidParameter { name: "a", .. })
    ));
    assert!(matches!(
        ChaosSpec::from_key(""),
        Err(ChaosError::InvalidSeedKey { len: 0, .. })
    ));
    // Non-classical maps: escape and regular orbits are refused.
    let escaping = HenonParams::new(2.0, 0.3).unwrap();
    assert!(matches!(
        ChaosSpec::new(escaping, HenonState::new(0.1, 0.1)),
        Err(ChaosError::Escapes { .. })
    ));
    let regular = HenonParams::new(0.5, 0.3).unwrap();
    assert!(matches!(
        ChaosSpec::new(regular, HenonState::new(0.1, 0.1)),
        Err(ChaosError::Periodic { .. } | ChaosError::NotChaotic { .. })
    ));
}

#[test]
fn diameters() {
    for d in [0.0, -0.5, f64::NAN, f64::INFINITY, 1e-9, 1e9] {
        assert!(matches!(
            Vicinity::new(Adaptation::Fit { diameter: d }, Orientation::Fixed),
            Err(VicinityError::InvalidDiameter { .. })
        ));
    }
}

//! Errors, one small enum per concern. Each names the input at fault and what
//! is allowed, so a transport can point its caller at the offending field.

use thiserror::Error;

/// Why a Hénon map or seed was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChaosError {
    /// A map parameter is not finite or out of range.
    #[error("parameter {name} = {value} is not allowed: expected {allowed}")]
    InvalidParameter {
        /// `"a"` or `"b"`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A seed coordinate is NaN or infinite.
    #[error("seed {axis} is not a finite number")]
    NonFiniteSeed {
        /// `"x"` or `"y"`.
        axis: &'static str,
    },
    /// For the classical map, the seed must lie in the trapping region Ω.
    #[error(
        "seed ({x}, {y}) lies outside the trapping region Ω, the quadrilateral \
         (-1.33, 0.42), (1.32, 0.133), (1.245, -0.14), (-1.06, -0.5)"
    )]
    SeedOutsideTrappingRegion {
        /// Seed abscissa.
        x: f64,
        /// Seed ordinate.
        y: f64,
    },
    /// The seed key is empty or too long.
    #[error("seed key must be 1 to {max} bytes long, got {len}")]
    InvalidSeedKey {
        /// Its length in bytes.
        len: usize,
        /// The longest allowed.
        max: usize,
    },
    /// A chaos secret is not 16 to 64 bytes of hex, or looks typed rather
    /// than random.
    #[error("{0}")]
    InvalidSecret(&'static str),
    /// `reseed_every` is outside 1 to [`crate::keyed::MAX_RESEED_EVERY`].
    #[error("reseed_every = {value} is out of range: expected 1 to {max} waypoints")]
    ReseedEveryOutOfRange {
        /// The value given.
        value: u64,
        /// The largest allowed.
        max: u32,
    },
    /// Keyed re-seeding needs the classical map, whose trapping region is
    /// proven: every epoch starts at a fresh point, which for another map
    /// could leave the region its orbit was validated in.
    #[error(
        "keyed re-seeding needs the classical map a = 1.4, b = 0.3 (got a = {a}, b = {b}):          only its trapping region is proven for every epoch's starting point"
    )]
    KeyedNeedsClassicalMap {
        /// `a` given.
        a: f64,
        /// `b` given.
        b: f64,
    },
    /// The orbit left every bounded region: the path would be unbounded.
    #[error("the orbit from this seed escapes to infinity after {after_steps} steps")]
    Escapes {
        /// Steps taken before the escape was detected.
        after_steps: u64,
    },
    /// The orbit falls on a cycle: the path would be periodic and predictable.
    #[error(
        "the orbit from this seed settles on a cycle of period {period}: the path would be predictable"
    )]
    Periodic {
        /// Length of the cycle.
        period: u64,
    },
    /// The orbit's largest Lyapunov exponent is not positive.
    #[error(
        "the orbit from this seed is not chaotic: its largest Lyapunov exponent is \
         {exponent:.4} per step (must exceed {minimum})"
    )]
    NotChaotic {
        /// Finite-time estimate of the largest exponent.
        exponent: f64,
        /// The least accepted.
        minimum: f64,
    },
}

/// Why a contour definition or its sampling was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContourError {
    /// A coordinate or length is NaN, infinite or absurdly large.
    #[error("{field} = {value} is not allowed: expected {allowed}")]
    InvalidNumber {
        /// Which input, e.g. `"radius"`, `"vertices[3].x"`.
        field: String,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// Too few points to define the contour.
    #[error("{field} needs at least {min} points, got {got}")]
    TooFewPoints {
        /// `"vertices"` or `"points"`.
        field: &'static str,
        /// The least accepted.
        min: usize,
        /// How many were given.
        got: usize,
    },
    /// Too many points to define the contour.
    #[error("{field} accepts at most {max} points, got {got}")]
    TooManyPoints {
        /// `"vertices"` or `"points"`.
        field: &'static str,
        /// The most accepted.
        max: usize,
        /// How many were given.
        got: usize,
    },
    /// The contour has no length: every point coincides.
    #[error("{field} all coincide: the contour has zero length")]
    ZeroLength {
        /// `"vertices"` or `"points"`.
        field: &'static str,
    },
    /// Two consecutive spline points coincide (the closing pair included).
    #[error("points[{first}] and points[{second}] coincide: consecutive spline points must differ")]
    CoincidentPoints {
        /// Index of the first point of the pair.
        first: usize,
        /// Index of the second (0 for the closing pair).
        second: usize,
    },
    /// The number of samples per lap is out of range.
    #[error("samples = {got} is out of range: expected {min} to {max} samples per lap")]
    SamplesOutOfRange {
        /// The number asked for, or implied by the spacing.
        got: u64,
        /// The least accepted.
        min: u64,
        /// The most accepted.
        max: u64,
    },
}

/// Why a vicinity was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VicinityError {
    /// The diameter is not a finite number in range.
    #[error(
        "diameter = {value} is not allowed: expected a finite number of metres in [{min}, {max}]"
    )]
    InvalidDiameter {
        /// The value given.
        value: f64,
        /// The least accepted.
        min: f64,
        /// The most accepted.
        max: f64,
    },
}

/// Why a plan could not continue.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The starting index is beyond the largest the planner can reach.
    #[error("start index {index} is beyond the largest reachable index {max}")]
    StartOutOfRange {
        /// The index asked for.
        index: u64,
        /// The largest accepted.
        max: u64,
    },
    /// A non-classical orbit left the region it was validated in; planning
    /// stops rather than emit a waypoint outside the vicinity.
    #[error(
        "the orbit left its validated bounding region at waypoint {index}; the plan stops here"
    )]
    OrbitLeftBound {
        /// The waypoint that would have left the vicinity.
        index: u64,
    },
}

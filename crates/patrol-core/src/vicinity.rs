//! Vicinity adaptation T (the paper's step 3, eq. 10 and §4.3): the affine
//! change of variables that fits the Hénon state into a circle of diameter d
//! around each contour sample, and the orientation of the mobile frame.

use nalgebra::Vector2;

use crate::chaos::BoundingCircle;
use crate::error::VicinityError;
use crate::henon::HenonState;

/// Smallest accepted vicinity diameter, metres.
pub const MIN_DIAMETER: f64 = 1e-6;
/// Largest accepted vicinity diameter, metres.
pub const MAX_DIAMETER: f64 = 1e6;

/// How the Hénon state is mapped into the mobile frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Adaptation {
    /// `T(h) = h`: the Hénon state is the offset, in metres (§5.2's circle).
    None,
    /// Eq. (10) as printed: `x̃ = 0.3225·d·x + 0.0875·d`, `ỹ = y`. It leaves y
    /// unscaled, so for small d waypoints leave the d/2 vicinity; kept to
    /// reproduce the paper's Figs. 8–12.
    Paper {
        /// Vicinity diameter d, metres.
        diameter: f64,
    },
    /// `T(h) = s·(h − c)` with `(c, r)` the circle the orbit stays in and
    /// `s = d / (2r)`: every waypoint lies within d/2 of its contour sample.
    Fit {
        /// Vicinity diameter d, metres.
        diameter: f64,
    },
}

/// Whether the mobile frame turns with the contour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Orientation {
    /// The frame translates and never rotates, as in the paper (eq. 2).
    #[default]
    Fixed,
    /// The frame's x axis follows the contour's tangent at each sample, so the
    /// pattern looks the same on every side of the boundary. Rotation is an
    /// isometry, so Lyapunov exponents are unchanged.
    Tangent,
}

/// The vicinity a plan keeps to: its adaptation and orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vicinity {
    adaptation: Adaptation,
    orientation: Orientation,
}

impl Vicinity {
    /// No adaptation, fixed frame.
    pub const NONE: Self = Self {
        adaptation: Adaptation::None,
        orientation: Orientation::Fixed,
    };

    /// A validated vicinity.
    ///
    /// # Errors
    /// [`VicinityError::InvalidDiameter`] when the diameter of `Paper` or
    /// `Fit` is not finite or outside `[MIN_DIAMETER, MAX_DIAMETER]`.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::{Adaptation, Orientation, Vicinity};
    /// let v = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed).unwrap();
    /// assert_eq!(v.diameter(), Some(1.6));
    /// assert!(Vicinity::new(Adaptation::Fit { diameter: 0.0 }, Orientation::Fixed).is_err());
    /// ```
    pub fn new(adaptation: Adaptation, orientation: Orientation) -> Result<Self, VicinityError> {
        if let Adaptation::Paper { diameter } | Adaptation::Fit { diameter } = adaptation {
            if !(diameter.is_finite() && (MIN_DIAMETER..=MAX_DIAMETER).contains(&diameter)) {
                return Err(VicinityError::InvalidDiameter {
                    value: diameter,
                    min: MIN_DIAMETER,
                    max: MAX_DIAMETER,
                });
            }
        }
        Ok(Self {
            adaptation,
            orientation,
        })
    }

    /// The adaptation.
    pub fn adaptation(&self) -> Adaptation {
        self.adaptation
    }

    /// The orientation.
    pub fn orientation(&self) -> Orientation {
        self.orientation
    }

    /// The diameter d, if the adaptation has one.
    pub fn diameter(&self) -> Option<f64> {
        match self.adaptation {
            Adaptation::None => None,
            Adaptation::Paper { diameter } | Adaptation::Fit { diameter } => Some(diameter),
        }
    }

    /// The map T for an orbit bounded by `bound`, with its constants folded.
    pub fn transform(&self, bound: BoundingCircle) -> VicinityTransform {
        let affine = match self.adaptation {
            Adaptation::None => Affine {
                scale_x: 1.0,
                scale_y: 1.0,
                shift_x: 0.0,
                shift_y: 0.0,
                kind: AffineKind::Identity,
            },
            Adaptation::Paper { diameter } => Affine {
                scale_x: 0.3225 * diameter,
                scale_y: 1.0,
                shift_x: 0.0875 * diameter,
                shift_y: 0.0,
                kind: AffineKind::Paper,
            },
            Adaptation::Fit { diameter } => {
                let s = diameter / (2.0 * bound.radius);
                Affine {
                    scale_x: s,
                    scale_y: s,
                    shift_x: bound.center.x,
                    shift_y: bound.center.y,
                    kind: AffineKind::Fit,
                }
            }
        };
        VicinityTransform {
            affine,
            orientation: self.orientation,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum AffineKind {
    Identity,
    Paper,
    Fit,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Affine {
    scale_x: f64,
    scale_y: f64,
    shift_x: f64,
    shift_y: f64,
    kind: AffineKind,
}

/// A computation over many offsets, given [`VicinityTransform::offset_in_world`]
/// as a function of the state and the sample's unit tangent specialised to
/// one adaptation and orientation ([`VicinityTransform::specialised`]).
pub(crate) trait OffsetKernel {
    /// What the computation returns.
    type Output;
    /// Runs the computation with `offset`.
    fn run(self, offset: impl Fn(HenonState, Vector2<f64>) -> Vector2<f64> + Copy) -> Self::Output;
}

/// The vicinity map T with its constants folded, ready for the planner's hot
/// loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VicinityTransform {
    affine: Affine,
    orientation: Orientation,
}

impl VicinityTransform {
    /// `T(h)` in the mobile frame, metres. Evaluation order (part of the
    /// numerical contract): `none` returns `h`; `paper` computes
    /// `(0.3225 * d) * x + (0.0875 * d)` and keeps `y`; `fit` computes
    /// `s * (x - c.x)` and `s * (y - c.y)` with `s = d / (2.0 * r)`.
    #[inline(always)]
    pub fn offset_in_mobile_frame(&self, h: HenonState) -> Vector2<f64> {
        self.mobile_as(self.affine.kind, h)
    }

    /// The offset in the world frame: the mobile-frame offset, rotated by the
    /// contour tangent `(t_x, t_y)` when the orientation is `tangent`
    /// (`(t_x·o_x − t_y·o_y, t_y·o_x + t_x·o_y)`).
    #[inline(always)]
    pub fn offset_in_world(&self, h: HenonState, tangent: Vector2<f64>) -> Vector2<f64> {
        self.world_as(self.affine.kind, self.orientation, h, tangent)
    }

    /// Runs `kernel` with [`VicinityTransform::offset_in_world`] for this
    /// transform's adaptation and orientation known at compile time, so
    /// that a loop over many waypoints carries no test of either: the
    /// offsets are the same operations, bit for bit.
    #[inline(always)]
    pub(crate) fn specialised<K: OffsetKernel>(&self, kernel: K) -> K::Output {
        use AffineKind::{Fit, Identity, Paper};
        use Orientation::{Fixed, Tangent};
        let t = *self;
        match (self.affine.kind, self.orientation) {
            (Identity, Fixed) => kernel.run(move |h, c| t.world_as(Identity, Fixed, h, c)),
            (Identity, Tangent) => kernel.run(move |h, c| t.world_as(Identity, Tangent, h, c)),
            (Paper, Fixed) => kernel.run(move |h, c| t.world_as(Paper, Fixed, h, c)),
            (Paper, Tangent) => kernel.run(move |h, c| t.world_as(Paper, Tangent, h, c)),
            (Fit, Fixed) => kernel.run(move |h, c| t.world_as(Fit, Fixed, h, c)),
            (Fit, Tangent) => kernel.run(move |h, c| t.world_as(Fit, Tangent, h, c)),
        }
    }

    /// [`VicinityTransform::offset_in_mobile_frame`] as if the adaptation
    /// were `kind`.
    #[inline(always)]
    fn mobile_as(&self, kind: AffineKind, h: HenonState) -> Vector2<f64> {
        let a = &self.affine;
        match kind {
            AffineKind::Identity => Vector2::new(h.x, h.y),
            AffineKind::Paper => Vector2::new(a.scale_x * h.x + a.shift_x, h.y),
            AffineKind::Fit => {
                Vector2::new(a.scale_x * (h.x - a.shift_x), a.scale_y * (h.y - a.shift_y))
            }
        }
    }

    /// [`VicinityTransform::offset_in_world`] as if the adaptation were
    /// `kind` and the orientation `orientation`.
    #[inline(always)]
    fn world_as(
        &self,
        kind: AffineKind,
        orientation: Orientation,
        h: HenonState,
        tangent: Vector2<f64>,
    ) -> Vector2<f64> {
        let o = self.mobile_as(kind, h);
        match orientation {
            Orientation::Fixed => o,
            Orientation::Tangent => Vector2::new(
                tangent.x * o.x - tangent.y * o.y,
                tangent.y * o.x + tangent.x * o.y,
            ),
        }
    }

    /// The inverse of [`VicinityTransform::offset_in_world`]: the Hénon
    /// state whose world-frame offset at a sample with unit `tangent` is
    /// `offset`, so that `h = T⁻¹(W_n − C[n mod p])` recovers the state
    /// behind a waypoint (eq. 13 read backwards). The rotation of `tangent`
    /// orientation is undone first (`(t_x·o_x + t_y·o_y, t_x·o_y − t_y·o_x)`),
    /// then the affine map of eq. (10): `none` returns the offset, `paper`
    /// `((o_x − 0.0875·d) / (0.3225·d), o_y)`, `fit` `o / s + c`.
    ///
    /// Exact up to rounding: the round trip through `offset_in_world` is off
    /// by a few units in the last place of the offset, divided by the scale
    /// (for `fit`, `s = d / (2r)`). A waypoint far from the origin carries
    /// fewer bits of its offset, so the state it gives is correspondingly
    /// coarser (about `ulp(|W|) / s`).
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Vector2;
    /// use patrol_core::{Adaptation, HenonState, Orientation, Vicinity, trapping};
    /// let (center, radius) = trapping::enclosing_circle();
    /// let bound = patrol_core::BoundingCircle { center, radius };
    /// let t = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Tangent)
    ///     .unwrap()
    ///     .transform(bound);
    /// let tangent = Vector2::new(0.6, 0.8);
    /// let h = HenonState::new(0.631, -0.187);
    /// let back = t.state_from_offset_in_world(t.offset_in_world(h, tangent), tangent);
    /// assert!((back.x - h.x).abs() < 1e-15 && (back.y - h.y).abs() < 1e-15);
    /// ```
    #[inline]
    pub fn state_from_offset_in_world(
        &self,
        offset: Vector2<f64>,
        tangent: Vector2<f64>,
    ) -> HenonState {
        let o = match self.orientation {
            Orientation::Fixed => offset,
            Orientation::Tangent => Vector2::new(
                tangent.x * offset.x + tangent.y * offset.y,
                tangent.x * offset.y - tangent.y * offset.x,
            ),
        };
        let a = &self.affine;
        match a.kind {
            AffineKind::Identity => HenonState::new(o.x, o.y),
            AffineKind::Paper => HenonState::new((o.x - a.shift_x) / a.scale_x, o.y),
            AffineKind::Fit => {
                HenonState::new(o.x / a.scale_x + a.shift_x, o.y / a.scale_y + a.shift_y)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trapping;
    use approx::assert_relative_eq;

    fn omega_bound() -> BoundingCircle {
        let (center, radius) = trapping::enclosing_circle();
        BoundingCircle { center, radius }
    }

    #[test]
    fn fit_maps_omega_into_the_vicinity() {
        let d = 1.6;
        let t = Vicinity::new(Adaptation::Fit { diameter: d }, Orientation::Fixed)
            .unwrap()
            .transform(omega_bound());
        for v in trapping::OMEGA_VERTICES {
            assert!(t.offset_in_mobile_frame(v).norm() <= d / 2.0 * (1.0 + 1e-12));
        }
        // A and B, on the enclosing circle, land on the vicinity's rim.
        assert_relative_eq!(
            t.offset_in_mobile_frame(trapping::OMEGA_VERTICES[0]).norm(),
            d / 2.0,
            epsilon = 1e-12
        );
    }

    #[test]
    fn paper_adaptation_is_eq_10() {
        let t = Vicinity::new(Adaptation::Paper { diameter: 2.0 }, Orientation::Fixed)
            .unwrap()
            .transform(omega_bound());
        let o = t.offset_in_mobile_frame(HenonState::new(1.0, 0.25));
        assert_relative_eq!(o.x, 0.645 + 0.175, epsilon = 1e-15);
        assert_eq!(o.y, 0.25);
    }

    #[test]
    fn tangent_orientation_rotates_without_scaling() {
        let t = Vicinity::new(Adaptation::None, Orientation::Tangent)
            .unwrap()
            .transform(omega_bound());
        let up = Vector2::new(0.0, 1.0);
        let o = t.offset_in_world(HenonState::new(1.0, 0.5), up);
        assert_relative_eq!(o.x, -0.5);
        assert_relative_eq!(o.y, 1.0);
    }

    #[test]
    fn state_from_offset_inverts_every_adaptation_and_orientation() {
        let adaptations = [
            Adaptation::None,
            Adaptation::Paper { diameter: 1.6 },
            Adaptation::Fit { diameter: 1.6 },
            Adaptation::Fit { diameter: 250.0 },
        ];
        let tangents = [
            Vector2::new(1.0, 0.0),
            Vector2::new(0.0, -1.0),
            Vector2::new(0.6, 0.8),
            Vector2::new(-0.8, 0.6),
        ];
        let states = [
            HenonState::new(0.631_354_7, -0.187_2),
            HenonState::new(-1.284_1, 0.383_9),
            HenonState::new(1e-3, 2.5e-4),
        ];
        for adaptation in adaptations {
            for orientation in [Orientation::Fixed, Orientation::Tangent] {
                let t = Vicinity::new(adaptation, orientation)
                    .unwrap()
                    .transform(omega_bound());
                for tangent in tangents {
                    for h in states {
                        let offset = t.offset_in_world(h, tangent);
                        let back = t.state_from_offset_in_world(offset, tangent);
                        // A few ulps of the offset, divided by the scale.
                        assert_relative_eq!(back.x, h.x, epsilon = 1e-14);
                        assert_relative_eq!(back.y, h.y, epsilon = 1e-14);
                    }
                }
            }
        }
        // Fixed orientation ignores the tangent, as `offset_in_world` does.
        let t = Vicinity::new(Adaptation::Fit { diameter: 1.6 }, Orientation::Fixed)
            .unwrap()
            .transform(omega_bound());
        let o = Vector2::new(0.25, -0.5);
        assert_eq!(
            t.state_from_offset_in_world(o, Vector2::new(1.0, 0.0)),
            t.state_from_offset_in_world(o, Vector2::new(0.0, 1.0))
        );
        // The identity inverts exactly.
        let none = Vicinity::NONE.transform(omega_bound());
        assert_eq!(
            none.state_from_offset_in_world(o, Vector2::new(1.0, 0.0)),
            HenonState::new(0.25, -0.5)
        );
    }

    #[test]
    fn bad_diameters_are_refused() {
        for d in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e7] {
            assert!(Vicinity::new(Adaptation::Paper { diameter: d }, Orientation::Fixed).is_err());
            assert!(Vicinity::new(Adaptation::Fit { diameter: d }, Orientation::Tangent).is_err());
        }
    }
}

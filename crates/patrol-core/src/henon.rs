//! The Hénon map, eq. (1) of the paper (Hénon 1976).
//!
//! `x' = y + 1 − a·x²`, `y' = b·x`, evaluated in IEEE binary64 in exactly the
//! order fixed by the numerical contract: `x' = (y + 1.0) - (a * x) * x`,
//! `y' = b * x`, never with a fused multiply-add. Allies who know the seed
//! reproduce every iterate bit for bit on any platform.

use crate::error::ChaosError;

/// Parameters `(a, b)` of the Hénon map.
///
/// The classical values `a = 1.4`, `b = 0.3` (the paper's, and the defaults)
/// give the strange attractor with Lyapunov exponents ≈ (0.4192, −1.6232).
/// Other values are accepted when finite and within ±[`HenonParams::MAX_ABS`];
/// whether their orbits stay bounded and chaotic is checked per seed by
/// [`crate::ChaosSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HenonParams {
    /// Nonlinearity `a` (dimensionless). Default 1.4. For `b = 0.3` the orbit
    /// escapes to infinity for `a` above about 1.43.
    pub a: f64,
    /// Contraction `b` (dimensionless); the map shrinks areas by `|b|` per
    /// step. Default 0.3. `b = 0` makes the map non-invertible.
    pub b: f64,
}

impl HenonParams {
    /// The classical parameters `a = 1.4`, `b = 0.3`.
    pub const CLASSICAL: Self = Self { a: 1.4, b: 0.3 };

    /// Largest accepted `|a|` and `|b|`: beyond it every orbit escapes at once.
    pub const MAX_ABS: f64 = 10.0;

    /// Validated parameters.
    ///
    /// # Errors
    /// [`ChaosError::InvalidParameter`] when `a` or `b` is not finite or its
    /// magnitude exceeds [`HenonParams::MAX_ABS`].
    ///
    /// # Examples
    /// ```
    /// use patrol_core::HenonParams;
    /// assert!(HenonParams::new(1.4, 0.3).unwrap().is_classical());
    /// assert!(HenonParams::new(f64::NAN, 0.3).is_err());
    /// ```
    pub fn new(a: f64, b: f64) -> Result<Self, ChaosError> {
        for (name, value) in [("a", a), ("b", b)] {
            if !value.is_finite() || value.abs() > Self::MAX_ABS {
                return Err(ChaosError::InvalidParameter {
                    name,
                    value,
                    allowed: "a finite number in [-10, 10]",
                });
            }
        }
        Ok(Self { a, b })
    }

    /// Whether these are exactly the classical `(1.4, 0.3)`, for which the
    /// trapping region Ω of [`crate::trapping`] is proven.
    pub fn is_classical(&self) -> bool {
        self.a == 1.4 && self.b == 0.3
    }

    /// One step of eq. (1), in the contract's evaluation order.
    ///
    /// # Examples
    /// ```
    /// use patrol_core::{HenonParams, HenonState};
    /// let next = HenonParams::CLASSICAL.step(HenonState::new(0.0, 0.0));
    /// assert_eq!((next.x, next.y), (1.0, 0.0));
    /// ```
    #[inline(always)]
    pub fn step(&self, h: HenonState) -> HenonState {
        HenonState {
            x: (h.y + 1.0) - (self.a * h.x) * h.x,
            y: self.b * h.x,
        }
    }

    /// The Jacobian of eq. (1) at `h`, row-major: `[[-2·a·x, 1], [b, 0]]`.
    /// Its determinant is `-b`, so the exponents sum to `ln |b|`.
    #[inline(always)]
    pub fn jacobian(&self, h: HenonState) -> [[f64; 2]; 2] {
        [[-2.0 * self.a * h.x, 1.0], [self.b, 0.0]]
    }

    /// The orbit `h_1, h_2, …` of `seed` (the seed itself is not yielded).
    ///
    /// # Examples
    /// ```
    /// use patrol_core::{HenonParams, HenonState};
    /// let first: Vec<_> = HenonParams::CLASSICAL
    ///     .orbit(HenonState::new(0.0, 0.0))
    ///     .take(2)
    ///     .collect();
    /// assert_eq!(first[1], HenonState::new(-0.3999999999999999, 0.3));
    /// ```
    pub fn orbit(&self, seed: HenonState) -> Orbit {
        Orbit {
            params: *self,
            state: seed,
        }
    }
}

impl Default for HenonParams {
    fn default() -> Self {
        Self::CLASSICAL
    }
}

/// A state `(x, y)` of the Hénon map, in the mobile frame's coordinates
/// (dimensionless before vicinity adaptation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HenonState {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
}

impl HenonState {
    /// A state from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Whether both coordinates are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

/// An endless iterator over the orbit of a seed: `h_1 = H(h_0)`, `h_2`, …
///
/// It never ends by itself; an orbit that escapes eventually yields
/// infinities, which [`crate::ChaosSpec::new`] rules out before planning.
#[derive(Debug, Clone)]
pub struct Orbit {
    params: HenonParams,
    state: HenonState,
}

impl Orbit {
    /// The last state yielded (the seed before the first call).
    pub fn state(&self) -> HenonState {
        self.state
    }
}

impl Iterator for Orbit {
    type Item = HenonState;

    #[inline]
    fn next(&mut self) -> Option<HenonState> {
        self.state = self.params.step(self.state);
        Some(self.state)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (usize::MAX, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_follows_the_contract_order() {
        let p = HenonParams::CLASSICAL;
        let h = HenonState::new(0.1, 0.1);
        let next = p.step(h);
        assert_eq!(
            next.x.to_bits(),
            ((0.1f64 + 1.0) - (1.4f64 * 0.1) * 0.1).to_bits()
        );
        assert_eq!(next.y.to_bits(), (0.3f64 * 0.1).to_bits());
    }

    #[test]
    fn invalid_parameters_are_named() {
        let err = HenonParams::new(1.4, f64::INFINITY).unwrap_err();
        assert!(matches!(
            err,
            ChaosError::InvalidParameter { name: "b", .. }
        ));
        let err = HenonParams::new(11.0, 0.3).unwrap_err();
        assert!(matches!(
            err,
            ChaosError::InvalidParameter { name: "a", .. }
        ));
    }

    #[test]
    fn orbit_matches_repeated_steps() {
        let p = HenonParams::CLASSICAL;
        let mut h = HenonState::new(0.1, 0.1);
        for from_iter in p.orbit(HenonState::new(0.1, 0.1)).take(100) {
            h = p.step(h);
            assert_eq!(from_iter, h);
        }
    }

    #[test]
    fn jacobian_determinant_is_minus_b() {
        let p = HenonParams::CLASSICAL;
        let j = p.jacobian(HenonState::new(0.37, -0.2));
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        approx::assert_relative_eq!(det, -0.3);
    }
}

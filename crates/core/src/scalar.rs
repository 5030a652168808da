//! The number types the equations are written over.
//!
//! Each right-hand side (the gear's structure in [`crate::model`], each tyre's load law)
//! is written once, generic over a [`Scalar`]. With `f64` it is the integrator's
//! derivative, operation for operation what a hand-written `f64` function would do (the
//! derivative closures of [`Scalar::apply`] are never called and vanish when inlined).
//! With a dual number it gives exact derivatives of the same equations (forward-mode
//! automatic differentiation): [`Dual64`] a directional derivative, so a Jacobian column
//! per evaluation; [`HyperHyperDual64`] the first, second and third mixed derivatives
//! along three directions, which are the multilinear forms the criticality of a Hopf
//! point needs. Both come from `num-dual`; the transcendental functions go through
//! [`Scalar::apply`] with `libm`'s values, so derivatives round the same on every platform
//! as the values do.

pub use num_dual::{Dual64, HyperHyperDual64};
use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number, or a real number carrying derivatives.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A number without derivatives.
    fn constant(value: f64) -> Self;

    /// The value, without its derivatives: for branch decisions (which side of a kink).
    fn re(self) -> f64;

    /// g(self), for g given by its value and, at a point, its first three derivatives.
    fn apply(self, value: impl Fn(f64) -> f64, derivatives: impl Fn(f64) -> [f64; 3]) -> Self;

    fn sin(self) -> Self {
        self.apply(libm::sin, |x| {
            let (s, c) = (libm::sin(x), libm::cos(x));
            [c, -s, -c]
        })
    }

    fn cos(self) -> Self {
        self.apply(libm::cos, |x| {
            let (s, c) = (libm::sin(x), libm::cos(x));
            [-s, -c, s]
        })
    }

    fn atan(self) -> Self {
        self.apply(libm::atan, |z| {
            let q = 1.0 / (1.0 + z * z);
            [q, -2.0 * z * q * q, (6.0 * z * z - 2.0) * q * q * q]
        })
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn constant(value: f64) -> Self {
        value
    }

    #[inline(always)]
    fn re(self) -> f64 {
        self
    }

    #[inline(always)]
    fn apply(self, value: impl Fn(f64) -> f64, _: impl Fn(f64) -> [f64; 3]) -> Self {
        value(self)
    }
}

impl Scalar for Dual64 {
    fn constant(value: f64) -> Self {
        Dual64::from_re(value)
    }

    fn re(self) -> f64 {
        self.re
    }

    fn apply(self, value: impl Fn(f64) -> f64, derivatives: impl Fn(f64) -> [f64; 3]) -> Self {
        Dual64::new(value(self.re), derivatives(self.re)[0] * self.eps)
    }
}

impl Scalar for HyperHyperDual64 {
    fn constant(value: f64) -> Self {
        HyperHyperDual64::from_re(value)
    }

    fn re(self) -> f64 {
        self.re
    }

    fn apply(self, value: impl Fn(f64) -> f64, derivatives: impl Fn(f64) -> [f64; 3]) -> Self {
        // Faà di Bruno to third order, for mixed partials along three directions.
        let [g1, g2, g3] = derivatives(self.re);
        let x = self;
        HyperHyperDual64::new(
            value(x.re),
            g1 * x.eps1,
            g1 * x.eps2,
            g1 * x.eps3,
            g1 * x.eps1eps2 + g2 * x.eps1 * x.eps2,
            g1 * x.eps1eps3 + g2 * x.eps1 * x.eps3,
            g1 * x.eps2eps3 + g2 * x.eps2 * x.eps3,
            g1 * x.eps1eps2eps3
                + g2 * (x.eps1 * x.eps2eps3 + x.eps2 * x.eps1eps3 + x.eps3 * x.eps1eps2)
                + g3 * x.eps1 * x.eps2 * x.eps3,
        )
    }
}

/// A hyper-hyper-dual number moving along directions `d1`, `d2`, `d3` from `value`
/// (each direction's weight on this variable).
pub fn seeded(value: f64, d1: f64, d2: f64, d3: f64) -> HyperHyperDual64 {
    HyperHyperDual64::new(value, d1, d2, d3, 0.0, 0.0, 0.0, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Derivatives of a composite function against its hand-differentiated form:
    /// f(x) = sin(atan(2x)·x) at x = 0.3.
    #[test]
    fn chain_rule_through_sin_and_atan_matches_hand_derivatives() {
        fn f<S: Scalar>(x: S) -> S {
            ((x * 2.0).atan() * x).sin()
        }
        let x = 0.3f64;
        // u = x·atan(2x); f = sin u.
        let at = libm::atan(2.0 * x);
        let q = 1.0 / (1.0 + 4.0 * x * x);
        let u = x * at;
        let u1 = at + 2.0 * x * q;
        // d/dx (2x q) = 2q + 2x·(−8x q²) ; d/dx at = 2q
        let u2 = 2.0 * q + 2.0 * q - 16.0 * x * x * q * q;
        // d/dx of u2 = 4q − 16x²q²
        let dq = -8.0 * x * q * q;
        let u3 = 4.0 * dq - 32.0 * x * q * q - 16.0 * x * x * 2.0 * q * dq;
        let (s, c) = (libm::sin(u), libm::cos(u));
        let f1 = c * u1;
        let f2 = -s * u1 * u1 + c * u2;
        let f3 = -c * u1 * u1 * u1 - 3.0 * s * u1 * u2 + c * u3;

        let d = f(Dual64::new(x, 1.0));
        assert!((d.re - s).abs() < 1e-15);
        assert!((d.eps - f1).abs() < 1e-14, "{} vs {f1}", d.eps);
        let h = f(seeded(x, 1.0, 1.0, 1.0));
        assert!((h.eps1 - f1).abs() < 1e-14);
        assert!((h.eps1eps2 - f2).abs() < 1e-13, "{} vs {f2}", h.eps1eps2);
        assert!(
            (h.eps1eps2eps3 - f3).abs() < 1e-12,
            "{} vs {f3}",
            h.eps1eps2eps3
        );
        assert_eq!(f(x), s);
    }
}

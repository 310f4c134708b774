//! Second-order Taylor jets: a value with its first and second time derivatives, over any
//! [`Scalar`] (plain `f64`, or a forward-mode dual number [`crate::model::ad::Grad`] carrying
//! partial derivatives with respect to state and parameters).
//!
//! The controller of Section V needs φ̇ᵈ, φ̈ᵈ, θ̇ᵈ, θ̈ᵈ, the time derivatives of the desired
//! roll and pitch that the position loop produces through `arcsin`/`arctan`. We obtain them
//! exactly along the flown trajectory by propagating jets `(f, ḟ, f̈)` through those closed
//! forms (forward-mode automatic differentiation in time), instead of finite differences or a
//! command filter. All transcendental functions come from `libm`, so native and WebAssembly
//! builds produce the same bits. Square roots use `f64::sqrt`: IEEE 754 requires it to be
//! correctly rounded, so it is bit-identical everywhere, and it compiles to the hardware
//! instruction on both targets (libm's `sqrt` is a slow software routine on stable wasm32).
//!
//! Every operation is written so that with `S = f64` it performs exactly the floating-point
//! operations of the original `f64` code (the same operands in the same order; a product
//! `c · x` with a constant written `x * c`, which IEEE multiplication makes identical).

use core::ops::{Add, Div, Mul, Neg, Sub};

/// A real number type the controller can be evaluated in.
pub trait Scalar:
    Copy
    + core::fmt::Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    /// A constant.
    fn cst(v: f64) -> Self;
    /// Its value.
    fn val(self) -> f64;
    /// `(sin, cos)`.
    fn sin_cos(self) -> (Self, Self);
    /// Square root.
    fn sqrt(self) -> Self;
    /// Arcsine.
    fn asin(self) -> Self;
    /// Arctangent.
    fn atan(self) -> Self;
}

impl Scalar for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn val(self) -> f64 {
        self
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn asin(self) -> Self {
        libm::asin(self)
    }
    #[inline]
    fn atan(self) -> Self {
        libm::atan(self)
    }
}

/// `(v, d1, d2)` = value, first and second time derivative of a scalar signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet<S = f64> {
    /// Value.
    pub v: S,
    /// First time derivative.
    pub d1: S,
    /// Second time derivative.
    pub d2: S,
}

impl<S: Scalar> Jet<S> {
    /// A jet from its three coefficients.
    pub const fn new(v: S, d1: S, d2: S) -> Self {
        Self { v, d1, d2 }
    }

    /// A constant signal.
    pub fn constant(v: S) -> Self {
        Self {
            v,
            d1: S::cst(0.0),
            d2: S::cst(0.0),
        }
    }

    /// Applies a scalar function given its value and first two derivatives at `self.v`
    /// (Faà di Bruno to second order: `(f∘g)'' = f''·g'² + f'·g''`).
    #[inline]
    fn chain(self, f0: S, f1: S, f2: S) -> Self {
        Self {
            v: f0,
            d1: f1 * self.d1,
            d2: f2 * self.d1 * self.d1 + f1 * self.d2,
        }
    }

    /// `(sin, cos)` of the jet.
    #[inline]
    pub fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        self.sin_cos_of(s, c)
    }

    /// `(sin, cos)` of the jet given `s`, `c` = sin and cos of its value.
    #[inline]
    pub fn sin_cos_of(self, s: S, c: S) -> (Self, Self) {
        (self.chain(s, c, -s), self.chain(c, -s, -c))
    }

    /// Square root; the value must be positive for finite derivatives.
    #[inline]
    pub fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        let r = S::cst(0.5) / s;
        let d1 = self.d1 * r;
        Self {
            v: s,
            d1,
            d2: (self.d2 - d1 * 2.0 * d1) * r,
        }
    }

    /// Arcsine; `|v| < 1` for finite derivatives.
    #[inline]
    pub fn asin(self) -> Self {
        let r = S::cst(1.0) / (S::cst(1.0) - self.v * self.v).sqrt();
        self.chain(self.v.asin(), r, self.v * r * r * r)
    }

    /// Arctangent.
    #[inline]
    pub fn atan(self) -> Self {
        let r = S::cst(1.0) / (self.v * self.v + 1.0);
        self.chain(self.v.atan(), r, self.v * (-2.0) * r * r)
    }

    /// Square of the jet.
    #[inline]
    pub fn sq(self) -> Self {
        self * self
    }
}

/// `(v, d)` = value and first time derivative (the thrust direction needs no more).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<S = f64> {
    /// Value.
    pub v: S,
    /// First time derivative.
    pub d: S,
}

impl<S: Scalar> Dual<S> {
    /// A dual number from value and derivative.
    pub const fn new(v: S, d: S) -> Self {
        Self { v, d }
    }

    /// `(sin, cos)`.
    #[inline]
    pub fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        self.sin_cos_of(s, c)
    }

    /// `(sin, cos)` given `s`, `c` = sin and cos of the value.
    #[inline]
    pub fn sin_cos_of(self, s: S, c: S) -> (Self, Self) {
        (Self::new(s, c * self.d), Self::new(c, -s * self.d))
    }
}

impl<S: Scalar> Add for Dual<S> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.v + o.v, self.d + o.d)
    }
}

impl<S: Scalar> Sub for Dual<S> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.v - o.v, self.d - o.d)
    }
}

impl<S: Scalar> Mul for Dual<S> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
}

impl<S: Scalar> Add for Jet<S> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.v + o.v, self.d1 + o.d1, self.d2 + o.d2)
    }
}

impl<S: Scalar> Add<f64> for Jet<S> {
    type Output = Self;
    #[inline]
    fn add(self, o: f64) -> Self {
        Self::new(self.v + o, self.d1, self.d2)
    }
}

impl<S: Scalar> Sub for Jet<S> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.v - o.v, self.d1 - o.d1, self.d2 - o.d2)
    }
}

impl<S: Scalar> Neg for Jet<S> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.v, -self.d1, -self.d2)
    }
}

impl<S: Scalar> Mul for Jet<S> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.v * o.v,
            self.d1 * o.v + self.v * o.d1,
            self.d2 * o.v + self.d1 * 2.0 * o.d1 + self.v * o.d2,
        )
    }
}

impl<S: Scalar> Mul<f64> for Jet<S> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        Self::new(self.v * o, self.d1 * o, self.d2 * o)
    }
}

impl<S: Scalar> Div for Jet<S> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let r = S::cst(1.0) / o.v;
        let v = self.v * r;
        let d1 = (self.d1 - v * o.d1) * r;
        let d2 = (self.d2 - d1 * 2.0 * o.d1 - v * o.d2) * r;
        Self::new(v, d1, d2)
    }
}

// Reference values in tests may use the platform's math library.
#[cfg(test)]
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    /// A signal with known derivatives: g(t) = 0.3 + 0.4 sin(1.7 t).
    fn g(t: f64) -> Jet {
        Jet::new(
            0.3 + 0.4 * (1.7 * t).sin(),
            0.4 * 1.7 * (1.7 * t).cos(),
            -0.4 * 1.7 * 1.7 * (1.7 * t).sin(),
        )
    }

    /// The composite used by the controller's shape, evaluated on plain floats.
    fn composite(x: f64) -> f64 {
        let y = 1.2 + 0.5 * x;
        ((x * y.sin()) / (x * x + y * y + 4.0).sqrt()).asin() + (x / y.cos()).atan()
    }

    fn composite_jet(x: Jet) -> Jet {
        let y = x * 0.5 + 1.2;
        let (s, c) = y.sin_cos();
        ((x * s) / (x.sq() + y.sq() + 4.0).sqrt()).asin() + (x / c).atan()
    }

    #[test]
    fn jet_derivatives_match_central_differences() {
        for &t in &[0.0, 0.4, 1.3, 2.9] {
            let f = |t: f64| composite(g(t).v);
            let h = 1e-4;
            let d1 = (f(t + h) - f(t - h)) / (2.0 * h);
            let d2 = (f(t + h) - 2.0 * f(t) + f(t - h)) / (h * h);
            let j = composite_jet(g(t));
            assert!((j.v - f(t)).abs() < 1e-14);
            assert!((j.d1 - d1).abs() < 1e-7, "d1 {} vs {}", j.d1, d1);
            assert!((j.d2 - d2).abs() < 1e-5, "d2 {} vs {}", j.d2, d2);
        }
    }
}

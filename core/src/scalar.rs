//! [`Real<D>`]: the scalar that problem-file expressions are evaluated in.
//!
//! A problem file writes its Lagrangian, forces, costs and constraints as
//! ordinary Rust expressions such as `0.5 * m * l * l * qd.theta * qd.theta`.
//! The generated code evaluates those expressions with plain `f64` values, and
//! with num-dual numbers of several kinds to get exact derivatives. `Real<D>`
//! wraps any such number `D` so that the expressions read like the maths:
//! unlike a bare generic dual type it can stand on the right of an `f64`
//! (`0.5 * x`), it implements the `nalgebra` scalar traits (so `Matrix3<Real<D>>`
//! products work), and it exposes the elementary functions as methods.
//!
//! What does not live here: which derivatives are taken and how (see
//! [`crate::jet`]).

use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use num_dual::DualNum;

/// A number type the expressions of a problem file can be evaluated in:
/// `f64` itself or any num-dual number over `f64`.
pub trait Dual: DualNum<Primitive = f64> + Copy + Send + Sync {}
impl<T: DualNum<Primitive = f64> + Copy + Send + Sync> Dual for T {}

/// A real number carrying exact derivatives of kind `D` (plain `f64` for values only).
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
#[repr(transparent)]
pub struct Real<D>(pub D);

impl<D: Dual> Real<D> {
    /// A constant (all derivative parts zero).
    #[inline]
    pub fn constant(x: f64) -> Self {
        Real(D::from(x))
    }
    /// The value, without derivatives.
    #[inline]
    pub fn re(&self) -> f64 {
        self.0.re()
    }
    /// Sine.
    #[inline]
    pub fn sin(self) -> Self {
        Real(self.0.sin())
    }
    /// Cosine.
    #[inline]
    pub fn cos(self) -> Self {
        Real(self.0.cos())
    }
    /// Sine and cosine together.
    #[inline]
    pub fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.0.sin_cos();
        (Real(s), Real(c))
    }
    /// Tangent.
    #[inline]
    pub fn tan(self) -> Self {
        Real(self.0.tan())
    }
    /// Arcsine.
    #[inline]
    pub fn asin(self) -> Self {
        Real(self.0.asin())
    }
    /// Arccosine.
    #[inline]
    pub fn acos(self) -> Self {
        Real(self.0.acos())
    }
    /// Arctangent.
    #[inline]
    pub fn atan(self) -> Self {
        Real(self.0.atan())
    }
    /// Four-quadrant arctangent of `self / other`.
    #[inline]
    pub fn atan2(self, other: Self) -> Self {
        Real(self.0.atan2(other.0))
    }
    /// Hyperbolic sine.
    #[inline]
    pub fn sinh(self) -> Self {
        Real(self.0.sinh())
    }
    /// Hyperbolic cosine.
    #[inline]
    pub fn cosh(self) -> Self {
        Real(self.0.cosh())
    }
    /// Hyperbolic tangent.
    #[inline]
    pub fn tanh(self) -> Self {
        Real(self.0.tanh())
    }
    /// Exponential.
    #[inline]
    pub fn exp(self) -> Self {
        Real(self.0.exp())
    }
    /// Natural logarithm.
    #[inline]
    pub fn ln(self) -> Self {
        Real(self.0.ln())
    }
    /// Square root.
    #[inline]
    pub fn sqrt(self) -> Self {
        Real(self.0.sqrt())
    }
    /// Cube root.
    #[inline]
    pub fn cbrt(self) -> Self {
        Real(self.0.cbrt())
    }
    /// Integer power.
    #[inline]
    pub fn powi(self, n: i32) -> Self {
        Real(self.0.powi(n))
    }
    /// Real power with a constant exponent.
    #[inline]
    pub fn powf(self, n: f64) -> Self {
        Real(self.0.powf(n))
    }
    /// `self * self`.
    #[inline]
    pub fn square(self) -> Self {
        self * self
    }
    /// Reciprocal `1 / self`.
    #[inline]
    pub fn recip(self) -> Self {
        Real(self.0.recip())
    }
    /// Absolute value (not differentiable at 0).
    #[inline]
    pub fn abs(self) -> Self {
        Real(num_traits::Signed::abs(&self.0))
    }
    /// `sqrt(self² + other²)`.
    #[inline]
    pub fn hypot(self, other: Self) -> Self {
        (self * self + other * other).sqrt()
    }
}

impl<D: Dual> From<f64> for Real<D> {
    #[inline]
    fn from(x: f64) -> Self {
        Real::constant(x)
    }
}

impl<D: Dual> PartialEq<f64> for Real<D> {
    #[inline]
    fn eq(&self, other: &f64) -> bool {
        self.re() == *other
    }
}

impl<D: Dual> PartialOrd<f64> for Real<D> {
    #[inline]
    fn partial_cmp(&self, other: &f64) -> Option<std::cmp::Ordering> {
        self.re().partial_cmp(other)
    }
}

impl<D: Dual> fmt::Display for Real<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

macro_rules! binary_ops {
    ($($trait:ident $method:ident $assign_trait:ident $assign_method:ident $op:tt;)*) => {$(
        impl<D: Dual> $trait for Real<D> {
            type Output = Real<D>;
            #[inline]
            fn $method(self, rhs: Real<D>) -> Real<D> {
                Real(self.0 $op rhs.0)
            }
        }
        impl<D: Dual> $trait<f64> for Real<D> {
            type Output = Real<D>;
            #[inline]
            fn $method(self, rhs: f64) -> Real<D> {
                Real(self.0 $op rhs)
            }
        }
        impl<D: Dual> $trait<Real<D>> for f64 {
            type Output = Real<D>;
            #[inline]
            fn $method(self, rhs: Real<D>) -> Real<D> {
                Real(D::from(self) $op rhs.0)
            }
        }
        impl<D: Dual> $assign_trait for Real<D> {
            #[inline]
            fn $assign_method(&mut self, rhs: Real<D>) {
                *self = *self $op rhs;
            }
        }
        impl<D: Dual> $assign_trait<f64> for Real<D> {
            #[inline]
            fn $assign_method(&mut self, rhs: f64) {
                *self = *self $op rhs;
            }
        }
    )*};
}

binary_ops! {
    Add add AddAssign add_assign +;
    Sub sub SubAssign sub_assign -;
    Mul mul MulAssign mul_assign *;
    Div div DivAssign div_assign /;
}

impl<D: Dual> Neg for Real<D> {
    type Output = Real<D>;
    #[inline]
    fn neg(self) -> Real<D> {
        Real(-self.0)
    }
}

impl<D: Dual> Sum for Real<D> {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Real::constant(0.0), |a, b| a + b)
    }
}

impl<D: Dual> Product for Real<D> {
    fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Real::constant(1.0), |a, b| a * b)
    }
}

impl<D: Dual> num_traits::Zero for Real<D> {
    #[inline]
    fn zero() -> Self {
        Real::constant(0.0)
    }
    #[inline]
    fn is_zero(&self) -> bool {
        self.re() == 0.0
    }
}

impl<D: Dual> num_traits::One for Real<D> {
    #[inline]
    fn one() -> Self {
        Real::constant(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};
    use num_dual::Dual64;

    #[test]
    fn literals_stand_on_either_side() {
        let x = Real(Dual64::from_re(2.0).derivative());
        let y = 0.5 * x * x + x / 4.0 - 1.0;
        assert_eq!(y.re(), 0.5 * 4.0 + 0.5 - 1.0);
        assert_eq!(y.0.eps, 2.0 + 0.25);
    }

    #[test]
    fn nalgebra_products_carry_derivatives() {
        let t = Real(Dual64::from_re(0.3).derivative());
        let (s, c) = t.sin_cos();
        let r = Matrix2::new(c, -s, s, c);
        let v = r * Vector2::new(Real::constant(1.0), Real::constant(0.0));
        assert!((v[0].re() - 0.3f64.cos()).abs() < 1e-15);
        assert!((v[1].0.eps - 0.3f64.cos()).abs() < 1e-15);
    }
}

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

use crate::sym_dual::{Part, SymDual2};

/// A number type the expressions of a problem file can be evaluated in:
/// `f64` itself, any num-dual number over `f64`, or this crate's
/// [`SymDual2`]. The operations [`Real`] offers, and no more.
pub trait Dual:
    Copy
    + Send
    + Sync
    + fmt::Debug
    + fmt::Display
    + PartialEq
    + PartialOrd
    + From<f64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + 'static
{
    /// The value, without derivatives.
    fn re(&self) -> f64;
    /// `c + x`.
    #[inline]
    fn f64_add(c: f64, x: Self) -> Self {
        Self::from(c) + x
    }
    /// `c − x`.
    #[inline]
    fn f64_sub(c: f64, x: Self) -> Self {
        Self::from(c) - x
    }
    /// `c x`.
    #[inline]
    fn f64_mul(c: f64, x: Self) -> Self {
        Self::from(c) * x
    }
    /// `c / x`.
    #[inline]
    fn f64_div(c: f64, x: Self) -> Self {
        Self::from(c) / x
    }
    /// `½ (a + b)`, the symmetric part of a pair of matrix entries; exactly
    /// `a` when the two are the same number (bit for bit the same result).
    #[inline]
    fn symmetrized(a: Self, b: Self) -> Self {
        (a + b) * 0.5
    }
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Sine and cosine together.
    fn sin_cos(self) -> (Self, Self);
    /// Tangent.
    fn tan(self) -> Self;
    /// Arcsine.
    fn asin(self) -> Self;
    /// Arccosine.
    fn acos(self) -> Self;
    /// Arctangent.
    fn atan(self) -> Self;
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Hyperbolic sine.
    fn sinh(self) -> Self;
    /// Hyperbolic cosine.
    fn cosh(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Cube root.
    fn cbrt(self) -> Self;
    /// Integer power.
    fn powi(self, n: i32) -> Self;
    /// Real power with a constant exponent.
    fn powf(self, n: f64) -> Self;
    /// Reciprocal.
    fn recip(self) -> Self;
    /// Absolute value (`−self` at 0, as num-dual).
    fn abs(self) -> Self;
}

/// The unary functions of [`Dual`], each forwarded to `$via::f(&self)`.
macro_rules! forward_unary {
    ($via:ident: $($f:ident),*) => {$(
        #[inline]
        fn $f(self) -> Self {
            $via::$f(&self)
        }
    )*};
}

impl<T: DualNum<Primitive = f64> + Copy + Send + Sync> Dual for T {
    #[inline]
    fn re(&self) -> f64 {
        num_dual::DualStruct::re(self)
    }
    forward_unary!(DualNum: sin, cos, tan, asin, acos, atan, sinh, cosh, tanh, exp, ln, sqrt, cbrt, recip);
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        DualNum::sin_cos(&self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        DualNum::atan2(&self, x)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        DualNum::powi(&self, n)
    }
    #[inline]
    fn powf(self, n: f64) -> Self {
        DualNum::powf(&self, n)
    }
    #[inline]
    fn abs(self) -> Self {
        num_traits::Signed::abs(&self)
    }
}

/// `SymDual2` is not a num-dual number (the blanket impl above does not
/// reach it); its operations live in [`crate::sym_dual`].
impl<T: Part, const K: usize> Dual for SymDual2<T, K> {
    #[inline]
    fn re(&self) -> f64 {
        num_dual::DualStruct::re(&self.re)
    }
    #[inline]
    fn f64_add(c: f64, x: Self) -> Self {
        x + c
    }
    #[inline]
    fn f64_sub(c: f64, x: Self) -> Self {
        -x + c
    }
    #[inline]
    fn f64_mul(c: f64, x: Self) -> Self {
        x * c
    }
    #[inline]
    fn f64_div(c: f64, x: Self) -> Self {
        SymDual2::recip(&x) * c
    }
    /// The same number in every part (the mirrored entries of a symmetric
    /// matrix) is returned as it is, without the sum and the halving.
    #[inline]
    fn symmetrized(a: Self, b: Self) -> Self {
        if a == b { a } else { (a + b) * 0.5 }
    }
    forward_unary!(SymDual2: sin, cos, tan, asin, acos, atan, sinh, cosh, tanh, exp, ln, sqrt, cbrt, recip);
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        SymDual2::sin_cos(&self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        SymDual2::atan2(&self, &x)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        SymDual2::powi(&self, n)
    }
    #[inline]
    fn powf(self, n: f64) -> Self {
        SymDual2::powf(&self, n)
    }
    #[inline]
    fn abs(self) -> Self {
        SymDual2::abs(&self)
    }
}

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
        Dual::re(&self.0)
    }
    /// Sine.
    #[inline]
    pub fn sin(self) -> Self {
        Real(Dual::sin(self.0))
    }
    /// Cosine.
    #[inline]
    pub fn cos(self) -> Self {
        Real(Dual::cos(self.0))
    }
    /// Sine and cosine together.
    #[inline]
    pub fn sin_cos(self) -> (Self, Self) {
        let (s, c) = Dual::sin_cos(self.0);
        (Real(s), Real(c))
    }
    /// Tangent.
    #[inline]
    pub fn tan(self) -> Self {
        Real(Dual::tan(self.0))
    }
    /// Arcsine.
    #[inline]
    pub fn asin(self) -> Self {
        Real(Dual::asin(self.0))
    }
    /// Arccosine.
    #[inline]
    pub fn acos(self) -> Self {
        Real(Dual::acos(self.0))
    }
    /// Arctangent.
    #[inline]
    pub fn atan(self) -> Self {
        Real(Dual::atan(self.0))
    }
    /// Four-quadrant arctangent of `self / other`.
    #[inline]
    pub fn atan2(self, other: Self) -> Self {
        Real(Dual::atan2(self.0, other.0))
    }
    /// Hyperbolic sine.
    #[inline]
    pub fn sinh(self) -> Self {
        Real(Dual::sinh(self.0))
    }
    /// Hyperbolic cosine.
    #[inline]
    pub fn cosh(self) -> Self {
        Real(Dual::cosh(self.0))
    }
    /// Hyperbolic tangent.
    #[inline]
    pub fn tanh(self) -> Self {
        Real(Dual::tanh(self.0))
    }
    /// Exponential.
    #[inline]
    pub fn exp(self) -> Self {
        Real(Dual::exp(self.0))
    }
    /// Natural logarithm.
    #[inline]
    pub fn ln(self) -> Self {
        Real(Dual::ln(self.0))
    }
    /// Square root.
    #[inline]
    pub fn sqrt(self) -> Self {
        Real(Dual::sqrt(self.0))
    }
    /// Cube root.
    #[inline]
    pub fn cbrt(self) -> Self {
        Real(Dual::cbrt(self.0))
    }
    /// Integer power.
    #[inline]
    pub fn powi(self, n: i32) -> Self {
        Real(Dual::powi(self.0, n))
    }
    /// Real power with a constant exponent.
    #[inline]
    pub fn powf(self, n: f64) -> Self {
        Real(Dual::powf(self.0, n))
    }
    /// `self * self`.
    #[inline]
    pub fn square(self) -> Self {
        self * self
    }
    /// Reciprocal `1 / self`.
    #[inline]
    pub fn recip(self) -> Self {
        Real(Dual::recip(self.0))
    }
    /// Absolute value (not differentiable at 0).
    #[inline]
    pub fn abs(self) -> Self {
        Real(Dual::abs(self.0))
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
    ($($trait:ident $method:ident $assign_trait:ident $assign_method:ident $op:tt $left:ident;)*) => {$(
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
                Real(D::$left(self, rhs.0))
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
    Add add AddAssign add_assign + f64_add;
    Sub sub SubAssign sub_assign - f64_sub;
    Mul mul MulAssign mul_assign * f64_mul;
    Div div DivAssign div_assign / f64_div;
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

    /// The symmetric part of a pair: the pair's mean, and for the same
    /// hyper-dual number in every part exactly that number.
    #[test]
    fn symmetrized_is_the_mean_and_a_mirrored_pair_itself() {
        use crate::sym_dual::SymDual2;
        let (x, y) = (
            SymDual2::<Dual64, 2>::variable_along(0.3, 0.7, 0),
            SymDual2::<Dual64, 2>::variable_along(-1.1, 0.2, 1),
        );
        let p = x * y.sin() + y;
        let q = x * y.cos();
        assert_eq!(Dual::symmetrized(p, p), p);
        let mean = Dual::symmetrized(p, q);
        assert_eq!(mean, (p + q) * 0.5);
        assert!(mean != p && mean != q);
        // For num-dual's numbers (equal when their values are) and `f64`, the mean.
        let (a, b) = (Dual64::new(1.0, 2.0), Dual64::new(1.0, 4.0));
        assert_eq!(Dual::symmetrized(a, b).eps, 3.0);
        assert_eq!(Dual::symmetrized(0.25f64, 0.75), 0.5);
    }
}

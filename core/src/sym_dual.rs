//! [`SymDual2<T, K>`]: the number type of the second- and third-order kernels.
//!
//! A second-order dual number in `K` variables — value `f`, gradient `∇f`
//! and Hessian `∇²f` — whose parts are of type `T` ([`Part`]):
//!
//! - `T = f64`: the Hessian jets of [`crate::jet`] (`Order::Hessian`), in
//!   place of num-dual's `Dual2Vec<f64, K>`;
//! - `T = Dual64`, a first-order dual along a fixed direction `w`: seeding
//!   `x_i + ε w_i` makes the ε-part of the Hessian `∂²(∇f·w)/∂x²`, the
//!   contraction `D³f[w]` the exact Hessian of the NLP Lagrangian needs
//!   (the third-order kernels of [`crate::jet`]), in place of num-dual's
//!   `Dual2Vec<Dual64, K>`.
//!
//! Two differences from num-dual: the Hessian is symmetric, so only its
//! upper triangle (`a ≤ b`) is computed (the lower one stays zero), and the
//! parts are plain arrays, not optional matrices. Products, quotients and
//! the chain rule follow num-dual's formulas term by term, a part num-dual
//! leaves out being an exact zero here. On the fish strike's mass matrix
//! (`K = 3`) the rotations' congruences take 39 % fewer instructions than
//! num-dual's (BENCHMARKS.md, "Symmetric Hessians for the third-order
//! jets"); with `T = f64`, the fish's node cost jet (`K = 6`) takes 20 %
//! and its contracted force jet (`K = 3`) 17 % less time than in num-dual's
//! numbers (BENCHMARKS.md, "Second-order jets in SymDual2").
//!
//! The chain rule of a unary `g` needs `g(x)`, `g′(x)` and `g″(x)` as parts
//! (for `T = Dual64` their ε-parts then carry `g‴`):
//!
//! ```text
//! g(f)  = g(f),   ∇g(f) = g′(f) ∇f,   ∇²g(f) = g′(f) ∇²f + g″(f) ∇f ∇fᵀ
//! (f h) = f h,    ∇(f h) = h ∇f + f ∇h,
//! ∇²(f h) = h ∇²f + ∇f ∇hᵀ + ∇h ∇fᵀ + f ∇²h
//! ```
//!
//! Not here: which variables are seeded and how results are read (see
//! [`crate::jet`]); the [`crate::scalar::Dual`] trait it implements (see
//! [`crate::scalar`]).

use std::fmt;
use std::ops::{Add, Div, Mul, Neg, Sub};

use num_dual::{Dual64, DualNum};

/// The type of the parts of a [`SymDual2`]: `f64` or [`Dual64`].
pub trait Part: DualNum<Primitive = f64> + Copy + Send + Sync {
    /// Whether every component is exactly zero.
    fn is_zero_part(&self) -> bool;
    /// Whether every component is equal.
    fn same(&self, other: &Self) -> bool;
}

impl Part for f64 {
    #[inline]
    fn is_zero_part(&self) -> bool {
        *self == 0.0
    }
    #[inline]
    fn same(&self, other: &Self) -> bool {
        self == other
    }
}

impl Part for Dual64 {
    #[inline]
    fn is_zero_part(&self) -> bool {
        self.re == 0.0 && self.eps == 0.0
    }
    #[inline]
    fn same(&self, other: &Self) -> bool {
        self.re == other.re && self.eps == other.eps
    }
}

/// A second-order dual number in `K` variables with parts of type `T`, the
/// Hessian's upper triangle only (module header).
#[derive(Clone, Copy, Debug)]
pub struct SymDual2<T, const K: usize> {
    /// `f` (for `T = Dual64`, with `∇f·w` in its ε-part).
    pub re: T,
    /// `∂f/∂x_a`.
    pub grad: [T; K],
    /// `∂²f/∂x_a∂x_b` for `a ≤ b`; zero below the diagonal.
    pub hess: [[T; K]; K],
}

/// The zero part.
#[inline]
fn zero<T: Part>() -> T {
    T::from(0.0)
}

impl<const K: usize> SymDual2<f64, K> {
    /// Variable `a` of the `K`, at `x`: `∂/∂x_a = 1`.
    #[inline]
    pub fn variable(x: f64, a: usize) -> Self {
        let mut v = Self::from_re(x);
        v.grad[a] = 1.0;
        v
    }
}

impl<const K: usize> SymDual2<Dual64, K> {
    /// Variable `a` of the `K`, at `x` with direction component `w`: `x + ε w`, `∂/∂x_a = 1`.
    #[inline]
    pub fn variable_along(x: f64, w: f64, a: usize) -> Self {
        let mut v = Self::from_re(Dual64::new(x, w));
        v.grad[a] = Dual64::new(1.0, 0.0);
        v
    }
}

impl<T: Part, const K: usize> SymDual2<T, K> {
    /// A constant: `re` with no derivative parts.
    #[inline]
    pub fn from_re(re: T) -> Self {
        SymDual2 {
            re,
            grad: [zero(); K],
            hess: [[zero(); K]; K],
        }
    }

    /// `∂²f/∂x_a∂x_b` for any `a`, `b` (read from the upper triangle).
    #[inline]
    pub fn hessian(&self, a: usize, b: usize) -> T {
        self.hess[a.min(b)][a.max(b)]
    }

    /// Whether every part is exactly zero (an identically zero output looks so too).
    pub fn is_zero(&self) -> bool {
        self.re.is_zero_part()
            && self.grad.iter().all(Part::is_zero_part)
            && self.hess.iter().flatten().all(Part::is_zero_part)
    }

    /// `g(self)` from `g`, `g′` and `g″` at `self.re` (module header), in
    /// num-dual's order: `∇²f g′ + (∇f ∇fᵀ) g″`.
    #[inline]
    fn chain(&self, f0: T, f1: T, f2: T) -> Self {
        // Built entry by entry (`from_fn`), not zeroed and overwritten: the
        // compiler then stores each part once.
        SymDual2 {
            re: f0,
            grad: std::array::from_fn(|a| self.grad[a] * f1),
            hess: std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    if b >= a {
                        self.hess[a][b] * f1 + self.grad[a] * self.grad[b] * f2
                    } else {
                        zero()
                    }
                })
            }),
        }
    }

    /// Every part mapped by `f` (a linear map of the number).
    #[inline]
    fn map(&self, f: impl Fn(T) -> T) -> Self {
        SymDual2 {
            re: f(self.re),
            grad: std::array::from_fn(|a| f(self.grad[a])),
            hess: std::array::from_fn(|a| {
                std::array::from_fn(|b| if b >= a { f(self.hess[a][b]) } else { zero() })
            }),
        }
    }

    /// Parts combined pairwise by `f` (a linear map of two numbers).
    #[inline]
    fn zip(&self, other: &Self, f: impl Fn(T, T) -> T) -> Self {
        SymDual2 {
            re: f(self.re, other.re),
            grad: std::array::from_fn(|a| f(self.grad[a], other.grad[a])),
            hess: std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    if b >= a {
                        f(self.hess[a][b], other.hess[a][b])
                    } else {
                        zero()
                    }
                })
            }),
        }
    }

    /// `1 / self`.
    pub fn recip(&self) -> Self {
        let r = self.re.recip();
        let r2 = r * r;
        self.chain(r, -r2, r2 * r * 2.0)
    }
    /// Sine.
    pub fn sin(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c, -s)
    }
    /// Cosine.
    pub fn cos(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s, -c)
    }
    /// Sine and cosine together.
    pub fn sin_cos(&self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c, -s), self.chain(c, -s, -c))
    }
    /// Tangent.
    pub fn tan(&self) -> Self {
        let t = self.re.tan();
        let sec2 = t * t + 1.0;
        self.chain(t, sec2, t * sec2 * 2.0)
    }
    /// Arcsine: `g' = (1 − x²)^(−½)`, `g'' = x g'³`.
    pub fn asin(&self) -> Self {
        let x = self.re;
        let d = (-(x * x) + 1.0).sqrt().recip();
        self.chain(x.asin(), d, x * d * d * d)
    }
    /// Arccosine: minus the derivatives of the arcsine.
    pub fn acos(&self) -> Self {
        let x = self.re;
        let d = (-(x * x) + 1.0).sqrt().recip();
        self.chain(x.acos(), -d, -(x * d * d * d))
    }
    /// Arctangent: `g' = 1 / (1 + x²)`, `g'' = −2 x g'²`.
    pub fn atan(&self) -> Self {
        let x = self.re;
        let d = (x * x + 1.0).recip();
        self.chain(x.atan(), d, x * d * d * -2.0)
    }
    /// `atan2(self, x)`: the angle `θ₀` of the point, plus the arctangent of
    /// the point rotated by `−θ₀` (whose abscissa is the radius, positive).
    pub fn atan2(&self, x: &Self) -> Self {
        let theta0 = self.re.re().atan2(x.re.re());
        let (s, c) = theta0.sin_cos();
        let xr = *x * c + *self * s;
        let yr = *self * c - *x * s;
        (yr / xr).atan() + theta0
    }
    /// Hyperbolic sine.
    pub fn sinh(&self) -> Self {
        let (s, c) = (self.re.sinh(), self.re.cosh());
        self.chain(s, c, s)
    }
    /// Hyperbolic cosine.
    pub fn cosh(&self) -> Self {
        let (s, c) = (self.re.sinh(), self.re.cosh());
        self.chain(c, s, c)
    }
    /// Hyperbolic tangent: `g' = 1 − t²`, `g'' = −2 t (1 − t²)`.
    pub fn tanh(&self) -> Self {
        let t = self.re.tanh();
        let d = -(t * t) + 1.0;
        self.chain(t, d, t * d * -2.0)
    }
    /// Exponential.
    pub fn exp(&self) -> Self {
        let e = self.re.exp();
        self.chain(e, e, e)
    }
    /// Natural logarithm.
    pub fn ln(&self) -> Self {
        let r = self.re.recip();
        self.chain(self.re.ln(), r, -(r * r))
    }
    /// Square root: `g' = 1 / (2 s)`, `g'' = −2 g'³`.
    pub fn sqrt(&self) -> Self {
        let s = self.re.sqrt();
        let d = s.recip() * 0.5;
        self.chain(s, d, d * d * d * -2.0)
    }
    /// Cube root: `g' = c / (3 x)`, `g'' = −(2/3) g' / x`.
    pub fn cbrt(&self) -> Self {
        let c = self.re.cbrt();
        let r = self.re.recip();
        let d = c * r * (1.0 / 3.0);
        self.chain(c, d, d * r * (-2.0 / 3.0))
    }
    /// Integer power.
    pub fn powi(&self, n: i32) -> Self {
        match n {
            0 => Self::from(1.0),
            1 => *self,
            2 => *self * *self,
            _ => {
                let x = self.re;
                let nf = f64::from(n);
                self.chain(
                    x.powi(n),
                    x.powi(n - 1) * nf,
                    x.powi(n - 2) * (nf * (nf - 1.0)),
                )
            }
        }
    }
    /// Real power with a constant exponent.
    pub fn powf(&self, n: f64) -> Self {
        if n == 0.0 {
            return Self::from(1.0);
        }
        if n == 1.0 {
            return *self;
        }
        if n == 2.0 {
            return *self * *self;
        }
        let x = self.re;
        self.chain(
            x.powf(n),
            x.powf(n - 1.0) * n,
            x.powf(n - 2.0) * (n * (n - 1.0)),
        )
    }
    /// Absolute value: `self` where positive, `−self` elsewhere (as num-dual).
    pub fn abs(&self) -> Self {
        if self.re.re() > 0.0 { *self } else { -*self }
    }
}

impl<T: Part, const K: usize> From<f64> for SymDual2<T, K> {
    #[inline]
    fn from(x: f64) -> Self {
        Self::from_re(T::from(x))
    }
}

impl<T: Part, const K: usize> PartialEq for SymDual2<T, K> {
    /// Equal values and parts.
    fn eq(&self, other: &Self) -> bool {
        self.re.same(&other.re)
            && self.grad.iter().zip(&other.grad).all(|(a, b)| a.same(b))
            && (0..K).all(|a| (a..K).all(|b| self.hess[a][b].same(&other.hess[a][b])))
    }
}

impl<T: Part, const K: usize> PartialOrd for SymDual2<T, K> {
    /// Ordered by value, as num-dual's numbers.
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        self.re.re().partial_cmp(&other.re.re())
    }
}

impl<T: Part, const K: usize> fmt::Display for SymDual2<T, K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.re)?;
        for (a, g) in self.grad.iter().enumerate() {
            write!(f, " + ({g})∂{a}")?;
        }
        Ok(())
    }
}

impl<T: Part, const K: usize> Add for SymDual2<T, K> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        self.zip(&o, |a, b| a + b)
    }
}

impl<T: Part, const K: usize> Sub for SymDual2<T, K> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        self.zip(&o, |a, b| a - b)
    }
}

impl<T: Part, const K: usize> Mul for SymDual2<T, K> {
    type Output = Self;
    /// The product rule (module header), in num-dual's order.
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule adds its terms
    fn mul(self, o: Self) -> Self {
        SymDual2 {
            re: self.re * o.re,
            grad: std::array::from_fn(|a| o.grad[a] * self.re + self.grad[a] * o.re),
            hess: std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    if b >= a {
                        o.hess[a][b] * self.re
                            + self.grad[a] * o.grad[b]
                            + o.grad[a] * self.grad[b]
                            + self.hess[a][b] * o.re
                    } else {
                        zero()
                    }
                })
            }),
        }
    }
}

impl<T: Part, const K: usize> Div for SymDual2<T, K> {
    type Output = Self;
    /// The quotient rule, in num-dual's order: `∇(f/h) = (h ∇f − f ∇h) / h²`,
    /// `∇²(f/h) = ∇²f / h − (f ∇²h + ∇f ∇hᵀ + ∇h ∇fᵀ) / h² + 2 f ∇h ∇hᵀ / h³`.
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // the quotient rule multiplies by 1/h
    fn div(self, o: Self) -> Self {
        let inv = o.re.recip();
        let inv2 = inv * inv;
        let curv = T::from(2.0) * self.re * inv2 * inv;
        SymDual2 {
            re: self.re * inv,
            grad: std::array::from_fn(|a| (self.grad[a] * o.re - o.grad[a] * self.re) * inv2),
            hess: std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    if b >= a {
                        self.hess[a][b] * inv
                            - (o.hess[a][b] * self.re
                                + self.grad[a] * o.grad[b]
                                + o.grad[a] * self.grad[b])
                                * inv2
                            + o.grad[a] * o.grad[b] * curv
                    } else {
                        zero()
                    }
                })
            }),
        }
    }
}

impl<T: Part, const K: usize> Neg for SymDual2<T, K> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<T: Part, const K: usize> Add<f64> for SymDual2<T, K> {
    type Output = Self;
    #[inline]
    fn add(mut self, c: f64) -> Self {
        self.re += c;
        self
    }
}

impl<T: Part, const K: usize> Sub<f64> for SymDual2<T, K> {
    type Output = Self;
    #[inline]
    fn sub(mut self, c: f64) -> Self {
        self.re -= c;
        self
    }
}

impl<T: Part, const K: usize> Mul<f64> for SymDual2<T, K> {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        self.map(|a| a * c)
    }
}

impl<T: Part, const K: usize> Div<f64> for SymDual2<T, K> {
    type Output = Self;
    #[inline]
    fn div(self, c: f64) -> Self {
        self.map(|a| a / c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::{Dual, Real};
    use nalgebra::Const;
    use num_dual::Dual2Vec;

    /// The operations of [`Dual`], each in an expression that mixes all
    /// three variables (`OPERATIONS` of them, by number).
    fn operation<D: Dual>(k: usize, a: Real<D>, b: Real<D>, c: Real<D>) -> Real<D> {
        match k {
            0 => a * b * c + a / c - b,
            1 => (a * b).sin() * c.cos(),
            2 => {
                let (s, k) = (a + c).sin_cos();
                s * k * b
            }
            3 => (a * b).tan(),
            4 => (a * b).asin(),
            5 => (a * b).acos(),
            6 => (a * c).atan(),
            7 => (b * c).atan2(a - c),
            8 => (a * b + c).atan2(a * c - 1.0),
            9 => (a * b).sinh(),
            10 => (a * b).cosh(),
            11 => (a * b).tanh(),
            12 => (a * b - c).exp(),
            13 => (b * b + c).ln(),
            14 => (b * b + c).sqrt(),
            15 => (a * b - c).cbrt(),
            16 => (a * b * c).powi(5),
            17 => (a + b * c).powi(-3),
            18 => (a * c).powi(2) * b.powi(1) + c.powi(0),
            19 => (b * b + c).powf(2.5),
            20 => (a * b).recip(),
            21 => (a * b).abs() * c,
            22 => ((a * 2.0 - 1.0) / 3.0 + 0.5) * (b - c),
            23 => 2.0 / (a * b) - 1.5 * c + (1.0 - a),
            _ => unreachable!("operation {k}"),
        }
    }
    const OPERATIONS: usize = 24;

    /// The point and direction of the comparisons.
    const X: [f64; 3] = [0.4, -0.7, 1.3];
    const W: [f64; 3] = [0.3, -1.1, 0.6];

    /// `|a − b| ≤ tol (1 + |b|)`, with a message naming the part.
    fn close(a: f64, b: f64, tol: f64, what: &str) {
        assert!(
            (a - b).abs() <= tol * (1.0 + b.abs()),
            "{what}: {a}, num-dual says {b}"
        );
    }

    /// Every operation agrees with num-dual's `Dual2Vec<Dual64, 3>` in
    /// every part, ε-parts (the contracted third derivatives) included.
    #[test]
    fn every_operation_agrees_with_num_dual_along_a_direction() {
        type Ours = SymDual2<Dual64, 3>;
        type Theirs = Dual2Vec<Dual64, Const<3>>;
        let ours: [Real<Ours>; 3] =
            std::array::from_fn(|i| Real(Ours::variable_along(X[i], W[i], i)));
        let theirs: [Real<Theirs>; 3] =
            std::array::from_fn(|i| Real(Theirs::from_re(Dual64::new(X[i], W[i])).derivative(i)));
        for k in 0..OPERATIONS {
            let o = operation(k, ours[0], ours[1], ours[2]).0;
            let t = operation(k, theirs[0], theirs[1], theirs[2]).0;
            let what = |part: &str| format!("operation {k}: {part}");
            let zero = Dual64::new(0.0, 0.0);
            let g = t.v1.0.map(|g| g.into_iter().copied().collect::<Vec<_>>());
            close(o.re.re, t.re.re, 1e-13, &what("value"));
            close(o.re.eps, t.re.eps, 1e-13, &what("value ε"));
            for a in 0..3 {
                let ga = g.as_ref().map_or(zero, |g| g[a]);
                close(o.grad[a].re, ga.re, 1e-13, &what("gradient"));
                close(o.grad[a].eps, ga.eps, 1e-13, &what("gradient ε"));
                for b in 0..3 {
                    let hab = t.v2.0.map_or(zero, |h| h[(a, b)]);
                    close(o.hessian(a, b).re, hab.re, 1e-13, &what("Hessian"));
                    close(o.hessian(a, b).eps, hab.eps, 1e-13, &what("Hessian ε"));
                }
            }
        }
    }

    /// With `f64` parts, every operation agrees with num-dual's
    /// `Dual2Vec<f64, 3>`; products, quotients, sums and the sine and
    /// cosine (all a rigid body's mass and input matrices use) give its
    /// upper triangle to the bit (up to the sign of a zero), so the Hessian
    /// jets kept their bits when they moved from num-dual to `SymDual2`.
    #[test]
    fn every_operation_agrees_with_num_dual_and_the_rational_ones_to_the_bit() {
        type Ours = SymDual2<f64, 3>;
        type Theirs = Dual2Vec<f64, Const<3>>;
        let ours: [Real<Ours>; 3] = std::array::from_fn(|i| Real(Ours::variable(X[i], i)));
        let theirs: [Real<Theirs>; 3] =
            std::array::from_fn(|i| Real(Theirs::from_re(X[i]).derivative(i)));
        let to_the_bit = [0, 1, 2, 22, 23];
        for k in 0..OPERATIONS {
            let o = operation(k, ours[0], ours[1], ours[2]).0;
            let t = operation(k, theirs[0], theirs[1], theirs[2]).0;
            let g = t.v1.0.map(|g| g.into_iter().copied().collect::<Vec<_>>());
            let mut parts = vec![(o.re, t.re, "value".to_string())];
            for a in 0..3 {
                parts.push((o.grad[a], g.as_ref().map_or(0.0, |g| g[a]), format!("∂{a}")));
                for b in a..3 {
                    let hab = t.v2.0.map_or(0.0, |h| h[(a, b)]);
                    parts.push((o.hessian(a, b), hab, format!("∂{a}∂{b}")));
                }
            }
            for (ours, theirs, part) in parts {
                let what = format!("operation {k}: {part}");
                close(ours, theirs, 1e-13, &what);
                // A part num-dual leaves out (an exact zero here) may
                // differ in the sign of a zero result.
                if to_the_bit.contains(&k) && !(ours == 0.0 && theirs == 0.0) {
                    assert_eq!(
                        ours.to_bits(),
                        theirs.to_bits(),
                        "{what}: {ours:e} vs {theirs:e}"
                    );
                }
            }
        }
    }

    /// The derivatives are those of the function: the ε-part of the Hessian
    /// is `D³f[w]`, checked against a hand-derived third derivative.
    #[test]
    fn the_eps_part_of_the_hessian_is_the_contracted_third_derivative() {
        // f = x² y z: ∂³f/∂x∂x∂y = 2z, ∂³f/∂x∂x∂z = 2y, ∂³f/∂x∂y∂z = 2x, others 0.
        let (x, w) = ([0.5, -1.5, 2.0], [0.7, 0.2, -0.4]);
        let [a, b, c]: [SymDual2<Dual64, 3>; 3] =
            std::array::from_fn(|i| SymDual2::variable_along(x[i], w[i], i));
        let f = a * a * b * c;
        let [x0, y0, z0] = x;
        let [wx, wy, wz] = w;
        let third_xx = 2.0 * z0 * wy + 2.0 * y0 * wz;
        let third_xy = 2.0 * z0 * wx + 2.0 * x0 * wz;
        let third_zz = 0.0;
        assert!((f.hessian(0, 0).eps - third_xx).abs() < 1e-14);
        assert!((f.hessian(1, 0).eps - third_xy).abs() < 1e-14);
        assert_eq!(f.hessian(2, 2).eps, third_zz);
        assert_eq!(f.hessian(2, 2).re, 0.0);
        assert!((f.hessian(0, 1).re - 2.0 * x0 * z0).abs() < 1e-15);
        // The lower triangle is never written.
        assert_eq!(f.hess[1][0].re, 0.0);
        assert!(!f.is_zero());
        assert!(SymDual2::<Dual64, 3>::from(0.0).is_zero());
    }
}

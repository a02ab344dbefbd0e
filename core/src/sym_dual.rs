//! [`SymDual2<K>`]: the number type of the third-order kernels `D³f[w]`.
//!
//! A second-order dual number in `K` variables — value `f`, gradient `∇f`
//! and Hessian `∇²f` — whose every part is itself a first-order dual
//! ([`Dual64`]) along a fixed direction `w`: seeding `x_i + ε w_i` makes the
//! ε-part of the Hessian `∂²(∇f·w)/∂x²`, the contraction `D³f[w]` the exact
//! Hessian of the NLP Lagrangian needs ([`crate::jet`]). This is
//! num-dual's `Dual2Vec<Dual64, K>` with two differences: the Hessian is
//! symmetric, so only its upper triangle (`a ≤ b`) is computed (the lower
//! one stays zero), and the parts are plain arrays, not optional matrices.
//! On the fish strike's mass matrix (`K = 3`) the rotations' congruences
//! take 39 % fewer instructions, and a single solve at N = 40 about 5 %
//! less time (BENCHMARKS.md, "Symmetric Hessians for the third-order
//! jets"). Its Hessians are exactly symmetric, where num-dual's two
//! triangles differ in their last bits.
//!
//! The chain rule of a unary `g` needs `g(x)`, `g'(x)` and `g''(x)` as inner
//! duals (their ε-parts then carry `g'''`):
//!
//! ```text
//! g(f)  = g(f),   ∇g(f) = g'(f) ∇f,   ∇²g(f) = g'(f) ∇²f + g''(f) ∇f ∇fᵀ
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

/// A second-order dual number in `K` variables over the inner dual
/// [`Dual64`], with the Hessian's upper triangle only (module header).
#[derive(Clone, Copy, Debug)]
pub struct SymDual2<const K: usize> {
    /// `f` (with `∇f·w` in its ε-part).
    pub re: Dual64,
    /// `∂f/∂x_a`.
    pub grad: [Dual64; K],
    /// `∂²f/∂x_a∂x_b` for `a ≤ b`; zero below the diagonal.
    pub hess: [[Dual64; K]; K],
}

const ZERO: Dual64 = Dual64 { re: 0.0, eps: 0.0 };

impl<const K: usize> SymDual2<K> {
    /// A constant: `re` with no derivative parts.
    #[inline]
    pub fn from_re(re: Dual64) -> Self {
        SymDual2 {
            re,
            grad: [ZERO; K],
            hess: [[ZERO; K]; K],
        }
    }

    /// Variable `a` of the `K`, at `x` with direction component `w`: `x + ε w`, `∂/∂x_a = 1`.
    #[inline]
    pub fn variable(x: f64, w: f64, a: usize) -> Self {
        let mut v = Self::from_re(Dual64::new(x, w));
        v.grad[a] = Dual64::new(1.0, 0.0);
        v
    }

    /// `∂²f/∂x_a∂x_b` for any `a`, `b` (read from the upper triangle).
    #[inline]
    pub fn hessian(&self, a: usize, b: usize) -> Dual64 {
        self.hess[a.min(b)][a.max(b)]
    }

    /// Whether every part is exactly zero (an identically zero output looks so too).
    pub fn is_zero(&self) -> bool {
        let z = |d: &Dual64| d.re == 0.0 && d.eps == 0.0;
        z(&self.re) && self.grad.iter().all(z) && self.hess.iter().flatten().all(z)
    }

    /// `g(self)` from `g`, `g'` and `g''` at `self.re` (module header).
    #[inline]
    fn chain(&self, f0: Dual64, f1: Dual64, f2: Dual64) -> Self {
        // Built entry by entry (`from_fn`), not zeroed and overwritten: the
        // compiler then stores each part once.
        SymDual2 {
            re: f0,
            grad: std::array::from_fn(|a| self.grad[a] * f1),
            hess: std::array::from_fn(|a| {
                let ga2 = self.grad[a] * f2;
                std::array::from_fn(|b| {
                    if b >= a {
                        self.hess[a][b] * f1 + ga2 * self.grad[b]
                    } else {
                        ZERO
                    }
                })
            }),
        }
    }

    /// Every part mapped by `f` (a linear map of the number).
    #[inline]
    fn map(&self, f: impl Fn(Dual64) -> Dual64) -> Self {
        SymDual2 {
            re: f(self.re),
            grad: std::array::from_fn(|a| f(self.grad[a])),
            hess: std::array::from_fn(|a| {
                std::array::from_fn(|b| if b >= a { f(self.hess[a][b]) } else { ZERO })
            }),
        }
    }

    /// Parts combined pairwise by `f` (a linear map of two numbers).
    #[inline]
    fn zip(&self, other: &Self, f: impl Fn(Dual64, Dual64) -> Dual64) -> Self {
        SymDual2 {
            re: f(self.re, other.re),
            grad: std::array::from_fn(|a| f(self.grad[a], other.grad[a])),
            hess: std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    if b >= a {
                        f(self.hess[a][b], other.hess[a][b])
                    } else {
                        ZERO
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
        let theta0 = self.re.re.atan2(x.re.re);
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
        if self.re.re > 0.0 { *self } else { -*self }
    }
}

impl<const K: usize> From<f64> for SymDual2<K> {
    #[inline]
    fn from(x: f64) -> Self {
        Self::from_re(Dual64::new(x, 0.0))
    }
}

impl<const K: usize> PartialEq for SymDual2<K> {
    /// Equal values and parts.
    fn eq(&self, other: &Self) -> bool {
        let same = |a: &Dual64, b: &Dual64| a.re == b.re && a.eps == b.eps;
        same(&self.re, &other.re)
            && self.grad.iter().zip(&other.grad).all(|(a, b)| same(a, b))
            && (0..K).all(|a| (a..K).all(|b| same(&self.hess[a][b], &other.hess[a][b])))
    }
}

impl<const K: usize> PartialOrd for SymDual2<K> {
    /// Ordered by value, as num-dual's numbers.
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        self.re.re.partial_cmp(&other.re.re)
    }
}

impl<const K: usize> fmt::Display for SymDual2<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} + {}ε", self.re.re, self.re.eps)?;
        for (a, g) in self.grad.iter().enumerate() {
            write!(f, " + {}∂{a}", g.re)?;
        }
        Ok(())
    }
}

impl<const K: usize> Add for SymDual2<K> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        self.zip(&o, |a, b| a + b)
    }
}

impl<const K: usize> Sub for SymDual2<K> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        self.zip(&o, |a, b| a - b)
    }
}

impl<const K: usize> Mul for SymDual2<K> {
    type Output = Self;
    /// The product rule (module header).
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
                        ZERO
                    }
                })
            }),
        }
    }
}

impl<const K: usize> Div for SymDual2<K> {
    type Output = Self;
    /// `self · (1 / o)`.
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)] // a quotient is a product with the reciprocal
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

impl<const K: usize> Neg for SymDual2<K> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const K: usize> Add<f64> for SymDual2<K> {
    type Output = Self;
    #[inline]
    fn add(mut self, c: f64) -> Self {
        self.re.re += c;
        self
    }
}

impl<const K: usize> Sub<f64> for SymDual2<K> {
    type Output = Self;
    #[inline]
    fn sub(mut self, c: f64) -> Self {
        self.re.re -= c;
        self
    }
}

impl<const K: usize> Mul<f64> for SymDual2<K> {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        self.map(|a| a * c)
    }
}

impl<const K: usize> Div<f64> for SymDual2<K> {
    type Output = Self;
    #[inline]
    fn div(self, c: f64) -> Self {
        self.map(|a| a / c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Const;
    use num_dual::Dual2Vec;

    type Reference = Dual2Vec<Dual64, Const<3>>;

    /// The same parts from num-dual's `Dual2Vec<Dual64, 3>`, to `tol` relative.
    fn assert_matches(ours: &SymDual2<3>, theirs: &Reference, tol: f64, what: &str) {
        let close = |a: f64, b: f64, part: &str| {
            assert!(
                (a - b).abs() <= tol * (1.0 + b.abs()),
                "{what}: {part} is {a}, num-dual says {b}"
            );
        };
        close(ours.re.re, theirs.re.re, "value");
        close(ours.re.eps, theirs.re.eps, "value ε");
        let g = theirs
            .v1
            .0
            .map(|g| g.into_iter().copied().collect::<Vec<_>>());
        let h = theirs.v2.0;
        for a in 0..3 {
            let ga = g.as_ref().map_or(ZERO, |g| g[a]);
            close(ours.grad[a].re, ga.re, "gradient");
            close(ours.grad[a].eps, ga.eps, "gradient ε");
            for b in 0..3 {
                let hab = h.as_ref().map_or(ZERO, |h| h[(a, b)]);
                close(ours.hessian(a, b).re, hab.re, "Hessian");
                close(ours.hessian(a, b).eps, hab.eps, "Hessian ε");
            }
        }
    }

    fn seeds(x: [f64; 3], w: [f64; 3]) -> ([SymDual2<3>; 3], [Reference; 3]) {
        (
            std::array::from_fn(|a| SymDual2::variable(x[a], w[a], a)),
            std::array::from_fn(|a| Reference::from_re(Dual64::new(x[a], w[a])).derivative(a)),
        )
    }

    /// Every operation agrees with num-dual's general hyper-dual number, on
    /// an expression that uses it with all three variables mixed in.
    #[test]
    fn every_operation_agrees_with_num_dual() {
        let (x, w) = ([0.4, -0.7, 1.3], [0.3, -1.1, 0.6]);
        let ([a, b, c], [ra, rb, rc]) = seeds(x, w);
        let ours = |f: &dyn Fn(SymDual2<3>, SymDual2<3>, SymDual2<3>) -> SymDual2<3>,
                    g: &dyn Fn(Reference, Reference, Reference) -> Reference,
                    what: &str| {
            assert_matches(&f(a, b, c), &g(ra, rb, rc), 1e-13, what);
        };
        ours(
            &|a, b, c| a * b * c + a / c - b,
            &|a, b, c| a * b * c + a / c - b,
            "arithmetic",
        );
        ours(
            &|a, b, c| (a * b).sin() * c.cos(),
            &|a, b, c| (a * b).sin() * c.cos(),
            "sin cos",
        );
        ours(
            &|a, b, c| {
                let (s, k) = (a + c).sin_cos();
                s * k * b
            },
            &|a, b, c| {
                let (s, k) = (a + c).sin_cos();
                s * k * b
            },
            "sin_cos",
        );
        ours(&|a, b, _| (a * b).tan(), &|a, b, _| (a * b).tan(), "tan");
        ours(&|a, b, _| (a * b).asin(), &|a, b, _| (a * b).asin(), "asin");
        ours(&|a, b, _| (a * b).acos(), &|a, b, _| (a * b).acos(), "acos");
        ours(&|a, _, c| (a * c).atan(), &|a, _, c| (a * c).atan(), "atan");
        ours(
            &|a, b, c| (b * c).atan2(&(a - c)),
            &|a, b, c| (b * c).atan2(a - c),
            "atan2",
        );
        ours(
            &|a, b, c| (a * b + c).atan2(&(a * c - 1.0)),
            &|a, b, c| (a * b + c).atan2(a * c - 1.0),
            "atan2 left half",
        );
        ours(&|a, b, _| (a * b).sinh(), &|a, b, _| (a * b).sinh(), "sinh");
        ours(&|a, b, _| (a * b).cosh(), &|a, b, _| (a * b).cosh(), "cosh");
        ours(&|a, b, _| (a * b).tanh(), &|a, b, _| (a * b).tanh(), "tanh");
        ours(
            &|a, b, c| (a * b - c).exp(),
            &|a, b, c| (a * b - c).exp(),
            "exp",
        );
        ours(
            &|_, b, c| (b * b + c).ln(),
            &|_, b, c| (b * b + c).ln(),
            "ln",
        );
        ours(
            &|_, b, c| (b * b + c).sqrt(),
            &|_, b, c| (b * b + c).sqrt(),
            "sqrt",
        );
        ours(
            &|a, b, c| (a * b - c).cbrt(),
            &|a, b, c| (a * b - c).cbrt(),
            "cbrt",
        );
        ours(
            &|a, b, c| (a * b * c).powi(5),
            &|a, b, c| (a * b * c).powi(5),
            "powi 5",
        );
        ours(
            &|a, b, c| (a + b * c).powi(-3),
            &|a, b, c| (a + b * c).powi(-3),
            "powi −3",
        );
        ours(
            &|a, b, c| (a * c).powi(2) * b.powi(1) + c.powi(0),
            &|a, b, c| (a * c).powi(2) * b.powi(1) + c.powi(0),
            "powi 2 1 0",
        );
        ours(
            &|_, b, c| (b * b + c).powf(2.5),
            &|_, b, c| (b * b + c).powf(2.5),
            "powf",
        );
        ours(
            &|a, b, _| (a * b).recip(),
            &|a, b, _| (a * b).recip(),
            "recip",
        );
        ours(
            &|a, b, c| (a * b).abs() * c,
            &|a, b, c| num_traits::Signed::abs(&(a * b)) * c,
            "abs",
        );
        ours(
            &|a, b, c| ((a * 2.0 - 1.0) / 3.0 + 0.5) * (b - c),
            &|a, b, c| ((a * 2.0 - 1.0) / 3.0 + 0.5) * (b - c),
            "f64 operands",
        );
    }

    /// The derivatives are those of the function: the ε-part of the Hessian
    /// is `D³f[w]`, checked against a hand-derived third derivative.
    #[test]
    fn the_eps_part_of_the_hessian_is_the_contracted_third_derivative() {
        // f = x² y z: ∂³f/∂x∂x∂y = 2z, ∂³f/∂x∂x∂z = 2y, ∂³f/∂x∂y∂z = 2x, others 0.
        let (x, w) = ([0.5, -1.5, 2.0], [0.7, 0.2, -0.4]);
        let ([a, b, c], _) = seeds(x, w);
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
        assert!(SymDual2::<3>::from(0.0).is_zero());
    }
}

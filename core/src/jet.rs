//! Exact derivatives of problem-file functions, taken in the smallest dual space.
//!
//! Every function a problem file declares (Lagrangian, mass matrix, forces,
//! costs, constraints, outputs) is evaluated on a *local* variable vector `x`
//! (for example `(q, q̇)` for a Lagrangian, `(q, u)` for a force). The macro
//! knows, from the names each expression mentions, which entries of `x` the
//! function really depends on: the *active* set. The kernels here seed dual
//! numbers only for those `K` active entries (a compile-time constant) and keep
//! the rest as constants, so a force that depends on 3 angles and 6 controls
//! is differentiated in a 9-dimensional dual space, not a 12-dimensional one.
//! Results are scattered back into dense arrays over the full local vector.
//!
//! Orders:
//! - [`Order::Value`]: plain `f64`;
//! - [`Order::Gradient`]: value and gradient/Jacobian (`DualVec<f64, K>`);
//! - [`Order::Hessian`]: plus Hessians (`SymDual2<f64, K>`, symmetric:
//!   its upper triangle computed, the lower one read from it);
//! - [`scalar_jet3`] / [`vector_jet3`]: plus the third derivative contracted
//!   with a direction `w`, `D³f[w]`, needed by the exact Hessian of the NLP
//!   Lagrangian (`SymDual2<Dual64, K>`, whose parts carry `w`).
//!
//! [`SymDual2`] is this crate's own hyper-dual number ([`crate::sym_dual`]).
//!
//! What does not live here: the meaning of the local vectors (see
//! [`crate::system`]) and the chain rule through the discrete Lagrangian (see
//! [`crate::discrete_lagrangian`]).

use nalgebra::Const;
use num_dual::{Dual64, DualVec};

use crate::scalar::{Dual, Real};
use crate::sym_dual::SymDual2;

/// How many derivatives to compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Order {
    /// Values only.
    Value,
    /// Values and first derivatives.
    Gradient,
    /// Values, first and second derivatives.
    Hessian,
}

/// A scalar function of a local variable vector, generic over the number type.
pub trait ScalarFn {
    /// Evaluates the function at `x`.
    fn eval<D: Dual>(&self, x: &[Real<D>]) -> Real<D>;
}

/// A vector function of a local variable vector, generic over the number type.
pub trait VectorFn {
    /// Evaluates the function at `x` into `out`.
    fn eval<D: Dual>(&self, x: &[Real<D>], out: &mut [Real<D>]);
}

/// Value and derivatives of a scalar function over `n` local variables.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScalarJet {
    /// f(x).
    pub value: f64,
    /// ∇f (n).
    pub grad: Vec<f64>,
    /// ∇²f (n × n, row-major).
    pub hess: Vec<f64>,
    /// `D³f[w]` (n × n, row-major): the Hessian of ∇f·w; only filled by [`scalar_jet3`].
    pub third: Vec<f64>,
}

impl ScalarJet {
    /// A zeroed jet over `n` variables.
    pub fn new(n: usize) -> Self {
        ScalarJet {
            value: 0.0,
            grad: vec![0.0; n],
            hess: vec![0.0; n * n],
            third: vec![0.0; n * n],
        }
    }
    /// Number of local variables.
    pub fn dim(&self) -> usize {
        self.grad.len()
    }
    /// Sets everything to zero.
    pub fn clear(&mut self) {
        self.value = 0.0;
        self.grad.fill(0.0);
        self.hess.fill(0.0);
        self.third.fill(0.0);
    }
}

/// Values and derivatives of a vector function with `m` outputs over `n` local variables.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VectorJet {
    /// f(x) (m).
    pub value: Vec<f64>,
    /// ∂f/∂x (m × n, row-major).
    pub jac: Vec<f64>,
    /// ∂²f_i/∂x² (m blocks of n × n, row-major; empty until first filled).
    pub hess: Vec<f64>,
    /// `D³f_i[w]` (m blocks of n × n); only filled by [`vector_jet3`] (empty until then).
    pub third: Vec<f64>,
    n: usize,
}

impl VectorJet {
    /// A zeroed jet with `m` outputs over `n` variables.
    ///
    /// The `m n²` Hessian and third-derivative entries are allocated when a
    /// kernel first fills them (a jet never taken to second order, such as
    /// the forces of an input matrix in a transcription, does without).
    pub fn new(m: usize, n: usize) -> Self {
        VectorJet {
            value: vec![0.0; m],
            jac: vec![0.0; m * n],
            hess: Vec::new(),
            third: Vec::new(),
            n,
        }
    }
    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.value.len()
    }
    /// Number of local variables.
    pub fn dim(&self) -> usize {
        self.n
    }
    /// ∂f_i/∂x_j.
    #[inline]
    pub fn jac(&self, i: usize, j: usize) -> f64 {
        self.jac[i * self.n + j]
    }
    /// ∂²f_i/∂x_j∂x_k.
    #[inline]
    pub fn hess(&self, i: usize, j: usize, k: usize) -> f64 {
        self.hess[(i * self.n + j) * self.n + k]
    }
    /// The Hessian block of output `i` (n × n, row-major).
    pub fn hess_block(&self, i: usize) -> &[f64] {
        &self.hess[i * self.n * self.n..(i + 1) * self.n * self.n]
    }
    /// Sets everything to zero.
    pub fn zero(&mut self) {
        self.value.fill(0.0);
        self.jac.fill(0.0);
        self.zero_hess();
        self.zero_third();
    }
    /// Sets to zero what a jet of `order` holds.
    pub fn clear(&mut self, order: Order) {
        self.value.fill(0.0);
        if order >= Order::Gradient {
            self.jac.fill(0.0);
        }
        if order >= Order::Hessian {
            self.zero_hess();
        }
    }
    /// The Hessians, allocated if need be, set to zero.
    fn zero_hess(&mut self) {
        let len = self.value.len() * self.n * self.n;
        self.hess.clear();
        self.hess.resize(len, 0.0);
    }
    /// The contracted third derivatives, allocated if need be, set to zero.
    fn zero_third(&mut self) {
        let len = self.value.len() * self.n * self.n;
        self.third.clear();
        self.third.resize(len, 0.0);
    }
}

/// The most inputs a kernel evaluation keeps on the stack; longer inputs go
/// to the heap. Every problem file in this workspace fits: a jet is taken per
/// stage and node of every evaluation, and a heap allocation for each cost
/// more than the fish's force jet's arithmetic.
const INLINE_INPUTS: usize = 16;

/// Runs `body` on `x` as constants of `D`: in a stack buffer up to
/// [`INLINE_INPUTS`] entries, on the heap beyond.
fn with_constants<D: Dual, R>(x: &[f64], body: impl FnOnce(&mut [Real<D>]) -> R) -> R {
    if x.len() <= INLINE_INPUTS {
        // Each entry written once (not zeroed, then overwritten).
        let mut buf: [Real<D>; INLINE_INPUTS] =
            std::array::from_fn(|i| Real::constant(x.get(i).copied().unwrap_or(0.0)));
        body(&mut buf[..x.len()])
    } else {
        let mut xs: Vec<Real<D>> = x.iter().map(|&v| Real::constant(v)).collect();
        body(&mut xs)
    }
}

/// [`with_constants`] with the `K` active entries `x[active[a]]` replaced
/// by `seed(a, active[a])`: the seeded inputs of one kernel evaluation.
fn with_seeded<D: Dual, R, const K: usize>(
    x: &[f64],
    active: &[usize; K],
    seed: impl Fn(usize, usize) -> Real<D>,
    body: impl FnOnce(&[Real<D>]) -> R,
) -> R {
    with_constants(x, |xs| {
        for (a, &i) in active.iter().enumerate() {
            xs[i] = seed(a, i);
        }
        body(xs)
    })
}

/// f(x) in plain `f64`.
pub fn scalar_value<F: ScalarFn>(f: &F, x: &[f64]) -> f64 {
    with_constants(x, |xs| f.eval::<f64>(xs)).re()
}

/// Value, gradient and Hessian of a scalar function, differentiating only the
/// `K` variables listed in `active` (indices into `x`).
pub fn scalar_jet<const K: usize, F: ScalarFn>(
    f: &F,
    x: &[f64],
    active: &[usize; K],
    order: Order,
    out: &mut ScalarJet,
) {
    let n = x.len();
    debug_assert_eq!(out.dim(), n);
    out.clear();
    match order {
        Order::Value => out.value = scalar_value(f, x),
        Order::Gradient => {
            let seed =
                |a: usize, i: usize| Real(DualVec::<f64, Const<K>>::from_re(x[i]).derivative(a));
            let y = with_seeded(x, active, seed, |xs| f.eval(xs)).0;
            out.value = y.re;
            if let Some(g) = y.eps.0 {
                for (a, &i) in active.iter().enumerate() {
                    out.grad[i] = g[a];
                }
            }
        }
        Order::Hessian => {
            let seed = |a: usize, i: usize| Real(SymDual2::<f64, K>::variable(x[i], a));
            let y = with_seeded(x, active, seed, |xs| f.eval(xs)).0;
            out.value = y.re;
            for (a, &i) in active.iter().enumerate() {
                out.grad[i] = y.grad[a];
                for (b, &j) in active.iter().enumerate() {
                    out.hess[i * n + j] = y.hessian(a, b);
                }
            }
        }
    }
}

/// Value, gradient, Hessian and the contracted third derivative `D³f[w]` of a
/// scalar function, differentiating only the `K` variables in `active`.
///
/// The inputs are seeded as `x_i + ε w_i` in an inner `Dual64`, so the ε-part of
/// the Hessian is exactly `∂²(∇f·w)/∂x²`.
pub fn scalar_jet3<const K: usize, F: ScalarFn>(
    f: &F,
    x: &[f64],
    active: &[usize; K],
    w: &[f64],
    out: &mut ScalarJet,
) {
    let n = x.len();
    debug_assert_eq!(out.dim(), n);
    debug_assert_eq!(w.len(), n);
    out.clear();
    let seed = |a: usize, i: usize| Real(SymDual2::<Dual64, K>::variable_along(x[i], w[i], a));
    let y = with_seeded(x, active, seed, |xs| f.eval(xs)).0;
    out.value = y.re.re;
    for (a, &i) in active.iter().enumerate() {
        out.grad[i] = y.grad[a].re;
        for (b, &j) in active.iter().enumerate() {
            let h = y.hessian(a, b);
            out.hess[i * n + j] = h.re;
            out.third[i * n + j] = h.eps;
        }
    }
}

/// f(x) of a vector function in plain `f64`.
pub fn vector_value<F: VectorFn>(f: &F, x: &[f64], out: &mut [f64]) {
    let mut ys = vec![Real::<f64>::constant(0.0); out.len()];
    with_constants(x, |xs| f.eval(xs, &mut ys));
    for (o, y) in out.iter_mut().zip(&ys) {
        *o = y.re();
    }
}

/// Values, Jacobian and (for [`Order::Hessian`]) per-output Hessians of a
/// vector function, differentiating only the `K` variables in `active`.
pub fn vector_jet<const K: usize, F: VectorFn>(
    f: &F,
    x: &[f64],
    active: &[usize; K],
    order: Order,
    out: &mut VectorJet,
) {
    let n = x.len();
    let m = out.outputs();
    debug_assert_eq!(out.dim(), n);
    out.clear(order);
    match order {
        Order::Value => vector_value(f, x, &mut out.value),
        Order::Gradient => {
            let seed =
                |a: usize, i: usize| Real(DualVec::<f64, Const<K>>::from_re(x[i]).derivative(a));
            let mut ys = vec![Real::constant(0.0); m];
            with_seeded(x, active, seed, |xs| f.eval(xs, &mut ys));
            for (r, y) in ys.into_iter().enumerate() {
                out.value[r] = y.0.re;
                if let Some(g) = y.0.eps.0 {
                    for (a, &i) in active.iter().enumerate() {
                        out.jac[r * n + i] = g[a];
                    }
                }
            }
        }
        Order::Hessian => {
            let seed = |a: usize, i: usize| Real(SymDual2::<f64, K>::variable(x[i], a));
            let mut ys = vec![Real::constant(0.0); m];
            with_seeded(x, active, seed, |xs| f.eval(xs, &mut ys));
            for (r, y) in ys.into_iter().enumerate() {
                let y = y.0;
                out.value[r] = y.re;
                let block = &mut out.hess[r * n * n..(r + 1) * n * n];
                for (a, &i) in active.iter().enumerate() {
                    out.jac[r * n + i] = y.grad[a];
                    for (b, &j) in active.iter().enumerate() {
                        block[i * n + j] = y.hessian(a, b);
                    }
                }
            }
        }
    }
}

/// Values, Jacobian, Hessians and contracted third derivatives `D³f_i[w]` of a
/// vector function, differentiating only the `K` variables in `active`.
pub fn vector_jet3<const K: usize, F: VectorFn>(
    f: &F,
    x: &[f64],
    active: &[usize; K],
    w: &[f64],
    out: &mut VectorJet,
) {
    let n = x.len();
    let m = out.outputs();
    debug_assert_eq!(out.dim(), n);
    out.clear(Order::Hessian);
    out.zero_third();
    let seed = |a: usize, i: usize| Real(SymDual2::<Dual64, K>::variable_along(x[i], w[i], a));
    let mut ys = vec![Real::constant(0.0); m];
    with_seeded(x, active, seed, |xs| f.eval(xs, &mut ys));
    for (r, y) in ys.into_iter().enumerate() {
        let y = y.0;
        out.value[r] = y.re.re;
        let off = r * n * n;
        for (a, &i) in active.iter().enumerate() {
            out.jac[r * n + i] = y.grad[a].re;
            for (b, &j) in active.iter().enumerate() {
                let h = y.hessian(a, b);
                out.hess[off + i * n + j] = h.re;
                out.third[off + i * n + j] = h.eps;
            }
        }
    }
}

/// Values and derivatives of a vector function with `m` outputs, stored over
/// its `k` active variables only (no scatter): the engine's internal form for
/// the mass-matrix and input-matrix paths, whose chain rules run over the
/// active set.
///
/// Only the outputs a kernel was asked for are filled; of those, [`live`]
/// lists the ones with a nonzero value or derivative at this point (a
/// structural zero of a block-diagonal mass matrix is a constant with no
/// derivative parts), so that chain rules can skip the rest: an output zero
/// in every part they read adds nothing.
///
/// [`live`]: CompactJet::live
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CompactJet {
    /// Number of outputs.
    pub m: usize,
    /// Number of active variables.
    pub k: usize,
    /// f(x) (m).
    pub value: Vec<f64>,
    /// ∂f_r/∂x_a for active a (m × k).
    pub jac: Vec<f64>,
    /// ∂²f_r/∂x_a∂x_b (m × k × k).
    pub hess: Vec<f64>,
    /// `D³f_r[w]` restricted to the active set (m × k × k).
    pub third: Vec<f64>,
    /// The filled outputs with a nonzero part, in the order asked for: only
    /// their derivatives are written (the others' are zero, and left as they
    /// were).
    pub live: Vec<usize>,
}

impl CompactJet {
    /// Storage for `m` outputs over `k` active variables.
    pub fn new(m: usize, k: usize) -> Self {
        CompactJet {
            m,
            k,
            value: vec![0.0; m],
            jac: vec![0.0; m * k],
            hess: vec![0.0; m * k * k],
            third: vec![0.0; m * k * k],
            live: Vec::with_capacity(m),
        }
    }
    /// `∂f_r/∂x_{active[a]}`.
    #[inline]
    pub fn jac(&self, r: usize, a: usize) -> f64 {
        self.jac[r * self.k + a]
    }
    /// `∂²f_r/∂x_{active[a]}∂x_{active[b]}`.
    #[inline]
    pub fn hess(&self, r: usize, a: usize, b: usize) -> f64 {
        self.hess[(r * self.k + a) * self.k + b]
    }
    /// `(D³f_r[w])_{ab}` over the active set.
    #[inline]
    pub fn third(&self, r: usize, a: usize, b: usize) -> f64 {
        self.third[(r * self.k + a) * self.k + b]
    }
}

/// Copies a gradient into `dst`, or zeros it when absent.
fn put_row<T: Copy>(dst: &mut [f64], src: Option<&[T]>, part: impl Fn(T) -> f64) {
    match src {
        Some(g) => {
            for (d, &v) in dst.iter_mut().zip(g) {
                *d = part(v);
            }
        }
        None => dst.fill(0.0),
    }
}

/// Compact jet of a vector function with `M` outputs to `order`, or with
/// `D³f[w]` when `w` is given, differentiating only the `K` variables in
/// `active`; only the outputs listed in `outputs` are extracted (a symmetric
/// matrix needs its upper triangle only).
pub fn vector_jet_compact<const K: usize, const M: usize, F: VectorFn>(
    f: &F,
    x: &[f64],
    active: &[usize; K],
    order: Order,
    w: Option<&[f64]>,
    outputs: &[usize],
    out: &mut CompactJet,
) {
    debug_assert_eq!(out.k, K);
    debug_assert_eq!(out.m, M);
    out.live.clear();
    // Only the levels the order asks for are written (and read by the
    // callers): a value-only evaluation does not touch the derivative arrays.
    match (order, w) {
        (_, Some(w)) => {
            let seed =
                |a: usize, i: usize| Real(SymDual2::<Dual64, K>::variable_along(x[i], w[i], a));
            let mut ys = [Real::constant(0.0); M];
            with_seeded(x, active, seed, |xs| f.eval(xs, &mut ys));
            for &r in outputs {
                let y = &ys[r].0;
                out.value[r] = y.re.re;
                // All parts exactly zero: as good as identically zero (it adds nothing).
                if y.is_zero() {
                    continue;
                }
                out.live.push(r);
                for a in 0..K {
                    out.jac[r * K + a] = y.grad[a].re;
                    for b in 0..K {
                        let h = y.hessian(a, b);
                        out.hess[(r * K + a) * K + b] = h.re;
                        out.third[(r * K + a) * K + b] = h.eps;
                    }
                }
            }
        }
        (Order::Value, None) => {
            let mut ys = [Real::<f64>::constant(0.0); M];
            with_constants(x, |xs| f.eval(xs, &mut ys));
            for &r in outputs {
                out.value[r] = ys[r].re();
                if out.value[r] != 0.0 {
                    out.live.push(r);
                }
            }
        }
        (Order::Gradient, None) => {
            let seed =
                |a: usize, i: usize| Real(DualVec::<f64, Const<K>>::from_re(x[i]).derivative(a));
            let mut ys = [Real::constant(0.0); M];
            with_seeded(x, active, seed, |xs| f.eval(xs, &mut ys));
            for &r in outputs {
                let y = &ys[r].0;
                out.value[r] = y.re;
                if y.re == 0.0 && y.eps.0.is_none() {
                    continue;
                }
                out.live.push(r);
                put_row(
                    &mut out.jac[r * K..(r + 1) * K],
                    y.eps.0.as_ref().map(|g| g.as_slice()),
                    |d: f64| d,
                );
            }
        }
        (Order::Hessian, None) => {
            let seed = |a: usize, i: usize| Real(SymDual2::<f64, K>::variable(x[i], a));
            let mut ys = [Real::constant(0.0); M];
            with_seeded(x, active, seed, |xs| f.eval(xs, &mut ys));
            for &r in outputs {
                let y = &ys[r].0;
                out.value[r] = y.re;
                // All parts exactly zero: as good as identically zero (it adds nothing).
                if y.is_zero() {
                    continue;
                }
                out.live.push(r);
                for a in 0..K {
                    out.jac[r * K + a] = y.grad[a];
                    for b in 0..K {
                        out.hess[(r * K + a) * K + b] = y.hessian(a, b);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f(x0, x1, x2) = x0² sin(x2) + x2³ (x1 is unused: not active).
    struct F;
    impl ScalarFn for F {
        fn eval<D: Dual>(&self, x: &[Real<D>]) -> Real<D> {
            x[0] * x[0] * x[2].sin() + x[2].powi(3)
        }
    }

    #[test]
    fn scalar_jets_match_the_analytic_derivatives() {
        let x = [0.7, -1.3, 0.4];
        let w = [0.2, 5.0, -0.9];
        let mut j = ScalarJet::new(3);
        scalar_jet3::<2, _>(&F, &x, &[0, 2], &w, &mut j);
        let (x0, x2) = (x[0], x[2]);
        assert!((j.value - (x0 * x0 * x2.sin() + x2.powi(3))).abs() < 1e-14);
        assert!((j.grad[0] - 2.0 * x0 * x2.sin()).abs() < 1e-14);
        assert_eq!(j.grad[1], 0.0);
        let f02 = 2.0 * x0 * x2.cos();
        let f22 = -x0 * x0 * x2.sin() + 6.0 * x2;
        assert!((j.hess[2] - f02).abs() < 1e-14 && (j.hess[6] - f02).abs() < 1e-14);
        assert!((j.hess[8] - f22).abs() < 1e-14);
        // D³f[w]: f_000 = 0, f_002 = 2cos, f_022 = -2 x0 sin, f_222 = -x0² cos + 6
        let t00 = 2.0 * x2.cos() * w[2];
        let t02 = 2.0 * x2.cos() * w[0] - 2.0 * x0 * x2.sin() * w[2];
        let t22 = -2.0 * x0 * x2.sin() * w[0] + (-x0 * x0 * x2.cos() + 6.0) * w[2];
        assert!((j.third[0] - t00).abs() < 1e-13);
        assert!((j.third[2] - t02).abs() < 1e-13);
        assert!((j.third[8] - t22).abs() < 1e-13);
        let mut k = ScalarJet::new(3);
        scalar_jet::<2, _>(&F, &x, &[0, 2], Order::Hessian, &mut k);
        assert_eq!(k.hess, j.hess);
        assert_eq!(k.grad, j.grad);
    }
}

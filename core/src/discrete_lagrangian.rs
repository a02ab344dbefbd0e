//! The midpoint discrete Lagrangian (A12) and its exact derivatives.
//!
//! For one interval with end points `z = (q0, q1)` and step `h`,
//!
//! ```text
//! ȳ(z, h) = ( (q0 + q1)/2 , (q1 − q0)/h )           the midpoint map
//! L_d(q0, q1) = h · L(ȳ)                              (A12)
//! D1 L_d = (h/2) L_q − L_q̇,   D2 L_d = (h/2) L_q + L_q̇
//! ```
//!
//! With `P = ∂ȳ/∂z = [[½I, ½I], [−I/h, I/h]]` the Jacobian of `(D1, D2)` is
//! `h Pᵀ ∇²L P`, and the Hessian of the multiplier-contracted term
//! `Φ = λ0·D1 L_d + λ1·D2 L_d` is `Pᵀ D³L[w] P` with
//! `w = ((h/2)(λ0+λ1), λ1−λ0)`. When `h` is an unknown (time-free problems)
//! the map is nonlinear in `h`; [`MidpointMap`] carries its first and second
//! derivatives `ȳ_h = (0, −q̇̄/h)`, `ȳ_hh = (0, 2q̇̄/h²)`,
//! `∂ȳ_h/∂(q0, q1) = (0, ±I/h²)`.
//!
//! What does not live here: forces (see [`crate::transcription::dmoc`]) and the continuous
//! Lagrangian's own derivatives (see [`crate::lagrangian`]).

use crate::jet::{Order, ScalarJet};
use crate::system::System;

/// The midpoint map `z = (q0, q1), h ↦ ȳ` of one interval.
#[derive(Clone, Debug)]
pub struct MidpointMap {
    /// Number of coordinates.
    pub n: usize,
    /// The step.
    pub h: f64,
    /// `ȳ = (q̄, q̇̄)`.
    pub y: Vec<f64>,
}

impl MidpointMap {
    /// The midpoint and velocity of the interval `[q0, q1]` of length `h`.
    pub fn new(q0: &[f64], q1: &[f64], h: f64) -> Self {
        let n = q0.len();
        let mut y = vec![0.0; 2 * n];
        for i in 0..n {
            y[i] = 0.5 * (q0[i] + q1[i]);
            y[n + i] = (q1[i] - q0[i]) / h;
        }
        MidpointMap { n, h, y }
    }

    /// `∂ȳ_r/∂z_c` for r over ȳ (2n) and c over z (2n).
    #[inline]
    pub fn p(&self, r: usize, c: usize) -> f64 {
        let n = self.n;
        let (ri, ci) = (r % n, c % n);
        if ri != ci {
            return 0.0;
        }
        match (r < n, c < n) {
            (true, _) => 0.5,
            (false, true) => -1.0 / self.h,
            (false, false) => 1.0 / self.h,
        }
    }

    /// `Pᵀ g` for a gradient `g` over ȳ: the gradient over z.
    pub fn pull_gradient(&self, g: &[f64], out: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            out[i] = 0.5 * g[i] - g[n + i] / self.h;
            out[n + i] = 0.5 * g[i] + g[n + i] / self.h;
        }
    }

    /// `Pᵀ H P` for a symmetric `H` over ȳ (2n × 2n, row-major): the Hessian over z.
    ///
    /// With `H = [[A, B], [Bᵀ, E]]` (blocks over `q̄`, `q̇̄`) and `P` as in the
    /// module header, the four n × n blocks are
    /// `(q0,q0) = A/4 − (B+Bᵀ)/2h + E/h²`, `(q0,q1) = A/4 + (B−Bᵀ)/2h − E/h²`,
    /// `(q1,q0)` its transpose, `(q1,q1) = A/4 + (B+Bᵀ)/2h + E/h²`.
    pub fn pull_hessian(&self, hy: &[f64], out: &mut [f64]) {
        let n = self.n;
        let d = 2 * n;
        let (ih, ih2) = (1.0 / self.h, 1.0 / (self.h * self.h));
        for i in 0..n {
            for j in 0..n {
                let a = 0.25 * hy[i * d + j];
                let b = hy[i * d + n + j];
                let bt = hy[(n + i) * d + j];
                let e = hy[(n + i) * d + n + j] * ih2;
                out[i * d + j] = a - 0.5 * (b + bt) * ih + e;
                out[i * d + n + j] = a + 0.5 * (b - bt) * ih - e;
                out[(n + i) * d + j] = a - 0.5 * (b - bt) * ih - e;
                out[(n + i) * d + n + j] = a + 0.5 * (b + bt) * ih + e;
            }
        }
    }

    /// `∂ȳ/∂h` (only the velocity half is non-zero): `−q̇̄/h`.
    pub fn y_h(&self, i: usize) -> f64 {
        -self.y[self.n + i] / self.h
    }

    /// Derivatives over `(q0, q1, h)` (size `2n + 1`) of `ψ(z, h) = φ(ȳ(z, h))`
    /// from the gradient and Hessian of `φ` over `ȳ`:
    ///
    /// ```text
    /// ψ_z = Pᵀ∇φ,  ψ_h = ∇φ·ȳ_h,  ψ_zz = Pᵀ∇²φ P,
    /// ψ_zh = Pᵀ∇²φ ȳ_h + (∂P/∂h)ᵀ∇φ,  ψ_hh = ȳ_hᵀ∇²φ ȳ_h + ∇φ·ȳ_hh
    /// ```
    ///
    /// `hess_out` (row-major `(2n+1)²`) is filled when `hess` is given.
    pub fn compose(
        &self,
        grad: &[f64],
        hess: Option<&[f64]>,
        grad_out: &mut [f64],
        hess_out: Option<&mut [f64]>,
    ) {
        let n = self.n;
        let d = 2 * n;
        let e = d + 1;
        let yh: Vec<f64> = (0..d)
            .map(|r| if r < n { 0.0 } else { self.y_h(r - n) })
            .collect();
        self.pull_gradient(grad, &mut grad_out[..d]);
        grad_out[d] = (0..d).map(|r| grad[r] * yh[r]).sum();
        let (Some(hy), Some(out)) = (hess, hess_out) else {
            return;
        };
        let mut zz = vec![0.0; d * d];
        self.pull_hessian(hy, &mut zz);
        for r in 0..d {
            out[r * e..r * e + d].copy_from_slice(&zz[r * d..(r + 1) * d]);
        }
        let hyh: Vec<f64> = (0..d)
            .map(|r| (0..d).map(|c| hy[r * d + c] * yh[c]).sum())
            .collect();
        let mut zh = vec![0.0; d];
        self.pull_gradient(&hyh, &mut zh);
        let h2 = self.h * self.h;
        for i in 0..n {
            zh[i] += grad[n + i] / h2;
            zh[n + i] -= grad[n + i] / h2;
        }
        for r in 0..d {
            out[r * e + d] = zh[r];
            out[d * e + r] = zh[r];
        }
        let mut hh = 0.0;
        for r in n..d {
            hh += yh[r] * hyh[r] + grad[r] * 2.0 * self.y[r] / h2;
        }
        out[d * e + d] = hh;
    }
}

/// One interval's `L_d`, `D1 L_d`, `D2 L_d` and their derivatives.
#[derive(Clone, Debug)]
pub struct StageJet {
    n: usize,
    /// `L_d(q0, q1)`.
    pub ld: f64,
    /// `D1 L_d` (n).
    pub d1: Vec<f64>,
    /// `D2 L_d` (n).
    pub d2: Vec<f64>,
    /// `∂(D1, D2)/∂(q0, q1)`: 2n × 2n row-major (rows: D1 then D2; columns: q0 then q1).
    pub jac: Vec<f64>,
    /// `∂(D1, D2)/∂h` (2n), filled when `h` is an unknown.
    pub jac_h: Vec<f64>,
    /// Hessian of `λ0·D1 + λ1·D2` over `(q0, q1)` (2n × 2n).
    pub hess: Vec<f64>,
    /// Its mixed derivative with `h` (2n).
    pub hess_h: Vec<f64>,
    /// Its second derivative in `h`.
    pub hess_hh: f64,
    lj: ScalarJet,
}

impl StageJet {
    /// Storage for `n` coordinates.
    pub fn new(n: usize) -> Self {
        StageJet {
            n,
            ld: 0.0,
            d1: vec![0.0; n],
            d2: vec![0.0; n],
            jac: vec![0.0; 4 * n * n],
            jac_h: vec![0.0; 2 * n],
            hess: vec![0.0; 4 * n * n],
            hess_h: vec![0.0; 2 * n],
            hess_hh: 0.0,
            lj: ScalarJet::new(2 * n),
        }
    }

    /// Evaluates the stage `[q0, q1]` of length `h`.
    ///
    /// `order` decides whether the Jacobian is wanted; `lambda = Some((λ0, λ1))`
    /// also computes the Hessian of `λ0·D1 L_d + λ1·D2 L_d`; `with_h` adds the
    /// derivatives in `h`.
    pub fn evaluate(
        &mut self,
        sys: &dyn System,
        q0: &[f64],
        q1: &[f64],
        h: f64,
        order: Order,
        lambda: Option<(&[f64], &[f64])>,
        with_h: bool,
    ) {
        // λ = 0 (a cold start's first iteration): Φ vanishes, and with it its
        // Hessian and h-derivatives, so the jet of L is needed to second order
        // only, not with D³L[w] (on the fish strike 3.2 µs a stage, not 7.0).
        if let Some((l0, l1)) = lambda
            && l0.iter().chain(l1).all(|&v| v == 0.0)
        {
            self.evaluate(sys, q0, q1, h, order.max(Order::Gradient), None, with_h);
            self.hess.fill(0.0);
            self.hess_h.fill(0.0);
            self.hess_hh = 0.0;
            return;
        }
        let n = self.n;
        let d = 2 * n;
        let map = MidpointMap::new(q0, q1, h);
        let w = lambda.map(|(l0, l1)| {
            let mut w = vec![0.0; d];
            for i in 0..n {
                w[i] = 0.5 * h * (l0[i] + l1[i]);
                w[n + i] = l1[i] - l0[i];
            }
            w
        });
        let lorder = match (order, lambda.is_some()) {
            (_, true) => Order::Hessian,
            (Order::Value, false) => Order::Gradient,
            (_, false) => Order::Hessian,
        };
        sys.lagrangian_jet(&map.y, lorder, w.as_deref(), &mut self.lj);
        let lj = &self.lj;
        let (lq, lv) = lj.grad.split_at(n);
        self.ld = h * lj.value;
        for i in 0..n {
            self.d1[i] = 0.5 * h * lq[i] - lv[i];
            self.d2[i] = 0.5 * h * lq[i] + lv[i];
        }
        if order == Order::Value && lambda.is_none() {
            return;
        }
        // Jacobian of (D1, D2) = ∇_z L_d: h Pᵀ ∇²L P.
        map.pull_hessian(&lj.hess, &mut self.jac);
        for x in self.jac.iter_mut() {
            *x *= h;
        }
        let hy = |r: usize, c: usize| lj.hess[r * d + c];
        let v = &map.y[n..];
        if with_h {
            // ∂D1/∂h = ½L_q − ½ L_qq̇ q̇̄ + L_q̇q̇ q̇̄/h ; ∂D2/∂h = ½L_q − ½ L_qq̇ q̇̄ − L_q̇q̇ q̇̄/h
            for i in 0..n {
                let bv: f64 = (0..n).map(|k| hy(i, n + k) * v[k]).sum();
                let ev: f64 = (0..n).map(|k| hy(n + i, n + k) * v[k]).sum();
                self.jac_h[i] = 0.5 * lq[i] - 0.5 * bv + ev / h;
                self.jac_h[n + i] = 0.5 * lq[i] - 0.5 * bv - ev / h;
            }
        }
        let (Some((l0, l1)), Some(w)) = (lambda, w.as_ref()) else {
            return;
        };
        // Hessian of Φ over z: Pᵀ D³L[w] P.
        map.pull_hessian(&lj.third, &mut self.hess);
        if !with_h {
            return;
        }
        let a: Vec<f64> = (0..n).map(|i| l0[i] + l1[i]).collect();
        // g = ∇²L w (over ȳ); ga = ∇²L (a, 0).
        let g: Vec<f64> = (0..d)
            .map(|r| (0..d).map(|c| hy(r, c) * w[c]).sum())
            .collect();
        let ga: Vec<f64> = (0..d)
            .map(|r| (0..n).map(|c| hy(r, c) * a[c]).sum())
            .collect();
        let yh: Vec<f64> = (0..d)
            .map(|r| if r < n { 0.0 } else { map.y_h(r - n) })
            .collect();
        // T ȳ_h
        let t_yh: Vec<f64> = (0..d)
            .map(|r| (0..d).map(|c| lj.third[r * d + c] * yh[c]).sum())
            .collect();
        // Φ_zh = ½ Pᵀ ga + Pᵀ (T ȳ_h) + (g_q̇/h², −g_q̇/h²)
        let mut tmp = vec![0.0; d];
        let s: Vec<f64> = (0..d).map(|r| 0.5 * ga[r] + t_yh[r]).collect();
        map.pull_gradient(&s, &mut tmp);
        for i in 0..n {
            self.hess_h[i] = tmp[i] + g[n + i] / (h * h);
            self.hess_h[n + i] = tmp[n + i] - g[n + i] / (h * h);
        }
        // Φ_hh = ga·ȳ_h + ȳ_hᵀ T ȳ_h + g·ȳ_hh, ȳ_hh = (0, 2q̇̄/h²)
        let mut phh = 0.0;
        for r in n..d {
            let yhh = 2.0 * v[r - n] / (h * h);
            phh += ga[r] * yh[r] + yh[r] * t_yh[r] + g[r] * yhh;
        }
        self.hess_hh = phh;
    }

    /// `∂D_a/∂z_c` where `a < n` indexes D1 and `a ≥ n` D2; `c` indexes (q0, q1).
    #[inline]
    pub fn jac_at(&self, a: usize, c: usize) -> f64 {
        self.jac[a * 2 * self.n + c]
    }
}

/// The discrete Lagrangian alone, `L_d(q0, q1) = h L(ȳ)`.
pub fn discrete_lagrangian(sys: &dyn System, q0: &[f64], q1: &[f64], h: f64) -> f64 {
    let map = MidpointMap::new(q0, q1, h);
    let mut j = ScalarJet::new(2 * q0.len());
    sys.lagrangian_jet(&map.y, Order::Value, None, &mut j);
    h * j.value
}

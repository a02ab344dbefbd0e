//! The continuous Lagrangian `L(q, q̇)` and its exact derivatives.
//!
//! Two paths compute the jet of `L` over `y = (q, q̇)` (value, gradient,
//! Hessian and the contracted third derivative `D³L[w]`):
//!
//! - [`general_jet`]: any Lagrangian; num-dual numbers are seeded for the
//!   entries of `y` the Lagrangian mentions.
//! - [`mass_matrix_jet`]: a mechanical Lagrangian `L = ½ q̇ᵀ M(q) q̇ − V(q)`.
//!   `M` and `V` are differentiated in the space of the coordinates they really
//!   depend on (three angles for a rigid body), and the chain rule to `y` is
//!   applied once, here, in plain `f64`:
//!
//!   ```text
//!   L_q[a]   = ½ q̇ᵀ M_a q̇ − V_a              L_q̇ = M q̇
//!   L_qq[ab] = ½ q̇ᵀ M_ab q̇ − V_ab           L_qq̇[a] = M_a q̇        L_q̇q̇ = M
//!   D³L[w]:  q̇q̇: Σ_c M_c w_c
//!            qq̇[a]: (Σ_c M_ac w_c) q̇ + M_a w_q̇
//!            qq[ab]: ½ q̇ᵀ(Σ_c M_abc w_c)q̇ + q̇ᵀ M_ab w_q̇ − Σ_c V_abc w_c
//!   ```
//!
//! Also here: the momentum `p = ∂L/∂q̇` and its inverse (the Legendre
//! transform), and the Euler–Lagrange acceleration used by reference
//! integrators. What does not live here: the discrete Lagrangian (see
//! [`crate::discrete_lagrangian`]).

use std::cell::RefCell;

use nalgebra::{DMatrix, DVector};

use crate::jet::{self, CompactJet, Order, ScalarFn, ScalarJet, VectorFn, VectorJet};
use crate::system::System;

/// Failures of the continuous mechanics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MechanicsError {
    /// `∂²L/∂q̇²` is singular: velocities cannot be recovered from momenta.
    #[error("the kinetic Hessian ∂²L/∂q̇² is singular at q = {q:?}")]
    SingularKineticHessian {
        /// The configuration.
        q: Vec<f64>,
    },
    /// Newton's method for `∂L/∂q̇(q, q̇) = p` did not converge.
    #[error(
        "could not recover the velocity from the momentum at q = {q:?} (residual {residual:e})"
    )]
    LegendreNotConverged {
        /// The configuration.
        q: Vec<f64>,
        /// The final residual norm.
        residual: f64,
    },
    /// A value that should be finite is not.
    #[error("non-finite value in {what}")]
    NotFinite {
        /// What was being computed.
        what: &'static str,
    },
    /// Inputs of the wrong size or out of range.
    #[error("invalid input: {0}")]
    Input(String),
}

/// Jet of a general Lagrangian over `y`, seeding only the `K` entries in `active`.
pub fn general_jet<const K: usize, F: ScalarFn>(
    f: &F,
    y: &[f64],
    active: &[usize; K],
    order: Order,
    w: Option<&[f64]>,
    out: &mut ScalarJet,
) {
    match w {
        Some(w) => jet::scalar_jet3(f, y, active, w, out),
        None => jet::scalar_jet(f, y, active, order, out),
    }
}

struct MassScratch {
    m: CompactJet,
    v: ScalarJet,
    /// The outputs of the mass kernel, `0..n (n + 1) / 2`.
    outputs: Vec<usize>,
    /// `(i, j)`, `i ≤ j`, of each output: the upper triangle row by row.
    entry: Vec<(usize, usize)>,
    /// `M q̇` (n).
    mv: Vec<f64>,
    /// `M_a q̇` over the active coordinates (k × n).
    mav: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<Vec<MassScratch>> = const { RefCell::new(Vec::new()) };
}

/// Jet of `L = ½ q̇ᵀ M(q) q̇ − V(q)` over `y = (q, q̇)`.
///
/// `mass` evaluates the `NU = n (n + 1) / 2` entries of the upper triangle
/// of the symmetric `M`, row by row (`M_00, M_01, …, M_0,n−1, M_11, …`),
/// from `q`, depending only on the `KM` coordinates in `mass_active`;
/// `potential` (if any) depends only on the `KV` coordinates in
/// `potential_active`. Entries that are identically zero (the off-diagonal
/// blocks of a rigid body) are skipped. The lower triangle is not returned:
/// a full `n × n` output was 15 more hyper-dual numbers (3 KB for a rigid
/// body) zeroed on every call and never read.
#[allow(clippy::too_many_arguments)]
pub fn mass_matrix_jet<
    const KM: usize,
    const KV: usize,
    const NU: usize,
    FM: VectorFn,
    FV: ScalarFn,
>(
    mass: &FM,
    mass_active: &[usize; KM],
    potential: Option<&FV>,
    potential_active: &[usize; KV],
    y: &[f64],
    order: Order,
    w: Option<&[f64]>,
    out: &mut ScalarJet,
) {
    let n = y.len() / 2;
    debug_assert_eq!(out.dim(), 2 * n);
    debug_assert_eq!(NU, n * (n + 1) / 2);
    let (q, v) = y.split_at(n);
    let mut scratch = SCRATCH
        .with(|s| s.borrow_mut().pop())
        .filter(|s| s.m.m == NU && s.m.k == KM)
        .unwrap_or_else(|| MassScratch {
            m: CompactJet::new(NU, KM),
            v: ScalarJet::new(n),
            outputs: (0..NU).collect(),
            entry: (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect(),
            mv: vec![0.0; n],
            mav: vec![0.0; KM * n],
        });
    let order = if w.is_some() { Order::Hessian } else { order };
    let wq = w.map(|w| &w[..n]);
    let outputs = std::mem::take(&mut scratch.outputs);
    jet::vector_jet_compact::<KM, NU, _>(mass, q, mass_active, order, wq, &outputs, &mut scratch.m);
    scratch.outputs = outputs;
    match (potential, wq) {
        (None, _) => scratch.v.clear(),
        (Some(p), Some(wq)) => jet::scalar_jet3(p, q, potential_active, wq, &mut scratch.v),
        (Some(p), None) => jet::scalar_jet(p, q, potential_active, order, &mut scratch.v),
    }
    assemble(n, mass_active, &mut scratch, v, order, w, out);
    SCRATCH.with(|s| s.borrow_mut().push(scratch));
}

/// The chain rule of [`mass_matrix_jet`] (module header), in plain `f64`,
/// over the active coordinates `act` of `M` (`a`, `b`, `c` index `act`) and
/// the live upper-triangle entries `e` of `M`, `entry[e] = (i, j)`: an off-diagonal entry
/// stands for both `(i, j)` and `(j, i)`.
fn assemble<const K: usize>(
    n: usize,
    act: &[usize; K],
    s: &mut MassScratch,
    v: &[f64],
    order: Order,
    w: Option<&[f64]>,
    out: &mut ScalarJet,
) {
    let MassScratch {
        m: mj,
        v: vj,
        mv,
        mav,
        entry,
        ..
    } = s;
    let d = 2 * n;
    let live = &mj.live;
    let ij = |e: usize| entry[e];
    // M v
    mv.fill(0.0);
    for &e in live {
        let (i, j) = ij(e);
        let m = mj.value[e];
        mv[i] += m * v[j];
        if i != j {
            mv[j] += m * v[i];
        }
    }
    out.value = 0.5 * (0..n).map(|i| v[i] * mv[i]).sum::<f64>() - vj.value;
    out.grad.fill(0.0);
    out.hess.fill(0.0);
    out.third.fill(0.0);
    if order == Order::Value {
        return;
    }
    // (M_a v)_i = Σ_j ∂_a M_ij v_j
    mav.fill(0.0);
    for &e in live {
        let (i, j) = ij(e);
        for a in 0..K {
            let ma = mj.jac(e, a);
            mav[a * n + i] += ma * v[j];
            if i != j {
                mav[a * n + j] += ma * v[i];
            }
        }
    }
    for (a, &ca) in act.iter().enumerate() {
        out.grad[ca] = 0.5 * (0..n).map(|i| v[i] * mav[a * n + i]).sum::<f64>();
    }
    for i in 0..n {
        out.grad[i] -= vj.grad[i];
    }
    out.grad[n..].copy_from_slice(mv);
    if order == Order::Gradient {
        return;
    }
    // ½ vᵀ M_ab v (qq), M_a v (qq̇) and M (q̇q̇).
    for &e in live {
        let (i, j) = ij(e);
        let c = if i == j { 0.5 } else { 1.0 } * v[i] * v[j];
        for (a, &ca) in act.iter().enumerate() {
            for (b, &cb) in act.iter().enumerate() {
                out.hess[ca * d + cb] += c * mj.hess(e, a, b);
            }
        }
        out.hess[(n + i) * d + n + j] = mj.value[e];
        out.hess[(n + j) * d + n + i] = mj.value[e];
    }
    for (a, &ca) in act.iter().enumerate() {
        for i in 0..n {
            let x = mav[a * n + i];
            out.hess[ca * d + n + i] = x;
            out.hess[(n + i) * d + ca] = x;
        }
    }
    for i in 0..n {
        for j in 0..n {
            out.hess[i * d + j] -= vj.hess[i * n + j];
        }
    }
    let Some(w) = w else { return };
    let (wq, wv) = w.split_at(n);
    let wa: [f64; K] = std::array::from_fn(|c| wq[act[c]]);
    for &e in live {
        let (i, j) = ij(e);
        // q̇q̇ block: Σ_c M_c w_c
        let t: f64 = (0..K).map(|c| mj.jac(e, c) * wa[c]).sum();
        out.third[(n + i) * d + n + j] = t;
        out.third[(n + j) * d + n + i] = t;
        let vv = if i == j { 0.5 } else { 1.0 } * v[i] * v[j];
        let vw = if i == j {
            v[i] * wv[i]
        } else {
            v[i] * wv[j] + v[j] * wv[i]
        };
        for (a, &ca) in act.iter().enumerate() {
            // qq̇ block (row a): (Σ_c M_ac w_c) v + M_a w_q̇
            let mac_w: f64 = (0..K).map(|c| mj.hess(e, a, c) * wa[c]).sum();
            let ma = mj.jac(e, a);
            out.third[ca * d + n + i] += mac_w * v[j] + ma * wv[j];
            if i != j {
                out.third[ca * d + n + j] += mac_w * v[i] + ma * wv[i];
            }
            // qq block: ½ vᵀ(Σ_c M_abc w_c)v + vᵀ M_ab w_q̇
            for (b, &cb) in act.iter().enumerate() {
                out.third[ca * d + cb] += vv * mj.third(e, a, b) + vw * mj.hess(e, a, b);
            }
        }
    }
    for &ca in act {
        for i in 0..n {
            out.third[(n + i) * d + ca] = out.third[ca * d + n + i];
        }
    }
    // − Σ_c V_abc w_c
    for i in 0..n {
        for j in 0..n {
            out.third[i * d + j] -= vj.third[i * n + j];
        }
    }
}

/// `y = (q, q̇)` as one vector.
pub fn stack(q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut y = Vec::with_capacity(q.len() + v.len());
    y.extend_from_slice(q);
    y.extend_from_slice(v);
    y
}

/// The momentum `p = ∂L/∂q̇ (q, q̇)`.
pub fn momentum(sys: &dyn System, q: &[f64], v: &[f64]) -> Vec<f64> {
    let n = q.len();
    let mut j = ScalarJet::new(2 * n);
    sys.lagrangian_jet(&stack(q, v), Order::Gradient, None, &mut j);
    j.grad[n..].to_vec()
}

/// The energy `E = p·q̇ − L` at `(q, q̇)`.
pub fn energy(sys: &dyn System, q: &[f64], v: &[f64]) -> f64 {
    let n = q.len();
    let mut j = ScalarJet::new(2 * n);
    sys.lagrangian_jet(&stack(q, v), Order::Gradient, None, &mut j);
    (0..n).map(|i| j.grad[n + i] * v[i]).sum::<f64>() - j.value
}

fn kinetic_block(j: &ScalarJet, n: usize, row0: usize, col0: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, k| j.hess[(row0 + i) * 2 * n + col0 + k])
}

/// Inverse Legendre transform: the velocity `q̇` with `∂L/∂q̇(q, q̇) = p`.
///
/// Newton's method from `guess`; exact in one step for a Lagrangian quadratic in `q̇`.
pub fn velocity_from_momentum(
    sys: &dyn System,
    q: &[f64],
    p: &[f64],
    guess: &[f64],
) -> Result<Vec<f64>, MechanicsError> {
    let n = q.len();
    let mut v = guess.to_vec();
    let mut j = ScalarJet::new(2 * n);
    let scale = 1.0 + p.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let mut residual = f64::INFINITY;
    for _ in 0..50 {
        sys.lagrangian_jet(&stack(q, &v), Order::Hessian, None, &mut j);
        let r = DVector::from_fn(n, |i, _| j.grad[n + i] - p[i]);
        residual = r.amax();
        if !residual.is_finite() {
            return Err(MechanicsError::NotFinite {
                what: "the momentum residual",
            });
        }
        if residual <= 1e-13 * scale {
            return Ok(v);
        }
        let m = kinetic_block(&j, n, n, n);
        let dv = m
            .lu()
            .solve(&r)
            .ok_or_else(|| MechanicsError::SingularKineticHessian { q: q.to_vec() })?;
        for i in 0..n {
            v[i] -= dv[i];
        }
    }
    Err(MechanicsError::LegendreNotConverged {
        q: q.to_vec(),
        residual,
    })
}

/// The Euler–Lagrange acceleration: `q̈` solving `L_q̇q̇ q̈ = L_q − L_q̇q q̇ + Q(q, u)`.
pub fn acceleration(
    sys: &dyn System,
    q: &[f64],
    v: &[f64],
    u: &[f64],
) -> Result<Vec<f64>, MechanicsError> {
    let info = sys.info();
    let n = q.len();
    if n != info.nq() || v.len() != n || u.len() != info.nu() {
        return Err(MechanicsError::Input(format!(
            "{} has {} coordinates and {} controls; got q, q̇, u of lengths {}, {}, {}",
            info.name,
            info.nq(),
            info.nu(),
            n,
            v.len(),
            u.len()
        )));
    }
    let mut j = ScalarJet::new(2 * n);
    sys.lagrangian_jet(&stack(q, v), Order::Hessian, None, &mut j);
    let mut f = VectorJet::new(n, n + u.len());
    sys.forces_jet(&stack(q, u), Order::Value, &mut f);
    let rhs = DVector::from_fn(n, |i, _| {
        let lvq_v: f64 = (0..n).map(|k| j.hess[(n + i) * 2 * n + k] * v[k]).sum();
        j.grad[i] - lvq_v + f.value[i]
    });
    let m = kinetic_block(&j, n, n, n);
    let a = m
        .lu()
        .solve(&rhs)
        .ok_or_else(|| MechanicsError::SingularKineticHessian { q: q.to_vec() })?;
    if a.iter().any(|x| !x.is_finite()) {
        return Err(MechanicsError::NotFinite {
            what: "the Euler–Lagrange acceleration",
        });
    }
    Ok(a.iter().copied().collect())
}

//! Generalized forces `Q(q, u)`, and the input-matrix path `Q = B(q) u`.
//!
//! A problem file gives its forces either per coordinate (`forces { ... }`,
//! differentiated in the space of the variables they mention) or as an input
//! matrix (`input_matrix { B(q) }`). For the latter, `B` is differentiated in
//! the space of the coordinates it depends on and the chain rule is applied
//! once, here:
//!
//! ```text
//! Q_i = Σ_j B_ij u_j      ∂Q_i/∂q_a = Σ_j ∂_a B_ij u_j      ∂Q_i/∂u_j = B_ij
//! ∂²Q_i/∂q_a∂q_b = Σ_j ∂_ab B_ij u_j      ∂²Q_i/∂q_a∂u_j = ∂_a B_ij      ∂²Q_i/∂u² = 0
//! ```
//!
//! What does not live here: the discrete forces `f±` (see [`crate::transcription::dmoc`]).

use std::cell::RefCell;

use crate::jet::{self, CompactJet, Order, VectorFn, VectorJet};

/// A compact jet of `B` and the list of all its entries (what is extracted).
type Scratch = (CompactJet, Vec<usize>);

thread_local! {
    static SCRATCH: RefCell<Vec<Scratch>> = const { RefCell::new(Vec::new()) };
}

/// Jet of `Q = B(q) u` over `x = (q, u)`; `input` evaluates the `NM = n × m`
/// entries of `B` (row-major) from `q`, depending only on the `KB`
/// coordinates in `active`. Entries of `B` that are identically zero are
/// skipped.
pub fn input_matrix_jet<const KB: usize, const NM: usize, F: VectorFn>(
    input: &F,
    active: &[usize; KB],
    n: usize,
    x: &[f64],
    order: Order,
    out: &mut VectorJet,
) {
    with_jet_of_b::<KB, NM, F>(input, active, n, x, order, |bj, u| {
        fill_value_and_jacobian(bj, active, n, u, order, out);
        if order < Order::Hessian {
            return;
        }
        let (m, d) = (u.len(), n + u.len());
        for &e in &bj.live {
            let (i, j) = (e / m, e % m);
            let block = &mut out.hess[i * d * d..(i + 1) * d * d];
            for (a, &ca) in active.iter().enumerate() {
                for (b, &cb) in active.iter().enumerate() {
                    block[ca * d + cb] += bj.hess(e, a, b) * u[j];
                }
                let v = bj.jac(e, a);
                block[ca * d + n + j] = v;
                block[(n + j) * d + ca] = v;
            }
        }
    });
}

/// [`input_matrix_jet`] to first order (`Q` and `∂Q`), and in place of the
/// `n` Hessians `∇²Q_i` their contraction `Σ_i μ_i ∇²Q_i`, added to `hess`
/// ((n + m) × (n + m), row-major): what the NLP Hessian needs of the forces.
///
/// The sums run in the order [`System::forces_jet_contracted`]'s default
/// sums [`input_matrix_jet`]'s Hessians, so the result is bit for bit that
/// contraction, without the `n (n + m)²` dense Hessian entries (864 per
/// node for the fish, cleared, written and read once per evaluation).
///
/// [`System::forces_jet_contracted`]: crate::system::System::forces_jet_contracted
#[allow(clippy::too_many_arguments)]
pub fn input_matrix_jet_contracted<const KB: usize, const NM: usize, F: VectorFn>(
    input: &F,
    active: &[usize; KB],
    n: usize,
    x: &[f64],
    mu: &[f64],
    out: &mut VectorJet,
    hess: &mut [f64],
) {
    debug_assert_eq!(mu.len(), n);
    // μ = 0 (a cold start's first iteration): no Hessian to contract.
    let order = if mu.iter().all(|&m| m == 0.0) {
        Order::Gradient
    } else {
        Order::Hessian
    };
    with_jet_of_b::<KB, NM, F>(input, active, n, x, order, |bj, u| {
        fill_value_and_jacobian(bj, active, n, u, Order::Gradient, out);
        let (m, d) = (u.len(), n + u.len());
        // The live entries come in increasing `e = i m + j`: row by row.
        let mut live = bj.live.as_slice();
        for (i, &mu_i) in mu.iter().enumerate() {
            let len = live.iter().take_while(|&&e| e / m == i).count();
            let (row, rest) = live.split_at(len);
            live = rest;
            if mu_i == 0.0 {
                continue;
            }
            // ∂²Q_i/∂q_a∂q_b = Σ_j ∂_ab B_ij u_j
            let mut qq = [[0.0; KB]; KB];
            for &e in row {
                let j = e % m;
                for (a, qa) in qq.iter_mut().enumerate() {
                    for (b, v) in qa.iter_mut().enumerate() {
                        *v += bj.hess(e, a, b) * u[j];
                    }
                }
            }
            for (a, &ca) in active.iter().enumerate() {
                for (b, &cb) in active.iter().enumerate() {
                    hess[ca * d + cb] += mu_i * qq[a][b];
                }
            }
            // ∂²Q_i/∂q_a∂u_j = ∂_a B_ij
            for &e in row {
                let j = e % m;
                for (a, &ca) in active.iter().enumerate() {
                    let v = mu_i * bj.jac(e, a);
                    hess[ca * d + n + j] += v;
                    hess[(n + j) * d + ca] += v;
                }
            }
        }
    });
}

/// Runs `body` on the compact jet of `B` at `q` (to `order`) and `u`.
fn with_jet_of_b<const KB: usize, const NM: usize, F: VectorFn>(
    input: &F,
    active: &[usize; KB],
    n: usize,
    x: &[f64],
    order: Order,
    body: impl FnOnce(&CompactJet, &[f64]),
) {
    let (q, u) = x.split_at(n);
    debug_assert_eq!(NM, n * u.len());
    let mut scratch = SCRATCH
        .with(|s| s.borrow_mut().pop())
        .filter(|b| b.0.m == NM && b.0.k == KB)
        .unwrap_or_else(|| (CompactJet::new(NM, KB), (0..NM).collect()));
    let (bj, all) = (&mut scratch.0, &scratch.1);
    jet::vector_jet_compact::<KB, NM, _>(input, q, active, order, None, all, bj);
    body(bj, u);
    SCRATCH.with(|s| s.borrow_mut().push(scratch));
}

/// `Q = B u` and, from [`Order::Gradient`] on, `∂Q/∂q = Σ_j ∂_a B_ij u_j`,
/// `∂Q/∂u = B`, into `out` (cleared to `order` first).
fn fill_value_and_jacobian<const KB: usize>(
    bj: &CompactJet,
    active: &[usize; KB],
    n: usize,
    u: &[f64],
    order: Order,
    out: &mut VectorJet,
) {
    let (m, d) = (u.len(), n + u.len());
    out.clear(order);
    for &e in &bj.live {
        let (i, j) = (e / m, e % m);
        out.value[i] += bj.value[e] * u[j];
        if order >= Order::Gradient {
            for (a, &ca) in active.iter().enumerate() {
                out.jac[i * d + ca] += bj.jac(e, a) * u[j];
            }
            out.jac[i * d + n + j] = bj.value[e];
        }
    }
}

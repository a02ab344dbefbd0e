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
//! What does not live here: the discrete forces `f±` (see [`crate::del`]).

use std::cell::RefCell;

use crate::jet::{self, CompactJet, Order, VectorFn, VectorJet};

thread_local! {
    static SCRATCH: RefCell<Vec<CompactJet>> = const { RefCell::new(Vec::new()) };
}

/// Jet of `Q = B(q) u` over `x = (q, u)`; `input` evaluates the `n × m`
/// entries of `B` (row-major) from `q`, depending only on the `KB`
/// coordinates in `active`.
pub fn input_matrix_jet<const KB: usize, F: VectorFn>(
    input: &F,
    active: &[usize; KB],
    n: usize,
    x: &[f64],
    order: Order,
    out: &mut VectorJet,
) {
    let m = x.len() - n;
    let d = n + m;
    let (q, u) = x.split_at(n);
    let mut bj = SCRATCH
        .with(|s| s.borrow_mut().pop())
        .filter(|b| b.m == n * m && b.k == KB)
        .unwrap_or_else(|| CompactJet::new(n * m, KB));
    jet::vector_jet_compact(input, q, active, order, None, &mut bj);
    out.clear(order);
    for i in 0..n {
        out.value[i] = (0..m).map(|j| bj.value[i * m + j] * u[j]).sum();
    }
    if order >= Order::Gradient {
        for i in 0..n {
            for (a, &ca) in active.iter().enumerate() {
                out.jac[i * d + ca] = (0..m).map(|j| bj.jac(i * m + j, a) * u[j]).sum();
            }
            for j in 0..m {
                out.jac[i * d + n + j] = bj.value[i * m + j];
            }
        }
    }
    if order >= Order::Hessian {
        for i in 0..n {
            let block = &mut out.hess[i * d * d..(i + 1) * d * d];
            for (a, &ca) in active.iter().enumerate() {
                for (b, &cb) in active.iter().enumerate() {
                    block[ca * d + cb] = (0..m).map(|j| bj.hess(i * m + j, a, b) * u[j]).sum();
                }
                for j in 0..m {
                    let v = bj.jac(i * m + j, a);
                    block[ca * d + n + j] = v;
                    block[(n + j) * d + ca] = v;
                }
            }
        }
    }
    SCRATCH.with(|s| s.borrow_mut().push(bj));
}

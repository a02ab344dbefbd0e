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
    let m = x.len() - n;
    let d = n + m;
    let (q, u) = x.split_at(n);
    debug_assert_eq!(NM, n * m);
    let mut scratch = SCRATCH
        .with(|s| s.borrow_mut().pop())
        .filter(|b| b.0.m == NM && b.0.k == KB)
        .unwrap_or_else(|| (CompactJet::new(NM, KB), (0..NM).collect()));
    let (bj, all) = (&mut scratch.0, &scratch.1);
    jet::vector_jet_compact::<KB, NM, _>(input, q, active, order, None, all, bj);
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
        if order >= Order::Hessian {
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
    }
    SCRATCH.with(|s| s.borrow_mut().push(scratch));
}

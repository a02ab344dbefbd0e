//! The termination measures: scaled dual infeasibility, primal infeasibility,
//! complementarity, and IPOPT's overall scaled NLP error.
//!
//! ```text
//! E = max( ‖∇f + Jᵀλ + z‖∞ / s_d ,  ‖c − proj(c)‖∞ ,  compl / s_c )
//! s_d = max(s_max, (‖λ‖₁ + ‖z‖₁)/(m + n)) / s_max,   s_c = max(s_max, ‖z‖₁/n) / s_max,   s_max = 100
//! ```
//!
//! Complementarity counts `|λ_i|·slack_i` for inequalities and `|z_j|·slack_j`
//! for bounds; a multiplier of the wrong sign counts in full, so an
//! iterate whose multipliers violate their signs is never declared optimal.

use super::model::{Model, Point, RowKind};

const S_MAX: f64 = 100.0;

/// The measures at one iterate (scaled unless said otherwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measures {
    /// `‖∇f + Jᵀλ + z‖∞`.
    pub dual: f64,
    /// The same, unscaled.
    pub dual_unscaled: f64,
    /// Scaled `‖c − proj(c)‖∞`.
    pub primal: f64,
    /// Unscaled `‖c − proj(c)‖∞`.
    pub primal_unscaled: f64,
    /// Complementarity and sign violations.
    pub complementarity: f64,
    /// The overall scaled error `E`.
    pub error: f64,
}

/// Computes the measures at `pt` with multipliers `lambda`, `z`.
pub fn measure(model: &Model, pt: &Point, lambda: &[f64], z: &[f64]) -> Measures {
    let (n, m) = (model.n, model.m);
    let mut r = vec![0.0; n];
    model.jac_t_mul(&pt.jac, lambda, &mut r);
    let mut dual = 0.0f64;
    for j in 0..n {
        if model.x_lo[j] == model.x_hi[j] {
            continue; // a fixed variable's multiplier absorbs its row
        }
        dual = dual.max((pt.g[j] + r[j] + z[j]).abs());
    }
    let (_, primal) = model.violation(&pt.c);
    let mut compl = 0.0f64;
    for i in 0..m {
        if model.kind[i] == RowKind::Equality {
            continue;
        }
        let l = lambda[i];
        let c = pt.c[i];
        let v = if l < 0.0 {
            if model.c_lo[i].is_finite() {
                -l * (c - model.c_lo[i]).abs()
            } else {
                -l
            }
        } else if l > 0.0 {
            if model.c_hi[i].is_finite() {
                l * (model.c_hi[i] - c).abs()
            } else {
                l
            }
        } else {
            0.0
        };
        compl = compl.max(v);
    }
    for j in 0..n {
        let (lo, hi, x, zj) = (model.x_lo[j], model.x_hi[j], pt.x[j], z[j]);
        if lo == hi {
            continue;
        }
        let v = if zj < 0.0 {
            if lo.is_finite() { -zj * (x - lo) } else { -zj }
        } else if zj > 0.0 {
            if hi.is_finite() { zj * (hi - x) } else { zj }
        } else {
            0.0
        };
        compl = compl.max(v);
    }
    let l1: f64 = lambda.iter().map(|v| v.abs()).sum::<f64>();
    let z1: f64 = z.iter().map(|v| v.abs()).sum::<f64>();
    let s_d = (S_MAX.max((l1 + z1) / ((m + n).max(1)) as f64)) / S_MAX;
    let s_c = (S_MAX.max(z1 / n.max(1) as f64)) / S_MAX;
    Measures {
        dual,
        dual_unscaled: dual / model.obj_scale,
        primal,
        primal_unscaled: model.unscaled_violation(&pt.c),
        complementarity: compl,
        error: (dual / s_d).max(primal).max(compl / s_c),
    }
}

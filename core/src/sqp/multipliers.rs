//! Least-squares multiplier estimates.
//!
//! The multipliers that best satisfy stationarity at a point, on a working
//! set `W` (its constraint rows, its variables held at bounds):
//!
//! ```text
//! λ_LS = argmin_λ ‖∇f + J_Wᵀλ‖²  over the free variables,
//! ```
//!
//! one solve with the solver's own KKT factorization (`H = I`, `δ_c` tiny):
//!
//! ```text
//! [ I    J_Wᵀ   ] [ d ]   [ −∇f ]
//! [ J_W  −δ_c I ] [ λ ] = [  0  ]     ⇔    J_W J_Wᵀ λ ≈ −J_W ∇f.
//! ```
//!
//! The SQP takes them in place of multipliers that have blown up (a Newton
//! step on nearly dependent constraints can multiply them by 10⁶ in one
//! iteration; the Lagrangian Hessian they weigh then needs a regularization
//! of 10¹⁸ and every step is crushed). What does not live here: when the
//! solver resets them (see [`super::solver`]).

use super::kkt::{InertiaSettings, Kkt};
use super::model::{Model, Point};
use super::step::{Activity, WorkingSet};

/// The constraint regularization `δ_c` of the estimate (dependent rows share their multiplier).
const DELTA_C: f64 = 1e-8;

/// Least-squares multipliers `(λ, z)` at `pt` on the working set `ws`
/// (`z` of the held variables from stationarity, zero elsewhere); `None` if
/// the system cannot be factored.
pub fn least_squares(
    model: &Model,
    pt: &Point,
    ws: &WorkingSet,
    kkt: &mut Kkt,
    inertia: &InertiaSettings,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let (n, m) = (model.n, model.m);
    let roles = ws.roles();
    let zero_hess = vec![0.0; model.structure.hessian_len()];
    kkt.assemble(&zero_hess, &pt.jac, &roles);
    if !kkt.factor_at(1.0, DELTA_C, inertia) {
        return None;
    }
    let mut rhs = vec![0.0; n + m];
    for j in 0..n {
        if ws.vars[j] == Activity::Inactive {
            rhs[j] = -pt.g[j];
        }
    }
    kkt.solve(&mut rhs, 1);
    let lambda = rhs[n..].to_vec();
    if lambda.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut jl = vec![0.0; n];
    model.jac_t_mul(&pt.jac, &lambda, &mut jl);
    let z = (0..n)
        .map(|j| {
            if ws.vars[j] == Activity::Inactive {
                0.0
            } else {
                -(pt.g[j] + jl[j])
            }
        })
        .collect();
    Some((lambda, z))
}

/// Multipliers count as blown up when `‖λ‖∞` exceeds this many times
/// `max(1, ‖λ_LS‖∞)` of the least-squares estimate at the same point.
pub const BLOWN_UP: f64 = 1e3;

/// The least-squares estimate at `pt`, if the multipliers `lambda` have
/// blown up against it ([`BLOWN_UP`]).
pub fn reset_if_blown_up(
    model: &Model,
    pt: &Point,
    ws: &WorkingSet,
    kkt: &mut Kkt,
    inertia: &InertiaSettings,
    lambda: &[f64],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let size = lambda.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let (ls, z) = least_squares(model, pt, ws, kkt, inertia)?;
    let ls_size = ls.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    (size > BLOWN_UP * ls_size.max(1.0)).then_some((ls, z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::Bounds;
    use crate::nlp::dense::{DenseNlp, DenseProblem};
    use crate::scalar::{Dual, Real};

    /// `min x1 + x2` s.t. `x1² + x2² = 2`: optimum `(−1, −1)` with `λ = 1/2`
    /// (`∇f + λ∇c = (1, 1) + λ(−2, −2) = 0`).
    struct Circle;

    impl DenseProblem<2> for Circle {
        fn num_constraints(&self) -> usize {
            1
        }
        fn objective<D: Dual>(&self, x: &[Real<D>; 2]) -> Real<D> {
            x[0] + x[1]
        }
        fn constraints<D: Dual>(&self, x: &[Real<D>; 2], c: &mut [Real<D>]) {
            c[0] = x[0] * x[0] + x[1] * x[1] - 2.0;
        }
        fn bounds(&self) -> Bounds {
            Bounds {
                x_lo: vec![-10.0; 2],
                x_hi: vec![10.0; 2],
                c_lo: vec![0.0],
                c_hi: vec![0.0],
            }
        }
    }

    #[test]
    fn least_squares_multipliers_are_the_optimums_and_only_blown_up_ones_are_reset() {
        let mut nlp = DenseNlp::<Circle, 2>(Circle);
        let mut model = Model::new(&mut nlp).expect("valid");
        let mut kkt = Kkt::new(model.n, model.m, &model.structure).expect("pattern");
        let mut pt = model.new_point(vec![-1.0, -1.0]);
        pt.f = model.eval_fc(&pt.x, &mut pt.c).expect("values");
        model.eval_first_derivatives(&mut pt).expect("derivatives");
        let ws = WorkingSet::initial(&model, &pt);
        let inertia = InertiaSettings::default();
        let (lambda, z) = least_squares(&model, &pt, &ws, &mut kkt, &inertia).expect("estimate");
        assert!((lambda[0] - 0.5).abs() < 1e-6, "{lambda:?}");
        assert_eq!(z, vec![0.0, 0.0]);
        assert!(reset_if_blown_up(&model, &pt, &ws, &mut kkt, &inertia, &[0.7]).is_none());
        let reset = reset_if_blown_up(&model, &pt, &ws, &mut kkt, &inertia, &[1e6]);
        let (l, _) = reset.expect("a multiplier 2·10⁶ times the estimate is reset");
        assert!((l[0] - 0.5).abs() < 1e-6, "{l:?}");
    }
}

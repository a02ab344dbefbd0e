//! Finite-difference checks of every exact derivative a [`System`] provides.
//!
//! Used by the tests of every problem file and by `dmoc check`: each jet is
//! compared with central differences of the order below it (gradients with
//! values, Hessians with gradients, `D³L[w]` with Hessians along `w`), and
//! the fast Lagrangian path with the fully generic one. Central differences
//! with step `ε ≈ 1e-5 · (1 + |x|)` are accurate to about `1e-9` relative for
//! smooth functions of size one, so agreement is asked to `1e-6` relative.
//!
//! What does not live here: checks of the assembled NLP (see the transcription tests).

use crate::discrete_lagrangian::StageJet;
use crate::jet::{Order, ScalarJet, VectorJet};
use crate::system::System;

/// A small deterministic generator of test points (see [`crate::random`]).
pub type TestPoints = crate::random::Xorshift;

/// One disagreement between an exact derivative and its finite-difference estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// What was compared, e.g. `"Lagrangian Hessian"`.
    pub what: String,
    /// The entry.
    pub index: usize,
    /// The exact value.
    pub exact: f64,
    /// The estimate.
    pub estimate: f64,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} [{}]: exact {:.12e}, estimate {:.12e}",
            self.what, self.index, self.exact, self.estimate
        )
    }
}

/// Compares `exact` with `estimate` entry by entry, relative to the block's size.
pub fn compare(what: &str, exact: &[f64], estimate: &[f64], rtol: f64, out: &mut Vec<Mismatch>) {
    let scale = exact
        .iter()
        .chain(estimate)
        .fold(1.0f64, |a, x| a.max(x.abs()));
    for (i, (a, b)) in exact.iter().zip(estimate).enumerate() {
        let agree = (a - b).abs() <= rtol * scale;
        if !agree {
            out.push(Mismatch {
                what: what.to_string(),
                index: i,
                exact: *a,
                estimate: *b,
            });
        }
    }
}

fn step(x: f64) -> f64 {
    1e-5 * (1.0 + x.abs())
}

/// Central differences of `f: R^n → R^m` at `x`: the m × n Jacobian, row-major.
pub fn central_jacobian(x: &[f64], m: usize, f: &mut dyn FnMut(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let n = x.len();
    let mut jac = vec![0.0; m * n];
    let mut xp = x.to_vec();
    for j in 0..n {
        let e = step(x[j]);
        xp[j] = x[j] + e;
        let fp = f(&xp);
        xp[j] = x[j] - e;
        let fm = f(&xp);
        xp[j] = x[j];
        for i in 0..m {
            jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * e);
        }
    }
    jac
}

fn scalar_checks(
    what: &str,
    x: &[f64],
    eval: &mut dyn FnMut(&[f64], Order) -> ScalarJet,
    rtol: f64,
    out: &mut Vec<Mismatch>,
) {
    let j = eval(x, Order::Hessian);
    let g = central_jacobian(x, 1, &mut |y| vec![eval(y, Order::Value).value]);
    compare(&format!("{what} gradient"), &j.grad, &g, rtol, out);
    let n = x.len();
    let h = central_jacobian(x, n, &mut |y| eval(y, Order::Gradient).grad);
    compare(&format!("{what} Hessian"), &j.hess, &h, rtol, out);
}

fn vector_checks(
    what: &str,
    x: &[f64],
    m: usize,
    eval: &mut dyn FnMut(&[f64], Order) -> VectorJet,
    rtol: f64,
    out: &mut Vec<Mismatch>,
) {
    if m == 0 {
        return;
    }
    let j = eval(x, Order::Hessian);
    let jac = central_jacobian(x, m, &mut |y| eval(y, Order::Value).value);
    compare(&format!("{what} Jacobian"), &j.jac, &jac, rtol, out);
    let n = x.len();
    let h = central_jacobian(x, m * n, &mut |y| eval(y, Order::Gradient).jac);
    // h is (m·n) × n with row (i, j) = ∂J_ij/∂x: exactly the per-output Hessians.
    compare(&format!("{what} Hessians"), &j.hess, &h, rtol, out);
}

fn vjet(
    f: &dyn Fn(&[f64], Order, &mut VectorJet),
    rows: usize,
    dim: usize,
    z: &[f64],
    o: Order,
) -> VectorJet {
    let mut j = VectorJet::new(rows, dim);
    f(z, o, &mut j);
    j
}

/// Checks every jet of `sys` at `points` random points; returns the mismatches.
pub fn check_system(sys: &dyn System, points: usize, seed: u64, rtol: f64) -> Vec<Mismatch> {
    let info = sys.info();
    let (n, m) = (info.nq(), info.nu());
    let mut rng = TestPoints::new(seed);
    // Multipliers for the contracted force Hessian, from a stream of their own.
    let mut mu_rng = TestPoints::new(seed ^ 0x6d75);
    let mut out = Vec::new();
    for _ in 0..points {
        let q = rng.vector(n, -1.0, 1.0);
        let v = rng.vector(n, -2.0, 2.0);
        let u = rng.vector(m, -3.0, 3.0);
        let w = rng.vector(2 * n, -1.0, 1.0);
        let y: Vec<f64> = q.iter().chain(&v).copied().collect();
        let x: Vec<f64> = q.iter().chain(&u).copied().collect();

        // The Lagrangian, its contracted third derivative, and the generic path.
        let lag = |y: &[f64], o: Order| {
            let mut j = ScalarJet::new(2 * n);
            sys.lagrangian_jet(y, o, None, &mut j);
            j
        };
        scalar_checks("Lagrangian", &y, &mut |y, o| lag(y, o), rtol, &mut out);
        let mut j3 = ScalarJet::new(2 * n);
        sys.lagrangian_jet(&y, Order::Hessian, Some(&w), &mut j3);
        let t = central_jacobian(&[0.0], 4 * n * n, &mut |s| {
            let ys: Vec<f64> = y.iter().zip(&w).map(|(a, b)| a + s[0] * b).collect();
            lag(&ys, Order::Hessian).hess
        });
        compare("Lagrangian D³L[w]", &j3.third, &t, rtol, &mut out);
        let mut r3 = ScalarJet::new(2 * n);
        sys.lagrangian_jet_reference(&y, Order::Hessian, Some(&w), &mut r3);
        compare(
            "Lagrangian value, fast vs generic",
            &[j3.value],
            &[r3.value],
            1e-12,
            &mut out,
        );
        compare(
            "Lagrangian gradient, fast vs generic",
            &j3.grad,
            &r3.grad,
            1e-12,
            &mut out,
        );
        compare(
            "Lagrangian Hessian, fast vs generic",
            &j3.hess,
            &r3.hess,
            1e-12,
            &mut out,
        );
        compare(
            "Lagrangian D³L[w], fast vs generic",
            &j3.third,
            &r3.third,
            1e-12,
            &mut out,
        );

        let forces = |z: &[f64], o: Order, j: &mut VectorJet| sys.forces_jet(z, o, j);
        vector_checks(
            "forces",
            &x,
            n,
            &mut |z, o| vjet(&forces, n, n + m, z, o),
            rtol,
            &mut out,
        );
        let (mut fa, mut fb) = (VectorJet::new(n, n + m), VectorJet::new(n, n + m));
        sys.forces_jet(&x, Order::Hessian, &mut fa);
        sys.forces_jet_reference(&x, Order::Hessian, &mut fb);
        compare(
            "forces, fast vs generic",
            &fa.value,
            &fb.value,
            1e-12,
            &mut out,
        );
        compare(
            "forces Jacobian, fast vs generic",
            &fa.jac,
            &fb.jac,
            1e-12,
            &mut out,
        );
        compare(
            "forces Hessians, fast vs generic",
            &fa.hess,
            &fb.hess,
            1e-12,
            &mut out,
        );
        // The contraction the NLP Hessian takes: Σ_i μ_i ∇²Q_i.
        let d = n + m;
        let mu = mu_rng.vector(n, -1.0, 1.0);
        let mut want = vec![0.0; d * d];
        for (i, &mu_i) in mu.iter().enumerate() {
            for (w, &h) in want.iter_mut().zip(fa.hess_block(i)) {
                *w += mu_i * h;
            }
        }
        let (mut fc, mut got) = (VectorJet::new(n, d), vec![0.0; d * d]);
        sys.forces_jet_contracted(&x, &mu, &mut fc, &mut got);
        compare("forces, contracted Hessian", &got, &want, 1e-12, &mut out);
        compare(
            "forces, contracted path's Q",
            &fc.value,
            &fa.value,
            1e-12,
            &mut out,
        );
        compare(
            "forces, contracted path's ∂Q",
            &fc.jac,
            &fa.jac,
            1e-12,
            &mut out,
        );
        let nc = info.node_constraints.len();
        let ncf = |z: &[f64], o: Order, j: &mut VectorJet| sys.node_constraints_jet(z, o, j);
        vector_checks(
            "node constraints",
            &x,
            nc,
            &mut |z, o| vjet(&ncf, nc, n + m, z, o),
            rtol,
            &mut out,
        );
        let mc = info.midpoint_constraints.len();
        let mcf = |z: &[f64], o: Order, j: &mut VectorJet| sys.midpoint_constraints_jet(z, o, j);
        vector_checks(
            "midpoint constraints",
            &y,
            mc,
            &mut |z, o| vjet(&mcf, mc, 2 * n, z, o),
            rtol,
            &mut out,
        );
        for (k, o) in info.outputs.iter().enumerate() {
            let of = |z: &[f64], ord: Order, j: &mut VectorJet| sys.output_jet(k, z, ord, j);
            let what = format!("output {}", o.name);
            vector_checks(
                &what,
                &q,
                o.dim,
                &mut |z, ord| vjet(&of, o.dim, n, z, ord),
                rtol,
                &mut out,
            );
        }
        scalar_checks(
            "node cost",
            &x,
            &mut |z, o| {
                let mut j = ScalarJet::new(n + m);
                sys.node_cost_jet(z, o, &mut j);
                j
            },
            rtol,
            &mut out,
        );
        scalar_checks(
            "midpoint cost",
            &y,
            &mut |z, o| {
                let mut j = ScalarJet::new(2 * n);
                sys.midpoint_cost_jet(z, o, &mut j);
                j
            },
            rtol,
            &mut out,
        );

        // The discrete Lagrangian of a short interval, with h as a variable too.
        let h = rng.uniform(0.02, 0.2);
        let q1: Vec<f64> = q.iter().zip(&v).map(|(a, b)| a + h * b).collect();
        check_stage(sys, &q, &q1, h, &mut rng, rtol, &mut out);
    }
    out
}

/// Checks the stage jet of the interval `[q0, q1]` of length `h`.
pub fn check_stage(
    sys: &dyn System,
    q0: &[f64],
    q1: &[f64],
    h: f64,
    rng: &mut TestPoints,
    rtol: f64,
    out: &mut Vec<Mismatch>,
) {
    let n = q0.len();
    let l0 = rng.vector(n, -1.0, 1.0);
    let l1 = rng.vector(n, -1.0, 1.0);
    // z = (q0, q1, h)
    let z: Vec<f64> = q0.iter().chain(q1).copied().chain([h]).collect();
    let eval = |z: &[f64], order: Order, lam: bool| {
        let mut s = StageJet::new(n);
        let lambda = lam.then_some((&l0[..], &l1[..]));
        s.evaluate(sys, &z[..n], &z[n..2 * n], z[2 * n], order, lambda, true);
        s
    };
    let s = eval(&z, Order::Hessian, true);
    // D1, D2 are the gradient of L_d in (q0, q1).
    let g = central_jacobian(&z[..2 * n], 1, &mut |zz| {
        let full: Vec<f64> = zz.iter().copied().chain([h]).collect();
        vec![eval(&full, Order::Value, false).ld]
    });
    let d: Vec<f64> = s.d1.iter().chain(&s.d2).copied().collect();
    compare("D1/D2 L_d", &d, &g, rtol, out);
    // Jacobian of (D1, D2) in (q0, q1, h).
    let jac = central_jacobian(&z, 2 * n, &mut |zz| {
        let e = eval(zz, Order::Value, false);
        e.d1.iter().chain(&e.d2).copied().collect()
    });
    let mut exact = vec![0.0; 2 * n * (2 * n + 1)];
    for r in 0..2 * n {
        for c in 0..2 * n {
            exact[r * (2 * n + 1) + c] = s.jac_at(r, c);
        }
        exact[r * (2 * n + 1) + 2 * n] = s.jac_h[r];
    }
    compare("DEL stage Jacobian", &exact, &jac, rtol, out);
    // Hessian of λ0·D1 + λ1·D2 in (q0, q1, h).
    let phi = |zz: &[f64]| -> f64 {
        let e = eval(zz, Order::Value, false);
        (0..n).map(|i| l0[i] * e.d1[i] + l1[i] * e.d2[i]).sum()
    };
    let grad_phi = |zz: &[f64]| central_jacobian(zz, 1, &mut |y| vec![phi(y)]);
    // Gradient of Φ from the exact Jacobian, then its differences.
    let exact_grad = |zz: &[f64]| -> Vec<f64> {
        let e = eval(zz, Order::Gradient, false);
        (0..=2 * n)
            .map(|c| {
                (0..n)
                    .map(|i| {
                        let (a, b) = if c < 2 * n {
                            (e.jac_at(i, c), e.jac_at(n + i, c))
                        } else {
                            (e.jac_h[i], e.jac_h[n + i])
                        };
                        l0[i] * a + l1[i] * b
                    })
                    .sum()
            })
            .collect()
    };
    compare(
        "DEL stage Φ gradient",
        &exact_grad(&z),
        &grad_phi(&z),
        rtol,
        out,
    );
    let hess = central_jacobian(&z, 2 * n + 1, &mut |zz| exact_grad(zz));
    let d1 = 2 * n + 1;
    let mut exact_h = vec![0.0; d1 * d1];
    for r in 0..2 * n {
        for c in 0..2 * n {
            exact_h[r * d1 + c] = s.hess[r * 2 * n + c];
        }
        exact_h[r * d1 + 2 * n] = s.hess_h[r];
        exact_h[2 * n * d1 + r] = s.hess_h[r];
    }
    exact_h[d1 * d1 - 1] = s.hess_hh;
    compare("DEL stage Φ Hessian", &exact_h, &hess, rtol, out);
}

/// Checks the gradient, Jacobian and Lagrangian Hessian of an NLP at `x`
/// against central differences (the Hessian with multipliers `lambda` and weight `sigma`).
pub fn check_nlp(
    nlp: &mut dyn crate::nlp::Nlp,
    x: &[f64],
    sigma: f64,
    lambda: &[f64],
    rtol: f64,
) -> Vec<Mismatch> {
    use crate::nlp::Request;
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let st = nlp.structure();
    let mut out = Vec::new();
    let eval_fc = |nlp: &mut dyn crate::nlp::Nlp, y: &[f64]| -> (f64, Vec<f64>) {
        let mut f = 0.0;
        let mut c = vec![0.0; m];
        nlp.eval(
            y,
            Request {
                objective: Some(&mut f),
                constraints: Some(&mut c),
                ..Default::default()
            },
        )
        .expect("evaluation");
        (f, c)
    };
    let dense = |nlp: &mut dyn crate::nlp::Nlp, y: &[f64]| -> (Vec<f64>, Vec<f64>) {
        let mut g = vec![0.0; n];
        let mut jv = vec![0.0; st.jacobian_len()];
        nlp.eval(
            y,
            Request {
                gradient: Some(&mut g),
                jacobian: Some(&mut jv),
                ..Default::default()
            },
        )
        .expect("evaluation");
        let mut jac = vec![0.0; m * n];
        let mut k = 0;
        for b in &st.jacobian {
            for r in 0..b.rows {
                for &c in &b.cols {
                    jac[(b.row0 + r) * n + c] += jv[k];
                    k += 1;
                }
            }
        }
        (g, jac)
    };
    let (g, jac) = dense(nlp, x);
    let fd_g = central_jacobian(x, 1, &mut |y| vec![eval_fc(nlp, y).0]);
    compare("NLP gradient", &g, &fd_g, rtol, &mut out);
    let fd_j = central_jacobian(x, m, &mut |y| eval_fc(nlp, y).1);
    compare("NLP Jacobian", &jac, &fd_j, rtol, &mut out);
    // Hessian of σ f + λᵀc from the blocks, against differences of σ∇f + Jᵀλ.
    let mut hv = vec![0.0; st.hessian_len()];
    nlp.eval(
        x,
        Request {
            hessian: Some((sigma, lambda, &mut hv)),
            ..Default::default()
        },
    )
    .expect("evaluation");
    let mut hess = vec![0.0; n * n];
    let mut k = 0;
    for b in &st.hessian {
        for &a in b {
            for &c in b {
                hess[a * n + c] += hv[k];
                k += 1;
            }
        }
    }
    let fd_h = central_jacobian(x, n, &mut |y| {
        let (g, jac) = dense(nlp, y);
        (0..n)
            .map(|j| sigma * g[j] + (0..m).map(|i| lambda[i] * jac[i * n + j]).sum::<f64>())
            .collect()
    });
    compare("NLP Lagrangian Hessian", &hess, &fd_h, rtol, &mut out);
    out
}

//! Classical fourth-order Runge–Kutta on the continuous Euler–Lagrange equations.
//!
//! The state is `(q, q̇)` and `q̈ = a(q, q̇, u(t))` from
//! [`crate::lagrangian::acceleration`]. Not structure preserving: it is the
//! peer against which the variational integrator's bounded energy error is
//! shown, and (at tiny steps) a reference solution for convergence tests.

use crate::lagrangian::{MechanicsError, acceleration};
use crate::system::System;

/// A state `(q, q̇)`.
pub type State = (Vec<f64>, Vec<f64>);

/// States `(q_k, q̇_k)` at `t_k = k h` for `k = 0..=steps`, with controls `u(t)`.
pub fn rk4(
    sys: &dyn System,
    q0: &[f64],
    v0: &[f64],
    h: f64,
    steps: usize,
    u: &dyn Fn(f64) -> Vec<f64>,
) -> Result<Vec<State>, MechanicsError> {
    let n = q0.len();
    if !(h.is_finite() && h > 0.0) {
        return Err(MechanicsError::Input(format!(
            "the step must be positive, got {h}"
        )));
    }
    if q0.iter().chain(v0).any(|x| !x.is_finite()) {
        return Err(MechanicsError::Input(
            "the initial state is not finite".into(),
        ));
    }
    let f = |t: f64, q: &[f64], v: &[f64]| -> Result<(Vec<f64>, Vec<f64>), MechanicsError> {
        Ok((v.to_vec(), acceleration(sys, q, v, &u(t))?))
    };
    let axpy = |x: &[f64], a: f64, d: &[f64]| -> Vec<f64> {
        x.iter().zip(d).map(|(x, d)| x + a * d).collect()
    };
    let mut out = Vec::with_capacity(steps + 1);
    let (mut q, mut v) = (q0.to_vec(), v0.to_vec());
    out.push((q.clone(), v.clone()));
    for k in 0..steps {
        let t = k as f64 * h;
        let (k1q, k1v) = f(t, &q, &v)?;
        let (k2q, k2v) = f(
            t + 0.5 * h,
            &axpy(&q, 0.5 * h, &k1q),
            &axpy(&v, 0.5 * h, &k1v),
        )?;
        let (k3q, k3v) = f(
            t + 0.5 * h,
            &axpy(&q, 0.5 * h, &k2q),
            &axpy(&v, 0.5 * h, &k2v),
        )?;
        let (k4q, k4v) = f(t + h, &axpy(&q, h, &k3q), &axpy(&v, h, &k3v))?;
        for i in 0..n {
            q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
            v[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        out.push((q.clone(), v.clone()));
    }
    Ok(out)
}

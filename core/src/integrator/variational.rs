//! The variational integrator: solve the DEL equations forward, one step at a time.
//!
//! With the discrete momentum at node `k` written `p_k` (for `k = 0` the
//! Legendre momentum `p(q_I, q̇_I)` of (A14)), every step solves for `q_{k+1}`
//!
//! ```text
//! p_k + D1 L_d(q_k, q_{k+1}) + (h/4)(f_k + f_{k+1}) = 0          (A13)/(A14)
//! p_{k+1} = D2 L_d(q_k, q_{k+1}) + (h/4)(f_k + f_{k+1})          (next momentum)
//! ```
//!
//! by Newton's method with the exact Jacobian `∂D1 L_d/∂q1 + (h/4) ∂Q/∂q`.
//! A step that does not converge is an error naming the step.

use nalgebra::{DMatrix, DVector};

use crate::discrete_lagrangian::StageJet;
use crate::jet::{Order, VectorJet};
use crate::lagrangian::{self, MechanicsError, stack};
use crate::system::System;

/// Tolerances of the Newton solve of each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    /// Converged when `‖Δq‖∞ ≤ step_tol · (1 + ‖q‖∞)`. Default `1e-14`.
    pub step_tol: f64,
    /// Iteration limit per step. Default 50.
    pub max_iterations: usize,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            step_tol: 1e-14,
            max_iterations: 50,
        }
    }
}

/// Why a simulation stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegratorError {
    /// Newton's method did not converge on a step.
    #[error(
        "step {step} (t = {t}): Newton's method did not converge in {iterations} iterations (residual {residual:e})"
    )]
    NotConverged {
        /// The step index `k` (solving for `q_{k+1}`).
        step: usize,
        /// Its time.
        t: f64,
        /// Iterations used.
        iterations: usize,
        /// The final residual norm.
        residual: f64,
    },
    /// The DEL Jacobian is singular on a step.
    #[error("step {step} (t = {t}): the DEL Jacobian is singular")]
    Singular {
        /// The step index.
        step: usize,
        /// Its time.
        t: f64,
    },
    /// A value became NaN or infinite.
    #[error("step {step} (t = {t}): the state is not finite")]
    NotFinite {
        /// The step index.
        step: usize,
        /// Its time.
        t: f64,
    },
    /// Bad input (dimensions, step size).
    #[error("invalid simulation input: {0}")]
    Input(String),
    /// The continuous mechanics failed (Legendre transform).
    #[error(transparent)]
    Mechanics(#[from] MechanicsError),
}

/// A trajectory of the variational integrator.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DiscreteTrajectory {
    /// The step `h`.
    pub h: f64,
    /// Node times.
    pub t: Vec<f64>,
    /// Node configurations `q_k`.
    pub q: Vec<Vec<f64>>,
    /// Discrete momenta `p_k` at the nodes.
    pub p: Vec<Vec<f64>>,
    /// Velocities `q̇_k` recovered from `p_k` by the inverse Legendre transform.
    pub qdot: Vec<Vec<f64>>,
    /// Controls `u_k` at the nodes.
    pub u: Vec<Vec<f64>>,
}

/// Simulates `steps` steps of length `h` from `(q0, q̇0)`.
///
/// `controls` gives `u_k` at every node (`steps + 1` rows) or is empty for zero controls.
pub fn simulate(
    sys: &dyn System,
    q0: &[f64],
    v0: &[f64],
    h: f64,
    steps: usize,
    controls: &[Vec<f64>],
    settings: NewtonSettings,
) -> Result<DiscreteTrajectory, IntegratorError> {
    let info = sys.info();
    let (n, m) = (info.nq(), info.nu());
    if q0.len() != n || v0.len() != n {
        return Err(IntegratorError::Input(format!(
            "{} has {n} coordinates; got q0 of length {} and q̇0 of length {}",
            info.name,
            q0.len(),
            v0.len()
        )));
    }
    if !(h.is_finite() && h > 0.0) {
        return Err(IntegratorError::Input(format!(
            "the step must be positive, got {h}"
        )));
    }
    if q0.iter().chain(v0).any(|x| !x.is_finite()) {
        return Err(IntegratorError::Input(
            "the initial state is not finite".into(),
        ));
    }
    let u: Vec<Vec<f64>> = if controls.is_empty() {
        vec![vec![0.0; m]; steps + 1]
    } else if controls.len() != steps + 1 || controls.iter().any(|r| r.len() != m) {
        return Err(IntegratorError::Input(format!(
            "controls must have {} rows of {m} values (one per node)",
            steps + 1
        )));
    } else {
        controls.to_vec()
    };
    let mut traj = DiscreteTrajectory {
        h,
        t: Vec::with_capacity(steps + 1),
        q: Vec::with_capacity(steps + 1),
        p: Vec::with_capacity(steps + 1),
        qdot: Vec::with_capacity(steps + 1),
        u: u.clone(),
    };
    let mut stage = StageJet::new(n);
    let mut force = VectorJet::new(n, n + m);
    let mut q = q0.to_vec();
    let mut p = lagrangian::momentum(sys, q0, v0);
    traj.t.push(0.0);
    traj.q.push(q.clone());
    traj.p.push(p.clone());
    traj.qdot.push(v0.to_vec());
    sys.forces_jet(&stack(&q, &u[0]), Order::Value, &mut force);
    let mut f_k = force.value.clone();
    let mut prev: Option<Vec<f64>> = None;
    for k in 0..steps {
        let t = k as f64 * h;
        let mut x: Vec<f64> = match &prev {
            Some(qp) => (0..n).map(|i| 2.0 * q[i] - qp[i]).collect(),
            None => (0..n).map(|i| q[i] + h * v0[i]).collect(),
        };
        let mut converged = false;
        let mut residual = f64::INFINITY;
        let mut iterations = 0;
        for it in 0..settings.max_iterations {
            iterations = it + 1;
            stage.evaluate(sys, &q, &x, h, Order::Gradient, None, false);
            sys.forces_jet(&stack(&x, &u[k + 1]), Order::Gradient, &mut force);
            let r = DVector::from_fn(n, |i, _| {
                p[i] + stage.d1[i] + 0.25 * h * (f_k[i] + force.value[i])
            });
            residual = r.amax();
            if !residual.is_finite() {
                return Err(IntegratorError::NotFinite { step: k, t });
            }
            let jac = DMatrix::from_fn(n, n, |i, c| {
                stage.jac_at(i, n + c) + 0.25 * h * force.jac(i, c)
            });
            let dx = jac
                .lu()
                .solve(&r)
                .ok_or(IntegratorError::Singular { step: k, t })?;
            for i in 0..n {
                x[i] -= dx[i];
            }
            let scale = 1.0 + x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if dx.amax() <= settings.step_tol * scale {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(IntegratorError::NotConverged {
                step: k,
                t,
                iterations,
                residual,
            });
        }
        // The converged q_{k+1}: next momentum from D2 L_d and the forces there.
        stage.evaluate(sys, &q, &x, h, Order::Value, None, false);
        sys.forces_jet(&stack(&x, &u[k + 1]), Order::Value, &mut force);
        let p_next: Vec<f64> = (0..n)
            .map(|i| stage.d2[i] + 0.25 * h * (f_k[i] + force.value[i]))
            .collect();
        if x.iter().chain(&p_next).any(|v| !v.is_finite()) {
            return Err(IntegratorError::NotFinite { step: k, t });
        }
        let guess = traj.qdot.last().cloned().unwrap_or_else(|| v0.to_vec());
        let v_next = lagrangian::velocity_from_momentum(sys, &x, &p_next, &guess)?;
        prev = Some(std::mem::replace(&mut q, x));
        p = p_next;
        f_k = force.value.clone();
        traj.t.push((k + 1) as f64 * h);
        traj.q.push(q.clone());
        traj.p.push(p.clone());
        traj.qdot.push(v_next);
    }
    Ok(traj)
}

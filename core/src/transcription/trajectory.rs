//! Initial guesses for a transcription, and trajectories read off a solution.

use crate::lagrangian;
use crate::nlp::EvalError;

use super::dmoc::Dmoc;

/// A shape of initial guess in the coordinates (controls start at zero, clamped to their bounds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Guess {
    /// `q(t)` linear between `q_I` and `q_F` (free end coordinates keep `q_I + t q̇_I`).
    Linear,
    /// `q(t) = q_I + q̇_I t + a t²` with `q(T) = q_F`: consistent with the start velocity.
    Quadratic,
}

/// A trajectory of a transcription at a point `x`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Trajectory {
    /// The step.
    pub h: f64,
    /// Node times.
    pub t: Vec<f64>,
    /// Node configurations.
    pub q: Vec<Vec<f64>>,
    /// Node controls.
    pub u: Vec<Vec<f64>>,
    /// The discrete momentum at the last node.
    pub final_momentum: Vec<f64>,
    /// The final velocity: prescribed, or recovered from the final momentum.
    pub final_qdot: Vec<f64>,
}

impl Dmoc<'_> {
    /// The end configuration a guess aims at: `q_F` where prescribed, else `q_I + T q̇_I`.
    fn guess_end(&self) -> Vec<f64> {
        let s = self.spec();
        (0..s.start_q.len())
            .map(|i| s.end_q[i].unwrap_or(s.start_q[i] + s.duration * s.start_qdot[i]))
            .collect()
    }

    /// An initial guess of the given shape, ending at `end` (default: the problem's end, `Dmoc::guess_end`).
    pub fn guess(&self, shape: Guess, end: Option<&[f64]>) -> Vec<f64> {
        let l = self.layout();
        let s = self.spec();
        let n = l.n;
        let default_end = self.guess_end();
        let end = end.unwrap_or(&default_end);
        let t_f = s.duration;
        let h = t_f / (l.nodes - 1) as f64;
        let mut x = vec![0.0; l.num_variables()];
        for k in 0..l.nodes {
            let t = k as f64 * h;
            for (i, idx) in l.q(k).enumerate() {
                let (q0, q1, v0) = (s.start_q[i], end[i], s.start_qdot[i]);
                x[idx] = match shape {
                    Guess::Linear => q0 + (q1 - q0) * t / t_f,
                    Guess::Quadratic => q0 + v0 * t + (q1 - q0 - v0 * t_f) * (t / t_f) * (t / t_f),
                };
            }
        }
        if let Some(r) = l.end_velocity() {
            for (i, idx) in r.enumerate() {
                x[idx] = s.end_qdot[i].unwrap_or(match shape {
                    Guess::Linear => (end[i] - s.start_q[i]) / t_f,
                    Guess::Quadratic => 2.0 * (end[i] - s.start_q[i]) / t_f - s.start_qdot[i],
                });
            }
        }
        if let Some(hi) = l.h() {
            x[hi] = h;
        }
        let _ = n;
        self.clamp(&mut x);
        x
    }

    /// Adds `a sin(kπ t/T)` to coordinate `i` at every node of `x`: a smooth
    /// bump of `k` half-waves that vanishes at both ends, so the guess keeps
    /// its boundary values (project onto the bounds afterwards with [`Dmoc::clamp`]).
    pub fn add_sine(&self, x: &mut [f64], i: usize, k: usize, a: f64) {
        let l = self.layout();
        let t_f = self.spec().duration;
        let h = t_f / (l.nodes - 1) as f64;
        for node in 0..l.nodes {
            let t = node as f64 * h;
            x[l.q(node).start + i] += a * (k as f64 * std::f64::consts::PI * t / t_f).sin();
        }
    }

    /// Writes the trajectory `(t, q, u)` into `x`, resampled to this grid: at
    /// every node the configuration and controls interpolated linearly in
    /// time between the trajectory's nodes (the node times stretched over
    /// `t[0] … t[last]`), and the step `h` of that span when it is a variable.
    /// Other variables keep their values. `t` must increase, with at least
    /// two nodes, and every row of `q` and `u` must fit the layout (callers
    /// reading a user's file check this first).
    pub fn resample_into(&self, x: &mut [f64], t: &[f64], q: &[Vec<f64>], u: &[Vec<f64>]) {
        let l = self.layout();
        let k = t.len();
        let (t0, t1) = (t[0], t[k - 1]);
        for node in 0..l.nodes {
            let s = node as f64 / (l.nodes - 1) as f64;
            let tn = t0 + s * (t1 - t0);
            let j = t.partition_point(|&v| v <= tn).clamp(1, k - 1);
            let a = (tn - t[j - 1]) / (t[j] - t[j - 1]);
            for i in 0..l.n {
                x[l.q(node).start + i] = (1.0 - a) * q[j - 1][i] + a * q[j][i];
            }
            for i in 0..l.m {
                x[l.u(node).start + i] = (1.0 - a) * u[j - 1][i] + a * u[j][i];
            }
        }
        if let Some(hi) = l.h() {
            x[hi] = (t1 - t0) / (l.nodes - 1) as f64;
        }
    }

    /// Projects `x` onto the variable bounds (fixed variables take their values).
    pub fn clamp(&self, x: &mut [f64]) {
        let b = crate::nlp::Nlp::bounds(self);
        for (j, v) in x.iter_mut().enumerate() {
            *v = v.clamp(b.x_lo[j], b.x_hi[j]);
        }
    }

    /// The trajectory at `x`, with the final velocity recovered from the final momentum (A15).
    pub fn trajectory(&mut self, x: &[f64]) -> Result<Trajectory, EvalError> {
        let h = self.step(x);
        let l = self.layout().clone();
        let q: Vec<Vec<f64>> = (0..l.nodes).map(|k| x[l.q(k)].to_vec()).collect();
        let u: Vec<Vec<f64>> = (0..l.nodes).map(|k| x[l.u(k)].to_vec()).collect();
        let t: Vec<f64> = (0..l.nodes).map(|k| k as f64 * h).collect();
        let p = self.final_momentum(x)?;
        let last = &q[l.nodes - 1];
        let final_qdot = match l.end_velocity() {
            Some(r) => x[r].to_vec(),
            None => {
                let guess: Vec<f64> = (0..l.n)
                    .map(|i| (last[i] - q[l.nodes - 2][i]) / h)
                    .collect();
                lagrangian::velocity_from_momentum(self.system(), last, &p, &guess)
                    .map_err(|e| EvalError::Failed(e.to_string()))?
            }
        };
        Ok(Trajectory {
            h,
            t,
            q,
            u,
            final_momentum: p,
            final_qdot,
        })
    }
}

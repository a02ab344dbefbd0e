//! Index bookkeeping of the DMOC transcription — all of it, in one place.
//!
//! Variables, node after node, then the optional end velocity and step:
//!
//! ```text
//! x = [ q_0 u_0 | q_1 u_1 | … | q_{N−1} u_{N−1} | q̇_F (if prescribed anywhere) | h (if time-free) ]
//! ```
//!
//! Constraint rows, node after node (so the Jacobian is banded):
//!
//! ```text
//! node k:  DEL row block k (n rows: (A14) for k = 0, (A13) for 0 < k < N−1,
//!          (A15) for k = N−1 when the final velocity is prescribed)
//!          node constraints at k
//!          midpoint constraints of interval k (k < N−1)
//! then:    terminal output rows
//! ```

use std::ops::Range;

/// Where every variable and constraint row of a transcription lives.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Coordinates `n`.
    pub n: usize,
    /// Controls `m`.
    pub m: usize,
    /// Nodes `N`.
    pub nodes: usize,
    /// Whether `q̇_F` variables exist (some final velocity is prescribed).
    pub end_velocity: bool,
    /// Whether `h` is a variable.
    pub free_time: bool,
    /// Node constraints per node.
    pub node_constraints: usize,
    /// Midpoint constraints per interval.
    pub midpoint_constraints: usize,
    /// Terminal output rows (sum of the prescribed outputs' dimensions).
    pub output_rows: usize,
    node_rows_start: Vec<usize>,
    rows: usize,
}

impl Layout {
    /// The layout of a transcription with these sizes.
    pub fn new(
        n: usize,
        m: usize,
        nodes: usize,
        end_velocity: bool,
        free_time: bool,
        node_constraints: usize,
        midpoint_constraints: usize,
        output_rows: usize,
    ) -> Self {
        let mut node_rows_start = Vec::with_capacity(nodes + 1);
        let mut r = 0;
        for k in 0..nodes {
            node_rows_start.push(r);
            if k < nodes - 1 || end_velocity {
                r += n;
            }
            r += node_constraints;
            if k < nodes - 1 {
                r += midpoint_constraints;
            }
        }
        node_rows_start.push(r);
        Layout {
            n,
            m,
            nodes,
            end_velocity,
            free_time,
            node_constraints,
            midpoint_constraints,
            output_rows,
            node_rows_start,
            rows: r + output_rows,
        }
    }

    /// Variables of one node, `n + m`.
    pub fn node_width(&self) -> usize {
        self.n + self.m
    }

    /// Number of variables.
    pub fn num_variables(&self) -> usize {
        self.nodes * self.node_width()
            + if self.end_velocity { self.n } else { 0 }
            + usize::from(self.free_time)
    }

    /// Number of constraint rows.
    pub fn num_constraints(&self) -> usize {
        self.rows
    }

    /// The indices of `q_k`.
    pub fn q(&self, k: usize) -> Range<usize> {
        let s = k * self.node_width();
        s..s + self.n
    }

    /// The indices of `u_k`.
    pub fn u(&self, k: usize) -> Range<usize> {
        let s = k * self.node_width() + self.n;
        s..s + self.m
    }

    /// The indices of `q̇_F`, if it is a variable.
    pub fn end_velocity(&self) -> Option<Range<usize>> {
        self.end_velocity.then(|| {
            let s = self.nodes * self.node_width();
            s..s + self.n
        })
    }

    /// The index of `h`, if it is a variable.
    pub fn h(&self) -> Option<usize> {
        self.free_time.then(|| self.num_variables() - 1)
    }

    /// The DEL rows at node `k`, if there are any.
    pub fn del_rows(&self, k: usize) -> Option<Range<usize>> {
        (k < self.nodes - 1 || self.end_velocity).then(|| {
            let s = self.node_rows_start[k];
            s..s + self.n
        })
    }

    /// The node-constraint rows at node `k`.
    pub fn node_constraint_rows(&self, k: usize) -> Range<usize> {
        let s = self.node_rows_start[k]
            + if self.del_rows(k).is_some() {
                self.n
            } else {
                0
            };
        s..s + self.node_constraints
    }

    /// The midpoint-constraint rows of interval `k` (`k < N−1`).
    pub fn midpoint_constraint_rows(&self, k: usize) -> Range<usize> {
        let s = self.node_constraint_rows(k).end;
        s..s + self.midpoint_constraints
    }

    /// The terminal output rows.
    pub fn output_rows(&self) -> Range<usize> {
        let s = self.node_rows_start[self.nodes];
        s..s + self.output_rows
    }

    /// The coefficient (in units of `h/4`) of the node force `f_j` in the DEL rows at node `r`:
    /// `f⁺_{r−1} + f⁻_r = (h/4)(f_{r−1} + 2 f_r + f_{r+1})` (A13, A16), one-sided at the ends.
    pub fn force_weight(&self, r: usize, j: usize) -> f64 {
        let last = self.nodes - 1;
        if j + 1 == r || j == r + 1 {
            1.0
        } else if j == r {
            if r == 0 || r == last { 1.0 } else { 2.0 }
        } else {
            0.0
        }
    }

    /// Constraint multipliers of a solve on `coarse` (the same problem on
    /// another grid) carried to this layout, as a warm start for a
    /// refinement. With the step `h`, the DEL rows are `h` times a residual
    /// of the continuous dynamics, as the cost `Σ h K` is `h` times its
    /// integrand, so their multipliers approximate the costate and carry
    /// over as functions of time (linear interpolation between the coarse
    /// interior nodes; the ends (A14), (A15) to the ends). Node and midpoint
    /// rows are `O(1)` residuals: their multipliers scale with `h` (`× h_f /
    /// h_c`). The terminal output rows balance `D2 L_d ∼ M / h` at the last
    /// node: `× h_c / h_f`. `None` if the layouts differ other than in `N`
    /// or `lambda` does not fit `coarse`.
    pub fn carry_multipliers(&self, coarse: &Layout, lambda: &[f64]) -> Option<Vec<f64>> {
        let same = self.n == coarse.n
            && self.m == coarse.m
            && self.end_velocity == coarse.end_velocity
            && self.free_time == coarse.free_time
            && self.node_constraints == coarse.node_constraints
            && self.midpoint_constraints == coarse.midpoint_constraints
            && self.output_rows == coarse.output_rows;
        if !same || lambda.len() != coarse.num_constraints() || coarse.nodes < 3 {
            return None;
        }
        let (nf, nc) = (self.nodes, coarse.nodes);
        let ratio = (nc - 1) as f64 / (nf - 1) as f64; // h_f / h_c
        // `f(k, i)` of coarse row block `k` at normalized time `tau`, linear in
        // the coarse node (or midpoint) times `(k + offset) / (nc − 1)` over `ks`.
        let at = |tau: f64, offset: f64, ks: Range<usize>, f: &dyn Fn(usize) -> f64| {
            let pos = tau * (nc - 1) as f64 - offset;
            let lo = (pos.floor().max(ks.start as f64) as usize).min(ks.end - 1);
            let hi = (lo + 1).min(ks.end - 1);
            let a = (pos - lo as f64).clamp(0.0, 1.0);
            (1.0 - a) * f(lo) + a * f(hi)
        };
        let mut out = vec![0.0; self.num_constraints()];
        for k in 0..nf {
            let tau = k as f64 / (nf - 1) as f64;
            if let Some(rows) = self.del_rows(k) {
                for (i, r) in rows.enumerate() {
                    let del = |kc: usize| coarse.del_rows(kc).map_or(0.0, |c| lambda[c.start + i]);
                    out[r] = if k == 0 {
                        del(0)
                    } else if k == nf - 1 {
                        del(nc - 1)
                    } else {
                        at(tau, 0.0, 1..nc - 1, &del)
                    };
                }
            }
            for (i, r) in self.node_constraint_rows(k).enumerate() {
                let node = |kc: usize| lambda[coarse.node_constraint_rows(kc).start + i];
                out[r] = ratio * at(tau, 0.0, 0..nc, &node);
            }
            if k < nf - 1 {
                let tau = (k as f64 + 0.5) / (nf - 1) as f64;
                for (i, r) in self.midpoint_constraint_rows(k).enumerate() {
                    let mid = |kc: usize| lambda[coarse.midpoint_constraint_rows(kc).start + i];
                    out[r] = ratio * at(tau, 0.5, 0..nc - 1, &mid);
                }
            }
        }
        for (r, c) in self.output_rows().zip(coarse.output_rows()) {
            out[r] = lambda[c] / ratio;
        }
        Some(out)
    }

    /// The trapezoidal weight `w_k` of node `k` (½ at the ends, 1 inside).
    pub fn trapezoid_weight(&self, k: usize) -> f64 {
        if k == 0 || k == self.nodes - 1 {
            0.5
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carrying_multipliers_to_the_same_grid_is_the_identity() {
        let l = Layout::new(2, 1, 6, true, false, 1, 2, 3);
        let lambda: Vec<f64> = (0..l.num_constraints()).map(|i| (i as f64).sin()).collect();
        let carried = l.carry_multipliers(&l, &lambda).unwrap();
        for (a, b) in carried.iter().zip(&lambda) {
            assert!((a - b).abs() <= 1e-15, "{a} vs {b}");
        }
    }

    #[test]
    fn carried_multipliers_follow_time_and_scale_with_the_step() {
        // Coarse N = 5 (h_c = 1/4), fine N = 9 (h_f = 1/8), two coordinates,
        // one node and one midpoint constraint, three output rows.
        let (coarse, fine) = (
            Layout::new(2, 1, 5, false, false, 1, 1, 3),
            Layout::new(2, 1, 9, false, false, 1, 1, 3),
        );
        // Every multiplier a linear function of its row's time.
        let f = |t: f64, i: usize| 1.0 + 2.0 * t + i as f64;
        let mut lambda = vec![0.0; coarse.num_constraints()];
        for k in 0..5 {
            let t = k as f64 / 4.0;
            if let Some(rows) = coarse.del_rows(k) {
                for (i, r) in rows.enumerate() {
                    lambda[r] = f(t, i);
                }
            }
            lambda[coarse.node_constraint_rows(k).start] = f(t, 0);
            if k < 4 {
                lambda[coarse.midpoint_constraint_rows(k).start] = f(t + 0.125, 0);
            }
        }
        for (j, r) in coarse.output_rows().enumerate() {
            lambda[r] = j as f64 + 1.0;
        }
        let carried = fine.carry_multipliers(&coarse, &lambda).unwrap();
        for k in 0..9 {
            let t = k as f64 / 8.0;
            if let Some(rows) = fine.del_rows(k) {
                for (i, r) in rows.enumerate() {
                    // Interior DEL rows are interpolated between the coarse
                    // interior nodes (t in [1/4, 3/4]), held beyond; (A14) is
                    // carried to (A14).
                    let expected = if k == 0 {
                        f(0.0, i)
                    } else {
                        f(t.clamp(0.25, 0.75), i)
                    };
                    assert!((carried[r] - expected).abs() < 1e-12, "DEL {k},{i}");
                }
            }
            let r = fine.node_constraint_rows(k).start;
            assert!((carried[r] - 0.5 * f(t, 0)).abs() < 1e-12, "node {k}");
            if k < 8 {
                let r = fine.midpoint_constraint_rows(k).start;
                let tm = (t + 1.0 / 16.0).clamp(0.125, 0.875);
                assert!((carried[r] - 0.5 * f(tm, 0)).abs() < 1e-12, "midpoint {k}");
            }
        }
        for (j, r) in fine.output_rows().enumerate() {
            assert!(
                (carried[r] - 2.0 * (j as f64 + 1.0)).abs() < 1e-12,
                "output {j}"
            );
        }
        // Layouts of different problems, or multipliers of the wrong length, do not carry.
        let other = Layout::new(2, 1, 9, true, false, 1, 1, 3);
        assert!(other.carry_multipliers(&coarse, &lambda).is_none());
        assert!(fine.carry_multipliers(&coarse, &lambda[1..]).is_none());
    }

    #[test]
    fn rows_and_variables_tile_without_gaps() {
        for &(ev, ft) in &[(false, false), (true, false), (false, true), (true, true)] {
            let l = Layout::new(2, 1, 5, ev, ft, 1, 2, 3);
            let mut seen = vec![false; l.num_constraints()];
            for k in 0..5 {
                let mut ranges = vec![l.node_constraint_rows(k)];
                if let Some(r) = l.del_rows(k) {
                    ranges.push(r);
                }
                if k < 4 {
                    ranges.push(l.midpoint_constraint_rows(k));
                }
                for r in ranges {
                    for i in r {
                        assert!(!seen[i]);
                        seen[i] = true;
                    }
                }
            }
            for i in l.output_rows() {
                assert!(!seen[i]);
                seen[i] = true;
            }
            assert!(seen.iter().all(|s| *s));
            let mut vars = vec![false; l.num_variables()];
            for k in 0..5 {
                for i in l.q(k).chain(l.u(k)) {
                    vars[i] = true;
                }
            }
            if let Some(r) = l.end_velocity() {
                for i in r {
                    vars[i] = true;
                }
            }
            if let Some(h) = l.h() {
                vars[h] = true;
            }
            assert!(vars.iter().all(|s| *s));
        }
    }

    #[test]
    fn force_weights_sum_to_the_discrete_forces() {
        let l = Layout::new(1, 1, 6, true, false, 0, 0, 0);
        // Interior rows weigh f_{r−1}, f_r, f_{r+1} as 1, 2, 1; the ends as 1, 1.
        assert_eq!((0..6).map(|j| l.force_weight(0, j)).sum::<f64>(), 2.0);
        assert_eq!((0..6).map(|j| l.force_weight(3, j)).sum::<f64>(), 4.0);
        assert_eq!((0..6).map(|j| l.force_weight(5, j)).sum::<f64>(), 2.0);
    }
}

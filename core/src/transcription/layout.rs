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

//! The DMOC transcription of a [`System`] with a [`Spec`], as an [`Nlp`].
//!
//! ```text
//! minimize  C_d = h Σ_k w_k K(q_k, u_k) + h Σ_k K̄(q̄_k, q̇̄_k) [+ w_T (N−1) h]
//! s.t.      (A14) p(q_I, q̇_I) + D1 L_d(q_0, q_1) + f⁻_0 = 0
//!           (A13) D2 L_d(q_{k−1}, q_k) + D1 L_d(q_k, q_{k+1}) + f⁺_{k−1} + f⁻_k = 0
//!           (A15) −p(q_{N−1}, q̇_F) + D2 L_d(q_{N−2}, q_{N−1}) + f⁺_{N−2} = 0   (if q̇_F is prescribed)
//!           path constraints at nodes and midpoints, terminal outputs,
//!           q_0 = q_I, prescribed q_{N−1} and controls as fixed variables, simple bounds
//! ```
//!
//! with `f±_k = (h/4)(f_k + f_{k+1})`, `f_k = Q(q_k, u_k)` (A16). Every
//! derivative comes from the system's exact jets: one [`StageJet`] per
//! interval (the discrete Lagrangian with its contracted third derivatives)
//! and one set of node jets per node, evaluated in parallel; the values are
//! scattered into the dense blocks of [`Structure`] in the order the layout
//! gives them. What does not live here: index bookkeeping (see
//! [`super::layout`]) and initial guesses and results (see [`super::trajectory`]).

use crate::discrete_lagrangian::{MidpointMap, StageJet};
use crate::jet::{Order, ScalarJet, VectorJet};
use crate::lagrangian;
use crate::nlp::{Bounds, EvalError, JacobianBlock, Nlp, Request, Structure, check_finite};
use crate::system::System;

use super::layout::Layout;
use super::spec::{Spec, TranscriptionError};

/// The largest unscaled objective gradient of a transcription with a free
/// step ([`Nlp::objective_max_gradient`]; the solver's default, IPOPT's, is
/// 100).
///
/// The free step's gradient (in units of its nominal value, about the
/// objective itself: 7e4 on a time-free fish strike) set the objective
/// scale `s_f = 100 / 7e4`, which left the controls' scaled curvature
/// (`2 h w_k s_f ≈ 5e-5` per force) a twentieth of the SQP's regularization
/// floor `δ_w = 1e-3`: their steps were damped to a crawl, and starts ended
/// at the iteration limit in long valleys. With 1e4, `s_f ≈ 0.15`
/// (BENCHMARKS.md, "The objective scale of a free step"): on 27 fully
/// actuated time-free strikes the default multistarts took 45 % fewer
/// iterations and 0.58 × the time, and found the best known optimum on all
/// 27 instead of 24.
pub const FREE_STEP_OBJECTIVE_MAX_GRADIENT: f64 = 1e4;

/// Jets at one node.
struct NodeWork {
    forces: VectorJet,
    /// `μ_j = (h/4) Σ_r c_rj λ_r` over the DEL rows `r` touching this node (n).
    force_mu: Vec<f64>,
    /// `Σ_i μ_i ∇²Q_i` over `(q_j, u_j)` ((n + m)², row-major).
    force_hess: Vec<f64>,
    cost: ScalarJet,
    constraints: VectorJet,
}

/// Jets of one interval besides the discrete Lagrangian.
struct IntervalWork {
    stage: StageJet,
    cost: ScalarJet,
    constraints: VectorJet,
    map_y: Vec<f64>,
}

/// A DMOC transcription: an [`Nlp`] over the layout's variables.
pub struct Dmoc<'a> {
    sys: &'a dyn System,
    spec: Spec,
    layout: Layout,
    /// Prescribed outputs: (output index, first row offset, target).
    outputs: Vec<(usize, usize, Vec<f64>)>,
    p_start: Vec<f64>,
    nodes: Vec<NodeWork>,
    intervals: Vec<IntervalWork>,
    end: ScalarJet,
    output_jets: Vec<VectorJet>,
}

impl std::fmt::Debug for Dmoc<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dmoc")
            .field("system", &self.sys.info().name)
            .field("layout", &self.layout)
            .finish()
    }
}

/// Columns of the DEL block at node `k`: nodes `j0 .. j0 + count`, then `q̇_F`, then `h`.
struct DelColumns {
    j0: usize,
    count: usize,
    end_velocity: bool,
    free_time: bool,
}

impl DelColumns {
    fn q(&self, j: usize, n: usize) -> usize {
        (j - self.j0) * n
    }
    fn u(&self, j: usize, n: usize, m: usize) -> usize {
        self.count * n + (j - self.j0) * m
    }
    fn vf(&self, n: usize, m: usize) -> usize {
        self.count * (n + m)
    }
    fn h(&self, n: usize, m: usize) -> usize {
        self.count * (n + m) + if self.end_velocity { n } else { 0 }
    }
    /// How many columns the block has.
    fn len(&self, n: usize, m: usize) -> usize {
        self.h(n, m) + usize::from(self.free_time)
    }
}

impl<'a> Dmoc<'a> {
    /// Transcribes `sys` with the run-time data `spec`.
    pub fn new(sys: &'a dyn System, spec: Spec) -> Result<Self, TranscriptionError> {
        spec.validate(sys)?;
        let info = sys.info();
        let (n, m) = (info.nq(), info.nu());
        let end_velocity = spec.end_qdot.iter().any(Option::is_some);
        let mut outputs = Vec::new();
        let mut rows = 0;
        for (name, target) in &spec.end_outputs {
            let k = info.output_index(name).expect("validated");
            outputs.push((k, rows, target.clone()));
            rows += target.len();
        }
        let layout = Layout::new(
            n,
            m,
            spec.nodes,
            end_velocity,
            spec.free_time.is_some(),
            info.node_constraints.len(),
            info.midpoint_constraints.len(),
            rows,
        );
        let p_start = lagrangian::momentum(sys, &spec.start_q, &spec.start_qdot);
        if let Some(i) = p_start.iter().position(|v| !v.is_finite()) {
            return Err(TranscriptionError::NotFinite {
                problem: info.name,
                what: format!("the initial momentum of `{}`", info.coords[i]),
                value: p_start[i],
            });
        }
        let nodes = (0..spec.nodes)
            .map(|_| NodeWork {
                forces: VectorJet::new(n, n + m),
                force_mu: vec![0.0; n],
                force_hess: vec![0.0; (n + m) * (n + m)],
                cost: ScalarJet::new(n + m),
                constraints: VectorJet::new(layout.node_constraints, n + m),
            })
            .collect();
        let intervals = (0..spec.nodes - 1)
            .map(|_| IntervalWork {
                stage: StageJet::new(n),
                cost: ScalarJet::new(2 * n),
                constraints: VectorJet::new(layout.midpoint_constraints, 2 * n),
                map_y: vec![0.0; 2 * n],
            })
            .collect();
        let output_jets = outputs
            .iter()
            .map(|(k, _, t)| {
                let _ = k;
                VectorJet::new(t.len(), n)
            })
            .collect();
        Ok(Dmoc {
            sys,
            spec,
            layout,
            outputs,
            p_start,
            nodes,
            intervals,
            end: ScalarJet::new(2 * n),
            output_jets,
        })
    }

    /// The system.
    pub fn system(&self) -> &'a dyn System {
        self.sys
    }

    /// The spec.
    pub fn spec(&self) -> &Spec {
        &self.spec
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The units of the variables and rows the solver works in, if the spec
    /// states units ([`super::Units`]).
    pub fn nlp_units(&self) -> Option<crate::in_units::NlpUnits> {
        let units = self.spec.units.as_ref()?;
        // Every row of a prescribed output in that output's unit.
        let rows: Vec<f64> = self
            .spec
            .end_outputs
            .iter()
            .flat_map(|(name, target)| {
                let unit = units
                    .outputs
                    .iter()
                    .find(|(n, _)| n == name)
                    .map_or(1.0, |(_, u)| *u);
                std::iter::repeat_n(unit, target.len())
            })
            .collect();
        Some(self.layout.nlp_units(units, &rows))
    }

    /// The step `h` at `x`.
    pub fn step(&self, x: &[f64]) -> f64 {
        match self.layout.h() {
            Some(i) => x[i],
            None => self.spec.duration / (self.spec.nodes - 1) as f64,
        }
    }

    /// The initial momentum `p(q_I, q̇_I)`.
    pub fn start_momentum(&self) -> &[f64] {
        &self.p_start
    }

    fn del_columns(&self, k: usize) -> DelColumns {
        let l = &self.layout;
        let j0 = k.saturating_sub(1);
        let j1 = (k + 1).min(l.nodes - 1);
        DelColumns {
            j0,
            count: j1 - j0 + 1,
            end_velocity: k == l.nodes - 1 && l.end_velocity().is_some(),
            free_time: l.h().is_some(),
        }
    }

    /// The variables of the DEL block at node `k`, in [`DelColumns`] order.
    fn del_column_indices(&self, k: usize) -> Vec<usize> {
        let l = &self.layout;
        let dc = self.del_columns(k);
        let nodes = dc.j0..dc.j0 + dc.count;
        let mut cols: Vec<usize> = nodes.clone().flat_map(|j| l.q(j)).collect();
        cols.extend(nodes.flat_map(|j| l.u(j)));
        if dc.end_velocity {
            cols.extend(l.end_velocity().expect("an end velocity"));
        }
        cols.extend(l.h());
        debug_assert_eq!(cols.len(), dc.len(l.n, l.m));
        cols
    }

    fn stage_vars(&self, k: usize) -> Vec<usize> {
        let l = &self.layout;
        let mut v: Vec<usize> = l.q(k).chain(l.q(k + 1)).collect();
        v.extend(l.h());
        v
    }

    fn node_vars(&self, j: usize) -> Vec<usize> {
        let l = &self.layout;
        let mut v: Vec<usize> = l.q(j).chain(l.u(j)).collect();
        v.extend(l.h());
        v
    }

    /// Evaluates all jets at `x` to the order needed.
    fn evaluate_jets(&mut self, x: &[f64], h: f64, need_d: bool, lambda: Option<&[f64]>) {
        let sys = self.sys;
        let l = &self.layout;
        let (n, w) = (l.n, l.node_width());
        let zeros = vec![0.0; n];
        let free = l.free_time;
        let node_order = match (need_d, lambda.is_some()) {
            (_, true) => Order::Hessian,
            (true, false) => Order::Gradient,
            _ => Order::Value,
        };
        let del_lambda = |k: usize| -> &[f64] {
            match (lambda, l.del_rows(k)) {
                (Some(lam), Some(r)) => &lam[r],
                _ => &zeros,
            }
        };
        let stage_order = if need_d {
            Order::Gradient
        } else {
            Order::Value
        };
        let interval = |(k, iw): (usize, &mut IntervalWork)| {
            let q0 = &x[k * w..k * w + n];
            let q1 = &x[(k + 1) * w..(k + 1) * w + n];
            let lam = lambda.map(|_| (del_lambda(k), del_lambda(k + 1)));
            iw.stage
                .evaluate(sys, q0, q1, h, stage_order, lam, free && need_d);
            let map = MidpointMap::new(q0, q1, h);
            iw.map_y.copy_from_slice(&map.y);
            if sys.info().has_midpoint_cost {
                sys.midpoint_cost_jet(&map.y, node_order, &mut iw.cost);
            }
            if l.midpoint_constraints > 0 {
                sys.midpoint_constraints_jet(&map.y, node_order, &mut iw.constraints);
            }
        };
        let node = |(k, nw): (usize, &mut NodeWork)| {
            let xk = &x[k * w..(k + 1) * w];
            match lambda {
                Some(lambda) => {
                    // μ_k = (h/4) Σ_r c_rk λ_r over the DEL rows touching node k (A13, A16).
                    let mu = &mut nw.force_mu;
                    mu.fill(0.0);
                    for r in k.saturating_sub(1)..=(k + 1).min(l.nodes - 1) {
                        if let Some(rows) = l.del_rows(r) {
                            let wgt = 0.25 * h * l.force_weight(r, k);
                            for i in 0..n {
                                mu[i] += wgt * lambda[rows.start + i];
                            }
                        }
                    }
                    nw.force_hess.fill(0.0);
                    sys.forces_jet_contracted(xk, mu, &mut nw.forces, &mut nw.force_hess);
                }
                None => sys.forces_jet(xk, node_order, &mut nw.forces),
            }
            sys.node_cost_jet(xk, node_order, &mut nw.cost);
            if l.node_constraints > 0 {
                sys.node_constraints_jet(xk, node_order, &mut nw.constraints);
            }
        };
        // Serial: measured on 2 cores, splitting one evaluation over rayon's
        // threads lost at every horizon (fish strike, one solve: N = 160
        // 37.8 ms parallel / 36.0 serial, N = 320 228 / 169, N = 640
        // 606 / 539 ms; on the AMD VM, 2026-12-18, stages and nodes split by
        // `rayon::join`: N = 40 13.0 / 9.7 ms, N = 160 43.1 / 45.9 ms — waking
        // the other thread costs more than half an evaluation); parallelism
        // pays across solves instead (multistart, study trials).
        self.intervals.iter_mut().enumerate().for_each(interval);
        self.nodes.iter_mut().enumerate().for_each(node);
        if let Some(vf) = l.end_velocity() {
            let last = l.nodes - 1;
            let y: Vec<f64> = x[l.q(last)].iter().chain(&x[vf]).copied().collect();
            let wv = lambda.map(|lam| {
                let r = l.del_rows(last).expect("end row");
                let mut wv = vec![0.0; 2 * n];
                for i in 0..n {
                    wv[n + i] = -lam[r.start + i];
                }
                wv
            });
            let order = if need_d {
                Order::Hessian
            } else {
                Order::Gradient
            };
            sys.lagrangian_jet(&y, order, wv.as_deref(), &mut self.end);
        }
        let last = l.nodes - 1;
        for (jet, (k, _, _)) in self.output_jets.iter_mut().zip(&self.outputs) {
            sys.output_jet(*k, &x[l.q(last)], node_order, jet);
        }
    }

    /// `C_d` (without the time term) at `x`, from values already evaluated.
    fn cost_value(&self, h: f64) -> f64 {
        let l = &self.layout;
        let nodes: f64 = self
            .nodes
            .iter()
            .enumerate()
            .map(|(k, nw)| l.trapezoid_weight(k) * nw.cost.value)
            .sum();
        let mids: f64 = if self.sys.info().has_midpoint_cost {
            self.intervals.iter().map(|iw| iw.cost.value).sum()
        } else {
            0.0
        };
        h * (nodes + mids)
    }

    /// The discrete cost `C_d` at `x` (without the time term of a free horizon).
    pub fn discrete_cost(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        let h = self.check_step(x)?;
        self.evaluate_jets(x, h, false, None);
        Ok(self.cost_value(h))
    }

    fn check_step(&self, x: &[f64]) -> Result<f64, EvalError> {
        let h = self.step(x);
        if !(h.is_finite() && h > 0.0) {
            return Err(EvalError::Failed(format!(
                "the step h = {h} is not positive"
            )));
        }
        Ok(h)
    }

    /// The discrete momentum at the last node, `D2 L_d(q_{N−2}, q_{N−1}) + f⁺_{N−2}`.
    pub fn final_momentum(&mut self, x: &[f64]) -> Result<Vec<f64>, EvalError> {
        let h = self.check_step(x)?;
        self.evaluate_jets(x, h, false, None);
        let l = &self.layout;
        let last = l.nodes - 1;
        let s = &self.intervals[last - 1].stage;
        Ok((0..l.n)
            .map(|i| {
                s.d2[i]
                    + 0.25
                        * h
                        * (self.nodes[last - 1].forces.value[i] + self.nodes[last].forces.value[i])
            })
            .collect())
    }

    fn fill_constraints(&self, h: f64, c: &mut [f64]) {
        let l = &self.layout;
        let (n, last) = (l.n, l.nodes - 1);
        for k in 0..l.nodes {
            if let Some(r) = l.del_rows(k) {
                let row = &mut c[r];
                row.fill(0.0);
                if k == 0 {
                    row.copy_from_slice(&self.p_start);
                }
                if k >= 1 {
                    for (a, b) in row.iter_mut().zip(&self.intervals[k - 1].stage.d2) {
                        *a += b;
                    }
                }
                if k < last {
                    for (a, b) in row.iter_mut().zip(&self.intervals[k].stage.d1) {
                        *a += b;
                    }
                }
                for j in k.saturating_sub(1)..=(k + 1).min(last) {
                    let wgt = 0.25 * h * l.force_weight(k, j);
                    for (a, f) in row.iter_mut().zip(&self.nodes[j].forces.value) {
                        *a += wgt * f;
                    }
                }
                if k == last {
                    for i in 0..n {
                        row[i] -= self.end.grad[n + i];
                    }
                }
            }
            c[l.node_constraint_rows(k)].copy_from_slice(&self.nodes[k].constraints.value);
            if k < last {
                c[l.midpoint_constraint_rows(k)]
                    .copy_from_slice(&self.intervals[k].constraints.value);
            }
        }
        let base = l.output_rows().start;
        for (jet, (_, off, _)) in self.output_jets.iter().zip(&self.outputs) {
            c[base + off..base + off + jet.outputs()].copy_from_slice(&jet.value);
        }
    }

    fn fill_gradient(&self, h: f64, g: &mut [f64]) {
        let l = &self.layout;
        let (n, w) = (l.n, l.node_width());
        g.fill(0.0);
        let mut g_h = 0.0;
        for (k, nw) in self.nodes.iter().enumerate() {
            let wk = l.trapezoid_weight(k);
            for (i, gi) in nw.cost.grad.iter().enumerate() {
                g[k * w + i] += h * wk * gi;
            }
            g_h += wk * nw.cost.value;
        }
        if self.sys.info().has_midpoint_cost {
            let mut gz = vec![0.0; 2 * n + 1];
            for (k, iw) in self.intervals.iter().enumerate() {
                let map = MidpointMap {
                    n,
                    h,
                    y: iw.map_y.clone(),
                };
                map.compose(&iw.cost.grad, None, &mut gz, None);
                for i in 0..n {
                    g[k * w + i] += h * gz[i];
                    g[(k + 1) * w + i] += h * gz[n + i];
                }
                g_h += iw.cost.value + h * gz[2 * n];
            }
        }
        if let (Some(hi), Some(ft)) = (l.h(), &self.spec.free_time) {
            g[hi] = g_h + ft.weight * (l.nodes - 1) as f64;
        }
    }

    fn fill_jacobian(&self, h: f64, jac: &mut [f64]) {
        let l = &self.layout;
        let (n, m, last) = (l.n, l.m, l.nodes - 1);
        let mut pos = 0;
        for k in 0..l.nodes {
            if l.del_rows(k).is_some() {
                let dc = self.del_columns(k);
                let nc = dc.len(n, m);
                let block = &mut jac[pos..pos + n * nc];
                block.fill(0.0);
                // Stage k−1 contributes D2 L_d(q_{k−1}, q_k); stage k contributes D1 L_d(q_k, q_{k+1}).
                let mut add_stage = |stage: &StageJet, rows_from: usize, j_left: usize| {
                    for i in 0..n {
                        for c in 0..2 * n {
                            let j = if c < n { j_left } else { j_left + 1 };
                            block[i * nc + dc.q(j, n) + c % n] += stage.jac_at(rows_from + i, c);
                        }
                        if l.free_time {
                            block[i * nc + dc.h(n, m)] += stage.jac_h[rows_from + i];
                        }
                    }
                };
                if k >= 1 {
                    add_stage(&self.intervals[k - 1].stage, n, k - 1);
                }
                if k < last {
                    add_stage(&self.intervals[k].stage, 0, k);
                }
                for j in dc.j0..dc.j0 + dc.count {
                    let wgt = 0.25 * h * l.force_weight(k, j);
                    if wgt == 0.0 {
                        continue;
                    }
                    let f = &self.nodes[j].forces;
                    for i in 0..n {
                        for a in 0..n {
                            block[i * nc + dc.q(j, n) + a] += wgt * f.jac(i, a);
                        }
                        for b in 0..m {
                            block[i * nc + dc.u(j, n, m) + b] += wgt * f.jac(i, n + b);
                        }
                        if l.free_time {
                            block[i * nc + dc.h(n, m)] += 0.25 * l.force_weight(k, j) * f.value[i];
                        }
                    }
                }
                if k == last {
                    // −p(q_{N−1}, q̇_F): −L_q̇q and −L_q̇q̇.
                    let d = 2 * n;
                    for i in 0..n {
                        for a in 0..n {
                            block[i * nc + dc.q(last, n) + a] -= self.end.hess[(n + i) * d + a];
                            block[i * nc + dc.vf(n, m) + a] -= self.end.hess[(n + i) * d + n + a];
                        }
                    }
                }
                pos += n * nc;
            }
            let nc_rows = l.node_constraints;
            if nc_rows > 0 {
                let width = n + m;
                jac[pos..pos + nc_rows * width].copy_from_slice(&self.nodes[k].constraints.jac);
                pos += nc_rows * width;
            }
            if k < last && l.midpoint_constraints > 0 {
                let iw = &self.intervals[k];
                let map = MidpointMap {
                    n,
                    h,
                    y: iw.map_y.clone(),
                };
                let width = 2 * n + usize::from(l.free_time);
                let mut gz = vec![0.0; 2 * n + 1];
                for r in 0..l.midpoint_constraints {
                    let grad = &iw.constraints.jac[r * 2 * n..(r + 1) * 2 * n];
                    map.compose(grad, None, &mut gz, None);
                    jac[pos + r * width..pos + r * width + width].copy_from_slice(&gz[..width]);
                }
                pos += l.midpoint_constraints * width;
            }
        }
        for jet in &self.output_jets {
            let len = jet.outputs() * n;
            jac[pos..pos + len].copy_from_slice(&jet.jac);
            pos += len;
        }
    }

    fn fill_hessian(&self, h: f64, sigma: f64, lambda: &[f64], hess: &mut [f64]) {
        let l = &self.layout;
        let (n, m, last) = (l.n, l.m, l.nodes - 1);
        let ft = usize::from(l.free_time);
        let mut pos = 0;
        // Stage blocks over (q_k, q_{k+1}, h).
        let s = 2 * n + ft;
        for (k, iw) in self.intervals.iter().enumerate() {
            let block = &mut hess[pos..pos + s * s];
            block.fill(0.0);
            let st = &iw.stage;
            for r in 0..2 * n {
                for c in 0..2 * n {
                    block[r * s + c] = st.hess[r * 2 * n + c];
                }
                if ft == 1 {
                    block[r * s + 2 * n] = st.hess_h[r];
                    block[2 * n * s + r] = st.hess_h[r];
                }
            }
            if ft == 1 {
                block[s * s - 1] = st.hess_hh;
            }
            let midpoint_cost = self.sys.info().has_midpoint_cost && sigma != 0.0;
            if !midpoint_cost && l.midpoint_constraints == 0 {
                pos += s * s;
                continue;
            }
            let map = MidpointMap {
                n,
                h,
                y: iw.map_y.clone(),
            };
            let e = 2 * n + 1;
            let mut gz = vec![0.0; e];
            let mut hz = vec![0.0; e * e];
            let add = |block: &mut [f64], weight: f64, scale_h: bool, gz: &[f64], hz: &[f64]| {
                // ψ derivatives (gz, hz) times `weight`; with scale_h, of χ = h ψ instead.
                for r in 0..2 * n {
                    for c in 0..2 * n {
                        let v = if scale_h {
                            h * hz[r * e + c]
                        } else {
                            hz[r * e + c]
                        };
                        block[r * s + c] += weight * v;
                    }
                    if ft == 1 {
                        let v = if scale_h {
                            gz[r] + h * hz[r * e + 2 * n]
                        } else {
                            hz[r * e + 2 * n]
                        };
                        block[r * s + 2 * n] += weight * v;
                        block[2 * n * s + r] += weight * v;
                    }
                }
                if ft == 1 {
                    let v = if scale_h {
                        2.0 * gz[2 * n] + h * hz[e * e - 1]
                    } else {
                        hz[e * e - 1]
                    };
                    block[s * s - 1] += weight * v;
                }
            };
            if midpoint_cost {
                map.compose(&iw.cost.grad, Some(&iw.cost.hess), &mut gz, Some(&mut hz));
                add(block, sigma, true, &gz, &hz);
            }
            if l.midpoint_constraints > 0 {
                let rows = l.midpoint_constraint_rows(k);
                let d = 2 * n;
                for r in 0..l.midpoint_constraints {
                    let mu = lambda[rows.start + r];
                    if mu == 0.0 {
                        continue;
                    }
                    let grad = &iw.constraints.jac[r * d..(r + 1) * d];
                    let hy = iw.constraints.hess_block(r);
                    map.compose(grad, Some(hy), &mut gz, Some(&mut hz));
                    add(block, mu, false, &gz, &hz);
                }
            }
            pos += s * s;
        }
        // Node blocks over (q_j, u_j, h).
        let s = n + m + ft;
        let d = n + m;
        for (j, nw) in self.nodes.iter().enumerate() {
            let block = &mut hess[pos..pos + s * s];
            block.fill(0.0);
            // The forces: Σ_i μ_i ∇²Q_i (made with the jets), and with a free
            // step Σ_i (μ_i / h) ∂Q_i (the forces' weight is linear in h).
            for a in 0..d {
                for b in 0..d {
                    block[a * s + b] += nw.force_hess[a * d + b];
                }
            }
            if ft == 1 {
                for (i, &mu) in nw.force_mu.iter().enumerate() {
                    if mu == 0.0 {
                        continue;
                    }
                    for a in 0..d {
                        let v = mu / h * nw.forces.jac(i, a);
                        block[a * s + d] += v;
                        block[d * s + a] += v;
                    }
                }
            }
            if sigma != 0.0 {
                let wk = sigma * l.trapezoid_weight(j);
                for a in 0..d {
                    for b in 0..d {
                        block[a * s + b] += wk * h * nw.cost.hess[a * d + b];
                    }
                    if ft == 1 {
                        block[a * s + d] += wk * nw.cost.grad[a];
                        block[d * s + a] += wk * nw.cost.grad[a];
                    }
                }
            }
            if l.node_constraints > 0 {
                let rows = l.node_constraint_rows(j);
                for r in 0..l.node_constraints {
                    let mu = lambda[rows.start + r];
                    if mu == 0.0 {
                        continue;
                    }
                    let hb = nw.constraints.hess_block(r);
                    for a in 0..d {
                        for b in 0..d {
                            block[a * s + b] += mu * hb[a * d + b];
                        }
                    }
                }
            }
            if j == last {
                let base = l.output_rows().start;
                for (jet, (_, off, _)) in self.output_jets.iter().zip(&self.outputs) {
                    for r in 0..jet.outputs() {
                        let mu = lambda[base + off + r];
                        let hb = jet.hess_block(r);
                        for a in 0..n {
                            for b in 0..n {
                                block[a * s + b] += mu * hb[a * n + b];
                            }
                        }
                    }
                }
            }
            pos += s * s;
        }
        // The end block over (q_{N−1}, q̇_F): Hessian of −λ_end·p = D³L[(0, −λ_end)].
        if l.end_velocity {
            let d2 = 2 * n;
            hess[pos..pos + d2 * d2].copy_from_slice(&self.end.third);
        }
    }
}

impl Nlp for Dmoc<'_> {
    fn num_variables(&self) -> usize {
        self.layout.num_variables()
    }

    /// A free step `h` in units of its nominal value `T / (N − 1)` (`T` the
    /// spec's duration, the guess's): `h` is a hundredth of the coordinates
    /// and controls, and its objective gradient `w_T (N − 1)` dominates the
    /// rest, so unscaled it squeezed every other gradient under the
    /// objective scaling. On sixteen time-free `rua`/`eua` instances the
    /// default multistarts took 13.6 s instead of 20.5 s, with 14 starts at
    /// the iteration limit instead of 24 (BENCHMARKS.md, "The free step in
    /// its own units").
    fn variable_scales(&self) -> Option<Vec<f64>> {
        let hi = self.layout.h()?;
        // Every other variable at its unit (1 in the units the solver works in).
        let mut s = match self.nlp_units() {
            Some(units) => units.variables,
            None => vec![1.0; self.layout.num_variables()],
        };
        s[hi] = self.spec.duration / (self.spec.nodes - 1) as f64;
        Some(s)
    }

    /// With a free step, [`FREE_STEP_OBJECTIVE_MAX_GRADIENT`]: the step's
    /// objective gradient, `C_d / h + w_T (N − 1)` per unit `h`, times its
    /// nominal value (about the objective itself), dominates the rest.
    fn objective_max_gradient(&self) -> Option<f64> {
        self.layout.h().map(|_| FREE_STEP_OBJECTIVE_MAX_GRADIENT)
    }

    fn num_constraints(&self) -> usize {
        self.layout.num_constraints()
    }

    fn bounds(&self) -> Bounds {
        let l = &self.layout;
        let (nv, nc) = (l.num_variables(), l.num_constraints());
        let mut x_lo = vec![f64::NEG_INFINITY; nv];
        let mut x_hi = vec![f64::INFINITY; nv];
        let qb = self.sys.coord_bounds();
        let ub = self.sys.control_bounds();
        let last = l.nodes - 1;
        for k in 0..l.nodes {
            for (i, idx) in l.q(k).enumerate() {
                let fixed = if k == 0 {
                    Some(self.spec.start_q[i])
                } else if k == last {
                    self.spec.end_q[i]
                } else {
                    None
                };
                match fixed {
                    Some(v) => (x_lo[idx], x_hi[idx]) = (v, v),
                    None => (x_lo[idx], x_hi[idx]) = (qb[i].lo, qb[i].hi),
                }
            }
            for (i, idx) in l.u(k).enumerate() {
                match self.spec.fixed_controls[i] {
                    Some(v) => (x_lo[idx], x_hi[idx]) = (v, v),
                    None => (x_lo[idx], x_hi[idx]) = (ub[i].lo, ub[i].hi),
                }
            }
        }
        if let Some(r) = l.end_velocity() {
            for (i, idx) in r.enumerate() {
                if let Some(v) = self.spec.end_qdot[i] {
                    (x_lo[idx], x_hi[idx]) = (v, v);
                }
            }
        }
        if let (Some(hi), Some(ft)) = (l.h(), &self.spec.free_time) {
            let steps = (l.nodes - 1) as f64;
            x_lo[hi] = ft.min_duration / steps;
            x_hi[hi] = ft.max_duration / steps;
        }
        let mut c_lo = vec![0.0; nc];
        let mut c_hi = vec![0.0; nc];
        let nb = self.sys.node_constraint_bounds();
        let mb = self.sys.midpoint_constraint_bounds();
        for k in 0..l.nodes {
            for (r, b) in l.node_constraint_rows(k).zip(&nb) {
                (c_lo[r], c_hi[r]) = (b.lo, b.hi);
            }
            if k < last {
                for (r, b) in l.midpoint_constraint_rows(k).zip(&mb) {
                    (c_lo[r], c_hi[r]) = (b.lo, b.hi);
                }
            }
        }
        let base = l.output_rows().start;
        for (_, off, target) in &self.outputs {
            for (i, v) in target.iter().enumerate() {
                (c_lo[base + off + i], c_hi[base + off + i]) = (*v, *v);
            }
        }
        Bounds {
            x_lo,
            x_hi,
            c_lo,
            c_hi,
        }
    }

    fn structure(&self) -> Structure {
        let l = &self.layout;
        let (n, m, last) = (l.n, l.m, l.nodes - 1);
        let mut jacobian = Vec::new();
        for k in 0..l.nodes {
            if let Some(r) = l.del_rows(k) {
                jacobian.push(JacobianBlock {
                    row0: r.start,
                    rows: n,
                    cols: self.del_column_indices(k),
                });
            }
            if l.node_constraints > 0 {
                jacobian.push(JacobianBlock {
                    row0: l.node_constraint_rows(k).start,
                    rows: l.node_constraints,
                    cols: l.q(k).chain(l.u(k)).collect(),
                });
            }
            if k < last && l.midpoint_constraints > 0 {
                jacobian.push(JacobianBlock {
                    row0: l.midpoint_constraint_rows(k).start,
                    rows: l.midpoint_constraints,
                    cols: self.stage_vars(k),
                });
            }
        }
        let base = l.output_rows().start;
        for (_, off, t) in &self.outputs {
            jacobian.push(JacobianBlock {
                row0: base + off,
                rows: t.len(),
                cols: l.q(last).collect(),
            });
        }
        let mut hessian: Vec<Vec<usize>> = (0..last).map(|k| self.stage_vars(k)).collect();
        hessian.extend((0..l.nodes).map(|j| self.node_vars(j)));
        if let Some(vf) = l.end_velocity() {
            hessian.push(l.q(last).chain(vf).collect());
        }
        let _ = m;
        Structure { jacobian, hessian }
    }

    fn eval(&mut self, x: &[f64], request: Request<'_>) -> Result<(), EvalError> {
        if x.len() != self.layout.num_variables() {
            return Err(EvalError::Failed(format!(
                "expected {} variables, got {}",
                self.layout.num_variables(),
                x.len()
            )));
        }
        check_finite("the point", x)?;
        let h = self.check_step(x)?;
        let need_d =
            request.gradient.is_some() || request.jacobian.is_some() || request.hessian.is_some();
        let lambda = request.hessian.as_ref().map(|(_, l, _)| *l);
        if let Some(l) = lambda
            && l.len() != self.layout.num_constraints()
        {
            return Err(EvalError::Failed(format!(
                "expected {} constraint multipliers for the Hessian, got {}",
                self.layout.num_constraints(),
                l.len()
            )));
        }
        self.evaluate_jets(x, h, need_d, lambda);
        if let Some(f) = request.objective {
            let mut v = self.cost_value(h);
            if let Some(ft) = &self.spec.free_time {
                v += ft.weight * (self.layout.nodes - 1) as f64 * h;
            }
            *f = v;
            check_finite("the objective", std::slice::from_ref(f))?;
        }
        if let Some(c) = request.constraints {
            self.fill_constraints(h, c);
            check_finite("the constraints", c)?;
        }
        if let Some(g) = request.gradient {
            self.fill_gradient(h, g);
            check_finite("the gradient", g)?;
        }
        if let Some(jac) = request.jacobian {
            self.fill_jacobian(h, jac);
            check_finite("the Jacobian", jac)?;
        }
        if let Some((sigma, lambda, hess)) = request.hessian {
            self.fill_hessian(h, sigma, lambda, hess);
            check_finite("the Hessian", hess)?;
        }
        Ok(())
    }
}

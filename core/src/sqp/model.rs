//! The NLP as the solver sees it: validated bounds, scaling, evaluations at
//! a point, and the sparse products with the Jacobian and Hessian blocks.
//!
//! Scaling (IPOPT's gradient-based rule): at the starting point the
//! objective is multiplied by `s_f = min(1, g_f / ‖∇f‖∞)` and constraint
//! `i` by `s_i = min(1, g_max / ‖∇c_i‖∞)`, where `g_f` is
//! [`Nlp::objective_max_gradient`] if the NLP gives one, else `g_max`.
//! Everything inside the solver is scaled; multipliers are unscaled on the
//! way out (`λ = λ_s s / s_f`).
//! Variables are scaled only where the NLP gives typical magnitudes
//! ([`Nlp::variable_scales`]): the solver's `x̃ = x / s_x`, and `x`, `z`
//! are unscaled on the way out (`z = z̃ / (s_f s_x)`).

use std::borrow::Cow;

use crate::nlp::{Bounds, EvalError, JacobianBlock, Nlp, Request, Structure};

use super::status::SqpError;

/// How a constraint row is bounded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    /// `c_lo = c_hi`.
    Equality,
    /// At least one finite side.
    Inequality,
    /// No finite side: never active.
    Free,
}

/// The problem data after validation and scaling.
pub struct Model<'a> {
    nlp: &'a mut dyn Nlp,
    /// Number of variables.
    pub n: usize,
    /// Number of constraints.
    pub m: usize,
    /// Scaled variable bounds (`x̃ = x / s_x`).
    pub x_lo: Vec<f64>,
    /// Scaled variable bounds.
    pub x_hi: Vec<f64>,
    /// Scaled constraint bounds.
    pub c_lo: Vec<f64>,
    /// Scaled constraint bounds.
    pub c_hi: Vec<f64>,
    /// Row kinds.
    pub kind: Vec<RowKind>,
    /// The derivative structure.
    pub structure: Structure,
    /// Objective scale `s_f`.
    pub obj_scale: f64,
    /// Constraint scales `s_i`.
    pub con_scale: Vec<f64>,
    /// Variable scales `s_x` ([`Nlp::variable_scales`]); `None`: all 1.
    pub var_scale: Option<Vec<f64>>,
    /// The NLP's own [`Nlp::objective_max_gradient`], if it gives one.
    pub objective_max_gradient: Option<f64>,
    /// Number of NLP evaluations.
    pub evaluations: usize,
    /// Wall-clock seconds spent in NLP evaluations.
    pub evaluation_seconds: f64,
}

/// Everything known at one iterate (scaled).
#[derive(Clone, Debug)]
pub struct Point {
    /// The iterate.
    pub x: Vec<f64>,
    /// `f_s(x)`.
    pub f: f64,
    /// `c_s(x)`.
    pub c: Vec<f64>,
    /// `∇f_s(x)`.
    pub g: Vec<f64>,
    /// Jacobian values of `c_s`.
    pub jac: Vec<f64>,
    /// Hessian values of `f_s + λ_sᵀ c_s`.
    pub hess: Vec<f64>,
}

impl<'a> Model<'a> {
    /// Validates the NLP's data.
    pub fn new(nlp: &'a mut dyn Nlp) -> Result<Self, SqpError> {
        let n = nlp.num_variables();
        let m = nlp.num_constraints();
        let Bounds {
            x_lo,
            x_hi,
            c_lo,
            c_hi,
        } = nlp.bounds();
        let bad = |s: String| Err(SqpError::InvalidProblem(s));
        if x_lo.len() != n || x_hi.len() != n || c_lo.len() != m || c_hi.len() != m {
            return bad(format!(
                "bounds have lengths {}, {}, {}, {} for {n} variables and {m} constraints",
                x_lo.len(),
                x_hi.len(),
                c_lo.len(),
                c_hi.len()
            ));
        }
        for j in 0..n {
            if x_lo[j].is_nan()
                || x_hi[j].is_nan()
                || x_lo[j] > x_hi[j]
                || x_lo[j] == f64::INFINITY
                || x_hi[j] == f64::NEG_INFINITY
            {
                return bad(format!(
                    "variable {j} has bounds [{}, {}]",
                    x_lo[j], x_hi[j]
                ));
            }
        }
        let mut kind = Vec::with_capacity(m);
        for i in 0..m {
            if c_lo[i].is_nan() || c_hi[i].is_nan() || c_lo[i] > c_hi[i] {
                return bad(format!(
                    "constraint {i} has bounds [{}, {}]",
                    c_lo[i], c_hi[i]
                ));
            }
            kind.push(if c_lo[i] == c_hi[i] {
                if !c_lo[i].is_finite() {
                    return bad(format!(
                        "constraint {i} is an equality with an infinite value"
                    ));
                }
                RowKind::Equality
            } else if c_lo[i].is_finite() || c_hi[i].is_finite() {
                RowKind::Inequality
            } else {
                RowKind::Free
            });
        }
        let structure = nlp.structure();
        for (k, b) in structure.jacobian.iter().enumerate() {
            if b.row0 + b.rows > m || b.cols.iter().any(|&c| c >= n) {
                return bad(format!(
                    "Jacobian block {k} lies outside the {m} × {n} matrix"
                ));
            }
        }
        for (k, b) in structure.hessian.iter().enumerate() {
            if b.iter().any(|&c| c >= n) {
                return bad(format!("Hessian block {k} names a variable ≥ {n}"));
            }
        }
        let var_scale = nlp.variable_scales();
        let objective_max_gradient = nlp.objective_max_gradient();
        if let Some(g) = objective_max_gradient
            && !(g.is_finite() && g > 0.0)
        {
            return bad(format!(
                "the objective's largest unscaled gradient is {g}, not a positive number"
            ));
        }
        let (mut x_lo, mut x_hi) = (x_lo, x_hi);
        if let Some(sx) = &var_scale {
            if sx.len() != n {
                return bad(format!(
                    "variable scales have {} entries for {n} variables",
                    sx.len()
                ));
            }
            if let Some(j) = sx.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return bad(format!("variable {j} has scale {}", sx[j]));
            }
            for j in 0..n {
                x_lo[j] /= sx[j];
                x_hi[j] /= sx[j];
            }
        }
        Ok(Model {
            nlp,
            n,
            m,
            x_lo,
            x_hi,
            c_lo,
            c_hi,
            kind,
            structure,
            obj_scale: 1.0,
            con_scale: vec![1.0; m],
            var_scale,
            objective_max_gradient,
            evaluations: 0,
            evaluation_seconds: 0.0,
        })
    }

    /// The solver's `x̃ = x / s_x` of the NLP's own `x`.
    pub fn scaled_x(&self, x: &[f64]) -> Vec<f64> {
        match &self.var_scale {
            None => x.to_vec(),
            Some(sx) => x.iter().zip(sx).map(|(v, s)| v / s).collect(),
        }
    }

    /// The NLP's own `x = s_x x̃` of the solver's `x̃`.
    pub fn unscaled_x<'x>(&self, x: &'x [f64]) -> Cow<'x, [f64]> {
        match &self.var_scale {
            None => Cow::Borrowed(x),
            Some(sx) => Cow::Owned(x.iter().zip(sx).map(|(v, s)| v * s).collect()),
        }
    }

    /// The variable scale `s_j`.
    pub fn var_scale(&self, j: usize) -> f64 {
        self.var_scale.as_ref().map_or(1.0, |sx| sx[j])
    }

    /// Derivatives with respect to `x` turned into ones with respect to `x̃`:
    /// `∇̃f = s_x ∇f`, Jacobian columns `× s_j`, Hessian entries `× s_a s_b`.
    fn scale_variables(&self, g: &mut [f64], jac: &mut [f64], hess: Option<&mut [f64]>) {
        let Some(sx) = &self.var_scale else {
            return;
        };
        for (v, s) in g.iter_mut().zip(sx) {
            *v *= s;
        }
        let mut k = 0;
        for b in &self.structure.jacobian {
            for _ in 0..b.rows {
                for &c in &b.cols {
                    jac[k] *= sx[c];
                    k += 1;
                }
            }
        }
        if let Some(h) = hess {
            let mut k = 0;
            for b in &self.structure.hessian {
                for &ga in b {
                    for &gb in b {
                        h[k] *= sx[ga] * sx[gb];
                        k += 1;
                    }
                }
            }
        }
    }

    /// Chooses the scaling from the gradients at `x` (call once, before scaled evaluations).
    pub fn choose_scaling(&mut self, x: &[f64], max_gradient: f64) -> Result<(), EvalError> {
        let mut g = vec![0.0; self.n];
        let mut jac = vec![0.0; self.structure.jacobian_len()];
        let xu = self.unscaled_x(x);
        self.nlp.eval(
            &xu,
            Request {
                gradient: Some(&mut g),
                jacobian: Some(&mut jac),
                ..Default::default()
            },
        )?;
        self.scale_variables(&mut g, &mut jac, None);
        self.evaluations += 1;
        self.set_scaling(&g, &jac, max_gradient);
        Ok(())
    }

    /// [`Model::choose_scaling`] at `p.x` and [`Model::eval_all`] there with
    /// zero multipliers, the same numbers to the bit, for a cold start: in
    /// one evaluation of the NLP when the objective keeps its scale (the
    /// unscaled derivatives and the Hessian of `f` alone are then the scaled
    /// ones, but for the rows' scales), in two when it does not.
    pub fn choose_scaling_and_eval_cold(
        &mut self,
        p: &mut Point,
        max_gradient: f64,
    ) -> Result<(), EvalError> {
        let t0 = std::time::Instant::now();
        let zeros = vec![0.0; self.m];
        let mut f = 0.0;
        let xu = self.unscaled_x(&p.x);
        let result = self.nlp.eval(
            &xu,
            Request {
                objective: Some(&mut f),
                constraints: Some(&mut p.c),
                gradient: Some(&mut p.g),
                jacobian: Some(&mut p.jac),
                // σ = 1: unscaled (the objective's scale is not chosen yet).
                hessian: Some((1.0, &zeros, &mut p.hess)),
            },
        );
        self.evaluation_seconds += t0.elapsed().as_secs_f64();
        result?;
        self.evaluations += 1;
        self.scale_variables(&mut p.g, &mut p.jac, Some(&mut p.hess));
        self.set_scaling(&p.g, &p.jac, max_gradient);
        if self.obj_scale != 1.0 {
            return self.eval_all(p, Some(&zeros));
        }
        self.scale_rows(&mut p.jac);
        for (ci, s) in p.c.iter_mut().zip(&self.con_scale) {
            *ci *= s;
        }
        p.f = f;
        Ok(())
    }

    /// The objective's scale and the rows' from the variable-scaled gradient
    /// and Jacobian (IPOPT's gradient-based scaling), and the rows' bounds in
    /// their scale.
    fn set_scaling(&mut self, g: &[f64], jac: &[f64], max_gradient: f64) {
        let objective_max = self.objective_max_gradient.unwrap_or(max_gradient);
        let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.obj_scale = if gmax > objective_max {
            objective_max / gmax
        } else {
            1.0
        };
        let mut row_max = vec![0.0f64; self.m];
        let mut k = 0;
        for b in &self.structure.jacobian {
            for r in 0..b.rows {
                for _ in 0..b.cols.len() {
                    row_max[b.row0 + r] = row_max[b.row0 + r].max(jac[k].abs());
                    k += 1;
                }
            }
        }
        for i in 0..self.m {
            self.con_scale[i] = if row_max[i] > max_gradient {
                max_gradient / row_max[i]
            } else {
                1.0
            };
            self.c_lo[i] *= self.con_scale[i];
            self.c_hi[i] *= self.con_scale[i];
        }
    }

    /// Jacobian values times their rows' scales.
    fn scale_rows(&self, jac: &mut [f64]) {
        let mut k = 0;
        for b in &self.structure.jacobian {
            for r in 0..b.rows {
                let s = self.con_scale[b.row0 + r];
                for _ in 0..b.cols.len() {
                    jac[k] *= s;
                    k += 1;
                }
            }
        }
    }

    /// Scaled `f` and `c` at `x`.
    pub fn eval_fc(&mut self, x: &[f64], c: &mut [f64]) -> Result<f64, EvalError> {
        let t0 = std::time::Instant::now();
        let mut f = 0.0;
        let xu = self.unscaled_x(x);
        self.nlp.eval(
            &xu,
            Request {
                objective: Some(&mut f),
                constraints: Some(c),
                ..Default::default()
            },
        )?;
        self.evaluations += 1;
        self.evaluation_seconds += t0.elapsed().as_secs_f64();
        for (ci, s) in c.iter_mut().zip(&self.con_scale) {
            *ci *= s;
        }
        Ok(f * self.obj_scale)
    }

    /// Scaled `f`, `c`, `∇f`, Jacobian and, with `lambda`, the Hessian of
    /// `f_s + λ_sᵀ c_s` at `p.x`, in one evaluation of the NLP (without
    /// `lambda` the Hessian is left as it was). The values are those of
    /// [`Model::eval_fc`] to the bit: a problem's jets give their values by
    /// the same arithmetic at every order.
    pub fn eval_all(&mut self, p: &mut Point, lambda: Option<&[f64]>) -> Result<(), EvalError> {
        let t0 = std::time::Instant::now();
        let mut f = 0.0;
        let result = self.eval_derivatives_with(p, lambda, Some(&mut f));
        self.evaluation_seconds += t0.elapsed().as_secs_f64();
        result?;
        for (ci, s) in p.c.iter_mut().zip(&self.con_scale) {
            *ci *= s;
        }
        p.f = f * self.obj_scale;
        Ok(())
    }

    /// Scaled `∇f`, Jacobian and the Hessian of `f_s + λ_sᵀ c_s` at `p.x`.
    pub fn eval_derivatives(&mut self, p: &mut Point, lambda: &[f64]) -> Result<(), EvalError> {
        let t0 = std::time::Instant::now();
        let result = self.eval_derivatives_with(p, Some(lambda), None);
        self.evaluation_seconds += t0.elapsed().as_secs_f64();
        result
    }

    /// Scaled `∇f` and Jacobian at `p.x`, without the Hessian (left as it was).
    pub fn eval_first_derivatives(&mut self, p: &mut Point) -> Result<(), EvalError> {
        let t0 = std::time::Instant::now();
        let result = self.eval_derivatives_with(p, None, None);
        self.evaluation_seconds += t0.elapsed().as_secs_f64();
        result
    }

    /// The derivatives of [`Model::eval_derivatives`], and with `values` also
    /// the unscaled objective into it and the unscaled constraints into `p.c`.
    fn eval_derivatives_with(
        &mut self,
        p: &mut Point,
        lambda: Option<&[f64]>,
        values: Option<&mut f64>,
    ) -> Result<(), EvalError> {
        let with_values = values.is_some();
        let lam: Option<Vec<f64>> = lambda.map(|lambda| {
            lambda
                .iter()
                .zip(&self.con_scale)
                .map(|(l, s)| l * s)
                .collect()
        });
        let xu = self.unscaled_x(&p.x);
        self.nlp.eval(
            &xu,
            Request {
                objective: values,
                constraints: with_values.then_some(&mut p.c[..]),
                gradient: Some(&mut p.g),
                jacobian: Some(&mut p.jac),
                hessian: lam.as_deref().map(|l| (self.obj_scale, l, &mut p.hess[..])),
            },
        )?;
        self.scale_variables(
            &mut p.g,
            &mut p.jac,
            lam.is_some().then_some(&mut p.hess[..]),
        );
        self.evaluations += 1;
        for v in p.g.iter_mut() {
            *v *= self.obj_scale;
        }
        self.scale_rows(&mut p.jac);
        Ok(())
    }

    /// A point at `x` with storage for its derivatives.
    pub fn new_point(&self, x: Vec<f64>) -> Point {
        Point {
            x,
            f: 0.0,
            c: vec![0.0; self.m],
            g: vec![0.0; self.n],
            jac: vec![0.0; self.structure.jacobian_len()],
            hess: vec![0.0; self.structure.hessian_len()],
        }
    }

    /// `J d`.
    ///
    /// The rows of a Jacobian block share its columns: four of them are
    /// summed side by side (each its own running sum, in column order, so
    /// every row's sum is formed as one at a time would form it), which
    /// reads `d` once for the four and keeps four additions in flight.
    pub fn jac_mul(&self, jac: &[f64], d: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (b, values) in self.jacobian_blocks(jac) {
            add_block_times(values, b.rows, &b.cols, d, out, |r| b.row0 + r);
        }
    }

    /// Every Jacobian block with its values (row-major, `rows × cols`) in `jac`.
    fn jacobian_blocks<'s>(
        &'s self,
        jac: &'s [f64],
    ) -> impl Iterator<Item = (&'s JacobianBlock, &'s [f64])> + 's {
        let mut k = 0;
        self.structure.jacobian.iter().map(move |b| {
            let len = b.rows * b.cols.len();
            k += len;
            (b, &jac[k - len..k])
        })
    }

    /// `Jᵀ λ`.
    ///
    /// Four rows of a block at a time: `out_c` takes their terms in row
    /// order, as row after row would add them.
    pub fn jac_t_mul(&self, jac: &[f64], lambda: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (b, values) in self.jacobian_blocks(jac) {
            let nc = b.cols.len();
            let mut r = 0;
            while r + ROWS_TOGETHER <= b.rows {
                let l: [f64; ROWS_TOGETHER] = std::array::from_fn(|t| lambda[b.row0 + r + t]);
                let rows = &values[r * nc..(r + ROWS_TOGETHER) * nc];
                for (j, &c) in b.cols.iter().enumerate() {
                    let mut o = out[c];
                    for (t, lt) in l.iter().enumerate() {
                        o += rows[t * nc + j] * lt;
                    }
                    out[c] = o;
                }
                r += ROWS_TOGETHER;
            }
            for r in r..b.rows {
                let l = lambda[b.row0 + r];
                for (&v, &c) in values[r * nc..(r + 1) * nc].iter().zip(&b.cols) {
                    out[c] += v * l;
                }
            }
        }
    }

    /// `(Jᵀ λ)_c` for the columns `c` with `wanted[c]`, the others zero:
    /// each entry the same sum, in the same order, as [`Model::jac_t_mul`]'s.
    pub fn jac_t_mul_where(&self, jac: &[f64], lambda: &[f64], wanted: &[bool], out: &mut [f64]) {
        out.fill(0.0);
        for (b, values) in self.jacobian_blocks(jac) {
            let nc = b.cols.len();
            for (j, &c) in b.cols.iter().enumerate() {
                if wanted[c] {
                    let mut o = out[c];
                    for r in 0..b.rows {
                        o += values[r * nc + j] * lambda[b.row0 + r];
                    }
                    out[c] = o;
                }
            }
        }
    }

    /// `H d` for Hessian values in block order.
    ///
    /// Four rows of a block side by side, as in [`Model::jac_mul`].
    pub fn hess_mul(&self, hess: &[f64], d: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        let mut k = 0;
        for b in &self.structure.hessian {
            let len = b.len() * b.len();
            add_block_times(&hess[k..k + len], b.len(), b, d, out, |a| b[a]);
            k += len;
        }
    }

    /// Violation of constraint `i` at scaled value `c` (0 if within its bounds).
    #[inline]
    pub fn row_violation(&self, i: usize, c: f64) -> f64 {
        (self.c_lo[i] - c).max(c - self.c_hi[i]).max(0.0)
    }

    /// `(Σ_i viol_i, max_i viol_i)` of scaled constraint values.
    pub fn violation(&self, c: &[f64]) -> (f64, f64) {
        let mut l1 = 0.0;
        let mut inf = 0.0f64;
        for (i, &ci) in c.iter().enumerate() {
            let v = self.row_violation(i, ci);
            l1 += v;
            inf = inf.max(v);
        }
        (l1, inf)
    }

    /// The unscaled `‖c − proj(c)‖∞`.
    pub fn unscaled_violation(&self, c: &[f64]) -> f64 {
        let mut inf = 0.0f64;
        for (i, &ci) in c.iter().enumerate() {
            inf = inf.max(self.row_violation(i, ci) / self.con_scale[i]);
        }
        inf
    }
}

/// Rows of a block that [`Model::jac_mul`], [`Model::jac_t_mul`] and
/// [`Model::hess_mul`] take together.
const ROWS_TOGETHER: usize = 4;

/// `out[row_of(r)] += values_r · d_cols` for the `rows` row-major rows of a
/// block over the columns `cols`, [`ROWS_TOGETHER`] rows side by side.
#[inline(always)]
fn add_block_times(
    values: &[f64],
    rows: usize,
    cols: &[usize],
    d: &[f64],
    out: &mut [f64],
    row_of: impl Fn(usize) -> usize,
) {
    let nc = cols.len();
    let mut r = 0;
    while r + ROWS_TOGETHER <= rows {
        let s = rows_times::<ROWS_TOGETHER>(&values[r * nc..(r + ROWS_TOGETHER) * nc], nc, cols, d);
        for (t, st) in s.iter().enumerate() {
            out[row_of(r + t)] += st;
        }
        r += ROWS_TOGETHER;
    }
    for r in r..rows {
        out[row_of(r)] += rows_times::<1>(&values[r * nc..(r + 1) * nc], nc, cols, d)[0];
    }
}

/// `[row_0 · d_cols, …, row_{R−1} · d_cols]` for the `R` consecutive
/// row-major rows of `rows` (`nc` values each, over the columns `cols`):
/// every sum starts at zero and adds its terms in column order.
#[inline(always)]
fn rows_times<const R: usize>(rows: &[f64], nc: usize, cols: &[usize], d: &[f64]) -> [f64; R] {
    let mut s = [0.0f64; R];
    for (j, &c) in cols.iter().enumerate() {
        let dc = d[c];
        for (t, st) in s.iter_mut().enumerate() {
            *st += rows[t * nc + j] * dc;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An NLP of which only the structure is read: Jacobian blocks of 1, 4,
    /// 6 and 9 rows and Hessian blocks of 3, 4 and 9 variables, overlapping,
    /// so that every path of the four-rows-together products is taken.
    struct Shapes;

    impl Nlp for Shapes {
        fn num_variables(&self) -> usize {
            12
        }
        fn num_constraints(&self) -> usize {
            20
        }
        fn bounds(&self) -> Bounds {
            Bounds {
                x_lo: vec![f64::NEG_INFINITY; 12],
                x_hi: vec![f64::INFINITY; 12],
                c_lo: vec![0.0; 20],
                c_hi: vec![0.0; 20],
            }
        }
        fn structure(&self) -> Structure {
            let block = |row0, rows, cols: &[usize]| JacobianBlock {
                row0,
                rows,
                cols: cols.to_vec(),
            };
            Structure {
                jacobian: vec![
                    block(0, 1, &[3, 0, 7]),
                    block(1, 4, &[0, 1, 2, 3, 4]),
                    block(5, 6, &[11, 2, 5, 8, 9, 10, 6]),
                    block(11, 9, &[1, 4, 7, 10]),
                ],
                hessian: vec![vec![0, 5, 9], vec![2, 3, 4, 11], (0..9).rev().collect()],
            }
        }
        fn eval(&mut self, _: &[f64], _: Request<'_>) -> Result<(), EvalError> {
            Err(EvalError::Failed("only the structure is read".into()))
        }
    }

    /// Values with many significant bits (sums of them round differently
    /// when added in another order).
    fn values(len: usize, seed: usize) -> Vec<f64> {
        (0..len)
            .map(|i| {
                ((i * 7919 + seed * 104_729) % 1009) as f64 / 97.0 - 5.2 + 1.0 / (3.0 + i as f64)
            })
            .collect()
    }

    #[test]
    fn the_block_products_add_in_the_one_row_order() {
        let mut nlp = Shapes;
        let model = Model::new(&mut nlp).expect("valid");
        let s = &model.structure;
        let (jac, hess) = (values(s.jacobian_len(), 1), values(s.hessian_len(), 2));
        let (d, lambda) = (values(12, 3), values(20, 4));
        // One row at a time, as the products read before they took four.
        let (mut jd, mut jtl, mut hd) = (vec![0.0; 20], vec![0.0; 12], vec![0.0; 12]);
        let mut k = 0;
        for b in &s.jacobian {
            for r in 0..b.rows {
                let mut sum = 0.0;
                for &c in &b.cols {
                    sum += jac[k] * d[c];
                    jtl[c] += jac[k] * lambda[b.row0 + r];
                    k += 1;
                }
                jd[b.row0 + r] += sum;
            }
        }
        let mut k = 0;
        for b in &s.hessian {
            for &ga in b {
                let mut sum = 0.0;
                for &gb in b {
                    sum += hess[k] * d[gb];
                    k += 1;
                }
                hd[ga] += sum;
            }
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut out = vec![f64::NAN; 20];
        model.jac_mul(&jac, &d, &mut out);
        assert_eq!(bits(&out), bits(&jd), "J d");
        let mut out = vec![f64::NAN; 12];
        model.jac_t_mul(&jac, &lambda, &mut out);
        assert_eq!(bits(&out), bits(&jtl), "Jᵀ λ");
        model.hess_mul(&hess, &d, &mut out);
        assert_eq!(bits(&out), bits(&hd), "H d");
        let wanted: Vec<bool> = (0..12).map(|c| c % 3 != 1).collect();
        model.jac_t_mul_where(&jac, &lambda, &wanted, &mut out);
        let some: Vec<f64> = (0..12)
            .map(|c| if wanted[c] { jtl[c] } else { 0.0 })
            .collect();
        assert_eq!(bits(&out), bits(&some), "Jᵀ λ on some columns");
    }
}

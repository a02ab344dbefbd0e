//! An NLP stated in characteristic units: `x̃ = x / D`, `c̃ = c / E`,
//! `f̃ = f / c₀`, the program the solver sees when the NLP's own units are far
//! from those its tolerances are tuned for.
//!
//! The SQP's tolerances are absolute numbers (`constraint_tol = 1e-8` on the
//! unscaled violation, IPOPT's convention), and so are several of its
//! safeguards. A fish strike with every length ten times the paper's has DEL
//! rows whose terms are `10⁴` times larger, and their round-off lies above
//! `constraint_tol`; a strike a thousand times shorter moves its momenta the
//! other way. In units where the system is of ordinary size the program is
//! the same, to round-off, as that of a similar system the solver handles
//! well, and with units that are powers of two it is the same bit for bit
//! (BENCHMARKS.md, "Characteristic units").
//!
//! Here: [`NlpUnits`] (the units of every variable, constraint row and the
//! objective), the adapter [`InUnits`], and the maps of a [`Start`] into the
//! units ([`NlpUnits::start_in_units`]) and of a [`SolveResult`] out of them
//! ([`NlpUnits::result_from_units`]). Not here: where the units of a
//! transcription come from ([`crate::transcription::Units`], per coordinate,
//! control, time and energy, measured by
//! [`crate::transcription::characteristic_units()`] when a spec states none,
//! and [`crate::transcription::Layout::nlp_units`], per row), and the solver's own gradient-based scaling, which acts on top
//! ([`crate::sqp`]).

use crate::nlp::{Bounds, EvalError, Nlp, Request, Structure};
use crate::sqp::{SolveResult, Start};

/// The units of an NLP's variables `D`, constraint rows `E` and objective `c₀`
/// (all positive and finite): the solver works in `x / D`, `c / E`, `f / c₀`.
#[derive(Clone, Debug, PartialEq)]
pub struct NlpUnits {
    /// `D_j`, per variable.
    pub variables: Vec<f64>,
    /// `E_i`, per constraint row.
    pub constraints: Vec<f64>,
    /// `c₀`.
    pub objective: f64,
}

impl NlpUnits {
    /// A start of the NLP in its own units, in these: `x / D`, and the
    /// multipliers of `L = f + λᵀc + zᵀx` as `λ E / c₀` and `z D / c₀`. A
    /// vector of the wrong length is passed on as it is, for the solver to
    /// reject by name.
    pub fn start_in_units(&self, s: &Start) -> Start {
        let (d, e, c0) = (&self.variables, &self.constraints, self.objective);
        let map = |v: &[f64], u: &[f64], f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> {
            if v.len() == u.len() {
                v.iter().zip(u).map(|(v, u)| f(*v, *u)).collect()
            } else {
                v.to_vec()
            }
        };
        Start {
            x: map(&s.x, d, &|x, d| x / d),
            lambda: s.lambda.as_ref().map(|l| map(l, e, &|l, e| l * e / c0)),
            z: s.z.as_ref().map(|z| map(z, d, &|z, d| z * d / c0)),
        }
    }

    /// A result of the solve in these units, in the NLP's own: the point,
    /// the multipliers and the objective mapped back, and the constraint
    /// violation recomputed in the NLP's units by evaluating `nlp` at the point
    /// (the scaled measures — dual infeasibility, complementarity, KKT error —
    /// are the solver's and stay as they are).
    pub fn result_from_units(
        &self,
        nlp: &mut dyn Nlp,
        mut r: SolveResult,
    ) -> Result<SolveResult, EvalError> {
        let (d, e, c0) = (&self.variables, &self.constraints, self.objective);
        r.x.iter_mut().zip(d).for_each(|(x, d)| *x *= d);
        r.lambda.iter_mut().zip(e).for_each(|(l, e)| *l *= c0 / e);
        r.z.iter_mut().zip(d).for_each(|(z, d)| *z *= c0 / d);
        r.objective *= c0;
        let mut c = vec![0.0; nlp.num_constraints()];
        nlp.eval(
            &r.x,
            Request {
                constraints: Some(&mut c),
                ..Request::default()
            },
        )?;
        let b = nlp.bounds();
        r.primal_infeasibility = c
            .iter()
            .zip(b.c_lo.iter().zip(&b.c_hi))
            .map(|(&c, (&lo, &hi))| (lo - c).max(c - hi).max(0.0))
            .fold(0.0, f64::max);
        Ok(r)
    }
}

/// The NLP `nlp` in the units `units`: minimize `f(D x̃) / c₀` subject to
/// `c(D x̃) / E` within the bounds `/ E`, `x̃` within the bounds `/ D`.
pub struct InUnits<'a> {
    nlp: &'a mut dyn Nlp,
    units: &'a NlpUnits,
    /// The Jacobian value `k`'s row and column (in [`Structure::jacobian`] order).
    jacobian_entries: Vec<(usize, usize)>,
    /// The Hessian value `k`'s row and column (in [`Structure::hessian`] order).
    hessian_entries: Vec<(usize, usize)>,
    /// `x = D x̃`.
    x: Vec<f64>,
    /// The multipliers of `c`, `λ̃ / E`.
    lambda: Vec<f64>,
}

impl<'a> InUnits<'a> {
    /// `nlp` in `units`, which must have its numbers of variables and rows.
    pub fn new(nlp: &'a mut dyn Nlp, units: &'a NlpUnits) -> Self {
        assert_eq!(units.variables.len(), nlp.num_variables(), "variable units");
        assert_eq!(units.constraints.len(), nlp.num_constraints(), "row units");
        let s = nlp.structure();
        let mut jacobian_entries = Vec::with_capacity(s.jacobian_len());
        for b in &s.jacobian {
            for i in b.row0..b.row0 + b.rows {
                jacobian_entries.extend(b.cols.iter().map(|&j| (i, j)));
            }
        }
        let mut hessian_entries = Vec::with_capacity(s.hessian_len());
        for vars in &s.hessian {
            for &j in vars {
                hessian_entries.extend(vars.iter().map(|&k| (j, k)));
            }
        }
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        InUnits {
            nlp,
            units,
            jacobian_entries,
            hessian_entries,
            x: vec![0.0; n],
            lambda: vec![0.0; m],
        }
    }
}

impl Nlp for InUnits<'_> {
    fn num_variables(&self) -> usize {
        self.nlp.num_variables()
    }

    fn num_constraints(&self) -> usize {
        self.nlp.num_constraints()
    }

    fn bounds(&self) -> Bounds {
        let (d, e) = (&self.units.variables, &self.units.constraints);
        let mut b = self.nlp.bounds();
        for (j, d) in d.iter().enumerate() {
            b.x_lo[j] /= d;
            b.x_hi[j] /= d;
        }
        for (i, e) in e.iter().enumerate() {
            b.c_lo[i] /= e;
            b.c_hi[i] /= e;
        }
        b
    }

    fn structure(&self) -> Structure {
        self.nlp.structure()
    }

    fn eval(&mut self, x: &[f64], request: Request<'_>) -> Result<(), EvalError> {
        let u = self.units;
        let (d, e, c0) = (&u.variables, &u.constraints, u.objective);
        for ((x, xt), d) in self.x.iter_mut().zip(x).zip(d) {
            *x = xt * d;
        }
        let Request {
            mut objective,
            mut gradient,
            mut constraints,
            mut jacobian,
            mut hessian,
        } = request;
        if let Some((_, lambda, _)) = &hessian {
            for ((l, lt), e) in self.lambda.iter_mut().zip(*lambda).zip(e) {
                *l = lt / e;
            }
        }
        self.nlp.eval(
            &self.x,
            Request {
                objective: objective.as_deref_mut(),
                gradient: gradient.as_deref_mut(),
                constraints: constraints.as_deref_mut(),
                jacobian: jacobian.as_deref_mut(),
                hessian: hessian
                    .as_mut()
                    .map(|(sigma, _, values)| (*sigma / c0, &self.lambda[..], &mut **values)),
            },
        )?;
        if let Some(f) = objective {
            *f /= c0;
        }
        if let Some(g) = gradient {
            for (g, d) in g.iter_mut().zip(d) {
                *g *= d / c0;
            }
        }
        if let Some(c) = constraints {
            for (c, e) in c.iter_mut().zip(e) {
                *c /= e;
            }
        }
        if let Some(jac) = jacobian {
            for (v, &(i, j)) in jac.iter_mut().zip(&self.jacobian_entries) {
                *v *= d[j] / e[i];
            }
        }
        if let Some((_, _, values)) = hessian {
            for (v, &(j, k)) in values.iter_mut().zip(&self.hessian_entries) {
                *v *= d[j] * d[k];
            }
        }
        Ok(())
    }

    /// The NLP's typical magnitudes (in its own units) in these units.
    fn variable_scales(&self) -> Option<Vec<f64>> {
        let s = self.nlp.variable_scales()?;
        Some(
            s.iter()
                .zip(&self.units.variables)
                .map(|(s, d)| s / d)
                .collect(),
        )
    }

    fn objective_max_gradient(&self) -> Option<f64> {
        self.nlp.objective_max_gradient()
    }
}

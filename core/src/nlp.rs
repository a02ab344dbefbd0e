//! The nonlinear program interface every solver client implements.
//!
//! ```text
//! minimize f(x)   subject to   c_lo ≤ c(x) ≤ c_hi,   x_lo ≤ x ≤ x_hi
//! ```
//!
//! Equalities have `c_lo = c_hi`; a variable with `x_lo = x_hi` is fixed.
//! Derivatives have a fixed structure, declared once by [`Nlp::structure`]:
//! the Jacobian as dense row blocks over listed columns, the Hessian of the
//! Lagrangian `σ f + λᵀ c` as dense symmetric blocks over listed variables
//! (overlapping blocks add up). A solver builds its sparse (CSC) matrices
//! from that structure once and refills values through slot maps.
//!
//! [`dense`] adapts a small problem written as generic functions (for
//! example a Hock–Schittkowski problem) into an [`Nlp`] with exact num-dual
//! derivatives.

/// A dense block of Jacobian rows `row0 .. row0 + rows` over the columns `cols`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JacobianBlock {
    /// First constraint row.
    pub row0: usize,
    /// Number of rows.
    pub rows: usize,
    /// The variables (columns) the rows depend on; no repeats.
    pub cols: Vec<usize>,
}

/// The fixed derivative structure of an NLP.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Structure {
    /// Jacobian blocks; values are stored block after block, each row-major.
    pub jacobian: Vec<JacobianBlock>,
    /// Hessian blocks (variable lists); values block after block, each a full
    /// symmetric `k × k` row-major matrix.
    pub hessian: Vec<Vec<usize>>,
}

impl Structure {
    /// Number of Jacobian values.
    pub fn jacobian_len(&self) -> usize {
        self.jacobian.iter().map(|b| b.rows * b.cols.len()).sum()
    }
    /// Number of Hessian values.
    pub fn hessian_len(&self) -> usize {
        self.hessian.iter().map(|b| b.len() * b.len()).sum()
    }
}

/// Bounds on variables and constraints (`±∞` where absent).
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    /// Lower bounds of the variables.
    pub x_lo: Vec<f64>,
    /// Upper bounds of the variables.
    pub x_hi: Vec<f64>,
    /// Lower bounds of the constraints.
    pub c_lo: Vec<f64>,
    /// Upper bounds of the constraints.
    pub c_hi: Vec<f64>,
}

/// What an evaluation should compute; each requested output is a buffer to fill.
#[derive(Debug, Default)]
pub struct Request<'a> {
    /// `f(x)`.
    pub objective: Option<&'a mut f64>,
    /// `∇f(x)` (n).
    pub gradient: Option<&'a mut [f64]>,
    /// `c(x)` (m).
    pub constraints: Option<&'a mut [f64]>,
    /// Jacobian values in [`Structure::jacobian`] order.
    pub jacobian: Option<&'a mut [f64]>,
    /// Hessian of `σ f + λᵀ c`: `(σ, λ, values)` in [`Structure::hessian`] order.
    pub hessian: Option<(f64, &'a [f64], &'a mut [f64])>,
}

/// Why an evaluation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// A value came out NaN or infinite.
    #[error("{what} is not finite at entry {index}")]
    NotFinite {
        /// Which output.
        what: &'static str,
        /// The entry.
        index: usize,
    },
    /// The model could not be evaluated at this point.
    #[error("evaluation failed: {0}")]
    Failed(String),
}

/// A smooth nonlinear program with fixed derivative structure.
pub trait Nlp {
    /// Number of variables `n`.
    fn num_variables(&self) -> usize;
    /// Number of constraints `m`.
    fn num_constraints(&self) -> usize;
    /// Variable and constraint bounds.
    fn bounds(&self) -> Bounds;
    /// The derivative structure (called once per solver).
    fn structure(&self) -> Structure;
    /// Evaluates what `request` asks for at `x`.
    fn eval(&mut self, x: &[f64], request: Request<'_>) -> Result<(), EvalError>;
    /// Typical magnitudes `s_j` of the variables, if some are far from 1: the
    /// solver works in `x̃_j = x_j / s_j` (results are in the NLP's own units).
    /// Default: none, every `s_j = 1`.
    fn variable_scales(&self) -> Option<Vec<f64>> {
        None
    }
    /// The largest objective gradient the solver's gradient-based scaling
    /// leaves unscaled, where the NLP knows better than the solver's
    /// `scaling_max_gradient` (IPOPT's `nlp_scaling_max_gradient`, for the
    /// objective alone; constraints keep the setting). Default: none, the
    /// setting's.
    fn objective_max_gradient(&self) -> Option<f64> {
        None
    }
}

/// Checks that every value of a filled buffer is finite.
pub fn check_finite(what: &'static str, values: &[f64]) -> Result<(), EvalError> {
    // `v · 0` is NaN exactly when `v` is not finite: four running sums of it
    // vectorize, where a search for the first bad entry branches per entry
    // (1 % of a fish solve). The search runs only to name the entry.
    let chunks = values.chunks_exact(4);
    let tail: f64 = chunks.remainder().iter().map(|v| v * 0.0).sum();
    let mut acc = [0.0f64; 4];
    for c in chunks {
        for k in 0..4 {
            acc[k] += c[k] * 0.0;
        }
    }
    if ((acc[0] + acc[1]) + (acc[2] + acc[3]) + tail).is_nan() {
        let index = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(EvalError::NotFinite { what, index });
    }
    Ok(())
}

pub mod dense {
    //! Small dense NLPs written as generic functions, differentiated exactly by num-dual.
    //!
    //! Implement [`DenseProblem`] with `N` variables and wrap it in
    //! [`DenseNlp`]: the objective gradient and constraint Jacobian come from
    //! `DualVec<f64, N>`, the Lagrangian Hessian from `Dual2Vec<f64, N>` of
    //! `σ f + λᵀ c`. One dense Jacobian block and one dense Hessian block.

    use nalgebra::Const;
    use num_dual::{Dual2Vec, DualVec};

    use super::{Bounds, EvalError, JacobianBlock, Nlp, Request, Structure, check_finite};
    use crate::scalar::{Dual, Real};

    /// A small NLP over `N` variables, written generically over the number type.
    pub trait DenseProblem<const N: usize> {
        /// Number of constraints.
        fn num_constraints(&self) -> usize;
        /// The objective `f(x)`.
        fn objective<D: Dual>(&self, x: &[Real<D>; N]) -> Real<D>;
        /// The constraints `c(x)` into `c`.
        fn constraints<D: Dual>(&self, x: &[Real<D>; N], c: &mut [Real<D>]);
        /// Variable and constraint bounds.
        fn bounds(&self) -> Bounds;
    }

    /// An [`Nlp`] built from a [`DenseProblem`].
    #[derive(Clone, Debug)]
    pub struct DenseNlp<P, const N: usize>(pub P);

    fn seed<D: Dual>(x: &[f64], f: impl Fn(usize, f64) -> D) -> Vec<Real<D>> {
        x.iter().enumerate().map(|(i, &v)| Real(f(i, v))).collect()
    }

    impl<P: DenseProblem<N>, const N: usize> Nlp for DenseNlp<P, N> {
        fn num_variables(&self) -> usize {
            N
        }
        fn num_constraints(&self) -> usize {
            self.0.num_constraints()
        }
        fn bounds(&self) -> Bounds {
            self.0.bounds()
        }
        fn structure(&self) -> Structure {
            let m = self.0.num_constraints();
            Structure {
                jacobian: if m > 0 {
                    vec![JacobianBlock {
                        row0: 0,
                        rows: m,
                        cols: (0..N).collect(),
                    }]
                } else {
                    Vec::new()
                },
                hessian: vec![(0..N).collect()],
            }
        }
        fn eval(&mut self, x: &[f64], request: Request<'_>) -> Result<(), EvalError> {
            let p = &self.0;
            let m = p.num_constraints();
            let xs: [f64; N] = x
                .try_into()
                .map_err(|_| EvalError::Failed(format!("expected {N} variables")))?;
            if let Some(f) = request.objective {
                let v = seed::<f64>(&xs, |_, v| v);
                *f = p.objective(&to_array(v)).re();
                check_finite("the objective", std::slice::from_ref(f))?;
            }
            if let Some(c) = request.constraints {
                let v = seed::<f64>(&xs, |_, v| v);
                let mut out = vec![Real::constant(0.0); m];
                p.constraints(&to_array(v), &mut out);
                for (a, b) in c.iter_mut().zip(&out) {
                    *a = b.re();
                }
                check_finite("the constraints", c)?;
            }
            let dv = || {
                to_array(seed::<DualVec<f64, Const<N>>>(&xs, |i, v| {
                    DualVec::<f64, Const<N>>::from_re(v).derivative(i)
                }))
            };
            if let Some(g) = request.gradient {
                let y = p.objective(&dv()).0;
                g.fill(0.0);
                if let Some(e) = y.eps.0 {
                    g.copy_from_slice(e.as_slice());
                }
                check_finite("the gradient", g)?;
            }
            if let Some(jac) = request.jacobian {
                let mut out = vec![Real::constant(0.0); m];
                p.constraints(&dv(), &mut out);
                jac.fill(0.0);
                for (r, y) in out.iter().enumerate() {
                    if let Some(e) = &y.0.eps.0 {
                        jac[r * N..(r + 1) * N].copy_from_slice(e.as_slice());
                    }
                }
                check_finite("the Jacobian", jac)?;
            }
            if let Some((sigma, lambda, hess)) = request.hessian {
                let xd = to_array(seed::<Dual2Vec<f64, Const<N>>>(&xs, |i, v| {
                    Dual2Vec::<f64, Const<N>>::from_re(v).derivative(i)
                }));
                let mut out = vec![Real::constant(0.0); m];
                p.constraints(&xd, &mut out);
                let mut lag = p.objective(&xd) * sigma;
                for (y, l) in out.iter().zip(lambda) {
                    lag += *y * *l;
                }
                hess.fill(0.0);
                if let Some(h) = lag.0.v2.0 {
                    for i in 0..N {
                        for j in 0..N {
                            hess[i * N + j] = h[(i, j)];
                        }
                    }
                }
                check_finite("the Hessian", hess)?;
            }
            Ok(())
        }
    }

    fn to_array<D: Dual, const N: usize>(v: Vec<Real<D>>) -> [Real<D>; N] {
        v.try_into()
            .unwrap_or_else(|_| unreachable!("length checked"))
    }
}

#[cfg(test)]
mod tests {
    use super::{EvalError, check_finite};

    #[test]
    fn check_finite_names_the_first_entry_that_is_not_finite() {
        let mut v: Vec<f64> = (0..23).map(|i| 1e300 * (i as f64 - 11.0)).collect();
        assert_eq!(check_finite("v", &v), Ok(()));
        for (at, bad) in [(0, f64::NAN), (5, f64::INFINITY), (22, f64::NEG_INFINITY)] {
            let keep = v[at];
            v[at] = bad;
            assert_eq!(
                check_finite("v", &v),
                Err(EvalError::NotFinite {
                    what: "v",
                    index: at
                })
            );
            v[at] = keep;
        }
        v[9] = f64::NAN;
        v[17] = f64::INFINITY;
        assert_eq!(
            check_finite("v", &v),
            Err(EvalError::NotFinite {
                what: "v",
                index: 9
            })
        );
        assert_eq!(check_finite("empty", &[]), Ok(()));
    }
}

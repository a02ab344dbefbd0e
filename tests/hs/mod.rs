//! Test problems for the SQP solver.
//!
//! **Hock–Schittkowski problems**, transcribed from W. Hock, K. Schittkowski,
//! *Test Examples for Nonlinear Programming Codes*, LNEMS 187 (1981), and
//! cross-checked line by line against Schittkowski's Fortran `PROB.FOR`
//! (the 2010/2011 "updated set of 306 test problems"), whose refined optimal
//! values are used where the book's figures were rounded or improved later.
//! The 2010 Fortran changed a few problems; we keep the 1981 originals:
//!
//! * HS013: the book starts at `(−2, −2)` (the Fortran at `(0, 0)`, which is
//!   the projection of the book's point onto the bounds);
//! * HS015: the book's objective `100(x₂ − x₁²)² + (1 − x₁)²`, `f* = 306.5`
//!   (the Fortran divides it by 100);
//! * HS021: the book starts at `(−1, −1)` (the Fortran at its projection `(2, −1)`);
//! * HS071: the book's unscaled constraints (the Fortran divides by 25 and 40);
//! * HS106: the book's problem with the refined `f* = 7049.24802` of the 2010
//!   set (the book's 7049.33 belongs to a less accurate x*);
//! * HS108: the book's single bound `x₉ ≥ 0` (the Fortran boxes all variables in `[0, 1]`).
//!
//! Every problem is in Hock–Schittkowski form: equalities `h(x) = 0` first,
//! then inequalities `g(x) ≥ 0`, then simple bounds. Variables are 0-based
//! here (`x[0]` is the book's `x₁`).
//!
//! **Infeasible problems** (no published source; constructed so that the
//! solver must end at a stationary point of the constraint violation).

use dmoc::nlp::Bounds;
use dmoc::nlp::Nlp;
use dmoc::nlp::dense::{DenseNlp, DenseProblem};
use dmoc::{Dual, Real};

const INF: f64 = f64::INFINITY;

/// One test problem with its standard start and its published solution.
pub struct Case {
    /// `HS071` etc.
    pub name: &'static str,
    /// Number of variables.
    pub n: usize,
    /// The standard starting point.
    pub x0: Vec<f64>,
    /// The published optimal value.
    pub f_star: f64,
    /// A published minimizer, if there is one.
    pub x_star: Option<Vec<f64>>,
    /// Tolerance on the constraint violation of the published `x*` (its digits are finite).
    pub x_star_tol: f64,
    /// What is special about it.
    pub note: &'static str,
    /// Other local minima a local method may reach from the standard start.
    pub local_optima: &'static [f64],
    /// Builds the NLP.
    pub nlp: fn() -> Box<dyn Nlp>,
}

impl Case {
    /// Declares other local minima reachable from the standard start.
    ///
    /// HS002's start `(−2, 1)` violates `x2 ≥ 1.5`; projected onto the bound
    /// it lies in the basin of the local minimum `(−1.2210, 1.5)`,
    /// `f = 4.9412`, not of the published `(1.2243, 1.5)`, `f = 0.0504`.
    fn with_local_optima(mut self, f: &'static [f64]) -> Self {
        self.local_optima = f;
        self
    }
}

/// Builds a unit struct implementing [`DenseProblem`] from HS-form data.
macro_rules! hs_problem {
    (
        $name:ident, $n:literal,
        f = |$x:ident| $f:expr;
        eq = [$($h:expr),* $(,)?];
        ineq = [$($g:expr),* $(,)?];
        lo = $lo:expr;
        hi = $hi:expr;
    ) => {
        #[derive(Clone, Copy, Debug, Default)]
        pub struct $name;

        impl $name {
            const EQ: usize = <[&str]>::len(&[$(stringify!($h)),*]);
            const INEQ: usize = <[&str]>::len(&[$(stringify!($g)),*]);
        }

        impl DenseProblem<$n> for $name {
            fn num_constraints(&self) -> usize {
                Self::EQ + Self::INEQ
            }
            fn objective<D: Dual>(&self, $x: &[Real<D>; $n]) -> Real<D> {
                let _ = &$x;
                $f
            }
            fn constraints<D: Dual>(&self, $x: &[Real<D>; $n], c: &mut [Real<D>]) {
                let _ = &$x;
                let values: Vec<Real<D>> = vec![$($h,)* $($g,)*];
                c.copy_from_slice(&values);
            }
            fn bounds(&self) -> Bounds {
                let lo: [f64; $n] = $lo;
                let hi: [f64; $n] = $hi;
                Bounds {
                    x_lo: lo.to_vec(),
                    x_hi: hi.to_vec(),
                    c_lo: vec![0.0; Self::EQ + Self::INEQ],
                    c_hi: [vec![0.0; Self::EQ], vec![INF; Self::INEQ]].concat(),
                }
            }
        }
    };
}

/// `Box<dyn Nlp>` of a problem over `N` variables.
fn boxed<P: DenseProblem<N> + 'static, const N: usize>(p: P) -> Box<dyn Nlp> {
    Box::new(DenseNlp::<P, N>(p))
}

fn constant<D: Dual>(v: f64) -> Real<D> {
    Real::constant(v)
}

// ---------------------------------------------------------------------------
// HS001–HS015
// ---------------------------------------------------------------------------

hs_problem! {
    Hs001, 2,
    f = |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
    eq = [];
    ineq = [];
    lo = [-INF, -1.5];
    hi = [INF; 2];
}

hs_problem! {
    Hs002, 2,
    f = |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
    eq = [];
    ineq = [];
    lo = [-INF, 1.5];
    hi = [INF; 2];
}

hs_problem! {
    Hs003, 2,
    f = |x| x[1] + 1e-5 * (x[1] - x[0]).powi(2);
    eq = [];
    ineq = [];
    lo = [-INF, 0.0];
    hi = [INF; 2];
}

hs_problem! {
    Hs004, 2,
    f = |x| (x[0] + 1.0).powi(3) / 3.0 + x[1];
    eq = [];
    ineq = [];
    lo = [1.0, 0.0];
    hi = [INF; 2];
}

hs_problem! {
    Hs005, 2,
    f = |x| (x[0] + x[1]).sin() + (x[0] - x[1]).powi(2) - 1.5 * x[0] + 2.5 * x[1] + 1.0;
    eq = [];
    ineq = [];
    lo = [-1.5, -3.0];
    hi = [4.0, 3.0];
}

hs_problem! {
    Hs006, 2,
    f = |x| (1.0 - x[0]).powi(2);
    eq = [10.0 * (x[1] - x[0] * x[0])];
    ineq = [];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs007, 2,
    f = |x| (1.0 + x[0] * x[0]).ln() - x[1];
    eq = [(1.0 + x[0] * x[0]).powi(2) + x[1] * x[1] - 4.0];
    ineq = [];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs008, 2,
    f = |x| constant(-1.0);
    eq = [x[0] * x[0] + x[1] * x[1] - 25.0, x[0] * x[1] - 9.0];
    ineq = [];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs009, 2,
    f = |x| (std::f64::consts::PI * x[0] / 12.0).sin() * (std::f64::consts::PI * x[1] / 16.0).cos();
    eq = [4.0 * x[0] - 3.0 * x[1]];
    ineq = [];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs010, 2,
    f = |x| x[0] - x[1];
    eq = [];
    ineq = [-3.0 * x[0] * x[0] + 2.0 * x[0] * x[1] - x[1] * x[1] + 1.0];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs011, 2,
    f = |x| (x[0] - 5.0).powi(2) + x[1] * x[1] - 25.0;
    eq = [];
    ineq = [-x[0] * x[0] + x[1]];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs012, 2,
    f = |x| 0.5 * x[0] * x[0] + x[1] * x[1] - x[0] * x[1] - 7.0 * x[0] - 7.0 * x[1];
    eq = [];
    ineq = [25.0 - 4.0 * x[0] * x[0] - x[1] * x[1]];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs013, 2,
    f = |x| (x[0] - 2.0).powi(2) + x[1] * x[1];
    eq = [];
    ineq = [(1.0 - x[0]).powi(3) - x[1]];
    lo = [0.0; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs014, 2,
    f = |x| (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2);
    eq = [x[0] - 2.0 * x[1] + 1.0];
    ineq = [1.0 - 0.25 * x[0] * x[0] - x[1] * x[1]];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    Hs015, 2,
    f = |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
    eq = [];
    ineq = [x[0] * x[1] - 1.0, x[0] + x[1] * x[1]];
    lo = [-INF; 2];
    hi = [0.5, INF];
}

hs_problem! {
    Hs021, 2,
    f = |x| 0.01 * x[0] * x[0] + x[1] * x[1] - 100.0;
    eq = [];
    ineq = [10.0 * x[0] - x[1] - 10.0];
    lo = [2.0, -50.0];
    hi = [50.0, 50.0];
}

// ---------------------------------------------------------------------------
// HS035–HS053
// ---------------------------------------------------------------------------

hs_problem! {
    Hs035, 3,
    f = |x| 9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
        + 2.0 * x[0] * x[0] + 2.0 * x[1] * x[1] + x[2] * x[2]
        + 2.0 * x[0] * x[1] + 2.0 * x[0] * x[2];
    eq = [];
    ineq = [3.0 - x[0] - x[1] - 2.0 * x[2]];
    lo = [0.0; 3];
    hi = [INF; 3];
}

hs_problem! {
    Hs039, 4,
    f = |x| -x[0];
    eq = [x[1] - x[0].powi(3) - x[2] * x[2], x[0] * x[0] - x[1] - x[3] * x[3]];
    ineq = [];
    lo = [-INF; 4];
    hi = [INF; 4];
}

hs_problem! {
    Hs040, 4,
    f = |x| -x[0] * x[1] * x[2] * x[3];
    eq = [
        x[0].powi(3) + x[1] * x[1] - 1.0,
        x[0] * x[0] * x[3] - x[2],
        x[3] * x[3] - x[1],
    ];
    ineq = [];
    lo = [-INF; 4];
    hi = [INF; 4];
}

hs_problem! {
    Hs042, 4,
    f = |x| (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) + (x[2] - 3.0).powi(2) + (x[3] - 4.0).powi(2);
    eq = [x[0] - 2.0, x[2] * x[2] + x[3] * x[3] - 2.0];
    ineq = [];
    lo = [-INF; 4];
    hi = [INF; 4];
}

hs_problem! {
    Hs043, 4,
    f = |x| x[0] * x[0] + x[1] * x[1] + 2.0 * x[2] * x[2] + x[3] * x[3]
        - 5.0 * x[0] - 5.0 * x[1] - 21.0 * x[2] + 7.0 * x[3];
    eq = [];
    ineq = [
        8.0 - x[0] * x[0] - x[1] * x[1] - x[2] * x[2] - x[3] * x[3] - x[0] + x[1] - x[2] + x[3],
        10.0 - x[0] * x[0] - 2.0 * x[1] * x[1] - x[2] * x[2] - 2.0 * x[3] * x[3] + x[0] + x[3],
        5.0 - 2.0 * x[0] * x[0] - x[1] * x[1] - x[2] * x[2] - 2.0 * x[0] + x[1] + x[3],
    ];
    lo = [-INF; 4];
    hi = [INF; 4];
}

hs_problem! {
    Hs046, 5,
    f = |x| (x[0] - x[1]).powi(2) + (x[2] - 1.0).powi(2) + (x[3] - 1.0).powi(4) + (x[4] - 1.0).powi(6);
    eq = [
        x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 1.0,
        x[1] + x[2].powi(4) * x[3] * x[3] - 2.0,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs047, 5,
    f = |x| (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(2) + (x[2] - x[3]).powi(4) + (x[3] - x[4]).powi(4);
    eq = [
        x[0] + x[1] * x[1] + x[2].powi(3) - 3.0,
        x[1] - x[2] * x[2] + x[3] - 1.0,
        x[0] * x[4] - 1.0,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs048, 5,
    f = |x| (x[0] - 1.0).powi(2) + (x[1] - x[2]).powi(2) + (x[3] - x[4]).powi(2);
    eq = [
        x[0] + x[1] + x[2] + x[3] + x[4] - 5.0,
        x[2] - 2.0 * (x[3] + x[4]) + 3.0,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs049, 5,
    f = |x| (x[0] - x[1]).powi(2) + (x[2] - 1.0).powi(2) + (x[3] - 1.0).powi(4) + (x[4] - 1.0).powi(6);
    eq = [
        x[0] + x[1] + x[2] + 4.0 * x[3] - 7.0,
        x[2] + 5.0 * x[4] - 6.0,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs050, 5,
    f = |x| (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(2) + (x[2] - x[3]).powi(4) + (x[3] - x[4]).powi(2);
    eq = [
        x[0] + 2.0 * x[1] + 3.0 * x[2] - 6.0,
        x[1] + 2.0 * x[2] + 3.0 * x[3] - 6.0,
        x[2] + 2.0 * x[3] + 3.0 * x[4] - 6.0,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs051, 5,
    f = |x| (x[0] - x[1]).powi(2) + (x[1] + x[2] - 2.0).powi(2) + (x[3] - 1.0).powi(2) + (x[4] - 1.0).powi(2);
    eq = [
        x[0] + 3.0 * x[1] - 4.0,
        x[2] + x[3] - 2.0 * x[4],
        x[1] - x[4],
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs052, 5,
    f = |x| (4.0 * x[0] - x[1]).powi(2) + (x[1] + x[2] - 2.0).powi(2) + (x[3] - 1.0).powi(2) + (x[4] - 1.0).powi(2);
    eq = [
        x[0] + 3.0 * x[1],
        x[2] + x[3] - 2.0 * x[4],
        x[1] - x[4],
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs053, 5,
    f = |x| (x[0] - x[1]).powi(2) + (x[1] + x[2] - 2.0).powi(2) + (x[3] - 1.0).powi(2) + (x[4] - 1.0).powi(2);
    eq = [
        x[0] + 3.0 * x[1],
        x[2] + x[3] - 2.0 * x[4],
        x[1] - x[4],
    ];
    ineq = [];
    lo = [-10.0; 5];
    hi = [10.0; 5];
}

// ---------------------------------------------------------------------------
// HS065–HS108
// ---------------------------------------------------------------------------

hs_problem! {
    Hs065, 3,
    f = |x| (x[0] - x[1]).powi(2) + (x[0] + x[1] - 10.0).powi(2) / 9.0 + (x[2] - 5.0).powi(2);
    eq = [];
    ineq = [48.0 - x[0] * x[0] - x[1] * x[1] - x[2] * x[2]];
    lo = [-4.5, -4.5, -5.0];
    hi = [4.5, 4.5, 5.0];
}

hs_problem! {
    Hs071, 4,
    f = |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    eq = [x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] - 40.0];
    ineq = [x[0] * x[1] * x[2] * x[3] - 25.0];
    lo = [1.0; 4];
    hi = [5.0; 4];
}

hs_problem! {
    Hs076, 4,
    f = |x| x[0] * x[0] + 0.5 * x[1] * x[1] + x[2] * x[2] + 0.5 * x[3] * x[3]
        - x[0] * x[2] + x[2] * x[3] - x[0] - 3.0 * x[1] + x[2] - x[3];
    eq = [];
    ineq = [
        5.0 - x[0] - 2.0 * x[1] - x[2] - x[3],
        4.0 - 3.0 * x[0] - x[1] - 2.0 * x[2] + x[3],
        x[1] + 4.0 * x[2] - 1.5,
    ];
    lo = [0.0; 4];
    hi = [INF; 4];
}

hs_problem! {
    Hs077, 5,
    f = |x| (x[0] - 1.0).powi(2) + (x[0] - x[1]).powi(2) + (x[2] - 1.0).powi(2)
        + (x[3] - 1.0).powi(4) + (x[4] - 1.0).powi(6);
    eq = [
        x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 2.0 * std::f64::consts::SQRT_2,
        x[1] + x[2].powi(4) * x[3] * x[3] - 8.0 - std::f64::consts::SQRT_2,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs078, 5,
    f = |x| x[0] * x[1] * x[2] * x[3] * x[4];
    eq = [
        x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4] - 10.0,
        x[1] * x[2] - 5.0 * x[3] * x[4],
        x[0].powi(3) + x[1].powi(3) + 1.0,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs079, 5,
    f = |x| (x[0] - 1.0).powi(2) + (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(2)
        + (x[2] - x[3]).powi(4) + (x[3] - x[4]).powi(4);
    eq = [
        x[0] + x[1] * x[1] + x[2].powi(3) - 2.0 - 3.0 * std::f64::consts::SQRT_2,
        x[1] - x[2] * x[2] + x[3] + 2.0 - 2.0 * std::f64::consts::SQRT_2,
        x[0] * x[4] - 2.0,
    ];
    ineq = [];
    lo = [-INF; 5];
    hi = [INF; 5];
}

hs_problem! {
    Hs080, 5,
    f = |x| (x[0] * x[1] * x[2] * x[3] * x[4]).exp();
    eq = [
        x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4] - 10.0,
        x[1] * x[2] - 5.0 * x[3] * x[4],
        x[0].powi(3) + x[1].powi(3) + 1.0,
    ];
    ineq = [];
    lo = [-2.3, -2.3, -3.2, -3.2, -3.2];
    hi = [2.3, 2.3, 3.2, 3.2, 3.2];
}

hs_problem! {
    Hs081, 5,
    f = |x| (x[0] * x[1] * x[2] * x[3] * x[4]).exp() - 0.5 * (x[0].powi(3) + x[1].powi(3) + 1.0).powi(2);
    eq = [
        x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4] - 10.0,
        x[1] * x[2] - 5.0 * x[3] * x[4],
        x[0].powi(3) + x[1].powi(3) + 1.0,
    ];
    ineq = [];
    lo = [-2.3, -2.3, -3.2, -3.2, -3.2];
    hi = [2.3, 2.3, 3.2, 3.2, 3.2];
}

hs_problem! {
    Hs100, 7,
    f = |x| (x[0] - 10.0).powi(2) + 5.0 * (x[1] - 12.0).powi(2) + x[2].powi(4) + 3.0 * (x[3] - 11.0).powi(2)
        + 10.0 * x[4].powi(6) + 7.0 * x[5] * x[5] + x[6].powi(4) - 4.0 * x[5] * x[6] - 10.0 * x[5] - 8.0 * x[6];
    eq = [];
    ineq = [
        127.0 - 2.0 * x[0] * x[0] - 3.0 * x[1].powi(4) - x[2] - 4.0 * x[3] * x[3] - 5.0 * x[4],
        282.0 - 7.0 * x[0] - 3.0 * x[1] - 10.0 * x[2] * x[2] - x[3] + x[4],
        196.0 - 23.0 * x[0] - x[1] * x[1] - 6.0 * x[5] * x[5] + 8.0 * x[6],
        -4.0 * x[0] * x[0] - x[1] * x[1] + 3.0 * x[0] * x[1] - 2.0 * x[2] * x[2] - 5.0 * x[5] + 11.0 * x[6],
    ];
    lo = [-INF; 7];
    hi = [INF; 7];
}

hs_problem! {
    Hs106, 8,
    f = |x| x[0] + x[1] + x[2];
    eq = [];
    ineq = [
        1.0 - 0.0025 * (x[3] + x[5]),
        1.0 - 0.0025 * (x[4] + x[6] - x[3]),
        1.0 - 0.01 * (x[7] - x[4]),
        x[0] * x[5] - 833.33252 * x[3] - 100.0 * x[0] + 83333.333,
        x[1] * x[6] - 1250.0 * x[4] - x[1] * x[3] + 1250.0 * x[3],
        x[2] * x[7] - 1_250_000.0 - x[2] * x[4] + 2500.0 * x[4],
    ];
    lo = [100.0, 1000.0, 1000.0, 10.0, 10.0, 10.0, 10.0, 10.0];
    hi = [10000.0, 10000.0, 10000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0];
}

hs_problem! {
    Hs108, 9,
    f = |x| -0.5 * (x[0] * x[3] - x[1] * x[2] + x[2] * x[8] - x[4] * x[8] + x[4] * x[7] - x[5] * x[6]);
    eq = [];
    ineq = [
        1.0 - x[2] * x[2] - x[3] * x[3],
        1.0 - x[8] * x[8],
        1.0 - x[4] * x[4] - x[5] * x[5],
        1.0 - x[0] * x[0] - (x[1] - x[8]).powi(2),
        1.0 - (x[0] - x[4]).powi(2) - (x[1] - x[5]).powi(2),
        1.0 - (x[0] - x[6]).powi(2) - (x[1] - x[7]).powi(2),
        1.0 - (x[2] - x[4]).powi(2) - (x[3] - x[5]).powi(2),
        1.0 - (x[2] - x[6]).powi(2) - (x[3] - x[7]).powi(2),
        1.0 - x[6] * x[6] - (x[7] - x[8]).powi(2),
        x[0] * x[3] - x[1] * x[2],
        x[2] * x[8],
        -x[4] * x[8],
        x[4] * x[7] - x[5] * x[6],
    ];
    lo = [-INF, -INF, -INF, -INF, -INF, -INF, -INF, -INF, 0.0];
    hi = [INF; 9];
}

/// The Hock–Schittkowski problems, each with its standard start and published solution.
pub fn hock_schittkowski() -> Vec<Case> {
    let s2 = std::f64::consts::SQRT_2;
    let s3 = 3.0f64.sqrt();
    let s7 = 7.0f64.sqrt();
    let pi = std::f64::consts::PI;
    // HS002: x₁* = 2 w cos(arccos(0.0025 / w³) / 3), w = √(598/1200) (Fortran TP2).
    let w = (598.0f64 / 1200.0).sqrt();
    let hs2_x1 = 2.0 * w * ((2.5e-3 / w.powi(3)).acos() / 3.0).cos();
    // HS008: four symmetric solutions; this one is (a, 9/a).
    let hs8_a = ((25.0 + 301.0f64.sqrt()) / 2.0).sqrt();
    // HS011: closed form of the Fortran TP11.
    let aex = 7.5 * 6.0f64.sqrt();
    let aw = ((aex * aex + 1.0).sqrt() + aex).cbrt();
    let hs11 = [
        (aw - 1.0 / aw) / 6.0f64.sqrt(),
        (aw * aw - 2.0 + 1.0 / (aw * aw)) / 6.0,
    ];
    let case = |name, n, x0: &[f64], f_star, x_star: Option<&[f64]>, note, nlp| Case {
        name,
        n,
        x0: x0.to_vec(),
        f_star,
        x_star: x_star.map(<[f64]>::to_vec),
        x_star_tol: 1e-8,
        note,
        local_optima: &[],
        nlp,
    };
    let mut cases = vec![
        case(
            "HS001",
            2,
            &[-2.0, 1.0],
            0.0,
            Some(&[1.0, 1.0]),
            "Rosenbrock, inactive bound",
            || boxed(Hs001),
        ),
        case(
            "HS002",
            2,
            &[-2.0, 1.0],
            0.0504261879,
            Some(&[hs2_x1, 1.5]),
            "Rosenbrock, active bound",
            || boxed(Hs002),
        )
        .with_local_optima(&[4.941229318]),
        case(
            "HS003",
            2,
            &[10.0, 1.0],
            0.0,
            Some(&[0.0, 0.0]),
            "active bound, tiny curvature",
            || boxed(Hs003),
        ),
        case(
            "HS004",
            2,
            &[1.125, 0.125],
            8.0 / 3.0,
            Some(&[1.0, 0.0]),
            "two active bounds",
            || boxed(Hs004),
        ),
        case(
            "HS005",
            2,
            &[0.0, 0.0],
            -s3 / 2.0 - pi / 3.0,
            Some(&[0.5 - pi / 3.0, -0.5 - pi / 3.0]),
            "box, interior minimum",
            || boxed(Hs005),
        ),
        case(
            "HS006",
            2,
            &[-1.2, 1.0],
            0.0,
            Some(&[1.0, 1.0]),
            "one nonlinear equality",
            || boxed(Hs006),
        ),
        case(
            "HS007",
            2,
            &[2.0, 2.0],
            -s3,
            Some(&[0.0, s3]),
            "one nonlinear equality",
            || boxed(Hs007),
        ),
        case(
            "HS008",
            2,
            &[2.0, 1.0],
            -1.0,
            Some(&[hs8_a, 9.0 / hs8_a]),
            "constant objective: a feasibility problem (4 solutions)",
            || boxed(Hs008),
        ),
        case(
            "HS009",
            2,
            &[0.0, 0.0],
            -0.5,
            Some(&[-3.0, -4.0]),
            "periodic: minima (12k-3, 16k-4), all f* = -0.5",
            || boxed(Hs009),
        ),
        case(
            "HS010",
            2,
            &[-10.0, 10.0],
            -1.0,
            Some(&[0.0, 1.0]),
            "linear objective, active inequality",
            || boxed(Hs010),
        ),
        case(
            "HS011",
            2,
            &[4.9, 0.1],
            -8.498464223,
            Some(&hs11),
            "active inequality",
            || boxed(Hs011),
        ),
        case(
            "HS012",
            2,
            &[0.0, 0.0],
            -30.0,
            Some(&[2.0, 3.0]),
            "active inequality",
            || boxed(Hs012),
        ),
        case(
            "HS014",
            2,
            &[2.0, 2.0],
            9.0 - 23.0 * s7 / 8.0,
            Some(&[(s7 - 1.0) / 2.0, (s7 + 1.0) / 4.0]),
            "equality and active inequality",
            || boxed(Hs014),
        ),
        case(
            "HS015",
            2,
            &[-2.0, 1.0],
            306.5,
            Some(&[0.5, 2.0]),
            "active bound and inequality; other local minima exist",
            || boxed(Hs015),
        ),
        case(
            "HS021",
            2,
            &[-1.0, -1.0],
            -99.96,
            Some(&[2.0, 0.0]),
            "start outside the bounds",
            || boxed(Hs021),
        ),
        case(
            "HS035",
            3,
            &[0.5, 0.5, 0.5],
            1.0 / 9.0,
            Some(&[4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0]),
            "convex QP, active inequality",
            || boxed(Hs035),
        ),
        case(
            "HS039",
            4,
            &[2.0; 4],
            -1.0,
            Some(&[1.0, 1.0, 0.0, 0.0]),
            "two nonlinear equalities",
            || boxed(Hs039),
        ),
        case(
            "HS040",
            4,
            &[0.8; 4],
            -0.25,
            Some(&[
                2f64.powf(-1.0 / 3.0),
                2f64.powf(-0.5),
                2f64.powf(-11.0 / 12.0),
                2f64.powf(-0.25),
            ]),
            "three nonlinear equalities",
            || boxed(Hs040),
        ),
        case(
            "HS042",
            4,
            &[1.0; 4],
            28.0 - 10.0 * s2,
            Some(&[2.0, 2.0, 0.72f64.sqrt(), 1.28f64.sqrt()]),
            "linear and nonlinear equality",
            || boxed(Hs042),
        ),
        case(
            "HS043",
            4,
            &[0.0; 4],
            -44.0,
            Some(&[0.0, 1.0, 2.0, -1.0]),
            "Rosen-Suzuki, two active",
            || boxed(Hs043),
        ),
        case(
            "HS046",
            5,
            &[0.5 * s2, 1.75, 0.5, 2.0, 2.0],
            0.0,
            Some(&[1.0; 5]),
            "degenerate minimum (quartic, sixth power)",
            || boxed(Hs046),
        ),
        case(
            "HS047",
            5,
            &[2.0, s2, -1.0, 2.0 - s2, 0.5],
            0.0,
            Some(&[1.0; 5]),
            "three nonlinear equalities",
            || boxed(Hs047),
        ),
        case(
            "HS048",
            5,
            &[3.0, 5.0, -3.0, 2.0, -2.0],
            0.0,
            Some(&[1.0; 5]),
            "linear equalities",
            || boxed(Hs048),
        ),
        case(
            "HS049",
            5,
            &[10.0, 7.0, 2.0, -3.0, 0.8],
            0.0,
            Some(&[1.0; 5]),
            "linear equalities, degenerate",
            || boxed(Hs049),
        ),
        case(
            "HS050",
            5,
            &[35.0, -31.0, 11.0, 5.0, -5.0],
            0.0,
            Some(&[1.0; 5]),
            "linear equalities",
            || boxed(Hs050),
        ),
        case(
            "HS051",
            5,
            &[2.5, 0.5, 2.0, -1.0, 0.5],
            0.0,
            Some(&[1.0; 5]),
            "linear equalities",
            || boxed(Hs051),
        ),
        case(
            "HS052",
            5,
            &[2.0; 5],
            1859.0 / 349.0,
            Some(&[
                -33.0 / 349.0,
                11.0 / 349.0,
                180.0 / 349.0,
                -158.0 / 349.0,
                11.0 / 349.0,
            ]),
            "linear equalities",
            || boxed(Hs052),
        ),
        case(
            "HS053",
            5,
            &[2.0; 5],
            176.0 / 43.0,
            Some(&[
                -33.0 / 43.0,
                11.0 / 43.0,
                27.0 / 43.0,
                -5.0 / 43.0,
                11.0 / 43.0,
            ]),
            "linear equalities, inactive box",
            || boxed(Hs053),
        ),
        case(
            "HS065",
            3,
            &[-5.0, 5.0, 0.0],
            0.953528856757,
            Some(&[3.65046182158, 3.65046168940, 4.62041750754]),
            "start outside the box, active inequality",
            || boxed(Hs065),
        ),
        case(
            "HS071",
            4,
            &[1.0, 5.0, 5.0, 1.0],
            17.0140172895,
            Some(&[1.0, 4.74299937545, 3.82115032617, 1.37940824585]),
            "equality, active inequality and bound",
            || boxed(Hs071),
        ),
        case(
            "HS076",
            4,
            &[0.5; 4],
            -103.0 / 22.0,
            Some(&[3.0 / 11.0, 23.0 / 11.0, 0.0, 6.0 / 11.0]),
            "convex QP, active inequalities and bound",
            || boxed(Hs076),
        ),
        case(
            "HS077",
            5,
            &[2.0; 5],
            0.241505128786,
            Some(&[
                1.16617219726,
                1.18211138813,
                1.38025704044,
                1.50603627961,
                0.610920257517,
            ]),
            "two nonlinear equalities",
            || boxed(Hs077),
        ),
        case(
            "HS078",
            5,
            &[-2.0, 1.5, 2.0, -1.0, -1.0],
            -2.91970040911,
            Some(&[
                -1.71714234230,
                1.59570826805,
                1.82724803488,
                -0.763642946600,
                -0.763643482853,
            ]),
            "three nonlinear equalities",
            || boxed(Hs078),
        ),
        case(
            "HS079",
            5,
            &[2.0; 5],
            0.0787768208538,
            Some(&[
                1.19112745626,
                1.36260316492,
                1.47281793150,
                1.63501661894,
                1.67908143619,
            ]),
            "three nonlinear equalities",
            || boxed(Hs079),
        ),
        case(
            "HS080",
            5,
            &[-2.0, 2.0, 2.0, -1.0, -1.0],
            0.0539498477624,
            Some(&[
                -1.71714294417,
                1.59570896503,
                1.82724691654,
                -0.763641279311,
                -0.763645016315,
            ]),
            "three nonlinear equalities, box",
            || boxed(Hs080),
        ),
        case(
            "HS081",
            5,
            &[-2.0, 2.0, 2.0, -1.0, -1.0],
            0.0539498477749,
            Some(&[
                -1.71714240091,
                1.59570833592,
                1.82724792592,
                -0.763647440817,
                -0.763638975604,
            ]),
            "three nonlinear equalities, box",
            || boxed(Hs081),
        ),
        case(
            "HS100",
            7,
            &[1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0],
            680.630057275,
            Some(&[
                2.33049937431,
                1.95137237315,
                -0.477541392625,
                4.36572623462,
                -0.624486970475,
                1.03813101881,
                1.59422671137,
            ]),
            "two active nonlinear inequalities",
            || boxed(Hs100),
        ),
        case(
            "HS106",
            8,
            &[5000.0, 5000.0, 5000.0, 200.0, 350.0, 150.0, 225.0, 425.0],
            7049.24802052867,
            Some(&[
                579.306685017980,
                1359.97067807936,
                5109.97065743133,
                182.017699630615,
                295.601173702747,
                217.982300369385,
                286.416525927869,
                395.601173702747,
            ]),
            "heat exchanger: badly scaled, all six inequalities active",
            || boxed(Hs106),
        ),
        case(
            "HS108",
            9,
            &[1.0; 9],
            -0.866025403841,
            Some(&[
                0.884129216724,
                0.467242472598,
                0.0374207573677,
                0.999299598210,
                0.884129216724,
                0.467242472594,
                0.0374207573618,
                0.999299598210,
                0.0,
            ]),
            "largest hexagon of unit diameter; symmetric minima, all f* = -sqrt(3)/2",
            || boxed(Hs108),
        ),
    ];
    // HS106: the published x* has 15 digits on terms of size 1e6. HS100: the
    // published x* (12 digits) violates the first constraint by 7e-8, the
    // accuracy it was computed to (its f matches f* to 2e-11).
    for c in cases.iter_mut() {
        match c.name {
            "HS106" => c.x_star_tol = 1e-6,
            "HS100" => c.x_star_tol = 1e-7,
            _ => {}
        }
    }
    cases
}

/// HS013: the minimizer `(1, 0)` is a cusp where no constraint qualification
/// holds and no KKT multipliers exist, so no KKT-based solver can certify it.
pub fn hs013() -> Case {
    Case {
        name: "HS013",
        n: 2,
        x0: vec![-2.0, -2.0],
        f_star: 1.0,
        x_star: Some(vec![1.0, 0.0]),
        x_star_tol: 1e-12,
        note: "degenerate: no KKT point at the minimizer (1, 0)",
        local_optima: &[],
        nlp: || boxed(Hs013),
    }
}

// ---------------------------------------------------------------------------
// Infeasible problems
// ---------------------------------------------------------------------------

hs_problem! {
    InfeasibleDiskHalfplane, 2,
    f = |x| (x[0] - 1.0).powi(2) + (x[1] - 1.0).powi(2);
    eq = [];
    ineq = [1.0 - x[0] * x[0] - x[1] * x[1], x[0] + x[1] - 3.0];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    InfeasibleSumOfSquares, 2,
    f = |x| x[0] + x[1];
    eq = [x[0] * x[0] + x[1] * x[1] + 1.0];
    ineq = [];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    InfeasibleLinearEqualities, 2,
    f = |x| x[0] * x[0] + x[1] * x[1];
    eq = [x[0] - 1.0, x[0] - 2.0];
    ineq = [];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    InfeasibleDisjointDisks, 2,
    f = |x| x[1];
    eq = [];
    ineq = [1.0 - x[0] * x[0] - x[1] * x[1], 1.0 - (x[0] - 3.0).powi(2) - x[1] * x[1]];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    InfeasibleBoundVersusConstraint, 2,
    f = |x| x[0] * x[0] + x[1] * x[1];
    eq = [];
    ineq = [1.0 - x[0] - x[1]];
    lo = [1.0, 1.0];
    hi = [INF; 2];
}

/// A problem that has no feasible point.
pub struct InfeasibleCase {
    /// Short name.
    pub name: &'static str,
    /// Its formulation, for the report.
    pub formulation: &'static str,
    /// The starting point.
    pub x0: Vec<f64>,
    /// Builds the NLP.
    pub nlp: fn() -> Box<dyn Nlp>,
}

/// Infeasible problems; each has a stationary point of the ℓ1 violation.
pub fn infeasible() -> Vec<InfeasibleCase> {
    vec![
        InfeasibleCase {
            name: "disk+halfplane",
            formulation: "min (x1-1)^2+(x2-1)^2 s.t. x1^2+x2^2 <= 1, x1+x2 >= 3",
            x0: vec![0.5, 0.5],
            nlp: || boxed(InfeasibleDiskHalfplane),
        },
        InfeasibleCase {
            name: "disk+halfplane(3,3)",
            formulation: "the same from (3, 3)",
            x0: vec![3.0, 3.0],
            nlp: || boxed(InfeasibleDiskHalfplane),
        },
        InfeasibleCase {
            name: "x1^2+x2^2=-1",
            formulation: "min x1+x2 s.t. x1^2+x2^2+1 = 0",
            x0: vec![1.0, 2.0],
            nlp: || boxed(InfeasibleSumOfSquares),
        },
        InfeasibleCase {
            name: "x1=1,x1=2",
            formulation: "min x1^2+x2^2 s.t. x1 = 1, x1 = 2",
            x0: vec![0.0, 0.0],
            nlp: || boxed(InfeasibleLinearEqualities),
        },
        InfeasibleCase {
            name: "disjoint disks",
            formulation: "min x2 s.t. x1^2+x2^2 <= 1, (x1-3)^2+x2^2 <= 1",
            x0: vec![1.0, 1.0],
            nlp: || boxed(InfeasibleDisjointDisks),
        },
        InfeasibleCase {
            name: "bounds vs x1+x2<=1",
            formulation: "min x1^2+x2^2 s.t. x1+x2 <= 1, x >= 1",
            x0: vec![2.0, 2.0],
            nlp: || boxed(InfeasibleBoundVersusConstraint),
        },
    ]
}

// ---------------------------------------------------------------------------
// Extra feasible problems (not from the collection): globalization and
// degenerate linear algebra, each with an obvious solution.
// ---------------------------------------------------------------------------

hs_problem! {
    LinearOverDisk, 2,
    f = |x| x[1];
    eq = [];
    ineq = [1.0 - x[0] * x[0] - x[1] * x[1]];
    lo = [-INF; 2];
    hi = [INF; 2];
}

hs_problem! {
    RedundantEqualities, 2,
    f = |x| x[0] * x[0] + x[1] * x[1];
    eq = [x[0] + x[1] - 2.0, 2.0 * x[0] + 2.0 * x[1] - 4.0];
    ineq = [];
    lo = [-INF; 2];
    hi = [INF; 2];
}

/// Small feasible problems outside the collection, with their solutions.
pub fn extra() -> Vec<Case> {
    let case = |name, x0: &[f64], f_star, x_star: &[f64], note, nlp| Case {
        name,
        n: 2,
        x0: x0.to_vec(),
        f_star,
        x_star: Some(x_star.to_vec()),
        x_star_tol: 1e-12,
        note,
        local_optima: &[],
        nlp,
    };
    vec![
        case(
            "DISK-A",
            &[0.1, 0.1],
            -1.0,
            &[0.0, -1.0],
            "min x2 s.t. x1^2+x2^2 <= 1 from inside (zero Hessian, no active set)",
            || boxed(LinearOverDisk),
        ),
        case(
            "DISK-B",
            &[2.0, 2.0],
            -1.0,
            &[0.0, -1.0],
            "min x2 s.t. x1^2+x2^2 <= 1 from outside",
            || boxed(LinearOverDisk),
        ),
        case(
            "DISK-C",
            &[1.0, 1.0],
            -1.0,
            &[0.0, -1.0],
            "min x2 s.t. x1^2+x2^2 <= 1 from (1, 1)",
            || boxed(LinearOverDisk),
        ),
        case(
            "REDUND",
            &[3.0, -1.0],
            2.0,
            &[1.0, 1.0],
            "min |x|^2 s.t. x1+x2 = 2 stated twice (rank-deficient, consistent)",
            || boxed(RedundantEqualities),
        ),
    ]
}

//! The seam between a problem file and the engine: the [`System`] trait.
//!
//! The `problem!` macro implements [`System`] (and [`Problem`]) for the type a
//! problem file declares. The trait speaks only `f64` slices and dense jets
//! over *local* variable vectors, so it is object safe: the transcription, the
//! integrator and the command line hold a `&dyn System`. The local vectors are:
//!
//! | function            | local vector    |
//! |---------------------|-----------------|
//! | Lagrangian          | `y = (q, q̇)`    |
//! | forces `Q`          | `(q, u)`        |
//! | node cost, node constraints | `(q, u)` |
//! | midpoint cost, midpoint constraints | `(q̄, q̇̄)` |
//! | outputs             | `q`             |
//!
//! What does not live here: the discretization (see
//! [`crate::discrete_lagrangian`]) and the boundary data of an instance (see
//! [`crate::instance`]).

use crate::jet::{Order, ScalarJet, VectorJet};

/// Which terminal configuration a problem file prescribes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TerminalConfiguration {
    /// The instance decides (any coordinates, outputs, or nothing).
    Any,
    /// All coordinates are prescribed: `q_{N−1} = q_F`.
    Coordinates,
    /// Nothing is prescribed at the end.
    Free,
    /// The named output is prescribed; coordinates are free.
    Output(&'static str),
}

/// Whether a problem file prescribes the final velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TerminalVelocity {
    /// The instance decides.
    Any,
    /// The final velocity is free (the end equation defines it).
    Free,
    /// The final velocity is prescribed via (A15).
    Fixed,
}

/// Whether the horizon is fixed or an unknown of the problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeMode {
    /// The instance decides (`[time] free = true` or not).
    Any,
    /// The duration is fixed by the instance.
    Fixed,
    /// The step `h` is an unknown; the objective gains `w_T (N−1) h`.
    Free,
}

/// A named output function of the configuration, e.g. a nose position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputInfo {
    /// Its name in the problem file.
    pub name: &'static str,
    /// Its dimension.
    pub dim: usize,
}

/// What a problem file declares, fixed at compile time.
#[derive(Clone, Copy, Debug)]
pub struct SystemInfo {
    /// The type name, e.g. `Pendulum`.
    pub name: &'static str,
    /// The doc comment of the problem file.
    pub doc: &'static str,
    /// Generalized coordinates, in order.
    pub coords: &'static [&'static str],
    /// Controls, in order.
    pub controls: &'static [&'static str],
    /// Parameters a user may set, in order.
    pub params: &'static [&'static str],
    /// Parameters derived from them, in order.
    pub derived: &'static [&'static str],
    /// The source text of each node constraint (general, not simple bounds).
    pub node_constraints: &'static [&'static str],
    /// The source text of each midpoint constraint.
    pub midpoint_constraints: &'static [&'static str],
    /// Output functions of the configuration.
    pub outputs: &'static [OutputInfo],
    /// Whether a node cost `K(q, u)` is declared.
    pub has_node_cost: bool,
    /// Whether a midpoint cost `K(q̄, q̇̄)` is declared.
    pub has_midpoint_cost: bool,
    /// Whether the Lagrangian is given as `½ q̇ᵀM(q)q̇ − V(q)` (structured derivatives).
    pub mass_matrix_form: bool,
    /// Whether the forces are given as `Q = B(q) u` (structured derivatives).
    pub input_matrix_form: bool,
    /// The terminal configuration the file prescribes.
    pub terminal: TerminalConfiguration,
    /// The terminal velocity the file prescribes.
    pub terminal_velocity: TerminalVelocity,
    /// Fixed or free horizon.
    pub time: TimeMode,
}

impl SystemInfo {
    /// Number of coordinates `n`.
    pub fn nq(&self) -> usize {
        self.coords.len()
    }
    /// Number of controls `m`.
    pub fn nu(&self) -> usize {
        self.controls.len()
    }
    /// Index of the named output.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o.name == name)
    }
}

/// Lower and upper bounds, `±∞` where absent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Interval {
    /// No bound at all.
    pub const FREE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    /// Whether `x` lies in the interval (with a tolerance).
    pub fn contains(&self, x: f64, tol: f64) -> bool {
        x >= self.lo - tol && x <= self.hi + tol
    }
    /// Intersection of two intervals.
    pub fn intersect(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.max(other.lo),
            hi: self.hi.min(other.hi),
        }
    }
}

/// A mechanical system with controls, costs and constraints, as a problem file declares it.
///
/// All jets are dense over the local vector of the function (see the module
/// header); `w` is the direction of the contracted third derivative `D³L[w]`.
pub trait System: Send + Sync {
    /// What the problem file declares.
    fn info(&self) -> &'static SystemInfo;
    /// Values of all parameters and derived parameters, in declaration order.
    fn parameters(&self) -> Vec<(&'static str, f64)>;
    /// Simple bounds on each coordinate at every node.
    fn coord_bounds(&self) -> Vec<Interval>;
    /// Simple bounds on each control at every node.
    fn control_bounds(&self) -> Vec<Interval>;
    /// Bounds of the general node constraints.
    fn node_constraint_bounds(&self) -> Vec<Interval>;
    /// Bounds of the general midpoint constraints.
    fn midpoint_constraint_bounds(&self) -> Vec<Interval>;

    /// Jet of the Lagrangian over `y = (q, q̇)`, by the fastest path the file allows.
    fn lagrangian_jet(&self, y: &[f64], order: Order, w: Option<&[f64]>, out: &mut ScalarJet);
    /// Jet of the Lagrangian by the fully generic path (all of `y` seeded); for tests.
    fn lagrangian_jet_reference(
        &self,
        y: &[f64],
        order: Order,
        w: Option<&[f64]>,
        out: &mut ScalarJet,
    ) {
        self.lagrangian_jet(y, order, w, out)
    }
    /// Jet of the generalized forces `Q(q, u)` (n outputs) over `(q, u)`.
    fn forces_jet(&self, x: &[f64], order: Order, out: &mut VectorJet);
    /// Jet of the forces by the fully generic path (all of `(q, u)` seeded); for tests.
    fn forces_jet_reference(&self, x: &[f64], order: Order, out: &mut VectorJet) {
        self.forces_jet(x, order, out)
    }
    /// `Q` and `∂Q` at `x = (q, u)` into `out` (at least [`Order::Gradient`]),
    /// and `Σ_i μ_i ∇²Q_i` added to `hess` ((n + m) × (n + m), row-major):
    /// the forces' share of the NLP Hessian. By default from the `n`
    /// Hessians of [`System::forces_jet`]; an input matrix contracts without
    /// them ([`crate::forces::input_matrix_jet_contracted`]), bit for bit the same.
    fn forces_jet_contracted(&self, x: &[f64], mu: &[f64], out: &mut VectorJet, hess: &mut [f64]) {
        self.forces_jet(x, Order::Hessian, out);
        let d = x.len();
        for (i, &mu_i) in mu.iter().enumerate() {
            if mu_i == 0.0 {
                continue;
            }
            for (h, &q) in hess.iter_mut().zip(out.hess_block(i)) {
                *h += mu_i * q;
            }
        }
        debug_assert_eq!(hess.len(), d * d);
    }
    /// Jet of the node cost `K(q, u)` over `(q, u)` (zero if none is declared).
    fn node_cost_jet(&self, x: &[f64], order: Order, out: &mut ScalarJet);
    /// Jet of the midpoint cost over `(q̄, q̇̄)` (zero if none is declared).
    fn midpoint_cost_jet(&self, y: &[f64], order: Order, out: &mut ScalarJet);
    /// Jet of the general node constraints over `(q, u)`.
    fn node_constraints_jet(&self, x: &[f64], order: Order, out: &mut VectorJet);
    /// Jet of the general midpoint constraints over `(q̄, q̇̄)`.
    fn midpoint_constraints_jet(&self, y: &[f64], order: Order, out: &mut VectorJet);
    /// Jet of output `index` over `q`.
    fn output_jet(&self, index: usize, q: &[f64], order: Order, out: &mut VectorJet);
}

/// A parameter value given at run time, e.g. `--param l=0.5`.
pub type ParamOverride = (String, f64);

/// Errors in building a system from parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    /// A parameter name the file does not declare.
    #[error("unknown parameter `{name}` for {problem}; its parameters are: {known}")]
    UnknownParameter {
        /// The problem type.
        problem: &'static str,
        /// The name given.
        name: String,
        /// The declared names, comma-separated.
        known: String,
    },
    /// A parameter that is not a finite number.
    #[error("parameter `{name}` of {problem} must be a finite number, got {value}")]
    NotFinite {
        /// The problem type.
        problem: &'static str,
        /// The parameter.
        name: String,
        /// The value given.
        value: f64,
    },
    /// The `derived` block of the file rejected the parameters.
    #[error("{problem}: {message}")]
    Derived {
        /// The problem type.
        problem: &'static str,
        /// The reason the file gave.
        message: String,
    },
}

/// A problem file's type: a [`System`] that can be built from parameters.
pub trait Problem: System + Sized + 'static {
    /// Builds the system from its defaults with the given parameters overridden.
    fn with_params(overrides: &[ParamOverride]) -> Result<Self, ProblemError>;
}

/// Checks run-time overrides against the declared parameter names (used by generated code).
pub fn check_overrides(
    problem: &'static str,
    names: &[&'static str],
    overrides: &[ParamOverride],
) -> Result<(), ProblemError> {
    for (name, value) in overrides {
        if !names.contains(&name.as_str()) {
            return Err(ProblemError::UnknownParameter {
                problem,
                name: name.clone(),
                known: names.join(", "),
            });
        }
        if !value.is_finite() {
            return Err(ProblemError::NotFinite {
                problem,
                name: name.clone(),
                value: *value,
            });
        }
    }
    Ok(())
}

/// Checks that every parameter and derived value is finite (used by generated code).
pub fn check_finite(problem: &'static str, values: &[(&str, f64)]) -> Result<(), ProblemError> {
    for (name, value) in values {
        if !value.is_finite() {
            return Err(ProblemError::NotFinite {
                problem,
                name: name.to_string(),
                value: *value,
            });
        }
    }
    Ok(())
}

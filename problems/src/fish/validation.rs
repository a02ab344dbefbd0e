//! The discretization checks of spec §6 (paper §2.2.2) for a fish-strike trajectory.
//!
//! An optimal trajectory `q_n, u_n` (`n = 0 … N−1`, `t_n = n h`) solves the
//! discrete Lagrange–d'Alembert equations (A13)–(A16), not the Kirchhoff
//! equations (2.1)–(2.4) themselves. Two independent comparisons measure the
//! gap:
//!
//! - [`forward_discrepancy`], check (i): integrate (2.1)–(2.4) from
//!   `(q_I, q̇_I)` with the optimal controls linearly interpolated in time,
//!   by adaptive Dormand–Prince RK(4,5) at tight tolerance, and compare with
//!   the optimal `q_n` at every node;
//! - [`inverse_discrepancy`], check (ii): recompute the controls from the
//!   optimal `q_n` by a second, independent discretization of (2.1)–(2.2)
//!   (finite differences of `q`, then the kinematics exactly), and compare
//!   with the optimal `u_n`, separately at interior and end nodes.
//!
//! [`fitted_order`] turns a convergence study (errors at several `h`) into an
//! observed order over all grids, [`finest_order`] over the two finest, and
//! [`three_grid_order`] for a quantity without an exact value (the cost);
//! [`attitude_angle`] measures the rotation between two orientations.
//! Everything here is plain `f64`, with its own `R`, `W` and Kirchhoff
//! right-hand side [`kirchhoff_rhs`], written independently of
//! dmoc's automatic-differentiation code and of the problem file, so that it
//! checks them rather than repeats them. Not here: running the optimizer, the
//! nodal error (2.9)–(2.10), plotting.
//!
//! Conventions (spec §2): `q = (x, y, z, φ, θ, ψ)`, `b = (x, y, z)`,
//! `η = (φ, θ, ψ)`, `R = Rx(φ) Ry(θ) Rz(ψ)` maps body to lab vectors,
//! `v = Rᵀ ḃ`, `ω = W(θ, ψ) η̇`; `u = (F1, F2, F3, T1, T2, T3)` in the body
//! frame. Units cm, g, s, rad.

use std::cell::Cell;

use nalgebra::{Matrix3, Vector3};
use ode_solvers::dopri5::Dopri5;
use ode_solvers::{OutputType, System};

use super::body::Body;

/// Relative and absolute tolerance of the Dormand–Prince integration in [`forward_discrepancy`].
pub const RK45_TOLERANCE: f64 = 1e-12;

/// `|cos θ|` at or below which `W(θ, ψ)` counts as singular (`|θ| = 90°` up to rounding).
pub const SINGULAR_COS: f64 = 1e-8;

/// Body data needed by the Kirchhoff equations: effective masses M (3) and inertias J (3), from `super::body::Body`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kirchhoff {
    /// Diagonal of the effective mass matrix `M = diag(m + ma_i)` (2.3), g.
    pub mass: [f64; 3],
    /// Diagonal of the effective inertia `J = diag(Jb_i + Ja_i)` (2.3), g cm².
    pub inertia: [f64; 3],
}

impl Kirchhoff {
    /// The effective `M` and `J` of an ellipsoid (spec §1).
    pub fn from_body(b: &Body) -> Self {
        Kirchhoff {
            mass: b.effective_mass,
            inertia: b.effective_inertia,
        }
    }

    fn check(&self) -> Result<(), ValidationError> {
        let ok = self
            .mass
            .iter()
            .chain(&self.inertia)
            .all(|m| m.is_finite() && *m > 0.0);
        if ok {
            Ok(())
        } else {
            Err(ValidationError::BadBody {
                mass: self.mass,
                inertia: self.inertia,
            })
        }
    }
}

/// Why a discretization check could not be carried out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    /// An input array has the wrong number of nodes.
    #[error("{what} has {got} nodes, expected {expected}")]
    Length {
        /// Which input.
        what: &'static str,
        /// Its required length.
        expected: usize,
        /// Its actual length.
        got: usize,
    },
    /// The trajectory is too short for the finite differences.
    #[error("need at least {needed} nodes, got {got}")]
    TooFewNodes {
        /// Minimum number of nodes.
        needed: usize,
        /// Number given.
        got: usize,
    },
    /// An input holds NaN or an infinity.
    #[error("{what} is not finite at node {node}")]
    NotFinite {
        /// Which input.
        what: &'static str,
        /// The node (0 for the initial state).
        node: usize,
    },
    /// The node spacing is not a positive finite number.
    #[error("the node spacing h = {h} s must be positive and finite")]
    BadStep {
        /// The spacing given.
        h: f64,
    },
    /// The effective masses or inertias are not positive finite numbers.
    #[error(
        "effective masses {mass:?} g and inertias {inertia:?} g cm² must be positive and finite"
    )]
    BadBody {
        /// `M` diagonal.
        mass: [f64; 3],
        /// `J` diagonal.
        inertia: [f64; 3],
    },
    /// `W(θ, ψ)` is singular: the pitch is ±90° at the node, or reached or crossed ±90° in the interval after it.
    #[error("W(θ, ψ) is singular at node {node}: θ = {theta} rad (|θ| = 90°)")]
    Singular {
        /// The node, or the start of the interval, where it happened.
        node: usize,
        /// The pitch there, rad.
        theta: f64,
    },
    /// The Runge–Kutta integration failed (e.g. step size underflow) on `[t_n, t_{n+1}]`.
    #[error("Runge–Kutta integration failed on the interval after node {interval}: {message}")]
    Integrator {
        /// The node `n` at the start of the interval.
        interval: usize,
        /// What the integrator reported.
        message: String,
    },
}

/// `R = Rx(φ) Ry(θ) Rz(ψ)` (A1): body to lab.
pub(crate) fn rotation(eta: [f64; 3]) -> Matrix3<f64> {
    let (sf, cf) = eta[0].sin_cos();
    let (st, ct) = eta[1].sin_cos();
    let (sp, cp) = eta[2].sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cf, -sf, 0.0, sf, cf);
    let ry = Matrix3::new(ct, 0.0, st, 0.0, 1.0, 0.0, -st, 0.0, ct);
    let rz = Matrix3::new(cp, -sp, 0.0, sp, cp, 0.0, 0.0, 0.0, 1.0);
    rx * ry * rz
}

/// The angle of the rotation `R(a)ᵀ R(b)` between two attitudes, in `[0, π]`:
/// `atan2(|axial part|, (tr − 1)/2)`, accurate for small and large angles alike.
pub fn attitude_angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    let m = rotation(a).transpose() * rotation(b);
    let cos = 0.5 * (m.trace() - 1.0);
    let axial = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    (0.5 * axial.norm()).atan2(cos)
}

/// `W(θ, ψ)` of (A2), spec §2: `ω = W η̇`.
fn w_matrix(theta: f64, psi: f64) -> Matrix3<f64> {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Matrix3::new(ct * cp, sp, 0.0, -ct * sp, cp, 0.0, st, 0.0, 1.0)
}

/// `Ẇ = ∂W/∂θ θ̇ + ∂W/∂ψ ψ̇`.
fn w_dot(theta: f64, psi: f64, theta_dot: f64, psi_dot: f64) -> Matrix3<f64> {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let d_theta = Matrix3::new(-st * cp, 0.0, 0.0, st * sp, 0.0, 0.0, ct, 0.0, 0.0);
    let d_psi = Matrix3::new(-ct * sp, cp, 0.0, -ct * cp, -sp, 0.0, 0.0, 0.0, 0.0);
    d_theta * theta_dot + d_psi * psi_dot
}

/// `η̇ = W(θ, ψ)⁻¹ ω`, in closed form (`det W = cos θ`).
fn w_inverse_times(theta: f64, psi: f64, omega: &Vector3<f64>) -> Vector3<f64> {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let phi_dot = (cp * omega[0] - sp * omega[1]) / ct;
    let theta_dot = sp * omega[0] + cp * omega[1];
    let psi_dot = omega[2] - st * phi_dot;
    Vector3::new(phi_dot, theta_dot, psi_dot)
}

fn v3(a: &[f64]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn diag(d: [f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(d))
}

/// Right-hand side of (2.1)–(2.4): state s = (b, η, v, ω) (12), controls u = (F, T): ḃ = R(η) v, η̇ = W(θ,ψ)⁻¹ ω, M v̇ = Mv × ω + F, J ω̇ = Jω × ω + Mv × v + T.
///
/// At `|θ| = 90°` the result is huge or not finite (`W` is singular there);
/// [`forward_discrepancy`] detects that and reports [`ValidationError::Singular`].
pub fn kirchhoff_rhs(k: &Kirchhoff, s: &[f64; 12], u: &[f64; 6]) -> [f64; 12] {
    let eta = [s[3], s[4], s[5]];
    let (v, omega) = (v3(&s[6..9]), v3(&s[9..12]));
    let (f, t) = (v3(&u[0..3]), v3(&u[3..6]));
    let mv = diag(k.mass) * v;
    let jw = diag(k.inertia) * omega;
    let b_dot = rotation(eta) * v; // (2.4)
    let eta_dot = w_inverse_times(eta[1], eta[2], &omega); // (2.4), (A2)
    let p_dot = mv.cross(&omega) + f; // (2.1)
    let l_dot = jw.cross(&omega) + mv.cross(&v) + t; // (2.2)
    let mut out = [0.0; 12];
    for i in 0..3 {
        out[i] = b_dot[i];
        out[3 + i] = eta_dot[i];
        out[6 + i] = p_dot[i] / k.mass[i];
        out[9 + i] = l_dot[i] / k.inertia[i];
    }
    out
}

/// Result of check (i): the integrated `q` at the nodes and its largest distance from the optimal one.
#[derive(Clone, Debug, PartialEq)]
pub struct ForwardDiscrepancy {
    /// `max_n |b_n^RK − b_n^opt|`, Euclidean norm of the position difference, cm.
    pub max_position: f64,
    /// `max_n max_{φ,θ,ψ} |η_n^RK − η_n^opt|`, angles compared as coordinates (no wrapping), rad.
    pub max_angle: f64,
    /// `max_n ∠(R_n^RK, R_n^opt)`, the angle of the rotation `R_RKᵀ R_opt` between
    /// the two attitudes, rad. Unlike [`Self::max_angle`] it is well conditioned
    /// near the pitch bound, where `φ` and `ψ` turn about nearly the same axis
    /// and small changes of attitude are large changes of the Euler angles.
    pub max_attitude: f64,
    /// The integrated `q` at the nodes, `q[0] = q_start`.
    pub q: Vec<[f64; 6]>,
}

/// The Kirchhoff flow on one interval `[t0, t0 + h]` with `u` linear from `u0` to `u1`.
struct Flow<'a> {
    k: &'a Kirchhoff,
    t0: f64,
    h: f64,
    u0: [f64; 6],
    u1: [f64; 6],
    /// Smallest `|cos θ|` and the `θ` where it occurred, over all evaluations.
    min_cos: &'a Cell<(f64, f64)>,
}

type OdeState = ode_solvers::SVector<f64, 12>;

impl System<f64, OdeState> for Flow<'_> {
    fn system(&self, t: f64, y: &OdeState, dy: &mut OdeState) {
        let lambda = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        let u: [f64; 6] = std::array::from_fn(|i| self.u0[i] + lambda * (self.u1[i] - self.u0[i]));
        let s: [f64; 12] = std::array::from_fn(|i| y[i]);
        let c = s[4].cos().abs();
        // NaN (a state that blew up) is not a singular pitch: the integrator reports it.
        if c <= self.min_cos.get().0 {
            self.min_cos.set((c, s[4]));
        }
        let r = kirchhoff_rhs(self.k, &s, &u);
        for (d, r) in dy.iter_mut().zip(r) {
            *d = r;
        }
    }
}

/// Integrates (2.1)–(2.4) over `[t0, t0 + h]` with controls linear from `u0` to `u1`,
/// by `Dopri5` at [`RK45_TOLERANCE`]; `node` names the interval in errors.
fn integrate_interval(
    k: &Kirchhoff,
    s: &[f64; 12],
    t0: f64,
    h: f64,
    (u0, u1): (&[f64; 6], &[f64; 6]),
    node: usize,
) -> Result<[f64; 12], ValidationError> {
    let min_cos = Cell::new((f64::INFINITY, s[4]));
    let flow = Flow {
        k,
        t0,
        h,
        u0: *u0,
        u1: *u1,
        min_cos: &min_cos,
    };
    let y0 = OdeState::from_column_slice(s);
    let mut solver = Dopri5::new(flow, t0, t0 + h, h, y0, RK45_TOLERANCE, RK45_TOLERANCE);
    solver.set_output(OutputType::Sparse);
    let outcome = solver.integrate();
    // A right-hand side evaluated at a singular pitch makes the integration
    // fail or produce garbage; either way the singularity is the cause. A pitch
    // that passes through ±90° between evaluations (possible when the motion
    // keeps W⁻¹ω finite, e.g. pure pitching) shows as a sign change of cos θ
    // between accepted steps.
    let (c, theta) = min_cos.get();
    if singular_cos(c) {
        return Err(ValidationError::Singular { node, theta });
    }
    let side = s[4].cos() > 0.0;
    let crossed = |y: &&OdeState| y[4].is_finite() && (y[4].cos() > 0.0) != side;
    if let Some(y) = solver.y_out().iter().find(crossed) {
        return Err(ValidationError::Singular { node, theta: y[4] });
    }
    let failed = |message: String| ValidationError::Integrator {
        interval: node,
        message,
    };
    outcome.map_err(|e| failed(e.to_string()))?;
    let end = solver
        .y_out()
        .last()
        .ok_or_else(|| failed("no output".into()))?;
    let end: [f64; 12] = std::array::from_fn(|i| end[i]);
    if end.iter().any(|x| !x.is_finite()) {
        return Err(failed("the state became non-finite".into()));
    }
    Ok(end)
}

/// Whether `|cos θ|` is at the singularity of `W`.
fn singular_cos(abs_cos: f64) -> bool {
    abs_cos <= SINGULAR_COS
}

fn check_finite<const L: usize>(
    what: &'static str,
    rows: &[[f64; L]],
) -> Result<(), ValidationError> {
    match rows.iter().position(|r| r.iter().any(|x| !x.is_finite())) {
        Some(node) => Err(ValidationError::NotFinite { what, node }),
        None => Ok(()),
    }
}

fn check_step(h: f64) -> Result<(), ValidationError> {
    if h.is_finite() && h > 0.0 {
        Ok(())
    } else {
        Err(ValidationError::BadStep { h })
    }
}

fn check_pitch(q: &[[f64; 6]]) -> Result<(), ValidationError> {
    match q.iter().position(|q| singular_cos(q[4].cos().abs())) {
        Some(node) => Err(ValidationError::Singular {
            node,
            theta: q[node][4],
        }),
        None => Ok(()),
    }
}

/// (i) forward check: integrate from (q_I, q̇_I) with controls linearly interpolated in time between the nodes, by adaptive Dormand–Prince RK(4,5), and compare with q_opt at every node.
///
/// `u` holds the `N` nodal controls (node times `t_n = n h`) and `q_opt` the
/// `N` optimal configurations. The integration runs node to node (the
/// interpolated controls have a kink at every node) with `ode_solvers::Dopri5`
/// at `rtol = atol = 1e-12`, starting from `v = Rᵀ ḃ`, `ω = W η̇` of
/// `(q_start, qdot_start)`. Reported (spec §6): the largest Euclidean norm of
/// the position difference over the nodes, and the largest absolute angle
/// difference over nodes and the three angles. Node 0 compares `q_start` with
/// `q_opt[0]`, so a violated initial condition shows too.
pub fn forward_discrepancy(
    k: &Kirchhoff,
    q_start: &[f64; 6],
    qdot_start: &[f64; 6],
    h: f64,
    u: &[[f64; 6]],
    q_opt: &[[f64; 6]],
) -> Result<ForwardDiscrepancy, ValidationError> {
    k.check()?;
    check_step(h)?;
    let n = q_opt.len();
    if n < 2 {
        return Err(ValidationError::TooFewNodes { needed: 2, got: n });
    }
    if u.len() != n {
        return Err(ValidationError::Length {
            what: "u",
            expected: n,
            got: u.len(),
        });
    }
    check_finite("q_start", std::slice::from_ref(q_start))?;
    check_finite("qdot_start", std::slice::from_ref(qdot_start))?;
    check_finite("u", u)?;
    check_finite("q_opt", q_opt)?;
    check_pitch(std::slice::from_ref(q_start))?;

    // Initial state (b, η, v, ω) with v = Rᵀ ḃ, ω = W η̇ (2.4).
    let eta = [q_start[3], q_start[4], q_start[5]];
    let v = rotation(eta).transpose() * v3(&qdot_start[0..3]);
    let omega = w_matrix(eta[1], eta[2]) * v3(&qdot_start[3..6]);
    let mut s = [0.0; 12];
    s[..6].copy_from_slice(q_start);
    s[6..9].copy_from_slice(v.as_slice());
    s[9..12].copy_from_slice(omega.as_slice());

    let mut q = Vec::with_capacity(n);
    q.push(*q_start);
    for i in 0..n - 1 {
        s = integrate_interval(k, &s, i as f64 * h, h, (&u[i], &u[i + 1]), i)?;
        q.push(std::array::from_fn(|j| s[j]));
    }

    let mut max_position: f64 = 0.0;
    let mut max_angle: f64 = 0.0;
    let mut max_attitude: f64 = 0.0;
    for (a, b) in q.iter().zip(q_opt) {
        let d: [f64; 6] = std::array::from_fn(|j| a[j] - b[j]);
        max_position = max_position.max((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt());
        max_angle = d[3..].iter().fold(max_angle, |m, x| m.max(x.abs()));
        max_attitude = max_attitude.max(attitude_angle([a[3], a[4], a[5]], [b[3], b[4], b[5]]));
    }
    Ok(ForwardDiscrepancy {
        max_position,
        max_angle,
        max_attitude,
        q,
    })
}

/// Result of check (ii): the recomputed controls and their largest relative difference from the optimal ones.
#[derive(Clone, Debug, PartialEq)]
pub struct InverseDiscrepancy {
    /// Largest relative difference over the interior nodes `n = 1 … N−2`.
    pub interior: f64,
    /// Largest relative difference over the two end nodes `n = 0, N−1`.
    pub ends: f64,
    /// The recomputed controls `(F, T)` at every node.
    pub u: Vec<[f64; 6]>,
}

/// Derivative stencils on a uniform grid: `(first, second)` derivatives of `f` at node `n`.
///
/// Interior: central, `(f₊ − f₋)/2h` and `(f₊ − 2f + f₋)/h²`. Ends: one-sided,
/// `(∓3f₀ ± 4f₁ ∓ f₂)/2h` and `(2f₀ − 5f₁ + 4f₂ − f₃)/h²`. All second order.
fn derivatives(f: impl Fn(usize) -> f64, n: usize, len: usize, h: f64) -> (f64, f64) {
    let last = len - 1;
    if n == 0 {
        let d1 = (-3.0 * f(0) + 4.0 * f(1) - f(2)) / (2.0 * h);
        let d2 = (2.0 * f(0) - 5.0 * f(1) + 4.0 * f(2) - f(3)) / (h * h);
        (d1, d2)
    } else if n == last {
        let d1 = (3.0 * f(last) - 4.0 * f(last - 1) + f(last - 2)) / (2.0 * h);
        let d2 = (2.0 * f(last) - 5.0 * f(last - 1) + 4.0 * f(last - 2) - f(last - 3)) / (h * h);
        (d1, d2)
    } else {
        let d1 = (f(n + 1) - f(n - 1)) / (2.0 * h);
        let d2 = (f(n + 1) - 2.0 * f(n) + f(n - 1)) / (h * h);
        (d1, d2)
    }
}

/// Controls `(F, T)` that make `(q, q̇, q̈)` satisfy (2.1)–(2.2) exactly.
///
/// `v = Rᵀ ḃ`, `ω = W η̇`, `v̇ = Rᵀ b̈ − ω × v` (from `Ṙ = R ω̂`),
/// `ω̇ = W η̈ + Ẇ η̇`, then `F = M v̇ − Mv × ω`, `T = J ω̇ − Jω × ω − Mv × v`.
fn controls_from_motion(k: &Kirchhoff, q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6]) -> [f64; 6] {
    let eta = [q[3], q[4], q[5]];
    let rt = rotation(eta).transpose();
    let w = w_matrix(q[4], q[5]);
    let eta_dot = v3(&qd[3..6]);
    let v = rt * v3(&qd[0..3]);
    let omega = w * eta_dot;
    let v_dot = rt * v3(&qdd[0..3]) - omega.cross(&v);
    let omega_dot = w * v3(&qdd[3..6]) + w_dot(q[4], q[5], qd[4], qd[5]) * eta_dot;
    let (m, j) = (diag(k.mass), diag(k.inertia));
    let mv = m * v;
    let f = m * v_dot - mv.cross(&omega); // (2.1)
    let t = j * omega_dot - (j * omega).cross(&omega) - mv.cross(&v); // (2.2)
    [f[0], f[1], f[2], t[0], t[1], t[2]]
}

/// (ii) inverse check: recompute the controls from the optimal trajectory by a second, independent discretization of (2.1)–(2.2), and report the largest relative difference from the optimal u_n, separately over interior nodes and over the two end nodes.
///
/// The discretization: `q̇_n` and `q̈_n` by second-order finite differences of
/// the nodal `q` (central inside, one-sided at the two ends, see
/// `derivatives`), then the kinematics exactly: `v = Rᵀ ḃ`, `ω = W η̇`,
/// `v̇ = Rᵀ b̈ − ω × v`, `ω̇ = W η̈ + Ẇ η̇`, and `F = M v̇ − Mv × ω`,
/// `T = J ω̇ − Jω × ω − Mv × v`. This is second order at every node, the
/// ends included, so on an exact trajectory both reported numbers shrink
/// like `h²` and on a DMOC solution any slower decay at the ends is the
/// solution's own. (Differencing `v` and `ω` a second time instead, with
/// one-sided values at the ends, would make nodes 1 and N−2 only first
/// order: the one-sided end values carry an error that is `O(h²)` but not
/// smooth in `n`, and the central difference divides it by `h`.)
///
/// Relative difference: forces and torques have different units, so each is
/// measured against its own group. At node `n` it is
/// `max(‖F_n − F_n^opt‖∞ / S_F, ‖T_n − T_n^opt‖∞ / S_T)` with
/// `S_F = max_{n,i} |F_{n,i}^opt|` and `S_T` likewise. A masked control
/// (identically zero in `u_opt`) is thus compared with the size of the other
/// forces or torques, which keeps it meaningful; only if all three forces (or
/// torques) are zero is that group's difference reported in absolute units
/// (g cm s⁻², or g cm² s⁻²).
pub fn inverse_discrepancy(
    k: &Kirchhoff,
    h: f64,
    q: &[[f64; 6]],
    u_opt: &[[f64; 6]],
) -> Result<InverseDiscrepancy, ValidationError> {
    k.check()?;
    check_step(h)?;
    let n = q.len();
    if n < 4 {
        return Err(ValidationError::TooFewNodes { needed: 4, got: n });
    }
    if u_opt.len() != n {
        return Err(ValidationError::Length {
            what: "u_opt",
            expected: n,
            got: u_opt.len(),
        });
    }
    check_finite("q", q)?;
    check_finite("u_opt", u_opt)?;
    check_pitch(q)?;

    let u: Vec<[f64; 6]> = (0..n)
        .map(|node| {
            let mut qd = [0.0; 6];
            let mut qdd = [0.0; 6];
            for c in 0..6 {
                (qd[c], qdd[c]) = derivatives(|i| q[i][c], node, n, h);
            }
            controls_from_motion(k, &q[node], &qd, &qdd)
        })
        .collect();

    let scale = |group: std::ops::Range<usize>| {
        let s = u_opt
            .iter()
            .flat_map(|u| u[group.clone()].iter())
            .fold(0.0_f64, |m, x| m.max(x.abs()));
        if s > 0.0 { s } else { 1.0 }
    };
    let (s_f, s_t) = (scale(0..3), scale(3..6));
    let rel = |node: usize| {
        (0..6).fold(0.0_f64, |m, c| {
            let s = if c < 3 { s_f } else { s_t };
            m.max((u[node][c] - u_opt[node][c]).abs() / s)
        })
    };
    let interior = (1..n - 1).map(rel).fold(0.0, f64::max);
    let ends = rel(0).max(rel(n - 1));
    Ok(InverseDiscrepancy { interior, ends, u })
}

/// Least-squares slope of log(err) against log(h) — the observed order.
///
/// `None` unless there are at least two pairs, equally many `h` and `err`,
/// all positive and finite, and at least two distinct `h`.
pub fn fitted_order(h: &[f64], err: &[f64]) -> Option<f64> {
    if h.len() != err.len() || h.len() < 2 {
        return None;
    }
    let good = |x: &f64| x.is_finite() && *x > 0.0;
    if !h.iter().chain(err).all(good) {
        return None;
    }
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let len = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / len, y.iter().sum::<f64>() / len);
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The observed order on the two finest grids, `ln(e₁/e₂) / ln(h₁/h₂)` for the
/// two smallest `h`: the asymptotic rate, where [`fitted_order`] also weighs
/// the coarse, pre-asymptotic grids.
///
/// `None` under the conditions of [`fitted_order`].
pub fn finest_order(h: &[f64], err: &[f64]) -> Option<f64> {
    if h.len() != err.len() || h.len() < 2 {
        return None;
    }
    let finest = finest_indices(h, 2)?;
    let pick = |v: &[f64]| finest.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    fitted_order(&pick(h), &pick(err))
}

/// The observed order of a quantity whose exact value is unknown (the cost),
/// from its values `c` on the three finest grids `h₁ > h₂ > h₃`: the `p` with
/// `(c₁ − c₂)/(c₂ − c₃) = (h₁ᵖ − h₂ᵖ)/(h₂ᵖ − h₃ᵖ)`, exact when `c(h) = c* + a hᵖ`.
///
/// `None` without three distinct positive `h` and finite `c`, when the two
/// differences change sign (not yet monotone convergence), or when no
/// `p ∈ [0.1, 10]` fits.
pub fn three_grid_order(h: &[f64], c: &[f64]) -> Option<f64> {
    if h.len() != c.len() || h.len() < 3 || !c.iter().all(|v| v.is_finite()) {
        return None;
    }
    let i = finest_indices(h, 3)?;
    // Coarsest of the three first.
    let (h1, h2, h3) = (h[i[2]], h[i[1]], h[i[0]]);
    let (d12, d23) = (c[i[2]] - c[i[1]], c[i[1]] - c[i[0]]);
    if d12 == 0.0 || d23 == 0.0 || (d12 > 0.0) != (d23 > 0.0) {
        return None;
    }
    let target = (d12 / d23).ln();
    let misfit = |p: f64| ((h1.powf(p) - h2.powf(p)) / (h2.powf(p) - h3.powf(p))).ln() - target;
    let (mut lo, mut hi) = (0.1, 10.0);
    let (f_lo, f_hi) = (misfit(lo), misfit(hi));
    if !(f_lo.is_finite() && f_hi.is_finite()) || (f_lo > 0.0) == (f_hi > 0.0) {
        return None;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if (misfit(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The indices of the `k` smallest entries of `h`, smallest first; `None`
/// unless all of `h` are positive and finite and those `k` distinct.
fn finest_indices(h: &[f64], k: usize) -> Option<Vec<usize>> {
    if !h.iter().all(|x| x.is_finite() && *x > 0.0) {
        return None;
    }
    let mut idx: Vec<usize> = (0..h.len()).collect();
    idx.sort_by(|&a, &b| h[a].total_cmp(&h[b]));
    idx.truncate(k);
    let distinct = idx.windows(2).all(|w| h[w[0]] < h[w[1]]);
    (idx.len() == k && distinct).then_some(idx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Duration and start of the reference instance (spec §7).
    const DURATION: f64 = 0.6333;
    const Q_I: [f64; 6] = [0.0, 0.0, 0.0, 0.0, 0.15, 0.0];
    const QDOT_I: [f64; 6] = [9.887710779360422, 0.0, -1.494381324735992, 0.0, 0.0, 0.0];

    fn sci(v: &[f64]) -> String {
        let parts: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
        parts.join(", ")
    }

    fn fish() -> Kirchhoff {
        Kirchhoff::from_body(&Body::from_semi_axes([4.105, 0.399, 0.851]).unwrap())
    }

    /// Smooth controls of strike-like size; `mask` zeroes F2 and T3 (`rua`).
    fn smooth_u(t: f64, mask: bool) -> [f64; 6] {
        let keep = if mask { 0.0 } else { 1.0 };
        [
            20.0 * (5.0 * t).sin() + 5.0,
            keep * 8.0 * (4.0 * t).cos(),
            -4.0 + 6.0 * t,
            0.5 * (3.0 * t).sin(),
            4.0 * (2.0 * t).cos() - 2.0,
            keep * -3.0 * (6.0 * t).sin(),
        ]
    }

    fn start_state(q: &[f64; 6], qd: &[f64; 6]) -> [f64; 12] {
        let eta = [q[3], q[4], q[5]];
        let v = rotation(eta).transpose() * v3(&qd[0..3]);
        let w = w_matrix(q[4], q[5]) * v3(&qd[3..6]);
        let mut s = [0.0; 12];
        s[..6].copy_from_slice(q);
        s[6..9].copy_from_slice(v.as_slice());
        s[9..].copy_from_slice(w.as_slice());
        s
    }

    /// Classical fixed-step RK4 over `[t0, t1]`: an integrator independent of `ode_solvers`.
    fn rk4(
        k: &Kirchhoff,
        mut s: [f64; 12],
        (t0, t1): (f64, f64),
        steps: usize,
        u: impl Fn(f64) -> [f64; 6],
    ) -> [f64; 12] {
        let dt = (t1 - t0) / steps as f64;
        let add = |s: &[f64; 12], d: &[f64; 12], c: f64| -> [f64; 12] {
            std::array::from_fn(|i| s[i] + c * d[i])
        };
        for i in 0..steps {
            let t = t0 + i as f64 * dt;
            let k1 = kirchhoff_rhs(k, &s, &u(t));
            let k2 = kirchhoff_rhs(k, &add(&s, &k1, dt / 2.0), &u(t + dt / 2.0));
            let k3 = kirchhoff_rhs(k, &add(&s, &k2, dt / 2.0), &u(t + dt / 2.0));
            let k4 = kirchhoff_rhs(k, &add(&s, &k3, dt), &u(t + dt));
            s = std::array::from_fn(|j| {
                s[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            });
        }
        s
    }

    /// The nodes of the Kirchhoff motion from (Q_I, QDOT_I) under `u(t)`, by RK4 with
    /// `sub` steps per interval; `u` is either smooth or the linear interpolant of its nodal values.
    fn reference(
        k: &Kirchhoff,
        n: usize,
        sub: usize,
        u: impl Fn(f64) -> [f64; 6],
    ) -> Vec<[f64; 6]> {
        let h = DURATION / (n - 1) as f64;
        let mut s = start_state(&Q_I, &QDOT_I);
        let mut q = vec![Q_I];
        for i in 0..n - 1 {
            s = rk4(k, s, (i as f64 * h, (i + 1) as f64 * h), sub, &u);
            q.push(std::array::from_fn(|j| s[j]));
        }
        q
    }

    fn lerp_u(h: f64, nodal: &[[f64; 6]]) -> impl Fn(f64) -> [f64; 6] + '_ {
        move |t: f64| {
            let i = ((t / h).floor() as usize).min(nodal.len() - 2);
            let l = (t - i as f64 * h) / h;
            std::array::from_fn(|c| nodal[i][c] + l * (nodal[i + 1][c] - nodal[i][c]))
        }
    }

    #[test]
    fn validation_r_and_w_are_consistent() {
        // R orthonormal with det 1; ω̂ = Rᵀ Ṙ along a path equals W η̇; W⁻¹ and Ẇ.
        let eta = [0.4, -0.6, 1.3];
        let rate = [0.7, -0.3, 0.5];
        let r = rotation(eta);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
        let at = |s: f64| std::array::from_fn::<f64, 3, _>(|i| eta[i] + s * rate[i]);
        let e = 1e-5;
        let r_dot = (rotation(at(e)) - rotation(at(-e))) / (2.0 * e);
        let omega_hat = r.transpose() * r_dot;
        let omega = w_matrix(eta[1], eta[2]) * v3(&rate);
        let from_r = Vector3::new(omega_hat[(2, 1)], omega_hat[(0, 2)], omega_hat[(1, 0)]);
        assert!((from_r - omega).norm() < 1e-9, "{from_r} vs {omega}");
        assert!((w_inverse_times(eta[1], eta[2], &omega) - v3(&rate)).norm() < 1e-14);
        let w_fd = (w_matrix(at(e)[1], at(e)[2]) - w_matrix(at(-e)[1], at(-e)[2])) / (2.0 * e);
        assert!((w_fd - w_dot(eta[1], eta[2], rate[1], rate[2])).norm() < 1e-9);
        // Positive θ tilts the nose down (spec §2).
        assert!(rotation([0.0, 0.3, 0.0])[(2, 0)] < 0.0);
    }

    #[test]
    fn validation_rhs_and_inverse_kinematics_agree() {
        // For any state and control, the motion (q̇, q̈) produced by kirchhoff_rhs
        // gives back the same control through controls_from_motion.
        let k = fish();
        let s = [
            0.3, -0.2, 0.1, 0.2, 0.7, -0.4, 8.0, 1.5, -2.0, 2.0, -1.0, 0.5,
        ];
        let u = [3.0, -7.0, 2.0, 0.4, -5.0, 1.5];
        let d = kirchhoff_rhs(&k, &s, &u);
        let (v, omega) = (v3(&s[6..9]), v3(&s[9..12]));
        let (v_dot, omega_dot) = (v3(&d[6..9]), v3(&d[9..12]));
        let r = rotation([s[3], s[4], s[5]]);
        let eta_dot = v3(&d[3..6]);
        let b_dd = r * (omega.cross(&v) + v_dot); // d/dt (R v), Ṙ = R ω̂
        let w = w_matrix(s[4], s[5]);
        let eta_dd =
            w.try_inverse().unwrap() * (omega_dot - w_dot(s[4], s[5], d[4], d[5]) * eta_dot);
        let q: [f64; 6] = std::array::from_fn(|i| s[i]);
        let qd: [f64; 6] = std::array::from_fn(|i| d[i]);
        let qdd = [b_dd[0], b_dd[1], b_dd[2], eta_dd[0], eta_dd[1], eta_dd[2]];
        let back = controls_from_motion(&k, &q, &qd, &qdd);
        for i in 0..6 {
            assert!((back[i] - u[i]).abs() < 1e-11, "{i}: {back:?} vs {u:?}");
        }
    }

    #[test]
    fn validation_unforced_flow_conserves_energy_and_momenta() {
        // (a) ½vᵀMv + ½ωᵀJω, R M v and R(Jω) + b × R M v are constant without controls.
        let k = fish();
        let (m, j) = (diag(k.mass), diag(k.inertia));
        let invariants = |s: &[f64; 12]| {
            let r = rotation([s[3], s[4], s[5]]);
            let (b, v, w) = (v3(&s[0..3]), v3(&s[6..9]), v3(&s[9..12]));
            let energy = 0.5 * v.dot(&(m * v)) + 0.5 * w.dot(&(j * w));
            let p = r * (m * v);
            let l = r * (j * w) + b.cross(&p);
            (energy, p, l)
        };
        let mut s = [
            0.3, -0.2, 0.1, 0.2, 0.3, -0.1, 8.0, 1.5, -2.0, 1.0, -0.4, 0.6,
        ];
        let (e0, p0, l0) = invariants(&s);
        let zero = [0.0; 6];
        let (mut worst_e, mut worst_p, mut worst_l) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut pitch_range = (s[4], s[4]);
        for i in 0..40 {
            s = integrate_interval(&k, &s, i as f64 * 0.05, 0.05, (&zero, &zero), i).unwrap();
            let (e, p, l) = invariants(&s);
            worst_e = worst_e.max((e - e0).abs() / e0);
            worst_p = worst_p.max((p - p0).norm() / p0.norm());
            worst_l = worst_l.max((l - l0).norm() / l0.norm());
            pitch_range = (pitch_range.0.min(s[4]), pitch_range.1.max(s[4]));
        }
        eprintln!(
            "conservation over 2 s: energy {worst_e:.2e}, linear {worst_p:.2e}, angular {worst_l:.2e}; \
             θ in {pitch_range:.3?}, final state {s:.3?}"
        );
        assert!(worst_e < 1e-8 && worst_p < 1e-8 && worst_l < 1e-8);
        // The motion is not trivial: the body turned and the velocities changed.
        assert!((s[9] - 1.0).abs() + (s[10] + 0.4).abs() > 0.1, "{s:?}");
    }

    #[test]
    fn validation_forward_check_on_an_exact_trajectory_is_zero() {
        // (b) Controls linear between nodes; reference by RK4 (200 steps per interval).
        let k = fish();
        let n = 40;
        let h = DURATION / (n - 1) as f64;
        let u: Vec<[f64; 6]> = (0..n).map(|i| smooth_u(i as f64 * h, false)).collect();
        let q_ref = reference(&k, n, 200, lerp_u(h, &u));
        let d = forward_discrepancy(&k, &Q_I, &QDOT_I, h, &u, &q_ref).unwrap();
        eprintln!(
            "forward, exact trajectory: position {:.2e} cm, angle {:.2e} rad; travelled {:.2} cm",
            d.max_position,
            d.max_angle,
            v3(&q_ref[n - 1][..3]).norm()
        );
        assert!(d.max_position <= 1e-8 && d.max_angle <= 1e-8, "{d:?}");
        assert_eq!(d.q.len(), n);
        assert_eq!(d.q[0], Q_I);
        // It measures: perturbed nodes show up as such.
        let mut q_bad = q_ref.clone();
        q_bad[17][1] += 1e-5;
        q_bad[30][4] -= 2e-6;
        let d = forward_discrepancy(&k, &Q_I, &QDOT_I, h, &u, &q_bad).unwrap();
        assert!((d.max_position - 1e-5).abs() < 1e-8, "{}", d.max_position);
        assert!((d.max_angle - 2e-6).abs() < 1e-8, "{}", d.max_angle);
        assert!(
            d.max_attitude > 1e-6 && d.max_attitude <= 2e-6 + 1e-8,
            "{d:?}"
        );
    }

    #[test]
    fn validation_attitude_angle_is_the_rotation_between_attitudes() {
        // A turn about one axis: the angle itself, whichever Euler angle carries it.
        assert!((attitude_angle([0.1, 0.2, 0.3], [0.1, 0.2, 0.3])).abs() < 1e-15);
        assert!((attitude_angle([0.0, 0.0, 0.0], [0.7, 0.0, 0.0]) - 0.7).abs() < 1e-14);
        assert!((attitude_angle([0.0, 0.3, 0.0], [0.0, -0.2, 0.0]) - 0.5).abs() < 1e-14);
        assert!(
            (attitude_angle([0.0, 0.0, 3.0], [0.0, 0.0, -3.0])
                - (2.0 * std::f64::consts::PI - 6.0))
                .abs()
                < 1e-13
        );
        assert!((attitude_angle([0.0, 0.0, 0.0], [1e-9, 0.0, 0.0]) - 1e-9).abs() < 1e-22);
        // Near the pitch bound, opposite changes of roll and yaw hardly turn the
        // body (θ = 84°: φ and ψ act about axes 6° apart), though each is 0.5 rad.
        let bound = 84f64.to_radians();
        let turn = attitude_angle([0.0, bound, 0.0], [0.5, bound, -0.5]);
        assert!(turn < 0.06, "{turn}");
        // Symmetric, and the angle of the composed rotation.
        let (a, b) = ([0.3, -0.4, 1.1], [-0.2, 0.5, 2.0]);
        assert!((attitude_angle(a, b) - attitude_angle(b, a)).abs() < 1e-14);
        let m = rotation(a).transpose() * rotation(b);
        let expected = ((m.trace() - 1.0) / 2.0).acos();
        assert!((attitude_angle(a, b) - expected).abs() < 1e-12);
    }

    #[test]
    fn validation_forward_check_of_interpolated_controls_is_second_order() {
        // Smooth controls, reference with the smooth controls; the check interpolates
        // the nodal values linearly, which costs O(h²) in q (spec §6).
        let k = fish();
        let (mut hs, mut pos, mut ang) = (vec![], vec![], vec![]);
        for n in [11, 21, 41, 81] {
            let h = DURATION / (n - 1) as f64;
            let q_ref = reference(&k, n, 4000 / n, |t| smooth_u(t, false));
            let u: Vec<[f64; 6]> = (0..n).map(|i| smooth_u(i as f64 * h, false)).collect();
            let d = forward_discrepancy(&k, &Q_I, &QDOT_I, h, &u, &q_ref).unwrap();
            hs.push(h);
            pos.push(d.max_position);
            ang.push(d.max_angle);
        }
        let (op, oa) = (
            fitted_order(&hs, &pos).unwrap(),
            fitted_order(&hs, &ang).unwrap(),
        );
        let (pos, ang) = (sci(&pos), sci(&ang));
        eprintln!(
            "forward, interpolated controls: position [{pos}] order {op:.3}; angle [{ang}] order {oa:.3}"
        );
        assert!((1.8..2.2).contains(&op) && (1.8..2.2).contains(&oa));
    }

    /// A smooth analytic motion: each coordinate `c0 + c1 t + a sin(w t + p)`.
    const MOTION: [[f64; 5]; 6] = [
        [0.0, 6.0, 2.0, 3.0, 0.0],
        [0.0, -1.0, 1.0, 4.0, 0.5],
        [0.0, -1.0, 0.8, 2.5, -0.3],
        [0.1, 0.0, 0.3, 5.0, 0.2],
        [0.15, 0.0, 0.5, 3.5, 0.0],
        [0.0, 0.8, 0.6, 4.5, 1.0],
    ];

    fn motion(t: f64) -> ([f64; 6], [f64; 6]) {
        let q = MOTION.map(|[c0, c1, a, w, p]| c0 + c1 * t + a * (w * t + p).sin());
        let qd = MOTION.map(|[_, c1, a, w, p]| c1 + a * w * (w * t + p).cos());
        (q, qd)
    }

    /// Exact controls of `motion`: v, ω analytic; v̇, ω̇ by an 8th-order central difference in t.
    fn motion_controls(k: &Kirchhoff, t: f64) -> [f64; 6] {
        let body_rates = |t: f64| {
            let (q, qd) = motion(t);
            let v = rotation([q[3], q[4], q[5]]).transpose() * v3(&qd[0..3]);
            let w = w_matrix(q[4], q[5]) * v3(&qd[3..6]);
            (v, w)
        };
        const C: [f64; 4] = [4.0 / 5.0, -1.0 / 5.0, 4.0 / 105.0, -1.0 / 280.0];
        let d = 1e-3;
        let (mut v_dot, mut w_dot) = (Vector3::zeros(), Vector3::zeros());
        for (i, c) in C.iter().enumerate() {
            let s = (i + 1) as f64 * d;
            let ((vp, wp), (vm, wm)) = (body_rates(t + s), body_rates(t - s));
            v_dot += (vp - vm) * (c / d);
            w_dot += (wp - wm) * (c / d);
        }
        let (v, w) = body_rates(t);
        let (m, j) = (diag(k.mass), diag(k.inertia));
        let f = m * v_dot - (m * v).cross(&w);
        let tq = j * w_dot - (j * w).cross(&w) - (m * v).cross(&v);
        [f[0], f[1], f[2], tq[0], tq[1], tq[2]]
    }

    /// The two-stage differencing of the brief, for comparison: v, ω from one-sided
    /// (ends) and central differences of q, then v̇, ω̇ by differencing v, ω the same way.
    fn two_stage(k: &Kirchhoff, h: f64, q: &[[f64; 6]]) -> Vec<[f64; 6]> {
        let n = q.len();
        let d1 = |f: &dyn Fn(usize) -> f64, i: usize| derivatives(f, i, n, h).0;
        let rates: Vec<(Vector3<f64>, Vector3<f64>)> = (0..n)
            .map(|i| {
                let qd: [f64; 6] = std::array::from_fn(|c| d1(&|j| q[j][c], i));
                let v = rotation([q[i][3], q[i][4], q[i][5]]).transpose() * v3(&qd[0..3]);
                (v, w_matrix(q[i][4], q[i][5]) * v3(&qd[3..6]))
            })
            .collect();
        let (m, j) = (diag(k.mass), diag(k.inertia));
        (0..n)
            .map(|i| {
                let v_dot = Vector3::from_fn(|c, _| d1(&|l| rates[l].0[c], i));
                let w_dot = Vector3::from_fn(|c, _| d1(&|l| rates[l].1[c], i));
                let (v, w) = rates[i];
                let f = m * v_dot - (m * v).cross(&w);
                let t = j * w_dot - (j * w).cross(&w) - (m * v).cross(&v);
                [f[0], f[1], f[2], t[0], t[1], t[2]]
            })
            .collect()
    }

    #[test]
    fn validation_inverse_check_converges_at_second_order() {
        // (c) On the exact nodes of a known smooth motion with its exact controls.
        let k = fish();
        let (mut hs, mut interior, mut ends, mut node1, mut node1_two_stage) =
            (vec![], vec![], vec![], vec![], vec![]);
        for n in [21, 41, 81, 161] {
            let h = DURATION / (n - 1) as f64;
            let q: Vec<[f64; 6]> = (0..n).map(|i| motion(i as f64 * h).0).collect();
            let u: Vec<[f64; 6]> = (0..n).map(|i| motion_controls(&k, i as f64 * h)).collect();
            let d = inverse_discrepancy(&k, h, &q, &u).unwrap();
            let s_f = u
                .iter()
                .flat_map(|u| &u[..3])
                .fold(0.0_f64, |m, x| m.max(x.abs()));
            let e1 = |w: &[f64; 6]| {
                (0..3)
                    .map(|c| (w[c] - u[1][c]).abs() / s_f)
                    .fold(0.0, f64::max)
            };
            hs.push(h);
            interior.push(d.interior);
            ends.push(d.ends);
            node1.push(e1(&d.u[1]));
            node1_two_stage.push(e1(&two_stage(&k, h, &q)[1]));
        }
        let oi = fitted_order(&hs, &interior).unwrap();
        let oe = fitted_order(&hs, &ends).unwrap();
        let o1 = fitted_order(&hs, &node1).unwrap();
        let o2 = fitted_order(&hs, &node1_two_stage).unwrap();
        let (interior, ends) = (sci(&interior), sci(&ends));
        let (node1, node1_two_stage) = (sci(&node1), sci(&node1_two_stage));
        eprintln!(
            "inverse, exact motion: interior [{interior}] order {oi:.3}; ends [{ends}] order {oe:.3}; \
             node 1 (forces) [{node1}] order {o1:.3}; two-stage node 1 [{node1_two_stage}] order {o2:.3}"
        );
        assert!((1.8..2.2).contains(&oi), "interior order {oi}");
        // The brief asks for order 1 or better at the ends; this discretization is second order there.
        assert!((1.8..2.2).contains(&oe), "end order {oe}");
        assert!((1.8..2.2).contains(&o1));
        // Differencing v, ω a second time loses an order next to the ends.
        assert!((0.7..1.3).contains(&o2), "two-stage order at node 1: {o2}");
    }

    #[test]
    fn validation_inverse_check_round_trip_with_masked_controls() {
        // The nodes of a Kirchhoff motion under smooth rua controls (F2 = T3 = 0),
        // compared with those controls: second order, and the masked ones stay small.
        let k = fish();
        let (mut hs, mut interior, mut ends, mut masked) = (vec![], vec![], vec![], vec![]);
        for n in [21, 41, 81, 161] {
            let h = DURATION / (n - 1) as f64;
            let q = reference(&k, n, 8000 / n, |t| smooth_u(t, true));
            let u: Vec<[f64; 6]> = (0..n).map(|i| smooth_u(i as f64 * h, true)).collect();
            let d = inverse_discrepancy(&k, h, &q, &u).unwrap();
            hs.push(h);
            interior.push(d.interior);
            ends.push(d.ends);
            masked.push(d.u.iter().map(|u| u[1].abs()).fold(0.0, f64::max));
        }
        let oi = fitted_order(&hs, &interior).unwrap();
        let oe = fitted_order(&hs, &ends).unwrap();
        let om = fitted_order(&hs, &masked).unwrap();
        assert!(interior[3] < 1e-3);
        let (interior, ends, masked) = (sci(&interior), sci(&ends), sci(&masked));
        eprintln!(
            "inverse, rua round trip: interior [{interior}] order {oi:.3}; ends [{ends}] order {oe:.3}; \
             max |F2| [{masked}] order {om:.3}"
        );
        assert!((1.8..2.2).contains(&oi) && (1.8..2.2).contains(&oe) && (1.8..2.2).contains(&om));
    }

    #[test]
    fn validation_fitted_order() {
        let h = [0.1, 0.05, 0.025, 0.0125];
        let e2: Vec<f64> = h.iter().map(|h| 3.0 * h * h).collect();
        assert!((fitted_order(&h, &e2).unwrap() - 2.0).abs() < 1e-12);
        let e1: Vec<f64> = h.iter().map(|h| 0.5 * h).collect();
        assert!((fitted_order(&h, &e1).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(fitted_order(&h[..1], &e2[..1]), None);
        assert_eq!(fitted_order(&h, &e2[..3]), None);
        assert_eq!(fitted_order(&[0.1, 0.1], &[1.0, 2.0]), None);
        assert_eq!(fitted_order(&[0.1, 0.05], &[0.0, 1.0]), None);
        assert_eq!(fitted_order(&[0.1, f64::NAN], &[1.0, 1.0]), None);
    }

    #[test]
    fn validation_orders_on_the_finest_grids() {
        // A pre-asymptotic coarse grid: e = h² + 50 h⁴ is far from h² at h = 0.4.
        let h = [0.4, 0.2, 0.1, 0.05, 0.025];
        let e: Vec<f64> = h.iter().map(|&h: &f64| h * h + 50.0 * h.powi(4)).collect();
        let fitted = fitted_order(&h, &e).unwrap();
        let finest = finest_order(&h, &e).unwrap();
        let exact = (e[3] / e[4]).ln() / 2f64.ln();
        assert!(
            (finest - exact).abs() < 1e-12,
            "finest pair: {finest} against {exact}"
        );
        assert!(
            fitted > 2.5 && finest < 2.2,
            "fit {fitted}, finest pair {finest}"
        );
        // The order of the finest pair does not depend on the order of the rows.
        let (hr, er): (Vec<f64>, Vec<f64>) = h.iter().zip(&e).rev().map(|(a, b)| (*a, *b)).unzip();
        assert_eq!(finest_order(&hr, &er), Some(finest));
        assert_eq!(finest_order(&[0.1, 0.1, 0.2], &[1.0, 2.0, 3.0]), None);

        // c(h) = c* + a h^p on unevenly refined grids (as h = T/(N−1) is).
        let h = [0.158325, 0.0703667, 0.0333316, 0.0162385, 0.00801646];
        for p in [1.0, 1.5, 2.0, 3.0] {
            let c: Vec<f64> = h
                .iter()
                .map(|&h: &f64| 43700.0 + 2.0e5 * h.powf(p))
                .collect();
            let o = three_grid_order(&h, &c).unwrap();
            assert!((o - p).abs() < 1e-6, "p = {p}: {o}");
            let shuffled = [c[3], c[0], c[4], c[1], c[2]];
            let hs = [h[3], h[0], h[4], h[1], h[2]];
            assert!((three_grid_order(&hs, &shuffled).unwrap() - p).abs() < 1e-6);
        }
        // Oscillating values have no order; two grids are too few.
        assert_eq!(three_grid_order(&[0.3, 0.2, 0.1], &[1.0, 2.0, 1.5]), None);
        assert_eq!(three_grid_order(&[0.2, 0.1], &[1.0, 2.0]), None);
        assert_eq!(
            three_grid_order(&[0.3, 0.2, 0.1], &[1.0, f64::NAN, 1.5]),
            None
        );
    }

    #[test]
    fn validation_rejects_bad_input() {
        // (d) wrong lengths, non-finite values, bad h, singular pitch, failed integration.
        let k = fish();
        let n = 6;
        let h = 0.1;
        let q: Vec<[f64; 6]> = (0..n).map(|i| motion(i as f64 * h).0).collect();
        let u = vec![[0.0; 6]; n];
        let fwd = |q: &[[f64; 6]], u: &[[f64; 6]]| forward_discrepancy(&k, &Q_I, &QDOT_I, h, u, q);
        let inv = |q: &[[f64; 6]], u: &[[f64; 6]]| inverse_discrepancy(&k, h, q, u);
        assert!(matches!(
            fwd(&q, &u[..5]),
            Err(ValidationError::Length {
                what: "u",
                expected: 6,
                got: 5
            })
        ));
        assert!(matches!(
            inv(&q, &u[..5]),
            Err(ValidationError::Length { what: "u_opt", .. })
        ));
        assert!(matches!(
            fwd(&q[..1], &u[..1]),
            Err(ValidationError::TooFewNodes { .. })
        ));
        assert!(matches!(
            inv(&q[..3], &u[..3]),
            Err(ValidationError::TooFewNodes { needed: 4, got: 3 })
        ));
        let mut q_nan = q.clone();
        q_nan[3][2] = f64::NAN;
        assert_eq!(
            fwd(&q_nan, &u),
            Err(ValidationError::NotFinite {
                what: "q_opt",
                node: 3
            })
        );
        assert_eq!(
            inv(&q_nan, &u),
            Err(ValidationError::NotFinite { what: "q", node: 3 })
        );
        let mut u_inf = u.clone();
        u_inf[2][5] = f64::INFINITY;
        assert_eq!(
            fwd(&q, &u_inf),
            Err(ValidationError::NotFinite { what: "u", node: 2 })
        );
        assert_eq!(
            inv(&q, &u_inf),
            Err(ValidationError::NotFinite {
                what: "u_opt",
                node: 2
            })
        );
        let qd_nan = [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
        assert!(matches!(
            forward_discrepancy(&k, &Q_I, &qd_nan, h, &u, &q),
            Err(ValidationError::NotFinite {
                what: "qdot_start",
                ..
            })
        ));
        for bad_h in [0.0, -0.1, f64::NAN] {
            assert!(matches!(
                inverse_discrepancy(&k, bad_h, &q, &u),
                Err(ValidationError::BadStep { .. })
            ));
            assert!(matches!(
                forward_discrepancy(&k, &Q_I, &QDOT_I, bad_h, &u, &q),
                Err(ValidationError::BadStep { .. })
            ));
        }
        let no_body = Kirchhoff {
            mass: [1.0, 0.0, 1.0],
            inertia: [1.0; 3],
        };
        assert!(matches!(
            inverse_discrepancy(&no_body, h, &q, &u),
            Err(ValidationError::BadBody { .. })
        ));
        // θ = 90° at a node, at the start, and reached during the integration.
        let mut q_up = q.clone();
        q_up[4][4] = std::f64::consts::FRAC_PI_2;
        assert!(matches!(
            inv(&q_up, &u),
            Err(ValidationError::Singular { node: 4, .. })
        ));
        let up = [0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0];
        assert!(matches!(
            forward_discrepancy(&k, &up, &QDOT_I, h, &u, &q),
            Err(ValidationError::Singular { node: 0, .. })
        ));
        let pitching = [0.0, 0.0, 0.0, 0.0, 12.0, 0.0]; // θ̇ = 12 rad/s: past 90° within 0.15 s
        let e = forward_discrepancy(&k, &Q_I, &pitching, h, &u, &q).unwrap_err();
        assert!(
            matches!(e, ValidationError::Singular { node: 1, .. }),
            "{e}"
        );
        // Controls so large that the state overflows: an error, not a panic.
        let huge = vec![[1e200; 6]; n];
        let e = fwd(&q, &huge).unwrap_err();
        assert!(
            matches!(e, ValidationError::Integrator { interval: 0, .. }),
            "{e}"
        );
        eprintln!("huge controls: {e}");
    }
}

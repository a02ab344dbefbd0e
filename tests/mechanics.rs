//! Integration tests of the mechanics: what the variational (DEL) integrator
//! buys over classical Runge–Kutta, and that it is the second-order method it
//! claims to be.
//!
//! 1. bounded energy error without drift (pendulum), against RK4's drift;
//! 2. the discrete Noether theorem for the free rigid body in Euler angles:
//!    `p_φ` exact to round-off; the rest of the angular momentum bounded in
//!    size, its direction precessing about the symmetry axis at an O(h²) rate;
//! 3. second-order global convergence (pendulum, double pendulum, rigid body);
//! 4. third-order local (one-step) error;
//! 5. second-order convergence of forced motion (pendulum, cart-pole);
//! 6. bad input to `simulate` is an `Err` naming the problem, not a panic.
//!
//! Every test prints its evidence: run with
//! `cargo test --release --test mechanics -- --nocapture`.

use dmoc::Problem;
use dmoc::Real;
use dmoc::System;
use dmoc::integrator::{IntegratorError, NewtonSettings, rk4, simulate};
use dmoc::lagrangian::energy;
use dmoc::problems::{CartPole, DoublePendulum, Pendulum, RigidBody};
use dmoc::rotation::{body_rate_map, euler_xyz};

/// Appends one formatted line to a [`Report`].
macro_rules! say {
    ($rep:expr, $($arg:tt)*) => {
        $rep.0.push_str(&format!($($arg)*));
        $rep.0.push('\n');
    };
}

/// A test case: a name, a system and an initial state `(q0, q̇0)`.
type Case<'a> = (&'a str, &'a dyn System, Vec<f64>, Vec<f64>);

/// A forced test case: a [`Case`] and its scalar control `u(t)`.
type ForcedCase<'a> = (Case<'a>, fn(f64) -> f64);

/// No controls: `simulate` takes an empty control array as all zeros.
const NO_CONTROLS: &[Vec<f64>] = &[];

// ---------------------------------------------------------------------------
// 1. Energy: variational vs RK4
// ---------------------------------------------------------------------------

#[test]
fn pendulum_energy_is_bounded_for_the_variational_integrator_and_drifts_for_rk4() {
    let mut rep = Report::default();
    let sys = Pendulum::with_params(&[]).unwrap();
    let (q0, v0) = (vec![1.0], vec![0.0]);
    let h = 0.05;
    let steps = 100_000;
    let e0 = energy(&sys, &q0, &v0);

    let traj = simulate(
        &sys,
        &q0,
        &v0,
        h,
        steps,
        NO_CONTROLS,
        NewtonSettings::default(),
    )
    .expect("variational run");
    let vi_err: Vec<f64> = (0..=steps)
        .map(|k| energy(&sys, &traj.q[k], &traj.qdot[k]) - e0)
        .collect();

    let rk = rk4(&sys, &q0, &v0, h, steps, &|_| vec![0.0]).expect("RK4 run");
    let rk_err: Vec<f64> = rk.iter().map(|(q, v)| energy(&sys, q, v) - e0).collect();

    // The swing's energy scale: the potential energy above the bottom.
    let scale = e0 - energy(&sys, &[0.0], &[0.0]);
    let vi_max = max_abs(&vi_err);
    let (vi_first, vi_last) = first_last_window_means(&vi_err, 0.1);
    let vi_trend = linear_trend(&vi_err, h) * h * steps as f64;
    let rk_windows = window_means(&rk_err, 10);
    let rk_end = rk_err.last().unwrap().abs();

    say!(
        rep,
        "pendulum θ0 = 1 rad, h = {h}, {steps} steps (T = {} s)",
        h * steps as f64
    );
    say!(
        rep,
        "  E0 = {e0:.6}, energy scale (E0 − E_bottom) = {scale:.6}"
    );
    say!(
        rep,
        "  variational: max |E−E0| = {vi_max:.3e} ({:.3e} of scale)",
        vi_max / scale
    );
    say!(
        rep,
        "  variational: mean |E−E0| first 10% = {vi_first:.6e}, last 10% = {vi_last:.6e}, ratio {:.4}",
        vi_last / vi_first
    );
    say!(
        rep,
        "  variational: least-squares trend of E−E0 over the run = {vi_trend:.3e}"
    );
    say!(
        rep,
        "  RK4: |E−E0| at the end = {rk_end:.3e} ({:.3e} of scale)",
        rk_end / scale
    );
    say!(rep, "  RK4: mean E−E0 in 10 windows:");
    for (i, m) in rk_windows.iter().enumerate() {
        say!(rep, "    window {i}: {m:+.6e}");
    }
    say!(
        rep,
        "  RK4 end error / variational max error = {:.1}",
        rk_end / vi_max
    );

    // Bounded: a small fraction of the energy scale at all 10^5 nodes.
    assert!(
        vi_max < 2e-3 * scale,
        "variational energy error {vi_max:e} too large"
    );
    // No drift: the error's level at the end is that at the start, and the
    // least-squares line through the error moves by a negligible fraction of
    // its oscillation over the whole run.
    assert!(
        (vi_last / vi_first - 1.0).abs() < 0.05,
        "variational energy error drifts: first-window mean {vi_first:e}, last {vi_last:e}"
    );
    assert!(
        vi_trend.abs() < 1e-2 * vi_max,
        "variational energy error has a trend {vi_trend:e} over the run (max error {vi_max:e})"
    );
    // RK4 dissipates: every window lower than the one before.
    for w in rk_windows.windows(2) {
        assert!(
            w[1] < w[0],
            "RK4 energy error is not monotone: {rk_windows:?}"
        );
    }
    assert!(
        rk_end > 20.0 * vi_max,
        "RK4 end error {rk_end:e} not much larger than the variational max {vi_max:e}"
    );
}

// ---------------------------------------------------------------------------
// 2. Discrete Noether: the free rigid body
// ---------------------------------------------------------------------------

/// Round-off floor of `p_φ`. The Euler angles are stored as plain `f64` and the
/// spin angle grows without bound (ψ reaches ~200 rad here), so every `q_{k+1}`
/// is rounded to `ulp(|q|)`, which moves the midpoint velocity by `ulp/h` and
/// the momentum by `M ulp/h`: a random walk of relative size ~`ε k` per step.
/// A spin about the major axis (body z) with the body z axis near the lab z
/// axis keeps the cyclic angle φ bounded, and the growing ψ enters `p_φ` only
/// through `M_φψ = I₃ sin θ`, with θ small.
#[test]
fn rigid_body_conserves_p_phi_to_round_off() {
    let mut rep = Report::default();
    let sys = RigidBody::with_params(&[]).unwrap();
    let inertia = [sys.i1, sys.i2, sys.i3];
    let q0 = vec![0.05, 0.05, 0.0];
    let v0 = vec![0.05, 0.05, 2.0];
    let h = 0.01;
    let steps = 10_000;
    let traj = simulate(
        &sys,
        &q0,
        &v0,
        h,
        steps,
        NO_CONTROLS,
        NewtonSettings::default(),
    )
    .expect("rigid body run");

    let pi: Vec<[f64; 3]> = (0..=steps)
        .map(|k| spatial_angular_momentum(inertia, &traj.q[k], &traj.qdot[k]))
        .collect();
    let norm0 = norm3(&pi[0]);
    let p_phi0 = traj.p[0][0];
    let theta_max = traj.q.iter().map(|q| q[1].abs()).fold(0.0, f64::max);
    let psi_end = traj.q[steps][2];
    let p_phi_dev = traj
        .p
        .iter()
        .map(|p| (p[0] - p_phi0).abs())
        .fold(0.0, f64::max)
        / norm0;
    // π_x recomputed from (q_k, q̇_k) is the same number: checks the reading
    // of p_φ as the spatial angular momentum about the lab x axis.
    let pi_x_vs_p_phi = (0..=steps)
        .map(|k| (pi[k][0] - traj.p[k][0]).abs())
        .fold(0.0, f64::max)
        / norm0;
    let dev_y = max_abs(&pi.iter().map(|p| p[1] - pi[0][1]).collect::<Vec<_>>()) / norm0;
    let dev_z = max_abs(&pi.iter().map(|p| p[2] - pi[0][2]).collect::<Vec<_>>()) / norm0;
    let e0 = energy(&sys, &q0, &v0);
    let e_err: Vec<f64> = (0..=steps)
        .map(|k| (energy(&sys, &traj.q[k], &traj.qdot[k]) - e0) / e0)
        .collect();
    let e_max = max_abs(&e_err);
    let (e_first, e_last) = first_last_window_means(&e_err, 0.1);

    say!(
        rep,
        "rigid body I = {inertia:?}, q0 = {q0:?}, q̇0 = {v0:?}, h = {h}, {steps} steps"
    );
    say!(
        rep,
        "  π0 = {:?}, |π0| = {norm0:.6}, p_φ0 = {p_phi0:.15}",
        pi[0]
    );
    say!(
        rep,
        "  max |θ| = {theta_max:.4} rad, ψ at the end = {psi_end:.2} rad"
    );
    say!(rep, "  max_k |p_φ,k − p_φ,0| / |π0|      = {p_phi_dev:.3e}");
    say!(
        rep,
        "  max_k |π_x(q_k, q̇_k) − p_φ,k| / |π0| = {pi_x_vs_p_phi:.3e}"
    );
    say!(
        rep,
        "  max_k |Δπ_y| / |π0| = {dev_y:.3e}, max_k |Δπ_z| / |π0| = {dev_z:.3e} (not conserved exactly)"
    );
    say!(
        rep,
        "  relative energy error: max {e_max:.3e}, mean |·| first 10% {e_first:.3e}, last 10% {e_last:.3e}"
    );

    assert!(theta_max < 0.3, "θ left the safe range: {theta_max}");
    assert!(p_phi_dev < 1e-11, "p_φ not conserved: {p_phi_dev:e}");
    assert!(
        pi_x_vs_p_phi < 1e-13,
        "π_x differs from p_φ: {pi_x_vs_p_phi:e}"
    );
    // The other components are not protected by a symmetry: they move, at
    // the discretization-error level, far above p_φ's round-off.
    assert!(
        dev_y > 1e3 * p_phi_dev && dev_y < 1e-6,
        "π_y deviation {dev_y:e}"
    );
    assert!(e_max < 1e-6, "energy error {e_max:e}");
    assert!(
        (e_last / e_first - 1.0).abs() < 0.5,
        "energy error grows: {e_first:e} → {e_last:e}"
    );
}

/// The transverse spatial angular momentum `π_⊥ = (π_y, π_z)` of the free
/// rigid body under the variational integrator. The midpoint discrete
/// Lagrangian in Euler angles is invariant only under rotations about the lab
/// x axis, so only `π_x` is conserved exactly. `|π|`, `|π_⊥|` and the energy
/// stay within an O(h²) band without drift, but the direction of `π_⊥`
/// precesses about the lab x axis at a constant rate of O(h²): `π_y` and `π_z`
/// individually drift (slowly and boundedly, as a rotation). The continuous
/// flow (RK4 at a small step) conserves all three components, so the
/// precession is the discretization's.
#[test]
fn rigid_body_transverse_momentum_is_bounded_and_precesses_at_second_order_rate() {
    let mut rep = Report::default();
    let sys = RigidBody::with_params(&[]).unwrap();
    let inertia = [sys.i1, sys.i2, sys.i3];
    // A spin about the minor axis (body x), tilted: π is 27° off the lab x axis.
    let q0 = vec![0.0, 0.1, -0.05];
    let v0 = vec![2.0, 0.15, 0.2];
    let t_end = 200.0;

    // The continuous flow conserves π: RK4 at a small step.
    let (h_rk, t_rk) = (1e-3, 20.0);
    let rk = rk4(&sys, &q0, &v0, h_rk, (t_rk / h_rk) as usize, &|_| {
        vec![0.0; 3]
    })
    .expect("RK4 rigid body");
    let pi0 = spatial_angular_momentum(inertia, &q0, &v0);
    let norm0 = norm3(&pi0);
    let rk_dev = rk
        .iter()
        .map(|(q, v)| {
            let p = spatial_angular_momentum(inertia, q, v);
            (0..3).map(|i| (p[i] - pi0[i]).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
        / norm0;
    say!(
        rep,
        "rigid body I = {inertia:?}, q0 = {q0:?}, q̇0 = {v0:?}; π0 = {pi0:?}, |π0| = {norm0:.6}"
    );
    say!(
        rep,
        "  RK4 (h = {h_rk}, T = {t_rk}): max_k max_i |Δπ_i| / |π0| = {rk_dev:.3e}"
    );
    assert!(
        rk_dev < 1e-9,
        "the continuous flow does not conserve π: {rk_dev:e}"
    );

    let perp0 = pi0[1].hypot(pi0[2]);
    let alpha0 = pi0[2].atan2(pi0[1]);
    say!(
        rep,
        "  variational integrator, T = {t_end} s (all deviations relative to |π0|; 'l/f' = mean |Δ| over the last 10% / first 10%):"
    );
    say!(
        rep,
        "  {:>6} {:>6} {:>10} {:>10} {:>10} {:>6} {:>10} {:>6} {:>11} {:>10} {:>10}",
        "h",
        "max|θ|",
        "max|Δπx|",
        "max|Δ|π⊥||",
        "trend",
        "l/f",
        "max|ΔE/E|",
        "l/f",
        "rate rad/s",
        "α(T)−α0",
        "α resid"
    );
    let mut rates = Vec::new();
    for h in [0.04, 0.02, 0.01] {
        let steps = (t_end / h) as usize;
        let traj = simulate(
            &sys,
            &q0,
            &v0,
            h,
            steps,
            NO_CONTROLS,
            NewtonSettings::default(),
        )
        .expect("rigid body run");
        let pi: Vec<[f64; 3]> = (0..=steps)
            .map(|k| spatial_angular_momentum(inertia, &traj.q[k], &traj.qdot[k]))
            .collect();
        let theta_max = traj.q.iter().map(|q| q[1].abs()).fold(0.0, f64::max);
        let dpx = max_abs(&pi.iter().map(|p| p[0] - pi0[0]).collect::<Vec<_>>()) / norm0;
        let dperp: Vec<f64> = pi
            .iter()
            .map(|p| (p[1].hypot(p[2]) - perp0) / norm0)
            .collect();
        let dperp_max = max_abs(&dperp);
        let dperp_trend = linear_trend(&dperp, h) * t_end;
        let (pf, pl) = first_last_window_means(&dperp, 0.1);
        let e0 = energy(&sys, &q0, &v0);
        let de: Vec<f64> = (0..=steps)
            .map(|k| (energy(&sys, &traj.q[k], &traj.qdot[k]) - e0) / e0)
            .collect();
        let de_max = max_abs(&de);
        let (ef, el) = first_last_window_means(&de, 0.1);
        // The precession angle of π_⊥ about the lab x axis, and its linear fit.
        let alpha: Vec<f64> = pi
            .iter()
            .map(|p| wrap_angle(p[2].atan2(p[1]) - alpha0))
            .collect();
        let rate = linear_trend(&alpha, h);
        let mean_t = 0.5 * t_end;
        let mean_a = alpha.iter().sum::<f64>() / alpha.len() as f64;
        let resid = alpha
            .iter()
            .enumerate()
            .map(|(k, a)| (a - mean_a - rate * (k as f64 * h - mean_t)).abs())
            .fold(0.0, f64::max);
        say!(
            rep,
            "  {h:>6} {theta_max:>6.3} {dpx:>10.2e} {dperp_max:>10.3e} {dperp_trend:>+10.2e} {:>6.3} {de_max:>10.3e} {:>6.3} {rate:>+11.4e} {:>+10.3e} {resid:>10.2e}",
            pl / pf,
            el / ef,
            alpha[steps]
        );
        assert!(theta_max < 1.2, "θ came near ±90°: {theta_max}");
        // π_x: exact up to the round-off floor of the growing φ (see the
        // doc of `rigid_body_conserves_p_phi_to_round_off`).
        assert!(dpx < 1e-9, "h = {h}: π_x deviates by {dpx:e}");
        // |π_⊥| (hence |π|) and the energy: bounded, no drift.
        assert!(
            dperp_max < 1e-4 * (h / 0.01).powi(2),
            "h = {h}: |π_⊥| deviates by {dperp_max:e}"
        );
        assert!(
            (pl / pf - 1.0).abs() < 0.05,
            "h = {h}: |π_⊥| error grows {pf:e} → {pl:e}"
        );
        assert!(
            dperp_trend.abs() < 0.02 * dperp_max,
            "h = {h}: |π_⊥| drifts by {dperp_trend:e}"
        );
        assert!(
            de_max < 1e-4 * (h / 0.01).powi(2),
            "h = {h}: energy error {de_max:e}"
        );
        assert!(
            (el / ef - 1.0).abs() < 0.05,
            "h = {h}: energy error grows {ef:e} → {el:e}"
        );
        // The direction precesses steadily: the linear drift over the run
        // dominates the oscillation about it.
        assert!(
            rate.abs() * t_end > 10.0 * resid,
            "h = {h}: no steady precession"
        );
        rates.push((h, rate.abs()));
    }
    let order = print_order_table(
        &mut rep,
        "  precession rate of π_⊥ about the lab x axis (rad/s)",
        &rates,
    );
    assert!(
        order > 1.8 && order < 2.2,
        "precession rate order {order} is not 2"
    );
}

// ---------------------------------------------------------------------------
// 3. Global second-order convergence
// ---------------------------------------------------------------------------

#[test]
fn trajectories_converge_at_second_order() {
    let mut rep = Report::default();
    let ns = [20, 40, 80, 160, 320];
    let t_end = 2.0;
    let pendulum = Pendulum::with_params(&[]).unwrap();
    let double = DoublePendulum::with_params(&[]).unwrap();
    let body = RigidBody::with_params(&[]).unwrap();
    let cases: [Case; 3] = [
        ("pendulum", &pendulum, vec![1.0], vec![0.0]),
        ("double pendulum", &double, vec![0.6, -0.4], vec![0.0, 1.0]),
        (
            "rigid body",
            &body,
            vec![0.1, 0.2, -0.3],
            vec![0.5, -0.4, 1.0],
        ),
    ];
    for (name, sys, q0, v0) in cases {
        let rows = global_errors(sys, &q0, &v0, t_end, &ns);
        let order = print_order_table(
            &mut rep,
            &format!("{name}: global error at T = {t_end}"),
            &rows,
        );
        assert!(
            order > 1.8 && order < 2.2,
            "{name}: global order {order} is not 2"
        );
    }
}

// ---------------------------------------------------------------------------
// 4. Local third-order error
// ---------------------------------------------------------------------------

/// The one-step error of the midpoint rule from `(q0, q̇0)` is `C h³ + O(h⁴)`;
/// for the pendulum `q̈ = −ω² sin q`, expanding `q1 = q0 + h q̇0 − (h²/2) ω²
/// sin((q0 + q1)/2)` against the Taylor series of the exact solution gives
/// `C = −ω² q̇0 cos(q0) / 12`. At `h = 0.1` the `h⁴` term still cancels most
/// of it (the error even changes sign near `h ≈ 0.08` for this state), so the
/// order is fitted over `h ≤ 0.02`; the coarser steps are printed.
#[test]
fn one_step_error_is_third_order() {
    let mut rep = Report::default();
    let coarse = [0.1, 0.05];
    let hs = [0.02, 0.01, 0.005, 0.0025, 0.00125];
    let pendulum = Pendulum::with_params(&[]).unwrap();
    let double = DoublePendulum::with_params(&[]).unwrap();
    let cases: [Case; 2] = [
        ("pendulum", &pendulum, vec![1.0], vec![0.7]),
        ("double pendulum", &double, vec![0.6, -0.4], vec![0.3, 1.0]),
    ];
    for (name, sys, q0, v0) in cases {
        let zero = vec![0.0; sys.info().nu()];
        let one_step = |h: f64| -> (f64, Vec<f64>) {
            let q_ref = reference_with_check(sys, &q0, &v0, h, 2000, &|_| zero.clone());
            let traj = simulate(sys, &q0, &v0, h, 1, NO_CONTROLS, NewtonSettings::default())
                .expect("one step");
            let signed: Vec<f64> = traj.q[1].iter().zip(&q_ref).map(|(a, b)| a - b).collect();
            (max_abs(&signed), signed)
        };
        say!(rep, "{name}: one-step error from q0 = {q0:?}, q̇0 = {v0:?}");
        let mut rows = Vec::new();
        for &h in coarse.iter().chain(&hs) {
            let (e, signed) = one_step(h);
            if hs.contains(&h) {
                rows.push((h, e));
            }
            say!(
                rep,
                "  h = {h:<8} error {e:.4e}  signed [{}]  error/h³ {:.4}",
                signed
                    .iter()
                    .map(|x| format!("{x:+.4e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                e / h.powi(3)
            );
        }
        let order = print_order_table(
            &mut rep,
            &format!("{name}: one-step error, fit over h ≤ 0.02"),
            &rows,
        );
        assert!(
            order > 2.7 && order < 3.3,
            "{name}: local order {order} is not 3"
        );
        if name == "pendulum" {
            let omega2 = pendulum.g / pendulum.l;
            let predicted = omega2 * v0[0] * q0[0].cos() / 12.0;
            let (h, e) = rows[rows.len() - 1];
            let measured = e / h.powi(3);
            say!(
                rep,
                "  pendulum: |error|/h³ at h = {h}: {measured:.5}, predicted |C| = ω² q̇0 cos q0 / 12 = {predicted:.5}"
            );
            assert!(
                (measured / predicted - 1.0).abs() < 0.05,
                "leading error coefficient {measured} is not {predicted}"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 5. Forced motion
// ---------------------------------------------------------------------------

/// With controls, each step applies the discrete forces
/// `f± = (h/4)(Q(q_k, u_k) + Q(q_{k+1}, u_{k+1}))`, a trapezoid-like average of
/// the node forces; the trajectory converges at second order to the
/// continuous motion under the piecewise-linear interpolant of the node
/// controls (RK4 at a small step aligned with the nodes).
#[test]
fn forced_trajectories_converge_at_second_order() {
    let mut rep = Report::default();
    // From N = 40: at N = 20 the cart-pole's error is still pre-asymptotic
    // (a component crosses zero between h = 0.1 and h = 0.05).
    let ns = [40, 80, 160, 320, 640];
    let t_end = 2.0;
    let pendulum = Pendulum::with_params(&[]).unwrap();
    let cartpole = CartPole::with_params(&[]).unwrap();
    // u(t) for each system: a torque on the pendulum, a force on the cart.
    let cases: [ForcedCase; 2] = [
        (
            ("pendulum, τ = sin t", &pendulum, vec![0.5], vec![0.0]),
            f64::sin,
        ),
        (
            (
                "cart-pole, F = 3 sin 2t",
                &cartpole,
                vec![0.0, 0.5],
                vec![0.0, 0.0],
            ),
            |t| 3.0 * (2.0 * t).sin(),
        ),
    ];
    for ((name, sys, q0, v0), u) in cases {
        let finest = *ns.iter().max().unwrap();
        let rows: Vec<(f64, f64)> = ns
            .iter()
            .map(|&n| {
                let h = t_end / n as f64;
                let controls: Vec<Vec<f64>> = (0..=n).map(|k| vec![u(k as f64 * h)]).collect();
                let traj = simulate(sys, &q0, &v0, h, n, &controls, NewtonSettings::default())
                    .expect("forced variational run");
                // RK4 on the piecewise-linear interpolant of the same node
                // controls, with steps aligned to the nodes.
                let sub = 100 * finest / n;
                let interp = |t: f64| vec![linear_interpolation(&controls, h, t)];
                let q_ref = reference_with_check(sys, &q0, &v0, t_end, n * sub, &interp);
                (h, max_abs_diff(&traj.q[n], &q_ref))
            })
            .collect();
        let order = print_order_table(
            &mut rep,
            &format!("{name}: forced global error at T = {t_end}"),
            &rows,
        );
        assert!(
            order > 1.8 && order < 2.2,
            "{name}: forced global order {order} is not 2"
        );
    }
}

// ---------------------------------------------------------------------------
// 6. Bad input
// ---------------------------------------------------------------------------

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut rep = Report::default();
    let sys = Pendulum::with_params(&[]).unwrap();
    let ok = NewtonSettings::default();
    let steps = 10;
    let cases: Vec<(&str, Result<_, IntegratorError>, &[&str])> = vec![
        (
            "q0 of length 2",
            simulate(&sys, &[1.0, 2.0], &[0.0], 0.1, steps, NO_CONTROLS, ok),
            &["coordinates", "length 2"],
        ),
        (
            "q̇0 of length 0",
            simulate(&sys, &[1.0], &[], 0.1, steps, NO_CONTROLS, ok),
            &["coordinates", "length 0"],
        ),
        (
            "NaN in q̇0",
            simulate(&sys, &[1.0], &[f64::NAN], 0.1, steps, NO_CONTROLS, ok),
            &["not finite"],
        ),
        (
            "infinite q0",
            simulate(&sys, &[f64::INFINITY], &[0.0], 0.1, steps, NO_CONTROLS, ok),
            &["not finite"],
        ),
        (
            "h = 0",
            simulate(&sys, &[1.0], &[0.0], 0.0, steps, NO_CONTROLS, ok),
            &["step", "positive"],
        ),
        (
            "h = −0.1",
            simulate(&sys, &[1.0], &[0.0], -0.1, steps, NO_CONTROLS, ok),
            &["step", "positive", "-0.1"],
        ),
        (
            "h = NaN",
            simulate(&sys, &[1.0], &[0.0], f64::NAN, steps, NO_CONTROLS, ok),
            &["step", "positive"],
        ),
        (
            "controls with steps rows (one short)",
            simulate(
                &sys,
                &[1.0],
                &[0.0],
                0.1,
                steps,
                &vec![vec![0.0]; steps],
                ok,
            ),
            &["controls", "11 rows", "1 values"],
        ),
        (
            "controls rows of length 2",
            simulate(
                &sys,
                &[1.0],
                &[0.0],
                0.1,
                steps,
                &vec![vec![0.0, 0.0]; steps + 1],
                ok,
            ),
            &["controls", "11 rows", "1 values"],
        ),
    ];
    for (what, result, words) in cases {
        let err = match result {
            Ok(_) => panic!("{what}: simulate accepted bad input"),
            Err(e) => e,
        };
        let msg = err.to_string();
        say!(rep, "{what}: {msg}");
        assert!(
            matches!(err, IntegratorError::Input(_)),
            "{what}: wrong error kind {err:?}"
        );
        for w in words {
            assert!(
                msg.contains(w),
                "{what}: message {msg:?} does not mention {w:?}"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// Least-squares slope of `log(err)` against `log(h)`: the observed order of
/// convergence of errors `err` at steps `h`.
fn order_fit(rows: &[(f64, f64)]) -> f64 {
    let xs: Vec<f64> = rows.iter().map(|r| r.0.ln()).collect();
    let ys: Vec<f64> = rows.iter().map(|r| r.1.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// Prints a table of `(h, error)` rows with the pairwise observed orders
/// `log2(e_i / e_{i+1})` (for halving steps) and returns the least-squares order.
fn print_order_table(rep: &mut Report, title: &str, rows: &[(f64, f64)]) -> f64 {
    say!(rep, "{title}");
    say!(rep, "  {:>10}  {:>12}  {:>8}", "h", "error", "order");
    for (i, &(h, e)) in rows.iter().enumerate() {
        let local = if i == 0 {
            "".to_string()
        } else {
            let (h0, e0) = rows[i - 1];
            format!("{:.3}", (e0 / e).ln() / (h0 / h).ln())
        };
        say!(rep, "  {h:>10.6}  {e:>12.4e}  {local:>8}");
    }
    let order = order_fit(rows);
    say!(rep, "  least-squares order: {order:.4}");
    order
}

/// The configuration at `t_end` by RK4 with `steps` steps, checked against a
/// run with half as many steps (Richardson-style): the two must agree to far
/// better than any error the tests measure (`1e-10`), so the reference's own
/// error does not enter the fitted orders.
fn reference_with_check(
    sys: &dyn System,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    steps: usize,
    u: &dyn Fn(f64) -> Vec<f64>,
) -> Vec<f64> {
    let fine = rk4_final(sys, q0, v0, t_end, steps, u);
    let coarse = rk4_final(sys, q0, v0, t_end, steps / 2, u);
    let diff = max_abs_diff(&fine, &coarse);
    assert!(
        diff < 1e-10,
        "reference not converged: fine vs coarse differ by {diff:e}"
    );
    fine
}

/// The configuration at `t_end` by classical RK4 with `steps` equal steps.
fn rk4_final(
    sys: &dyn System,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    steps: usize,
    u: &dyn Fn(f64) -> Vec<f64>,
) -> Vec<f64> {
    let out = rk4(sys, q0, v0, t_end / steps as f64, steps, u).expect("reference RK4");
    out.last().unwrap().0.clone()
}

/// The piecewise-linear interpolant at `t` of node values `u[k][0]` at `t_k = k h`.
fn linear_interpolation(u: &[Vec<f64>], h: f64, t: f64) -> f64 {
    let s = (t / h).clamp(0.0, (u.len() - 1) as f64);
    let k = (s.floor() as usize).min(u.len() - 2);
    let a = s - k as f64;
    (1.0 - a) * u[k][0] + a * u[k + 1][0]
}

/// The spatial angular momentum `π = R I ω` of a rigid body with principal
/// inertia `inertia`, `R = Rx(φ)Ry(θ)Rz(ψ)` and `ω = W(θ, ψ) η̇`.
fn spatial_angular_momentum(inertia: [f64; 3], q: &[f64], qdot: &[f64]) -> [f64; 3] {
    let r = |x: f64| Real::<f64>::constant(x);
    let rot = euler_xyz(r(q[0]), r(q[1]), r(q[2]));
    let w = body_rate_map(r(q[1]), r(q[2]));
    let omega: [f64; 3] =
        std::array::from_fn(|i| (0..3).map(|j| w[(i, j)].re() * qdot[j]).sum::<f64>());
    let body: [f64; 3] = std::array::from_fn(|i| inertia[i] * omega[i]);
    std::array::from_fn(|i| (0..3).map(|j| rot[(i, j)].re() * body[j]).sum::<f64>())
}

/// `max_i |a_i − b_i|`.
fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `max_i |x_i|`.
fn max_abs(x: &[f64]) -> f64 {
    x.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

/// Means of `|x|` over the first and the last `fraction` of the samples: a
/// drift statistic robust to the error's oscillation (each window spans many
/// periods).
fn first_last_window_means(x: &[f64], fraction: f64) -> (f64, f64) {
    let w = ((x.len() as f64 * fraction) as usize).max(1);
    let mean = |s: &[f64]| s.iter().map(|v| v.abs()).sum::<f64>() / s.len() as f64;
    (mean(&x[..w]), mean(&x[x.len() - w..]))
}

/// Means of `x` (signed) over `count` consecutive equal windows.
fn window_means(x: &[f64], count: usize) -> Vec<f64> {
    let w = x.len() / count;
    (0..count)
        .map(|i| x[i * w..(i + 1) * w].iter().sum::<f64>() / w as f64)
        .collect()
}

/// Least-squares slope of samples `x_k` against time `t_k = k dt`.
fn linear_trend(x: &[f64], dt: f64) -> f64 {
    let n = x.len() as f64;
    let mt = 0.5 * (n - 1.0) * dt;
    let mx = x.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let t = k as f64 * dt - mt;
        sxy += t * (v - mx);
        sxx += t * t;
    }
    sxy / sxx
}

/// Runs the variational integrator at `h = T/N` for the given `ns` and returns
/// `(h, ‖q_N − q_ref(T)‖∞)` per run.
fn global_errors(
    sys: &dyn System,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    ns: &[usize],
) -> Vec<(f64, f64)> {
    let finest = *ns.iter().max().unwrap();
    let q_ref = reference_with_check(sys, q0, v0, t_end, finest * 1000, &|_| {
        vec![0.0; sys.info().nu()]
    });
    ns.iter()
        .map(|&n| {
            let h = t_end / n as f64;
            let traj = simulate(sys, q0, v0, h, n, NO_CONTROLS, NewtonSettings::default())
                .expect("variational run");
            (h, max_abs_diff(&traj.q[n], &q_ref))
        })
        .collect()
}

/// The Euclidean norm of a 3-vector.
fn norm3(v: &[f64; 3]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// An angle reduced to `(−π, π]`.
fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// A test's printed evidence, written to stderr in one piece when dropped
/// (also when an assertion fails), so that tests running in parallel do not
/// interleave their tables.
#[derive(Default)]
struct Report(String);

impl Drop for Report {
    fn drop(&mut self) {
        eprint!("{}", self.0);
    }
}

//! DMOC problems through the solver, end to end (`dmoc::ocp`).
//!
//! 1. the shipped pendulum and cart-pole swing-ups reach `Optimal` from the
//!    transcription's naive linear guess with default settings, inside their
//!    torque, force and track bounds (for the pendulum a torque bound is active);
//! 2. their solutions satisfy the discrete Euler–Lagrange equations (A14),
//!    (A13), (A15) of spec §4, recomputed here from the Lagrangians and forces
//!    written out in plain `f64`, independently of the transcription; the
//!    trapezoidal cost agrees with the reported one;
//! 3. the optimal cost converges like `h²` along one branch, `N` = 25 … 200,
//!    every `N` started from the previous solution resampled;
//! 4. the KKT error of a DMOC solve converges superlinearly;
//! 5. a problem file written here (`dmoc::problem!`) with a midpoint cost and a
//!    midpoint speed limit is solved from a `Spec` built in code, and an
//!    instance that cannot be reached ends as `LocallyInfeasible`, and so
//!    does the pendulum too weak to swing up;
//! 6. bad instances are errors naming the problem and the key;
//! 7. a generic multistart finds an optimum neither shaped guess reaches, and
//!    a continuation in `N` (`dmoc::continuation`) stays on its branches —
//!    their costs converge at second order — and a refinement starts from
//!    the coarse optimum resampled, with its multipliers;
//! 8. the cart-pole far from ordinary size (in milliseconds, kilometres, a
//!    million times heavier) is solved in characteristic units to the
//!    reference's optimum, rescaled, so are a sled's midpoint rows, a
//!    pendulum's prescribed tip and a free horizon, and every shipped
//!    default instance is solved as stated.
//!
//! Run with `cargo test --release --test integration ocp:: -- --nocapture` to see the tables.

use dmoc::instance::{self, Instance};
use dmoc::multistart;
use dmoc::ocp::{self, OcpError, OcpResult, StartPoint};
use dmoc::problems::registry;
use dmoc::sqp::{self, Settings, Start, Status};
use dmoc::transcription::{Dmoc, Guess, Spec, characteristic_units};
use dmoc::{Problem, System};

// ---------------------------------------------------------------------------
// Helpers

/// A shipped problem file with its default instance, built with the
/// instance's parameters.
fn shipped(key: &str) -> (Box<dyn System>, Instance) {
    let entry = registry::find(key).unwrap_or_else(|| panic!("`{key}` is not in the registry"));
    let inst = instance::parse(
        entry.default_instance,
        entry.info,
        &format!("default instance of {key}"),
    )
    .unwrap_or_else(|e| panic!("the default instance of {key} does not parse: {e}"));
    let sys = entry
        .build(&inst.params)
        .unwrap_or_else(|e| panic!("{key} does not build: {e}"));
    (sys, inst)
}

/// Solves from the transcription's linear guess (zero controls) with default settings.
fn solve_naive(sys: &dyn System, spec: &Spec) -> OcpResult {
    ocp::solve(
        sys,
        spec,
        &Settings::default(),
        &StartPoint::Guess(Guess::Linear),
    )
    .expect("the solve runs")
}

fn param(r: &OcpResult, name: &str) -> f64 {
    *r.params
        .get(name)
        .unwrap_or_else(|| panic!("no parameter `{name}` in {:?}", r.params))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Linear interpolation of node values `y` (rows at `t_k = k h`) at time `t`.
fn interpolate(h: f64, y: &[Vec<f64>], t: f64) -> Vec<f64> {
    let last = y.len() - 1;
    let s = (t / h).clamp(0.0, last as f64);
    let j = (s.floor() as usize).min(last - 1);
    let w = s - j as f64;
    y[j].iter()
        .zip(&y[j + 1])
        .map(|(a, b)| (1.0 - w) * a + w * b)
        .collect()
}

/// A cold start for `nlp` from a previous result on another grid: `q` and
/// `u` interpolated linearly in time, the end velocity and the step carried
/// over, projected onto the bounds.
fn resample(prev: &OcpResult, nlp: &Dmoc<'_>) -> Start {
    let l = nlp.layout();
    let h = prev.duration / (l.nodes - 1) as f64;
    let mut x = vec![0.0; l.num_variables()];
    for k in 0..l.nodes {
        let t = k as f64 * h;
        x[l.q(k)].copy_from_slice(&interpolate(prev.h, &prev.q, t));
        x[l.u(k)].copy_from_slice(&interpolate(prev.h, &prev.u, t));
    }
    if let Some(r) = l.end_velocity() {
        x[r].copy_from_slice(&prev.final_qdot);
    }
    if let Some(i) = l.h() {
        x[i] = h;
    }
    nlp.clamp(&mut x);
    Start::cold(x)
}

/// A mechanical system written out by hand: `∂L/∂q`, `∂L/∂q̇` and `Q(q, u)`.
struct Mechanics {
    dl_dq: fn(&[f64], &[f64]) -> Vec<f64>,
    dl_dv: fn(&[f64], &[f64]) -> Vec<f64>,
    force: fn(&[f64], &[f64]) -> Vec<f64>,
}

impl Mechanics {
    /// `(D1 L_d, D2 L_d)` of the midpoint rule at `(q0, q1)`.
    fn d1_d2(&self, q0: &[f64], q1: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
        let qm: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| 0.5 * (a + b)).collect();
        let vm: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| (b - a) / h).collect();
        let lq = (self.dl_dq)(&qm, &vm);
        let lv = (self.dl_dv)(&qm, &vm);
        let d1 = lq.iter().zip(&lv).map(|(a, b)| 0.5 * h * a - b).collect();
        let d2 = lq.iter().zip(&lv).map(|(a, b)| 0.5 * h * a + b).collect();
        (d1, d2)
    }

    /// The largest residual of (A14), (A13) and — with `end_qdot` — (A15)
    /// at the result's nodes, recomputed from scratch.
    fn del_residual(
        &self,
        r: &OcpResult,
        start_q: &[f64],
        start_qdot: &[f64],
        end_qdot: bool,
    ) -> f64 {
        let (nodes, h, n) = (r.q.len(), r.h, r.q[0].len());
        let f: Vec<Vec<f64>> = (0..nodes).map(|k| (self.force)(&r.q[k], &r.u[k])).collect();
        // f⁻_k = f⁺_k = (h/4)(f_k + f_{k+1}).
        let fpm =
            |k: usize| -> Vec<f64> { (0..n).map(|i| 0.25 * h * (f[k][i] + f[k + 1][i])).collect() };
        let stages: Vec<(Vec<f64>, Vec<f64>)> = (0..nodes - 1)
            .map(|k| self.d1_d2(&r.q[k], &r.q[k + 1], h))
            .collect();
        let mut worst = 0.0f64;
        let mut take = |v: Vec<f64>| {
            for x in v {
                assert!(x.is_finite());
                worst = worst.max(x.abs());
            }
        };
        // (A14): p(q_I, q̇_I) + D1 L_d(q_0, q_1) + f⁻_0 = 0.
        let p0 = (self.dl_dv)(start_q, start_qdot);
        let fm0 = fpm(0);
        take((0..n).map(|i| p0[i] + stages[0].0[i] + fm0[i]).collect());
        // (A13): D2 L_d(q_{k−1}, q_k) + D1 L_d(q_k, q_{k+1}) + f⁺_{k−1} + f⁻_k = 0.
        for k in 1..nodes - 1 {
            let (fp, fm) = (fpm(k - 1), fpm(k));
            take(
                (0..n)
                    .map(|i| stages[k - 1].1[i] + stages[k].0[i] + fp[i] + fm[i])
                    .collect(),
            );
        }
        // (A15): −p(q_{N−1}, q̇_F) + D2 L_d(q_{N−2}, q_{N−1}) + f⁺_{N−2} = 0.
        if end_qdot {
            let pf = (self.dl_dv)(&r.q[nodes - 1], &r.final_qdot);
            let fp = fpm(nodes - 2);
            take(
                (0..n)
                    .map(|i| -pf[i] + stages[nodes - 2].1[i] + fp[i])
                    .collect(),
            );
        }
        worst
    }
}

// The pendulum of problems/src/pendulum.rs with its defaults m = l = 1, g = 9.81:
// L = ½ m l² θ̇² + m g l cos θ, Q = τ.
const PM: f64 = 1.0;
const PL: f64 = 1.0;
const G: f64 = 9.81;

const PENDULUM: Mechanics = Mechanics {
    dl_dq: |q, _| vec![-PM * G * PL * q[0].sin()],
    dl_dv: |_, v| vec![PM * PL * PL * v[0]],
    force: |_, u| vec![u[0]],
};

// The cart-pole (Kelly 2017): cart 1 kg, pole 0.3 kg, pole length 0.5 m.
// L = ½(mc+mp)ẋ² + mp l ẋ θ̇ cos θ + ½ mp l² θ̇² + mp g l cos θ, Q = (u, 0).
const MC: f64 = 1.0;
const MP: f64 = 0.3;
const CL: f64 = 0.5;

const CARTPOLE: Mechanics = Mechanics {
    dl_dq: |q, v| {
        let s = q[1].sin();
        vec![0.0, -MP * CL * v[0] * v[1] * s - MP * G * CL * s]
    },
    dl_dv: |q, v| {
        let c = q[1].cos();
        vec![
            (MC + MP) * v[0] + MP * CL * v[1] * c,
            MP * CL * v[0] * c + MP * CL * CL * v[1],
        ]
    },
    force: |_, u| vec![u[0], 0.0],
};

/// `h Σ_n w_n K(u_n)` with `K = Σ u²` and the trapezoidal weights.
fn trapezoidal_cost(r: &OcpResult) -> f64 {
    let last = r.u.len() - 1;
    r.h * r
        .u
        .iter()
        .enumerate()
        .map(|(k, u)| {
            let w = if k == 0 || k == last { 0.5 } else { 1.0 };
            w * u.iter().map(|v| v * v).sum::<f64>()
        })
        .sum::<f64>()
}

fn assert_boundary_data(r: &OcpResult, spec: &Spec) {
    let last = r.q.len() - 1;
    assert_eq!(r.q.len(), spec.nodes);
    assert!(rel(r.h, spec.duration / (spec.nodes - 1) as f64) < 1e-14);
    for i in 0..spec.start_q.len() {
        assert!((r.q[0][i] - spec.start_q[i]).abs() <= 1e-12, "q_0 = q_I");
        if let Some(v) = spec.end_q[i] {
            assert!((r.q[last][i] - v).abs() <= 1e-12, "q_{{N−1}} = q_F");
        }
        if let Some(v) = spec.end_qdot[i] {
            assert!((r.final_qdot[i] - v).abs() <= 1e-12, "q̇_F prescribed");
        }
    }
}

// ---------------------------------------------------------------------------
// 1 and 2: the shipped swing-ups

#[test]
fn pendulum_swing_up_is_optimal_within_its_torque_bound_and_satisfies_the_del_equations() {
    let (sys, inst) = shipped("pendulum");
    let r = solve_naive(sys.as_ref(), &inst.spec);
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert_boundary_data(&r, &inst.spec);
    assert_eq!(
        (param(&r, "m"), param(&r, "l"), param(&r, "g")),
        (PM, PL, G),
        "the hand-written mechanics assume the defaults"
    );
    let tau_max = param(&r, "tau_max");
    let peak = r.u.iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    let active = r.u.iter().filter(|u| u[0].abs() >= tau_max - 1e-7).count();
    println!(
        "pendulum: {} iterations, cost {:.10}, tau_max {tau_max}, max |tau| {peak:.12}, {active} of {} nodes on the bound",
        r.iterations,
        r.cost,
        r.u.len()
    );
    for (k, u) in r.u.iter().enumerate() {
        assert!(
            u[0].abs() <= tau_max + 1e-9,
            "node {k}: |tau| = {} > tau_max = {tau_max}",
            u[0].abs()
        );
    }
    assert!(
        active > 0,
        "no torque bound is active with tau_max = {tau_max}: the inequality path is not exercised"
    );
    let res = PENDULUM.del_residual(&r, &inst.spec.start_q, &inst.spec.start_qdot, true);
    println!("pendulum: largest DEL residual (A13–A15) {res:.3e}");
    assert!(res <= 1e-9, "DEL residual {res:e}");
    let c = trapezoidal_cost(&r);
    println!("pendulum: trapezoidal cost {c:.15} reported {:.15}", r.cost);
    assert!(rel(c, r.cost) < 1e-12 && rel(r.objective, r.cost) < 1e-12);
}

#[test]
fn cartpole_swing_up_is_optimal_within_force_and_track_bounds_and_satisfies_the_del_equations() {
    let (sys, inst) = shipped("cartpole");
    let r = solve_naive(sys.as_ref(), &inst.spec);
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert_boundary_data(&r, &inst.spec);
    assert_eq!(
        (
            param(&r, "mc"),
            param(&r, "mp"),
            param(&r, "l"),
            param(&r, "g")
        ),
        (MC, MP, CL, G),
        "the hand-written mechanics assume Kelly's cart-pole"
    );
    let (u_max, track) = (param(&r, "u_max"), param(&r, "track"));
    let peak_u = r.u.iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    let peak_x = r.q.iter().map(|q| q[0].abs()).fold(0.0, f64::max);
    println!(
        "cartpole: {} iterations, cost {:.10}, max |force| {peak_u:.6} (u_max {u_max}), max |x| {peak_x:.6} (track {track})",
        r.iterations, r.cost
    );
    for k in 0..r.q.len() {
        assert!(
            r.u[k][0].abs() <= u_max + 1e-9,
            "node {k}: force {}",
            r.u[k][0]
        );
        assert!(r.q[k][0].abs() <= track + 1e-9, "node {k}: x {}", r.q[k][0]);
    }
    let res = CARTPOLE.del_residual(&r, &inst.spec.start_q, &inst.spec.start_qdot, true);
    println!("cartpole: largest DEL residual (A13–A15) {res:.3e}");
    assert!(res <= 1e-9, "DEL residual {res:e}");
    let c = trapezoidal_cost(&r);
    println!("cartpole: trapezoidal cost {c:.15} reported {:.15}", r.cost);
    assert!(rel(c, r.cost) < 1e-12 && rel(r.objective, r.cost) < 1e-12);
}

#[test]
fn a_free_final_velocity_is_the_one_of_the_final_discrete_momentum() {
    // Without a prescribed end velocity (A15) defines p_{N−1}; the reported
    // final velocity must be the one whose momentum it is.
    let (sys, mut inst) = shipped("cartpole");
    inst.spec.end_qdot = vec![None, None];
    let r = solve_naive(sys.as_ref(), &inst.spec);
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    let res = CARTPOLE.del_residual(&r, &inst.spec.start_q, &inst.spec.start_qdot, true);
    println!(
        "cartpole, free end velocity: cost {:.10}, q̇_F = {:?}, (A13)–(A15) residual {res:.3e}",
        r.cost, r.final_qdot
    );
    assert!(res <= 1e-9, "residual {res:e}");
}

// ---------------------------------------------------------------------------
// 3: second-order convergence of the optimal cost

#[test]
fn the_optimal_cost_converges_at_second_order_in_h() {
    let (sys, inst) = shipped("cartpole");
    let mut rows: Vec<(usize, f64, f64, usize)> = Vec::new();
    let mut prev: Option<OcpResult> = None;
    for nodes in [25, 50, 100, 200] {
        let spec = Spec {
            nodes,
            ..inst.spec.clone()
        };
        let start = match &prev {
            None => StartPoint::Guess(Guess::Linear),
            Some(p) => {
                let nlp = Dmoc::new(sys.as_ref(), spec.clone()).expect("transcription");
                StartPoint::Point(resample(p, &nlp))
            }
        };
        let r = ocp::solve(sys.as_ref(), &spec, &Settings::default(), &start).expect("solve");
        assert_eq!(r.status, Status::Optimal, "N = {nodes}: {}", r.message);
        rows.push((nodes, r.h, r.cost, r.iterations));
        prev = Some(r);
    }
    println!("cart-pole swing-up, one branch (each N from the previous solution):");
    println!("   N        h               cost        difference   ratio   h² ratio  iterations");
    let mut ratios = Vec::new();
    for (i, &(nodes, h, cost, it)) in rows.iter().enumerate() {
        let diff = (i > 0).then(|| rows[i - 1].2 - cost);
        let ratio = (i > 1).then(|| (rows[i - 2].2 - rows[i - 1].2) / diff.unwrap());
        let h2 = (i > 1).then(|| {
            let (a, b) = (rows[i - 2].1, rows[i - 1].1);
            (a * a - b * b) / (b * b - h * h)
        });
        println!(
            "{nodes:4}  {h:.6}  {cost:.12}  {}  {}  {}  {it:4}",
            diff.map_or("           ".into(), |d| format!("{d:+.4e}")),
            ratio.map_or("      ".into(), |r| format!("{r:6.3}")),
            h2.map_or("      ".into(), |r| format!("{r:6.3}")),
        );
        ratios.extend(ratio);
    }
    for r in ratios {
        assert!(
            r > 3.0 && r < 5.5,
            "ratio of successive cost differences {r}: not second order"
        );
    }
}

// ---------------------------------------------------------------------------
// 4: superlinear convergence of the SQP on a DMOC problem

/// The scaled KKT errors of a DMOC solve of a shipped problem from the linear guess.
fn kkt_errors(key: &str) -> Vec<f64> {
    let (sys, inst) = shipped(key);
    let mut nlp = Dmoc::new(sys.as_ref(), inst.spec.clone()).expect("transcription");
    let x0 = nlp.guess(Guess::Linear, None);
    let res = sqp::solve(&mut nlp, &Start::cold(x0), &Settings::default()).expect("solve");
    assert_eq!(res.status, Status::Optimal, "{key}: {}", res.message);
    println!("{key}: KKT error per iteration");
    println!("iter   KKT error    e+/e       e+/e²      alpha  step");
    for (k, rec) in res.log.iter().enumerate() {
        let next = res.log.get(k + 1).map(|r| r.kkt_error);
        let e = rec.kkt_error;
        println!(
            "{k:4}  {e:.3e}  {}  {}  {:.3}  {}",
            next.map_or("         ".into(), |n| format!("{:.3e}", n / e)),
            next.map_or("         ".into(), |n| format!("{:.3e}", n / (e * e))),
            rec.step_length,
            rec.step_kind.map_or(String::new(), |s| format!("{s:?}")),
        );
    }
    res.log.iter().map(|r| r.kkt_error).collect()
}

#[test]
fn the_kkt_error_converges_superlinearly_on_dmoc_problems() {
    let tol = Settings::default().tol;
    for key in ["cartpole", "pendulum"] {
        let e = kkt_errors(key);
        let last = e.len() - 1;
        assert!(e[last] <= tol);
        // The last three steps: each gains at least a factor 10, and where
        // the new error is above round-off (1e-11) it is quadratic:
        // e_{k+1} ≤ C e_k² with a moderate C.
        let tail: Vec<usize> = (last.saturating_sub(3)..last).collect();
        assert_eq!(tail.len(), 3, "{key}: too few iterations to judge");
        let mut worst: f64 = 0.0;
        for &k in &tail {
            assert!(
                e[k + 1] <= 0.1 * e[k],
                "{key}, iteration {k}: e = {:e} → {:e}, not superlinear",
                e[k],
                e[k + 1]
            );
            if e[k + 1] >= 1e-11 {
                worst = worst.max(e[k + 1] / (e[k] * e[k]));
            }
        }
        println!(
            "{key}: last three steps e+/e = {:?}, largest e+/e² above round-off {worst:.3e}",
            tail.iter()
                .map(|&k| format!("{:.2e}", e[k + 1] / e[k]))
                .collect::<Vec<_>>()
        );
        assert!(worst > 0.0, "{key}: no step above round-off");
        let quadratic = worst;
        assert!(quadratic < 10.0, "{key}: quadratic constant {quadratic:e}");
    }
}

// ---------------------------------------------------------------------------
// 5: a user's own problem file

mod double_integrator {
    dmoc::problem! {
        /// A unit mass on a line pushed by a bounded force, with a speed limit
        /// between the nodes and a drag-like running cost on the speed.
        pub Sled {
            params { m = 1.0, f_max = 10.0, v_max = 0.6, c = 0.1 }
            coords { x }
            controls { f }
            lagrangian { 0.5 * m * qd.x * qd.x }
            forces { x: u.f }
            cost { u.f * u.f }
            midpoint_cost { c * qd.x * qd.x }
            constraints { -f_max <= u.f <= f_max }
            midpoint_constraints { -v_max <= qd.x <= v_max }
        }
    }
}

use double_integrator::Sled;

/// From rest at 0 to rest at `distance` in `duration`.
fn sled_spec(nodes: usize, duration: f64, distance: f64) -> Spec {
    Spec {
        nodes,
        duration,
        free_time: None,
        start_q: vec![0.0],
        start_qdot: vec![0.0],
        end_q: vec![Some(distance)],
        end_qdot: vec![Some(0.0)],
        end_outputs: Vec::new(),
        fixed_controls: vec![None],
        units: None,
    }
}

const SLED: Mechanics = Mechanics {
    dl_dq: |_, _| vec![0.0],
    dl_dv: |_, v| vec![v[0]],
    force: |_, u| vec![u[0]],
};

#[test]
fn a_problem_file_of_ones_own_with_midpoint_cost_and_speed_limit_is_solved() {
    let (v_max, c) = (0.6, 0.1);
    let sys = Sled::with_params(&[("v_max".into(), v_max), ("c".into(), c)]).expect("sled");
    let spec = sled_spec(41, 2.0, 1.0);
    let r = solve_naive(&sys, &spec);
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert_boundary_data(&r, &spec);
    let speeds: Vec<f64> = r.q.windows(2).map(|w| (w[1][0] - w[0][0]) / r.h).collect();
    let peak = speeds.iter().copied().fold(0.0, f64::max);
    let on_limit = speeds.iter().filter(|v| **v >= v_max - 1e-7).count();
    for (k, v) in speeds.iter().enumerate() {
        assert!(v.abs() <= v_max + 1e-9, "interval {k}: speed {v}");
    }
    // Without the limit the rest-to-rest optimum peaks at 1.5 D/T = 0.75.
    assert!(on_limit > 0, "the speed limit is not active (peak {peak})");
    let res = SLED.del_residual(&r, &spec.start_q, &spec.start_qdot, true);
    // C_d = h Σ w_k f_k² + h Σ c v̄_k².
    let cost = trapezoidal_cost(&r) + r.h * speeds.iter().map(|v| c * v * v).sum::<f64>();
    println!(
        "sled: {} iterations, cost {:.12} (recomputed {cost:.12}), peak speed {peak:.12}, {on_limit} of {} intervals on the limit, DEL residual {res:.2e}",
        r.iterations,
        r.cost,
        speeds.len()
    );
    assert!(res <= 1e-9);
    assert!(rel(cost, r.cost) < 1e-12);

    // Without the drag term the continuous optimum is known: accelerate with
    // a linear force to v_max at t1 = 3 (v_max T − D)/(2 v_max), cruise,
    // decelerate symmetrically: ∫ f² = 8 v_max² / (3 t1) = 1.92.
    let sys0 = Sled::with_params(&[("v_max".into(), v_max), ("c".into(), 0.0)]).expect("sled");
    let t1 = 3.0 * (v_max * 2.0 - 1.0) / (2.0 * v_max);
    let exact = 8.0 * v_max * v_max / (3.0 * t1);
    let mut errors = Vec::new();
    for nodes in [41, 81] {
        let r0 = solve_naive(&sys0, &sled_spec(nodes, 2.0, 1.0));
        assert_eq!(r0.status, Status::Optimal, "{}", r0.message);
        println!(
            "sled without drag, N = {nodes}: cost {:.10}, continuous optimum {exact:.10}, relative error {:.3e}",
            r0.cost,
            rel(r0.cost, exact)
        );
        errors.push(rel(r0.cost, exact));
    }
    assert!(errors[1] < 0.02 && errors[1] < errors[0]);
}

#[test]
fn an_unreachable_target_is_locally_infeasible() {
    // From rest, |f| ≤ f_max: the discrete velocities v_k = (q_{k+1} − q_k)/h
    // obey m v_0 = (h/4)(f_0 + f_1) by (A14) and m (v_k − v_{k−1}) =
    // (h/4)(f_{k−1} + 2 f_k + f_{k+1}) by (A13), so |v_k| ≤ (k + ½) h f_max/m and
    // |q_{N−1} − q_0| ≤ h Σ_{k<N−1} |v_k| ≤ f_max T² / (2m) = 0.2 for
    // f_max = 0.1, T = 2: the target 1 cannot be reached at any N.
    let sys = Sled::with_params(&[("f_max".into(), 0.1), ("v_max".into(), 10.0)]).expect("sled");
    let spec = sled_spec(21, 2.0, 1.0);
    let r = solve_naive(&sys, &spec);
    println!(
        "unreachable sled: {} after {} iterations, primal infeasibility {:.3e}: {}",
        r.status, r.iterations, r.primal_infeasibility, r.message
    );
    assert_eq!(r.status, Status::LocallyInfeasible, "{}", r.message);
    assert!(r.primal_infeasibility > 1e-3);
}

#[test]
fn a_pendulum_too_weak_to_swing_up_is_locally_infeasible() {
    // The pendulum with tau_max = 0.01 cannot swing up in 5 s either: the work
    // ∫ τ θ̇ dt ≤ τ_max ∫ |θ̇| dt stays far below the 2 m g l = 19.6 J needed.
    let (_, inst) = shipped("pendulum");
    let weak =
        dmoc::problems::Pendulum::with_params(&[("tau_max".into(), 0.01)]).expect("pendulum");
    let r = solve_naive(&weak, &inst.spec);
    println!(
        "pendulum with tau_max = 0.01: {} after {} iterations, primal infeasibility {:.3e}: {}",
        r.status, r.iterations, r.primal_infeasibility, r.message
    );
    assert_eq!(r.status, Status::LocallyInfeasible, "{}", r.message);
}

// ---------------------------------------------------------------------------
// 6: bad instances

#[test]
fn bad_instances_are_errors_naming_the_problem_and_the_key() {
    // A start outside the track: parses, but the transcription refuses it.
    let entry = registry::find("cartpole").unwrap();
    let text = entry.default_instance.replace(
        "q = { x = 0.0, theta = 0.0 }",
        "q = { x = 3.0, theta = 0.0 }",
    );
    assert_ne!(
        text, entry.default_instance,
        "the default instance changed shape"
    );
    let inst = instance::parse(&text, entry.info, "off_track.toml").expect("parses");
    let sys = entry.build(&inst.params).unwrap();
    let e = ocp::solve(
        sys.as_ref(),
        &inst.spec,
        &inst.settings,
        &StartPoint::Guess(Guess::Linear),
    )
    .expect_err("a start off the track");
    let msg = e.to_string();
    println!("off the track: {msg}");
    assert!(matches!(e, OcpError::Transcription(_)), "{e:?}");
    assert!(
        msg.contains("CartPole") && msg.contains("`x`") && msg.contains('3'),
        "{msg}"
    );

    // An unknown output in an instance file.
    let entry = registry::find("pendulum").unwrap();
    let text = format!("{}\nnose = [0.0, 1.0]\n", entry.default_instance);
    let e = instance::parse(&text, entry.info, "pendulum_nose.toml").expect_err("unknown output");
    let msg = e.to_string();
    println!("unknown output in a file: {msg}");
    assert!(
        msg.contains("pendulum_nose.toml") && msg.contains("[end] nose"),
        "{msg}"
    );
    assert!(msg.contains("tip"), "the known outputs are listed: {msg}");

    // An unknown output in a spec built in code.
    let (sys, inst) = shipped("pendulum");
    let spec = Spec {
        end_q: vec![None],
        end_outputs: vec![("nose".into(), vec![0.0, 1.0])],
        ..inst.spec.clone()
    };
    let e = ocp::solve(
        sys.as_ref(),
        &spec,
        &Settings::default(),
        &StartPoint::Guess(Guess::Linear),
    )
    .expect_err("unknown output");
    let msg = e.to_string();
    println!("unknown output in a spec: {msg}");
    assert!(msg.contains("Pendulum") && msg.contains("`nose`"), "{msg}");

    // The output by its right name but the wrong length.
    let spec = Spec {
        end_q: vec![None],
        end_outputs: vec![("tip".into(), vec![0.0, 1.0, 2.0])],
        ..inst.spec.clone()
    };
    let msg = Dmoc::new(sys.as_ref(), spec)
        .expect_err("wrong length")
        .to_string();
    println!("wrong output length: {msg}");
    assert!(msg.contains("`tip`"), "{msg}");
}

// ---------------------------------------------------------------------------
// 7. a generic multistart finds what neither shaped guess reaches

#[test]
fn a_generic_multistart_finds_a_double_pendulum_optimum_that_neither_shaped_guess_reaches() {
    let (sys, inst) = shipped("double_pendulum");
    let nlp = Dmoc::new(sys.as_ref(), inst.spec.clone()).unwrap();
    let starts = multistart::generic_starts(&nlp, Guess::Linear, 12);
    let names: Vec<&str> = starts.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(&names[..3], &["linear", "quadratic", "random-1"]);
    assert_eq!(names[11], "random-10");
    let a = multistart::solve(sys.as_ref(), &inst.spec, &inst.settings, &starts).unwrap();
    let b = multistart::solve(sys.as_ref(), &inst.spec, &inst.settings, &starts).unwrap();
    for ((ra, rb), s) in a.runs.iter().zip(&b.runs).zip(&starts) {
        assert_eq!(
            (ra.status, ra.objective),
            (rb.status, rb.objective),
            "the same on every run"
        );
        // The starts share one KKT analysis; each solves bit for bit as alone.
        let alone = ocp::solve(sys.as_ref(), &inst.spec, &inst.settings, &s.start).unwrap();
        assert_eq!(
            (ra.status, ra.objective.to_bits(), ra.iterations),
            (alone.status, alone.objective.to_bits(), alone.iterations),
            "{} in the multistart and alone",
            s.name
        );
    }
    let best = a.best_result().expect("an optimum");
    let shaped = a.runs[..2]
        .iter()
        .filter(|r| r.status == Status::Optimal)
        .fold(f64::INFINITY, |m, r| m.min(r.objective));
    println!(
        "double pendulum: best {:.10} from {} (shaped best {shaped:.10}), reached by {} of 12",
        best.objective,
        a.runs[a.best.unwrap()].name,
        a.reached_best()
    );
    assert_eq!(best.status, Status::Optimal);
    assert!(a.runs[a.best.unwrap()].name.starts_with("random-"));
    // Linear 73.77, quadratic 64.06; a random start reaches 63.90.
    assert!(
        best.objective < shaped * (1.0 - 1e-3),
        "{} vs {shaped}",
        best.objective
    );
    assert_boundary_data(best, &inst.spec);
    // The distinct optima, cheapest first, the best among them first; every
    // optimal start reached one of them, the earliest start stands for each.
    let distinct = a.distinct_optima(usize::MAX);
    assert!(multistart::same_optimum(
        a.runs[distinct[0]].objective,
        best.objective
    ));
    let objective = |i: usize| a.runs[i].objective;
    assert!(
        distinct
            .windows(2)
            .all(|w| objective(w[0]) < objective(w[1]))
    );
    assert!(
        distinct
            .windows(2)
            .all(|w| !multistart::same_optimum(objective(w[0]), objective(w[1])))
    );
    for (i, r) in a.runs.iter().enumerate() {
        if r.status == Status::Optimal {
            let d = distinct
                .iter()
                .find(|&&d| multistart::same_optimum(objective(d), r.objective))
                .expect("every optimum is listed");
            assert!(*d <= i, "{} stands for {}", a.runs[*d].name, r.name);
        }
    }
    assert_eq!(a.distinct_optima(2), distinct[..2.min(distinct.len())]);
    println!("{} distinct optima of 12 starts", distinct.len());
    assert!(distinct.len() >= 3, "{distinct:?}");
}

#[test]
fn a_continuation_in_n_stays_on_its_branches_whose_costs_converge_at_second_order() {
    use dmoc::continuation;
    use dmoc::multistart;
    // Four starts at N = 40, the distinct optima refined at 80, 160 and 320.
    let (sys, inst) = shipped("pendulum");
    let spec = Spec {
        nodes: 320,
        ..inst.spec.clone()
    };
    let c = continuation::solve(sys.as_ref(), &spec, &inst.settings, 40, |nlp| {
        multistart::generic_starts(nlp, Guess::Linear, 4)
    })
    .unwrap();
    let nodes: Vec<(usize, bool)> = c.levels.iter().map(|l| (l.nodes, l.refined)).collect();
    assert_eq!(nodes, [(40, false), (80, true), (160, true), (320, true)]);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    // Each branch by the name of its coarse start: its cost on every grid.
    for name in ["linear", "quadratic"] {
        let costs: Vec<f64> = c
            .levels
            .iter()
            .map(|l| {
                let key = if l.nodes == 40 {
                    name.to_string()
                } else {
                    format!("{name} (N = 40)")
                };
                let run = l.runs.iter().find(|r| r.name == key).expect("the branch");
                assert_eq!(run.status, Status::Optimal, "{key} at N = {}", l.nodes);
                // A refinement starts next to its branch's optimum.
                if l.nodes > 40 {
                    assert!(run.iterations <= 10, "{key}: {} it", run.iterations);
                }
                run.objective
            })
            .collect();
        // The midpoint rule's cost error is O(h²): halving h divides the
        // change of the cost by four — unless a refinement left its branch.
        let diff: Vec<f64> = costs.windows(2).map(|w| w[0] - w[1]).collect();
        println!(
            "{name}: costs {costs:?}, ratios {:?}",
            [diff[0] / diff[1], diff[1] / diff[2]]
        );
        for r in [diff[0] / diff[1], diff[1] / diff[2]] {
            assert!((3.5..4.7).contains(&r), "{name}: ratio {r} of {diff:?}");
        }
    }
    // The answer is the optimum a plain solve at N = 320 reaches from the
    // quadratic guess (the cheaper branch), to the solver's tolerance.
    let best = c.last.best_result().expect("an optimum");
    let plain = ocp::solve(
        sys.as_ref(),
        &spec,
        &inst.settings,
        &StartPoint::Guess(Guess::Quadratic),
    )
    .unwrap();
    assert_eq!(plain.status, Status::Optimal);
    assert!(
        (best.objective - plain.objective).abs() <= 1e-7 * plain.objective,
        "{} vs {}",
        best.objective,
        plain.objective
    );
    assert_boundary_data(best, &spec);
}

#[test]
fn a_refinement_start_is_the_coarse_optimum_resampled_with_its_multipliers() {
    use dmoc::continuation;
    let (sys, inst) = shipped("cartpole");
    let coarse_spec = Spec {
        nodes: 21,
        ..inst.spec.clone()
    };
    let coarse = ocp::solve(
        sys.as_ref(),
        &coarse_spec,
        &inst.settings,
        &StartPoint::Guess(Guess::Linear),
    )
    .unwrap();
    assert_eq!(coarse.status, Status::Optimal);
    let coarse_layout = Dmoc::new(sys.as_ref(), coarse_spec.clone())
        .unwrap()
        .layout()
        .clone();
    let fine_spec = Spec {
        nodes: 41,
        ..inst.spec.clone()
    };
    let fine = Dmoc::new(sys.as_ref(), fine_spec).unwrap();
    let start = continuation::refinement_start(&fine, &coarse_layout, "c", &coarse);
    let StartPoint::Point(p) = &start.start else {
        panic!("a refinement starts from a point")
    };
    // Against this file's own resampling (linear interpolation in time).
    let reference = resample(&coarse, &fine);
    let gap =
        p.x.iter()
            .zip(&reference.x)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(gap <= 1e-12, "resampled points differ by {gap}");
    // Every other fine node is a coarse node.
    let l = fine.layout();
    for k in 0..21 {
        for (a, b) in p.x[l.q(2 * k)].iter().zip(&coarse.q[k]) {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "node {k}: {a} vs {b}"
            );
        }
    }
    let lambda = p.lambda.as_ref().expect("multipliers carried");
    assert_eq!(lambda.len(), l.num_constraints());
    assert!(lambda.iter().all(|v| v.is_finite()) && lambda.iter().any(|v| *v != 0.0));
}

#[test]
fn a_continuation_without_a_coarse_optimum_solves_its_starts_on_the_fine_grid_and_says_so() {
    use dmoc::continuation;
    use dmoc::multistart;
    // Two iterations are too few for any start: nothing to refine.
    let (sys, inst) = shipped("pendulum");
    let spec = Spec {
        nodes: 120,
        ..inst.spec.clone()
    };
    let settings = Settings {
        max_iterations: 2,
        ..inst.settings.clone()
    };
    let c = continuation::solve(sys.as_ref(), &spec, &settings, 30, |nlp| {
        multistart::generic_starts(nlp, Guess::Linear, 2)
    })
    .unwrap();
    let nodes: Vec<(usize, bool)> = c.levels.iter().map(|l| (l.nodes, l.refined)).collect();
    assert_eq!(nodes, [(30, false), (120, false)]);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(
        c.warnings[0]
            .contains("no solve on the grid of N = 30 was optimal, so nothing was refined further"),
        "{}",
        c.warnings[0]
    );
    assert!(c.last.best.is_none());
    for r in c.last.results.iter().flatten() {
        assert_eq!(r.status, Status::IterationLimit);
        assert_eq!(
            r.t.len(),
            120,
            "the fallback solves on the problem's own grid"
        );
    }
    // A coarse grid as fine as the problem's is refused, naming both.
    let err = continuation::solve(sys.as_ref(), &spec, &settings, 120, |nlp| {
        multistart::generic_starts(nlp, Guess::Linear, 1)
    })
    .unwrap_err();
    assert!(matches!(err, OcpError::Continuation(_)), "{err}");
    assert!(err.to_string().contains("N = 120; got 120"), "{err}");
}

#[test]
fn a_grid_where_every_refinement_ends_solves_its_own_starts_and_refines_on_from_them() {
    use dmoc::continuation;
    use dmoc::multistart;
    use std::sync::atomic::{AtomicUsize, Ordering};
    // The refinements to N = 60 start far off (every variable times 1e3):
    // none converges within the refinement's limit, as from the optima of a
    // coarse grid that are its artefacts. The starts are then solved at 60
    // and their optima refined to 120 as usual.
    let (sys, inst) = shipped("pendulum");
    let spec = Spec {
        nodes: 120,
        ..inst.spec.clone()
    };
    let spoiled = AtomicUsize::new(0);
    let c = continuation::solve_with(
        sys.as_ref(),
        &spec,
        &inst.settings,
        30,
        |nlp| Ok::<_, OcpError>(multistart::generic_starts(nlp, Guess::Linear, 2)),
        |fine, layout, name, coarse| {
            let mut s = continuation::refinement_start(fine, layout, name, coarse);
            if fine.layout().nodes == 60
                && spoiled.load(Ordering::SeqCst) < 2
                && let StartPoint::Point(p) = &mut s.start
            {
                spoiled.fetch_add(1, Ordering::SeqCst);
                p.x.iter_mut().for_each(|v| *v *= 1e3);
                p.lambda = None;
            }
            Ok(s)
        },
        None,
    )
    .unwrap();
    let nodes: Vec<(usize, bool)> = c.levels.iter().map(|l| (l.nodes, l.refined)).collect();
    println!("{nodes:?}; {:?}", c.warnings);
    assert_eq!(nodes, [(30, false), (60, true), (60, false), (120, true)]);
    assert!(
        c.levels[1].runs.iter().all(|r| r.status != Status::Optimal),
        "{:?}",
        c.levels[1].runs
    );
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(
        c.warnings[0].contains("no refinement converged at N = 60"),
        "{:?}",
        c.warnings
    );
    let best = c.last.best_result().expect("an optimum at N = 120");
    assert_eq!(best.status, Status::Optimal);
    assert_eq!(best.t.len(), 120);
    assert!(c.last.runs.iter().all(|r| r.name.ends_with("(N = 60)")));
    // The same optimum as the continuation without the spoiled refinements.
    let plain = continuation::solve(sys.as_ref(), &spec, &inst.settings, 30, |nlp| {
        multistart::generic_starts(nlp, Guess::Linear, 2)
    })
    .unwrap();
    let reference = plain.last.best_result().expect("an optimum");
    assert!(
        rel(best.objective, reference.objective) < 1e-6,
        "{} vs {}",
        best.objective,
        reference.objective
    );
}

/// The cart-pole stated in other units (`[units]` in its instance file)
/// reaches the optimum it reaches as stated, reported in its own units: the
/// units change what the solver works in, not the answer.
#[test]
fn the_cart_pole_in_other_units_reaches_the_same_optimum_in_its_own_units() {
    let entry = registry::find("cartpole").unwrap();
    let (sys, plain) = shipped("cartpole");
    let text = format!(
        "{}\n[units]\ntime = 0.25\nenergy = 8.0\nobjective = 64.0\ncoordinates = {{ x = 0.5 }}\ncontrols = [16.0]\n",
        entry.default_instance
    );
    let inst = instance::parse(&text, entry.info, "cartpole in units").unwrap();
    assert!(inst.spec.units.is_some());
    let a = solve_naive(sys.as_ref(), &plain.spec);
    let b = solve_naive(sys.as_ref(), &inst.spec);
    println!(
        "cart-pole: {} iterations as stated, {} in units; objectives {:.12} and {:.12}",
        a.iterations, b.iterations, a.objective, b.objective
    );
    assert_eq!(b.status, Status::Optimal, "{}", b.message);
    assert!((a.objective - b.objective).abs() <= 1e-8 * a.objective);
    assert_boundary_data(&b, &inst.spec);
    for (qa, qb) in a.q.iter().zip(&b.q) {
        for (x, y) in qa.iter().zip(qb) {
            assert!((x - y).abs() <= 1e-6, "{qa:?} {qb:?}");
        }
    }
    // The violation is the transcription's own at the reported point.
    assert!(b.primal_infeasibility <= 1e-8, "{}", b.primal_infeasibility);
}

/// The cart-pole swing-up with every length × `l`, mass × `m` and duration
/// × `s`: the same problem in other units, every force × `m l / s²`, its
/// optimum `∫u² dt` × `m² l² / s³`.
fn cartpole_in_other_units(l: f64, m: f64, s: f64) -> String {
    let f = m * l / (s * s);
    format!(
        "[params]\nmc = {mc}\nmp = {mp}\nl = {pole}\ng = {g}\nu_max = {u}\ntrack = {track}\n\
         [time]\nduration = {t}\nnodes = 50\n\
         [start]\nq = {{ x = 0.0, theta = 0.0 }}\nqdot = {{ x = 0.0, theta = 0.0 }}\n\
         [end]\nq = {{ x = {x}, theta = 3.141592653589793 }}\nqdot = {{ x = 0.0, theta = 0.0 }}\n",
        mc = m,
        mp = 0.3 * m,
        pole = 0.5 * l,
        g = 9.81 * l / (s * s),
        u = 20.0 * f,
        track = 2.0 * l,
        t = 2.0 * s,
        x = l,
    )
}

/// The shipped problem files in their default instances are of ordinary
/// size: the characteristic-units rule leaves every one as stated.
#[test]
fn every_shipped_default_instance_is_solved_as_stated() {
    for entry in registry::registry() {
        let (sys, inst) = shipped(entry.key);
        assert_eq!(
            characteristic_units(sys.as_ref(), &inst.spec),
            None,
            "{}",
            entry.key
        );
    }
}

/// The cart-pole in milliseconds, kilometres, megagrams, … ends at the
/// iteration limit, in a numerical error or at another optimum as stated
/// (BENCHMARKS.md, "Characteristic units of any problem file"); in its
/// characteristic units every variant takes about the reference's
/// iterations to the reference's optimum, rescaled, and its trajectory.
#[test]
fn the_cart_pole_far_from_ordinary_size_is_solved_in_characteristic_units_to_the_same_optimum() {
    let entry = registry::find("cartpole").unwrap();
    let (sys, plain) = shipped("cartpole");
    let a = solve_naive(sys.as_ref(), &plain.spec);
    assert_eq!(a.status, Status::Optimal, "{}", a.message);
    let p2 = |e: i32| 2f64.powi(e);
    // (lengths, masses, time) and the units the rule gives: time, energy,
    // objective, x, force.
    let cases = [
        ((1.0, 1.0, 1e-3), [p2(-9), p2(18), p2(27), 1.0, p2(18)]),
        ((1.0, 1.0, 1e3), [p2(11), p2(-22), p2(-33), 1.0, p2(-22)]),
        ((1e-3, 1.0, 1.0), [1.0, p2(-20), p2(-19), p2(-10), p2(-10)]),
        ((1e5, 1.0, 1.0), [1.0, p2(34), p2(35), p2(17), p2(17)]),
        ((1.0, 1e6, 1.0), [1.0, p2(20), p2(41), 1.0, p2(20)]),
    ];
    for ((l, m, s), [time, energy, objective, x, force]) in cases {
        let label = format!("cart-pole, lengths × {l}, masses × {m}, time × {s}");
        let text = cartpole_in_other_units(l, m, s);
        let inst = instance::parse(&text, entry.info, &label).unwrap();
        let sys = entry.build(&inst.params).unwrap();
        let units = characteristic_units(sys.as_ref(), &inst.spec).expect("units");
        assert_eq!(
            (units.time, units.energy, units.objective),
            (time, energy, objective),
            "{label}"
        );
        assert_eq!(units.coordinates, [x, 1.0], "{label}");
        assert_eq!(units.controls, [force], "{label}");
        let mut spec = inst.spec.clone();
        spec.units = Some(units);
        let b = solve_naive(sys.as_ref(), &spec);
        println!(
            "{label}: {} after {} iterations in units ({:.12e})",
            b.status, b.iterations, b.objective
        );
        assert_eq!(b.status, Status::Optimal, "{label}: {}", b.message);
        assert!(
            b.iterations <= a.iterations + 3,
            "{label}: {}",
            b.iterations
        );
        let scale = m * m * l * l / (s * s * s);
        assert!(rel(b.objective, a.objective * scale) < 1e-8, "{label}");
        assert_boundary_data(&b, &spec);
        let force_scale = m * l / (s * s);
        for k in 0..a.q.len() {
            assert!(
                (b.q[k][0] / l - a.q[k][0]).abs() < 1e-6,
                "{label}: x at node {k}"
            );
            assert!(
                (b.q[k][1] - a.q[k][1]).abs() < 1e-6,
                "{label}: θ at node {k}"
            );
            assert!(
                (b.u[k][0] / force_scale - a.u[k][0]).abs() < 1e-5,
                "{label}: force at node {k}"
            );
        }
    }
}

/// The random starts of a generic multistart perturb each coordinate by up
/// to one of its units (1.5 with the half-amplitude term): in the
/// characteristic units of a cart-pole in kilometres, by metres, not by
/// the kilometre that would leave its 2 m track.
#[test]
fn generic_random_starts_perturb_in_the_coordinate_units() {
    let entry = registry::find("cartpole").unwrap();
    let text = cartpole_in_other_units(1e-3, 1.0, 1.0);
    let inst = instance::parse(&text, entry.info, "cart-pole in km").unwrap();
    let sys = entry.build(&inst.params).unwrap();
    let mut spec = inst.spec.clone();
    spec.units = characteristic_units(sys.as_ref(), &spec);
    let unit = spec.units.as_ref().expect("units").coordinates[0];
    assert_eq!(unit, 2f64.powi(-10));
    let nlp = Dmoc::new(sys.as_ref(), spec).unwrap();
    let line = nlp.guess(Guess::Linear, None);
    let starts = multistart::generic_starts(&nlp, Guess::Linear, 6);
    assert_eq!(starts.len(), 6);
    for s in &starts[2..] {
        let StartPoint::Point(p) = &s.start else {
            panic!("{} is not a point", s.name)
        };
        let moved = (0..nlp.layout().nodes)
            .map(|k| {
                let i = nlp.layout().q(k).start;
                (p.x[i] - line[i]).abs()
            })
            .fold(0.0, f64::max);
        assert!(
            moved > 0.05 * unit && moved <= 1.5 * unit,
            "{}: {moved}",
            s.name
        );
    }
}

/// The sled (a midpoint cost and a midpoint speed limit, rows the rule
/// gives units of their own) with lengths × `l`, masses × `m` and time × `s`:
/// in characteristic units it reaches the stated sled's optimum × `m² l² / s³`
/// with the speed limit active, its midpoint rows in `D/τ`.
#[test]
fn the_sled_far_from_ordinary_size_keeps_its_midpoint_rows_in_their_units() {
    let (v_max, c) = (0.6, 0.1);
    let sled = |l: f64, m: f64, s: f64| {
        Sled::with_params(&[
            ("m".into(), m),
            ("f_max".into(), 10.0 * m * l / (s * s)),
            ("v_max".into(), v_max * l / s),
            ("c".into(), c * m * m / (s * s)),
        ])
        .expect("sled")
    };
    let reference = solve_naive(&sled(1.0, 1.0, 1.0), &sled_spec(41, 2.0, 1.0));
    assert_eq!(reference.status, Status::Optimal, "{}", reference.message);
    for (l, m, s) in [(1e-4, 1.0, 1.0), (1.0, 1.0, 1e3), (1e3, 1e-3, 1e-2)] {
        let label = format!("sled, lengths × {l}, masses × {m}, time × {s}");
        let sys = sled(l, m, s);
        let mut spec = sled_spec(41, 2.0 * s, l);
        let units = characteristic_units(&sys, &spec).expect("units");
        let (d, tau) = (units.coordinates[0], units.time);
        assert_eq!(units.midpoint_constraints, [d / tau], "{label}");
        spec.units = Some(units);
        let r = solve_naive(&sys, &spec);
        println!(
            "{label}: {} after {} iterations in units (the stated sled: {}), cost {:.12e}",
            r.status, r.iterations, reference.iterations, r.cost
        );
        assert_eq!(r.status, Status::Optimal, "{label}: {}", r.message);
        assert!(
            rel(r.cost, reference.cost * m * m * l * l / (s * s * s)) < 1e-8,
            "{label}"
        );
        let peak =
            r.q.windows(2)
                .map(|w| (w[1][0] - w[0][0]) / r.h)
                .fold(0.0, f64::max);
        assert!(
            rel(peak, v_max * l / s) < 1e-7,
            "{label}: peak speed {peak}"
        );
    }
}

/// A prescribed output has a unit of its own: the pendulum a thousand times
/// smaller with its tip prescribed at the end (as stated it stops "optimal"
/// after 7 iterations at 2.2 times the optimum, whose objective of 1e-11
/// meets the absolute tolerances early) reaches the metre pendulum's
/// optimum × 10⁻¹² in characteristic units, its tip in `2^-10`.
#[test]
fn a_prescribed_output_is_solved_in_its_characteristic_unit() {
    let entry = registry::find("pendulum").unwrap();
    let (sin2, cos2) = 2f64.sin_cos();
    let text = |l: f64| {
        format!(
            "[params]\nl = {l}\ng = {g}\ntau_max = {t}\n[time]\nduration = 5.0\nnodes = 50\n\
             [start]\nq = {{ theta = 0.0 }}\nqdot = {{ theta = 0.0 }}\n\
             [end]\ntip = [{x}, {y}]\nqdot = {{ theta = 0.0 }}\n",
            g = 9.81 * l,
            t = 3.0 * l * l,
            x = l * sin2,
            y = -l * cos2,
        )
    };
    let solve = |l: f64| {
        let inst = instance::parse(&text(l), entry.info, "pendulum tip").unwrap();
        let sys = entry.build(&inst.params).unwrap();
        let mut spec = inst.spec.clone();
        spec.units = characteristic_units(sys.as_ref(), &spec);
        let units = spec.units.clone();
        (solve_naive(sys.as_ref(), &spec), units)
    };
    let (metre, units) = solve(1.0);
    assert_eq!(units, None);
    assert_eq!(metre.status, Status::Optimal, "{}", metre.message);
    let (milli, units) = solve(1e-3);
    let units = units.expect("units");
    assert_eq!(units.outputs, [("tip".to_string(), 2f64.powi(-10))]);
    println!(
        "pendulum tip: {:.12e} in {} iterations, a thousand times smaller {:.12e} in {}",
        metre.objective, metre.iterations, milli.objective, milli.iterations
    );
    assert_eq!(milli.status, Status::Optimal, "{}", milli.message);
    assert!(rel(milli.objective, 1e-12 * metre.objective) < 1e-8);
    let theta = |r: &OcpResult| r.q.last().unwrap()[0];
    assert!((theta(&milli) - theta(&metre)).abs() < 1e-7);
}

/// A free horizon in characteristic units: the cart-pole with `w_T = 10`
/// and `T ∈ [1, 4]` s, and the same two thousand times faster (`w_T` ×
/// 10¹², the bounds × 10⁻³; as stated it ends at the iteration limit,
/// infeasible), reach the same optimum, × 10⁹, and the same duration, × 10⁻³.
#[test]
fn a_free_horizon_far_from_ordinary_size_is_solved_in_characteristic_units() {
    let entry = registry::find("cartpole").unwrap();
    let solve = |s: f64| {
        let text = cartpole_in_other_units(1.0, 1.0, s).replace(
            "nodes = 50\n",
            &format!(
                "nodes = 50\nfree = true\ntime_weight = {}\nduration_bounds = [{}, {}]\n",
                10.0 / s.powi(4),
                s,
                4.0 * s
            ),
        );
        let inst = instance::parse(&text, entry.info, "time-free cart-pole").unwrap();
        assert!(inst.spec.free_time.is_some());
        let sys = entry.build(&inst.params).unwrap();
        let mut spec = inst.spec.clone();
        spec.units = characteristic_units(sys.as_ref(), &spec);
        let time_unit = spec.units.as_ref().map_or(1.0, |u| u.time);
        let r = solve_naive(sys.as_ref(), &spec);
        assert_eq!(r.status, Status::Optimal, "{}", r.message);
        (r, time_unit)
    };
    let (a, tau_a) = solve(1.0);
    let (b, tau_b) = solve(1e-3);
    println!(
        "time-free cart-pole: {:.10e} over {:.10} s ({} it); 2 ms: {:.10e} over {:.10e} s ({} it)",
        a.objective, a.duration, a.iterations, b.objective, b.duration, b.iterations
    );
    assert_eq!((tau_a, tau_b), (1.0, 2f64.powi(-9)));
    assert!(rel(b.objective, 1e9 * a.objective) < 1e-8);
    assert!(rel(b.duration, 1e-3 * a.duration) < 1e-7);
}

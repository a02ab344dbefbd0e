//! Integration tests of the sparse SQP solver (`dmoc::sqp`) on
//! Hock–Schittkowski problems (`hs/mod.rs`, sources and deviations there).
//!
//! 1. the problem definitions themselves: `f(x*) = f*` and `x*` feasible,
//!    independent of the solver;
//! 2. every problem from its standard start reaches `Optimal` with
//!    `|f − f*| ≤ 1e-6 max(1, |f*|)`; where a problem has several local
//!    minima only the published one counts (HS002: the book's `f* = 0.0504`,
//!    not the local minimum 4.9412 at `(−1.221, 1.5)`); HS009 and HS108 have
//!    families of minimizers with one value, so `f*` decides; the returned
//!    multipliers satisfy the KKT conditions in the problem's own units, also
//!    when the solver's gradient scaling is active; HS013 (no KKT point at its
//!    minimizer) only has to stop;
//! 3. infeasible problems end as `LocallyInfeasible`, in bounded iterations;
//! 4. the KKT error converges superlinearly (HS071, HS100, HS065);
//! 5. a warm start from a solution terminates at once, at the same point, and
//!    from a perturbed solution converges faster than a cold start;
//! 6. determinism: same input, same bits (also through a reused `Solver`);
//! 7. limits and invalid input: iteration and time limits, a tolerance below
//!    round-off, NaN or wrong-length
//!    starts, inconsistent bounds, a start that cannot be evaluated;
//! 8. the verbose log runs;
//! 9. a nonsingular KKT system is solved without regularization bias.
//!
//! Run with `cargo test --release --test integration solver:: -- --nocapture --test-threads=1`
//! to see the tables.

mod hs;

use dmoc::in_units::{InUnits, NlpUnits};
use dmoc::nlp::dense::{DenseNlp, DenseProblem};
use dmoc::nlp::{Bounds, EvalError, Nlp, Request};
use dmoc::sqp::{Settings, SolveResult, Solver, SqpError, Start, Status, StepKind, solve};
use dmoc::{Dual, Real};

use hs::Case;

/// `|f − f*| ≤ F_TOL · max(1, |f*|)`.
const F_TOL: f64 = 1e-6;

fn eval_fc(nlp: &mut dyn Nlp, x: &[f64]) -> (f64, Vec<f64>) {
    let mut f = 0.0;
    let mut c = vec![0.0; nlp.num_constraints()];
    nlp.eval(
        x,
        Request {
            objective: Some(&mut f),
            constraints: Some(&mut c),
            ..Default::default()
        },
    )
    .expect("evaluation at a test point");
    (f, c)
}

/// `‖c − proj(c)‖∞` and the bound violation of `x`, unscaled.
fn violation(nlp: &mut dyn Nlp, x: &[f64]) -> f64 {
    let b = nlp.bounds();
    let (_, c) = eval_fc(nlp, x);
    let cv = c
        .iter()
        .enumerate()
        .map(|(i, &v)| (b.c_lo[i] - v).max(v - b.c_hi[i]).max(0.0))
        .fold(0.0f64, f64::max);
    let xv = x
        .iter()
        .enumerate()
        .map(|(j, &v)| (b.x_lo[j] - v).max(v - b.x_hi[j]).max(0.0))
        .fold(0.0f64, f64::max);
    cv.max(xv)
}

fn f_error(f: f64, f_star: f64) -> f64 {
    (f - f_star).abs() / f_star.abs().max(1.0)
}

fn solve_case(case: &Case, settings: &Settings) -> Result<SolveResult, SqpError> {
    let mut nlp = (case.nlp)();
    solve(nlp.as_mut(), &Start::cold(case.x0.clone()), settings)
}

fn find(name: &str) -> Case {
    hs::hock_schittkowski()
        .into_iter()
        .chain(hs::extra())
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no problem {name}"))
}

// ---------------------------------------------------------------------------
// 1. The definitions
// ---------------------------------------------------------------------------

#[test]
fn published_solutions_satisfy_the_transcribed_problems() {
    let mut cases = hs::hock_schittkowski();
    cases.push(hs::hs013());
    cases.extend(hs::extra());
    let mut failures = Vec::new();
    eprintln!(
        "{:<6} {:>16} {:>16} {:>10} {:>10}",
        "prob", "f(x*)", "f*", "rel err", "viol(x*)"
    );
    for case in &cases {
        let mut nlp = (case.nlp)();
        assert_eq!(nlp.num_variables(), case.n, "{}: n", case.name);
        assert_eq!(case.x0.len(), case.n, "{}: start length", case.name);
        let b = nlp.bounds();
        assert!(
            b.x_lo.iter().zip(&b.x_hi).all(|(l, h)| l <= h),
            "{}: variable bounds",
            case.name
        );
        let Some(x_star) = &case.x_star else { continue };
        let (f, _) = eval_fc(nlp.as_mut(), x_star);
        let err = f_error(f, case.f_star);
        let viol = violation(nlp.as_mut(), x_star);
        eprintln!(
            "{:<6} {:>16.10} {:>16.10} {:>10.2e} {:>10.2e}",
            case.name, f, case.f_star, err, viol
        );
        if err > 1e-8 {
            failures.push(format!(
                "{}: f(x*) = {f} but f* = {}",
                case.name, case.f_star
            ));
        }
        if viol > case.x_star_tol {
            failures.push(format!(
                "{}: x* violates the constraints by {viol:e}",
                case.name
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

// ---------------------------------------------------------------------------
// 2. Every problem solved from its standard start
// ---------------------------------------------------------------------------

#[test]
fn hock_schittkowski_problems_reach_the_published_optimum() {
    let settings = Settings::default();
    let mut failures = Vec::new();
    eprintln!(
        "\n{:<6} {:<18} {:>5} {:>18} {:>18} {:>9} {:>9} {:>9}  note",
        "prob", "status", "iter", "f", "f*", "|f-f*|", "viol", "|x-x*|"
    );
    for case in hs::hock_schittkowski().into_iter().chain(hs::extra()) {
        let r = match solve_case(&case, &settings) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{:<6} error: {e}", case.name);
                failures.push(format!("{}: {e}", case.name));
                continue;
            }
        };
        let err = f_error(r.objective, case.f_star);
        let mut nlp = (case.nlp)();
        let viol = violation(nlp.as_mut(), &r.x);
        let dx = case
            .x_star
            .as_ref()
            .map(|xs| {
                xs.iter()
                    .zip(&r.x)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0f64, f64::max)
            })
            .unwrap_or(f64::NAN);
        eprintln!(
            "{:<6} {:<18} {:>5} {:>18.10e} {:>18.10e} {:>9.1e} {:>9.1e} {:>9.1e}  {}",
            case.name,
            r.status.as_str(),
            r.iterations,
            r.objective,
            case.f_star,
            err,
            viol,
            dx,
            case.note
        );
        let local = case
            .local_optima
            .iter()
            .any(|&f| f_error(r.objective, f) <= F_TOL);
        if r.status != Status::Optimal || (err > F_TOL && !local) {
            failures.push(format!(
                "{}: {} after {} iterations, f = {:.10e} (f* = {:.10e}): {}",
                case.name, r.status, r.iterations, r.objective, case.f_star, r.message
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// HS013's minimizer is not a KKT point: the solver cannot certify it, but it
/// must stop (no hang, no panic) within its iteration limit.
#[test]
fn degenerate_hs013_terminates() {
    let case = hs::hs013();
    let r = solve_case(&case, &Settings::default()).expect("solve");
    let dx = (r.x[0] - 1.0).abs().max(r.x[1].abs());
    eprintln!(
        "HS013: {} after {} iterations, f = {:.10e}, |x - x*| = {dx:.2e}, KKT error {:.2e}: {}",
        r.status, r.iterations, r.objective, r.kkt_error, r.message
    );
    assert!(r.iterations <= Settings::default().max_iterations);
    if r.status == Status::Optimal {
        assert!(
            f_error(r.objective, case.f_star) <= 1e-4,
            "HS013 declared optimal away from x*"
        );
    }
}

/// `‖∇f + Jᵀλ + z‖∞` at the result, in the problem's own units, and the
/// worst sign or complementarity violation of the multipliers.
fn kkt_residuals(nlp: &mut dyn Nlp, r: &SolveResult) -> (f64, f64) {
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let st = nlp.structure();
    let b = nlp.bounds();
    let mut g = vec![0.0; n];
    let mut jac = vec![0.0; st.jacobian_len()];
    let mut c = vec![0.0; m];
    nlp.eval(
        &r.x,
        Request {
            gradient: Some(&mut g),
            jacobian: Some(&mut jac),
            constraints: Some(&mut c),
            ..Default::default()
        },
    )
    .expect("derivatives at the result");
    let mut res = g.clone();
    let mut k = 0;
    for blk in &st.jacobian {
        for row in 0..blk.rows {
            for &col in &blk.cols {
                res[col] += jac[k] * r.lambda[blk.row0 + row];
                k += 1;
            }
        }
    }
    for (rj, zj) in res.iter_mut().zip(&r.z) {
        *rj += zj;
    }
    let stationarity = res.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // λ ≤ 0 only where c sits at c_lo, λ ≥ 0 only at c_hi; the same for z and x.
    let sign = |mult: f64, v: f64, lo: f64, hi: f64| -> f64 {
        if lo == hi {
            0.0
        } else if mult < 0.0 {
            -mult * if lo.is_finite() { (v - lo).abs() } else { 1.0 }
        } else {
            mult * if hi.is_finite() { (hi - v).abs() } else { 1.0 }
        }
    };
    let mut compl = 0.0f64;
    for (i, &ci) in c.iter().enumerate() {
        compl = compl.max(sign(r.lambda[i], ci, b.c_lo[i], b.c_hi[i]));
    }
    for j in 0..n {
        compl = compl.max(sign(r.z[j], r.x[j], b.x_lo[j], b.x_hi[j]));
    }
    (stationarity, compl)
}

/// The returned multipliers are those of the problem as posed (the solver's
/// internal scaling undone): stationarity and complementarity hold in the
/// problem's units wherever the solver says `Optimal`.
#[test]
fn returned_multipliers_satisfy_the_kkt_conditions_of_the_problem() {
    let settings = Settings::default();
    let mut failures = Vec::new();
    eprintln!("\n{:<6} {:>12} {:>12}", "prob", "|∇L|∞", "compl");
    for case in hs::hock_schittkowski().into_iter().chain(hs::extra()) {
        let Ok(r) = solve_case(&case, &settings) else {
            continue;
        };
        if r.status != Status::Optimal {
            continue;
        }
        let mut nlp = (case.nlp)();
        let (st, compl) = kkt_residuals(nlp.as_mut(), &r);
        let scale = 1.0
            + r.lambda
                .iter()
                .chain(&r.z)
                .fold(0.0f64, |a, v| a.max(v.abs()));
        eprintln!("{:<6} {st:>12.3e} {compl:>12.3e}", case.name);
        if st > settings.dual_tol * scale || compl > 1e-6 * scale {
            failures.push(format!(
                "{}: |∇f + Jᵀλ + z|∞ = {st:.3e}, complementarity {compl:.3e}",
                case.name
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// HS071 with objective and constraints multiplied by 1000, so that the
/// gradient-based scaling (max gradient 100) is active: the same x, the
/// same λ (both sides scaled alike), bound multipliers × 1000.
struct Scaled1000;

impl DenseProblem<4> for Scaled1000 {
    fn num_constraints(&self) -> usize {
        DenseProblem::<4>::num_constraints(&hs::Hs071)
    }
    fn objective<D: Dual>(&self, x: &[Real<D>; 4]) -> Real<D> {
        hs::Hs071.objective(x) * 1000.0
    }
    fn constraints<D: Dual>(&self, x: &[Real<D>; 4], c: &mut [Real<D>]) {
        hs::Hs071.constraints(x, c);
        for v in c.iter_mut() {
            *v *= 1000.0;
        }
    }
    fn bounds(&self) -> Bounds {
        let mut b = DenseProblem::<4>::bounds(&hs::Hs071);
        for v in b.c_lo.iter_mut().chain(b.c_hi.iter_mut()) {
            *v *= 1000.0;
        }
        b
    }
}

#[test]
fn scaling_is_undone_on_the_multipliers() {
    let case = find("HS071");
    let plain = solve_case(&case, &Settings::default()).expect("solve");
    let mut nlp = DenseNlp::<_, 4>(Scaled1000);
    let scaled = solve(
        &mut nlp,
        &Start::cold(case.x0.clone()),
        &Settings::default(),
    )
    .expect("solve");
    eprintln!(
        "plain:  {} in {} its, x = {:?}, λ = {:?}, z = {:?}\nscaled: {} in {} its, x = {:?}, λ = {:?}, z = {:?}",
        plain.status,
        plain.iterations,
        plain.x,
        plain.lambda,
        plain.z,
        scaled.status,
        scaled.iterations,
        scaled.x,
        scaled.lambda,
        scaled.z
    );
    assert_eq!(plain.status, Status::Optimal, "{}", plain.message);
    assert_eq!(scaled.status, Status::Optimal, "{}", scaled.message);
    assert!(
        f_error(scaled.objective, 1000.0 * case.f_star) <= F_TOL,
        "f = {}",
        scaled.objective
    );
    for j in 0..4 {
        assert!((plain.x[j] - scaled.x[j]).abs() <= 1e-6, "x[{j}]");
        assert!(
            (1000.0 * plain.z[j] - scaled.z[j]).abs() <= 1e-4 * (1.0 + scaled.z[j].abs()),
            "z[{j}]"
        );
    }
    for i in 0..2 {
        assert!(
            (plain.lambda[i] - scaled.lambda[i]).abs() <= 1e-5 * (1.0 + plain.lambda[i].abs()),
            "λ[{i}]"
        );
    }
    let (st, compl) = kkt_residuals(&mut nlp, &scaled);
    assert!(
        st <= 1e-3 && compl <= 1e-3,
        "scaled HS071: |∇L| = {st:e}, compl = {compl:e}"
    );
}

#[test]
fn the_objective_gradient_cap_changes_the_objective_scale_not_the_answer() {
    let case = find("HS071");
    let plain = solve_case(&case, &Settings::default()).expect("solve");
    // ‖∇f(x0)‖∞ of HS071 × 1000, independently of the solver.
    let mut nlp = DenseNlp::<_, 4>(Scaled1000);
    let mut g = vec![0.0; 4];
    nlp.eval(
        &case.x0,
        Request {
            gradient: Some(&mut g),
            ..Default::default()
        },
    )
    .expect("gradient");
    let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(
        gmax > 1e4,
        "the test needs a scaled objective: ‖∇f‖∞ = {gmax}"
    );
    let default = solve(
        &mut nlp,
        &Start::cold(case.x0.clone()),
        &Settings::default(),
    )
    .expect("solve");
    assert!((default.objective_scale - 100.0 / gmax).abs() <= 1e-15 * 100.0 / gmax);
    for (cap, scale) in [(1e3, 1e3 / gmax), (1e9, 1.0)] {
        let mut capped = WithHints::new(Box::new(DenseNlp::<_, 4>(Scaled1000)), None, Some(cap));
        let r = solve(
            &mut capped,
            &Start::cold(case.x0.clone()),
            &Settings::default(),
        )
        .expect("solve");
        assert_eq!(r.status, Status::Optimal, "cap {cap}: {}", r.message);
        assert!(
            (r.objective_scale - scale).abs() <= 1e-15 * scale,
            "cap {cap}: s_f = {} against {scale}",
            r.objective_scale
        );
        assert!(
            f_error(r.objective, 1000.0 * case.f_star) <= F_TOL,
            "cap {cap}"
        );
        for j in 0..4 {
            assert!((plain.x[j] - r.x[j]).abs() <= 1e-6, "cap {cap}: x[{j}]");
        }
        for i in 0..2 {
            assert!(
                (plain.lambda[i] - r.lambda[i]).abs() <= 1e-5 * (1.0 + plain.lambda[i].abs()),
                "cap {cap}: λ[{i}]"
            );
        }
    }
    for cap in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut capped = WithHints::new(Box::new(DenseNlp::<_, 4>(Scaled1000)), None, Some(cap));
        match solve(
            &mut capped,
            &Start::cold(case.x0.clone()),
            &Settings::default(),
        ) {
            Err(SqpError::InvalidProblem(msg)) => assert!(
                msg.contains("objective's largest unscaled gradient"),
                "cap {cap}: {msg}"
            ),
            other => panic!("cap {cap}: {other:?}"),
        }
    }
}

/// Another NLP with scaling hints on top: variable scales (the solver's own
/// units only) and a largest unscaled objective gradient; it counts its
/// evaluations and those that ask for derivatives.
struct WithHints {
    inner: Box<dyn Nlp>,
    scales: Option<Vec<f64>>,
    objective_max_gradient: Option<f64>,
    evaluations: usize,
    with_derivatives: usize,
}

impl WithHints {
    fn new(
        inner: Box<dyn Nlp>,
        scales: Option<Vec<f64>>,
        objective_max_gradient: Option<f64>,
    ) -> Self {
        WithHints {
            inner,
            scales,
            objective_max_gradient,
            evaluations: 0,
            with_derivatives: 0,
        }
    }
}

impl Nlp for WithHints {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn bounds(&self) -> Bounds {
        self.inner.bounds()
    }
    fn structure(&self) -> dmoc::nlp::Structure {
        self.inner.structure()
    }
    fn eval(&mut self, x: &[f64], request: Request<'_>) -> Result<(), EvalError> {
        self.evaluations += 1;
        if request.gradient.is_some() || request.jacobian.is_some() || request.hessian.is_some() {
            self.with_derivatives += 1;
        }
        self.inner.eval(x, request)
    }
    fn variable_scales(&self) -> Option<Vec<f64>> {
        self.scales.clone()
    }
    fn objective_max_gradient(&self) -> Option<f64> {
        self.objective_max_gradient
    }
}

#[test]
fn variable_scales_change_the_solvers_units_not_the_answer() {
    // HS071 (bounds 1 ≤ x ≤ 5 on all four, one active at the optimum) and
    // HS100 (no bounds) in units a hundred times apart.
    for (name, scales) in [
        ("HS071", vec![1.0, 0.1, 10.0, 0.01]),
        ("HS100", vec![0.01, 1.0, 100.0, 1.0, 0.1, 1.0, 10.0]),
    ] {
        let case = find(name);
        let plain = solve_case(&case, &Settings::default()).expect("solve");
        let mut nlp = WithHints::new((case.nlp)(), Some(scales), None);
        let scaled = solve(
            &mut nlp,
            &Start::cold(case.x0.clone()),
            &Settings::default(),
        )
        .expect("solve");
        assert_eq!(plain.status, Status::Optimal, "{name}: {}", plain.message);
        assert_eq!(scaled.status, Status::Optimal, "{name}: {}", scaled.message);
        assert!(
            f_error(scaled.objective, case.f_star) <= F_TOL,
            "{name}: f = {}",
            scaled.objective
        );
        for j in 0..case.n {
            assert!(
                (plain.x[j] - scaled.x[j]).abs() <= 1e-6 * (1.0 + plain.x[j].abs()),
                "{name}: x[{j}] {} against {}",
                scaled.x[j],
                plain.x[j]
            );
            assert!(
                (plain.z[j] - scaled.z[j]).abs() <= 1e-5 * (1.0 + plain.z[j].abs()),
                "{name}: z[{j}] {} against {}",
                scaled.z[j],
                plain.z[j]
            );
        }
        for (i, (a, b)) in plain.lambda.iter().zip(&scaled.lambda).enumerate() {
            assert!(
                (a - b).abs() <= 1e-5 * (1.0 + a.abs()),
                "{name}: λ[{i}] {b} against {a}"
            );
        }
        // The multipliers are in the problem's own units: its KKT conditions hold.
        let (st, compl) = kkt_residuals(&mut nlp, &scaled);
        assert!(
            st <= 1e-5 && compl <= 1e-6,
            "{name}: |∇L| = {st:e}, compl = {compl:e}"
        );
    }
}

#[test]
fn bad_variable_scales_are_invalid() {
    for (scales, what) in [
        (vec![1.0, 1.0, 1.0], "3 entries"),
        (vec![1.0, 0.0, 1.0, 1.0], "variable 1 has scale 0"),
        (vec![1.0, 1.0, f64::NAN, 1.0], "variable 2 has scale NaN"),
    ] {
        let case = find("HS071");
        let mut nlp = WithHints::new((case.nlp)(), Some(scales), None);
        match solve(
            &mut nlp,
            &Start::cold(case.x0.clone()),
            &Settings::default(),
        ) {
            Err(SqpError::InvalidProblem(msg)) => assert!(msg.contains(what), "{msg}"),
            other => panic!("expected an invalid problem ({what}), got {other:?}"),
        }
    }
}

// ---------------------------------------------------------------------------
// 3. Infeasible problems
// ---------------------------------------------------------------------------

#[test]
fn infeasible_problems_end_locally_infeasible() {
    let settings = Settings::default();
    let mut failures = Vec::new();
    eprintln!(
        "\n{:<22} {:<20} {:>5} {:>10}  message",
        "problem", "status", "iter", "viol"
    );
    for case in hs::infeasible() {
        let mut nlp = (case.nlp)();
        let r = match solve(nlp.as_mut(), &Start::cold(case.x0.clone()), &settings) {
            Ok(r) => r,
            Err(e) => {
                failures.push(format!("{}: error {e}", case.name));
                continue;
            }
        };
        eprintln!(
            "{:<22} {:<20} {:>5} {:>10.3e}  {} [x = {:?}]",
            case.name,
            r.status.as_str(),
            r.iterations,
            r.primal_infeasibility,
            r.message,
            r.x
        );
        if r.status != Status::LocallyInfeasible || r.iterations > 100 {
            failures.push(format!(
                "{} ({}): {} after {} iterations: {}",
                case.name, case.formulation, r.status, r.iterations, r.message
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------
// 4. Superlinear convergence
// ---------------------------------------------------------------------------

/// KKT errors of the iterations, and the ratios `e_{k+1}/e_k`, `e_{k+1}/e_k²`.
fn convergence_report(name: &str) -> Vec<f64> {
    let r = solve_case(&find(name), &Settings::default()).expect("solve");
    assert_eq!(r.status, Status::Optimal, "{name}: {}", r.message);
    let e: Vec<f64> = r.log.iter().map(|l| l.kkt_error).collect();
    eprintln!("\n{name}: {} iterations", r.iterations);
    eprintln!(
        "{:>4} {:>11} {:>11} {:>11}  step",
        "k", "e_k", "e_k/e_k-1", "e_k/e_k-1^2"
    );
    for (k, l) in r.log.iter().enumerate() {
        let (q1, q2) = if k > 0 {
            (e[k] / e[k - 1], e[k] / (e[k - 1] * e[k - 1]))
        } else {
            (f64::NAN, f64::NAN)
        };
        eprintln!(
            "{k:>4} {:>11.3e} {q1:>11.3e} {q2:>11.3e}  {:?}{}",
            e[k],
            l.step_kind,
            if l.second_order_correction {
                "+soc"
            } else {
                ""
            }
        );
    }
    e
}

/// Superlinear rate on the steps that end above the tolerance floor
/// (`10 · tol`; the last step typically lands on the floor and its ratio
/// measures the floor, not the rate): the last two ratios `e_{k+1}/e_k` are
/// well below any linear rate (≤ 0.1) and the last one is quadratic,
/// `e_{k+1} ≤ C e_k²` with a moderate `C` (≤ 10).
fn assert_superlinear(name: &str) {
    let e = convergence_report(name);
    let floor = 10.0 * Settings::default().tol;
    let steps: Vec<(f64, f64)> = e
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|&(_, b)| b > floor)
        .collect();
    assert!(
        steps.len() >= 2,
        "{name}: too few steps above the floor to measure a rate"
    );
    let last = &steps[steps.len() - 2..];
    let q: Vec<f64> = last.iter().map(|(a, b)| b / a).collect();
    let c = last[1].1 / (last[1].0 * last[1].0);
    let (e0, e1) = (e[e.len() - 2], e[e.len() - 1]);
    eprintln!(
        "{name}: last two ratios above the floor {:.2e}, {:.2e}; quadratic constant {c:.2e}; \
         final step onto the floor {e0:.2e} -> {e1:.2e} (ratio {:.2e}, e/e² = {:.2e})",
        q[0],
        q[1],
        e1 / e0,
        e1 / (e0 * e0)
    );
    assert!(
        q[0] <= 0.1 && q[1] <= 0.1,
        "{name}: not superlinear: ratios {:.3e}, {:.3e}",
        q[0],
        q[1]
    );
    assert!(c <= 10.0, "{name}: not quadratic: e_k+1 / e_k² = {c:.3e}");
}

#[test]
fn hs071_converges_superlinearly() {
    assert_superlinear("HS071");
}

#[test]
fn hs100_converges_superlinearly() {
    assert_superlinear("HS100");
}

#[test]
fn hs065_converges_superlinearly() {
    assert_superlinear("HS065");
}

// ---------------------------------------------------------------------------
// 5. Warm start
// ---------------------------------------------------------------------------

#[test]
fn warm_start_from_the_solution_terminates_at_once() {
    for name in ["HS071", "HS035", "HS076", "HS100"] {
        let case = find(name);
        let cold = solve_case(&case, &Settings::default()).expect("cold solve");
        assert_eq!(cold.status, Status::Optimal, "{name}: {}", cold.message);
        let mut nlp = (case.nlp)();
        let warm =
            solve(nlp.as_mut(), &Start::warm(&cold), &Settings::default()).expect("warm solve");
        let dx = cold
            .x
            .iter()
            .zip(&warm.x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max);
        eprintln!(
            "{name}: cold {} iterations, warm {} iterations ({}), |Δf| = {:.2e}, |Δx| = {dx:.2e}, warm KKT error at start {:.2e}",
            cold.iterations,
            warm.iterations,
            warm.status,
            (warm.objective - cold.objective).abs(),
            warm.log[0].kkt_error
        );
        assert_eq!(warm.status, Status::Optimal, "{name}: {}", warm.message);
        assert!(
            warm.iterations <= 2,
            "{name}: warm start took {} iterations",
            warm.iterations
        );
        assert!((warm.objective - cold.objective).abs() <= 1e-9 * cold.objective.abs().max(1.0));
        assert!(dx <= 1e-6, "{name}: warm start moved x by {dx:e}");
    }
}

/// A warm start from a perturbed solution (the multipliers of the solution,
/// x moved by 1e-3 off the active bound's free coordinates) takes fewer
/// iterations than the cold start and converges to the same point.
#[test]
fn warm_start_near_the_solution_converges_fast() {
    for name in ["HS071", "HS100", "HS065"] {
        let case = find(name);
        let cold = solve_case(&case, &Settings::default()).expect("cold solve");
        assert_eq!(cold.status, Status::Optimal, "{name}: {}", cold.message);
        let mut start = Start::warm(&cold);
        for (j, x) in start.x.iter_mut().enumerate() {
            if cold.z[j] == 0.0 {
                *x += if j % 2 == 0 { 1e-3 } else { -1e-3 };
            }
        }
        let mut nlp = (case.nlp)();
        let warm = solve(nlp.as_mut(), &start, &Settings::default()).expect("warm solve");
        let dx = cold
            .x
            .iter()
            .zip(&warm.x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max);
        let e: Vec<String> = warm
            .log
            .iter()
            .map(|l| format!("{:.1e}", l.kkt_error))
            .collect();
        eprintln!(
            "{name}: cold {} iterations; perturbed warm start {} iterations ({}), |Δx| = {dx:.1e}, KKT errors {}",
            cold.iterations,
            warm.iterations,
            warm.status,
            e.join(" ")
        );
        assert_eq!(warm.status, Status::Optimal, "{name}: {}", warm.message);
        assert!(
            warm.iterations <= 3,
            "{name}: {} iterations from a perturbed warm start",
            warm.iterations
        );
        assert!(dx <= 1e-6, "{name}: converged elsewhere, |Δx| = {dx:e}");
    }
}

// ---------------------------------------------------------------------------
// 6. Determinism
// ---------------------------------------------------------------------------

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn two_solves_give_the_same_bits() {
    for name in ["HS071", "HS106", "HS108"] {
        let case = find(name);
        let a = solve_case(&case, &Settings::default()).expect("solve");
        let b = solve_case(&case, &Settings::default()).expect("solve");
        assert_eq!(bits(&a.x), bits(&b.x), "{name}: x differs between solves");
        assert_eq!(
            bits(&a.lambda),
            bits(&b.lambda),
            "{name}: λ differs between solves"
        );
        assert_eq!(a.iterations, b.iterations, "{name}");
    }
}

/// Derivatives evaluated with the values of a likely full step
/// (`Settings::speculative_derivatives`) save evaluations and change no bit
/// of any iterate: every Hock–Schittkowski problem ends at the same `x`, `λ`,
/// `z` and iteration count with and without, and the problems solved in a
/// few Newton steps take fewer evaluations in all.
#[test]
fn speculative_derivatives_change_no_bits_and_save_evaluations() {
    let mut cases = hs::hock_schittkowski();
    cases.push(hs::hs013());
    cases.extend(hs::extra());
    let (mut hits, mut misses) = (0usize, 0usize);
    for case in &cases {
        let run = |speculative: bool| {
            // No hints: the problem's own (none for these).
            let mut nlp = WithHints::new((case.nlp)(), None, None);
            let settings = Settings {
                speculative_derivatives: speculative,
                ..Settings::default()
            };
            let r = solve(&mut nlp, &Start::cold(case.x0.clone()), &settings);
            (r, nlp.evaluations, nlp.with_derivatives)
        };
        let (with, n_with, d_with) = run(true);
        let (without, n_without, d_without) = run(false);
        let (Ok(with), Ok(without)) = (with, without) else {
            panic!("{}: a solve did not start", case.name);
        };
        assert_eq!(with.status, without.status, "{}", case.name);
        assert_eq!(with.iterations, without.iterations, "{}", case.name);
        assert_eq!(bits(&with.x), bits(&without.x), "{}: x", case.name);
        assert_eq!(
            bits(&with.lambda),
            bits(&without.lambda),
            "{}: λ",
            case.name
        );
        assert_eq!(bits(&with.z), bits(&without.z), "{}: z", case.name);
        assert_eq!(
            with.objective.to_bits(),
            without.objective.to_bits(),
            "{}",
            case.name
        );
        // A hit saves the evaluation at the new point; a miss evaluates
        // derivatives where values would have done.
        assert!(
            n_with <= n_without && d_with >= d_without,
            "{}: {n_with} against {n_without} evaluations, {d_with} against {d_without} with derivatives",
            case.name
        );
        hits += n_without - n_with;
        misses += d_with - d_without;
    }
    eprintln!("speculative derivatives: {hits} hits (evaluations saved), {misses} misses");
    assert!(
        hits >= cases.len(),
        "only {hits} evaluations saved over {} problems",
        cases.len()
    );
    assert!(misses < hits, "{misses} misses against {hits} hits");
}

/// A `Solver` keeps its KKT analysis between solves, and its clones share
/// it; a second solve of the same problem, and a clone's, must give the same
/// bits as a fresh solver ("the same input gives the same bits").
#[test]
fn a_reused_solver_gives_the_same_bits_as_a_fresh_one() {
    let mut failures = Vec::new();
    let mut cases = hs::hock_schittkowski();
    cases.push(hs::hs013());
    cases.extend(hs::extra());
    for case in cases {
        let Ok(fresh) = solve_case(&case, &Settings::default()) else {
            continue;
        };
        let mut solver = Solver::new(Settings::default());
        let mut nlp = (case.nlp)();
        let first = solver
            .solve(nlp.as_mut(), &Start::cold(case.x0.clone()))
            .expect("solve");
        let second = solver
            .solve(nlp.as_mut(), &Start::cold(case.x0.clone()))
            .expect("solve");
        assert_eq!(
            bits(&fresh.x),
            bits(&first.x),
            "{}: first solve of a new Solver",
            case.name
        );
        // A clone of a prepared solver shares its analysis (one analysis for
        // the starts of a multistart) and solves bit for bit like a fresh one.
        let mut prepared = Solver::new(Settings::default());
        prepared.prepare(nlp.as_ref()).expect("analysis");
        let mut clone = prepared.clone();
        assert!(
            std::sync::Arc::ptr_eq(
                prepared.analysis().expect("prepared"),
                clone.analysis().expect("cloned")
            ),
            "{}: the clone has an analysis of its own",
            case.name
        );
        let shared = clone
            .solve(nlp.as_mut(), &Start::cold(case.x0.clone()))
            .expect("solve");
        if bits(&fresh.x) != bits(&shared.x) || fresh.iterations != shared.iterations {
            failures.push(format!(
                "{}: cloned solver: {} after {} iterations; fresh: {} after {}",
                case.name, shared.status, shared.iterations, fresh.status, fresh.iterations
            ));
        }
        if bits(&first.x) != bits(&second.x) || first.iterations != second.iterations {
            failures.push(format!(
                "{}: reused solver: {} after {} iterations, f = {:.10e}; fresh: {} after {} iterations, f = {:.10e}",
                case.name,
                second.status,
                second.iterations,
                second.objective,
                first.status,
                first.iterations,
                first.objective
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

// ---------------------------------------------------------------------------
// 7. Limits and invalid input
// ---------------------------------------------------------------------------

#[test]
fn the_iteration_limit_stops_with_the_figures_of_the_last_iterate() {
    let case = find("HS071");
    let settings = Settings {
        max_iterations: 2,
        ..Settings::default()
    };
    let r = solve_case(&case, &settings).expect("solve");
    eprintln!("{}: {} ({} iterations)", r.status, r.message, r.iterations);
    assert_eq!(r.status, Status::IterationLimit);
    assert_eq!(r.iterations, 2);
    assert_eq!(
        r.log.len(),
        3,
        "a log line for the start and each iteration"
    );
    let mut nlp = (case.nlp)();
    let (f, _) = eval_fc(nlp.as_mut(), &r.x);
    assert_eq!(
        r.objective.to_bits(),
        f.to_bits(),
        "objective is f(x) of the returned x"
    );
    assert_eq!(r.kkt_error, r.log[2].kkt_error);
    assert!(r.kkt_error > Settings::default().tol);
    let viol = violation(nlp.as_mut(), &r.x);
    assert!(
        (r.primal_infeasibility - viol).abs() <= 1e-12 * (1.0 + viol),
        "{} vs {viol}",
        r.primal_infeasibility
    );
    assert!(r.message.contains('2'), "{}", r.message);
}

/// `min x0² + 2 x1²` s.t. `10¹³ (x0 + x1) − 7·10¹² = 0`: the constraint's
/// terms are 7·10¹², so its round-off (about 2e-3) lies far above
/// `constraint_tol = 1e-8`, which no double-precision point can meet.
struct RoundOffFloor;

impl DenseProblem<2> for RoundOffFloor {
    fn num_constraints(&self) -> usize {
        1
    }
    fn objective<D: Dual>(&self, x: &[Real<D>; 2]) -> Real<D> {
        x[0] * x[0] + x[1] * x[1] * 2.0
    }
    fn constraints<D: Dual>(&self, x: &[Real<D>; 2], c: &mut [Real<D>]) {
        c[0] = (x[0] + x[1]) * 1e13 - 7e12;
    }
    fn bounds(&self) -> Bounds {
        Bounds {
            x_lo: vec![f64::NEG_INFINITY; 2],
            x_hi: vec![f64::INFINITY; 2],
            c_lo: vec![0.0],
            c_hi: vec![0.0],
        }
    }
}

/// The solver used to repeat the same null step to the iteration limit
/// (500 iterations, `iteration_limit`) at the minimizer of this problem.
#[test]
fn a_tolerance_below_round_off_stops_soon_with_the_figures() {
    let mut nlp = DenseNlp(RoundOffFloor);
    let r = solve(&mut nlp, &Start::cold(vec![0.1, 0.2]), &Settings::default()).expect("solve");
    eprintln!("{}: {} ({} iterations)", r.status, r.message, r.iterations);
    assert_eq!(r.status, Status::NumericalError);
    assert!(r.iterations <= 10, "{} iterations", r.iterations);
    assert!(r.message.contains("no progress possible"), "{}", r.message);
    assert!(r.message.contains("constraint_tol"), "{}", r.message);
    assert!(r.message.contains("round-off"), "{}", r.message);
    // It stopped at the minimizer x = (1.4/3, 0.7/3), to round-off.
    assert!((r.x[0] - 1.4 / 3.0).abs() <= 1e-14, "{:?}", r.x);
    assert!((r.x[1] - 0.7 / 3.0).abs() <= 1e-14, "{:?}", r.x);
    // The violation it reports is the problem's own, above the tolerance.
    let viol = violation(&mut nlp, &r.x);
    assert_eq!(r.primal_infeasibility.to_bits(), viol.to_bits());
    assert!(viol > Settings::default().constraint_tol);
}

/// Stated in the units of its row, `10¹³`, the same problem is solved: the
/// solver's tolerances apply to the row in those units, and the result comes
/// back in the problem's own (point, multipliers, objective, violation).
#[test]
fn in_the_units_of_its_row_the_round_off_floor_problem_is_solved() {
    let mut nlp = DenseNlp(RoundOffFloor);
    let units = NlpUnits {
        variables: vec![1.0, 1.0],
        constraints: vec![1e13],
        objective: 1.0,
    };
    let start = units.start_in_units(&Start::cold(vec![0.1, 0.2]));
    let r = solve(
        &mut InUnits::new(&mut nlp, &units),
        &start,
        &Settings::default(),
    )
    .expect("solve");
    let r = units.result_from_units(&mut nlp, r).expect("evaluate");
    eprintln!("{}: {} ({} iterations)", r.status, r.message, r.iterations);
    assert_eq!(r.status, Status::Optimal);
    assert!((r.x[0] - 1.4 / 3.0).abs() <= 1e-14, "{:?}", r.x);
    assert!((r.x[1] - 0.7 / 3.0).abs() <= 1e-14, "{:?}", r.x);
    assert!((r.objective - (1.4f64.powi(2) + 2.0 * 0.7f64.powi(2)) / 9.0).abs() <= 1e-14);
    // The violation is the problem's own, recomputed at the point.
    assert_eq!(
        r.primal_infeasibility.to_bits(),
        violation(&mut nlp, &r.x).to_bits()
    );
    // Stationarity in the problem's own units: 2 x0 + 10¹³ λ = 4 x1 + 10¹³ λ = 0.
    for g in [2.0 * r.x[0], 4.0 * r.x[1]] {
        assert!((g + 1e13 * r.lambda[0]).abs() <= 1e-9, "{g} {:?}", r.lambda);
    }
    // A start of the wrong length reaches the solver as it is, and is rejected.
    let bad = units.start_in_units(&Start::cold(vec![0.1, 0.2, 0.3]));
    assert_eq!(bad.x, [0.1, 0.2, 0.3]);
    let r = solve(
        &mut InUnits::new(&mut nlp, &units),
        &bad,
        &Settings::default(),
    );
    assert!(matches!(r, Err(SqpError::InvalidProblem(_))), "{r:?}");
}

/// The derivatives of an NLP in units are those of its values, by central
/// differences, and its values are the NLP's own divided by the units.
#[test]
fn an_nlp_in_units_has_the_derivatives_of_its_values() {
    let case = find("HS071");
    let mut own = (case.nlp)();
    let units = NlpUnits {
        variables: vec![0.5, 3.0, 0.25, 7.0],
        constraints: vec![40.0, 0.125],
        objective: 0.3,
    };
    let mut nlp = InUnits::new(own.as_mut(), &units);
    let xt = [2.2, 0.4, 14.0, 0.2];
    let x: Vec<f64> = xt
        .iter()
        .zip(&units.variables)
        .map(|(x, d)| x * d)
        .collect();
    let (f, c) = eval_fc(&mut nlp, &xt);
    let mut own = (case.nlp)();
    let (f_own, c_own) = eval_fc(own.as_mut(), &x);
    assert!((f * 0.3 - f_own).abs() <= 1e-12 * f_own.abs());
    for i in 0..2 {
        assert!((c[i] * units.constraints[i] - c_own[i]).abs() <= 1e-12 * c_own[i].abs());
    }
    let mismatches = dmoc::fd_check::check_nlp(&mut nlp, &xt, 0.9, &[0.7, -1.3], 1e-6);
    assert!(mismatches.is_empty(), "{mismatches:?}");
    let b = nlp.bounds();
    let b_own = own.bounds();
    for j in 0..4 {
        assert_eq!(b.x_lo[j] * units.variables[j], b_own.x_lo[j]);
        assert_eq!(b.x_hi[j] * units.variables[j], b_own.x_hi[j]);
    }
}

#[test]
fn the_time_limit_stops_with_the_figures_of_the_last_iterate() {
    let case = find("HS071");
    let settings = Settings {
        max_seconds: 0.0,
        ..Settings::default()
    };
    let r = solve_case(&case, &settings).expect("solve");
    eprintln!("{}: {} ({} iterations)", r.status, r.message, r.iterations);
    assert_eq!(r.status, Status::TimeLimit);
    assert_eq!(r.iterations, 0);
    assert_eq!(r.x, case.x0, "stopped at the (feasible-bounds) start");
    let mut nlp = (case.nlp)();
    let (f, _) = eval_fc(nlp.as_mut(), &r.x);
    assert_eq!(r.objective.to_bits(), f.to_bits());
    assert_eq!(r.log.len(), 1);
}

#[test]
fn a_nan_or_wrong_length_start_is_invalid() {
    let case = find("HS071");
    let mut nlp = (case.nlp)();
    let nan = solve(
        nlp.as_mut(),
        &Start::cold(vec![1.0, f64::NAN, 5.0, 1.0]),
        &Settings::default(),
    );
    assert!(matches!(nan, Err(SqpError::InvalidProblem(_))), "{nan:?}");
    let inf = solve(
        nlp.as_mut(),
        &Start::cold(vec![1.0, f64::INFINITY, 5.0, 1.0]),
        &Settings::default(),
    );
    assert!(matches!(inf, Err(SqpError::InvalidProblem(_))), "{inf:?}");
    let short = solve(
        nlp.as_mut(),
        &Start::cold(vec![1.0, 5.0, 5.0]),
        &Settings::default(),
    );
    assert!(
        matches!(short, Err(SqpError::InvalidProblem(_))),
        "{short:?}"
    );
    let long = solve(
        nlp.as_mut(),
        &Start::cold(vec![1.0; 5]),
        &Settings::default(),
    );
    assert!(matches!(long, Err(SqpError::InvalidProblem(_))), "{long:?}");
    let warm = Start {
        x: vec![1.0, 5.0, 5.0, 1.0],
        lambda: Some(vec![0.0; 3]),
        z: None,
    };
    let bad_lambda = solve(nlp.as_mut(), &warm, &Settings::default());
    assert!(
        matches!(bad_lambda, Err(SqpError::InvalidProblem(_))),
        "{bad_lambda:?}"
    );
}

/// A problem with configurable bounds, to feed inconsistent data.
struct BadBounds(Bounds);

impl DenseProblem<2> for BadBounds {
    fn num_constraints(&self) -> usize {
        1
    }
    fn objective<D: Dual>(&self, x: &[Real<D>; 2]) -> Real<D> {
        x[0] * x[0] + x[1] * x[1]
    }
    fn constraints<D: Dual>(&self, x: &[Real<D>; 2], c: &mut [Real<D>]) {
        c[0] = x[0] + x[1];
    }
    fn bounds(&self) -> Bounds {
        self.0.clone()
    }
}

#[test]
fn inconsistent_bounds_are_an_error() {
    let good = Bounds {
        x_lo: vec![0.0, 0.0],
        x_hi: vec![1.0, 1.0],
        c_lo: vec![0.5],
        c_hi: vec![2.0],
    };
    let variants = [
        (
            "x_lo > x_hi",
            Bounds {
                x_lo: vec![2.0, 0.0],
                ..good.clone()
            },
        ),
        (
            "c_lo > c_hi",
            Bounds {
                c_lo: vec![3.0],
                ..good.clone()
            },
        ),
        (
            "NaN bound",
            Bounds {
                x_hi: vec![f64::NAN, 1.0],
                ..good.clone()
            },
        ),
        (
            "x_lo = +inf",
            Bounds {
                x_lo: vec![f64::INFINITY, 0.0],
                x_hi: vec![f64::INFINITY, 1.0],
                ..good.clone()
            },
        ),
        (
            "infinite equality",
            Bounds {
                c_lo: vec![f64::INFINITY],
                c_hi: vec![f64::INFINITY],
                ..good.clone()
            },
        ),
        (
            "short bounds",
            Bounds {
                x_lo: vec![0.0],
                ..good.clone()
            },
        ),
    ];
    let mut ok = DenseNlp::<_, 2>(BadBounds(good.clone()));
    let r = solve(&mut ok, &Start::cold(vec![0.5, 0.5]), &Settings::default())
        .expect("the good variant solves");
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    for (what, b) in variants {
        let mut nlp = DenseNlp::<_, 2>(BadBounds(b));
        let r = solve(&mut nlp, &Start::cold(vec![0.5, 0.5]), &Settings::default());
        assert!(
            matches!(r, Err(SqpError::InvalidProblem(_))),
            "{what}: {r:?}"
        );
    }
}

/// `ln x₁` cannot be evaluated at a start with `x₁ < 0` (no bound keeps it away).
struct Log;

impl DenseProblem<1> for Log {
    fn num_constraints(&self) -> usize {
        0
    }
    fn objective<D: Dual>(&self, x: &[Real<D>; 1]) -> Real<D> {
        x[0] - x[0].ln()
    }
    fn constraints<D: Dual>(&self, _x: &[Real<D>; 1], _c: &mut [Real<D>]) {}
    fn bounds(&self) -> Bounds {
        Bounds {
            x_lo: vec![f64::NEG_INFINITY],
            x_hi: vec![f64::INFINITY],
            c_lo: vec![],
            c_hi: vec![],
        }
    }
}

#[test]
fn a_start_that_cannot_be_evaluated_is_an_evaluation_error() {
    let mut nlp = DenseNlp::<_, 1>(Log);
    let r = solve(&mut nlp, &Start::cold(vec![-1.0]), &Settings::default());
    assert!(
        matches!(r, Err(SqpError::Evaluation(EvalError::NotFinite { .. }))),
        "{r:?}"
    );
    let r = solve(&mut nlp, &Start::cold(vec![3.0]), &Settings::default()).expect("solve");
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert!((r.x[0] - 1.0).abs() <= 1e-6, "{:?}", r.x);
}

// ---------------------------------------------------------------------------
// 8. Verbose log
// ---------------------------------------------------------------------------

#[test]
fn the_verbose_log_prints() {
    let settings = Settings {
        verbose: true,
        ..Settings::default()
    };
    for name in ["HS071", "HS076"] {
        let r = solve_case(&find(name), &settings).expect("solve");
        assert_eq!(r.status, Status::Optimal, "{name}: {}", r.message);
    }
    // And on the way out of an infeasible problem.
    let case = &hs::infeasible()[0];
    let mut nlp = (case.nlp)();
    solve(nlp.as_mut(), &Start::cold(case.x0.clone()), &settings).expect("solve");
}

/// The working-set KKT system of HS042 at its solution is nonsingular (J has
/// full rank, H is positive definite): its solve must satisfy the linearized
/// constraints exactly, with no regularization bias. A `δ_c` switched on by
/// a zero pivot of the elimination order (not by rank deficiency) leaves
/// `J d = −c + δ_c λ`, which is what stalls HS014/HS042/HS043/HS052/HS053.
#[test]
fn a_nonsingular_kkt_system_is_solved_without_regularization_bias() {
    use dmoc::nlp::{JacobianBlock, Structure};
    use dmoc::sqp::kkt::{InertiaSettings, Kkt, RowRole};
    let (x3, x4, l2) = (0.72f64.sqrt(), 1.28f64.sqrt(), 2.535533905932738);
    let s = Structure {
        jacobian: vec![JacobianBlock {
            row0: 0,
            rows: 2,
            cols: vec![0, 1, 2, 3],
        }],
        hessian: vec![vec![0, 1, 2, 3]],
    };
    let mut kkt = Kkt::new(4, 2, &s).expect("pattern");
    let h = 2.0 + 2.0 * l2;
    #[rustfmt::skip]
    let hess = [
        2.0, 0.0, 0.0, 0.0,
        0.0, 2.0, 0.0, 0.0,
        0.0, 0.0, h, 0.0,
        0.0, 0.0, 0.0, h,
    ];
    let jac = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0 * x3, 2.0 * x4];
    kkt.assemble(&hess, &jac, &[RowRole::Active; 6]);
    let reg = kkt
        .factor_with_inertia_control(&InertiaSettings::default())
        .expect("factor");
    // H d + Jᵀλ = 0, J d = (−1e-3, 0): d₀ = −1e-3, λ₀ = 2e-3, the rest 0.
    let mut b = vec![0.0, 0.0, 0.0, 0.0, -1e-3, 0.0];
    kkt.solve(&mut b, 1);
    eprintln!("{reg:?}: solution {b:?}");
    assert!(
        (b[0] + 1e-3).abs() <= 1e-15,
        "J₁ d = {:e}, not -1e-3 ({reg:?})",
        b[0]
    );
    assert!(
        (b[4] - 2e-3).abs() <= 1e-15,
        "λ₁ = {:e}, not 2e-3 ({reg:?})",
        b[4]
    );
}

/// `min Σ (x_i − t_i)²` with `t = (2, 2, 2, ½, ½, ½)`, `x ≤ 1` and
/// `x₄ + x₅ = 1`: from `x = 0` three bounds become active at once.
struct ThreeBoundsAtOnce;

impl DenseProblem<6> for ThreeBoundsAtOnce {
    fn num_constraints(&self) -> usize {
        1
    }
    fn objective<D: Dual>(&self, x: &[Real<D>; 6]) -> Real<D> {
        let t = [2.0, 2.0, 2.0, 0.5, 0.5, 0.5];
        let mut f = (x[0] - t[0]) * (x[0] - t[0]);
        for i in 1..6 {
            f += (x[i] - t[i]) * (x[i] - t[i]);
        }
        f
    }
    fn constraints<D: Dual>(&self, x: &[Real<D>; 6], c: &mut [Real<D>]) {
        c[0] = x[4] + x[5];
    }
    fn bounds(&self) -> Bounds {
        Bounds {
            x_lo: vec![f64::NEG_INFINITY; 6],
            x_hi: vec![1.0; 6],
            c_lo: vec![1.0],
            c_hi: vec![1.0],
        }
    }
}

#[test]
fn bounds_that_become_active_together_are_found_without_a_qp() {
    let mut nlp = DenseNlp::<_, 6>(ThreeBoundsAtOnce);
    let r = solve(&mut nlp, &Start::cold(vec![0.0; 6]), &Settings::default()).expect("solve");
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    let x_star = [1.0, 1.0, 1.0, 0.5, 0.5, 0.5];
    for (j, (x, s)) in r.x.iter().zip(x_star).enumerate() {
        assert!((x - s).abs() <= 1e-9, "x[{j}] = {x}");
    }
    // z = −∇f at the pinned bounds: 2 (t − x) = 2.
    for j in 0..3 {
        assert!((r.z[j] - 2.0).abs() <= 1e-8, "z[{j}] = {}", r.z[j]);
    }
    // The primal active-set solve pins all three bounds in the first step:
    // a KKT step, no clarabel iteration, and the optimum after it.
    let first = &r.log[0];
    assert_eq!(first.step_kind, Some(StepKind::Kkt));
    assert_eq!(first.qp_iterations, 0);
    assert_eq!(first.step_length, 1.0);
    assert_eq!(r.iterations, 1);
}

// ---------------------------------------------------------------------------
// 10. Negative curvature opened by a bound that leaves the working set
// ---------------------------------------------------------------------------

/// `min −x² + 2.5x + (y − x)²` on `x ∈ [−1, 1]`, `y` free: from `(1, 1)` the
/// upper bound's multiplier says leave, and the reduced Hessian without the
/// bound is indefinite (`−2` along `(−1, −1)`); the minimum is at the other
/// bound, `(−1, −1)`, `f = −3.5`.
struct ConcaveAcross;

impl DenseProblem<2> for ConcaveAcross {
    fn num_constraints(&self) -> usize {
        0
    }
    fn objective<D: Dual>(&self, x: &[Real<D>; 2]) -> Real<D> {
        let d = x[1] - x[0];
        -(x[0] * x[0]) + x[0] * 2.5 + d * d
    }
    fn constraints<D: Dual>(&self, _x: &[Real<D>; 2], _c: &mut [Real<D>]) {}
    fn bounds(&self) -> Bounds {
        Bounds {
            x_lo: vec![-1.0, f64::NEG_INFINITY],
            x_hi: vec![1.0, f64::INFINITY],
            c_lo: vec![],
            c_hi: vec![],
        }
    }
}

#[test]
fn a_bound_that_opens_negative_curvature_is_left_along_it() {
    let mut nlp = DenseNlp::<_, 2>(ConcaveAcross);
    let r = solve(&mut nlp, &Start::cold(vec![1.0, 1.0]), &Settings::default()).expect("solve");
    eprintln!(
        "{} in {} iterations: x = {:?}, f = {}",
        r.status, r.iterations, r.x, r.objective
    );
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert!(
        (r.x[0] + 1.0).abs() <= 1e-9 && (r.x[1] + 1.0).abs() <= 1e-6,
        "x = {:?}",
        r.x
    );
    assert!((r.objective + 3.5).abs() <= 1e-9, "f = {}", r.objective);
    // Along the direction of negative curvature to the other bound: one
    // step. Regularizing the indefinite model instead (δ_w = 100, steps of
    // 0.005) took 10 iterations.
    assert!(r.iterations <= 2, "{} iterations", r.iterations);
}

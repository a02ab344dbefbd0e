//! The fish strike end to end: its optima against an independent
//! recomputation of the spec's constraints and cost, against the CasADi +
//! IPOPT reference optima, and the relations between its variants.

use dmoc::in_units::InUnits;
use dmoc::multistart::StartRun;
use dmoc::nlp::{Nlp, Request};
use dmoc::problems::fish::body::Body;
use dmoc::problems::fish::instance::{self, Actuation, FishInstance, REFERENCE_INSTANCE, Variant};
use dmoc::problems::fish::solve::{self, Starts, StrikeResult, TrajectoryGuess};
use dmoc::problems::fish::units::FishUnits;
use dmoc::sqp::{Settings, Status};
use dmoc::transcription::{Dmoc, FreeTime, Guess};

/// The best known optimum of the reference instance at N = 40 (spec §7).
const BEST_KNOWN: f64 = 43745.18;

fn reference() -> FishInstance {
    instance::parse(REFERENCE_INSTANCE, "reference").unwrap()
}

fn solve_from(inst: &FishInstance, starts: Starts) -> StrikeResult {
    let r = solve::solve(inst, &starts, &Settings::default()).unwrap();
    assert_eq!(r.best.status, Status::Optimal, "{}", r.best.message);
    r
}

/// The default multistart of `inst`; asserts that every start ends optimal.
fn solve_defaults_all_optimal(inst: &FishInstance, label: &str) -> StrikeResult {
    solve_defaults_ending(inst, label, &[Status::Optimal])
}

/// The default multistart of `inst`; asserts that every start (not every
/// basin hop after them) ends with one of `accepted`.
fn solve_defaults_ending(inst: &FishInstance, label: &str, accepted: &[Status]) -> StrikeResult {
    let r = solve_from(inst, Starts::Multistart(solve::default_starts(inst)));
    let stuck: Vec<String> = starts_of(&r)
        .iter()
        .filter(|s| !accepted.contains(&s.status))
        .map(|s| format!("{} {} after {} iterations", s.name, s.status, s.iterations))
        .collect();
    eprintln!(
        "{label}: cost {:.6}, reached by {} of {} starts in {:.2} s",
        r.best.cost,
        r.reached_best,
        r.starts.len(),
        r.total_seconds
    );
    assert!(stuck.is_empty(), "{label}: ended otherwise: {stuck:?}");
    r
}

/// The runs of `r` that are starts, not the basin hops after them.
fn starts_of(r: &StrikeResult) -> &[StartRun] {
    &r.starts[..r.starts.len() - r.hops]
}

/// The names of the starts of `r`, in order (without the basin hops).
fn start_names(r: &StrikeResult) -> Vec<&str> {
    starts_of(r).iter().map(|s| s.name.as_str()).collect()
}

/// The cheapest optimum among the first [`solve::DEFAULT_STARTS`] starts of `r` (the shaped ones).
fn best_of_shaped(r: &StrikeResult) -> f64 {
    r.starts[..solve::DEFAULT_STARTS]
        .iter()
        .filter(|s| s.status == Status::Optimal)
        .map(|s| s.objective)
        .fold(f64::INFINITY, f64::min)
}

fn as_guess(r: &StrikeResult) -> TrajectoryGuess {
    TrajectoryGuess::of(&r.best)
}

// ---------------------------------------------------------------------------
// An independent implementation of spec §2–§4 in plain f64, for checking.
// ---------------------------------------------------------------------------

/// R = Rx(φ) Ry(θ) Rz(ψ) as (A1).
fn rot(phi: f64, th: f64, psi: f64) -> [[f64; 3]; 3] {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = th.sin_cos();
    let (sp, cp) = psi.sin_cos();
    [
        [ct * cp, -ct * sp, st],
        [cf * sp + sf * st * cp, cf * cp - sf * st * sp, -sf * ct],
        [sf * sp - cf * st * cp, sf * cp + cf * st * sp, cf * ct],
    ]
}

/// L(q, q̇) = ½ vᵀMv + ½ ωᵀJω, v = Rᵀḃ, ω = Wη̇ (A3).
fn lagrangian(b: &Body, q: &[f64; 6], qd: &[f64; 6]) -> f64 {
    let r = rot(q[3], q[4], q[5]);
    let v: [f64; 3] = std::array::from_fn(|i| (0..3).map(|k| r[k][i] * qd[k]).sum());
    let (st, ct) = q[4].sin_cos();
    let (sp, cp) = q[5].sin_cos();
    let w = [
        ct * cp * qd[3] + sp * qd[4],
        -ct * sp * qd[3] + cp * qd[4],
        st * qd[3] + qd[5],
    ];
    let m = b.effective_mass;
    let j = b.effective_inertia;
    0.5 * (0..3)
        .map(|i| m[i] * v[i] * v[i] + j[i] * w[i] * w[i])
        .sum::<f64>()
}

/// Q(q, u) = (R F, Wᵀ T).
fn force(q: &[f64; 6], u: &[f64]) -> [f64; 6] {
    let r = rot(q[3], q[4], q[5]);
    let (st, ct) = q[4].sin_cos();
    let (sp, cp) = q[5].sin_cos();
    let wt = [[ct * cp, -ct * sp, st], [sp, cp, 0.0], [0.0, 0.0, 1.0]];
    let mut f = [0.0; 6];
    for i in 0..3 {
        f[i] = (0..3).map(|k| r[i][k] * u[k]).sum();
        f[3 + i] = (0..3).map(|k| wt[i][k] * u[3 + k]).sum();
    }
    f
}

/// ∂f/∂x_i by fourth-order central differences (Richardson), f smooth.
fn d4(f: &dyn Fn(&[f64; 6]) -> f64, x: &[f64; 6], i: usize) -> f64 {
    // Truncation ~e⁴|L⁽⁵⁾|, round-off ~ε|L|/e: 2e-4 balances them at
    // ~1e-11 for |L| up to 1e4 (angles of order one).
    d4_step(f, x, i, 2e-4)
}

/// The same with step `e`.
fn d4_step(f: &dyn Fn(&[f64; 6]) -> f64, x: &[f64; 6], i: usize, e: f64) -> f64 {
    let at = |s: f64| {
        let mut y = *x;
        y[i] += s;
        f(&y)
    };
    (8.0 * (at(e) - at(-e)) - (at(2.0 * e) - at(-2.0 * e))) / (12.0 * e)
}

/// D1 L_d and D2 L_d of the midpoint rule, by (A12) and the chain rule.
fn d1_d2(b: &Body, q0: &[f64; 6], q1: &[f64; 6], h: f64) -> ([f64; 6], [f64; 6]) {
    let qm: [f64; 6] = std::array::from_fn(|i| 0.5 * (q0[i] + q1[i]));
    let v: [f64; 6] = std::array::from_fn(|i| (q1[i] - q0[i]) / h);
    let lq: [f64; 6] = std::array::from_fn(|i| d4(&|y| lagrangian(b, y, &v), &qm, i));
    // L is quadratic in the velocity, so central differences in v are exact
    // for any step: a long one keeps round-off (ε |L| / e) far below 1e-9.
    let lv: [f64; 6] = std::array::from_fn(|i| {
        d4_step(&|y| lagrangian(b, &qm, y), &v, i, 0.5 * (1.0 + v[i].abs()))
    });
    (
        std::array::from_fn(|i| 0.5 * h * lq[i] - lv[i]),
        std::array::from_fn(|i| 0.5 * h * lq[i] + lv[i]),
    )
}

/// The largest violation of spec §4–§5 by a trajectory (the discrete
/// equations, start and terminal conditions of every variant, the grid, the
/// pitch bound, the actuation), and its cost C_d; asserts the objective.
fn independent_check(inst: &FishInstance, r: &StrikeResult) -> (f64, f64) {
    let b = &inst.body;
    let s = &inst.spec;
    let n = r.best.q.len();
    let h = r.best.h;
    let q: Vec<[f64; 6]> = r
        .best
        .q
        .iter()
        .map(|v| std::array::from_fn(|i| v[i]))
        .collect();
    let u = &r.best.u;
    let f: Vec<[f64; 6]> = (0..n).map(|k| force(&q[k], &u[k])).collect();
    let fpm = |k: usize, i: usize| 0.25 * h * (f[k][i] + f[k + 1][i]); // f⁻_k = f⁺_k (A16)
    let mut worst = 0.0f64;
    let qi: [f64; 6] = std::array::from_fn(|i| s.start_q[i]);
    let vi: [f64; 6] = std::array::from_fn(|i| s.start_qdot[i]);
    let p_start = momentum(b, &qi, &vi);
    let stages: Vec<_> = (0..n - 1).map(|k| d1_d2(b, &q[k], &q[k + 1], h)).collect();
    for i in 0..6 {
        worst = worst.max((p_start[i] + stages[0].0[i] + fpm(0, i)).abs()); // (A14)
        worst = worst.max((q[0][i] - s.start_q[i]).abs());
        if let Some(v) = s.end_q[i] {
            worst = worst.max((q[n - 1][i] - v).abs());
        }
    }
    for k in 1..n - 1 {
        for i in 0..6 {
            worst =
                worst.max((stages[k - 1].1[i] + stages[k].0[i] + fpm(k - 1, i) + fpm(k, i)).abs()); // (A13)
        }
    }
    // The end (A15): with q̇_F prescribed, −p(q_{N−1}, q̇_F) + D2 L_d(q_{N−2},
    // q_{N−1}) + f⁺_{N−2} = 0; free, the same equation defines the final
    // momentum, and the reported final velocity must be the one it recovers.
    let v_end: [f64; 6] = std::array::from_fn(|i| s.end_qdot[i].unwrap_or(r.best.final_qdot[i]));
    let p_end = momentum(b, &q[n - 1], &v_end);
    for (i, p) in p_end.iter().enumerate() {
        worst = worst.max((-p + stages[n - 2].1[i] + fpm(n - 2, i)).abs());
        if let Some(v) = s.end_qdot[i] {
            worst = worst.max((r.best.final_qdot[i] - v).abs());
        }
    }
    // A head-only terminal: the nose b_{N−1} + R_{N−1} (l1, 0, 0)ᵀ = s_F (§5).
    for (name, target) in &s.end_outputs {
        assert_eq!(name, "nose", "an unknown terminal output");
        let e = &q[n - 1];
        let rr = rot(e[3], e[4], e[5]);
        for i in 0..3 {
            worst = worst.max((e[i] + rr[i][0] * b.semi_axes[0] - target[i]).abs());
            worst = worst.max((r.final_nose[i] - target[i]).abs());
        }
    }
    // The grid t_n = t_I + n h, with (N − 1) h the duration: fixed, or within
    // the time-free bounds.
    let duration = (n - 1) as f64 * h;
    for (k, t) in r.best.t.iter().enumerate() {
        worst = worst.max((t - r.best.t[0] - k as f64 * h).abs());
    }
    worst = worst.max((r.best.duration - duration).abs());
    match &s.free_time {
        None => worst = worst.max((duration - s.duration).abs()),
        Some(ft) => {
            worst = worst
                .max(ft.min_duration - duration)
                .max(duration - ft.max_duration)
        }
    }
    for qk in &q {
        worst = worst.max(qk[4].abs() - 84f64.to_radians());
    }
    for uk in u {
        for (i, free) in inst.actuation.mask.iter().enumerate() {
            if !free {
                worst = worst.max(uk[i].abs());
            }
        }
    }
    let a = b.cost_scale;
    let kk = |uk: &[f64]| {
        (0..3)
            .map(|i| uk[i] * uk[i] + (a[i] * uk[3 + i]).powi(2))
            .sum::<f64>()
    };
    let cost = h
        * (0..n)
            .map(|k| if k == 0 || k == n - 1 { 0.5 } else { 1.0 } * kk(&u[k]))
            .sum::<f64>();
    // The objective: C_d, plus w_T (N − 1) h for a time-free strike (§5).
    let objective = cost + s.free_time.as_ref().map_or(0.0, |ft| ft.weight * duration);
    assert!(
        (objective - r.best.objective).abs() <= 1e-12 * objective,
        "objective {} recomputed as {objective}",
        r.best.objective
    );
    (worst, cost)
}

/// p(q, q̇) = ∂L/∂q̇; L is quadratic in q̇, so central differences are exact
/// for any step, and a long one keeps round-off far below 1e-9.
fn momentum(b: &Body, q: &[f64; 6], qd: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| d4_step(&|y| lagrangian(b, q, y), qd, i, 0.5 * (1.0 + qd[i].abs())))
}

/// Asserts that `r` meets spec §4–§5 to 1e-9 and reports its cost as
/// recomputed; returns the largest violation.
fn assert_meets_spec(inst: &FishInstance, r: &StrikeResult) -> f64 {
    let (worst, cost) = independent_check(inst, r);
    assert!(worst < 1e-9, "violation {worst:.3e}");
    assert!((cost - r.best.cost).abs() <= 1e-12 * cost);
    worst
}

// ---------------------------------------------------------------------------

#[test]
fn the_default_multistart_finds_the_best_known_optimum_and_it_satisfies_the_spec() {
    let inst = reference();
    let r = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    eprintln!(
        "reference instance: cost {:.6} from `{}`, reached by {} of {} starts in {:.1} ms",
        r.best.cost,
        r.best_start,
        r.reached_best,
        r.starts.len(),
        1e3 * r.total_seconds
    );
    assert!(
        (r.best.cost - BEST_KNOWN).abs() < 0.01,
        "cost {}",
        r.best.cost
    );
    assert!(
        r.reached_best >= 2,
        "only {} starts reached the best optimum",
        r.reached_best
    );
    let (worst, cost) = independent_check(&inst, &r);
    eprintln!(
        "independent recomputation: largest violation {worst:.2e}, cost {cost:.9} vs {:.9}",
        r.best.cost
    );
    assert!(worst < 1e-9, "largest violation {worst:e}");
    assert!((cost - r.best.cost).abs() < 1e-9 * cost);
    assert!(!r.pitch_bound_active);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn both_local_optima_agree_with_the_ipopt_reference() {
    // problems/benches/ipopt/reference_n40.json: the two N = 40 optima that
    // CasADi + IPOPT found from several guesses (an independent implementation).
    let text = include_str!("../problems/benches/ipopt/reference_n40.json");
    let refs: serde_json::Value = serde_json::from_str(text).unwrap();
    let inst = reference();
    for (guess, reference) in [(Guess::Quadratic, &refs[0]), (Guess::Linear, &refs[1])] {
        let r = solve_from(&inst, Starts::Single(guess));
        let objective = reference["objective"].as_f64().unwrap();
        let mut dq = 0.0f64;
        let mut du = 0.0f64;
        for k in 0..40 {
            for i in 0..6 {
                dq = dq.max((r.best.q[k][i] - reference["q"][k][i].as_f64().unwrap()).abs());
                du = du.max((r.best.u[k][i] - reference["u"][k][i].as_f64().unwrap()).abs());
            }
        }
        let dv = (0..6)
            .map(|i| (r.best.final_qdot[i] - reference["final_qdot"][i].as_f64().unwrap()).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{guess:?}: cost {:.9} vs IPOPT {objective:.9}; max |Δq| {dq:.1e}, max |Δu| {du:.1e}, max |Δq̇_F| {dv:.1e}",
            r.best.cost
        );
        assert!((r.best.cost - objective).abs() <= 1e-6 * objective);
        assert!(dq < 1e-6 && du < 1e-4 && dv < 1e-5);
    }
}

#[test]
fn every_variant_from_the_straight_line_matches_or_beats_ipopt() {
    // problems/benches/ipopt/variants_n40.json (`run.sh --instance ...
    // --summary`): for an instance of every variant of spec §5, the optimum
    // CasADi + IPOPT reaches from the same straight line; where dmoc's is
    // another one, IPOPT re-solved from dmoc's optimum and stayed there — a
    // local optimum of the independent formulation too.
    let text = include_str!("../problems/benches/ipopt/variants_n40.json");
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = v["comparisons"].as_array().unwrap();
    let mut variants = std::collections::BTreeSet::new();
    for c in cases {
        let file = c["file"].as_str().unwrap();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let inst = instance::parse(&std::fs::read_to_string(&path).unwrap(), file).unwrap();
        variants.insert(format!("{:?} {}", inst.variant, inst.actuation.name));
        let r = solve_from(&inst, Starts::Single(Guess::Linear));
        let ipopt = c["ipopt"]["objective"].as_f64().unwrap();
        assert!(c["ipopt"]["success"].as_bool().unwrap(), "{file}");
        let confirmed = match c["optima"].as_str().unwrap() {
            "equal" => ipopt,
            "dmoc lower" => {
                let again = &c["dmoc"]["ipopt_from_dmoc"];
                assert!(again["success"].as_bool().unwrap(), "{file}");
                again["objective"].as_f64().unwrap()
            }
            other => panic!("{file}: IPOPT's optimum is {other}"),
        };
        let (worst, cost) = independent_check(&inst, &r);
        eprintln!(
            "{file}: dmoc {:.6} in {} iterations, IPOPT from the line {ipopt:.6}, confirmed {confirmed:.6}; violation {worst:.1e}",
            r.best.objective, r.best.iterations
        );
        assert!(
            (r.best.objective - confirmed).abs() <= 1e-6 * confirmed,
            "{file}"
        );
        assert!(r.best.objective <= ipopt * (1.0 + 1e-6), "{file}");
        assert!(worst < 1e-9, "{file}: largest violation {worst:e}");
        assert!((cost - r.best.cost).abs() <= 1e-9 * cost, "{file}");
    }
    // Every terminal, final velocity, duration and actuation kind is there.
    for kind in [
        "Strike rua",
        "Strike eua",
        "Strike mask",
        "HeadOnly full",
        "FixedVelocity full",
        "TimeFree full",
    ] {
        assert!(variants.contains(kind), "{kind} missing: {variants:?}");
    }
}

#[test]
fn underactuated_strikes_keep_their_missing_controls_at_zero_and_cost_more() {
    let inst = reference();
    let full = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    for (mode, zero) in [(Actuation::RUA, [1usize, 5]), (Actuation::EUA, [0, 3])] {
        let under = inst.with_actuation(mode);
        let r = solve_from(&under, Starts::Multistart(solve::default_starts(&under)));
        for u in &r.best.u {
            for i in zero {
                assert_eq!(u[i], 0.0, "{} control {i}", mode.name);
            }
        }
        let (worst, cost) = independent_check(&under, &r);
        eprintln!(
            "{}: cost {:.3} ({:+.0}% of full {:.3}), {} starts reached it, violation {worst:.1e}",
            mode.name,
            r.best.cost,
            100.0 * (r.best.cost / full.best.cost - 1.0),
            full.best.cost,
            r.reached_best
        );
        assert!(r.best.cost >= full.best.cost * (1.0 - 1e-9));
        assert!(worst < 1e-9 && (cost - r.best.cost).abs() < 1e-9 * cost);
    }
}

#[test]
fn prescribing_the_optimal_final_velocity_returns_the_same_optimum() {
    let inst = reference();
    let free = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    let mut fixed = inst.clone();
    fixed.variant = Variant::FixedVelocity;
    fixed.spec.end_qdot = free.best.final_qdot.iter().map(|v| Some(*v)).collect();
    let r = solve_from(&fixed, Starts::Trajectory(as_guess(&free)));
    let dq = max_diff(&r.best.q, &free.best.q);
    eprintln!(
        "fixed final velocity: cost {:.9} vs free {:.9}, max |Δq| {dq:.1e}",
        r.best.cost, free.best.cost
    );
    assert!((r.best.cost - free.best.cost).abs() <= 1e-8 * free.best.cost);
    assert!(dq < 1e-7);
    // And from a plain guess it finds the same optimum too (the branch is pinned by q̇_F).
    let plain = solve_from(&fixed, Starts::Multistart(solve::default_starts(&fixed)));
    assert!((plain.best.cost - free.best.cost).abs() <= 1e-6 * free.best.cost);
}

#[test]
fn a_prescribed_final_velocity_holds_with_a_full_and_with_a_head_only_terminal() {
    // Coming to a near stop, backing at 2 cm/s: far from the free optimum's
    // final velocity, so (A15) is what shapes the end of the strike.
    let stop = "qdot = [-2.0, 0.0, 0.0, 0.0, 0.0, 0.0]";
    let end = "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]";
    let free = solve_from(&reference(), Starts::Multistart(2));
    for (label, terminal, variant) in [
        (
            "full terminal",
            format!("{end}\n{stop}"),
            Variant::FixedVelocity,
        ),
        (
            "head-only",
            format!("nose = [1.1, 1.5, 1.0]\n{stop}"),
            Variant::HeadOnly,
        ),
    ] {
        let text = REFERENCE_INSTANCE.replace(end, &terminal);
        let inst = instance::parse(&text, label).unwrap();
        assert_eq!(inst.variant, variant);
        let r = solve_defaults_all_optimal(&inst, label);
        let worst = assert_meets_spec(&inst, &r);
        eprintln!(
            "{label} with q̇_F prescribed: cost {:.6} (free final velocity {:.6}), violation {worst:.1e}",
            r.best.cost, free.best.cost
        );
        assert_eq!(r.best.final_qdot, [-2.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        // The check sees a final velocity off by a micrometre per second.
        let mut off = r.clone();
        off.best.final_qdot[0] += 1e-6;
        assert!(independent_check(&inst, &off).0 > 1e-7);
    }
    // With the final velocity free, the reported one must be the velocity
    // that the final momentum of (A15) recovers.
    assert_meets_spec(&reference(), &free);
    let mut off = free.clone();
    off.best.final_qdot[5] += 1e-6;
    assert!(independent_check(&reference(), &off).0 > 1e-7);
}

/// The head-only instance with the nose target of the full-terminal optimum.
fn head_only_of(inst: &FishInstance, full: &StrikeResult) -> FishInstance {
    let mut head = inst.clone();
    head.variant = Variant::HeadOnly;
    head.spec.end_q = vec![None; 6];
    head.spec.end_outputs = vec![("nose".into(), full.final_nose.to_vec())];
    head
}

/// A gentle manoeuvre: slow down and rise a little, with a slight roll.
fn gentle() -> FishInstance {
    let text = REFERENCE_INSTANCE.replace(
        "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]",
        "q = [2.5, 0.3, 0.2, 0.1, 0.1, 0.05]",
    );
    instance::parse(&text, "gentle").unwrap()
}

#[test]
fn the_head_only_strike_is_no_costlier_than_the_full_terminal_one() {
    // On a gentle manoeuvre: converged, and cheaper.
    let inst = gentle();
    let full = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    let head = head_only_of(&inst, &full);
    let r = solve_from(&head, Starts::Trajectory(as_guess(&full)));
    let target = full.final_nose;
    let dn = (0..3)
        .map(|i| (r.final_nose[i] - target[i]).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "gentle head-only: cost {:.3} vs full terminal {:.3} ({:.0}% cheaper) in {} iterations; nose error {dn:.1e}",
        r.best.cost,
        full.best.cost,
        100.0 * (1.0 - r.best.cost / full.best.cost),
        r.best.iterations
    );
    assert!(r.best.cost <= full.best.cost * (1.0 + 1e-9));
    assert!(dn < 1e-9);

    // On the reference instance's reversal (the free orientation pitches the
    // body towards the Euler-angle singularity, spec §6): certified too.
    let inst = reference();
    let full = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    let head = head_only_of(&inst, &full);
    let r = solve_from(&head, Starts::Trajectory(as_guess(&full)));
    let theta_max = r.best.q.iter().map(|q| q[4].abs()).fold(0.0, f64::max);
    eprintln!(
        "reference head-only: {} iterations, cost {:.3} vs full terminal {:.3}, largest |θ| {theta_max:.4} (bound {:.4})",
        r.best.iterations,
        r.best.cost,
        full.best.cost,
        84f64.to_radians()
    );
    assert_meets_spec(&head, &r);
    assert!(r.best.cost <= full.best.cost);
}

/// A random head-only instance on which the KKT factorization once
/// eliminated the three nose rows before their variables: the pivots were
/// `−δ_c`, the multipliers lost four digits at the solution, and the solve
/// sat at KKT error 2e-5 until its iteration limit.
const STALLED_HEAD_ONLY: &str = r#"
[body]
semi_axes = [4.761077783370107, 0.44923697708090443, 0.9068785537900794]
[time]
duration = 0.626654838811109
nodes = 40
[start]
q = [0, 0, 0, -0.12873805374227057, -0.04041719941425781, -0.13684122249913577]
qdot = [10.288946711812867, 0.33555747937108404, -1.2422407766183499, 0, 0, 0]
[end]
nose = [1.1475629434560748, 1.8535435332863028, 1.5206315709309912]
"#;

#[test]
fn a_head_only_strike_converges_from_the_straight_line() {
    let inst = instance::parse(STALLED_HEAD_ONLY, "head-only").unwrap();
    let r = solve_from(&inst, Starts::Single(Guess::Linear));
    let target = &inst.spec.end_outputs[0].1;
    let dn = (0..3)
        .map(|i| (r.final_nose[i] - target[i]).abs())
        .fold(0.0, f64::max);
    let worst = assert_meets_spec(&inst, &r);
    eprintln!(
        "head-only from the straight line: {} iterations, cost {:.6}, nose error {dn:.1e}, violation {worst:.1e}",
        r.best.iterations, r.best.cost
    );
    assert!(dn < 1e-9);
    // The default multistart (shaped starts and full-terminal seeds) is no costlier.
    let best = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    assert!(best.best.cost <= r.best.cost * (1.0 + 1e-9));
}

#[test]
fn the_time_free_optimum_with_its_duration_fixed_gives_the_same_cost() {
    let inst = reference();
    let mut free = inst.clone();
    free.variant = Variant::TimeFree;
    free.spec.free_time = Some(FreeTime {
        min_duration: 0.2,
        max_duration: 1.5,
        weight: 1.0e5,
    });
    let r = solve_from(&free, Starts::Multistart(solve::default_starts(&free)));
    let mut fixed = inst.clone();
    fixed.spec.duration = r.best.duration;
    assert_meets_spec(&free, &r);
    let g = solve_from(&fixed, Starts::Trajectory(as_guess(&r)));
    eprintln!(
        "time-free: duration {:.6} s, cost {:.6} + time term {:.6}; re-solved fixed: cost {:.6}",
        r.best.duration,
        r.best.cost,
        r.best.objective - r.best.cost,
        g.best.cost
    );
    assert!(
        (r.best.objective - r.best.cost - 1.0e5 * r.best.duration).abs() < 1e-6 * r.best.objective
    );
    assert!(r.best.duration > 0.2 && r.best.duration < 1.5);
    assert!((g.best.cost - r.best.cost).abs() <= 1e-7 * r.best.cost);
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn on_an_instance_with_a_single_optimum_linear_and_quadratic_guesses_agree() {
    let inst = gentle();
    let all = solve_from(&inst, Starts::Multistart(solve::STARTS.len()));
    assert_eq!(all.reached_best, all.starts.len(), "{:?}", all.starts);
    let lin = solve_from(&inst, Starts::Single(Guess::Linear));
    let quad = solve_from(&inst, Starts::Single(Guess::Quadratic));
    let (mut dpos, mut dang) = (0.0f64, 0.0f64);
    for k in 0..inst.spec.nodes {
        for i in 0..6 {
            let d = (lin.best.q[k][i] - quad.best.q[k][i]).abs();
            if i < 3 {
                dpos = dpos.max(d)
            } else {
                dang = dang.max(d)
            }
        }
    }
    eprintln!(
        "single optimum: every one of {} starts reached it; linear vs quadratic: {dpos:.1e} cm, {dang:.1e} rad",
        all.starts.len()
    );
    assert!(dpos < 1e-6 && dang < 1e-6);
}

#[test]
fn the_cost_converges_at_second_order_along_one_branch() {
    let inst = reference();
    let best = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    let costs: Vec<(f64, f64)> = [10usize, 20, 40, 80]
        .iter()
        .map(|&n| {
            let r = solve_from(&inst.with_nodes(n), Starts::Trajectory(as_guess(&best)));
            (r.best.h, r.best.cost)
        })
        .collect();
    // Richardson: successive differences shrink by about 4 per halving of h.
    let d: Vec<f64> = costs.windows(2).map(|w| (w[0].1 - w[1].1).abs()).collect();
    let ratios: Vec<f64> = d.windows(2).map(|w| w[0] / w[1]).collect();
    eprintln!("costs {costs:?}; difference ratios {ratios:?}");
    for r in &ratios {
        assert!((3.3..4.8).contains(r), "ratio {r}");
    }
}

#[test]
fn the_resolution_check_refines_along_the_branch_at_second_order_and_flags_a_coarse_grid() {
    let inst = reference();
    let best = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    let mut changes = Vec::new();
    for n in [5usize, 10, 20, 40] {
        let level = inst.with_nodes(n);
        let mut r = solve_from(&level, Starts::Trajectory(as_guess(&best)));
        solve::check_resolution(&level, &mut r, &Settings::default()).unwrap();
        let c = r.resolution.clone().expect("an optimum is checked");
        assert_eq!((c.nodes, c.fine_nodes), (n, 2 * n - 1));
        assert_eq!(c.status, Status::Optimal, "N = {n}");
        // The refinement is the optimum of the finer grid on the same
        // branch: a plain solve there from the coarse trajectory (no
        // multipliers) reaches the same objective.
        let fine = solve_from(
            &inst.with_nodes(2 * n - 1),
            Starts::Trajectory(as_guess(&r)),
        );
        assert!(
            (fine.best.objective - c.fine_objective).abs() <= 1e-6 * c.fine_objective,
            "N = {n}: {} against {}",
            fine.best.objective,
            c.fine_objective
        );
        let expected = (c.fine_objective - r.best.objective) / r.best.objective;
        assert!((c.relative_change - expected).abs() <= 1e-12);
        // Only an optimum found wanting is warned about, and then by the
        // check; a resolved one loses the trajectory's signs.
        match c.warning() {
            Some(w) => assert!(!c.resolved && r.warnings.contains(&w), "N = {n}"),
            None => assert!(
                c.resolved && r.warnings.is_empty(),
                "N = {n}: {:?}",
                r.warnings
            ),
        }
        changes.push((n, c.relative_change, c.resolved));
    }
    eprintln!("(N, relative change, resolved): {changes:?}");
    // Second order: the change shrinks by about 4 per halving of h.
    for w in changes[1..].windows(2) {
        let ratio = w[0].1 / w[1].1;
        assert!((3.5..4.7).contains(&ratio), "{w:?}: ratio {ratio}");
    }
    // Five nodes are too few for the reference strike; 10 and more suffice.
    assert!(!changes[0].2 && changes[0].1.abs() > dmoc::resolution::RESOLVED_CHANGE);
    assert!(changes[1..].iter().all(|c| c.2));
}

/// A random `eua` instance on which the KKT's tiny-pivot test (then at
/// `1e-14 · max|K|`) took the small Schur complements of the yaw rows for
/// zero: six of its eleven default starts crept on convexified QP steps to
/// the iteration limit (21 s in all).
const CREEPING_EUA: &str = r#"
[body]
semi_axes = [4.438600337356053, 0.39877507339737905, 0.7946114936089737]
[time]
duration = 0.4679405793740938
nodes = 40
[start]
q = [0, 0, 0, 0.13564736497969043, 0.2892219034944907, -0.019009064673345677]
qdot = [6.448075301739306, -0.9370284486096545, 0.6184871630569071, 0, 0, 0]
[end]
q = [-3.7510696048324688, 0.8345237160047989, 0.9264549008424341, -0.30555143774406485, 0.2915135217013879, -0.7694175763012704]
[actuation]
mode = "eua"
"#;

#[test]
fn every_shaped_start_of_an_eua_strike_converges_and_a_random_one_that_fails_says_why() {
    let inst = instance::parse(CREEPING_EUA, "eua").unwrap();
    // Every shaped start and the first five random ones (the default before
    // `SURGELESS_STARTS`) end optimal; of the ten random starts after them
    // two end `numerical_error` (random-9, random-15), each with its reason.
    let r = solve_defaults_ending(&inst, "eua", &[Status::Optimal, Status::NumericalError]);
    let randoms = starts_of(&r)
        .iter()
        .filter(|s| s.name.starts_with("random-"))
        .count();
    assert_eq!(randoms, solve::SURGELESS_STARTS - solve::STARTS.len());
    for s in starts_of(&r) {
        let random_index = s
            .name
            .strip_prefix("random-")
            .map(|i| i.parse::<usize>().expect("a numbered random start"));
        if random_index.is_none_or(|i| i <= 5) {
            assert_eq!(s.status, Status::Optimal, "{s:?}");
        } else if s.status != Status::Optimal {
            assert!(!s.message.is_empty(), "{s:?}");
        }
    }
    assert_meets_spec(&inst, &r);
    for u in &r.best.u {
        assert!(u[0] == 0.0 && u[3] == 0.0, "F1 = T1 = 0 exactly");
    }
}

/// A fully actuated strike that turns its heading by 2.49 rad
/// (`robustness.py --spread wide --seed 201`, instance 1): its cheapest
/// optimum known pitches over to the bound while rolling.
const FAR_TURN: &str = r#"
[body]
semi_axes = [4.791035839319969, 0.4215308109317145, 1.0757500041298402]
[time]
duration = 0.5196140466008135
nodes = 40
[start]
q = [0, 0, 0, -0.29106082420331103, 0.310000622361995, 0.12410787379465749]
qdot = [6.371772095358528, -1.4215680382649256, 0.5170243600954239, 0.16594696920061192, 0, 0.02986835546582689]
[end]
q = [-5.170495698616758, -3.1923673461155673, 0.6882676790458304, -0.9412162859739222, -0.32870801381783327, -2.3673288341473526]
[actuation]
mode = "full"
"#;

#[test]
fn a_strike_that_turns_far_pitches_over_and_its_turning_starts_find_that() {
    let inst = instance::parse(FAR_TURN, "far turn").unwrap();
    assert!(solve::adds_pitch_over_turns(&inst));
    assert!(solve::adds_pitch_over_turns(
        &inst.with_actuation(Actuation::EUA)
    ));
    assert!(!solve::adds_pitch_over_turns(
        &inst.with_actuation(Actuation::RUA)
    ));
    assert!(!solve::adds_pitch_over_turns(&reference()));
    let r = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    let turns: Vec<&str> = solve::PITCH_OVER_TURNS.iter().map(|t| t.0).collect();
    let names = start_names(&r);
    assert_eq!(&names[solve::DEFAULT_STARTS..], &turns[..]);
    let shaped = best_of_shaped(&r);
    eprintln!(
        "far turn: {:.6} from `{}` against {shaped:.6} for the shaped starts, in {:.2} s",
        r.best.cost, r.best_start, r.total_seconds
    );
    assert!(turns.contains(&r.best_start.as_str()), "{}", r.best_start);
    assert!(r.best.cost < 0.8 * shaped, "{} vs {shaped}", r.best.cost);
    assert!(
        (r.best.cost - 306628.604976).abs() < 1e-3,
        "cost {}",
        r.best.cost
    );
    // Pitched over: the optimum rests on the 84° bound, and says so.
    assert!(r.pitch_bound_active);
    assert_meets_spec(&inst, &r);
}

/// A fully actuated strike on a coarse grid (`robustness.py --spread wide
/// --seed 2205`, instance 4, N = 30): every shaped start and every basin hop
/// around their best end at 200438.34, and a cheaper optimum that rolls to
/// −1.2 rad mid-strike (the shaped starts' optimum stays above −0.4) is
/// reached from random starts only.
const COARSE_ROLL: &str = r#"
[body]
semi_axes = [4.141660070656516, 0.4043900097955475, 1.0782507787226554]
[time]
duration = 0.5468415379703686
nodes = 30
[start]
q = [0, 0, 0, 0.10651818066642632, -0.21876607511363988, -0.23800232292468956]
qdot = [12.506498900251293, 0.14259536156270647, -2.1795046913696305, 0.33545957784503333, 0, 0.20042180575213975]
[end]
q = [-5.292505212054162, 1.5656512084271785, -0.053907965013371584, 0.0005332448357768804, 0.07946287915807682, 0.5752333115505004]
[actuation]
mode = "full"
"#;

#[test]
fn a_coarse_fully_actuated_strike_gets_random_starts_and_they_find_its_best() {
    let inst = instance::parse(COARSE_ROLL, "coarse roll").unwrap();
    let k = solve::default_starts(&inst);
    assert!(solve::adds_coarse_random_starts(&inst, k));
    // Not on the paper's grid, not with fewer starts than the default (the
    // seeds of underactuated strikes), not underactuated or head-only.
    assert!(!solve::adds_coarse_random_starts(&reference(), k));
    assert!(!solve::adds_coarse_random_starts(&inst, 2));
    assert!(!solve::adds_coarse_random_starts(
        &inst.with_actuation(Actuation::RUA),
        solve::default_starts(&inst.with_actuation(Actuation::RUA))
    ));
    let r = solve_from(&inst, Starts::Multistart(k));
    let names = start_names(&r);
    assert_eq!(
        &names[solve::DEFAULT_STARTS..],
        &["random-1", "random-2", "random-3", "random-4"],
        "{names:?}"
    );
    let shaped = best_of_shaped(&r);
    eprintln!(
        "coarse roll: {:.6} from `{}` against {shaped:.6} for the shaped starts, in {:.2} s",
        r.best.cost, r.best_start, r.total_seconds
    );
    assert!(r.best_start.starts_with("random-"), "{}", r.best_start);
    assert!(
        (r.best.cost - 199491.614487).abs() < 1e-3,
        "cost {}",
        r.best.cost
    );
    assert!(
        (shaped - 200438.336206).abs() < 1e-3,
        "the shaped starts' best {shaped}"
    );
    let roll = r.best.q.iter().map(|q| q[3]).fold(f64::INFINITY, f64::min);
    assert!(roll < -1.0, "the cheaper optimum rolls far: min φ = {roll}");
    assert_meets_spec(&inst, &r);
    // With more starts asked for, the four come after the numbered random ones.
    let wide = solve_from(&inst, Starts::Multistart(solve::STARTS.len() + 2));
    let names = start_names(&wide);
    assert_eq!(
        &names[solve::STARTS.len()..],
        &[
            "random-1", "random-2", "random-3", "random-4", "random-5", "random-6"
        ],
        "{names:?}"
    );
}

/// An `eua` strike that turns its heading by 2.08 rad (`robustness.py
/// --spread wide --seed 303`, instance 0): its cheapest optimum known comes
/// from two pitch-over turns. Two other turns were wild — their
/// multipliers blew up (dual infeasibility 1e15, penalty 1e16) and every
/// iteration was a clarabel QP cut by the line search: before solves
/// stopped on diverged multipliers, one of them ran 242 such iterations
/// (8 s) until the stall test stopped it; once blown-up multipliers were
/// reset to their least-squares estimate, both went on to (costlier)
/// optima. Since the symmetric Hessians of `dmoc::sym_dual` neither
/// diverges, and `pitch-over-, yaw-` stalls instead.
const WILD_TURNS_EUA: &str = r#"
[body]
semi_axes = [4.9365302993810545, 0.45365311760426524, 0.7946725761553498]
[time]
duration = 0.37884461724702123
nodes = 40
[start]
q = [0, 0, 0, 0.20238406834161166, -0.1180617685798257, 0.08620435137691723]
qdot = [11.676468382498737, -0.9183309979505356, -0.23340019060526895, 0.37573195340500354, 0, 0.34084494907294427]
[end]
q = [3.9385274001052473, 3.2625641013076256, 2.1218827611478477, -0.03635716270909661, -0.5077027683816178, 2.1639315923839906]
[actuation]
mode = "eua"
"#;

/// The start of the pitch-over turn `name` ([`solve::PITCH_OVER_TURNS`]):
/// its bumps on the straight line, clamped to the bounds.
fn turn_start(nlp: &dmoc::transcription::Dmoc<'_>, name: &str) -> Vec<f64> {
    let (_, bumps) = solve::PITCH_OVER_TURNS
        .iter()
        .find(|t| t.0 == name)
        .expect("a listed turn");
    let mut x = nlp.guess(Guess::Linear, None);
    for &(c, a) in bumps {
        nlp.add_sine(&mut x, c, 1, a);
    }
    nlp.clamp(&mut x);
    x
}

#[test]
fn an_eua_strike_that_turns_far_is_found_by_its_turns_and_a_failed_turn_says_why() {
    let inst = instance::parse(WILD_TURNS_EUA, "eua far turn").unwrap();
    assert!(solve::adds_pitch_over_turns(&inst));
    let r = solve_defaults_ending(
        &inst,
        "eua far turn",
        &[Status::Optimal, Status::NumericalError],
    );
    assert!(
        r.best_start.starts_with("pitch-over+, yaw"),
        "{}",
        r.best_start
    );
    assert!(
        (r.best.cost - 502301.342136).abs() < 1e-3,
        "cost {}",
        r.best.cost
    );
    // Every start says why it ended, with its violation: the optimal ones,
    // and the one that does not reach an optimum (`pitch-over-, yaw-`
    // stalls), also as a start of a multistart of its own. (The wild
    // `pitch-over-, roll+` diverged here until the symmetric Hessians of
    // `dmoc::sym_dual`, and the reset of blown-up multipliers rescued it;
    // it now reaches an optimum without either.)
    for s in r.starts.iter().filter(|s| s.status == Status::Optimal) {
        assert!(
            s.primal_infeasibility <= 1e-8,
            "{}: {}",
            s.name,
            s.primal_infeasibility
        );
    }
    let failed: Vec<&StartRun> = starts_of(&r)
        .iter()
        .filter(|s| s.status != Status::Optimal)
        .collect();
    assert!(
        !failed.is_empty(),
        "every start ends optimal: the test lost its point"
    );
    let sys = solve::build_system(&inst).unwrap();
    let nlp = dmoc::transcription::Dmoc::new(sys.as_ref(), inst.spec.clone()).unwrap();
    for run in failed {
        assert_eq!(
            run.status,
            Status::NumericalError,
            "{}: {}",
            run.name,
            run.message
        );
        assert!(run.primal_infeasibility.is_finite(), "{}", run.name);
        assert!(run.primal_infeasibility > 0.0, "{}", run.name);
        assert!(!run.reached_best);
        assert!(!run.message.is_empty());
        let start = dmoc::sqp::Start::cold(turn_start(&nlp, &run.name));
        let named = [dmoc::multistart::NamedStart {
            name: run.name.clone(),
            start: dmoc::ocp::StartPoint::Point(start),
        }];
        let ms = dmoc::multistart::solve(sys.as_ref(), &inst.spec, &Settings::default(), &named)
            .unwrap();
        let alone = &ms.runs[0];
        assert_eq!(alone.status, run.status, "{}", alone.message);
        assert_eq!(alone.message, run.message);
        assert!(!alone.reached_best && ms.best.is_none());
    }
    for u in &r.best.u {
        assert!(u[0] == 0.0 && u[3] == 0.0, "F1 = T1 = 0 exactly");
    }
    assert_meets_spec(&inst, &r);
}

/// A random head-only instance (`robustness.py --seed 2 --count 1 --kinds
/// nose`) with many optima: 5361.59, 6270.08, 7241.15, 7985.97, ... The
/// `yaw+` start once took a Newton step that no step length could accept
/// (the line search failed at iteration 19) until such iterations were
/// retried with more regularization; a start may still creep towards a
/// costlier optimum until the iteration limit (`surge` does), and the
/// `pitch-over-` start, clamped at the pitch bound, is wild: its multipliers
/// and `δ_w` grow fourfold an iteration until clarabel gives up
/// (`numerical_error` at iteration 27).
const RUGGED_HEAD_ONLY: &str = r#"
[body]
semi_axes = [4.9340514078338735, 0.4895654974118699, 0.7169654103180426]
[time]
duration = 0.8974097814748714
nodes = 40
[start]
q = [0, 0, 0, -0.16605120193643136, 0.20129932687766977, 0.0943879956274093]
qdot = [10.018382408641326, -0.3837270848217116, -0.18216750296461282, 0, 0, 0]
[end]
nose = [4.574861809678901, 0.32481606844801236, -0.10404282436298606]
[actuation]
mode = "full"
"#;

#[test]
fn a_rugged_head_only_strike_finds_its_best_and_its_starts_end_as_they_should() {
    let inst = instance::parse(RUGGED_HEAD_ONLY, "head-only").unwrap();
    let r = solve_defaults_ending(
        &inst,
        "head-only",
        &[
            Status::Optimal,
            Status::IterationLimit,
            Status::NumericalError,
        ],
    );
    let status = |name: &str| r.starts.iter().find(|s| s.name == name).map(|s| s.status);
    assert_eq!(status("yaw+"), Some(Status::Optimal));
    let failed: Vec<&str> = starts_of(&r)
        .iter()
        .filter(|s| s.status == Status::NumericalError)
        .map(|s| s.name.as_str())
        .collect();
    assert!(
        failed.iter().all(|n| n.starts_with("pitch-over")),
        "{failed:?}"
    );
    assert!(
        (r.best.cost - 5361.594148).abs() < 1e-4,
        "cost {}",
        r.best.cost
    );
    assert_meets_spec(&inst, &r);
}

#[test]
fn continuation_in_n_reaches_the_optimum_of_the_fine_multistart() {
    let fine = reference().with_nodes(80);
    let k = solve::default_starts(&fine);
    let direct = solve_from(&fine, Starts::Multistart(k));
    let continued = solve_from(&fine, Starts::Continuation(k));
    eprintln!(
        "N = 80: direct {:.6} ({}, {:.3} s), continued {:.6} ({}, {:.3} s)",
        direct.best.cost,
        direct.best_start,
        direct.total_seconds,
        continued.best.cost,
        continued.best_start,
        continued.total_seconds
    );
    assert_meets_spec(&fine, &continued);
    assert_eq!(continued.best.q.len(), 80);
    assert!(
        (continued.best.objective - direct.best.objective).abs() <= 1e-6 * direct.best.objective,
        "continued {} against direct {}",
        continued.best.objective,
        direct.best.objective
    );
    // Only refinements of coarse optima ran on the fine grid, distinct ones.
    assert!(continued.starts.len() <= solve::REFINED_OPTIMA);
    assert_only_refinements(&continued);
    // The refinement stays on its branch: a few iterations from the coarse optimum.
    assert!(
        continued.best.iterations <= 10,
        "{}",
        continued.best.iterations
    );
}

/// Asserts that every run of a continuation refined a coarse optimum (none
/// is a start of a multistart on the fine grid).
fn assert_only_refinements(r: &StrikeResult) {
    assert!(
        r.starts
            .iter()
            .all(|s| s.name.ends_with(&format!("(N = {})", solve::COARSE_NODES))),
        "{:?}",
        r.starts
    );
}

#[test]
fn head_only_refinements_stay_on_their_branches() {
    // The reference strike with only the nose prescribed (1.105, 1.5, 1.0):
    // every coarse optimum refined to N = 160 with its multipliers carried
    // along converges in a few iterations (with zero multipliers, `H_qq = 0`
    // at the first step, one took up to the iteration limit at N = 80 and 160).
    let text = REFERENCE_INSTANCE.replace(
        "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]",
        "nose = [1.105, 1.5, 1.0]",
    );
    let inst = instance::parse(&text, "head-only").unwrap().with_nodes(160);
    let r = solve_from(&inst, Starts::Continuation(solve::default_starts(&inst)));
    eprintln!("{:?}", r.starts);
    assert_meets_spec(&inst, &r);
    assert!(!r.starts.is_empty() && r.starts.len() <= solve::REFINED_OPTIMA);
    for s in &r.starts {
        assert_eq!(s.status, Status::Optimal, "{s:?}");
        assert!(s.iterations <= 12, "{s:?}");
    }
}

#[test]
fn when_the_cheapest_coarse_optima_are_grid_artefacts_a_resolved_one_is_refined_too() {
    // `STALLING_HEAD_ONLY` (`c_nose_11_3` of the paper spread) at N = 80: its
    // three cheapest optima at N = 40 all swing a coordinate radians in one
    // step, grid artefacts whose refinements run into the iteration limit.
    let inst = instance::parse(STALLING_HEAD_ONLY, "artefact")
        .unwrap()
        .with_nodes(80);
    let k = solve::default_starts(&inst);
    let continued = solve_from(&inst, Starts::Continuation(k));
    eprintln!("{:?}\n{:?}", continued.starts, continued.warnings);
    assert_meets_spec(&inst, &continued);
    // Refinements only (no multistart fell back to the fine grid): the three
    // cheapest coarse branches and one more, resolved.
    assert_eq!(continued.starts.len(), solve::REFINED_OPTIMA + 1);
    assert_only_refinements(&continued);
    assert!(
        continued
            .warnings
            .iter()
            .any(|w| w.contains("cheapest coarse branch")),
        "the lost cheapest branch is reported: {:?}",
        continued.warnings
    );
    // The resolved branch is the answer, and it is the optimum of the
    // multistart on the fine grid itself.
    assert_eq!(
        continued.best_start,
        continued.starts[solve::REFINED_OPTIMA].name
    );
    let direct = solve_from(&inst, Starts::Multistart(k));
    eprintln!(
        "direct {:.6} ({:.2} s), continued {:.6} ({:.2} s)",
        direct.best.objective,
        direct.total_seconds,
        continued.best.objective,
        continued.total_seconds
    );
    assert!(
        continued.best.objective <= direct.best.objective * (1.0 + 1e-6),
        "continued {} against direct {}",
        continued.best.objective,
        direct.best.objective
    );
}

#[test]
fn continuation_on_a_coarse_instance_is_the_plain_multistart() {
    let inst = reference();
    let plain = solve_from(&inst, Starts::Multistart(6));
    let continued = solve_from(&inst, Starts::Continuation(6));
    assert_eq!(
        plain.best.objective.to_bits(),
        continued.best.objective.to_bits()
    );
    assert_eq!(plain.starts.len(), continued.starts.len());
}

/// A time-free `eua` strike (`robustness.py`'s wide `free` generator, seed
/// 53, third instance, actuation `eua`): its shaped starts' best optimum
/// costs 59287.35, the start from its fixed-duration optimum 58842.19. (The
/// strike of seed 8 that served here before, 120623.42 against 118480.22, has
/// a shaped start reach the seeded optimum since the free step's objective
/// scale.)
const TIME_FREE_EUA: &str = r#"
[body]
semi_axes = [4.08467302522818, 0.4942982973053903, 0.8613992214631583]
[time]
duration = 0.7985013229492641
nodes = 30
free = true
time_weight = 10000.0
duration_bounds = [0.2, 1.5]
[start]
q = [0, 0, 0, 0.23797744670219262, 0.07660242338981738, -0.0395988919554236]
qdot = [6.65169865294905, -1.4897963413692241, -1.483822206580467, 0.4403336315478541, 0, -0.33960198529877816]
[end]
q = [-1.0557008957919534, -0.2492834873130132, -0.02480435933375147, -1.1456661825685392, 0.3909925039672162, 0.08231071874347018]
[actuation]
mode = "eua"
"#;

#[test]
fn an_underactuated_time_free_strike_starts_from_its_fixed_duration_optimum_too() {
    const SEEDED: &str = "fixed-duration optimum";
    let inst = instance::parse(TIME_FREE_EUA, "time-free eua").unwrap();
    let r = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    let seeded = r
        .starts
        .iter()
        .find(|s| s.name == SEEDED)
        .expect("an underactuated time-free multistart has the seeded start");
    let shaped = starts_of(&r)
        .iter()
        .filter(|s| s.name != SEEDED && s.status == Status::Optimal)
        .map(|s| s.objective)
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "time-free eua: seeded {} {:.6}, best of the other starts {shaped:.6}, reported {:.6} in {:.2} s",
        seeded.status, seeded.objective, r.best.objective, r.total_seconds
    );
    assert_eq!(seeded.status, Status::Optimal);
    assert!(
        seeded.objective < shaped * (1.0 - 1e-3),
        "seeded {} against {shaped}",
        seeded.objective
    );
    assert!(r.best.objective <= seeded.objective * (1.0 + 1e-9));
    assert_eq!(r.best.status, Status::Optimal);
    assert!(r.best.duration >= 0.2 && r.best.duration <= 1.5);
    assert_meets_spec(&inst, &r);
    // Fully actuated, the shaped starts converge: no seeding solve.
    let full = inst.with_actuation(Actuation::FULL);
    let rf = solve_from(&full, Starts::Multistart(solve::default_starts(&full)));
    assert!(rf.starts.iter().all(|s| s.name != SEEDED));
}

/// The reference instance with a distant target, `q_F = (20, 10, −5, 1, 0.5,
/// 2)`: long Newton steps through curved constraints.
fn distant() -> FishInstance {
    let text = REFERENCE_INSTANCE.replace(
        "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]",
        "q = [20.0, 10.0, -5.0, 1.0, 0.5, 2.0]",
    );
    assert_ne!(text, REFERENCE_INSTANCE, "the reference's end line moved");
    instance::parse(&text, "distant").unwrap()
}

#[test]
fn a_strike_to_a_distant_target_finds_its_cheap_branch() {
    // Backtracking only along the straight line, the yawing start that
    // finds the cheap branch (292720.97) crept to the iteration limit and
    // the default reported 531154.26 — 81 % costlier. Backtracking along the
    // corrected arc `x + α d + α² d̂` as well, it converges.
    let inst = distant();
    let r = solve_from(&inst, Starts::Multistart(solve::default_starts(&inst)));
    eprintln!(
        "distant target: cost {:.6} from {} ({} of {} starts) in {:.2} s",
        r.best.cost,
        r.best_start,
        r.reached_best,
        r.starts.len(),
        r.total_seconds
    );
    assert!(
        r.best.cost <= 292720.97 * (1.0 + 1e-6),
        "cost {}",
        r.best.cost
    );
    assert_meets_spec(&inst, &r);
}

/// A random `eua` instance of the paper's spread (`problems/benches/
/// robustness.py`'s generator, seed 66, instance 2) whose cheapest optimum
/// known, 222947.22, no shaped start reaches: their best is 233502.07
/// (4.7 % costlier). It turns its heading by 0.6 rad, so no pitch-over
/// turns are added either. (The instances this test used before — seed 66,
/// instance 1, and the wide spread's seed 302, instance 1 — are reached by a
/// pitch-over start and by the pitch-over turns now.)
const EUA_BEYOND_SHAPES: &str = r#"
[body]
semi_axes = [3.7990557188975025, 0.48425533670238335, 0.9911034204068785]
[time]
duration = 0.8241743371050683
nodes = 40
[start]
q = [0, 0, 0, 0.1505814860854905, 0.17619267832139984, -0.037527584798645014]
qdot = [7.862599749296047, -0.19291677663797313, -1.9483044979569115, 0, 0, 0]
[end]
q = [-3.292845948751175, -0.10502938615691892, 0.5374893258628872, 0.24584337947491397, 0.06073974597037424, -0.6407390267874424]
[actuation]
mode = "eua"
"#;

/// The shaped starts' multistart (with the variant's seeded starts) and the
/// default one of `inst`; asserts that the default's best comes from a
/// random start, cheaper than `ratio` times the shaped best, at `expected`,
/// and meets the spec.
fn beyond_the_shapes(inst: &FishInstance, label: &str, ratio: f64, expected: f64) -> StrikeResult {
    // The starts alone (no basin hopping): what the random ones add.
    let plain = |starts: Starts| {
        let r = solve::solve_hopping(inst, &starts, &Settings::default(), None).unwrap();
        assert_eq!(r.best.status, Status::Optimal, "{}", r.best.message);
        r
    };
    let shaped = plain(Starts::Multistart(solve::STARTS.len()));
    let r = plain(Starts::Multistart(solve::default_starts(inst)));
    eprintln!(
        "{label} beyond the shapes: shaped {:.6}, default {:.6} from {} ({} of {} starts) in {:.2} s",
        shaped.best.cost,
        r.best.cost,
        r.best_start,
        r.reached_best,
        r.starts.len(),
        r.total_seconds
    );
    assert!(
        shaped.starts.iter().all(|s| !s.name.starts_with("random-")),
        "the shaped multistart has no random start"
    );
    assert!(r.best_start.starts_with("random-"), "{}", r.best_start);
    assert!(
        r.best.cost < ratio * shaped.best.cost,
        "default {} vs shaped {}",
        r.best.cost,
        shaped.best.cost
    );
    assert!(
        (r.best.cost - expected).abs() < 1e-3,
        "cost {}",
        r.best.cost
    );
    assert_meets_spec(inst, &r);
    r
}

#[test]
fn an_eua_strike_reaches_an_optimum_that_no_shaped_start_reaches() {
    let inst = instance::parse(EUA_BEYOND_SHAPES, "eua").unwrap();
    assert!(!solve::adds_pitch_over_turns(&inst));
    let r = beyond_the_shapes(&inst, "eua", 0.96, 222947.224536);
    for u in &r.best.u {
        assert!(u[0] == 0.0 && u[3] == 0.0, "F1 = T1 = 0 exactly");
    }
}

#[test]
fn random_starts_follow_the_shaped_ones_and_are_the_same_on_every_run() {
    use dmoc::transcription::Dmoc;
    let inst = reference();
    let sys = solve::build_system(&inst).unwrap();
    let nlp = Dmoc::new(sys.as_ref(), inst.spec.clone()).unwrap();
    let linear = nlp.guess(Guess::Linear, None);
    let x_of = |i: usize| match solve::random_start(&inst, &nlp, i).start {
        dmoc::ocp::StartPoint::Point(s) => s.x,
        other => panic!("a random start is a point, not {other:?}"),
    };
    let (a, b) = (x_of(0), x_of(1));
    assert_eq!(a, x_of(0), "seeded: the same start every time");
    assert_ne!(a, b, "different seeds, different starts");
    let l = nlp.layout();
    let last = l.nodes - 1;
    let mut moved = [0.0f64; 6];
    for node in 0..l.nodes {
        for (c, (&xa, &x0)) in a[l.q(node)].iter().zip(&linear[l.q(node)]).enumerate() {
            moved[c] = moved[c].max((xa - x0).abs());
            // The pitch bound holds; the amplitudes are those documented.
            let unit = if c < 3 { inst.body.semi_axes[0] } else { 1.0 };
            assert!((xa - x0).abs() <= 1.5 * solve::RANDOM_AMPLITUDES[c] * unit + 1e-12);
        }
        assert!(a[l.q(node)][4].abs() <= 84f64.to_radians() + 1e-12);
    }
    assert!(
        moved.iter().all(|&m| m > 1e-3),
        "every coordinate perturbed: {moved:?}"
    );
    // Both ends are the straight line's: the boundary conditions hold.
    for node in [0, last] {
        for (xa, x0) in a[l.q(node)].iter().zip(&linear[l.q(node)]) {
            assert!((xa - x0).abs() < 1e-12);
        }
    }
    // In a multistart: the twelve shaped starts, then random-1, random-2, ...
    let k = solve::STARTS.len() + 3;
    let r1 = solve_from(&inst, Starts::Multistart(k));
    let r2 = solve_from(&inst, Starts::Multistart(k));
    let names = start_names(&r1);
    let shaped: Vec<&str> = solve::STARTS.iter().map(|s| s.0).collect();
    assert_eq!(&names[..shaped.len()], &shaped[..]);
    assert_eq!(
        &names[shaped.len()..],
        &["random-1", "random-2", "random-3"]
    );
    for (s1, s2) in r1.starts.iter().zip(&r2.starts) {
        assert_eq!(
            (s1.status, s1.objective, s1.iterations),
            (s2.status, s2.objective, s2.iterations)
        );
    }
    assert!(r1.best.cost <= BEST_KNOWN + 0.01);
}

/// A random head-only instance (`robustness.py`'s generator, seed 11,
/// instance 3): its default reports 13026.92, `--multistart 40` finds
/// 6360.06 (from `random-15`); `random-7` stalls.
const STALLING_HEAD_ONLY: &str = r#"
[body]
semi_axes = [4.93706357497972, 0.4694619546605609, 0.7001634811166711]
[time]
duration = 0.7790202584968795
nodes = 40
[start]
q = [0, 0, 0, -0.11611303410815554, 0.24616315686250884, -0.012005089594533447]
qdot = [11.882153647045753, -0.2051512238414377, -1.7808849684989063, 0, 0, 0]
[end]
nose = [4.713793048383865, 1.1140434347066033, 0.17443896712535678]
[actuation]
mode = "full"
"#;

/// One plain solve of `STALLING_HEAD_ONLY` from `random-(k + 1)` with `settings`.
fn solve_stalling_head_only_from(k: usize, settings: &Settings) -> dmoc::sqp::SolveResult {
    use dmoc::transcription::Dmoc;
    let inst = instance::parse(STALLING_HEAD_ONLY, "head-only").unwrap();
    let sys = solve::build_system(&inst).unwrap();
    let mut nlp = Dmoc::new(sys.as_ref(), inst.spec.clone()).unwrap();
    let x = match solve::random_start(&inst, &nlp, k).start {
        dmoc::ocp::StartPoint::Point(s) => s.x,
        other => panic!("a random start is a point, not {other:?}"),
    };
    let r = dmoc::sqp::solve(&mut nlp, &dmoc::sqp::Start::cold(x), settings).unwrap();
    eprintln!(
        "random-{}: {} after {} iterations: {}",
        k + 1,
        r.status,
        r.iterations,
        r.message
    );
    r
}

#[test]
fn a_stalled_solve_stops_as_numerical_trouble() {
    // From `random-58`, the line search accepts only steps cut to α ≤ 1e-3
    // that move nothing; without the stall test such iterations (a QP each)
    // ran to the iteration limit (from `random-9` before the supernodal
    // solve of `sqp::supernodal`: 500 iterations, 13 s). The stall ends the
    // solve (`random-39` stalled here until the symmetric Hessians of
    // `dmoc::sym_dual` changed the last bits of every step; seven of
    // `random-1…160` stall now, `random-58` first within 100 iterations):
    let r = solve_stalling_head_only_from(57, &Settings::default());
    assert_eq!(r.status, Status::NumericalError, "{}", r.message);
    assert!(r.message.contains("stalled"), "{}", r.message);
    assert!(r.iterations < 100, "{} iterations", r.iterations);
    // The steps it counted (the log ends with them): ten cut to α ≤ 1e-3,
    // and between them only null steps (α = 1 on ‖d‖ = 0, which only
    // correct the multipliers); none moved anything.
    let x_size = r.x.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let mut cut = 0;
    let mut first = r.log.len();
    while cut < 10 && first > 0 {
        first -= 1;
        let s = &r.log[first];
        let moved = s.step_length * s.step_norm;
        assert!(
            moved <= 1.01e-9 * x_size,
            "moved {moved} of ‖x‖∞ = {x_size}"
        );
        if s.step_length <= 1e-3 {
            cut += 1;
        } else {
            assert_eq!(s.step_norm, 0.0, "a null step, not α = {}", s.step_length);
        }
    }
    assert_eq!(cut, 10);
    // Its objective did not change over them: nothing was lost by stopping.
    let f: Vec<f64> = r.log[first..].iter().map(|s| s.objective).collect();
    let spread = f.iter().fold(0.0f64, |a, v| a.max((v - f[0]).abs()));
    assert!(spread <= 1e-9 * f[0].abs(), "objective spread {spread}");
    // Its multipliers have not blown up, so the reset of blown-up
    // multipliers does not apply (the solve is the same without it). The
    // reset itself is tested in `dmoc::sqp::multipliers`; the stall and the
    // divergence that it rescued in these tests before the δ_w memory
    // became the step's and before the symmetric Hessians of
    // `dmoc::sym_dual` no longer occur (BENCHMARKS.md, "The regularization's
    // memory is the step's" and "Symmetric Hessians for the third-order
    // jets").
    let no_resets = Settings {
        max_multiplier_resets: 0,
        ..Settings::default()
    };
    let same = solve_stalling_head_only_from(57, &no_resets);
    assert_eq!(same.status, r.status, "{}", same.message);
    assert_eq!(same.log, r.log, "the same iterations");
    assert_eq!(same.message, r.message);
}

#[test]
fn a_head_only_strike_reaches_an_optimum_that_no_shaped_start_reaches() {
    // 9903.92 against 13026.92: the shaped starts and the full-terminal
    // seeds miss a strike a quarter cheaper.
    let inst = instance::parse(STALLING_HEAD_ONLY, "head-only").unwrap();
    beyond_the_shapes(&inst, "head-only", 0.8, 9903.916380);
}

/// A head-only strike (the wide spread's `s_nose_204_0`) whose cheapest
/// optimum known lies a few smooth bumps away from the best the default
/// multistart's starts reach.
const HOPPING_HEAD_ONLY: &str = r#"
[body]
semi_axes = [5.081694269254478, 0.46246291812764706, 1.0209477065510313]
[time]
duration = 0.5620997557475849
nodes = 20
[start]
q = [0, 0, 0, -0.02837327095753156, 0.28438609013748295, -0.2772177437454733]
qdot = [9.548198644816631, 0.9702960719201013, -0.21560400105388133, -0.13320977711676896, 0, -0.1896333702154348]
[end]
nose = [3.3429575054702845, 3.956029399498088, -0.9444312839433341]
"#;

#[test]
fn basin_hopping_finds_a_cheaper_optimum_than_every_start_and_only_improves() {
    let inst = instance::parse(HOPPING_HEAD_ONLY, "hopping").unwrap();
    let starts = Starts::Multistart(solve::default_starts(&inst));
    let settings = Settings::default();
    let plain = solve::solve_hopping(&inst, &starts, &settings, None).unwrap();
    let r = solve::solve(&inst, &starts, &settings).unwrap();
    let rounds: Vec<String> = r
        .hop_rounds
        .iter()
        .map(|h| format!("{:.3} → {:?} {}", h.from, h.best, h.improved))
        .collect();
    eprintln!(
        "hopping: plain {:.6} from {}, hopping {:.6} from {} in {:.2} s; rounds {rounds:?}",
        plain.best.cost, plain.best_start, r.best.cost, r.best_start, r.total_seconds
    );
    assert_eq!(plain.best.status, Status::Optimal);
    assert_eq!(r.best.status, Status::Optimal);
    assert!(plain.hop_rounds.is_empty() && plain.hops == 0);
    // The starts are the plain multistart's, the hops come after them.
    let n = plain.starts.len();
    assert_eq!(r.starts.len(), n + r.hops);
    assert_eq!(r.hops, r.hop_rounds.iter().map(|h| h.hops).sum::<usize>());
    for (a, b) in plain.starts.iter().zip(&r.starts) {
        assert_eq!(
            (&a.name, a.objective.to_bits()),
            (&b.name, b.objective.to_bits())
        );
    }
    assert!(r.starts[n..].iter().all(|s| s.name.starts_with("hop-")));
    // Cheaper by more than round-off, found by a hop, and hopping went on
    // until two rounds in a row found nothing cheaper.
    assert!(
        r.best.cost < 0.99 * plain.best.cost,
        "hopping {} vs plain {}",
        r.best.cost,
        plain.best.cost
    );
    assert!(r.best_start.starts_with("hop-"), "{}", r.best_start);
    assert!(r.hop_rounds.iter().any(|h| h.improved));
    let k = r.hop_rounds.len();
    assert!(k >= 3 && !r.hop_rounds[k - 1].improved && !r.hop_rounds[k - 2].improved);
    // Every round starts from the best of the rounds before.
    for w in r.hop_rounds.windows(2) {
        let next = if w[0].improved {
            w[0].best.unwrap()
        } else {
            w[0].from
        };
        assert_eq!(w[1].from.to_bits(), next.to_bits());
    }
    // `reached_best` counts every run (starts and hops) at the new optimum.
    let at_best = r
        .starts
        .iter()
        .filter(|s| {
            s.status == Status::Optimal
                && (s.objective - r.best.objective).abs() <= 1e-6 * r.best.objective
        })
        .count();
    assert_eq!(r.reached_best, at_best);
    assert!(
        r.starts
            .iter()
            .filter(|s| s.reached_best)
            .all(|s| s.name.starts_with("hop-"))
    );
    // The hops' optimum is a head-only strike to the letter of the spec.
    assert_meets_spec(&inst, &r);
}

/// A wide-spread `eua` strike (`robustness.py --spread wide --seed 301`,
/// instance 0) whose pitch-over turn `pitch-over+, yaw+` starts where no
/// step can be computed: the working-set step does not solve the QP, and
/// clarabel fails on it (`InsufficientProgress`).
const RESTORED_EUA: &str = r#"
[body]
semi_axes = [4.34354783238378, 0.355137717110963, 1.0026601612601396]
[time]
duration = 0.4669510289948566
nodes = 30
[start]
q = [0, 0, 0, 0.15082989745859837, 0.37562808623299737, 0.1599692349434823]
qdot = [10.512388091953168, 1.224359157918895, -1.5796330512348256, -0.06934664584145978, 0, -0.4147667916980513]
[end]
q = [-2.9200868478047237, -2.362657709126778, 0.8731817533488329, -0.19386707586566354, 0.24325244599390672, 1.9716380379453273]
[actuation]
mode = "eua"
"#;

#[test]
fn a_start_without_a_first_step_is_restored_and_reaches_an_optimum() {
    use dmoc::sqp::{Start, StepKind};
    use dmoc::transcription::Dmoc;
    let inst = instance::parse(RESTORED_EUA, "eua").unwrap();
    let sys = solve::build_system(&inst).unwrap();
    let mut nlp = Dmoc::new(sys.as_ref(), inst.spec.clone()).unwrap();
    let x = turn_start(&nlp, "pitch-over+, yaw+");
    // Without restoration the solve ends where it starts.
    let without = Settings {
        max_restorations: 0,
        ..Settings::default()
    };
    let r0 = dmoc::sqp::solve(&mut nlp, &Start::cold(x.clone()), &without).unwrap();
    eprintln!(
        "without restoration: {} after {} iterations: {}",
        r0.status, r0.iterations, r0.message
    );
    assert_eq!(r0.status, Status::NumericalError, "{}", r0.message);
    assert_eq!(r0.iterations, 0);
    assert!(r0.message.contains("no search direction"), "{}", r0.message);
    // With it, Levenberg–Marquardt steps cut the violation to a tenth, and
    // the SQP goes on from there to an optimum.
    let r = dmoc::sqp::solve(&mut nlp, &Start::cold(x.clone()), &Settings::default()).unwrap();
    eprintln!(
        "with restoration: {} after {} iterations, objective {:.6}",
        r.status, r.iterations, r.objective
    );
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert_eq!(r.log[0].step_kind, Some(StepKind::Restoration));
    let back = r
        .log
        .iter()
        .position(|l| l.step_kind != Some(StepKind::Restoration))
        .expect("the SQP resumed");
    assert!(
        r.log[back].primal_infeasibility <= 0.1 * r.log[0].primal_infeasibility,
        "violation {} after restoration, {} before",
        r.log[back].primal_infeasibility,
        r.log[0].primal_infeasibility
    );
    // The same start through the fish's own API (the trajectory as a guess
    // of its own transcription): an optimum that meets the spec by the
    // independent check. Not the same one: after 213 iterations through
    // restoration the two paths part (730144.99 against 1132084.82 since
    // the symmetric Hessians of `dmoc::sym_dual`).
    let tr = nlp.trajectory(&x).unwrap();
    let strike = solve_from(
        &inst,
        Starts::Trajectory(TrajectoryGuess {
            t: tr.t,
            q: tr.q,
            u: tr.u,
        }),
    );
    assert_meets_spec(&inst, &strike);
}

/// The start `x` of `nlp` (a transcription of `inst`) as a trajectory start
/// of the fish's own API: the start itself reaches `objective`, the basin
/// hops after it (rugged kinds) nothing costlier, and the best meets the
/// spec by the independent check.
fn through_the_fish_api(
    inst: &FishInstance,
    nlp: &mut dmoc::transcription::Dmoc<'_>,
    x: &[f64],
    objective: f64,
) {
    let tr = nlp.trajectory(x).unwrap();
    let guess = TrajectoryGuess {
        t: tr.t,
        q: tr.q,
        u: tr.u,
    };
    let strike = solve_from(inst, Starts::Trajectory(guess));
    assert_eq!(strike.best.status, Status::Optimal);
    let start = &starts_of(&strike)[0];
    assert_eq!(start.status, Status::Optimal, "{}", start.message);
    assert!(
        (start.objective - objective).abs() <= 1e-9 * objective,
        "the start through the fish API: {} vs {objective}",
        start.objective
    );
    assert!(
        strike.best.objective <= objective * (1.0 + 1e-9),
        "best {} vs {objective}",
        strike.best.objective
    );
    assert_meets_spec(inst, &strike);
}

/// A wide-spread fully actuated strike (`robustness.py --spread wide --seed
/// 7102`, instance 0, full) whose pitch-over turn `pitch-over+, roll+`
/// enters feasibility restoration at controls far below the forces they need.
const WIDE_FULL_RESTORED: &str = r#"
[body]
semi_axes = [4.095629706014291, 0.4747679192381311, 0.795253894671413]
[time]
duration = 0.4085141474299699
nodes = 40
[start]
q = [0, 0, 0, 0.2616959148172085, 0.38422596592312164, 0.06306151135986376]
qdot = [3.347390179814464, 0.6950117649452419, 0.17995091230126592, 0.219826903735164, 0, -0.2673473135649964]
[end]
q = [-3.1769238225181162, -3.0522656060578113, 0.7132865911219666, 0.13661312441103113, 0.4082826809527065, 1.9789968679116097]
[actuation]
mode = "full"
"#;

#[test]
fn a_restoration_moves_the_controls_in_their_own_units_and_reaches_an_optimum() {
    use dmoc::sqp::{Start, StepKind};
    use dmoc::transcription::Dmoc;
    let inst = instance::parse(WIDE_FULL_RESTORED, "wide full").unwrap();
    let sys = solve::build_system(&inst).unwrap();
    let mut nlp = Dmoc::new(sys.as_ref(), inst.spec.clone()).unwrap();
    // The optimum the straight line reaches.
    let line = nlp.guess(Guess::Linear, None);
    let r_line = dmoc::sqp::solve(&mut nlp, &Start::cold(line), &Settings::default()).unwrap();
    assert_eq!(r_line.status, Status::Optimal, "{}", r_line.message);
    // The optimum its mirror image `pitch-over-, roll+` reaches, without restoration.
    let mirror = turn_start(&nlp, "pitch-over-, roll+");
    let r_mirror = dmoc::sqp::solve(&mut nlp, &Start::cold(mirror), &Settings::default()).unwrap();
    assert_eq!(r_mirror.status, Status::Optimal, "{}", r_mirror.message);
    assert!(
        r_mirror
            .log
            .iter()
            .all(|l| l.step_kind != Some(StepKind::Restoration))
    );
    // Before Moré's column scaling the restoration of `pitch-over+, roll-`
    // could not move the controls (their Jacobian columns `h/4 B` are about
    // 10⁻⁵ of the positions' `M/h`): the solve ended `numerical_error`
    // after 100 iterations with the controls still near zero (objective
    // 5.9e-5). That start no longer needs restoration (since the symmetric
    // Hessians of `dmoc::sym_dual`); `pitch-over+, roll+` does, from its
    // first iteration.
    let x = turn_start(&nlp, "pitch-over+, roll+");
    let r = dmoc::sqp::solve(&mut nlp, &Start::cold(x.clone()), &Settings::default()).unwrap();
    eprintln!(
        "pitch-over+, roll+: {} after {} iterations, objective {:.6} (its mirror image {:.6}, the straight line {:.6})",
        r.status, r.iterations, r.objective, r_mirror.objective, r_line.objective
    );
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert!(
        r.log
            .iter()
            .any(|l| l.step_kind == Some(StepKind::Restoration)),
        "the start no longer goes through restoration: the test lost its point"
    );
    assert!(
        (r.objective - r_mirror.objective).abs() <= 1e-9 * r_mirror.objective,
        "{} vs {}",
        r.objective,
        r_mirror.objective
    );
    through_the_fish_api(&inst, &mut nlp, &x, r.objective);
}

/// The reference body and start with a torque-only mask and the end `end_q`.
fn torques_only(end_q: [f64; 6]) -> FishInstance {
    let mut inst = reference().with_actuation(Actuation {
        name: "mask",
        mask: [false, false, false, true, true, true],
    });
    inst.spec.end_q = end_q.map(Some).to_vec();
    inst
}

#[test]
fn without_a_body_force_the_linear_momentum_is_conserved_and_a_target_behind_is_an_error() {
    // A target ahead: reachable by turning alone.
    let inst = torques_only([5.0, 0.5, -0.5, 0.3, 0.1, 0.4]);
    let r = solve_from(&inst, Starts::Single(Guess::Linear));
    assert_meets_spec(&inst, &r);
    let b = &inst.body;
    let row = |v: &[f64]| -> [f64; 6] { std::array::from_fn(|i| v[i]) };
    let p_start = momentum(b, &row(&inst.spec.start_q), &row(&inst.spec.start_qdot));
    let h = r.best.h;
    let q = &r.best.q;
    let mut along = 0.0;
    for n in 0..q.len() - 1 {
        let mid: [f64; 6] = std::array::from_fn(|i| 0.5 * (q[n][i] + q[n + 1][i]));
        let vel: [f64; 6] = std::array::from_fn(|i| (q[n + 1][i] - q[n][i]) / h);
        // The midpoint momentum of every interval is the start's (module
        // `reachability`: the b-rows of (A13) and (A14)).
        let p = momentum(b, &mid, &vel);
        for i in 0..3 {
            assert!(
                (p[i] - p_start[i]).abs() <= 1e-8 * p_start[i].abs().max(1.0),
                "interval {n}: P_{i} = {} against {} at the start",
                p[i],
                p_start[i]
            );
        }
        along += (0..3)
            .map(|i| (q[n + 1][i] - q[n][i]) * p_start[i])
            .sum::<f64>();
    }
    // The displacement along P lies where the reachability check expects it.
    let pp: f64 = (0..3).map(|i| p_start[i] * p_start[i]).sum();
    let m = b.effective_mass;
    let (m_min, m_max) = (m[0].min(m[1]).min(m[2]), m[0].max(m[1]).max(m[2]));
    let t = inst.spec.duration;
    assert!(
        t * pp / m_max <= along && along <= t * pp / m_min,
        "d·P = {along} outside [{}, {}]",
        t * pp / m_max,
        t * pp / m_min
    );
    // A target behind the fish: no trajectory reaches it, and the solve says
    // so at once instead of ending locally infeasible after every start.
    let behind = torques_only([-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]);
    match solve::solve(&behind, &Starts::Multistart(1), &Settings::default()) {
        Err(solve::FishError::Unreachable(why)) => {
            assert!(
                why.contains("[end] q") && why.contains("[actuation]"),
                "{why}"
            );
        }
        other => panic!("expected the strike to be impossible, got {other:?}"),
    }
}

/// A time-free strike (`robustness.py`'s wide generator, seed 107, second
/// instance) whose straight-line solve first meets the tolerances with a
/// constraint violation of about 2.4e-10 (the strike of seed 9202 that served
/// here before converges to 4e-11 since the free step's objective scale).
const POLISHED_TIME_FREE: &str = r#"
[body]
semi_axes = [4.486010940252678, 0.466913257586731, 0.9019671313500401]
[time]
duration = 0.365237730942075
nodes = 30
free = true
time_weight = 100000.0
duration_bounds = [0.2, 1.5]
[start]
q = [0, 0, 0, 0.20902962913100637, -0.26501336569035006, 0.12650256334539656]
qdot = [12.167181132438655, 0.7594011093570412, -1.4302296955485967, 0.19058061719705732, 0, 0.12980234221826747]
[end]
q = [-2.008914114129642, 0.8031867429408823, -1.2933152735293485, -1.1791657814555365, -0.5073264988234383, 2.0911946953207003]
"#;

#[test]
fn a_converged_solve_polishes_its_constraint_violation() {
    let inst = instance::parse(POLISHED_TIME_FREE, "polished").unwrap();
    let run = |settings: &Settings| {
        let r = solve::solve(&inst, &Starts::Single(Guess::Linear), settings).unwrap();
        assert_eq!(r.best.status, Status::Optimal, "{}", r.best.message);
        r
    };
    let defaults = Settings::default();
    let unpolished = run(&Settings {
        polish_tol: defaults.constraint_tol,
        ..defaults.clone()
    });
    let polished = run(&defaults);
    eprintln!(
        "unpolished: violation {:.2e} after {} iterations; polished: {:.2e} after {}",
        unpolished.best.primal_infeasibility,
        unpolished.best.iterations,
        polished.best.primal_infeasibility,
        polished.best.iterations
    );
    // The case is one for polishing, and polishing brings the violation down
    // in at most POLISH_ITERATIONS more iterations, on the same optimum.
    assert!(unpolished.best.primal_infeasibility > defaults.polish_tol);
    assert!(polished.best.primal_infeasibility <= defaults.polish_tol);
    assert!(polished.best.iterations <= unpolished.best.iterations + dmoc::sqp::POLISH_ITERATIONS);
    assert!(
        (polished.best.objective - unpolished.best.objective).abs()
            <= 1e-9 * unpolished.best.objective
    );
    assert!(assert_meets_spec(&inst, &polished) <= defaults.polish_tol);
    // Polishing cut short (here by the iteration limit) returns the converged point.
    let cut = run(&Settings {
        max_iterations: unpolished.best.iterations,
        ..defaults.clone()
    });
    assert_eq!(cut.best.iterations, unpolished.best.iterations);
    assert_eq!(cut.best.q, unpolished.best.q);
    assert_eq!(cut.best.message, unpolished.best.message);
}

// ---------------------------------------------------------------------------
// The strike in other units (problems/src/fish/units.rs, core in_units).
// ---------------------------------------------------------------------------

/// `inst` with every length times `k` and every time times `s` (the similar
/// strike at the same density), solved in the units `(k, s)`.
fn similar(inst: &FishInstance, k: f64, s: f64) -> FishInstance {
    let mut a = inst.clone();
    let l = inst.body.semi_axes;
    a.body = Body::from_semi_axes([k * l[0], k * l[1], k * l[2]]).unwrap();
    let sp = &mut a.spec;
    let coordinate = |i: usize| if i < 3 { k } else { 1.0 };
    sp.duration *= s;
    for i in 0..6 {
        sp.start_q[i] *= coordinate(i);
        sp.start_qdot[i] *= coordinate(i) / s;
        sp.end_q[i] = sp.end_q[i].map(|v| v * coordinate(i));
        sp.end_qdot[i] = sp.end_qdot[i].map(|v| v * coordinate(i) / s);
    }
    for (_, target) in &mut sp.end_outputs {
        target.iter_mut().for_each(|v| *v *= k);
    }
    if let Some(ft) = &mut sp.free_time {
        ft.min_duration *= s;
        ft.max_duration *= s;
        // w_T (N−1) h is an objective, in k⁸/s³.
        ft.weight *= k.powi(8) / s.powi(4);
    }
    let units = FishUnits { length: k, time: s };
    sp.units = units.spec_units();
    a
}

/// The reference instance as each variant, at `nodes` nodes.
fn variants(nodes: usize) -> Vec<(&'static str, FishInstance)> {
    let end = "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]";
    let text = REFERENCE_INSTANCE.replace("nodes = 40 ", &format!("nodes = {nodes} "));
    [
        ("strike", text.clone()),
        (
            "fixed end velocity",
            text.replace(
                end,
                &format!("{end}\nqdot = [-2.0, 0.5, 0.0, 0.3, 0.0, 0.0]"),
            ),
        ),
        ("head-only", text.replace(end, "nose = [1.1, 1.5, 1.0]")),
        (
            "time-free",
            text.replace(
                "duration = 0.6333 ",
                "duration = 0.6333\nfree = true\ntime_weight = 1e5\nduration_bounds = [0.2, 1.5] ",
            ),
        ),
    ]
    .into_iter()
    .map(|(label, t)| (label, instance::parse(&t, label).unwrap()))
    .collect()
}

/// Every output of `nlp` at `x`: f, ∇f, c, J, and the Hessian of σf + λᵀc.
fn everything(nlp: &mut dyn Nlp, x: &[f64], sigma: f64, lambda: &[f64]) -> [Vec<f64>; 5] {
    let st = nlp.structure();
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let (mut f, mut g, mut c) = (0.0, vec![0.0; n], vec![0.0; m]);
    let (mut j, mut h) = (vec![0.0; st.jacobian_len()], vec![0.0; st.hessian_len()]);
    nlp.eval(
        x,
        Request {
            objective: Some(&mut f),
            gradient: Some(&mut g),
            constraints: Some(&mut c),
            jacobian: Some(&mut j),
            hessian: Some((sigma, lambda, &mut h)),
        },
    )
    .unwrap();
    [vec![f], g, c, j, h]
}

/// A strike with its lengths times 3 and its times times 0.37, stated in
/// those units, is the program of the strike itself: every value and
/// derivative, the bounds and the free step's scale agree to round-off. This
/// checks the units of every row and variable kind (DEL rows as momenta,
/// the prescribed final velocity, the nose, the free step).
#[test]
fn in_its_units_a_similar_strike_is_the_same_program() {
    for (label, b) in variants(6) {
        let a = similar(&b, 3.0, 0.37);
        let (sys_a, sys_b) = (
            solve::build_system(&a).unwrap(),
            solve::build_system(&b).unwrap(),
        );
        let mut nlp_a = Dmoc::new(sys_a.as_ref(), a.spec.clone()).unwrap();
        let mut nlp_b = Dmoc::new(sys_b.as_ref(), b.spec.clone()).unwrap();
        // A point off the solution: the straight line with controls that do not balance it.
        let mut x = nlp_b.guess(Guess::Quadratic, None);
        let l = nlp_b.layout().clone();
        for k in 0..l.nodes {
            for (i, j) in l.u(k).enumerate() {
                x[j] = 40.0 * ((k * 6 + i) as f64).sin();
            }
        }
        let lambda: Vec<f64> = (0..l.num_constraints()).map(|i| (i as f64).cos()).collect();
        let units = nlp_a.nlp_units().unwrap();
        let mut in_units = InUnits::new(&mut nlp_a, &units);
        let got = everything(&mut in_units, &x, 0.8, &lambda);
        let (bounds, scales) = (in_units.bounds(), in_units.variable_scales());
        let want = everything(&mut nlp_b, &x, 0.8, &lambda);
        for (what, (g, w)) in ["f", "∇f", "c", "J", "H"].iter().zip(got.iter().zip(&want)) {
            let size = w.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let diff = g
                .iter()
                .zip(w)
                .fold(0.0f64, |a, (g, w)| a.max((g - w).abs()));
            eprintln!("{label}: {what} differs by {:.1e} of {size:.1e}", diff);
            assert!(size > 0.0 && diff <= 1e-11 * size, "{label}: {what}");
        }
        let bb = nlp_b.bounds();
        for (g, w) in [
            (&bounds.x_lo, &bb.x_lo),
            (&bounds.x_hi, &bb.x_hi),
            (&bounds.c_lo, &bb.c_lo),
            (&bounds.c_hi, &bb.c_hi),
        ] {
            for (g, w) in g.iter().zip(w) {
                assert!(
                    g == w || (g - w).abs() <= 1e-13 * w.abs(),
                    "{label}: bound {g} {w}"
                );
            }
        }
        match (scales, nlp_b.variable_scales()) {
            (Some(s), Some(w)) => {
                for (s, w) in s.iter().zip(&w) {
                    assert!((s - w).abs() <= 1e-14 * w, "{label}: scale {s} {w}");
                }
            }
            (s, w) => assert_eq!(s, w, "{label}"),
        }
    }
}

/// A strike in other units — a fish ten times longer or shorter, a strike a
/// thousand times shorter or longer — is solved from the straight line along
/// the reference's path: the same iterations, and its optimum is the
/// reference optimum rescaled. Stated as they are, the 41 cm fish and the
/// 0.6 ms strike ended `numerical_error` (BENCHMARKS.md, "The reference
/// strike in other units").
#[test]
fn a_strike_in_other_units_is_solved_along_the_references_path() {
    let files = [
        (
            include_str!("../problems/benches/ipopt/scaled/length_0.1.toml"),
            0.1f64,
            1.0f64,
        ),
        (
            include_str!("../problems/benches/ipopt/scaled/length_10.toml"),
            10.0,
            1.0,
        ),
        (
            include_str!("../problems/benches/ipopt/scaled/time_0.001.toml"),
            1.0,
            0.001,
        ),
        (
            include_str!("../problems/benches/ipopt/scaled/time_1000.toml"),
            1.0,
            1000.0,
        ),
    ];
    let reference = reference();
    let plain = solve_from(&reference, Starts::Single(Guess::Linear));
    let (worst_ref, _) = independent_check(&reference, &plain);
    for (text, k, s) in files {
        let label = format!("lengths × {k}, times × {s}");
        let inst = instance::parse(text, &label).unwrap();
        assert!(inst.spec.units.is_some(), "{label}: solved in units");
        let r = solve_from(&inst, Starts::Single(Guess::Linear));
        let c0 = k.powi(8) / s.powi(3);
        let (worst, cost) = independent_check(&inst, &r);
        // The rows' own unit: the largest of a momentum's k⁵/s and a length's k.
        let row = (k.powi(5) / s).max(k.powi(4) / s).max(k).max(1.0);
        eprintln!(
            "{label}: {} iterations ({} for the reference), objective / c0 = {:.9}, violation {worst:.2e} (reference {worst_ref:.2e}, row unit {row:.0e})",
            r.best.iterations,
            plain.best.iterations,
            r.best.objective / c0
        );
        assert_eq!(r.best.iterations, plain.best.iterations, "{label}");
        assert!(
            (r.best.objective / c0 - plain.best.objective).abs() <= 1e-9 * plain.best.objective,
            "{label}: {}",
            r.best.objective
        );
        assert!((cost - r.best.cost).abs() <= 1e-10 * cost, "{label}");
        assert!(worst <= 1e-9 * row, "{label}: violation {worst:.3e}");
        for (qa, qb) in r.best.q.iter().zip(&plain.best.q) {
            for i in 0..6 {
                let unit = if i < 3 { k } else { 1.0 };
                assert!(
                    (qa[i] / unit - qb[i]).abs() <= 1e-8,
                    "{label}: q {qa:?} {qb:?}"
                );
            }
        }
    }
}

/// The default multistart of the 41 cm fish finds the best known optimum,
/// rescaled; stated as it is, every one of its starts failed.
#[test]
fn the_default_multistart_of_a_fish_ten_times_longer_finds_the_best_known() {
    let text = include_str!("../problems/benches/ipopt/scaled/length_10.toml");
    let inst = instance::parse(text, "length_10").unwrap();
    let r = solve_defaults_all_optimal(&inst, "lengths × 10");
    assert!(
        (r.best.cost / 1e8 - BEST_KNOWN).abs() < 0.01,
        "cost {}",
        r.best.cost
    );
}

/// The default multistart of a head-only strike sixteen times larger, in
/// its units, is the same search: its seeds from full-terminal strikes (which
/// drop the nose), its shaped, random and hopping starts all scale with the
/// body, and it ends at the same optimum from the same start.
#[test]
fn the_default_multistart_of_a_similar_head_only_strike_is_the_same_search() {
    let text = REFERENCE_INSTANCE.replace(
        "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]",
        "nose = [1.1, 1.5, 1.0]",
    );
    let b = instance::parse(&text, "head-only").unwrap();
    let a = similar(&b, 16.0, 1.0);
    let rb = solve_defaults_ending(&b, "head-only", &[Status::Optimal, Status::NumericalError]);
    let ra = solve_defaults_ending(
        &a,
        "head-only × 16",
        &[Status::Optimal, Status::NumericalError],
    );
    let c0 = 16f64.powi(8);
    eprintln!(
        "best {} from {} ({} of {}), in units {} from {} ({} of {})",
        rb.best.objective,
        rb.best_start,
        rb.reached_best,
        rb.starts.len(),
        ra.best.objective / c0,
        ra.best_start,
        ra.reached_best,
        ra.starts.len()
    );
    assert_eq!(
        ra.solver_units,
        Some(FishUnits {
            length: 16.0,
            time: 1.0
        })
    );
    assert_eq!(rb.solver_units, None);
    assert!((ra.best.objective / c0 - rb.best.objective).abs() <= 1e-9 * rb.best.objective);
    assert_eq!(ra.best_start, rb.best_start);
    assert_eq!(ra.starts.len(), rb.starts.len());
    let names = |r: &StrikeResult| r.starts.iter().map(|s| s.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ra), names(&rb));
    for (x, y) in ra.final_nose.iter().zip(&rb.final_nose) {
        assert!(
            (x / 16.0 - y).abs() <= 1e-8,
            "{:?} {:?}",
            ra.final_nose,
            rb.final_nose
        );
    }
}

/// Every variant's transcription gives its values by the same arithmetic at
/// every order: an evaluation with all derivatives has the objective and the
/// constraints of a values-only one to the bit. The SQP's speculative
/// derivatives (`Settings::speculative_derivatives`) take the values of an
/// accepted trial point from such an evaluation; the iterates stay the same
/// only because of this.
#[test]
fn values_are_the_same_bits_with_and_without_derivatives() {
    let end = "q = [-3.0, 1.5, 1.0, 0.6, 0.0, 0.1]";
    let texts = [
        ("strike", REFERENCE_INSTANCE.to_string()),
        (
            "fixed velocity",
            REFERENCE_INSTANCE.replace(
                end,
                &format!("{end}\nqdot = [-2.0, 0.3, 0.0, 0.1, 0.0, 0.0]"),
            ),
        ),
        (
            "head-only",
            REFERENCE_INSTANCE.replace(end, "nose = [1.1, 1.5, 1.0]"),
        ),
        ("time-free eua", TIME_FREE_EUA.to_string()),
    ];
    let mut rng = dmoc::random::Xorshift::new(20261218);
    for (label, text) in texts {
        let inst = instance::parse(&text, label).unwrap();
        let sys = solve::build_system(&inst).unwrap();
        let mut nlp = Dmoc::new(sys.as_ref(), inst.spec.clone()).unwrap();
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        let structure = nlp.structure();
        let line = nlp.guess(Guess::Linear, None);
        for trial in 0..3 {
            // The straight line, bent a little, with random multipliers.
            let x: Vec<f64> = line
                .iter()
                .map(|v| v + rng.uniform(-0.025, 0.025) * (1.0 + v.abs()))
                .collect();
            let lambda: Vec<f64> = (0..m).map(|_| rng.uniform(-0.5, 0.5)).collect();
            let (mut f0, mut c0) = (0.0, vec![0.0; m]);
            nlp.eval(
                &x,
                Request {
                    objective: Some(&mut f0),
                    constraints: Some(&mut c0),
                    ..Default::default()
                },
            )
            .unwrap();
            let (mut f1, mut c1) = (0.0, vec![0.0; m]);
            let mut g = vec![0.0; n];
            let mut jac = vec![0.0; structure.jacobian_len()];
            let mut hess = vec![0.0; structure.hessian_len()];
            nlp.eval(
                &x,
                Request {
                    objective: Some(&mut f1),
                    constraints: Some(&mut c1),
                    gradient: Some(&mut g),
                    jacobian: Some(&mut jac),
                    hessian: Some((0.7, &lambda, &mut hess)),
                },
            )
            .unwrap();
            assert_eq!(
                f0.to_bits(),
                f1.to_bits(),
                "{label} {trial}: objective {f0} vs {f1}"
            );
            for i in 0..m {
                assert_eq!(
                    c0[i].to_bits(),
                    c1[i].to_bits(),
                    "{label} {trial}: constraint {i}: {} vs {}",
                    c0[i],
                    c1[i]
                );
            }
        }
    }
}

//! How the SQP's work grows with the number of nodes N: the pendulum and the
//! cart-pole swing-ups of their default instances at N = 25, 50, 100, 200,
//! 400, each solved from the linear guess; the fish strike at N = 10 … 160.
//!
//! For every N it prints the iterations, the minimum solve time over a few
//! repeats and the time per iteration, then the exponent `p` of a
//! least-squares fit `time per iteration ∝ N^p` (the KKT matrix is banded,
//! so `p ≈ 1` is expected). Run with `cargo bench -p dmoc-problems --bench scaling`.

use std::time::Instant;

use dmoc_core::instance;
use dmoc_core::sqp::{self, Settings, Start, Status};
use dmoc_core::transcription::{Dmoc, Guess};
use dmoc_problems::fish::instance as fish_instance;
use dmoc_problems::fish::solve::build_system;
use dmoc_problems::registry;

const REPEATS: usize = 5;

struct Row {
    n: usize,
    iterations: usize,
    seconds: f64,
    status: Status,
}

fn time_solves(
    sys: &dyn dmoc_core::System,
    spec: &dmoc_core::transcription::Spec,
    settings: &Settings,
) -> Row {
    let mut best = f64::INFINITY;
    let mut iterations = 0;
    let mut status = Status::NumericalError;
    for _ in 0..REPEATS {
        let mut nlp = Dmoc::new(sys, spec.clone()).expect("valid instance");
        let x0 = nlp.guess(Guess::Linear, None);
        let t = Instant::now();
        let r = sqp::solve(&mut nlp, &Start::cold(x0), settings).expect("solvable");
        best = best.min(t.elapsed().as_secs_f64());
        iterations = r.iterations;
        status = r.status;
    }
    Row {
        n: spec.nodes,
        iterations,
        seconds: best,
        status,
    }
}

fn fitted_exponent(rows: &[Row]) -> f64 {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.iterations > 0)
        .map(|r| ((r.n as f64).ln(), (r.seconds / r.iterations as f64).ln()))
        .collect();
    let k = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / k, sy / k);
    let num: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let den: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    num / den
}

fn report(name: &str, rows: &[Row]) {
    println!("\n{name}");
    println!(
        "{:>6} {:>6} {:>12} {:>16} {:>10}",
        "N", "iter", "time (ms)", "per iter (µs)", "status"
    );
    for r in rows {
        println!(
            "{:>6} {:>6} {:>12.3} {:>16.1} {:>10}",
            r.n,
            r.iterations,
            1e3 * r.seconds,
            1e6 * r.seconds / r.iterations.max(1) as f64,
            r.status.as_str()
        );
    }
    println!(
        "fitted exponent of the time per iteration in N: {:.2}",
        fitted_exponent(rows)
    );
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing: run briefly then.
    let quick = !std::env::args().any(|a| a == "--bench");
    let settings = Settings::default();
    for key in ["pendulum", "cartpole"] {
        let entry = registry::find(key).expect("shipped problem");
        let inst =
            instance::parse(entry.default_instance, entry.info, key).expect("default instance");
        let sys = entry.build(&inst.params).expect("defaults");
        let ns: &[usize] = if quick {
            &[25, 50]
        } else {
            &[25, 50, 100, 200, 400]
        };
        let rows: Vec<Row> = ns
            .iter()
            .map(|&n| {
                let mut spec = inst.spec.clone();
                spec.nodes = n;
                time_solves(sys.as_ref(), &spec, &settings)
            })
            .collect();
        report(
            &format!("{key} swing-up (default instance), linear guess"),
            &rows,
        );
    }
    let fish =
        fish_instance::parse(fish_instance::REFERENCE_INSTANCE, "reference").expect("reference");
    let sys = build_system(&fish).expect("reference body");
    let ns: &[usize] = if quick {
        &[10, 20]
    } else {
        &[10, 20, 40, 80, 160]
    };
    let rows: Vec<Row> = ns
        .iter()
        .map(|&n| time_solves(sys.as_ref(), &fish.with_nodes(n).spec, &settings))
        .collect();
    report("fish strike (reference instance), linear guess", &rows);
}

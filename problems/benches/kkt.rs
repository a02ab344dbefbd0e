//! Criterion figures for the KKT system of one SQP step on the fish strike
//! (reference instance, N = 40, the straight-line guess with unit
//! multipliers): the symbolic analysis, one numeric `LDLᵀ` factorization
//! with `δ_w = 1` and one solve with a refinement step.
//!
//! Run with `cargo bench -p dmoc-problems --bench kkt`.

use criterion::{Criterion, criterion_group, criterion_main};
use dmoc_core::nlp::{Nlp, Request};
use dmoc_core::sqp::kkt::{InertiaSettings, Kkt, KktSymbolic, RowRole};
use dmoc_core::transcription::{Dmoc, Guess};
use dmoc_problems::fish::instance as fish_instance;
use dmoc_problems::fish::solve::build_system;
use std::hint::black_box;

fn kkt(c: &mut Criterion) {
    let fish =
        fish_instance::parse(fish_instance::REFERENCE_INSTANCE, "reference").expect("reference");
    let sys = build_system(&fish).expect("reference body");
    let mut nlp = Dmoc::new(sys.as_ref(), fish.with_nodes(40).spec).expect("valid instance");
    let x = nlp.guess(Guess::Linear, None);
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let structure = nlp.structure();
    let lambda = vec![1.0; m];
    let mut jac = vec![0.0; structure.jacobian_len()];
    let mut hess = vec![0.0; structure.hessian_len()];
    nlp.eval(
        &x,
        Request {
            jacobian: Some(&mut jac),
            hessian: Some((1.0, &lambda, &mut hess)),
            ..Default::default()
        },
    )
    .expect("evaluates at the guess");
    c.bench_function("fish KKT (N = 40): symbolic analysis", |b| {
        b.iter(|| KktSymbolic::new(n, m, black_box(&structure)).expect("analysis"))
    });
    let mut kkt = Kkt::new(n, m, &structure).expect("analysis");
    kkt.assemble(&hess, &jac, &vec![RowRole::Active; n + m]);
    let settings = InertiaSettings::default();
    c.bench_function("fish KKT (N = 40): numeric factorization", |b| {
        b.iter(|| kkt.factor_at(black_box(1.0), 0.0, &settings))
    });
    let rhs: Vec<f64> = (0..n + m).map(|i| ((i * 7) % 13) as f64 - 6.0).collect();
    c.bench_function("fish KKT (N = 40): solve with one refinement", |b| {
        b.iter(|| {
            let mut x = rhs.clone();
            kkt.solve(black_box(&mut x), 1);
            x
        })
    });
}

criterion_group!(benches, kkt);
criterion_main!(benches);

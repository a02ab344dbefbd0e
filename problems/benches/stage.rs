//! Criterion figures for one fish-sized stage (6 coordinates, 6 controls):
//! the value of `L_d`, the DEL residual block with its Jacobian, and the
//! multiplier-contracted Hessian block, by the structured (mass-matrix) path
//! and by the fully generic path; and the node force jets.

use criterion::{Criterion, criterion_group, criterion_main};
use dmoc_core::discrete_lagrangian::{StageJet, discrete_lagrangian};
use dmoc_core::fd_check::TestPoints;
use dmoc_core::jet::{Order, ScalarJet, VectorJet};
use dmoc_core::system::{Problem, System};
use dmoc_problems::fish::FishStrike;
use std::hint::black_box;

fn stage(c: &mut Criterion) {
    let fish = FishStrike::with_params(&[]).unwrap();
    let mut rng = TestPoints::new(1);
    let q0 = rng.vector(6, -0.5, 0.5);
    let q1: Vec<f64> = q0.iter().map(|x| x + 0.05).collect();
    let (l0, l1) = (rng.vector(6, -1.0, 1.0), rng.vector(6, -1.0, 1.0));
    let h = 0.016;
    let mut s = StageJet::new(6);
    c.bench_function("fish stage: L_d value", |b| {
        b.iter(|| discrete_lagrangian(&fish, black_box(&q0), black_box(&q1), h))
    });
    c.bench_function("fish stage: DEL residual + Jacobian", |b| {
        b.iter(|| {
            s.evaluate(
                &fish,
                black_box(&q0),
                black_box(&q1),
                h,
                Order::Gradient,
                None,
                false,
            )
        })
    });
    c.bench_function(
        "fish stage: DEL residual + Jacobian + contracted Hessian",
        |b| {
            b.iter(|| {
                s.evaluate(
                    &fish,
                    black_box(&q0),
                    black_box(&q1),
                    h,
                    Order::Hessian,
                    Some((&l0, &l1)),
                    false,
                )
            })
        },
    );
    let y: Vec<f64> = q0.iter().chain(&q1).copied().collect();
    let w = rng.vector(12, -1.0, 1.0);
    let mut j = ScalarJet::new(12);
    c.bench_function("fish Lagrangian jet with D³L[w]: structured path", |b| {
        b.iter(|| fish.lagrangian_jet(black_box(&y), Order::Hessian, Some(&w), &mut j))
    });
    c.bench_function("fish Lagrangian jet, Hessian only: structured path", |b| {
        b.iter(|| fish.lagrangian_jet(black_box(&y), Order::Hessian, None, &mut j))
    });
    c.bench_function("fish Lagrangian jet, gradient only: structured path", |b| {
        b.iter(|| fish.lagrangian_jet(black_box(&y), Order::Gradient, None, &mut j))
    });
    c.bench_function(
        "fish Lagrangian jet with D³L[w]: generic path (12 variables)",
        |b| {
            b.iter(|| {
                fish.lagrangian_jet_reference(black_box(&y), Order::Hessian, Some(&w), &mut j)
            })
        },
    );
    let x: Vec<f64> = q0.iter().chain(&l0).copied().collect();
    let mut f = VectorJet::new(6, 12);
    c.bench_function("fish node forces: Jacobian", |b| {
        b.iter(|| fish.forces_jet(black_box(&x), Order::Gradient, &mut f))
    });
    c.bench_function("fish node forces: Jacobian + Hessians", |b| {
        b.iter(|| fish.forces_jet(black_box(&x), Order::Hessian, &mut f))
    });
}

criterion_group!(benches, stage);
criterion_main!(benches);

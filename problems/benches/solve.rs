//! Criterion figures of whole SQP solves: the pendulum and cart-pole swing-ups
//! of their default instances at N = 25, 50, 100, 200, 400, from the linear
//! guess. The iteration counts and the fitted growth exponent are printed by
//! the `scaling` harness (`cargo bench -p dmoc-problems --bench scaling`).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use dmoc_core::instance;
use dmoc_core::sqp::{self, Settings, Start};
use dmoc_core::transcription::{Dmoc, Guess};
use dmoc_problems::registry;

fn solves(c: &mut Criterion) {
    let settings = Settings::default();
    for key in ["pendulum", "cartpole"] {
        let entry = registry::find(key).expect("shipped problem");
        let inst =
            instance::parse(entry.default_instance, entry.info, key).expect("default instance");
        let sys = entry.build(&inst.params).expect("defaults");
        let mut group = c.benchmark_group(format!("{key} swing-up"));
        group.sample_size(10);
        for n in [25usize, 50, 100, 200, 400] {
            let mut spec = inst.spec.clone();
            spec.nodes = n;
            group.bench_with_input(BenchmarkId::from_parameter(n), &spec, |b, spec| {
                b.iter(|| {
                    let mut nlp = Dmoc::new(sys.as_ref(), spec.clone()).expect("valid");
                    let x0 = nlp.guess(Guess::Linear, None);
                    sqp::solve(&mut nlp, &Start::cold(x0), &settings).expect("solvable")
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, solves);
criterion_main!(benches);

//! Precomputation of the modal integral constants (Eqs. 31-47, `sailcore_core::integrals`)
//! and of the whole model, for the fixture cross (sailcore-fe's default sail when it can
//! produce one: see docs/performance.md).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use sailcore_benches::{body, random_body};
use sailcore_core::{Formulation, ModalIntegrals};

fn bench_integrals(c: &mut Criterion) {
    let mut group = c.benchmark_group("integrals/new");
    group.sample_size(20);
    for (label, b) in [("cross", body(3)), ("cross", body(10)), ("random", random_body(30, 7)), ("random", random_body(100, 7))] {
        let n = b.n_modes();
        group.bench_with_input(BenchmarkId::new(format!("foreshortening_{label}"), format!("n{n}_nodes{}", b.n_nodes())), &n, |bench, _| {
            bench.iter(|| ModalIntegrals::new(black_box(&b), Formulation::Foreshortening));
        });
    }
    group.finish();
}

criterion_group!(benches, bench_integrals);
criterion_main!(benches);

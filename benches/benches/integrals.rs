//! Precomputation of the modal integral constants (Eqs. 31-47, `sailcore_core::integrals`)
//! for the default sail of sailcore-fe (1974 nodes), the fixture cross and seeded random
//! bodies of 30 and 100 modes.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use sailcore_benches::{body, default_sail, random_body};
use sailcore_core::{Formulation, ModalIntegrals};

fn bench_integrals(c: &mut Criterion) {
    let mut group = c.benchmark_group("integrals/new");
    group.sample_size(20);
    for (label, b) in [("default_sail", default_sail(3)), ("cross", body(3)), ("cross", body(10)), ("random", random_body(30, 7)), ("random", random_body(100, 7))] {
        let n = b.n_modes();
        group.bench_with_input(BenchmarkId::new(format!("foreshortening_{label}"), format!("n{n}_nodes{}", b.n_nodes())), &n, |bench, _| {
            bench.iter(|| ModalIntegrals::new(black_box(&b), Formulation::Foreshortening));
        });
    }
    group.finish();
}

criterion_group!(benches, bench_integrals);
criterion_main!(benches);

//! The structural pipeline on the paper's default mesh (864 film triangles per quadrant,
//! 6210 free dofs): build, the two nonlinear static steps, 10 prestressed modes, export.
//! Each stage is benched from the same deterministic inputs; `pipeline/whole` is the sum.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use sailcore_fe::assembly::Assembly;
use sailcore_fe::modes::{prestressed_modes, ModeOptions};
use sailcore_fe::statics::{Solver, StaticOptions};
use sailcore_fe::{analyze, loads, sail, AnalysisOptions, SailParams, PAPER_PRESSURE};

fn bench_pipeline(c: &mut Criterion) {
    let params = SailParams::default();
    let opts = AnalysisOptions::default();
    let mut group = c.benchmark_group("fe/pipeline");
    group.sample_size(10);
    group.bench_function("build", |b| {
        b.iter(|| {
            let m = sail::build(black_box(&params)).unwrap();
            black_box(Assembly::new(&m).nnz())
        })
    });
    let model = sail::build(&params).unwrap();
    let asm = Assembly::new(&model);
    let zero = vec![0.0; model.n_dof];
    let pre = StaticOptions { increments: 1, initial_regularization: 1.0, ..Default::default() };
    group.bench_function("pretension", |b| {
        b.iter(|| {
            let mut solver = Solver::new(&model, &asm).unwrap();
            let mut u = zero.clone();
            solver.solve_step("pretension", &mut u, &zero, &zero, 0.0, &pre, None).unwrap();
            black_box(u)
        })
    });
    let mut solver = Solver::new(&model, &asm).unwrap();
    let mut u1 = zero.clone();
    solver.solve_step("pretension", &mut u1, &zero, &zero, 0.0, &pre, None).unwrap();
    let fp = loads::pressure(&model, PAPER_PRESSURE);
    group.bench_function("pressure", |b| {
        b.iter(|| {
            let mut u = u1.clone();
            solver.solve_step("pressure", &mut u, &zero, &fp, 0.0, &opts.loading, None).unwrap();
            black_box(u)
        })
    });
    let mut u2 = u1.clone();
    solver.solve_step("pressure", &mut u2, &zero, &fp, 0.0, &opts.loading, None).unwrap();
    group.bench_function("modes/10", |b| {
        b.iter(|| black_box(prestressed_modes(&model, &mut solver, &u2, 10, &ModeOptions::default()).unwrap()))
    });
    group.bench_function("whole", |b| b.iter(|| black_box(analyze(&params, &opts, None).unwrap().modes.omega)));
    group.finish();
}

criterion_group!(benches, bench_pipeline);
criterion_main!(benches);

//! Right-hand side of the reduced model (`sailcore_core::dynamics`): assemble M(q) and Q,
//! solve by the 6 × 6 Schur complement, Euler-parameter kinematics.  Foreshortening
//! formulation, the paper's pressure load, a generic seeded state; n = 3, 10, 30, 100; the
//! nonlinear formulation at n = 3 and 6 beside foreshortening at the same n; `linearize` of
//! both at 6 coordinates (`linear/linearize`).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use sailcore_benches::{generic_state, nonlinear_rhs_model, rhs_model, rotational_model, MODE_COUNTS};
use sailcore_core::dynamics::{mass_matrix, rhs};
use sailcore_core::linear::linearize;
use sailcore_core::{Controls, Drive, Formulation, Input, Output, Workspace};

fn bench_rhs(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics/rhs");
    for formulation in [Formulation::Foreshortening, Formulation::Conventional] {
        for n in MODE_COUNTS {
            let model = rhs_model(n, formulation);
            let mut ws = Workspace::new(&model);
            let y = generic_state(&model, 1);
            let controls = Controls { modal_force: vec![0.0; n], ..Controls::default() };
            let drive = Drive::free(&controls);
            let mut dydt = vec![0.0; model.state_dim()];
            group.bench_with_input(BenchmarkId::new(formulation.name(), n), &n, |b, _| {
                b.iter(|| rhs(&model, &mut ws, 0.0, black_box(&y), &drive, &mut dydt).unwrap());
            });
        }
    }
    // Maneuver 2's loads: pressure plus a follower force (Rodrigues per evaluation).
    let model = rotational_model(3);
    let mut ws = Workspace::new(&model);
    let y = generic_state(&model, 1);
    let controls = Controls { modal_force: vec![0.0; 3], ..Controls::default() };
    let drive = Drive::free(&controls);
    let mut dydt = vec![0.0; model.state_dim()];
    group.bench_function("foreshortening_follower/3", |b| {
        b.iter(|| rhs(&model, &mut ws, 0.0, black_box(&y), &drive, &mut dydt).unwrap());
    });
    // The nonlinear formulation (per-node expansion in the constants, the polynomial restoring
    // force in the modal row) at the coordinate counts of a nonlinear body, n = 3 and 6 (its
    // baseline: foreshortening/3 above and foreshortening/6 here, on the same random body).
    for n in [3, 6] {
        for (label, model) in [("nonlinear", nonlinear_rhs_model(n)), ("foreshortening", rhs_model(n, Formulation::Foreshortening))] {
            if label == "foreshortening" && n == 3 {
                continue;
            }
            let mut ws = Workspace::new(&model);
            let y = generic_state(&model, 1);
            let controls = Controls { modal_force: vec![0.0; n], ..Controls::default() };
            let drive = Drive::free(&controls);
            let mut dydt = vec![0.0; model.state_dim()];
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter(|| rhs(&model, &mut ws, 0.0, black_box(&y), &drive, &mut dydt).unwrap());
            });
        }
    }
    group.finish();
}

fn bench_mass_matrix(c: &mut Criterion) {
    // The diagnostic full M(q) (allocates; not on the hot path): for comparison only.
    let model = rhs_model(10, Formulation::Foreshortening);
    let mut ws = Workspace::new(&model);
    let y = generic_state(&model, 1);
    let q = &y[model.layout().q()];
    c.bench_function("dynamics/mass_matrix/10", |b| b.iter(|| mass_matrix(&model, &mut ws, black_box(q))));
}

/// Issue 24 item 3: the linear model (A, B, C, D by dual numbers) of the nonlinear model and of
/// the foreshortening one on the same random body, n = 6, at the generic state; a torque and a
/// tip force in, the attitude, the rates and the tip's displacement out (what the Python
/// `Simulator.linearize` example of docs/performance.md asks for).
fn bench_linearize(c: &mut Criterion) {
    let mut group = c.benchmark_group("linear/linearize");
    let n = 6;
    let inputs = [Input::Torque, Input::ProbeForce("tip1".into())];
    let outputs = [Output::Attitude, Output::Omega, Output::Probe("tip1".into())];
    for (label, model) in [("nonlinear", nonlinear_rhs_model(n)), ("foreshortening", rhs_model(n, Formulation::Foreshortening))] {
        let y = generic_state(&model, 1);
        let controls = Controls { modal_force: vec![0.0; n], ..Controls::default() };
        group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
            b.iter(|| linearize(&model, 0.0, black_box(&y), &controls, &inputs, &outputs).unwrap());
        });
    }
    group.finish();
}

criterion_group!(benches, bench_rhs, bench_mass_matrix, bench_linearize);
criterion_main!(benches);

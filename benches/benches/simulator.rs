//! The integrator on the real right-hand side and the simulator's two entry points:
//! one adaptive Dormand-Prince 5(4) (RK45) step, the whole 1000 s translational maneuver
//! (the default sail of sailcore-fe and the fixture cross, n = 3, rtol 1e-8, atol 1e-10), the fixed-step control path `Simulator::step` and a
//! batch of maneuvers on 1 and 2 threads (`sailcore_core::batch`); `step(0.1)` of the
//! nonlinear model against the foreshortening one at the same number of coordinates
//! (`simulator/step_nonlinear`).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use sailcore_benches::{
    control_simulator, cross_model, default_sail, generic_state, maneuver_model, maneuver_options, nonlinear_rhs_model, pressure_model, rhs_model,
    run_maneuver, run_maneuver_with, ModelSystem,
};
use sailcore_core::batch::{run_batch, BatchOptions, BatchRun};
use sailcore_core::{Controls, Formulation, Method, State};
use sailcore_ode::{Dopri5, Options};

fn bench_rk45_step(c: &mut Criterion) {
    let model = maneuver_model(3, Formulation::Foreshortening);
    let mut sys = ModelSystem::new(&model);
    let mut rk = Dopri5::new(model.state_dim(), Options::with_tol(1e-8, 1e-10)).unwrap();
    rk.init(0.0, &generic_state(&model, 2)).unwrap();
    // Settle the step size and the FSAL stage, then bench the next step from that state.
    for _ in 0..5 {
        rk.step(&mut sys).unwrap();
    }
    c.bench_function("ode/rk45_step/3", |b| {
        b.iter_batched_ref(|| rk.clone(), |rk| black_box(rk.step(&mut sys).unwrap()), BatchSize::SmallInput)
    });
}

fn bench_maneuver(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulator/maneuver1");
    group.sample_size(20);
    for (name, model) in [("default_sail", pressure_model(default_sail(3))), ("fixture_cross", maneuver_model(3, Formulation::Foreshortening))] {
        let (_, nfev, nsteps) = run_maneuver(&model, 1000.0);
        eprintln!("maneuver 1, {name}, n = 3, 1000 s, rtol 1e-8: nfev {nfev}, nsteps {nsteps}");
        group.bench_function(format!("1000s/{name}/3"), |b| b.iter(|| run_maneuver(black_box(&model), 1000.0)));
        let (_, nfev, nsteps) = run_maneuver_with(&model, 1000.0, Method::Dop853);
        eprintln!("maneuver 1, {name}, n = 3, DOP853: nfev {nfev}, nsteps {nsteps}");
        group.bench_function(format!("1000s_dop853/{name}/3"), |b| b.iter(|| run_maneuver_with(black_box(&model), 1000.0, Method::Dop853)));
    }
    group.finish();
}

/// Issue 13: maneuver 1 on the four-boom cross with in- and out-of-plane modes as n grows,
/// RK45 (the paper's), DOP853 and LAWSON45.
fn bench_cross_maneuver(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulator/cross_maneuver1");
    group.sample_size(10);
    for n in [3, 10, 20] {
        let model = cross_model(n);
        for method in [Method::Rk45, Method::Dop853, Method::Lawson45] {
            let (_, nfev, nsteps) = run_maneuver_with(&model, 1000.0, method);
            eprintln!("cross maneuver 1, n = {n}, {}: nfev {nfev}, nsteps {nsteps}", method.name());
            group.bench_function(format!("1000s_{}/{n}", method.name()), |b| b.iter(|| run_maneuver_with(black_box(&model), 1000.0, method)));
        }
    }
    group.finish();
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulator/step");
    let sail = pressure_model(default_sail(3));
    let mut sim = control_simulator(&sail, 3);
    group.bench_function("dt0.1/default_sail/3", |b| b.iter(|| sim.step(black_box(0.1), 1).unwrap()));
    for n in [3usize, 10, 20] {
        let model = maneuver_model(n, Formulation::Foreshortening);
        for method in [Method::Rk45, Method::Lawson45] {
            let mut sim = control_simulator(&model, 3);
            sim.set_step_method(method).unwrap();
            // (RK45 keeps its old name, the baseline of earlier rounds)
            let name = if method == Method::Rk45 { format!("dt0.1/fixture_cross/{n}") } else { format!("dt0.1/fixture_cross/{n}/{}", method.name()) };
            group.bench_function(name, |b| b.iter(|| sim.step(black_box(0.1), 1).unwrap()));
        }
    }
    group.finish();
}

/// Issue 24 item 3: `Simulator::step(0.1, 1)` of the nonlinear model (the benches' seeded
/// nonlinear random body, n = 3 and 6) beside the foreshortening model of the same random body
/// and n, RK45 and LAWSON45, a torque and a force held.  The state is put back every 1000
/// steps (outside the timing) so that the held inputs never spin the body up far from the
/// generic state.
fn bench_nonlinear_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulator/step_nonlinear");
    for n in [3usize, 6] {
        for (label, model) in [("nonlinear", nonlinear_rhs_model(n)), ("foreshortening", rhs_model(n, Formulation::Foreshortening))] {
            for method in [Method::Rk45, Method::Lawson45] {
                let mut sim = control_simulator(&model, 3);
                sim.set_step_method(method).unwrap();
                let start = sim.state().clone();
                group.bench_function(format!("dt0.1/{label}/{n}/{}", method.name()), |b| {
                    b.iter_custom(|iters| {
                        let mut total = Duration::ZERO;
                        let mut left = iters;
                        while left > 0 {
                            let chunk = left.min(1000);
                            sim.restore(start.clone()).unwrap();
                            let t0 = Instant::now();
                            for _ in 0..chunk {
                                sim.step(black_box(0.1), 1).unwrap();
                            }
                            total += t0.elapsed();
                            left -= chunk;
                        }
                        total
                    })
                });
            }
        }
    }
    group.finish();
}

fn bench_batch(c: &mut Criterion) {
    // 8 maneuvers of 200 s from seeded modal states, on 1 and 2 threads (the ratio is the
    // parallel scaling; on a shared machine read it from one run).
    let model = pressure_model(default_sail(3));
    let runs: Vec<BatchRun> = (0..8u64)
        .map(|i| {
            let lay = model.layout();
            let mut y = vec![0.0; lay.dim()];
            y[lay.quaternion().start] = 1.0;
            y[lay.q().start] = 0.01 * i as f64;
            BatchRun::new(State { t: 0.0, y, controls: Controls::default() }, 200.0)
        })
        .collect();
    let mut group = c.benchmark_group("batch/maneuver1_200s_x8");
    group.sample_size(10);
    for n_threads in [1usize, 2] {
        let options = BatchOptions { run: maneuver_options(), t_eval: Some(vec![200.0]), n_threads };
        group.bench_function(format!("threads{n_threads}"), |b| b.iter(|| run_batch(&model, black_box(&runs), &options)));
    }
    group.finish();
}

criterion_group!(benches, bench_rk45_step, bench_maneuver, bench_cross_maneuver, bench_step, bench_nonlinear_step, bench_batch);
criterion_main!(benches);

//! The full-order FE transient (sailcore-fe) on the default mesh under maneuver 2's loads
//! (pressure on the current film normals, the follower tip force), after 1000 steps at the
//! default step (0.8 of the stable step), so that the film is off its equilibrium:
//! - `fe_transient/step/default_sail/<threads>`: one `Stepper::step`;
//! - `fe_transient/internal_forces/default_sail/<threads>`: one `ForcePass::evaluate` (the
//!   element loops, the nodal sums, the pressure);
//! - `fe_transient/internal_forces/default_sail/serial_scatter`: the same pass as the code
//!   before the force pass did it (`force_pass::serial_reference`: one loop over the element
//!   kernels scattering into the nodes), the baseline of the ratio.
//!
//! Thread counts 1 and 2 run in their own rayon pools.  Ratios: docs/performance.md ("The full-order FE transient").

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use sailcore_core::{LoadSpec, NodeRef, PressureLaw, PAPER_PRESSURE};
use sailcore_fe::force_pass::{serial_reference, ForcePass};
use sailcore_fe::{FreeSail, SailParams, TransientOptions};

type V3 = Vector3<f64>;

fn bench_transient(c: &mut Criterion) {
    let opts = TransientOptions::default();
    let sail = FreeSail::new(&SailParams::default(), &opts, None, None).expect("set-up");
    let loads = [
        LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: NodeRef::Probe("tip3".into()), force: [0.0, 0.0, 0.01].into(), follower: true, scale: None },
    ];
    let dt = sail.step_size(&opts);
    let model = &sail.model;
    eprintln!("default mesh: {} nodes, {} membranes, stable step {:.4e} s, step {dt:.4e} s", model.n_nodes(), model.membranes.len(), sail.stable_step);
    let mut st = sail.stepper(&loads, &opts).expect("loads");
    // move off the equilibrium first: the pressure has deformed the film a little
    for _ in 0..1000 {
        st.step(dt);
    }
    let (x, r) = (st.positions().to_vec(), st.rotations().to_vec());
    let n = model.n_nodes();
    let (mut f, mut m, mut ext) = (vec![V3::zeros(); n], vec![V3::zeros(); n], vec![V3::zeros(); n]);
    let mut group = c.benchmark_group("fe_transient");
    group.bench_function("internal_forces/default_sail/serial_scatter", |b| {
        b.iter(|| black_box(serial_reference(model, black_box(&x), &r, PAPER_PRESSURE, &mut f, &mut m, &mut ext)))
    });
    let mut pass = ForcePass::new(model);
    for threads in [1, 2] {
        let pool = sailcore_fe::force_pass::thread_pool(Some(threads)).expect("thread pool");
        // the timing loop runs inside the pool (criterion itself stays on this thread)
        group.bench_function(format!("internal_forces/default_sail/{threads}"), |b| {
            b.iter_custom(|iters| {
                pool.install(|| {
                    let start = Instant::now();
                    for _ in 0..iters {
                        pass.evaluate(model, black_box(&x), &r, PAPER_PRESSURE, &mut f, &mut m, Some(&mut ext));
                    }
                    black_box(f[1].x);
                    start.elapsed()
                })
            })
        });
        group.bench_function(format!("step/default_sail/{threads}"), |b| {
            b.iter_custom(|iters| {
                pool.install(|| {
                    let start = Instant::now();
                    for _ in 0..iters {
                        st.step(black_box(dt));
                    }
                    start.elapsed()
                })
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_transient);
criterion_main!(benches);

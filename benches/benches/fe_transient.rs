//! One explicit time step of the full-order FE transient (sailcore-fe `Stepper::step`) on the
//! default mesh under maneuver 2's loads (pressure on the current film normals, the follower
//! tip force), at the default step (0.8 of the stable step).  Its ratio to the reduced
//! model's cost is in docs/performance.md.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use sailcore_core::{LoadSpec, NodeRef, PressureLaw, PAPER_PRESSURE};
use sailcore_fe::{FreeSail, SailParams, TransientOptions};

fn bench_step(c: &mut Criterion) {
    let opts = TransientOptions::default();
    let sail = FreeSail::new(&SailParams::default(), &opts, None, None).expect("set-up");
    let loads = [
        LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: NodeRef::Probe("tip3".into()), force: [0.0, 0.0, 0.01].into(), follower: true, scale: None },
    ];
    let dt = sail.step_size(&opts);
    eprintln!("default mesh: {} nodes, {} membranes, stable step {:.4e} s, step {dt:.4e} s", sail.model.n_nodes(), sail.model.membranes.len(), sail.stable_step);
    let mut st = sail.stepper(&loads, &opts).expect("loads");
    // move off the equilibrium first: the pressure has deformed the film a little
    for _ in 0..1000 {
        st.step(dt);
    }
    c.bench_function("fe_transient/step/default_sail", |b| b.iter(|| st.step(black_box(dt))));
}

criterion_group!(benches, bench_step);
criterion_main!(benches);

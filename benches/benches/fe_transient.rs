//! The full-order FE transient (sailcore-fe) on the default mesh under maneuver 2's loads
//! (pressure on the current film normals, the follower tip force), after 1000 steps at the
//! default step (0.8 of the stable step), so that the film is off its equilibrium:
//! - `fe_transient/step/default_sail/<threads>`: one `Stepper::step`;
//! - `fe_transient/internal_forces/default_sail/<threads>`: one `ForcePass::evaluate` (the
//!   element loops, the nodal sums, the pressure);
//! - `fe_transient/internal_forces/default_sail/serial_scatter`: the same pass as the code
//!   before the force pass did it (one loop over the elements calling the element kernels
//!   and scattering into the nodes; kept here only, as the baseline of the ratio).
//!
//! Thread counts 1 and 2 run in their own rayon pools.  Ratios: docs/_incoming/fe-transient-speed.md.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, Vector3};
use sailcore_core::{LoadSpec, NodeRef, PressureLaw, PAPER_PRESSURE};
use sailcore_fe::force_pass::ForcePass;
use sailcore_fe::{FreeSail, Model, SailParams, TransientOptions};

type V3 = Vector3<f64>;

/// The internal-force pass of sailcore-fe at commit 6114923 (`transient::internal`): the
/// serial scatter loop the force pass replaced, for the ratio.
fn serial_scatter(model: &Model, x: &[V3], r: &[Matrix3<f64>], f: &mut [V3], m: &mut [V3], pressure: f64, ext: &mut [V3]) -> f64 {
    f.iter_mut().for_each(|v| *v = V3::zeros());
    m.iter_mut().for_each(|v| *v = V3::zeros());
    ext.iter_mut().for_each(|v| *v = V3::zeros());
    let mut energy = 0.0;
    let disp = |n: usize| -> [f64; 3] {
        let p = &model.nodes[n];
        [x[n].x - p[0], x[n].y - p[1], x[n].z - p[2]]
    };
    let c = pressure / 6.0;
    for el in &model.membranes {
        let [i, j, k] = el.nodes;
        let (fe, w) = el.force_energy(&model.film, &[disp(i), disp(j), disp(k)]);
        f[i] += V3::new(fe[0], fe[1], fe[2]);
        f[j] += V3::new(fe[3], fe[4], fe[5]);
        f[k] += V3::new(fe[6], fe[7], fe[8]);
        energy += w;
        let n2a = (x[j] - x[i]).cross(&(x[k] - x[i])) * c;
        ext[i] += n2a;
        ext[j] += n2a;
        ext[k] += n2a;
    }
    for el in &model.cables {
        let [a, b] = el.nodes;
        let out = el.evaluate(disp(a), disp(b));
        f[a] += V3::new(out.force[0], out.force[1], out.force[2]);
        f[b] += V3::new(out.force[3], out.force[4], out.force[5]);
        energy += out.energy(el);
    }
    for el in &model.beams {
        let [a, b] = el.nodes;
        let out = el.corotational([x[a], x[b]], [&r[a], &r[b]]);
        f[a] += out.force[0];
        f[b] += out.force[1];
        m[a] += out.moment[0];
        m[b] += out.moment[1];
        energy += out.energy;
    }
    energy
}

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
        b.iter(|| black_box(serial_scatter(model, black_box(&x), &r, &mut f, &mut m, PAPER_PRESSURE, &mut ext)))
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

//! The transient's internal-force pass (`sailcore_fe::force_pass`) and its threads: the same
//! bits as a plain serial loop over the element kernels, and the same bits for any thread
//! count, in one pass and over a whole run.

use nalgebra::{Matrix3, Vector3};
use sailcore_core::{LoadSpec, NodeRef, PressureLaw};
use sailcore_fe::elements::FilmState;
use sailcore_fe::force_pass::{serial_reference, thread_pool, ForcePass};
use sailcore_fe::{FeError, FreeSail, Model, SailParams, TransientOptions, PAPER_PRESSURE};

type V3 = Vector3<f64>;

/// film_divisions 6, boom_elements 12: 558 nodes, 864 membranes, so that the pass has several
/// element tasks (32 blocks of 4) and node tasks (256 nodes) to split.
fn coarse() -> SailParams {
    SailParams { film_divisions: 6, boom_elements: 12, ..SailParams::default() }
}

fn loads() -> [LoadSpec; 2] {
    [
        LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: NodeRef::Probe("tip3".into()), force: [0.0, 0.0, 0.01].into(), follower: true, scale: None },
    ]
}

/// The oracle, `force_pass::serial_reference` (one serial loop over the element kernels, the
/// code before the pass), and the number of membranes that are not taut.
fn serial(model: &Model, x: &[V3], r: &[Matrix3<f64>], pressure: f64) -> (Vec<V3>, Vec<V3>, Vec<V3>, f64, usize) {
    let n = model.n_nodes();
    let (mut f, mut m, mut ext) = (vec![V3::zeros(); n], vec![V3::zeros(); n], vec![V3::zeros(); n]);
    let energy = serial_reference(model, x, r, pressure, &mut f, &mut m, &mut ext);
    let disp = |k: usize| [x[k].x - model.nodes[k][0], x[k].y - model.nodes[k][1], x[k].z - model.nodes[k][2]];
    let not_taut = model.membranes.iter().filter(|el| el.evaluate(&model.film, &el.nodes.map(disp)).state != FilmState::Taut).count();
    (f, m, ext, energy, not_taut)
}

fn bits(v: &[V3]) -> Vec<u64> {
    v.iter().flat_map(|p| p.iter().map(|c| c.to_bits()).collect::<Vec<_>>()).collect()
}

/// After 400 steps under the loads, and once more with every node shaken by up to 2 mm (taut,
/// wrinkled and slack membranes side by side), the pass on 1 and 2 threads gives the
/// oracle's forces, moments, pressure forces and energy bit for bit.
#[test]
fn pass_gives_the_serial_loops_bits_on_any_thread_count() {
    let opts = TransientOptions::default();
    let sail = FreeSail::new(&coarse(), &opts, None, None).unwrap();
    let model = &sail.model;
    let mut st = sail.stepper(&loads(), &opts).unwrap();
    let dt = sail.step_size(&opts);
    thread_pool(Some(1)).unwrap().install(|| (0..400).for_each(|_| st.step(dt)));
    let shaken: Vec<V3> = st.positions().iter().enumerate().map(|(k, p)| p + V3::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos(), (k as f64 * 2.9).sin()) * 2e-3).collect();
    let mut not_taut_seen = 0;
    for x in [st.positions().to_vec(), shaken] {
        let r = st.rotations();
        let (f0, m0, e0, w0, not_taut) = serial(model, &x, r, PAPER_PRESSURE);
        not_taut_seen = not_taut_seen.max(not_taut);
        for threads in [1, 2] {
            let mut pass = ForcePass::new(model);
            let n = model.n_nodes();
            let (mut f, mut m, mut ext) = (vec![V3::zeros(); n], vec![V3::zeros(); n], vec![V3::zeros(); n]);
            thread_pool(Some(threads)).unwrap().install(|| pass.evaluate(model, &x, r, PAPER_PRESSURE, &mut f, &mut m, Some(&mut ext)));
            assert_eq!(bits(&f), bits(&f0), "forces, {threads} threads");
            assert_eq!(bits(&m), bits(&m0), "moments, {threads} threads");
            assert_eq!(bits(&ext), bits(&e0), "pressure, {threads} threads");
            assert_eq!(pass.energy().to_bits(), w0.to_bits(), "energy, {threads} threads");
        }
    }
    // the lanes that are not taut took the law's other branch
    assert!(not_taut_seen > 10, "only {not_taut_seen} membranes not taut");
}

/// A whole run under the loads (2 s, 2300 steps) gives the same samples on 1 and 2 threads,
/// bit for bit; `threads = 0` is refused by name.
#[test]
fn runs_are_the_same_bits_on_one_and_two_threads() {
    let sail = FreeSail::new(&coarse(), &TransientOptions::default(), None, None).unwrap();
    let run = |threads| {
        let opts = TransientOptions { threads: Some(threads), ..Default::default() };
        sail.run(&loads(), 2.0, None, &opts, None, None).unwrap()
    };
    let (one, two) = (run(1), run(2));
    let words = |r: &sailcore_fe::TransientRun| -> Vec<u64> {
        let (t, p) = (&r.trajectory, &r.report);
        t.y.iter().chain(&t.probes).chain(&t.energy).chain(&t.angular_momentum).chain(&p.work).chain(&p.max_film_deflection).map(|v| v.to_bits()).collect()
    };
    assert!(one.report.steps > 2000 && one.report.steps == two.report.steps);
    assert_eq!(words(&one), words(&two));
    let bad = TransientOptions { threads: Some(0), ..Default::default() };
    let err = sail.run(&loads(), 1.0, None, &bad, None, None).unwrap_err();
    assert!(matches!(err, FeError::InvalidParameter { .. }) && err.to_string().contains("threads"), "{err}");
}

//! The full-order transient of the free sail on a coarse mesh: conservation without loads,
//! the centre of mass under uniform pressure, agreement with the reduced model.

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::{Formulation, LoadSpec, Model as ReducedModel, NodeRef, PressureLaw, RunOptions, Simulator};
use sailcore_fe::{analyze, AnalysisOptions, FreeSail, NodeSet, ParamValue, SailParams, TransientOptions, PAPER_PRESSURE};

fn coarse() -> SailParams {
    let mut p = SailParams::default();
    p.set("film_divisions", ParamValue::Count(2)).unwrap();
    p.set("boom_elements", ParamValue::Count(6)).unwrap();
    p
}

fn pressure() -> LoadSpec {
    LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE }
}

fn range(v: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
    hi - lo
}

/// A free sail spun up rigidly (about 2 rad about a skew axis in 60 s) and left alone: the
/// spin stretches it and it vibrates, yet energy, linear and angular momentum stay.
#[test]
fn free_spinning_sail_keeps_energy_and_momenta() {
    let opts = TransientOptions { omega: [0.01, -0.02, 0.03], ..Default::default() };
    let sail = FreeSail::new(&coarse(), &opts, None, None).unwrap();
    let run = sail.run(&[], 60.0, None, &opts, None, None).unwrap();
    let tr = &run.trajectory;
    let t_count = tr.t.len();
    let e0 = tr.energy[0];
    let de = range(tr.energy.iter().cloned());
    let strain = range(run.report.strain_energy.iter().cloned());
    let l0 = Vector3::from_column_slice(&tr.angular_momentum[0..3]);
    let dl = (0..t_count).map(|k| (Vector3::from_column_slice(&tr.angular_momentum[3 * k..3 * k + 3]) - l0).norm()).fold(0.0, f64::max);
    let p = (0..t_count).map(|k| Vector3::from_column_slice(&tr.linear_momentum[3 * k..3 * k + 3]).norm()).fold(0.0, f64::max);
    let q_last = &tr.y[13 * (t_count - 1) + 3..13 * (t_count - 1) + 7];
    let turned = 2.0 * q_last[0].abs().min(1.0).acos();
    eprintln!("E0 {e0} dE {de} strain range {strain} |L0| {} dL {dl} |P| {p} turned {turned}", l0.norm());
    // the hub turned by far more than 1 rad
    assert!(turned > 1.5, "{turned}");
    // the spin loads the sail: the strain energy swings, the total does not
    assert!(strain > 1e-5 * e0, "strain energy range {strain} J vs kinetic {e0} J");
    // measured: 1e-9 of the kinetic energy, 2e-5 of the strain energy's swing
    assert!(de < 1e-7 * e0 && de < 1e-3 * strain, "energy range {de} J of {e0} J");
    assert!(dl < 1e-9 * l0.norm(), "angular momentum change {dl} of {}", l0.norm());
    // momentum of a spin about the hub: M v_cm, with the CM a few cm off the hub; kept to round-off
    let p0 = Vector3::from_column_slice(&tr.linear_momentum[0..3]);
    let dp = (0..t_count).map(|k| (Vector3::from_column_slice(&tr.linear_momentum[3 * k..3 * k + 3]) - p0).norm()).fold(0.0, f64::max);
    assert!(dp < 1e-12 * l0.norm() / 100.0 + 1e-12, "linear momentum change {dp} (|P| {p})");
}

/// Under the uniform solar pressure the linear momentum grows by exactly the impulse of the
/// loads, and the centre of mass accelerates as F/m with F = p A_film along the normal.
#[test]
fn uniform_pressure_moves_the_centre_of_mass_as_f_over_m() {
    let opts = TransientOptions::default();
    let sail = FreeSail::new(&coarse(), &opts, None, None).unwrap();
    let run = sail.run(&[pressure()], 50.0, Some(&[0.0, 10.0, 25.0, 50.0]), &opts, None, None).unwrap();
    let tr = &run.trajectory;
    let m = run.report.total_mass;
    let area: f64 = sail.model.film_area.iter().sum();
    for k in 0..tr.t.len() {
        let p = Vector3::from_column_slice(&tr.linear_momentum[3 * k..3 * k + 3]);
        let j = Vector3::from_column_slice(&run.report.impulse[3 * k..3 * k + 3]);
        assert!((p - j).norm() <= 1e-12 * j.norm().max(1e-30) + 1e-18, "t {}: P {p} vs impulse {j}", tr.t[k]);
        let a_cm = p.z / m / tr.t[k].max(1e-30);
        let expect = PAPER_PRESSURE * area / m;
        if tr.t[k] > 0.0 {
            eprintln!("t {} a_cm {a_cm} vs {expect}, lateral {} {}", tr.t[k], p.x, p.y);
            assert!((a_cm - expect).abs() < 1e-4 * expect, "t {}: {a_cm} vs {expect}", tr.t[k]);
        }
    }
    let w = run.report.work.last().unwrap();
    let e = tr.energy.last().unwrap();
    eprintln!("work {w} energy {e}");
    assert!((w - e).abs() < 1e-3 * w, "energy {e} J vs work of the pressure {w} J");
}

/// In the linear limit (maneuver 2's loads scaled by 0.01: tip deflections of ~1 cm) the
/// reduced model with the modes of the same (flat pretensioned) state converges to the full
/// model as modes are added: the difference is the modal truncation error.  Two time steps
/// agree with each other.
#[test]
fn small_loads_agree_with_the_reduced_model() {
    let params = coarse();
    let scale = 0.01;
    let small_pressure = LoadSpec::SolarPressure { law: PressureLaw::Constant(scale * PAPER_PRESSURE), reference_pressure: scale * PAPER_PRESSURE };
    let tip_force = LoadSpec::PointForce { node: NodeRef::Probe("tip3".into()), force: Vector3::new(0.0, 0.0, 0.01 * scale), follower: true, scale: None };
    let loads = [small_pressure, tip_force];
    let t_eval: Vec<f64> = (0..=200).map(|k| k as f64).collect();
    let opts = TransientOptions::default();
    let sail = FreeSail::new(&params, &opts, None, None).unwrap();
    let full = sail.run(&loads, 200.0, Some(&t_eval), &opts, None, None).unwrap();
    let half = TransientOptions { dt: Some(0.5 * sail.step_size(&opts)), ..Default::default() };
    let fine = sail.run(&loads, 200.0, Some(&t_eval), &half, None, None).unwrap();
    let probe = full.probe_names.iter().position(|p| p == "tip1").unwrap();
    let np = full.probe_names.len();
    let z = |probes: &[f64], k: usize| probes[(k * np + probe) * 3 + 2];
    let peak = (0..t_eval.len()).map(|k| z(&full.trajectory.probes, k).abs()).fold(0.0, f64::max);
    let dt_err = (0..t_eval.len()).map(|k| (z(&full.trajectory.probes, k) - z(&fine.trajectory.probes, k)).abs()).fold(0.0, f64::max);
    let mut errs = Vec::new();
    for n_modes in [3, 40] {
        // modes of the flat pretensioned state: the state the small motion is about
        let analysis = analyze(&params, &AnalysisOptions { n_modes, pressure: 0.0, ..Default::default() }, None).unwrap();
        let model = Arc::new(ReducedModel::new(analysis.body.clone(), Formulation::Foreshortening, &loads, None).unwrap());
        let reduced_probe = model.probe_names().position(|p| p == "tip1").unwrap();
        let reduced_np = model.probe_names().count();
        let mut sim = Simulator::new(model);
        let reduced = sim.run(200.0, &RunOptions { rtol: 1e-10, atol: 1e-14, ..Default::default() }, Some(&t_eval)).unwrap().trajectory;
        let zr = |k: usize| reduced.probes[(k * reduced_np + reduced_probe) * 3 + 2];
        errs.push((0..t_eval.len()).map(|k| (z(&full.trajectory.probes, k) - zr(k)).abs()).fold(0.0, f64::max));
    }
    eprintln!("tip-1 deflection: peak {peak} m, full vs reduced (3, 40 modes) {errs:?} m, dt vs dt/2 {dt_err} m");
    // measured: 6.6 % of the peak with 3 modes, 2.9 % with 40 (12 modes: 5.9 %); the step:
    // below 1e-4 of the peak
    assert!(errs[1] < 0.04 * peak && errs[1] < 0.6 * errs[0], "full vs reduced: {errs:?} m of {peak} m");
    assert!(dt_err < 1e-4 * peak, "dt vs dt/2: {dt_err} m of {peak} m");
}

/// The run polls its interrupt hook (every 1024 steps) and stops with `Interrupted`; a step
/// far above the stable one is reported as an unstable run, not returned as numbers.
#[test]
fn runs_stop_when_interrupted_or_unstable() {
    use sailcore_core::{Interrupt, InterruptFlag};
    use sailcore_fe::FeError;
    let opts = TransientOptions::default();
    let sail = FreeSail::new(&coarse(), &opts, None, None).unwrap();
    let flag = Arc::new(InterruptFlag::new());
    flag.raise();
    let hook: Arc<dyn Interrupt> = flag;
    let err = sail.run(&[pressure()], 100.0, None, &opts, None, Some(hook)).unwrap_err();
    assert!(matches!(err, FeError::Interrupted { .. }), "{err}");
    let unstable = TransientOptions { dt: Some(20.0 * sail.stable_step), ..Default::default() };
    let err = sail.run(&[pressure()], 200.0, Some(&[0.0, 200.0]), &unstable, None, None).unwrap_err();
    assert!(matches!(err, FeError::Transient { .. }), "{err}");
    assert!(err.to_string().contains("transient analysis failed at t = "), "{err}");
}

/// The hub-fixed, damped transient under the reference pressure (stepped on at t = 0) settles
/// to the FE's own nonlinear static solution on `params`: dynamic relaxation with
/// mass-proportional damping critical for the first mode (α = 4π f1).  Returns the static
/// deflection, the settled one, its change over the last 20 s and the run.
fn relax_to_static(params: &SailParams, t_end: f64) -> (f64, f64, f64, sailcore_fe::TransientRun) {
    // the transient's pressure follows the film's current normals: the follower statics
    let statics = analyze(params, &AnalysisOptions { n_modes: 1, follower: true, ..Default::default() }, None).unwrap();
    let f1 = statics.modes.frequencies_hz()[0];
    let opts = TransientOptions { hub_fixed: true, damping: 4.0 * std::f64::consts::PI * f1, nodes: NodeSet::named("film").unwrap(), ..Default::default() };
    let sail = FreeSail::new(params, &opts, None, None).unwrap();
    // every 50 s, and 20 s before the end to see that it settled
    let t_eval: Vec<f64> = (0..t_end as usize / 50).map(|k| 50.0 * k as f64).chain([t_end - 20.0, t_end]).collect();
    let run = sail.run(&[pressure()], t_end, Some(&t_eval), &opts, None, None).unwrap();
    let d = &run.report.max_film_deflection;
    let last = *d.last().unwrap();
    let change = (last - d[d.len() - 2]).abs();
    eprintln!(
        "f1 {f1} Hz, damping {} 1/s: static {} m (dead load {}), settled {last} m (rel. diff {:.2e}), last 20 s {change:.2e} m; {} steps in {:.2} s",
        opts.damping,
        statics.max_deflection,
        analyze(params, &AnalysisOptions { n_modes: 1, ..Default::default() }, None).unwrap().max_deflection,
        (last - statics.max_deflection) / statics.max_deflection,
        run.report.steps,
        run.report.seconds
    );
    (statics.max_deflection, last, change, run)
}

/// Dynamic relaxation on the coarse mesh reproduces the nonlinear static deflection
/// (measured: 0.87151776 m against the statics' 0.87139535 m, 1.4e-4; the transient's
/// corotational beams against the statics' moderate-rotation beams), with the hub held
/// exactly, the support's reaction balancing the pressure and the energy balance closed by
/// the dissipated energy.
#[test]
fn damped_hub_fixed_transient_settles_to_the_static_deflection() {
    let (statics, settled, change, run) = relax_to_static(&coarse(), 500.0);
    let tr = &run.trajectory;
    let r = &run.report;
    let t_count = tr.t.len();
    assert!(change < 1e-6 * statics, "not settled: {change} m over the last 20 s");
    assert!((settled - statics).abs() < 3e-4 * statics, "settled {settled} m vs static {statics} m");
    // the hub held: position and attitude exactly the start's, the body frame the inertial one
    for k in 0..t_count {
        assert_eq!(&tr.y[13 * k..13 * k + 7], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], "t {}", tr.t[k]);
    }
    // the film set: its largest |u_z| is the reported series
    let n_out = r.nodes.len();
    assert!(n_out > 10);
    for k in 0..t_count {
        let w = (0..n_out).map(|j| r.nodal_displacements[(k * n_out + j) * 3 + 2]).fold(0.0f64, |m, w| if w.abs() > m.abs() { w } else { m });
        assert_eq!(w, r.max_film_deflection[k]);
    }
    // at rest under the pressure: the support carries it (p × the film's projected area,
    // a little below the flat area: measured 3.4e-5)
    let load = PAPER_PRESSURE * FreeSail::new(&coarse(), &TransientOptions::default(), None, None).unwrap().model.film_area.iter().sum::<f64>();
    let reaction = r.hub_reaction_force[3 * (t_count - 1) + 2];
    assert!((reaction + load).abs() < 2e-4 * load, "reaction {reaction} N vs load {load} N");
    // kinetic + strain + dissipated = work of the pressure (measured 1.7e-9)
    let (e, w, dis) = (tr.energy[t_count - 1], r.work[t_count - 1], r.dissipated[t_count - 1]);
    eprintln!("energy {e} + dissipated {dis} = {} vs work {w}", e + dis);
    assert!(dis > 0.3 * w && (e + dis - w).abs() < 1e-6 * w, "energy {e} + dissipated {dis} vs work {w} J");
}

/// The same on the paper's default mesh (1974 nodes), by hand: `cargo test --release -p
/// sailcore-fe --test transient -- --ignored --nocapture` (about 4.5 minutes of CPU).  The
/// figure is recorded in docs/validation.md §10.5.
#[test]
#[ignore]
fn default_mesh_relaxes_to_the_static_deflection() {
    let started = std::time::Instant::now();
    let (statics, settled, change, _) = relax_to_static(&SailParams::default(), 500.0);
    eprintln!("default mesh: static {statics} m, settled {settled} m, change {change:.2e} m, total {:.1} s", started.elapsed().as_secs_f64());
    // measured: 0.8773067 m against 0.8773232 m, -1.9e-5; 1,138,341 steps, 270 s of CPU
    assert!((settled - statics).abs() < 1e-4 * statics && change < 1e-6 * statics);
}

/// With the hub fixed the velocities and the spin must be zero; the damping is >= 0; node
/// sets name real nodes.
#[test]
fn new_options_are_checked() {
    let sail = FreeSail::new(&coarse(), &TransientOptions::default(), None, None).unwrap();
    let run = |opts: TransientOptions| sail.run(&[], 1.0, None, &opts, None, None).unwrap_err().to_string();
    assert!(run(TransientOptions { hub_fixed: true, velocity: [1.0, 0.0, 0.0], ..Default::default() }).contains("velocity"));
    assert!(run(TransientOptions { hub_fixed: true, omega: [0.0, 0.0, 0.01], ..Default::default() }).contains("omega"));
    assert!(run(TransientOptions { damping: -1.0, ..Default::default() }).contains("damping"));
    assert!(run(TransientOptions { damping: f64::NAN, ..Default::default() }).contains("damping"));
    assert!(run(TransientOptions { nodes: NodeSet::List(vec![NodeRef::Index(0), NodeRef::Index(1_000_000)]), ..Default::default() }).contains("nodes[1]"));
    assert!(run(TransientOptions { nodes: NodeSet::List(vec![NodeRef::Probe("nowhere".into())]), ..Default::default() }).contains("nodes[0]"));
    assert_eq!(NodeSet::named("films"), None);
    // probes by name, in the order given; their displacements are the probes'
    let opts = TransientOptions { nodes: NodeSet::List(vec![NodeRef::Probe("tip3".into()), NodeRef::Index(0)]), ..Default::default() };
    let out = sail.run(&[pressure()], 5.0, Some(&[0.0, 5.0]), &opts, None, None).unwrap();
    let tip3 = sail.model.probe("tip3").unwrap();
    assert_eq!(out.report.nodes, vec![tip3, 0]);
    let np = out.probe_names.len();
    let p = out.probe_names.iter().position(|n| n == "tip3").unwrap();
    assert_eq!(&out.report.nodal_displacements[6..9], &out.trajectory.probes[(np + p) * 3..(np + p) * 3 + 3]);
    assert!(out.report.hub_reaction_force.iter().all(|&f| f == 0.0) && out.report.dissipated.iter().all(|&d| d == 0.0));
}

//! The full-order transient of the free sail on a coarse mesh: conservation without loads,
//! the centre of mass under uniform pressure, agreement with the reduced model.

use std::sync::Arc;

use nalgebra::Vector3;
use sailcore_core::{Formulation, LoadSpec, Model as ReducedModel, NodeRef, PressureLaw, RunOptions, Simulator};
use sailcore_fe::{analyze, AnalysisOptions, FreeSail, ParamValue, SailParams, TransientOptions, PAPER_PRESSURE};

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

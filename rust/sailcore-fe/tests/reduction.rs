//! Static corrections and the nonlinear body's fit (`sailcore_fe::reduction`) on the coarse mesh.

use faer::linalg::solvers::Solve;
use nalgebra::Vector3;
use sailcore_core::{LoadSpec, NodeRef, PressureLaw, PAPER_PRESSURE};
use sailcore_fe::assembly::Assembly;
use sailcore_fe::reduction::{add_static_corrections, correction_patterns};
use sailcore_fe::statics::{Solver, StaticOptions};
use sailcore_fe::{analyze, loads, modes, nonlinear_body, sail, AnalysisOptions, NonlinearOptions, SailParams};

fn coarse() -> SailParams {
    SailParams { film_divisions: 2, boom_elements: 6, ..SailParams::default() }
}

#[test]
fn corrections_keep_the_modes_and_make_the_static_response_exact() {
    let params = coarse();
    let model = sail::build(&params).unwrap();
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm).unwrap();
    let zero = vec![0.0; model.n_dof];
    let mut u = zero.clone();
    solver.solve_step("pretension", &mut u, &zero, &zero, 0.0, &StaticOptions { increments: 1, ..Default::default() }, None).unwrap();
    let plain = modes::prestressed_modes(&model, &mut solver, &u, 3, &Default::default()).unwrap();
    let mut with = plain.clone();
    let names: Vec<String> = ["pressure", "tip3"].iter().map(|s| s.to_string()).collect();
    let patterns = correction_patterns(&model, &u, &names).unwrap();
    let kept = add_static_corrections(&model, &mut solver, &u, &mut with, &patterns).unwrap();
    assert_eq!(kept.len(), 2);
    assert_eq!(with.n_modes(), 5);
    for k in 0..3 {
        assert_eq!(with.omega[k], plain.omega[k]);
        assert_eq!(with.shape(k), plain.shape(k));
    }
    // K⁻¹ P (the FE's linear static response to the pressure) against the basis' own
    // Σ φ_k φ_kᵀ P / ω_k²: equal when K⁻¹ P is in the span, as the correction puts it
    let p = loads::pressure(&model, PAPER_PRESSURE);
    let (a, _) = solver.tangent(&u, 0.0);
    let llt = solver.factor(&a).unwrap();
    let mut x = faer::Mat::from_fn(asm.n_free(), 1, |i, _| p[asm.free_dofs[i]]);
    llt.solve_in_place(x.as_mut());
    let tip = model.probe("tip1").unwrap();
    let free_index = asm.free_dofs.iter().position(|&d| d == model.dof(tip, 2)).unwrap();
    let exact = x[(free_index, 0)];
    let basis = |m: &modes::Modes, count: usize| -> f64 {
        (0..count).map(|k| m.shape(k)[model.dof(tip, 2)] * m.shape(k).iter().zip(&p).map(|(a, b)| a * b).sum::<f64>() / (m.omega[k] * m.omega[k])).sum()
    };
    assert!((basis(&with, 5) - exact).abs() < 1e-9 * exact.abs(), "{} vs {exact}", basis(&with, 5));
    assert!((basis(&plain, 3) - exact).abs() > 1e-4 * exact.abs());
    // the same through analyze, and an unknown name refused by its index
    let opts = AnalysisOptions { n_modes: 3, static_correction: vec!["inertia".into()], ..Default::default() };
    let body = analyze(&params, &opts, None).unwrap().body;
    assert!(body.n_modes() > 3 && body.n_modes() <= 9);
    let bad = AnalysisOptions { static_correction: vec!["pressure".into(), "nowhere".into()], ..Default::default() };
    let err = analyze(&params, &bad, None).unwrap_err().to_string();
    assert!(err.contains("static_correction[1]") && err.contains("nowhere"), "{err}");
}

#[test]
fn the_fit_is_orthogonal_to_its_basis_and_spans_its_samples() {
    let loads = [
        LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: NodeRef::Probe("tip3".into()), force: Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None },
    ];
    let fit = nonlinear_body(&coarse(), &loads, &NonlinearOptions::default(), None, None).unwrap();
    let body = &fit.body;
    let nl = body.nonlinear().expect("nonlinear terms");
    let n = body.n_modes();
    // of the three lowest modes the tip-3 force and the pressure excite two: mode 1 and the
    // tilt about y (mode 2 once the degenerate pair is aligned with the tips); the tilt about
    // x is left out
    assert_eq!(n, 6);
    assert_eq!(fit.coordinates[..2], ["mode 1", "mode 2"]);
    let mut corrections = fit.coordinates[2..].to_vec();
    corrections.sort();
    assert_eq!(corrections, ["inertia rotation (tip3)", "inertia z", "pressure", "tip3"]);
    // Φᵀ M E = 0 (q stays the modal projection)
    let scale = nl.expansion_flat().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..n {
        for j in 0..n {
            for l in 0..n {
                let s: f64 = (0..body.n_nodes()).map(|i| body.mass()[i] * (0..3).map(|a| body.mode(i, k)[a] * nl.expansion(i, a, j, l)).sum::<f64>()).sum();
                assert!(s.abs() < 1e-9 * scale, "{k} {j} {l}: {s}");
            }
        }
    }
    // the fitted range covers every sample, and the fits are close
    for s in &fit.samples {
        for k in 0..n {
            assert!(s.q[k].abs() <= nl.fitted_range()[k]);
        }
    }
    assert!(fit.force_residual < 0.1 && fit.expansion_residual < 0.05, "{} {}", fit.force_residual, fit.expansion_residual);
    // 2 × 5 per load, 2 × 2 per coordinate, 4 per pair, 2 × 2 per coordinate on the pressure,
    // and the tip force ± in five steps on the pressure at 1 and 2 × its level
    assert_eq!(fit.samples.len(), 2 * 5 * 2 + 4 * n + 4 * n * (n - 1) / 2 + 4 * n + 2 * 2 * 5);
    // the lowest three modes, all kept, and no combined rays: the fit of before
    let lowest = NonlinearOptions { excited_modes_only: false, combined_rays: false, ..Default::default() };
    let all = nonlinear_body(&coarse(), &loads, &lowest, None, None).unwrap();
    assert_eq!(all.coordinates[..3], ["mode 1", "mode 2", "mode 3"]);
    assert_eq!(all.body.n_modes(), 7);
    assert_eq!(all.samples.len(), 2 * 5 * 2 + 4 * 7 + 4 * 7 * 6 / 2 + 4 * 7);
    // the excited ones are the same modes (the tilt about y is aligned to leave tip 2 still)
    for k in 0..2 {
        for i in 0..body.n_nodes() {
            for a in 0..3 {
                assert!((body.mode(i, k)[a] - all.body.mode(i, k)[a]).abs() < 1e-9, "mode {k} node {i}");
            }
        }
    }
    let (tip2, tip3) = (body.probe("tip2").unwrap(), body.probe("tip3").unwrap());
    assert!(body.mode(tip2, 1)[2].abs() < 1e-9 * body.mode(tip3, 1)[2].abs());
    // refusals
    let err = nonlinear_body(&coarse(), &[], &NonlinearOptions::default(), None, None).unwrap_err().to_string();
    assert!(err.contains("loads"), "{err}");
    let err = nonlinear_body(&coarse(), &loads, &NonlinearOptions { amplitude: f64::NAN, ..Default::default() }, None, None).unwrap_err().to_string();
    assert!(err.contains("amplitude"), "{err}");
}

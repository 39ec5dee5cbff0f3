//! The paper's sail (Li, Ma & Wang 2011, Sec. III): equilibrium quality, mass properties,
//! the published figures within honest tolerances, and regressions of the values reached.

use std::sync::OnceLock;

use faer::linalg::solvers::Solve;
use sailcore_fe::assembly::Assembly;
use sailcore_fe::model::NodeKind;
use sailcore_fe::modes::{prestressed_modes, ModeOptions};
use sailcore_fe::statics::Solver;
use sailcore_fe::{analyze, frequency_table, sail, Analysis, AnalysisOptions, ReferenceState, SailParams, PAPER_PRESSURE};

fn paper() -> &'static Analysis {
    static A: OnceLock<Analysis> = OnceLock::new();
    A.get_or_init(|| analyze(&SailParams::default(), &AnalysisOptions::default(), None).unwrap())
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn both_static_steps_are_true_equilibria() {
    let a = paper();
    for r in [&a.pretension, &a.loading] {
        // ‖R‖ of the true internal forces; film nodal loads are ~1e-4 N
        assert!(r.residual_norm < 1e-9, "{}: ‖R‖ = {:e}", r.step, r.residual_norm);
        assert_eq!(r.counts.slack_cables, 0);
    }
    assert!(a.loading.load_norm > 1e-3);
    // tension field: no compressive principal stress, no slack film (the paper's min vM > 0)
    for s in [&a.stress_pretension, &a.stress_loaded] {
        assert!(s.min_principal > -1e-6, "{}", s.min_principal);
        assert_eq!(s.states[2], 0, "slack elements");
    }
}

/// Table 2, from the exported body: its nodes are the pretensioned equilibrium (flat: the
/// prestress is in plane), relative to the hub.
#[test]
fn mass_properties_match_table_2() {
    let a = paper();
    let m = a.body.mass_properties();
    assert_eq!(m.total_mass, a.model.mass.iter().sum::<f64>());
    assert!(rel(m.total_mass, 387.72) < 1e-3, "{}", m.total_mass);
    assert!(rel(m.center_of_mass.z, 1.19416) < 1e-3, "{:?}", m.center_of_mass);
    // C4 symmetry survives the pretension step
    assert!(m.center_of_mass.x.abs() < 1e-9 && m.center_of_mass.y.abs() < 1e-9, "{:?}", m.center_of_mass);
    assert!(rel(m.inertia[(0, 0)], 1.92267e5) < 1e-3 && rel(m.inertia[(1, 1)], 1.92267e5) < 1e-3, "{:?}", m.inertia);
    assert!(rel(m.inertia[(0, 0)], m.inertia[(1, 1)]) < 1e-12, "{:?}", m.inertia);
    assert!(rel(m.inertia[(2, 2)], 3.82635e5) < 1e-3, "{:?}", m.inertia);
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        assert!(m.inertia[(i, j)].abs() < 1e-6, "{:?}", m.inertia);
    }
    // the pretensioned sail is flat: every node but the mast's stays in z = 0
    let mast = a.body.probe("mast").unwrap();
    assert!((0..a.body.n_nodes()).filter(|&i| i != mast).all(|i| a.body.node(i).z.abs() < 1e-12));
}

/// The body carries the nodes of the chosen reference state; the modes are those of the
/// loaded state either way.
#[test]
fn body_reference_state_is_the_chosen_equilibrium() {
    let p = SailParams { film_divisions: 4, ..Default::default() };
    let opts = AnalysisOptions { n_modes: 3, ..Default::default() };
    let pre = analyze(&p, &opts, None).unwrap();
    let loaded = analyze(&p, &AnalysisOptions { reference: ReferenceState::Loaded, ..opts }, None).unwrap();
    assert_eq!(pre.body.omega(), loaded.body.omega());
    assert_eq!(pre.body.modes_flat(), loaded.body.modes_flat());
    let dof_z = |a: &Analysis, u: &[f64], i: usize| a.model.nodes[i][2] + u[a.model.dof(i, 2)];
    for i in 0..pre.body.n_nodes() {
        assert_eq!(pre.body.node(i).z, dof_z(&pre, &pre.u_pretension, i), "node {i}");
        assert_eq!(loaded.body.node(i).z, dof_z(&loaded, &loaded.u, i), "node {i}");
    }
    let zmax = |a: &Analysis| {
        (0..a.model.n_nodes())
            .filter(|&i| a.model.node_kind[i] == NodeKind::Film)
            .map(|i| a.body.node(i).z - a.model.nodes[i][2])
            .fold(0.0f64, |m, v| if v.abs() > m.abs() { v } else { m })
    };
    assert_eq!(zmax(&loaded), loaded.max_deflection);
    assert_eq!(zmax(&pre), 0.0);
}

/// Paper: f1 = 0.009245 Hz, max deflection 0.8658 m (within 5%).  Not reached: f2 = f3 =
/// 0.012877 Hz (we get 14% less) and min von Mises 6854/10,030 Pa (31% and 11% less); see
/// docs/structure.md.  All values reached are pinned to 0.5% so that a regression fails.
#[test]
fn published_figures_and_regressions() {
    let a = paper();
    let f = a.modes.frequencies_hz();
    assert!(rel(f[0], 0.009245) < 0.05, "f1 {}", f[0]);
    assert!(rel(a.max_deflection, 0.8658) < 0.05, "deflection {}", a.max_deflection);
    assert!(rel(f[1], f[2]) < 1e-8, "C4 symmetry: f2 = f3");
    let pinned = [
        (f[0], 0.0093100, "f1"),
        (f[1], 0.0110266, "f2"),
        (f[3], 0.0139312, "f4"),
        (a.max_deflection, 0.8773, "max deflection"),
        (a.stress_pretension.min_von_mises, 4694.6, "min vM pretension"),
        (a.stress_loaded.min_von_mises, 8964.2, "min vM pressure"),
    ];
    for (got, want, what) in pinned {
        assert!(rel(got, want) < 5e-3, "{what}: {got} vs pinned {want}");
    }
}

#[test]
fn exported_body_is_mass_normalised_and_well_formed() {
    let a = paper();
    let b = &a.body;
    let n = b.n_modes();
    let mf = b.modal_mass();
    for i in 0..n {
        for j in 0..n {
            let e = if i == j { 1.0 } else { 0.0 };
            assert!((mf[i * n + j] - e).abs() < 1e-8, "M_f[{i},{j}] = {}", mf[i * n + j]);
        }
    }
    let hub = b.probe("hub").unwrap();
    assert_eq!(b.node(hub).norm(), 0.0);
    assert_eq!(b.parents().iter().filter(|p| p.is_none()).count(), 1);
    assert!(b.parents()[hub].is_none());
    // tips 1..4 = +x, +y, −x, −y boom ends
    for (k, dir) in [(1, [1.0, 0.0]), (2, [0.0, 1.0]), (3, [-1.0, 0.0]), (4, [0.0, -1.0])] {
        let r = b.node(b.probe(&format!("tip{k}")).unwrap());
        assert!((r.x / 106.0 - dir[0]).abs() < 1e-2 && (r.y / 106.0 - dir[1]).abs() < 1e-2, "tip{k} at {r:?}");
    }
    let area: f64 = b.area().iter().sum();
    assert!(rel(area, 4.0 * 5523.40) < 1e-4, "film area {area}");
    // mode 1 is the symmetric "umbrella" mode: all four tips rise together
    let z: Vec<f64> = (1..=4).map(|k| b.mode(b.probe(&format!("tip{k}")).unwrap(), 0).z).collect();
    assert!(z.iter().all(|v| rel(*v, z[0]) < 1e-6 && *v > 0.0), "{z:?}");
    // modes 2/3 tilt about y and x: aligned with the booms
    let t2: Vec<f64> = (1..=4).map(|k| b.mode(b.probe(&format!("tip{k}")).unwrap(), 1).z).collect();
    assert!(t2[0] > 0.0 && rel(-t2[2], t2[0]) < 1e-6 && t2[1].abs() < 1e-9 * t2[0], "{t2:?}");
}

/// The sparse shift-invert solution agrees with a dense eigensolution (massless rotations
/// condensed statically, which is exact) on a coarse mesh.
#[test]
fn sparse_modes_agree_with_dense_eigensolution() {
    let p = SailParams { film_divisions: 2, ..Default::default() };
    let model = sail::build(&p).unwrap();
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm).unwrap();
    let (_, u) = sailcore_fe::analysis::pretension_then_pressure(&model, &mut solver, PAPER_PRESSURE).unwrap();
    let sparse = prestressed_modes(&model, &mut solver, &u, 8, &ModeOptions::default()).unwrap();

    let (k, _) = solver.tangent(&u, 0.0);
    let n = asm.n_free();
    let mut kd = faer::Mat::<f64>::zeros(n, n);
    for c in 0..n {
        let range = asm.symbolic.col_range(c);
        for (pos, &r) in range.clone().zip(&asm.symbolic.row_idx()[range]) {
            kd[(r, c)] = k.val()[pos];
            kd[(c, r)] = k.val()[pos];
        }
    }
    let dm = model.dof_mass();
    let mass: Vec<f64> = asm.free_dofs.iter().map(|&d| dm[d]).collect();
    let t: Vec<usize> = (0..n).filter(|&i| mass[i] > 0.0).collect();
    let r: Vec<usize> = (0..n).filter(|&i| mass[i] == 0.0).collect();
    let ktt = faer::Mat::from_fn(t.len(), t.len(), |i, j| kd[(t[i], t[j])]);
    let ktr = faer::Mat::from_fn(t.len(), r.len(), |i, j| kd[(t[i], r[j])]);
    let krr = faer::Mat::from_fn(r.len(), r.len(), |i, j| kd[(r[i], r[j])]);
    let x = krr.llt(faer::Side::Lower).unwrap().solve(ktr.transpose().to_owned());
    let kc = &ktt - &ktr * &x;
    let a = faer::Mat::from_fn(t.len(), t.len(), |i, j| kc[(i, j)] / (mass[t[i]] * mass[t[j]]).sqrt());
    let eig = a.self_adjoint_eigen(faer::Side::Lower).unwrap();
    let s = eig.S();
    for k in 0..8 {
        let dense = s[k].max(0.0).sqrt();
        assert!(rel(sparse.omega[k], dense) < 1e-7, "mode {k}: sparse {} dense {}", sparse.omega[k], dense);
    }
}

/// Table 3 procedure (pseudo inertia relief): the frequencies rise with the load, as in the
/// paper (mode 1 8.98e-3 → 9.25e-3 Hz, modes 2-3 1.055e-2 → 1.116e-2 Hz); values pinned.
#[test]
fn table_3_trend() {
    let loads = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];
    let rows = frequency_table(&SailParams::default(), &loads, PAPER_PRESSURE, 3, true, None).unwrap();
    for w in rows.windows(2) {
        assert!(w[1].frequencies_hz[0] > w[0].frequencies_hz[0], "mode 1 rises");
        assert!(w[1].frequencies_hz[1] > w[0].frequencies_hz[1], "modes 2-3 rise");
    }
    let last = &rows[5].frequencies_hz;
    assert!(rel(last[0], 9.24898e-3) < 0.05 && rel(last[1], 1.11625e-2) < 0.05, "{last:?}");
    assert!(rel(rows[0].frequencies_hz[0], 8.4786e-3) < 5e-3 && rel(rows[0].frequencies_hz[1], 9.5520e-3) < 5e-3, "{:?}", rows[0]);
    assert!(rel(last[0], 9.3303e-3) < 5e-3 && rel(last[1], 1.08129e-2) < 5e-3, "{last:?}");
    assert!(rows.iter().all(|r| r.residual_norm < 1e-9));
}

/// Dead (default) and follower pressure give the same equilibrium to 0.1 %: the film slopes
/// stay ≤ 3e-2 rad.  The follower run also shows that Newton without the load stiffness still
/// reaches a true equilibrium.
#[test]
fn follower_pressure_changes_nothing_measurable() {
    let p = SailParams { film_divisions: 6, ..Default::default() };
    let dead = analyze(&p, &AnalysisOptions { n_modes: 3, ..Default::default() }, None).unwrap();
    let follow = analyze(&p, &AnalysisOptions { n_modes: 3, follower: true, ..Default::default() }, None).unwrap();
    assert!(follow.loading.residual_norm < 1e-9);
    assert!(rel(follow.max_deflection, dead.max_deflection) < 1e-3);
    for (a, b) in follow.modes.omega.iter().zip(&dead.modes.omega) {
        assert!(rel(*a, *b) < 1e-3);
    }
    assert!(dead.max_boom_rotation > 1e-3 && dead.max_boom_rotation < 2e-2, "{}", dead.max_boom_rotation);
}

/// Exported boom rotations follow θy = −∂w/∂x along the +x boom and θx = ∂w/∂y along the +y
/// boom (central differences of the mode's z translations, 4.4 m apart).
#[test]
fn exported_boom_rotations_are_slopes() {
    let b = &paper().body;
    for k in 0..3 {
        for (tip, axis) in [("tip1", 0usize), ("tip2", 1usize)] {
            let t = b.probe(tip).unwrap();
            let i = t - 12; // mid-boom node; boom nodes are numbered outwards, tip last
            let h = b.node(i + 1)[axis] - b.node(i - 1)[axis];
            let slope = (b.mode(i + 1, k).z - b.mode(i - 1, k).z) / h;
            let theta = b.rotation(i, k);
            let got = if axis == 0 { -theta.y } else { theta.x };
            let scale = b.rotation(t, k).norm().max(1e-12);
            assert!((got - slope).abs() < 2e-2 * scale + 1e-3 * slope.abs(), "mode {k} {tip}: θ {got} vs slope {slope}");
        }
    }
}

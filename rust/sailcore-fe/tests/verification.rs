//! Verification of the FE code against closed-form solutions: a pretensioned string, a
//! pretensioned square membrane, a cantilever beam (statics and frequencies), and the
//! assembled tangent against finite differences of the internal force.

use sailcore_fe::assembly::Assembly;
use sailcore_fe::elements::wrinkling::plane_stress;
use sailcore_fe::elements::{Beam, BeamSection, Membrane, MembraneMaterial, Truss};
use sailcore_fe::model::{BeamKind, CableKind, Model, NodeKind, Parts};
use sailcore_fe::modes::{prestressed_modes, ModeOptions};
use sailcore_fe::statics::{Solver, StaticOptions};
use sailcore_fe::{FilmLaw, WrinkleTangent};
use std::f64::consts::PI;

fn film() -> MembraneMaterial {
    MembraneMaterial {
        d: plane_stress(2.48e9, 0.34),
        young: 2.48e9,
        law: FilmLaw::TensionField,
        tangent: WrinkleTangent::Spectral,
        eta: 0.0,
        thickness: 2.5e-6,
        density: 1572.0,
    }
}

fn empty(nodes: Vec<[f64; 3]>, rot: bool) -> Parts {
    let n = nodes.len();
    Parts {
        nodes,
        node_kind: vec![NodeKind::Film; n],
        has_rotation: vec![rot; n],
        membranes: vec![],
        film: film(),
        cables: vec![],
        beams: vec![],
        point_masses: vec![],
        fixed_nodes: vec![],
        hub: 0,
        probes: vec![],
    }
}

fn modes_hz(model: &Model, u: &[f64], n: usize) -> Vec<f64> {
    let asm = Assembly::new(model);
    let mut solver = Solver::new(model, &asm).unwrap();
    let opts = ModeOptions { shift_hz: 1e-6, ..Default::default() };
    prestressed_modes(model, &mut solver, u, n, &opts).unwrap().frequencies_hz()
}

/// A string of `n` prestressed trusses, ends fixed: the lumped chain has exactly
/// `ω_k = 2 sqrt(T/(m h)) sin(kπ/(2n))`, the continuum `f_k = k/(2L) sqrt(T/μ)`.
#[test]
fn pretensioned_string_frequencies() {
    let (n, l, area, rho, stress) = (40, 2.0, 7.85e-7, 1440.0, 1.2e8);
    let h = l / n as f64;
    let nodes: Vec<[f64; 3]> = (0..=n).map(|i| [i as f64 * h, 0.0, 0.0]).collect();
    let mut p = empty(nodes.clone(), false);
    for i in 0..n {
        p.cables.push((Truss::new([i, i + 1], nodes[i], nodes[i + 1], area, 62e9, stress), CableKind::Tip, rho));
    }
    p.fixed_nodes = vec![0, n];
    let model = Model::new(p);
    let f = modes_hz(&model, &vec![0.0; model.n_dof], 6);
    let tension = stress * area;
    let mu = rho * area;
    for k in 1..=3 {
        let discrete = 2.0 * (tension / (mu * h * h)).sqrt() * (k as f64 * PI / (2.0 * n as f64)).sin() / (2.0 * PI);
        let continuum = k as f64 / (2.0 * l) * (tension / mu).sqrt();
        // transverse modes come in y/z pairs
        for f_pair in [f[2 * k - 2], f[2 * k - 1]] {
            assert!((f_pair - discrete).abs() < 1e-8 * discrete, "mode {k}: {f_pair} vs {discrete}");
            assert!((f_pair - continuum).abs() < 5e-3 * continuum);
        }
    }
}

/// A square film stretched biaxially (boundary held): `f_mn = c/(2a) sqrt(m² + n²)`,
/// `c = sqrt(S/ρ)` with the 2nd PK stress `S` of the stretch.
#[test]
fn pretensioned_square_membrane_frequencies() {
    let (n, a, eps) = (16, 1.0, 1e-4);
    let h = a / n as f64;
    let id = |i: usize, j: usize| j * (n + 1) + i;
    let nodes: Vec<[f64; 3]> = (0..=n).flat_map(|j| (0..=n).map(move |i| [i as f64 * h, j as f64 * h, 0.0])).collect();
    let mut p = empty(nodes.clone(), false);
    for j in 0..n {
        for i in 0..n {
            let (a0, a1, a2, a3) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            // alternate diagonals: a symmetric ("union jack") pattern
            let tris = if (i + j) % 2 == 0 { [[a0, a1, a2], [a0, a2, a3]] } else { [[a0, a1, a3], [a1, a2, a3]] };
            for t in tris {
                p.membranes.push((Membrane::new(t, [nodes[t[0]], nodes[t[1]], nodes[t[2]]]), 0));
            }
        }
    }
    p.fixed_nodes = (0..nodes.len()).filter(|&k| {
        let (i, j) = (k % (n + 1), k / (n + 1));
        i == 0 || j == 0 || i == n || j == n
    }).collect();
    let model = Model::new(p);
    let mut u = vec![0.0; model.n_dof];
    for (k, x) in nodes.iter().enumerate() {
        u[model.dof(k, 0)] = eps * x[0];
        u[model.dof(k, 1)] = eps * x[1];
    }
    let f = modes_hz(&model, &u, 4);
    let s = 2.48e9 / (1.0 - 0.34) * (eps + 0.5 * eps * eps);
    let c = (s / 1572.0).sqrt();
    let f11 = c / (2.0 * a) * 2f64.sqrt();
    let f12 = c / (2.0 * a) * 5f64.sqrt();
    assert!((f[0] - f11).abs() < 0.01 * f11, "f11 {} vs {f11}", f[0]);
    assert!((f[1] - f12).abs() < 0.02 * f12 && (f[2] - f12).abs() < 0.02 * f12, "f12 {:?} vs {f12}", &f[1..3]);
    assert!((f[1] - f[2]).abs() < 1e-6 * f12, "f12 = f21 by symmetry");
}

fn cantilever(n: usize) -> (Model, BeamSection, f64) {
    let l = 106.0;
    let s = BeamSection::pipe(0.229, 7.5e-6, 124e9, 0.3, 1908.0);
    let nodes: Vec<[f64; 3]> = (0..=n).map(|i| [l * i as f64 / n as f64, 0.0, 0.0]).collect();
    let mut p = empty(nodes.clone(), true);
    p.node_kind = vec![NodeKind::Boom; n + 1];
    for i in 0..n {
        p.beams.push((Beam::new([i, i + 1], nodes[i], nodes[i + 1], s), BeamKind::Boom(0)));
    }
    p.fixed_nodes = vec![0];
    (Model::new(p), s, l)
}

/// Tip load on the boom: `δ = PL³/(3EI)` (small load: linear range of the nonlinear solver).
#[test]
fn cantilever_statics() {
    let (model, s, l) = cantilever(24);
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm).unwrap();
    let tip = 24;
    let load = 1e-4; // N: tip deflection ~1 mm
    let mut f = vec![0.0; model.n_dof];
    f[model.dof(tip, 2)] = load;
    let zero = vec![0.0; model.n_dof];
    let mut u = zero.clone();
    let opts = StaticOptions { increments: 1, initial_regularization: 0.0, tolerance: 1e-14, ..Default::default() };
    let rep = solver.solve_step("tip load", &mut u, &zero, &f, 0.0, &opts, None).unwrap();
    let ei = s.young * s.inertia;
    let delta = load * l.powi(3) / (3.0 * ei);
    assert!(rep.residual_norm < 1e-14);
    assert!((u[model.dof(tip, 2)] - delta).abs() < 1e-4 * delta, "{} vs {delta}", u[model.dof(tip, 2)]);
    // slope θy = −w' = −PL²/(2EI)
    let slope = load * l * l / (2.0 * ei);
    assert!((u[model.dof(tip, 4)] + slope).abs() < 1e-4 * slope);
}

/// Cantilever frequencies `f_k = (β_k L)²/(2π L²) sqrt(EI/(ρA))` (lumped translational mass).
#[test]
fn cantilever_frequencies() {
    let (model, s, l) = cantilever(24);
    let f = modes_hz(&model, &vec![0.0; model.n_dof], 4);
    let base = (s.young * s.inertia / (s.density * s.area)).sqrt() / (2.0 * PI * l * l);
    let f1 = 1.875_104_07f64.powi(2) * base;
    let f2 = 4.694_091_13f64.powi(2) * base;
    // bending in y and z: pairs
    assert!((f[0] - f1).abs() < 3e-3 * f1 && (f[1] - f1).abs() < 3e-3 * f1, "{f:?} vs {f1}");
    assert!((f[2] - f2).abs() < 5e-3 * f2, "{f:?} vs {f2}");
    assert!((f1 - 0.0650).abs() < 5e-4, "the bare boom's 0.065 Hz");
}

/// The axial load softens the cantilever: `ω²(P) ≈ ω0²(1 − P/P_cr)` to within a few %
/// (Galef's rule), `P_cr = π²EI/(4L²)`.
#[test]
fn compressed_cantilever_softens() {
    let (model, s, l) = cantilever(24);
    let ei = s.young * s.inertia;
    let p_cr = PI * PI * ei / (4.0 * l * l);
    let f0 = modes_hz(&model, &vec![0.0; model.n_dof], 1)[0];
    let mut u = vec![0.0; model.n_dof];
    let strain = -0.5 * p_cr / (s.young * s.area);
    for i in 0..=24 {
        u[model.dof(i, 0)] = strain * model.nodes[i][0];
    }
    let f = modes_hz(&model, &u, 1)[0];
    let ratio = (f / f0).powi(2);
    assert!((ratio - 0.5).abs() < 0.03, "ω²/ω0² = {ratio}");
}

/// The assembled tangent equals the central difference of the assembled internal force on
/// a coarse sail at a pressure-loaded state (membrane, cables, beams together).
#[test]
fn assembled_tangent_matches_finite_differences() {
    let params = sailcore_fe::SailParams { film_divisions: 2, ..Default::default() };
    let model = sailcore_fe::sail::build(&params).unwrap();
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm).unwrap();
    let (_, u) = sailcore_fe::analysis::pretension_then_pressure(&model, &mut solver, sailcore_fe::PAPER_PRESSURE).unwrap();
    let (k, _) = solver.tangent(&u, 0.0);
    let n_free = asm.n_free();
    // direction: smooth pseudo-random, scaled to 1 µm
    let v: Vec<f64> = (0..n_free).map(|i| 1e-6 * ((i as f64 * 0.7).sin() + 0.3)).collect();
    let mut kv = vec![0.0; n_free];
    for c in 0..n_free {
        let col = asm.symbolic.col_range(c);
        for (p, &r) in col.clone().zip(&asm.symbolic.row_idx()[col]) {
            let val = k.val()[p];
            kv[r] += val * v[c];
            if r != c {
                kv[c] += val * v[r];
            }
        }
    }
    let h = 1e-3;
    let mut fplus = vec![0.0; model.n_dof];
    let mut fminus = vec![0.0; model.n_dof];
    let mut up = u.clone();
    let mut um = u.clone();
    for (i, &d) in asm.free_dofs.iter().enumerate() {
        up[d] += h * v[i];
        um[d] -= h * v[i];
    }
    asm.evaluate(&model, &up, &mut fplus, None);
    asm.evaluate(&model, &um, &mut fminus, None);
    let scale = kv.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for (i, &d) in asm.free_dofs.iter().enumerate() {
        let fd = (fplus[d] - fminus[d]) / (2.0 * h);
        assert!((fd - kv[i]).abs() < 1e-6 * scale, "dof {d}: fd {fd} vs Kv {}", kv[i]);
    }
}

//! Shared, seeded fixtures of the criterion benches (`benches/benches/*.rs`) and of the
//! callgrind profiles (`examples/profile.rs`).
//!
//! Every input is deterministic: the bodies are `sailcore_core::examples::skewed_cross`, the
//! states come from a fixed linear-congruential sequence, so instruction counts are
//! reproducible run to run.

use std::sync::Arc;

use sailcore_core::examples::skewed_cross;
use sailcore_core::{BodyData, Controls, Drive, Formulation, LoadSpec, Method, ModalBody, Model, NonlinearData, PressureLaw, RunOptions, Simulator, State};

/// The paper's solar pressure at 1.5254e11 m (Pa): sailcore-core's one definition.
pub use sailcore_core::PAPER_PRESSURE;

/// Boom length of the fixture cross, m (the paper's booms).
pub const BOOM_LENGTH: f64 = 106.0;

/// Nodes per boom of the fixture cross (the paper's 24 beam elements).
pub const NODES_PER_BOOM: usize = 24;

/// Mode counts of the right-hand-side benches.
pub const MODE_COUNTS: [usize; 5] = [3, 10, 20, 30, 100];

/// The fixture body of the maneuver benches: `sailcore_core::examples::skewed_cross`, four
/// 106 m booms of 24 nodes, `n_modes` smooth 3-D modes (valid up to about 10 modes; its
/// candidate shapes become dependent beyond).
pub fn body(n_modes: usize) -> Arc<ModalBody> {
    Arc::new(skewed_cross(n_modes, NODES_PER_BOOM, BOOM_LENGTH))
}

/// A body for any mode count (the right-hand-side and precomputation benches): the same
/// cross geometry with `max(24, n_modes)` nodes per boom, a hub, a 2 m mast with a 200 kg
/// payload, and seeded random 3-D mode shapes on the boom nodes, mass-orthonormalised by
/// Gram-Schmidt applied twice; rotations are seeded too.  The right-hand side's cost depends
/// only on n, not on the shapes, so one generator serves n = 3 … 100 alike.
pub fn random_body(n_modes: usize, seed: u64) -> Arc<ModalBody> {
    let per_boom = NODES_PER_BOOM.max(n_modes);
    let mut nodes = vec![[0.0, 0.0, 0.0], [0.0, 0.0, 2.0]];
    let mut mass = vec![50.0, 200.0];
    let mut probes = vec![("hub".to_string(), 0)];
    for (b, d) in [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]].iter().enumerate() {
        for j in 1..=per_boom {
            let s = BOOM_LENGTH * j as f64 / per_boom as f64;
            nodes.push([d[0] * s, d[1] * s, 0.03 * s]);
            mass.push(if j == per_boom { 1.0 } else { 0.5 });
        }
        probes.push((format!("tip{}", b + 1), nodes.len() - 1));
    }
    let n_nodes = nodes.len();
    let n = n_modes;
    let mut rng = Lcg::new(seed);
    let mut modes = vec![0.0; n_nodes * 3 * n];
    let mut rots = vec![0.0; n_nodes * 3 * n];
    for i in 2..n_nodes {
        for idx in i * 3 * n..(i + 1) * 3 * n {
            modes[idx] = rng.uniform();
            rots[idx] = 0.01 * rng.uniform();
        }
    }
    let dot = |m: &[f64], k: usize, l: usize| -> f64 {
        (0..n_nodes).map(|i| mass[i] * (0..3).map(|a| m[(i * 3 + a) * n + k] * m[(i * 3 + a) * n + l]).sum::<f64>()).sum()
    };
    for _pass in 0..2 {
        for k in 0..n {
            for l in 0..k {
                let c = dot(&modes, k, l);
                for idx in 0..n_nodes * 3 {
                    modes[idx * n + k] -= c * modes[idx * n + l];
                }
            }
            let norm = dot(&modes, k, k).sqrt();
            for idx in 0..n_nodes * 3 {
                modes[idx * n + k] /= norm;
            }
        }
    }
    let omega = (0..n).map(|k| 0.05 * (1.0 + k as f64)).collect();
    let area = (0..n_nodes).map(|i| if i < 2 { 0.0 } else { 1.0 }).collect();
    let data = BodyData { nodes, mass, modes, omega, rotations: Some(rots), area: Some(area), probes, ..Default::default() };
    Arc::new(ModalBody::new(data).expect("the random bench body is valid"))
}

/// The paper's sail from `sailcore-fe` (what Python's `sailcore.default_sail(n_modes)` is):
/// pretensioned, under [`PAPER_PRESSURE`], hub fixed, its `n_modes` lowest prestressed
/// modes.  The FE analysis takes about a second; call it once per bench.
pub fn default_sail(n_modes: usize) -> Arc<ModalBody> {
    let opts = sailcore_fe::AnalysisOptions { n_modes, ..Default::default() };
    let analysis = sailcore_fe::analyze(&sailcore_fe::SailParams::default(), &opts, None).expect("the default sail analyses");
    analysis.body
}

/// The paper's constant solar pressure along the nodal normals (maneuver 1's load).
pub fn paper_pressure() -> LoadSpec {
    LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE }
}

/// Model of maneuver 1 on `body`: constant solar pressure along the nodal normals.
pub fn pressure_model(body: Arc<ModalBody>) -> Arc<Model> {
    Arc::new(Model::new(body, Formulation::Foreshortening, &[paper_pressure()], None).expect("valid model"))
}

/// Maneuver-1 loads on [`random_body`] (for the right-hand-side benches at any n).
pub fn rhs_model(n_modes: usize, formulation: Formulation) -> Arc<Model> {
    Arc::new(Model::new(random_body(n_modes, 7), formulation, &[paper_pressure()], None).expect("valid model"))
}

/// Maneuver-1 loads on [`random_body`] made nonlinear: a seeded expansion E (symmetric in
/// k, l) and seeded fully symmetric B, A of the restoring force (the nonlinear right-hand
/// side's cost depends only on n).
pub fn nonlinear_rhs_model(n_modes: usize) -> Arc<Model> {
    let body = random_body(n_modes, 7);
    let n = n_modes;
    let mut rng = Lcg::new(11);
    let mut expansion = vec![0.0; body.n_nodes() * 3 * n * n];
    for blk in expansion.chunks_mut(n * n) {
        for k in 0..n {
            for l in k..n {
                let v = 1e-3 * rng.uniform();
                blk[k * n + l] = v;
                blk[l * n + k] = v;
            }
        }
    }
    // t_{i...} = s · Π_j (1 + 0.1 i_j): symmetric under every permutation of its indices
    let sym = |order: u32, s: f64| -> Vec<f64> {
        (0..n.pow(order))
            .map(|flat| {
                let (mut idx, mut prod) = (flat, s);
                for _ in 0..order {
                    prod *= 1.0 + 0.1 * (idx % n) as f64;
                    idx /= n;
                }
                prod
            })
            .collect()
    };
    let data = NonlinearData { expansion, quadratic: sym(3, 1e-4), cubic: sym(4, 1e-5), fitted_range: vec![f64::INFINITY; n] };
    let body = Arc::new(body.with_nonlinear(data).expect("valid nonlinear terms"));
    Arc::new(Model::new(body, Formulation::Nonlinear, &[paper_pressure()], None).expect("valid model"))
}

/// Model of maneuver 1 (translational): constant solar pressure along the body normals.
pub fn maneuver_model(n_modes: usize, formulation: Formulation) -> Arc<Model> {
    Arc::new(Model::new(body(n_modes), formulation, &[paper_pressure()], None).expect("valid model"))
}

/// Model of maneuver 1 on the issue-13 body: `sailcore_core::examples::boom_cross` with
/// `n_modes` in- and out-of-plane beam modes (n = 20 reaches 0.96 Hz) under the paper's
/// pressure along the body normal.
pub fn cross_model(n_modes: usize) -> Arc<Model> {
    let body = sailcore_core::examples::boom_cross(&sailcore_core::examples::BoomCross { n_modes, in_plane: true, ..Default::default() }).expect("valid cross");
    pressure_model(Arc::new(body))
}

/// Model of maneuver 2 (rotational): pressure plus 0.01 N at tip 3 along z, following.
pub fn rotational_model(n_modes: usize) -> Arc<Model> {
    let loads = [
        paper_pressure(),
        LoadSpec::PointForce { node: "tip3".into(), force: nalgebra::Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None },
    ];
    Arc::new(Model::new(body(n_modes), Formulation::Foreshortening, &loads, None).expect("valid model"))
}

/// Deterministic numbers in [-1, 1) (Knuth's MMIX LCG), seeded.
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Lcg(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A generic, seeded state of a moving, deforming, spinning sail (13 + 2n): every term of the
/// right-hand side is non-zero.  Modal amplitudes 0.1 m, rates 1e-3 m/s, spin 1e-3 rad/s.
pub fn generic_state(model: &Model, seed: u64) -> Vec<f64> {
    let lay = model.layout();
    let mut rng = Lcg::new(seed);
    let mut y = vec![0.0; lay.dim()];
    for v in &mut y[lay.position()] {
        *v = 100.0 * rng.uniform();
    }
    let mut quat = [1.0, 0.1 * rng.uniform(), 0.1 * rng.uniform(), 0.1 * rng.uniform()];
    let norm = quat.iter().map(|v| v * v).sum::<f64>().sqrt();
    quat.iter_mut().for_each(|v| *v /= norm);
    y[lay.quaternion()].copy_from_slice(&quat);
    // The draws in the order of the original generator (q_k, q̇_k pairs, then Ṙ_O, ω pairs),
    // so the seeded states stay what they were.
    for (q, qdot) in lay.q().zip(lay.qdot()) {
        y[q] = 0.1 * rng.uniform();
        y[qdot] = 1e-3 * rng.uniform();
    }
    for (v, w) in lay.velocity().zip(lay.omega()) {
        y[v] = 1e-2 * rng.uniform();
        y[w] = 1e-3 * rng.uniform();
    }
    y
}

/// Integrator settings of the maneuver benchmark: rtol 1e-8, atol 1e-10.
pub fn maneuver_options() -> RunOptions {
    RunOptions { rtol: 1e-8, atol: 1e-10, ..RunOptions::default() }
}

/// Maneuver 1: from rest, 1000 s under the paper's pressure, output only at the end
/// (t_eval = [1000]).  Returns the simulator at the final state and (nfev, nsteps).
pub fn run_maneuver(model: &Arc<Model>, t_end: f64) -> (Simulator, usize, usize) {
    run_maneuver_with(model, t_end, Method::Rk45)
}

/// [`run_maneuver`] with the given integrator.
pub fn run_maneuver_with(model: &Arc<Model>, t_end: f64, method: Method) -> (Simulator, usize, usize) {
    let mut sim = Simulator::new(model.clone());
    let out = sim.run(t_end, &RunOptions { method, ..maneuver_options() }, Some(&[t_end])).expect("valid run");
    assert!(out.error.is_none(), "maneuver failed: {:?}", out.error);
    let (nfev, nsteps) = (out.trajectory.nfev, out.trajectory.nsteps);
    (sim, nfev, nsteps)
}

/// A simulator at the generic state with a control input held.
pub fn control_simulator(model: &Arc<Model>, seed: u64) -> Simulator {
    let mut sim = Simulator::new(model.clone());
    let n = model.n_modes();
    let y = generic_state(model, seed);
    let controls = Controls {
        force: nalgebra::Vector3::new(1e-3, -2e-3, 5e-4),
        torque: nalgebra::Vector3::new(1e-2, 0.0, -1e-2),
        modal_force: vec![0.0; n],
        ..Controls::default()
    };
    sim.set_state(State { t: 0.0, y, controls }).expect("valid state");
    sim
}

/// The model as an [`sailcore_ode::OdeSystem`] (what `Simulator::run` hands the integrator:
/// free motion, absolute position), for benching the integrator on the real right-hand side.
pub struct ModelSystem {
    pub model: Arc<Model>,
    pub ws: sailcore_core::Workspace,
    pub controls: Controls,
}

impl ModelSystem {
    pub fn new(model: &Arc<Model>) -> Self {
        let controls = Controls { modal_force: vec![0.0; model.n_modes()], ..Controls::default() };
        ModelSystem { model: model.clone(), ws: sailcore_core::Workspace::new(model), controls }
    }
}

impl sailcore_ode::OdeSystem for ModelSystem {
    fn dim(&self) -> usize {
        self.model.state_dim()
    }
    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), sailcore_ode::RhsError> {
        sailcore_core::dynamics::rhs(&self.model, &mut self.ws, t, y, &Drive::free(&self.controls), dydt)
            .map_err(|e| sailcore_ode::RhsError::new(e.to_string()))
    }
}

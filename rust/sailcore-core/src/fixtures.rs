//! Deterministic example bodies for tests and benches (not part of the physics).

use crate::body::{BodyData, ModalBody};

/// A four-boom cross (booms along ±x, ±y of `length` m, `per_boom` nodes each), a hub mass,
/// tip masses and a payload on a rigid mast along +z, with `n_modes` smooth 3-D mode shapes
/// (out-of-plane and in-plane bending, mixed between booms) made mass-orthonormal by
/// Gram-Schmidt with the lumped masses; nodal rotations are the slopes of those shapes.
/// Areas of 1 m² per boom node with +z normals give pressure loads something to act on.
/// Probes: hub, tip1..tip4.
pub fn boom_cross(n_modes: usize, per_boom: usize, length: f64) -> ModalBody {
    let mut nodes = vec![[0.0, 0.0, 0.0], [0.0, 0.0, 2.0]];
    let mut mass = vec![50.0, 200.0];
    let dirs = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
    let mut probes = vec![("hub".to_string(), 0)];
    for (b, d) in dirs.iter().enumerate() {
        for j in 1..=per_boom {
            let s = length * j as f64 / per_boom as f64;
            // Booms rise slightly out of the plane (a shallow cone, 0.05 and 0.02 rad) and
            // the +y boom leans 0.1 rad towards −x, so no term vanishes by symmetry.
            let lean = if b == 1 { -0.1 * s } else { 0.0 };
            let rise = if b % 2 == 0 { 0.05 } else { 0.02 } * s;
            // The −x boom runs 0.5 m off the axis: its path is not radial.
            let offset = if b == 2 { 0.5 } else { 0.0 };
            nodes.push([d[0] * s + lean, d[1] * s + offset, rise]);
            mass.push(if j == per_boom { 1.0 } else { 0.5 });
        }
        probes.push((format!("tip{}", b + 1), nodes.len() - 1));
    }
    let n_nodes = nodes.len();
    // Candidate shapes: mode k bends boom b by c_kb (1 − cos(κ_k s/L)) out of plane, plus
    // an in-plane component for k odd; the payload and hub stay fixed.
    let shape = |k: usize, i: usize| -> ([f64; 3], [f64; 3]) {
        if i < 2 {
            return ([0.0; 3], [0.0; 3]);
        }
        let b = (i - 2) / per_boom;
        let j = (i - 2) % per_boom + 1;
        let xi = j as f64 / per_boom as f64;
        let d = dirs[b];
        let amp = ((k * 7 + b * 3) as f64 * 0.9).sin() + if b == k % 4 { 1.5 } else { 0.2 };
        let wave = (k / 4 + 1) as f64 * std::f64::consts::FRAC_PI_2;
        let w = amp * (1.0 - (wave * xi).cos());
        let dw = amp * wave * (wave * xi).sin() / length;
        let inplane = if k % 2 == 1 { 0.3 * amp * xi.powi(2) } else { 0.0 };
        let dv = if k % 2 == 1 { 0.6 * amp * xi / length } else { 0.0 };
        // Transverse in-plane direction (−d_y, d_x).
        let u = [-d[1] * inplane, d[0] * inplane, w];
        // Slopes: along the boom direction d, θ = d × (dw/ds e_z + dv/ds t) per FE convention.
        let th = [d[1] * dw, -d[0] * dw, dv];
        (u, th)
    };
    let mut modes = vec![0.0; n_nodes * 3 * n_modes];
    let mut rots = vec![0.0; n_nodes * 3 * n_modes];
    for k in 0..n_modes {
        for i in 0..n_nodes {
            let (u, th) = shape(k, i);
            for a in 0..3 {
                modes[(i * 3 + a) * n_modes + k] = u[a];
                rots[(i * 3 + a) * n_modes + k] = th[a];
            }
        }
    }
    // Mass Gram-Schmidt (modified), applied to translations and rotations alike.
    let dot = |m: &[f64], k: usize, l: usize| -> f64 {
        (0..n_nodes).map(|i| mass[i] * (0..3).map(|a| m[(i * 3 + a) * n_modes + k] * m[(i * 3 + a) * n_modes + l]).sum::<f64>()).sum()
    };
    for k in 0..n_modes {
        for l in 0..k {
            let c = dot(&modes, k, l);
            for idx in 0..n_nodes * 3 {
                modes[idx * n_modes + k] -= c * modes[idx * n_modes + l];
                rots[idx * n_modes + k] -= c * rots[idx * n_modes + l];
            }
        }
        let norm = dot(&modes, k, k).sqrt();
        for idx in 0..n_nodes * 3 {
            modes[idx * n_modes + k] /= norm;
            rots[idx * n_modes + k] /= norm;
        }
    }
    let omega = (0..n_modes).map(|k| 0.05 * (1.0 + k as f64)).collect();
    let area = (0..n_nodes).map(|i| if i < 2 { 0.0 } else { 1.0 }).collect();
    ModalBody::new(BodyData {
        nodes,
        mass,
        modes,
        omega,
        rotations: Some(rots),
        area: Some(area),
        probes,
        ..Default::default()
    })
    .expect("the fixture body is valid")
}

/// A uniform cantilever along +x (length `length` m, 2 kg/m, `nodes` equally spaced lumped
/// nodes, root at O) with its exact first bending mode along `bending_axis` (1 = y, 2 = z),
/// frequency `omega` rad/s, plus two 5 kg root masses at y = ±1 m that do not move (a bare
/// beam has its masses on one line and no rigid inertia about its axis).  Probe "tip".
pub fn cantilever(nodes: usize, length: f64, omega: f64, bending_axis: usize) -> ModalBody {
    let mu = 2.0;
    let bl = 1.875_104_068_711_961_f64;
    let beta = bl / length;
    let sigma = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    let shape = |x: f64| {
        let b = beta * x;
        (b.cosh() - b.cos()) - sigma * (b.sinh() - b.sin())
    };
    let slope = |x: f64| {
        let b = beta * x;
        beta * ((b.sinh() + b.sin()) - sigma * (b.cosh() - b.cos()))
    };
    let dx = length / (nodes - 1) as f64;
    let (mut pos, mut mass, mut modes, mut rots) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..nodes {
        let x = i as f64 * dx;
        pos.push([x, 0.0, 0.0]);
        mass.push(mu * dx * if i == 0 || i == nodes - 1 { 0.5 } else { 1.0 });
        let mut u = [0.0; 3];
        u[bending_axis] = shape(x);
        modes.extend(u);
        // θ_z = ∂v/∂x for bending along y; θ_y = −∂w/∂x for bending along z.
        let th = if bending_axis == 1 { [0.0, 0.0, slope(x)] } else { [0.0, -slope(x), 0.0] };
        rots.extend(th);
    }
    let mut parents: Vec<Option<usize>> = (0..nodes).map(|i| i.checked_sub(1)).collect();
    for y in [-1.0, 1.0] {
        pos.push([0.0, y, 0.0]);
        mass.push(5.0);
        modes.extend([0.0; 3]);
        rots.extend([0.0; 3]);
        parents.push(Some(0));
    }
    ModalBody::new(BodyData {
        nodes: pos,
        mass,
        modes,
        omega: vec![omega],
        rotations: Some(rots),
        probes: vec![("hub".into(), 0), ("tip".into(), nodes - 1)],
        parents: Some(parents),
        normalize: true,
        ..Default::default()
    })
    .expect("the cantilever fixture is valid")
}

/// A rigid body (no modes) of point masses with principal moments about O = its centre of
/// mass of (i_t, i_t, i_a) kg m² and total mass `mass`, built from six masses on the axes.
pub fn rigid_axisymmetric(mass: f64, i_t: f64, i_a: f64) -> ModalBody {
    // Masses m_x at ±a x̂, m_y at ±a ŷ, m_z at ±a ẑ with a = 1:
    // Ixx = 2(m_y + m_z), Iyy = 2(m_x + m_z), Izz = 2(m_x + m_y).
    let mz = (2.0 * i_t - i_a) / 4.0;
    let mx = i_a / 4.0;
    let my = mx;
    let m_centre = mass - 2.0 * (mx + my + mz);
    assert!(mz > 0.0 && m_centre >= 0.0, "inertias not realisable");
    let nodes = vec![[0.0; 3], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
    ModalBody::new(BodyData { nodes, mass: vec![m_centre, mx, mx, my, my, mz, mz], ..Default::default() }).expect("valid rigid body")
}

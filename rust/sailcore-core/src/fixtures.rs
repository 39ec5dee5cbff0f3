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

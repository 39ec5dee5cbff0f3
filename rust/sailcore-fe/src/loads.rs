//! External loads: dead solar pressure on the film and pseudo-inertia-relief body forces.

use nalgebra::Vector3;

use crate::model::Model;

/// Dead pressure `p` along +z on the reference film area, `p A0/3` per element node (n_dof), N.
///
/// The paper applies "a surface traction in the positive z direction" (Sec. III.A).  A dead
/// (fixed-direction) load is used: the film slopes stay near 1e-2 rad, so a follower load
/// would differ by O(1e-4) in force and would add a non-symmetric load stiffness.
pub fn pressure(model: &Model, p: f64) -> Vec<f64> {
    let mut f = vec![0.0; model.n_dof];
    for (n, &a) in model.film_area.iter().enumerate() {
        f[model.dof(n, 2)] += p * a;
    }
    f
}

/// Rigid-body acceleration along z of the free sail under `f` (n_dof): `a = Σ f_z / M`, m/s².
pub fn rigid_acceleration(model: &Model, f: &[f64]) -> f64 {
    let fz: f64 = (0..model.n_nodes()).map(|n| f[model.dof(n, 2)]).sum();
    fz / model.mass.iter().sum::<f64>()
}

/// Pseudo inertia relief: the d'Alembert force `−m_i a e_z` on every lumped mass (n_dof), N.
pub fn inertia_relief(model: &Model, a: f64) -> Vec<f64> {
    let mut f = vec![0.0; model.n_dof];
    for (n, &m) in model.mass.iter().enumerate() {
        f[model.dof(n, 2)] -= m * a;
    }
    f
}

/// Follower pressure `p` along the current film normal: `(p/3)·½ (x2 − x1) × (x3 − x1)` per
/// element node, at global displacements `u` (n_dof), N.  Its load stiffness is not part of
/// the (symmetric) tangent: Newton then converges linearly, at a rate ≈ p A/h over the film's
/// geometric stiffness (≈ 1e-3 here).
pub fn follower_pressure(model: &Model, u: &[f64], p: f64) -> Vec<f64> {
    let mut f = vec![0.0; model.n_dof];
    let x = |n: usize| Vector3::from_fn(|i, _| model.nodes[n][i] + u[model.dof(n, i)]);
    for m in &model.membranes {
        let [xa, xb, xc] = m.nodes.map(x);
        let n2a = (xb - xa).cross(&(xc - xa));
        for &k in &m.nodes {
            for i in 0..3 {
                f[model.dof(k, i)] += p * n2a[i] / 6.0;
            }
        }
    }
    f
}

//! The beam for large rigid motion: a corotational, objective strain energy of the 2-node
//! beam written with dot products of co-moving unit vectors only, so that any rigid motion
//! of the element (translation, finite rotation of the nodes and chord together) leaves its
//! energy and forces exactly zero.
//!
//! Nodes carry positions `x_a` and rotation matrices `R_a` (reference → current; the nodal
//! triad is `t_a = R_a E0`, `E0` the element's reference frame).  With the chord
//! `d = x2 − x1`, `l = |d|`, `e = d/l`, and `c_a = t_a1·e`, `s = t_11·t_21`,
//! `τ = ½(t_13·t_22 − t_12·t_23)`, `ε = (l² − L²)/(2L²)`:
//!
//! ```text
//! U = ½ EA L ε²                                       axial (Green strain of the chord)
//!   + (2EI/L)(|b1|² + |b2|² + b1·b2)                  bending, b_a = t_a1 − c_a e
//!   + EA L ε (2|b1|² + 2|b2|² − b1·b2)/30              axial–bending coupling (geometric stiffness)
//!   + ½ (GJ/L) τ²                                      torsion
//! ```
//!
//! with `|b_a|² = 1 − c_a²`, `b1·b2 = s − c1 c2`.  For small deformation relative to the
//! chord, `b_a` is the end rotation `(θ_a,y, θ_a,z)` turned by 90° about the axis and `τ` the
//! twist `θ_2,x − θ_1,x`: the energy is then that of the Euler–Bernoulli beam with its
//! consistent geometric stiffness (`N L/30 [4, −1; −1, 4]` on the end rotations), i.e. the
//! linearisation of [`Beam::evaluate`] about any rigidly moved state.  Forces are the exact
//! gradient of `U` (translations) and its derivative along spatial rotation increments
//! `R_a ← exp([δθ_a]×) R_a` (moments): energy-consistent, and objective, so the element
//! conserves linear and angular momentum.  Valid while the strain and the rotation of the
//! nodes *relative to the chord* stay small (≪ 1 rad; the booms bend by about 1e-2 rad),
//! for any rigid rotation.

use nalgebra::{Matrix3, Vector3};

use super::beam::Beam;

/// Forces and energy of one corotational beam.
#[derive(Clone, Copy, Debug)]
pub struct CorotationalOut {
    /// Internal force at node 1 and 2 (the gradient of U), N.
    pub force: [Vector3<f64>; 2],
    /// Internal moment at node 1 and 2 (spatial), N m.
    pub moment: [Vector3<f64>; 2],
    /// Strain energy, J.
    pub energy: f64,
    /// Axial force `EA ε`, N (negative in compression).
    pub axial: f64,
}

impl Beam {
    /// Reference frame `E0` as a matrix whose columns are `e1, e2, e3`.
    pub fn reference_triad(&self) -> Matrix3<f64> {
        let f = &self.frame;
        Matrix3::from_columns(&[Vector3::from(f[0]), Vector3::from(f[1]), Vector3::from(f[2])])
    }

    /// Internal forces and moments of the corotational beam at node positions `x` and nodal
    /// rotations `rot` (reference → current); see the module's formulas.
    pub fn corotational(&self, x: [Vector3<f64>; 2], rot: [&Matrix3<f64>; 2]) -> CorotationalOut {
        let s = &self.section;
        let l0 = self.length;
        let ea = s.young * s.area;
        let kb = 2.0 * s.young * s.inertia / l0;
        let kt = s.shear * s.torsion / l0;
        let e0 = [Vector3::from(self.frame[0]), Vector3::from(self.frame[1]), Vector3::from(self.frame[2])];
        let t1 = [rot[0] * e0[0], rot[0] * e0[1], rot[0] * e0[2]];
        let t2 = [rot[1] * e0[0], rot[1] * e0[1], rot[1] * e0[2]];
        let d = x[1] - x[0];
        let l = d.norm();
        let e = d / l;
        let eps = (l * l - l0 * l0) / (2.0 * l0 * l0);
        let c1 = t1[0].dot(&e);
        let c2 = t2[0].dot(&e);
        let sdot = t1[0].dot(&t2[0]);
        let tau = 0.5 * (t1[2].dot(&t2[1]) - t1[1].dot(&t2[2]));
        let b11 = 1.0 - c1 * c1;
        let b22 = 1.0 - c2 * c2;
        let b12 = sdot - c1 * c2;
        let beta = (2.0 * b11 + 2.0 * b22 - b12) / 30.0;
        let energy = 0.5 * ea * l0 * eps * eps + kb * (b11 + b22 + b12) + ea * l0 * eps * beta + 0.5 * kt * tau * tau;
        // partial derivatives of U
        let g_eps = ea * l0 * (eps + beta);
        let coup = ea * l0 * eps / 30.0;
        let g_c1 = -kb * (2.0 * c1 + c2) + coup * (c2 - 4.0 * c1);
        let g_c2 = -kb * (2.0 * c2 + c1) + coup * (c1 - 4.0 * c2);
        let g_s = kb - coup;
        let g_tau = kt * tau;
        // ∂ε/∂x2 = d/L², ∂c_a/∂x2 = (I − e eᵀ) t_a1 / l
        let p1 = (t1[0] - e * c1) / l;
        let p2 = (t2[0] - e * c2) / l;
        let f2 = d * (g_eps / (l0 * l0)) + p1 * g_c1 + p2 * g_c2;
        // ∂c_a/∂θ_a = t_a1 × e, ∂s/∂θ1 = t11 × t21 = −∂s/∂θ2, ∂τ/∂θ1 = ½(t13 × t22 − t12 × t23) = −∂τ/∂θ2
        let s1 = t1[0].cross(&t2[0]);
        let tau1 = (t1[2].cross(&t2[1]) - t1[1].cross(&t2[2])) * 0.5;
        let m1 = t1[0].cross(&e) * g_c1 + s1 * g_s + tau1 * g_tau;
        let m2 = t2[0].cross(&e) * g_c2 - s1 * g_s - tau1 * g_tau;
        CorotationalOut { force: [-f2, f2], moment: [m1, m2], energy, axial: ea * eps }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elements::BeamSection;
    use nalgebra::Rotation3;

    fn beam() -> Beam {
        let s = BeamSection::pipe(0.229, 7.5e-6, 124e9, 0.3, 1908.0);
        Beam::new([0, 1], [1.0, 2.0, 0.0], [4.0, 6.0, 0.5], s)
    }

    fn rotation(v: [f64; 3]) -> Matrix3<f64> {
        Rotation3::new(Vector3::from(v)).into_inner()
    }

    fn reference(b: &Beam) -> [Vector3<f64>; 2] {
        [Vector3::new(1.0, 2.0, 0.0), Vector3::new(1.0, 2.0, 0.0) + Vector3::from(b.frame[0]) * b.length]
    }

    /// A finite rigid rotation (1 rad and more) with a translation leaves no force, moment or energy.
    #[test]
    fn rigid_motion_is_stress_free() {
        let b = beam();
        let x = reference(&b);
        for v in [[1.0, 0.0, 0.0], [0.3, -1.2, 0.8], [0.0, 0.0, 2.5]] {
            let r = rotation(v);
            let shift = Vector3::new(30.0, -4.0, 7.0);
            let out = b.corotational([r * x[0] + shift, r * x[1] + shift], [&r, &r]);
            let scale = 1e-12 * b.section.young * b.section.area;
            // round-off: ~1e-16 of the stiffnesses EA L, 2EI/L (J)
            assert!(out.energy.abs() < 1e-14 * b.section.young * b.section.area * b.length, "{}", out.energy);
            for a in 0..2 {
                assert!(out.force[a].norm() < scale && out.moment[a].norm() < scale * b.length, "{v:?}: {out:?}");
            }
        }
    }

    fn state(b: &Beam, dg: &[f64; 12], base: Matrix3<f64>) -> ([Vector3<f64>; 2], [Matrix3<f64>; 2]) {
        let x = reference(b);
        let x1 = base * (x[0] + Vector3::new(dg[0], dg[1], dg[2]));
        let x2 = base * (x[1] + Vector3::new(dg[6], dg[7], dg[8]));
        (
            [x1, x2],
            [base * rotation([dg[3], dg[4], dg[5]]), base * rotation([dg[9], dg[10], dg[11]])],
        )
    }

    /// Forces and moments are the derivatives of the energy (central differences, rotations
    /// perturbed multiplicatively on the left), also after a large rigid rotation.
    #[test]
    fn forces_are_the_gradient_of_the_energy() {
        let b = beam();
        let dg = [1e-4, -2e-4, 3e-2, 1e-3, -2e-3, 5e-3, -3e-4, 1e-3, -1e-2, 2e-3, 1e-3, -4e-3];
        for base in [Matrix3::identity(), rotation([0.4, 1.1, -0.7])] {
            let (x, r) = state(&b, &dg, base);
            let out = b.corotational(x, [&r[0], &r[1]]);
            let h = 1e-7;
            let fmax = out.force[0].norm().max(out.moment[0].norm()).max(out.moment[1].norm());
            for k in 0..12 {
                let node = k / 6;
                let comp = k % 3;
                let energy = |sign: f64| {
                    let (mut xp, mut rp) = (x, r);
                    let mut dv = Vector3::zeros();
                    dv[comp] = sign * h;
                    if k % 6 < 3 {
                        xp[node] += dv;
                    } else {
                        rp[node] = Rotation3::new(dv).into_inner() * rp[node];
                    }
                    b.corotational(xp, [&rp[0], &rp[1]]).energy
                };
                let fd = (energy(1.0) - energy(-1.0)) / (2.0 * h);
                let an = if k % 6 < 3 { out.force[node][comp] } else { out.moment[node][comp] };
                assert!((fd - an).abs() < 1e-5 * fmax, "k {k}: fd {fd} vs {an}");
            }
        }
    }

    /// For small deformation the forces are those of the moderate-rotation beam (same
    /// Euler–Bernoulli stiffness and geometric stiffness), to second order in the dofs.
    #[test]
    fn small_deformation_agrees_with_the_linear_beam() {
        let b = beam();
        let dg = [1e-6, -2e-6, 3e-5, 1e-6, -2e-6, 5e-6, -3e-7, 1e-6, -1e-5, 2e-6, 1e-6, -4e-6];
        let (x, r) = state(&b, &dg, Matrix3::identity());
        let co = b.corotational(x, [&r[0], &r[1]]);
        let lin = b.evaluate(&dg).force;
        let scale = (0..12).fold(0.0f64, |a, i| a.max(lin[i].abs()));
        for node in 0..2 {
            for i in 0..3 {
                let (f, m) = (lin[6 * node + i], lin[6 * node + 3 + i]);
                assert!((co.force[node][i] - f).abs() < 1e-3 * scale, "force {node} {i}: {} vs {f}", co.force[node][i]);
                assert!((co.moment[node][i] - m).abs() < 1e-3 * scale, "moment {node} {i}: {} vs {m}", co.moment[node][i]);
            }
        }
    }

    /// Objectivity: the forces sum to zero and their moments about the origin cancel the
    /// nodal moments (the element conserves linear and angular momentum).
    #[test]
    fn forces_are_self_equilibrated() {
        let b = beam();
        let dg = [1e-2, -2e-2, 3e-1, 0.1, -0.2, 0.3, -3e-2, 1e-2, -1e-1, 0.2, 0.1, -0.4];
        let (x, r) = state(&b, &dg, rotation([0.2, -0.5, 1.3]));
        let o = b.corotational(x, [&r[0], &r[1]]);
        let f = o.force[0] + o.force[1];
        let m = x[0].cross(&o.force[0]) + x[1].cross(&o.force[1]) + o.moment[0] + o.moment[1];
        let scale = o.force[0].norm() * 10.0;
        assert!(f.norm() < 1e-12 * scale && m.norm() < 1e-11 * scale, "{f} {m}");
    }
}

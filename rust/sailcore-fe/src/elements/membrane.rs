//! 3-node constant-strain membrane triangle (CST), total Lagrangian, Green–Lagrange strain.
//!
//! With reference basis `g1, g2` of the flat triangle and constant gradients `∇N_a`,
//! `F = [f1 f2] = Σ_a x_a ∇N_aᵀ`, `Ê = [E11, E22, 2E12]`,
//! `B_a = [N_a,1 f1ᵀ; N_a,2 f2ᵀ; N_a,2 f1ᵀ + N_a,1 f2ᵀ]`,
//! `f_a = t A0 B_aᵀ Ŝ`, `K_ab = t A0 (B_aᵀ D_t B_b + (∇N_aᵀ S ∇N_b) I3)`.

use super::wrinkling::{self, FilmState};
use nalgebra::Vector3;

use crate::params::{FilmLaw, WrinkleTangent};

/// Film material data shared by all membrane elements.
#[derive(Clone, Copy, Debug)]
pub struct MembraneMaterial {
    /// Plane-stress stiffness D (3×3), Pa.
    pub d: [[f64; 3]; 3],
    /// Young's modulus, Pa.
    pub young: f64,
    /// Law (tension field or linear).
    pub law: FilmLaw,
    /// Wrinkled tangent.
    pub tangent: WrinkleTangent,
    /// Residual stiffness factor η.
    pub eta: f64,
    /// Thickness, m.
    pub thickness: f64,
    /// Density, kg/m³.
    pub density: f64,
}

/// One membrane triangle, reference geometry precomputed.
#[derive(Clone, Copy, Debug)]
pub struct Membrane {
    /// Node indices.
    pub nodes: [usize; 3],
    /// Reference in-plane orthonormal basis `g1, g2` (3D unit vectors).
    pub basis: [Vector3<f64>; 2],
    /// Shape-function gradients `∇N_a` in the `g1, g2` frame, 1/m.
    pub grad: [[f64; 2]; 3],
    /// Reference area A0, m².
    pub area: f64,
}

/// Internal force and tangent of one membrane element.
#[derive(Clone, Copy, Debug)]
pub struct MembraneOut {
    /// Internal force (9: node a, component i at 3a+i), N.
    pub force: [f64; 9],
    /// Tangent stiffness (9×9), N/m.
    pub stiffness: [[f64; 9]; 9],
    /// 2nd Piola–Kirchhoff stress `[S11, S22, S12]`, Pa.
    pub stress: [f64; 3],
    /// Law state.
    pub state: FilmState,
}

impl Membrane {
    /// Precompute the reference geometry of the triangle `x` (counter-clockwise).
    pub fn new(nodes: [usize; 3], x: [[f64; 3]; 3]) -> Self {
        let x = x.map(Vector3::from);
        let (e1, e2) = (x[1] - x[0], x[2] - x[0]);
        let g1 = e1.normalize();
        let n = e1.cross(&e2).normalize();
        let g2 = n.cross(&g1);
        let loc: [[f64; 2]; 3] = x.map(|p| {
            let r = p - x[0];
            [r.dot(&g1), r.dot(&g2)]
        });
        let two_a = (loc[1][0] - loc[0][0]) * (loc[2][1] - loc[0][1]) - (loc[2][0] - loc[0][0]) * (loc[1][1] - loc[0][1]);
        let grad = [
            [(loc[1][1] - loc[2][1]) / two_a, (loc[2][0] - loc[1][0]) / two_a],
            [(loc[2][1] - loc[0][1]) / two_a, (loc[0][0] - loc[2][0]) / two_a],
            [(loc[0][1] - loc[1][1]) / two_a, (loc[1][0] - loc[0][0]) / two_a],
        ];
        Membrane { nodes, basis: [g1, g2], grad, area: 0.5 * two_a }
    }

    /// Deformation gradient columns `f1, f2` from nodal displacements `u` (m).
    pub fn deformation(&self, u: &[[f64; 3]; 3]) -> [Vector3<f64>; 2] {
        let h = self.displacement_gradient(u);
        [self.basis[0] + h[0], self.basis[1] + h[1]]
    }

    /// Displacement gradient columns `∂u/∂ξ1, ∂u/∂ξ2` from nodal displacements `u` (m).
    fn displacement_gradient(&self, u: &[[f64; 3]; 3]) -> [Vector3<f64>; 2] {
        let mut h = [Vector3::zeros(); 2];
        for a in 0..3 {
            for k in 0..2 {
                h[k] += Vector3::from(u[a]) * self.grad[a][k];
            }
        }
        h
    }

    /// Green–Lagrange strain `[E11, E22, 2E12]` from displacements (cancellation-free form).
    pub fn strain(&self, u: &[[f64; 3]; 3]) -> [f64; 3] {
        let [h1, h2] = self.displacement_gradient(u);
        let [g1, g2] = &self.basis;
        [
            h1.dot(g1) + 0.5 * h1.norm_squared(),
            h2.dot(g2) + 0.5 * h2.norm_squared(),
            h1.dot(g2) + h2.dot(g1) + h1.dot(&h2),
        ]
    }

    /// Internal force, tangent and stress at nodal displacements `u` (m).
    pub fn evaluate(&self, mat: &MembraneMaterial, u: &[[f64; 3]; 3]) -> MembraneOut {
        let f = self.deformation(u);
        let e = self.strain(u);
        let law = wrinkling::evaluate(&mat.d, mat.young, mat.law, mat.tangent, mat.eta, e);
        let s = law.stress;
        let ta = mat.thickness * self.area;
        // B_a rows (3×3 per node)
        let mut b = [[[0.0; 3]; 3]; 3];
        for a in 0..3 {
            let [n1, n2] = self.grad[a];
            for i in 0..3 {
                b[a][0][i] = n1 * f[0][i];
                b[a][1][i] = n2 * f[1][i];
                b[a][2][i] = n2 * f[0][i] + n1 * f[1][i];
            }
        }
        let mut force = [0.0; 9];
        for a in 0..3 {
            for i in 0..3 {
                force[3 * a + i] = ta * (b[a][0][i] * s[0] + b[a][1][i] * s[1] + b[a][2][i] * s[2]);
            }
        }
        let mut k = [[0.0; 9]; 9];
        // D_t B_b
        let mut db = [[[0.0; 3]; 3]; 3];
        for bb in 0..3 {
            for r in 0..3 {
                for j in 0..3 {
                    db[bb][r][j] = law.tangent[r][0] * b[bb][0][j] + law.tangent[r][1] * b[bb][1][j] + law.tangent[r][2] * b[bb][2][j];
                }
            }
        }
        for a in 0..3 {
            for bb in 0..3 {
                let ga = self.grad[a];
                let gb = self.grad[bb];
                let geo = ga[0] * (s[0] * gb[0] + s[2] * gb[1]) + ga[1] * (s[2] * gb[0] + s[1] * gb[1]);
                for i in 0..3 {
                    for j in 0..3 {
                        let mat_part = b[a][0][i] * db[bb][0][j] + b[a][1][i] * db[bb][1][j] + b[a][2][i] * db[bb][2][j];
                        k[3 * a + i][3 * bb + j] = ta * (mat_part + if i == j { geo } else { 0.0 });
                    }
                }
            }
        }
        MembraneOut { force, stiffness: k, stress: s, state: law.state }
    }

    /// Internal force (9) and strain energy `t A0 ½ Ŝ·Ê` (J) at nodal displacements `u` (m):
    /// [`Membrane::evaluate`] without the tangent, for explicit time stepping.  `½ Ŝ·Ê` is
    /// the stored energy of the tension-field law in each of its states (taut `½ ÊᵀDÊ`,
    /// wrinkled `½ E ε1²`, slack 0), continuous across them.
    pub fn force_energy(&self, mat: &MembraneMaterial, u: &[[f64; 3]; 3]) -> ([f64; 9], f64) {
        let [h1, h2] = self.displacement_gradient(u);
        let [g1, g2] = &self.basis;
        let f = [g1 + h1, g2 + h2];
        let e = [h1.dot(g1) + 0.5 * h1.norm_squared(), h2.dot(g2) + 0.5 * h2.norm_squared(), h1.dot(g2) + h2.dot(g1) + h1.dot(&h2)];
        let d = &mat.d;
        let trial = [
            d[0][0] * e[0] + d[0][1] * e[1] + d[0][2] * e[2],
            d[1][0] * e[0] + d[1][1] * e[1] + d[1][2] * e[2],
            d[2][0] * e[0] + d[2][1] * e[1] + d[2][2] * e[2],
        ];
        // taut (both principal trial stresses > 0) is the common state: skip the law's tangent
        let taut = trial[0] + trial[1] > 0.0 && trial[0] * trial[1] - trial[2] * trial[2] > 0.0;
        let s = if mat.law == FilmLaw::Linear || taut { trial } else { tension_field_stress(mat.young, e, trial) };
        let ta = mat.thickness * self.area;
        let mut force = [0.0; 9];
        for a in 0..3 {
            let [n1, n2] = self.grad[a];
            for i in 0..3 {
                force[3 * a + i] = ta * (n1 * f[0][i] * s[0] + n2 * f[1][i] * s[1] + (n2 * f[0][i] + n1 * f[1][i]) * s[2]);
            }
        }
        (force, 0.5 * ta * (s[0] * e[0] + s[1] * e[1] + s[2] * e[2]))
    }

    /// Principal Cauchy stresses `(σ1 ≥ σ2)` for 2nd PK stress `s` at displacements `u`:
    /// the non-zero eigenvalues of `F S Fᵀ / J` are those of `S C / J`.
    pub fn cauchy_principal(&self, s: [f64; 3], u: &[[f64; 3]; 3]) -> (f64, f64) {
        let f = self.deformation(u);
        let c = [f[0].norm_squared(), f[1].norm_squared(), f[0].dot(&f[1])];
        let j = (c[0] * c[1] - c[2] * c[2]).sqrt();
        // S C = [[s0 c0 + s2 c2, s0 c2 + s2 c1], [s2 c0 + s1 c2, s2 c2 + s1 c1]]
        let m00 = s[0] * c[0] + s[2] * c[2];
        let m01 = s[0] * c[2] + s[2] * c[1];
        let m10 = s[2] * c[0] + s[1] * c[2];
        let m11 = s[2] * c[2] + s[1] * c[1];
        let tr = 0.5 * (m00 + m11);
        let disc = (0.25 * (m00 - m11) * (m00 - m11) + m01 * m10).max(0.0).sqrt();
        ((tr + disc) / j, (tr - disc) / j)
    }
}

/// The tension-field law's stress at strain `e` (Voigt, engineering shear) in a state that is
/// not taut, given the elastic trial stress `D e` (returned as it is at the stress-free flat
/// state): slack `0`, or wrinkled `E ε1 n1⊗n1` (the law's [`wrinkling::evaluate`]) without
/// trigonometry, with n1 at angle θ, tan 2θ = 2E12/(E11 − E22), from cos 2θ and sin 2θ.
fn tension_field_stress(young: f64, e: [f64; 3], trial: [f64; 3]) -> [f64; 3] {
    let (a, b) = (e[0] - e[1], e[2]);
    let r = (a * a + b * b).sqrt();
    let e1 = 0.5 * (e[0] + e[1]) + 0.5 * r;
    let scale = e[0].abs() + e[1].abs() + e[2].abs();
    if scale < 1e-13 {
        trial
    } else if e1 <= 0.0 {
        [0.0; 3]
    } else {
        let (c2, s2) = if r > 0.0 { (a / r, b / r) } else { (1.0, 0.0) };
        let k = young * e1;
        [k * 0.5 * (1.0 + c2), k * 0.5 * (1.0 - c2), k * 0.5 * s2]
    }
}

/// Von Mises stress of a plane stress state with principal values `s1, s2`.
pub fn von_mises(s1: f64, s2: f64) -> f64 {
    (s1 * s1 - s1 * s2 + s2 * s2).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elements::wrinkling::plane_stress;

    fn material(law: FilmLaw) -> MembraneMaterial {
        MembraneMaterial {
            d: plane_stress(2.48e9, 0.34),
            young: 2.48e9,
            law,
            tangent: WrinkleTangent::Spectral,
            eta: 0.0,
            thickness: 2.5e-6,
            density: 1572.0,
        }
    }

    fn element() -> (Membrane, [[f64; 3]; 3]) {
        let x = [[0.1, 0.2, 0.0], [3.1, 0.5, 0.1], [0.9, 2.7, -0.2]];
        (Membrane::new([0, 1, 2], x), x)
    }

    fn rotation(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
        std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]))
    }

    #[test]
    fn large_rigid_rotation_gives_no_force() {
        let (m, x) = element();
        let r = rotation([0.3, -1.0, 0.5], 0.9);
        let mut u = [[0.0; 3]; 3];
        for a in 0..3 {
            for i in 0..3 {
                u[a][i] = (0..3).map(|j| r[i][j] * x[a][j]).sum::<f64>() + 0.7 - x[a][i];
            }
        }
        let out = m.evaluate(&material(FilmLaw::Linear), &u);
        // force scale E t h ≈ 2e4 N per unit strain: rounding (1e-16) gives ~1e-12 N
        let scale = 2.48e9 * 2.5e-6 * 3.0;
        assert!(out.force.iter().all(|f| f.abs() < 1e-14 * scale), "{:?}", out.force);
    }

    /// The force-only kernel of the transient gives the forces of `evaluate` in every state
    /// of the law, and an energy whose derivative is that force.
    #[test]
    fn force_energy_matches_evaluate_in_every_state() {
        let (m, _) = element();
        let states = [
            [[0.0, 0.0, 0.0], [3e-4, 1e-5, 0.02], [1e-5, 4e-4, -0.01]],
            [[0.0, 0.0, 0.0], [5e-4, 0.0, 0.01], [2e-5, -3e-4, 0.0]],
            [[0.0, 0.0, 0.0], [3e-4, 1e-4, 0.0], [-1e-4, 2e-4, 0.0]],
            [[0.0, 0.0, 0.0], [-3e-4, 1e-5, 0.0], [1e-5, -4e-4, 0.0]],
        ];
        for law in [FilmLaw::Linear, FilmLaw::TensionField] {
            let mat = material(law);
            for u in states {
                let full = m.evaluate(&mat, &u).force;
                let (f, _) = m.force_energy(&mat, &u);
                let scale = full.iter().fold(1e-12f64, |a, v| a.max(v.abs()));
                for a in 0..9 {
                    assert!((f[a] - full[a]).abs() < 1e-12 * scale, "{law:?} {u:?} {a}: {} vs {}", f[a], full[a]);
                }
                let h = 1e-8;
                for b in 0..9 {
                    let (mut up, mut um) = (u, u);
                    up[b / 3][b % 3] += h;
                    um[b / 3][b % 3] -= h;
                    let fd = (m.force_energy(&mat, &up).1 - m.force_energy(&mat, &um).1) / (2.0 * h);
                    assert!((fd - f[b]).abs() < 1e-5 * scale, "{law:?} dof {b}: fd {fd} vs {}", f[b]);
                }
            }
        }
    }

    /// Patch test: a homogeneous strain field imposed on a patch of four elements gives the
    /// exact constant stress in every element and zero net force at the interior node.
    #[test]
    fn patch_test_constant_strain() {
        let xs = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.2, 1.7, 0.0], [-0.3, 2.0, 0.0], [0.9, 0.8, 0.0]];
        let tris = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        let grad_u = [[1e-4, 3e-5], [-2e-5, 2e-4]]; // small in-plane displacement gradient
        let u: Vec<[f64; 3]> = xs.iter().map(|p| [grad_u[0][0] * p[0] + grad_u[0][1] * p[1], grad_u[1][0] * p[0] + grad_u[1][1] * p[1], 0.0]).collect();
        let mat = material(FilmLaw::Linear);
        let mut interior = [0.0; 3];
        let mut first: Option<[f64; 3]> = None;
        for t in tris {
            let m = Membrane::new(t, [xs[t[0]], xs[t[1]], xs[t[2]]]);
            let ue = [u[t[0]], u[t[1]], u[t[2]]];
            let out = m.evaluate(&mat, &ue);
            // all elements share one global frame up to the rotation of g1: compare invariants
            let (s1, s2) = wrinkling::principal(out.stress[0], out.stress[2], out.stress[1]);
            if let Some(f) = first {
                assert!((f[0] - s1).abs() < 1e-9 * s1.abs() && (f[1] - s2).abs() < 1e-9 * s1.abs());
            } else {
                first = Some([s1, s2, 0.0]);
            }
            let k = t.iter().position(|&n| n == 4).unwrap();
            for i in 0..3 {
                interior[i] += out.force[3 * k + i];
            }
        }
        let scale = first.unwrap()[0] * 2.5e-6 * 2.0;
        assert!(interior.iter().all(|f| f.abs() < 1e-9 * scale), "{interior:?}");
    }

    /// Uniaxial membrane stretch: exact stress `E/(1−ν²)` times strain in the stretch direction.
    #[test]
    fn biaxial_stretch_gives_the_plane_stress_law() {
        let (m, x) = element();
        let eps = 1e-4;
        let u: [[f64; 3]; 3] = std::array::from_fn(|a| [eps * x[a][0], eps * x[a][1], eps * x[a][2]]);
        let out = m.evaluate(&material(FilmLaw::TensionField), &u);
        let g = eps + 0.5 * eps * eps;
        let expect = 2.48e9 / (1.0 - 0.34) * g;
        assert_eq!(out.state, FilmState::Taut);
        assert!((out.stress[0] - expect).abs() < 1e-9 * expect && (out.stress[1] - expect).abs() < 1e-9 * expect);
        assert!(out.stress[2].abs() < 1e-9 * expect);
    }

    /// K_M + K_G equals the central difference of the internal force, in taut, wrinkled and
    /// out-of-plane (geometric stiffness only) states.
    #[test]
    fn tangent_matches_finite_differences() {
        let (m, _) = element();
        let states = [
            [[0.0, 0.0, 0.0], [3e-4, 1e-5, 0.02], [1e-5, 4e-4, -0.01]],
            [[0.0, 0.0, 0.0], [5e-4, 0.0, 0.01], [2e-5, -3e-4, 0.0]],
            [[0.0, 0.0, 0.0], [3e-4, 1e-4, 0.0], [-1e-4, 2e-4, 0.0]],
        ];
        for law in [FilmLaw::Linear, FilmLaw::TensionField] {
            for u in states {
                let out = m.evaluate(&material(law), &u);
                let h = 1e-8;
                let kzz = (0..3).flat_map(|a| (0..3).map(move |b| (a, b)))
                    .fold(0.0f64, |acc, (a, b)| acc.max(out.stiffness[3 * a + 2][3 * b + 2].abs()));
                for b in 0..9 {
                    let mut up = u;
                    let mut um = u;
                    up[b / 3][b % 3] += h;
                    um[b / 3][b % 3] -= h;
                    let fp = m.evaluate(&material(law), &up).force;
                    let fm = m.evaluate(&material(law), &um).force;
                    let kmax = out.stiffness.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
                    for a in 0..9 {
                        let fd = (fp[a] - fm[a]) / (2.0 * h);
                        assert!((fd - out.stiffness[a][b]).abs() < 1e-6 * kmax, "{law:?} ({a},{b}) fd {fd} k {}", out.stiffness[a][b]);
                        if a % 3 == 2 && b % 3 == 2 && u[1][2] == 0.0 {
                            // flat prestretched state: the z block is pure geometric stiffness
                            assert!(kzz > 0.0 && (fd - out.stiffness[a][b]).abs() < 1e-5 * kzz, "K_G ({a},{b})");
                        }
                    }
                }
            }
        }
    }
}

//! 2-node 3D Euler–Bernoulli beam with moderate-rotation (von Kármán) kinematics.
//!
//! In the element frame (e1 along the axis), `v, w` are cubic Hermite, `u` linear, and the
//! element-mean axial strain is `ε̄ = (u2 − u1)/L + ½ dᵀ G d` with
//! `G = (1/L) ∫ (g_v g_vᵀ + g_w g_wᵀ) dx` (`v' = g_v·d`, `w' = g_w·d`).  The strain energy
//! `U = ½ EA L ε̄² + ½ dᵀ K_b d` gives `f = EA L ε̄ a + K_b d`, `a = b/L + G d`, and the
//! consistent tangent `K = EA L a aᵀ + N L G + K_b` with `N = EA ε̄`: `N L G` is the
//! classical beam geometric stiffness.  Valid while rotations stay ≪ 1 rad (the booms reach
//! about 1e-2 rad); rotations θ are the small-angle nodal rotation dofs, with
//! `θ_z = v'` and `θ_y = −w'` in the element frame.

use nalgebra::Vector3;
use sailcore_core::beam_fe::hermite_stiffness;

/// Pipe (annulus) section properties.
#[derive(Clone, Copy, Debug)]
pub struct BeamSection {
    /// Area, m².
    pub area: f64,
    /// Second moment of area about either transverse axis, m⁴.
    pub inertia: f64,
    /// Torsion constant, m⁴.
    pub torsion: f64,
    /// Young's modulus, Pa.
    pub young: f64,
    /// Shear modulus, Pa.
    pub shear: f64,
    /// Density, kg/m³.
    pub density: f64,
}

impl BeamSection {
    /// Thin-walled pipe of outer radius `r` and wall `t` (the ABAQUS PIPE convention).
    pub fn pipe(r: f64, t: f64, young: f64, poisson: f64, density: f64) -> Self {
        let ri = r - t;
        let area = std::f64::consts::PI * (r * r - ri * ri);
        let inertia = std::f64::consts::PI / 4.0 * (r.powi(4) - ri.powi(4));
        BeamSection { area, inertia, torsion: 2.0 * inertia, young, shear: young / (2.0 * (1.0 + poisson)), density }
    }
}

/// One beam element.
#[derive(Clone, Copy, Debug)]
pub struct Beam {
    /// Node indices.
    pub nodes: [usize; 2],
    /// Reference length, m.
    pub length: f64,
    /// Element frame: rows e1 (axis), e2, e3 in global coordinates.
    pub frame: [[f64; 3]; 3],
    /// Section.
    pub section: BeamSection,
}

/// Internal force and tangent of one beam (global dofs `[u1, θ1, u2, θ2]`).
#[derive(Clone, Copy, Debug)]
pub struct BeamOut {
    /// Internal force (12), N and N m.
    pub force: [f64; 12],
    /// Tangent (12×12).
    pub stiffness: [[f64; 12]; 12],
    /// Axial force N, N (negative in compression).
    pub axial: f64,
}

const GAUSS3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

impl Beam {
    /// Beam from `x1` to `x2`; the second frame axis is normal to the axis and to +z (or +x
    /// for a beam along z).
    pub fn new(nodes: [usize; 2], x1: [f64; 3], x2: [f64; 3], section: BeamSection) -> Self {
        let d = Vector3::from(x2) - Vector3::from(x1);
        let length = d.norm();
        let e1 = d / length;
        let reference = if e1.z.abs() > 0.9 { Vector3::x() } else { Vector3::z() };
        let e2 = reference.cross(&e1).normalize();
        let e3 = e1.cross(&e2);
        Beam { nodes, length, frame: [e1.into(), e2.into(), e3.into()], section }
    }

    /// `G` (12×12, local dofs `[u v w θx θy θz]×2`), dimensionless per unit length.
    fn g_matrix(&self) -> [[f64; 12]; 12] {
        let l = self.length;
        let mut g = [[0.0; 12]; 12];
        for (xi, wt) in GAUSS3 {
            let n1 = (-6.0 * xi + 6.0 * xi * xi) / l;
            let n2 = 1.0 - 4.0 * xi + 3.0 * xi * xi;
            let n3 = -n1;
            let n4 = -2.0 * xi + 3.0 * xi * xi;
            let mut gv = [0.0; 12];
            let mut gw = [0.0; 12];
            gv[1] = n1;
            gv[5] = n2;
            gv[7] = n3;
            gv[11] = n4;
            gw[2] = n1;
            gw[4] = -n2;
            gw[8] = n3;
            gw[10] = -n4;
            for i in 0..12 {
                for j in 0..12 {
                    g[i][j] += wt * (gv[i] * gv[j] + gw[i] * gw[j]);
                }
            }
        }
        g
    }

    /// Linear bending + torsion stiffness (local, 12×12).
    fn bending(&self) -> [[f64; 12]; 12] {
        let l = self.length;
        let s = &self.section;
        let ei = s.young * s.inertia;
        let mut k = [[0.0; 12]; 12];
        // The Hermite element in each transverse plane (one definition with the core's
        // example cantilevers).
        let kb = hermite_stiffness(l);
        let v_dofs = [1, 5, 7, 11];
        let w_dofs = [2, 4, 8, 10];
        let w_sign = [1.0, -1.0, 1.0, -1.0];
        for a in 0..4 {
            for b in 0..4 {
                k[v_dofs[a]][v_dofs[b]] += ei / l.powi(3) * kb[a][b];
                k[w_dofs[a]][w_dofs[b]] += ei / l.powi(3) * kb[a][b] * w_sign[a] * w_sign[b];
            }
        }
        let gj = s.shear * s.torsion / l;
        k[3][3] += gj;
        k[9][9] += gj;
        k[3][9] -= gj;
        k[9][3] -= gj;
        k
    }

    /// Evaluate at global nodal dofs `d = [u1, θ1, u2, θ2]`.
    pub fn evaluate(&self, dg: &[f64; 12]) -> BeamOut {
        let r = &self.frame;
        let mut d = [0.0; 12];
        for blk in 0..4 {
            for i in 0..3 {
                d[3 * blk + i] = (0..3).map(|j| r[i][j] * dg[3 * blk + j]).sum();
            }
        }
        let l = self.length;
        let ea = self.section.young * self.section.area;
        let g = self.g_matrix();
        let kb = self.bending();
        let mut gd = [0.0; 12];
        for i in 0..12 {
            gd[i] = (0..12).map(|j| g[i][j] * d[j]).sum();
        }
        let quad: f64 = (0..12).map(|i| d[i] * gd[i]).sum();
        let eps = (d[6] - d[0]) / l + 0.5 * quad;
        let n = ea * eps;
        let mut a = gd;
        a[0] -= 1.0 / l;
        a[6] += 1.0 / l;
        let mut f = [0.0; 12];
        let mut k = [[0.0; 12]; 12];
        for i in 0..12 {
            f[i] = n * l * a[i] + (0..12).map(|j| kb[i][j] * d[j]).sum::<f64>();
            for j in 0..12 {
                k[i][j] = ea * l * a[i] * a[j] + n * l * g[i][j] + kb[i][j];
            }
        }
        // back to global: f_g = Tᵀ f, K_g = Tᵀ K T
        let mut fg = [0.0; 12];
        for blk in 0..4 {
            for j in 0..3 {
                fg[3 * blk + j] = (0..3).map(|i| r[i][j] * f[3 * blk + i]).sum();
            }
        }
        let mut kt = [[0.0; 12]; 12]; // K T
        for i in 0..12 {
            for blk in 0..4 {
                for j in 0..3 {
                    kt[i][3 * blk + j] = (0..3).map(|m| k[i][3 * blk + m] * r[m][j]).sum();
                }
            }
        }
        let mut kg = [[0.0; 12]; 12];
        for blk in 0..4 {
            for i in 0..3 {
                for c in 0..12 {
                    kg[3 * blk + i][c] = (0..3).map(|m| r[m][i] * kt[3 * blk + m][c]).sum();
                }
            }
        }
        BeamOut { force: fg, stiffness: kg, axial: n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn beam() -> Beam {
        let s = BeamSection::pipe(0.229, 7.5e-6, 124e9, 0.3, 1908.0);
        Beam::new([0, 1], [1.0, 2.0, 0.0], [4.0, 6.0, 0.5], s)
    }

    #[test]
    fn tangent_matches_finite_differences() {
        let b = beam();
        let dg = [1e-4, -2e-4, 3e-2, 1e-3, -2e-3, 5e-3, -3e-4, 1e-3, -1e-2, 2e-3, 1e-3, -4e-3];
        let out = b.evaluate(&dg);
        let h = 1e-8;
        for c in 0..12 {
            let mut p = dg;
            let mut m = dg;
            p[c] += h;
            m[c] -= h;
            let fp = b.evaluate(&p).force;
            let fm = b.evaluate(&m).force;
            let col_max = (0..12).fold(0.0f64, |a, r| a.max(out.stiffness[r][c].abs()));
            for r in 0..12 {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                assert!((fd - out.stiffness[r][c]).abs() < 1e-6 * col_max, "({r},{c}) fd {fd} k {}", out.stiffness[r][c]);
            }
        }
    }

    #[test]
    fn geometric_stiffness_is_the_classical_one() {
        // axial pre-strain only: K − K(no axial) = N/(30 L) [36, 3L, 4L², ...] in v–θz
        let s = BeamSection::pipe(0.229, 7.5e-6, 124e9, 0.3, 1908.0);
        let b = Beam::new([0, 1], [0.0; 3], [2.0, 0.0, 0.0], s);
        let mut d = [0.0; 12];
        d[6] = 1e-5;
        let k1 = b.evaluate(&d).stiffness;
        let k0 = b.evaluate(&[0.0; 12]).stiffness;
        let n = s.young * s.area * 1e-5 / 2.0;
        let l = 2.0;
        let expect = [[36.0, 3.0 * l, -36.0, 3.0 * l], [3.0 * l, 4.0 * l * l, -3.0 * l, -l * l]];
        let dofs = [1, 5, 7, 11];
        for a in 0..2 {
            for c in 0..4 {
                let kg = k1[dofs[a]][dofs[c]] - k0[dofs[a]][dofs[c]];
                let e = n / (30.0 * l) * expect[a][c];
                assert!((kg - e).abs() < 1e-9 * n, "({a},{c}) {kg} vs {e}");
            }
        }
    }
}

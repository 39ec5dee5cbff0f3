//! 2-node truss (cable) with initial stress, total Lagrangian.
//!
//! `E_GL = (|x21|² − L0²)/(2 L0²)`, `S = S0 + E_c E_GL`, `f2 = −f1 = (A S / L0) x21`,
//! `K22 = (A/L0)[S I + (E_c/L0²) x21 x21ᵀ]`.  A cable whose stress would drop below zero
//! is slack: no force, no stiffness.

use nalgebra::Vector3;

/// One truss element.
#[derive(Clone, Copy, Debug)]
pub struct Truss {
    /// Node indices.
    pub nodes: [usize; 2],
    /// Reference vector X2 − X1, m.
    pub x21: Vector3<f64>,
    /// Reference length L0, m.
    pub length: f64,
    /// Cross-section area, m².
    pub area: f64,
    /// Young's modulus, Pa.
    pub young: f64,
    /// Initial (2nd PK) stress S0, Pa.
    pub prestress: f64,
}

/// Internal force and tangent of one truss.
#[derive(Clone, Copy, Debug)]
pub struct TrussOut {
    /// Internal force (6), N.
    pub force: [f64; 6],
    /// Tangent (6×6), N/m.
    pub stiffness: [[f64; 6]; 6],
    /// Stress S, Pa (0 when slack).
    pub stress: f64,
}

impl Truss {
    /// Truss between reference points `x1`, `x2`.
    pub fn new(nodes: [usize; 2], x1: [f64; 3], x2: [f64; 3], area: f64, young: f64, prestress: f64) -> Self {
        let x21 = Vector3::from(x2) - Vector3::from(x1);
        Truss { nodes, x21, length: x21.norm(), area, young, prestress }
    }

    /// Evaluate at nodal displacements `u1`, `u2` (m).
    pub fn evaluate(&self, u1: [f64; 3], u2: [f64; 3]) -> TrussOut {
        let du = Vector3::from(u2) - Vector3::from(u1);
        let l2 = self.length * self.length;
        let e = (self.x21.dot(&du) + 0.5 * du.norm_squared()) / l2;
        let s = self.prestress + self.young * e;
        let mut force = [0.0; 6];
        let mut k = [[0.0; 6]; 6];
        if s <= 0.0 {
            return TrussOut { force, stiffness: k, stress: 0.0 };
        }
        let x = self.x21 + du;
        let c = self.area / self.length;
        for i in 0..3 {
            force[3 + i] = c * s * x[i];
            force[i] = -force[3 + i];
            for j in 0..3 {
                let kij = c * (if i == j { s } else { 0.0 } + self.young / l2 * x[i] * x[j]);
                k[i][j] = kij;
                k[3 + i][3 + j] = kij;
                k[i][3 + j] = -kij;
                k[3 + i][j] = -kij;
            }
        }
        TrussOut { force, stiffness: k, stress: s }
    }
}

impl TrussOut {
    /// Stored energy of the cable at this state, J: `A L0 (S² − S0²)/(2 E_c)` while taut,
    /// `−A L0 S0²/(2 E_c)` once slack (continuous at S = 0; zero in the reference state).
    pub fn energy(&self, t: &Truss) -> f64 {
        t.area * t.length * (self.stress * self.stress - t.prestress * t.prestress) / (2.0 * t.young)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_matches_finite_differences_and_slack_carries_nothing() {
        let t = Truss::new([0, 1], [0.0, 0.0, 0.0], [0.3, 0.2, 0.1], 7.85e-7, 62e9, 1.2e8);
        let u = [[1e-4, -2e-4, 3e-3], [-5e-4, 1e-3, 2e-4]];
        let out = t.evaluate(u[0], u[1]);
        let h = 1e-9;
        for b in 0..6 {
            let mut up = u;
            let mut um = u;
            up[b / 3][b % 3] += h;
            um[b / 3][b % 3] -= h;
            let fp = t.evaluate(up[0], up[1]).force;
            let fm = t.evaluate(um[0], um[1]).force;
            for a in 0..6 {
                let fd = (fp[a] - fm[a]) / (2.0 * h);
                assert!((fd - out.stiffness[a][b]).abs() < 1e-6 * out.stiffness[0][0].abs().max(1.0));
            }
        }
        // shortened by more than the prestrain: slack
        let l = t.length;
        let d = t.x21 * (-2.0 * 1.2e8 / 62e9);
        let slack = t.evaluate([0.0; 3], d.into());
        assert!(slack.stress == 0.0 && slack.force.iter().all(|f| *f == 0.0) && l > 0.0);
    }
}

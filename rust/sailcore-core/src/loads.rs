//! External loads on the body (Eqs. 19-21, 54-55) and the load-dependent modal stiffness.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::error::CoreError;
use crate::integrals::{ModalIntegrals, NodeTerms};

/// Solar luminosity I_s of the paper (Eq. 55), W.
pub const SOLAR_LUMINOSITY: f64 = 4e26;
/// Speed of light c of the paper (Eq. 55), m/s.
pub const SPEED_OF_LIGHT: f64 = 3e8;
/// Solar pressure of the paper at 1.5254e11 m (Sec. IV; Eq. 55 gives 9.1238e-6), Pa: the
/// one definition of the paper's 9.12e-6 Pa for every crate, the binding and Python.
pub const PAPER_PRESSURE: f64 = 9.12e-6;

/// How the solar pressure magnitude is found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PressureLaw {
    /// A constant pressure p (Pa) along each nodal normal (fixed in the body frame).
    Constant(f64),
    /// Eqs. 54-55: p = 2 I_s / (4π c |R_O|²) · (n_z · R_O/|R_O|), the sun at the inertial
    /// origin, n_z the body z axis in the inertial frame.
    Varying { luminosity: f64, speed_of_light: f64 },
}

/// A load as the user describes it.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadSpec {
    /// Solar pressure on the nodal areas along the nodal normals.
    SolarPressure(PressureLaw),
    /// A force (N, body frame) at a node; `follower` turns it with the nodal rotation.
    PointForce { node: usize, force: Vector3<f64>, follower: bool },
    /// A point force whose magnitude follows a solar pressure law, `force · p(t)/reference`:
    /// the paper's tip-plate force in the long-term maneuver (Sec. IV.C, Eq. 54).
    SolarPointForce { node: usize, force: Vector3<f64>, follower: bool, law: PressureLaw, reference_pressure: f64 },
}

/// A load resolved against the model (node terms extracted once).
#[derive(Clone, Debug)]
pub(crate) enum LoadTerm {
    Pressure(PressureLaw),
    Point { node: NodeTerms, force: Vector3<f64>, follower: bool, scale: Option<(PressureLaw, f64)> },
}

/// Generalised forces in the body frame: F_t (N), F_r (N m about O), F_f (n).
pub(crate) struct GeneralisedForce<'a> {
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
    pub modal: &'a mut [f64],
}

impl PressureLaw {
    /// Effective pressure p_O (n_z · R̂_O) (Pa), given the attitude matrix A and R_O.
    pub fn pressure(&self, a: &Matrix3<f64>, position: &Vector3<f64>) -> f64 {
        match *self {
            PressureLaw::Constant(p) => p,
            PressureLaw::Varying { luminosity, speed_of_light } => {
                let r2 = position.norm_squared();
                if r2 == 0.0 {
                    return 0.0;
                }
                let p0 = 2.0 * luminosity / (4.0 * std::f64::consts::PI * speed_of_light * r2); // Eq. 55
                let nz = a.column(2).into_owned();
                p0 * nz.dot(position) / r2.sqrt() // Eq. 54
            }
        }
    }
}

impl LoadTerm {
    /// Add this point load's generalised force at (A, R_O, q) into `out` (Eqs. 19-21 for one
    /// node).  Pressure loads add nothing here: their forces are polynomials in q whose
    /// coefficients are integral constants, assembled in the modal pass of the right-hand
    /// side (`dynamics::modal_pass`; docs/formulation.md §5).
    pub(crate) fn accumulate(
        &self,
        ints: &ModalIntegrals,
        a: &Matrix3<f64>,
        position: &Vector3<f64>,
        q: &[f64],
        out: &mut GeneralisedForce<'_>,
    ) {
        let n = ints.n;
        match self {
            LoadTerm::Pressure(_) => {}
            LoadTerm::Point { node, force, follower, scale } => {
                let force = match scale {
                    Some((law, reference)) => force * (law.pressure(a, position) / reference),
                    None => *force,
                };
                let f = if *follower {
                    let mut theta = Vector3::zeros();
                    for k in 0..n {
                        theta += q[k] * node.theta[k];
                    }
                    // The node's finite rotation θ = Θ q (rotation vector, Rodrigues' formula).
                    Rotation3::new(theta) * force
                } else {
                    force
                };
                let rho = node.r + node.displacement(q);
                out.force += f;
                out.torque += rho.cross(&f);
                // Ψᵀ f with Ψ = Φ − [qᵀ H^a]_a (Eq. 22).
                for k in 0..n {
                    let mut v = node.phi[k].dot(&f);
                    for ax in 0..3 {
                        let h = &node.h[ax];
                        let mut hq = 0.0;
                        for l in 0..n {
                            hq += h[k * n + l] * q[l];
                        }
                        v -= f[ax] * hq;
                    }
                    out.modal[k] += v;
                }
            }
        }
    }
}

/// The modal stiffness K_f = diag(Ω²) (Eq. 48), constant or interpolated in a table of
/// frequencies against the pressure load (Sec. IV.C, Table 3).
#[derive(Clone, Debug)]
pub struct StiffnessTable {
    /// Load factors (L), multiples of `reference_pressure`, strictly increasing.
    pub loads: Vec<f64>,
    /// Frequencies (L × m), Hz, row-major; column j is mode j (m ≤ n_modes; higher modes
    /// keep the body's frequencies).
    pub frequencies_hz: Vec<f64>,
    /// Number of columns m.
    pub n_columns: usize,
    /// The pressure that load factor 1 stands for, Pa.
    pub reference_pressure: f64,
}

impl StiffnessTable {
    /// Validate the table.
    pub fn validate(&self, n_modes: usize) -> Result<(), CoreError> {
        let err = |field: &str, expected: &str, got: String| CoreError::InvalidInput {
            field: format!("stiffness_table.{field}"),
            expected: expected.to_string(),
            got,
        };
        let l = self.loads.len();
        if l < 2 {
            return Err(err("loads", "at least two load levels", format!("{l}")));
        }
        if self.loads.windows(2).any(|w| !(w[1] > w[0])) || self.loads.iter().any(|v| !v.is_finite()) {
            return Err(err("loads", "finite, strictly increasing values", format!("{:?}", self.loads)));
        }
        if self.n_columns == 0 || self.n_columns > n_modes || self.frequencies_hz.len() != l * self.n_columns {
            return Err(err(
                "frequencies_hz",
                &format!("shape ({l}, m) with 1 <= m <= n_modes = {n_modes}"),
                format!("{} values in {} columns", self.frequencies_hz.len(), self.n_columns),
            ));
        }
        if self.frequencies_hz.iter().any(|f| !(f.is_finite() && *f > 0.0)) {
            return Err(err("frequencies_hz", "positive finite frequencies", "a value <= 0 or non-finite".into()));
        }
        if !(self.reference_pressure.is_finite() && self.reference_pressure > 0.0) {
            return Err(err("reference_pressure", "a positive pressure in Pa", format!("{}", self.reference_pressure)));
        }
        Ok(())
    }

    /// Lagrange interpolation of Ω² for every tabulated mode at `load` (clamped to the
    /// table's range, since a high-degree polynomial does not extrapolate), into `k_diag`.
    pub fn interpolate_into(&self, load: f64, k_diag: &mut [f64]) {
        let x = load.clamp(self.loads[0], *self.loads.last().unwrap());
        let m = self.n_columns;
        for v in k_diag.iter_mut().take(m) {
            *v = 0.0;
        }
        for (j, &xj) in self.loads.iter().enumerate() {
            let mut basis = 1.0;
            for (i, &xi) in self.loads.iter().enumerate() {
                if i != j {
                    basis *= (x - xi) / (xj - xi);
                }
            }
            for (c, v) in k_diag.iter_mut().take(m).enumerate() {
                *v += basis * self.frequencies_hz[j * m + c];
            }
        }
        for v in k_diag.iter_mut().take(m) {
            let w = 2.0 * std::f64::consts::PI * *v;
            *v = w * w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_interpolation_reproduces_table_3_nodes_and_a_cubic() {
        let t = StiffnessTable {
            loads: vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0],
            frequencies_hz: vec![
                8.97923e-3, 1.05492e-2, 9.03306e-3, 1.06165e-2, 9.12915e-3, 1.07474e-2, 9.20158e-3, 1.08972e-2,
                9.23770e-3, 1.10390e-2, 9.24898e-3, 1.11625e-2,
            ],
            n_columns: 2,
            reference_pressure: 9.12e-6,
        };
        t.validate(3).unwrap();
        let mut k = [0.0; 3];
        t.interpolate_into(0.4, &mut k);
        let w = 2.0 * std::f64::consts::PI * 9.12915e-3;
        assert!((k[0] / (w * w) - 1.0).abs() < 1e-12);
        // Degree-5 interpolation is exact for a cubic.
        let cubic = |x: f64| 1.0 + 0.5 * x - 0.3 * x * x + 0.2 * x * x * x;
        let t2 = StiffnessTable { frequencies_hz: t.loads.iter().map(|&x| cubic(x)).collect(), n_columns: 1, ..t.clone() };
        t2.interpolate_into(0.53, &mut k);
        let w = 2.0 * std::f64::consts::PI * cubic(0.53);
        assert!((k[0] / (w * w) - 1.0).abs() < 1e-12);
        // Clamped outside the range.
        t2.interpolate_into(1.7, &mut k);
        let w = 2.0 * std::f64::consts::PI * cubic(1.0);
        assert!((k[0] / (w * w) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn varying_pressure_is_the_paper_value_at_1_5254e11_m() {
        let law = PressureLaw::Varying { luminosity: SOLAR_LUMINOSITY, speed_of_light: SPEED_OF_LIGHT };
        let p = law.pressure(&Matrix3::identity(), &Vector3::new(0.0, 0.0, 1.5254e11));
        assert!((p / 9.12e-6 - 1.0).abs() < 1e-3, "{p}");
        // Tilted by 60°: halved (Eq. 54 uses cos α).
        let a = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_3).into_inner();
        let p2 = law.pressure(&a, &Vector3::new(0.0, 0.0, 1.5254e11));
        assert!((p2 / p - 0.5).abs() < 1e-12);
    }
}

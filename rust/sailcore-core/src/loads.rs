//! External loads on the body (Eqs. 19-21, 54-55) and the load-dependent modal stiffness.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::body::ModalBody;
use crate::scalar::{attitude_matrix, c, cv, Real};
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
    /// origin, n_z the body z axis in the inertial frame; `luminosity` I_s in W,
    /// `speed_of_light` c in m/s.
    Varying { luminosity: f64, speed_of_light: f64 },
}

/// A node of the body, by index or by probe name; resolved against the body once, in
/// [`Model::new`](crate::Model::new).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum NodeRef {
    /// Node index, < n_nodes.
    Index(usize),
    /// A probe name of the body ("hub", "tip1", ...).
    Probe(String),
}

impl NodeRef {
    /// The node index this names on `body`, if any.
    pub fn resolve(&self, body: &ModalBody) -> Option<usize> {
        match self {
            NodeRef::Index(i) => (*i < body.n_nodes()).then_some(*i),
            NodeRef::Probe(name) => body.probe(name),
        }
    }
}

impl From<usize> for NodeRef {
    fn from(i: usize) -> Self {
        NodeRef::Index(i)
    }
}

impl From<&str> for NodeRef {
    fn from(name: &str) -> Self {
        NodeRef::Probe(name.to_string())
    }
}

impl From<String> for NodeRef {
    fn from(name: String) -> Self {
        NodeRef::Probe(name)
    }
}

/// A point force's magnitude following a solar pressure law: `force · p(t) / reference_pressure`
/// (the paper's tip-plate force in the long-term maneuver, Sec. IV.C, Eq. 54).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolarScale {
    /// The law p(t) follows (Eqs. 54-55).
    pub law: PressureLaw,
    /// The pressure (Pa, > 0) at which the force is `force` itself; for a varying law
    /// typically [`PressureLaw::at_state`] of the initial state.
    pub reference_pressure: f64,
}

/// A load as the user describes it; [`Model::loads`](crate::Model::loads) returns these as given.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadSpec {
    /// Solar pressure on the nodal areas along the nodal normals (Eqs. 19-21, 54-55).
    ///
    /// `reference_pressure` (Pa, ≥ 0): the constant level, or for a varying law the level
    /// that the stiffness table's load factor 1 stands for (used only by a
    /// [`StiffnessTable`] without a `reference_pressure` of its own).
    SolarPressure { law: PressureLaw, reference_pressure: f64 },
    /// A force (N, body frame) at a node; `follower` turns it with the nodal rotation
    /// (needs a body with rotations); `scale` makes its magnitude follow a pressure law.
    PointForce { node: NodeRef, force: Vector3<f64>, follower: bool, scale: Option<SolarScale> },
}

/// A load resolved against the model (node terms extracted once).
#[derive(Clone, Debug)]
pub(crate) enum LoadTerm {
    Pressure(PressureLaw),
    Point { node: NodeTerms, force: Vector3<f64>, follower: bool, scale: Option<SolarScale> },
}

/// Generalised forces in the body frame: F_t (N), F_r (N m about O), F_f (n).
pub(crate) struct GeneralisedForce<'a, T: Real> {
    pub force: Vector3<T>,
    pub torque: Vector3<T>,
    pub modal: &'a mut [T],
}

impl PressureLaw {
    /// Effective pressure p_O (n_z · R̂_O) (Pa), given the attitude matrix A (body →
    /// inertial) and R_O (inertial, m).
    ///
    /// Generic over the scalar (f64, or a dual number for exact derivatives).
    pub fn pressure<T: Real>(&self, a: &Matrix3<T>, position: &Vector3<T>) -> T {
        match *self {
            PressureLaw::Constant(p) => c(p),
            PressureLaw::Varying { luminosity, speed_of_light } => {
                let r2 = position.norm_squared();
                if r2 == T::zero() {
                    return T::zero();
                }
                let p0 = c::<T>(2.0 * luminosity) / (c::<T>(4.0 * std::f64::consts::PI * speed_of_light) * r2); // Eq. 55
                let nz = a.column(2).into_owned();
                p0 * nz.dot(position) / r2.sqrt() // Eq. 54
            }
        }
    }

    /// The pressure (Pa) of Eqs. 54-55 at a state: R_O (inertial, m) and the Euler
    /// parameters (λ0, λ1, λ2, λ3) of the attitude (normalised here).  Sets a varying tip
    /// force's [`SolarScale::reference_pressure`] from the initial state.
    pub fn at_state(&self, position: &Vector3<f64>, quaternion: &[f64; 4]) -> f64 {
        self.pressure(&attitude_matrix(quaternion), position)
    }

    /// `None` when the law's constants are usable, else (what is expected, what was given).
    pub(crate) fn check(&self) -> Option<(&'static str, String)> {
        match *self {
            PressureLaw::Constant(p) if !p.is_finite() => Some(("a finite constant pressure in Pa", p.to_string())),
            PressureLaw::Varying { luminosity, speed_of_light } if !(luminosity.is_finite() && luminosity >= 0.0 && speed_of_light.is_finite() && speed_of_light > 0.0) => Some((
                "a finite luminosity >= 0 W and a finite speed of light > 0 m/s",
                format!("luminosity {luminosity}, speed_of_light {speed_of_light}"),
            )),
            _ => None,
        }
    }
}

impl LoadTerm {
    /// Add this point load's generalised force at (A, R_O, q) into `out` (Eqs. 19-21 for one
    /// node).  Pressure loads add nothing here: their forces are polynomials in q whose
    /// coefficients are integral constants, assembled in the modal pass of the right-hand
    /// side (`dynamics::modal_pass`; docs/formulation.md §5).
    pub(crate) fn accumulate<T: Real>(
        &self,
        ints: &ModalIntegrals,
        a: &Matrix3<T>,
        position: &Vector3<T>,
        q: &[T],
        out: &mut GeneralisedForce<'_, T>,
    ) {
        if let LoadTerm::Point { node, force, follower, scale } = self {
            let force = match scale {
                Some(SolarScale { law, reference_pressure }) => cv::<T>(force) * (law.pressure(a, position) / c(*reference_pressure)),
                None => cv(force),
            };
            node.generalised_force(ints.n, q, force, *follower, out);
        }
    }
}

impl NodeTerms {
    /// Add the generalised force of a force `force` (N, body frame) at this node, at q, into
    /// `out` (Eqs. 19-22 for one node); `follower` turns it with the node's finite rotation.
    pub(crate) fn generalised_force<T: Real>(&self, n: usize, q: &[T], force: Vector3<T>, follower: bool, out: &mut GeneralisedForce<'_, T>) {
        let f = if follower {
            let mut theta = Vector3::zeros();
            for k in 0..n {
                theta += cv::<T>(&self.theta[k]) * q[k];
            }
            // The node's finite rotation θ = Θ q (rotation vector, Rodrigues' formula).
            Rotation3::new(theta) * force
        } else {
            force
        };
        let rho = cv::<T>(&self.r) + self.displacement(q);
        out.force += f;
        out.torque += rho.cross(&f);
        // Ψᵀ f with Ψ = Φ − [qᵀ H^a]_a (Eq. 22).
        for k in 0..n {
            let mut v = cv::<T>(&self.phi[k]).dot(&f);
            for ax in 0..3 {
                let h = &self.h[ax];
                let mut hq = T::zero();
                for l in 0..n {
                    hq += c::<T>(h[k * n + l]) * q[l];
                }
                v -= f[ax] * hq;
            }
            out.modal[k] += v;
        }
    }
}

/// The modal stiffness K_f = diag(Ω²) (Eq. 48), constant or interpolated in a table of
/// frequencies against the pressure load (Sec. IV.C, Table 3).
#[derive(Clone, Debug, PartialEq)]
pub struct StiffnessTable {
    /// Load factors (L), multiples of `reference_pressure`, strictly increasing.
    pub loads: Vec<f64>,
    /// Frequencies (L × m), Hz, row-major; column j is mode j (m ≤ n_modes; higher modes
    /// keep the body's frequencies).
    pub frequencies_hz: Vec<f64>,
    /// Number of columns m.
    pub n_columns: usize,
    /// The pressure that load factor 1 stands for, Pa (> 0); `None`: the
    /// `reference_pressure` of the model's first [`LoadSpec::SolarPressure`], resolved once
    /// in [`Model::new`](crate::Model::new) ([`Model::stiffness_table`](crate::Model::stiffness_table)
    /// returns the resolved table).
    pub reference_pressure: Option<f64>,
}

/// Load factors of Table 3 (multiples of [`PAPER_PRESSURE`]).
const TABLE_3_LOADS: [f64; 6] = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];
/// Table 3, mode 1, Hz.
const TABLE_3_MODE_1: [f64; 6] = [8.97923e-3, 9.03306e-3, 9.12915e-3, 9.20158e-3, 9.23770e-3, 9.24898e-3];
/// Table 3, modes 2 and 3 (one column for the pair), Hz.
const TABLE_3_MODES_2_3: [f64; 6] = [1.05492e-2, 1.06165e-2, 1.07474e-2, 1.08972e-2, 1.10390e-2, 1.11625e-2];

impl StiffnessTable {
    /// Table 3 of Li, Ma & Wang: the first three frequencies of the sail against the
    /// pressure load, factors 0 … 1 of [`PAPER_PRESSURE`] (modes 2 and 3 share a column),
    /// 3 columns.
    pub fn paper_table_3() -> Self {
        let frequencies_hz = (0..TABLE_3_LOADS.len()).flat_map(|i| [TABLE_3_MODE_1[i], TABLE_3_MODES_2_3[i], TABLE_3_MODES_2_3[i]]).collect();
        StiffnessTable { loads: TABLE_3_LOADS.to_vec(), frequencies_hz, n_columns: 3, reference_pressure: Some(PAPER_PRESSURE) }
    }

    /// Validate the table for a body of `n_modes` modes.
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
        if self.loads.windows(2).any(|w| !(w[1] > w[0])) || self.loads.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(err("loads", "finite, non-negative, strictly increasing load factors", format!("{:?}", self.loads)));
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
        if let Some(p) = self.reference_pressure {
            if !(p.is_finite() && p > 0.0) {
                return Err(err("reference_pressure", "a positive pressure in Pa (or None: the SolarPressure load's level)", p.to_string()));
            }
        }
        Ok(())
    }

    /// Lagrange interpolation of Ω² for every tabulated mode at `load` (clamped to the
    /// table's range, since a high-degree polynomial does not extrapolate), into `k_diag`.
    ///
    /// Generic over the scalar (f64, or a dual number for exact derivatives).
    pub fn interpolate_into<T: Real>(&self, load: T, k_diag: &mut [T]) {
        let x = load.clamp(c(self.loads[0]), c(*self.loads.last().unwrap()));
        let m = self.n_columns;
        for v in k_diag.iter_mut().take(m) {
            *v = T::zero();
        }
        for (j, &xj) in self.loads.iter().enumerate() {
            let mut basis = T::one();
            for (i, &xi) in self.loads.iter().enumerate() {
                if i != j {
                    basis *= (x - c(xi)) / c(xj - xi);
                }
            }
            for (col, v) in k_diag.iter_mut().take(m).enumerate() {
                *v += basis * c(self.frequencies_hz[j * m + col]);
            }
        }
        for v in k_diag.iter_mut().take(m) {
            let w = c::<T>(2.0 * std::f64::consts::PI) * *v;
            *v = w * w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_interpolation_reproduces_table_3_nodes_and_a_cubic() {
        let t = StiffnessTable::paper_table_3();
        t.validate(3).unwrap();
        assert!(t.validate(2).is_err(), "3 columns need 3 modes");
        let mut k = [0.0; 3];
        t.interpolate_into(0.4, &mut k);
        for (c, f) in [9.12915e-3, 1.07474e-2, 1.07474e-2].into_iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI * f;
            assert!((k[c] / (w * w) - 1.0).abs() < 1e-12);
        }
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
        // A reference of its own must be a positive pressure; None defers to the loads.
        assert!(StiffnessTable { reference_pressure: Some(0.0), ..t.clone() }.validate(3).is_err());
        StiffnessTable { reference_pressure: None, ..t }.validate(3).unwrap();
    }

    #[test]
    fn varying_pressure_is_the_paper_value_at_1_5254e11_m() {
        let law = PressureLaw::Varying { luminosity: SOLAR_LUMINOSITY, speed_of_light: SPEED_OF_LIGHT };
        let position = Vector3::new(0.0, 0.0, 1.5254e11);
        let p = law.pressure(&Matrix3::identity(), &position);
        assert!((p / PAPER_PRESSURE - 1.0).abs() < 1e-3, "{p}");
        // Tilted by 60°: halved (Eq. 54 uses cos α).
        let a = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_3).into_inner();
        let p2 = law.pressure(&a, &position);
        assert!((p2 / p - 0.5).abs() < 1e-12);
        // The same from the state: Euler parameters of that rotation, not normalised.
        let half = std::f64::consts::FRAC_PI_6;
        let l = [2.0 * half.cos(), 2.0 * half.sin(), 0.0, 0.0];
        assert!((law.at_state(&position, &l) / p2 - 1.0).abs() < 1e-14);
        assert_eq!(PressureLaw::Constant(3e-6).at_state(&position, &l), 3e-6);
    }
}

//! The Euler-Bernoulli beam in one bending plane: the Hermite element and the hub-fixed
//! modes of a uniform cantilever built from it.
//!
//! One definition of the element serves the whole workspace: the example bodies
//! ([`crate::examples`]: `cantilever_beam`, `boom_cross`) take their modes from
//! [`cantilever_fe`], and `sailcore-fe`'s 3-D `Beam` (`elements/beam.rs`) takes its bending
//! stiffness in each transverse plane from [`hermite_stiffness`].
//!
//! [`cantilever_fe`] in steps: each element has the consistent Hermite bending stiffness
//! ([`hermite_stiffness`], assembled by [`assemble_stiffness`]); the mass is lumped on the
//! translational degrees of freedom ([`lumped_masses`]: half of each element's mass to each
//! of its end nodes, plus a tip mass); node 0 is clamped; the massless slopes are condensed
//! out statically (Guyan condensation, exact for this mass model, [`Condensed`]); the
//! eigenproblem `K_c w = Ω² M w` is solved through the mass-scaled matrix
//! `M^-1/2 K_c M^-1/2`, and the nodal slopes are recovered from the condensation,
//! `s = −K_ss⁻¹ K_sw w`.  These are the Rust ports of (and agree to round-off with) the
//! NumPy generators that used to live in `python/sailcore/examples.py`.
//!
//! Units are SI: m, kg, s, rad, N m², Pa.

use nalgebra::{DMatrix, SymmetricEigen, LU, Dyn};

use crate::error::{invalid_input, require, CoreError};

/// β₁L = 1.875104068711961, the first root of 1 + cos βL cosh βL = 0 (clamped-free beam).
pub const CANTILEVER_BETA1_L: f64 = 1.875_104_068_711_961;

/// Thin-walled circular pipe section: returns `(EI [N m²], mass per length [kg/m])`.
///
/// `radius` and `wall` in m, `density` in kg/m³, `young` (Young's modulus) in Pa; thin-wall
/// formulas I = π r³ t, A = 2π r t.  No validation: the formulas are applied as given.
pub fn pipe_section(radius: f64, wall: f64, density: f64, young: f64) -> (f64, f64) {
    let second_moment = std::f64::consts::PI * radius.powf(3.0) * wall;
    let area = 2.0 * std::f64::consts::PI * radius * wall;
    (young * second_moment, density * area)
}

/// The consistent bending stiffness of a Hermite beam element of length `l` m without its
/// factor EI/l³: dofs `(w_1, w_1', w_2, w_2')` (deflection and slope dw/ds at each end),
/// entries in 1, m and m² (so `EI/l³ ·` this is in N/m, N and N m).
pub fn hermite_stiffness(l: f64) -> [[f64; 4]; 4] {
    [[12.0, 6.0 * l, -12.0, 6.0 * l], [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l], [-12.0, -6.0 * l, 12.0, -6.0 * l], [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l]]
}

/// The stiffness of `n_elements` equal elements of length `h` m and bending stiffness
/// `ei` N m² in a row, unconstrained: 2 (n_elements + 1) square, dofs `(w_k, w_k')` of
/// each node k in turn.
pub fn assemble_stiffness(n_elements: usize, h: f64, ei: f64) -> DMatrix<f64> {
    let ndof = 2 * (n_elements + 1);
    let scale = ei / h.powf(3.0);
    let ke = hermite_stiffness(h);
    let mut k = DMatrix::<f64>::zeros(ndof, ndof);
    for e in 0..n_elements {
        for a in 0..4 {
            for b in 0..4 {
                k[(2 * e + a, 2 * e + b)] += scale * ke[a][b];
            }
        }
    }
    k
}

/// The lumped nodal masses (n_elements + 1), kg, of `n_elements` elements of length `h` m
/// and `mass_per_length` kg/m: half of each element's mass to each of its end nodes, plus
/// `tip_mass` at the last node.
pub fn lumped_masses(n_elements: usize, h: f64, mass_per_length: f64, tip_mass: f64) -> Vec<f64> {
    let nn = n_elements + 1;
    let mut mass = vec![0.0; nn];
    let half = 0.5 * mass_per_length * h;
    for m in &mut mass[..nn - 1] {
        *m += half;
    }
    for m in &mut mass[1..] {
        *m += half;
    }
    mass[nn - 1] += tip_mass;
    mass
}

/// The stiffness of a beam clamped at node 0 (w_0, w_0' dropped) with its slopes condensed
/// out statically: `K_c = K_ww − K_ws K_ss⁻¹ K_sw` (ne × ne, over the free deflections
/// w_1 .. w_ne), and what recovers the slopes of a deflection shape.
pub struct Condensed {
    /// K_c, symmetrised, N/m.
    pub stiffness: DMatrix<f64>,
    kss_lu: LU<f64, Dyn, Dyn>,
    kws_t: DMatrix<f64>,
}

impl Condensed {
    /// Clamp node 0 of the assembled `k_full` (2 (ne + 1) square, [`assemble_stiffness`])
    /// and condense the slopes out.
    pub fn new(k_full: &DMatrix<f64>, ne: usize) -> Condensed {
        // Free dofs 2.. alternate w_1, s_1, w_2, s_2, ...
        let kww = DMatrix::from_fn(ne, ne, |i, j| k_full[(2 + 2 * i, 2 + 2 * j)]);
        let kws = DMatrix::from_fn(ne, ne, |i, j| k_full[(2 + 2 * i, 3 + 2 * j)]);
        let kss = DMatrix::from_fn(ne, ne, |i, j| k_full[(3 + 2 * i, 3 + 2 * j)]);
        let kss_lu = kss.lu();
        let kws_t = kws.transpose();
        let condensed = kss_lu.solve(&kws_t).expect("K_ss of a clamped beam is regular");
        let kc = &kww - &kws * condensed;
        let stiffness = 0.5 * (&kc + kc.transpose());
        Condensed { stiffness, kss_lu, kws_t }
    }

    /// The slopes s = −K_ss⁻¹ K_sw w of the free nodes for deflection shapes `w` (ne ×
    /// columns), rad per unit.
    pub fn slopes(&self, w: &DMatrix<f64>) -> DMatrix<f64> {
        -self.kss_lu.solve(&(&self.kws_t * w)).expect("K_ss of a clamped beam is regular")
    }
}

/// Hub-fixed modes of a uniform cantilever in one bending plane (the result of
/// [`cantilever_fe`]).  With `nn = n_elements + 1` nodes and `ne = n_elements` modes:
#[derive(Clone, Debug, PartialEq)]
pub struct CantileverModes {
    /// Node abscissae (nn), m: `s[k] = k · length / ne`, `s[ne] = length` exactly.
    pub s: Vec<f64>,
    /// Lumped nodal masses (nn), kg: half of each adjacent element's mass, plus the tip
    /// mass at the last node; node 0 (clamped) keeps half of the first element's mass.
    pub mass: Vec<f64>,
    /// Deflections w per unit modal coordinate (nn × ne, row-major: node i, mode k at
    /// `i * ne + k`), m; mass-normalised (`Wᵀ diag(mass) W = I`), zero at node 0, each
    /// mode's tip deflection positive.
    pub deflection: Vec<f64>,
    /// Slopes dw/ds per unit modal coordinate (nn × ne, same layout), rad; zero at node 0.
    pub slope: Vec<f64>,
    /// Natural circular frequencies (ne), rad/s, ascending.
    pub omega: Vec<f64>,
}

impl CantileverModes {
    /// Number of beam elements ne (= number of modes).
    pub fn n_elements(&self) -> usize {
        self.omega.len()
    }
    /// Deflection of mode `k` at node `i`, m per unit q.
    pub fn w(&self, i: usize, k: usize) -> f64 {
        self.deflection[i * self.n_elements() + k]
    }
    /// Slope dw/ds of mode `k` at node `i`, rad per unit q.
    pub fn dw(&self, i: usize, k: usize) -> f64 {
        self.slope[i * self.n_elements() + k]
    }
}

/// Hub-fixed modes of a uniform Euler-Bernoulli cantilever (one bending plane): `length` m,
/// `n_elements` Hermite beam elements, bending stiffness `ei` N m², `mass_per_length` kg/m,
/// a point mass `tip_mass` kg at the tip.  Node 0 (s = 0) is clamped (deflection and slope
/// zero).  See [`CantileverModes`] for the layout of the result and the module docs for the
/// method.
///
/// Errors name the argument: `n_elements` (< 1), `length` or `ei` (not finite and > 0),
/// `mass_per_length` or `tip_mass` (not finite and ≥ 0), and `mass_per_length` again when
/// a free node would have no mass (every node but the tip needs `mass_per_length > 0`).
pub fn cantilever_fe(length: f64, n_elements: usize, ei: f64, mass_per_length: f64, tip_mass: f64) -> Result<CantileverModes, CoreError> {
    require(n_elements >= 1, "n_elements", "at least 1 element", n_elements)?;
    require(length.is_finite() && length > 0.0, "length", "a finite length > 0 m", length)?;
    require(ei.is_finite() && ei > 0.0, "ei", "a finite bending stiffness > 0 N m^2", ei)?;
    require(mass_per_length.is_finite() && mass_per_length >= 0.0, "mass_per_length", "a finite mass per length >= 0 kg/m", mass_per_length)?;
    require(tip_mass.is_finite() && tip_mass >= 0.0, "tip_mass", "a finite mass >= 0 kg", tip_mass)?;
    // Dense solve: the (2 (ne + 1))² assembled matrix and about 16 ne × ne work matrices
    // (condensation, the symmetric eigenproblem, the mode shapes).
    let ne64 = n_elements as u64;
    let dense = 4u64.saturating_mul((ne64 + 1).saturating_mul(ne64 + 1)).saturating_add(16u64.saturating_mul(ne64.saturating_mul(ne64)));
    crate::limits::check_bytes("n_elements", format!("{n_elements} elements (dense {n_elements} x {n_elements} eigenproblem)"), crate::limits::f64_bytes(dense, 1))?;
    let ne = n_elements;
    let h = length / ne as f64;
    let k_full = assemble_stiffness(ne, h, ei);
    let mass = lumped_masses(ne, h, mass_per_length, tip_mass);
    let mw = &mass[1..];
    if let Some(i) = mw.iter().position(|&m| m <= 0.0) {
        return Err(invalid_input(
            "mass_per_length",
            "a positive mass at every free node (mass_per_length > 0 kg/m)",
            format!("{mass_per_length} kg/m, leaving node {} massless", i + 1),
        ));
    }
    let condensed = Condensed::new(&k_full, ne);
    let (lam, wf) = mass_normalised_modes(&condensed.stiffness, mw);
    let sf = condensed.slopes(&wf);
    let (deflection, slope) = tip_positive_shapes(&wf, &sf);
    // numpy.linspace(0, length, nn): k · step, the last point exactly `length`.
    let nn = ne + 1;
    let step = length / ne as f64;
    let mut s: Vec<f64> = (0..nn).map(|k| k as f64 * step).collect();
    s[nn - 1] = length;
    let omega = lam.iter().map(|&l| l.max(0.0).sqrt()).collect();
    Ok(CantileverModes { s, mass, deflection, slope, omega })
}

/// The eigenpairs of `K_c w = Ω² M w` with M = diag(`mw`) (all > 0), through the
/// mass-scaled matrix `M^-1/2 K_c M^-1/2`: the eigenvalues Ω² ascending, and the
/// mass-normalised deflections (ne × ne, one mode a column) in that order.
fn mass_normalised_modes(kc: &DMatrix<f64>, mw: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
    let ne = mw.len();
    let d: Vec<f64> = mw.iter().map(|&m| 1.0 / m.sqrt()).collect();
    let scaled = DMatrix::from_fn(ne, ne, |i, j| d[i] * kc[(i, j)] * d[j]);
    let eig = SymmetricEigen::new(scaled);
    let mut order: Vec<usize> = (0..ne).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let lam: Vec<f64> = order.iter().map(|&c| eig.eigenvalues[c]).collect();
    let wf = DMatrix::from_fn(ne, ne, |i, k| d[i] * eig.eigenvectors[(i, order[k])]);
    (lam, wf)
}

/// The deflections `wf` and slopes `sf` of the free nodes (ne × ne, one mode a column)
/// with each mode's sign set so that its tip deflection is positive, laid out as
/// [`CantileverModes::deflection`] and [`CantileverModes::slope`] (node 0 zero).
fn tip_positive_shapes(wf: &DMatrix<f64>, sf: &DMatrix<f64>) -> (Vec<f64>, Vec<f64>) {
    let ne = wf.nrows();
    let nn = ne + 1;
    let mut deflection = vec![0.0; nn * ne];
    let mut slope = vec![0.0; nn * ne];
    for k in 0..ne {
        let tip = wf[(ne - 1, k)];
        let sign = if tip > 0.0 {
            1.0
        } else if tip < 0.0 {
            -1.0
        } else {
            1.0
        };
        for i in 0..ne {
            deflection[(i + 1) * ne + k] = wf[(i, k)] * sign;
            slope[(i + 1) * ne + k] = sf[(i, k)] * sign;
        }
    }
    (deflection, slope)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |a − b| ≤ tol · |b|, with a message naming `what`.
    fn assert_close(what: &str, a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol * b.abs(), "{what}: {a:e} vs {b:e}");
    }

    /// The field an input error names.
    fn field_of(err: CoreError) -> String {
        let CoreError::InvalidInput { field, .. } = err else { panic!("not an input error: {err}") };
        field
    }

    // Reference values printed by the NumPy original (python/sailcore/examples.py, numpy
    // 2.4.6, LAPACK eigh) with repr(); the port must agree to 1e-10 relative.
    const REF_TOL: f64 = 1e-10;

    #[test]
    fn the_hermite_element_is_symmetric_and_free_of_rigid_motion_energy() {
        let l = 0.7;
        let k = hermite_stiffness(l);
        // Rigid translation (1, 0, 1, 0) and rigid rotation about node 1 (0, 1, l, 1) have no
        // elastic force.
        for mode in [[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, l, 1.0]] {
            for a in 0..4 {
                let f: f64 = (0..4).map(|b| k[a][b] * mode[b]).sum();
                assert!(f.abs() < 1e-15, "row {a}: {f}");
            }
        }
        for a in 0..4 {
            for b in 0..4 {
                assert_eq!(k[a][b], k[b][a]);
            }
        }
    }

    #[test]
    fn a_condensed_cantilever_has_the_closed_form_tip_stiffness() {
        // A clamped-free beam of length L under a tip force: w_tip = F L³ / (3 EI), exactly in
        // the Hermite elements (the static deflection is a cubic), for any element count.
        let (length, ei) = (4.0, 250.0);
        for ne in [1, 2, 5] {
            let condensed = Condensed::new(&assemble_stiffness(ne, length / ne as f64, ei), ne);
            let mut f = nalgebra::DVector::zeros(ne);
            f[ne - 1] = 1.0;
            let w = condensed.stiffness.clone().lu().solve(&f).unwrap();
            assert_close("tip compliance", w[ne - 1], length.powi(3) / (3.0 * ei), 1e-12);
        }
    }

    #[test]
    fn lumped_masses_add_up_to_the_beam_and_the_tip() {
        let m = lumped_masses(4, 0.5, 3.0, 0.25);
        assert_eq!(m, vec![0.75, 1.5, 1.5, 1.5, 1.0]);
    }

    #[test]
    fn cantilever_fe_matches_numpy() {
        let fe = cantilever_fe(10.0, 20, 1e4, 1.0, 0.5).unwrap();
        let om = [3.205153765768371, 20.305489681059697, 57.314601660769334, 113.08208041979655];
        let w_tip = [0.5793188486213399, 0.49426500030301257, 0.4292875589854397, 0.37277608478102275];
        let w7 = [0.10285308649908396, -0.369767221091083, 0.44574836106257765, -0.09737008656323343];
        let s_tip = [0.08103339762070348, 0.28127606855002274, 0.45682523557041566, 0.6311940057910168];
        let s7 = [0.05349569034610517, -0.10392584408482367, -0.11195013302492797, 0.46844497190875733];
        for k in 0..4 {
            assert_close("omega", fe.omega[k], om[k], REF_TOL);
            assert_close("W tip", fe.w(20, k), w_tip[k], REF_TOL);
            assert_close("W[7]", fe.w(7, k), w7[k], REF_TOL);
            assert_close("S tip", fe.dw(20, k), s_tip[k], REF_TOL);
            assert_close("S[7]", fe.dw(7, k), s7[k], REF_TOL);
        }
        assert_eq!(fe.s.len(), 21);
        assert_eq!(fe.s[20], 10.0);
        assert_eq!(fe.mass[0], 0.25);
        assert_eq!(fe.mass[20], 0.75);
    }

    #[test]
    fn cantilever_fe_is_mass_normalised_ascending_and_tip_positive() {
        let fe = cantilever_fe(7.0, 15, 3.0e3, 0.7, 1.3).unwrap();
        let ne = 15;
        for k in 0..ne {
            assert_eq!(fe.w(0, k), 0.0);
            assert_eq!(fe.dw(0, k), 0.0);
            assert!(fe.w(ne, k) > 0.0, "tip deflection of mode {k}");
            if k > 0 {
                assert!(fe.omega[k] > fe.omega[k - 1]);
            }
            for l in 0..ne {
                let mkl: f64 = (0..=ne).map(|i| fe.mass[i] * fe.w(i, k) * fe.w(i, l)).sum();
                let target = if k == l { 1.0 } else { 0.0 };
                assert!((mkl - target).abs() < 1e-12, "WᵀMW[{k},{l}] = {mkl}");
            }
        }
        let total: f64 = fe.mass.iter().sum();
        assert!((total - (0.7 * 7.0 + 1.3)).abs() < 1e-12);
    }

    #[test]
    fn cantilever_fe_first_frequency_converges_to_the_closed_form() {
        // Exact: Ω₁ = (β₁L)² sqrt(EI/(μL⁴)) = 3.51601527 rad/s for EI = 1e4, μ = 1, L = 10.
        // The Hermite stiffness with lumped translational masses converges at O(h²): the
        // NumPy original gives Ω₁/Ω₁,exact − 1 = −4.567e-3, −1.146e-3, −2.867e-4 for 10, 20,
        // 40 elements (≈ −0.458/ne², always below).  So at 20 elements a tolerance of
        // 1.5e-3 covers the discretisation error with margin, and the error must fall by 4
        // (within 2 %) per halving of h.
        let exact = CANTILEVER_BETA1_L.powi(2) * (1e4_f64 / (1.0 * 10.0_f64.powi(4))).sqrt();
        let err = |ne: usize| cantilever_fe(10.0, ne, 1e4, 1.0, 0.0).unwrap().omega[0] / exact - 1.0;
        let (e10, e20, e40) = (err(10), err(20), err(40));
        assert!(e20 < 0.0 && e20.abs() < 1.5e-3, "20 elements: relative error {e20:e}");
        assert!((e10 / e20 - 4.0).abs() < 0.08 && (e20 / e40 - 4.0).abs() < 0.08, "{e10:e} {e20:e} {e40:e}");
        assert_close("err(20) vs numpy", e20, -0.0011457739670640565, 1e-6);
    }

    #[test]
    fn cantilever_fe_errors_name_the_argument() {
        assert_eq!(field_of(cantilever_fe(10.0, 0, 1.0, 1.0, 0.0).unwrap_err()), "n_elements");
        assert_eq!(field_of(cantilever_fe(-1.0, 4, 1.0, 1.0, 0.0).unwrap_err()), "length");
        assert_eq!(field_of(cantilever_fe(f64::NAN, 4, 1.0, 1.0, 0.0).unwrap_err()), "length");
        assert_eq!(field_of(cantilever_fe(10.0, 4, 0.0, 1.0, 0.0).unwrap_err()), "ei");
        assert_eq!(field_of(cantilever_fe(10.0, 4, 1.0, -1.0, 0.0).unwrap_err()), "mass_per_length");
        assert_eq!(field_of(cantilever_fe(10.0, 4, 1.0, 1.0, -0.1).unwrap_err()), "tip_mass");
        // Massless beam with a tip mass: the inner nodes have no mass.
        assert_eq!(field_of(cantilever_fe(10.0, 4, 1.0, 0.0, 1.0).unwrap_err()), "mass_per_length");
        // ... but one element carrying only a tip mass is a valid one-mode oscillator:
        // Ω² = 3 EI/(m L³).
        let one = cantilever_fe(2.0, 1, 12.0, 0.0, 3.0).unwrap();
        assert_close("one element", one.omega[0], (3.0 * 12.0 / (3.0 * 8.0_f64)).sqrt(), 1e-14);
    }

}

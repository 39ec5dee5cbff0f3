//! Example bodies: one builder each, for the Rust tests, the Python tests (through the
//! binding) and the benches.
//!
//! Two kinds of body live here, never mixed:
//!
//! * **Physical examples** ([`cantilever_beam`], [`boom_cross`], with the section
//!   properties of [`pipe_section`]): hub-fixed ("clamped at O") cantilever modes of the
//!   small Euler-Bernoulli finite-element model of [`crate::beam_fe`] ([`cantilever_fe`],
//!   re-exported here with its result [`CantileverModes`]), placed along the beams.
//! * **Synthetic test bodies** ([`skewed_cross`], [`cantilever_exact_mode`],
//!   [`rigid_axisymmetric`]): deterministic bodies with closed-form or deliberately
//!   asymmetric data for unit tests and benches.
//!
//! Units are SI throughout: m, kg, s, rad, N m², Pa.  Everything is in the body frame Oxyz,
//! relative to the reference point O (the hub).  Mode arrays follow [`BodyData`]: entry
//! `(node i, axis a, mode k)` sits at `(i * 3 + a) * n_modes + k`.  Nodal rotations follow
//! the FE convention of [`BodyData::rotations`]: for a deflection w along z,
//! θx = ∂w/∂y and θy = −∂w/∂x; in general a beam along unit e deflecting along unit b with
//! slope dw/ds rotates by (dw/ds) (e × b).

use crate::body::{BodyData, Connectivity, ModalBody};
use crate::error::{invalid_input as invalid, require, CoreError};

pub use crate::beam_fe::{cantilever_fe, pipe_section, CantileverModes, CANTILEVER_BETA1_L};

/// Rename the `field` of an input error (an argument forwarded under another name).
fn rename(err: CoreError, from: &str, to: &str) -> CoreError {
    match err {
        CoreError::InvalidInput { field, expected, got } if field == from => CoreError::InvalidInput { field: to.to_string(), expected, got },
        other => other,
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn unit(axis: usize) -> [f64; 3] {
    let mut e = [0.0; 3];
    e[axis] = 1.0;
    e
}

// ---------------------------------------------------------------------------------------
// Finite-element examples
// ---------------------------------------------------------------------------------------

/// Parameters of [`cantilever_beam`]; `Default` gives the values listed on each field.
#[derive(Clone, Debug, PartialEq)]
pub struct CantileverBeam {
    /// Beam length, m (default 10).
    pub length: f64,
    /// Number of beam elements (default 20).
    pub n_elements: usize,
    /// Bending stiffness, N m² (default 1e4).
    pub ei: f64,
    /// Mass per length, kg/m (default 1).
    pub mass_per_length: f64,
    /// Number of (lowest) bending modes kept, 1..=n_elements (default 3).
    pub n_modes: usize,
    /// Beam direction: 0 = x, 1 = y, 2 = z (default 0).
    pub axis: usize,
    /// Deflection direction, different from `axis` (default 2 = z).
    pub bending: usize,
    /// Point mass at the tip, kg (default 0).
    pub tip_mass: f64,
    /// Mass added at the root node (at O), kg (default 0).
    pub hub_mass: f64,
    /// Mass of each of the two rigid cross-piece masses, kg; 0 = no cross-piece (default 0).
    pub cross_mass: f64,
    /// Distance of the cross-piece masses from O, m (default 1).
    pub cross_half_width: f64,
}

impl Default for CantileverBeam {
    fn default() -> Self {
        CantileverBeam {
            length: 10.0,
            n_elements: 20,
            ei: 1.0e4,
            mass_per_length: 1.0,
            n_modes: 3,
            axis: 0,
            bending: 2,
            tip_mass: 0.0,
            hub_mass: 0.0,
            cross_mass: 0.0,
            cross_half_width: 1.0,
        }
    }
}

/// A uniform cantilever from the hub O along `axis`, bending along `bending`, with its
/// `n_modes` lowest hub-fixed bending modes from [`cantilever_fe`].
///
/// * Nodes: 0 = root (at O), 1..=n_elements at s_k e along the beam (n_elements = tip),
///   then, if `cross_mass > 0`, the two cross-piece nodes at ±`cross_half_width` (e × b)
///   (e the beam axis, b the bending direction).
/// * Masses: the lumped beam masses of [`cantilever_fe`] (tip mass included), plus
///   `hub_mass` at node 0, plus `cross_mass` at each cross-piece node, kg.
/// * Modes: w_k(s) b per unit q, mass-normalised; rotations (dw/ds)(e × b); frequencies
///   ascending, rad/s.  The cross-piece is rigidly attached to the hub: it does not move in
///   the hub-fixed modes and does not change the frequencies, but it makes the inertia
///   about the beam axis positive.
/// * Probes: "hub" (0), "root" (0), "tip" (n_elements).  Parents: each beam node its
///   predecessor (node 0 the root), the cross-piece nodes node 0.  Areas 0 (no pressure
///   surface); normals +z.
///
/// A bare beam (`hub_mass`, `cross_mass` zero — the defaults) has all its masses on one
/// line: its rigid inertia about the axis vanishes and [`ModalBody::new`] rejects it (an
/// error on `mass`).  Other errors name the parameter.
pub fn cantilever_beam(p: &CantileverBeam) -> Result<ModalBody, CoreError> {
    require(p.axis < 3, "axis", "0 (x), 1 (y) or 2 (z)", p.axis)?;
    require(p.bending < 3, "bending", "0 (x), 1 (y) or 2 (z)", p.bending)?;
    require(p.bending != p.axis, "bending", "a direction different from axis", p.bending)?;
    require(p.n_elements >= 1, "n_elements", "at least 1 element", p.n_elements)?;
    require(
        (1..=p.n_elements).contains(&p.n_modes),
        "n_modes",
        &format!("1 <= n_modes <= n_elements = {}", p.n_elements),
        p.n_modes,
    )?;
    require(p.hub_mass.is_finite() && p.hub_mass >= 0.0, "hub_mass", "a finite mass >= 0 kg", p.hub_mass)?;
    require(p.cross_mass.is_finite() && p.cross_mass >= 0.0, "cross_mass", "a finite mass >= 0 kg", p.cross_mass)?;
    if p.cross_mass > 0.0 {
        require(
            p.cross_half_width.is_finite() && p.cross_half_width > 0.0,
            "cross_half_width",
            "a finite distance > 0 m",
            p.cross_half_width,
        )?;
    }
    let fe = cantilever_fe(p.length, p.n_elements, p.ei, p.mass_per_length, p.tip_mass)?;
    let ne = p.n_elements;
    let n = p.n_modes;
    let nb = ne + 1;
    let e = unit(p.axis);
    let b = unit(p.bending);
    let rot_dir = cross(e, b); // rotation vector per unit slope dw/ds
    let mut nodes = Vec::with_capacity(nb + 2);
    let mut mass = fe.mass.clone();
    mass[0] += p.hub_mass;
    let mut modes = Vec::with_capacity((nb + 2) * 3 * n);
    let mut rots = Vec::with_capacity((nb + 2) * 3 * n);
    for i in 0..nb {
        nodes.push([fe.s[i] * e[0], fe.s[i] * e[1], fe.s[i] * e[2]]);
        for a in 0..3 {
            for k in 0..n {
                modes.push(fe.w(i, k) * b[a]);
                rots.push(fe.dw(i, k) * rot_dir[a]);
            }
        }
    }
    let mut parents: Vec<Option<usize>> = (0..nb).map(|i| i.checked_sub(1)).collect();
    if p.cross_mass > 0.0 {
        let c = cross(e, b);
        nodes.push([c[0] * p.cross_half_width, c[1] * p.cross_half_width, c[2] * p.cross_half_width]);
        nodes.push([-c[0] * p.cross_half_width, -c[1] * p.cross_half_width, -c[2] * p.cross_half_width]);
        mass.extend([p.cross_mass, p.cross_mass]);
        modes.extend(std::iter::repeat_n(0.0, 2 * 3 * n));
        rots.extend(std::iter::repeat_n(0.0, 2 * 3 * n));
        parents.extend([Some(0), Some(0)]);
    }
    let n_nodes = nodes.len();
    ModalBody::new(BodyData {
        nodes,
        connectivity: Some(Connectivity { beams: (1..nb).map(|i| [i - 1, i]).collect(), ..Default::default() }),
        mass,
        modes,
        omega: fe.omega[..n].to_vec(),
        rotations: Some(rots),
        area: Some(vec![0.0; n_nodes]),
        normals: Some(vec![[0.0, 0.0, 1.0]; n_nodes]),
        probes: vec![("hub".into(), 0), ("root".into(), 0), ("tip".into(), ne)],
        parents: Some(parents),
        normalize: false,
        orthonormalize: false,
        nonlinear: None,
    })
}

/// Parameters of [`boom_cross`]; `Default` gives the values listed on each field (the
/// paper's sail without its membranes).
#[derive(Clone, Debug, PartialEq)]
pub struct BoomCross {
    /// Length of each boom, m (default 106).
    pub boom_length: f64,
    /// Beam elements per boom (default 6).
    pub n_elements: usize,
    /// Out-of-plane bending stiffness of the booms, N m²; `None` = the pipe section
    /// (radius 0.229 m, wall 7.5 µm, E = 124 GPa: EI ≈ 3.51e4 N m²).
    pub ei: Option<f64>,
    /// Mass per length of the booms, kg/m; `None` = the pipe section (density 1908 kg/m³:
    /// μ ≈ 0.0206 kg/m).
    pub mass_per_length: Option<f64>,
    /// Point mass at each boom tip, kg (default 0.58).
    pub tip_mass: f64,
    /// Mass at the hub O, kg (default 54.84).
    pub hub_mass: f64,
    /// Payload mass at (0, 0, mast_length) on a rigid, massless mast, kg (default 228).
    pub payload_mass: f64,
    /// Mast length, m (default 2).
    pub mast_length: f64,
    /// Number of modes kept, lowest first, 0..=4 n_elements (8 n_elements with `in_plane`)
    /// (default 3).
    pub n_modes: usize,
    /// Also include in-plane bending (deflection along e_z × e_boom) (default false).
    pub in_plane: bool,
    /// In-plane bending stiffness, N m²; `None` = `ei`.
    pub ei_in_plane: Option<f64>,
    /// Notional pressure area carried by the free boom nodes, m²; `None` = 2 boom_length²
    /// (the square sail spanned by the tips).
    pub sail_area: Option<f64>,
}

impl Default for BoomCross {
    fn default() -> Self {
        BoomCross {
            boom_length: 106.0,
            n_elements: 6,
            ei: None,
            mass_per_length: None,
            tip_mass: 0.58,
            hub_mass: 54.84,
            payload_mass: 228.0,
            mast_length: 2.0,
            n_modes: 3,
            in_plane: false,
            ei_in_plane: None,
            sail_area: None,
        }
    }
}

/// The pipe section of the default booms of [`boom_cross`]: radius 0.229 m, wall 7.5 µm,
/// density 1908 kg/m³, E = 124 GPa; `(EI [N m²], μ [kg/m])`.
pub fn boom_pipe_section() -> (f64, f64) {
    pipe_section(0.229, 7.5e-6, 1908.0, 124e9)
}

/// Combinations of the four booms' identical cantilever modes (hub fixed, booms uncoupled):
/// umbrella, rocking about y (tips 1/3), rocking about x (tips 2/4), saddle.
fn boom_patterns() -> [[f64; 4]; 4] {
    let r = 1.0 / 2.0_f64.sqrt();
    [[0.5, 0.5, 0.5, 0.5], [r, 0.0, -r, 0.0], [0.0, r, 0.0, -r], [0.5, -0.5, 0.5, -0.5]]
}

const BOOM_DIRS: [[f64; 3]; 4] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];

/// Four cantilever booms along +x, +y, −x, −y from a hub, with a rigid mast and a payload:
/// a valid free body resembling the paper's sail without its membranes (with the defaults,
/// the paper's booms, tip plates, stowage and payload; first bending frequency ≈ 0.045 Hz).
///
/// * Nodes (N = 4 n_elements + 2): 0 = hub (at O); boom k (k = 1..4, direction d_k) nodes
///   1..=n_elements at s_j d_k, indices 1 + (k−1) ne … k ne (tip last); N−1 = payload at
///   (0, 0, `mast_length`).
/// * Masses: hub `hub_mass` + 4 × (half of the first element's mass); boom nodes the
///   lumped masses of [`cantilever_fe`] (`tip_mass` at each tip); payload `payload_mass`, kg.
/// * Modes: hub-fixed (hub and payload do not move).  The four booms are uncoupled, so
///   each cantilever frequency is 4-fold degenerate (8-fold with `in_plane` and equal
///   stiffnesses); for each cantilever mode j the modes are the symmetric combinations
///   c_k w_j(s) b_k with the patterns c = umbrella (½,½,½,½; all tips the same way),
///   rocking (1/√2, 0, −1/√2, 0), rocking (0, 1/√2, 0, −1/√2), saddle (½, −½, ½, −½), where
///   b_k = e_z out of plane and e_z × d_k in plane (the in-plane umbrella is the
///   rotation-like "swirl").  Rotations c_k (dw/ds)(d_k × b_k).  All candidates are sorted
///   by (frequency rounded to 1e-9 rad/s as `numpy.round` does, mode index j, family
///   out-of-plane before in-plane, pattern) and the first `n_modes` kept; mass-normalised.
/// * Areas: `sail_area` (default 2 boom_length²) shared equally by the booms and, along
///   each boom, in proportion to the tributary length of its free nodes (a full element
///   length, half at the tip), m²; hub and payload carry none.  Normals +z.
/// * Probes: "hub", "tip1".."tip4", "payload".  Parents: along each boom towards the hub;
///   payload → hub; hub the root.
///
/// Errors name the parameter (`boom_length`, `n_elements`, `ei`, `mass_per_length`,
/// `tip_mass`, `hub_mass`, `payload_mass`, `mast_length`, `n_modes`, `ei_in_plane`,
/// `sail_area`).
pub fn boom_cross(p: &BoomCross) -> Result<ModalBody, CoreError> {
    let families = boom_families(p)?;
    let ne = p.n_elements;
    let n_cols = families.len() * ne * 4;
    require(p.n_modes <= n_cols, "n_modes", &format!("0 <= n_modes <= {n_cols}"), p.n_modes)?;
    let frame = BoomFrame::new(p, &families[0]);
    let n_nodes = frame.nodes.len();
    let cols = boom_mode_order(&families, p.n_modes);
    let (modes, rots, omega) = boom_mode_shapes(&families, &cols, ne, n_nodes);
    let mut probes = vec![("hub".to_string(), 0), ("payload".to_string(), n_nodes - 1)];
    for k in 0..4 {
        probes.push((format!("tip{}", k + 1), (k + 1) * ne));
    }
    let BoomFrame { nodes, mass, parents, area } = frame;
    // Viewers draw the booms along the path tree and the rigid mast to the payload.
    let beams = (1..n_nodes).filter_map(|i| parents[i].map(|j| [j, i])).collect();
    ModalBody::new(BodyData {
        nodes,
        connectivity: Some(Connectivity { beams, ..Default::default() }),
        mass,
        modes,
        omega,
        rotations: Some(rots),
        area: Some(area),
        normals: Some(vec![[0.0, 0.0, 1.0]; n_nodes]),
        probes,
        parents: Some(parents),
        normalize: false,
        orthonormalize: false,
        nonlinear: None,
    })
}

/// The checked parameters of [`boom_cross`] and its cantilever modes: out of plane, then
/// (with `in_plane`) in plane.
fn boom_families(p: &BoomCross) -> Result<Vec<CantileverModes>, CoreError> {
    let (pipe_ei, pipe_mu) = boom_pipe_section();
    let ei = p.ei.unwrap_or(pipe_ei);
    let mu = p.mass_per_length.unwrap_or(pipe_mu);
    let ei_ip = p.ei_in_plane.unwrap_or(ei);
    let (ne, l) = (p.n_elements, p.boom_length);
    if let (true, Some(v)) = (p.in_plane, p.ei_in_plane) {
        require(v.is_finite() && v > 0.0, "ei_in_plane", "a finite bending stiffness > 0 N m^2", v)?;
    }
    require(p.hub_mass.is_finite() && p.hub_mass >= 0.0, "hub_mass", "a finite mass >= 0 kg", p.hub_mass)?;
    require(p.payload_mass.is_finite() && p.payload_mass >= 0.0, "payload_mass", "a finite mass >= 0 kg", p.payload_mass)?;
    require(p.mast_length.is_finite() && p.mast_length >= 0.0, "mast_length", "a finite length >= 0 m", p.mast_length)?;
    if let Some(a) = p.sail_area {
        require(a.is_finite() && a >= 0.0, "sail_area", "a finite area >= 0 m^2", a)?;
    }
    let out = cantilever_fe(l, ne, ei, mu, p.tip_mass).map_err(|e| rename(e, "length", "boom_length"))?;
    let mut families = vec![out];
    if p.in_plane {
        families.push(cantilever_fe(l, ne, ei_ip, mu, p.tip_mass).map_err(|e| rename(e, "length", "boom_length"))?);
    }
    Ok(families)
}

/// The nodes of [`boom_cross`] (N = 4 n_elements + 2) and what does not depend on the
/// modes: positions (m), lumped masses (kg), the path tree, pressure areas (m²).
struct BoomFrame {
    nodes: Vec<[f64; 3]>,
    mass: Vec<f64>,
    parents: Vec<Option<usize>>,
    area: Vec<f64>,
}

impl BoomFrame {
    /// The hub, the four booms of the cantilever `fe` and the payload.
    fn new(p: &BoomCross, fe: &CantileverModes) -> BoomFrame {
        let (ne, l) = (p.n_elements, p.boom_length);
        let n_nodes = 4 * ne + 2;
        let mut nodes = vec![[0.0; 3]; n_nodes];
        let mut mass = vec![0.0; n_nodes];
        let mut parents: Vec<Option<usize>> = vec![None; n_nodes];
        let mut area = vec![0.0; n_nodes];
        mass[0] = p.hub_mass + 4.0 * fe.mass[0];
        let mut trib = vec![l / ne as f64; ne];
        trib[ne - 1] *= 0.5;
        let trib_sum: f64 = trib.iter().sum();
        let total_area = p.sail_area.unwrap_or(2.0 * l.powf(2.0));
        for (k, d) in BOOM_DIRS.iter().enumerate() {
            for (j, t) in trib.iter().enumerate() {
                let i = 1 + k * ne + j;
                let s = fe.s[j + 1];
                nodes[i] = [s * d[0], s * d[1], s * d[2]];
                mass[i] = fe.mass[j + 1];
                parents[i] = Some(if j == 0 { 0 } else { i - 1 });
                area[i] = total_area / 4.0 * t / trib_sum;
            }
        }
        nodes[n_nodes - 1] = [0.0, 0.0, p.mast_length];
        mass[n_nodes - 1] = p.payload_mass;
        parents[n_nodes - 1] = Some(0);
        BoomFrame { nodes, mass, parents, area }
    }
}

/// The first `n_modes` candidates (Ω, family, mode j, pattern), sorted as numpy does in the
/// reference: key (round(Ω, 9), j, family, pattern), the rounding being numpy's
/// rint(Ω·1e9)/1e9.
fn boom_mode_order(families: &[CantileverModes], n_modes: usize) -> Vec<(f64, usize, usize, usize)> {
    let round9 = |x: f64| (x * 1e9).round_ties_even() / 1e9;
    let mut cols: Vec<(f64, usize, usize, usize)> = Vec::with_capacity(families.len() * families[0].n_elements() * 4);
    for (fam, f) in families.iter().enumerate() {
        for j in 0..f.n_elements() {
            for pat in 0..4 {
                cols.push((f.omega[j], fam, j, pat));
            }
        }
    }
    cols.sort_by(|a, b| {
        round9(a.0).total_cmp(&round9(b.0)).then(a.2.cmp(&b.2)).then(a.1.cmp(&b.1)).then(a.3.cmp(&b.3))
    });
    cols.truncate(n_modes);
    cols
}

/// Modes and rotations ([`BodyData`] layout, `n_nodes` × 3 × cols) and frequencies of the
/// chosen candidates `cols`: pattern c_k of the cantilever mode j on boom k, deflecting
/// along b_k (e_z for the out-of-plane family, e_z × d_k in plane), rotating about d_k × b_k.
fn boom_mode_shapes(families: &[CantileverModes], cols: &[(f64, usize, usize, usize)], ne: usize, n_nodes: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = cols.len();
    let patterns = boom_patterns();
    let ez = [0.0, 0.0, 1.0];
    let mut modes = vec![0.0; n_nodes * 3 * n];
    let mut rots = vec![0.0; n_nodes * 3 * n];
    let mut omega = Vec::with_capacity(n);
    for (c, &(om, fam, j, pat)) in cols.iter().enumerate() {
        omega.push(om);
        let f = &families[fam];
        for (k, &e) in BOOM_DIRS.iter().enumerate() {
            let b = if fam == 0 { ez } else { cross(ez, e) };
            let r = cross(e, b);
            let ck = patterns[pat][k];
            for jj in 0..ne {
                let i = 1 + k * ne + jj;
                let (w, dw) = (ck * f.w(jj + 1, j), ck * f.dw(jj + 1, j));
                for a in 0..3 {
                    modes[(i * 3 + a) * n + c] = w * b[a];
                    rots[(i * 3 + a) * n + c] = dw * r[a];
                }
            }
        }
    }
    (modes, rots, omega)
}

// ---------------------------------------------------------------------------------------
// Synthetic test bodies
// ---------------------------------------------------------------------------------------

/// A synthetic four-boom cross for tests and benches where no term may vanish by symmetry
/// (formerly `fixtures::boom_cross`).  Not a physical FE model: the modes are made-up
/// smooth shapes, the frequencies arbitrary.
///
/// * Nodes (N = 2 + 4 `per_boom`): 0 = hub at O, 1 = payload at (0, 0, 2) m; then boom b
///   (b = 0..4 along +x, +y, −x, −y) nodes j = 1..=per_boom at s = `length` j/per_boom:
///   each boom rises out of the plane (a shallow cone: 0.05 s for ±x, 0.02 s for ±y), the
///   +y boom leans −0.1 s along x, the −x boom runs 0.5 m off the axis (y = +0.5 m).
/// * Masses: hub 50 kg, payload 200 kg, boom nodes 0.5 kg, tips 1 kg.
/// * Modes (`n_modes`): candidate shapes bend boom b by c_kb (1 − cos(κ_k s/L)) out of
///   plane, plus an in-plane component for odd k, hub and payload fixed, made
///   mass-orthonormal by modified Gram-Schmidt with the lumped masses; rotations are the
///   slopes of the candidates carried through the same Gram-Schmidt.  Ω_k = 0.05 (k + 1)
///   rad/s.
/// * Areas 1 m² per boom node (0 at hub and payload), normals +z (default), parents the
///   nearest-node tree of [`default_parents`](crate::body::default_parents), given
///   explicitly: the tree is part of this synthetic body's definition, not a guess
///   ([`ModalBody::parents_guess`] is `None`).  Probes: "hub", "tip1".."tip4".
pub fn skewed_cross(n_modes: usize, per_boom: usize, length: f64) -> ModalBody {
    try_skewed_cross(n_modes, per_boom, length).expect("the fixture body is valid")
}

/// [`skewed_cross`] with its arguments checked: `per_boom` ≥ 1, `length` finite and > 0,
/// the body's memory within [`crate::limits::MAX_BYTES`], and `n_modes` no more than the
/// synthetic shapes span (beyond about 4 per_boom + 4 they become linearly dependent: the
/// error names the largest count that works).
pub fn try_skewed_cross(n_modes: usize, per_boom: usize, length: f64) -> Result<ModalBody, CoreError> {
    require(per_boom >= 1, "per_boom", "at least 1 node per boom", per_boom)?;
    require(length.is_finite() && length > 0.0, "length", "a finite length > 0 m", length)?;
    let n_nodes64 = 4u64.saturating_mul(per_boom as u64).saturating_add(2);
    // modes + rotations (3 n_modes each) and the node data, about three copies in all
    // (build, ModalBody, its integrals).
    let bytes = crate::limits::f64_bytes(n_nodes64, 6u64.saturating_mul(n_modes as u64).saturating_add(8)).saturating_mul(3);
    let field = if (n_modes as u64) > n_nodes64 { "n_modes" } else { "per_boom" };
    crate::limits::check_bytes(field, format!("{n_nodes64} nodes x {n_modes} modes"), bytes)?;
    let (nodes, mass, probes) = skewed_cross_nodes(per_boom, length);
    let n_nodes = nodes.len();
    let mut modes = vec![0.0; n_nodes * 3 * n_modes];
    let mut rots = vec![0.0; n_nodes * 3 * n_modes];
    for k in 0..n_modes {
        for i in 0..n_nodes {
            let (u, th) = skewed_cross_shape(k, i, per_boom, length);
            for a in 0..3 {
                modes[(i * 3 + a) * n_modes + k] = u[a];
                rots[(i * 3 + a) * n_modes + k] = th[a];
            }
        }
    }
    mass_gram_schmidt(&mass, &mut modes, &mut rots, n_modes).map_err(|k| {
        invalid(
            "n_modes",
            format!("at most {k} modes for per_boom = {per_boom} (the synthetic shapes beyond are linearly dependent)"),
            n_modes.to_string(),
        )
    })?;
    let omega = (0..n_modes).map(|k| 0.05 * (1.0 + k as f64)).collect();
    let area = (0..n_nodes).map(|i| if i < 2 { 0.0 } else { 1.0 }).collect();
    let tree = crate::body::default_parents(&nodes.iter().map(|p| nalgebra::Vector3::from(*p)).collect::<Vec<_>>(), Some(0));
    ModalBody::new(BodyData {
        nodes,
        mass,
        modes,
        omega,
        rotations: Some(rots),
        area: Some(area),
        probes,
        parents: Some(tree),
        ..Default::default()
    })
    .map_err(|e| rename(e, "modes", "n_modes"))
}

/// The boom directions of [`skewed_cross`] in the plane: +x, +y, −x, −y.
const SKEWED_DIRS: [[f64; 2]; 4] = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];

/// The nodes (m), masses (kg) and probes of [`skewed_cross`]: hub, payload, then the booms.
fn skewed_cross_nodes(per_boom: usize, length: f64) -> (Vec<[f64; 3]>, Vec<f64>, Vec<(String, usize)>) {
    let mut nodes = vec![[0.0, 0.0, 0.0], [0.0, 0.0, 2.0]];
    let mut mass = vec![50.0, 200.0];
    let mut probes = vec![("hub".to_string(), 0)];
    for (b, d) in SKEWED_DIRS.iter().enumerate() {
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
    (nodes, mass, probes)
}

/// The candidate shape k of [`skewed_cross`] at node i: (translation, rotation) per unit q.
/// It bends boom b by c_kb (1 − cos(κ_k s/L)) out of plane, plus an in-plane component for
/// k odd; the payload and hub stay fixed.
fn skewed_cross_shape(k: usize, i: usize, per_boom: usize, length: f64) -> ([f64; 3], [f64; 3]) {
    if i < 2 {
        return ([0.0; 3], [0.0; 3]);
    }
    let b = (i - 2) / per_boom;
    let j = (i - 2) % per_boom + 1;
    let xi = j as f64 / per_boom as f64;
    let d = SKEWED_DIRS[b];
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
}

/// Modified Gram-Schmidt of the `n_modes` columns of `modes` (n_nodes × 3 × n_modes) in the
/// lumped-mass inner product, the same combinations applied to `rots`.  `Err(k)`: column k
/// is (numerically) dependent on the ones before it.
fn mass_gram_schmidt(mass: &[f64], modes: &mut [f64], rots: &mut [f64], n_modes: usize) -> Result<(), usize> {
    let n_nodes = mass.len();
    let dot = |m: &[f64], k: usize, l: usize| -> f64 {
        (0..n_nodes).map(|i| mass[i] * (0..3).map(|a| m[(i * 3 + a) * n_modes + k] * m[(i * 3 + a) * n_modes + l]).sum::<f64>()).sum()
    };
    for k in 0..n_modes {
        let norm0 = dot(modes, k, k).sqrt();
        for l in 0..k {
            let c = dot(modes, k, l);
            for idx in 0..n_nodes * 3 {
                modes[idx * n_modes + k] -= c * modes[idx * n_modes + l];
                rots[idx * n_modes + k] -= c * rots[idx * n_modes + l];
            }
        }
        let norm = dot(modes, k, k).sqrt();
        if !(norm > 1e-6 * norm0) {
            return Err(k);
        }
        for idx in 0..n_nodes * 3 {
            modes[idx * n_modes + k] /= norm;
            rots[idx * n_modes + k] /= norm;
        }
    }
    Ok(())
}

/// The (unnormalised) exact first bending mode of a uniform clamped-free beam of `length`
/// m: φ(x) = cosh βx − cos βx − σ (sinh βx − sin βx), β = β₁L/L,
/// σ = (cosh β₁L + cos β₁L)/(sinh β₁L + sin β₁L); φ(0) = 0, φ(L) ≈ 2 (dimensionless).
pub fn cantilever_exact_shape(length: f64) -> impl Fn(f64) -> f64 {
    let bl = CANTILEVER_BETA1_L;
    let beta = bl / length;
    let sigma = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    move |x: f64| {
        let b = beta * x;
        (b.cosh() - b.cos()) - sigma * (b.sinh() - b.sin())
    }
}

/// The slope dφ/dx of [`cantilever_exact_shape`], 1/m.
pub fn cantilever_exact_slope(length: f64) -> impl Fn(f64) -> f64 {
    let bl = CANTILEVER_BETA1_L;
    let beta = bl / length;
    let sigma = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    move |x: f64| {
        let b = beta * x;
        beta * ((b.sinh() + b.sin()) - sigma * (b.cosh() - b.cos()))
    }
}

/// A uniform cantilever with its exact first bending mode (formerly `fixtures::cantilever`).
///
/// * Nodes: `nodes` equally spaced lumped nodes along +x from the root at O to the tip at
///   x = `length` m (indices 0..nodes), then two root masses at (0, −1, 0) and (0, +1, 0) m
///   that do not move (a bare beam has its masses on one line and no rigid inertia about
///   its axis).
/// * Masses: 2 kg/m lumped, μ dx inside and μ dx/2 at both ends; the root masses 5 kg each.
/// * Mode: one mode, [`cantilever_exact_shape`] sampled at the nodes along `bending_axis`
///   (1 = y, 2 = z), scaled to unit modal mass (`normalize`); rotations θz = ∂v/∂x for
///   bending along y, θy = −∂w/∂x along z; frequency `omega` rad/s (given, not computed).
/// * Probes "hub" (0), "tip" (nodes − 1); parents along the beam, root masses → node 0;
///   no areas.
pub fn cantilever_exact_mode(nodes: usize, length: f64, omega: f64, bending_axis: usize) -> ModalBody {
    let mu = 2.0;
    let shape = cantilever_exact_shape(length);
    let slope = cantilever_exact_slope(length);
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
        orthonormalize: false,
        ..Default::default()
    })
    .expect("the cantilever fixture is valid")
}

/// A rigid body (no modes) with total mass `mass` kg and principal moments (i_t, i_t, i_a)
/// kg m² about O, its centre of mass.
///
/// Nodes: O and the six points ±x̂, ±ŷ, ±ẑ at 1 m.  Masses: i_a/4 at ±x̂ and ±ŷ,
/// (2 i_t − i_a)/4 at ±ẑ, the rest at O.  No modes, probes, areas.  Panics unless
/// i_a < 2 i_t and the masses add up (`mass` ≥ i_t + i_a/2).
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

#[cfg(test)]
mod tests {
    use super::*;

    /// |a − b| ≤ tol · |b| (or ≤ tol when b = 0).
    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(if b == 0.0 { 1.0 } else { 0.0 })
    }

    fn assert_close(what: &str, a: f64, b: f64, tol: f64) {
        assert!(close(a, b, tol), "{what}: {a:e} vs {b:e} (rel {:e})", (a - b).abs() / b.abs());
    }

    /// Φᵀ M Φ = I to `tol`.
    fn assert_mass_normalised(body: &ModalBody, tol: f64) {
        let n = body.n_modes();
        let mf = body.modal_mass();
        for k in 0..n {
            for l in 0..n {
                let target = if k == l { 1.0 } else { 0.0 };
                assert!((mf[k * n + l] - target).abs() < tol, "M_f[{k},{l}] = {}", mf[k * n + l]);
            }
        }
    }

    fn field_of(err: CoreError) -> String {
        match err {
            CoreError::InvalidInput { field, .. } => field,
            other => panic!("not an input error: {other}"),
        }
    }

    // Reference values printed by the NumPy original (python/sailcore/examples.py, numpy
    // 2.4.6, LAPACK eigh) with repr(); the ports must agree to 1e-10 relative.
    const REF_TOL: f64 = 1e-10;

    #[test]
    fn examples_pipe_section_matches_numpy() {
        let (ei, mu) = boom_pipe_section();
        assert_close("EI", ei, 35086.437006079796, 1e-15);
        assert_close("mu", mu, 0.020589935419774434, 1e-15);
    }

    #[test]
    fn examples_cantilever_beam_matches_numpy() {
        // numpy: cantilever_beam(cross_mass=3.0, hub_mass=2.0, tip_mass=0.5, axis='y',
        // bending='x'): e × b = y × x = −z.
        let p = CantileverBeam { cross_mass: 3.0, hub_mass: 2.0, tip_mass: 0.5, axis: 1, bending: 0, ..Default::default() };
        let body = cantilever_beam(&p).unwrap();
        assert_eq!(body.n_nodes(), 23);
        assert_eq!(body.n_modes(), 3);
        assert_eq!(body.node(20), nalgebra::Vector3::new(0.0, 10.0, 0.0));
        assert_eq!(body.node(21), nalgebra::Vector3::new(0.0, 0.0, -1.0));
        assert_eq!(body.node(22), nalgebra::Vector3::new(0.0, 0.0, 1.0));
        for (i, m) in [(0, 2.25), (1, 0.5), (20, 0.75), (21, 3.0), (22, 3.0)] {
            assert_eq!(body.mass()[i], m, "mass of node {i}");
        }
        let w_tip = [0.5793188486213399, 0.49426500030301257, 0.4292875589854397];
        let s_tip = [0.08103339762070348, 0.28127606855002274, 0.45682523557041566];
        let om = [3.205153765768371, 20.305489681059697, 57.314601660769334];
        for k in 0..3 {
            let (u, th) = (body.mode(20, k), body.rotation(20, k));
            assert_close("tip x", u.x, w_tip[k], REF_TOL);
            assert_eq!((u.y, u.z), (0.0, 0.0));
            assert_close("tip θz", th.z, -s_tip[k], REF_TOL);
            assert_eq!((th.x, th.y), (0.0, 0.0));
            assert_close("omega", body.omega()[k], om[k], REF_TOL);
            assert_eq!(body.mode(21, k), nalgebra::Vector3::zeros());
        }
        let mut parents: Vec<Option<usize>> = (0..21).map(|i: usize| i.checked_sub(1)).collect();
        parents.extend([Some(0), Some(0)]);
        assert_eq!(body.parents(), &parents[..]);
        assert_eq!((body.probe("hub"), body.probe("root"), body.probe("tip")), (Some(0), Some(0), Some(20)));
        assert!(body.area().iter().all(|&a| a == 0.0));
        assert_mass_normalised(&body, 1e-12);
    }

    #[test]
    fn examples_cantilever_beam_default_is_a_bare_beam_and_errors_name_the_parameter() {
        // All masses on one line: a valid body, refused only for free rigid motion.
        let bare = cantilever_beam(&CantileverBeam::default()).unwrap();
        assert_eq!(field_of(bare.check_free_rigid_inertia().unwrap_err()), "mass");
        let ok = CantileverBeam { cross_mass: 1.0, ..Default::default() };
        let body = cantilever_beam(&ok).unwrap();
        // Default: beam along x bending along z, θ = (dw/ds)(x × z) = −(dw/ds) ŷ.
        assert!(body.mode(20, 0).z > 0.0 && body.rotation(20, 0).y < 0.0);
        assert_eq!(body.node(21), nalgebra::Vector3::new(0.0, -1.0, 0.0));
        let total = body.mass_properties().total_mass;
        assert!((total - 12.0).abs() < 1e-12);
        for (p, field) in [
            (CantileverBeam { axis: 3, ..ok.clone() }, "axis"),
            (CantileverBeam { bending: 0, ..ok.clone() }, "bending"),
            (CantileverBeam { n_modes: 0, ..ok.clone() }, "n_modes"),
            (CantileverBeam { n_modes: 21, ..ok.clone() }, "n_modes"),
            (CantileverBeam { n_elements: 0, ..ok.clone() }, "n_elements"),
            (CantileverBeam { ei: -1.0, ..ok.clone() }, "ei"),
            (CantileverBeam { length: 0.0, ..ok.clone() }, "length"),
            (CantileverBeam { hub_mass: -1.0, ..ok.clone() }, "hub_mass"),
            (CantileverBeam { cross_mass: -1.0, ..ok.clone() }, "cross_mass"),
            (CantileverBeam { cross_half_width: 0.0, ..ok.clone() }, "cross_half_width"),
        ] {
            assert_eq!(field_of(cantilever_beam(&p).unwrap_err()), field, "{p:?}");
        }
    }

    #[test]
    fn examples_boom_cross_matches_numpy() {
        // numpy: d = boom_cross(n_modes=5)
        let body = boom_cross(&BoomCross { n_modes: 5, ..Default::default() }).unwrap();
        let om1 = 0.2814007634396132;
        for (k, om) in [om1, om1, om1, om1, 2.0351280479292866].into_iter().enumerate() {
            assert_close("omega", body.omega()[k], om, REF_TOL);
        }
        // The four degenerate frequencies come from one eigenvalue: bit-identical.
        assert!(body.omega()[..4].iter().all(|&w| w == body.omega()[0]));
        let u = body.mode(6, 0);
        assert_eq!((u.x, u.y), (0.0, 0.0));
        assert_close("modes[6, z, 0]", u.z, 0.47189155750383527, REF_TOL);
        assert_close("mass[0]", body.mass()[0], 55.5675110514987, 1e-14);
        assert_close("mass[1]", body.mass()[1], 0.3637555257493484, 1e-14);
        assert_close("mass[2]", body.mass()[2], 0.3637555257493484, 1e-14);
        for i in 1..6 {
            assert_close("area", body.area()[i], 1021.4545454545455, 1e-14);
        }
        assert_close("area tip", body.area()[6], 510.72727272727275, 1e-14);
        // Rotations at tip1 (out of plane along +x: θ = (dw/ds)(x × z) = −(dw/ds) ŷ).
        for (k, ty) in [-0.006438528914917416, -0.009105454913207536, 0.0, -0.006438528914917416, -0.023512714763331718]
            .into_iter()
            .enumerate()
        {
            let th = body.rotation(6, k);
            assert_eq!((th.x, th.z), (0.0, 0.0));
            assert_close("rotations[6, y, k]", th.y, ty, REF_TOL);
        }
        // Rocking about y (mode 1): tips 1 and 3 opposite, 2 and 4 still.
        for (i, z) in [(6, 0.667355440591287), (12, 0.0), (18, -0.667355440591287), (24, 0.0)] {
            assert_close("modes[tip, z, 1]", body.mode(i, 1).z, z, REF_TOL);
        }
        assert_mass_normalised(&body, 1e-12);
    }

    #[test]
    fn examples_boom_cross_in_plane_matches_numpy() {
        // numpy: boom_cross(n_modes=12, in_plane=True, EI_in_plane=2.0e4): the softer
        // in-plane family comes first.
        let p = BoomCross { n_modes: 12, in_plane: true, ei_in_plane: Some(2.0e4), ..Default::default() };
        let body = boom_cross(&p).unwrap();
        let om = [0.21245679957983754, 0.2814007634396132, 1.5365160581413908];
        let tip: [[f64; 3]; 12] = [
            [0.0, 0.47189155750383655, 0.0],
            [0.0, 0.6673554405912888, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.47189155750383655, 0.0],
            [0.0, 0.0, 0.47189155750383527],
            [0.0, 0.0, 0.667355440591287],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.47189155750383527],
            [0.0, 0.25629975320553366, 0.0],
            [0.0, 0.3624625870161428, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.25629975320553366, 0.0],
        ];
        let rot: [[f64; 3]; 12] = [
            [0.0, 0.0, 0.006438528914917528],
            [0.0, 0.0, 0.009105454913207694],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.006438528914917528],
            [0.0, -0.006438528914917416, 0.0],
            [0.0, -0.009105454913207536, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, -0.006438528914917416, 0.0],
            [0.0, 0.0, 0.023512714763331673],
            [0.0, 0.0, 0.033252000106513746],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.023512714763331673],
        ];
        for k in 0..12 {
            assert_close("omega", body.omega()[k], om[k / 4], REF_TOL);
            let (u, th) = (body.mode(6, k), body.rotation(6, k));
            for a in 0..3 {
                assert_close("modes[6, a, k]", u[a], tip[k][a], REF_TOL);
                assert_close("rotations[6, a, k]", th[a], rot[k][a], REF_TOL);
            }
        }
        assert_mass_normalised(&body, 1e-12);
    }

    #[test]
    fn examples_boom_cross_structure() {
        let p = BoomCross::default();
        let body = boom_cross(&p).unwrap();
        let (_, mu) = boom_pipe_section();
        let ne = 6;
        assert_eq!(body.n_nodes(), 4 * ne + 2);
        assert_eq!(body.n_modes(), 3);
        // Total mass = 4 (μ L + tip) + hub + payload.
        let total = body.mass_properties().total_mass;
        assert_close("total mass", total, 4.0 * (mu * 106.0 + 0.58) + 54.84 + 228.0, 1e-13);
        // Areas add up to the notional sail 2 L², on the free boom nodes only.
        let area: f64 = body.area().iter().sum();
        assert_close("total area", area, 2.0 * 106.0 * 106.0, 1e-13);
        assert_eq!((body.area()[0], body.area()[4 * ne + 1]), (0.0, 0.0));
        // Probes, parents, geometry.
        assert_eq!(body.probe("hub"), Some(0));
        assert_eq!(body.probe("payload"), Some(4 * ne + 1));
        for k in 0..4 {
            let tip = body.probe(&format!("tip{}", k + 1)).unwrap();
            assert_eq!(tip, (k + 1) * ne);
            assert!((body.node(tip).norm() - 106.0).abs() < 1e-12);
            assert_eq!(body.parents()[1 + k * ne], Some(0));
            assert_eq!(body.parents()[tip], Some(tip - 1));
        }
        assert_eq!(body.parents()[0], None);
        assert_eq!(body.parents()[4 * ne + 1], Some(0));
        assert_eq!(body.node(4 * ne + 1), nalgebra::Vector3::new(0.0, 0.0, 2.0));
        // Umbrella (mode 0): all four tips the same, positive, along +z; hub and payload
        // still.  Saddle (mode 3): tips 1, 3 up, 2, 4 down.
        let tips: Vec<usize> = (1..=4).map(|k| k * ne).collect();
        let z0 = body.mode(tips[0], 0).z;
        assert!(z0 > 0.0);
        for &t in &tips {
            assert_eq!(body.mode(t, 0), nalgebra::Vector3::new(0.0, 0.0, z0));
        }
        let p4 = boom_cross(&BoomCross { n_modes: 4, ..p.clone() }).unwrap();
        let zs: Vec<f64> = tips.iter().map(|&t| p4.mode(t, 3).z).collect();
        assert!(zs[0] > 0.0 && zs[0] == zs[2] && zs[1] == -zs[0] && zs[3] == -zs[0], "{zs:?}");
        for k in 0..3 {
            assert_eq!(body.mode(0, k), nalgebra::Vector3::zeros());
            assert_eq!(body.mode(4 * ne + 1, k), nalgebra::Vector3::zeros());
        }
        assert_mass_normalised(&body, 1e-12);
        // The first 8 boom-cross frequencies are the first cantilever frequency with the tip
        // plates.
        let fe = cantilever_fe(106.0, ne, boom_pipe_section().0, mu, 0.58).unwrap();
        assert_eq!(body.omega()[0], fe.omega[0]);
    }

    #[test]
    fn examples_boom_cross_in_plane_ordering_with_equal_stiffness() {
        // Equal stiffness: each frequency 8-fold; sorted by (Ω, j, family, pattern), so for
        // each cantilever mode the 4 out-of-plane patterns come before the 4 in-plane ones.
        let ne = 6;
        let body = boom_cross(&BoomCross { in_plane: true, n_modes: 8 * ne, ..Default::default() }).unwrap();
        assert_mass_normalised(&body, 1e-12);
        let t1 = ne; // tip1 on +x: in-plane deflection along e_z × x̂ = ŷ
        for j in 0..ne {
            for c in 0..8 {
                let k = 8 * j + c;
                assert_eq!(body.omega()[k], body.omega()[8 * j]);
                let u = body.mode(t1, k);
                if c < 4 {
                    assert_eq!(u.y, 0.0, "mode {k} should be out of plane");
                } else {
                    assert_eq!(u.z, 0.0, "mode {k} should be in plane");
                    assert_eq!(u.x, 0.0);
                }
            }
            if j > 0 {
                assert!(body.omega()[8 * j] > body.omega()[8 * j - 1]);
            }
        }
        // In-plane umbrella = swirl: every tip moves by the same amount along e_z × d_k,
        // with rotation (dw/ds) e_z.
        let k = 4;
        let w = body.mode(t1, k).y;
        assert!(w > 0.0);
        for (b, d) in BOOM_DIRS.iter().enumerate() {
            let u = body.mode((b + 1) * ne, k);
            let expect = cross([0.0, 0.0, 1.0], *d);
            for a in 0..3 {
                assert_eq!(u[a], w * expect[a]);
            }
            let th = body.rotation((b + 1) * ne, k);
            assert!(th.x == 0.0 && th.y == 0.0 && th.z == body.rotation(t1, k).z && th.z > 0.0);
        }
        assert_eq!(field_of(boom_cross(&BoomCross { in_plane: true, n_modes: 8 * ne + 1, ..Default::default() }).unwrap_err()), "n_modes");
        // n_modes = 0 is a rigid body.
        assert_eq!(boom_cross(&BoomCross { n_modes: 0, ..Default::default() }).unwrap().n_modes(), 0);
    }

    #[test]
    fn examples_sizes_that_would_not_fit_and_dependent_shapes_are_input_errors_not_aborts_or_panics() {
        // issue 21: these aborted the process (allocation) or panicked (the fixture's expect).
        assert_eq!(field_of(cantilever_fe(10.0, 30_000, 1.0, 1.0, 0.0).unwrap_err()), "n_elements");
        let big = BoomCross { n_elements: 100_000, ..Default::default() };
        let e = boom_cross(&big).unwrap_err();
        assert!(e.to_string().contains("too large") && e.to_string().contains("GB"), "{e}");
        assert_eq!(field_of(try_skewed_cross(3, 1_000_000, 30.0).unwrap_err()), "per_boom");
        assert_eq!(field_of(try_skewed_cross(1000, 8, 30.0).unwrap_err()), "n_modes");
        assert_eq!(field_of(try_skewed_cross(3, 0, 30.0).unwrap_err()), "per_boom");
        assert_eq!(try_skewed_cross(12, 8, 30.0).unwrap().n_modes(), 12);
        assert_eq!(field_of(boom_cross(&BoomCross { mast_length: -1.0, ..Default::default() }).unwrap_err()), "mast_length");
    }

    #[test]
    fn examples_boom_cross_errors_name_the_parameter() {
        let d = BoomCross::default();
        for (p, field) in [
            (BoomCross { n_modes: 25, ..d.clone() }, "n_modes"),
            (BoomCross { boom_length: 0.0, ..d.clone() }, "boom_length"),
            (BoomCross { n_elements: 0, ..d.clone() }, "n_elements"),
            (BoomCross { ei: Some(0.0), ..d.clone() }, "ei"),
            (BoomCross { mass_per_length: Some(-1.0), ..d.clone() }, "mass_per_length"),
            (BoomCross { tip_mass: -1.0, ..d.clone() }, "tip_mass"),
            (BoomCross { hub_mass: f64::NAN, ..d.clone() }, "hub_mass"),
            (BoomCross { payload_mass: -1.0, ..d.clone() }, "payload_mass"),
            (BoomCross { mast_length: f64::INFINITY, ..d.clone() }, "mast_length"),
            (BoomCross { in_plane: true, ei_in_plane: Some(-1.0), ..d.clone() }, "ei_in_plane"),
            (BoomCross { sail_area: Some(-1.0), ..d.clone() }, "sail_area"),
        ] {
            assert_eq!(field_of(boom_cross(&p).unwrap_err()), field, "{p:?}");
        }
        let custom = boom_cross(&BoomCross { sail_area: Some(40.0), ..d }).unwrap();
        assert_close("sail area", custom.area().iter().sum::<f64>(), 40.0, 1e-14);
    }

    #[test]
    fn examples_cantilever_exact_mode_matches_the_integrals_test_copy() {
        // The body integrals.rs `mod tests` builds inline (same nodes, masses, z-mode; no
        // rotations, no probes), with its own way of computing σ from β L.
        let nodes: usize = 41;
        let len: f64 = 10.0;
        let mu = 2.0;
        let beta = 1.875_104_068_711_961 / len;
        let sigma = ((beta * len).cosh() + (beta * len).cos()) / ((beta * len).sinh() + (beta * len).sin());
        let copy_shape = |x: f64| {
            let b = beta * x;
            (b.cosh() - b.cos()) - sigma * (b.sinh() - b.sin())
        };
        let dx = len / (nodes - 1) as f64;
        let (mut pos, mut mass, mut modes) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..nodes {
            let x = i as f64 * dx;
            pos.push([x, 0.0, 0.0]);
            mass.push(mu * dx * if i == 0 || i == nodes - 1 { 0.5 } else { 1.0 });
            modes.extend([0.0, 0.0, copy_shape(x)]);
        }
        for y in [-1.0, 1.0] {
            pos.push([0.0, y, 0.0]);
            mass.push(5.0);
            modes.extend([0.0, 0.0, 0.0]);
        }
        let mut parents: Vec<Option<usize>> = (0..nodes).map(|i| i.checked_sub(1)).collect();
        parents.extend([Some(0), Some(0)]);
        let copy = ModalBody::new(BodyData { nodes: pos, mass, modes, omega: vec![1.0], parents: Some(parents), normalize: true, ..Default::default() }).unwrap();
        let copy_scale = copy.mode(nodes - 1, 0).z / copy_shape(len);

        let body = cantilever_exact_mode(nodes, 10.0, 1.0, 2);
        let shape = cantilever_exact_shape(10.0);
        let scale = body.mode(nodes - 1, 0).z / shape(10.0);
        assert_eq!(body.n_nodes(), copy.n_nodes());
        assert_eq!(body.omega(), copy.omega());
        assert_eq!(body.nodes(), copy.nodes());
        assert_eq!(body.mass(), copy.mass());
        assert_eq!(body.parents(), copy.parents());
        for i in 0..body.n_nodes() {
            let (a, b) = (body.mode(i, 0), copy.mode(i, 0));
            assert_eq!((a.x, a.y, b.x, b.y), (0.0, 0.0, 0.0, 0.0));
            assert!((a.z - b.z).abs() <= 1e-14 * b.z.abs(), "node {i}: {} vs {}", a.z, b.z);
        }
        assert!((scale / copy_scale - 1.0).abs() < 1e-14, "{scale} vs {copy_scale}");
        // The rotations are the exact slope, scaled like the mode: θy = −φ'(x) · scale.
        let slope = cantilever_exact_slope(10.0);
        for i in 0..nodes {
            let x = body.node(i).x;
            assert!((body.rotation(i, 0).y + scale * slope(x)).abs() < 1e-14 * scale * slope(10.0));
        }
        // The slope is the derivative of the shape (central difference).
        let h = 1e-5;
        for x in [1.0, 5.0, 9.0] {
            let fd = (shape(x + h) - shape(x - h)) / (2.0 * h);
            assert!((fd - slope(x)).abs() < 1e-8, "{fd} vs {}", slope(x));
        }
    }

    #[test]
    fn examples_synthetic_bodies_are_valid() {
        let s = skewed_cross(6, 5, 20.0);
        assert_eq!((s.n_nodes(), s.n_modes()), (22, 6));
        assert_mass_normalised(&s, 1e-12);
        let c = cantilever_exact_mode(21, 10.0, 2.0, 1);
        assert!(c.mode(20, 0).y > 0.0 && c.rotation(20, 0).z > 0.0);
        let r = rigid_axisymmetric(100.0, 30.0, 40.0);
        let j = r.mass_properties().inertia;
        assert!((j[(0, 0)] - 30.0).abs() < 1e-12 && (j[(1, 1)] - 30.0).abs() < 1e-12 && (j[(2, 2)] - 40.0).abs() < 1e-12);
        assert_eq!(r.mass_properties().total_mass, 100.0);
    }

    #[test]
    fn skewed_cross_gives_its_nearest_node_tree_rather_than_guessing_it() {
        let body = skewed_cross(3, 5, 20.0);
        assert_eq!(body.parents_guess(), None);
        assert_eq!(body.parents(), &crate::body::default_parents(body.nodes(), Some(0))[..]);
    }
}

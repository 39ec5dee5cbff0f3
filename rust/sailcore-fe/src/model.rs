//! The assembled FE model: nodes, dofs, elements, lumped masses.  Immutable once built.

use crate::elements::{Beam, Membrane, MembraneMaterial, Truss};

/// What a truss element models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CableKind {
    /// One of the four cables between the hub and a film's hub corner.
    Hub,
    /// One of the eight cables between a boom tip and a film corner.
    Tip,
}

/// What a beam element models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BeamKind {
    /// Boom `0..4` (+x, +y, −x, −y).
    Boom(u8),
    /// The control mast.
    Mast,
}

/// Kind of a node, for mass and energy bookkeeping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// The hub (fixed).
    Hub,
    /// A boom node (tips included).
    Boom,
    /// A mast node above the hub.
    Mast,
    /// A film node (film corners included).
    Film,
}

/// The FE model of a sail.
#[derive(Clone, Debug)]
pub struct Model {
    /// Reference nodal positions (n_nodes), m, origin at the hub.
    pub nodes: Vec<[f64; 3]>,
    /// Kind of each node (n_nodes).
    pub node_kind: Vec<NodeKind>,
    /// First global dof of each node (n_nodes); translations first, then rotations.
    pub dof_start: Vec<usize>,
    /// Whether a node carries rotation dofs (beam nodes) (n_nodes).
    pub has_rotation: Vec<bool>,
    /// Total number of dofs.
    pub n_dof: usize,
    /// Membrane elements.
    pub membranes: Vec<Membrane>,
    /// Quadrant (0..4) of each membrane element.
    pub membrane_quadrant: Vec<u8>,
    /// Film material.
    pub film: MembraneMaterial,
    /// Cables.
    pub cables: Vec<Truss>,
    /// Kind of each cable.
    pub cable_kind: Vec<CableKind>,
    /// Beams (booms and mast).
    pub beams: Vec<Beam>,
    /// Kind of each beam.
    pub beam_kind: Vec<BeamKind>,
    /// Translational lumped mass of each node incl. point masses (n_nodes), kg.
    pub mass: Vec<f64>,
    /// Reference film area carried by each node, A0/3 per element (n_nodes), m².
    pub film_area: Vec<f64>,
    /// The reference node O (the hub, index 0).
    pub hub: usize,
    /// Fixed (eliminated) global dofs: the hub's six for the sail.
    pub fixed_dofs: Vec<usize>,
    /// Named nodes: "hub", "tip1".."tip4", "mast".
    pub probes: Vec<(String, usize)>,
}

/// Element and node lists a [`Model`] is made of.
#[derive(Clone, Debug)]
pub struct Parts {
    /// Reference nodal positions (n_nodes), m.
    pub nodes: Vec<[f64; 3]>,
    /// Node kinds (n_nodes).
    pub node_kind: Vec<NodeKind>,
    /// Rotation dofs per node (n_nodes).
    pub has_rotation: Vec<bool>,
    /// Membranes and their quadrant.
    pub membranes: Vec<(Membrane, u8)>,
    /// Film material.
    pub film: MembraneMaterial,
    /// Cables with their kind and density (kg/m³).
    pub cables: Vec<(Truss, CableKind, f64)>,
    /// Beams with their kind.
    pub beams: Vec<(Beam, BeamKind)>,
    /// Point masses (node, kg).
    pub point_masses: Vec<(usize, f64)>,
    /// Fixed nodes (all their dofs removed).
    pub fixed_nodes: Vec<usize>,
    /// Reference node O.
    pub hub: usize,
    /// Named nodes.
    pub probes: Vec<(String, usize)>,
}

/// What one element lumps onto its nodes: its whole mass, shared equally by them.
#[derive(Clone, Copy, Debug)]
pub enum Lumped {
    /// A cable or beam: ρ A L on its end nodes, ρ A L / 2 each.
    Line {
        /// ρ, kg/m³.
        density: f64,
        /// A, m².
        section_area: f64,
        /// L, m.
        length: f64,
    },
    /// A film (shell) element: ρ t A on its n corners, ρ t A / n each; each corner also
    /// carries A / n of pressure area.
    Shell {
        /// ρ, kg/m³.
        density: f64,
        /// t, m.
        thickness: f64,
        /// A, m².
        area: f64,
    },
    /// A point mass on its one node.
    Point {
        /// kg.
        mass: f64,
    },
}

/// The lumped translational masses (n_nodes, kg) and pressure areas (n_nodes, m²) of
/// `elements` (the nodes each is shared by, what it lumps), accumulated in the order given:
/// the one lumping rule of the FE model ([`Model::new`]) and of decks read from other
/// programs (`sailcore.interop.lumped_mass`).  Node indices must be < `n_nodes`.
pub fn lump_masses<'a>(n_nodes: usize, elements: impl IntoIterator<Item = (&'a [usize], Lumped)>) -> (Vec<f64>, Vec<f64>) {
    let mut mass = vec![0.0; n_nodes];
    let mut area = vec![0.0; n_nodes];
    for (nodes, part) in elements {
        let share = nodes.len() as f64;
        let (m, a) = match part {
            Lumped::Line { density, section_area, length } => (density * section_area * length, None),
            Lumped::Shell { density, thickness, area } => (density * thickness * area, Some(area)),
            Lumped::Point { mass } => (mass, None),
        };
        for &n in nodes {
            mass[n] += m / share;
            if let Some(a) = a {
                area[n] += a / share;
            }
        }
    }
    (mass, area)
}

impl Model {
    /// Number the dofs and lump the masses ([`lump_masses`]: film `ρtA/3`, cables and beams
    /// `ρAL/2` per node, translations only, plus the point masses).
    pub fn new(p: Parts) -> Self {
        let n_nodes = p.nodes.len();
        let mut dof_start = Vec::with_capacity(n_nodes);
        let mut n_dof = 0;
        for &r in &p.has_rotation {
            dof_start.push(n_dof);
            n_dof += if r { 6 } else { 3 };
        }
        let film = p.membranes.iter().map(|(m, _)| {
            (&m.nodes[..], Lumped::Shell { density: p.film.density, thickness: p.film.thickness, area: m.area })
        });
        let cables = p.cables.iter().map(|(c, _, rho)| (&c.nodes[..], Lumped::Line { density: *rho, section_area: c.area, length: c.length }));
        let beams = p.beams.iter().map(|(e, _)| {
            (&e.nodes[..], Lumped::Line { density: e.section.density, section_area: e.section.area, length: e.length })
        });
        let points = p.point_masses.iter().map(|(n, m)| (std::slice::from_ref(n), Lumped::Point { mass: *m }));
        let (mass, film_area) = lump_masses(n_nodes, film.chain(cables).chain(beams).chain(points));
        let mut fixed_dofs = Vec::new();
        for &n in &p.fixed_nodes {
            let k = if p.has_rotation[n] { 6 } else { 3 };
            fixed_dofs.extend((0..k).map(|i| dof_start[n] + i));
        }
        fixed_dofs.sort_unstable();
        Model {
            nodes: p.nodes,
            node_kind: p.node_kind,
            dof_start,
            has_rotation: p.has_rotation,
            n_dof,
            membrane_quadrant: p.membranes.iter().map(|m| m.1).collect(),
            membranes: p.membranes.into_iter().map(|m| m.0).collect(),
            film: p.film,
            cable_kind: p.cables.iter().map(|c| c.1).collect(),
            cables: p.cables.into_iter().map(|c| c.0).collect(),
            beam_kind: p.beams.iter().map(|b| b.1).collect(),
            beams: p.beams.into_iter().map(|b| b.0).collect(),
            mass,
            film_area,
            hub: p.hub,
            fixed_dofs,
            probes: p.probes,
        }
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Global dof `i` (0..3 translation, 3..6 rotation) of node `n`.
    pub fn dof(&self, n: usize, i: usize) -> usize {
        self.dof_start[n] + i
    }

    /// Index of the probe `name`.
    pub fn probe(&self, name: &str) -> Option<usize> {
        self.probes.iter().find(|(p, _)| p == name).map(|(_, i)| *i)
    }

    /// Translational lumped mass of every dof (n_dof), kg; rotations carry none.
    pub fn dof_mass(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.n_dof];
        for n in 0..self.n_nodes() {
            for i in 0..3 {
                m[self.dof(n, i)] = self.mass[n];
            }
        }
        m
    }

    /// Node edges of every element (booms, mast, cables, film triangle edges), deduplicated.
    pub fn edges(&self) -> Vec<[usize; 2]> {
        let mut e: Vec<[usize; 2]> = Vec::new();
        let mut push = |a: usize, b: usize| e.push([a.min(b), a.max(b)]);
        for b in &self.beams {
            push(b.nodes[0], b.nodes[1]);
        }
        for c in &self.cables {
            push(c.nodes[0], c.nodes[1]);
        }
        for m in &self.membranes {
            let [a, b, c] = m.nodes;
            push(a, b);
            push(b, c);
            push(c, a);
        }
        e.sort_unstable();
        e.dedup();
        e
    }
}

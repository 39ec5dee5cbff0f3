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
    /// The fixed node (the hub, index 0).
    pub hub: usize,
    /// Named nodes: "hub", "tip1".."tip4", "mast".
    pub probes: Vec<(String, usize)>,
}

impl Model {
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

    /// Total film area (reference), m².
    pub fn total_film_area(&self) -> f64 {
        self.membranes.iter().map(|m| m.area).sum()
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

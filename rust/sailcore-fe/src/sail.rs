//! Builder of the five-point connected square sail (Li, Ma & Wang 2011, Sec. III).
//!
//! Layout: hub node 0 at O; booms 1..4 along +x, +y, −x, −y; the mast along +z; film
//! quadrant q between booms q and q+1, its corners `hub_cable_length` from the hub on the
//! quadrant's diagonal and `tip_cable_length` from each boom tip (see [`CornerPlacement`]).
//! One quadrant is meshed, the others are exact 90° rotations of it (C4 symmetry).

use nalgebra::Vector3;

use crate::elements::wrinkling::plane_stress;
use crate::elements::{Beam, BeamSection, Membrane, MembraneMaterial, Truss};
use crate::error::Result;
use crate::mesh::tile_triangle;
use crate::model::{BeamKind, CableKind, Model, NodeKind, Parts};
use crate::params::{CornerPlacement, SailParams};

/// Exact rotation by `q` quarter turns about z.
fn quarter_turn(q: usize, p: [f64; 3]) -> [f64; 3] {
    match q % 4 {
        0 => p,
        1 => [-p[1], p[0], p[2]],
        2 => [-p[0], -p[1], p[2]],
        _ => [p[1], -p[0], p[2]],
    }
}

/// Film corners of quadrant 0 (between the +x and +y booms), counter-clockwise.
pub fn film_corners(p: &SailParams) -> [[f64; 3]; 3] {
    let l = p.boom_length;
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let c0 = [p.hub_cable_length * s, p.hub_cable_length * s, 0.0];
    let tip = Vector3::new(l, 0.0, 0.0);
    let dir = match p.corner_placement {
        CornerPlacement::Bisector => Vector3::new(-1.0 - s, s, 0.0).normalize(),
        CornerPlacement::Centroid => (Vector3::new(l / 3.0, l / 3.0, 0.0) - tip).normalize(),
    };
    let c1 = tip + dir * p.tip_cable_length;
    let c2 = [c1.y, c1.x, 0.0];
    [c0, c1.into(), c2]
}

struct Builder {
    nodes: Vec<[f64; 3]>,
    kind: Vec<NodeKind>,
    rot: Vec<bool>,
}

impl Builder {
    fn add(&mut self, x: [f64; 3], kind: NodeKind, rot: bool) -> usize {
        self.nodes.push(x);
        self.kind.push(kind);
        self.rot.push(rot);
        self.nodes.len() - 1
    }
}

/// Build the model from validated parameters.
pub fn build(p: &SailParams) -> Result<Model> {
    p.validate()?;
    // Refuse sizes that would abort on allocation (limits.rs) before allocating anything.
    crate::limits::check_size(p)?;
    let mut b = Builder { nodes: Vec::new(), kind: Vec::new(), rot: Vec::new() };
    let hub = b.add([0.0; 3], NodeKind::Hub, true);
    let boom = BeamSection::pipe(p.boom_radius, p.boom_thickness, p.boom_material.young, p.boom_material.poisson, p.boom_material.density);
    let mast = BeamSection::pipe(p.mast_radius, p.mast_thickness, p.mast_material.young, p.mast_material.poisson, p.mast_material.density);
    let mut beams = Vec::new();
    let mut beam_kind = Vec::new();
    let mut tips = [0usize; 4];
    for q in 0..4 {
        let mut prev = hub;
        for k in 1..=p.boom_elements {
            let x = quarter_turn(q, [p.boom_length * k as f64 / p.boom_elements as f64, 0.0, 0.0]);
            let n = b.add(x, NodeKind::Boom, true);
            beams.push(Beam::new([prev, n], b.nodes[prev], x, boom));
            beam_kind.push(BeamKind::Boom(q as u8));
            prev = n;
        }
        tips[q] = prev;
    }
    let mut prev = hub;
    for k in 1..=p.mast_elements {
        let x = [0.0, 0.0, p.mast_length * k as f64 / p.mast_elements as f64];
        let n = b.add(x, NodeKind::Mast, true);
        beams.push(Beam::new([prev, n], b.nodes[prev], x, mast));
        beam_kind.push(BeamKind::Mast);
        prev = n;
    }
    let mast_top = prev;

    let corners = film_corners(p);
    let quadrant = tile_triangle(corners, p.film_tiling, p.film_divisions);
    let film = MembraneMaterial {
        d: plane_stress(p.film_material.young, p.film_material.poisson),
        young: p.film_material.young,
        law: p.film_law,
        tangent: p.wrinkle_tangent,
        eta: p.residual_stiffness,
        thickness: p.film_thickness,
        density: p.film_material.density,
    };
    let cable_area = std::f64::consts::PI * p.cable_radius * p.cable_radius;
    let ec = p.cable_material.young;
    let mut membranes = Vec::new();
    let mut membrane_quadrant = Vec::new();
    let mut cables = Vec::new();
    let mut cable_kind = Vec::new();
    for q in 0..4 {
        let ids: Vec<usize> = quadrant.nodes.iter().map(|x| b.add(quarter_turn(q, *x), NodeKind::Film, false)).collect();
        for t in &quadrant.triangles {
            let n = [ids[t[0]], ids[t[1]], ids[t[2]]];
            membranes.push(Membrane::new(n, [b.nodes[n[0]], b.nodes[n[1]], b.nodes[n[2]]]));
            membrane_quadrant.push(q as u8);
        }
        let [k0, k1, k2] = quadrant.corners.map(|c| ids[c]);
        cables.push(Truss::new([hub, k0], b.nodes[hub], b.nodes[k0], cable_area, ec, p.hub_cable_stress));
        cable_kind.push(CableKind::Hub);
        for (tip, corner) in [(tips[q], k1), (tips[(q + 1) % 4], k2)] {
            cables.push(Truss::new([tip, corner], b.nodes[tip], b.nodes[corner], cable_area, ec, p.tip_cable_stress));
            cable_kind.push(CableKind::Tip);
        }
    }

    let mut probes = vec![("hub".to_string(), hub)];
    for (q, &t) in tips.iter().enumerate() {
        probes.push((format!("tip{}", q + 1), t));
    }
    probes.push(("mast".to_string(), mast_top));
    let mut point_masses = vec![(hub, p.hub_mass), (mast_top, p.payload_mass)];
    point_masses.extend(tips.iter().map(|&t| (t, p.tip_mass)));
    let rho_c = p.cable_material.density;
    Ok(Model::new(Parts {
        nodes: b.nodes,
        node_kind: b.kind,
        has_rotation: b.rot,
        membranes: membranes.into_iter().zip(membrane_quadrant).collect(),
        film,
        cables: cables.into_iter().zip(cable_kind).map(|(c, k)| (c, k, rho_c)).collect(),
        beams: beams.into_iter().zip(beam_kind).collect(),
        point_masses,
        fixed_nodes: vec![hub],
        hub,
        probes,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_model_counts() {
        let m = build(&SailParams::default()).unwrap();
        assert_eq!(m.membranes.len(), 4 * 864);
        assert_eq!(m.cables.len(), 12);
        assert_eq!(m.beams.len(), 4 * 24 + 1);
        assert_eq!(m.n_nodes(), 1 + 96 + 1 + 4 * 469);
        let hub_cables = m.cables.iter().filter(|c| (c.length - 0.42).abs() < 1e-12).count();
        let tip_cables = m.cables.iter().filter(|c| (c.length - 0.67).abs() < 1e-12).count();
        assert_eq!((hub_cables, tip_cables), (4, 8));
        assert_eq!(m.nodes[m.probe("tip3").unwrap()], [-106.0, 0.0, 0.0]);
        assert_eq!(m.nodes[m.probe("tip2").unwrap()], [0.0, 106.0, 0.0]);
    }
}

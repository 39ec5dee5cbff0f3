//! Export of modes about an equilibrium as the core's [`BodyData`].
//!
//! Reference configuration r_f, relative to the hub node O: by default the pretensioned
//! equilibrium (flat: the pretension is in plane), as in the paper, where the transient runs
//! start from the pretensioned state, the pressure deflection is the response the reduced
//! model computes, and Table 2's inertia is that of the pretensioned sail; the modes, their
//! rotations and the normals are those of the state the modes are taken about (prestressed
//! and pressure-loaded).  `docs/structure.md` discusses the choice.  Rotations: beam
//! nodes carry them as dofs; film nodes get the area-weighted mean of their elements'
//! rotation vectors, computed in each element's current frame `(g1, g2, n)` as
//! `θ1 = ∂φn/∂ξ2`, `θ2 = −∂φn/∂ξ1`, `θn = ½(∂φ2/∂ξ1 − ∂φ1/∂ξ2)` (for a flat film:
//! `θx = ∂w/∂y`, `θy = −∂w/∂x`).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector3;
use sailcore_core::{BodyData, Connectivity};

use crate::elements::Membrane;
use crate::model::Model;
use crate::modes::Modes;

/// Current nodal positions `X + u` (n_nodes), m.
fn positions(model: &Model, u: &[f64]) -> Vec<Vector3<f64>> {
    (0..model.n_nodes()).map(|n| Vector3::from_fn(|i, _| model.nodes[n][i] + u[model.dof(n, i)])).collect()
}

/// Area-weighted unit film normals at positions `x` (+z for nodes without film).
fn normals(model: &Model, x: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut acc = vec![Vector3::zeros(); model.n_nodes()];
    for m in &model.membranes {
        let [a, b, c] = m.nodes;
        let n2a = (x[b] - x[a]).cross(&(x[c] - x[a])); // 2 × area × normal
        for &k in &m.nodes {
            acc[k] += n2a;
        }
    }
    acc.into_iter().map(|v| v.try_normalize(0.0).unwrap_or_else(Vector3::z)).collect()
}

/// Nodal rotation vectors of one mode shape (n_dof) at positions `x`.
fn rotations(model: &Model, x: &[Vector3<f64>], shape: &[f64]) -> Vec<Vector3<f64>> {
    let mut rot = vec![Vector3::zeros(); model.n_nodes()];
    let mut weight = vec![0.0; model.n_nodes()];
    for m in &model.membranes {
        let cur = Membrane::new(m.nodes, m.nodes.map(|k| x[k].into()));
        let [g1, g2] = cur.basis;
        let n = g1.cross(&g2);
        let mut d = [[0.0; 2]; 3]; // d[c][k] = ∂(φ·e_c)/∂ξ_k, e = (g1, g2, n)
        for a in 0..3 {
            let node = m.nodes[a];
            let phi = Vector3::from_fn(|i, _| shape[model.dof(node, i)]);
            let p = [phi.dot(&g1), phi.dot(&g2), phi.dot(&n)];
            for c in 0..3 {
                for k in 0..2 {
                    d[c][k] += cur.grad[a][k] * p[c];
                }
            }
        }
        let theta = g1 * d[2][1] - g2 * d[2][0] + n * (0.5 * (d[1][0] - d[0][1]));
        for &k in &m.nodes {
            rot[k] += theta * cur.area;
            weight[k] += cur.area;
        }
    }
    for node in 0..model.n_nodes() {
        if model.has_rotation[node] {
            rot[node] = Vector3::from_fn(|i, _| shape[model.dof(node, 3 + i)]);
        } else if weight[node] > 0.0 {
            rot[node] /= weight[node];
        }
    }
    rot
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.partial_cmp(&self.0).unwrap_or(Ordering::Equal).then(o.1.cmp(&self.1))
    }
}

/// Shortest-path tree from the hub over element edges (Dijkstra on lengths at `x`):
/// `parents[i]` is the node before `i` on its path, `None` for the hub (and unreachable nodes).
fn path_tree(model: &Model, x: &[Vector3<f64>]) -> Vec<Option<usize>> {
    let n = model.n_nodes();
    let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for [a, b] in model.edges() {
        let l = (x[a] - x[b]).norm();
        adj[a].push((b, l));
        adj[b].push((a, l));
    }
    let mut dist = vec![f64::INFINITY; n];
    let mut parent = vec![None; n];
    let mut heap = BinaryHeap::new();
    dist[model.hub] = 0.0;
    heap.push(Item(0.0, model.hub));
    while let Some(Item(d, i)) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        for &(j, l) in &adj[i] {
            if d + l < dist[j] {
                dist[j] = d + l;
                parent[j] = Some(i);
                heap.push(Item(d + l, j));
            }
        }
    }
    parent
}

/// The mesh a viewer draws: film triangles, beams (booms and mast), cables.
pub fn connectivity(model: &Model) -> Connectivity {
    Connectivity {
        film: model.membranes.iter().map(|m| m.nodes).collect(),
        beams: model.beams.iter().map(|b| b.nodes).collect(),
        cables: model.cables.iter().map(|c| c.nodes).collect(),
    }
}

/// The modal body data of `modes`, taken about the equilibrium `u_modes` (n_dof), with the
/// nodes r_f at the equilibrium `u_reference` (n_dof).
pub(crate) fn body_data(model: &Model, u_reference: &[f64], u_modes: &[f64], modes: &Modes) -> BodyData {
    let x = positions(model, u_modes);
    let x_ref = positions(model, u_reference);
    let n_nodes = model.n_nodes();
    let n_modes = modes.n_modes();
    let hub = x_ref[model.hub];
    let nodes: Vec<[f64; 3]> = x_ref.iter().map(|p| (p - hub).into()).collect();
    let mut shapes = vec![0.0; n_nodes * 3 * n_modes];
    let mut rots = vec![0.0; n_nodes * 3 * n_modes];
    for k in 0..n_modes {
        let s = modes.shape(k);
        let r = rotations(model, &x, s);
        for i in 0..n_nodes {
            for a in 0..3 {
                shapes[(i * 3 + a) * n_modes + k] = s[model.dof(i, a)];
                rots[(i * 3 + a) * n_modes + k] = r[i][a];
            }
        }
    }
    BodyData {
        nodes,
        connectivity: Some(connectivity(model)),
        mass: model.mass.clone(),
        modes: shapes,
        omega: modes.omega.clone(),
        rotations: Some(rots),
        area: Some(model.film_area.clone()),
        normals: Some(normals(model, &x).into_iter().map(Into::into).collect()),
        probes: model.probes.clone(),
        parents: Some(path_tree(model, &x_ref)),
        normalize: false,
        orthonormalize: false,
        nonlinear: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::NodeKind;
    use crate::params::SailParams;

    fn reference(model: &Model) -> Vec<Vector3<f64>> {
        positions(model, &vec![0.0; model.n_dof])
    }

    /// A linear out-of-plane field `w = a x + b y` plus an in-plane rotation `c` gives the
    /// nodal rotation `(b, −a, c)` at every film node (θx = ∂w/∂y, θy = −∂w/∂x).
    #[test]
    fn film_rotations_follow_the_fe_convention() {
        let model = crate::sail::build(&SailParams { film_divisions: 3, ..Default::default() }).unwrap();
        let (a, b, c) = (0.3, -0.7, 0.2);
        let mut shape = vec![0.0; model.n_dof];
        for (n, x) in model.nodes.iter().enumerate() {
            shape[model.dof(n, 0)] = -c * x[1];
            shape[model.dof(n, 1)] = c * x[0];
            shape[model.dof(n, 2)] = a * x[0] + b * x[1];
        }
        let rot = rotations(&model, &reference(&model), &shape);
        for n in 0..model.n_nodes() {
            if model.node_kind[n] == NodeKind::Film {
                for (got, want) in rot[n].iter().zip([b, -a, c]) {
                    assert!((got - want).abs() < 1e-12, "node {n}: {:?}", rot[n]);
                }
            }
        }
    }

    #[test]
    fn path_tree_reaches_every_node_from_the_hub() {
        let model = crate::sail::build(&SailParams { film_divisions: 3, ..Default::default() }).unwrap();
        let parents = path_tree(&model, &reference(&model));
        for start in 0..model.n_nodes() {
            let mut n = start;
            let mut steps = 0;
            while let Some(p) = parents[n] {
                n = p;
                steps += 1;
                assert!(steps <= model.n_nodes());
            }
            assert_eq!(n, model.hub, "node {start} does not reach the hub");
        }
        let tip = model.probe("tip1").unwrap();
        assert_eq!(parents[tip], Some(tip - 1), "the tip's path runs along its boom");
    }

    /// The exported mesh is the model's: every element once, and its cells cover the film
    /// area (Σ of the reference triangle areas = the film area carried by the nodes).
    #[test]
    fn connectivity_lists_every_element() {
        let model = crate::sail::build(&SailParams { film_divisions: 3, ..Default::default() }).unwrap();
        let c = connectivity(&model);
        assert_eq!((c.film.len(), c.beams.len(), c.cables.len()), (model.membranes.len(), model.beams.len(), model.cables.len()));
        assert_eq!(c.cables.len(), 12, "four hub cables and eight tip cables");
        let x = reference(&model);
        let area: f64 = c.film.iter().map(|&[a, b, k]| 0.5 * (x[b] - x[a]).cross(&(x[k] - x[a])).norm()).sum();
        let carried: f64 = model.film_area.iter().sum();
        assert!((area - carried).abs() < 1e-9 * carried, "{area} vs {carried}");
    }
}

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

use sailcore_core::BodyData;

use crate::elements::Membrane;
use crate::mesh::v3;
use crate::model::Model;
use crate::modes::Modes;

/// Current nodal positions `X + u` (n_nodes), m.
pub fn positions(model: &Model, u: &[f64]) -> Vec<[f64; 3]> {
    (0..model.n_nodes()).map(|n| std::array::from_fn(|i| model.nodes[n][i] + u[model.dof(n, i)])).collect()
}

/// Area-weighted unit film normals at positions `x` (+z for nodes without film).
pub fn normals(model: &Model, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut acc = vec![[0.0; 3]; model.n_nodes()];
    for m in &model.membranes {
        let [a, b, c] = m.nodes;
        let n2a = v3::cross(v3::sub(x[b], x[a]), v3::sub(x[c], x[a])); // 2 × area × normal
        for &k in &m.nodes {
            acc[k] = v3::add(acc[k], n2a);
        }
    }
    acc.into_iter().map(|v| if v3::norm(v) > 0.0 { v3::unit(v) } else { [0.0, 0.0, 1.0] }).collect()
}

/// Nodal rotation vectors of one mode shape (n_dof) at positions `x`.
pub fn rotations(model: &Model, x: &[[f64; 3]], shape: &[f64]) -> Vec<[f64; 3]> {
    let mut rot = vec![[0.0; 3]; model.n_nodes()];
    let mut weight = vec![0.0; model.n_nodes()];
    for m in &model.membranes {
        let cur = Membrane::new(m.nodes, [x[m.nodes[0]], x[m.nodes[1]], x[m.nodes[2]]]);
        let [g1, g2] = cur.basis;
        let n = v3::cross(g1, g2);
        let mut d = [[0.0; 2]; 3]; // d[c][k] = ∂(φ·e_c)/∂ξ_k, e = (g1, g2, n)
        for a in 0..3 {
            let node = m.nodes[a];
            let phi = [shape[model.dof(node, 0)], shape[model.dof(node, 1)], shape[model.dof(node, 2)]];
            let p = [v3::dot(phi, g1), v3::dot(phi, g2), v3::dot(phi, n)];
            for c in 0..3 {
                for k in 0..2 {
                    d[c][k] += cur.grad[a][k] * p[c];
                }
            }
        }
        let theta = v3::add(v3::add(v3::scale(d[2][1], g1), v3::scale(-d[2][0], g2)), v3::scale(0.5 * (d[1][0] - d[0][1]), n));
        for &k in &m.nodes {
            rot[k] = v3::add(rot[k], v3::scale(cur.area, theta));
            weight[k] += cur.area;
        }
    }
    for node in 0..model.n_nodes() {
        if model.has_rotation[node] {
            rot[node] = std::array::from_fn(|i| shape[model.dof(node, 3 + i)]);
        } else if weight[node] > 0.0 {
            rot[node] = v3::scale(1.0 / weight[node], rot[node]);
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
pub fn path_tree(model: &Model, x: &[[f64; 3]]) -> Vec<Option<usize>> {
    let n = model.n_nodes();
    let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for [a, b] in model.edges() {
        let l = v3::norm(v3::sub(x[a], x[b]));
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

/// The modal body data of `modes`, taken about the equilibrium `u_modes` (n_dof), with the
/// nodes r_f at the equilibrium `u_reference` (n_dof).
pub fn body_data(model: &Model, u_reference: &[f64], u_modes: &[f64], modes: &Modes) -> BodyData {
    let x = positions(model, u_modes);
    let x_ref = positions(model, u_reference);
    let n_nodes = model.n_nodes();
    let n_modes = modes.n_modes();
    let hub = x_ref[model.hub];
    let nodes: Vec<[f64; 3]> = x_ref.iter().map(|p| v3::sub(*p, hub)).collect();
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
        mass: model.mass.clone(),
        modes: shapes,
        omega: modes.omega.clone(),
        rotations: Some(rots),
        area: Some(model.film_area.clone()),
        normals: Some(normals(model, &x)),
        probes: model.probes.clone(),
        parents: Some(path_tree(model, &x_ref)),
        normalize: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::NodeKind;
    use crate::params::SailParams;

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
        let rot = rotations(&model, &model.nodes, &shape);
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
        let parents = path_tree(&model, &model.nodes);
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
}

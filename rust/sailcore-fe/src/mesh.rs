//! Tiling of one film triangle with 3-node elements.

use std::collections::HashMap;

use nalgebra::Vector3;

use crate::params::FilmTiling;

/// A triangulated planar patch.
#[derive(Clone, Debug, Default)]
pub struct TriMesh {
    /// Node positions (n_nodes), m.
    pub nodes: Vec<[f64; 3]>,
    /// Triangles (n_elements), node indices, counter-clockwise about the patch normal.
    pub triangles: Vec<[usize; 3]>,
    /// Indices of the three corner nodes, in the order of the input corners.
    pub corners: [usize; 3],
}

/// Merges coincident nodes while a mesh is built (key: position quantised to 1 µm).
struct NodeSet {
    nodes: Vec<[f64; 3]>,
    index: HashMap<[i64; 3], usize>,
}

impl NodeSet {
    fn new() -> Self {
        NodeSet { nodes: Vec::new(), index: HashMap::new() }
    }
    fn insert(&mut self, p: [f64; 3]) -> usize {
        let key = [(p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64, (p[2] * 1e6).round() as i64];
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        self.nodes.push(p);
        self.index.insert(key, self.nodes.len() - 1);
        self.nodes.len() - 1
    }
}

/// Tile the triangle `corners` (counter-clockwise about +z) with density `divisions`.
///
/// [`FilmTiling::Kites`] gives `6 d²` triangles, [`FilmTiling::Uniform`] `d²`.
pub fn tile_triangle(corners: [[f64; 3]; 3], tiling: FilmTiling, divisions: usize) -> TriMesh {
    let mut set = NodeSet::new();
    let mut triangles = Vec::new();
    let d = divisions;
    match tiling {
        FilmTiling::Uniform => {
            let [c0, c1, c2] = corners.map(Vector3::from);
            let (e1, e2) = (c1 - c0, c2 - c0);
            let id = |set: &mut NodeSet, i: usize, j: usize| {
                let p = c0 + (e1 * (i as f64 / d as f64) + e2 * (j as f64 / d as f64));
                set.insert(p.into())
            };
            for j in 0..d {
                for i in 0..d - j {
                    let a = id(&mut set, i, j);
                    let b = id(&mut set, i + 1, j);
                    let c = id(&mut set, i, j + 1);
                    triangles.push([a, b, c]);
                    if i + j + 1 < d {
                        let e = id(&mut set, i + 1, j + 1);
                        triangles.push([b, e, c]);
                    }
                }
            }
        }
        FilmTiling::Kites => {
            let cs = corners.map(Vector3::from);
            let g = (cs[0] + (cs[1] + cs[2])) * (1.0 / 3.0);
            for a in 0..3 {
                let c = cs[a];
                let next = (c + cs[(a + 1) % 3]) * 0.5;
                let prev = (c + cs[(a + 2) % 3]) * 0.5;
                // bilinear map of the kite (c, next, g, prev), counter-clockwise
                let quad = [c, next, g, prev];
                let point = |s: f64, t: f64| -> Vector3<f64> {
                    let w = [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t];
                    (0..4).fold(Vector3::zeros(), |p, k| p + quad[k] * w[k])
                };
                let h = 1.0 / d as f64;
                for j in 0..d {
                    for i in 0..d {
                        let p00 = point(i as f64 * h, j as f64 * h);
                        let p10 = point((i + 1) as f64 * h, j as f64 * h);
                        let p11 = point((i + 1) as f64 * h, (j + 1) as f64 * h);
                        let p01 = point(i as f64 * h, (j + 1) as f64 * h);
                        let (n00, n10, n11, n01) = (set.insert(p00.into()), set.insert(p10.into()), set.insert(p11.into()), set.insert(p01.into()));
                        if (p11 - p00).norm() <= (p10 - p01).norm() {
                            triangles.push([n00, n10, n11]);
                            triangles.push([n00, n11, n01]);
                        } else {
                            triangles.push([n00, n10, n01]);
                            triangles.push([n10, n11, n01]);
                        }
                    }
                }
            }
        }
    }
    let corner_ids = [set.insert(corners[0]), set.insert(corners[1]), set.insert(corners[2])];
    TriMesh { nodes: set.nodes, triangles, corners: corner_ids }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(m: &TriMesh) -> (f64, bool) {
        let mut total = 0.0;
        let mut ccw = true;
        for t in &m.triangles {
            let [a, b, c] = t.map(|k| Vector3::from(m.nodes[k]));
            let n = (b - a).cross(&(c - a));
            ccw &= n.z > 0.0;
            total += 0.5 * n.norm();
        }
        (total, ccw)
    }

    #[test]
    fn kites_give_864_triangles_and_cover_the_triangle() {
        let c = [[0.3, 0.3, 0.0], [105.0, 0.2, 0.0], [0.2, 105.0, 0.0]];
        let m = tile_triangle(c, FilmTiling::Kites, 12);
        assert_eq!(m.triangles.len(), 864);
        assert_eq!(m.nodes.len(), 469);
        let [c0, c1, c2] = c.map(Vector3::from);
        let exact = 0.5 * (c1 - c0).cross(&(c2 - c0)).norm();
        let (a, ccw) = area(&m);
        assert!(ccw);
        assert!((a - exact).abs() < 1e-9 * exact);
        assert_eq!(m.nodes[m.corners[1]], c[1]);
    }

    #[test]
    fn uniform_tiling_counts() {
        let c = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let m = tile_triangle(c, FilmTiling::Uniform, 5);
        assert_eq!(m.triangles.len(), 25);
        assert_eq!(m.nodes.len(), 21);
        let (a, ccw) = area(&m);
        assert!(ccw && (a - 0.5).abs() < 1e-12);
    }
}

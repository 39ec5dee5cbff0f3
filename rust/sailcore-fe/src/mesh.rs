//! Tiling of one film triangle with 3-node elements, and small vector helpers.

use std::collections::HashMap;

use crate::params::FilmTiling;

/// 3-vector helpers (small fixed arrays; nalgebra is not needed for these).
pub mod v3 {
    /// a + b
    pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
    /// a − b
    pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    /// s a
    pub fn scale(s: f64, a: [f64; 3]) -> [f64; 3] {
        [s * a[0], s * a[1], s * a[2]]
    }
    /// a · b
    pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    /// a × b
    pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    }
    /// |a|
    pub fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }
    /// a / |a|
    pub fn unit(a: [f64; 3]) -> [f64; 3] {
        scale(1.0 / norm(a), a)
    }
}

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
            let [c0, c1, c2] = corners;
            let e1 = v3::sub(c1, c0);
            let e2 = v3::sub(c2, c0);
            let id = |set: &mut NodeSet, i: usize, j: usize| {
                let p = v3::add(c0, v3::add(v3::scale(i as f64 / d as f64, e1), v3::scale(j as f64 / d as f64, e2)));
                set.insert(p)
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
            let g = v3::scale(1.0 / 3.0, v3::add(corners[0], v3::add(corners[1], corners[2])));
            for a in 0..3 {
                let c = corners[a];
                let next = v3::scale(0.5, v3::add(c, corners[(a + 1) % 3]));
                let prev = v3::scale(0.5, v3::add(c, corners[(a + 2) % 3]));
                // bilinear map of the kite (c, next, g, prev), counter-clockwise
                let quad = [c, next, g, prev];
                let point = |s: f64, t: f64| {
                    let w = [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t];
                    let mut p = [0.0; 3];
                    for k in 0..4 {
                        p = v3::add(p, v3::scale(w[k], quad[k]));
                    }
                    p
                };
                let h = 1.0 / d as f64;
                for j in 0..d {
                    for i in 0..d {
                        let p00 = point(i as f64 * h, j as f64 * h);
                        let p10 = point((i + 1) as f64 * h, j as f64 * h);
                        let p11 = point((i + 1) as f64 * h, (j + 1) as f64 * h);
                        let p01 = point(i as f64 * h, (j + 1) as f64 * h);
                        let (n00, n10, n11, n01) = (set.insert(p00), set.insert(p10), set.insert(p11), set.insert(p01));
                        if v3::norm(v3::sub(p11, p00)) <= v3::norm(v3::sub(p10, p01)) {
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
            let n = v3::cross(v3::sub(m.nodes[t[1]], m.nodes[t[0]]), v3::sub(m.nodes[t[2]], m.nodes[t[0]]));
            ccw &= n[2] > 0.0;
            total += 0.5 * v3::norm(n);
        }
        (total, ccw)
    }

    #[test]
    fn kites_give_864_triangles_and_cover_the_triangle() {
        let c = [[0.3, 0.3, 0.0], [105.0, 0.2, 0.0], [0.2, 105.0, 0.0]];
        let m = tile_triangle(c, FilmTiling::Kites, 12);
        assert_eq!(m.triangles.len(), 864);
        assert_eq!(m.nodes.len(), 469);
        let exact = 0.5 * v3::norm(v3::cross(v3::sub(c[1], c[0]), v3::sub(c[2], c[0])));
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

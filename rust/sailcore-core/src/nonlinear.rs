//! The nonlinear modal body: a quadratic displacement field and polynomial restoring forces
//! (implicit condensation and expansion, Hollkamp & Gordon 2008; docs/formulation.md §14).
//!
//! A nonlinear body carries, beside its modes Φ and frequencies Ω,
//!
//! - the **expansion** E (n_nodes × 3 × n × n), the second derivatives of the elastic
//!   displacement: `u_i(q) = Φ_i q + ½ [qᵀ E_i^a q]_a` (body frame, m).  This is the
//!   foreshortening field of Eq. 10 with the path-tree H replaced by `H_i^a = −E_i^a`, taken
//!   from the FE's own nonlinear statics: the in-plane (membrane) motion that goes with the
//!   bending, so that stretching, the modal integrals and the floating-frame coupling are
//!   those of the expanded field;
//! - the **restoring force** `g(q) = ∂V/∂q` of the elastic potential
//!   `V(q) = ½ Σ Ω_k² q_k² + ⅓ Σ B_ijk q_i q_j q_k + ¼ Σ A_ijkl q_i q_j q_k q_l`, i.e.
//!   `g_i = Ω_i² q_i + Σ_jk B_ijk q_j q_k + Σ_jkl A_ijkl q_j q_k q_l`, with B (n³) and A (n⁴)
//!   fully symmetric (so that g has a potential and the model is conservative);
//! - the **fitted range** (n): the largest |q_k| the fit sampled; a run beyond it warns.
//!
//! The right-hand side evaluates g from the distinct monomials: with `m2 = (q_j q_k)_{j≤k}`
//! (n(n+1)/2) and `m3 = (q_j q_k q_l)_{j≤k≤l}` (n(n+1)(n+2)/6), `g − Ω² q = B' m2 + A' m3`,
//! where B', A' carry each monomial's number of orderings.  O(n⁴/6) per evaluation.

use crate::scalar::{c, Real};
use crate::error::CoreError;

/// Relative asymmetry accepted in E, B and A before they are refused (they are then
/// symmetrised exactly).
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// The raw nonlinear arrays of a body; shapes in the field docs (row-major, flattened).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NonlinearData {
    /// E (n_nodes × 3 × n × n): `u_i,a = Σ_k Φ_i,a,k q_k + ½ Σ_kl E_i,a,kl q_k q_l`, m per
    /// unit q², body frame; symmetric in (k, l).
    pub expansion: Vec<f64>,
    /// B (n × n × n), fully symmetric, rad²/s² per unit q (1/(s² m) for q in m).
    pub quadratic: Vec<f64>,
    /// A (n × n × n × n), fully symmetric, 1/(s² m²).
    pub cubic: Vec<f64>,
    /// Largest |q_k| the fit sampled (n), m; `f64::INFINITY` for no limit.
    pub fitted_range: Vec<f64>,
}

/// Validated nonlinear terms of a [`ModalBody`](crate::ModalBody) (see [`NonlinearData`]).
#[derive(Clone, Debug, PartialEq)]
pub struct NonlinearTerms {
    n: usize,
    expansion: Vec<f64>,
    quadratic: Vec<f64>,
    cubic: Vec<f64>,
    fitted_range: Vec<f64>,
}

fn invalid(field: &str, expected: impl Into<String>, got: impl Into<String>) -> CoreError {
    CoreError::InvalidInput { field: field.into(), expected: expected.into(), got: got.into() }
}

/// The distinct orderings of the index tuple `idx` (repeated indices give fewer).
pub fn permutations(idx: &[usize]) -> Vec<Vec<usize>> {
    if idx.len() <= 1 {
        return vec![idx.to_vec()];
    }
    let mut out = Vec::new();
    for p in 0..idx.len() {
        let mut rest = idx.to_vec();
        let first = rest.remove(p);
        for mut tail in permutations(&rest) {
            tail.insert(0, first);
            if !out.contains(&tail) {
                out.push(tail);
            }
        }
    }
    out
}

fn offset(idx: &[usize], n: usize) -> usize {
    idx.iter().fold(0, |acc, &i| acc * n + i)
}

/// Every sorted index tuple of length `order` over `0..n` (the distinct monomials of that
/// degree in n variables), in lexicographic order.
pub fn monomials(n: usize, order: usize) -> Vec<Vec<usize>> {
    fn rec(n: usize, order: usize, start: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == order {
            out.push(cur.clone());
            return;
        }
        for i in start..n {
            cur.push(i);
            rec(n, order, i, cur, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    rec(n, order, 0, &mut Vec::new(), &mut out);
    out
}

/// Refuse a tensor that is not symmetric under every permutation of its last `order`
/// indices (blocks of n^order, `blocks` of them), then average each orbit exactly.
fn symmetrise(field: &str, data: &mut [f64], n: usize, order: usize, blocks: usize, what: &str) -> Result<(), CoreError> {
    let size = n.pow(order as u32);
    let scale = data.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let orbits: Vec<Vec<usize>> = monomials(n, order).iter().map(|m| permutations(m).iter().map(|p| offset(p, n)).collect()).collect();
    for b in 0..blocks {
        let t = &mut data[b * size..(b + 1) * size];
        for orbit in &orbits {
            if orbit.iter().all(|&o| t[o] == t[orbit[0]]) {
                continue; // already symmetric: keep the values bit for bit (a round trip)
            }
            let mean = orbit.iter().map(|&o| t[o]).sum::<f64>() / orbit.len() as f64;
            if let Some(&o) = orbit.iter().find(|&&o| (t[o] - mean).abs() > SYMMETRY_TOLERANCE * scale) {
                return Err(invalid(field, format!("a tensor symmetric in {what}"), format!("entry {} differs from its transposes by {:e}", o, (t[o] - mean).abs())));
            }
            for &o in orbit {
                t[o] = mean;
            }
        }
    }
    Ok(())
}

impl NonlinearTerms {
    /// Validate `data` for a body of `n_nodes` nodes and `n` modes.
    pub fn new(mut data: NonlinearData, n_nodes: usize, n: usize) -> Result<Self, CoreError> {
        let check_len = |field: &str, len: usize, want: usize, shape: String| {
            if len == want {
                Ok(())
            } else {
                Err(invalid(field, format!("shape {shape} = {want} values"), format!("{len} values")))
            }
        };
        check_len("expansion", data.expansion.len(), n_nodes * 3 * n * n, format!("({n_nodes}, 3, {n}, {n})"))?;
        check_len("restoring_quadratic", data.quadratic.len(), n * n * n, format!("({n}, {n}, {n})"))?;
        check_len("restoring_cubic", data.cubic.len(), n * n * n * n, format!("({n}, {n}, {n}, {n})"))?;
        check_len("fitted_range", data.fitted_range.len(), n, format!("({n},)"))?;
        for (field, v) in [("expansion", &data.expansion), ("restoring_quadratic", &data.quadratic), ("restoring_cubic", &data.cubic)] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(invalid(field, "finite values", format!("{} at flat index {i}", v[i])));
            }
        }
        if let Some(k) = data.fitted_range.iter().position(|r| r.is_nan() || *r <= 0.0) {
            return Err(invalid("fitted_range", "amplitudes > 0 m (inf for no limit)", format!("{} for coordinate {k}", data.fitted_range[k])));
        }
        symmetrise("expansion", &mut data.expansion, n, 2, n_nodes * 3, "its last two indices (k, l)")?;
        symmetrise("restoring_quadratic", &mut data.quadratic, n, 3, 1, "all three indices")?;
        symmetrise("restoring_cubic", &mut data.cubic, n, 4, 1, "all four indices")?;
        Ok(NonlinearTerms { n, expansion: data.expansion, quadratic: data.quadratic, cubic: data.cubic, fitted_range: data.fitted_range })
    }

    /// Number of coordinates n.
    pub fn n_modes(&self) -> usize {
        self.n
    }
    /// E_i,a,kl, m per unit q².
    #[inline]
    pub fn expansion(&self, i: usize, a: usize, k: usize, l: usize) -> f64 {
        let n = self.n;
        self.expansion[((i * 3 + a) * n + k) * n + l]
    }
    /// The n × n block E_i^a (row-major).
    #[inline]
    pub fn expansion_block(&self, i: usize, a: usize) -> &[f64] {
        let nn = self.n * self.n;
        &self.expansion[(i * 3 + a) * nn..(i * 3 + a + 1) * nn]
    }
    /// E flattened (n_nodes × 3 × n × n).
    pub fn expansion_flat(&self) -> &[f64] {
        &self.expansion
    }
    /// B flattened (n × n × n).
    pub fn quadratic_flat(&self) -> &[f64] {
        &self.quadratic
    }
    /// A flattened (n × n × n × n).
    pub fn cubic_flat(&self) -> &[f64] {
        &self.cubic
    }
    /// Largest |q_k| sampled by the fit (n), m.
    pub fn fitted_range(&self) -> &[f64] {
        &self.fitted_range
    }
    /// The raw arrays again (for saving).
    pub fn to_data(&self) -> NonlinearData {
        NonlinearData { expansion: self.expansion.clone(), quadratic: self.quadratic.clone(), cubic: self.cubic.clone(), fitted_range: self.fitted_range.clone() }
    }
}

/// The packed restoring force of the right-hand side: `g(q) − Ω² q = B' m2 + A' m3`.
#[derive(Clone, Debug)]
pub(crate) struct RestoringForce {
    n: usize,
    /// (j, k), j ≤ k (n2).
    pairs: Vec<[usize; 2]>,
    /// (j, k, l), j ≤ k ≤ l (n3).
    triples: Vec<[usize; 3]>,
    /// B' (n × n2): B_ijk times the orderings of (j, k).
    quad: Vec<f64>,
    /// A' (n × n3): A_ijkl times the orderings of (j, k, l).
    cubic: Vec<f64>,
}

impl RestoringForce {
    pub(crate) fn new(terms: &NonlinearTerms) -> Self {
        let n = terms.n;
        let pairs: Vec<[usize; 2]> = monomials(n, 2).iter().map(|m| [m[0], m[1]]).collect();
        let triples: Vec<[usize; 3]> = monomials(n, 3).iter().map(|m| [m[0], m[1], m[2]]).collect();
        let mut quad = vec![0.0; n * pairs.len()];
        let mut cubic = vec![0.0; n * triples.len()];
        for i in 0..n {
            for (p, &[j, k]) in pairs.iter().enumerate() {
                let mult = if j == k { 1.0 } else { 2.0 };
                quad[i * pairs.len() + p] = mult * terms.quadratic[(i * n + j) * n + k];
            }
            for (t, &[j, k, l]) in triples.iter().enumerate() {
                let mult = permutations(&[j, k, l]).len() as f64;
                cubic[i * triples.len() + t] = mult * terms.cubic[((i * n + j) * n + k) * n + l];
            }
        }
        RestoringForce { n, pairs, triples, quad, cubic }
    }

    /// Scratch lengths (n2, n3) of the monomials.
    pub(crate) fn scratch_len(&self) -> (usize, usize) {
        (self.pairs.len(), self.triples.len())
    }

    /// The monomials of q into `m2`, `m3`.
    #[inline]
    fn fill<T: Real>(&self, q: &[T], m2: &mut [T], m3: &mut [T]) {
        for (m, &[j, k]) in m2.iter_mut().zip(&self.pairs) {
            *m = q[j] * q[k];
        }
        for (m, &[j, k, l]) in m3.iter_mut().zip(&self.triples) {
            *m = q[j] * q[k] * q[l];
        }
    }

    /// Subtract the nonlinear part of g(q) from `qf` (n): `qf_i −= (B' m2 + A' m3)_i`.
    #[inline]
    pub(crate) fn subtract<T: Real>(&self, q: &[T], m2: &mut [T], m3: &mut [T], qf: &mut [T]) {
        self.fill(q, m2, m3);
        let (n2, n3) = (self.pairs.len(), self.triples.len());
        for (i, f) in qf.iter_mut().enumerate().take(self.n) {
            let mut s = T::zero();
            for (coef, &m) in self.quad[i * n2..(i + 1) * n2].iter().zip(m2.iter()) {
                s += c::<T>(*coef) * m;
            }
            for (coef, &m) in self.cubic[i * n3..(i + 1) * n3].iter().zip(m3.iter()) {
                s += c::<T>(*coef) * m;
            }
            *f -= s;
        }
    }

    /// The nonlinear part of the potential, `⅓ Σ B qqq + ¼ Σ A qqqq`, J per unit modal mass
    /// (no allocation).
    pub(crate) fn energy(&self, q: &[f64]) -> f64 {
        let (n2, n3) = (self.pairs.len(), self.triples.len());
        let mut e = 0.0;
        for i in 0..self.n {
            let g2: f64 = self.quad[i * n2..(i + 1) * n2].iter().zip(&self.pairs).map(|(a, &[j, k])| a * q[j] * q[k]).sum();
            let g3: f64 = self.cubic[i * n3..(i + 1) * n3].iter().zip(&self.triples).map(|(a, &[j, k, l])| a * q[j] * q[k] * q[l]).sum();
            e += q[i] * (g2 / 3.0 + g3 / 4.0);
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sym_terms(n: usize, seed: u64) -> NonlinearTerms {
        let mut s = seed;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut b = vec![0.0; n * n * n];
        for m in monomials(n, 3) {
            let v = next();
            for p in permutations(&m) {
                b[offset(&p, n)] = v;
            }
        }
        let mut a = vec![0.0; n * n * n * n];
        for m in monomials(n, 4) {
            let v = next();
            for p in permutations(&m) {
                a[offset(&p, n)] = v;
            }
        }
        let data = NonlinearData { expansion: vec![0.0; 3 * n * n], quadratic: b, cubic: a, fitted_range: vec![1.0; n] };
        NonlinearTerms::new(data, 1, n).unwrap()
    }

    #[test]
    fn packed_force_is_the_gradient_of_the_packed_energy_and_matches_the_tensors() {
        for n in [1, 2, 3, 5] {
            let t = sym_terms(n, 7 + n as u64);
            let f = RestoringForce::new(&t);
            let q: Vec<f64> = (0..n).map(|k| 0.3 - 0.17 * k as f64).collect();
            let (n2, n3) = f.scratch_len();
            let mut g = vec![0.0; n];
            f.subtract(&q, &mut vec![0.0; n2], &mut vec![0.0; n3], &mut g);
            for i in 0..n {
                // the definition: g_i = Σ B_ijk q_j q_k + Σ A_ijkl q_j q_k q_l
                let mut want = 0.0;
                for j in 0..n {
                    for k in 0..n {
                        want += t.quadratic[(i * n + j) * n + k] * q[j] * q[k];
                        for l in 0..n {
                            want += t.cubic[((i * n + j) * n + k) * n + l] * q[j] * q[k] * q[l];
                        }
                    }
                }
                assert!((-g[i] - want).abs() < 1e-13, "n={n} i={i}: {} vs {want}", -g[i]);
                // g is ∂V/∂q (central difference of the energy)
                let h = 1e-5;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let fd = (f.energy(&qp) - f.energy(&qm)) / (2.0 * h);
                assert!((fd - want).abs() < 1e-8, "n={n} i={i}: {fd} vs {want}");
            }
        }
    }

    #[test]
    fn asymmetric_tensors_and_bad_shapes_are_refused_by_name() {
        let n = 2;
        let mut b = vec![0.0; 8];
        b[1] = 1.0; // B_001 without B_010, B_100
        let data = NonlinearData { expansion: vec![0.0; 3 * 4], quadratic: b, cubic: vec![0.0; 16], fitted_range: vec![1.0; 2] };
        let err = NonlinearTerms::new(data.clone(), 1, n).unwrap_err().to_string();
        assert!(err.contains("restoring_quadratic") && err.contains("symmetric"), "{err}");
        let err = NonlinearTerms::new(NonlinearData { cubic: vec![0.0; 15], ..data.clone() }, 1, n).unwrap_err().to_string();
        assert!(err.contains("restoring_cubic") && err.contains("(2, 2, 2, 2)"), "{err}");
        let err = NonlinearTerms::new(NonlinearData { quadratic: vec![0.0; 8], fitted_range: vec![1.0, 0.0], ..data }, 1, n).unwrap_err().to_string();
        assert!(err.contains("fitted_range"), "{err}");
    }
}

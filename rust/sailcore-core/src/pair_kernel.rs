//! The O(n²) sums over mode pairs of the right-hand side (docs/performance.md, issue 13),
//! with SIMD dispatched at run time (AVX2 + FMA through `pulp`, which faer already uses;
//! plain scalar code elsewhere).
//!
//! For each row k the sums over l of the pair constants ([`PairCoefficients`], 20 doubles
//! each, `repr(C)`) against q_l and q̇_l:
//!
//! * [`RowSums::q`] = Σ_l (C_kl, X_kl, aquad_kl, J2_kl, bh_kl) q_l — the first 16 doubles;
//! * [`RowSums::qd`] = Σ_l (C_kl, X_kl, W_kl) q̇_l — doubles 0..6 and 16..19.
//!
//! On AVX2 one pair is five 4-wide loads and seven fused multiply-adds (25 scalar ones
//! before, each a multiply and an add in the release profile's baseline x86-64); the sums
//! over l keep their order, so the result differs from the scalar loop only by the roundings
//! the fused multiply-add saves.

use crate::integrals::PairCoefficients;

/// The sums of one row k (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowSums {
    /// Σ_l q_l (C[0..3], X[3..6], aquad[6..9], J2[9..15], bh[15]).
    pub q: [f64; 16],
    /// Σ_l q̇_l (C[0..3], X[3..6], W[6..9]).
    pub qd: [f64; 9],
}

/// The sums of every row: `out[k]` for row k of `pairs` (n × n, row-major), n = `q.len()`.
pub(crate) fn row_sums(pairs: &[PairCoefficients], q: &[f64], qd: &[f64], out: &mut [RowSums]) {
    let n = q.len();
    debug_assert!(pairs.len() >= n * n && qd.len() == n && out.len() == n);
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        <pulp::x86::V3 as pulp::Simd>::vectorize(simd, Avx2RowSums { simd, pairs, q, qd, out });
        return;
    }
    row_sums_scalar(pairs, q, qd, out);
}

/// The portable loop (and the reference of the tests).
pub(crate) fn row_sums_scalar(pairs: &[PairCoefficients], q: &[f64], qd: &[f64], out: &mut [RowSums]) {
    let n = q.len();
    for (k, o) in out.iter_mut().enumerate() {
        let mut s = RowSums::default();
        for ((pc, &ql), &qdl) in pairs[k * n..(k + 1) * n].iter().zip(q).zip(qd) {
            let p = pc.as_array();
            for (acc, v) in s.q.iter_mut().zip(&p[..16]) {
                *acc += v * ql;
            }
            for (acc, v) in s.qd.iter_mut().zip(p[..6].iter().chain(&p[16..19])) {
                *acc += v * qdl;
            }
        }
        *o = s;
    }
}

#[cfg(target_arch = "x86_64")]
struct Avx2RowSums<'a> {
    simd: pulp::x86::V3,
    pairs: &'a [PairCoefficients],
    q: &'a [f64],
    qd: &'a [f64],
    out: &'a mut [RowSums],
}

#[cfg(target_arch = "x86_64")]
impl pulp::WithSimd for Avx2RowSums<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
        use pulp::f64x4;
        let Avx2RowSums { simd, pairs, q, qd, out } = self;
        let n = q.len();
        let load = |p: &[f64; 20], i: usize| f64x4(p[i], p[i + 1], p[i + 2], p[i + 3]);
        for (k, o) in out.iter_mut().enumerate() {
            let zero = simd.splat_f64x4(0.0);
            let (mut a0, mut a1, mut a2, mut a3) = (zero, zero, zero, zero);
            let (mut d0, mut d1, mut d4) = (zero, zero, zero);
            for ((pc, &ql), &qdl) in pairs[k * n..(k + 1) * n].iter().zip(q).zip(qd) {
                let p = pc.as_array();
                let (v0, v1, v2, v3, v4) = (load(p, 0), load(p, 4), load(p, 8), load(p, 12), load(p, 16));
                let (sq, sqd) = (simd.splat_f64x4(ql), simd.splat_f64x4(qdl));
                a0 = simd.mul_add_f64x4(v0, sq, a0);
                a1 = simd.mul_add_f64x4(v1, sq, a1);
                a2 = simd.mul_add_f64x4(v2, sq, a2);
                a3 = simd.mul_add_f64x4(v3, sq, a3);
                d0 = simd.mul_add_f64x4(v0, sqd, d0);
                d1 = simd.mul_add_f64x4(v1, sqd, d1);
                d4 = simd.mul_add_f64x4(v4, sqd, d4);
            }
            let lanes = |v: f64x4| [v.0, v.1, v.2, v.3];
            let (a0, a1, a2, a3) = (lanes(a0), lanes(a1), lanes(a2), lanes(a3));
            let (d0, d1, d4) = (lanes(d0), lanes(d1), lanes(d4));
            o.q = [a0[0], a0[1], a0[2], a0[3], a1[0], a1[1], a1[2], a1[3], a2[0], a2[1], a2[2], a2[3], a3[0], a3[1], a3[2], a3[3]];
            o.qd = [d0[0], d0[1], d0[2], d0[3], d1[0], d1[1], d4[0], d4[1], d4[2]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::examples::skewed_cross;
    use crate::{Formulation, ModalIntegrals};

    #[test]
    fn the_dispatched_sums_equal_the_scalar_loop_and_the_named_fields() {
        for n in [1, 3, 7, 10] {
            let body = skewed_cross(n, 8, 30.0);
            let ints = ModalIntegrals::new(&body, Formulation::Foreshortening);
            let q: Vec<f64> = (0..n).map(|k| 0.1 * (k as f64 + 1.0).sin()).collect();
            let qd: Vec<f64> = (0..n).map(|k| 1e-3 * (k as f64 + 2.0).cos()).collect();
            let mut fast = vec![RowSums::default(); n];
            let mut plain = vec![RowSums::default(); n];
            row_sums(&ints.pairs, &q, &qd, &mut fast);
            row_sums_scalar(&ints.pairs, &q, &qd, &mut plain);
            for k in 0..n {
                // The fields by name, as the right-hand side uses them.
                let row = &ints.pairs[k * n..(k + 1) * n];
                let dot = |f: &dyn Fn(&PairCoefficients) -> f64, v: &[f64]| row.iter().zip(v).map(|(p, x)| f(p) * x).sum::<f64>();
                for a in 0..3 {
                    assert!((plain[k].q[a] - dot(&|p| p.c[a], &q)).abs() <= 1e-15 * (1.0 + plain[k].q[a].abs()));
                    assert!((plain[k].q[3 + a] - dot(&|p| p.x[a], &q)).abs() <= 1e-15 * (1.0 + plain[k].q[3 + a].abs()));
                    assert!((plain[k].q[6 + a] - dot(&|p| p.aquad[a], &q)).abs() <= 1e-15 * (1.0 + plain[k].q[6 + a].abs()));
                    assert!((plain[k].qd[a] - dot(&|p| p.c[a], &qd)).abs() <= 1e-15 * (1.0 + plain[k].qd[a].abs()));
                    assert!((plain[k].qd[3 + a] - dot(&|p| p.x[a], &qd)).abs() <= 1e-15 * (1.0 + plain[k].qd[3 + a].abs()));
                    assert!((plain[k].qd[6 + a] - dot(&|p| p.w[a], &qd)).abs() <= 1e-15 * (1.0 + plain[k].qd[6 + a].abs()));
                }
                for e in 0..6 {
                    assert!((plain[k].q[9 + e] - dot(&|p| p.j2[e], &q)).abs() <= 1e-15 * (1.0 + plain[k].q[9 + e].abs()));
                }
                assert!((plain[k].q[15] - dot(&|p| p.bh, &q)).abs() <= 1e-15 * (1.0 + plain[k].q[15].abs()));
                // FMA against multiply-and-add: round-off only.
                for (a, b) in fast[k].q.iter().chain(&fast[k].qd).zip(plain[k].q.iter().chain(&plain[k].qd)) {
                    assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()), "n = {n}, row {k}: {a} vs {b}");
                }
            }
        }
    }
}

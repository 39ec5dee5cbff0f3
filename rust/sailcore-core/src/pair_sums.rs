//! The O(n²) part of the right-hand side: the 25 sums over l of the mode-pair constants that
//! Eqs. 31-37 and 19-21 need for every mode k (docs/formulation.md §13).
//!
//! For each mode k the right-hand side needs, with v = q or q̇,
//!
//! | sums (index in the output) | what | used for |
//! | --- | --- | --- |
//! | `CQ` (3), `CQD` (3) | Σ_l C_a,kl q_l, Σ_l C_a,kl q̇_l | S_f, C_t (Eqs. 31-32); q̇ᵀ C_a q̇ (Eq. 35) |
//! | `XQ` (3), `XQD` (3) | Σ_l X_kl q_l, Σ_l X_kl q̇_l | C_r (Eq. 33); Ċ_r q̇ (Eq. 36) |
//! | `WQD` (3) | Σ_l W_kl q̇_l | the Coriolis term of Q_f (Eq. 37) |
//! | `JQ` (6) | Σ_l J2_kl q_l (symmetric 3 × 3) | J_f, J̇_f, ∂(ωᵀJω)/∂q_k (Eq. 34) |
//! | `AQ` (3), `BHQ` (1) | Σ_l aquad_kl q_l, Σ_l bh_kl q_l | the pressure torque and modal force (Eqs. 19-21) |
//!
//! That is 25 matrix-vector products with the 19 n × n component matrices of the pair
//! constants.  [`PairTable`] stores them for those products: rows in blocks of eight
//! ([`BLOCK`], one AVX-512 register of f64), and for each block, each of five passes and
//! each column l, one 64-byte line per component of the pass holding it for the block's
//! eight rows.  Each pass streams one contiguous region once, and every multiply-add is a
//! SIMD lane-wise one with q_l or q̇_l broadcast (no horizontal sums).  [`pair_sums_scalar`] does it in any scalar (the dual numbers of the
//! linear models) and [`pair_sums_simd`] in f64 with explicit SIMD through `pulp`, chosen at
//! run time (AVX-512, AVX2 + FMA, or scalar code).  The two agree to round-off (fused
//! multiply-adds differ in the last bit), which the tests check on every path this
//! machine has.

use pulp::{Arch, Simd, WithSimd};

use crate::scalar::{c, Real};

/// Rows per block of the table: the f64 lanes of one AVX-512 register (two AVX2 ones).
pub const BLOCK: usize = 8;
/// Components stored per pair (k, l), in this order: C_a (3), X (3), W (3), J2 (6, as
/// xx, yy, zz, xy, xz, yz), aquad (3), bh (1).
pub const COMPONENTS: usize = 19;
/// Sums per mode (the table in the module docs).
pub const SUMS: usize = 25;

/// Offsets of the components in a pair's [`COMPONENTS`].
#[allow(dead_code)] // AQUAD and BH are read as J2 + 6 and J2 + 9 (one pass; tested)
pub(crate) mod component {
    pub const C: usize = 0;
    pub const X: usize = 3;
    pub const W: usize = 6;
    pub const J2: usize = 9;
    pub const AQUAD: usize = 15;
    pub const BH: usize = 18;
}

/// Offsets of the sums in the output (the table in the module docs).
pub(crate) mod sum {
    pub const CQ: usize = 0;
    pub const CQD: usize = 3;
    pub const XQ: usize = 6;
    pub const XQD: usize = 9;
    pub const WQD: usize = 12;
    pub const JQ: usize = 15;
    pub const AQ: usize = 21;
    pub const BHQ: usize = 24;
}

/// One pass of the kernels over the columns: `count` consecutive components from `first`,
/// contracted with q (sums from `with_q`) and/or q̇ (sums from `with_qd`).  The table
/// stores each pass's components together, so a pass streams one contiguous region; at
/// most six accumulators per pass and register, which AVX2's sixteen registers hold twice
/// over (the kernel unrolls two columns, [`Kernel`]).
#[derive(Clone, Copy, Debug)]
struct Pass {
    first: usize,
    count: usize,
    with_q: Option<usize>,
    with_qd: Option<usize>,
}

const PASSES: [Pass; 5] = [
    Pass { first: component::C, count: 3, with_q: Some(sum::CQ), with_qd: Some(sum::CQD) },
    Pass { first: component::X, count: 3, with_q: Some(sum::XQ), with_qd: Some(sum::XQD) },
    Pass { first: component::W, count: 3, with_q: None, with_qd: Some(sum::WQD) },
    // J2 xx, yy, zz, xy, xz.
    Pass { first: component::J2, count: 5, with_q: Some(sum::JQ), with_qd: None },
    // J2 yz, aquad (3), bh: sums JQ + 5, AQ, BHQ.
    Pass { first: component::J2 + 5, count: 5, with_q: Some(sum::JQ + 5), with_qd: None },
];

/// Eight f64 on one 64-byte cache line: one component of the eight rows of a block.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
struct Line([f64; BLOCK]);

/// The mode-pair constants of one body, laid out for the pair sums (module docs).
#[derive(Clone, Debug)]
pub struct PairTable {
    n: usize,
    blocks: usize,
    /// `[block][pass][l][component of the pass]`, each a [`Line`] of the block's eight rows
    /// (zero past n).
    lines: Vec<Line>,
    /// The SIMD instruction set of this machine, detected once.
    arch: Arch,
}

impl PairTable {
    /// The table of n modes whose pair (k, l) has the components `pair(k, l)`.
    pub(crate) fn new(n: usize, pair: impl Fn(usize, usize) -> [f64; COMPONENTS]) -> Self {
        let blocks = n.div_ceil(BLOCK);
        let mut table = PairTable { n, blocks, lines: vec![Line::default(); blocks * n * COMPONENTS], arch: Arch::new() };
        for k in 0..n {
            for l in 0..n {
                for (f, v) in pair(k, l).into_iter().enumerate() {
                    let at = table.line_of(f, k / BLOCK, l);
                    table.lines[at].0[k % BLOCK] = v;
                }
            }
        }
        table
    }

    /// Number of modes n.
    pub fn n_modes(&self) -> usize {
        self.n
    }

    /// Length of the output of the pair sums: [`SUMS`] values for each mode of each block
    /// of eight, `[block][sum][lane]` ([`output_index`](Self::output_index)).
    pub fn output_len(&self) -> usize {
        self.blocks * SUMS * BLOCK
    }

    /// Where sum s of mode k is in the output.
    #[inline(always)]
    pub fn output_index(s: usize, k: usize) -> usize {
        (k / BLOCK * SUMS + s) * BLOCK + k % BLOCK
    }

    /// Component f of pair (k, l).
    pub fn get(&self, f: usize, k: usize, l: usize) -> f64 {
        self.lines[self.line_of(f, k / BLOCK, l)].0[k % BLOCK]
    }

    /// The line of component f of column l in `block`.
    fn line_of(&self, f: usize, block: usize, l: usize) -> usize {
        let pass = PASSES.iter().position(|p| (p.first..p.first + p.count).contains(&f)).expect("every component is in a pass");
        let p = &PASSES[pass];
        self.pass_start(block, pass) + l * p.count + (f - p.first)
    }

    /// The first line of `pass` of `block`; the pass has n · count lines, column by column.
    #[inline(always)]
    fn pass_start(&self, block: usize, pass: usize) -> usize {
        let before: usize = PASSES[..pass].iter().map(|p| p.count).sum();
        (block * COMPONENTS + before) * self.n
    }

    /// The lines of `pass` of `block`.
    #[inline(always)]
    fn pass_lines(&self, block: usize, pass: usize) -> &[Line] {
        let start = self.pass_start(block, pass);
        &self.lines[start..start + PASSES[pass].count * self.n]
    }
}

/// The pair sums in any scalar, one lane at a time, into `out` (of
/// [`PairTable::output_len`], the padding left zero).  Each sum adds its terms in the
/// order l = 0, 1, ..., as the f64 code before the table did.
pub(crate) fn pair_sums_scalar<T: Real>(table: &PairTable, q: &[T], qd: &[T], out: &mut [T]) {
    let n = table.n;
    let out = &mut out[..table.output_len()];
    out.fill(T::zero());
    for block in 0..table.blocks {
        let rows = (n - block * BLOCK).min(BLOCK);
        let out = &mut out[block * SUMS * BLOCK..(block + 1) * SUMS * BLOCK];
        for (pass, p) in PASSES.iter().enumerate() {
            let lines = table.pass_lines(block, pass);
            for (l, column) in lines.chunks_exact(p.count).enumerate() {
                for (s0, v) in [(p.with_q, q[l]), (p.with_qd, qd[l])] {
                    let Some(s0) = s0 else { continue };
                    for (i, line) in column.iter().enumerate() {
                        let o = &mut out[(s0 + i) * BLOCK..(s0 + i) * BLOCK + rows];
                        for (o, &c_kl) in o.iter_mut().zip(&line.0) {
                            *o += c::<T>(c_kl) * v;
                        }
                    }
                }
            }
        }
    }
}

/// The pair sums in f64 with the widest SIMD this machine has (`pulp`'s run-time dispatch):
/// the same output as [`pair_sums_scalar`] to round-off.  `backward` runs the blocks and
/// their passes in the reverse order, which changes no result (every sum is made by one
/// pass, column by column) but lets a right-hand side that alternates it start on the lines
/// the last one left in L1 (docs/performance.md).
pub(crate) fn pair_sums_simd(table: &PairTable, q: &[f64], qd: &[f64], out: &mut [f64], backward: bool) {
    table.arch.dispatch(Kernel { table, q, qd, out, backward });
}

/// The kernel of [`pair_sums_simd`] for one instruction set `S`: per block and register of
/// rows, each pass accumulates lane-wise `component × broadcast(q_l or q̇_l)` over the
/// columns, two columns at a time into two sets of accumulators (a fused multiply-add
/// waits four cycles for its accumulator; twelve independent ones keep both units busy).
pub(crate) struct Kernel<'a> {
    pub table: &'a PairTable,
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub out: &'a mut [f64],
    pub backward: bool,
}

impl WithSimd for Kernel<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Kernel { table, q, qd, out, backward } = self;
        let n = table.n;
        let (q, qd, out) = (&q[..n], &qd[..n], &mut out[..table.output_len()]);
        if BLOCK / S::F64_LANES > 2 {
            // Narrower instruction sets take the scalar loop.
            return pair_sums_scalar(table, q, qd, out);
        }
        for i in 0..table.blocks {
            let block = if backward { table.blocks - 1 - i } else { i };
            let out: &mut [f64; SUMS * BLOCK] = (&mut out[block * SUMS * BLOCK..(block + 1) * SUMS * BLOCK]).try_into().expect("whole blocks");
            // A block's eight rows are one AVX-512 register or two AVX2 ones (`PART`:
            // which half; the second half reads the block's lines from L1).
            block_passes::<S, 0>(simd, table, block, q, qd, out, backward);
            if BLOCK / S::F64_LANES == 2 {
                block_passes::<S, 1>(simd, table, block, q, qd, out, backward);
            }
        }
    }
}

/// The five passes of one block for the register `PART` of its rows, in order or
/// backward.
#[inline(always)]
fn block_passes<S: Simd, const PART: usize>(simd: S, table: &PairTable, block: usize, q: &[f64], qd: &[f64], out: &mut [f64; SUMS * BLOCK], backward: bool) {
    let [c, x, w, j1, j2] = PASSES;
    let (q_, qd_) = (|p: Pass| p.with_q.unwrap_or(0), |p: Pass| p.with_qd.unwrap_or(0));
    for i in 0..PASSES.len() {
        match if backward { PASSES.len() - 1 - i } else { i } {
            0 => pass::<S, 3, 2, PART>(simd, table.pass_lines(block, 0), [q, qd], [q_(c), qd_(c)], out),
            1 => pass::<S, 3, 2, PART>(simd, table.pass_lines(block, 1), [q, qd], [q_(x), qd_(x)], out),
            2 => pass::<S, 3, 1, PART>(simd, table.pass_lines(block, 2), [qd], [qd_(w)], out),
            3 => pass::<S, 5, 1, PART>(simd, table.pass_lines(block, 3), [q], [q_(j1)], out),
            _ => pass::<S, 5, 1, PART>(simd, table.pass_lines(block, 4), [q], [q_(j2)], out),
        }
    }
}

/// Register `PART` of a line.
#[inline(always)]
fn part<S: Simd, const PART: usize>(line: &Line) -> S::f64s {
    S::as_simd_f64s(&line.0).0[PART]
}

/// One pass ([`PASSES`]) over the columns of one block for the register `PART` of its
/// rows: F components each contracted with V vectors, sums `s0[j] + i` for component i
/// and vector j.
#[inline(always)]
fn pass<S: Simd, const F: usize, const V: usize, const PART: usize>(simd: S, lines: &[Line], vectors: [&[f64]; V], s0: [usize; V], out: &mut [f64; SUMS * BLOCK]) {
    let zero = simd.splat_f64s(0.0);
    let (mut even, mut odd) = ([[zero; F]; V], [[zero; F]; V]);
    let mut columns = lines.chunks_exact(2 * F);
    for (pair, two) in columns.by_ref().enumerate() {
        let two: &[Line] = &two[..2 * F];
        for j in 0..V {
            let v = &vectors[j][2 * pair..2 * pair + 2];
            let (a, b) = (simd.splat_f64s(v[0]), simd.splat_f64s(v[1]));
            for i in 0..F {
                even[j][i] = simd.mul_add_e_f64s(part::<S, PART>(&two[i]), a, even[j][i]);
                odd[j][i] = simd.mul_add_e_f64s(part::<S, PART>(&two[F + i]), b, odd[j][i]);
            }
        }
    }
    let last = columns.remainder();
    if last.len() == F {
        for j in 0..V {
            let a = simd.splat_f64s(vectors[j][vectors[j].len() - 1]);
            for i in 0..F {
                even[j][i] = simd.mul_add_e_f64s(part::<S, PART>(&last[i]), a, even[j][i]);
            }
        }
    }
    for j in 0..V {
        for i in 0..F {
            let start = (s0[j] + i) * BLOCK + PART * S::F64_LANES;
            let (dst, _) = S::as_mut_simd_f64s(&mut out[start..start + S::F64_LANES]);
            dst[0] = simd.add_f64s(even[j][i], odd[j][i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pseudo-random value in [-0.5, 0.5) for component f of pair (k, l) (splitmix64 of a
    /// distinct key per (seed, f, k, l)).
    fn value(seed: u64, k: usize, l: usize, f: usize) -> f64 {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (((f as u64) << 40) | ((k as u64) << 20) | l as u64);
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        x ^= x >> 31;
        ((x >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    fn random_table(n: usize, seed: u64) -> PairTable {
        PairTable::new(n, |k, l| std::array::from_fn(|f| value(seed, k, l, f)))
    }

    /// What each sum is, by the table of the module docs: (component, with q̇).
    fn definition(s: usize) -> (usize, bool) {
        match s {
            s if s < sum::CQD => (component::C + s, false),
            s if s < sum::XQ => (component::C + s - sum::CQD, true),
            s if s < sum::XQD => (component::X + s - sum::XQ, false),
            s if s < sum::WQD => (component::X + s - sum::XQD, true),
            s if s < sum::JQ => (component::W + s - sum::WQD, true),
            s if s < sum::AQ => (component::J2 + s - sum::JQ, false),
            s if s < sum::BHQ => (component::AQUAD + s - sum::AQ, false),
            _ => (component::BH, false),
        }
    }

    /// The sums by their definition, in the layout of the output.
    fn by_definition(table: &PairTable, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let n = table.n_modes();
        let mut out = vec![0.0; table.output_len()];
        for s in 0..SUMS {
            let (f, with_qd) = definition(s);
            let v = if with_qd { qd } else { q };
            for k in 0..n {
                out[PairTable::output_index(s, k)] = (0..n).map(|l| table.get(f, k, l) * v[l]).sum();
            }
        }
        out
    }

    #[test]
    fn the_passes_make_every_sum_once_and_store_every_component() {
        let mut seen = [0; SUMS];
        let mut stored = [0; COMPONENTS];
        for p in PASSES {
            for i in 0..p.count {
                stored[p.first + i] += 1;
                for s0 in [p.with_q, p.with_qd].into_iter().flatten() {
                    seen[s0 + i] += 1;
                    let with_qd = Some(s0) == p.with_qd;
                    assert_eq!(definition(s0 + i), (p.first + i, with_qd), "sum {}", s0 + i);
                }
            }
        }
        assert_eq!(seen, [1; SUMS]);
        assert_eq!(stored, [1; COMPONENTS]);
        // `get` finds every value the table was built from (distinct values: two pairs or
        // components sharing a slot would lose one), and nothing else is stored but zeros.
        for n in [1, 7, 8, 9, 11, 17] {
            let table = random_table(n, 5);
            let mut seen = std::collections::HashSet::new();
            for f in 0..COMPONENTS {
                for k in 0..n {
                    for l in 0..n {
                        assert_eq!(table.get(f, k, l), value(5, k, l, f), "n = {n}, component {f}, pair ({k}, {l})");
                        assert!(seen.insert(value(5, k, l, f).to_bits()), "the test values are distinct");
                    }
                }
            }
            let stored = table.lines.iter().flat_map(|line| line.0).filter(|v| *v != 0.0).count();
            assert_eq!(stored, COMPONENTS * n * n, "n = {n}: every value once, the padding zero");
        }
        assert_eq!(std::mem::align_of::<Line>(), 64);
    }

    #[test]
    fn every_simd_path_of_this_machine_gives_the_sums_of_the_definition() {
        for n in [0, 1, 3, 7, 8, 9, 16, 20, 33] {
            let table = random_table(n, 3 + n as u64);
            let q: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
            let qd: Vec<f64> = (0..n).map(|k| (k as f64 * 0.91 + 0.2).cos()).collect();
            let expect = by_definition(&table, &q, &qd);
            let scale = 1e-15 * (n.max(1) as f64);
            let check = |out: &[f64], what: &str| {
                for (i, (a, b)) in out.iter().zip(&expect).enumerate() {
                    assert!((a - b).abs() <= scale, "{what}, n = {n}, entry {i}: {a} against {b}");
                }
            };
            let mut out = vec![f64::NAN; table.output_len()];
            pair_sums_scalar(&table, &q, &qd, &mut out);
            assert_eq!(out, expect, "the scalar path adds in the definition's order, n = {n}");
            let mut out = vec![f64::NAN; table.output_len()];
            pair_sums_simd(&table, &q, &qd, &mut out, false);
            check(&out, "dispatched");
            let mut backward = vec![f64::NAN; table.output_len()];
            pair_sums_simd(&table, &q, &qd, &mut backward, true);
            assert_eq!(backward, out, "the order of the blocks and passes changes no bit, n = {n}");
            let mut out = vec![f64::NAN; table.output_len()];
            Simd::vectorize(pulp::Scalar::new(), Kernel { table: &table, q: &q, qd: &qd, out: &mut out, backward: n % 2 == 1 });
            check(&out, "scalar instructions");
            #[cfg(target_arch = "x86_64")]
            {
                if let Some(simd) = pulp::x86::V3::try_new() {
                    let mut out = vec![f64::NAN; table.output_len()];
                    Simd::vectorize(simd, Kernel { table: &table, q: &q, qd: &qd, out: &mut out, backward: n % 2 == 1 });
                    check(&out, "AVX2");
                }
                if let Some(simd) = pulp::x86::V4::try_new() {
                    let mut out = vec![f64::NAN; table.output_len()];
                    Simd::vectorize(simd, Kernel { table: &table, q: &q, qd: &qd, out: &mut out, backward: n % 2 == 1 });
                    check(&out, "AVX-512");
                }
            }
        }
    }
}

/// The pair sums in the scalar `T`: the generic loop ([`pair_sums_scalar`]), which `f64`
/// replaces by its SIMD kernel ([`pair_sums_simd`]; `backward`: the order of its blocks,
/// which changes no result).
pub trait PairSums: Real {
    #[doc(hidden)]
    #[inline]
    fn pair_sums(table: &PairTable, q: &[Self], qd: &[Self], out: &mut [Self], _backward: bool) {
        pair_sums_scalar(table, q, qd, out)
    }
}

impl PairSums for f64 {
    #[inline]
    fn pair_sums(table: &PairTable, q: &[f64], qd: &[f64], out: &mut [f64], backward: bool) {
        pair_sums_simd(table, q, qd, out, backward)
    }
}

impl PairSums for num_dual::Dual64 {}

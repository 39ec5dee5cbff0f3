//! The O(n²) part of the right-hand side: the 28 sums over l of the mode-pair constants that
//! Eqs. 31-37 and 19-21 need for every mode k (docs/formulation.md §13).
//!
//! For each mode k the right-hand side needs, with v = q or q̇,
//!
//! | sums (index in the output) | what | used for |
//! | --- | --- | --- |
//! | `CQ` (3), `CQD` (3) | Σ_l C_a,kl q_l, Σ_l C_a,kl q̇_l | S_f, C_t (Eqs. 31-32); q̇ᵀ C_a q̇ (Eq. 35) |
//! | `DQ` (3), `DQD` (3) | Σ_l D_kl q_l, Σ_l D_kl q̇_l | C_r (Eq. 33, X = D − W); Ċ_r q̇ = q̇ᵀ D q̇ (Eq. 36) |
//! | `WQ` (3), `WQD` (3) | Σ_l W_kl q_l, Σ_l W_kl q̇_l | C_r; the Coriolis term of Q_f (Eq. 37) |
//! | `JQ` (6) | Σ_l J2_kl q_l (symmetric 3 × 3) | J_f, J̇_f, ∂(ωᵀJω)/∂q_k (Eq. 34) |
//! | `AQ` (3), `BHQ` (1) | Σ_l aquad_kl q_l, Σ_l bh_kl q_l | the pressure torque and modal force (Eqs. 19-21) |
//!
//! Here X_kl = ∂C_r[:, k]/∂q_l = D_kl − W_kl splits into its symmetric part D (the
//! foreshortening term) and the antisymmetric W_kl = Σ m φ_k × φ_l; C_a, D, J2, aquad and bh
//! are symmetric in (k, l).  So the sums are 28 matrix-vector products with 19 n × n
//! matrices, each symmetric or antisymmetric.  [`PairTable`] stores them for those
//! products, with the modes in blocks of eight ([`BLOCK`], one AVX-512 register of f64)
//! and one 64-byte [`Line`] holding one component for the eight rows of a block in one
//! column, in one of two layouts:
//!
//! - **dense** (n ≤ [`DENSE_UP_TO`]): every column of every block, grouped in five passes
//!   that each stream one contiguous region and accumulate `line × broadcast(v_l)` lane by
//!   lane; no horizontal sums.
//! - **symmetric** (larger n): only the tiles (I, J) of eight by eight with I ≤ J, half the
//!   bytes.  Each tile serves twice: forward (rows of I, `line × broadcast(v_l)`) and
//!   transposed (rows of J: `line ⊙ v_I` accumulated over I, one horizontal sum per column
//!   at the end).  Above about n = 40 the kernel is bound by the bytes it streams from L2,
//!   where halving them pays for the horizontal sums (docs/performance.md).
//!
//! [`pair_sums_scalar`] does it in any scalar (the dual numbers of the linear models) and
//! [`pair_sums_simd`] in f64 with explicit SIMD through `pulp`, chosen at run time
//! (AVX-512, AVX2 + FMA, or the scalar loop).  They agree to round-off (fused multiply-adds
//! and the order of the partial sums), which the tests check on every path this machine has.

use pulp::{Arch, Simd, WithSimd};

use crate::dynamics::{c, Real};

/// Rows per block of the table: the f64 lanes of one AVX-512 register (two AVX2 ones).
pub const BLOCK: usize = 8;
/// Components stored per pair (k, l), in this order: C_a (3), D (3), W (3), J2 (6, as
/// xx, yy, zz, xy, xz, yz), aquad (3), bh (1).
pub const COMPONENTS: usize = 19;
/// Sums per mode (the table in the module docs).
pub const SUMS: usize = 28;
/// Largest n stored densely; above it the symmetric layout (module docs).
pub const DENSE_UP_TO: usize = 40;

/// Offsets of the components in a pair's [`COMPONENTS`].
#[allow(dead_code)] // AQUAD and BH are read as J2 + 6 and J2 + 9 (one group; tested)
pub(crate) mod component {
    pub const C: usize = 0;
    pub const D: usize = 3;
    pub const W: usize = 6;
    pub const J2: usize = 9;
    pub const AQUAD: usize = 15;
    pub const BH: usize = 18;
}

/// Offsets of the sums in the output (the table in the module docs).
pub(crate) mod sum {
    pub const CQ: usize = 0;
    pub const CQD: usize = 3;
    pub const DQ: usize = 6;
    pub const DQD: usize = 9;
    pub const WQ: usize = 12;
    pub const WQD: usize = 15;
    pub const JQ: usize = 18;
    pub const AQ: usize = 24;
    pub const BHQ: usize = 27;
}

/// A group of consecutive components with the sums it makes: with q (sums from `with_q`)
/// and/or q̇ (from `with_qd`); W is antisymmetric.  In the dense layout each group is one
/// pass over the columns (at most six accumulators a register, which AVX2's sixteen hold
/// twice over, for the two interleaved columns of [`dense_pass`]).
#[derive(Clone, Copy, Debug)]
struct Group {
    first: usize,
    count: usize,
    with_q: usize,
    with_qd: Option<usize>,
}

const GROUPS: [Group; 5] = [
    Group { first: component::C, count: 3, with_q: sum::CQ, with_qd: Some(sum::CQD) },
    Group { first: component::D, count: 3, with_q: sum::DQ, with_qd: Some(sum::DQD) },
    Group { first: component::W, count: 3, with_q: sum::WQ, with_qd: Some(sum::WQD) },
    // J2 xx, yy, zz, xy, xz.
    Group { first: component::J2, count: 5, with_q: sum::JQ, with_qd: None },
    // J2 yz, aquad (3), bh: sums JQ + 5, AQ, BHQ.
    Group { first: component::J2 + 5, count: 5, with_q: sum::JQ + 5, with_qd: None },
];

/// The group of component f and f's place in it.
fn group_of(f: usize) -> (usize, usize) {
    let g = GROUPS.iter().position(|g| (g.first..g.first + g.count).contains(&f)).expect("every component is in a group");
    (g, f - GROUPS[g].first)
}

/// ±1: how component f changes when k and l swap.
fn swap_sign(f: usize) -> f64 {
    if (component::W..component::W + 3).contains(&f) {
        -1.0
    } else {
        1.0
    }
}

/// Eight f64 on one 64-byte cache line: one component of the eight rows of a block.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
struct Line([f64; BLOCK]);

/// How the lines are laid out (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Storage {
    /// `[block][group][l][component of the group]`.
    Dense,
    /// `[column block J][component][row block I ≤ J][column of the tile]`.
    Symmetric,
}

/// The mode-pair constants of one body, laid out for the pair sums (module docs).
#[derive(Clone, Debug)]
pub struct PairTable {
    n: usize,
    blocks: usize,
    storage: Storage,
    /// Zero past n.
    lines: Vec<Line>,
    /// The SIMD instruction set of this machine, detected once.
    arch: Arch,
}

impl PairTable {
    /// The table of n modes whose pair (k, l) has the components `pair(k, l)`, in the
    /// order of [`COMPONENTS`]; W must be antisymmetric and the others symmetric in (k, l)
    /// (the symmetric layout reads only k ≤ l within the tiles it keeps).
    pub(crate) fn new(n: usize, pair: impl Fn(usize, usize) -> [f64; COMPONENTS]) -> Self {
        let storage = if n <= DENSE_UP_TO { Storage::Dense } else { Storage::Symmetric };
        Self::with_storage(n, storage, pair)
    }

    fn with_storage(n: usize, storage: Storage, pair: impl Fn(usize, usize) -> [f64; COMPONENTS]) -> Self {
        let blocks = n.div_ceil(BLOCK);
        let len = match storage {
            Storage::Dense => blocks * n * COMPONENTS,
            Storage::Symmetric => blocks * (blocks + 1) / 2 * COMPONENTS * BLOCK,
        };
        let mut table = PairTable { n, blocks, storage, lines: vec![Line::default(); len], arch: Arch::new() };
        for k in 0..n {
            for l in 0..n {
                if storage == Storage::Symmetric && k / BLOCK > l / BLOCK {
                    continue;
                }
                for (f, v) in pair(k, l).into_iter().enumerate() {
                    let (at, lane) = table.place(f, k, l);
                    table.lines[at].0[lane] = v;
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
        if self.storage == Storage::Symmetric && k / BLOCK > l / BLOCK {
            return swap_sign(f) * self.get(f, l, k);
        }
        let (at, lane) = self.place(f, k, l);
        self.lines[at].0[lane]
    }

    /// The line and lane of component f of pair (k, l) (k's block ≤ l's when symmetric).
    fn place(&self, f: usize, k: usize, l: usize) -> (usize, usize) {
        let (block, lane) = (k / BLOCK, k % BLOCK);
        match self.storage {
            Storage::Dense => {
                let (g, i) = group_of(f);
                (self.group_start(block, g) + l * GROUPS[g].count + i, lane)
            }
            Storage::Symmetric => (self.tile_start(f, block, l / BLOCK) + l % BLOCK, lane),
        }
    }

    /// Dense: the first line of group g of `block`; the group has n · count lines, column
    /// by column.
    #[inline(always)]
    fn group_start(&self, block: usize, g: usize) -> usize {
        let before: usize = GROUPS[..g].iter().map(|g| g.count).sum();
        (block * COMPONENTS + before) * self.n
    }

    /// Dense: the lines of group g of `block`.
    #[inline(always)]
    fn group_lines(&self, block: usize, g: usize) -> &[Line] {
        let start = self.group_start(block, g);
        &self.lines[start..start + GROUPS[g].count * self.n]
    }

    /// Symmetric: the first of the eight lines (columns) of tile (i, j) of component f.
    #[inline(always)]
    fn tile_start(&self, f: usize, i: usize, j: usize) -> usize {
        (j * (j + 1) / 2 * COMPONENTS + f * (j + 1) + i) * BLOCK
    }

    /// Symmetric: the tiles (0..=j, j) of component f, eight lines each.
    #[inline(always)]
    fn tile_column(&self, f: usize, j: usize) -> &[Line] {
        let start = self.tile_start(f, 0, j);
        &self.lines[start..start + (j + 1) * BLOCK]
    }
}

/// The pair sums in any scalar into `out` (of [`PairTable::output_len`], the padding left
/// zero), by their definition: each sum adds its terms in the order l = 0, 1, ...
pub(crate) fn pair_sums_scalar<T: Real>(table: &PairTable, q: &[T], qd: &[T], out: &mut [T]) {
    let n = table.n;
    let out = &mut out[..table.output_len()];
    out.fill(T::zero());
    for g in GROUPS {
        for i in 0..g.count {
            let f = g.first + i;
            for k in 0..n {
                let (mut with_q, mut with_qd) = (T::zero(), T::zero());
                for l in 0..n {
                    let c_kl = c::<T>(table.get(f, k, l));
                    with_q += c_kl * q[l];
                    with_qd += c_kl * qd[l];
                }
                out[PairTable::output_index(g.with_q + i, k)] = with_q;
                if let Some(s) = g.with_qd {
                    out[PairTable::output_index(s + i, k)] = with_qd;
                }
            }
        }
    }
}

/// The pair sums in f64 with the widest SIMD this machine has (`pulp`'s run-time dispatch):
/// the same output as [`pair_sums_scalar`] to round-off.
pub(crate) fn pair_sums_simd(table: &PairTable, q: &[f64], qd: &[f64], out: &mut [f64]) {
    table.arch.dispatch(Kernel { table, q, qd, out });
}

/// The kernel of [`pair_sums_simd`] for one instruction set `S`.
pub(crate) struct Kernel<'a> {
    pub table: &'a PairTable,
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub out: &'a mut [f64],
}

impl WithSimd for Kernel<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Kernel { table, q, qd, out } = self;
        let n = table.n;
        let (q, qd, out) = (&q[..n], &qd[..n], &mut out[..table.output_len()]);
        // A block's eight rows are one AVX-512 register or two AVX2 ones (`PART`: which
        // half; the second pass over a half reads the lines from L1).  Narrower
        // instruction sets take the scalar loop.
        match (BLOCK / S::F64_LANES, table.storage) {
            (1, Storage::Dense) => dense::<S, 0>(simd, table, q, qd, out),
            (2, Storage::Dense) => {
                dense::<S, 0>(simd, table, q, qd, out);
                dense::<S, 1>(simd, table, q, qd, out);
            }
            (1, Storage::Symmetric) => {
                out.fill(0.0);
                symmetric::<S, 0>(simd, table, q, qd, out);
            }
            (2, Storage::Symmetric) => {
                out.fill(0.0);
                symmetric::<S, 0>(simd, table, q, qd, out);
                symmetric::<S, 1>(simd, table, q, qd, out);
            }
            _ => pair_sums_scalar(table, q, qd, out),
        }
    }
}

/// Register `PART` of a line.
#[inline(always)]
fn part<S: Simd, const PART: usize>(line: &Line) -> S::f64s {
    S::as_simd_f64s(&line.0).0[PART]
}

/// The register `PART` of a block's values (eight, from `at`) in the output or a vector.
#[inline(always)]
fn lanes<S: Simd, const PART: usize>(block: &[f64]) -> S::f64s {
    S::as_simd_f64s(&block[PART * S::F64_LANES..(PART + 1) * S::F64_LANES]).0[0]
}

/// Dense layout: the five passes of every block for the register `PART` of its rows.
#[inline(always)]
fn dense<S: Simd, const PART: usize>(simd: S, table: &PairTable, q: &[f64], qd: &[f64], out: &mut [f64]) {
    let [c, d, w, j1, j2] = GROUPS;
    let qd_of = |g: Group| g.with_qd.unwrap_or(0);
    for block in 0..table.blocks {
        let out: &mut [f64; SUMS * BLOCK] = (&mut out[block * SUMS * BLOCK..(block + 1) * SUMS * BLOCK]).try_into().expect("whole blocks");
        dense_pass::<S, 3, 2, PART>(simd, table.group_lines(block, 0), [q, qd], [c.with_q, qd_of(c)], out);
        dense_pass::<S, 3, 2, PART>(simd, table.group_lines(block, 1), [q, qd], [d.with_q, qd_of(d)], out);
        dense_pass::<S, 3, 2, PART>(simd, table.group_lines(block, 2), [q, qd], [w.with_q, qd_of(w)], out);
        dense_pass::<S, 5, 1, PART>(simd, table.group_lines(block, 3), [q], [j1.with_q], out);
        dense_pass::<S, 5, 1, PART>(simd, table.group_lines(block, 4), [q], [j2.with_q], out);
    }
}

/// One dense pass over the columns of one block for the register `PART` of its rows: F
/// components each contracted with V vectors, sums `s0[j] + i` for component i and vector
/// j; two columns at a time into two sets of accumulators (a fused multiply-add waits four
/// cycles for its accumulator; twelve independent ones keep both units busy).
#[inline(always)]
fn dense_pass<S: Simd, const F: usize, const V: usize, const PART: usize>(simd: S, lines: &[Line], vectors: [&[f64]; V], s0: [usize; V], out: &mut [f64; SUMS * BLOCK]) {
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

/// Symmetric layout, register `PART` of the rows: for each column block J, component and
/// vector, the tiles (I < J, J) forward into the output rows of I (read, updated, written
/// back) and transposed into eight accumulators for the columns of J, then the diagonal
/// tile forward, then the eight horizontal sums into the rows of J.  `out` starts zeroed.
#[inline(always)]
fn symmetric<S: Simd, const PART: usize>(simd: S, table: &PairTable, q: &[f64], qd: &[f64], out: &mut [f64]) {
    let n = table.n;
    for j in 0..table.blocks {
        let cols = (n - j * BLOCK).min(BLOCK);
        for g in GROUPS {
            for i in 0..g.count {
                let f = g.first + i;
                let tiles = table.tile_column(f, j);
                let sign = swap_sign(f);
                for (v, s) in [(q, Some(g.with_q + i)), (qd, g.with_qd.map(|s| s + i))] {
                    let Some(s) = s else { continue };
                    let zero = simd.splat_f64s(0.0);
                    let mut transposed = [zero; BLOCK];
                    let vj: [S::f64s; BLOCK] = std::array::from_fn(|l| simd.splat_f64s(if l < cols { v[j * BLOCK + l] } else { 0.0 }));
                    let (off_diagonal, diagonal) = tiles.split_at(j * BLOCK);
                    for (ib, tile) in off_diagonal.chunks_exact(BLOCK).enumerate() {
                        // Row block ib < j is whole (only the last block is partial).
                        let vi = lanes::<S, PART>(&v[ib * BLOCK..(ib + 1) * BLOCK]);
                        let at = (ib * SUMS + s) * BLOCK;
                        // Four partial sums: one chain of eight fused multiply-adds would
                        // wait 32 cycles per tile.
                        let mut forward = [lanes::<S, PART>(&out[at..at + BLOCK]), zero, zero, zero];
                        for l in 0..BLOCK {
                            let line = part::<S, PART>(&tile[l]);
                            forward[l % 4] = simd.mul_add_e_f64s(line, vj[l], forward[l % 4]);
                            transposed[l] = simd.mul_add_e_f64s(line, vi, transposed[l]);
                        }
                        let (dst, _) = S::as_mut_simd_f64s(&mut out[at + PART * S::F64_LANES..at + (PART + 1) * S::F64_LANES]);
                        dst[0] = simd.add_f64s(simd.add_f64s(forward[0], forward[1]), simd.add_f64s(forward[2], forward[3]));
                    }
                    let at = (j * SUMS + s) * BLOCK;
                    let mut forward = [lanes::<S, PART>(&out[at..at + BLOCK]), zero, zero, zero];
                    for l in 0..BLOCK {
                        forward[l % 4] = simd.mul_add_e_f64s(part::<S, PART>(&diagonal[l]), vj[l], forward[l % 4]);
                    }
                    let (dst, _) = S::as_mut_simd_f64s(&mut out[at + PART * S::F64_LANES..at + (PART + 1) * S::F64_LANES]);
                    dst[0] = simd.add_f64s(simd.add_f64s(forward[0], forward[1]), simd.add_f64s(forward[2], forward[3]));
                    if j > 0 {
                        for (l, acc) in transposed.iter().enumerate().take(cols) {
                            out[at + l] += sign * simd.reduce_sum_f64s(*acc);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table of n modes with (anti)symmetric random components, in `storage`.
    fn random_table(n: usize, seed: u64, storage: Storage) -> PairTable {
        let value = |k: usize, l: usize, f: usize| {
            let (a, b) = (k.min(l), k.max(l));
            let x = (seed.wrapping_mul(6364136223846793005) ^ ((a * 131 + b * 17 + f * 7) as u64).wrapping_mul(1442695040888963407)) >> 11;
            let v = (x as f64 / (1u64 << 53) as f64) - 0.5;
            if k > l {
                swap_sign(f) * v
            } else if k == l && swap_sign(f) < 0.0 {
                0.0
            } else {
                v
            }
        };
        PairTable::with_storage(n, storage, |k, l| std::array::from_fn(|f| value(k, l, f)))
    }

    /// What each sum is, by the table of the module docs: (component, with q̇).
    fn definition(s: usize) -> (usize, bool) {
        let (first_sum, component, with_qd) = [
            (sum::CQ, component::C, false),
            (sum::CQD, component::C, true),
            (sum::DQ, component::D, false),
            (sum::DQD, component::D, true),
            (sum::WQ, component::W, false),
            (sum::WQD, component::W, true),
            (sum::JQ, component::J2, false),
            (sum::AQ, component::AQUAD, false),
            (sum::BHQ, component::BH, false),
        ]
        .into_iter()
        .rev()
        .find(|&(first, _, _)| first <= s)
        .expect("sum 0 is CQ");
        (component + s - first_sum, with_qd)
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
    fn the_groups_make_every_sum_once_and_store_every_component() {
        let mut seen = [0; SUMS];
        let mut stored = [0; COMPONENTS];
        for g in GROUPS {
            for i in 0..g.count {
                stored[g.first + i] += 1;
                for (s0, with_qd) in [(Some(g.with_q), false), (g.with_qd, true)] {
                    let Some(s0) = s0 else { continue };
                    seen[s0 + i] += 1;
                    assert_eq!(definition(s0 + i), (g.first + i, with_qd), "sum {}", s0 + i);
                }
            }
        }
        assert_eq!(seen, [1; SUMS]);
        assert_eq!(stored, [1; COMPONENTS]);
        assert_eq!(std::mem::align_of::<Line>(), 64);
    }

    #[test]
    fn both_layouts_keep_every_value() {
        for n in [1, 7, 8, 9, 17, 24, 41] {
            let dense = random_table(n, 5, Storage::Dense);
            let symmetric = random_table(n, 5, Storage::Symmetric);
            for f in 0..COMPONENTS {
                for k in 0..n {
                    for l in 0..n {
                        assert_eq!(dense.get(f, k, l), symmetric.get(f, k, l), "n = {n}, component {f}, pair ({k}, {l})");
                        assert_eq!(dense.get(f, k, l), swap_sign(f) * dense.get(f, l, k));
                    }
                }
            }
            // Half the lines, less the diagonal tiles.
            let blocks = n.div_ceil(BLOCK);
            assert_eq!(symmetric.lines.len(), blocks * (blocks + 1) / 2 * COMPONENTS * BLOCK);
        }
        assert_eq!(random_table(DENSE_UP_TO, 1, Storage::Dense).storage, PairTable::new(DENSE_UP_TO, |_, _| [0.0; COMPONENTS]).storage);
        assert_eq!(PairTable::new(DENSE_UP_TO + 1, |_, _| [0.0; COMPONENTS]).storage, Storage::Symmetric);
    }

    #[test]
    fn every_simd_path_of_this_machine_gives_the_sums_of_the_definition() {
        for storage in [Storage::Dense, Storage::Symmetric] {
            for n in [0, 1, 3, 7, 8, 9, 16, 20, 33, 50] {
                let table = random_table(n, 3 + n as u64, storage);
                let q: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
                let qd: Vec<f64> = (0..n).map(|k| (k as f64 * 0.91 + 0.2).cos()).collect();
                let expect = by_definition(&table, &q, &qd);
                let scale = 1e-15 * (n.max(1) as f64);
                let check = |out: &[f64], what: &str| {
                    for (i, (a, b)) in out.iter().zip(&expect).enumerate() {
                        assert!((a - b).abs() <= scale, "{what}, {storage:?}, n = {n}, entry {i}: {a} against {b}");
                    }
                };
                let mut out = vec![f64::NAN; table.output_len()];
                pair_sums_scalar(&table, &q, &qd, &mut out);
                assert_eq!(out, expect, "the scalar path adds in the definition's order, {storage:?}, n = {n}");
                let mut out = vec![f64::NAN; table.output_len()];
                pair_sums_simd(&table, &q, &qd, &mut out);
                check(&out, "dispatched");
                #[cfg(target_arch = "x86_64")]
                {
                    if let Some(simd) = pulp::x86::V3::try_new() {
                        let mut out = vec![f64::NAN; table.output_len()];
                        Simd::vectorize(simd, Kernel { table: &table, q: &q, qd: &qd, out: &mut out });
                        check(&out, "AVX2");
                    }
                    if let Some(simd) = pulp::x86::V4::try_new() {
                        let mut out = vec![f64::NAN; table.output_len()];
                        Simd::vectorize(simd, Kernel { table: &table, q: &q, qd: &qd, out: &mut out });
                        check(&out, "AVX-512");
                    }
                }
            }
        }
    }
}

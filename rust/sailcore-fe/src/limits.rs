//! Size limits: what a model of given parameters costs, estimated before anything is
//! built, so that `boom_elements = 10^7` or `film_divisions = 100000` is refused with a
//! message instead of aborting on allocation or being killed.
//!
//! The estimates are upper-bound-style counts from the mesh formulas of `sail::build` and
//! `mesh::tile_triangle` (4 film quadrants; kites: 6 d² triangles and ≤ 3 (d + 1)² nodes per
//! quadrant; uniform: d² triangles and (d + 1)(d + 2)/2 nodes), 6 dofs per node, the
//! lower-triangle stiffness pattern (81/2 entries per triangle, 144/2 per beam, one per
//! dof) and a Cholesky fill of `log2(dofs)` times the pattern (nested-dissection-like
//! growth of a 2D mesh), 16 bytes per stored entry (value + index).

use crate::error::{FeError, Result};
use crate::params::{FilmTiling, SailParams};

/// Largest model accepted, nodes.
pub const MAX_NODES: u64 = 2_000_000;
/// Largest estimated memory of model + tangent + factorisation accepted, bytes (4 GiB).
pub const MAX_BYTES: u64 = 4 << 30;
/// Largest number of modes the analysis computes: the Krylov–Schur projected problem is a
/// dense (4 (n_modes + extra))² eigenproblem per restart, O(n³); 200 keeps it to seconds.
pub const MAX_MODES: usize = 200;

/// What a model of given parameters costs (estimates, see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeEstimate {
    /// Nodes (hub, beams, films).
    pub nodes: u64,
    /// Degrees of freedom (6 per node).
    pub dofs: u64,
    /// Stored entries of the lower-triangle tangent.
    pub stiffness_nonzeros: u64,
    /// Stored entries of its Cholesky factor.
    pub factor_nonzeros: u64,
    /// Memory of model, tangent and factorisation, bytes.
    pub bytes: u64,
    /// Nodes contributed by the booms and the mast (`boom_elements`, `mast_elements`).
    pub beam_nodes: u64,
    /// Nodes contributed by the films (`film_divisions`).
    pub film_nodes: u64,
}

/// The size of the model `params` describe, before building it (saturating arithmetic:
/// absurd parameters give huge, not wrapped, numbers).
pub fn estimate_size(params: &SailParams) -> SizeEstimate {
    let d = params.film_divisions as u64;
    let (tri_q, nodes_q) = match params.film_tiling {
        FilmTiling::Kites => (6u64.saturating_mul(d.saturating_mul(d)), 3u64.saturating_mul(d.saturating_add(1).saturating_mul(d.saturating_add(1)))),
        FilmTiling::Uniform => (d.saturating_mul(d), d.saturating_add(1).saturating_mul(d.saturating_add(2)) / 2),
    };
    let film_nodes = 4u64.saturating_mul(nodes_q);
    let triangles = 4u64.saturating_mul(tri_q);
    let beams = 4u64.saturating_mul(params.boom_elements as u64).saturating_add(params.mast_elements as u64);
    let beam_nodes = beams;
    let nodes = film_nodes.saturating_add(beam_nodes).saturating_add(1);
    let dofs = 6u64.saturating_mul(nodes);
    let stiffness_nonzeros = triangles.saturating_mul(41).saturating_add(beams.saturating_mul(72)).saturating_add(dofs);
    let fill = (64 - dofs.max(2).leading_zeros()) as u64; // ⌈log2(dofs)⌉
    let factor_nonzeros = stiffness_nonzeros.saturating_mul(fill);
    // pattern + values of K (twice: assembly and matrix) + factor + ~20 dof vectors
    let bytes = stiffness_nonzeros.saturating_mul(32).saturating_add(factor_nonzeros.saturating_mul(16)).saturating_add(dofs.saturating_mul(160));
    SizeEstimate { nodes, dofs, stiffness_nonzeros, factor_nonzeros, bytes, beam_nodes, film_nodes }
}

/// [`estimate_size`], refused with [`FeError::InvalidParameter`] naming the parameter that
/// dominates (`boom_elements`, `mast_elements` or `film_divisions`) when the model would
/// exceed [`MAX_NODES`] nodes or [`MAX_BYTES`] bytes.
pub fn check_size(params: &SailParams) -> Result<SizeEstimate> {
    let e = estimate_size(params);
    if e.nodes > MAX_NODES || e.bytes > MAX_BYTES {
        let boom = 4u64.saturating_mul(params.boom_elements as u64);
        let field = if e.film_nodes >= e.beam_nodes {
            "film_divisions"
        } else if boom >= params.mast_elements as u64 {
            "boom_elements"
        } else {
            "mast_elements"
        };
        let value = match field {
            "film_divisions" => params.film_divisions,
            "boom_elements" => params.boom_elements,
            _ => params.mast_elements,
        };
        return Err(FeError::InvalidParameter {
            field: field.into(),
            expected: format!(
                "a model within {MAX_NODES} nodes and {} GiB of model + factorisation",
                MAX_BYTES >> 30
            ),
            got: format!(
                "{value}, which needs about {} nodes, {} dofs, {} stiffness and {} factor nonzeros, {:.3e} bytes",
                e.nodes, e.dofs, e.stiffness_nonzeros, e.factor_nonzeros, e.bytes as f64
            ),
        });
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_sail_is_small_and_absurd_sizes_are_refused_by_name() {
        let p = SailParams::default();
        let e = check_size(&p).unwrap();
        assert!(e.nodes < 5_000 && e.bytes < 100 << 20, "{e:?}");
        let m = crate::sail::build(&p).unwrap();
        assert!(m.n_nodes() as u64 <= e.nodes && m.n_dof as u64 <= e.dofs, "{} nodes {} dofs vs {e:?}", m.n_nodes(), m.n_dof);
        for (params, field) in [
            (SailParams { boom_elements: 10_000_000, ..p.clone() }, "boom_elements"),
            (SailParams { film_divisions: 100_000, ..p.clone() }, "film_divisions"),
            (SailParams { film_divisions: usize::MAX, ..p.clone() }, "film_divisions"),
            (SailParams { mast_elements: 10_000_000, ..p.clone() }, "mast_elements"),
        ] {
            let t = std::time::Instant::now();
            let err = crate::sail::build(&params).unwrap_err();
            assert!(t.elapsed().as_secs_f64() < 0.5);
            let msg = err.to_string();
            assert!(matches!(&err, FeError::InvalidParameter { field: f, .. } if f == field), "{msg}");
            assert!(msg.contains("nodes") && msg.contains("bytes") && msg.contains("GiB"), "{msg}");
        }
        // A large but feasible film is accepted by the estimate.
        assert!(check_size(&SailParams { film_divisions: 60, ..p }).is_ok());
    }
}

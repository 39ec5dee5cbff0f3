//! Global assembly of internal forces and the tangent stiffness on the free dofs.
//!
//! The sparsity pattern (lower triangle, free dofs only: the hub's six are removed) and each
//! element's scatter positions are computed once; every evaluation then writes straight
//! into the value array of a faer `SparseColMat`.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use crate::model::Model;

const SKIP: u32 = u32::MAX;

/// Pattern and scatter maps of one model.
#[derive(Clone, Debug)]
pub struct Assembly {
    /// Global dof of each free index (n_free).
    pub free_dofs: Vec<usize>,
    /// Lower-triangle pattern of the free tangent (n_free × n_free).
    pub symbolic: SymbolicSparseColMat<usize>,
    /// Value position of each free diagonal entry (n_free).
    pub diag: Vec<usize>,
    membrane_pos: Vec<u32>,
    cable_pos: Vec<u32>,
    beam_pos: Vec<u32>,
}

/// Global dofs of a membrane element (9).
pub fn membrane_dofs(m: &Model, e: usize) -> [usize; 9] {
    let n = m.membranes[e].nodes;
    std::array::from_fn(|k| m.dof(n[k / 3], k % 3))
}

/// Global dofs of a cable (6).
pub fn cable_dofs(m: &Model, e: usize) -> [usize; 6] {
    let n = m.cables[e].nodes;
    std::array::from_fn(|k| m.dof(n[k / 3], k % 3))
}

/// Global dofs of a beam (12): `[u1, θ1, u2, θ2]`.
pub fn beam_dofs(m: &Model, e: usize) -> [usize; 12] {
    let n = m.beams[e].nodes;
    std::array::from_fn(|k| m.dof(n[k / 6], k % 6))
}

/// Element states found by one evaluation.
#[derive(Clone, Debug, Default)]
pub struct Counts {
    /// Slack cables.
    pub slack_cables: usize,
}

impl Assembly {
    /// Build the pattern of `model` without its fixed dofs.
    pub fn new(model: &Model) -> Self {
        let mut free_index = vec![usize::MAX; model.n_dof];
        let mut free_dofs = Vec::new();
        for d in 0..model.n_dof {
            if model.fixed_dofs.binary_search(&d).is_err() {
                free_index[d] = free_dofs.len();
                free_dofs.push(d);
            }
        }
        let n_free = free_dofs.len();
        let mut entries: Vec<(usize, usize)> = (0..n_free).map(|i| (i, i)).collect();
        let mut add_element = |dofs: &[usize]| {
            for &a in dofs {
                for &b in dofs {
                    let (r, c) = (free_index[a], free_index[b]);
                    if r != usize::MAX && c != usize::MAX && r >= c {
                        entries.push((c, r));
                    }
                }
            }
        };
        for e in 0..model.membranes.len() {
            add_element(&membrane_dofs(model, e));
        }
        for e in 0..model.cables.len() {
            add_element(&cable_dofs(model, e));
        }
        for e in 0..model.beams.len() {
            add_element(&beam_dofs(model, e));
        }
        entries.sort_unstable();
        entries.dedup();
        let mut col_ptr = vec![0usize; n_free + 1];
        for &(c, _) in &entries {
            col_ptr[c + 1] += 1;
        }
        for c in 0..n_free {
            col_ptr[c + 1] += col_ptr[c];
        }
        let row_idx: Vec<usize> = entries.iter().map(|&(_, r)| r).collect();
        let position = |r: usize, c: usize| -> usize {
            let col = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            col_ptr[c] + col.binary_search(&r).expect("entry in pattern")
        };
        let scatter = |dofs: &[usize], out: &mut Vec<u32>| {
            for &a in dofs {
                for &b in dofs {
                    let (r, c) = (free_index[a], free_index[b]);
                    out.push(if r != usize::MAX && c != usize::MAX && r >= c { position(r, c) as u32 } else { SKIP });
                }
            }
        };
        let mut membrane_pos = Vec::with_capacity(81 * model.membranes.len());
        for e in 0..model.membranes.len() {
            scatter(&membrane_dofs(model, e), &mut membrane_pos);
        }
        let mut cable_pos = Vec::new();
        for e in 0..model.cables.len() {
            scatter(&cable_dofs(model, e), &mut cable_pos);
        }
        let mut beam_pos = Vec::new();
        for e in 0..model.beams.len() {
            scatter(&beam_dofs(model, e), &mut beam_pos);
        }
        let diag = (0..n_free).map(|i| position(i, i)).collect();
        let symbolic = SymbolicSparseColMat::new_checked(n_free, n_free, col_ptr, None, row_idx);
        Assembly { free_dofs, symbolic, diag, membrane_pos, cable_pos, beam_pos }
    }

    /// Number of free dofs.
    pub fn n_free(&self) -> usize {
        self.free_dofs.len()
    }

    /// Number of stored (lower) entries.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// A matrix with this pattern and values `vals`.
    pub fn matrix(&self, vals: Vec<f64>) -> SparseColMat<usize, f64> {
        SparseColMat::new(self.symbolic.clone(), vals)
    }

    /// Internal force `f_int` (n_dof, written) and, when `k` is given, the lower free
    /// tangent values (nnz, overwritten) at global displacements `u` (n_dof).
    pub fn evaluate(&self, model: &Model, u: &[f64], f_int: &mut [f64], mut k: Option<&mut [f64]>) -> Counts {
        f_int.iter_mut().for_each(|v| *v = 0.0);
        if let Some(k) = k.as_deref_mut() {
            k.iter_mut().for_each(|v| *v = 0.0);
        }
        let mut counts = Counts::default();
        for (e, el) in model.membranes.iter().enumerate() {
            let dofs = membrane_dofs(model, e);
            let ue: [[f64; 3]; 3] = std::array::from_fn(|a| std::array::from_fn(|i| u[dofs[3 * a + i]]));
            let out = el.evaluate(&model.film, &ue);
            for (a, &d) in dofs.iter().enumerate() {
                f_int[d] += out.force[a];
            }
            if let Some(k) = k.as_deref_mut() {
                let pos = &self.membrane_pos[81 * e..81 * (e + 1)];
                for a in 0..9 {
                    for b in 0..9 {
                        let p = pos[9 * a + b];
                        if p != SKIP {
                            k[p as usize] += out.stiffness[a][b];
                        }
                    }
                }
            }
        }
        for (e, el) in model.cables.iter().enumerate() {
            let dofs = cable_dofs(model, e);
            let u1 = [u[dofs[0]], u[dofs[1]], u[dofs[2]]];
            let u2 = [u[dofs[3]], u[dofs[4]], u[dofs[5]]];
            let out = el.evaluate(u1, u2);
            if out.stress == 0.0 {
                counts.slack_cables += 1;
            }
            for (a, &d) in dofs.iter().enumerate() {
                f_int[d] += out.force[a];
            }
            if let Some(k) = k.as_deref_mut() {
                let pos = &self.cable_pos[36 * e..36 * (e + 1)];
                for a in 0..6 {
                    for b in 0..6 {
                        let p = pos[6 * a + b];
                        if p != SKIP {
                            k[p as usize] += out.stiffness[a][b];
                        }
                    }
                }
            }
        }
        for (e, el) in model.beams.iter().enumerate() {
            let dofs = beam_dofs(model, e);
            let de: [f64; 12] = std::array::from_fn(|a| u[dofs[a]]);
            let out = el.evaluate(&de);
            for (a, &d) in dofs.iter().enumerate() {
                f_int[d] += out.force[a];
            }
            if let Some(k) = k.as_deref_mut() {
                let pos = &self.beam_pos[144 * e..144 * (e + 1)];
                for a in 0..12 {
                    for b in 0..12 {
                        let p = pos[12 * a + b];
                        if p != SKIP {
                            k[p as usize] += out.stiffness[a][b];
                        }
                    }
                }
            }
        }
        counts
    }
}

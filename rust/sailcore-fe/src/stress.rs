//! Film stress measures at a displacement state.

use crate::elements::membrane::von_mises;
use crate::elements::FilmState;
use crate::model::Model;

/// Extremes of the film's Cauchy von Mises stress, Pa, over elements (constant per CST).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilmStress {
    /// Minimum von Mises, Pa.
    pub min_von_mises: f64,
    /// Maximum von Mises, Pa.
    pub max_von_mises: f64,
    /// Minimum minor principal stress, Pa (≥ 0 for the tension-field law).
    pub min_principal: f64,
    /// Elements taut, wrinkled, slack.
    pub states: [usize; 3],
}

/// Per-element `(σ1, σ2, state)` (Cauchy principal, Pa) at global displacements `u`.
pub fn element_stresses(model: &Model, u: &[f64]) -> Vec<(f64, f64, FilmState)> {
    model
        .membranes
        .iter()
        .map(|m| {
            let ue: [[f64; 3]; 3] = std::array::from_fn(|a| std::array::from_fn(|i| u[model.dof(m.nodes[a], i)]));
            let out = m.evaluate(&model.film, &ue);
            let (s1, s2) = m.cauchy_principal(out.stress, &ue);
            (s1, s2, out.state)
        })
        .collect()
}

/// Extremes over the film.
pub fn film_stress(model: &Model, u: &[f64]) -> FilmStress {
    let mut out = FilmStress { min_von_mises: f64::INFINITY, max_von_mises: 0.0, min_principal: f64::INFINITY, states: [0; 3] };
    for (s1, s2, st) in element_stresses(model, u) {
        let vm = von_mises(s1, s2);
        out.min_von_mises = out.min_von_mises.min(vm);
        out.max_von_mises = out.max_von_mises.max(vm);
        out.min_principal = out.min_principal.min(s2);
        out.states[st as usize] += 1;
    }
    out
}

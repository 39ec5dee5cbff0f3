//! Shared by the integration tests: a state that is nowhere special.

use sailcore_core::Model;

/// Moved to `position` (m), turned, deformed (q ∝ `scale`), moving and spinning: no term of
/// the equations vanishes by symmetry.
pub fn generic_state(model: &Model, scale: f64, position: [f64; 3]) -> Vec<f64> {
    let lay = model.layout();
    let mut y = vec![0.0; lay.dim()];
    y[lay.position()].copy_from_slice(&position);
    let l = [0.9_f64, 0.2, -0.3, 0.1];
    let norm = l.iter().map(|v| v * v).sum::<f64>().sqrt();
    for (yi, li) in y[lay.quaternion()].iter_mut().zip(l) {
        *yi = li / norm;
    }
    for (k, q) in y[lay.q()].iter_mut().enumerate() {
        *q = scale * (0.3 + 0.1 * k as f64) * if k % 2 == 0 { 1.0 } else { -1.0 };
    }
    for (k, qd) in y[lay.qdot()].iter_mut().enumerate() {
        *qd = scale * 0.05 * (1.0 + k as f64).sin();
    }
    y[lay.velocity()].copy_from_slice(&[0.01, 0.02, -0.015]);
    y[lay.omega()].copy_from_slice(&[0.02, -0.01, 0.03]);
    y
}

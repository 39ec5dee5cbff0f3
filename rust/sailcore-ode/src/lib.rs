//! Placeholder module root; the integrator is written in `dopri5.rs`.

//! Explicit adaptive Runge-Kutta integrators for `dy/dt = f(t, y)` on plain `&[f64]`
//! states: Dormand-Prince 5(4) ([`Dopri5`], scipy's `RK45`) and Dormand-Prince 8(5,3)
//! ([`Dop853`], scipy's `DOP853`, for tight tolerances), with dense output, exact stop
//! times and a per-step report, plus fixed-step steps for control loops.
//!
//! Design (after diffsol's stepper and nyx's propagator/instance split):
//!
//! * [`OdeSystem`]: the system, `rhs(t, y, dydt)`, which may fail ([`RhsError`]).
//! * [`ExplicitRk<M>`]: the integrator instance for a method `M: `[`RkMethod`]; it owns its
//!   state and scratch, sized once by [`new`](ExplicitRk::new); nothing is allocated after
//!   that, and the system is a generic parameter (no dynamic dispatch).
//! * Stepping: [`init`](ExplicitRk::init), [`set_stop_time`](ExplicitRk::set_stop_time),
//!   [`step`](ExplicitRk::step) → [`StepReport`],
//!   [`interpolate_into`](ExplicitRk::interpolate_into).
//! * [`Stepper`]: the one stepping interface every method implements (the explicit pairs
//!   and [`Lawson45`]), with the one driver: [`integrate`](Stepper::integrate) to an end
//!   time with output at `t_eval`, [`integrate_every_step`](Stepper::integrate_every_step).
//! * Fixed step: [`step_fixed`](ExplicitRk::step_fixed),
//!   [`step_fixed_substeps`](ExplicitRk::step_fixed_substeps).
//!
//! The algorithms follow `scipy.integrate.RK45` and `DOP853` step for step (same tableaus,
//! error norms, controller, first-step selection and interpolants), so step counts and
//! `nfev` agree with scipy's (tests/scipy_counts.rs, tests/dop853.rs); see [`controller`],
//! [`tableau`] and [`dop853`]. For DOP853 the dense output costs three more evaluations per
//! step, paid only when asked for ([`prepare_dense`](ExplicitRk::prepare_dense), which
//! `integrate` calls for the steps that hold an output time, as scipy's `solve_ivp` does).
//!
//! ```
//! use std::ops::ControlFlow;
//! use sailcore_ode::{Dopri5, FnSystem, Options, Stepper};
//!
//! // y' = -y, y(0) = 1
//! let mut sys = FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
//! let mut rk = Dopri5::new(1, Options::with_tol(1e-8, 1e-10)).unwrap();
//! rk.init(0.0, &[1.0]).unwrap();
//! let mut ys = Vec::new();
//! let out = rk
//!     .integrate(&mut sys, 2.0, &[0.5, 1.0, 2.0], |_i, _t, y| {
//!         ys.push(y[0]);
//!         ControlFlow::Continue(())
//!     })
//!     .unwrap();
//! assert_eq!(rk.t(), 2.0);
//! assert!((ys[1] - (-1.0f64).exp()).abs() < 1e-8);
//! assert_eq!(out.stats.nfev, 2 + 6 * (out.stats.nsteps + out.stats.nrejected));
//! ```
//!
//! Stepping, with control updates as stop times (the right-hand side jumps there):
//!
//! ```
//! use sailcore_ode::{Dopri5, OdeSystem, Options, RhsError};
//!
//! /// x'' = u, state (x, v), with a held control u.
//! struct Thrust {
//!     u: f64,
//! }
//! impl OdeSystem for Thrust {
//!     fn dim(&self) -> usize {
//!         2
//!     }
//!     fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), RhsError> {
//!         dy[0] = y[1];
//!         dy[1] = self.u;
//!         Ok(())
//!     }
//! }
//!
//! let mut sys = Thrust { u: 0.0 };
//! let mut rk = Dopri5::new(2, Options::with_tol(1e-9, 1e-12))?;
//! rk.init(0.0, &[0.0, 0.0])?;
//! let mut mid = [0.0; 2];
//! for k in 0..4 {
//!     sys.u = if k % 2 == 0 { 1.0 } else { -1.0 }; // bang-bang, updated every 0.5 s
//!     rk.set_stop_time(0.5 * (k + 1) as f64)?;
//!     loop {
//!         let report = rk.step(&mut sys)?;
//!         // Dense output anywhere in the step just taken, no allocation.
//!         rk.interpolate_into(0.5 * (report.t_old + report.t_new), &mut mid)?;
//!         if report.stop_reached {
//!             break;
//!         }
//!     }
//! }
//! assert_eq!(rk.t(), 2.0); // bit for bit
//! assert!((rk.y()[0] - 0.5).abs() < 1e-12 && rk.y()[1].abs() < 1e-12);
//! # Ok::<(), sailcore_ode::OdeError>(())
//! ```

#[doc(hidden)]
pub mod alloc_count;
pub mod controller;
mod dense;
pub mod dop853;
pub mod dop853_coefficients;
mod error;
mod fixed;
pub mod lawson;
mod num;
mod options;
mod solver;
mod stats;
mod stepper;
mod system;
pub mod tableau;

pub use dop853::{Dop853, DormandPrince853};
pub use lawson::{Lawson45, LinearFlow};
pub use error::{IntegrateError, OdeError, RhsError};
pub use num::{compact_numbers, Num};
pub use options::{Atol, Options};
pub use solver::{Dopri5, ExplicitRk};
pub use stats::Stats;
pub use stepper::{IntegrateOutcome, IntegrateStatus, StepReport, Stepper};
pub use system::{FnSystem, OdeSystem};
pub use tableau::{DormandPrince54, RkMethod};

//! sailcore-core: the reduced floating-frame model of a flexible spacecraft after
//! Li, Ma & Wang, "Reduced Model for Flexible Solar Sail Dynamics", JSR 48(4), 2011.
//!
//! Three kinds of object, never mixed: the model ([`ModalBody`], [`ModalIntegrals`],
//! [`Model`]; immutable, shareable), the state (a plain value) and the workspace (private
//! scratch sized once).  A [`Simulator`] holds a shared model, its state and workspace, and
//! optionally a [`PrescribedMotion`] of the body frame.  The derivation the code implements
//! is `docs/formulation.md`; equation numbers in comments refer to the paper.

pub mod batch;
pub mod beam_fe;
pub mod body;
pub mod dynamics;
pub mod error;
pub mod examples;
pub mod integrals;
pub mod layout;
pub mod interrupt;
pub mod limits;
pub mod linear;
pub mod loads;
pub mod modal_flow;
pub mod model;
pub mod nonlinear;
pub mod pair_sums;
pub mod prescribed;
pub mod scalar;
pub mod simulator;

pub use body::{BodyData, Connectivity, MassProperties, ModalBody, Orthonormalization, PathTreeGuess};
pub use dynamics::{Controls, Drive, Invariants, Workspace};
pub use layout::Layout;
pub use error::{catch_panic, CoreError};
pub use interrupt::{Interrupt, InterruptFlag, InterruptHandle, POLL_EVALUATIONS};
/// Compact number printing of messages (re-exported from `sailcore-ode`).
pub use sailcore_ode::{compact_numbers, Num};
pub use integrals::{Formulation, ModalIntegrals, NodeTerms};
pub use linear::{Discretization, Input, LinearModel, Output};
pub use loads::{LoadSpec, NodeRef, PressureLaw, SolarScale, StiffnessTable, PAPER_PRESSURE, SOLAR_LUMINOSITY, SPEED_OF_LIGHT};
pub use model::Model;
pub use nonlinear::{NonlinearData, NonlinearTerms};
pub use prescribed::PrescribedMotion;
pub use simulator::{Method, RunOptions, RunOutcome, Simulator, State, Trajectory};

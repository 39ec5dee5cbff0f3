//! sailcore-core: the reduced floating-frame model of a flexible spacecraft after
//! Li, Ma & Wang, "Reduced Model for Flexible Solar Sail Dynamics", JSR 48(4), 2011.
//!
//! Three kinds of object, never mixed: the model ([`ModalBody`], [`ModalIntegrals`],
//! [`Model`]; immutable, shareable), the state (a plain value) and the workspace (private
//! scratch sized once).  The derivation the code implements is `docs/formulation.md`;
//! equation numbers in comments refer to the paper.

pub mod batch;
pub mod body;
pub mod dynamics;
pub mod error;
#[doc(hidden)]
pub mod fixtures;
pub mod integrals;
pub mod loads;
pub mod model;
pub mod simulator;

pub use body::{BodyData, MassProperties, ModalBody};
pub use dynamics::{Controls, Invariants, Layout, Workspace};
pub use error::CoreError;
pub use integrals::{Formulation, ModalIntegrals, NodeTerms};
pub use loads::{LoadSpec, PressureLaw, StiffnessTable, PAPER_PRESSURE, SOLAR_LUMINOSITY, SPEED_OF_LIGHT};
pub use model::{Model, PrescribedMotion};
pub use simulator::{Method, RunOptions, RunOutcome, Simulator, State, Trajectory};

//! Finite element model of the five-point connected square solar sail of Li, Ma & Wang
//! (2011), Sec. III: booms and mast as 3D beams, films as tension-field membrane triangles,
//! cables as prestressed trusses, point masses; geometrically nonlinear statics with the hub
//! fixed; prestressed modes by sparse shift-invert Lanczos; export as a
//! [`sailcore_core::ModalBody`].  Derivations and validation: `docs/structure.md`.

// Element kernels index small fixed arrays by their mathematical indices (node a, component
// i, dof k); iterator chains would hide the formulas.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod assembly;
pub mod calculix;
pub mod elements;
pub mod error;
pub mod export;
pub mod force_pass;
pub mod limits;
pub mod loads;
pub mod mesh;
pub mod model;
pub mod modes;
pub mod params;
pub mod reduction;
pub mod sail;
pub mod statics;
pub mod stress;
pub mod transient;

pub use analysis::{analyze, analyze_interruptible, frequency_table, frequency_table_interruptible, Analysis, AnalysisOptions, ReferenceState};
pub use calculix::{calculix_deck, DeckOptions};
pub use error::{FeError, Result};
pub use limits::{check_size, estimate_size, SizeEstimate, MAX_BYTES, MAX_MODES, MAX_NODES};
pub use model::{lump_masses, Lumped, Model};
pub use reduction::{condensed_restoring_force, nonlinear_body, NonlinearFit, NonlinearOptions};
pub use transient::{transient, FreeSail, NodeSet, Stepper, TransientOptions, TransientReport, TransientRun};
pub use params::{CornerPlacement, FilmLaw, FilmTiling, Material, ParamValue, SailParams, WrinkleTangent};
/// The paper's solar pressure at 1.5254e11 m, Pa (the core's one definition).
pub use sailcore_core::PAPER_PRESSURE;

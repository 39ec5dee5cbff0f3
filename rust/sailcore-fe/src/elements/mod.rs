//! Element kernels: each maps nodal displacements to internal forces and a tangent.
//!
//! All are total Lagrangian about the flat reference configuration; nothing allocates.

pub mod beam;
pub mod membrane;
pub mod truss;
pub mod wrinkling;

pub use beam::{Beam, BeamSection};
pub use membrane::{Membrane, MembraneMaterial};
pub use truss::Truss;
pub use wrinkling::FilmState;

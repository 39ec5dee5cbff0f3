//! Element kernels: each maps nodal displacements to internal forces and a tangent.
//!
//! All are total Lagrangian about the flat reference configuration; nothing allocates.
//! [`corotational`] is the beam for large rigid motion (the transient analysis).

pub mod beam;
pub mod corotational;
pub mod membrane;
pub mod truss;
pub mod wrinkling;

pub use beam::{Beam, BeamSection};
pub use membrane::{Membrane, MembraneMaterial};
pub use truss::Truss;
pub use wrinkling::FilmState;

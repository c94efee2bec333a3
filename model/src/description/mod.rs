//! The description of an isolator: its TOML, its geometry and axial force
//! solution, the preload's geometric stiffness and tabulated foundations.

// The TOML description and its validation (docs/configuration.md).
pub mod config;
// Changes to a description by dotted paths of its TOML.
pub mod edit;
// Limb lines, G and the axial force solution (Eq. 1–11).
pub mod geometry;
// The geometric stiffness of the static preload (docs/model.md §3.1).
pub mod preload;
// A foundation given as a table of its 6×6 transverse mobility.
pub mod tabulated;
// A foundation given by its normal modes at the joints.
pub mod modal_foundation;
// Universal files: nodes and normal modes of a finite-element or test model.
pub mod uff;

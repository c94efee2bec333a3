//! # isolator-model
//!
//! The mobility model of a weakly coupled parallel multi-DIM isolator, after
//! "Mobility matrix of a weakly coupled parallel multi-DIM isolator based on
//! axial force solution": a rigid source on six spring-damper limbs (3-2-1)
//! on a clamped circular plate. Conventions, preset and formulations follow
//! the project's `docs/model.md`: SI units, z down, axial forces positive in
//! tension, complex amplitudes with e^{jωt}.
//!
//! * [`config`] — the TOML description and its validation.
//! * [`geometry`] — limb lines, G and the axial force solution (Eq. 1–11).
//! * [`system`] — source α, limbs β, foundation γ, both couplings (Eq. 29–37),
//!   power flows (Eq. 38–39).
//! * [`preload`] — the geometric stiffness of the static preload (optional).
//! * [`plate`], [`bessel`] — the clamped plate's modes, Green's function and
//!   residual flexibility.
//! * [`sweep`] — allocation-free frequency sweeps.
//! * [`statespace`] — the time-domain realisation (M, C, K; first-order form)
//!   and the coupled system's modes.
//! * [`experiment`], [`rig`] — power flow from measured force and
//!   acceleration (Welch), and a virtual hammer-test rig.
//! * [`timedomain`] — its exact stepping under held inputs and an internal
//!   cosine excitation, with exact energies.

// Unsafe code is denied everywhere but in `kernels`, whose two calls into
// the AVX2 compilation are guarded by the run-time feature check.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod bessel;
pub mod components;
pub mod config;
mod dense6;
pub mod dynamics;
pub mod error;
pub mod experiment;
pub mod geometry;
#[allow(unsafe_code)]
mod kernels;
pub(crate) mod modal;
pub mod plate;
pub mod portable;
pub mod preload;
pub mod rig;
pub mod statespace;
pub mod statics;
mod structured;
pub mod sweep;
pub mod system;
pub mod tabulated;
pub mod timedomain;

/// The names of a wrench's six components at a point, in the project's
/// order (forces, then moments; Eq. 12): the one spelling every crate uses.
pub const WRENCH: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// The names of a twist's six components (velocities, then angular
/// velocities; Eq. 13).
pub const TWIST: [&str; 6] = ["vx", "vy", "vz", "wx", "wy", "wz"];

/// Complex number type used throughout.
pub type C64 = num_complex::Complex64;

pub use config::IsolatorConfig;
pub use error::Error;
pub use system::{Model, Response};

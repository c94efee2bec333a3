//! # isolator-model
//!
//! The mobility model of a weakly coupled parallel multi-DIM isolator, after
//! "Mobility matrix of a weakly coupled parallel multi-DIM isolator based on
//! axial force solution": a rigid source on six spring-damper limbs (3-2-1)
//! on a clamped circular plate. Conventions, preset and formulations follow
//! the project's `docs/model.md`: SI units, z down, axial forces positive in
//! tension, complex amplitudes with e^{jωt}.
//!
//! The crate is in five folders (and the studies on top), one floor each; every module keeps its
//! path at the crate root (`isolator_model::system`, …) through the
//! re-exports below. The map of the whole project is ARCHITECTURE.md.
//!
//! * [`numerics`] — Bessel functions, 6×6 elimination, real modal forms
//!   (dense and structured), the output kernels, portable elementary
//!   functions.
//! * [`description`] — what an isolator is: [`config`] (the TOML and its
//!   validation), [`edit`] (changes by dotted paths), [`geometry`] (G and the axial forces, Eq. 1–11),
//!   [`preload`] (its geometric stiffness), [`tabulated`] (a foundation as a
//!   table).
//! * [`frequency`] — [`system`] (α, β, γ, both couplings, Eq. 22–39),
//!   [`plate`] (the clamped plate), [`statics`] (the static state),
//!   [`sweep`] (allocation-free sweeps), [`variants`] (many designs on one
//!   grid).
//! * [`time`] — [`statespace`] (M, C, K; modes), [`timedomain`] (exact
//!   stepping, energies), [`dynamics`] (the FMUs' one contract),
//!   [`components`] (mount, source, plate for co-simulation), [`rig`] (the
//!   virtual hammer test).
//! * [`experiment`] — power flow from measured force and acceleration
//!   (Welch): recordings, the estimator, the experiment description.
//! * [`study`] — design studies: Monte-Carlo tolerances and grids over
//!   any value of the description, judged by metrics and constraints.
//! * [`documents`] — the results as JSON values (a case, the statics,
//!   the modes, the state-space model): what the command prints and the
//!   Python package returns.
//! * [`error`] — the one error type.

// Unsafe code is denied everywhere but in `numerics::kernels`: its calls
// into the AVX2+FMA compilation are guarded by the run-time feature check,
// its aligned buffers are viewed as slices, and its loads and stores are
// the intrinsics' own.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod description;
pub mod documents;
pub mod error;
pub mod experiment;
pub mod frequency;
pub mod numerics;
pub mod study;
pub mod time;

pub use description::{config, edit, geometry, modal_foundation, preload, tabulated, uff};
pub use frequency::{modal_mobility, plate, statics, sweep, system, variants};
pub use numerics::{bessel, portable};
pub(crate) use numerics::{dense6, kernels, modal, structured};
pub use time::{components, dynamics, rig, statespace, timedomain};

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

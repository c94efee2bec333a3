//! The time domain: the realisation, its exact stepping, the one contract
//! of the FMUs' models, the components and the virtual test rig.

// The three components (mount, source, plate) integrated separately, for co-simulation.
pub mod components;
// The one contract of the four time-domain models (step, states, derivatives, Jacobians).
pub mod dynamics;
// A virtual hammer-test rig on the time-domain model.
pub mod rig;
// The realisation `M q̈ + C q̇ + K q` and its first-order form; the coupled modes.
pub mod statespace;
// Exact stepping under held inputs and a cosine excitation, with exact energies.
pub mod timedomain;

//! The frequency domain: the substructures, their coupling, power flow and
//! sweeps.

// A foundation's normal modes at joints that move in three directions.
pub mod modal_mobility;
// The clamped circular plate: modes, Green's function, residual flexibility (Eq. 28).
pub mod plate;
// The static state under the source's weight on a rigid base.
pub mod statics;
// Allocation-free frequency sweeps of every quantity of a harmonic case.
pub mod sweep;
// Source α (Eq. 22), limbs β (Eq. 27), foundation γ (Eq. 28), both
// couplings (Eq. 29–37), power flows (Eq. 38–39).
pub mod system;
// Many designs on one grid, with what they share assembled once.
pub mod variants;

//! Numerics the model stands on, none of them specific to isolators.

// Bessel functions of integer order (the clamped plate's modes).
pub mod bessel;
// Allocation-free 6×6 complex Gaussian elimination.
pub(crate) mod dense6;
// The dense kernels of the time-domain reads and steps (AVX2+FMA where the
// CPU has them, checked at run time; the only module allowed `unsafe`).
#[allow(unsafe_code)]
pub(crate) mod kernels;
// The real modal form of a state matrix by the dense Schur path.
pub(crate) mod modal;
// Elementary functions with the same bits on every platform.
pub mod portable;
// The real modal form of a block-diagonal-plus-low-rank state matrix.
pub(crate) mod structured;

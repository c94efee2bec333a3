//! Test support shared by the workspace's tests (a dev-dependency only,
//! never a dependency of a shipped crate):
//!
//! - [`Lcg`], the seeded 64-bit linear congruential generator the unit and
//!   integration tests draw their random inputs from, with the output
//!   mappings they use ([`Lcg::uniform`], [`Lcg::centred`],
//!   [`Lcg::signed`], [`Lcg::next_u32`], [`Lcg::below`], ...), and
//!   [`XorShift64`], the xorshift generator of the FMU harness tests;
//!   the same seed gives the same numbers on every platform and in every
//!   build, so a failing case is reproduced by its seed;
//! - [`counting_alloc`], a global allocator over the system allocator that
//!   counts allocations ([`Counting`], [`allocations_in`]), for the tests
//!   that prove a hot path allocates nothing. A global allocator has to be
//!   declared by the binary itself, so each such test binary still declares
//!   `#[global_allocator] static A: test_support::Counting =
//!   test_support::Counting;` (the example in [`counting_alloc`]).
//!
//! The model's own production noise generator (the virtual test rig's) is
//! not this one: it is part of the model, not of its tests.

pub mod counting_alloc;
pub mod rng;

pub use counting_alloc::{Counting, allocations, allocations_in, reset};
pub use rng::{Lcg, XorShift64};

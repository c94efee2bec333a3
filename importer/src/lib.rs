//! A generic FMI importer for tests: unpacks an `.fmu` safely, reads its
//! model description, loads the binary of this platform and drives it
//! exactly as an importer does, through the C functions only — the 44 of
//! FMI 2.0 ([`fmi2`]) and the 75 of FMI 3.0 ([`fmi3`]), two siblings over
//! one [`loader`]; the SSP reader ([`ssp`]) and a co-simulation master
//! ([`master`]); an implicit integrator for model exchange
//! ([`integrate`]); and the inspection of the shipped binaries (ELF, PE,
//! Mach-O: [`binaries`]). Nothing here knows the isolator.

#![allow(non_snake_case, clippy::missing_safety_doc)]

pub mod binaries;
pub mod fmi2;
pub mod fmi3;
pub mod integrate;
pub mod loader;
pub mod master;
pub mod ssp;

pub use fmi2::*;
pub use loader::{
    LogMessage, MAX_ENTRY_BYTES, MAX_TOTAL_BYTES, Scratch, file_uri, scratch_dir, unpack, unpack_limited,
};

/// fmi2Status values.
pub const OK: i32 = 0;
/// fmi2Warning.
pub const WARNING: i32 = 1;
/// fmi2Discard.
pub const DISCARD: i32 = 2;
/// fmi2Error.
pub const ERROR: i32 = 3;
/// fmi2Fatal.
pub const FATAL: i32 = 4;

/// fmuType fmi2ModelExchange.
pub const MODEL_EXCHANGE: i32 = 0;
/// fmuType fmi2CoSimulation.
pub const CO_SIMULATION: i32 = 1;

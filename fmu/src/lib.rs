//! # isolator-fmu
//!
//! The isolator of `isolator-model` as FMI 2.0 and FMI 3.0 FMUs
//! (co-simulation and model exchange in one binary): `MultiDimIsolator` and
//! its three components, all four served by the same library — which one
//! an instance is follows from the GUID (FMI 3.0: the instantiation token)
//! the importer passes. One core under two sibling shims:
//!
//! * `fmu_schema` (re-exported as [`variables`], [`guid`]) — the variable
//!   tables, declared once, shared with the packager;
//! * [`engine`] — the model behind an instance, one
//!   [`isolator_model::dynamics::Dynamics`] per FMU;
//! * [`instance`] — one instance as safe Rust, split by job: the phases
//!   and their masks, the logger, getting and setting, co-simulation, model
//!   exchange, FMU states; its messages in its API's words
//!   ([`instance::Call`]);
//! * [`boundary`] — what every exported function stands on: the guard
//!   (null check, `catch_unwind`, phase mask, typed error to the logger),
//!   C arrays and strings, the configuration in the resources;
//! * [`ffi2`] and [`ffi3`] — the 44 fmi2 and the 75 fmi3 `extern "C"`
//!   functions, two thin sibling shims over the boundary and the instance;
//! * [`state`] — serialized FMU states; [`location`] — the resource URI as
//!   a POSIX or Windows folder.
//!
//! What an importer reads (modelDescription.xml, documentation) is rendered
//! by the packager (`cargo xtask fmu`) from the same tables.

pub mod boundary;
pub mod engine;
pub mod ffi2;
pub mod ffi3;
mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod location;
pub mod state;

pub use fmi2::fmi2Status;
pub use fmu_schema::{guid, variables};

//! # isolator-fmu
//!
//! The isolator of `isolator-model` as an FMI 2.0 co-simulation FMU,
//! `MultiDimIsolator`. Layers:
//!
//! * [`variables`] — the variable table, listed once: names, value
//!   references, causalities, units, descriptions, defaults, ranges;
//! * [`instance`] — one instance as safe Rust: the state machine,
//!   parameters, inputs, the exact stepper ([`isolator_model::timedomain`]);
//! * `ffi` — the 34 `extern "C"` functions, a thin shim around [`instance`];
//! * [`description`] — modelDescription.xml and documentation from the table
//!   (used by `cargo xtask fmu`); [`guid`] — the content-derived GUID;
//!   [`state`] — serialized FMU states; [`location`] — the resource
//!   URI as a POSIX or Windows folder.

pub mod description;
pub mod engine;
pub mod ffi;
mod fmi2;
pub mod guid;
pub mod instance;
pub mod location;
pub mod state;
pub mod variables;

pub use fmi2::fmi2Status;

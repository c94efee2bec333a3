//! # isolator-fmu-schema
//!
//! What the four FMUs are, as data, shared by the run-time library
//! (`fmu/`, the cdylib an importer loads) and the packager (`xtask/`,
//! which renders `modelDescription.xml` from it) so that neither reaches
//! into the other:
//!
//! * [`variables`] — the declarative variable tables and the parameter set;
//! * [`guid`] — the content-derived GUID;
//! * [`api`] — the exported FMI functions and the log categories;
//! * [`fmi3`] — the FMI 3.0 view of a table: array variables, `time`, input derivatives.

pub mod api;
pub mod fmi3;
pub mod guid;
pub mod variables;

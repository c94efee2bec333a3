//! # isolator-fmu-schema
//!
//! What the four FMUs are, as data, shared by the run-time library
//! (`fmu/`, the cdylib an importer loads) and the packager (`xtask/`,
//! which renders `modelDescription.xml` from it) so that neither reaches
//! into the other:
//!
//! * [`variables`] — the declarative variable tables and the parameter set;
//! * [`guid`] — the content-derived GUID;
//! * [`api`] — the exported FMI 2.0 functions and the log categories.

pub mod api;
pub mod guid;
pub mod variables;

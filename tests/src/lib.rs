//! The isolator's FMUs through the generic importer (`fmi-importer`): the
//! fixtures that find what `cargo xtask fmu` built under `target/fmu/`, and
//! the isolator-specific comparisons (the SSP system against the
//! monolithic FMU). The importer is re-exported whole, so the integration
//! tests (`tests/`) and the xtask read one crate.

pub use fmi_importer::*;

/// The SSP reader and the co-simulation master.
pub mod cosim {
    pub use fmi_importer::master::*;
    pub use fmi_importer::ssp::*;
}

/// The FMI 3.0 importer, and the built FMI 3.0 FMUs.
pub mod fmi3 {
    pub use crate::fixtures::{built3, load_built3};
    pub use fmi_importer::fmi3::*;
}

mod fixtures;
pub mod isolator_system;
mod verdicts;

pub use fixtures::{built, default_fmu_path, forgeable, forged_state, load_built, load_default};
pub use verdicts::assert_state_table_case;

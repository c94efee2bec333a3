//! Where the FMUs under test are: `target/fmu/` of this workspace, as
//! `cargo xtask fmu` builds them (or `$ISOLATOR_FMU` for the default one).

use fmi_importer::fmi3::Fmu3;
use fmi_importer::{Fmu, Scratch};
use std::path::{Path, PathBuf};

/// The FMU under test: `$ISOLATOR_FMU`, else `target/fmu/MultiDimIsolator.fmu`
/// of this workspace (built by `cargo xtask fmu`).
pub fn default_fmu_path() -> PathBuf {
    if let Ok(p) = std::env::var("ISOLATOR_FMU") {
        return PathBuf::from(p);
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/MultiDimIsolator.fmu")
}

/// `target/fmu/<file>` of this workspace (`cargo xtask fmu` builds the four
/// FMUs and `IsolatorSystem.ssp` there).
pub fn built(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu").join(file)
}

/// Loads `target/fmu/<model_identifier>.fmu` into a fresh folder, removed
/// when the FMU is dropped.
pub fn load_built(model_identifier: &str, tag: &str) -> Fmu {
    let p = built(&format!("{model_identifier}.fmu"));
    assert!(
        p.exists(),
        "{} is missing: build it with `cargo xtask fmu` (scripts/test-all does)",
        p.display()
    );
    Fmu::load_scratch(&p, Scratch::new(tag)).unwrap_or_else(|e| panic!("{e}"))
}

/// Loads the FMU under test into a fresh folder (panics with instructions
/// if it was not built).
pub fn load_default(tag: &str) -> Fmu {
    let p = default_fmu_path();
    assert!(
        p.exists(),
        "{} is missing: build it with `cargo xtask fmu` (scripts/test-all does)",
        p.display()
    );
    Fmu::load_scratch(&p, Scratch::new(tag)).unwrap_or_else(|e| panic!("{e}"))
}

/// `target/fmu/fmi3/<file>` of this workspace.
pub fn built3(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../target/fmu/fmi3")
        .join(file)
}

/// Loads `target/fmu/fmi3/<model_identifier>.fmu` into a fresh folder,
/// removed when the FMU is dropped.
pub fn load_built3(model_identifier: &str, tag: &str) -> Fmu3 {
    let p = built3(&format!("{model_identifier}.fmu"));
    assert!(
        p.exists(),
        "{} is missing: build it with `cargo xtask fmu`",
        p.display()
    );
    Fmu3::load_scratch(&p, Scratch::new(tag)).unwrap_or_else(|e| panic!("{e}"))
}

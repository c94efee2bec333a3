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

/// `bytes`, a serialized FMU state, with byte `at` set to `value` and its
/// checksum (64-bit FNV-1a over the state's own length, after it) made to
/// match again: a forgery anyone can make, which only the FMU's validation
/// of the content can refuse.
pub fn forged_state(bytes: &[u8], at: usize, value: u8) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let body = u64::from_le_bytes(b[8..16].try_into().expect("8 bytes")) as usize;
    b[at] = value;
    let sum = b[..body].iter().fold(0xcbf2_9ce4_8422_2325u64, |h, x| {
        (h ^ *x as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    b[body..body + 8].copy_from_slice(&sum.to_le_bytes());
    b
}

/// Where a forgery of `bytes` may change a byte: past the magic, the
/// state's length and the GUID's length, before the checksum.
pub fn forgeable(bytes: &[u8]) -> std::ops::Range<usize> {
    24..u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes")) as usize
}

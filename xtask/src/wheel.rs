//! `cargo xtask wheel`: the Python package (python/) as abi3 wheels in
//! `target/wheels/`, one per platform, each checked like the FMU binaries
//! before it is kept.
//!
//! * linux64 — `manylinux2014_x86_64`, linked by zig against glibc 2.17.
//! * win64 — not cross-built: maturin 1.16's zig link for Windows asks the
//!   linker, through a module definition file of its own, to export the
//!   init function under the package's dotted name (`PyInit_isolator._core`),
//!   and that file replaces the one that exports `PyInit__core`, so the DLL
//!   would not import. On Windows, `pip install ./python` builds it with
//!   the native toolchain (what the Windows CI job does).
//! * darwin64 — `universal2` (x86-64 and arm64), macOS 11 or newer.
//!
//! maturin builds them (the build backend of python/pyproject.toml), from
//! the virtual environment `target/cross` that `scripts/cross-env` makes,
//! with its zig, in the FMU library's target folder with its flags (the
//! model is compiled once for both; no path of the building machine is in
//! a binary). Each wheel's extension must export `PyInit__core`, load
//! nothing but the system's libraries (and, on Windows, `python3.dll`, the
//! stable ABI's, never a versioned `python3X.dll`), and on Linux need no
//! glibc symbol newer than 2.17 and link no libpython; its tags must be
//! `cp39-abi3-<platform>`.

use crate::platforms::{Cross, GLIBC_FLOOR, MACOS_FLOOR, Platform};
use fmi_harness::binaries;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The platform's wheel: maturin's target, its `--compatibility`, the end
/// of the wheel's name, the extension module's file in it.
fn wheel_target(p: Platform) -> (&'static str, Option<&'static str>, &'static str, &'static str) {
    match p {
        Platform::Linux64 => (
            "x86_64-unknown-linux-gnu",
            Some("manylinux2014"),
            "manylinux2014_x86_64.manylinux_2_17_x86_64.whl",
            "isolator/_core.abi3.so",
        ),
        Platform::Win64 => ("x86_64-pc-windows-gnu", None, "win_amd64.whl", "isolator/_core.pyd"),
        Platform::Darwin64 => (
            "universal2-apple-darwin",
            None,
            "macosx_11_0_arm64.macosx_11_0_universal2.macosx_11_0_x86_64.whl",
            "isolator/_core.abi3.so",
        ),
    }
}

/// Why there is no cross-built Windows wheel.
pub const WIN64: &str = "no win64 wheel: maturin's zig link for Windows exports the init function under the \
     dotted module name (PyInit_isolator._core) instead of PyInit__core, so the DLL would not import; on Windows, \
     pip install ./python builds the package with the native toolchain";

/// Builds and checks the wheels of `platforms` into `target/wheels`;
/// returns each wheel with its check's summary.
pub fn build(root: &Path, platforms: &[Platform], cross: &Cross) -> Result<Vec<(PathBuf, String)>, String> {
    let bin = cross.bin();
    let maturin = bin.join("maturin");
    if !maturin.is_file() {
        return Err("maturin is not in target/cross; run scripts/cross-env".into());
    }
    let out_dir = root.join("target/wheels");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let version = env!("CARGO_PKG_VERSION");
    let mut built = Vec::new();
    if platforms.contains(&Platform::Win64) {
        return Err(WIN64.into());
    }
    for &p in platforms {
        let (target, compat, tail, module) = wheel_target(p);
        let name = format!("isolator-{version}-cp39-abi3-{tail}");
        let wheel = out_dir.join(&name);
        let _ = std::fs::remove_file(&wheel);
        let path = std::env::var_os("PATH").unwrap_or_default();
        let mut paths = vec![bin.to_path_buf()];
        paths.extend(std::env::split_paths(&path));
        let mut cmd = Command::new(&maturin);
        cmd.current_dir(root)
            .env("PATH", std::env::join_paths(paths).map_err(|e| e.to_string())?)
            .env("CARGO_TARGET_DIR", root.join(crate::package::BUILD_DIR))
            .env("CARGO_ENCODED_RUSTFLAGS", crate::package::remapped_paths(root))
            .env("MACOSX_DEPLOYMENT_TARGET", MACOS_FLOOR)
            .env_remove("RUSTFLAGS")
            .args([
                "build",
                "--release",
                "--quiet",
                "--zig",
                "--manifest-path",
                "python/Cargo.toml",
            ])
            .args(["--target", target, "--out"])
            .arg(&out_dir);
        if let Some(c) = compat {
            cmd.args(["--compatibility", c]);
        }
        let output = cmd.output().map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
        if !output.status.success() {
            return Err(format!(
                "building the {} wheel failed ({}):\n{}{}",
                p.folder(),
                output.status,
                String::from_utf8_lossy(&output.stdout),
                String::from_utf8_lossy(&output.stderr)
            ));
        }
        if !wheel.is_file() {
            let found: Vec<String> = std::fs::read_dir(&out_dir)
                .map(|d| d.filter_map(|e| e.ok()?.file_name().into_string().ok()).collect())
                .unwrap_or_default();
            return Err(format!(
                "maturin did not write {name} (target/wheels holds {found:?}): the wheel's tags are not those \
                 of a {} abi3 wheel for CPython 3.9 and newer",
                p.folder()
            ));
        }
        let summary = check(&wheel, p, module).map_err(|e| format!("{name} is not fit to ship: {e}"))?;
        built.push((wheel, summary));
    }
    Ok(built)
}

/// The checks of one wheel: its WHEEL tags and its extension's binary.
fn check(wheel: &Path, p: Platform, module: &str) -> Result<String, String> {
    let file = std::fs::File::open(wheel).map_err(|e| format!("cannot open it: {e}"))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("not a zip archive: {e}"))?;
    let mut read = |name: &str| -> Result<Vec<u8>, String> {
        let mut f = zip.by_name(name).map_err(|e| format!("no {name}: {e}"))?;
        let mut v = Vec::new();
        f.read_to_end(&mut v).map_err(|e| format!("cannot read {name}: {e}"))?;
        Ok(v)
    };
    let version = env!("CARGO_PKG_VERSION");
    let meta = String::from_utf8(read(&format!("isolator-{version}.dist-info/WHEEL"))?)
        .map_err(|_| "WHEEL is not UTF-8".to_string())?;
    let tags: Vec<&str> = meta.lines().filter_map(|l| l.strip_prefix("Tag: ")).collect();
    if tags.is_empty() || !tags.iter().all(|t| t.starts_with("cp39-abi3-")) {
        return Err(format!("tags {tags:?}, expected cp39-abi3-<platform>"));
    }
    for f in ["isolator/__init__.py", "isolator/_core.pyi", "isolator/py.typed"] {
        read(f)?;
    }
    let binary = read(module)?;
    let slices = binaries::inspect(&binary)?;
    let mut bad = Vec::new();
    let arches: Vec<String> = slices.iter().map(|s| format!("{:?}", s.arch)).collect();
    let expected: &[&str] = match p {
        Platform::Linux64 | Platform::Win64 => &["X86_64"],
        Platform::Darwin64 => &["X86_64", "Aarch64"],
    };
    if arches != expected {
        bad.push(format!("architectures {arches:?}, expected {expected:?}"));
    }
    for s in &slices {
        if !s.exports.contains("PyInit__core") {
            bad.push(format!("{:?}: PyInit__core is not exported", s.arch));
        }
        let foreign: Vec<&String> = s
            .libraries
            .iter()
            .filter(|l| match p {
                Platform::Win64 => !(binaries::ships_with_windows(l) || l.eq_ignore_ascii_case("python3.dll")),
                Platform::Darwin64 => !binaries::ships_with_macos(l),
                Platform::Linux64 => l.contains("python"),
            })
            .collect();
        if !foreign.is_empty() {
            bad.push(format!(
                "{:?} loads {foreign:?} (only the system's libraries{})",
                s.arch,
                if p == Platform::Win64 { " and python3.dll" } else { "" }
            ));
        }
        if p == Platform::Linux64 {
            let newer = s.newer_than_glibc(GLIBC_FLOOR);
            if !newer.is_empty() {
                bad.push(format!("needs symbols newer than glibc 2.17: {}", newer.join(", ")));
            }
        }
    }
    if !bad.is_empty() {
        return Err(bad.join("; "));
    }
    let libs: std::collections::BTreeSet<&String> = slices.iter().flat_map(|s| &s.libraries).collect();
    Ok(format!(
        "tags {}; {} exporting PyInit__core; loads {}",
        tags.join(" "),
        arches.join("+"),
        libs.into_iter().map(String::as_str).collect::<Vec<_>>().join(", ")
    ))
}

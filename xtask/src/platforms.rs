//! The platforms an FMU carries binaries for, and how each is built.
//!
//! * `linux64` — x86-64 Linux. With the cross tools, linked by zig against
//!   glibc 2.17 (`x86_64-unknown-linux-gnu.2.17`), so it loads on every
//!   Linux still in service; with the host toolchain alone, against this
//!   machine's glibc.
//! * `win64` — x86-64 Windows (`x86_64-pc-windows-gnu`, linked by zig
//!   against the Universal C Runtime: only DLLs that ship with Windows 10).
//! * `darwin64` — a universal macOS dylib, x86-64 and arm64
//!   (`universal2-apple-darwin`).
//!
//! The cross tools are rustup's standard libraries for those targets and
//! `cargo-zigbuild` with zig in the virtual environment `target/cross`;
//! `scripts/cross-env` installs them.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The glibc version the linux64 binary is linked against with the cross
/// tools (the manylinux2014 floor).
pub const GLIBC_FLOOR: (u32, u32) = (2, 17);

/// The oldest macOS the darwin64 binary loads on.
pub const MACOS_FLOOR: &str = "11.0";

/// An FMI 2.0 platform.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Platform {
    /// x86-64 Linux.
    Linux64,
    /// x86-64 Windows.
    Win64,
    /// macOS, x86-64 and arm64.
    Darwin64,
}

impl Platform {
    /// Every platform, in the order they are built and packed.
    pub const ALL: [Platform; 3] = [Platform::Linux64, Platform::Win64, Platform::Darwin64];

    /// The folder under `binaries/` (FMI 2.0 §2.4).
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
        }
    }

    /// The folders under `binaries/` of an FMI 3.0 archive that carry this
    /// platform's binary (FMI 3.0 §2.5: `<arch>-<sys>`); the universal
    /// macOS binary serves both of its architectures.
    pub fn fmi3_folders(self) -> &'static [&'static str] {
        match self {
            Platform::Linux64 => &["x86_64-linux"],
            Platform::Win64 => &["x86_64-windows"],
            Platform::Darwin64 => &["x86_64-darwin", "aarch64-darwin"],
        }
    }

    /// The shared-library extension.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
            Platform::Darwin64 => "dylib",
        }
    }

    /// The `cargo zigbuild --target` of the cross build.
    fn zig_target(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu.2.17",
            Platform::Win64 => "x86_64-pc-windows-gnu",
            Platform::Darwin64 => "universal2-apple-darwin",
        }
    }

    /// The rustup targets whose standard library the cross build needs.
    fn rust_targets(self) -> &'static [&'static str] {
        match self {
            Platform::Linux64 => &["x86_64-unknown-linux-gnu"],
            Platform::Win64 => &["x86_64-pc-windows-gnu"],
            Platform::Darwin64 => &["x86_64-apple-darwin", "aarch64-apple-darwin"],
        }
    }

    /// Where cargo leaves the library of a build into `target_dir`.
    fn artifact(self, target_dir: &Path, cross: bool) -> PathBuf {
        let (triple, file) = match self {
            Platform::Linux64 => ("x86_64-unknown-linux-gnu", "libisolator_fmu.so"),
            Platform::Win64 => ("x86_64-pc-windows-gnu", "isolator_fmu.dll"),
            Platform::Darwin64 => ("universal2-apple-darwin", "libisolator_fmu.dylib"),
        };
        if cross {
            target_dir.join(triple).join("release").join(file)
        } else {
            target_dir.join("release").join(file)
        }
    }

    /// Parses a platform folder name.
    pub fn parse(name: &str) -> Result<Platform, String> {
        Platform::ALL
            .into_iter()
            .find(|p| p.folder() == name)
            .ok_or_else(|| format!("unknown platform \"{name}\" (linux64, win64, darwin64, all)"))
    }
}

/// The cross-build tools, if installed.
#[derive(Debug, Clone)]
pub struct Cross {
    /// `target/cross/bin`, put first on PATH (zig comes from its Python).
    bin: PathBuf,
    /// The rustup targets that are installed.
    installed: Vec<String>,
}

impl Cross {
    /// Finds the tools `scripts/cross-env` installs.
    pub fn find(root: &Path) -> Option<Cross> {
        let bin = root.join("target/cross/bin");
        if !bin.join("cargo-zigbuild").is_file() {
            return None;
        }
        let sysroot = Command::new("rustc")
            .args(["--print", "sysroot"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .and_then(|o| String::from_utf8(o.stdout).ok())?;
        let rustlib = Path::new(sysroot.trim()).join("lib/rustlib");
        let installed = std::fs::read_dir(rustlib)
            .ok()?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .collect();
        Some(Cross { bin, installed })
    }

    /// `target/cross/bin`: cargo-zigbuild, maturin, the wheel checkers,
    /// and the Python that runs zig.
    pub fn bin(&self) -> &Path {
        &self.bin
    }

    /// The rustup targets `platform` needs that are missing.
    pub fn missing(&self, platform: Platform) -> Vec<&'static str> {
        platform
            .rust_targets()
            .iter()
            .copied()
            .filter(|t| !self.installed.iter().any(|i| i == t))
            .collect()
    }
}

/// The platforms to build: `requested` (`None`: every platform the tools
/// can build) and whether the cross tools build them. Errors when a
/// requested platform cannot be built, saying how to get it.
pub fn choose(
    requested: Option<&[Platform]>,
    cross: Option<&Cross>,
) -> Result<(Vec<Platform>, Option<String>), String> {
    const HOW: &str = "run scripts/cross-env (rustup targets, zig and cargo-zigbuild into target/cross, Wine)";
    let usable = |p: Platform| cross.is_some_and(|c| c.missing(p).is_empty());
    if cross.is_none() && !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        return Err(format!(
            "without the cross tools only an x86-64 Linux machine can build the FMU binaries; {HOW}"
        ));
    }
    match requested {
        None if Platform::ALL.iter().all(|p| usable(*p)) => Ok((Platform::ALL.to_vec(), None)),
        None => {
            let what = match cross {
                None => "cross tools not found: built linux64 only, for this machine's glibc".to_string(),
                Some(c) => {
                    let missing: Vec<&str> = Platform::ALL.iter().flat_map(|p| c.missing(*p)).collect();
                    format!("rustup targets {} missing: built linux64 only", missing.join(", "))
                }
            };
            Ok((
                vec![Platform::Linux64],
                Some(format!(
                    "note: {what}; {HOW}, then cargo xtask fmu, for win64, darwin64 and the glibc 2.17 floor"
                )),
            ))
        }
        Some(list) => {
            for p in list {
                if *p != Platform::Linux64 && !usable(*p) {
                    let what = match cross {
                        None => "cargo-zigbuild is not in target/cross".to_string(),
                        Some(c) => format!("rustup target {} is not installed", c.missing(*p).join(", ")),
                    };
                    return Err(format!("cannot build {}: {what}; {HOW}", p.folder()));
                }
            }
            let note = (list.contains(&Platform::Linux64) && cross.is_none())
                .then(|| format!("note: linux64 built for this machine's glibc; {HOW} for the glibc 2.17 floor"));
            Ok((list.to_vec(), note))
        }
    }
}

/// Runs one cargo build of the FMU library for `platform` into
/// `target_dir`; returns the library's path. The cross build's output
/// (zig's notes about the macOS SDK it does not need) is shown only if the
/// build fails.
pub fn build_library(
    root: &Path,
    target_dir: &Path,
    rustflags: &str,
    platform: Platform,
    cross: Option<&Cross>,
) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd;
    match cross {
        Some(c) => {
            cmd = Command::new(c.bin.join("cargo-zigbuild"));
            let path = std::env::var_os("PATH").unwrap_or_default();
            let mut paths = vec![c.bin.clone()];
            paths.extend(std::env::split_paths(&path));
            cmd.env("PATH", std::env::join_paths(paths).map_err(|e| e.to_string())?)
                .env("CARGO", &cargo)
                .args(["zigbuild", "--target", platform.zig_target()]);
            if platform == Platform::Darwin64 {
                // macOS 11, the first with Apple silicon, for both slices
                // (zig's own default would be its newest, 13.0)
                cmd.env("MACOSX_DEPLOYMENT_TARGET", MACOS_FLOOR);
            }
        }
        None => {
            cmd = Command::new(&cargo);
            cmd.arg("build");
        }
    }
    cmd.current_dir(root)
        .env("CARGO_TARGET_DIR", target_dir)
        .env("CARGO_ENCODED_RUSTFLAGS", rustflags)
        .env_remove("RUSTFLAGS")
        .args(["--quiet", "--release", "--package", "isolator-fmu", "--lib"]);
    let out = cmd.output().map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "building the {} library failed ({}):\n{}",
            platform.folder(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(platform.artifact(target_dir, cross.is_some()))
}

/// Makes a linked binary independent of when it was linked: the PE
/// header's link time (COFF `TimeDateStamp`, which zig's linker sets to the
/// clock) becomes the build's `epoch`, like the archive's generation date.
/// The PE checksum is 0 (not used for DLLs), so nothing else changes.
pub fn stamp(platform: Platform, binary: &mut [u8], epoch: i64) -> Result<(), String> {
    if platform != Platform::Win64 {
        return Ok(());
    }
    let bad = || "the win64 library is not a PE file".to_string();
    let pe = binary
        .get(0x3c..0x40)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .ok_or_else(bad)?;
    if binary.get(pe..pe + 4) != Some(b"PE\0\0".as_slice()) || binary.len() < pe + 12 {
        return Err(bad());
    }
    let t = u32::try_from(epoch.clamp(0, u32::MAX as i64)).unwrap_or(0);
    binary[pe + 8..pe + 12].copy_from_slice(&t.to_le_bytes());
    Ok(())
}

//! What an FMU's shared libraries need from the machine that loads them,
//! read from the files themselves (ELF, PE, Mach-O, fat Mach-O): the
//! architectures, the exported functions, the libraries and symbol
//! versions imported. This is what decides whether an importer on another
//! machine can load the binary, so the packager and the tests both ask it.

use object::read::macho::{FatArch, MachOFatFile32, MachOFatFile64};
use object::{Architecture, BinaryFormat, Object};
use std::collections::BTreeSet;

/// One architecture slice of a binary.
#[derive(Debug, Clone)]
pub struct Slice {
    /// Its architecture.
    pub arch: Architecture,
    /// ELF, COFF/PE or Mach-O.
    pub format: BinaryFormat,
    /// Exported function names (Mach-O's leading `_` removed).
    pub exports: BTreeSet<String>,
    /// The libraries it loads (PE: DLL names; Mach-O: install names of
    /// the dylibs; ELF: the libraries its versioned imports come from).
    pub libraries: BTreeSet<String>,
    /// Imported symbols as (library, name, version); the library is empty
    /// where the format does not say (unversioned ELF symbols).
    pub imports: Vec<(String, String, Option<String>)>,
}

/// (x, y) of a symbol version `GLIBC_x.y[.z]`.
fn glibc_version(v: Option<&str>) -> Option<(u32, u32)> {
    let mut it = v?.strip_prefix("GLIBC_")?.split('.').map(|x| x.parse::<u32>().ok());
    Some((it.next()??, it.next().flatten().unwrap_or(0)))
}

impl Slice {
    /// The newest `GLIBC_x.y` symbol version imported, as (x, y).
    pub fn newest_glibc(&self) -> Option<(u32, u32)> {
        self.imports
            .iter()
            .filter_map(|(_, _, v)| glibc_version(v.as_deref()))
            .max()
    }

    /// The imported symbols whose version is newer than glibc `floor`.
    pub fn newer_than_glibc(&self, floor: (u32, u32)) -> Vec<String> {
        self.imports
            .iter()
            .filter(|(_, _, v)| glibc_version(v.as_deref()).is_some_and(|ver| ver > floor))
            .map(|(_, n, v)| format!("{n}@{}", v.as_deref().unwrap_or("")))
            .collect()
    }
}

fn slice(data: &[u8]) -> Result<Slice, String> {
    let file = object::File::parse(data).map_err(|e| format!("not an object file: {e}"))?;
    let format = file.format();
    let mut exports = BTreeSet::new();
    for e in file.exports().map_err(|e| format!("cannot read the exports: {e}"))? {
        let e = e.map_err(|e| format!("cannot read an export: {e}"))?;
        let name = match e.name() {
            object::read::NameOrOrdinal::Name(n) => String::from_utf8_lossy(n).into_owned(),
            object::read::NameOrOrdinal::Ordinal(o) => format!("#{o}"),
        };
        let name = match format {
            BinaryFormat::MachO => name.strip_prefix('_').map(str::to_string).unwrap_or(name),
            _ => name,
        };
        exports.insert(name);
    }
    let mut imports = Vec::new();
    let mut libraries = BTreeSet::new();
    for i in file.imports().map_err(|e| format!("cannot read the imports: {e}"))? {
        let i = i.map_err(|e| format!("cannot read an import: {e}"))?;
        let library = String::from_utf8_lossy(i.library()).into_owned();
        let name = match i.name() {
            object::read::NameOrOrdinal::Name(n) => String::from_utf8_lossy(n).into_owned(),
            object::read::NameOrOrdinal::Ordinal(o) => format!("#{o}"),
        };
        let version = match i.flags() {
            object::read::ImportFlags::Elf { version, .. } => version.map(|v| String::from_utf8_lossy(v).into_owned()),
            _ => None,
        };
        if !library.is_empty() {
            libraries.insert(library.clone());
        }
        imports.push((library, name, version));
    }
    Ok(Slice {
        arch: file.architecture(),
        format,
        exports,
        libraries,
        imports,
    })
}

fn fat_slices<A: FatArch>(data: &[u8], arches: &[A]) -> Result<Vec<Slice>, String> {
    arches
        .iter()
        .map(|a| {
            let bytes = a.data(data).map_err(|e| format!("bad fat slice: {e}"))?;
            slice(bytes)
        })
        .collect()
}

/// The slices of `data`: one for a thin binary, one per architecture for a
/// universal (fat) Mach-O.
pub fn inspect(data: &[u8]) -> Result<Vec<Slice>, String> {
    match object::FileKind::parse(data).map_err(|e| format!("not an object file: {e}"))? {
        object::FileKind::MachOFat32 => {
            let fat = MachOFatFile32::parse(data).map_err(|e| e.to_string())?;
            fat_slices(data, fat.arches())
        }
        object::FileKind::MachOFat64 => {
            let fat = MachOFatFile64::parse(data).map_err(|e| e.to_string())?;
            fat_slices(data, fat.arches())
        }
        _ => Ok(vec![slice(data)?]),
    }
}

/// Whether `dll` ships with Windows 10 and later: the system DLLs an FMU
/// may import, and the API sets (`api-ms-win-*`, among them the Universal
/// C Runtime, part of Windows since 10). Not the MinGW or MSVC runtimes
/// (`libgcc_s_*`, `libwinpthread-1`, `vcruntime140`, `msvcp140`), which
/// would have to sit beside the DLL.
pub fn ships_with_windows(dll: &str) -> bool {
    const SYSTEM: [&str; 14] = [
        "kernel32.dll",
        "ntdll.dll",
        "advapi32.dll",
        "bcrypt.dll",
        "bcryptprimitives.dll",
        "userenv.dll",
        "ws2_32.dll",
        "msvcrt.dll",
        "ucrtbase.dll",
        "user32.dll",
        "shell32.dll",
        "ole32.dll",
        "secur32.dll",
        "synchronization.dll",
    ];
    let d = dll.to_ascii_lowercase();
    d.starts_with("api-ms-win-") || SYSTEM.contains(&d.as_str())
}

/// Whether a Mach-O dylib install name is part of macOS itself.
pub fn ships_with_macos(dylib: &str) -> bool {
    dylib == "/usr/lib/libSystem.B.dylib"
        || dylib == "/usr/lib/libresolv.9.dylib"
        || dylib == "/usr/lib/libiconv.2.dylib"
        || dylib.starts_with("/System/Library/Frameworks/")
}

/// The checks an FMU binary for `platform` (linux64, win64, darwin64)
/// must pass: every function of `exports` exported by every slice, the
/// architectures the platform needs, only system libraries imported, and
/// on Linux no glibc symbol newer than `glibc_floor`. Returns a one-line
/// summary of the binary, or every failure.
pub fn check(platform: &str, data: &[u8], exports: &[&str], glibc_floor: Option<(u32, u32)>) -> Result<String, String> {
    let slices = inspect(data)?;
    let mut bad = Vec::new();
    let arches: Vec<Architecture> = slices.iter().map(|s| s.arch).collect();
    let format = slices[0].format;
    match platform {
        "linux64" => {
            if format != BinaryFormat::Elf || arches != [Architecture::X86_64] {
                bad.push(format!("expected one x86-64 ELF, found {format:?} {arches:?}"));
            }
        }
        "win64" => {
            if format != BinaryFormat::Pe || arches != [Architecture::X86_64] {
                bad.push(format!("expected one x86-64 PE, found {format:?} {arches:?}"));
            }
        }
        "darwin64" => {
            if format != BinaryFormat::MachO || !arches.contains(&Architecture::X86_64) {
                bad.push(format!("expected a Mach-O with x86-64, found {format:?} {arches:?}"));
            }
        }
        other => bad.push(format!("unknown platform {other}")),
    }
    for s in &slices {
        let missing: Vec<&str> = exports.iter().copied().filter(|e| !s.exports.contains(*e)).collect();
        if !missing.is_empty() {
            bad.push(format!("{:?} slice does not export {}", s.arch, missing.join(", ")));
        }
        let foreign: Vec<&String> = s
            .libraries
            .iter()
            .filter(|l| match platform {
                "win64" => !ships_with_windows(l),
                "darwin64" => !ships_with_macos(l),
                _ => false,
            })
            .collect();
        if !foreign.is_empty() {
            bad.push(format!(
                "{:?} slice needs libraries that are not part of the OS: {foreign:?}",
                s.arch
            ));
        }
        if platform == "darwin64" {
            let unbound: Vec<&String> = s
                .imports
                .iter()
                .filter(|(l, _, _)| !ships_with_macos(l))
                .map(|(_, n, _)| n)
                .collect();
            if !unbound.is_empty() {
                bad.push(format!(
                    "{:?} slice imports symbols from outside libSystem: {unbound:?}",
                    s.arch
                ));
            }
        }
        if let Some(floor) = glibc_floor {
            let newer = s.newer_than_glibc(floor);
            if !newer.is_empty() {
                bad.push(format!(
                    "needs symbols newer than glibc {}.{}: {}",
                    floor.0,
                    floor.1,
                    newer.join(", ")
                ));
            }
        }
    }
    if !bad.is_empty() {
        return Err(bad.join("; "));
    }
    let s = &slices[0];
    Ok(match platform {
        "linux64" => {
            let g = s
                .newest_glibc()
                .map(|(a, b)| format!("{a}.{b}"))
                .unwrap_or_else(|| "none".into());
            format!("x86-64 ELF, newest glibc symbol version {g}")
        }
        "win64" => format!(
            "x86-64 PE, imports {}",
            s.libraries.iter().cloned().collect::<Vec<_>>().join(" ")
        ),
        _ => format!(
            "Mach-O {}, imports {}",
            arches.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(" + "),
            s.libraries.iter().cloned().collect::<Vec<_>>().join(" ")
        ),
    })
}

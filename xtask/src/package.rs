//! `cargo xtask fmu`: builds the four FMUs in `target/fmu/` (docs/fmus.md §1; on
//! a modal foundation three, its data in their resources, and no SSP) from
//! their variable tables (plain Rust data, the library is never loaded), the
//! template in `modelDescription-template/`, the compiled cdylib (one per
//! platform, the same binary in all four: the GUID an importer passes says
//! which model an instance is) and the config, then the
//! SSP `IsolatorSystem.ssp` wiring the three components. Reproducible: fixed
//! entry order, timestamps and permissions, and a generation date from
//! SOURCE_DATE_EPOCH or the last commit.

use crate::archive::{write_atomically, zip_bytes};
use crate::description;
use crate::description3;
use crate::platforms::{self, Cross, Platform};
use crate::ssp;
use fmi_harness::binaries;
use fmu_schema::api::{EXPORTED, EXPORTED3};
use fmu_schema::guid::guid_of;
use fmu_schema::variables::{EXCITED_CONTENT, EXCITED_RESOURCE, ModelKind, describe};
use isolator_model::IsolatorConfig;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Civil date of a Unix time, as xs:dateTime (UTC).
pub fn iso8601(epoch: i64) -> String {
    let days = epoch.div_euclid(86_400);
    let secs = epoch.rem_euclid(86_400);
    // Howard Hinnant's days-to-civil
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        (secs / 60) % 60,
        secs % 60
    )
}

/// The build's time: SOURCE_DATE_EPOCH, else the last commit's, as Unix time.
fn generation_epoch(root: &Path) -> i64 {
    if let Some(e) = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
    {
        return e;
    }
    let git = Command::new("git")
        .current_dir(root)
        .args(["log", "-1", "--format=%ct"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.trim().parse::<i64>().ok());
    git.unwrap_or(1_767_225_600) // 2026-01-01
}

/// `resources/defaults.toml` of an FMU whose internal excitation defaults to
/// its config's.
fn excited_file() -> String {
    format!(
        "# the internal excitation's amplitudes default to the config's ([excitation] amplitude)\n{EXCITED_CONTENT}\n"
    )
}

/// One FMU `build` produced.
pub struct Built {
    pub kind: ModelKind,
    pub fmu: PathBuf,
    pub guid: String,
    pub variables: usize,
    /// The platforms it carries, each with what its binary needs.
    pub platforms: Vec<(Platform, String)>,
}

/// What to build: the platforms, and the cross tools if they are used.
pub struct Targets {
    pub platforms: Vec<Platform>,
    pub cross: Option<Cross>,
}

/// Builds the four FMUs and the SSP for `config_path` (default: the paper
/// preset) with binaries for `targets`; returns the FMUs, the whole
/// system's first.
pub fn build(root: &Path, config_path: Option<&Path>, targets: &Targets, out_dir: &Path) -> Result<Vec<Built>, String> {
    let preset = root.join("presets/paper.toml");
    let config_path = config_path.map(Path::to_path_buf).unwrap_or(preset);
    let config_text =
        std::fs::read_to_string(&config_path).map_err(|e| format!("cannot read {}: {e}", config_path.display()))?;
    let config = IsolatorConfig::from_toml_str(&config_text, &config_path.display().to_string(), config_path.parent())
        .map_err(|e| e.to_string())?;
    // a modal foundation's data travels in the resources, beside config.toml
    let (config_text, extra) = config.self_contained(&config_text).map_err(|e| e.to_string())?;
    let modal = !extra.is_empty();
    let config = if modal {
        // described from the copy the FMU will read (its GUID is the copy's,
        // the frequencies' trip through hertz included), and realisable
        let folder = root.join(BUILD_DIR).join("modal-resources");
        std::fs::create_dir_all(&folder).map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
        for (name, contents) in &extra {
            std::fs::write(folder.join(name), contents).map_err(|e| format!("cannot write {name}: {e}"))?;
        }
        let copy = IsolatorConfig::from_toml_str(&config_text, "resources/config.toml", Some(&folder))
            .map_err(|e| format!("the FMU's own copy of {}: {e}", config_path.display()))?;
        isolator_model::Model::new(&copy)
            .and_then(|m| isolator_model::statespace::Realisation::new(&m))
            .map_err(|e| {
                format!(
                    "{}: this isolator has no time domain for an FMU: {e}",
                    config_path.display()
                )
            })?;
        copy
    } else {
        config
    };
    let template_path = root.join("modelDescription-template/modelDescription.xml.in");
    let template =
        std::fs::read_to_string(&template_path).map_err(|e| format!("cannot read {}: {e}", template_path.display()))?;
    let epoch = generation_epoch(root);
    let date = iso8601(epoch);
    let out_dir = out_dir.to_path_buf();
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let template3_path = root.join("modelDescription-template/modelDescription3.xml.in");
    let template3 = std::fs::read_to_string(&template3_path)
        .map_err(|e| format!("cannot read {}: {e}", template3_path.display()))?;
    let out3 = out_dir.join("fmi3");
    std::fs::create_dir_all(&out3).map_err(|e| format!("cannot create {}: {e}", out3.display()))?;
    let mut built = Vec::new();
    let mut archives = Vec::new();
    let mut archives3 = Vec::new();
    // one library per platform serves the four FMUs
    let compiled = compile(root, epoch, targets)?;
    let extra = extra.as_slice();
    let mut components = true;
    for kind in ModelKind::set(modal) {
        if kind == ModelKind::ModalFoundation
            && let Err(e) = fmu_schema::variables::describe(kind, &config, false)
        {
            // what the whole system can do, its foundation alone cannot always
            eprintln!("  no ModalFoundation, and so no SSP: {e}");
            components = false;
            continue;
        }
        let fmu = out_dir.join(format!("{}.fmu", kind.identifier()));
        let (b, bytes) = pack(
            kind,
            (&config, &config_text, &config_path, extra),
            &template,
            &date,
            &compiled,
            false,
            Some(&fmu),
        )?;
        let fmu3 = out3.join(format!("{}.fmu", kind.identifier()));
        let sources = (&config, config_text.as_str(), config_path.as_path(), extra);
        let mut bytes3 = pack3(kind, sources, &template3, &date, &compiled, false, Some(&fmu3))?;
        if kind == ModelKind::RigidSource {
            // the FMI 3.0 system's source carries the excitation itself
            bytes3 = pack3(kind, sources, &template3, &date, &compiled, true, None)?;
        }
        archives3.push((kind, bytes3));
        built.push(b);
        archives.push((kind, bytes));
    }
    // what a build of another description left here would mix with these
    let other = if modal {
        "PlateFoundation.fmu"
    } else {
        "ModalFoundation.fmu"
    };
    let mut stale = vec![out_dir.join(other), out3.join(other)];
    if !components {
        stale.extend([
            out_dir.join("ModalFoundation.fmu"),
            out3.join("ModalFoundation.fmu"),
            out_dir.join("IsolatorSystem.ssp"),
            out_dir.join("IsolatorSystemExcited.ssp"),
            out3.join("IsolatorSystem.ssp"),
        ]);
    }
    for stale in stale.into_iter().filter(|f| f.exists()) {
        std::fs::remove_file(&stale).map_err(|e| format!("cannot remove {}: {e}", stale.display()))?;
    }
    if !components {
        return Ok(built);
    }
    let ssp_bytes = ssp::archive(&config, &archives, &date, false)?;
    write_atomically(&out_dir.join("IsolatorSystem.ssp"), &ssp_bytes)?;
    // the same system for tools that ignore parameter sets: the source's
    // own defaults carry the config's excitation
    let (_, excited) = pack(
        ModelKind::RigidSource,
        (&config, &config_text, &config_path, extra),
        &template,
        &date,
        &compiled,
        true,
        None,
    )?;
    for a in archives.iter_mut().filter(|a| a.0 == ModelKind::RigidSource) {
        a.1 = excited.clone();
    }
    let ssp_bytes = ssp::archive(&config, &archives, &date, true)?;
    write_atomically(&out_dir.join("IsolatorSystemExcited.ssp"), &ssp_bytes)?;
    let ssp3 = ssp::archive3(&config, &archives3, &date)?;
    write_atomically(&out3.join("IsolatorSystem.ssp"), &ssp3)?;
    Ok(built)
}

/// The cross builds' target folder (the FMU library's, shared by the
/// wheels of `cargo xtask wheel`: the model and its dependencies are
/// compiled once for both).
pub const BUILD_DIR: &str = "target/fmu-build";

/// The `CARGO_ENCODED_RUSTFLAGS` of the cross builds: the checkout's and
/// the registry's paths remapped, so that no binary depends on where they
/// live on the machine that built it.
pub fn remapped_paths(root: &Path) -> String {
    let cargo_home = std::env::var("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(std::env::var("HOME").unwrap_or_default()).join(".cargo"));
    [
        format!("--remap-path-prefix={}=/isolator", root.display()),
        format!("--remap-path-prefix={}=/cargo", cargo_home.display()),
    ]
    .join("\u{1f}")
}

/// What an FMU is packed from: the isolator, its description's text (as
/// resources/config.toml), the description's path, and the files the text
/// names (resources/ beside it: a modal foundation's data).
type Sources<'a> = (&'a IsolatorConfig, &'a str, &'a Path, &'a [(String, String)]);

/// The binaries of one FMU: per platform, the bytes and what they need.
type Compiled = Vec<(Platform, Vec<u8>, String)>;

/// The FMU library for every platform of `targets`, each checked.
fn compile(root: &Path, epoch: i64, targets: &Targets) -> Result<Compiled, String> {
    // Its own target folder, with the machine's paths remapped, so that the
    // binary does not depend on where the checkout or the registry lives.
    let target = root.join(BUILD_DIR);
    let flags = remapped_paths(root);
    let mut out = Vec::new();
    for &platform in &targets.platforms {
        let started = std::time::Instant::now();
        let lib = platforms::build_library(root, &target, &flags, platform, targets.cross.as_ref())?;
        // where the packager's time goes (not in the archive: its bytes are the build's alone)
        eprintln!(
            "  {}: the library compiled in {:.1} s",
            platform.folder(),
            started.elapsed().as_secs_f64()
        );
        let mut binary = std::fs::read(&lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
        platforms::stamp(platform, &mut binary, epoch)?;
        // never pack a binary an importer could not load
        let floor = (platform == Platform::Linux64 && targets.cross.is_some()).then_some(platforms::GLIBC_FLOOR);
        let exports: Vec<&str> = EXPORTED.iter().chain(&EXPORTED3).copied().collect();
        let summary = binaries::check(platform.folder(), &binary, &exports, floor)
            .map_err(|e| format!("the {} binary is not fit to ship: {e}", platform.folder()))?;
        out.push((platform, binary, summary));
    }
    Ok(out)
}

/// Packs the FMU `kind` from its binaries; with `excited` its internal
/// excitation defaults to the config's (resources/defaults.toml). Writes
/// it to `write` if given; returns it and the bytes.
fn pack(
    kind: ModelKind,
    (config, config_text, config_path, extra): Sources<'_>,
    template: &str,
    date: &str,
    compiled: &Compiled,
    excited: bool,
    write: Option<&Path>,
) -> Result<(Built, Vec<u8>), String> {
    let id = kind.identifier();
    let (params, table) = describe(kind, config, excited)
        .map(|d| (d.defaults, d.rows))
        .map_err(|e| format!("{}: this isolator cannot be the FMU {id}: {e}", config_path.display()))?;
    let guid = guid_of(kind, &table);
    let xml = description::render(template, kind, &params, &table, &guid, date)?;
    let platforms: Vec<(Platform, String)> = compiled.iter().map(|(p, _, s)| (*p, s.clone())).collect();
    let listed: Vec<(&str, &str)> = platforms.iter().map(|(p, s)| (p.folder(), s.as_str())).collect();
    let docs = description::documentation(kind, &table, &guid, &config.name, &listed);
    let mut entries: Vec<(String, &[u8], u32)> = vec![("modelDescription.xml".into(), xml.as_bytes(), 0o644)];
    for (platform, binary, _) in compiled {
        entries.push((
            format!("binaries/{}/{id}.{}", platform.folder(), platform.extension()),
            binary,
            0o755,
        ));
    }
    entries.push(("documentation/index.html".into(), docs.as_bytes(), 0o644));
    entries.push(("resources/config.toml".into(), config_text.as_bytes(), 0o644));
    for (name, contents) in extra {
        entries.push((format!("resources/{name}"), contents.as_bytes(), 0o644));
    }
    let defaults = excited_file();
    if excited {
        entries.push((format!("resources/{EXCITED_RESOURCE}"), defaults.as_bytes(), 0o644));
    }
    let bytes = zip_bytes(&entries)?;
    let fmu = match write {
        Some(path) => {
            write_atomically(path, &bytes)?;
            if kind == ModelKind::MultiDimIsolator {
                let md = path.with_file_name("modelDescription.xml");
                std::fs::write(md, &xml).map_err(|e| e.to_string())?;
            }
            path.to_path_buf()
        }
        None => PathBuf::new(),
    };
    Ok((
        Built {
            kind,
            fmu,
            guid,
            variables: table.len(),
            platforms,
        },
        bytes,
    ))
}

/// Packs the FMI 3.0 FMU `kind` from the same binaries (each in the FMI 3.0
/// platform folders it serves); writes it to `write` if given; returns
/// its bytes.
fn pack3(
    kind: ModelKind,
    (config, config_text, config_path, extra): Sources<'_>,
    template: &str,
    date: &str,
    compiled: &Compiled,
    excited: bool,
    write: Option<&Path>,
) -> Result<Vec<u8>, String> {
    let id = kind.identifier();
    let (params, table) = describe(kind, config, excited)
        .map(|d| (d.defaults, d.rows))
        .map_err(|e| format!("{}: this isolator cannot be the FMU {id}: {e}", config_path.display()))?;
    let elements = fmu_schema::fmi3::element_table(&table);
    let token = guid_of(kind, &elements);
    let xml = description3::render3(template, kind, &params, &table, &token, date)?;
    let mut listed: Vec<(&str, &str)> = Vec::new();
    let mut entries: Vec<(String, &[u8], u32)> = vec![("modelDescription.xml".into(), xml.as_bytes(), 0o644)];
    for (platform, binary, summary) in compiled {
        for folder in platform.fmi3_folders() {
            entries.push((
                format!("binaries/{folder}/{id}.{}", platform.extension()),
                binary,
                0o755,
            ));
            listed.push((folder, summary));
        }
    }
    let docs = description3::documentation3(kind, &table, &token, &config.name, &listed);
    entries.push(("documentation/index.html".into(), docs.as_bytes(), 0o644));
    entries.push(("resources/config.toml".into(), config_text.as_bytes(), 0o644));
    for (name, contents) in extra {
        entries.push((format!("resources/{name}"), contents.as_bytes(), 0o644));
    }
    let defaults = excited_file();
    if excited {
        entries.push((format!("resources/{EXCITED_RESOURCE}"), defaults.as_bytes(), 0o644));
    }
    let bytes = zip_bytes(&entries)?;
    if let Some(path) = write {
        write_atomically(path, &bytes)?;
        if kind == ModelKind::MultiDimIsolator {
            std::fs::write(path.with_file_name("modelDescription.xml"), &xml).map_err(|e| e.to_string())?;
        }
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::iso8601;

    #[test]
    fn dates() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso8601(1_767_225_600), "2026-01-01T00:00:00Z");
        assert_eq!(iso8601(951_782_400 + 3661), "2000-02-29T01:01:01Z");
    }
}

//! What makes the FMUs load on other machines, checked on the archives
//! themselves: every binary of every platform (linux64, win64, darwin64)
//! exports the 44 fmi2 functions, imports only what the operating system
//! ships (glibc ≤ 2.17 on Linux, Windows 10's own DLLs, libSystem on macOS),
//! and the documentation lists exactly the platforms carried; the same case
//! gives the same numbers on every platform this test runs on.
//!
//! `ISOLATOR_REQUIRE_PLATFORMS=linux64,win64,darwin64` makes a missing
//! platform a failure (scripts/test-all sets it); `ISOLATOR_COMPARE_WITH`
//! names the platform whose recorded 120 Hz outputs this run must equal.

use fmi_harness::binaries;
use fmi_harness::*;
use isolator_fmu::ffi2::EXPORTED;
use std::io::Read;
use std::path::{Path, PathBuf};

const GLIBC_FLOOR: (u32, u32) = (2, 17);

/// The entries of a zip archive in memory, as (name, bytes).
fn entries(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("a zip archive");
    (0..z.len())
        .map(|i| {
            let mut e = z.by_index(i).unwrap();
            let mut data = Vec::new();
            e.read_to_end(&mut data).unwrap();
            (e.name().unwrap().to_string(), data)
        })
        .collect()
}

fn required_platforms() -> Vec<String> {
    match std::env::var("ISOLATOR_REQUIRE_PLATFORMS") {
        Ok(list) => list
            .split(',')
            .map(|p| p.trim().to_string())
            .filter(|p| !p.is_empty())
            .collect(),
        Err(_) => vec![PLATFORM.to_string()],
    }
}

/// Checks one FMU archive's binaries; returns the platforms it carries.
fn check_fmu(what: &str, archive: &[u8]) -> Vec<String> {
    let files = entries(archive);
    let md = files
        .iter()
        .find(|(n, _)| n == "modelDescription.xml")
        .expect("modelDescription.xml");
    let md = ModelDescription::parse(std::str::from_utf8(&md.1).unwrap()).unwrap();
    let id = &md.co_simulation.model_identifier;
    let mut platforms = Vec::new();
    for (name, data) in &files {
        let Some(rest) = name.strip_prefix("binaries/") else {
            continue;
        };
        let (platform, file) = rest.split_once('/').unwrap_or_else(|| panic!("{what}: entry {name}"));
        let ext = match platform {
            "linux64" => "so",
            "win64" => "dll",
            "darwin64" => "dylib",
            other => panic!("{what}: unexpected platform folder {other}"),
        };
        assert_eq!(
            file,
            format!("{id}.{ext}"),
            "{what}: the binary must be named after the modelIdentifier"
        );
        let floor = (platform == "linux64").then_some(GLIBC_FLOOR);
        let summary =
            binaries::check(platform, data, &EXPORTED, floor).unwrap_or_else(|e| panic!("{what} {name}: {e}"));
        println!("{what} {name}: {summary}");
        platforms.push(platform.to_string());
    }
    for p in required_platforms() {
        assert!(
            platforms.contains(&p),
            "{what} carries no {p} binary (it has {platforms:?})"
        );
    }
    // the documentation lists exactly the platforms carried
    let docs = files
        .iter()
        .find(|(n, _)| n == "documentation/index.html")
        .expect("documentation");
    let docs = String::from_utf8_lossy(&docs.1);
    for p in ["linux64", "win64", "darwin64"] {
        assert_eq!(
            docs.contains(&format!("<code>binaries/{p}/</code>")),
            platforms.iter().any(|x| x == p),
            "{what}: documentation/index.html and the binaries disagree about {p}"
        );
    }
    platforms
}

#[test]
fn every_binary_of_every_fmu_loads_on_its_platform() {
    for id in ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"] {
        let bytes = std::fs::read(built(&format!("{id}.fmu"))).expect("built FMU (cargo xtask fmu)");
        check_fmu(id, &bytes);
    }
    // the FMUs inside the SSP too
    let ssp = std::fs::read(built("IsolatorSystem.ssp")).expect("built SSP");
    let inner: Vec<_> = entries(&ssp).into_iter().filter(|(n, _)| n.ends_with(".fmu")).collect();
    assert_eq!(inner.len(), 3);
    for (name, bytes) in inner {
        check_fmu(&format!("IsolatorSystem.ssp:{name}"), &bytes);
    }
}

#[test]
fn the_binary_checks_catch_what_would_not_load() {
    // a binary whose imports and exports are wrong for its platform is refused:
    // this very test executable is not an FMU
    let me = std::fs::read(std::env::current_exe().unwrap()).unwrap();
    let e = binaries::check(PLATFORM, &me, &EXPORTED, None).unwrap_err();
    assert!(e.contains("does not export") && e.contains("fmi2DoStep"), "{e}");
    // and a platform's binary is not taken for another's
    let fmu = std::fs::read(built("MultiDimIsolator.fmu")).unwrap();
    let files = entries(&fmu);
    let host = files
        .iter()
        .find(|(n, _)| n.starts_with(&format!("binaries/{PLATFORM}/")))
        .expect("a binary for this platform");
    for other in ["linux64", "win64", "darwin64"].into_iter().filter(|p| *p != PLATFORM) {
        assert!(binaries::check(other, &host.1, &EXPORTED, None).is_err(), "{other}");
    }
    // Windows DLLs that must sit beside the FMU's are not system DLLs
    for dll in [
        "libgcc_s_seh-1.dll",
        "libwinpthread-1.dll",
        "VCRUNTIME140.dll",
        "msvcp140.dll",
    ] {
        assert!(!binaries::ships_with_windows(dll), "{dll}");
    }
    for dll in ["KERNEL32.dll", "api-ms-win-crt-math-l1-1-0.dll", "ntdll.dll"] {
        assert!(binaries::ships_with_windows(dll), "{dll}");
    }
}

// ------------------------------------------------- same numbers everywhere

fn records_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/platform-records")
}

/// The 120 Hz case from rest, 400 steps of 1 ms: every output of the model
/// description at every communication point.
fn run_120_hz(fmu: &Fmu) -> Vec<Vec<f64>> {
    let outputs = fmu.md.names_with("output");
    let names: Vec<&str> = outputs.iter().map(String::as_str).collect();
    let i = fmu.instantiate("platforms").unwrap();
    assert_eq!(
        i.set_real(&[
            ("excitation.frequency", 120.0),
            ("excitation.Fx", 1.0),
            ("excitation.Fz", 1.0),
            ("excitation.My", 1.0),
            ("source.Fz", 0.25),
        ]),
        OK
    );
    i.initialize(0.0);
    let mut rows = Vec::new();
    for k in 0..400 {
        assert_eq!(i.do_step(k as f64 * 1e-3, 1e-3), OK);
        rows.push(i.get_real(&names));
    }
    rows
}

fn parse_record(text: &str) -> (String, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let head = lines.next().unwrap_or_default().to_string();
    let rows = lines
        .map(|l| {
            l.split(' ')
                .map(|x| f64::from_bits(u64::from_str_radix(x, 16).expect("hex bits")))
                .collect()
        })
        .collect();
    (head, rows)
}

#[test]
fn the_120_hz_case_gives_the_same_numbers_on_every_platform() {
    let path = default_fmu_path();
    let fmu = load_default("platforms");
    let rows = run_120_hz(&fmu);
    // the record names the archive it came from, so that a stale record
    // of another build is never compared
    let head = format!("{} {}", fmu.md.guid, std::fs::metadata(&path).unwrap().len());
    let mut text = head.clone();
    for r in &rows {
        text.push('\n');
        text.push_str(
            &r.iter()
                .map(|x| format!("{:016x}", x.to_bits()))
                .collect::<Vec<_>>()
                .join(" "),
        );
    }
    std::fs::create_dir_all(records_dir()).unwrap();
    std::fs::write(records_dir().join(format!("{PLATFORM}.txt")), text).unwrap();

    let compare_with = std::env::var("ISOLATOR_COMPARE_WITH").ok();
    for other in ["linux64", "win64", "darwin64"].into_iter().filter(|p| *p != PLATFORM) {
        let required = compare_with.as_deref() == Some(other);
        let Ok(theirs) = std::fs::read_to_string(records_dir().join(format!("{other}.txt"))) else {
            assert!(!required, "no record of {other}: run this test there first");
            continue;
        };
        let (their_head, their_rows) = parse_record(&theirs);
        if their_head != head {
            assert!(
                !required,
                "the {other} record is of another build ({their_head}, this is {head})"
            );
            continue;
        }
        assert_eq!(their_rows.len(), rows.len());
        // per output, relative to its largest magnitude over the run
        let mut worst: f64 = 0.0;
        for k in 0..rows[0].len() {
            let scale = rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max).max(1e-300);
            for (a, b) in rows.iter().zip(&their_rows) {
                worst = worst.max((a[k] - b[k]).abs() / scale);
            }
        }
        println!("{PLATFORM} against {other}: largest difference {worst:.2e} of the amplitude");
        assert!(worst <= 1e-12, "{PLATFORM} and {other} differ by {worst:e}");
    }
}

/// The FMI 2.0 folder whose binary an FMI 3.0 folder carries.
fn fmi2_folder(fmi3: &str) -> &'static str {
    match fmi3 {
        "x86_64-linux" => "linux64",
        "x86_64-windows" => "win64",
        "x86_64-darwin" | "aarch64-darwin" => "darwin64",
        other => panic!("unexpected FMI 3.0 platform folder {other}"),
    }
}

#[test]
fn the_fmi3_archives_carry_the_fmi2_binaries_which_export_both_apis() {
    let required: Vec<String> = required_platforms();
    for id in ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"] {
        let a3 = std::fs::read(fmi_harness::fmi3::built3(&format!("{id}.fmu"))).expect("run `cargo xtask fmu`");
        let a2 = std::fs::read(built(&format!("{id}.fmu"))).unwrap();
        let (f3, f2) = (entries(&a3), entries(&a2));
        let mut folders = Vec::new();
        for (name, data) in &f3 {
            let Some(rest) = name.strip_prefix("binaries/") else {
                continue;
            };
            let (folder, file) = rest.split_once('/').unwrap();
            let old = fmi2_folder(folder);
            let twin = f2
                .iter()
                .find(|(n, _)| n == &format!("binaries/{old}/{file}"))
                .unwrap_or_else(|| panic!("{id}: {name} has no FMI 2.0 twin"));
            assert!(twin.1 == *data, "{id}: {name} is not the FMI 2.0 binary {old}/{file}");
            let both: Vec<&str> = EXPORTED.iter().chain(&isolator_fmu::ffi2::EXPORTED3).copied().collect();
            assert_eq!(both.len(), 44 + 75);
            binaries::check(old, data, &both, None).unwrap_or_else(|e| panic!("{id} {name}: {e}"));
            folders.push(old.to_string());
        }
        for p in &required {
            assert!(folders.contains(p), "{id}: the FMI 3.0 archive carries no {p} binary");
        }
        if folders.iter().any(|f| f == "darwin64") {
            for arch in ["x86_64-darwin", "aarch64-darwin"] {
                assert!(
                    f3.iter().any(|(n, _)| n.starts_with(&format!("binaries/{arch}/"))),
                    "{id}: no {arch} folder"
                );
            }
        }
    }
}

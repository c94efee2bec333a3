//! `cargo xtask <task>`: the project's build and demo tasks.
//!
//! * `fmu [--config F] [--platforms P,…] [--out-dir D]` — builds the four
//!   FMUs and `IsolatorSystem.ssp` in `target/fmu/` (or D), with binaries
//!   for linux64, win64 and darwin64 when the cross tools are installed
//!   (`scripts/cross-env`), else for linux64 alone; on a modal foundation
//!   the three FMUs it can be, its data in their resources (docs/fmus.md §4).
//! * `cosim` — co-simulates the three component FMUs with the harness
//!   master and prints the convergence table against `MultiDimIsolator`.
//! * `demo` — the README's main job on the built-in paper preset: builds the
//!   `isolator` tool, runs the paper's 120 Hz case, and writes the sweep CSV
//!   and the figures to `target/demo/`.
//! * `wheel [--platforms P,…]` — the Python package as abi3 wheels in
//!   `target/wheels/` (manylinux2014 x86-64, macOS universal2), each
//!   checked.

mod archive;
mod cosim;
mod demo;
mod description;
mod description3;
mod package;
mod platforms;
mod ssp;
mod wheel;
mod xml;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("demo") => demo(&args[1..]),
        Some("fmu") => fmu(&args[1..]).map(|_| ()),
        Some("cosim") => cosim(&args[1..]),
        Some("wheel") => wheel(&args[1..]),
        Some("help") | Some("--help") | Some("-h") | None => {
            println!(
                "usage: cargo xtask <task>\n\n  fmu [--config FILE] [--platforms linux64,win64,darwin64|all] [--out-dir DIR]\n                         build the four FMUs, IsolatorSystem.ssp and IsolatorSystemExcited.ssp in target/fmu/ (or DIR) (a modal foundation: ModalFoundation, or no SSP where it has no component) (defaults: that isolator, else the paper preset;\n                         every platform when scripts/cross-env has installed the cross tools, else linux64 alone)\n  cosim [--config FILE]  co-simulate RigidSource + IsolatorMount + PlateFoundation (or ModalFoundation) and compare with MultiDimIsolator\n  demo [--config FILE]   the 120 Hz case through the mobility model, sweep CSV and figures in target/demo/\n  wheel [--platforms linux64,win64,darwin64|all]\n                         the Python package as abi3 wheels in target/wheels/ (linux64, darwin64), checked (default, and all: both)"
            );
            Ok(())
        }
        Some(other) => Err(format!("unknown task \"{other}\"; try `cargo xtask help`")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let status = cmd.status().map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed with {status}"))
    }
}

/// Runs `cmd`, its standard error shown only if it fails.
fn quiet(cmd: &mut Command) -> Result<(), String> {
    let out = cmd
        .stdout(std::process::Stdio::inherit())
        .stderr(std::process::Stdio::piped())
        .output()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{cmd:?} failed with {}:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// The options of `fmu`, `cosim` and `demo`: `--config FILE` and
/// `--platforms LIST` (`None`: every platform the tools can build).
struct Options {
    config: Option<PathBuf>,
    platforms: Option<Vec<platforms::Platform>>,
    /// `fmu --out-dir DIR` (default target/fmu).
    out_dir: Option<PathBuf>,
}

fn options(args: &[String]) -> Result<Options, String> {
    let mut it = args.iter();
    let mut o = Options {
        config: None,
        platforms: None,
        out_dir: None,
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--config" => o.config = Some(PathBuf::from(it.next().ok_or("--config needs a file")?)),
            "--out-dir" => o.out_dir = Some(PathBuf::from(it.next().ok_or("--out-dir needs a folder")?)),
            "--platforms" => {
                let list = it.next().ok_or("--platforms needs a list such as linux64,win64")?;
                o.platforms = Some(if list == "all" {
                    platforms::Platform::ALL.to_vec()
                } else {
                    list.split(',')
                        .map(|p| platforms::Platform::parse(p.trim()))
                        .collect::<Result<_, _>>()?
                });
            }
            other => return Err(format!("unknown option \"{other}\"")),
        }
    }
    Ok(o)
}

fn config_arg(args: &[String]) -> Result<Option<PathBuf>, String> {
    Ok(options(args)?.config)
}

fn fmu(args: &[String]) -> Result<package::Built, String> {
    let o = options(args)?;
    let root = root();
    let cross = platforms::Cross::find(&root);
    let (platforms, note) = platforms::choose(o.platforms.as_deref(), cross.as_ref())?;
    let targets = package::Targets {
        cross: cross.filter(|c| platforms.iter().all(|p| c.missing(*p).is_empty())),
        platforms,
    };
    let out_dir = o.out_dir.clone().unwrap_or_else(|| root.join("target/fmu"));
    let built = package::build(&root, o.config.as_deref(), &targets, &out_dir)?;
    let out = out_dir.strip_prefix(&root).unwrap_or(&out_dir).display().to_string();
    for b in &built {
        println!(
            "built {} ({} variables, GUID {})",
            b.fmu.strip_prefix(&root).unwrap_or(&b.fmu).display(),
            b.variables,
            b.guid
        );
    }
    let foundation = built
        .iter()
        .find(|b| b.kind.is_foundation())
        .map(|b| b.kind.identifier());
    if let Some(f) = foundation {
        println!("built {out}/IsolatorSystem.ssp (RigidSource, IsolatorMount, {f})");
        println!("built {out}/IsolatorSystemExcited.ssp (the same, the excitation in the source FMU's own defaults)");
        println!(
            "built {out}/fmi3/{{MultiDimIsolator,IsolatorMount,RigidSource,{f}}}.fmu (FMI 3.0, the same binaries) \
             and {out}/fmi3/IsolatorSystem.ssp (SSP 2.0)"
        );
    } else {
        println!(
            "built {out}/fmi3/{{MultiDimIsolator,IsolatorMount,RigidSource}}.fmu (FMI 3.0, the same binaries); the \
             modal foundation's data in each one's resources/"
        );
    }
    if let Some(b) = built.first() {
        for (p, summary) in &b.platforms {
            println!(
                "  binaries/{} (FMI 3.0: {}): {summary}",
                p.folder(),
                p.fmi3_folders().join(", ")
            );
        }
    }
    if let Some(n) = note {
        println!("{n}");
    }
    built
        .into_iter()
        .find(|b| b.kind == fmu_schema::variables::ModelKind::MultiDimIsolator)
        .ok_or_else(|| "MultiDimIsolator was not built".to_string())
}

fn wheel(args: &[String]) -> Result<(), String> {
    let o = options(args)?;
    if o.config.is_some() {
        return Err("wheel takes no --config: the package reads its isolators at run time".into());
    }
    let root = root();
    let cross = platforms::Cross::find(&root)
        .ok_or("the wheels are linked by zig (the glibc 2.17 floor and the cross targets): run scripts/cross-env")?;
    let (mut platforms, mut note) = platforms::choose(o.platforms.as_deref(), Some(&cross))?;
    if o.platforms.is_none() || o.platforms.as_deref() == Some(&platforms::Platform::ALL[..]) {
        // "every platform": those a wheel can be cross-built for
        platforms.retain(|p| *p != platforms::Platform::Win64);
        note = Some(note.map_or_else(
            || format!("note: {}", wheel::WIN64),
            |n| format!("{n}\nnote: {}", wheel::WIN64),
        ));
    }
    for (wheel, summary) in wheel::build(&root, &platforms, &cross)? {
        println!(
            "built {}: {summary}",
            wheel.strip_prefix(&root).unwrap_or(&wheel).display()
        );
        // the stable ABI by abi3audit: no function outside CPython 3.9's limited API
        let audit = Command::new(cross.bin().join("abi3audit"))
            .args(["--strict", "--assume-minimum-abi3", "3.9"])
            .arg(&wheel)
            .output()
            .map_err(|e| format!("cannot run abi3audit (scripts/cross-env installs it): {e}"))?;
        if !audit.status.success() {
            return Err(format!(
                "abi3audit rejects {}:\n{}{}",
                wheel.display(),
                String::from_utf8_lossy(&audit.stdout),
                String::from_utf8_lossy(&audit.stderr)
            ));
        }
        println!("  abi3audit: only the limited API of CPython 3.9");
        if wheel.to_string_lossy().contains("manylinux") {
            let show = Command::new(cross.bin().join("auditwheel"))
                .arg("show")
                .arg(&wheel)
                .output()
                .map_err(|e| format!("cannot run auditwheel (scripts/cross-env installs it): {e}"))?;
            let text = String::from_utf8_lossy(&show.stdout).replace('\n', " ");
            if !show.status.success() || !text.contains("manylinux_2_17_x86_64") {
                return Err(format!(
                    "auditwheel does not find {} manylinux_2_17 (manylinux2014): {text}{}",
                    wheel.display(),
                    String::from_utf8_lossy(&show.stderr)
                ));
            }
            println!("  auditwheel show: consistent with manylinux_2_17_x86_64 (manylinux2014)");
        }
    }
    if let Some(n) = note {
        println!("{n}");
    }
    Ok(())
}

fn cosim(args: &[String]) -> Result<(), String> {
    let built = fmu(args)?;
    let dir = built.fmu.parent().ok_or("no target/fmu")?.to_path_buf();
    if !dir.join("IsolatorSystem.ssp").exists() {
        return Err(
            "cosim: this description's foundation has no component FMU (and so no SSP): see the build's note".into(),
        );
    }
    cosim::table(&dir, &root().join("target/cosim"))
}

fn demo(args: &[String]) -> Result<(), String> {
    let root = root();
    let config_path = config_arg(args)?;
    let config: Vec<String> = match &config_path {
        Some(p) => vec!["--config".into(), p.display().to_string()],
        None => Vec::new(),
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run(Command::new(&cargo)
        .current_dir(&root)
        .args(["build", "--quiet", "--release", "--package", "isolator-cli"]))?;
    let exe = root.join("target/release/isolator");
    let out = root.join("target/demo");
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;

    println!("== 1. the FMUs and the SSP ==\n");
    let built = fmu(args)?;
    println!("\n== 2. the harmonic case through the FMU and through the mobility model ==\n");
    demo::compare(&built.fmu, config_path.as_deref(), &out)?;

    println!("\n== 3. the mobility model: the harmonic case ==\n");
    run(Command::new(&exe).args(&config).arg("case"))?;
    println!();
    // the case above has shown the preset's warnings; the sweep and the
    // plot would repeat them, so their stderr is shown only if they fail
    quiet(
        Command::new(&exe)
            .args(&config)
            .args([
                "sweep", "--from", "0.5", "--to", "200", "--points", "4000", "--log", "--csv",
            ])
            .arg(out.join("sweep.csv")),
    )?;
    quiet(
        Command::new(&exe)
            .args(&config)
            .args([
                "plot",
                "--from",
                "0.5",
                "--to",
                "200",
                "--points",
                "4000",
                "--log",
                "--out-dir",
            ])
            .arg(&out),
    )?;
    println!("\nfigures, sweep and FMU time series in {}", out.display());
    Ok(())
}

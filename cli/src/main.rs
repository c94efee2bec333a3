//! `isolator`: the multi-DIM isolator's mobility model from the command line.
//!
//! This file is the dispatch: the options common to every subcommand and
//! the subcommands themselves; each lives in `commands/` (its options and
//! its work), the file writers in `formats`.

/// `println!` that gives a full or closed stdout back as an error naming
/// stdout (`?` in a function returning `Result<_, Error>`), not a panic.
macro_rules! outln {
    () => {{
        use std::io::Write as _;
        writeln!(std::io::stdout()).map_err($crate::stdout_error)?
    }};
    ($($t:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($t)*).map_err($crate::stdout_error)?
    }};
}

/// `print!` as [`outln`] writes it.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout(), $($t)*).map_err($crate::stdout_error)?
    }};
}

mod commands;
mod formats;
mod geometry_figure;

pub(crate) use isolator_cli::{svg, write_atomic};

use clap::{Parser, Subcommand};
use commands::{case, frf, lab, modes, plot, preset, statespace, statics, study, sweep};
use isolator_model::statics::static_warnings;
use isolator_model::{Error, IsolatorConfig, Model};
use std::path::PathBuf;
use std::process::ExitCode;

/// Mobility model of a weakly coupled parallel multi-DIM isolator: a rigid
/// source on six spring-damper limbs (3-2-1) on a clamped circular plate.
/// SI units, z down, axial forces positive in tension, complex amplitudes
/// with e^{jωt}. Without --config the built-in paper preset is used.
#[derive(Parser)]
#[command(name = "isolator", version, about, long_about = None)]
struct Cli {
    /// Isolator description (TOML); default: the paper preset.
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The harmonic case of the config (default: the paper's 120 Hz case).
    Case(case::CaseArgs),
    /// Axial force solution under the source's weight (and a given wrench),
    /// G's condition number, the joint masses.
    Static(statics::StaticArgs),
    /// Natural frequencies: bare plate, plate with joint masses, coupled system.
    Modes(modes::ModesArgs),
    /// Frequency sweep to CSV (and optionally an SVG of T_P).
    Sweep(sweep::SweepArgs),
    /// SVG figures: T_P and power flow against frequency (Figs. 7–8),
    /// complex-plane loci of joint velocities, joint forces and axial forces
    /// around the excitation frequency (Figs. 3–5).
    Plot(plot::PlotArgs),
    /// Simulate the paper's hammer tests on the time-domain model and write
    /// the recordings (CSV) and an experiment description.
    VirtualTest(lab::VirtualTestArgs),
    /// Power flow and power transmissibility from recorded force and
    /// acceleration (Welch), measured against the model (Figs. 7–8).
    Experiment(lab::ExperimentArgs),
    /// The linear state-space model of the time-domain realisation
    /// (`ẋ = A x + B u`, `y = C x + D u`) with the names of its states,
    /// inputs and outputs, as JSON: the isolator without an FMU.
    Statespace(statespace::StatespaceArgs),
    /// Complex mobilities (FRFs) of the coupled isolator Γ (Eq. 37) and of
    /// its substructures α, β, γ, as CSV and as Universal File Format
    /// dataset 58 (docs/frf.md).
    Frf(frf::FrfArgs),
    /// A design study (docs/studies.md): Monte-Carlo tolerances or a grid
    /// over any values of an isolator, judged by metrics and constraints;
    /// writes variants.csv/.npy, summary.json, best.toml and figures to --out.
    /// The study file names its isolator (--config does not apply).
    Study(study::StudyArgs),
    /// Print a shipped preset's TOML (a starting point for your own config):
    /// `paper` (default, Table 1 as printed) or `paper-n-per-mm` (its
    /// stiffnesses read as N/mm, docs/table1.md).
    Preset(preset::PresetArgs),
}

fn main() -> ExitCode {
    // Output piped into a program that stops reading (`isolator sweep … | head`)
    // ends this one quietly, as for every Unix tool, instead of a panic of
    // println! on the broken pipe: Rust ignores SIGPIPE by default.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition at the start of
    // main, before any thread exists, has no other effect.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    // what is still buffered is written now, its error reported like any other
    let flushed = |r: Result<(), Error>| {
        use std::io::Write as _;
        r.and_then(|()| std::io::stdout().flush().map_err(stdout_error))
    };
    match flushed(run(cli)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The error of a write to stdout (a full disk, a device error). A closed
/// stdout is not one: the Rust runtime opens /dev/null in its place, so
/// the output is discarded as with `> /dev/null`.
fn stdout_error(e: std::io::Error) -> Error {
    Error::field("stdout", format!("cannot write the output: {e}"))
}

fn run(cli: Cli) -> Result<(), Error> {
    if let Command::Preset(a) = &cli.command {
        return preset::preset(cli.config.as_deref(), a);
    }
    if let Command::Study(a) = &cli.command {
        if cli.config.is_some() {
            return Err(Error::field(
                "--config",
                "a study names its isolator in the study file (`isolator = ...`); --config does not apply",
            ));
        }
        return study::study(a);
    }
    let cfg = match &cli.config {
        Some(p) => IsolatorConfig::from_file(p)?,
        None => IsolatorConfig::paper(),
    };
    let model = Model::new(&cfg).map_err(|e| match &cli.config {
        Some(p) => commands::relocate(e, p),
        None => e.with_origin("paper preset"),
    })?;
    if matches!(
        cli.command,
        Command::Case(_) | Command::Modes(_) | Command::Sweep(_) | Command::Frf(_)
    ) && let Some(w) = static_warnings(&model)
    {
        eprintln!("{w}");
    }
    match cli.command {
        Command::Case(a) => case::case(&model, &a),
        Command::Static(a) => statics::statics(&model, &a),
        Command::Modes(a) => modes::modes(&model, &a),
        Command::Sweep(a) => sweep::sweep(&model, &a),
        Command::Plot(a) => plot::plot(&model, &a),
        Command::VirtualTest(a) => lab::virtual_test_cmd(&model, cli.config.as_deref(), &a),
        Command::Experiment(a) => lab::experiment_cmd(&model, &a),
        Command::Statespace(a) => statespace::statespace(&model, &a),
        Command::Frf(a) => {
            let origin = match &cli.config {
                Some(p) => p.file_name().unwrap_or(p.as_os_str()).to_string_lossy().into_owned(),
                None => "paper preset".to_string(),
            };
            frf::frf_cmd(&model, &origin, &a)
        }
        Command::Preset(_) | Command::Study(_) => unreachable!("handled above"),
    }
}

//! `isolator`: the multi-DIM isolator's mobility model from the command line.

mod frf;
mod geometry_figure;
mod lab;

pub(crate) use isolator_cli::{svg, write_atomic};

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use isolator_model::statespace::{Realisation, plate_with_joint_masses_hz};
use isolator_model::statics::{static_state, static_warnings};
use isolator_model::sweep::{SweepPoint, degrees, frequencies, modulus, sweep_into};
use isolator_model::system::{Foundation, force_transmissibility};
use isolator_model::{C64, Error, IsolatorConfig, Model, Response};
use nalgebra::Vector6;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use svg::{Chart, Series};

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
    Case(CaseArgs),
    /// Axial force solution under the source's weight (and a given wrench),
    /// G's condition number, the joint masses.
    Static(StaticArgs),
    /// Natural frequencies: bare plate, plate with joint masses, coupled system.
    Modes(ModesArgs),
    /// Frequency sweep to CSV (and optionally an SVG of T_P).
    Sweep(SweepArgs),
    /// SVG figures: T_P and power flow against frequency (Figs. 7–8),
    /// complex-plane loci of joint velocities, joint forces and axial forces
    /// around the excitation frequency (Figs. 3–5).
    Plot(PlotArgs),
    /// Simulate the paper's hammer tests on the time-domain model and write
    /// the recordings (CSV) and an experiment description.
    VirtualTest(lab::VirtualTestArgs),
    /// Power flow and power transmissibility from recorded force and
    /// acceleration (Welch), measured against the model (Figs. 7–8).
    Experiment(lab::ExperimentArgs),
    /// The linear state-space model of the time-domain realisation
    /// (`ẋ = A x + B u`, `y = C x + D u`) with the names of its states,
    /// inputs and outputs, as JSON: the isolator without an FMU.
    Statespace(StatespaceArgs),
    /// Complex mobilities (FRFs) of the coupled isolator Γ (Eq. 37) and of
    /// its substructures α, β, γ, as CSV and as Universal File Format
    /// dataset 58 (docs/frf.md).
    Frf(frf::FrfArgs),
    /// Print a shipped preset's TOML (a starting point for your own config):
    /// `paper` (default, Table 1 as printed) or `paper-n-per-mm` (its
    /// stiffnesses read as N/mm, docs/table1.md).
    Preset(PresetArgs),
}

#[derive(Args)]
struct PresetArgs {
    /// Which preset.
    #[arg(default_value = "paper")]
    name: String,
}

#[derive(Args)]
struct StatespaceArgs {
    /// Output file: JSON, or a Modelica class if it ends in .mo (named after
    /// the file, using Modelica.Blocks.Continuous.StateSpace).
    #[arg(long, value_name = "FILE.json|FILE.mo")]
    out: PathBuf,
}

#[derive(Args)]
struct CaseArgs {
    /// Excitation frequency, Hz (default: the config's).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    freq: Option<f64>,
    /// Excitation amplitude Fx,Fy,Fz,Mx,My,Mz at the centre of mass, N and N·m.
    #[arg(long, value_name = "Fx,Fy,Fz,Mx,My,Mz", allow_negative_numbers = true)]
    force: Option<String>,
    /// Print exactly one JSON object (complex numbers as [re, im]).
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct StaticArgs {
    /// A wrench Fx,Fy,Fz,Mx,My,Mz applied to the source at its centre of
    /// mass (N, N·m), solved in addition to the weight.
    #[arg(long, value_name = "Fx,Fy,Fz,Mx,My,Mz", allow_negative_numbers = true)]
    wrench: Option<String>,
    /// One JSON object (SI units; twists vx, vy, vz, ωx, ωy, ωz at the centre
    /// of mass): `mass`, `centre`, `condition_number`, `axial_force`,
    /// `limb_length`, `limb_strain`, `source_deflection`, `stiffness`.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ModesArgs {
    /// How many of each list to print.
    #[arg(long, default_value_t = 20)]
    count: usize,
    /// One JSON object instead of the tables: `plate_modes`,
    /// `plate_with_joint_masses_hz`, `coupled` (each mode's pole, kinetic
    /// energy shares and name); all modes, not `--count`.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Clone)]
struct BandArgs {
    /// Lowest frequency, Hz [default: 0.5, or a tabulated foundation's first
    /// frequency if higher].
    #[arg(long, allow_negative_numbers = true)]
    from: Option<f64>,
    /// Highest frequency, Hz [default: 200, or a tabulated foundation's last
    /// frequency if lower].
    #[arg(long, allow_negative_numbers = true)]
    to: Option<f64>,
    /// Number of frequencies.
    #[arg(long, default_value_t = 2000)]
    points: usize,
    /// Logarithmic spacing.
    #[arg(long)]
    log: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Excitation amplitude Fx,Fy,Fz,Mx,My,Mz (default: the config's).
    #[arg(long, value_name = "Fx,Fy,Fz,Mx,My,Mz", allow_negative_numbers = true)]
    force: Option<String>,
}

/// The default band: 0.5–200 Hz, within a tabulated foundation's range.
pub(crate) fn default_band(model: &Model) -> (f64, f64) {
    match &model.foundation {
        Foundation::Tabulated(t) => (
            t.frequency.first().copied().unwrap_or(0.5).max(0.5),
            t.frequency.last().copied().unwrap_or(200.0).min(200.0),
        ),
        _ => (0.5, 200.0),
    }
}

impl BandArgs {
    /// The band: as given, else [`default_band`].
    fn range(&self, model: &Model) -> (f64, f64) {
        let (lo, hi) = default_band(model);
        (self.from.unwrap_or(lo), self.to.unwrap_or(hi))
    }
}

#[derive(Args)]
struct SweepArgs {
    #[command(flatten)]
    band: BandArgs,
    /// Output CSV file.
    #[arg(long, value_name = "FILE", required_unless_present = "npy")]
    csv: Option<PathBuf>,
    /// Output NumPy file: the same columns as a structured float64 array
    /// (`np.load`, `pandas.DataFrame`), NaN where the CSV is empty.
    #[arg(long, value_name = "FILE.npy")]
    npy: Option<PathBuf>,
    /// Also write the power transmissibility against frequency as SVG.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

#[derive(Args)]
struct PlotArgs {
    #[command(flatten)]
    band: BandArgs,
    /// Folder for the SVG files (created if missing).
    #[arg(long, default_value = "isolator-plots")]
    out_dir: PathBuf,
    /// Half-width of the loci's band around the excitation frequency, as a
    /// fraction of it.
    #[arg(long, default_value_t = 0.25)]
    band_fraction: f64,
    /// Only the geometry figure (`geometry.svg`: top and side view, joints
    /// and limbs numbered, axes), nothing computed.
    #[arg(long)]
    geometry: bool,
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
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    if let Command::Preset(a) = &cli.command {
        if let Some(p) = &cli.config {
            return Err(Error::field(
                "--config",
                format!(
                    "`isolator preset` prints the built-in paper preset and reads no config ({} was given)",
                    p.display()
                ),
            ));
        }
        let presets = isolator_model::config::PRESETS;
        let Some((_, text)) = presets.iter().find(|(n, _)| *n == a.name) else {
            return Err(Error::field(
                "preset",
                format!(
                    "no preset named \"{}\"; the presets are {}",
                    a.name,
                    presets.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                ),
            ));
        };
        print!("{text}");
        return Ok(());
    }
    let cfg = match &cli.config {
        Some(p) => IsolatorConfig::from_file(p)?,
        None => IsolatorConfig::paper(),
    };
    let model = Model::new(&cfg).map_err(|e| match &cli.config {
        Some(p) => relocate(e, p),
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
        Command::Case(a) => case(&model, &a),
        Command::Static(a) => statics(&model, &a),
        Command::Modes(a) => modes(&model, &a),
        Command::Sweep(a) => sweep(&model, &a),
        Command::Plot(a) => plot(&model, &a),
        Command::VirtualTest(a) => lab::virtual_test_cmd(&model, cli.config.as_deref(), &a),
        Command::Experiment(a) => lab::experiment_cmd(&model, &a),
        Command::Statespace(a) => statespace(&model, &a),
        Command::Frf(a) => {
            let origin = match &cli.config {
                Some(p) => p.file_name().unwrap_or(p.as_os_str()).to_string_lossy().into_owned(),
                None => "paper preset".to_string(),
            };
            frf::frf_cmd(&model, &origin, &a)
        }
        Command::Preset(_) => unreachable!("handled above"),
    }
}

/// `x` with at most nine significant digits and no trailing zeros
/// (`-0.459`, not `-0.45899999999999996`).
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{}", if x == 0.0 { 0.0 } else { x });
    }
    let decimals = (8 - x.abs().log10().floor() as i32).clamp(0, 17) as usize;
    let t = format!("{x:.decimals$}");
    let t = if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    };
    if t == "-0" { "0".into() } else { t }
}

/// Adds the config file's line to an assembly error.
fn relocate(e: Error, path: &Path) -> Error {
    let origin = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) if e.line.is_none() => Error {
            line: isolator_model::config::locate(&text, &e.path),
            ..e
        }
        .with_origin(origin),
        _ => e.with_origin(origin),
    }
}

fn parse_six(name: &str, s: &str) -> Result<[f64; 6], Error> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(Error::field(
            name,
            format!(
                "expected six comma-separated numbers Fx,Fy,Fz,Mx,My,Mz, got {} in \"{s}\"",
                parts.len()
            ),
        ));
    }
    let mut out = [0.0; 6];
    for (k, p) in parts.iter().enumerate() {
        let v: f64 = p
            .parse()
            .map_err(|_| Error::field(name, format!("entry {} is not a number: \"{p}\"", k + 1)))?;
        if !v.is_finite() {
            return Err(Error::field(name, format!("entry {} must be finite, got {v}", k + 1)));
        }
        out[k] = v;
    }
    Ok(out)
}

fn force_of(model: &Model, arg: &Option<String>) -> Result<Vector6<C64>, Error> {
    let a = match arg {
        Some(s) => parse_six("--force", s)?,
        None => model.config.excitation.amplitude,
    };
    Ok(Vector6::from_fn(|k, _| C64::new(a[k], 0.0)))
}

fn check_freq(name: &str, f: f64) -> Result<f64, Error> {
    if !f.is_finite() || f <= 0.0 {
        return Err(Error::field(name, format!("must be finite and > 0 Hz, got {f}")));
    }
    Ok(f)
}

// --------------------------------------------------------------------- case

use isolator_model::{TWIST, WRENCH};
const TWIST_UNIT: [&str; 6] = ["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"];

/// The state-space model as a Modelica class named after the file
/// (`Modelica.Blocks.Interfaces.MIMO` with u[12], y[24] around a
/// `Modelica.Blocks.Continuous.StateSpace`), the names of its states, inputs
/// and outputs in comments; numbers in their shortest exact form.
#[allow(clippy::too_many_arguments)]
fn modelica_statespace(
    model: &Model,
    path: &Path,
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
    c: &nalgebra::DMatrix<f64>,
    d: &nalgebra::DMatrix<f64>,
    states: &[String],
    inputs: &[String],
    outputs: &[String],
) -> Result<String, Error> {
    use std::fmt::Write as _;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("Isolator");
    let ok = !stem.is_empty()
        && stem.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && stem.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        return Err(Error::field(
            "--out",
            format!(
                "a Modelica file is named after its class: \"{stem}\" is not a Modelica identifier \
                 (letters, digits and _, not starting with a digit), e.g. Isolator.mo"
            ),
        ));
    }
    let matrix = |m: &nalgebra::DMatrix<f64>| -> String {
        let mut t = String::from("[");
        for r in 0..m.nrows() {
            if r > 0 {
                t.push_str(";\n    ");
            }
            for col in 0..m.ncols() {
                if col > 0 {
                    t.push_str(", ");
                }
                let _ = write!(t, "{:e}", m[(r, col)]);
            }
        }
        t.push(']');
        t
    };
    let esc = |x: &str| x.replace('\\', "\\\\").replace('"', "\\\"");
    let mut o = String::new();
    let _ = writeln!(
        o,
        "model {stem} \"Linear state-space model of the isolator \\\"{}\\\" about its static equilibrium (isolator statespace): \
         dx/dt = A x + B u, y = C x + D u; SI units, global axes z down, axial forces positive in tension\"",
        esc(&model.config.name)
    );
    let _ = writeln!(
        o,
        "  extends Modelica.Blocks.Interfaces.MIMO(final nin = {}, final nout = {});",
        b.ncols(),
        c.nrows()
    );
    for (what, names) in [("u", inputs), ("y", outputs), ("x", states)] {
        for (k, n) in names.iter().enumerate() {
            let _ = writeln!(o, "  // {what}[{}]: {n}", k + 1);
        }
    }
    for (name, m) in [("A", a), ("B", b), ("C", c), ("D", d)] {
        let _ = writeln!(
            o,
            "  parameter Real {name}[{}, {}] = {};",
            m.nrows(),
            m.ncols(),
            matrix(m)
        );
    }
    let _ = writeln!(
        o,
        "  Modelica.Blocks.Continuous.StateSpace stateSpace(final A = A, final B = B, final C = C, final D = D, \
         initType = Modelica.Blocks.Types.Init.InitialState);"
    );
    o.push_str("equation\n  connect(u, stateSpace.u);\n  connect(stateSpace.y, y);\n");
    let _ = writeln!(o, "end {stem};");
    Ok(o)
}

/// `isolator statespace`: A, B, C, D of the realisation (docs/model.md §5)
/// and the names of its states, inputs and outputs, as JSON.
fn statespace(model: &Model, a: &StatespaceArgs) -> Result<(), Error> {
    let real = Realisation::new(model)?;
    let (c_y, d_y) = real.output_matrices();
    let nq = real.Pq.nrows();
    let axes = ["x", "y", "z", "rx", "ry", "rz"];
    let q_name = |i: usize| -> String {
        if i < 6 {
            format!("source.{}", axes[i])
        } else if i < 6 + real.n_modes {
            format!("plate.eta[{}]", i - 5)
        } else {
            format!("joint[{}].w", i - 5 - real.n_modes)
        }
    };
    // each state is one coordinate of q (q = Pq x) or one velocity (q̇ = Vx x)
    let mut states = Vec::with_capacity(real.n_states());
    for j in 0..real.n_states() {
        let find = |m: &nalgebra::DMatrix<f64>| (0..nq).find(|&i| m[(i, j)] == 1.0);
        let name = match (find(&real.Pq), find(&real.Vx)) {
            (Some(i), _) => q_name(i),
            (None, Some(i)) => format!("der({})", q_name(i)),
            (None, None) => format!("x[{}]", j + 1),
        };
        states.push(name);
    }
    let mut inputs: Vec<String> = WRENCH.iter().map(|w| format!("source.{w}")).collect();
    inputs.extend((1..=6).map(|i| format!("plate.F[{i}]")));
    let mut outputs: Vec<String> = TWIST.iter().map(|w| format!("source.{w}")).collect();
    outputs.extend((1..=6).map(|i| format!("limb[{i}].f")));
    outputs.extend((1..=6).map(|i| format!("joint[{i}].v")));
    outputs.extend((1..=6).map(|i| format!("joint[{i}].F")));
    let rows = |m: &nalgebra::DMatrix<f64>| -> serde_json::Value {
        (0..m.nrows())
            .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>()
            .into()
    };
    let doc = serde_json::json!({
        "description": "linear state-space model of the isolator's time-domain realisation about the static \
            equilibrium: dx/dt = A x + B u, y = C x + D u (SI units, global axes z down, axial forces + in tension; \
            inputs: the wrench on the source at its centre of mass and transverse forces on the plate at the \
            joints; outputs: the source's twist, the axial forces, the joints' transverse velocities and the \
            forces on the plate)",
        "config": model.config.name,
        "states": states,
        "inputs": inputs,
        "outputs": outputs,
        "A": rows(&real.A),
        "B": rows(&real.B),
        "C": rows(&c_y),
        "D": rows(&d_y),
    });
    let modelica = a.out.extension().and_then(|e| e.to_str()) == Some("mo");
    let text = if modelica {
        modelica_statespace(model, &a.out, &real.A, &real.B, &c_y, &d_y, &states, &inputs, &outputs)?
    } else {
        serde_json::to_string_pretty(&doc).map_err(|e| Error::field("statespace", e.to_string()))?
    };
    write_atomic(&a.out, text.as_bytes())?;
    println!(
        "wrote {}: {} states, {} inputs, {} outputs",
        a.out.display(),
        real.n_states(),
        real.B.ncols(),
        c_y.nrows()
    );
    Ok(())
}

fn cjson(z: &C64) -> serde_json::Value {
    serde_json::json!([z.re, z.im])
}

fn vjson(v: &Vector6<C64>) -> serde_json::Value {
    serde_json::Value::Array(v.iter().map(cjson).collect())
}

/// The `case --json` object.
fn case_json(r: &Response) -> serde_json::Value {
    serde_json::json!({
        "frequency_hz": r.frequency_hz,
        "axial_force": vjson(&r.axial_force),
        "source_velocity": vjson(&r.source_velocity),
        "joint_velocity": vjson(&r.joint_velocity),
        "joint_force": vjson(&r.joint_force),
        "power_in": r.power_in,
        "power_out": r.power_out,
        "power_dissipated": r.power_dissipated,
        "transmissibility": r.transmissibility,
    })
}

fn polar(z: &C64) -> String {
    format!("{:>12.5e} ∠{:>8.2}°", z.norm(), z.arg().to_degrees())
}

fn case(model: &Model, a: &CaseArgs) -> Result<(), Error> {
    let f = check_freq("--freq", a.freq.unwrap_or(model.config.excitation.frequency))?;
    let force = force_of(model, &a.force)?;
    let r = model.solve(f, &force)?;
    let all = r
        .force
        .iter()
        .chain(&r.source_velocity)
        .chain(&r.axial_force)
        .chain(&r.joint_velocity)
        .chain(&r.joint_force);
    let scalars = [r.power_in, r.power_out, r.power_dissipated, r.transmissibility];
    if all.flat_map(|z| [z.re, z.im]).chain(scalars).any(|x| !x.is_finite()) {
        return Err(overflow(a.force.is_some()));
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&case_json(&r)).expect("JSON of numbers")
        );
        return Ok(());
    }
    println!("isolator \"{}\" at {} Hz", model.config.name, r.frequency_hz);
    println!("(amplitude ∠ phase of e^{{jωt}}; SI units; z down; axial force + in tension)\n");
    println!("source at its centre of mass");
    for k in 0..6 {
        println!(
            "  {:<2} = {:>10}   {:<2} = {}  {}",
            WRENCH[k],
            format!("{}", r.force[k].re),
            TWIST[k],
            polar(&r.source_velocity[k]),
            TWIST_UNIT[k]
        );
    }
    println!("\nlimb  top  axial force f [N]        joint  velocity v_C [m/s]     force on plate F_C [N]");
    for i in 0..6 {
        println!(
            "  {}   B{}  {}   A{}   {}   {}",
            i + 1,
            model.geometry.top_joint[i] + 1,
            polar(&r.axial_force[i]),
            i + 1,
            polar(&r.joint_velocity[i]),
            polar(&r.joint_force[i])
        );
    }
    println!("\npower into the source      P_in   = {:.6e} W", r.power_in);
    println!("power into the foundation  P_out  = {:.6e} W", r.power_out);
    println!("power dissipated in limbs  P_diss = {:.6e} W", r.power_dissipated);
    // below 1e-15 (−150 dB) T_P is rounding of a foundation that takes no
    // power, whatever its sign
    if r.transmissibility > 1e-15 {
        println!(
            "power transmissibility     T_P    = {:.6e} ({:.2} dB)",
            r.transmissibility,
            r.transmissibility_db()
        );
    } else {
        println!(
            "power transmissibility     T_P    = {:.6e} (no dB: the foundation takes no power — lossless, to \
             rounding)",
            r.transmissibility
        );
    }
    Ok(())
}

// ------------------------------------------------------------------- static

fn statics(model: &Model, a: &StaticArgs) -> Result<(), Error> {
    let g = &model.geometry;
    let s = &model.source;
    if a.json {
        let st = static_state(model);
        let m6 = |m: &nalgebra::Matrix6<f64>| -> Vec<Vec<f64>> {
            (0..6).map(|r| (0..6).map(|c| m[(r, c)]).collect()).collect()
        };
        let doc = serde_json::json!({
            "mass": s.mass,
            "centre": [s.centre.x, s.centre.y, s.centre.z],
            "condition_number": g.condition_number,
            "weight": st.weight.as_slice(),
            "axial_force": st.axial.as_slice(),
            "limb_length": g.length,
            "limb_strain": st.strain,
            "source_deflection": st.deflection.map(|d| d.as_slice().to_vec()),
            "stiffness": m6(&st.stiffness),
            "preload_stiffness": m6(&st.preload_stiffness),
            "preload_eigenvalues": st.preload_eigenvalues,
            "stable": st.stable,
            "preload_stiffness_in_model": model.preload.is_some(),
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| Error::field("static", e.to_string()))?
        );
        return Ok(());
    }
    println!(
        "isolator \"{}\": static axial force solution (Eq. 11, f = G⁻¹ W)\n",
        model.config.name
    );
    println!(
        "source: m = {:.6} kg, Ixx = Iyy = {:.6} kg·m², Izz = {:.6} kg·m², c = ({}, {}, {}) m",
        s.mass,
        s.inertia[0],
        s.inertia[2],
        short(s.centre.x),
        short(s.centre.y),
        short(s.centre.z)
    );
    println!("G condition number (2-norm): {:.4}\n", g.condition_number);
    let weight = Vector6::new(
        0.0,
        0.0,
        s.mass * isolator_model::config::STANDARD_GRAVITY,
        0.0,
        0.0,
        0.0,
    );
    let extra = match &a.wrench {
        Some(w) => Some(parse_six("--wrench", w)?),
        None => None,
    };
    let fw = extra.map(|w| {
        let w = Vector6::from_row_slice(&w);
        g.axial_forces(&isolator_model::geometry::wrench_about_origin(&s.centre, &w))
    });
    let f0 = g.axial_forces(&isolator_model::geometry::wrench_about_origin(&s.centre, &weight));
    print!("limb  top  length [m]  S_i (unit line vector, up)      f under weight [N]  joint mass [kg]");
    if fw.is_some() {
        print!("  f under wrench [N]");
    }
    println!();
    for i in 0..6 {
        let si = g.S[i];
        print!(
            "  {}   B{}  {:.6}   ({:>9.6}, {:>9.6}, {:>9.6})   {:>14.6}      {:>10.6}",
            i + 1,
            g.top_joint[i] + 1,
            g.length[i],
            si.x,
            si.y,
            si.z,
            f0[i],
            model.joint_mass[i]
        );
        if let Some(fw) = &fw {
            print!("  {:>14.6}", fw[i]);
        }
        println!();
    }
    println!(
        "\nsum of joint masses {:.6} kg (source mass {:.6} kg); negative f is compression",
        model.joint_mass.iter().sum::<f64>(),
        s.mass
    );
    let st = static_state(model);
    println!(
        "limb strain under the weight (elongation / length): {}",
        st.strain
            .iter()
            .map(|e| format!("{:+.1} %", 100.0 * e))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(d) = st.deflection {
        println!(
            "source deflection under the weight on a rigid base: ({}) mm, ({}) mrad",
            (0..3)
                .map(|i| format!("{:.3}", 1e3 * d[i]))
                .collect::<Vec<_>>()
                .join(", "),
            (3..6)
                .map(|i| format!("{:.3}", 1e3 * d[i]))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    println!(
        "eigenvalues of K + K_g (the mount's stiffness at c on a rigid base with the preload's geometric \
         stiffness): {}; {}",
        st.preload_eigenvalues
            .iter()
            .map(|x| format!("{x:.4e}"))
            .collect::<Vec<_>>()
            .join(", "),
        if st.stable {
            "stable"
        } else {
            "UNSTABLE (negative ones: the source would tip or buckle)"
        }
    );
    if let Some(w) = static_warnings(model) {
        println!("\n{w}");
    }
    Ok(())
}

// -------------------------------------------------------------------- modes

fn modes(model: &Model, a: &ModesArgs) -> Result<(), Error> {
    if a.count == 0 {
        return Err(Error::field(
            "--count",
            "must be at least 1 (how many modes each table lists)",
        ));
    }
    if a.json {
        return modes_json(model);
    }
    println!("isolator \"{}\": natural frequencies\n", model.config.name);
    match &model.foundation {
        Foundation::Plate(p) => {
            println!(
                "bare clamped plate ({} modes kept, residual flexibility {}):",
                p.modes.len(),
                if p.config.residual_flexibility { "on" } else { "off" }
            );
            println!("   #   m  n  λ²          f [Hz]");
            for (k, md) in p.modes.iter().enumerate().take(a.count) {
                println!(
                    "  {:>2}  {:>2} {:>2}  {:<10.4}  {:.3}{}",
                    k + 1,
                    md.m,
                    md.n,
                    md.lambda * md.lambda,
                    md.omega / (2.0 * std::f64::consts::PI),
                    if md.m > 0 {
                        if md.sin { "  (sin)" } else { "  (cos)" }
                    } else {
                        ""
                    }
                );
            }
            let fj = plate_with_joint_masses_hz(model)?;
            println!("\nplate with joint masses {:?} kg:", round4(&model.joint_mass));
            for (k, f) in fj.iter().enumerate().take(a.count) {
                println!("  {:>2}  {:.3} Hz", k + 1, f);
            }
        }
        Foundation::Rigid => println!("rigid foundation: no foundation modes"),
        Foundation::Tabulated(_) => {
            println!("tabulated foundation: its modes are not known to the model")
        }
    }
    println!();
    match Realisation::new(model) {
        Ok(real) => {
            let shapes = real.mode_shapes()?;
            println!(
                "coupled system ({} first-order states): poles with Im(s) ≥ 0, and where each mode's kinetic \
                 energy is",
                real.n_states()
            );
            println!("   #   f_n [Hz]      ζ         s [1/s]                    source  plate  joints  mode");
            for (k, m) in shapes.iter().enumerate().take(a.count) {
                let p = &m.pole;
                let s = format!("{:.4} {:+.4}j", p.s.re, p.s.im);
                println!(
                    "  {:>2}  {:<12.4}  {:<8.5}  {:<25}  {:>5.1}%  {:>4.1}%  {:>5.1}%  {}{}",
                    k + 1,
                    p.frequency_hz,
                    p.damping_ratio,
                    s,
                    100.0 * m.source.iter().sum::<f64>(),
                    100.0 * m.plate + 0.0, // + 0.0: no "-0.0 %"
                    100.0 * m.joints + 0.0,
                    mode_name(model, m),
                    match (p.s.im.abs() < 1e-9 * p.s.norm().max(1.0), p.s.re > 0.0) {
                        (true, true) => " (real pole, UNSTABLE: grows)",
                        (true, false) => " (real pole)",
                        (false, true) => " (UNSTABLE: grows)",
                        (false, false) => "",
                    }
                );
            }
            match preload_growing(model, &shapes) {
                Some(0) => println!("\nwith the preload's geometric stiffness every mode is stable"),
                Some(n) => println!(
                    "\nwith the preload's geometric stiffness {n} poles grow: the source would tip or buckle under \
                     its weight{}",
                    if model.preload.is_some() {
                        " (included above)"
                    } else {
                        " (the paper's model, above, leaves it out: [limbs] preload_stiffness = true)"
                    }
                ),
                None => {}
            }
        }
        Err(e) => println!("coupled system: no time-domain realisation ({e})"),
    }
    Ok(())
}

/// How many poles grow (Re s > 0) once the preload's geometric stiffness
/// is counted: among `shapes` (the model's own modes) if the model has it,
/// else those of the same model with it; `None` without a time-domain
/// realisation.
fn preload_growing(model: &Model, shapes: &[isolator_model::statespace::ModeShape]) -> Option<usize> {
    if model.preload.is_some() {
        return Some(shapes.iter().filter(|m| m.pole.s.re > 0.0).count());
    }
    let mut cfg = model.config.clone();
    cfg.preload_stiffness = true;
    let poles = Realisation::new(&Model::new(&cfg).ok()?).ok()?.poles().ok()?;
    Some(poles.iter().filter(|p| p.s.re > 0.0).count())
}

/// `isolator modes --json`.
fn modes_json(model: &Model) -> Result<(), Error> {
    let (plate, with_masses) = match &model.foundation {
        Foundation::Plate(p) => (
            p.modes
                .iter()
                .map(|md| {
                    serde_json::json!({
                        "m": md.m, "n": md.n, "sin": md.sin, "lambda2": md.lambda * md.lambda,
                        "frequency_hz": md.omega / (2.0 * std::f64::consts::PI),
                    })
                })
                .collect::<Vec<_>>(),
            plate_with_joint_masses_hz(model)?,
        ),
        _ => (Vec::new(), Vec::new()),
    };
    let shapes = match Realisation::new(model) {
        Ok(real) => Some(real.mode_shapes()?),
        Err(_) => None,
    };
    let coupled: Vec<serde_json::Value> = shapes
        .iter()
        .flatten()
        .map(|m| {
            serde_json::json!({
                "frequency_hz": m.pole.frequency_hz,
                "damping_ratio": m.pole.damping_ratio,
                "s": [m.pole.s.re, m.pole.s.im],
                "source_share": m.source,
                "plate_share": m.plate,
                "joint_share": m.joints,
                "name": mode_name(model, m),
                "stable": m.pole.s.re < 0.0,
            })
        })
        .collect();
    let growing = shapes.as_deref().and_then(|sh| preload_growing(model, sh));
    let doc = serde_json::json!({
        "plate_modes": plate,
        "plate_with_joint_masses_hz": with_masses,
        "coupled": coupled,
        "preload": {
            "in_model": model.preload.is_some(),
            "stable": growing.map(|n| n == 0),
            "growing_poles": growing,
        },
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&doc).map_err(|e| Error::field("modes", e.to_string()))?
    );
    Ok(())
}

/// A coupled mode's plain name: the source DOF (and a second one with a
/// fifth of the source's share or more), the plate mode (m, n), or the
/// joint masses and the plate mode they ride on.
fn mode_name(model: &Model, m: &isolator_model::statespace::ModeShape) -> String {
    const DOF: [&str; 6] = [
        "sway along x",
        "sway along y",
        "bounce (z)",
        "rocking about x",
        "rocking about y",
        "yaw (about z)",
    ];
    let plate_mode = || match (&model.foundation, m.dominant_plate_mode) {
        (Foundation::Plate(p), Some(k)) if k < p.modes.len() => {
            let md = &p.modes[k];
            let kind = match (md.m, md.sin) {
                (0, _) => "",
                (_, true) => " sin",
                (_, false) => " cos",
            };
            format!("plate ({},{}){kind}", md.m, md.n)
        }
        _ => "plate".to_string(),
    };
    match m.kind() {
        "plate" => plate_mode(),
        "joints" => format!("joint masses on {}", plate_mode()),
        _ => {
            let mut order: Vec<usize> = (0..6).collect();
            order.sort_by(|a, b| m.source[*b].total_cmp(&m.source[*a]));
            let total: f64 = m.source.iter().sum();
            if m.source[order[1]] >= 0.2 * total {
                format!("source {} + {}", DOF[order[0]], DOF[order[1]])
            } else {
                format!("source {}", DOF[order[0]])
            }
        }
    }
}

fn round4(v: &[f64; 6]) -> Vec<f64> {
    v.iter().map(|x| (x * 1e4).round() / 1e4).collect()
}

// -------------------------------------------------------------------- sweep

fn run_sweep(model: &Model, band: &BandArgs) -> Result<Vec<SweepPoint>, Error> {
    let (from, to) = band.range(model);
    let freqs = frequencies(from, to, band.points, band.log)?;
    let force = force_of(model, &band.force)?;
    let mut out = vec![SweepPoint::default(); freqs.len()];
    let chunk = 512;
    let progress = if freqs.len() >= 20_000 {
        let pb = ProgressBar::new(freqs.len() as u64);
        pb.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} frequencies ({eta} left)").expect("valid template"),
        );
        Some(pb)
    } else {
        None
    };
    let work = |out: &mut [SweepPoint]| -> Result<(), Error> {
        out.par_chunks_mut(chunk)
            .zip(freqs.par_chunks(chunk))
            .try_for_each(|(o, f)| {
                sweep_into(model, &force, f, o)?;
                if let Some(pb) = &progress {
                    pb.inc(f.len() as u64);
                }
                Ok(())
            })
    };
    match band.threads {
        Some(0) => return Err(Error::field("--threads", "must be ≥ 1")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Error::field("--threads", e.to_string()))?
            .install(|| work(&mut out))?,
        None => work(&mut out)?,
    }
    if let Some(pb) = progress {
        pb.finish_and_clear();
    }
    let finite = |p: &SweepPoint| {
        [p.power_in, p.power_out, p.power_dissipated, p.transmissibility]
            .iter()
            .all(|x| x.is_finite())
            && p.axial_force
                .iter()
                .chain(&p.joint_velocity)
                .chain(&p.joint_force)
                .chain(&p.transmitted)
                .all(|z| modulus(z).is_finite())
    };
    if let Some(p) = out.iter().find(|p| !finite(p)) {
        let e = overflow(band.force.is_some());
        return Err(Error::field(&e.path, format!("at {} Hz: {}", p.frequency_hz, e.reason)));
    }
    Ok(out)
}

/// The error for a result that left double precision, naming what the user
/// gave that is too large.
fn overflow(force_given: bool) -> Error {
    if force_given {
        Error::field(
            "--force",
            "the results overflow double precision: the force is too large",
        )
    } else {
        Error::field(
            "excitation.amplitude",
            "the results overflow double precision: the excitation (or a stiffness, damping or mass) is too large",
        )
    }
}

/// The sweep's columns: magnitudes, then (appended, so that the first 24
/// columns keep their places) the phases of the complex quantities, the
/// moduli of the transmitted resultant `W_C` and the force transmissibility
/// `T_F,k = |W_C,k| / |F_S,k|` of each excited direction.
fn sweep_columns(force: &Vector6<C64>) -> Vec<String> {
    const UNIT: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];
    let mut c: Vec<String> = [
        "frequency [Hz]",
        "P_in [W]",
        "P_out [W]",
        "P_diss [W]",
        "T_P [1]",
        "T_P [dB]",
    ]
    .map(String::from)
    .into();
    for (name, unit) in [
        ("|f", "| [N]"),
        ("|v_C", "| [m/s]"),
        ("|F_C", "| [N]"),
        ("arg f", " [deg]"),
        ("arg v_C", " [deg]"),
        ("arg F_C", " [deg]"),
    ] {
        c.extend((1..=6).map(|i| format!("{name}{i}{unit}")));
    }
    for (k, name) in WRENCH.iter().enumerate() {
        c.push(format!("|W_C {name}| [{}]", UNIT[k]));
    }
    // the directions with a T_F are those force_transmissibility gives one
    let excited = force_transmissibility(force, &Vector6::from_element(1.0));
    c.extend(
        (0..6)
            .filter(|&k| excited[k].is_some())
            .map(|k| format!("T_F {} [1]", WRENCH[k])),
    );
    c
}

/// One sweep point's values in the order of [`sweep_columns`]; `T_P [dB]`
/// is NaN where T_P ≤ 0 (a lossless foundation's rounding around 0).
fn sweep_row(p: &SweepPoint, force: &Vector6<C64>, out: &mut Vec<f64>) {
    out.clear();
    out.extend([
        p.frequency_hz,
        p.power_in,
        p.power_out,
        p.power_dissipated,
        p.transmissibility,
        if p.transmissibility > 0.0 {
            10.0 * p.transmissibility.log10()
        } else {
            f64::NAN
        },
    ]);
    let amplitudes = [&p.axial_force, &p.joint_velocity, &p.joint_force];
    for v in amplitudes {
        out.extend(v.iter().map(modulus));
    }
    for v in amplitudes {
        out.extend(v.iter().map(degrees));
    }
    let transmitted = Vector6::from(p.transmitted.map(|z| modulus(&z)));
    out.extend_from_slice(transmitted.as_slice());
    out.extend(force_transmissibility(force, &transmitted).iter().flatten());
}

/// The sweep's CSV ([`sweep_columns`]); a NaN is written as an empty field.
fn sweep_csv(points: &[SweepPoint], force: &Vector6<C64>) -> String {
    let columns = sweep_columns(force);
    let mut s = columns.join(",");
    s.push('\n');
    // rows formatted in parallel chunks, each into one buffer (the text is
    // most of a large sweep's cost)
    let chunks: Vec<String> = points
        .par_chunks(4096)
        .map(|chunk| {
            use std::fmt::Write as _;
            let mut t = String::with_capacity(chunk.len() * 900);
            let mut row = Vec::with_capacity(columns.len());
            for p in chunk {
                sweep_row(p, force, &mut row);
                for (k, v) in row.iter().enumerate() {
                    if k > 0 {
                        t.push(',');
                    }
                    if !v.is_nan() {
                        let _ = write!(t, "{v:e}");
                    }
                }
                t.push('\n');
            }
            t
        })
        .collect();
    s.reserve(chunks.iter().map(String::len).sum());
    for c in chunks {
        s.push_str(&c);
    }
    s
}

/// The sweep as a NumPy `.npy` file (format 1.0): a structured array of one
/// little-endian float64 field per column, named as the CSV's header
/// (`np.load(f)["T_P [dB]"]`, `pandas.DataFrame(np.load(f))`); NaN where
/// the CSV is empty.
fn sweep_npy(points: &[SweepPoint], force: &Vector6<C64>) -> Vec<u8> {
    let columns = sweep_columns(force);
    let fields: Vec<String> = columns
        .iter()
        .map(|c| format!("('{}', '<f8')", c.replace('\\', "\\\\").replace('\'', "\\'")))
        .collect();
    let mut header = format!(
        "{{'descr': [{}], 'fortran_order': False, 'shape': ({},), }}",
        fields.join(", "),
        points.len()
    );
    // magic (6) + version (2) + length (2) + header, padded to 64 bytes
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + points.len() * columns.len() * 8);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    let mut row = Vec::with_capacity(columns.len());
    for p in points {
        sweep_row(p, force, &mut row);
        for v in &row {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

fn sweep(model: &Model, a: &SweepArgs) -> Result<(), Error> {
    let points = run_sweep(model, &a.band)?;
    let (from, to) = a.band.range(model);
    let force = force_of(model, &a.band.force)?;
    // everything formatted before anything is written: an error leaves no file
    let mut files: Vec<(&PathBuf, Vec<u8>)> = Vec::new();
    if let Some(p) = &a.csv {
        files.push((p, sweep_csv(&points, &force).into_bytes()));
    }
    if let Some(p) = &a.npy {
        files.push((p, sweep_npy(&points, &force)));
    }
    if let Some(p) = &a.plot {
        let chart = transmissibility_chart(model, &points, a.band.log || to / from > 20.0, &force);
        files.push((p, chart.render().into_bytes()));
    }
    for (path, bytes) in &files {
        write_atomic(path, bytes)?;
    }
    eprintln!(
        "wrote {} frequencies {}–{} Hz to {}",
        points.len(),
        from,
        to,
        files
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" and ")
    );
    Ok(())
}

// --------------------------------------------------------------------- plot

/// The excitation in words with units (`120 Hz: Fx 1 N, Fz 1 N, My 1 N m`).
fn excitation_words(model: &Model, force: &Vector6<C64>) -> String {
    const UNIT: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];
    let parts: Vec<String> = (0..6)
        .filter(|&k| force[k].norm() > 0.0)
        .map(|k| format!("{} {} {}", WRENCH[k], short(force[k].norm()), UNIT[k]))
        .collect();
    format!("{} Hz: {}", short(model.config.excitation.frequency), parts.join(", "))
}

fn transmissibility_chart(model: &Model, points: &[SweepPoint], log_x: bool, force: &Vector6<C64>) -> Chart {
    let f0 = model.config.excitation.frequency;
    let in_band =
        points.first().is_some_and(|p| p.frequency_hz <= f0) && points.last().is_some_and(|p| p.frequency_hz >= f0);
    let mark = model
        .solve(f0, force)
        .ok()
        .filter(|r| in_band && r.transmissibility > 0.0)
        .map(|r| (f0, r.transmissibility_db()));
    Chart {
        title: format!(
            "Power transmissibility T_P = P_out/P_in — \"{}\" (cf. paper Fig. 8)",
            model.config.name
        ),
        x_label: "frequency [Hz]".into(),
        y_label: "T_P [dB]".into(),
        log_x,
        equal_axes: false,
        series: vec![Series {
            name: "model".into(),
            points: points
                .iter()
                .map(|p| (p.frequency_hz, 10.0 * p.transmissibility.log10()))
                .collect(),
            marks: mark.into_iter().collect(),
        }],
        note: Some(format!(
            "{}excitation {}",
            if mark.is_some() { "● " } else { "" },
            excitation_words(model, force)
        )),
    }
}

fn plot(model: &Model, a: &PlotArgs) -> Result<(), Error> {
    let geometry = geometry_figure::geometry_svg(model);
    if a.geometry {
        write_atomic(&a.out_dir.join("geometry.svg"), geometry.as_bytes())?;
        eprintln!("wrote geometry.svg to {}", a.out_dir.display());
        return Ok(());
    }
    let points = run_sweep(model, &a.band)?;
    let (from, to) = a.band.range(model);
    let log_x = a.band.log || to / from > 20.0;
    let mut files: Vec<(String, String)> = vec![("geometry.svg".into(), geometry)];
    files.push((
        "transmissibility.svg".into(),
        transmissibility_chart(model, &points, log_x, &force_of(model, &a.band.force)?).render(),
    ));
    let power = Chart {
        title: format!("Power flow — \"{}\" (cf. paper Fig. 7)", model.config.name),
        x_label: "frequency [Hz]".into(),
        y_label: "power [dB re 1 W]".into(),
        log_x,
        equal_axes: false,
        series: vec![
            Series {
                name: "P_in".into(),
                points: points
                    .iter()
                    .map(|p| (p.frequency_hz, 10.0 * p.power_in.log10()))
                    .collect(),
                marks: vec![],
            },
            Series {
                name: "P_out".into(),
                points: points
                    .iter()
                    .map(|p| (p.frequency_hz, 10.0 * p.power_out.log10()))
                    .collect(),
                marks: vec![],
            },
            Series {
                name: "P_diss".into(),
                points: points
                    .iter()
                    .map(|p| (p.frequency_hz, 10.0 * p.power_dissipated.log10()))
                    .collect(),
                marks: vec![],
            },
        ],
        note: Some("P_diss (dashed) lies on P_in wherever P_out ≪ P_in".into()),
    };
    files.push(("power.svg".into(), power.render()));

    // loci around the excitation frequency
    let f0 = model.config.excitation.frequency;
    if !(a.band_fraction > 0.0 && a.band_fraction < 1.0) {
        return Err(Error::field(
            "--band-fraction",
            format!("must be in (0, 1), got {}", a.band_fraction),
        ));
    }
    let force = force_of(model, &a.band.force)?;
    // fine enough that the lightly damped plate resonances stay round
    let lf = frequencies(f0 * (1.0 - a.band_fraction), f0 * (1.0 + a.band_fraction), 4001, false)?;
    let responses: Vec<Response> = lf
        .par_iter()
        .map(|f| model.solve(*f, &force))
        .collect::<Result<_, _>>()?;
    let at_f0 = model.solve(f0, &force)?;
    // one panel per joint (or limb), each on its own scale: the paper
    // discusses the shape of each one's locus
    let locus = |title: &str, unit: &str, prefix: &str, get: &dyn Fn(&Response) -> Vector6<C64>| {
        let charts: Vec<Chart> = (0..6)
            .map(|i| Chart {
                title: format!("{prefix}{}", i + 1),
                x_label: format!("Re [{unit}]"),
                y_label: format!("Im [{unit}]"),
                log_x: false,
                equal_axes: true,
                series: vec![Series {
                    name: format!("{prefix}{}", i + 1),
                    points: responses.iter().map(|r| (get(r)[i].re, get(r)[i].im)).collect(),
                    marks: vec![(get(&at_f0)[i].re, get(&at_f0)[i].im)],
                }],
                note: None,
            })
            .collect();
        svg::panels(
            &format!(
                "{title} — \"{}\", {:.1}–{:.1} Hz, ● = {} Hz (the excitation)",
                model.config.name,
                lf[0],
                lf[lf.len() - 1],
                short(f0)
            ),
            &charts,
            3,
        )
    };
    files.push((
        "joint-velocity-locus.svg".into(),
        locus(
            "Transverse velocity at the bottom joints (cf. Fig. 3)",
            "m/s",
            "A",
            &|r| r.joint_velocity,
        ),
    ));
    files.push((
        "joint-force-locus.svg".into(),
        locus("Transverse force at the bottom joints (cf. Fig. 4)", "N", "A", &|r| {
            r.joint_force
        }),
    ));
    files.push((
        "axial-force-locus.svg".into(),
        locus("Axial force of the six limbs (cf. Fig. 5)", "N", "limb ", &|r| {
            r.axial_force
        }),
    ));
    for (name, body) in &files {
        write_atomic(&a.out_dir.join(name), body.as_bytes())?;
    }
    eprintln!(
        "wrote {} to {}",
        files.iter().map(|f| f.0.as_str()).collect::<Vec<_>>().join(", "),
        a.out_dir.display()
    );
    Ok(())
}

//! The subcommands of `isolator`, one file each, over the shared pieces
//! here: the band and force options, number formatting, the sweep they
//! share. The writers of files are in `crate::formats`.

pub(crate) mod case;
pub(crate) mod frf;
pub(crate) mod lab;
pub(crate) mod modes;
pub(crate) mod plot;
pub(crate) mod preset;
pub(crate) mod statespace;
pub(crate) mod statics;
pub(crate) mod study;
pub(crate) mod sweep;

use crate::formats::*;
use crate::geometry_figure;
use crate::svg::{self, Chart, Series};
use crate::write_atomic;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use isolator_model::statespace::{Realisation, plate_with_joint_masses_hz};
use isolator_model::statics::{static_state, static_warnings};
use isolator_model::sweep::{SweepPoint, frequencies, modulus, sweep_into};
use isolator_model::system::Foundation;
use isolator_model::{C64, Error, Model, Response};
use nalgebra::Vector6;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Args, Clone)]
pub(crate) struct BandArgs {
    /// Lowest frequency, Hz [default: 0.5, or a tabulated foundation's first
    /// frequency if higher].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) from: Option<f64>,
    /// Highest frequency, Hz [default: 200, or a tabulated foundation's last
    /// frequency if lower].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) to: Option<f64>,
    /// Number of frequencies.
    #[arg(long, default_value_t = 2000)]
    pub(crate) points: usize,
    /// Logarithmic spacing.
    #[arg(long)]
    pub(crate) log: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Excitation amplitude Fx,Fy,Fz,Mx,My,Mz (default: the config's).
    #[arg(long, value_name = "Fx,Fy,Fz,Mx,My,Mz", allow_negative_numbers = true)]
    pub(crate) force: Option<String>,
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

/// (`-0.459`, not `-0.45899999999999996`).
pub(crate) fn short(x: f64) -> String {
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

/// `--threads` checked: at least 1, at most four per core (16 at least):
/// more only add overhead, and a pool of 10⁵ threads takes minutes to start.
pub(crate) fn threads(n: Option<usize>) -> Result<Option<usize>, Error> {
    isolator_model::sweep::check_threads("--threads", n, "")
}

/// Adds the config file's line to an assembly error.
pub(crate) fn relocate(e: Error, path: &Path) -> Error {
    let origin = path.display().to_string();
    match isolator_model::config::read_text(path, isolator_model::config::MAX_CONFIG_BYTES) {
        Ok(text) if e.line.is_none() => Error {
            line: isolator_model::config::locate(&text, &e.path),
            ..e
        }
        .with_origin(origin),
        _ => e.with_origin(origin),
    }
}

pub(crate) fn parse_six(name: &str, s: &str) -> Result<[f64; 6], Error> {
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

pub(crate) fn force_of(model: &Model, arg: &Option<String>) -> Result<Vector6<C64>, Error> {
    let (a, name) = match arg {
        Some(s) => (parse_six("--force", s)?, "--force"),
        None => (model.config.excitation.amplitude, "excitation.amplitude"),
    };
    if a.iter().all(|&x| x == 0.0) {
        return Err(Error::field(
            name,
            "all six components are 0: nothing excites the source, and T_P = P_out/P_in would be 0/0",
        ));
    }
    Ok(Vector6::from_fn(|k, _| C64::new(a[k], 0.0)))
}

pub(crate) fn check_freq(name: &str, f: f64) -> Result<f64, Error> {
    if !f.is_finite() || f <= 0.0 {
        return Err(Error::field(name, format!("must be finite and > 0 Hz, got {f}")));
    }
    Ok(f)
}

pub(crate) fn run_sweep(model: &Model, band: &BandArgs) -> Result<Vec<SweepPoint>, Error> {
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
    match threads(band.threads)? {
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
pub(crate) fn overflow(force_given: bool) -> Error {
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

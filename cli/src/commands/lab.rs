//! `isolator virtual-test` and `isolator experiment`: the paper's hammer
//! tests, simulated and processed (docs/model.md §7).

use crate::svg::{self, Chart, Series};
use crate::write_atomic;
use clap::Args;
use isolator_model::experiment::{Direction, ExperimentSpec, PowerSpectra, Recording, conversion_index, process};
use isolator_model::rig::{RigOptions, virtual_test};
use isolator_model::{Error, IsolatorConfig, Model};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct VirtualTestArgs {
    /// Folder for the recordings (x.csv, z.csv, ry.csv) and experiment.toml.
    #[arg(long, default_value = "virtual-test")]
    pub out_dir: PathBuf,
    /// Test directions: x (along x), z (along z), ry (about y).
    #[arg(long, default_value = "x,z,ry")]
    pub directions: String,
    /// Record length per test, s.
    #[arg(long, default_value_t = 120.0)]
    pub duration: f64,
    /// Sampling rate, Hz.
    #[arg(long, default_value_t = 2000.0)]
    pub rate: f64,
    /// Integration sub-steps per sample.
    #[arg(long, default_value_t = 4)]
    pub sub_steps: usize,
    /// Mean impacts per second (random times).
    #[arg(long, default_value_t = 1.0)]
    pub impacts_per_second: f64,
    /// −3 dB bandwidth of the hammer pulse, Hz (half-sine of 0.59/bandwidth s).
    #[arg(long, default_value_t = 300.0)]
    pub bandwidth: f64,
    /// Peak hammer force, N.
    #[arg(long, default_value_t = 50.0)]
    pub peak_force: f64,
    /// Sensor noise, standard deviation as a fraction of each channel's RMS.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A steady pure tone of this frequency instead of impacts, Hz.
    #[arg(long)]
    pub tone: Option<f64>,
}

#[derive(Args)]
pub struct ExperimentArgs {
    /// Experiment description (TOML): the tests, their recordings and channels.
    pub description: PathBuf,
    /// Folder for the CSV spectra and SVG figures.
    #[arg(long, default_value = "experiment")]
    pub out_dir: PathBuf,
    /// Lowest frequency reported, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub from: f64,
    /// Highest frequency reported, Hz.
    #[arg(long, default_value_t = 150.0)]
    pub to: f64,
}

pub fn virtual_test_cmd(model: &Model, config: Option<&Path>, a: &VirtualTestArgs) -> Result<(), Error> {
    let mut dirs = Vec::new();
    for d in a.directions.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        dirs.push(Direction::parse(d, "--directions")?);
    }
    if dirs.is_empty() {
        return Err(Error::field("--directions", "give at least one of x, z, ry"));
    }
    let opts = RigOptions {
        duration: a.duration,
        rate: a.rate,
        sub_steps: a.sub_steps,
        impacts_per_second: a.impacts_per_second,
        bandwidth: a.bandwidth,
        peak_force: a.peak_force,
        noise: a.noise,
        seed: a.seed,
        tone: a.tone,
    };
    let mut files = Vec::new();
    for (k, d) in dirs.iter().enumerate() {
        let o = RigOptions {
            seed: opts.seed.wrapping_add(k as u64 * 7919),
            ..opts
        };
        let rec = virtual_test(model, *d, &o)?;
        let name = format!("{}.csv", d.name());
        let mut text = format!(
            "# virtual hammer test of \"{}\" ({}): {} s at {} Hz, {}, noise {} of RMS, seed {}\n",
            model.config.name,
            match d {
                Direction::X => "hammer along x",
                Direction::Z => "hammer along z",
                Direction::RotY => "hammer tangential at r_A, M_y = F r_A; a tangential at r_U",
            },
            o.duration,
            o.rate,
            match o.tone {
                Some(f) => format!("pure tone {f} Hz of {} N", o.peak_force),
                None => format!(
                    "{} impacts/s, {} Hz pulses of {} N",
                    o.impacts_per_second, o.bandwidth, o.peak_force
                ),
            },
            o.noise,
            o.seed
        );
        text.push_str(&rec.to_csv());
        write_atomic(&a.out_dir.join(&name), text.as_bytes())?;
        files.push((*d, name));
    }
    let mut desc = String::from("# Experiment description written by `isolator virtual-test`\n");
    if let Some(c) = config {
        let abs = std::fs::canonicalize(c).unwrap_or_else(|_| c.to_path_buf());
        let _ = writeln!(desc, "config = {:?}", abs.display().to_string());
    }
    desc.push_str("\n[welch]\nsegment = 4.0   # s: resolution 0.25 Hz\noverlap = 0.5\n");
    for (d, f) in &files {
        let _ = write!(desc, "\n[[test]]\ndirection = \"{}\"\nfile = \"{f}\"\n", d.name());
    }
    write_atomic(&a.out_dir.join("experiment.toml"), desc.as_bytes())?;
    eprintln!(
        "wrote {} and experiment.toml to {}",
        files.iter().map(|f| f.1.as_str()).collect::<Vec<_>>().join(", "),
        a.out_dir.display()
    );
    Ok(())
}

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

fn spectra_csv(sp: &PowerSpectra, from: f64, to: f64) -> String {
    let mut s = String::from(
        "frequency [Hz],P_in measured [W/Hz],P_in model [W/Hz],P_out measured [W/Hz],P_out model [W/Hz],\
T_P measured [1],T_P model [1],T_P measured [dB],T_P model [dB],coherence T_P [1],coherence F-a [1],\
rel. std. error P_in [1],rel. std. error P_out [1],G_FF [N2/Hz or N2m2/Hz]",
    );
    if sp.limb_p_in.is_some() {
        for i in 1..=6 {
            let _ = write!(s, ",P_in limb {i} [W/Hz]");
        }
    }
    s.push('\n');
    let tp = sp.transmissibility();
    let tm = sp.model_transmissibility();
    for k in 0..sp.frequency.len() {
        let f = sp.frequency[k];
        if f < from || f > to {
            continue;
        }
        let _ = write!(
            s,
            "{f:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            sp.p_in[k],
            sp.model_p_in[k],
            sp.p_out[k],
            sp.model_p_out[k],
            tp[k],
            tm[k],
            db(tp[k]),
            db(tm[k]),
            sp.coherence[k],
            sp.coherence_in[k],
            sp.relative_error[k].0,
            sp.relative_error[k].1,
            sp.g_ff[k]
        );
        if let Some(l) = &sp.limb_p_in {
            for v in l {
                let _ = write!(s, ",{:e}", v[k]);
            }
        }
        s.push('\n');
    }
    s
}

fn band(sp: &PowerSpectra, from: f64, to: f64) -> impl Iterator<Item = usize> + '_ {
    (0..sp.frequency.len()).filter(move |&k| sp.frequency[k] >= from && sp.frequency[k] <= to)
}

fn figures(sp: &PowerSpectra, title: &str, from: f64, to: f64) -> (String, String) {
    let pts = |v: &[f64]| {
        band(sp, from, to)
            .map(|k| (sp.frequency[k], db(v[k])))
            .collect::<Vec<_>>()
    };
    let power = Chart {
        title: format!("Power flow, {title} (cf. paper Fig. 7)"),
        x_label: "frequency [Hz]".into(),
        y_label: "power spectral density [dB re 1 W/Hz]".into(),
        log_x: true,
        equal_axes: false,
        series: vec![
            Series {
                name: "P_in measured".into(),
                points: pts(&sp.p_in),
                marks: vec![],
            },
            Series {
                name: "P_in model".into(),
                points: pts(&sp.model_p_in),
                marks: vec![],
            },
            Series {
                name: "P_out measured".into(),
                points: pts(&sp.p_out),
                marks: vec![],
            },
            Series {
                name: "P_out model".into(),
                points: pts(&sp.model_p_out),
                marks: vec![],
            },
        ],
        note: Some(format!("{} segments, Δf = {:.3} Hz\nHann window", sp.segments, sp.df)),
    };
    let tp = sp.transmissibility();
    let tm = sp.model_transmissibility();
    // bins whose measured P_out (or T_P) is ≤ 0 (noise around a small
    // value) have no dB value: said, not silently dropped
    let dropped = band(sp, from, to).filter(|&k| tp[k].is_nan() || tp[k] <= 0.0).count();
    let bins = band(sp, from, to).count();
    let trans = Chart {
        title: format!("Power transmissibility, {title} (cf. paper Fig. 8)"),
        x_label: "frequency [Hz]".into(),
        y_label: "T_P [dB]".into(),
        log_x: true,
        equal_axes: false,
        series: vec![
            Series {
                name: "measured".into(),
                points: pts(&tp),
                marks: vec![],
            },
            Series {
                name: "model".into(),
                points: pts(&tm),
                marks: vec![],
            },
        ],
        note: Some(if dropped > 0 {
            format!(
                "{dropped} of {bins} bins have a measured P_out ≤ 0 (noise) and no dB value: gaps in the measured curve"
            )
        } else {
            "the coherence below says where the measured T_P holds".to_string()
        }),
    };
    let coherence = Chart {
        title: "coherence of T_P".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "γ²".into(),
        log_x: true,
        equal_axes: false,
        series: vec![
            Series {
                name: "γ² of T_P".into(),
                points: band(sp, from, to).map(|k| (sp.frequency[k], sp.coherence[k])).collect(),
                marks: vec![],
            },
            Series {
                name: "0.9: trusted above".into(),
                points: vec![(from.max(sp.frequency[0]), 0.9), (to, 0.9)],
                marks: vec![],
            },
        ],
        note: None,
    };
    (power.render(), svg::stack(&[(trans, 480.0), (coherence, 260.0)]))
}

/// Where the coherence of T_P is ≥ 0.9 in [from, to]: (bins, of all bins,
/// largest |ΔT_P| in dB, largest |ΔP_in|/P_in).
pub fn agreement(sp: &PowerSpectra, from: f64, to: f64) -> (usize, usize, f64, f64) {
    let tp = sp.transmissibility();
    let tm = sp.model_transmissibility();
    let mut n = 0;
    let mut all = 0;
    let mut worst_db: f64 = 0.0;
    let mut worst_in: f64 = 0.0;
    for k in band(sp, from, to) {
        all += 1;
        if sp.coherence[k] < 0.9 {
            continue;
        }
        n += 1;
        worst_db = worst_db.max((db(tp[k]) - db(tm[k])).abs());
        worst_in = worst_in.max((sp.p_in[k] - sp.model_p_in[k]).abs() / sp.model_p_in[k]);
    }
    (n, all, worst_db, worst_in)
}

pub fn experiment_cmd(fallback: &Model, a: &ExperimentArgs) -> Result<(), Error> {
    let spec = ExperimentSpec::from_file(&a.description)?;
    if !(a.from > 0.0 && a.to > a.from) {
        return Err(Error::field(
            "--from/--to",
            format!("need 0 < from < to, got {} and {}", a.from, a.to),
        ));
    }
    let owned;
    let model = match &spec.config {
        Some(p) => {
            owned = Model::new(&IsolatorConfig::from_file(p)?).map_err(|e| e.with_origin(p.display().to_string()))?;
            &owned
        }
        None => fallback,
    };
    let mut parts = Vec::new();
    let mut files: Vec<(String, String)> = Vec::new();
    outln!(
        "experiment {} on \"{}\": Welch, Hann, {} s segments, overlap {}",
        a.description.display(),
        model.config.name,
        spec.welch.segment,
        spec.welch.overlap
    );
    outln!(
        "\n  test  segments  bins with coherence ≥ 0.9 ({}–{} Hz)  max |ΔT_P| there  max |ΔP_in|/P_in there",
        a.from,
        a.to
    );
    for t in &spec.tests {
        let origin = t.file.display().to_string();
        let text = isolator_model::config::read_text(&t.file, isolator_model::config::MAX_RECORDING_BYTES)
            .map_err(|e| Error::field("file", e).with_origin(&origin))?;
        let rec = Recording::parse(&text, &origin)?;
        let sp = process(
            model,
            &rec,
            &origin,
            t.direction,
            &t.channels,
            &spec.welch,
            spec.conversion[conversion_index(t.direction)],
        )?;
        let (n, all, wdb, win) = agreement(&sp, a.from, a.to);
        if all == 0 {
            let df = sp.frequency.get(1).copied().unwrap_or(0.0) - sp.frequency.first().copied().unwrap_or(0.0);
            return Err(Error::field(
                "--from/--to",
                format!(
                    "{}–{} Hz holds none of the spectra's frequencies (0 to {} Hz every {df} Hz)",
                    a.from,
                    a.to,
                    sp.frequency.last().copied().unwrap_or(0.0)
                ),
            ));
        }
        if n == 0 {
            // nothing to compare: say why instead of printing zeros
            let seconds = rec.time.last().copied().unwrap_or(0.0) - rec.time.first().copied().unwrap_or(0.0);
            outln!(
                "  {:<4}  {:>8}  none of {all}: no bin reaches coherence 0.9 — record longer (this one is {seconds:.1} s, \
                 {} segments of {} s; `isolator virtual-test` records 120 s) or use longer segments",
                t.direction.name(),
                sp.segments,
                sp.segments,
                spec.welch.segment
            );
        } else {
            outln!(
                "  {:<4}  {:>8}  {:>5} of {:<5}                        {:>8.3} dB        {:>8.4}",
                t.direction.name(),
                sp.segments,
                n,
                all,
                wdb,
                win
            );
        }
        let title = match t.direction {
            Direction::X => "hammer along x",
            Direction::Z => "hammer along z",
            Direction::RotY => "hammer about y",
        };
        let (p, tr) = figures(&sp, title, a.from, a.to);
        let d = t.direction.name();
        files.push((format!("{d}-spectra.csv"), spectra_csv(&sp, a.from, a.to)));
        files.push((format!("{d}-power.svg"), p));
        files.push((format!("{d}-transmissibility.svg"), tr));
        parts.push(sp);
    }
    if parts.len() > 1 {
        let c = PowerSpectra::combine(&parts)?;
        let (n, all, wdb, win) = agreement(&c, a.from, a.to);
        outln!(
            "  all   {:>8}  {:>5} of {:<5}                        {:>8.3} dB        {:>8.4}",
            c.segments,
            n,
            all,
            wdb,
            win
        );
        let names: Vec<&str> = spec.tests.iter().map(|t| t.direction.name()).collect();
        let (p, tr) = figures(&c, &format!("tests {} combined", names.join(" + ")), a.from, a.to);
        files.push(("combined-spectra.csv".into(), spectra_csv(&c, a.from, a.to)));
        files.push(("combined-power.svg".into(), p));
        files.push(("combined-transmissibility.svg".into(), tr));
    }
    for (name, body) in &files {
        write_atomic(&a.out_dir.join(name), body.as_bytes())?;
    }
    eprintln!(
        "\nwrote {} to {}",
        files.iter().map(|f| f.0.as_str()).collect::<Vec<_>>().join(", "),
        a.out_dir.display()
    );
    Ok(())
}

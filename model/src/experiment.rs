//! The paper's experiment (§4, docs/model.md §7): input and transmitted power
//! flow and the power transmissibility from recorded force and acceleration,
//! by Welch's method, beside the model's prediction for the same forces.
//!
//! Spectral scaling: one-sided cross-spectral densities
//! `G_xy(f_k) = 2/(f_s Σw²) · ⟨X_k* Y_k⟩` (the factor 2 dropped at 0 and
//! Nyquist), Hann window, segments averaged with overlap; so
//! `Σ_k G_xx(f_k) Δf` is the mean square of x. Power from force and
//! acceleration (v = a/jω): `P(f) = Re G_Fv = Im G_Fa / ω`, a power spectral
//! density in W/Hz whose sum times Δf is the mean power.
//!
//! Hammer tests along x, along z and about y. For the rotational test the
//! hammer force F acts tangentially at the source's radius, `M_y = F r_A`
//! (Eq. 40), and the accelerometer reads the tangential acceleration at the
//! radius of the top joints, `α_y = a / r_U` (Eq. 41).

use crate::C64;
use crate::error::Error;
use crate::system::Model;
use nalgebra::Vector6;
use rustfft::FftPlanner;
use std::f64::consts::PI;

/// Test direction (paper Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Hammer along x, acceleration along x.
    X,
    /// Hammer along z (down), acceleration along z.
    Z,
    /// Hammer tangentially at r_A, moment about y (Eq. 40–41).
    RotY,
}

impl Direction {
    /// All three, in the paper's order.
    pub const ALL: [Direction; 3] = [Direction::X, Direction::Z, Direction::RotY];

    /// Index into the source wrench/twist `[Fx, Fy, Fz, Mx, My, Mz]`.
    pub fn dof(self) -> usize {
        match self {
            Direction::X => 0,
            Direction::Z => 2,
            Direction::RotY => 4,
        }
    }

    /// Short name: `x`, `z`, `ry`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::X => "x",
            Direction::Z => "z",
            Direction::RotY => "ry",
        }
    }

    /// Parses `x`, `z` or `ry`.
    pub fn parse(s: &str, path: &str) -> Result<Self, Error> {
        match s {
            "x" => Ok(Direction::X),
            "z" => Ok(Direction::Z),
            "ry" => Ok(Direction::RotY),
            other => Err(Error::field(
                path,
                format!("expected \"x\" (along x), \"z\" (along z) or \"ry\" (about y), got \"{other}\""),
            )),
        }
    }
}

/// Radii of Eq. 40–41: `r_A` (source radius) and `r_U` (mean radius of the
/// top joints about the source's vertical axis).
pub fn radii(model: &Model) -> (f64, f64) {
    let c = model.source.centre;
    let ru = model
        .config
        .top
        .iter()
        .map(|b| ((b.x - c.x).powi(2) + (b.y - c.y).powi(2)).sqrt())
        .sum::<f64>()
        / 3.0;
    (model.config.source.radius, ru)
}

/// Recorded time series: a time column and named channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample times, s (uniform, increasing).
    pub time: Vec<f64>,
    /// `(name, unit, samples)`.
    pub channels: Vec<(String, String, Vec<f64>)>,
}

impl Recording {
    /// Sampling rate, Hz.
    pub fn rate(&self) -> f64 {
        (self.time.len() - 1) as f64 / (self.time[self.time.len() - 1] - self.time[0])
    }

    /// Parses the CSV format: a header `time [s],NAME [unit],…` (units in
    /// brackets are optional), then one row per sample; `#` starts a comment
    /// line. Time must increase uniformly; every value must be finite.
    pub fn parse(text: &str, origin: &str) -> Result<Self, Error> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let at = |line: usize, path: String, reason: String| Error {
            origin: Some(origin.to_string()),
            path,
            line: Some(line),
            reason,
        };
        let Some((hl, header)) = lines.next() else {
            return Err(Error::field("", "the recording is empty").with_origin(origin));
        };
        let heads: Vec<(String, String)> = header
            .split(',')
            .map(|h| {
                let h = h.trim().trim_matches('"');
                match h.find('[') {
                    Some(p) => (
                        h[..p].trim().to_string(),
                        h[p + 1..].trim_end_matches(']').trim().to_string(),
                    ),
                    None => (h.to_string(), String::new()),
                }
            })
            .collect();
        if heads.len() < 2 || heads[0].0 != "time" {
            return Err(at(
                hl + 1,
                "header".into(),
                "the first column must be \"time [s]\", followed by the channels".into(),
            ));
        }
        for (i, (n, _)) in heads.iter().enumerate() {
            if n.is_empty() {
                return Err(at(hl + 1, format!("column {}", i + 1), "has no name".into()));
            }
            if heads[..i].iter().any(|(m, _)| m == n) {
                return Err(at(hl + 1, format!("channel {n}"), "appears twice".into()));
            }
        }
        let mut time = Vec::new();
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); heads.len() - 1];
        for (ln, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != heads.len() {
                return Err(at(
                    ln + 1,
                    "row".into(),
                    format!("has {} values, the header {} columns", cells.len(), heads.len()),
                ));
            }
            for (c, cell) in cells.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    at(
                        ln + 1,
                        format!("channel {}", heads[c].0),
                        format!("not a number: \"{}\"", cell.trim()),
                    )
                })?;
                if !v.is_finite() {
                    return Err(at(
                        ln + 1,
                        format!("channel {}", heads[c].0),
                        format!("must be finite, got {v}"),
                    ));
                }
                if c == 0 {
                    if let Some(&last) = time.last()
                        && v <= last
                    {
                        return Err(at(
                            ln + 1,
                            "channel time".into(),
                            format!("time must increase: {v} s follows {last} s"),
                        ));
                    }
                    time.push(v);
                } else {
                    data[c - 1].push(v);
                }
            }
        }
        if time.len() < 16 {
            return Err(
                Error::field("", format!("has {} samples; at least 16 are needed", time.len())).with_origin(origin),
            );
        }
        let dt = (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64;
        for (k, w) in time.windows(2).enumerate() {
            if ((w[1] - w[0]) - dt).abs() > 1e-6 * dt + 1e-12 {
                return Err(Error::field(
                    "channel time",
                    format!(
                        "sampling is not uniform: step {} s at sample {} differs from the mean {dt} s",
                        w[1] - w[0],
                        k + 1
                    ),
                )
                .with_origin(origin));
            }
        }
        Ok(Recording {
            time,
            channels: heads[1..]
                .iter()
                .cloned()
                .zip(data)
                .map(|((n, u), d)| (n, u, d))
                .collect(),
        })
    }

    /// The samples of channel `name`.
    pub fn channel(&self, name: &str, origin: &str) -> Result<&[f64], Error> {
        self.channels
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, _, d)| d.as_slice())
            .ok_or_else(|| {
                Error::field(
                    format!("channel {name}"),
                    format!(
                        "not in the recording; it has {}",
                        self.channels
                            .iter()
                            .map(|c| c.0.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
                .with_origin(origin)
            })
    }

    /// The CSV text [`Recording::parse`] reads.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("time [s]");
        for (n, u, _) in &self.channels {
            if u.is_empty() {
                s.push_str(&format!(",{n}"));
            } else {
                s.push_str(&format!(",{n} [{u}]"));
            }
        }
        s.push('\n');
        for (k, t) in self.time.iter().enumerate() {
            s.push_str(&format!("{t:?}"));
            for (_, _, d) in &self.channels {
                s.push_str(&format!(",{:e}", d[k]));
            }
            s.push('\n');
        }
        s
    }
}

/// Welch estimator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// Segment length, s (the frequency resolution is its inverse).
    pub segment: f64,
    /// Overlap of consecutive segments, fraction in [0, 0.95].
    pub overlap: f64,
}

impl Default for Welch {
    fn default() -> Self {
        Welch {
            segment: 4.0,
            overlap: 0.5,
        }
    }
}

/// Channel names of one test (defaults: `F`, `a`, `F_C1…6`, `a_C1…6`).
#[derive(Debug, Clone, PartialEq)]
pub struct Channels {
    /// Hammer force, N.
    pub force: String,
    /// Driving-point acceleration, m/s² (tangential at r_U for `ry`).
    pub acceleration: String,
    /// Transverse forces into the foundation at A1–A6, N.
    pub joint_forces: [String; 6],
    /// Transverse accelerations at A1–A6, m/s².
    pub joint_accelerations: [String; 6],
}

impl Default for Channels {
    fn default() -> Self {
        Channels {
            force: "F".into(),
            acceleration: "a".into(),
            joint_forces: std::array::from_fn(|i| format!("F_C{}", i + 1)),
            joint_accelerations: std::array::from_fn(|i| format!("a_C{}", i + 1)),
        }
    }
}

/// Spectra of one test (or a combination), measured and modelled, on the
/// Welch frequency grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PowerSpectra {
    /// Frequencies, Hz.
    pub frequency: Vec<f64>,
    /// Resolution Δf, Hz.
    pub df: f64,
    /// Number of averaged segments.
    pub segments: usize,
    /// Measured P_in, W/Hz.
    pub p_in: Vec<f64>,
    /// Measured P_out, W/Hz.
    pub p_out: Vec<f64>,
    /// Model P_in for the measured force spectrum, W/Hz.
    pub model_p_in: Vec<f64>,
    /// Model P_out for the measured force spectrum, W/Hz.
    pub model_p_out: Vec<f64>,
    /// Coherence of the input pair (force, acceleration).
    pub coherence_in: Vec<f64>,
    /// Coherence of T_P: the input pair's coherence times the estimate's
    /// confidence ([`transmissibility_confidence`]); 0 where a measured power
    /// is not positive.
    pub coherence: Vec<f64>,
    /// Generalized force autospectrum (N²/Hz, or (N·m)²/Hz about y).
    pub g_ff: Vec<f64>,
    /// Estimated relative standard errors of the measured P_in and P_out.
    pub relative_error: Vec<(f64, f64)>,
    /// Per-limb input power `c_i P_in` (Table 3), when coefficients are given.
    pub limb_p_in: Option<[Vec<f64>; 6]>,
}

impl PowerSpectra {
    /// Measured T_P = P_out/P_in.
    pub fn transmissibility(&self) -> Vec<f64> {
        self.p_out.iter().zip(&self.p_in).map(|(o, i)| o / i).collect()
    }

    /// Model T_P.
    pub fn model_transmissibility(&self) -> Vec<f64> {
        self.model_p_out
            .iter()
            .zip(&self.model_p_in)
            .map(|(o, i)| o / i)
            .collect()
    }

    /// Sum of several tests (paper Fig. 7: "power flow composed of 3
    /// independent vibrations"); their grids must agree.
    pub fn combine(parts: &[PowerSpectra]) -> Result<PowerSpectra, Error> {
        let first = parts
            .first()
            .ok_or_else(|| Error::field("test", "no tests to combine"))?;
        let n = first.frequency.len();
        if parts.iter().any(|p| p.frequency != first.frequency) {
            return Err(Error::field(
                "test",
                "the tests have different frequency grids (sampling rate or segment length): cannot combine",
            ));
        }
        let sum =
            |f: &dyn Fn(&PowerSpectra) -> &Vec<f64>| (0..n).map(|k| parts.iter().map(|p| f(p)[k]).sum()).collect();
        let p_in: Vec<f64> = sum(&|p| &p.p_in);
        let p_out: Vec<f64> = sum(&|p| &p.p_out);
        // independent tests: standard errors add in quadrature
        let relative_error = (0..n)
            .map(|k| {
                let se = |f: &dyn Fn(&PowerSpectra) -> f64| parts.iter().map(|p| f(p).powi(2)).sum::<f64>().sqrt();
                (
                    se(&|p| p.relative_error[k].0 * p.p_in[k]) / p_in[k].abs(),
                    se(&|p| p.relative_error[k].1 * p.p_out[k]) / p_out[k].abs(),
                )
            })
            .collect();
        // coherence weighted by each test's share of the input power
        let coherence = (0..n)
            .map(|k| {
                let tot: f64 = parts.iter().map(|p| p.p_in[k].abs()).sum();
                parts.iter().map(|p| p.coherence[k] * p.p_in[k].abs()).sum::<f64>() / tot
            })
            .collect();
        let coherence_in = (0..n)
            .map(|k| {
                let tot: f64 = parts.iter().map(|p| p.p_in[k].abs()).sum();
                parts.iter().map(|p| p.coherence_in[k] * p.p_in[k].abs()).sum::<f64>() / tot
            })
            .collect();
        Ok(PowerSpectra {
            frequency: first.frequency.clone(),
            df: first.df,
            segments: parts.iter().map(|p| p.segments).sum(),
            p_in,
            p_out,
            model_p_in: sum(&|p| &p.model_p_in),
            model_p_out: sum(&|p| &p.model_p_out),
            coherence_in,
            coherence,
            g_ff: sum(&|p| &p.g_ff),
            relative_error,
            limb_p_in: None,
        })
    }
}

/// Batches for the standard errors of the power estimates.
pub const BATCHES: usize = 16;

/// Per-segment FFTs of several channels, accumulated into auto and cross spectra.
struct Estimator {
    n: usize,
    hop: usize,
    window: Vec<f64>,
    scale: f64,
    fs: f64,
}

impl Estimator {
    fn new(len: usize, fs: f64, w: &Welch, origin: &str) -> Result<Self, Error> {
        if !(w.segment.is_finite() && w.segment > 0.0) {
            return Err(Error::field(
                "welch.segment",
                format!("must be > 0 s, got {}", w.segment),
            ));
        }
        if !(0.0..=0.95).contains(&w.overlap) {
            return Err(Error::field(
                "welch.overlap",
                format!("must be in [0, 0.95], got {}", w.overlap),
            ));
        }
        let n = (w.segment * fs).round() as usize;
        let duration = len as f64 / fs;
        if n < 16 || n > len {
            return Err(Error::field(
                "welch.segment",
                format!(
                    "a {} s segment (resolution {:.4} Hz) needs {} samples; the record has {len} ({duration:.3} s at {fs:.1} Hz)",
                    w.segment,
                    1.0 / w.segment,
                    n.max(16)
                ),
            )
            .with_origin(origin));
        }
        let hop = ((n as f64) * (1.0 - w.overlap)).round().max(1.0) as usize;
        // periodic Hann
        let window: Vec<f64> = (0..n)
            .map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos())
            .collect();
        let u: f64 = window.iter().map(|x| x * x).sum();
        Ok(Estimator {
            n,
            hop,
            window,
            scale: 1.0 / (fs * u),
            fs,
        })
    }

    fn bins(&self) -> usize {
        self.n / 2 + 1
    }

    /// Averaged one-sided spectra `G[p] = ⟨X_a* X_b⟩` for the `pairs` of
    /// channel indices (pair 0 must be the force autospectrum), and for each
    /// group of pairs in `power` (a power is `Σ_p Im G_p`) the squared
    /// relative standard error of its ratio to the force autospectrum, by
    /// batch means: the segments are split into [`BATCHES`] consecutive
    /// batches, long enough that their estimates are nearly independent even
    /// though neighbouring segments share impacts and responses.
    fn spectra(&self, channels: &[&[f64]], pairs: &[(usize, usize)], power: &[&[usize]]) -> Averaged {
        let mut planner = FftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(self.n);
        let nb = self.bins();
        let len = channels[0].len();
        let total = if len >= self.n {
            (len - self.n) / self.hop + 1
        } else {
            0
        };
        let batches = BATCHES.min(total.max(1));
        let mut acc = vec![vec![C64::new(0.0, 0.0); nb]; pairs.len()];
        // per batch: Σ g and, per group, Σ q
        let mut bg = vec![vec![0.0; nb]; batches];
        let mut bq = vec![vec![vec![0.0; nb]; batches]; power.len()];
        let mut bufs: Vec<Vec<C64>> = vec![vec![C64::new(0.0, 0.0); self.n]; channels.len()];
        let mut segments = 0;
        let mut start = 0;
        while start + self.n <= len {
            for (c, data) in channels.iter().enumerate() {
                let seg = &data[start..start + self.n];
                let mean = seg.iter().sum::<f64>() / self.n as f64;
                for (k, (b, x)) in bufs[c].iter_mut().zip(seg).enumerate() {
                    *b = C64::new((x - mean) * self.window[k], 0.0);
                }
                fft.process(&mut bufs[c]);
            }
            let batch = segments * batches / total;
            for k in 0..nb {
                for (p, &(a, b)) in pairs.iter().enumerate() {
                    acc[p][k] += bufs[a][k].conj() * bufs[b][k];
                }
                bg[batch][k] += bufs[pairs[0].0][k].norm_sqr();
                for (grp, members) in power.iter().enumerate() {
                    bq[grp][batch][k] += members
                        .iter()
                        .map(|&p| (bufs[pairs[p].0][k].conj() * bufs[pairs[p].1][k]).im)
                        .sum::<f64>();
                }
            }
            segments += 1;
            start += self.hop;
        }
        let n = segments as f64;
        let mut rel_se2 = vec![vec![f64::INFINITY; nb]; power.len()];
        if batches >= 2 {
            let bn = batches as f64;
            for (grp, members) in power.iter().enumerate() {
                for k in 0..nb {
                    let sq: f64 = members.iter().map(|&p| acc[p][k].im).sum();
                    let sg = acc[0][k].re;
                    if sq == 0.0 || sg == 0.0 {
                        continue;
                    }
                    let r = sq / sg;
                    let var: f64 = (0..batches)
                        .map(|b| {
                            let rb = if bg[b][k] > 0.0 { bq[grp][b][k] / bg[b][k] } else { 0.0 };
                            (rb - r).powi(2)
                        })
                        .sum::<f64>()
                        / (bn - 1.0);
                    rel_se2[grp][k] = var / bn / (r * r);
                }
            }
        }
        for g in acc.iter_mut() {
            for (k, v) in g.iter_mut().enumerate() {
                *v *= self.factor(k) / n;
            }
        }
        Averaged {
            g: acc,
            rel_se2,
            segments,
        }
    }

    /// One-sided density scaling of bin k.
    fn factor(&self, k: usize) -> f64 {
        let one_sided = if k == 0 || (self.n.is_multiple_of(2) && k == self.n / 2) {
            1.0
        } else {
            2.0
        };
        one_sided * self.scale
    }
}

struct Averaged {
    g: Vec<Vec<C64>>,
    /// Squared relative standard error of each power group.
    rel_se2: Vec<Vec<f64>>,
    segments: usize,
}

/// The confidence of a power transmissibility estimate with relative
/// standard error ε: `1 / (1 + c ε²)`, c chosen so that 0.9 means T_P is
/// within 1 dB at 99.7 % confidence: `t ε = 10^{0.1} − 1` with t = 3.64, the
/// Student quantile for the [`BATCHES`] − 1 degrees of freedom of ε. ε combines the
/// relative standard errors of P_in and P_out, each from the segments'
/// scatter about the average ratio of the power to the force autospectrum.
/// The ordinary force–acceleration coherence stays near 1 even where the
/// small active part of a cross-spectrum is poorly determined, so it alone
/// cannot say where a power estimate is good.
pub fn transmissibility_confidence(relative_standard_error: f64) -> f64 {
    let t = 3.64; // Student t, 15 degrees of freedom, 99.73 % two-sided
    let e = (10f64.powf(0.1) - 1.0) / t; // ε at the 1 dB limit
    let c = (1.0 / 0.9 - 1.0) / (e * e);
    1.0 / (1.0 + c * relative_standard_error * relative_standard_error)
}

/// Processes one hammer test: measured P_in, P_out, T_P and coherence by
/// Welch's method, and the model's P_in, P_out for the measured force
/// spectrum. `limb_coefficients` (Table 3) splits P_in among the limbs.
pub fn process(
    model: &Model,
    recording: &Recording,
    origin: &str,
    direction: Direction,
    channels: &Channels,
    welch: &Welch,
    limb_coefficients: Option<[f64; 6]>,
) -> Result<PowerSpectra, Error> {
    let fs = recording.rate();
    let est = Estimator::new(recording.time.len(), fs, welch, origin)?;
    let mut ch: Vec<&[f64]> = vec![
        recording.channel(&channels.force, origin)?,
        recording.channel(&channels.acceleration, origin)?,
    ];
    for i in 0..6 {
        ch.push(recording.channel(&channels.joint_forces[i], origin)?);
        ch.push(recording.channel(&channels.joint_accelerations[i], origin)?);
    }
    // pairs: (F,F), (a,a), (F,a), then per joint (Fc,Fc), (ac,ac), (Fc,ac)
    let mut pairs = vec![(0, 0), (1, 1), (0, 1)];
    for i in 0..6 {
        let (f, a) = (2 + 2 * i, 3 + 2 * i);
        pairs.extend([(f, f), (a, a), (f, a)]);
    }
    let out_pairs: Vec<usize> = (0..6).map(|i| 5 + 3 * i).collect();
    let avg = est.spectra(&ch, &pairs, &[&[2], &out_pairs]);
    let (g, segments) = (&avg.g, avg.segments);
    let (ra, ru) = radii(model);
    // generalized force and acceleration: M = F r_A, α = a / r_U (Eq. 40–41)
    let (fscale, ascale) = match direction {
        Direction::RotY => (ra, 1.0 / ru),
        _ => (1.0, 1.0),
    };
    let nb = est.bins();
    let df = est.fs / est.n as f64;
    let mut out = PowerSpectra {
        df,
        segments,
        ..Default::default()
    };
    let dof = direction.dof();
    let mut unit = Vector6::zeros();
    unit[dof] = C64::new(1.0, 0.0);
    for k in 1..nb {
        let f = k as f64 * df;
        let w = 2.0 * PI * f;
        let gff = g[0][k].re * fscale * fscale;
        let gaa = g[1][k].re * ascale * ascale;
        let gfa = g[2][k] * (fscale * ascale);
        let p_in = gfa.im / w;
        let p_out: f64 = out_pairs.iter().map(|&p| g[p][k].im).sum::<f64>() / w;
        let rel_se = (avg.rel_se2[0][k] + avg.rel_se2[1][k]).sqrt();
        out.relative_error
            .push((avg.rel_se2[0][k].sqrt(), avg.rel_se2[1][k].sqrt()));
        let coh_in = if gff > 0.0 && gaa > 0.0 {
            gfa.norm_sqr() / (gff * gaa)
        } else {
            0.0
        };
        let r = model.solve(f, &unit)?;
        // unit harmonic amplitude: P = ½ Re(Y)|F|²; for a PSD G_FF the density is Re(Y) G_FF
        out.frequency.push(f);
        out.p_in.push(p_in);
        out.p_out.push(p_out);
        out.model_p_in.push(2.0 * r.power_in * gff);
        out.model_p_out.push(2.0 * r.power_out * gff);
        out.coherence_in.push(coh_in);
        out.coherence.push(if p_in > 0.0 && p_out > 0.0 {
            coh_in * transmissibility_confidence(rel_se)
        } else {
            0.0
        });
        out.g_ff.push(gff);
    }
    if let Some(c) = limb_coefficients {
        out.limb_p_in = Some(std::array::from_fn(|i| out.p_in.iter().map(|p| c[i] * p).collect()));
    }
    Ok(out)
}

/// Table 3's default conversion coefficients for the rotational test: the
/// shares of M_y at the upper end of each limb (limb 1: 1/2; limbs 2, 3:
/// 1/8; limbs 4–6: 1/12).
pub const TABLE3_RY: [f64; 6] = [0.5, 0.125, 0.125, 1.0 / 12.0, 1.0 / 12.0, 1.0 / 12.0];

// ------------------------------------------------------------------ description

/// One test of an experiment description.
#[derive(Debug, Clone, PartialEq)]
pub struct TestSpec {
    /// Direction.
    pub direction: Direction,
    /// The recording, resolved against the description's folder.
    pub file: std::path::PathBuf,
    /// Channel names.
    pub channels: Channels,
}

/// An experiment: which isolator, how to estimate, which tests.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentSpec {
    /// The isolator config file (None: the paper preset).
    pub config: Option<std::path::PathBuf>,
    /// Welch settings.
    pub welch: Welch,
    /// Table 3 conversion coefficients per direction, if any.
    pub conversion: [Option<[f64; 6]>; 3],
    /// The tests.
    pub tests: Vec<TestSpec>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    config: Option<String>,
    welch: Option<RawWelch>,
    conversion: Option<RawConversion>,
    test: Vec<RawTest>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWelch {
    segment: Option<f64>,
    overlap: Option<f64>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConversion {
    x: Option<Vec<f64>>,
    z: Option<Vec<f64>>,
    ry: Option<Vec<f64>>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTest {
    direction: String,
    file: String,
    channels: Option<RawChannels>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannels {
    force: Option<String>,
    acceleration: Option<String>,
    joint_forces: Option<Vec<String>>,
    joint_accelerations: Option<Vec<String>>,
}

impl ExperimentSpec {
    /// Parses an experiment description (TOML); `base` resolves file names.
    pub fn from_toml_str(text: &str, origin: &str, base: Option<&std::path::Path>) -> Result<Self, Error> {
        let raw: RawExperiment = toml::from_str(text).map_err(|e| Error {
            origin: Some(origin.to_string()),
            path: String::new(),
            line: e.span().map(|s| crate::config::line_of(text, s.start)),
            reason: e.message().to_string(),
        })?;
        Self::from_raw(raw, base).map_err(|e| crate::config::attach_line(e, text, origin))
    }

    /// Reads an experiment description file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, Error> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::field("", format!("cannot read the file: {e}")).with_origin(&origin))?;
        Self::from_toml_str(&text, &origin, path.parent())
    }

    fn from_raw(raw: RawExperiment, base: Option<&std::path::Path>) -> Result<Self, Error> {
        let resolve = |f: &str| match base {
            Some(b) if std::path::Path::new(f).is_relative() => b.join(f),
            _ => std::path::PathBuf::from(f),
        };
        let mut welch = Welch::default();
        if let Some(w) = raw.welch {
            if let Some(s) = w.segment {
                crate::error::positive("welch.segment", s)?;
                welch.segment = s;
            }
            if let Some(o) = w.overlap {
                if !(0.0..=0.95).contains(&o) {
                    return Err(Error::field("welch.overlap", format!("must be in [0, 0.95], got {o}")));
                }
                welch.overlap = o;
            }
        }
        let coeff = |name: &str, v: &Option<Vec<f64>>| -> Result<Option<[f64; 6]>, Error> {
            match v {
                None => Ok(None),
                Some(v) if v.len() == 6 && v.iter().all(|x| x.is_finite()) => Ok(Some(std::array::from_fn(|i| v[i]))),
                Some(v) => Err(Error::field(
                    format!("conversion.{name}"),
                    format!("expected six finite coefficients (one per limb), got {}", v.len()),
                )),
            }
        };
        let mut conversion = [None, None, Some(TABLE3_RY)];
        if let Some(c) = &raw.conversion {
            conversion[0] = coeff("x", &c.x)?;
            conversion[1] = coeff("z", &c.z)?;
            if c.ry.is_some() {
                conversion[2] = coeff("ry", &c.ry)?;
            }
        }
        if raw.test.is_empty() {
            return Err(Error::field("test", "no [[test]] given"));
        }
        let mut tests = Vec::new();
        for (i, t) in raw.test.iter().enumerate() {
            let direction = Direction::parse(&t.direction, &format!("test[{i}].direction"))?;
            let mut ch = Channels::default();
            if let Some(c) = &t.channels {
                if let Some(f) = &c.force {
                    ch.force = f.clone();
                }
                if let Some(a) = &c.acceleration {
                    ch.acceleration = a.clone();
                }
                for (key, src, dst) in [
                    ("joint_forces", &c.joint_forces, &mut ch.joint_forces),
                    (
                        "joint_accelerations",
                        &c.joint_accelerations,
                        &mut ch.joint_accelerations,
                    ),
                ] {
                    if let Some(v) = src {
                        if v.len() != 6 {
                            return Err(Error::field(
                                format!("test[{i}].channels.{key}"),
                                format!("expected six channel names (A1–A6), got {}", v.len()),
                            ));
                        }
                        *dst = std::array::from_fn(|j| v[j].clone());
                    }
                }
            }
            tests.push(TestSpec {
                direction,
                file: resolve(&t.file),
                channels: ch,
            });
        }
        Ok(ExperimentSpec {
            config: raw.config.as_deref().map(resolve),
            welch,
            conversion,
            tests,
        })
    }
}

/// Conversion index of a direction in [`ExperimentSpec::conversion`].
pub fn conversion_index(d: Direction) -> usize {
    match d {
        Direction::X => 0,
        Direction::Z => 1,
        Direction::RotY => 2,
    }
}

//! Welch's estimator: auto and cross spectra of force and acceleration,
//! the power flows and their standard errors (docs/model.md §7).

use super::*;
use crate::C64;
use crate::error::Error;
use crate::system::Model;
use nalgebra::Vector6;
use rustfft::FftPlanner;
use std::f64::consts::PI;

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

//! Welch's method itself (the FFTs; the `welch` feature, on by default:
//! the FMU library leaves it out): the averaged auto and cross spectra of
//! force and acceleration and one hammer test's power flows from them
//! (docs/model.md §7).

use super::*;
use crate::C64;
use crate::error::Error;
use crate::system::Model;
use nalgebra::Vector6;
use rustfft::FftPlanner;
use std::f64::consts::PI;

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

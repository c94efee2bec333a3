//! What Welch's estimator is given and gives: its settings, the channels
//! of a recording it reads, the power spectra and their standard errors
//! (docs/model.md §7); the estimation itself is `welch.rs`.

use crate::error::Error;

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

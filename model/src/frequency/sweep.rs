//! Frequency sweeps: every quantity of a harmonic case, per frequency, with
//! nothing allocated per point (the caller owns the output buffer).

use crate::C64;
use crate::error::Error;
use crate::system::{Model, Response};
use nalgebra::Vector6;

/// What a sweep keeps per frequency: the powers and the complex amplitudes
/// as they are (moduli and phases are taken where they are written, with
/// [`modulus`] and [`degrees`], not in the frequency loop).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SweepPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// P_in (Eq. 38), W.
    pub power_in: f64,
    /// P_out (Eq. 39), W.
    pub power_out: f64,
    /// P_diss, W.
    pub power_dissipated: f64,
    /// T_P = P_out/P_in.
    pub transmissibility: f64,
    /// f_i (top end), N.
    pub axial_force: [C64; 6],
    /// v_C,i, m/s.
    pub joint_velocity: [C64; 6],
    /// F_C,i, N.
    pub joint_force: [C64; 6],
    /// W_C, the resultant transmitted into the foundation about c (Fx, Fy,
    /// Fz in N, Mx, My, Mz in N·m; [`Response::transmitted_wrench`]).
    pub transmitted: [C64; 6],
}

/// `|z|` by `sqrt(norm_sqr)`: `hypot` is exact to the last ulp too here (no
/// overflow at these magnitudes) and several times slower.
pub fn modulus(z: &C64) -> f64 {
    z.norm_sqr().sqrt()
}

/// `arg z` in degrees, in (−180, 180].
pub fn degrees(z: &C64) -> f64 {
    let d = z.im.atan2(z.re).to_degrees();
    if d <= -180.0 { d + 360.0 } else { d }
}

impl From<&Response> for SweepPoint {
    fn from(r: &Response) -> Self {
        SweepPoint {
            frequency_hz: r.frequency_hz,
            power_in: r.power_in,
            power_out: r.power_out,
            power_dissipated: r.power_dissipated,
            transmissibility: r.transmissibility,
            axial_force: r.axial_force.into(),
            joint_velocity: r.joint_velocity.into(),
            joint_force: r.joint_force.into(),
            transmitted: r.transmitted_wrench.into(),
        }
    }
}

/// The most frequencies one sweep computes (about 2 GB of results).
pub const MAX_POINTS: usize = 10_000_000;

/// The most threads one call may ask for: four per core of this machine,
/// 16 at least (more only add overhead, and a pool of 10⁵ threads takes
/// minutes to start). The command's `--threads` and the package's
/// `threads=` are both held to it.
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    (4 * cores).max(16)
}

/// A number of threads asked for under the name `name` (`--threads`,
/// `threads`), checked: at least 1, at most [`max_threads`]; `None` (all
/// cores) as it is. `unset` says what not giving it means, for the message.
pub fn check_threads(name: &str, n: Option<usize>, unset: &str) -> Result<Option<usize>, Error> {
    let most = max_threads();
    match n {
        Some(0) => Err(Error::field(name, format!("must be ≥ 1{unset}"))),
        Some(n) if n > most => Err(Error::field(
            name,
            format!(
                "must be ≤ {most} (four per core of the {} here, 16 at least), got {n}",
                std::thread::available_parallelism().map_or(1, |c| c.get())
            ),
        )),
        n => Ok(n),
    }
}

/// `points` frequencies from `from` to `to` Hz inclusive, linearly or
/// logarithmically spaced.
pub fn frequencies(from: f64, to: f64, points: usize, log: bool) -> Result<Vec<f64>, Error> {
    if !from.is_finite() || from <= 0.0 {
        return Err(Error::field("--from", format!("must be finite and > 0 Hz, got {from}")));
    }
    if !to.is_finite() || to < from {
        return Err(Error::field(
            "--to",
            format!("must be finite and ≥ --from ({from} Hz), got {to}"),
        ));
    }
    if to == from && points > 1 {
        return Err(Error::field(
            "--points",
            format!("--from = --to ({from} Hz) is one frequency: 1 point, got {points}"),
        ));
    }
    if points == 0 || (points == 1 && to != from) {
        return Err(Error::field(
            "--points",
            format!("must be ≥ 2 for a band (or 1 with --from = --to), got {points}"),
        ));
    }
    if points > MAX_POINTS {
        return Err(Error::field(
            "--points",
            format!("at most {MAX_POINTS} frequencies in one sweep, got {points} (split the band)"),
        ));
    }
    if points == 1 {
        return Ok(vec![from]);
    }
    let n = (points - 1) as f64;
    Ok((0..points)
        .map(|k| {
            let t = k as f64 / n;
            if k == points - 1 {
                to
            } else if log {
                from * (to / from).powf(t)
            } else {
                from + (to - from) * t
            }
        })
        .collect())
}

/// Fills `out[k]` with the response at `freqs[k]` to the source wrench
/// `force`. Allocation-free; stops at the first error.
///
/// ```
/// use isolator_model::sweep::{frequencies, sweep_into, SweepPoint};
/// use isolator_model::{IsolatorConfig, Model, C64};
/// use nalgebra::Vector6;
///
/// let model = Model::new(&IsolatorConfig::paper())?;
/// let freqs = frequencies(0.5, 200.0, 400, true)?;
/// let mut out = vec![SweepPoint::default(); freqs.len()];
/// sweep_into(&model, &Vector6::from_element(C64::new(1.0, 0.0)), &freqs, &mut out)?;
/// // T_P = P_out / P_in (Fig. 8) at every point
/// assert!(out.iter().all(|p| (p.transmissibility - p.power_out / p.power_in).abs() <= 1e-12));
/// # Ok::<(), isolator_model::Error>(())
/// ```
pub fn sweep_into(model: &Model, force: &Vector6<C64>, freqs: &[f64], out: &mut [SweepPoint]) -> Result<(), Error> {
    assert_eq!(freqs.len(), out.len(), "one output slot per frequency");
    // a point keeps the joints' z components: on a modal foundation the
    // others are not computed
    model.solve_each_with(freqs, force, true, |k, r| {
        out[k] = SweepPoint::from(&r?);
        Ok(())
    })
}

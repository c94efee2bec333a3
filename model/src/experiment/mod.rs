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

// Recorded time series and their file formats.
mod recording;
// What Welch's estimator is given and gives.
mod estimator;
// Welch's estimator of the power spectra and the power flows (the FFTs).
#[cfg(feature = "welch")]
mod welch;
// The experiment description (TOML): tests, channels, conversions.
mod spec;

pub use estimator::{BATCHES, Channels, PowerSpectra, Welch, transmissibility_confidence};
pub use recording::Recording;
pub use spec::{ExperimentSpec, TABLE3_RY, TestSpec, conversion_index};
#[cfg(feature = "welch")]
pub use welch::process;

use crate::error::Error;
use crate::system::Model;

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

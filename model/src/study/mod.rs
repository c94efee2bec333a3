//! Design studies (docs/studies.md): many variants of one isolator — a
//! Monte-Carlo spread of its tolerances or a grid over its design values —
//! each judged by metrics (band means of T_P and of the power into the
//! foundation, the static deflection, the strain, the stability with the
//! preload, the lowest natural frequency) and by constraints on them.
//!
//! A study is a TOML file: the isolator (a preset or a file), the wrench,
//! the frequency grid, the `[[vary]]` entries (dotted paths of the isolator
//! TOML, as `replace` takes them), the `[[metric]]`s, the `[[constraint]]`s
//! and `[run]`. Variant `i` depends on the study and `i` alone (its own
//! random stream, its own grid point), so a study gives the same rows bit
//! for bit however its variants are shared out among threads or workers.

mod evaluate;
mod optimise;
mod spec;
mod summary;

pub use evaluate::{Evaluator, Row};
pub use optimise::{Evaluate, Optimisation};
pub use summary::{Statistics, rank_correlation, statistics};

use crate::C64;
use crate::config::IsolatorConfig;
use nalgebra::Vector6;
use std::path::PathBuf;

/// The most variants one study evaluates.
pub const MAX_VARIANTS: usize = 10_000_000;

/// A study as read and checked.
#[derive(Debug, Clone)]
pub struct Study {
    /// The study's TOML, as read.
    pub text: String,
    /// Where it was read from (for messages).
    pub origin: String,
    /// The isolator's TOML (a preset's or the file's).
    pub isolator_text: String,
    /// The preset's name or the isolator file's path.
    pub isolator_origin: String,
    /// The isolator file's folder (its tabulated foundation's files are
    /// relative to it); none for a preset.
    pub isolator_dir: Option<PathBuf>,
    /// The base design.
    pub base: IsolatorConfig,
    /// The wrench at the centre of mass, N and N·m (default: the
    /// isolator's `[excitation] amplitude`).
    pub force: Vector6<C64>,
    /// The frequency grid, Hz.
    pub frequencies: Vec<f64>,
    /// What varies.
    pub vary: Vec<Vary>,
    /// What is measured of each variant.
    pub metrics: Vec<Metric>,
    /// Limits on the metrics.
    pub constraints: Vec<Constraint>,
    /// How the variants are chosen.
    pub run: Run,
}

/// One `[[vary]]` entry: a number or an array of numbers of the isolator
/// TOML, and how its elements spread.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The dotted path (`limbs.stiffness`, `foundation.thickness`,
    /// `joints.bottom[2]`; indices 0-based as for `replace`).
    pub path: String,
    /// The base design's value(s) there.
    pub base: Vec<f64>,
    /// Whether the path holds a single number (else an array of `base.len()`).
    pub scalar: bool,
    /// The spread of each element.
    pub spread: Spread,
    /// Grid points per element (`method = "grid"`).
    pub points: Option<usize>,
}

/// How the elements of a [`Vary`] spread.
#[derive(Debug, Clone, PartialEq)]
pub enum Spread {
    /// Between bounds: uniform for Monte-Carlo, evenly spaced for a grid.
    Bounds {
        /// Lower bounds.
        low: Vec<f64>,
        /// Upper bounds.
        high: Vec<f64>,
    },
    /// Normal about the base value with these standard deviations
    /// (Monte-Carlo only: tolerances).
    Normal {
        /// Standard deviations, in the value's unit.
        sd: Vec<f64>,
    },
}

/// What a metric measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricKind {
    /// Band mean of `10 log10 T_P` over the grid's frequencies in the band, dB.
    TransmissibilityDb,
    /// Band maximum of `10 log10 T_P`, dB.
    PeakTransmissibilityDb,
    /// Band mean of the power into the foundation `P_out` (Eq. 39), W.
    PowerOut,
    /// Band mean of the force transmissibility `T_F,k = |W_C,k| / |F_S,k|`
    /// averaged over the excited directions k (docs/model.md §4).
    ForceTransmissibility,
    /// Length of the translational part of the source's static deflection
    /// `K⁻¹ W` under its weight on a rigid base, m (`isolator static`).
    StaticDeflection,
    /// The largest static strain `|f_i| / (k_i L_i)` of the limbs.
    MaxStrain,
    /// 1 when `K + K_g` (the mount with its preload's geometric stiffness,
    /// docs/model.md §3.1) is positive definite, else 0.
    Stable,
    /// The lowest natural frequency of the coupled system's oscillatory
    /// poles (docs/model.md §5), Hz.
    FirstModeHz,
}

impl MetricKind {
    /// Every kind and its name in a study file.
    pub const ALL: [(MetricKind, &'static str); 8] = [
        (MetricKind::TransmissibilityDb, "transmissibility-db"),
        (MetricKind::PeakTransmissibilityDb, "peak-transmissibility-db"),
        (MetricKind::PowerOut, "power-out"),
        (MetricKind::ForceTransmissibility, "force-transmissibility"),
        (MetricKind::StaticDeflection, "static-deflection"),
        (MetricKind::MaxStrain, "max-strain"),
        (MetricKind::Stable, "stable"),
        (MetricKind::FirstModeHz, "first-mode-hz"),
    ];

    /// The kind's name in a study file.
    pub fn name(self) -> &'static str {
        MetricKind::ALL
            .iter()
            .find(|(k, _)| *k == self)
            .map(|(_, n)| *n)
            .unwrap_or("")
    }

    /// Whether the kind is a band statistic over the frequency grid.
    pub fn in_band(self) -> bool {
        matches!(
            self,
            MetricKind::TransmissibilityDb
                | MetricKind::PeakTransmissibilityDb
                | MetricKind::PowerOut
                | MetricKind::ForceTransmissibility
        )
    }
}

/// One `[[metric]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// Its name (the column of `variants.csv`).
    pub name: String,
    /// What it measures.
    pub kind: MetricKind,
    /// The band, Hz, for the band statistics.
    pub band: Option<[f64; 2]>,
    /// The grid's frequencies in the band (indices).
    pub in_band: Vec<usize>,
}

/// One `[[constraint]]`: `min ≤ metric ≤ max`.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    /// The metric's index in [`Study::metrics`].
    pub metric: usize,
    /// Lower limit.
    pub min: Option<f64>,
    /// Upper limit.
    pub max: Option<f64>,
}

/// `[run]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// How the variants are chosen.
    pub method: Method,
    /// The metric whose least feasible value makes the best design
    /// (`best.toml`), if any.
    pub minimise: Option<usize>,
}

/// How the variants are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// `samples` random variants from `seed`; variant 0 is the base design.
    MonteCarlo {
        /// How many.
        samples: usize,
        /// The seed.
        seed: u64,
    },
    /// Every combination of the elements' grid points (the last element
    /// fastest), from `low` to `high` exactly.
    Grid,
    /// The constrained minimum of `[run] minimise` within the bounds, in
    /// at most `budget` evaluations ([`Study::optimise`]).
    Optimise {
        /// The most evaluations.
        budget: usize,
        /// The seed of the search's random choices.
        seed: u64,
    },
}

impl Study {
    /// How many variants the study evaluates (for `optimise`, at most).
    pub fn len(&self) -> usize {
        match self.run.method {
            Method::MonteCarlo { samples, .. } => samples,
            Method::Grid => self.grid_points().iter().product(),
            Method::Optimise { budget, .. } => budget,
        }
    }

    /// Whether the study evaluates no variant (never, once read).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The varied values' column names: a scalar by its path, an array's
    /// elements by the path and the 1-based element (`limbs.stiffness[1]`).
    pub fn value_columns(&self) -> Vec<String> {
        value_columns(&self.vary)
    }

    /// The grid points of every varied element, in column order.
    fn grid_points(&self) -> Vec<usize> {
        self.vary
            .iter()
            .flat_map(|v| std::iter::repeat_n(v.points.unwrap_or(1), v.base.len()))
            .collect()
    }

    /// Variant `i`'s varied values, in column order: Monte-Carlo draws from
    /// the variant's own stream (variant 0 is the base design), the grid
    /// takes `i`'s point (mixed radix, the last element fastest); the
    /// optimiser chooses its own ([`Study::optimise`]): the base design.
    pub fn values(&self, i: usize) -> Vec<f64> {
        let mut out = Vec::new();
        match self.run.method {
            Method::Optimise { .. } => {
                for v in &self.vary {
                    out.extend(&v.base);
                }
            }
            Method::MonteCarlo { seed, .. } => {
                let mut rng = Stream::new(seed, i as u64);
                for v in &self.vary {
                    for e in 0..v.base.len() {
                        out.push(match (&v.spread, i) {
                            (_, 0) => v.base[e],
                            (Spread::Bounds { low, high }, _) => low[e] + (high[e] - low[e]) * rng.uniform(),
                            (Spread::Normal { sd }, _) => v.base[e] + sd[e] * rng.normal(),
                        });
                    }
                }
            }
            Method::Grid => {
                let points = self.grid_points();
                let mut digits = vec![0; points.len()];
                let mut rest = i;
                for (d, &n) in digits.iter_mut().zip(&points).rev() {
                    *d = rest % n;
                    rest /= n;
                }
                let mut k = 0;
                for v in &self.vary {
                    for e in 0..v.base.len() {
                        let n = points[k];
                        out.push(match &v.spread {
                            Spread::Bounds { high, .. } if n > 1 && digits[k] == n - 1 => high[e],
                            Spread::Bounds { low, high } if n > 1 => {
                                low[e] + (high[e] - low[e]) * digits[k] as f64 / (n - 1) as f64
                            }
                            Spread::Bounds { low, high } => 0.5 * (low[e] + high[e]),
                            Spread::Normal { .. } => v.base[e],
                        });
                        k += 1;
                    }
                }
            }
        }
        out
    }

    /// The changes (as for [`crate::edit::edit`]) that make variant values
    /// `values` (in column order) of the base design.
    pub fn changes(&self, values: &[f64]) -> Vec<crate::edit::Change> {
        let mut k = 0;
        self.vary
            .iter()
            .map(|v| {
                let n = v.base.len();
                let part = &values[k..k + n];
                k += n;
                let value: toml_edit::Value = if v.scalar {
                    part[0].into()
                } else {
                    part.iter().copied().collect::<toml_edit::Array>().into()
                };
                (v.path.clone(), Some(value))
            })
            .collect()
    }
}

/// The column names of `vary`'s values ([`Study::value_columns`]).
fn value_columns(vary: &[Vary]) -> Vec<String> {
    let mut c = Vec::new();
    for v in vary {
        if v.scalar {
            c.push(v.path.clone());
        } else {
            c.extend((1..=v.base.len()).map(|e| format!("{}[{e}]", v.path)));
        }
    }
    c
}

/// A variant's own random stream: SplitMix64 from the seed and the
/// variant's index, so that no variant depends on another's draws.
struct Stream(u64);

impl Stream {
    fn new(seed: u64, index: u64) -> Self {
        let mut s = Stream(seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03));
        s.next();
        s
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal (Box–Muller with the model's portable logarithm and
    /// cosine: the same draws on every platform).
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * crate::portable::ln(u1)).sqrt() * crate::portable::cos(2.0 * std::f64::consts::PI * u2)
    }
}

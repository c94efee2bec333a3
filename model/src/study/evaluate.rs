//! One variant of a study: its description, its metrics, its feasibility.

use super::*;
use crate::edit::{edit, limb_springs};
use crate::error::Error;
use crate::statics::static_state;
use crate::system::Model;
use crate::variants::{Powers, Shared};

/// One evaluated variant: a row of `variants.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The variant's index.
    pub index: usize,
    /// Its varied values, in [`Study::value_columns`] order.
    pub values: Vec<f64>,
    /// Its metrics, in [`Study::metrics`] order (NaN where not evaluated).
    pub metrics: Vec<f64>,
    /// Whether its description is valid, every metric finite and every
    /// constraint met.
    pub feasible: bool,
    /// Why not, when not feasible.
    pub reason: Option<String>,
}

/// A study ready to evaluate variants: the base model, the grid and the
/// wrench shared by them ([`Shared`]). `Sync`: rows may be evaluated on
/// any threads, each the same bits.
#[derive(Debug)]
pub struct Evaluator<'a> {
    study: &'a Study,
    shared: Shared,
    /// Whether any metric needs the full response (the force
    /// transmissibility), not only the powers.
    responses: bool,
    /// Whether any metric needs the powers over the grid.
    powers: bool,
}

impl Study {
    /// The evaluator of this study: the base design assembled once.
    pub fn evaluator(&self) -> Result<Evaluator<'_>, Error> {
        let base = Model::new(&self.base).map_err(|e| e.with_origin(&self.isolator_origin))?;
        let shared = Shared::new(base, &self.frequencies, &self.force)?;
        Ok(Evaluator {
            study: self,
            shared,
            responses: self.metrics.iter().any(|m| m.kind == MetricKind::ForceTransmissibility),
            powers: self.metrics.iter().any(|m| m.kind.in_band()),
        })
    }
}

impl Evaluator<'_> {
    /// The study.
    pub fn study(&self) -> &Study {
        self.study
    }

    /// Variant `i`'s description: the base's with its values (the springs
    /// alone read directly, anything else through the edited text).
    pub fn config(&self, values: &[f64]) -> Result<IsolatorConfig, Error> {
        let s = self.study;
        let changes = s.changes(values);
        match limb_springs(&s.base, &changes) {
            Some(c) => Ok(c),
            None => {
                let text = edit(&s.isolator_text, &changes)?;
                IsolatorConfig::from_toml_str(&text, "variant", s.isolator_dir.as_deref())
                    .map_err(|e| Error { line: None, ..e })
            }
        }
    }

    /// Variant `i` evaluated. A variant the isolator's validation refuses,
    /// or whose model fails at a frequency, is a row that is not feasible
    /// with the reason; never an error of the study.
    pub fn row(&self, i: usize) -> Row {
        self.row_of(i, self.study.values(i))
    }

    /// The row of the variant with `values` (in column order), numbered `i`.
    pub fn row_of(&self, i: usize, values: Vec<f64>) -> Row {
        let s = self.study;
        let mut metrics = vec![f64::NAN; s.metrics.len()];
        let reason = match self.metrics_into(&values, &mut metrics) {
            Err(e) => Some(e.to_string()),
            Ok(()) => self.verdict(&metrics),
        };
        Row {
            index: i,
            values,
            metrics,
            feasible: reason.is_none(),
            reason,
        }
    }

    /// Why metrics `m` make a variant infeasible, if they do: a metric that
    /// is not finite, or a constraint not met (the first one found).
    pub fn verdict(&self, m: &[f64]) -> Option<String> {
        let s = self.study;
        if let Some(k) = m.iter().position(|x| !x.is_finite()) {
            return Some(format!("{} is {}", s.metrics[k].name, m[k]));
        }
        for c in &s.constraints {
            let (name, v) = (&s.metrics[c.metric].name, m[c.metric]);
            if let Some(lo) = c.min
                && v < lo
            {
                return Some(format!("{name} = {v} < min {lo}"));
            }
            if let Some(hi) = c.max
                && v > hi
            {
                return Some(format!("{name} = {v} > max {hi}"));
            }
        }
        None
    }

    fn metrics_into(&self, values: &[f64], out: &mut [f64]) -> Result<(), Error> {
        let s = self.study;
        let config = self.config(values)?;
        let n = s.frequencies.len();
        let mut powers = vec![Powers::default(); if self.powers { n } else { 0 }];
        // the mean over the excited directions of T_F,k at each frequency
        let mut tf = vec![0.0; if self.responses { n } else { 0 }];
        let mut model = None;
        if self.responses {
            let m = model.insert(self.shared.model(&config)?);
            self.shared.each(&*m, |k, r| {
                powers[k] = Powers::from(r);
                let t: Vec<f64> = r.force_transmissibility().iter().flatten().copied().collect();
                tf[k] = t.iter().sum::<f64>() / t.len() as f64;
            })?;
        } else if self.powers {
            self.shared.powers_into(&config, &mut powers)?;
        }
        let mut statics = None;
        for (slot, m) in out.iter_mut().zip(&s.metrics) {
            let band = || m.in_band.iter().copied();
            let db = |k: usize| 10.0 * powers[k].transmissibility.log10();
            let mean = |f: &dyn Fn(usize) -> f64| band().map(f).sum::<f64>() / m.in_band.len() as f64;
            *slot = match m.kind {
                MetricKind::TransmissibilityDb => mean(&db),
                MetricKind::PeakTransmissibilityDb => band().map(&db).fold(f64::NEG_INFINITY, nan_max),
                MetricKind::PowerOut => mean(&|k| powers[k].power_out),
                MetricKind::ForceTransmissibility => mean(&|k| tf[k]),
                MetricKind::StaticDeflection | MetricKind::MaxStrain | MetricKind::Stable => {
                    if statics.is_none() {
                        if model.is_none() {
                            model = Some(self.shared.model(&config)?);
                        }
                        statics = model.as_ref().map(static_state);
                    }
                    let st = statics.as_ref().expect("the static state was just found");
                    match m.kind {
                        MetricKind::StaticDeflection => st
                            .deflection
                            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
                            .unwrap_or(f64::INFINITY),
                        MetricKind::MaxStrain => st.strain.iter().fold(0.0, |a: f64, e| a.max(e.abs())),
                        _ => f64::from(u8::from(st.stable)),
                    }
                }
                MetricKind::FirstModeHz => {
                    if model.is_none() {
                        model = Some(self.shared.model(&config)?);
                    }
                    let m = model.as_ref().expect("the model was just built");
                    let poles = crate::statespace::Realisation::new(m)?.poles()?;
                    poles
                        .iter()
                        .filter(|p| p.s.im > 0.0)
                        .map(|p| p.frequency_hz)
                        .fold(f64::INFINITY, |a, b| -nan_max(-a, -b))
                }
            };
        }
        Ok(())
    }
}

/// The larger of `a` and `b`, NaN if either is (`f64::max` would hide a
/// NaN, and with it a frequency where the model has no answer).
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

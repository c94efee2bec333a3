//! Many designs on one frequency grid: the powers and the power
//! transmissibility of variants of a base isolator, with what a variant
//! does not change assembled once.
//!
//! A variant that keeps the base's foundation and bottom joints takes the
//! base's foundation substructure (the plate's modes and their shapes at
//! the joints, [`Model::sharing`]); one that also keeps its joint masses
//! takes the base's foundation mobility γ (Eq. 28 with the joint masses),
//! evaluated once per frequency for all of them. Either way each variant's
//! results are those of its own [`Model::new`] and [`Model::solve`], to the
//! bit: sharing saves work, it changes no number.

use crate::C64;
use crate::config::IsolatorConfig;
use crate::error::Error;
use crate::system::{Model, Response};
use nalgebra::{Matrix6, Vector6};

/// The four numbers a variant study keeps per frequency: `P_in` (Eq. 38),
/// `P_out` (Eq. 39), `P_diss` and `T_P = P_out / P_in`, W and 1.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Powers {
    /// Power into the source, W.
    pub power_in: f64,
    /// Power into the foundation, W.
    pub power_out: f64,
    /// Power dissipated in the limbs, W.
    pub power_dissipated: f64,
    /// Power transmissibility.
    pub transmissibility: f64,
}

impl From<&Response> for Powers {
    fn from(r: &Response) -> Self {
        Powers {
            power_in: r.power_in,
            power_out: r.power_out,
            power_dissipated: r.power_dissipated,
            transmissibility: r.transmissibility,
        }
    }
}

/// A base model and a frequency grid, with the base's foundation mobility
/// at every frequency of the grid evaluated once.
#[derive(Debug, Clone)]
pub struct Shared {
    base: Model,
    freqs: Vec<f64>,
    omegas: Vec<f64>,
    /// γ at each frequency (none with the preload's stiffness, whose dual
    /// assembly evaluates its own).
    gamma: Option<Vec<Matrix6<C64>>>,
}

impl Shared {
    /// The base and the grid; errors: a frequency that is not finite and
    /// positive (named `frequencies[k]`), a foundation singular at one.
    pub fn new(base: Model, freqs: &[f64]) -> Result<Shared, Error> {
        let omegas = freqs
            .iter()
            .enumerate()
            .map(|(k, &f)| Model::omega(f).map_err(|e| Error::field(format!("frequencies[{k}]"), e.reason)))
            .collect::<Result<Vec<_>, _>>()?;
        let gamma = match base.preload {
            Some(_) => None,
            None => Some(
                omegas
                    .iter()
                    .map(|&w| base.foundation_mobility(w))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
        };
        Ok(Shared {
            base,
            freqs: freqs.to_vec(),
            omegas,
            gamma,
        })
    }

    /// The base model.
    pub fn base(&self) -> &Model {
        &self.base
    }

    /// The grid, Hz.
    pub fn frequencies(&self) -> &[f64] {
        &self.freqs
    }

    /// The model of a variant's description, sharing the base's foundation
    /// where it can ([`Model::sharing`]).
    pub fn model(&self, config: &IsolatorConfig) -> Result<Model, Error> {
        Model::sharing(config, &self.base)
    }

    /// The response of `model` to the source wrench `force` at each
    /// frequency of the grid, passed to `visit` with the frequency's index;
    /// with γ shared when `model` has the base's foundation and joint masses
    /// and neither has the preload's stiffness. Stops at the first error.
    pub fn each(
        &self,
        model: &Model,
        force: &Vector6<C64>,
        mut visit: impl FnMut(usize, &Response),
    ) -> Result<(), Error> {
        match &self.gamma {
            Some(gamma) if model.preload.is_none() && model.same_foundation_as(&self.base) => {
                crate::system::check_force(force)?;
                for (k, (&f, &w)) in self.freqs.iter().zip(&self.omegas).enumerate() {
                    visit(k, &model.solve_with_gamma(f, w, force, &gamma[k])?);
                }
            }
            _ => {
                for (k, &f) in self.freqs.iter().enumerate() {
                    visit(k, &model.solve(f, force)?);
                }
            }
        }
        Ok(())
    }

    /// The powers of `config`'s variant over the grid into `out` (one slot
    /// per frequency).
    pub fn powers_into(&self, config: &IsolatorConfig, force: &Vector6<C64>, out: &mut [Powers]) -> Result<(), Error> {
        assert_eq!(out.len(), self.freqs.len(), "one output slot per frequency");
        let model = self.model(config)?;
        self.each(&model, force, |k, r| out[k] = Powers::from(r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::JointMasses;

    fn force() -> Vector6<C64> {
        Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0))
    }

    /// Each variant's powers, shared or not, are those of its own model's
    /// solve to the bit: a stiffness variant (γ shared), a joint-mass
    /// variant (plate shared, γ not), a plate variant (nothing shared) and
    /// one with the preload's stiffness (the dual assembly).
    #[test]
    fn shared_parts_change_no_bit() {
        let base = IsolatorConfig::paper();
        let freqs: Vec<f64> = (1..=40).map(|k| 5.0 * k as f64).collect();
        let shared = Shared::new(Model::new(&base).unwrap(), &freqs).unwrap();
        let mut stiff = base.clone();
        stiff.limbs[2].stiffness *= 1.7;
        let mut masses = base.clone();
        masses.foundation.joint_masses = JointMasses::None;
        let mut plate = base.clone();
        if let crate::config::FoundationKind::ClampedPlate(p) = &mut plate.foundation.kind {
            p.thickness *= 1.1;
        }
        let mut preload = base.clone();
        preload.preload_stiffness = true;
        for v in [&base, &stiff, &masses, &plate, &preload] {
            let mut out = vec![Powers::default(); freqs.len()];
            shared.powers_into(v, &force(), &mut out).unwrap();
            let alone = Model::new(v).unwrap();
            for (k, &f) in freqs.iter().enumerate() {
                let r = alone.solve(f, &force()).unwrap();
                assert_eq!(out[k], Powers::from(&r), "{} at {f} Hz", v.name);
            }
        }
        // what is shared is the base's: a variant of the stiffness alone has its foundation
        let m = shared.model(&stiff).unwrap();
        assert!(m.same_foundation_as(shared.base()));
        assert!(!shared.model(&masses).unwrap().same_foundation_as(shared.base()));
        assert!(!shared.model(&plate).unwrap().same_foundation_as(shared.base()));
    }

    /// A frequency of the grid that is not positive is named by its index.
    #[test]
    fn a_bad_frequency_is_named_by_its_index() {
        let e = Shared::new(Model::new(&IsolatorConfig::paper()).unwrap(), &[10.0, 0.0]).unwrap_err();
        assert_eq!(e.path, "frequencies[1]");
        assert!(e.reason.contains("> 0"), "{e}");
    }
}

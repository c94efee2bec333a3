//! Getting and setting variables: the checks against the variable table
//! (causality, variability, range, finiteness), the outputs' read plans
//! and their overflow reports.

use super::*;

impl Instance {
    /// The outputs at the current time, cached until the next step or set;
    /// the costly ones (energies) are computed only when one is asked for.
    pub(super) fn outputs(&mut self, function: &str, all: bool) -> Result<&[f64; Y_CAP], FmiError> {
        let fresh = match self.cache {
            Some(had_all) => all && !had_all,
            None => true,
        };
        if fresh {
            self.current(function)?;
            let e = self.stepper.as_mut().expect("current() made one");
            let n = self.kind.n_outputs();
            e.dynamics.outputs(&self.inputs, &mut self.y[..n], all);
            self.cache = Some(all);
        }
        Ok(&self.y)
    }

    /// A vector of the state's length filled by `fill` from the model now,
    /// if the model has the number of states the description declares.
    pub(super) fn vector(
        &mut self,
        function: &str,
        fill: impl FnOnce(&mut dyn isolator_model::dynamics::Dynamics, &[f64], &mut [f64]),
    ) -> Result<Vec<f64>, FmiError> {
        let inputs = self.inputs.clone();
        let n = self.n_states;
        let e = self.current(function)?;
        if e.dynamics.n_states() != n {
            return Err(FmiError::error(format!(
                "{function}: the model has {} continuous states with these parameters, the model description {n}",
                e.dynamics.n_states()
            )));
        }
        let mut v = vec![0.0; n];
        fill(e.dynamics.as_mut(), &inputs, &mut v);
        Ok(v)
    }

    /// fmi2GetReal.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        let function = self.says(Call::GetReal);
        if let Some(k) = self.read_plans.iter().position(|p| p.vrs == vrs) {
            let plans = std::mem::take(&mut self.read_plans);
            let plan = &plans[k];
            let len = plan.outputs.len();
            let read = self.outputs(function, plan.all).map(|y| match plan.run {
                // all of them in order, or a run of them: one copy
                Some(k0) if values.len() >= len => values[..len].copy_from_slice(&y[k0..k0 + len]),
                _ => {
                    // every index is an output's, below the model's count
                    // and so below Y_CAP, a power of two: the mask changes
                    // none and lets the loop go without bounds checks
                    for (out, &k) in values.iter_mut().zip(&plan.outputs) {
                        *out = y[k as usize & (Y_CAP - 1)];
                    }
                }
            });
            self.read_plans = plans;
            read?;
            return self.finite(function, vrs, values);
        }
        let cheap = self.kind_cheap_outputs();
        // outputs only (what a master reads every step): one pass to see
        // which, the outputs computed once, one pass to copy them
        let output = |vr: &u32| match self.real_slots.get(*vr as usize) {
            Some(Some(Slot::Output(k))) => Some(*k),
            _ => None,
        };
        let (mut outputs_only, mut all) = (true, false);
        for vr in vrs {
            let k = output(vr);
            outputs_only &= k.is_some();
            all |= k.is_some_and(|k| k >= cheap);
        }
        if outputs_only && !vrs.is_empty() {
            self.outputs(function, all)?;
            // remembered while there is room (no allocation once full)
            let remember = self.read_plans.len() < READ_PLANS;
            let mut outputs = Vec::with_capacity(if remember { vrs.len() } else { 0 });
            for (vr, out) in vrs.iter().zip(values.iter_mut()) {
                if let Some(Slot::Output(k)) = self.real_slots[*vr as usize] {
                    *out = self.y[k];
                    if remember {
                        outputs.push(k as u32);
                    }
                }
            }
            let run = match outputs.windows(2).all(|p| p[1] == p[0] + 1) {
                true => outputs.first().map(|&k| k as usize),
                false => None,
            };
            if remember && outputs.len() == vrs.len() {
                self.read_plans.push(ReadPlan {
                    vrs: vrs.to_vec(),
                    outputs,
                    run,
                    all,
                });
            }
            return self.finite(function, vrs, values);
        }
        // any mix: check the references and see which outputs are asked
        // for, then the outputs computed once
        let (mut any, mut all, mut bad) = (false, false, None);
        for (n, vr) in vrs.iter().enumerate() {
            match self.real_slots.get(*vr as usize) {
                Some(Some(Slot::Output(k))) => {
                    any = true;
                    all |= *k >= cheap;
                }
                Some(Some(_)) => {}
                _ => {
                    bad = Some(n);
                    break;
                }
            }
        }
        if let Some(n) = bad {
            self.var(function, vrs[n], Kind::Real)?;
        }
        if any {
            self.outputs(function, all)?;
        }
        let (mut x, mut dx) = (None, None);
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let Some(slot) = self.real_slots[*vr as usize] else {
                unreachable!("checked above")
            };
            *out = match slot {
                Slot::Input(k) => self.inputs[k],
                Slot::Param(p) => p.real(&self.params),
                Slot::Output(k) => self.y[k],
                Slot::State(k) => {
                    if x.is_none() {
                        x = Some(self.state_vector(function)?);
                    }
                    x.as_ref().expect("filled above")[k]
                }
                Slot::Derivative(k) => {
                    if dx.is_none() {
                        dx = Some(self.derivative_vector(function)?);
                    }
                    dx.as_ref().expect("filled above")[k]
                }
            };
        }
        self.finite(function, vrs, values)
    }

    /// Ok if the values read are finite, else the error naming the first
    /// that is not ([`Instance::overflow`]).
    pub(super) fn finite(&self, function: &str, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        match first_non_finite(&values[..vrs.len().min(values.len())]) {
            Some(i) => Err(self.overflow(function, vrs[i], values[i])),
            None => Ok(()),
        }
    }

    /// Outputs from this index on are the costly ones.
    pub(super) fn kind_cheap_outputs(&self) -> usize {
        match self.kind {
            ModelKind::MultiDimIsolator => isolator_model::dynamics::layout::SYS_ENERGY,
            k => k.n_outputs(),
        }
    }

    /// The error for an output that left double precision: names it and the
    /// largest input, the usual cause.
    pub(super) fn overflow(&self, function: &str, vr: u32, x: f64) -> FmiError {
        let name = &self.table[vr as usize].name;
        let largest = self
            .table
            .iter()
            .filter_map(|v| match v.slot {
                Slot::Input(k) => Some((v.name.as_str(), self.inputs[k])),
                _ => None,
            })
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        let cause = match largest {
            Some((n, u)) if u != 0.0 => format!("; the largest input is {n} = {u:e}"),
            _ => String::new(),
        };
        FmiError::error(format!(
            "{function}: {name} = {x}: the result overflows double precision (inputs or parameters too large){cause}"
        ))
    }

    /// fmi2GetInteger.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let Slot::Param(p) = self.var(self.says(Call::GetInteger), *vr, Kind::Integer)?.slot else {
                unreachable!("Integer variables are parameters")
            };
            *out = p.integer(&self.params);
        }
        Ok(())
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmiError> {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let Slot::Param(p) = self.var(self.says(Call::GetBoolean), *vr, Kind::Boolean)?.slot else {
                unreachable!("Boolean variables are parameters")
            };
            *out = p.boolean(&self.params);
        }
        Ok(())
    }

    pub(super) fn settable(&self, function: &str, v: &Variable) -> Result<(), FmiError> {
        match (v.causality, self.phase) {
            (Causality::Output, _) => Err(FmiError::error(format!(
                "{function}: {} is an output and cannot be set",
                v.name
            ))),
            (Causality::Local, _) => Err(FmiError::error(format!(
                "{function}: {} is computed by the model and cannot be set{}",
                v.name,
                if v.state.is_some() {
                    format!(
                        " (continuous states are set with {})",
                        self.says(Call::SetContinuousStates)
                    )
                } else {
                    String::new()
                }
            ))),
            (Causality::Parameter, Phase::StepComplete | Phase::EventMode) if v.variability == Variability::Tunable => {
                Ok(())
            }
            (Causality::Parameter, Phase::ContinuousTime) if v.variability == Variability::Tunable => {
                Err(FmiError::error(format!(
                    "{function}: {} is tunable at events only: call {} first",
                    v.name,
                    self.says(Call::EnterEventMode)
                )))
            }
            (Causality::Parameter, Phase::StepComplete | Phase::EventMode | Phase::ContinuousTime) => {
                Err(FmiError::error(format!(
                    "{function}: {} is a fixed parameter and cannot be set after initialization",
                    v.name
                )))
            }
            _ => Ok(()),
        }
    }

    pub(super) fn check_real(function: &str, v: &Variable, x: f64) -> Result<(), FmiError> {
        let bad = |why: String| Err(FmiError::error(format!("{function}: {} = {x}: {why}", v.name)));
        if !x.is_finite() {
            return bad("must be finite".into());
        }
        match v.range {
            Range::Positive if x <= 0.0 => bad("must be > 0".into()),
            Range::NonNegative if x < 0.0 => bad("must be ≥ 0".into()),
            Range::Open(a, b) if !(a < x && x < b) => bad(format!("must be in ({a}, {b})")),
            _ => Ok(()),
        }
    }

    pub(super) fn check_integer(function: &str, v: &Variable, x: i32) -> Result<(), FmiError> {
        match v.range {
            Range::Int(a, b) if !(a..=b).contains(&x) => Err(FmiError::error(format!(
                "{function}: {} = {x}: must be between {a} and {b}",
                v.name
            ))),
            _ => Ok(()),
        }
    }

    /// fmi2SetReal: all values are checked before any is stored.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        let function = self.says(Call::SetReal);
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.var(function, *vr, Kind::Real)?;
            self.settable(function, v)?;
            Self::check_real(function, v, *x)?;
        }
        let before = self.params.clone();
        for (vr, x) in vrs.iter().zip(values) {
            let v = &self.table[*vr as usize];
            match v.slot {
                Slot::Input(k) => self.inputs[k] = *x,
                // (a field whose value implies a flag sets it: the centre
                // of mass given, see `Field`)
                Slot::Param(p) => p.set_real(&mut self.params, *x),
                _ => unreachable!("checked above"),
            }
        }
        self.params.derive();
        self.cache = None;
        if self.params != before
            && matches!(self.phase, Phase::StepComplete | Phase::EventMode)
            && let Err(e) = self.retune(function)
        {
            self.params = before;
            return Err(e);
        }
        Ok(())
    }

    /// fmi2SetInteger.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        let function = self.says(Call::SetInteger);
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.var(function, *vr, Kind::Integer)?;
            self.settable(function, v)?;
            Self::check_integer(function, v, *x)?;
        }
        for (vr, x) in vrs.iter().zip(values) {
            if let Slot::Param(p) = self.table[*vr as usize].slot {
                p.set_integer(&mut self.params, *x);
            }
        }
        self.cache = None;
        Ok(())
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        let function = self.says(Call::SetBoolean);
        for vr in vrs {
            let v = self.var(function, *vr, Kind::Boolean)?;
            self.settable(function, v)?;
        }
        for (vr, x) in vrs.iter().zip(values) {
            if let Slot::Param(p) = self.table[*vr as usize].slot {
                p.set_boolean(&mut self.params, *x);
            }
        }
        self.params.derive();
        self.cache = None;
        Ok(())
    }
}

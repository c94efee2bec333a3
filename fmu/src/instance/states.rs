//! FMU states: snapshots of an instance, their checks, and restoring them.

use super::*;

impl Instance {
    /// Checks every parameter and input of `s` as if the importer had set
    /// it (a restored state is trusted no more than a set value).
    pub(super) fn check_snapshot(&self, function: &str, s: &Snapshot) -> Result<(), FmiError> {
        for v in self.table.iter() {
            match (v.slot, v.kind) {
                (Slot::Param(p), Kind::Real) => Self::check_real(function, v, p.real(&s.params))?,
                (Slot::Param(p), Kind::Integer) => Self::check_integer(function, v, p.integer(&s.params))?,
                (Slot::Input(k), _) => {
                    Self::check_real(function, v, s.inputs[k])?;
                    if !s.rates[k].is_finite() {
                        return Err(FmiError::error(format!(
                            "{function}: the derivative of {} = {}: must be finite",
                            v.name, s.rates[k]
                        )));
                    }
                }
                _ => {}
            }
        }
        // what no importer can set is this FMU's own in any genuine state (a
        // count such as the plate's modes in a component that has no plate
        // parameter would otherwise size the work of the restore)
        let mut own = self.params.clone();
        for v in self.table.iter() {
            if let Slot::Param(p) = v.slot {
                match v.kind {
                    Kind::Real => p.set_real(&mut own, p.real(&s.params)),
                    Kind::Integer => p.set_integer(&mut own, p.integer(&s.params)),
                    Kind::Boolean => p.set_boolean(&mut own, p.boolean(&s.params)),
                }
            }
        }
        own.derive();
        if crate::state::params_bytes(&own) != crate::state::params_bytes(&s.params) {
            return Err(FmiError::error(format!(
                "{function}: the state's values of what this FMU does not expose as parameters differ from its own: \
                 not a state of this FMU (forged or damaged)"
            )));
        }
        if let Some((what, x)) = s.stepper.as_ref().and_then(not_finite) {
            return Err(FmiError::error(format!(
                "{function}: the state's {what} is {x}: every restored number must be finite"
            )));
        }
        for (what, x) in [("start time", s.start), ("stop time", s.stop.unwrap_or(0.0))] {
            if !x.is_finite() {
                return Err(FmiError::error(format!(
                    "{function}: the state's {what} {x} is not finite"
                )));
            }
        }
        Ok(())
    }

    /// A new FMU state holding `snap`, owned by this instance until
    /// [`Instance::free_state`] or the instance is freed.
    pub fn new_state(&mut self, snap: Snapshot) -> *mut Snapshot {
        let p = Box::into_raw(Box::new(snap));
        self.states.push(p as usize);
        p
    }

    /// The FMU state at `p`, if this instance made it and it was not freed.
    pub fn state_at(&mut self, p: *mut std::ffi::c_void, function: &str) -> Result<&mut Snapshot, FmiError> {
        if p.is_null() || !self.states.contains(&(p as usize)) {
            return Err(FmiError::error(format!(
                "{function}: the FMUstate {p:?} is not a live FMU state of this instance"
            )));
        }
        // SAFETY: registered, so a live Box<Snapshot> of this instance.
        Ok(unsafe { &mut *(p as *mut Snapshot) })
    }

    /// Frees the FMU state at `p` (fmi2FreeFMUstate).
    pub fn free_state(&mut self, p: *mut std::ffi::c_void) -> Result<(), FmiError> {
        self.state_at(p, self.says(Call::FreeFmuState))?;
        self.states.retain(|q| *q != p as usize);
        // SAFETY: it was registered (checked above) and is now unregistered.
        drop(unsafe { Box::from_raw(p as *mut Snapshot) });
        Ok(())
    }

    /// fmi2GetFMUstate.
    pub fn snapshot(&mut self) -> Snapshot {
        Snapshot {
            phase: self.phase,
            params: self.params.clone(),
            inputs: self.inputs.clone(),
            rates: self.rates.clone(),
            start: self.start,
            stop: self.stop,
            terminated: self.terminated,
            stepper: self.stepper.as_mut().map(|s| s.state()),
        }
    }

    /// fmi2SetFMUstate.
    pub fn restore(&mut self, s: &Snapshot) -> Result<(), FmiError> {
        let function = self.says(Call::SetFmuState);
        if s.inputs.len() != self.inputs.len() || s.rates.len() != self.rates.len() {
            return Err(FmiError::error(format!(
                "{function}: the state has {} inputs, this FMU has {}",
                s.inputs.len(),
                self.inputs.len()
            )));
        }
        self.check_snapshot(function, s)?;
        let foreign = match self.interface {
            // (FMI 3.0 co-simulation has an event mode too)
            Interface::CoSimulation => {
                s.phase == Phase::ContinuousTime || (s.phase == Phase::EventMode && self.api == Api::Fmi2)
            }
            Interface::ModelExchange => matches!(s.phase, Phase::StepComplete | Phase::StepFailed),
        };
        if foreign {
            return Err(FmiError::error(format!(
                "{function}: the state was taken in {:?} of the other interface; this instance is {:?}",
                s.phase, self.interface
            )));
        }
        // the modal foundation's data is fixed with the FMU: the instance's own
        let modal = self.params.modal.take();
        self.params = s.params.clone();
        self.params.modal = modal;
        self.inputs.copy_from_slice(&s.inputs);
        self.rates.copy_from_slice(&s.rates);
        self.start = s.start;
        self.stop = s.stop;
        self.terminated = s.terminated;
        self.cache = None;
        self.stepper = match &s.stepper {
            None => None,
            Some(st) => {
                let mut stepper = self.fresh_stepper(function)?;
                stepper
                    .set_state(st)
                    .map_err(|e| FmiError::error(format!("{function}: {e}")))?;
                Some(stepper)
            }
        };
        self.phase = match s.phase {
            Phase::Error | Phase::Fatal => Phase::Error,
            p => p,
        };
        Ok(())
    }
}

/// The first number of a model's saved state that is not finite, named
/// (the time, or the index among its other numbers), if any.
pub(crate) fn not_finite(st: &crate::engine::EngineState) -> Option<(String, f64)> {
    let (t, values): (f64, Vec<&[f64]>) = match st {
        crate::engine::EngineState::Component { t, x } => (*t, vec![x.as_slice()]),
        crate::engine::EngineState::Isolator(st) => (
            st.t,
            vec![
                &st.w,
                &st.u,
                &st.r,
                std::slice::from_ref(&st.t0),
                std::slice::from_ref(&st.e_in),
                std::slice::from_ref(&st.diss_offset),
                std::slice::from_ref(&st.e_out),
                std::slice::from_ref(&st.vo_mark),
                std::slice::from_ref(&st.stored0),
                &st.qc_mark,
                &st.qs_mark,
            ],
        ),
    };
    if !t.is_finite() {
        return Some(("time".into(), t));
    }
    let (k, x) = values.into_iter().flatten().enumerate().find(|(_, x)| !x.is_finite())?;
    Some((format!("value {k} of the model's state"), *x))
}

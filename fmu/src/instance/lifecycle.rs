//! The life of an instance: setting up the experiment, initialization
//! (where the model is assembled from the parameters), termination and
//! reset, and re-tuning the model while it runs.

use super::*;

impl Instance {
    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmiError> {
        if !start.is_finite() {
            return Err(FmiError::error(format!(
                "{}: startTime must be finite, got {start}",
                self.says(Call::SetupExperiment)
            )));
        }
        if let Some(s) = stop
            && !(s.is_finite() && s >= start)
        {
            return Err(FmiError::error(format!(
                "{}: stopTime must be finite and ≥ startTime ({start}), got {s}",
                self.says(Call::SetupExperiment)
            )));
        }
        self.start = start;
        self.stop = stop;
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) {
        self.phase = Phase::Initialization;
    }

    pub(super) fn assemble(&mut self, function: &str) -> Result<&Engine, FmiError> {
        let fresh = !matches!(&self.assembled, Some(a) if a.params == self.params);
        if fresh {
            let table = Arc::clone(&self.table);
            let hint = self.most_extreme_parameter();
            let wrap = |e: Error| {
                let mut err = assembly_error_in(function, &e, &table);
                if e.path.is_empty() {
                    err.message.push_str(&hint);
                }
                err
            };
            let built = (self.params == self.defaults).then_some(&*self.model);
            let (engine, log) =
                Engine::new(self.kind, &self.params, &self.name, self.start, &self.inputs, built).map_err(wrap)?;
            self.logger.log(
                fmi2Status::OK,
                "logEvents",
                &format!("{function}: model assembled: {log}"),
            );
            self.assembled = Some(Assembled {
                params: self.params.clone(),
                engine,
            });
        }
        Ok(&self.assembled.as_ref().expect("assembled above").engine)
    }

    /// For an assembly error no single parameter is blamed for: the real
    /// parameter farthest (more than six decades) from its default, as a
    /// hint (" (limb[1].k = 1e308 is 305 decades from its default 3000)").
    pub(super) fn most_extreme_parameter(&self) -> String {
        let mut worst: Option<(f64, &Variable, f64, f64)> = None;
        for v in self.table.iter() {
            if let (Slot::Param(p), Kind::Real) = (v.slot, v.kind) {
                let (x, d) = (p.real(&self.params), p.real(&self.defaults));
                if x != 0.0 && d != 0.0 && x.is_finite() {
                    let decades = (x.abs() / d.abs()).log10().abs();
                    if decades > 6.0 && worst.is_none_or(|w| decades > w.0) {
                        worst = Some((decades, v, x, d));
                    }
                }
            }
        }
        match worst {
            Some((dec, v, x, d)) => format!(" ({} = {x:e} is {dec:.0} decades from its default {d})", v.name),
            None => String::new(),
        }
    }

    pub(super) fn fresh_stepper(&mut self, function: &str) -> Result<Engine, FmiError> {
        let (start, steady) = (self.start, self.params.start_steady);
        let inputs = self.inputs.clone();
        Ok(self.assemble(function)?.restarted(start, &inputs, steady))
    }

    /// fmi2ExitInitializationMode: assembles the model (once) and starts
    /// it (co-simulation: ready to step; model exchange: in event mode,
    /// with exactly the states the model description declares).
    pub fn exit_initialization(&mut self) -> Result<(), FmiError> {
        let function = self.says(Call::ExitInitializationMode);
        let s = self.fresh_stepper(function)?;
        let n = s.dynamics.n_states();
        if self.interface == Interface::ModelExchange && n != self.n_states {
            return Err(FmiError::error(format!(
                "{function}: these parameters give the model {n} continuous states, but this FMU declares {} \
                 (plate.nModes, plate.residualFlexibility, foundation.rigid and zero joint masses change the \
                 count, and limbs.preloadStiffness the mount's); a model-exchange instance cannot change it: \
                 package an FMU from a config with these values, or use co-simulation",
                self.n_states
            )));
        }
        self.logger.log(
            fmi2Status::OK,
            "logEvents",
            &format!(
                "{function}: simulation starts at t = {}{}",
                self.start,
                if self.params.start_steady {
                    " on the excitation's steady state"
                } else {
                    " at rest"
                }
            ),
        );
        self.stepper = Some(s);
        self.cache = None;
        self.terminated = false;
        self.phase = match self.interface {
            Interface::CoSimulation => Phase::StepComplete,
            Interface::ModelExchange => Phase::EventMode,
        };
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) {
        self.phase = Phase::Terminated;
        self.logger.log(fmi2Status::OK, "logEvents", self.says(Call::Terminate));
    }

    /// fmi2Reset: back to the state after instantiation (default values).
    pub fn reset(&mut self) {
        self.phase = Phase::Instantiated;
        self.params = self.defaults.clone();
        self.inputs.fill(0.0);
        self.rates.fill(0.0);
        self.start = 0.0;
        self.stop = None;
        self.terminated = false;
        self.stepper = None;
        self.cache = None;
        self.logger.log(fmi2Status::OK, "logEvents", self.says(Call::Reset));
    }

    /// The engine for reading values now: the running one, or before the
    /// simulation runs (initialization mode; FMI 3.0 also instantiated) a
    /// fresh one (the initial values).
    pub(super) fn current(&mut self, function: &str) -> Result<&mut Engine, FmiError> {
        if matches!(self.phase, Phase::Initialization | Phase::Instantiated) {
            let fresh = self.fresh_stepper(function)?;
            self.stepper = Some(fresh);
        }
        self.stepper.as_mut().ok_or_else(|| {
            FmiError::error(format!(
                "{function}: the values are not available: the model was never assembled"
            ))
        })
    }

    pub(super) fn running(&mut self) -> &mut Engine {
        self.stepper
            .as_mut()
            .expect("event and continuous-time mode have a model")
    }

    /// fmi2EnterEventMode, fmi2EnterContinuousTimeMode.
    pub fn enter(&mut self, phase: Phase) {
        self.phase = phase;
    }

    /// A tunable parameter changed while running: the model is assembled
    /// for the new values and takes over the state in physical
    /// coordinates at the current time (docs/fmus.md §5); on failure
    /// nothing changes.
    pub(super) fn retune(&mut self, function: &str) -> Result<(), FmiError> {
        let inputs = self.inputs.clone();
        let old = self.stepper.as_mut().expect("a running instance has a model");
        let t = old.time();
        let x = old.dynamics.physical_state(&inputs);
        let mut fresh = self.fresh_stepper(function)?;
        fresh.set_time(t);
        fresh.dynamics.set_physical_state(&inputs, &x);
        self.stepper = Some(fresh);
        self.states_changed = true;
        self.cache = None;
        self.logger.log(
            fmi2Status::OK,
            "logEvents",
            &format!("{function}: tunable parameters changed at t = {t}; the state carries over"),
        );
        Ok(())
    }

    /// Whether the continuous states' values (and nominals) changed since
    /// the last call (fmi2NewDiscreteStates reports it), and clears it.
    pub fn take_states_changed(&mut self) -> bool {
        std::mem::take(&mut self.states_changed)
    }
}

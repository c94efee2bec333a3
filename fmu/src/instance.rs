//! One FMU instance: the FMI 2.0 co-simulation and model-exchange state
//! machines, parameters, inputs and the model, as safe methods returning
//! `Result`. The `extern "C"` layer (`ffi.rs`) only checks pointers, catches
//! panics and maps the result to `fmi2Status`.

use crate::engine::{Engine, EngineState};
use crate::fmi2::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::variables::{self, Causality, Kind, ModelKind, Params, Range, Slot, Variability, Variable};
use isolator_model::{Error, IsolatorConfig};
use std::ffi::CString;
use std::sync::Arc;

/// Which standard an instance speaks: the FMI 2.0 or the FMI 3.0 API of
/// the same binary (FMI 3.0 names rows as array elements, `limb.k[3]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Api {
    /// fmi2* functions.
    Fmi2,
    /// fmi3* functions.
    Fmi3,
}

/// Which interface an instance was instantiated for (`fmuType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// fmi2ModelExchange: the importer integrates the states.
    ModelExchange,
    /// fmi2CoSimulation: the FMU steps itself.
    CoSimulation,
}

/// States of the co-simulation (FMI 2.0 §4.2.4) and model-exchange
/// (§3.2.3) state machines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After fmi2Instantiate or fmi2Reset.
    Instantiated,
    /// Between Enter- and ExitInitializationMode.
    Initialization,
    /// Ready for fmi2DoStep.
    StepComplete,
    /// fmi2DoStep returned fmi2Discard: the step reached the stop time.
    /// Get*, the status queries, fmi2Terminate, fmi2Reset and
    /// fmi2FreeInstance remain legal (FMI 2.0 §4.2.4).
    StepFailed,
    /// After fmi2Terminate.
    Terminated,
    /// After an fmi2Error.
    Error,
    /// After an fmi2Fatal.
    Fatal,
    /// Model exchange: event mode (after initialization, fmi2EnterEventMode).
    EventMode,
    /// Model exchange: continuous-time mode (the importer integrates).
    ContinuousTime,
}

impl Phase {
    fn bit(self) -> u32 {
        1 << (self as u32)
    }
}

/// Masks of the states in which each function may be called.
pub mod mask {
    use super::Phase::*;
    /// Builds a mask.
    pub const fn of(p: &[super::Phase]) -> u32 {
        let mut m = 0;
        let mut i = 0;
        while i < p.len() {
            m |= 1 << (p[i] as u32);
            i += 1;
        }
        m
    }
    /// SetDebugLogging.
    pub const DEBUG_LOGGING: u32 = ANY_LIVE;
    /// SetupExperiment, EnterInitializationMode.
    pub const INSTANTIATED: u32 = of(&[Instantiated]);
    /// ExitInitializationMode.
    pub const INITIALIZATION: u32 = of(&[Initialization]);
    /// Terminate.
    pub const TERMINATE: u32 = of(&[StepComplete, StepFailed, EventMode, ContinuousTime]);
    /// Reset, the FMU-state functions.
    pub const ANY_LIVE: u32 = of(&[
        Instantiated,
        Initialization,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        EventMode,
        ContinuousTime,
    ]);
    /// Get*: every live state but the first.
    pub const GET: u32 = ANY_LIVE & !of(&[Instantiated]);
    /// Set*.
    pub const SET: u32 = of(&[Instantiated, Initialization, StepComplete, EventMode, ContinuousTime]);
    /// SetInteger, SetBoolean, SetString: discrete values, not in
    /// continuous-time mode (FMI 2.0 §3.2.3).
    pub const SET_DISCRETE: u32 = of(&[Instantiated, Initialization, StepComplete, EventMode]);
    /// SetRealInputDerivatives (co-simulation only).
    pub const SET_CS: u32 = of(&[Instantiated, Initialization, StepComplete]);
    /// EnterEventMode.
    pub const ENTER_EVENT: u32 = of(&[EventMode, ContinuousTime]);
    /// NewDiscreteStates, EnterContinuousTimeMode.
    pub const EVENT: u32 = of(&[EventMode]);
    /// CompletedIntegratorStep, SetContinuousStates.
    pub const CONTINUOUS: u32 = of(&[ContinuousTime]);
    /// SetTime.
    pub const SET_TIME: u32 = of(&[EventMode, ContinuousTime]);
    /// GetEventIndicators, GetContinuousStates.
    pub const STATES: u32 = of(&[Initialization, EventMode, ContinuousTime, Terminated, Error]);
    /// GetDerivatives (not in initialization mode, FMI 2.0 §3.2.3).
    pub const DERIVATIVES_ME: u32 = of(&[EventMode, ContinuousTime, Terminated, Error]);
    /// GetNominalsOfContinuousStates (instantiated, not initialization mode).
    pub const NOMINALS: u32 = of(&[Instantiated, EventMode, ContinuousTime, Terminated, Error]);
    /// DoStep.
    pub const DO_STEP: u32 = of(&[StepComplete]);
    /// Get*Status.
    pub const STATUS: u32 = of(&[StepComplete, StepFailed, Terminated]);
    /// GetDirectionalDerivative: wherever values can be read.
    pub const DERIVATIVES: u32 = GET;
    /// GetRealOutputDerivatives: not in initialization mode (FMI 2.0 §4.2.4).
    pub const OUTPUT_DERIVATIVES: u32 = of(&[StepComplete, StepFailed, Terminated, Error]);
}

/// An error to report: status and message (the message names the function,
/// the variable and the reason).
#[derive(Debug, Clone, PartialEq)]
pub struct FmiError {
    /// fmi2Error, fmi2Discard or fmi2Fatal.
    pub status: fmi2Status,
    /// Text for the importer's logger.
    pub message: String,
}

impl FmiError {
    /// An fmi2Error with `message`.
    pub fn error(message: impl Into<String>) -> Self {
        FmiError {
            status: fmi2Status::Error,
            message: message.into(),
        }
    }
}

pub use fmu_schema::api::LOG_CATEGORIES;

/// Where log messages go: the importer's FMI 2.0 or FMI 3.0 callback.
#[derive(Clone, Copy)]
enum Sink {
    /// fmi2CallbackLogger (variadic, with the instance name).
    Fmi2(fmi2CallbackLogger),
    /// fmi3LogMessageCallback; messages are put in FMI 3.0 words, and
    /// `fmi2Instantiate` is this instantiate function.
    Fmi3(crate::fmi3::fmi3LogMessageCallback, &'static str),
}

/// The importer's logger callback and its environment.
pub struct Logger {
    sink: Sink,
    env: fmi2ComponentEnvironment,
    name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
}

// The environment pointer is the importer's; it is only handed back to the
// importer's own callback, from whatever thread the importer calls us on.
unsafe impl Send for Logger {}

impl Logger {
    /// Wraps the importer's FMI 2.0 callback (which may be absent).
    pub fn new(callback: fmi2CallbackLogger, env: fmi2ComponentEnvironment, name: &str, on: bool) -> Self {
        Self::with_sink(Sink::Fmi2(callback), env, name, on)
    }

    /// Wraps the importer's FMI 3.0 callback (which may be absent); the
    /// instance was made by `instantiate` (`fmi3InstantiateCoSimulation`…).
    pub fn new3(
        callback: crate::fmi3::fmi3LogMessageCallback,
        env: fmi2ComponentEnvironment,
        name: &str,
        on: bool,
        instantiate: &'static str,
    ) -> Self {
        Self::with_sink(Sink::Fmi3(callback, instantiate), env, name, on)
    }

    fn with_sink(sink: Sink, env: fmi2ComponentEnvironment, name: &str, on: bool) -> Self {
        Logger {
            sink,
            env,
            name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
            enabled: [on; LOG_CATEGORIES.len()],
        }
    }

    /// The same callback, environment and name, with every category `on`.
    pub fn all_on(&self) -> Self {
        Logger {
            sink: self.sink,
            env: self.env,
            name: self.name.clone(),
            enabled: [true; LOG_CATEGORIES.len()],
        }
    }

    /// Enables or disables categories (all of them if `categories` is empty).
    pub fn set(&mut self, on: bool, categories: &[String]) -> Result<(), FmiError> {
        if categories.is_empty() {
            self.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for c in categories {
            let Some(k) = LOG_CATEGORIES.iter().position(|(n, _)| n == c) else {
                return Err(FmiError::error(format!(
                    "fmi2SetDebugLogging: unknown log category \"{c}\"; declared: {}",
                    LOG_CATEGORIES.map(|c| c.0).join(", ")
                )));
            };
            self.enabled[k] = on;
        }
        Ok(())
    }

    /// Sends a message: errors and fatals always (they say why a call
    /// failed), other categories when enabled.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        let k = LOG_CATEGORIES.iter().position(|(n, _)| *n == category).unwrap_or(0);
        let all = self.enabled[LOG_CATEGORIES.len() - 1];
        if !(status >= fmi2Status::Error || self.enabled[k] || all) {
            return;
        }
        let cat = CString::new(category).unwrap_or_default();
        match self.sink {
            Sink::Fmi2(Some(cb)) => {
                let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
                // SAFETY: the importer gave us this callback for this
                // purpose; every string is NUL-terminated and outlives the
                // call; the format is "%s" with exactly one string argument.
                unsafe {
                    cb(
                        self.env,
                        self.name.as_ptr(),
                        status as i32,
                        cat.as_ptr(),
                        c"%s".as_ptr(),
                        msg.as_ptr(),
                    );
                }
            }
            Sink::Fmi3(Some(cb), instantiate) => {
                let text = crate::fmi3::in_fmi3_words(message, instantiate);
                let msg = CString::new(text.replace('\0', " ")).unwrap_or_default();
                // SAFETY: as above; FMI 3.0's callback takes the message as is.
                unsafe { cb(self.env, status as i32, cat.as_ptr(), msg.as_ptr()) }
            }
            _ => {}
        }
    }
}

/// The assembled model of one parameter set, at rest (restarted from it).
struct Assembled {
    params: Params,
    engine: Engine,
}

/// A snapshot for fmi2GetFMUstate / serialization.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// State-machine phase.
    pub phase: Phase,
    /// Parameters.
    pub params: Params,
    /// Inputs.
    pub inputs: Vec<f64>,
    /// Input derivatives (first order).
    pub rates: Vec<f64>,
    /// Start and stop time.
    pub start: f64,
    /// Stop time, if defined.
    pub stop: Option<f64>,
    /// Whether the stop time was reached.
    pub terminated: bool,
    /// The engine's state, after initialization.
    pub stepper: Option<EngineState>,
}

/// One instance.
pub struct Instance {
    /// Instance name.
    pub name: String,
    /// The logger.
    pub logger: Logger,
    /// Current phase.
    pub phase: Phase,
    kind: ModelKind,
    interface: Interface,
    api: Api,
    /// Continuous states the model description declares.
    n_states: usize,
    table: Arc<Vec<Variable>>,
    /// Each value reference's slot if it is a Real (a compact copy of the
    /// table's, for fmi2GetReal's loop).
    real_slots: Vec<Option<Slot>>,
    /// The lists of outputs only read so far (at most [`READ_PLANS`]):
    /// their value references, the outputs they read and whether a costly
    /// one is among them. An importer reads the same lists every step (an
    /// FMI 3.0 one, one per array); each is then one comparison and one
    /// copy or gathering pass (per instance, like everything here).
    read_plans: Vec<ReadPlan>,
    defaults: Params,
    params: Params,
    inputs: Vec<f64>,
    rates: Vec<f64>,
    start: f64,
    stop: Option<f64>,
    terminated: bool,
    assembled: Option<Assembled>,
    stepper: Option<Engine>,
    /// Outputs of the current instant (and whether the costly ones are in).
    cache: Option<bool>,
    /// The outputs' buffer (valid while `cache` is set): the model's
    /// outputs first, [`Y_CAP`] values in all.
    y: Box<[f64; Y_CAP]>,
    /// A retune changed the continuous states' coordinates since the last
    /// fmi2NewDiscreteStates.
    states_changed: bool,
    /// The FMU states handed to the importer and not yet freed (addresses of
    /// boxed [`Snapshot`]s): only these are accepted back, and those the
    /// importer never freed are freed with the instance.
    states: Vec<usize>,
}

impl Drop for Instance {
    fn drop(&mut self) {
        for p in self.states.drain(..) {
            // SAFETY: every address in `states` is a Box<Snapshot> this
            // instance leaked in `new_state` and nobody freed since.
            drop(unsafe { Box::from_raw(p as *mut Snapshot) });
        }
    }
}

/// The error of a model that cannot be assembled from these parameters:
/// the parameter it is about in the FMU's names, or, for a property of the
/// parameters as a whole (no single one to blame), the reason alone.
pub fn assembly_error(function: &str, e: &Error) -> FmiError {
    assembly_error_in(function, e, &[])
}

/// [`assembly_error`], naming the parameter as `table` does (an FMI 3.0
/// instance's rows are array elements) where a row mirrors the path.
fn assembly_error_in(function: &str, e: &Error, table: &[Variable]) -> FmiError {
    let reason = variables::reason_in_fmu_names(&e.reason);
    if e.path.is_empty() {
        return FmiError::error(format!("{function}: {reason}"));
    }
    let (head, index) = match e.path.split_once('[') {
        Some((h, rest)) => (h, rest.trim_end_matches(']').parse::<usize>().ok()),
        None => (e.path.as_str(), None),
    };
    let mut rows = table.iter().filter(|v| v.config == Some((head, index)));
    let name = match (rows.next(), rows.next()) {
        (Some(one), None) => one.name.clone(),
        _ => variables::variable_for_path(&e.path),
    };
    FmiError::error(format!("{function}: parameter {name}: {reason}"))
}

pub use fmu_schema::guid::guid_of;
pub use fmu_schema::variables::defaults_of;

impl Instance {
    /// A fresh co-simulation instance of FMU `kind` with the defaults of
    /// `config` (the one in the FMU's resources); fails if `guid` is not
    /// this FMU's.
    pub fn new(
        kind: ModelKind,
        name: &str,
        guid: &str,
        config: &IsolatorConfig,
        logger: Logger,
    ) -> Result<Self, FmiError> {
        Self::new_for(Interface::CoSimulation, kind, name, guid, (config, false), logger)
    }

    /// A fresh instance for `interface` (see [`Instance::new`]); with
    /// `excited` the internal excitation defaults to the config's.
    pub fn new_for(
        interface: Interface,
        kind: ModelKind,
        name: &str,
        guid: &str,
        (config, excited): (&IsolatorConfig, bool),
        logger: Logger,
    ) -> Result<Self, FmiError> {
        Self::new_in(Api::Fmi2, interface, kind, name, guid, (config, excited), logger)
    }

    /// A fresh instance of `api` (see [`Instance::new_for`]); `guid` is
    /// the FMI 2.0 GUID or the FMI 3.0 instantiation token.
    pub fn new_in(
        api: Api,
        interface: Interface,
        kind: ModelKind,
        name: &str,
        guid: &str,
        (config, excited): (&IsolatorConfig, bool),
        logger: Logger,
    ) -> Result<Self, FmiError> {
        let id = kind.identifier();
        let unusable = |e: Error| {
            FmiError::error(format!(
                "fmi2Instantiate: the FMU's resources/config.toml cannot be used: {e}"
            ))
        };
        let defaults = variables::defaults_with(kind, config, excited).map_err(unusable)?;
        // one model of the defaults: the state count, and whether its static
        // state is one the linear model can stand for
        let model = isolator_model::Model::new(&defaults.to_config(id)).map_err(unusable)?;
        let n_states = isolator_model::dynamics::state_count(variables::which(kind), &model);
        let warnings = isolator_model::statics::static_warnings(&model);
        let rows = variables::table_of(kind, &defaults, n_states);
        let table = Arc::new(match api {
            Api::Fmi2 => rows,
            Api::Fmi3 => fmu_schema::fmi3::element_table(&rows),
        });
        let own = guid_of(kind, &table);
        if guid != own {
            let what = match api {
                Api::Fmi2 => "GUID",
                Api::Fmi3 => "instantiationToken",
            };
            return Err(FmiError::error(format!(
                "fmi2Instantiate: Wrong {what} {guid}: this FMU ({id}) has {own}"
            )));
        }
        let real_slots = table.iter().map(|v| (v.kind == Kind::Real).then_some(v.slot)).collect();
        let inst = Instance {
            name: name.to_string(),
            logger,
            phase: Phase::Instantiated,
            kind,
            interface,
            api,
            n_states,
            table,
            real_slots,
            read_plans: Vec::with_capacity(READ_PLANS),
            params: defaults.clone(),
            defaults,
            inputs: vec![0.0; kind.n_inputs()],
            rates: vec![0.0; kind.n_inputs()],
            start: 0.0,
            stop: None,
            terminated: false,
            assembled: None,
            stepper: None,
            cache: None,
            y: Box::new([0.0; Y_CAP]),
            states_changed: false,
            states: Vec::new(),
        };
        inst.logger.log(
            fmi2Status::OK,
            "logEvents",
            &format!("fmi2Instantiate: {id} instance \"{name}\" ({interface:?})"),
        );
        for w in warnings.iter().flat_map(|w| w.lines()) {
            inst.logger.log(
                fmi2Status::Warning,
                "logStatusWarning",
                &format!("fmi2Instantiate: {w}"),
            );
        }
        Ok(inst)
    }

    /// Checks that `function` may be called in the current phase.
    pub fn allowed(&self, function: &str, mask: u32) -> Result<(), FmiError> {
        if self.phase == Phase::Fatal {
            return Err(FmiError {
                status: fmi2Status::Fatal,
                message: format!("{function}: the instance had a fatal error; only fmi2FreeInstance is allowed"),
            });
        }
        if mask & self.phase.bit() == 0 {
            return Err(FmiError::error(format!(
                "{function}: Illegal call sequence. (the instance is in state {:?})",
                self.phase
            )));
        }
        Ok(())
    }

    fn var(&self, function: &str, vr: u32, kind: Kind) -> Result<&Variable, FmiError> {
        let v = self
            .table
            .get(vr as usize)
            .ok_or_else(|| FmiError::error(format!("{function}: unknown value reference {vr}")))?;
        if v.kind != kind {
            return Err(FmiError::error(format!(
                "{function}: value reference {vr} is {} (of type {:?}), not {kind:?}",
                v.name, v.kind
            )));
        }
        Ok(v)
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmiError> {
        if !start.is_finite() {
            return Err(FmiError::error(format!(
                "fmi2SetupExperiment: startTime must be finite, got {start}"
            )));
        }
        if let Some(s) = stop
            && !(s.is_finite() && s >= start)
        {
            return Err(FmiError::error(format!(
                "fmi2SetupExperiment: stopTime must be finite and ≥ startTime ({start}), got {s}"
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

    fn assemble(&mut self, function: &str) -> Result<&Engine, FmiError> {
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
            let (engine, log) =
                Engine::new(self.kind, &self.params, &self.name, self.start, &self.inputs).map_err(wrap)?;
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
    fn most_extreme_parameter(&self) -> String {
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

    fn fresh_stepper(&mut self, function: &str) -> Result<Engine, FmiError> {
        let (start, steady) = (self.start, self.params.start_steady);
        let inputs = self.inputs.clone();
        Ok(self.assemble(function)?.restarted(start, &inputs, steady))
    }

    /// fmi2ExitInitializationMode: assembles the model (once) and starts
    /// it (co-simulation: ready to step; model exchange: in event mode,
    /// with exactly the states the model description declares).
    pub fn exit_initialization(&mut self) -> Result<(), FmiError> {
        const F: &str = "fmi2ExitInitializationMode";
        let s = self.fresh_stepper(F)?;
        let n = s.dynamics.n_states();
        if self.interface == Interface::ModelExchange && n != self.n_states {
            return Err(FmiError::error(format!(
                "{F}: these parameters give the model {n} continuous states, but this FMU declares {} \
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
                "fmi2ExitInitializationMode: simulation starts at t = {}{}",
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
        self.logger.log(fmi2Status::OK, "logEvents", "fmi2Terminate");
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
        self.logger.log(fmi2Status::OK, "logEvents", "fmi2Reset");
    }

    /// The engine for reading values now: the running one, or before the
    /// simulation runs (initialization mode; FMI 3.0 also instantiated) a
    /// fresh one (the initial values).
    fn current(&mut self, function: &str) -> Result<&mut Engine, FmiError> {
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

    /// The outputs at the current time, cached until the next step or set;
    /// the costly ones (energies) are computed only when one is asked for.
    fn outputs(&mut self, function: &str, all: bool) -> Result<&[f64; Y_CAP], FmiError> {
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

    /// The continuous states now.
    fn state_vector(&mut self, function: &str) -> Result<Vec<f64>, FmiError> {
        self.vector(function, |d, u, x| d.states(u, x))
    }

    /// The state derivatives now.
    fn derivative_vector(&mut self, function: &str) -> Result<Vec<f64>, FmiError> {
        self.vector(function, |d, u, dx| d.derivatives(u, dx))
    }

    /// A vector of the state's length filled by `fill` from the model now,
    /// if the model has the number of states the description declares.
    fn vector(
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
        const F: &str = "fmi2GetReal";
        if let Some(k) = self.read_plans.iter().position(|p| p.vrs == vrs) {
            let plans = std::mem::take(&mut self.read_plans);
            let plan = &plans[k];
            let len = plan.outputs.len();
            let read = self.outputs(F, plan.all).map(|y| match plan.run {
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
            return self.finite(F, vrs, values);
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
            self.outputs(F, all)?;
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
            return self.finite(F, vrs, values);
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
            self.var(F, vrs[n], Kind::Real)?;
        }
        if any {
            self.outputs(F, all)?;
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
                        x = Some(self.state_vector(F)?);
                    }
                    x.as_ref().expect("filled above")[k]
                }
                Slot::Derivative(k) => {
                    if dx.is_none() {
                        dx = Some(self.derivative_vector(F)?);
                    }
                    dx.as_ref().expect("filled above")[k]
                }
            };
        }
        self.finite(F, vrs, values)
    }

    /// Ok if the values read are finite, else the error naming the first
    /// that is not ([`Instance::overflow`]).
    fn finite(&self, function: &str, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        match first_non_finite(&values[..vrs.len().min(values.len())]) {
            Some(i) => Err(self.overflow(function, vrs[i], values[i])),
            None => Ok(()),
        }
    }

    /// Outputs from this index on are the costly ones.
    fn kind_cheap_outputs(&self) -> usize {
        match self.kind {
            ModelKind::MultiDimIsolator => isolator_model::dynamics::layout::SYS_ENERGY,
            k => k.n_outputs(),
        }
    }

    /// The error for an output that left double precision: names it and the
    /// largest input, the usual cause.
    fn overflow(&self, function: &str, vr: u32, x: f64) -> FmiError {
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
            let Slot::Param(p) = self.var("fmi2GetInteger", *vr, Kind::Integer)?.slot else {
                unreachable!("Integer variables are parameters")
            };
            *out = p.integer(&self.params);
        }
        Ok(())
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmiError> {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let Slot::Param(p) = self.var("fmi2GetBoolean", *vr, Kind::Boolean)?.slot else {
                unreachable!("Boolean variables are parameters")
            };
            *out = p.boolean(&self.params);
        }
        Ok(())
    }

    fn settable(&self, function: &str, v: &Variable) -> Result<(), FmiError> {
        match (v.causality, self.phase) {
            (Causality::Output, _) => Err(FmiError::error(format!(
                "{function}: {} is an output and cannot be set",
                v.name
            ))),
            (Causality::Local, _) => Err(FmiError::error(format!(
                "{function}: {} is computed by the model and cannot be set{}",
                v.name,
                if v.state.is_some() {
                    " (continuous states are set with fmi2SetContinuousStates)"
                } else {
                    ""
                }
            ))),
            (Causality::Parameter, Phase::StepComplete | Phase::EventMode) if v.variability == Variability::Tunable => {
                Ok(())
            }
            (Causality::Parameter, Phase::ContinuousTime) if v.variability == Variability::Tunable => {
                Err(FmiError::error(format!(
                    "{function}: {} is tunable at events only: call fmi2EnterEventMode first",
                    v.name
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

    fn check_real(function: &str, v: &Variable, x: f64) -> Result<(), FmiError> {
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

    fn check_integer(function: &str, v: &Variable, x: i32) -> Result<(), FmiError> {
        match v.range {
            Range::Int(a, b) if !(a..=b).contains(&x) => Err(FmiError::error(format!(
                "{function}: {} = {x}: must be between {a} and {b}",
                v.name
            ))),
            _ => Ok(()),
        }
    }

    /// Checks every parameter and input of `s` as if the importer had set
    /// it (a restored state is trusted no more than a set value).
    fn check_snapshot(&self, function: &str, s: &Snapshot) -> Result<(), FmiError> {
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
        for (what, x) in [("start time", s.start), ("stop time", s.stop.unwrap_or(0.0))] {
            if !x.is_finite() {
                return Err(FmiError::error(format!(
                    "{function}: the state's {what} {x} is not finite"
                )));
            }
        }
        Ok(())
    }

    /// fmi2SetReal: all values are checked before any is stored.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2SetReal";
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.var(F, *vr, Kind::Real)?;
            self.settable(F, v)?;
            Self::check_real(F, v, *x)?;
        }
        let before = self.params.clone();
        for (vr, x) in vrs.iter().zip(values) {
            let v = &self.table[*vr as usize];
            match v.slot {
                Slot::Input(k) => self.inputs[k] = *x,
                Slot::Param(p) => {
                    p.set_real(&mut self.params, *x);
                    // setting the centre of mass gives it
                    if v.config == Some(("source.centre", None)) {
                        self.params.centre_given = true;
                    }
                }
                _ => unreachable!("checked above"),
            }
        }
        self.params.derive();
        self.cache = None;
        if self.params != before
            && matches!(self.phase, Phase::StepComplete | Phase::EventMode)
            && let Err(e) = self.retune(F)
        {
            self.params = before;
            return Err(e);
        }
        Ok(())
    }

    /// A tunable parameter changed while running: the model is assembled
    /// for the new values and takes over the state in physical
    /// coordinates at the current time (docs/fmus.md §5); on failure
    /// nothing changes.
    fn retune(&mut self, function: &str) -> Result<(), FmiError> {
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

    /// fmi2SetInteger.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        const F: &str = "fmi2SetInteger";
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.var(F, *vr, Kind::Integer)?;
            self.settable(F, v)?;
            Self::check_integer(F, v, *x)?;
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
        const F: &str = "fmi2SetBoolean";
        for vr in vrs {
            let v = self.var(F, *vr, Kind::Boolean)?;
            self.settable(F, v)?;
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

    /// fmi2DoStep. Returns fmi2Discard when the step would pass the stop
    /// time: the instance then stops exactly there.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<fmi2Status, FmiError> {
        const F: &str = "fmi2DoStep";
        if !(h.is_finite() && h > 0.0) {
            return Err(FmiError::error(format!(
                "{F}: communicationStepSize must be finite and > 0, got {h}"
            )));
        }
        let stepper = self.stepper.as_mut().expect("StepComplete has a stepper");
        let own = stepper.time();
        // The master's communication point is the time: the FMU's own (the
        // last point plus the last step) may differ from it only by the
        // master's rounding, a tolerance that does not grow with h.
        let tol = 1e-9 * own.abs().max(t.abs()) + 1e-12;
        if !t.is_finite() || (t - own).abs() > tol {
            return Err(FmiError::error(format!(
                "{F}: currentCommunicationPoint {t} is not the FMU's time {own}"
            )));
        }
        if !(t + h).is_finite() {
            return Err(FmiError::error(format!(
                "{F}: currentCommunicationPoint + communicationStepSize = {t} + {h} overflows"
            )));
        }
        stepper.set_time(t);
        let now = t;
        self.cache = None;
        if let Some(stop) = self.stop {
            let ttol = (1e-9 * stop.abs()).max(1e-6 * h);
            if now + h > stop + ttol {
                let rest = stop - now;
                if rest > 0.0 {
                    stepper.dynamics.step(rest, &self.inputs, &self.rates);
                }
                self.terminated = true;
                self.phase = Phase::StepFailed;
                let msg = format!("{F}: step from {now} by {h} passes the stop time {stop}; stopped there");
                self.logger.log(fmi2Status::Discard, "logStatusDiscard", &msg);
                return Ok(fmi2Status::Discard);
            }
        }
        stepper.dynamics.step(h, &self.inputs, &self.rates);
        Ok(fmi2Status::OK)
    }

    /// Time of the last completed step.
    pub fn time(&self) -> f64 {
        self.stepper.as_ref().map(|s| s.time()).unwrap_or(self.start)
    }

    /// Whether the stop time was reached.
    pub fn terminated(&self) -> bool {
        self.terminated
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
        self.state_at(p, "fmi2FreeFMUstate")?;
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
        const F: &str = "fmi2SetFMUstate";
        if s.inputs.len() != self.inputs.len() || s.rates.len() != self.rates.len() {
            return Err(FmiError::error(format!(
                "{F}: the state has {} inputs, this FMU has {}",
                s.inputs.len(),
                self.inputs.len()
            )));
        }
        self.check_snapshot(F, s)?;
        let foreign = match self.interface {
            // (FMI 3.0 co-simulation has an event mode too)
            Interface::CoSimulation => {
                s.phase == Phase::ContinuousTime || (s.phase == Phase::EventMode && self.api == Api::Fmi2)
            }
            Interface::ModelExchange => matches!(s.phase, Phase::StepComplete | Phase::StepFailed),
        };
        if foreign {
            return Err(FmiError::error(format!(
                "{F}: the state was taken in {:?} of the other interface; this instance is {:?}",
                s.phase, self.interface
            )));
        }
        self.params = s.params.clone();
        self.inputs.copy_from_slice(&s.inputs);
        self.rates.copy_from_slice(&s.rates);
        self.start = s.start;
        self.stop = s.stop;
        self.terminated = s.terminated;
        self.cache = None;
        self.stepper = match &s.stepper {
            None => None,
            Some(st) => {
                let mut stepper = self.fresh_stepper(F)?;
                stepper
                    .set_state(st)
                    .map_err(|e| FmiError::error(format!("{F}: {e}")))?;
                Some(stepper)
            }
        };
        self.phase = match s.phase {
            Phase::Error | Phase::Fatal => Phase::Error,
            p => p,
        };
        Ok(())
    }

    /// The variable table.
    pub fn table(&self) -> &[Variable] {
        &self.table
    }

    /// Which FMU this is.
    pub fn kind(&self) -> ModelKind {
        self.kind
    }

    /// fmi2GetRealOutputDerivatives: first time derivatives of outputs at
    /// the current time, for the inputs and input derivatives set now
    /// (exact: `ẏ = C ẋ + D u̇` and the product rule for the powers).
    pub fn get_output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        let max = self.kind.max_output_derivative_order() as i32;
        for (vr, order) in vrs.iter().zip(orders) {
            let v = self.var(F, *vr, Kind::Real)?;
            if v.causality != Causality::Output {
                return Err(FmiError::error(format!("{F}: {} is not an output", v.name)));
            }
            if !(1..=max).contains(order) {
                return Err(FmiError::error(format!(
                    "{F}: derivative of order {order} of {}: this FMU gives orders 1 to {max}",
                    v.name
                )));
            }
        }
        let (inputs, rates) = (self.inputs.clone(), self.rates.clone());
        let n = self.kind.n_outputs();
        let e = self.current(F)?;
        let mut dy = vec![0.0; n];
        e.dynamics.output_rates(&inputs, &rates, &mut dy);
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            if let Slot::Output(k) = self.table[*vr as usize].slot {
                *out = dy[k];
            }
        }
        Ok(())
    }

    /// fmi2GetDirectionalDerivative: `δ(unknowns) = J δ(knowns)` at the
    /// current point, exact. Knowns are inputs and continuous states;
    /// unknowns are outputs, state derivatives and states.
    pub fn directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        dv_known: &[f64],
    ) -> Result<Vec<f64>, FmiError> {
        const F: &str = "fmi2GetDirectionalDerivative";
        let n = self.n_states;
        let mut dx = vec![0.0; n];
        let mut du = vec![0.0; self.inputs.len()];
        for (vr, d) in known.iter().zip(dv_known) {
            let v = self.var(F, *vr, Kind::Real)?;
            if !d.is_finite() {
                return Err(FmiError::error(format!(
                    "{F}: the seed of {} = {d}: must be finite",
                    v.name
                )));
            }
            match (v.slot, v.state) {
                (Slot::Input(k), _) => du[k] += d,
                (_, Some(k)) => dx[k] += d,
                _ => {
                    return Err(FmiError::error(format!(
                        "{F}: {} is not a known of this FMU (knowns are the inputs and the continuous states)",
                        v.name
                    )));
                }
            }
        }
        for vr in unknown {
            let v = self.var(F, *vr, Kind::Real)?;
            if !matches!(v.slot, Slot::Output(_) | Slot::Derivative(_) | Slot::State(_)) {
                return Err(FmiError::error(format!(
                    "{F}: {} is not an unknown of this FMU (unknowns are outputs, states and state derivatives)",
                    v.name
                )));
            }
        }
        let inputs = self.inputs.clone();
        let ny = self.kind.n_outputs();
        let e = self.current(F)?;
        if e.dynamics.n_states() != n {
            return Err(FmiError::error(format!(
                "{F}: the model has {} continuous states with these parameters, the model description {n}",
                e.dynamics.n_states()
            )));
        }
        let (mut d_rate, mut d_y) = (vec![0.0; n], vec![0.0; ny]);
        e.dynamics.directional(&inputs, &dx, &du, &mut d_rate, &mut d_y);
        Ok(unknown
            .iter()
            .map(|vr| match self.table[*vr as usize].slot {
                Slot::Output(k) => d_y[k],
                Slot::Derivative(k) => d_rate[k],
                Slot::State(k) => dx[k],
                _ => unreachable!("checked above"),
            })
            .collect())
    }

    /// Which interface this instance was made for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The rows of the variable table under their FMI 2.0 names (an FMI 3.0
    /// instance's own table names them as array elements).
    pub fn rows(&self) -> Vec<Variable> {
        variables::table_of(self.kind, &self.defaults, self.n_states)
    }

    /// Which API this instance was made through.
    pub fn api(&self) -> Api {
        self.api
    }

    /// The first derivatives of the inputs, as set.
    pub fn input_rates(&self) -> &[f64] {
        &self.rates
    }

    /// The current inputs.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Number of continuous states (model exchange).
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    fn running(&mut self) -> &mut Engine {
        self.stepper
            .as_mut()
            .expect("event and continuous-time mode have a model")
    }

    /// fmi2EnterEventMode, fmi2EnterContinuousTimeMode.
    pub fn enter(&mut self, phase: Phase) {
        self.phase = phase;
    }

    /// fmi2SetTime (model exchange): the model has no time events, so any
    /// finite time is accepted (the importer may also step back, e.g. to
    /// retry an integration step).
    pub fn set_time(&mut self, t: f64) -> Result<(), FmiError> {
        if !t.is_finite() {
            return Err(FmiError::error(format!("fmi2SetTime: time must be finite, got {t}")));
        }
        self.running().set_time(t);
        self.cache = None;
        Ok(())
    }

    /// fmi2SetContinuousStates: all values checked before any is taken.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2SetContinuousStates";
        if x.len() != self.n_states {
            return Err(FmiError::error(format!(
                "{F}: nx = {} but this FMU has {} continuous states",
                x.len(),
                self.n_states
            )));
        }
        if let Some(k) = first_non_finite(x) {
            let name = self
                .table
                .iter()
                .find(|v| v.state == Some(k))
                .map(|v| v.name.clone())
                .unwrap_or_default();
            return Err(FmiError::error(format!("{F}: {name} = {}: must be finite", x[k])));
        }
        let e = self.stepper.as_mut().expect("continuous-time mode has a model");
        e.dynamics.set_states(&self.inputs, x);
        self.cache = None;
        Ok(())
    }

    /// fmi2GetContinuousStates.
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2GetContinuousStates";
        self.check_nx(F, x.len())?;
        x.copy_from_slice(&self.state_vector(F)?);
        Ok(())
    }

    /// fmi2GetDerivatives.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2GetDerivatives";
        self.check_nx(F, dx.len())?;
        let inputs = &self.inputs;
        match (&mut self.stepper, self.phase) {
            (Some(e), p) if p != Phase::Initialization && e.dynamics.n_states() == dx.len() => {
                e.dynamics.derivatives(inputs, dx);
            }
            _ => dx.copy_from_slice(&self.derivative_vector(F)?),
        }
        if let Some(k) = first_non_finite(dx) {
            let vr = self
                .table
                .iter()
                .find(|v| v.derivative == Some(k))
                .map(|v| v.vr)
                .unwrap_or(0);
            return Err(self.overflow(F, vr, dx[k]));
        }
        Ok(())
    }

    /// fmi2GetNominalsOfContinuousStates: the scale of each state (the
    /// static response to a unit input, or the steady amplitude of the
    /// internal excitation, whichever is larger; docs/fmus.md §5).
    pub fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        self.check_nx(F, x.len())?;
        if self.phase == Phase::Instantiated {
            let fresh = self.fresh_stepper(F)?;
            if fresh.dynamics.n_states() == x.len() {
                fresh.dynamics.nominals(x);
            } else {
                x.fill(1.0);
            }
            return Ok(());
        }
        let n = x.len();
        let e = self.current(F)?;
        if e.dynamics.n_states() != n {
            x.fill(1.0);
        } else {
            e.dynamics.nominals(x);
        }
        Ok(())
    }

    fn check_nx(&self, function: &str, nx: usize) -> Result<(), FmiError> {
        if nx != self.n_states {
            return Err(FmiError::error(format!(
                "{function}: nx = {nx} but this FMU has {} continuous states",
                self.n_states
            )));
        }
        Ok(())
    }

    /// fmi2SetRealInputDerivatives: first derivatives of Real inputs, used
    /// over the following steps (first-order hold) until set again. Higher
    /// orders are refused: the components interpolate linearly.
    pub fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2SetRealInputDerivatives";
        if !self.kind.can_interpolate_inputs() {
            return Err(FmiError::error(format!(
                "{F}: inputs are held constant over a step (canInterpolateInputs=\"false\")"
            )));
        }
        for ((vr, order), x) in vrs.iter().zip(orders).zip(values) {
            let v = self.var(F, *vr, Kind::Real)?;
            if v.causality != Causality::Input {
                return Err(FmiError::error(format!("{F}: {} is not an input", v.name)));
            }
            if *order != 1 {
                return Err(FmiError::error(format!(
                    "{F}: derivative of order {order} of {}: this FMU interpolates its inputs linearly and takes \
                     first derivatives only",
                    v.name
                )));
            }
            if !x.is_finite() {
                return Err(FmiError::error(format!(
                    "{F}: derivative of {} = {x}: must be finite",
                    v.name
                )));
            }
        }
        for (vr, x) in vrs.iter().zip(values) {
            if let Slot::Input(k) = self.table[*vr as usize].slot {
                self.rates[k] = *x;
            }
        }
        self.cache = None;
        Ok(())
    }
}

/// How many lists of outputs an instance remembers ([`Instance::read_plans`]).
const READ_PLANS: usize = 32;

/// Room in the outputs' buffer: a power of two no model's outputs exceed.
const Y_CAP: usize = 128;
const _: () = assert!(
    Y_CAP.is_power_of_two()
        && isolator_model::dynamics::layout::SYS_OUTPUTS <= Y_CAP
        && isolator_model::dynamics::layout::MOUNT_OUTPUTS <= Y_CAP
        && isolator_model::dynamics::layout::SOURCE_OUTPUTS <= Y_CAP
        && isolator_model::dynamics::layout::PLATE_OUTPUTS <= Y_CAP
);

/// See [`Instance::read_plans`].
#[derive(Debug, Clone)]
struct ReadPlan {
    vrs: Vec<u32>,
    outputs: Vec<u32>,
    /// The first output, if they are consecutive outputs.
    run: Option<usize>,
    all: bool,
}

/// The index of the first NaN or infinity in `x`. The common case, all
/// finite, is one branch-free pass: `0 v` is ±0 for a finite v and NaN
/// otherwise, summed in four lanes the compiler vectorises (a search that
/// stops at the first bad value cannot be, and took a tenth of a model-
/// exchange right-hand side).
fn first_non_finite(x: &[f64]) -> Option<usize> {
    let mut acc = [0.0f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            acc[k] += c[k] * 0.0;
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|v| v * 0.0).sum();
    if acc.iter().sum::<f64>() + tail == 0.0 {
        return None;
    }
    x.iter().position(|v| !v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::assembly_error;
    use isolator_model::Error;

    #[test]
    fn first_non_finite_finds_every_bad_value_at_every_place() {
        for n in 0..11 {
            let x: Vec<f64> = (0..n).map(|k| [1e308, -3.5, 0.0, 5e-324][k % 4]).collect();
            assert_eq!(super::first_non_finite(&x), None, "length {n}");
            for at in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut y = x.clone();
                    y[at] = bad;
                    if at + 1 < n {
                        y[n - 1] = f64::NAN;
                    }
                    assert_eq!(super::first_non_finite(&y), Some(at), "length {n}, {bad} at {at}");
                }
            }
        }
    }

    #[test]
    fn assembly_errors_name_the_parameter_or_none() {
        let e = assembly_error(
            "fmi2ExitInitializationMode",
            &Error::field("limbs.stiffness[2]", "must be > 0"),
        );
        assert_eq!(
            e.message,
            "fmi2ExitInitializationMode: parameter limb[3].k: must be > 0"
        );
        let e = assembly_error(
            "fmi2ExitInitializationMode",
            &Error::field("", "repeated or defective poles"),
        );
        assert_eq!(e.message, "fmi2ExitInitializationMode: repeated or defective poles");
    }
}

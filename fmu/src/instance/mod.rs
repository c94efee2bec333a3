//! One FMU instance: the FMI 2.0 and FMI 3.0 co-simulation and
//! model-exchange state machines, parameters, inputs and the model, as
//! safe methods returning `Result`, split by job (this file: the phases and
//! their masks, the instance and its instantiation; `lifecycle`,
//! `get_set`, `cosim`, `exchange`, `states`, `logger`, `words`). The
//! `extern "C"` shims (`ffi2.rs`, `ffi3.rs`) only check pointers, catch
//! panics (through `boundary`) and map the result to a status.

use crate::engine::{Engine, EngineState};
use crate::fmi2::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::variables::{self, Causality, Kind, ModelKind, Params, Range, Slot, Variability, Variable};
use isolator_model::{Error, IsolatorConfig};
use std::sync::Arc;

// The phases' masks, the logger, and the instance's jobs, one file each.
mod cosim;
mod exchange;
mod get_set;
mod lifecycle;
mod logger;
mod states;
mod words;

pub use logger::{LOG_CATEGORIES, Logger};
pub use words::Call;

/// Which standard an instance speaks: the FMI 2.0 or the FMI 3.0 API of
/// the same binary (FMI 3.0 names rows as array elements, `limb.k[3]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Api {
    /// fmi2* functions.
    Fmi2,
    /// fmi3* functions.
    Fmi3,
}

impl Api {
    /// What this API calls the token that names the FMU at instantiation.
    pub fn token_name(self) -> &'static str {
        match self {
            Api::Fmi2 => "GUID",
            Api::Fmi3 => "instantiationToken",
        }
    }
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
    /// The model of `defaults` (built once, at instantiation): assembled
    /// again only for parameters that differ from them.
    model: Arc<isolator_model::Model>,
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

/// The instance name used where the importer gives none (a NULL
/// `instanceName`, which the standard does not allow).
pub const UNNAMED: &str = "unnamed";

/// What one of the four FMUs is for a configuration: its default
/// parameters, state count, variable table and GUID (FMI 3.0: the
/// instantiation token), and the warnings its static state gives.
struct Identity {
    kind: ModelKind,
    defaults: Params,
    /// The model of the defaults, stepped as long as they are the parameters.
    model: Arc<isolator_model::Model>,
    n_states: usize,
    warnings: Option<String>,
    table: Arc<Vec<Variable>>,
    guid: String,
}

impl Identity {
    /// The FMU `kind` of `config` for `api`.
    fn of(
        (api, interface): (Api, Interface),
        kind: ModelKind,
        describer: &mut variables::Describer,
    ) -> Result<Identity, FmiError> {
        let unusable = |e: Error| {
            FmiError::error(format!(
                "{}: the FMU's resources/config.toml cannot be used: {e}",
                api.name(Call::Instantiate, interface)
            ))
        };
        let variables::Description {
            defaults,
            model,
            n_states,
            rows,
            warnings,
            ..
        } = describer.describe(kind).map_err(unusable)?;
        let table = Arc::new(match api {
            Api::Fmi2 => rows,
            Api::Fmi3 => fmu_schema::fmi3::element_table(&rows),
        });
        let guid = guid_of(kind, &table);
        Ok(Identity {
            kind,
            defaults,
            model,
            n_states,
            warnings,
            table,
            guid,
        })
    }
}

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
        let who = Identity::of((api, interface), kind, &mut variables::Describer::new(config, excited))?;
        if guid != who.guid {
            return Err(FmiError::error(format!(
                "{}: Wrong {} {guid}: this FMU ({}) has {}",
                api.name(Call::Instantiate, interface),
                api.token_name(),
                kind.identifier(),
                who.guid
            )));
        }
        Ok(Self::from_identity(api, interface, who, name, logger))
    }

    /// A fresh instance of whichever of the four FMUs `guid` names for
    /// this configuration: one binary serves MultiDimIsolator and its three
    /// components, and the GUID (FMI 3.0: the instantiation token) the
    /// importer read from the model description says which one it is. An
    /// error if it names none of them (or the configuration cannot be the
    /// whole system).
    pub fn for_guid(
        api: Api,
        interface: Interface,
        name: &str,
        guid: &str,
        (config, excited): (&IsolatorConfig, bool),
        logger: Logger,
    ) -> Result<Self, FmiError> {
        let mut own = Vec::with_capacity(ModelKind::ALL.len());
        // one model per distinct set of defaults, however many kinds are tried
        let mut describer = variables::Describer::new(config, excited);
        for kind in ModelKind::ALL {
            match Identity::of((api, interface), kind, &mut describer) {
                Ok(who) if who.guid == guid => return Ok(Self::from_identity(api, interface, who, name, logger)),
                Ok(who) => own.push(format!("{} {}", kind.identifier(), who.guid)),
                // the whole system's errors are the configuration's own
                Err(e) if kind == ModelKind::MultiDimIsolator => return Err(e),
                Err(_) => {}
            }
        }
        Err(FmiError::error(format!(
            "{}: Wrong {} {guid}: for this configuration the FMUs of this binary have {}",
            api.name(Call::Instantiate, interface),
            api.token_name(),
            own.join(", ")
        )))
    }

    /// The instance of `who`, instantiated.
    fn from_identity(api: Api, interface: Interface, who: Identity, name: &str, logger: Logger) -> Self {
        let Identity {
            kind,
            defaults,
            model,
            n_states,
            warnings,
            table,
            ..
        } = who;
        let id = kind.identifier();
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
            model,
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
            &format!(
                "{}: {id} instance \"{name}\" ({interface:?})",
                inst.says(Call::Instantiate)
            ),
        );
        for w in warnings.iter().flat_map(|w| w.lines()) {
            inst.logger.log(
                fmi2Status::Warning,
                "logStatusWarning",
                &format!("{}: {w}", inst.says(Call::Instantiate)),
            );
        }
        inst
    }

    /// The name this instance's API gives `call` (docs/fmus.md §6).
    pub fn says(&self, call: Call) -> &'static str {
        self.api.name(call, self.interface)
    }

    /// Checks that `function` may be called in the current phase.
    pub fn allowed(&self, function: &str, mask: u32) -> Result<(), FmiError> {
        if self.phase == Phase::Fatal {
            return Err(FmiError {
                status: fmi2Status::Fatal,
                message: format!(
                    "{function}: the instance had a fatal error; only {} is allowed",
                    self.says(Call::FreeInstance)
                ),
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

    /// Time of the last completed step.
    pub fn time(&self) -> f64 {
        self.stepper.as_ref().map(|s| s.time()).unwrap_or(self.start)
    }

    /// Whether the stop time was reached.
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// The variable table.
    pub fn table(&self) -> &[Variable] {
        &self.table
    }

    /// Which FMU this is.
    pub fn kind(&self) -> ModelKind {
        self.kind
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
        && isolator_model::dynamics::layout::FOUNDATION_OUTPUTS <= Y_CAP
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

/// A fresh instance of `kind` for `cfg`, as an importer's instantiate
/// makes it (no logger callback), with its variable table and GUID: the
/// unit tests' one way to make one.
#[cfg(test)]
pub(crate) fn test_instance(kind: ModelKind, cfg: &IsolatorConfig) -> (Instance, Vec<Variable>, String) {
    let table = variables::describe(kind, cfg, false).expect("a valid description").rows;
    let guid = guid_of(kind, &table);
    let logger = Logger::new(None, std::ptr::null_mut(), "t", false);
    let i = Instance::new(kind, "t", &guid, cfg, logger).expect("instantiates");
    (i, table, guid)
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

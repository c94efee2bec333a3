//! One FMU instance: the FMI 2.0 co-simulation state machine, parameters,
//! inputs and the exact stepper, as safe methods returning `Result`. The
//! `extern "C"` layer (`ffi.rs`) only checks pointers, catches panics and
//! maps the result to `fmi2Status`.

use crate::engine::{Cached, Engine, EngineState};
use crate::fmi2::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use crate::variables::{self, Causality, Kind, ModelKind, Out, Params, Range, Slot, Variable};
use isolator_model::{Error, IsolatorConfig};
use std::ffi::CString;
use std::sync::Arc;

/// States of the co-simulation state machine (FMI 2.0 §4.2.4).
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
    pub const DEBUG_LOGGING: u32 = of(&[
        Instantiated,
        Initialization,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ]);
    /// SetupExperiment, EnterInitializationMode.
    pub const INSTANTIATED: u32 = of(&[Instantiated]);
    /// ExitInitializationMode.
    pub const INITIALIZATION: u32 = of(&[Initialization]);
    /// Terminate.
    pub const TERMINATE: u32 = of(&[StepComplete, StepFailed]);
    /// Reset, the FMU-state functions.
    pub const ANY_LIVE: u32 = of(&[
        Instantiated,
        Initialization,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ]);
    /// Get*.
    pub const GET: u32 = of(&[Initialization, StepComplete, StepFailed, Terminated, Error]);
    /// Set*.
    pub const SET: u32 = of(&[Instantiated, Initialization, StepComplete]);
    /// DoStep.
    pub const DO_STEP: u32 = of(&[StepComplete]);
    /// Get*Status.
    pub const STATUS: u32 = of(&[StepComplete, StepFailed, Terminated]);
    /// GetDirectionalDerivative.
    pub const DERIVATIVES: u32 = of(&[Initialization, StepComplete, StepFailed, Terminated, Error]);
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

/// Log categories, as declared in modelDescription.xml.
pub const LOG_CATEGORIES: [(&str, &str); 6] = [
    (
        "logEvents",
        "lifecycle events: instantiation, initialization, model assembly, termination",
    ),
    ("logStatusWarning", "messages with status fmi2Warning"),
    ("logStatusDiscard", "messages with status fmi2Discard"),
    ("logStatusError", "messages with status fmi2Error"),
    ("logStatusFatal", "messages with status fmi2Fatal"),
    ("logAll", "all messages"),
];

/// The importer's logger callback and its environment.
pub struct Logger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
}

// The environment pointer is the importer's; it is only handed back to the
// importer's own callback, from whatever thread the importer calls us on.
unsafe impl Send for Logger {}

impl Logger {
    /// Wraps the importer's callback (which may be absent).
    pub fn new(callback: fmi2CallbackLogger, env: fmi2ComponentEnvironment, name: &str, on: bool) -> Self {
        Logger {
            callback,
            env,
            name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
            enabled: [on; LOG_CATEGORIES.len()],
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
        let Some(cb) = self.callback else { return };
        let k = LOG_CATEGORIES.iter().position(|(n, _)| *n == category).unwrap_or(0);
        let all = self.enabled[LOG_CATEGORIES.len() - 1];
        if !(status >= fmi2Status::Error || self.enabled[k] || all) {
            return;
        }
        let cat = CString::new(category).unwrap_or_default();
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer gave us this callback for this purpose; every
        // string is NUL-terminated and outlives the call; the format is "%s"
        // with exactly one string argument.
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
    table: Arc<Vec<Variable>>,
    defaults: Params,
    params: Params,
    inputs: Vec<f64>,
    rates: Vec<f64>,
    start: f64,
    stop: Option<f64>,
    terminated: bool,
    assembled: Option<Assembled>,
    stepper: Option<Engine>,
    cache: Option<Cached>,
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
    let reason = variables::reason_in_fmu_names(&e.reason);
    if e.path.is_empty() {
        FmiError::error(format!("{function}: {reason}"))
    } else {
        FmiError::error(format!(
            "{function}: parameter {}: {reason}",
            variables::variable_for_path(&e.path)
        ))
    }
}

/// GUID of the FMU `kind` with this table: a hash of the variable table.
pub fn guid_of(kind: ModelKind, table: &[Variable]) -> String {
    crate::guid::guid(kind.identifier(), table)
}

/// The default parameters of FMU `kind` built from `config`: the
/// components take the config's values too, with the joint masses made
/// explicit for the plate (its own parameters, not the source's preload).
pub fn defaults_of(kind: ModelKind, config: &IsolatorConfig) -> Result<Params, Error> {
    let mut p = Params::from_config(config)?;
    if kind == ModelKind::PlateFoundation {
        if p.rigid {
            return Err(Error::field(
                "foundation.kind",
                "the PlateFoundation FMU needs kind = \"clamped-plate\"",
            ));
        }
        p.static_joint_masses = false;
    }
    Ok(p)
}

impl Instance {
    /// A fresh instance of FMU `kind` with the defaults of `config` (the
    /// one in the FMU's resources); fails if `guid` is not this FMU's.
    pub fn new(
        kind: ModelKind,
        name: &str,
        guid: &str,
        config: &IsolatorConfig,
        logger: Logger,
    ) -> Result<Self, FmiError> {
        let id = kind.identifier();
        let defaults = defaults_of(kind, config).map_err(|e| {
            FmiError::error(format!(
                "fmi2Instantiate: the FMU's resources/config.toml cannot be used: {e}"
            ))
        })?;
        let table = Arc::new(variables::table_of(kind, &defaults));
        let own = guid_of(kind, &table);
        if guid != own {
            return Err(FmiError::error(format!(
                "fmi2Instantiate: Wrong GUID {guid}: this FMU ({id}) has {own}"
            )));
        }
        let inst = Instance {
            name: name.to_string(),
            logger,
            phase: Phase::Instantiated,
            kind,
            table,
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
            states: Vec::new(),
        };
        inst.logger.log(
            fmi2Status::OK,
            "logEvents",
            &format!("fmi2Instantiate: {id} instance \"{name}\""),
        );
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
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(FmiError::error(format!(
                    "fmi2SetupExperiment: stopTime must be finite and ≥ startTime ({start}), got {s}"
                )));
            }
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
            let wrap = |e: Error| assembly_error(function, &e);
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

    fn fresh_stepper(&mut self, function: &str) -> Result<Engine, FmiError> {
        let (start, steady) = (self.start, self.params.start_steady);
        let inputs = self.inputs.clone();
        Ok(self.assemble(function)?.restarted(start, &inputs, steady))
    }

    /// fmi2ExitInitializationMode: assembles the model (once) and starts the stepper.
    pub fn exit_initialization(&mut self) -> Result<(), FmiError> {
        let s = self.fresh_stepper("fmi2ExitInitializationMode")?;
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
        self.phase = Phase::StepComplete;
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

    /// The outputs at the current time, cached until the next step or set;
    /// the energies are computed only when one is asked for.
    fn outputs(&mut self, function: &str, energies: bool) -> Result<Cached, FmiError> {
        match self.cache {
            Some(Cached::Isolator(_, false)) if energies => {}
            Some(c) => return Ok(c),
            None => {}
        }
        let o = match (&mut self.stepper, self.phase) {
            (Some(s), p) if p != Phase::Initialization => s.outputs(&self.inputs, energies),
            _ => {
                // initialization mode: the initial values of the outputs
                if self.phase != Phase::Initialization {
                    return Err(FmiError::error(format!(
                        "{function}: the outputs are not available: the model was never assembled"
                    )));
                }
                let inputs = self.inputs.clone();
                self.fresh_stepper(function)?.outputs(&inputs, energies)
            }
        };
        self.cache = Some(o);
        Ok(o)
    }

    /// fmi2GetReal.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2GetReal";
        let energies = vrs.iter().any(|vr| {
            matches!(
                self.table.get(*vr as usize).map(|v| v.slot),
                Some(Slot::Output(Out::EnergyIn | Out::EnergyOut | Out::EnergyDiss))
            )
        });
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let slot = self.var(F, *vr, Kind::Real)?.slot;
            *out = match slot {
                Slot::Input(k) => self.inputs[k],
                Slot::Param(p) => self.params.real(p),
                Slot::Output(o) => {
                    let x = self.outputs(F, energies)?.value(o);
                    if !x.is_finite() {
                        return Err(self.overflow(F, *vr, x));
                    }
                    x
                }
            };
        }
        Ok(())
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
            *out = self.params.integer(p);
        }
        Ok(())
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmiError> {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let Slot::Param(p) = self.var("fmi2GetBoolean", *vr, Kind::Boolean)?.slot else {
                unreachable!("Boolean variables are parameters")
            };
            *out = self.params.boolean(p);
        }
        Ok(())
    }

    fn settable(&self, function: &str, v: &Variable) -> Result<(), FmiError> {
        match (v.causality, self.phase) {
            (Causality::Output, _) => Err(FmiError::error(format!(
                "{function}: {} is an output and cannot be set",
                v.name
            ))),
            (Causality::Parameter, Phase::StepComplete) => Err(FmiError::error(format!(
                "{function}: {} is a fixed parameter and cannot be set after initialization",
                v.name
            ))),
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
                (Slot::Param(p), Kind::Real) => Self::check_real(function, v, s.params.real(p))?,
                (Slot::Param(p), Kind::Integer) => Self::check_integer(function, v, s.params.integer(p))?,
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
        for (vr, x) in vrs.iter().zip(values) {
            match self.table[*vr as usize].slot {
                Slot::Input(k) => self.inputs[k] = *x,
                Slot::Param(p) => self.params.set_real(p, *x),
                Slot::Output(_) => unreachable!("checked above"),
            }
        }
        self.cache = None;
        Ok(())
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
                self.params.set_integer(p, *x);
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
                self.params.set_boolean(p, *x);
            }
        }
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
                    stepper.step(rest, &self.inputs, &self.rates);
                }
                self.terminated = true;
                self.phase = Phase::StepFailed;
                let msg = format!("{F}: step from {now} by {h} passes the stop time {stop}; stopped there");
                self.logger.log(fmi2Status::Discard, "logStatusDiscard", &msg);
                return Ok(fmi2Status::Discard);
            }
        }
        stepper.step(h, &self.inputs, &self.rates);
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
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            phase: self.phase,
            params: self.params.clone(),
            inputs: self.inputs.clone(),
            rates: self.rates.clone(),
            start: self.start,
            stop: self.stop,
            terminated: self.terminated,
            stepper: self.stepper.as_ref().map(|s| s.state()),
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
    /// (exact: accelerations of the source and the plate's joints, the
    /// mount's force rates `k ė + c ë`).
    pub fn get_output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Result<(), FmiError> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        let max = self.kind.max_output_derivative_order() as i32;
        if max == 0 {
            return Err(FmiError::error(format!(
                "{F}: not provided (maxOutputDerivativeOrder=\"0\")"
            )));
        }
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
        let derivatives = match (&self.stepper, self.phase) {
            (Some(e), p) if p != Phase::Initialization => e.output_derivatives(&self.inputs, &self.rates),
            _ => {
                if self.phase != Phase::Initialization {
                    return Err(FmiError::error(format!(
                        "{F}: the outputs are not available: the model was never assembled"
                    )));
                }
                let (inputs, rates) = (self.inputs.clone(), self.rates.clone());
                self.fresh_stepper(F)?.output_derivatives(&inputs, &rates)
            }
        };
        let d = derivatives.ok_or_else(|| FmiError::error(format!("{F}: not provided by this model")))?;
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            if let Slot::Output(o) = self.table[*vr as usize].slot {
                *out = d.value(o);
            }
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

#[cfg(test)]
mod tests {
    use super::assembly_error;
    use isolator_model::Error;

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

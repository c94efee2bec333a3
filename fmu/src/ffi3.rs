//! The 75 FMI 3.0 functions, exported from the same cdylib as the FMI 2.0
//! ones, over the same [`Instance`]. An FMI 3.0 handle points to an
//! [`Instance3`]: the instance (whose rows are named as FMI 3.0 array
//! elements) and the FMI 3.0 variables ([`fmu_schema::fmi3`]), through which
//! every value reference is expanded to its rows in serialization order.
//! The shim is the FMI 2.0 one's sibling over [`crate::boundary`]: null
//! checks → `catch_unwind` → "is this call legal now" → a safe method →
//! the status; no panic crosses the C boundary. FMI 3.0's status values are FMI 2.0's.

#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::boundary::{Host, cstr, guarded, load_config, ok, slice, slice_mut};
use crate::fmi2::fmi2Status;
use crate::fmi3::*;
use crate::instance::{Api, FmiError, Instance, Interface, Logger, Phase, UNNAMED, guid_of, mask};
use crate::variables::{Kind, Slot};
use fmu_schema::fmi3::{Role, Table3, Var3, table3};
use std::ffi::c_void;
use std::panic::catch_unwind;

/// An FMI 3.0 instance.
pub(crate) struct Instance3 {
    inst: Instance,
    t3: Table3,
    /// Per FMI 3.0 variable: its rows as FMI 2.0 value references.
    rows32: Vec<Vec<u32>>,
    /// Per FMI 3.0 variable: the input slot of each row (inputs only).
    slots: Vec<Vec<usize>>,
    /// Buffers of the set calls, kept so that a set allocates nothing.
    scratch: Scratch,
    /// fmi3InstantiateCoSimulation's eventModeUsed.
    event_mode_used: bool,
    /// fmi3InstantiateCoSimulation's earlyReturnAllowed.
    early_return_allowed: bool,
}

/// Buffers reused by fmi3SetFloat64.
#[derive(Default)]
struct Scratch {
    rows: Vec<u32>,
    values: Vec<f64>,
    rate_rows: Vec<u32>,
    rate_values: Vec<f64>,
    orders: Vec<i32>,
}

impl Host for Instance3 {
    fn instance(&mut self) -> &mut Instance {
        &mut self.inst
    }
}

/// FMI 3.0's phase masks where they differ from FMI 2.0's.
mod mask3 {
    use super::mask::{self, of};
    use crate::instance::Phase::*;
    /// fmi3Get*: FMI 3.0 allows it after instantiation too (start values).
    pub const GET: u32 = mask::GET | of(&[Instantiated]);
    /// fmi3GetContinuousStateDerivatives, fmi3GetNominalsOfContinuousStates:
    /// initialization mode too.
    pub const DERIVATIVES_ME: u32 = mask::DERIVATIVES_ME | of(&[Initialization]);
    /// Nominals.
    pub const NOMINALS: u32 = mask::NOMINALS | of(&[Initialization]);
    /// fmi3EnterEventMode in co-simulation (with eventModeUsed).
    pub const ENTER_EVENT_CS: u32 = of(&[StepComplete]);
    /// fmi3EnterStepMode.
    pub const ENTER_STEP: u32 = of(&[EventMode]);
}

fn status(s: fmi2Status) -> fmi3Status {
    s as fmi3Status
}

/// Runs `f` on the FMI 3.0 instance behind `c`.
fn with3(
    c: fmi3Instance,
    function: &str,
    allowed: u32,
    f: impl FnOnce(&mut Instance3) -> Result<fmi2Status, FmiError>,
) -> fmi3Status {
    status(guarded::<Instance3>(c, function, allowed, f))
}

/// [`with3`] for one interface: a clear error naming it for the other.
fn with3_on(
    c: fmi3Instance,
    function: &str,
    interface: Interface,
    allowed: u32,
    f: impl FnOnce(&mut Instance3) -> Result<fmi2Status, FmiError>,
) -> fmi3Status {
    with3(c, function, u32::MAX, |w| {
        if w.inst.interface() != interface {
            let (want, have) = match interface {
                Interface::ModelExchange => ("model-exchange", "co-simulation"),
                Interface::CoSimulation => ("co-simulation", "model exchange"),
            };
            return Err(FmiError::error(format!(
                "{function}: a {want} function; this instance is for {have}"
            )));
        }
        w.inst.allowed(function, allowed)?;
        f(w)
    })
}

impl Instance3 {
    fn new(inst: Instance, t3: Table3, (event_mode_used, early_return_allowed): (bool, bool)) -> Self {
        let rows32 = t3
            .vars
            .iter()
            .map(|v| v.rows.iter().map(|r| *r as u32).collect())
            .collect();
        let slots = t3
            .vars
            .iter()
            .map(|v| {
                v.rows
                    .iter()
                    .map(|r| match inst.table()[*r].slot {
                        Slot::Input(k) => k,
                        _ => usize::MAX,
                    })
                    .collect()
            })
            .collect();
        Instance3 {
            inst,
            t3,
            rows32,
            slots,
            event_mode_used,
            early_return_allowed,
            scratch: Scratch::default(),
        }
    }

    fn var(&self, function: &str, vr: u32) -> Result<&Var3, FmiError> {
        self.t3
            .vars
            .get(vr as usize)
            .ok_or_else(|| FmiError::error(format!("{function}: unknown value reference {vr}")))
    }

    fn kind_of(&self, v: &Var3) -> Kind {
        match v.role {
            Role::Rows => self.inst.table()[v.rows[0]].kind,
            Role::Time | Role::InputRates => Kind::Real,
        }
    }

    /// Checks that every variable of `vrs` exists and is of type `kind`,
    /// and that they have `n_values` values in all.
    fn check(&self, function: &str, vrs: &[u32], kind: Kind, n_values: usize) -> Result<(), FmiError> {
        let mut total = 0;
        for vr in vrs {
            let v = self.var(function, *vr)?;
            let k = self.kind_of(v);
            if k != kind {
                return Err(FmiError::error(format!(
                    "{function}: value reference {vr} is {} of type {}, not {}",
                    v.name,
                    fmu_schema::fmi3::type_name(k),
                    fmu_schema::fmi3::type_name(kind)
                )));
            }
            total += v.len();
        }
        if total != n_values {
            return Err(FmiError::error(format!(
                "{function}: nValues = {n_values}, but these {} variables have {total} values",
                vrs.len()
            )));
        }
        Ok(())
    }

    /// The rows (FMI 2.0 value references) of `vrs`, in serialization order.
    fn rows_of(&self, function: &str, vrs: &[u32]) -> Result<Vec<u32>, FmiError> {
        let mut rows = Vec::new();
        for vr in vrs {
            let v = self.var(function, *vr)?;
            if v.role != Role::Rows {
                return Err(FmiError::error(format!("{function}: {} cannot be used here", v.name)));
            }
            rows.extend(&self.rows32[*vr as usize]);
        }
        Ok(rows)
    }

    /// fmi3GetFloat64, variable by variable into `values` (no allocation).
    fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        const F: &str = "fmi3GetFloat64";
        self.check(F, vrs, Kind::Real, values.len())?;
        let mut pos = 0;
        for vr in vrs {
            let k = *vr as usize;
            let n = self.t3.vars[k].len();
            let out = &mut values[pos..pos + n];
            match self.t3.vars[k].role {
                Role::Time => out[0] = self.inst.time(),
                Role::Rows => self.inst.get_real(&self.rows32[k], out)?,
                Role::InputRates => {
                    for (o, slot) in out.iter_mut().zip(&self.slots[k]) {
                        *o = self.inst.input_rates()[*slot];
                    }
                }
            }
            pos += n;
        }
        Ok(())
    }

    /// fmi3SetFloat64: every value checked before any is stored (the
    /// rows in one call of the instance, then the input derivatives).
    fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        const F: &str = "fmi3SetFloat64";
        self.check(F, vrs, Kind::Real, values.len())?;
        let s = &mut self.scratch;
        s.rows.clear();
        s.values.clear();
        s.rate_rows.clear();
        s.rate_values.clear();
        let mut pos = 0;
        for vr in vrs {
            let k = *vr as usize;
            let v = &self.t3.vars[k];
            let x = &values[pos..pos + v.len()];
            match v.role {
                Role::Time => {
                    return Err(FmiError::error(format!(
                        "{F}: time is the independent variable: it is set by fmi3EnterInitializationMode, fmi3DoStep \
                         or fmi3SetTime"
                    )));
                }
                Role::Rows => {
                    s.rows.extend(&self.rows32[k]);
                    s.values.extend(x);
                }
                Role::InputRates => {
                    if let Some((e, bad)) = x.iter().enumerate().find(|(_, d)| !d.is_finite()) {
                        return Err(FmiError::error(format!(
                            "{F}: {} = {bad}: must be finite",
                            fmu_schema::fmi3::element_name(v, e)
                        )));
                    }
                    s.rate_rows.extend(&self.rows32[k]);
                    s.rate_values.extend(x);
                }
            }
            pos += v.len();
        }
        self.inst.set_real(&s.rows, &s.values)?;
        if !s.rate_rows.is_empty() {
            s.orders.resize(s.rate_rows.len(), 1);
            self.inst
                .set_input_derivatives(&s.rate_rows, &s.orders[..s.rate_rows.len()], &s.rate_values)?;
        }
        Ok(())
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> fmi3String {
    c"3.0".as_ptr()
}

/// The common part of the instantiate functions.
unsafe fn instantiate(
    function: &'static str,
    interface: Interface,
    (instanceName, instantiationToken, resourcePath): (fmi3String, fmi3String, fmi3String),
    loggingOn: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    (event_mode_used, early_return_allowed): (bool, bool),
) -> fmi3Instance {
    unsafe {
        let r = catch_unwind(|| {
            let name = cstr(instanceName).unwrap_or_else(|| UNNAMED.into());
            let logger = Logger::new3(logMessage, env, &name, loggingOn != 0);
            let shown = logger.all_on();
            let fail = |msg: String| {
                shown.log(fmi2Status::Error, "logStatusError", &msg);
                std::ptr::null_mut::<c_void>()
            };
            let Some(token) = cstr(instantiationToken) else {
                return fail(format!("{function}: instantiationToken is NULL"));
            };
            let cfg = match load_config(Api::Fmi3, cstr(resourcePath).as_deref()) {
                Ok(c) => c,
                Err(e) => return fail(format!("{function}: {e}")),
            };
            match Instance::for_guid(Api::Fmi3, interface, &name, &token, (&cfg.0, cfg.1), logger) {
                Ok(inst) => {
                    let t3 = table3(&inst.rows());
                    Box::into_raw(Box::new(Instance3::new(
                        inst,
                        t3,
                        (event_mode_used, early_return_allowed),
                    ))) as fmi3Instance
                }
                Err(e) => fail(e.message),
            }
        });
        r.unwrap_or(std::ptr::null_mut())
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    unsafe {
        instantiate(
            "fmi3InstantiateModelExchange",
            Interface::ModelExchange,
            (instanceName, instantiationToken, resourcePath),
            loggingOn,
            instanceEnvironment,
            logMessage,
            (false, false),
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    _nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    unsafe {
        instantiate(
            "fmi3InstantiateCoSimulation",
            Interface::CoSimulation,
            (instanceName, instantiationToken, resourcePath),
            loggingOn,
            instanceEnvironment,
            logMessage,
            (eventModeUsed != 0, earlyReturnAllowed != 0),
        )
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let _ = catch_unwind(|| {
        let logger = Logger::new3(logMessage, instanceEnvironment, UNNAMED, true);
        logger.log(
            fmi2Status::Error,
            "logStatusError",
            "fmi3InstantiateScheduledExecution: this FMU supports model exchange and co-simulation, not scheduled \
             execution",
        );
    });
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
    unsafe {
        if c.is_null() {
            return;
        }
        let _ = catch_unwind(|| drop(Box::from_raw(c as *mut Instance3)));
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SetDebugLogging";
        with3(c, F, mask::DEBUG_LOGGING, |w| {
            let cats = slice(categories, nCategories, F, "categories")?;
            let mut names = Vec::with_capacity(cats.len());
            for p in cats {
                names.push(cstr(*p).ok_or_else(|| FmiError::error(format!("{F}: a category is NULL")))?);
            }
            w.inst.logger.set("fmi3SetDebugLogging", loggingOn != 0, &names).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3EnterInitializationMode(
    c: fmi3Instance,
    _toleranceDefined: fmi3Boolean,
    _tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    with3(c, "fmi3EnterInitializationMode", mask::INSTANTIATED, |w| {
        w.inst
            .setup_experiment(startTime, (stopTimeDefined != 0).then_some(stopTime))?;
        w.inst.enter_initialization();
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
    with3(c, "fmi3ExitInitializationMode", mask::INITIALIZATION, |w| {
        w.inst.exit_initialization()?;
        if w.inst.interface() == Interface::CoSimulation && w.event_mode_used {
            w.inst.enter(Phase::EventMode);
        }
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
    const F: &str = "fmi3EnterEventMode";
    with3(c, F, u32::MAX, |w| {
        let allowed = match w.inst.interface() {
            Interface::ModelExchange => mask::ENTER_EVENT,
            Interface::CoSimulation if w.event_mode_used => mask3::ENTER_EVENT_CS,
            Interface::CoSimulation => {
                return Err(FmiError::error(format!(
                    "{F}: this co-simulation instance was instantiated with eventModeUsed = false"
                )));
            }
        };
        w.inst.allowed(F, allowed)?;
        w.inst.enter(Phase::EventMode);
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
    with3(c, "fmi3Terminate", mask::TERMINATE, |w| {
        w.inst.terminate();
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
    with3(c, "fmi3Reset", mask::ANY_LIVE, |w| {
        w.inst.reset();
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetFloat64";
        with3(c, F, mask3::GET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            let out = slice_mut(values, nValues, F, "values")?;
            w.get_float64(vrs, out).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SetFloat64";
        with3(c, F, mask::SET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            let v = slice(values, nValues, F, "values")?;
            w.set_float64(vrs, v).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt32(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetInt32";
        with3(c, F, mask3::GET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            let out = slice_mut(values, nValues, F, "values")?;
            w.check(F, vrs, Kind::Integer, nValues)?;
            let rows = w.rows_of(F, vrs)?;
            w.inst.get_integer(&rows, out).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt32(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SetInt32";
        with3(c, F, mask::SET_DISCRETE, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            let v = slice(values, nValues, F, "values")?;
            w.check(F, vrs, Kind::Integer, nValues)?;
            let rows = w.rows_of(F, vrs)?;
            w.inst.set_integer(&rows, v).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBoolean(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetBoolean";
        with3(c, F, mask3::GET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            let out = slice_mut(values, nValues, F, "values")?;
            w.check(F, vrs, Kind::Boolean, nValues)?;
            let rows = w.rows_of(F, vrs)?;
            let mut b = vec![false; rows.len()];
            w.inst.get_boolean(&rows, &mut b)?;
            for (o, x) in out.iter_mut().zip(b) {
                *o = x as u8;
            }
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBoolean(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SetBoolean";
        with3(c, F, mask::SET_DISCRETE, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            let v = slice(values, nValues, F, "values")?;
            w.check(F, vrs, Kind::Boolean, nValues)?;
            let rows = w.rows_of(F, vrs)?;
            let b: Vec<bool> = v.iter().map(|x| *x != 0).collect();
            w.inst.set_boolean(&rows, &b).map(ok)
        })
    }
}

/// The error for a value reference of a type this FMU has no variables of.
fn no_such_type(w: &Instance3, function: &str, ty: &str, vrs: &[u32]) -> Result<fmi2Status, FmiError> {
    match vrs.first() {
        None => Ok(fmi2Status::OK),
        Some(vr) => {
            let v = w.var(function, *vr)?;
            Err(FmiError::error(format!(
                "{function}: value reference {vr} is {} of type {}; this FMU has no {ty} variables",
                v.name,
                fmu_schema::fmi3::type_name(w.kind_of(v))
            )))
        }
    }
}

/// Get and set functions of the types the FMU has no variables of.
macro_rules! absent_type {
    ($get:ident, $set:ident, $t:ty, $name:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *mut $t,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                const F: &str = stringify!($get);
                with3(c, F, mask3::GET, |w| {
                    let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
                    no_such_type(w, F, $name, vrs)
                })
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *const $t,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                const F: &str = stringify!($set);
                with3(c, F, mask::SET, |w| {
                    let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
                    no_such_type(w, F, $name, vrs)
                })
            }
        }
    };
}

absent_type!(fmi3GetFloat32, fmi3SetFloat32, f32, "Float32");
absent_type!(fmi3GetInt8, fmi3SetInt8, i8, "Int8");
absent_type!(fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8");
absent_type!(fmi3GetInt16, fmi3SetInt16, i16, "Int16");
absent_type!(fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16");
absent_type!(fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32");
absent_type!(fmi3GetInt64, fmi3SetInt64, i64, "Int64");
absent_type!(fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64");
absent_type!(fmi3GetString, fmi3SetString, fmi3String, "String");

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBinary(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *mut usize,
    _values: *mut *const fmi3Byte,
    _nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetBinary";
        with3(c, F, mask3::GET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            no_such_type(w, F, "Binary", vrs)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBinary(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _valueSizes: *const usize,
    _values: *const *const fmi3Byte,
    _nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SetBinary";
        with3(c, F, mask::SET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            no_such_type(w, F, "Binary", vrs)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetClock(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _values: *mut fmi3Boolean,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetClock";
        with3(c, F, mask3::GET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            no_such_type(w, F, "Clock", vrs)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetClock(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    _values: *const fmi3Boolean,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SetClock";
        with3(c, F, mask::SET, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            no_such_type(w, F, "Clock", vrs)
        })
    }
}

/// The error of the clock and configuration functions: this FMU has
/// neither clocks nor structural parameters.
fn unsupported(c: fmi3Instance, function: &str, what: &str) -> fmi3Status {
    with3(c, function, mask::ANY_LIVE, |_| {
        Err(FmiError::error(format!("{function}: this FMU has no {what}")))
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetNumberOfVariableDependencies(
    c: fmi3Instance,
    _valueReference: fmi3ValueReference,
    _nDependencies: *mut usize,
) -> fmi3Status {
    unsupported(
        c,
        "fmi3GetNumberOfVariableDependencies",
        "per-element dependencies (providesPerElementDependencies=\"false\"; the dependencies are in the model \
         structure of modelDescription.xml)",
    )
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVariableDependencies(
    c: fmi3Instance,
    _dependent: fmi3ValueReference,
    _elementIndicesOfDependent: *mut usize,
    _independents: *mut fmi3ValueReference,
    _elementIndicesOfIndependents: *mut usize,
    _dependencyKinds: *mut fmi3DependencyKind,
    _nDependencies: usize,
) -> fmi3Status {
    unsupported(
        c,
        "fmi3GetVariableDependencies",
        "per-element dependencies (providesPerElementDependencies=\"false\"; the dependencies are in the model \
         structure of modelDescription.xml)",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetFMUState";
        with3(c, F, mask::ANY_LIVE, |w| {
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUState is NULL")));
            }
            let snap = w.inst.snapshot();
            if (*state).is_null() {
                *state = w.inst.new_state(snap) as fmi3FMUState;
            } else {
                *w.inst.state_at(*state, F)? = snap;
            }
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    const F: &str = "fmi3SetFMUState";
    with3(c, F, mask::ANY_LIVE, |w| {
        let snap = w.inst.state_at(state, F)?.clone();
        w.inst.restore(&snap).map(ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        with3(c, "fmi3FreeFMUState", mask::ANY_LIVE, |w| {
            if !state.is_null() && !(*state).is_null() {
                w.inst.free_state(*state)?;
                *state = std::ptr::null_mut();
            }
            Ok(fmi2Status::OK)
        })
    }
}

fn token_of(w: &Instance3) -> String {
    guid_of(w.inst.kind(), w.inst.table())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SerializedFMUStateSize";
        with3(c, F, mask::ANY_LIVE, |w| {
            if size.is_null() {
                return Err(FmiError::error(format!("{F}: size is NULL")));
            }
            let token = token_of(w);
            *size = crate::state::serialize(&token, w.inst.state_at(state, F)?).len();
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SerializeFMUState";
        with3(c, F, mask::ANY_LIVE, |w| {
            let token = token_of(w);
            let data = crate::state::serialize(&token, w.inst.state_at(state, F)?);
            if size < data.len() {
                return Err(FmiError::error(format!(
                    "{F}: the buffer has {size} bytes, the state needs {} (fmi3SerializedFMUStateSize)",
                    data.len()
                )));
            }
            let out = slice_mut(bytes, size, F, "serializedState")?;
            out[..data.len()].copy_from_slice(&data);
            out[data.len()..].fill(0);
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3DeserializeFMUState";
        with3(c, F, mask::ANY_LIVE, |w| {
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUState is NULL")));
            }
            let data = slice(bytes, size, F, "serializedState")?;
            let snap =
                crate::state::deserialize(&token_of(w), data).map_err(|e| FmiError::error(format!("{F}: {e}")))?;
            if (*state).is_null() {
                *state = w.inst.new_state(snap) as fmi3FMUState;
            } else {
                *w.inst.state_at(*state, F)? = snap;
            }
            Ok(fmi2Status::OK)
        })
    }
}

/// The arguments of fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative:
/// the unknowns' and knowns' rows, the seed and the sensitivity.
type DerivativeArguments<'a> = (Vec<u32>, Vec<u32>, &'a [f64], &'a mut [f64]);

unsafe fn derivative_arguments<'a>(
    w: &Instance3,
    function: &str,
    (unknowns, n_unknowns, knowns, n_knowns): (*const fmi3ValueReference, usize, *const fmi3ValueReference, usize),
    (seed, n_seed, sensitivity, n_sensitivity): (*const f64, usize, *mut f64, usize),
) -> Result<DerivativeArguments<'a>, FmiError> {
    unsafe {
        let unknown = w.rows_of(function, slice(unknowns, n_unknowns, function, "unknowns")?)?;
        let known = w.rows_of(function, slice(knowns, n_knowns, function, "knowns")?)?;
        let seeds = slice(seed, n_seed, function, "seed")?;
        let out = slice_mut(sensitivity, n_sensitivity, function, "sensitivity")?;
        Ok((unknown, known, seeds, out))
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetDirectionalDerivative";
        with3(c, F, mask::DERIVATIVES, |w| {
            let (unknown, known, seeds, out) = derivative_arguments(
                w,
                F,
                (unknowns, nUnknowns, knowns, nKnowns),
                (seed, nSeed, sensitivity, nSensitivity),
            )?;
            if nSeed != known.len() || nSensitivity != unknown.len() {
                return Err(FmiError::error(format!(
                    "{F}: nSeed = {nSeed} and nSensitivity = {nSensitivity}, but the knowns have {} values and the \
                 unknowns {}",
                    known.len(),
                    unknown.len()
                )));
            }
            let d = w.inst.directional_derivative(&unknown, &known, seeds)?;
            out.copy_from_slice(&d);
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    nUnknowns: usize,
    knowns: *const fmi3ValueReference,
    nKnowns: usize,
    seed: *const fmi3Float64,
    nSeed: usize,
    sensitivity: *mut fmi3Float64,
    nSensitivity: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetAdjointDerivative";
        with3(c, F, mask::DERIVATIVES, |w| {
            let (unknown, known, seeds, out) = derivative_arguments(
                w,
                F,
                (unknowns, nUnknowns, knowns, nKnowns),
                (seed, nSeed, sensitivity, nSensitivity),
            )?;
            if nSeed != unknown.len() || nSensitivity != known.len() {
                return Err(FmiError::error(format!(
                    "{F}: nSeed = {nSeed} and nSensitivity = {nSensitivity}, but the unknowns have {} values and the \
                 knowns {}",
                    unknown.len(),
                    known.len()
                )));
            }
            if let Some(s) = seeds.iter().find(|s| !s.is_finite()) {
                return Err(FmiError::error(format!("{F}: a seed is {s}: must be finite")));
            }
            // vᵀJ, one exact column of J per known
            for (k, o) in known.iter().zip(out.iter_mut()) {
                let column = w.inst.directional_derivative(&unknown, &[*k], &[1.0])?;
                *o = column.iter().zip(seeds).map(|(j, s)| j * s).sum();
            }
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
    unsupported(c, "fmi3EnterConfigurationMode", "structural parameters")
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
    unsupported(c, "fmi3ExitConfigurationMode", "structural parameters")
}

/// The clock functions: the FMU has no clocks.
macro_rules! no_clocks {
    ($($name:ident($($arg:ident: $t:ty),*);)*) => {
        $(
            #[unsafe(no_mangle)]
            pub extern "C" fn $name(c: fmi3Instance, $($arg: $t),*) -> fmi3Status {
                $(let _ = $arg;)*
                unsupported(c, stringify!($name), "clocks")
            }
        )*
    };
}

no_clocks! {
    fmi3GetIntervalDecimal(vrs: *const u32, n: usize, intervals: *mut f64, qualifiers: *mut fmi3IntervalQualifier);
    fmi3GetIntervalFraction(vrs: *const u32, n: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut fmi3IntervalQualifier);
    fmi3GetShiftDecimal(vrs: *const u32, n: usize, shifts: *mut f64);
    fmi3GetShiftFraction(vrs: *const u32, n: usize, counters: *mut u64, resolutions: *mut u64);
    fmi3SetIntervalDecimal(vrs: *const u32, n: usize, intervals: *const f64);
    fmi3SetIntervalFraction(vrs: *const u32, n: usize, counters: *const u64, resolutions: *const u64);
    fmi3SetShiftDecimal(vrs: *const u32, n: usize, shifts: *const f64);
    fmi3SetShiftFraction(vrs: *const u32, n: usize, counters: *const u64, resolutions: *const u64);
    fmi3ActivateModelPartition(clock: u32, time: f64);
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status {
    unsupported(
        c,
        "fmi3EvaluateDiscreteStates",
        "discrete states to evaluate (providesEvaluateDiscreteStates=\"false\")",
    )
}

/// Writes `v` through `p` if the importer gave a place for it.
unsafe fn put<T>(p: *mut T, v: T) {
    unsafe {
        if !p.is_null() {
            *p = v;
        }
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        with3(c, "fmi3UpdateDiscreteStates", mask::EVENT, |w| {
            // no discrete states, no time events; the continuous states'
            // values and nominals change only when a tunable parameter was set
            let changed = w.inst.take_states_changed() as u8;
            put(discreteStatesNeedUpdate, 0);
            put(terminateSimulation, 0);
            put(nominalsOfContinuousStatesChanged, changed);
            put(valuesOfContinuousStatesChanged, changed);
            put(nextEventTimeDefined, 0);
            put(nextEventTime, 0.0);
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
    with3_on(
        c,
        "fmi3EnterContinuousTimeMode",
        Interface::ModelExchange,
        mask::EVENT,
        |w| {
            w.inst.enter(Phase::ContinuousTime);
            Ok(fmi2Status::OK)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    c: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3CompletedIntegratorStep";
        with3_on(c, F, Interface::ModelExchange, mask::CONTINUOUS, |_| {
            if enterEventMode.is_null() || terminateSimulation.is_null() {
                return Err(FmiError::error(format!(
                    "{F}: enterEventMode or terminateSimulation is NULL"
                )));
            }
            *enterEventMode = 0;
            *terminateSimulation = 0;
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3SetTime(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    with3_on(c, "fmi3SetTime", Interface::ModelExchange, mask::SET_TIME, |w| {
        w.inst.set_time(time).map(ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    c: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3SetContinuousStates";
        with3_on(c, F, Interface::ModelExchange, mask::CONTINUOUS, |w| {
            let x = slice(continuousStates, nContinuousStates, F, "continuousStates")?;
            w.inst.set_continuous_states(x).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    c: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetContinuousStateDerivatives";
        with3_on(c, F, Interface::ModelExchange, mask3::DERIVATIVES_ME, |w| {
            let dx = slice_mut(derivatives, nContinuousStates, F, "derivatives")?;
            w.inst.get_derivatives(dx).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetEventIndicators(
    c: fmi3Instance,
    _eventIndicators: *mut fmi3Float64,
    nEventIndicators: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetEventIndicators";
    with3_on(c, F, Interface::ModelExchange, mask::STATES, |_| {
        if nEventIndicators != 0 {
            return Err(FmiError::error(format!(
                "{F}: nEventIndicators = {nEventIndicators} but this FMU has no event indicators"
            )));
        }
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    c: fmi3Instance,
    continuousStates: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetContinuousStates";
        with3_on(c, F, Interface::ModelExchange, mask::STATES, |w| {
            let x = slice_mut(continuousStates, nContinuousStates, F, "continuousStates")?;
            w.inst.get_continuous_states(x).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    c: fmi3Instance,
    nominals: *mut fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetNominalsOfContinuousStates";
        with3_on(c, F, Interface::ModelExchange, mask3::NOMINALS, |w| {
            let x = slice_mut(nominals, nContinuousStates, F, "nominals")?;
            w.inst.get_nominals(x).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: fmi3Instance, nEventIndicators: *mut usize) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetNumberOfEventIndicators";
        with3(c, F, mask::ANY_LIVE, |_| {
            if nEventIndicators.is_null() {
                return Err(FmiError::error(format!("{F}: nEventIndicators is NULL")));
            }
            *nEventIndicators = 0;
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: fmi3Instance, nContinuousStates: *mut usize) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetNumberOfContinuousStates";
        with3(c, F, mask::ANY_LIVE, |w| {
            if nContinuousStates.is_null() {
                return Err(FmiError::error(format!("{F}: nContinuousStates is NULL")));
            }
            *nContinuousStates = w.inst.n_states();
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
    with3_on(
        c,
        "fmi3EnterStepMode",
        Interface::CoSimulation,
        mask3::ENTER_STEP,
        |w| {
            w.inst.enter(Phase::StepComplete);
            Ok(fmi2Status::OK)
        },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    c: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3GetOutputDerivatives";
        with3_on(c, F, Interface::CoSimulation, mask::OUTPUT_DERIVATIVES, |w| {
            let vrs = slice(valueReferences, nValueReferences, F, "valueReferences")?;
            let orders = slice(orders, nValueReferences, F, "orders")?;
            let out = slice_mut(values, nValues, F, "values")?;
            let (mut rows, mut row_orders) = (Vec::new(), Vec::new());
            for (vr, order) in vrs.iter().zip(orders) {
                let r = w.rows_of(F, &[*vr])?;
                row_orders.extend(std::iter::repeat_n(*order, r.len()));
                rows.extend(r);
            }
            if rows.len() != nValues {
                return Err(FmiError::error(format!(
                    "{F}: nValues = {nValues}, but these {} variables have {} values",
                    vrs.len(),
                    rows.len()
                )));
            }
            w.inst.get_output_derivatives(&rows, &row_orders, out).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    c: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        const F: &str = "fmi3DoStep";
        with3_on(c, F, Interface::CoSimulation, mask::DO_STEP, |w| {
            if eventHandlingNeeded.is_null() || terminateSimulation.is_null() || earlyReturn.is_null() {
                return Err(FmiError::error(format!(
                    "{F}: eventHandlingNeeded, terminateSimulation or earlyReturn is NULL"
                )));
            }
            let s = match w.inst.do_step(currentCommunicationPoint, communicationStepSize) {
                Ok(s) => s,
                Err(e) if e.status == fmi2Status::Discard => {
                    // a refused step: nothing moved, the simulation may go on
                    *eventHandlingNeeded = 0;
                    *terminateSimulation = 0;
                    *earlyReturn = 0;
                    put(lastSuccessfulTime, w.inst.time());
                    return Err(e);
                }
                Err(e) => return Err(e),
            };
            // the stop time inside the step: the FMU stopped there and asks to
            // end the simulation (FMI 3.0 has no stepFailed state)
            let stopped = s == fmi2Status::Discard;
            *eventHandlingNeeded = 0;
            *terminateSimulation = stopped as u8;
            *earlyReturn = (stopped && w.early_return_allowed) as u8;
            put(lastSuccessfulTime, w.inst.time());
            Ok(fmi2Status::OK)
        })
    }
}

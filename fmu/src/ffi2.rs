//! The 44 FMI 2.0 functions (common, co-simulation and model exchange),
//! exported unprefixed from the cdylib, the FMI 3.0 shim's sibling over
//! [`crate::boundary`]. Every function is the same thin shim: null checks →
//! `catch_unwind` → "is this call legal in this state" → a safe
//! [`Instance`] method returning `Result` → `fmi2Status`, the error text going
//! to the importer's logger. No panic crosses the C boundary.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::boundary::{cstr, guarded, load_config, ok, slice, slice_mut};
use crate::fmi2::*;
use crate::instance::{Api, FmiError, Instance, Interface, Logger, Phase, UNNAMED, guid_of, mask};
use std::ffi::c_void;
use std::panic::catch_unwind;

/// Runs `f` on the FMI 2.0 instance behind `c` if `function` is legal now.
fn with(
    c: fmi2Component,
    function: &str,
    allowed: u32,
    f: impl FnOnce(&mut Instance) -> Result<fmi2Status, FmiError>,
) -> fmi2Status {
    guarded::<Instance>(c, function, allowed, f)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> fmi2String {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: i32,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    unsafe {
        let r = catch_unwind(|| {
            let name = cstr(instanceName).unwrap_or_else(|| UNNAMED.into());
            let (cb, env) = if functions.is_null() {
                (None, std::ptr::null_mut())
            } else {
                ((*functions).logger, (*functions).componentEnvironment)
            };
            let logger = Logger::new(cb, env, &name, loggingOn != 0);
            let fail = |logger: &Logger, msg: String| {
                logger.log(fmi2Status::Error, "logStatusError", &msg);
                std::ptr::null_mut::<c_void>()
            };
            let interface = match fmuType {
                t if t == fmi2ModelExchange => Interface::ModelExchange,
                t if t == fmi2CoSimulation => Interface::CoSimulation,
                _ => {
                    return fail(
                        &logger,
                        format!(
                            "fmi2Instantiate: fmuType {fmuType} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                        ),
                    );
                }
            };
            let Some(guid) = cstr(fmuGUID) else {
                return fail(&logger, "fmi2Instantiate: Wrong GUID (NULL)".into());
            };
            let cfg = match load_config(Api::Fmi2, cstr(fmuResourceLocation).as_deref()) {
                Ok(c) => c,
                Err(e) => return fail(&logger, format!("fmi2Instantiate: {e}")),
            };
            let shown = Logger::new(cb, env, &name, true);
            match Instance::for_guid(Api::Fmi2, interface, &name, &guid, (&cfg.0, cfg.1), logger) {
                Ok(inst) => Box::into_raw(Box::new(inst)) as fmi2Component,
                Err(e) => fail(&shown, e.message),
            }
        });
        r.unwrap_or(std::ptr::null_mut())
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    unsafe {
        if c.is_null() {
            return;
        }
        let _ = catch_unwind(|| drop(Box::from_raw(c as *mut Instance)));
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SetDebugLogging";
        with(c, F, mask::DEBUG_LOGGING, |i| {
            let cats = slice(categories, nCategories, F, "categories")?;
            let mut names = Vec::with_capacity(cats.len());
            for p in cats {
                names.push(cstr(*p).ok_or_else(|| FmiError::error(format!("{F}: a category is NULL")))?);
            }
            i.logger.set("fmi2SetDebugLogging", loggingOn != 0, &names).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    with(c, "fmi2SetupExperiment", mask::INSTANTIATED, |i| {
        i.setup_experiment(startTime, (stopTimeDefined != 0).then_some(stopTime))
            .map(ok)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2EnterInitializationMode", mask::INSTANTIATED, |i| {
        i.enter_initialization();
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2ExitInitializationMode", mask::INITIALIZATION, |i| {
        i.exit_initialization().map(ok)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Terminate", mask::TERMINATE, |i| {
        i.terminate();
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Reset", mask::ANY_LIVE, |i| {
        i.reset();
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetReal";
        with(c, F, mask::GET, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let out = slice_mut(value, nvr, F, "value")?;
            i.get_real(vrs, out).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetInteger";
        with(c, F, mask::GET, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let out = slice_mut(value, nvr, F, "value")?;
            i.get_integer(vrs, out).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetBoolean";
        with(c, F, mask::GET, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let out = slice_mut(value, nvr, F, "value")?;
            let mut b = vec![false; nvr];
            i.get_boolean(vrs, &mut b)?;
            for (o, x) in out.iter_mut().zip(b) {
                *o = x as fmi2Boolean;
            }
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    with(c, "fmi2GetString", mask::GET, |_| {
        if nvr == 0 {
            Ok(fmi2Status::OK)
        } else {
            Err(FmiError::error("fmi2GetString: this FMU has no String variables"))
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SetReal";
        with(c, F, mask::SET, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let v = slice(value, nvr, F, "value")?;
            i.set_real(vrs, v).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SetInteger";
        with(c, F, mask::SET_DISCRETE, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let v = slice(value, nvr, F, "value")?;
            i.set_integer(vrs, v).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SetBoolean";
        with(c, F, mask::SET_DISCRETE, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let v = slice(value, nvr, F, "value")?;
            let b: Vec<bool> = v.iter().map(|x| *x != 0).collect();
            i.set_boolean(vrs, &b).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    with(c, "fmi2SetString", mask::SET_DISCRETE, |_| {
        if nvr == 0 {
            Ok(fmi2Status::OK)
        } else {
            Err(FmiError::error("fmi2SetString: this FMU has no String variables"))
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetFMUstate";
        with(c, F, mask::ANY_LIVE, |i| {
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUstate is NULL")));
            }
            let snap = i.snapshot();
            if (*state).is_null() {
                *state = i.new_state(snap) as fmi2FMUstate;
            } else {
                *i.state_at(*state, F)? = snap;
            }
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    with(c, F, mask::ANY_LIVE, |i| {
        let snap = i.state_at(state, F)?.clone();
        i.restore(&snap).map(ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with(c, "fmi2FreeFMUstate", mask::ANY_LIVE, |i| {
            if !state.is_null() && !(*state).is_null() {
                i.free_state(*state)?;
                *state = std::ptr::null_mut();
            }
            Ok(fmi2Status::OK)
        })
    }
}

fn guid_for(i: &Instance) -> String {
    guid_of(i.kind(), i.table())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SerializedFMUstateSize";
        with(c, F, mask::ANY_LIVE, |i| {
            if size.is_null() {
                return Err(FmiError::error(format!("{F}: size is NULL")));
            }
            *size = crate::state::serialize(&guid_for(i), i.state_at(state, F)?).len();
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SerializeFMUstate";
        with(c, F, mask::ANY_LIVE, |i| {
            let data = crate::state::serialize(&guid_for(i), i.state_at(state, F)?);
            // a larger buffer is fine (the state's length is in its header)
            if size < data.len() {
                return Err(FmiError::error(format!(
                    "{F}: the buffer has {size} bytes, the state needs {} (fmi2SerializedFMUstateSize)",
                    data.len()
                )));
            }
            let out = slice_mut(bytes as *mut u8, size, F, "serializedState")?;
            out[..data.len()].copy_from_slice(&data);
            out[data.len()..].fill(0);
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2DeSerializeFMUstate";
        with(c, F, mask::ANY_LIVE, |i| {
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUstate is NULL")));
            }
            let data = slice(bytes as *const u8, size, F, "serializedState")?;
            let snap =
                crate::state::deserialize(&guid_for(i), data).map_err(|e| FmiError::error(format!("{F}: {e}")))?;
            if (*state).is_null() {
                *state = i.new_state(snap) as fmi2FMUstate;
            } else {
                *i.state_at(*state, F)? = snap;
            }
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetDirectionalDerivative";
        with(c, F, mask::DERIVATIVES, |i| {
            let unknown = slice(vUnknown, nUnknown, F, "vUnknown_ref")?;
            let known = slice(vKnown, nKnown, F, "vKnown_ref")?;
            let seeds = slice(dvKnown, nKnown, F, "dvKnown")?;
            let out = slice_mut(dvUnknown, nUnknown, F, "dvUnknown")?;
            let d = i.directional_derivative(unknown, known, seeds)?;
            out.copy_from_slice(&d);
            Ok(fmi2Status::OK)
        })
    }
}

/// Runs `f` on an instance of `interface` (a clear error naming the
/// interface for one of the other), if `function` is legal now.
fn with_interface(
    c: fmi2Component,
    function: &str,
    interface: Interface,
    allowed: u32,
    f: impl FnOnce(&mut Instance) -> Result<fmi2Status, FmiError>,
) -> fmi2Status {
    // the interface first: a clearer message than the phase's
    with(c, function, u32::MAX, |i| {
        if i.interface() != interface {
            let (want, have) = match interface {
                Interface::ModelExchange => ("model-exchange", "co-simulation"),
                Interface::CoSimulation => ("co-simulation", "model exchange"),
            };
            return Err(FmiError::error(format!(
                "{function}: a {want} function; this instance is for {have}"
            )));
        }
        i.allowed(function, allowed)?;
        f(i)
    })
}

/// [`with_interface`] for model exchange.
fn with_me(
    c: fmi2Component,
    function: &str,
    allowed: u32,
    f: impl FnOnce(&mut Instance) -> Result<fmi2Status, FmiError>,
) -> fmi2Status {
    with_interface(c, function, Interface::ModelExchange, allowed, f)
}

/// [`with_interface`] for co-simulation.
fn with_cs(
    c: fmi2Component,
    function: &str,
    allowed: u32,
    f: impl FnOnce(&mut Instance) -> Result<fmi2Status, FmiError>,
) -> fmi2Status {
    with_interface(c, function, Interface::CoSimulation, allowed, f)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    with_me(c, "fmi2EnterEventMode", mask::ENTER_EVENT, |i| {
        i.enter(Phase::EventMode);
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2NewDiscreteStates";
        with_me(c, F, mask::EVENT, |i| {
            if info.is_null() {
                return Err(FmiError::error(format!("{F}: fmi2EventInfo is NULL")));
            }
            // no discrete states, no time or state events; the states' values
            // and nominals change only when a tunable parameter was set
            let changed = if i.take_states_changed() { fmi2True } else { fmi2False };
            *info = fmi2EventInfo {
                newDiscreteStatesNeeded: fmi2False,
                terminateSimulation: fmi2False,
                nominalsOfContinuousStatesChanged: changed,
                valuesOfContinuousStatesChanged: changed,
                nextEventTimeDefined: fmi2False,
                nextEventTime: 0.0,
            };
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    with_me(c, "fmi2EnterContinuousTimeMode", mask::EVENT, |i| {
        i.enter(Phase::ContinuousTime);
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2CompletedIntegratorStep";
        with_me(c, F, mask::CONTINUOUS, |_| {
            if enterEventMode.is_null() || terminateSimulation.is_null() {
                return Err(FmiError::error(format!(
                    "{F}: enterEventMode or terminateSimulation is NULL"
                )));
            }
            *enterEventMode = fmi2False;
            *terminateSimulation = fmi2False;
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    with_me(c, "fmi2SetTime", mask::SET_TIME, |i| i.set_time(time).map(ok))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SetContinuousStates";
        with_me(c, F, mask::CONTINUOUS, |i| {
            let x = slice(x, nx, F, "x")?;
            i.set_continuous_states(x).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetDerivatives";
        with_me(c, F, mask::DERIVATIVES_ME, |i| {
            let dx = slice_mut(derivatives, nx, F, "derivatives")?;
            i.get_derivatives(dx).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetEventIndicators(c: fmi2Component, _eventIndicators: *mut fmi2Real, ni: usize) -> fmi2Status {
    const F: &str = "fmi2GetEventIndicators";
    with_me(c, F, mask::STATES, |_| {
        if ni != 0 {
            return Err(FmiError::error(format!(
                "{F}: ni = {ni} but this FMU has no event indicators"
            )));
        }
        Ok(fmi2Status::OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetContinuousStates";
        with_me(c, F, mask::STATES, |i| {
            let x = slice_mut(x, nx, F, "x")?;
            i.get_continuous_states(x).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        with_me(c, F, mask::NOMINALS, |i| {
            let x = slice_mut(x, nx, F, "x_nominal")?;
            i.get_nominals(x).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2SetRealInputDerivatives";
        with_cs(c, F, mask::SET_CS, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let orders = slice(order, nvr, F, "order")?;
            let values = slice(value, nvr, F, "value")?;
            i.set_input_derivatives(vrs, orders, values).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetRealOutputDerivatives";
        with_cs(c, F, mask::OUTPUT_DERIVATIVES, |i| {
            let vrs = slice(vr, nvr, F, "vr")?;
            let orders = slice(order, nvr, F, "order")?;
            let values = slice_mut(value, nvr, F, "value")?;
            i.get_output_derivatives(vrs, orders, values).map(ok)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with_cs(c, "fmi2DoStep", mask::DO_STEP, |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    with_cs(c, "fmi2CancelStep", 0, |_| Ok(fmi2Status::OK))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: i32, value: *mut fmi2Status) -> fmi2Status {
    unsafe {
        with_cs(c, "fmi2GetStatus", mask::STATUS, |_| {
            if !value.is_null() {
                *value = fmi2Status::OK;
            }
            let _ = s;
            // fmi2DoStepStatus and fmi2PendingStatus apply to asynchronous steps only
            Ok(fmi2Status::Discard)
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: i32, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetRealStatus";
        with_cs(c, F, mask::STATUS, |i| {
            if s != fmi2LastSuccessfulTime {
                return Ok(fmi2Status::Discard);
            }
            if value.is_null() {
                return Err(FmiError::error(format!("{F}: value is NULL")));
            }
            *value = i.time();
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, _s: i32, _value: *mut fmi2Integer) -> fmi2Status {
    with_cs(c, "fmi2GetIntegerStatus", mask::STATUS, |_| Ok(fmi2Status::Discard))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: i32, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        const F: &str = "fmi2GetBooleanStatus";
        with_cs(c, F, mask::STATUS, |i| {
            if s != fmi2Terminated {
                return Ok(fmi2Status::Discard);
            }
            if value.is_null() {
                return Err(FmiError::error(format!("{F}: value is NULL")));
            }
            *value = i.terminated() as fmi2Boolean;
            Ok(fmi2Status::OK)
        })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetStringStatus(c: fmi2Component, _s: i32, _value: *mut fmi2String) -> fmi2Status {
    with_cs(c, "fmi2GetStringStatus", mask::STATUS, |_| Ok(fmi2Status::Discard))
}

pub use fmu_schema::api::{EXPORTED, EXPORTED3};

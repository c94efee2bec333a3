//! The boundary every exported C function of both APIs stands on: the
//! guard (null check, `catch_unwind`, "is this call legal in this phase",
//! the typed error to the importer's logger and the phase it leads to), C
//! arrays and strings as Rust slices and strings, and the configuration the
//! FMU carries in its resources. `ffi2` (FMI 2.0) and `ffi3` (FMI 3.0) are
//! two sibling shims over it; no panic leaves it.

#![allow(clippy::missing_safety_doc)]

use crate::fmi2::{fmi2Status, fmi2String};
use crate::instance::{Api, FmiError, Instance, Phase};
use isolator_model::IsolatorConfig;
use std::ffi::{CStr, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

fn category(s: fmi2Status) -> &'static str {
    match s {
        fmi2Status::Warning => "logStatusWarning",
        fmi2Status::Discard => "logStatusDiscard",
        fmi2Status::Error => "logStatusError",
        fmi2Status::Fatal => "logStatusFatal",
        _ => "logEvents",
    }
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// What an exported function's handle points to: an FMI 2.0 [`Instance`],
/// or the FMI 3.0 wrapper around one.
pub(crate) trait Host {
    /// The instance.
    fn instance(&mut self) -> &mut Instance;
}

impl Host for Instance {
    fn instance(&mut self) -> &mut Instance {
        self
    }
}

/// Runs `f` on the host behind `c` if `function` is legal now: null check,
/// `catch_unwind`, the phase check, the error to the importer's logger and
/// the phase it leads to. No panic leaves this function.
pub(crate) fn guarded<T: Host>(
    c: *mut c_void,
    function: &str,
    allowed: u32,
    f: impl FnOnce(&mut T) -> Result<fmi2Status, FmiError>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::Error;
    }
    // SAFETY: a non-null handle is one we returned from an instantiate
    // function of this API and that was not freed (the importer's contract).
    let host = unsafe { &mut *(c as *mut T) };
    let result = catch_unwind(AssertUnwindSafe(|| {
        host.instance().allowed(function, allowed)?;
        f(host)
    }));
    let inst = host.instance();
    match result {
        Ok(Ok(s)) => s,
        Ok(Err(e)) => {
            inst.logger.log(e.status, category(e.status), &e.message);
            inst.phase = if e.status == fmi2Status::Fatal || inst.phase == Phase::Fatal {
                Phase::Fatal
            } else if e.status == fmi2Status::Error {
                Phase::Error
            } else {
                inst.phase
            };
            e.status
        }
        Err(p) => {
            let msg = format!("{function}: internal error (please report): {}", panic_text(p.as_ref()));
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.logger.log(fmi2Status::Fatal, "logStatusFatal", &msg)
            }));
            inst.phase = Phase::Fatal;
            fmi2Status::Fatal
        }
    }
}

pub(crate) fn ok(_: ()) -> fmi2Status {
    fmi2Status::OK
}

/// Slice from a C array, `&[]` for n = 0; error for a null pointer with n > 0.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, function: &str, what: &str) -> Result<&'a [T], FmiError> {
    unsafe {
        if n == 0 {
            return Ok(&[]);
        }
        if p.is_null() {
            return Err(FmiError::error(format!("{function}: {what} is NULL for {n} values")));
        }
        Ok(std::slice::from_raw_parts(p, n))
    }
}

pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    function: &str,
    what: &str,
) -> Result<&'a mut [T], FmiError> {
    unsafe {
        if n == 0 {
            return Ok(&mut []);
        }
        if p.is_null() {
            return Err(FmiError::error(format!("{function}: {what} is NULL for {n} values")));
        }
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

pub(crate) unsafe fn cstr(p: fmi2String) -> Option<String> {
    unsafe {
        if p.is_null() {
            None
        } else {
            Some(CStr::from_ptr(p).to_string_lossy().into_owned())
        }
    }
}

/// The config the FMU was built from (resources/config.toml), or the paper
/// preset when the importer gives no resource location; and whether
/// resources/defaults.toml asks for the config's excitation as the default.
pub(crate) fn load_config(api: Api, resources: Option<&str>) -> Result<(IsolatorConfig, bool), String> {
    let Some(uri) = resources.filter(|u| !u.is_empty()) else {
        return Ok((IsolatorConfig::paper(), false));
    };
    let folder = crate::location::resource_folder(uri)
        .map_err(|why| format!("{} \"{uri}\" cannot be opened: {why}", api.resources_word()))?;
    let file = folder.join("config.toml");
    let config = IsolatorConfig::from_file(&file).map_err(|e| format!("cannot read the FMU's configuration: {e}"))?;
    let defaults = folder.join(crate::variables::EXCITED_RESOURCE);
    // the FMU's own resource, read within the descriptions' bound
    let excited = if defaults.exists() {
        let text = isolator_model::config::read_text(&defaults, isolator_model::config::MAX_CONFIG_BYTES)
            .map_err(|e| format!("cannot read {}: {e}", defaults.display()))?;
        crate::variables::parse_defaults(&text)?
    } else {
        false
    };
    Ok((config, excited))
}

//! The FMI 3.0 importer: reads an FMI 3.0
//! modelDescription.xml (array variables, `ModelStructure`), loads the
//! binary of this platform's FMI 3.0 folder and drives it through the
//! fmi3 functions, as an importer does. Values are passed serialized
//! (row-major), as FMI 3.0 defines.

#![allow(non_snake_case, missing_docs)]

use crate::loader::{LogMessage, Scratch, Str, record, resolve, unpack};
use crate::{ERROR, EXTENSION};
use quick_xml::events::Event;
use std::ffi::{CString, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The FMI 3.0 platform folder of this platform (FMI 3.0 §2.5).
pub const PLATFORM3: &str = if cfg!(windows) {
    "x86_64-windows"
} else if cfg!(all(target_os = "macos", target_arch = "aarch64")) {
    "aarch64-darwin"
} else if cfg!(target_os = "macos") {
    "x86_64-darwin"
} else {
    "x86_64-linux"
};

type Inst = *mut c_void;

/// One variable of an FMI 3.0 model description.
#[derive(Debug, Clone, Default)]
pub struct Var3 {
    pub name: String,
    pub vr: u32,
    /// `Float64`, `Int32`, `Boolean`.
    pub ty: String,
    pub causality: String,
    pub variability: String,
    pub start: Option<String>,
    pub derivative: Option<u32>,
    pub unit: Option<String>,
    pub dims: Vec<usize>,
}

impl Var3 {
    /// Number of values (serialized).
    pub fn len(&self) -> usize {
        self.dims.iter().product::<usize>().max(1)
    }

    /// Never empty (a scalar has one value).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// What the harness reads of an FMI 3.0 model description.
#[derive(Debug, Clone, Default)]
pub struct Md3 {
    pub fmi_version: String,
    pub token: String,
    pub model_identifier: String,
    pub has_me: bool,
    pub has_cs: bool,
    pub vars: Vec<Var3>,
    /// `ModelStructure/Output` value references.
    pub outputs: Vec<u32>,
    /// `ModelStructure/ContinuousStateDerivative` value references (the
    /// order of the state vector).
    pub derivatives: Vec<u32>,
    pub initial_unknowns: Vec<u32>,
}

fn attrs(e: &quick_xml::events::BytesStart) -> Result<Vec<(String, String)>, String> {
    e.attributes()
        .map(|a| {
            let a = a.map_err(|e| e.to_string())?;
            Ok((
                {
                    let k: &str = a.key.as_ref();
                    k.to_string()
                },
                a.normalized_value(quick_xml::XmlVersion::Explicit1_0)
                    .map_err(|e| e.to_string())?
                    .into_owned(),
            ))
        })
        .collect()
}

fn get(a: &[(String, String)], k: &str) -> Option<String> {
    a.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone())
}

impl Md3 {
    /// Parses an FMI 3.0 modelDescription.xml.
    pub fn parse(xml: &str) -> Result<Md3, String> {
        let mut md = Md3::default();
        let mut r = quick_xml::Reader::from_str(xml);
        let mut in_vars = false;
        let mut current: Option<Var3> = None;
        loop {
            let ev = r.read_event().map_err(|e| e.to_string())?;
            let (e, empty) = match &ev {
                Event::Start(e) => (Some(e.clone()), false),
                Event::Empty(e) => (Some(e.clone()), true),
                Event::End(e) => {
                    let name: String = {
                        let n = e.name();
                        let n: &str = n.as_ref();
                        n.to_string()
                    };
                    if name == "ModelVariables" {
                        in_vars = false;
                    } else if in_vars && let Some(v) = current.take() {
                        md.vars.push(v);
                    }
                    (None, false)
                }
                Event::Eof => break,
                _ => (None, false),
            };
            let Some(e) = e else { continue };
            let tag: String = {
                let n = e.name();
                let n: &str = n.as_ref();
                n.to_string()
            };
            let a = attrs(&e)?;
            let vr = || get(&a, "valueReference").and_then(|v| v.parse::<u32>().ok());
            match tag.as_str() {
                "fmiModelDescription" => {
                    md.fmi_version = get(&a, "fmiVersion").unwrap_or_default();
                    md.token = get(&a, "instantiationToken").unwrap_or_default();
                }
                "ModelExchange" => {
                    md.has_me = true;
                    md.model_identifier = get(&a, "modelIdentifier").unwrap_or_default();
                }
                "CoSimulation" => {
                    md.has_cs = true;
                    md.model_identifier = get(&a, "modelIdentifier").unwrap_or_default();
                }
                "ModelVariables" => in_vars = true,
                "Dimension" if in_vars => {
                    if let Some(v) = current.as_mut() {
                        v.dims.push(
                            get(&a, "start")
                                .and_then(|s| s.parse().ok())
                                .ok_or("a Dimension without start")?,
                        );
                    }
                }
                t if in_vars && current.is_none() => {
                    let v = Var3 {
                        name: get(&a, "name").ok_or("a variable without a name")?,
                        vr: vr().ok_or("a variable without a valueReference")?,
                        ty: t.to_string(),
                        causality: get(&a, "causality").unwrap_or_else(|| "local".into()),
                        variability: get(&a, "variability").unwrap_or_default(),
                        start: get(&a, "start"),
                        derivative: get(&a, "derivative").and_then(|d| d.parse().ok()),
                        unit: get(&a, "unit"),
                        dims: vec![],
                    };
                    if empty {
                        md.vars.push(v);
                    } else {
                        current = Some(v);
                    }
                }
                "Output" => md.outputs.push(vr().ok_or("Output without valueReference")?),
                "ContinuousStateDerivative" => md.derivatives.push(vr().ok_or("a derivative without valueReference")?),
                "InitialUnknown" => md
                    .initial_unknowns
                    .push(vr().ok_or("InitialUnknown without valueReference")?),
                _ => {}
            }
        }
        Ok(md)
    }

    /// The variable named `name`.
    pub fn var(&self, name: &str) -> Option<&Var3> {
        self.vars.iter().find(|v| v.name == name)
    }

    /// The variable with value reference `vr`.
    pub fn by_vr(&self, vr: u32) -> Option<&Var3> {
        self.vars.iter().find(|v| v.vr == vr)
    }

    /// Number of continuous states (the serialized derivatives).
    pub fn n_states(&self) -> usize {
        self.derivatives
            .iter()
            .map(|d| self.by_vr(*d).map(|v| v.len()).unwrap_or(0))
            .sum()
    }
}

type LogFn = unsafe extern "C" fn(*mut c_void, i32, Str, Str);

/// fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative.
type DerivativeFn =
    unsafe extern "C" fn(Inst, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize) -> i32;

/// The fmi3 entry points the harness uses.
pub struct Functions3 {
    pub fmi3GetVersion: unsafe extern "C" fn() -> Str,
    pub fmi3InstantiateModelExchange: unsafe extern "C" fn(Str, Str, Str, u8, u8, *mut c_void, Option<LogFn>) -> Inst,
    pub fmi3InstantiateCoSimulation: unsafe extern "C" fn(
        Str,
        Str,
        Str,
        u8,
        u8,
        u8,
        u8,
        *const u32,
        usize,
        *mut c_void,
        Option<LogFn>,
        *const c_void,
    ) -> Inst,
    pub fmi3FreeInstance: unsafe extern "C" fn(Inst),
    pub fmi3SetDebugLogging: unsafe extern "C" fn(Inst, u8, usize, *const Str) -> i32,
    pub fmi3EnterInitializationMode: unsafe extern "C" fn(Inst, u8, f64, f64, u8, f64) -> i32,
    pub fmi3ExitInitializationMode: unsafe extern "C" fn(Inst) -> i32,
    pub fmi3EnterEventMode: unsafe extern "C" fn(Inst) -> i32,
    pub fmi3Terminate: unsafe extern "C" fn(Inst) -> i32,
    pub fmi3Reset: unsafe extern "C" fn(Inst) -> i32,
    pub fmi3GetFloat64: unsafe extern "C" fn(Inst, *const u32, usize, *mut f64, usize) -> i32,
    pub fmi3SetFloat64: unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> i32,
    pub fmi3GetInt32: unsafe extern "C" fn(Inst, *const u32, usize, *mut i32, usize) -> i32,
    pub fmi3SetInt32: unsafe extern "C" fn(Inst, *const u32, usize, *const i32, usize) -> i32,
    pub fmi3GetBoolean: unsafe extern "C" fn(Inst, *const u32, usize, *mut u8, usize) -> i32,
    pub fmi3SetBoolean: unsafe extern "C" fn(Inst, *const u32, usize, *const u8, usize) -> i32,
    pub fmi3GetFloat32: unsafe extern "C" fn(Inst, *const u32, usize, *mut f32, usize) -> i32,
    pub fmi3GetFMUState: unsafe extern "C" fn(Inst, *mut *mut c_void) -> i32,
    pub fmi3SetFMUState: unsafe extern "C" fn(Inst, *mut c_void) -> i32,
    pub fmi3FreeFMUState: unsafe extern "C" fn(Inst, *mut *mut c_void) -> i32,
    pub fmi3SerializedFMUStateSize: unsafe extern "C" fn(Inst, *mut c_void, *mut usize) -> i32,
    pub fmi3SerializeFMUState: unsafe extern "C" fn(Inst, *mut c_void, *mut u8, usize) -> i32,
    pub fmi3DeserializeFMUState: unsafe extern "C" fn(Inst, *const u8, usize, *mut *mut c_void) -> i32,
    pub fmi3GetDirectionalDerivative: DerivativeFn,
    pub fmi3GetAdjointDerivative: DerivativeFn,
    pub fmi3UpdateDiscreteStates:
        unsafe extern "C" fn(Inst, *mut u8, *mut u8, *mut u8, *mut u8, *mut u8, *mut f64) -> i32,
    pub fmi3EnterContinuousTimeMode: unsafe extern "C" fn(Inst) -> i32,
    pub fmi3CompletedIntegratorStep: unsafe extern "C" fn(Inst, u8, *mut u8, *mut u8) -> i32,
    pub fmi3SetTime: unsafe extern "C" fn(Inst, f64) -> i32,
    pub fmi3SetContinuousStates: unsafe extern "C" fn(Inst, *const f64, usize) -> i32,
    pub fmi3GetContinuousStateDerivatives: unsafe extern "C" fn(Inst, *mut f64, usize) -> i32,
    pub fmi3GetContinuousStates: unsafe extern "C" fn(Inst, *mut f64, usize) -> i32,
    pub fmi3GetNominalsOfContinuousStates: unsafe extern "C" fn(Inst, *mut f64, usize) -> i32,
    pub fmi3GetNumberOfContinuousStates: unsafe extern "C" fn(Inst, *mut usize) -> i32,
    pub fmi3GetNumberOfEventIndicators: unsafe extern "C" fn(Inst, *mut usize) -> i32,
    pub fmi3EnterStepMode: unsafe extern "C" fn(Inst) -> i32,
    pub fmi3GetOutputDerivatives: unsafe extern "C" fn(Inst, *const u32, usize, *const i32, *mut f64, usize) -> i32,
    pub fmi3DoStep: unsafe extern "C" fn(Inst, f64, f64, u8, *mut u8, *mut u8, *mut u8, *mut f64) -> i32,
}

/// An unpacked, loaded FMI 3.0 FMU.
pub struct Fmu3 {
    pub md: Md3,
    pub dir: PathBuf,
    pub fns: Functions3,
    _lib: libloading::Library,
    // declared after the library: the folder goes once the binary is unloaded
    scratch: Option<Scratch>,
}

unsafe impl Sync for Fmu3 {}
unsafe impl Send for Fmu3 {}

unsafe extern "C" fn log3(env: *mut c_void, status: i32, category: Str, message: Str) {
    // SAFETY: the FMU passes the environment it was given (our log) and
    // NUL-terminated strings, as the callback's contract says
    unsafe { record(env, status, category, message) }
}

impl Fmu3 {
    /// As [`Fmu3::load`], into `scratch`, which is removed once this FMU
    /// (and so its binary) is dropped.
    pub fn load_scratch(fmu: &Path, scratch: Scratch) -> Result<Fmu3, String> {
        let mut f = Fmu3::load(fmu, scratch.path())?;
        f.scratch = Some(scratch);
        Ok(f)
    }

    /// Unpacks `fmu` into `dir` and loads its binary for this platform.
    pub fn load(fmu: &Path, dir: &Path) -> Result<Fmu3, String> {
        unpack(fmu, dir)?;
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| e.to_string())?;
        let md = Md3::parse(&xml)?;
        if md.fmi_version != "3.0" {
            return Err(format!("fmiVersion is {}, not 3.0", md.fmi_version));
        }
        let so = dir
            .join("binaries")
            .join(PLATFORM3)
            .join(format!("{}.{EXTENSION}", md.model_identifier));
        // SAFETY: loading the FMU's own binary, as every importer does.
        let lib = unsafe { libloading::Library::new(&so) }.map_err(|e| format!("{}: {e}", so.display()))?;
        let fns = unsafe {
            resolve!(
                Functions3,
                lib,
                fmi3GetVersion,
                fmi3InstantiateModelExchange,
                fmi3InstantiateCoSimulation,
                fmi3FreeInstance,
                fmi3SetDebugLogging,
                fmi3EnterInitializationMode,
                fmi3ExitInitializationMode,
                fmi3EnterEventMode,
                fmi3Terminate,
                fmi3Reset,
                fmi3GetFloat64,
                fmi3SetFloat64,
                fmi3GetInt32,
                fmi3SetInt32,
                fmi3GetBoolean,
                fmi3SetBoolean,
                fmi3GetFloat32,
                fmi3GetFMUState,
                fmi3SetFMUState,
                fmi3FreeFMUState,
                fmi3SerializedFMUStateSize,
                fmi3SerializeFMUState,
                fmi3DeserializeFMUState,
                fmi3GetDirectionalDerivative,
                fmi3GetAdjointDerivative,
                fmi3UpdateDiscreteStates,
                fmi3EnterContinuousTimeMode,
                fmi3CompletedIntegratorStep,
                fmi3SetTime,
                fmi3SetContinuousStates,
                fmi3GetContinuousStateDerivatives,
                fmi3GetContinuousStates,
                fmi3GetNominalsOfContinuousStates,
                fmi3GetNumberOfContinuousStates,
                fmi3GetNumberOfEventIndicators,
                fmi3EnterStepMode,
                fmi3GetOutputDerivatives,
                fmi3DoStep,
            )
        };
        Ok(Fmu3 {
            md,
            dir: dir.to_path_buf(),
            fns,
            _lib: lib,
            scratch: None,
        })
    }

    /// The variable `name` (panics naming it if unknown).
    pub fn var(&self, name: &str) -> &Var3 {
        self.md.var(name).unwrap_or_else(|| panic!("no variable {name}"))
    }

    /// Value reference of `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// The resources folder as FMI 3.0 passes it: a native path with a
    /// trailing separator.
    pub fn resource_path(&self) -> String {
        let mut p = self.dir.join("resources").display().to_string();
        p.push(std::path::MAIN_SEPARATOR);
        p
    }

    /// fmi3InstantiateCoSimulation with the model description's token.
    pub fn instantiate_cs(&self, name: &str) -> Result<Instance3<'_>, Vec<LogMessage>> {
        self.instantiate(name, &self.md.token.clone(), false, false)
    }

    /// fmi3InstantiateModelExchange with the model description's token.
    pub fn instantiate_me(&self, name: &str) -> Result<Instance3<'_>, Vec<LogMessage>> {
        self.instantiate(name, &self.md.token.clone(), true, false)
    }

    /// Instantiates for model exchange (`me`) or co-simulation (with
    /// `event_mode` as eventModeUsed) with a given token.
    pub fn instantiate(
        &self,
        name: &str,
        token: &str,
        me: bool,
        event_mode: bool,
    ) -> Result<Instance3<'_>, Vec<LogMessage>> {
        let log = Box::new(Mutex::new(Vec::new()));
        let env = &*log as *const Mutex<Vec<LogMessage>> as *mut c_void;
        let cname = CString::new(name).expect("name");
        let ctoken = CString::new(token).expect("token");
        let cres = CString::new(self.resource_path()).expect("path");
        let c = unsafe {
            if me {
                (self.fns.fmi3InstantiateModelExchange)(
                    cname.as_ptr(),
                    ctoken.as_ptr(),
                    cres.as_ptr(),
                    0,
                    1,
                    env,
                    Some(log3),
                )
            } else {
                (self.fns.fmi3InstantiateCoSimulation)(
                    cname.as_ptr(),
                    ctoken.as_ptr(),
                    cres.as_ptr(),
                    0,
                    1,
                    event_mode as u8,
                    0,
                    std::ptr::null(),
                    0,
                    env,
                    Some(log3),
                    std::ptr::null(),
                )
            }
        };
        if c.is_null() {
            return Err(log.lock().expect("log").clone());
        }
        Ok(Instance3 { fmu: self, c, log })
    }
}

/// An FMU state handle (fmi3FMUState), owned by the instance that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FmuState3(*mut c_void);

/// What fmi3DoStep returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub status: i32,
    pub event_handling_needed: bool,
    pub terminate: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// One FMI 3.0 instance, freed on drop.
pub struct Instance3<'a> {
    pub fmu: &'a Fmu3,
    pub c: Inst,
    log: Box<Mutex<Vec<LogMessage>>>,
}

unsafe impl Send for Instance3<'_> {}

impl Drop for Instance3<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.fns.fmi3FreeInstance)(self.c) }
    }
}

impl Instance3<'_> {
    /// Messages logged so far (and clears them).
    pub fn take_log(&self) -> Vec<LogMessage> {
        std::mem::take(&mut *self.log.lock().expect("log"))
    }

    /// Whether a logged message holds all of `words` (keeps the log).
    pub fn logged(&self, words: &[&str]) -> bool {
        self.log
            .lock()
            .expect("log")
            .iter()
            .any(|m| words.iter().all(|w| m.message.contains(w)))
    }

    /// Asserts `status` is fmi3Error and a message names all of `words`.
    pub fn assert_error_naming(&self, status: i32, words: &[&str]) {
        assert_eq!(status, ERROR, "{words:?}: {:?}", self.take_log());
        assert!(self.logged(words), "expected {words:?}, got {:?}", self.take_log());
        self.take_log();
    }

    /// fmi3SetDebugLogging.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> i32 {
        let c: Vec<CString> = categories.iter().map(|s| CString::new(*s).unwrap()).collect();
        let p: Vec<Str> = c.iter().map(|s| s.as_ptr()).collect();
        unsafe { (self.fmu.fns.fmi3SetDebugLogging)(self.c, on as u8, p.len(), p.as_ptr()) }
    }

    pub fn enter_init(&self, start: f64, stop: Option<f64>) -> i32 {
        unsafe {
            (self.fmu.fns.fmi3EnterInitializationMode)(self.c, 0, 0.0, start, stop.is_some() as u8, stop.unwrap_or(0.0))
        }
    }

    pub fn exit_init(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi3ExitInitializationMode)(self.c) }
    }

    /// Enter and exit initialization at `start`, asserting OK.
    pub fn initialize(&self, start: f64) {
        assert_eq!(self.enter_init(start, None), 0, "{:?}", self.take_log());
        assert_eq!(self.exit_init(), 0, "{:?}", self.take_log());
    }

    pub fn do_step(&self, t: f64, h: f64) -> Step {
        let (mut e, mut term, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        let status = unsafe { (self.fmu.fns.fmi3DoStep)(self.c, t, h, 0, &mut e, &mut term, &mut early, &mut last) };
        Step {
            status,
            event_handling_needed: e != 0,
            terminate: term != 0,
            early_return: early != 0,
            last_successful_time: last,
        }
    }

    pub fn terminate(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi3Terminate)(self.c) }
    }

    pub fn reset(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi3Reset)(self.c) }
    }

    /// fmi3GetFloat64 of `vrs` into `values` (serialized).
    pub fn get_f64_vr(&self, vrs: &[u32], values: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi3GetFloat64)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len()) }
    }

    /// fmi3SetFloat64 of `vrs` from `values` (serialized).
    pub fn set_f64_vr(&self, vrs: &[u32], values: &[f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi3SetFloat64)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    /// The values of the named variables, concatenated (asserts OK).
    pub fn get_f64(&self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|n| self.fmu.vr(n)).collect();
        let n: usize = names.iter().map(|n| self.fmu.var(n).len()).sum();
        let mut v = vec![0.0; n];
        assert_eq!(self.get_f64_vr(&vrs, &mut v), 0, "{names:?}: {:?}", self.take_log());
        v
    }

    /// Sets the named variables to the given values.
    pub fn set_f64(&self, pairs: &[(&str, &[f64])]) -> i32 {
        let vrs: Vec<u32> = pairs.iter().map(|(n, _)| self.fmu.vr(n)).collect();
        let values: Vec<f64> = pairs.iter().flat_map(|(_, v)| v.iter().copied()).collect();
        self.set_f64_vr(&vrs, &values)
    }

    pub fn set_i32(&self, pairs: &[(&str, &[i32])]) -> i32 {
        let vrs: Vec<u32> = pairs.iter().map(|(n, _)| self.fmu.vr(n)).collect();
        let values: Vec<i32> = pairs.iter().flat_map(|(_, v)| v.iter().copied()).collect();
        unsafe { (self.fmu.fns.fmi3SetInt32)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    pub fn get_i32(&self, name: &str) -> Vec<i32> {
        let v = self.fmu.var(name);
        let mut out = vec![0; v.len()];
        let s = unsafe { (self.fmu.fns.fmi3GetInt32)(self.c, &v.vr, 1, out.as_mut_ptr(), out.len()) };
        assert_eq!(s, 0, "{name}: {:?}", self.take_log());
        out
    }

    pub fn set_bool(&self, name: &str, b: bool) -> i32 {
        let vr = self.fmu.vr(name);
        let x = b as u8;
        unsafe { (self.fmu.fns.fmi3SetBoolean)(self.c, &vr, 1, &x, 1) }
    }

    pub fn get_bool(&self, name: &str) -> bool {
        let vr = self.fmu.vr(name);
        let mut x = 7u8;
        assert_eq!(unsafe { (self.fmu.fns.fmi3GetBoolean)(self.c, &vr, 1, &mut x, 1) }, 0);
        assert!(x <= 1, "fmi3Boolean written as {x}");
        x != 0
    }

    pub fn get_state(&self) -> FmuState3 {
        let mut s = std::ptr::null_mut();
        assert_eq!(unsafe { (self.fmu.fns.fmi3GetFMUState)(self.c, &mut s) }, 0);
        FmuState3(s)
    }

    pub fn set_state(&self, s: FmuState3) -> i32 {
        unsafe { (self.fmu.fns.fmi3SetFMUState)(self.c, s.0) }
    }

    pub fn free_state(&self, s: FmuState3) -> i32 {
        let mut p = s.0;
        unsafe { (self.fmu.fns.fmi3FreeFMUState)(self.c, &mut p) }
    }

    pub fn serialize(&self, s: FmuState3) -> Vec<u8> {
        let s = s.0;
        let mut n = 0;
        assert_eq!(
            unsafe { (self.fmu.fns.fmi3SerializedFMUStateSize)(self.c, s, &mut n) },
            0
        );
        let mut b = vec![0u8; n];
        assert_eq!(
            unsafe { (self.fmu.fns.fmi3SerializeFMUState)(self.c, s, b.as_mut_ptr(), n) },
            0
        );
        b
    }

    pub fn deserialize(&self, b: &[u8]) -> Result<FmuState3, i32> {
        let mut s = std::ptr::null_mut();
        match unsafe { (self.fmu.fns.fmi3DeserializeFMUState)(self.c, b.as_ptr(), b.len(), &mut s) } {
            0 => Ok(FmuState3(s)),
            e => Err(e),
        }
    }

    /// fmi3GetDirectionalDerivative: sensitivity of `unknowns` along `seed`
    /// of `knowns` (status, values).
    pub fn directional(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64], n_out: usize) -> (i32, Vec<f64>) {
        self.derivative(self.fmu.fns.fmi3GetDirectionalDerivative, unknowns, knowns, seed, n_out)
    }

    /// fmi3GetAdjointDerivative: `seedᵀ J` over `knowns`.
    pub fn adjoint(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64], n_out: usize) -> (i32, Vec<f64>) {
        self.derivative(self.fmu.fns.fmi3GetAdjointDerivative, unknowns, knowns, seed, n_out)
    }

    fn derivative(
        &self,
        f: DerivativeFn,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        n_out: usize,
    ) -> (i32, Vec<f64>) {
        let mut out = vec![0.0; n_out];
        let s = unsafe {
            f(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                out.as_mut_ptr(),
                n_out,
            )
        };
        (s, out)
    }

    pub fn output_derivatives(&self, vrs: &[u32], orders: &[i32], n: usize) -> (i32, Vec<f64>) {
        let mut out = vec![0.0; n];
        let s = unsafe {
            (self.fmu.fns.fmi3GetOutputDerivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                out.as_mut_ptr(),
                n,
            )
        };
        (s, out)
    }

    pub fn enter_event_mode(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi3EnterEventMode)(self.c) }
    }

    pub fn enter_step_mode(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi3EnterStepMode)(self.c) }
    }

    /// fmi3UpdateDiscreteStates: (status, [needUpdate, terminate,
    /// nominalsChanged, valuesChanged, nextEventTimeDefined]).
    pub fn update_discrete_states(&self) -> (i32, [bool; 5]) {
        let mut f = [9u8; 5];
        let mut t = 0.0;
        let [a, b, c, d, e] = &mut f;
        let s = unsafe { (self.fmu.fns.fmi3UpdateDiscreteStates)(self.c, a, b, c, d, e, &mut t) };
        (s, f.map(|x| x != 0))
    }

    pub fn enter_continuous_time_mode(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi3EnterContinuousTimeMode)(self.c) }
    }

    pub fn completed_integrator_step(&self) -> (i32, bool, bool) {
        let (mut e, mut t) = (9u8, 9u8);
        let s = unsafe { (self.fmu.fns.fmi3CompletedIntegratorStep)(self.c, 1, &mut e, &mut t) };
        (s, e != 0, t != 0)
    }

    pub fn set_time(&self, t: f64) -> i32 {
        unsafe { (self.fmu.fns.fmi3SetTime)(self.c, t) }
    }

    pub fn set_states(&self, x: &[f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi3SetContinuousStates)(self.c, x.as_ptr(), x.len()) }
    }

    pub fn get_states(&self, x: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi3GetContinuousStates)(self.c, x.as_mut_ptr(), x.len()) }
    }

    pub fn get_derivatives(&self, dx: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi3GetContinuousStateDerivatives)(self.c, dx.as_mut_ptr(), dx.len()) }
    }

    pub fn get_nominals(&self, x: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi3GetNominalsOfContinuousStates)(self.c, x.as_mut_ptr(), x.len()) }
    }

    /// fmi3GetNumberOfContinuousStates (asserts OK).
    pub fn n_states(&self) -> usize {
        let mut n = usize::MAX;
        assert_eq!(
            unsafe { (self.fmu.fns.fmi3GetNumberOfContinuousStates)(self.c, &mut n) },
            0
        );
        n
    }
}

//! The FMI 2.0 importer: the model description, the 44 C functions and
//! an instance driven through them, as an importer does.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::loader::{Log, LogMessage, Scratch, Str, file_uri, record, resolve, text, unpack};
use crate::{CO_SIMULATION, ERROR, MODEL_EXCHANGE, OK};
use serde::Deserialize;
use std::collections::HashMap;
use std::ffi::{CString, c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The states of an FMI 2.0 co-simulation instance that an importer can
/// bring it into (§4.2.4; stepInProgress and stepCanceled need asynchronous
/// steps, fatal a broken FMU), as the tests' own oracle of the state table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After fmi2Instantiate or fmi2Reset.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    Initialization,
    /// Ready for fmi2DoStep.
    StepComplete,
    /// fmi2DoStep returned fmi2Discard.
    StepFailed,
    /// After fmi2Terminate.
    Terminated,
    /// After an fmi2Error.
    Error,
}

/// The FMI 2.0 platform folder of the binaries this harness loads: the
/// platform it runs on (`binaries/<PLATFORM>/<modelIdentifier>.<EXTENSION>`).
pub const PLATFORM: &str = if cfg!(windows) {
    "win64"
} else if cfg!(target_os = "macos") {
    "darwin64"
} else {
    "linux64"
};

/// The file extension of a shared library on this platform.
pub const EXTENSION: &str = if cfg!(windows) {
    "dll"
} else if cfg!(target_os = "macos") {
    "dylib"
} else {
    "so"
};

// ------------------------------------------------------ model description

/// `<fmiModelDescription>`.
#[derive(Debug, Deserialize)]
pub struct ModelDescription {
    /// fmiVersion.
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    /// modelName.
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// guid.
    #[serde(rename = "@guid")]
    pub guid: String,
    /// generationDateAndTime.
    #[serde(rename = "@generationDateAndTime")]
    pub generation_date: Option<String>,
    /// variableNamingConvention.
    #[serde(rename = "@variableNamingConvention")]
    pub naming: Option<String>,
    /// `<ModelExchange>`.
    #[serde(rename = "ModelExchange")]
    pub model_exchange: Option<ModelExchange>,
    /// `<CoSimulation>`.
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    /// `<UnitDefinitions>`.
    #[serde(rename = "UnitDefinitions")]
    pub units: Option<UnitDefinitions>,
    /// `<LogCategories>`.
    #[serde(rename = "LogCategories")]
    pub log_categories: Option<LogCategories>,
    /// `<ModelVariables>`.
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    /// `<ModelStructure>`.
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// `<CoSimulation>`.
#[derive(Debug, Deserialize)]
pub struct CoSimulation {
    /// modelIdentifier.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// canHandleVariableCommunicationStepSize.
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    pub variable_step: Option<bool>,
    /// canGetAndSetFMUstate.
    #[serde(rename = "@canGetAndSetFMUstate")]
    pub get_set_state: Option<bool>,
    /// canSerializeFMUstate.
    #[serde(rename = "@canSerializeFMUstate")]
    pub serialize_state: Option<bool>,
    /// canInterpolateInputs.
    #[serde(rename = "@canInterpolateInputs")]
    pub interpolate_inputs: Option<bool>,
    /// maxOutputDerivativeOrder.
    #[serde(rename = "@maxOutputDerivativeOrder")]
    pub max_output_derivative_order: Option<u32>,
}

/// `<ModelExchange>`.
#[derive(Debug, Deserialize)]
pub struct ModelExchange {
    /// modelIdentifier.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// providesDirectionalDerivative.
    #[serde(rename = "@providesDirectionalDerivative")]
    pub directional_derivative: Option<bool>,
    /// completedIntegratorStepNotNeeded.
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    pub completed_step_not_needed: Option<bool>,
}

/// `<UnitDefinitions>`.
#[derive(Debug, Deserialize)]
pub struct UnitDefinitions {
    /// Units.
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

/// `<Unit>`.
#[derive(Debug, Deserialize)]
pub struct Unit {
    /// name.
    #[serde(rename = "@name")]
    pub name: String,
}

/// `<LogCategories>`.
#[derive(Debug, Deserialize)]
pub struct LogCategories {
    /// Categories.
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

/// `<Category>`.
#[derive(Debug, Deserialize)]
pub struct Category {
    /// name.
    #[serde(rename = "@name")]
    pub name: String,
}

/// `<ModelVariables>`.
#[derive(Debug, Deserialize)]
pub struct ModelVariables {
    /// Variables, in order (index = position + 1).
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// `<ScalarVariable>`.
#[derive(Debug, Deserialize, Clone)]
pub struct ScalarVariable {
    /// name.
    #[serde(rename = "@name")]
    pub name: String,
    /// valueReference.
    #[serde(rename = "@valueReference")]
    pub vr: u32,
    /// description.
    #[serde(rename = "@description")]
    pub description: Option<String>,
    /// causality.
    #[serde(rename = "@causality")]
    pub causality: Option<String>,
    /// variability.
    #[serde(rename = "@variability")]
    pub variability: Option<String>,
    /// initial.
    #[serde(rename = "@initial")]
    pub initial: Option<String>,
    /// `<Real>`.
    #[serde(rename = "Real")]
    pub real: Option<TypeAttrs>,
    /// `<Integer>`.
    #[serde(rename = "Integer")]
    pub integer: Option<TypeAttrs>,
    /// `<Boolean>`.
    #[serde(rename = "Boolean")]
    pub boolean: Option<TypeAttrs>,
}

/// Attributes of the type element.
#[derive(Debug, Deserialize, Clone)]
pub struct TypeAttrs {
    /// unit.
    #[serde(rename = "@unit")]
    pub unit: Option<String>,
    /// start.
    #[serde(rename = "@start")]
    pub start: Option<String>,
    /// derivative (1-based index of the state this is the derivative of).
    #[serde(rename = "@derivative")]
    pub derivative: Option<usize>,
}

/// `<ModelStructure>`.
#[derive(Debug, Deserialize)]
pub struct ModelStructure {
    /// `<Outputs>`.
    #[serde(rename = "Outputs")]
    pub outputs: Option<Unknowns>,
    /// `<Derivatives>`.
    #[serde(rename = "Derivatives")]
    pub derivatives: Option<Unknowns>,
    /// `<InitialUnknowns>`.
    #[serde(rename = "InitialUnknowns")]
    pub initial_unknowns: Option<Unknowns>,
}

/// A list of `<Unknown>`.
#[derive(Debug, Deserialize)]
pub struct Unknowns {
    /// Entries.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// `<Unknown>`.
#[derive(Debug, Deserialize)]
pub struct Unknown {
    /// 1-based index into ModelVariables.
    #[serde(rename = "@index")]
    pub index: usize,
    /// Space-separated indices, if given.
    #[serde(rename = "@dependencies")]
    pub dependencies: Option<String>,
}

impl ModelDescription {
    /// Whether any output depends directly on an input (direct
    /// feedthrough): an output with an absent `dependencies` attribute
    /// depends on everything; a listed index that is an input counts.
    pub fn has_feedthrough(&self) -> bool {
        let vars = &self.model_variables.variables;
        let Some(outputs) = &self.model_structure.outputs else {
            return false;
        };
        outputs.unknowns.iter().any(|u| match &u.dependencies {
            None => true,
            Some(d) => d.split_whitespace().any(|i| {
                i.parse::<usize>()
                    .ok()
                    .and_then(|i| vars.get(i.wrapping_sub(1)))
                    .map(|v| v.causality.as_deref() == Some("input"))
                    .unwrap_or(false)
            }),
        })
    }

    /// The continuous states, in the order of fmi2GetContinuousStates: the
    /// variables the `Derivatives` list's entries are derivatives of.
    pub fn states(&self) -> Vec<&ScalarVariable> {
        let vars = &self.model_variables.variables;
        self.model_structure
            .derivatives
            .as_ref()
            .map(|d| {
                d.unknowns
                    .iter()
                    .map(|u| {
                        let of = vars[u.index - 1]
                            .real
                            .as_ref()
                            .and_then(|r| r.derivative)
                            .expect("a Derivatives entry has a derivative attribute");
                        &vars[of - 1]
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Names of the variables with `causality` ("input", "output", …), in order.
    pub fn names_with(&self, causality: &str) -> Vec<String> {
        self.model_variables
            .variables
            .iter()
            .filter(|v| v.causality.as_deref() == Some(causality))
            .map(|v| v.name.clone())
            .collect()
    }

    /// Parses modelDescription.xml.
    pub fn parse(xml: &str) -> Result<Self, String> {
        quick_xml::de::from_str(xml).map_err(|e| format!("modelDescription.xml: {e}"))
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables.variables.iter().find(|v| v.name == name)
    }
}

// ------------------------------------------------------------ the binary

type Component = *mut c_void;

/// The callback struct handed to fmi2Instantiate.
#[repr(C)]
struct CallbackFunctions {
    logger: Option<LoggerFn>,
    allocate: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, i32)>,
    env: *mut c_void,
}

/// The logger's C type (variadic, as fmi2CallbackLogger).
type LoggerFn = unsafe extern "C" fn(*mut c_void, Str, i32, Str, Str, ...);

/// Resolved entry points.
#[allow(missing_docs)]
pub struct Functions {
    pub fmi2GetTypesPlatform: unsafe extern "C" fn() -> Str,
    pub fmi2GetVersion: unsafe extern "C" fn() -> Str,
    pub fmi2SetDebugLogging: unsafe extern "C" fn(Component, i32, usize, *const Str) -> i32,
    pub fmi2Instantiate: unsafe extern "C" fn(Str, i32, Str, Str, *const c_void, i32, i32) -> Component,
    pub fmi2FreeInstance: unsafe extern "C" fn(Component),
    pub fmi2SetupExperiment: unsafe extern "C" fn(Component, i32, f64, f64, i32, f64) -> i32,
    pub fmi2EnterInitializationMode: unsafe extern "C" fn(Component) -> i32,
    pub fmi2ExitInitializationMode: unsafe extern "C" fn(Component) -> i32,
    pub fmi2Terminate: unsafe extern "C" fn(Component) -> i32,
    pub fmi2Reset: unsafe extern "C" fn(Component) -> i32,
    pub fmi2GetReal: unsafe extern "C" fn(Component, *const u32, usize, *mut f64) -> i32,
    pub fmi2GetInteger: unsafe extern "C" fn(Component, *const u32, usize, *mut i32) -> i32,
    pub fmi2GetBoolean: unsafe extern "C" fn(Component, *const u32, usize, *mut i32) -> i32,
    pub fmi2GetString: unsafe extern "C" fn(Component, *const u32, usize, *mut Str) -> i32,
    pub fmi2SetReal: unsafe extern "C" fn(Component, *const u32, usize, *const f64) -> i32,
    pub fmi2SetInteger: unsafe extern "C" fn(Component, *const u32, usize, *const i32) -> i32,
    pub fmi2SetBoolean: unsafe extern "C" fn(Component, *const u32, usize, *const i32) -> i32,
    pub fmi2SetString: unsafe extern "C" fn(Component, *const u32, usize, *const Str) -> i32,
    pub fmi2GetFMUstate: unsafe extern "C" fn(Component, *mut *mut c_void) -> i32,
    pub fmi2SetFMUstate: unsafe extern "C" fn(Component, *mut c_void) -> i32,
    pub fmi2FreeFMUstate: unsafe extern "C" fn(Component, *mut *mut c_void) -> i32,
    pub fmi2SerializedFMUstateSize: unsafe extern "C" fn(Component, *mut c_void, *mut usize) -> i32,
    pub fmi2SerializeFMUstate: unsafe extern "C" fn(Component, *mut c_void, *mut c_char, usize) -> i32,
    pub fmi2DeSerializeFMUstate: unsafe extern "C" fn(Component, *const c_char, usize, *mut *mut c_void) -> i32,
    pub fmi2GetDirectionalDerivative:
        unsafe extern "C" fn(Component, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> i32,
    pub fmi2SetRealInputDerivatives: unsafe extern "C" fn(Component, *const u32, usize, *const i32, *const f64) -> i32,
    pub fmi2GetRealOutputDerivatives: unsafe extern "C" fn(Component, *const u32, usize, *const i32, *mut f64) -> i32,
    pub fmi2EnterEventMode: unsafe extern "C" fn(Component) -> i32,
    pub fmi2NewDiscreteStates: unsafe extern "C" fn(Component, *mut EventInfo) -> i32,
    pub fmi2EnterContinuousTimeMode: unsafe extern "C" fn(Component) -> i32,
    pub fmi2CompletedIntegratorStep: unsafe extern "C" fn(Component, i32, *mut i32, *mut i32) -> i32,
    pub fmi2SetTime: unsafe extern "C" fn(Component, f64) -> i32,
    pub fmi2SetContinuousStates: unsafe extern "C" fn(Component, *const f64, usize) -> i32,
    pub fmi2GetDerivatives: unsafe extern "C" fn(Component, *mut f64, usize) -> i32,
    pub fmi2GetEventIndicators: unsafe extern "C" fn(Component, *mut f64, usize) -> i32,
    pub fmi2GetContinuousStates: unsafe extern "C" fn(Component, *mut f64, usize) -> i32,
    pub fmi2GetNominalsOfContinuousStates: unsafe extern "C" fn(Component, *mut f64, usize) -> i32,
    pub fmi2DoStep: unsafe extern "C" fn(Component, f64, f64, i32) -> i32,
    pub fmi2CancelStep: unsafe extern "C" fn(Component) -> i32,
    pub fmi2GetStatus: unsafe extern "C" fn(Component, i32, *mut i32) -> i32,
    pub fmi2GetRealStatus: unsafe extern "C" fn(Component, i32, *mut f64) -> i32,
    pub fmi2GetIntegerStatus: unsafe extern "C" fn(Component, i32, *mut i32) -> i32,
    pub fmi2GetBooleanStatus: unsafe extern "C" fn(Component, i32, *mut i32) -> i32,
    pub fmi2GetStringStatus: unsafe extern "C" fn(Component, i32, *mut Str) -> i32,
}

/// fmi2EventInfo.
#[repr(C)]
#[derive(Debug, Default, Clone, Copy)]
#[allow(missing_docs)]
pub struct EventInfo {
    pub new_discrete_states_needed: i32,
    pub terminate_simulation: i32,
    pub nominals_changed: i32,
    pub values_changed: i32,
    pub next_event_time_defined: i32,
    pub next_event_time: f64,
}

/// An unpacked, loaded FMU.
pub struct Fmu {
    /// Its model description.
    pub md: ModelDescription,
    /// Extraction folder.
    pub dir: PathBuf,
    /// Entry points.
    pub fns: Functions,
    by_name: HashMap<String, usize>,
    _lib: libloading::Library,
    // declared after the library: the folder goes once the binary is unloaded
    scratch: Option<Arc<Scratch>>,
}

// The library handle and function pointers are shareable; instances are not.
unsafe impl Sync for Fmu {}
unsafe impl Send for Fmu {}

/// The harness's logger. Rust cannot define C-variadic functions on
/// stable, so this takes the FMU's `"%s"` format and its one argument as
/// fixed parameters; on x86-64 System V both arrive in the same registers
/// (rdi … r9) as for the variadic call, and in the Windows x64 convention
/// the first four in rcx … r9 and the last two in the same stack slots.
/// The C importer test (tests/c/importer.c) has a genuinely variadic one.
unsafe extern "C" fn logger(env: *mut c_void, _name: Str, status: i32, category: Str, format: Str, arg: Str) {
    // SAFETY: the FMU passes the environment it was given (our log) and
    // NUL-terminated strings, as the callback's contract says
    unsafe {
        let message = if text(format) == "%s" { arg } else { format };
        record(env, status, category, message);
    }
}

impl Fmu {
    /// Unpacks `fmu` into `dir` and loads its binary for this platform
    /// ([`PLATFORM`]).
    pub fn load(fmu: &Path, dir: &Path) -> Result<Fmu, String> {
        unpack(fmu, dir)?;
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| e.to_string())?;
        let md = ModelDescription::parse(&xml)?;
        let id = md.co_simulation.model_identifier.clone();
        let so = dir.join("binaries").join(PLATFORM).join(format!("{id}.{EXTENSION}"));
        // SAFETY: loading the FMU's own binary, as every importer does.
        let lib = unsafe { libloading::Library::new(&so) }.map_err(|e| format!("{}: {e}", so.display()))?;
        let fns = unsafe {
            resolve!(
                Functions,
                lib,
                fmi2GetTypesPlatform,
                fmi2GetVersion,
                fmi2SetDebugLogging,
                fmi2Instantiate,
                fmi2FreeInstance,
                fmi2SetupExperiment,
                fmi2EnterInitializationMode,
                fmi2ExitInitializationMode,
                fmi2Terminate,
                fmi2Reset,
                fmi2GetReal,
                fmi2GetInteger,
                fmi2GetBoolean,
                fmi2GetString,
                fmi2SetReal,
                fmi2SetInteger,
                fmi2SetBoolean,
                fmi2SetString,
                fmi2GetFMUstate,
                fmi2SetFMUstate,
                fmi2FreeFMUstate,
                fmi2SerializedFMUstateSize,
                fmi2SerializeFMUstate,
                fmi2DeSerializeFMUstate,
                fmi2GetDirectionalDerivative,
                fmi2SetRealInputDerivatives,
                fmi2GetRealOutputDerivatives,
                fmi2EnterEventMode,
                fmi2NewDiscreteStates,
                fmi2EnterContinuousTimeMode,
                fmi2CompletedIntegratorStep,
                fmi2SetTime,
                fmi2SetContinuousStates,
                fmi2GetDerivatives,
                fmi2GetEventIndicators,
                fmi2GetContinuousStates,
                fmi2GetNominalsOfContinuousStates,
                fmi2DoStep,
                fmi2CancelStep,
                fmi2GetStatus,
                fmi2GetRealStatus,
                fmi2GetIntegerStatus,
                fmi2GetBooleanStatus,
                fmi2GetStringStatus,
            )
        };
        let by_name = md
            .model_variables
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        Ok(Fmu {
            md,
            dir: dir.to_path_buf(),
            fns,
            by_name,
            _lib: lib,
            scratch: None,
        })
    }

    /// As [`Fmu::load`], into `scratch`, which is removed once this FMU
    /// (and so its binary) is dropped.
    pub fn load_scratch(fmu: &Path, scratch: Scratch) -> Result<Fmu, String> {
        let dir = scratch.path().to_path_buf();
        Fmu::load_shared(fmu, &dir, Arc::new(scratch))
    }

    /// As [`Fmu::load`], into `dir` inside `scratch`; the last of those
    /// holding `scratch` removes it.
    pub fn load_shared(fmu: &Path, dir: &Path, scratch: Arc<Scratch>) -> Result<Fmu, String> {
        let mut f = Fmu::load(fmu, dir)?;
        f.scratch = Some(scratch);
        Ok(f)
    }

    /// The value references of every output, in the model description's order.
    pub fn output_vrs(&self) -> Vec<u32> {
        self.md
            .model_variables
            .variables
            .iter()
            .filter(|v| v.causality.as_deref() == Some("output"))
            .map(|v| v.vr)
            .collect()
    }

    /// Value reference of `name` (panics with the name if unknown).
    pub fn vr(&self, name: &str) -> u32 {
        let i = self.by_name.get(name).unwrap_or_else(|| panic!("no variable {name}"));
        self.md.model_variables.variables[*i].vr
    }

    /// `file:` URI of the resources folder ([`file_uri`]).
    pub fn resource_uri(&self) -> String {
        format!("{}/", file_uri(&self.dir.join("resources")))
    }

    /// fmi2Instantiate (co-simulation) with the model description's GUID.
    pub fn instantiate(&self, name: &str) -> Result<Instance<'_>, Vec<LogMessage>> {
        self.instantiate_with(name, &self.md.guid.clone(), CO_SIMULATION, Some(&self.resource_uri()))
    }

    /// fmi2Instantiate for model exchange with the model description's GUID.
    pub fn instantiate_me(&self, name: &str) -> Result<Instance<'_>, Vec<LogMessage>> {
        self.instantiate_with(name, &self.md.guid.clone(), MODEL_EXCHANGE, Some(&self.resource_uri()))
    }

    /// Number of continuous states (the model description's `Derivatives`).
    pub fn n_states(&self) -> usize {
        self.md.states().len()
    }

    /// fmi2Instantiate with a given GUID, fmuType and resource location.
    pub fn instantiate_with(
        &self,
        name: &str,
        guid: &str,
        fmu_type: i32,
        resources: Option<&str>,
    ) -> Result<Instance<'_>, Vec<LogMessage>> {
        let log: Log = Arc::new(Mutex::new(Vec::new()));
        // SAFETY: the variadic pointer type is what fmi2CallbackLogger is;
        // see `logger` for why a fixed-argument function stands in for it.
        let lg: LoggerFn = unsafe {
            std::mem::transmute::<unsafe extern "C" fn(*mut c_void, Str, i32, Str, Str, Str), LoggerFn>(logger)
        };
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(lg),
            allocate: None,
            free: None,
            step_finished: None,
            env: Arc::as_ptr(&log) as *mut c_void,
        });
        let cname = CString::new(name).expect("name");
        let cguid = CString::new(guid).expect("guid");
        let cres = resources.map(|r| CString::new(r).expect("uri"));
        let c = unsafe {
            (self.fns.fmi2Instantiate)(
                cname.as_ptr(),
                fmu_type,
                cguid.as_ptr(),
                cres.as_ref().map(|c| c.as_ptr()).unwrap_or(std::ptr::null()),
                &*callbacks as *const CallbackFunctions as *const c_void,
                0,
                1,
            )
        };
        if c.is_null() {
            return Err(log.lock().expect("log").clone());
        }
        Ok(Instance {
            fmu: self,
            c,
            log,
            _callbacks: callbacks,
        })
    }
}

/// An FMU state handle (fmi2FMUstate), owned by the instance that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FmuState(*mut c_void);

/// One instance, freed on drop.
pub struct Instance<'a> {
    /// The FMU.
    pub fmu: &'a Fmu,
    /// The component pointer.
    pub c: *mut c_void,
    log: Log,
    _callbacks: Box<CallbackFunctions>,
}

// An instance may be moved to another thread (docs/fmus.md §3), never shared.
unsafe impl Send for Instance<'_> {}

impl Instance<'_> {
    /// Messages logged so far (and clears them).
    pub fn take_log(&self) -> Vec<LogMessage> {
        std::mem::take(&mut *self.log.lock().expect("log"))
    }

    /// Asserts that `status` is fmi2Error and that a logged message holds
    /// all of `words` (the variable and the reason); clears the log.
    pub fn assert_error_naming(&self, status: i32, words: &[&str]) {
        assert_eq!(status, ERROR, "{words:?}");
        assert!(
            self.logged(words),
            "expected a message with {words:?}, got {:?}",
            self.take_log()
        );
        self.take_log();
    }

    /// Whether some message so far contains all of `words`.
    pub fn logged(&self, words: &[&str]) -> bool {
        self.log
            .lock()
            .expect("log")
            .iter()
            .any(|m| words.iter().all(|w| m.message.contains(w)))
    }

    /// fmi2SetupExperiment.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> i32 {
        unsafe { (self.fmu.fns.fmi2SetupExperiment)(self.c, 0, 0.0, start, stop.is_some() as i32, stop.unwrap_or(0.0)) }
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_init(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi2EnterInitializationMode)(self.c) }
    }

    /// fmi2ExitInitializationMode.
    pub fn exit_init(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi2ExitInitializationMode)(self.c) }
    }

    /// Setup, enter and exit initialization; panics on failure.
    pub fn initialize(&self, start: f64) {
        assert_eq!(self.setup(start, None), OK);
        assert_eq!(self.enter_init(), OK);
        assert_eq!(self.exit_init(), OK, "{:?}", self.take_log());
    }

    /// fmi2DoStep.
    pub fn do_step(&self, t: f64, h: f64) -> i32 {
        unsafe { (self.fmu.fns.fmi2DoStep)(self.c, t, h, 1) }
    }

    /// fmi2Terminate.
    pub fn terminate(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi2Terminate)(self.c) }
    }

    /// fmi2Reset.
    pub fn reset(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi2Reset)(self.c) }
    }

    /// fmi2SetReal by value references.
    pub fn set_real_vr(&self, vrs: &[u32], v: &[f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }

    /// fmi2GetReal by value references.
    pub fn get_real_vr(&self, vrs: &[u32], v: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) }
    }

    /// fmi2SetRealInputDerivatives by value references.
    pub fn set_input_derivatives_vr(&self, vrs: &[u32], orders: &[i32], v: &[f64]) -> i32 {
        assert!(vrs.len() == orders.len() && vrs.len() == v.len());
        unsafe {
            (self.fmu.fns.fmi2SetRealInputDerivatives)(self.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), v.as_ptr())
        }
    }

    /// fmi2GetRealOutputDerivatives by value references.
    pub fn get_output_derivatives_vr(&self, vrs: &[u32], orders: &[i32], v: &mut [f64]) -> i32 {
        assert!(vrs.len() == orders.len() && vrs.len() == v.len());
        unsafe {
            (self.fmu.fns.fmi2GetRealOutputDerivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                v.as_mut_ptr(),
            )
        }
    }

    /// fmi2SetInteger by value references.
    pub fn set_integer_vr(&self, vrs: &[u32], v: &[i32]) -> i32 {
        unsafe { (self.fmu.fns.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }

    /// fmi2SetBoolean by value references.
    pub fn set_boolean_vr(&self, vrs: &[u32], v: &[bool]) -> i32 {
        let b: Vec<i32> = v.iter().map(|x| *x as i32).collect();
        unsafe { (self.fmu.fns.fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), b.as_ptr()) }
    }

    /// Sets Real variables by name.
    pub fn set_real(&self, pairs: &[(&str, f64)]) -> i32 {
        let vrs: Vec<u32> = pairs.iter().map(|(n, _)| self.fmu.vr(n)).collect();
        let vals: Vec<f64> = pairs.iter().map(|(_, v)| *v).collect();
        self.set_real_vr(&vrs, &vals)
    }

    /// Reads Real variables by name (panics on a non-OK status).
    pub fn get_real(&self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|n| self.fmu.vr(n)).collect();
        let mut out = vec![f64::NAN; vrs.len()];
        let s = self.get_real_vr(&vrs, &mut out);
        assert_eq!(s, OK, "fmi2GetReal {names:?}: {:?}", self.take_log());
        out
    }

    /// Reads one Boolean variable by name (panics on a non-OK status).
    pub fn get_boolean_named(&self, name: &str) -> bool {
        let vr = [self.fmu.vr(name)];
        let mut v = [0i32];
        let s = unsafe { (self.fmu.fns.fmi2GetBoolean)(self.c, vr.as_ptr(), 1, v.as_mut_ptr()) };
        assert_eq!(s, OK, "fmi2GetBoolean {name}: {:?}", self.take_log());
        v[0] != 0
    }

    /// Sets Integer variables by name.
    pub fn set_integer(&self, pairs: &[(&str, i32)]) -> i32 {
        let vrs: Vec<u32> = pairs.iter().map(|(n, _)| self.fmu.vr(n)).collect();
        let vals: Vec<i32> = pairs.iter().map(|(_, v)| *v).collect();
        unsafe { (self.fmu.fns.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    /// Sets Boolean variables by name.
    pub fn set_boolean(&self, pairs: &[(&str, bool)]) -> i32 {
        let vrs: Vec<u32> = pairs.iter().map(|(n, _)| self.fmu.vr(n)).collect();
        let vals: Vec<i32> = pairs.iter().map(|(_, v)| *v as i32).collect();
        unsafe { (self.fmu.fns.fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    /// fmi2GetFMUstate into a new state.
    pub fn get_state(&self) -> FmuState {
        let mut s: *mut c_void = std::ptr::null_mut();
        assert_eq!(unsafe { (self.fmu.fns.fmi2GetFMUstate)(self.c, &mut s) }, OK);
        FmuState(s)
    }

    /// fmi2SetFMUstate.
    pub fn set_state(&self, s: FmuState) -> i32 {
        unsafe { (self.fmu.fns.fmi2SetFMUstate)(self.c, s.0) }
    }

    /// fmi2FreeFMUstate.
    pub fn free_state(&self, s: FmuState) -> i32 {
        let mut p = s.0;
        unsafe { (self.fmu.fns.fmi2FreeFMUstate)(self.c, &mut p) }
    }

    /// Serializes a state.
    pub fn serialize(&self, state: FmuState) -> Vec<u8> {
        let s = state.0;
        let mut n = 0usize;
        assert_eq!(
            unsafe { (self.fmu.fns.fmi2SerializedFMUstateSize)(self.c, s, &mut n) },
            OK
        );
        let mut buf = vec![0u8; n];
        let st = unsafe { (self.fmu.fns.fmi2SerializeFMUstate)(self.c, s, buf.as_mut_ptr() as *mut c_char, n) };
        assert_eq!(st, OK);
        buf
    }

    /// fmi2SerializeFMUstate into `buf`, whatever its size; the status.
    pub fn serialize_into(&self, state: FmuState, buf: &mut [u8]) -> i32 {
        unsafe { (self.fmu.fns.fmi2SerializeFMUstate)(self.c, state.0, buf.as_mut_ptr() as *mut c_char, buf.len()) }
    }

    /// Deserializes bytes into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<FmuState, i32> {
        let mut s: *mut c_void = std::ptr::null_mut();
        let st = unsafe {
            (self.fmu.fns.fmi2DeSerializeFMUstate)(self.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s)
        };
        if st == OK { Ok(FmuState(s)) } else { Err(st) }
    }
}

/// Model exchange and directional derivatives.
impl Instance<'_> {
    /// fmi2EnterEventMode.
    pub fn enter_event_mode(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi2EnterEventMode)(self.c) }
    }

    /// fmi2NewDiscreteStates.
    pub fn new_discrete_states(&self) -> (i32, EventInfo) {
        let mut info = EventInfo::default();
        let s = unsafe { (self.fmu.fns.fmi2NewDiscreteStates)(self.c, &mut info) };
        (s, info)
    }

    /// fmi2EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&self) -> i32 {
        unsafe { (self.fmu.fns.fmi2EnterContinuousTimeMode)(self.c) }
    }

    /// fmi2CompletedIntegratorStep: (status, enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&self) -> (i32, bool, bool) {
        let (mut e, mut t) = (7, 7);
        let s = unsafe { (self.fmu.fns.fmi2CompletedIntegratorStep)(self.c, 1, &mut e, &mut t) };
        (s, e != 0, t != 0)
    }

    /// fmi2SetTime.
    pub fn set_time(&self, t: f64) -> i32 {
        unsafe { (self.fmu.fns.fmi2SetTime)(self.c, t) }
    }

    /// fmi2SetContinuousStates.
    pub fn set_states(&self, x: &[f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi2SetContinuousStates)(self.c, x.as_ptr(), x.len()) }
    }

    /// fmi2GetContinuousStates.
    pub fn get_states(&self, x: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi2GetContinuousStates)(self.c, x.as_mut_ptr(), x.len()) }
    }

    /// fmi2GetDerivatives.
    pub fn get_derivatives(&self, dx: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi2GetDerivatives)(self.c, dx.as_mut_ptr(), dx.len()) }
    }

    /// fmi2GetEventIndicators.
    pub fn get_event_indicators(&self, z: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi2GetEventIndicators)(self.c, z.as_mut_ptr(), z.len()) }
    }

    /// fmi2GetNominalsOfContinuousStates.
    pub fn get_nominals(&self, x: &mut [f64]) -> i32 {
        unsafe { (self.fmu.fns.fmi2GetNominalsOfContinuousStates)(self.c, x.as_mut_ptr(), x.len()) }
    }

    /// fmi2GetDirectionalDerivative by value references.
    pub fn directional_vr(&self, unknown: &[u32], known: &[u32], seed: &[f64], out: &mut [f64]) -> i32 {
        assert!(known.len() == seed.len() && unknown.len() == out.len());
        unsafe {
            (self.fmu.fns.fmi2GetDirectionalDerivative)(
                self.c,
                unknown.as_ptr(),
                unknown.len(),
                known.as_ptr(),
                known.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        }
    }

    /// Model exchange initialization as an importer does it: setup, enter
    /// and exit initialization, the event iteration, then continuous-time
    /// mode; panics on failure.
    pub fn initialize_me(&self, start: f64) {
        self.initialize(start);
        let (s, info) = self.new_discrete_states();
        assert_eq!(s, OK, "{:?}", self.take_log());
        assert_eq!(info.new_discrete_states_needed, 0);
        assert_eq!(self.enter_continuous_time_mode(), OK, "{:?}", self.take_log());
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.fns.fmi2FreeInstance)(self.c) }
    }
}

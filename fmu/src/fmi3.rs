//! The C types of the FMI 3.0 API (fmi3PlatformTypes.h,
//! fmi3FunctionTypes.h), and the FMI 3.0 names of what the shared
//! [`crate::instance`] layer says in FMI 2.0 words.

#![allow(non_camel_case_types, non_snake_case, dead_code)]

use std::ffi::{c_char, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float64 = f64;
pub type fmi3Int32 = i32;
/// C99 `bool`: read as a byte (any nonzero value is true), written as 0 or 1.
pub type fmi3Boolean = u8;
pub type fmi3String = *const c_char;
pub type fmi3Byte = u8;

/// fmi3Status (the same values as fmi2Status, without fmi2Pending).
pub type fmi3Status = i32;

/// fmi3DependencyKind.
pub type fmi3DependencyKind = i32;
/// fmi3IntervalQualifier.
pub type fmi3IntervalQualifier = i32;

/// The importer's logger (not variadic in FMI 3.0).
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;

/// The intermediate-update callback (never called: the FMU does not
/// provide intermediate updates).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        f64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut f64,
    ),
>;

/// Scheduled execution's callbacks (not supported; only their types).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// The FMI 3.0 name of an FMI 2.0 function (or term) in a message.
fn renamed(word: &str, instantiate: &'static str) -> Option<&'static str> {
    Some(match word {
        "fmi2Instantiate" => instantiate,
        "fmi2GetReal" => "fmi3GetFloat64",
        "fmi2SetReal" => "fmi3SetFloat64",
        "fmi2GetInteger" => "fmi3GetInt32",
        "fmi2SetInteger" => "fmi3SetInt32",
        "fmi2SetupExperiment" => "fmi3EnterInitializationMode",
        "fmi2GetDerivatives" => "fmi3GetContinuousStateDerivatives",
        "fmi2NewDiscreteStates" => "fmi3UpdateDiscreteStates",
        "fmi2GetRealOutputDerivatives" => "fmi3GetOutputDerivatives",
        "fmi2SetRealInputDerivatives" => "fmi3SetFloat64 (der(…))",
        "fmi2GetFMUstate" => "fmi3GetFMUState",
        "fmi2SetFMUstate" => "fmi3SetFMUState",
        "fmi2FreeFMUstate" => "fmi3FreeFMUState",
        "fmi2SerializedFMUstateSize" => "fmi3SerializedFMUStateSize",
        "fmi2SerializeFMUstate" => "fmi3SerializeFMUState",
        "fmi2DeSerializeFMUstate" => "fmi3DeserializeFMUState",
        "fmuResourceLocation" => "resourcePath",
        "fmi2Error" => "fmi3Error",
        "fmi2Discard" => "fmi3Discard",
        "fmi2OK" => "fmi3OK",
        "FMUstate" => "FMUState",
        _ => return None,
    })
}

/// `message` in FMI 3.0 words: every FMI 2.0 function name replaced by its
/// FMI 3.0 counterpart (`fmi2Foo` → `fmi3Foo` where the name is kept).
pub fn in_fmi3_words(message: &str, instantiate: &'static str) -> String {
    let mut out = String::with_capacity(message.len() + 16);
    let mut rest = message;
    while !rest.is_empty() {
        let start = rest.find(|c: char| c.is_ascii_alphanumeric()).unwrap_or(rest.len());
        out.push_str(&rest[..start]);
        rest = &rest[start..];
        let end = rest.find(|c: char| !c.is_ascii_alphanumeric()).unwrap_or(rest.len());
        let word = &rest[..end];
        match renamed(word, instantiate) {
            Some(r) => out.push_str(r),
            None if word.starts_with("fmi2") => {
                out.push_str("fmi3");
                out.push_str(&word[4..]);
            }
            None => out.push_str(word),
        }
        rest = &rest[end..];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::in_fmi3_words;

    #[test]
    fn messages_speak_fmi3() {
        assert_eq!(
            in_fmi3_words(
                "fmi2SetReal: limb.k[3] = -1: must be > 0 (see fmi2GetReal)",
                "fmi3InstantiateCoSimulation"
            ),
            "fmi3SetFloat64: limb.k[3] = -1: must be > 0 (see fmi3GetFloat64)"
        );
        assert_eq!(
            in_fmi3_words(
                "fmi2Instantiate: fmuResourceLocation \"x\"",
                "fmi3InstantiateModelExchange"
            ),
            "fmi3InstantiateModelExchange: resourcePath \"x\""
        );
        assert_eq!(
            in_fmi3_words("fmi2EnterEventMode first", "-"),
            "fmi3EnterEventMode first"
        );
    }
}

//! The C types of the FMI 3.0 API (fmi3PlatformTypes.h,
//! fmi3FunctionTypes.h).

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

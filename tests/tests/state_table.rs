//! The FMI 2.0 co-simulation state table (§4.2.4), walked whole: every
//! function of the C API in every state this FMU can be in (instantiated,
//! initialization mode, stepComplete, stepFailed, terminated, error), for
//! all four FMUs. A call the table allows must not be refused as an
//! illegal call sequence (it may still fail for its arguments, as
//! fmi2GetDirectionalDerivative where it is not provided); a call it does
//! not allow must be fmi2Error with "Illegal call sequence".

use fmi_harness::*;
use std::ffi::{c_char, c_void};
use std::ptr::{null, null_mut};

use Phase::*;

const PHASES: [Phase; 6] = [
    Instantiated,
    Initialization,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
];

/// Brings a fresh instance into `phase`; returns the time it is at.
fn enter(i: &Instance, phase: Phase) -> f64 {
    match phase {
        Instantiated => 0.0,
        Initialization => {
            assert_eq!(i.setup(0.0, Some(0.01)), OK);
            assert_eq!(i.enter_init(), OK);
            0.0
        }
        StepComplete | StepFailed | Terminated => {
            assert_eq!(i.setup(0.0, Some(0.01)), OK);
            assert_eq!(i.enter_init(), OK);
            assert_eq!(i.exit_init(), OK);
            assert_eq!(i.do_step(0.0, 0.004), OK);
            if phase == StepFailed {
                assert_eq!(i.do_step(0.004, 0.01), DISCARD);
            }
            if phase == Terminated {
                assert_eq!(i.terminate(), OK);
            }
            0.004
        }
        Error => {
            // an illegal call puts the instance into the error state
            assert_eq!(i.exit_init(), ERROR);
            0.0
        }
    }
}

type Call = fn(&Instance, f64, *mut c_void) -> i32;

/// Every function with valid arguments, and the states the table allows it in.
fn calls() -> Vec<(&'static str, Call, &'static [Phase])> {
    const LIVE: &[Phase] = &[
        Instantiated,
        Initialization,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ];
    const GET: &[Phase] = &[Initialization, StepComplete, StepFailed, Terminated, Error];
    const SET: &[Phase] = &[Instantiated, Initialization, StepComplete];
    const STATUS: &[Phase] = &[StepComplete, StepFailed, Terminated];
    vec![
        (
            "fmi2SetDebugLogging",
            |i, _, _| unsafe { (i.fmu.fns.fmi2SetDebugLogging)(i.c, 1, 0, null()) },
            LIVE,
        ),
        ("fmi2SetupExperiment", |i, _, _| i.setup(0.0, None), &[Instantiated]),
        ("fmi2EnterInitializationMode", |i, _, _| i.enter_init(), &[Instantiated]),
        ("fmi2ExitInitializationMode", |i, _, _| i.exit_init(), &[Initialization]),
        ("fmi2Terminate", |i, _, _| i.terminate(), &[StepComplete, StepFailed]),
        ("fmi2Reset", |i, _, _| i.reset(), LIVE),
        (
            "fmi2GetReal",
            |i, _, _| {
                let out = i.fmu.md.names_with("output");
                let mut v = [0.0];
                i.get_real_vr(&[i.fmu.vr(&out[0])], &mut v)
            },
            GET,
        ),
        (
            "fmi2GetInteger",
            |i, _, _| unsafe { (i.fmu.fns.fmi2GetInteger)(i.c, null(), 0, null_mut()) },
            GET,
        ),
        (
            "fmi2GetBoolean",
            |i, _, _| unsafe { (i.fmu.fns.fmi2GetBoolean)(i.c, null(), 0, null_mut()) },
            GET,
        ),
        (
            "fmi2GetString",
            |i, _, _| unsafe { (i.fmu.fns.fmi2GetString)(i.c, null(), 0, null_mut()) },
            GET,
        ),
        (
            "fmi2SetReal",
            |i, _, _| {
                let inp = i.fmu.md.names_with("input");
                i.set_real_vr(&[i.fmu.vr(&inp[0])], &[0.5])
            },
            SET,
        ),
        (
            "fmi2SetInteger",
            |i, _, _| unsafe { (i.fmu.fns.fmi2SetInteger)(i.c, null(), 0, null()) },
            SET,
        ),
        (
            "fmi2SetBoolean",
            |i, _, _| unsafe { (i.fmu.fns.fmi2SetBoolean)(i.c, null(), 0, null()) },
            SET,
        ),
        (
            "fmi2SetString",
            |i, _, _| unsafe { (i.fmu.fns.fmi2SetString)(i.c, null(), 0, null()) },
            SET,
        ),
        (
            "fmi2GetFMUstate",
            |i, _, _| {
                let mut s = null_mut();
                unsafe { (i.fmu.fns.fmi2GetFMUstate)(i.c, &mut s) }
            },
            LIVE,
        ),
        (
            "fmi2SetFMUstate",
            |i, _, s| unsafe { (i.fmu.fns.fmi2SetFMUstate)(i.c, s) },
            LIVE,
        ),
        (
            "fmi2FreeFMUstate",
            |i, _, s| {
                let mut s = s;
                unsafe { (i.fmu.fns.fmi2FreeFMUstate)(i.c, &mut s) }
            },
            LIVE,
        ),
        (
            "fmi2SerializedFMUstateSize",
            |i, _, s| {
                let mut n = 0;
                unsafe { (i.fmu.fns.fmi2SerializedFMUstateSize)(i.c, s, &mut n) }
            },
            LIVE,
        ),
        (
            "fmi2SerializeFMUstate",
            |i, _, s| {
                let mut buf = vec![0u8; 1 << 16];
                unsafe { (i.fmu.fns.fmi2SerializeFMUstate)(i.c, s, buf.as_mut_ptr() as *mut c_char, buf.len()) }
            },
            LIVE,
        ),
        (
            "fmi2DeSerializeFMUstate",
            |i, _, s| {
                let mut n = 0;
                let mut buf = vec![0u8; 1 << 16];
                unsafe {
                    assert_eq!((i.fmu.fns.fmi2SerializedFMUstateSize)(i.c, s, &mut n), OK);
                    assert_eq!(
                        (i.fmu.fns.fmi2SerializeFMUstate)(i.c, s, buf.as_mut_ptr() as *mut c_char, n),
                        OK
                    );
                }
                let mut out = null_mut();
                unsafe { (i.fmu.fns.fmi2DeSerializeFMUstate)(i.c, buf.as_ptr() as *const c_char, n, &mut out) }
            },
            LIVE,
        ),
        (
            "fmi2GetDirectionalDerivative",
            |i, _, _| unsafe {
                (i.fmu.fns.fmi2GetDirectionalDerivative)(i.c, null(), 0, null(), 0, null(), null_mut())
            },
            GET,
        ),
        (
            "fmi2SetRealInputDerivatives",
            |i, _, _| unsafe { (i.fmu.fns.fmi2SetRealInputDerivatives)(i.c, null(), 0, null(), null()) },
            SET,
        ),
        (
            "fmi2GetRealOutputDerivatives",
            |i, _, _| unsafe { (i.fmu.fns.fmi2GetRealOutputDerivatives)(i.c, null(), 0, null(), null_mut()) },
            &[StepComplete, StepFailed, Terminated, Error],
        ),
        ("fmi2DoStep", |i, t, _| i.do_step(t, 0.001), &[StepComplete]),
        (
            "fmi2CancelStep",
            |i, _, _| unsafe { (i.fmu.fns.fmi2CancelStep)(i.c) },
            &[],
        ),
        (
            "fmi2GetStatus",
            |i, _, _| {
                let mut v = 0;
                unsafe { (i.fmu.fns.fmi2GetStatus)(i.c, 0, &mut v) }
            },
            STATUS,
        ),
        (
            "fmi2GetRealStatus",
            |i, _, _| {
                let mut v = 0.0;
                unsafe { (i.fmu.fns.fmi2GetRealStatus)(i.c, 2, &mut v) }
            },
            STATUS,
        ),
        (
            "fmi2GetIntegerStatus",
            |i, _, _| {
                let mut v = 0;
                unsafe { (i.fmu.fns.fmi2GetIntegerStatus)(i.c, 0, &mut v) }
            },
            STATUS,
        ),
        (
            "fmi2GetBooleanStatus",
            |i, _, _| {
                let mut v = 0;
                unsafe { (i.fmu.fns.fmi2GetBooleanStatus)(i.c, 3, &mut v) }
            },
            STATUS,
        ),
        (
            "fmi2GetStringStatus",
            |i, _, _| {
                let mut v = null();
                unsafe { (i.fmu.fns.fmi2GetStringStatus)(i.c, 0, &mut v) }
            },
            STATUS,
        ),
    ]
}

#[test]
fn every_function_in_every_state_as_the_table_says() {
    let mut checked = 0;
    for id in ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"] {
        let fmu = load_built(id, "table");
        for (name, call, allowed) in calls() {
            for phase in PHASES {
                let i = fmu.instantiate("table").unwrap();
                // a state of this instance, taken before anything else
                let mut s = null_mut();
                assert_eq!(unsafe { (fmu.fns.fmi2GetFMUstate)(i.c, &mut s) }, OK);
                let t = enter(&i, phase);
                i.take_log();
                let status = call(&i, t, s);
                let refused = i.logged(&["Illegal call sequence"]);
                assert_state_table_case((id, name, phase), allowed.contains(&phase), status, refused, || {
                    i.take_log()
                });
                checked += 1;
            }
        }
    }
    println!("{checked} (FMU, function, state) cases");
}

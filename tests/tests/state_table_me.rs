//! The FMI 2.0 model-exchange state table (§3.2.3), walked whole: every
//! function of the C API in every state a model-exchange instance can be
//! in (instantiated, initialization mode, event mode, continuous-time mode,
//! terminated, error), for all four FMUs. A call the table allows must not
//! be refused as an illegal call sequence; a call it does not allow must be
//! fmi2Error with "Illegal call sequence" — or, for a co-simulation
//! function, with the message that this instance is for model exchange.

use fmi_harness::*;
use std::ffi::{c_char, c_void};
use std::ptr::{null, null_mut};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Me {
    Instantiated,
    Initialization,
    Event,
    Continuous,
    Terminated,
    Error,
}
use Me::*;

const PHASES: [Me; 6] = [Instantiated, Initialization, Event, Continuous, Terminated, Error];

/// Brings a fresh model-exchange instance into `phase`.
fn enter(i: &Instance, phase: Me) {
    match phase {
        Instantiated => {}
        Initialization => {
            assert_eq!(i.setup(0.0, None), OK);
            assert_eq!(i.enter_init(), OK);
        }
        Event | Continuous | Terminated => {
            i.initialize(0.0);
            if phase == Continuous {
                assert_eq!(i.enter_continuous_time_mode(), OK);
            }
            if phase == Terminated {
                assert_eq!(i.terminate(), OK);
            }
        }
        Error => assert_eq!(i.exit_init(), ERROR),
    }
}

type Call = fn(&Instance, *mut c_void) -> i32;

/// Every function with valid arguments and the states the table allows it
/// in (an empty list: a co-simulation function).
fn calls() -> Vec<(&'static str, Call, &'static [Me])> {
    const LIVE: &[Me] = &[Instantiated, Initialization, Event, Continuous, Terminated, Error];
    const GET: &[Me] = &[Initialization, Event, Continuous, Terminated, Error];
    const SET_REAL: &[Me] = &[Instantiated, Initialization, Event, Continuous];
    const SET_DISCRETE: &[Me] = &[Instantiated, Initialization, Event];
    const AFTER_INIT: &[Me] = &[Event, Continuous, Terminated, Error];
    vec![
        (
            "fmi2SetDebugLogging",
            |i, _| unsafe { (i.fmu.fns.fmi2SetDebugLogging)(i.c, 1, 0, null()) },
            LIVE,
        ),
        ("fmi2SetupExperiment", |i, _| i.setup(0.0, None), &[Instantiated]),
        ("fmi2EnterInitializationMode", |i, _| i.enter_init(), &[Instantiated]),
        ("fmi2ExitInitializationMode", |i, _| i.exit_init(), &[Initialization]),
        ("fmi2Terminate", |i, _| i.terminate(), &[Event, Continuous]),
        ("fmi2Reset", |i, _| i.reset(), LIVE),
        (
            "fmi2GetReal",
            |i, _| {
                let out = i.fmu.md.names_with("output");
                let mut v = [0.0];
                i.get_real_vr(&[i.fmu.vr(&out[0])], &mut v)
            },
            GET,
        ),
        (
            "fmi2GetInteger",
            |i, _| unsafe { (i.fmu.fns.fmi2GetInteger)(i.c, null(), 0, null_mut()) },
            GET,
        ),
        (
            "fmi2GetBoolean",
            |i, _| unsafe { (i.fmu.fns.fmi2GetBoolean)(i.c, null(), 0, null_mut()) },
            GET,
        ),
        (
            "fmi2SetReal",
            |i, _| {
                let inp = i.fmu.md.names_with("input");
                i.set_real_vr(&[i.fmu.vr(&inp[0])], &[0.5])
            },
            SET_REAL,
        ),
        (
            "fmi2SetInteger",
            |i, _| unsafe { (i.fmu.fns.fmi2SetInteger)(i.c, null(), 0, null()) },
            SET_DISCRETE,
        ),
        (
            "fmi2SetBoolean",
            |i, _| unsafe { (i.fmu.fns.fmi2SetBoolean)(i.c, null(), 0, null()) },
            SET_DISCRETE,
        ),
        (
            "fmi2GetFMUstate",
            |i, _| {
                let mut s = null_mut();
                unsafe { (i.fmu.fns.fmi2GetFMUstate)(i.c, &mut s) }
            },
            LIVE,
        ),
        (
            "fmi2SetFMUstate",
            |i, s| unsafe { (i.fmu.fns.fmi2SetFMUstate)(i.c, s) },
            LIVE,
        ),
        (
            "fmi2SerializeFMUstate",
            |i, s| {
                let mut buf = vec![0u8; 1 << 16];
                unsafe { (i.fmu.fns.fmi2SerializeFMUstate)(i.c, s, buf.as_mut_ptr() as *mut c_char, buf.len()) }
            },
            LIVE,
        ),
        (
            "fmi2GetDirectionalDerivative",
            |i, _| unsafe { (i.fmu.fns.fmi2GetDirectionalDerivative)(i.c, null(), 0, null(), 0, null(), null_mut()) },
            GET,
        ),
        ("fmi2EnterEventMode", |i, _| i.enter_event_mode(), &[Event, Continuous]),
        ("fmi2NewDiscreteStates", |i, _| i.new_discrete_states().0, &[Event]),
        (
            "fmi2EnterContinuousTimeMode",
            |i, _| i.enter_continuous_time_mode(),
            &[Event],
        ),
        (
            "fmi2CompletedIntegratorStep",
            |i, _| i.completed_integrator_step().0,
            &[Continuous],
        ),
        ("fmi2SetTime", |i, _| i.set_time(0.0), &[Event, Continuous]),
        (
            "fmi2SetContinuousStates",
            |i, _| i.set_states(&vec![0.0; i.fmu.n_states()]),
            &[Continuous],
        ),
        (
            "fmi2GetDerivatives",
            |i, _| i.get_derivatives(&mut vec![0.0; i.fmu.n_states()]),
            AFTER_INIT,
        ),
        ("fmi2GetEventIndicators", |i, _| i.get_event_indicators(&mut []), GET),
        (
            "fmi2GetContinuousStates",
            |i, _| i.get_states(&mut vec![0.0; i.fmu.n_states()]),
            GET,
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            |i, _| i.get_nominals(&mut vec![0.0; i.fmu.n_states()]),
            &[Instantiated, Event, Continuous, Terminated, Error],
        ),
        // co-simulation functions: refused in every state
        ("fmi2DoStep", |i, _| i.do_step(0.0, 0.001), &[]),
        (
            "fmi2SetRealInputDerivatives",
            |i, _| unsafe { (i.fmu.fns.fmi2SetRealInputDerivatives)(i.c, null(), 0, null(), null()) },
            &[],
        ),
        (
            "fmi2GetRealOutputDerivatives",
            |i, _| unsafe { (i.fmu.fns.fmi2GetRealOutputDerivatives)(i.c, null(), 0, null(), null_mut()) },
            &[],
        ),
        (
            "fmi2GetRealStatus",
            |i, _| {
                let mut v = 0.0;
                unsafe { (i.fmu.fns.fmi2GetRealStatus)(i.c, 2, &mut v) }
            },
            &[],
        ),
    ]
}

#[test]
fn every_function_in_every_model_exchange_state_as_the_table_says() {
    let mut checked = 0;
    for id in ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"] {
        let fmu = load_built(id, "table-me");
        for (name, call, allowed) in calls() {
            for phase in PHASES {
                let i = fmu.instantiate_me("table").unwrap();
                let mut s = null_mut();
                assert_eq!(unsafe { (fmu.fns.fmi2GetFMUstate)(i.c, &mut s) }, OK);
                enter(&i, phase);
                i.take_log();
                let status = call(&i, s);
                let refused = i.logged(&["Illegal call sequence"]) || i.logged(&["instance is for model exchange"]);
                assert_state_table_case((id, name, phase), allowed.contains(&phase), status, refused, || {
                    i.take_log()
                });
                checked += 1;
            }
        }
    }
    println!("{checked} (FMU, function, state) cases");
}

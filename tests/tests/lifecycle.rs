//! The built FMU through its C API: exports, lifecycle, the state machine's
//! illegal calls, bad inputs, GUID and type checks, the model description
//! against the variable table.

use fmi_harness::*;
use isolator_fmu::variables::{Causality, Kind, ModelKind, Start, describe};
use isolator_model::IsolatorConfig;
use std::ptr::null_mut;

#[test]
fn every_fmi2_function_is_exported_and_identifies_itself() {
    let fmu = load_default("exports");
    // Fmu::load resolved all 44 symbols or failed
    let p = unsafe { std::ffi::CStr::from_ptr((fmu.fns.fmi2GetTypesPlatform)()) };
    assert_eq!(p.to_str().unwrap(), "default");
    let v = unsafe { std::ffi::CStr::from_ptr((fmu.fns.fmi2GetVersion)()) };
    assert_eq!(v.to_str().unwrap(), "2.0");
    assert_eq!(isolator_fmu::ffi2::EXPORTED.len(), 44);
}

#[test]
fn full_lifecycle_with_logging_of_events() {
    let fmu = load_default("life");
    let i = fmu.instantiate("life").expect("instantiates");
    assert_eq!(i.setup(0.0, Some(1.0)), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.set_real(&[("source.Fz", 10.0)]), OK);
    assert_eq!(i.exit_init(), OK);
    assert!(i.logged(&["model assembled", "84 states"]), "{:?}", i.take_log());
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(i.do_step(t, 0.01), OK);
        t += 0.01;
    }
    let v = i.get_real(&["source.vz", "limb[1].f", "energy.in"]);
    assert!(v.iter().all(|x| x.is_finite()));
    assert!(v[2] > 0.0, "a downward force does positive work");
    assert_eq!(i.terminate(), OK);
    // Get after terminate is legal
    i.get_real(&["limb[1].f"]);
    assert_eq!(i.reset(), OK);
    i.initialize(0.0);
}

fn illegal(i: &Instance, status: i32, what: &str) {
    assert_eq!(status, ERROR, "{what} must be refused");
    assert!(i.logged(&["Illegal call sequence"]), "{what}: {:?}", i.take_log());
    i.take_log();
}

#[test]
fn illegal_calls_are_refused_with_the_standard_message() {
    let fmu = load_default("illegal");
    let check = |what: &str, f: &dyn Fn(&Instance) -> i32, setup: &dyn Fn(&Instance)| {
        let i = fmu.instantiate(what).unwrap();
        setup(&i);
        i.take_log();
        illegal(&i, f(&i), what);
        // after an fmi2Error: only Get*, Reset, SetFMUstate, FreeInstance
        assert_eq!(i.do_step(0.0, 0.1), ERROR, "{what}: DoStep after an error");
        assert_eq!(i.reset(), OK, "{what}: Reset after an error");
        i.initialize(0.0);
        assert_eq!(i.do_step(0.0, 0.1), OK, "{what}: usable after Reset");
    };
    let none = |_: &Instance| {};
    let init = |i: &Instance| {
        i.setup(0.0, None);
        i.enter_init();
    };
    let stepping = |i: &Instance| i.initialize(0.0);
    let terminated = |i: &Instance| {
        i.initialize(0.0);
        i.terminate();
    };
    check("DoStep before initialization", &|i| i.do_step(0.0, 0.1), &none);
    check("ExitInitializationMode before Enter", &|i| i.exit_init(), &none);
    check(
        "GetReal when instantiated",
        &|i| {
            let mut v = [0.0];
            i.get_real_vr(&[i.fmu.vr("limb[1].f")], &mut v)
        },
        &none,
    );
    check("Terminate when instantiated", &|i| i.terminate(), &none);
    check("EnterInitializationMode twice", &|i| i.enter_init(), &init);
    check("DoStep in initialization mode", &|i| i.do_step(0.0, 0.1), &init);
    check(
        "SetupExperiment after initialization",
        &|i| i.setup(0.0, None),
        &stepping,
    );
    check("EnterInitializationMode when stepping", &|i| i.enter_init(), &stepping);
    check("DoStep after Terminate", &|i| i.do_step(0.0, 0.1), &terminated);
    check(
        "SetReal after Terminate",
        &|i| i.set_real(&[("source.Fx", 1.0)]),
        &terminated,
    );
    check(
        "CancelStep (no asynchronous step)",
        &|i| unsafe { (i.fmu.fns.fmi2CancelStep)(i.c) },
        &stepping,
    );
}

#[test]
fn null_components_and_free_null() {
    let fmu = load_default("null");
    unsafe {
        assert_eq!((fmu.fns.fmi2DoStep)(null_mut(), 0.0, 0.1, 0), ERROR);
        assert_eq!((fmu.fns.fmi2Reset)(null_mut()), ERROR);
        (fmu.fns.fmi2FreeInstance)(null_mut());
    }
}

#[test]
fn a_wrong_guid_or_fmu_type_is_refused_at_instantiate() {
    let fmu = load_default("guid");
    let res = fmu.resource_uri();
    let Err(log) = fmu.instantiate_with("x", "{00000000-0000-0000-0000-000000000000}", 1, Some(&res)) else {
        panic!("a wrong GUID must give NULL")
    };
    assert!(
        log.iter()
            .any(|m| m.message.contains("Wrong GUID") && m.status == ERROR),
        "{log:?}"
    );
    let Err(log) = fmu.instantiate_with("x", &fmu.md.guid.clone(), 2, Some(&res)) else {
        panic!("an fmuType that is neither interface must give NULL")
    };
    assert!(
        log.iter()
            .any(|m| m.message.contains("fmi2ModelExchange") && m.message.contains("fmuType 2")),
        "{log:?}"
    );
    // both interfaces instantiate
    for t in [MODEL_EXCHANGE, CO_SIMULATION] {
        assert!(fmu.instantiate_with("x", &fmu.md.guid.clone(), t, Some(&res)).is_ok());
    }
    // the spellings of the resource location: tests/tests/resources.rs
}

fn error_naming(i: &Instance, status: i32, words: &[&str]) {
    i.assert_error_naming(status, words);
}

#[test]
fn bad_inputs_get_fmi2error_and_a_message_naming_variable_and_reason() {
    let fmu = load_default("bad");
    let i = fmu.instantiate("bad").unwrap();
    error_naming(&i, i.set_real(&[("limb[1].k", -3.0)]), &["limb[1].k", "> 0"]);
    i.reset();
    error_naming(&i, i.set_real(&[("plate.thickness", 0.0)]), &["plate.thickness", "> 0"]);
    i.reset();
    error_naming(
        &i,
        i.set_real(&[("source.density", f64::NAN)]),
        &["source.density", "finite"],
    );
    i.reset();
    error_naming(&i, i.set_real(&[("plate.nu", 0.5)]), &["plate.nu"]);
    i.reset();
    error_naming(&i, i.set_integer(&[("plate.nModes", 0)]), &["plate.nModes", "between"]);
    i.reset();
    error_naming(&i, i.set_integer(&[("limb[2].topJoint", 4)]), &["limb[2].topJoint"]);
    i.reset();
    // unknown value reference, output set, wrong type
    let mut v = [0.0];
    let s = unsafe { (fmu.fns.fmi2SetReal)(i.c, [99_999u32].as_ptr(), 1, v.as_ptr()) };
    error_naming(&i, s, &["unknown value reference 99999"]);
    i.reset();
    error_naming(&i, i.set_real(&[("limb[1].f", 1.0)]), &["limb[1].f", "output"]);
    i.reset();
    let mut iv = [0i32];
    let s = unsafe { (fmu.fns.fmi2GetInteger)(i.c, [fmu.vr("limb[1].k")].as_ptr(), 1, iv.as_mut_ptr()) };
    // GetInteger is illegal when instantiated, so initialise first
    assert_eq!(s, ERROR);
    i.reset();
    i.initialize(0.0);
    let s = unsafe { (fmu.fns.fmi2GetInteger)(i.c, [fmu.vr("limb[1].k")].as_ptr(), 1, iv.as_mut_ptr()) };
    error_naming(&i, s, &["limb[1].k", "not Integer"]);
    i.reset();
    // non-finite input while stepping: refused, the old value kept
    i.initialize(0.0);
    assert_eq!(i.set_real(&[("source.Fz", 2.0)]), OK);
    error_naming(
        &i,
        i.set_real(&[("source.Fz", f64::INFINITY)]),
        &["source.Fz", "finite"],
    );
    assert_eq!(
        i.get_real(&["source.Fz"]),
        vec![2.0],
        "nothing the user gave is changed"
    );
    i.reset();
    // a fixed parameter after initialization
    i.initialize(0.0);
    error_naming(
        &i,
        i.set_real(&[("plate.thickness", 0.004)]),
        &["plate.thickness", "fixed parameter", "after initialization"],
    );
    i.reset();
    // a bad step size and a wrong communication point
    i.initialize(0.0);
    error_naming(&i, i.do_step(0.0, 0.0), &["communicationStepSize"]);
    i.reset();
    i.initialize(0.0);
    error_naming(&i, i.do_step(0.5, 0.1), &["currentCommunicationPoint"]);
    v[0] = 0.0;
    let _ = v;
}

#[test]
fn model_errors_at_initialization_name_the_parameters() {
    let fmu = load_default("model-errors");
    let i = fmu.instantiate("m").unwrap();
    // all limbs to B1: G singular
    let all_b1: Vec<(String, i32)> = (1..=6).map(|k| (format!("limb[{k}].topJoint"), 1)).collect();
    let pairs: Vec<(&str, i32)> = all_b1.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    assert_eq!(i.set_integer(&pairs), OK);
    i.setup(0.0, None);
    i.enter_init();
    error_naming(&i, i.exit_init(), &["joint coordinates", "condition number"]);
    assert_eq!(i.reset(), OK);
    // the centre of mass far outside the joints: limbs in tension, negative static joint masses
    assert_eq!(i.set_real(&[("source.c.x", 0.6)]), OK);
    i.setup(0.0, None);
    i.enter_init();
    error_naming(&i, i.exit_init(), &["plate.staticJointMasses", "negative mass"]);
    assert_eq!(i.reset(), OK);
    // a massless joint whose limb has no damper
    assert_eq!(i.set_boolean(&[("plate.staticJointMasses", false)]), OK);
    assert_eq!(i.set_real(&[("joint[2].mass", 0.0), ("limb[2].c", 0.0)]), OK);
    i.setup(0.0, None);
    i.enter_init();
    error_naming(&i, i.exit_init(), &["limb[2].c", "no damper"]);
    assert_eq!(i.reset(), OK);
    i.initialize(0.0);
}

#[test]
fn the_model_description_matches_the_variable_table() {
    let fmu = load_default("md");
    let t = describe(ModelKind::MultiDimIsolator, &IsolatorConfig::paper(), false)
        .unwrap()
        .rows;
    let md = &fmu.md;
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.naming.as_deref(), Some("structured"));
    assert_eq!(md.co_simulation.model_identifier, "MultiDimIsolator");
    assert_eq!(md.co_simulation.variable_step, Some(true));
    assert_eq!(md.co_simulation.get_set_state, Some(true));
    assert_eq!(md.co_simulation.serialize_state, Some(true));
    assert_eq!(
        md.guid,
        isolator_fmu::instance::guid_of(ModelKind::MultiDimIsolator, &t)
    );
    let date = md.generation_date.as_deref().unwrap();
    assert!(
        date.len() == 20 && date.ends_with('Z') && &date[10..11] == "T",
        "{date}"
    );
    let vars = &md.model_variables.variables;
    assert_eq!(vars.len(), t.len());
    let units: Vec<&str> = md
        .units
        .as_ref()
        .unwrap()
        .units
        .iter()
        .map(|u| u.name.as_str())
        .collect();
    let mut names = std::collections::HashSet::new();
    for (x, v) in vars.iter().zip(&t) {
        assert!(names.insert(x.name.clone()), "duplicate {}", x.name);
        assert_eq!(x.name, v.name);
        assert_eq!(x.vr, v.vr);
        assert!(
            x.description.as_deref().is_some_and(|d| !d.is_empty()),
            "{} has a description",
            x.name
        );
        let (ty, start) = match v.kind {
            Kind::Real => (x.real.as_ref(), v.start),
            Kind::Integer => (x.integer.as_ref(), v.start),
            Kind::Boolean => (x.boolean.as_ref(), v.start),
        };
        let ty = ty.unwrap_or_else(|| panic!("{} has the type of the table", x.name));
        if let Some(u) = &ty.unit {
            assert!(units.contains(&u.as_str()), "unit {u} of {} is declared", x.name);
            assert_eq!(Some(u.as_str()), v.unit);
        }
        match (v.causality, x.causality.as_deref(), start) {
            (Causality::Parameter, Some("parameter"), Start::Real(s)) => {
                assert_eq!(ty.start.as_deref().unwrap().parse::<f64>().unwrap(), s, "{}", x.name);
                // the excitation and the limbs' k and c are tunable, the rest fixed
                let tunable = x.name.starts_with("excitation.") && x.name != "excitation.startSteady"
                    || x.name.ends_with("].k")
                    || x.name.ends_with("].c");
                let want = if tunable { "tunable" } else { "fixed" };
                assert_eq!(x.variability.as_deref(), Some(want), "{}", x.name);
            }
            (Causality::Parameter, Some("parameter"), _) => assert!(ty.start.is_some()),
            (Causality::Input, Some("input"), _) => {
                assert!(ty.start.is_some(), "inputs carry a start")
            }
            (Causality::Output, Some("output"), _) => assert!(ty.start.is_none()),
            (Causality::Local, Some("local"), _) => {
                assert!(ty.start.is_none());
                assert_eq!(x.initial.as_deref(), Some("calculated"));
            }
            other => panic!("{}: {other:?}", x.name),
        }
    }
    // ModelStructure: every output once, sorted; dependencies true
    let outputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality.as_deref() == Some("output"))
        .map(|(i, _)| i + 1)
        .collect();
    let ms = md.model_structure.outputs.as_ref().unwrap();
    assert_eq!(ms.unknowns.iter().map(|u| u.index).collect::<Vec<_>>(), outputs);
    let inputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality.as_deref() == Some("input"))
        .map(|(i, _)| i + 1)
        .collect();
    for u in &ms.unknowns {
        let name = &vars[u.index - 1].name;
        // the direct feedthrough (the state dependencies: tests/tests/model_exchange.rs)
        let deps: Vec<usize> = u
            .dependencies
            .as_deref()
            .expect("dependencies written")
            .split_whitespace()
            .map(|d| d.parse().unwrap())
            .filter(|d| inputs.contains(d))
            .collect();
        if name == "power.in" {
            assert_eq!(deps, inputs, "power.in = F_S·v_S feeds through");
        } else if name.starts_with("source.a") {
            // M_S a_S = F_S + J_Sᵀ f: the wrench accelerates the source at once
            assert!(!deps.is_empty(), "{name} feeds through");
        } else {
            assert!(deps.is_empty(), "{name} has no direct feedthrough");
        }
    }
    // the initial unknowns: outputs, states and derivatives (all calculated), sorted
    let iu = md.model_structure.initial_unknowns.as_ref().unwrap();
    let calculated: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| matches!(v.causality.as_deref(), Some("output" | "local")))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(iu.unknowns.iter().map(|u| u.index).collect::<Vec<_>>(), calculated);
    let cats: Vec<&str> = md
        .log_categories
        .as_ref()
        .unwrap()
        .categories
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    for c in ["logEvents", "logStatusWarning", "logStatusError", "logAll"] {
        assert!(cats.contains(&c), "{c}");
    }
    // the archive's documentation and resources
    assert!(
        std::fs::read_to_string(fmu.dir.join("documentation/index.html"))
            .unwrap()
            .contains("limb[1].f")
    );
    assert!(IsolatorConfig::from_file(&fmu.dir.join("resources/config.toml")).is_ok());
}

#[test]
fn unpacking_refuses_paths_that_leave_the_folder() {
    use std::io::Write;
    let scratch = Scratch::new("zipslip");
    let dir = scratch.path();
    std::fs::create_dir_all(dir).unwrap();
    let evil = dir.join("evil.fmu");
    {
        let f = std::fs::File::create(&evil).unwrap();
        let mut z = zip::ZipWriter::new(f);
        z.start_file("../outside.txt", zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(b"x").unwrap();
        z.finish().unwrap();
    }
    let err = unpack(&evil, &dir.join("out")).unwrap_err();
    assert!(err.contains("would leave the extraction folder"), "{err}");
    assert!(!dir.join("outside.txt").exists());
}

#[test]
fn unpacking_is_bounded_and_all_or_nothing() {
    use std::io::Write;
    let scratch = Scratch::new("bomb");
    let dir = scratch.path();
    std::fs::create_dir_all(dir).unwrap();
    let write_zip = |path: &std::path::Path, entries: &[(&str, usize)]| {
        let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
        for (name, n) in entries {
            z.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
            z.write_all(&vec![0u8; *n]).unwrap();
        }
        z.finish().unwrap();
    };
    // a bomb: 8 MiB of zeros deflate to a few kB
    let bomb = dir.join("bomb.fmu");
    write_zip(
        &bomb,
        &[("modelDescription.xml", 10), ("binaries/linux64/x.so", 8 << 20)],
    );
    assert!(std::fs::metadata(&bomb).unwrap().len() < 100_000);
    let out = dir.join("out");
    let err = unpack_limited(&bomb, &out, 1 << 20, 4 << 20).unwrap_err();
    assert!(err.contains("x.so") && err.contains("more than 1048576"), "{err}");
    assert!(!out.exists(), "nothing may be written before the refusal");
    // the total bound
    let many = dir.join("many.fmu");
    write_zip(&many, &[("a", 600 << 10), ("b", 600 << 10), ("c", 600 << 10)]);
    let err = unpack_limited(&many, &out, 1 << 20, 1 << 20).unwrap_err();
    assert!(err.contains("more than 1048576 bytes"), "{err}");
    assert!(!out.exists());
    // an entry refused after good ones leaves none of them behind
    let mixed = dir.join("mixed.fmu");
    {
        let mut z = zip::ZipWriter::new(std::fs::File::create(&mixed).unwrap());
        z.start_file("modelDescription.xml", zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(b"<x/>").unwrap();
        z.start_file("../escape.txt", zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(b"x").unwrap();
        z.finish().unwrap();
    }
    assert!(unpack(&mixed, &out).is_err());
    assert!(!out.exists() && !dir.join("escape.txt").exists());
    // and within the limits it extracts
    unpack_limited(&many, &out, 1 << 20, 4 << 20).unwrap();
    assert_eq!(std::fs::metadata(out.join("b")).unwrap().len(), 600 << 10);
}

#[test]
fn debug_logging_filters_categories() {
    let fmu = load_default("logging");
    let i = fmu.instantiate("log").unwrap();
    // everything off: lifecycle events are not sent
    assert_eq!(
        unsafe { (fmu.fns.fmi2SetDebugLogging)(i.c, 0, 0, std::ptr::null()) },
        OK
    );
    i.take_log();
    i.initialize(0.0);
    assert!(!i.logged(&["simulation starts"]), "logging off");
    // errors still are: they say why a call failed
    assert_eq!(i.set_real(&[("source.height", 1.0)]), ERROR);
    assert!(i.logged(&["source.height"]));
    // logEvents alone on
    i.reset();
    let cat = std::ffi::CString::new("logEvents").unwrap();
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { (fmu.fns.fmi2SetDebugLogging)(i.c, 1, 1, cats.as_ptr()) }, OK);
    i.take_log();
    i.initialize(0.0);
    assert!(i.logged(&["simulation starts at t = 0"]), "{:?}", i.take_log());
    let bad = std::ffi::CString::new("logNonsense").unwrap();
    let cats = [bad.as_ptr()];
    let s = unsafe { (fmu.fns.fmi2SetDebugLogging)(i.c, 1, 1, cats.as_ptr()) };
    assert_eq!(s, ERROR);
    assert!(i.logged(&["logNonsense"]));
}

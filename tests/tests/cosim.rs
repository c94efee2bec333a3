//! The SSP system co-simulated by the harness master against the
//! monolithic FMU at the paper's 120 Hz case: zero-order hold converges at
//! first order and agrees to ≤ 1 % at h = 1e-5 s; the first-order hold the
//! components accept (input derivatives, extrapolated or from the giving
//! components' output derivatives) buys second order. And the SSP
//! itself: every input connected exactly once, every connector and
//! parameter a variable of its FMU.

use fmi_harness::cosim::*;
use fmi_harness::isolator_system::*;
use fmi_harness::*;

struct Setup {
    ssp: Ssp,
    fmus: Vec<Fmu>,
    mono: Fmu,
}

fn setup(tag: &str) -> Setup {
    let path = built("IsolatorSystem.ssp");
    assert!(path.exists(), "{} is missing: run `cargo xtask fmu`", path.display());
    let ssp = Ssp::load_scratch(&path, Scratch::new(tag)).unwrap();
    let fmus = ssp.load_fmus().unwrap();
    Setup {
        ssp,
        fmus,
        mono: load_built("MultiDimIsolator", tag),
    }
}

fn run(s: &Setup, h: f64, coupling: Coupling, hold: Hold) -> Agreement {
    let reference = monolithic(&s.ssp, &s.mono, h, T_END, WINDOW, false).unwrap();
    agreement(&s.ssp, &s.fmus, &reference, h, coupling, hold, T_END).unwrap()
}

fn orders(a: &Agreement, b: &Agreement) -> Vec<f64> {
    (0..GROUPS.len())
        .map(|g| (a.errors[g] / b.errors[g]).ln() / (a.h / b.h).ln())
        .collect()
}

#[test]
fn the_ssp_connects_every_input_once_to_a_variable_of_the_right_causality() {
    let s = setup("ssp");
    assert_eq!(
        s.ssp.components.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(),
        ["source", "mount", "plate"]
    );
    for (c, fmu) in s.ssp.components.iter().zip(&s.fmus) {
        for v in &fmu.md.model_variables.variables {
            let n = s
                .ssp
                .connections
                .iter()
                .filter(|k| k.to == c.name && k.to_connector == v.name)
                .count();
            match v.causality.as_deref() {
                Some("input") => assert_eq!(n, 1, "{}.{} has {n} connections", c.name, v.name),
                _ => assert_eq!(n, 0, "{}.{} is not an input", c.name, v.name),
            }
        }
    }
    for k in &s.ssp.connections {
        match &k.from {
            Some(from) => {
                let i = s.ssp.components.iter().position(|c| c.name == *from).unwrap();
                let v = s.fmus[i].md.variable(&k.from_connector).unwrap();
                assert_eq!(v.causality.as_deref(), Some("output"), "{from}.{}", k.from_connector);
            }
            None => assert!(s.ssp.system_inputs.contains(&k.from_connector)),
        }
    }
    // the excitation wrench is a system input, wired to the source
    for w in isolator_model::WRENCH {
        let name = format!("source.{w}");
        assert!(s.ssp.system_inputs.contains(&name), "{name}");
    }
    // every parameter of the set is a parameter of its component, and the
    // set carries the paper's 120 Hz case
    for (full, _) in &s.ssp.parameters {
        let (element, var) = full.split_once('.').unwrap();
        let i = s.ssp.components.iter().position(|c| c.name == element).unwrap();
        let v = s.fmus[i].md.variable(var).unwrap_or_else(|| panic!("{full}"));
        assert_eq!(v.causality.as_deref(), Some("parameter"), "{full}");
    }
    assert_eq!(real_parameter(&s.ssp, "source.excitation.frequency").unwrap(), 120.0);
    assert_eq!(real_parameter(&s.ssp, "source.excitation.Fz").unwrap(), 1.0);
}

#[test]
fn zero_order_hold_converges_at_first_order_and_agrees_to_one_percent_at_1e_5() {
    let s = setup("zoh");
    for coupling in [Coupling::Jacobi, Coupling::GaussSeidel] {
        let coarse = run(&s, 1e-4, coupling, Hold::Zero);
        let fine = run(&s, 1e-5, coupling, Hold::Zero);
        for (g, p) in orders(&coarse, &fine).iter().enumerate() {
            assert!((0.9..1.15).contains(p), "{coupling:?} {}: order {p}", GROUPS[g]);
        }
        for (g, e) in fine.errors.iter().enumerate() {
            assert!(*e <= 0.01, "{coupling:?} {} at 1e-5 s: {e}", GROUPS[g]);
        }
    }
}

#[test]
fn first_order_hold_with_input_derivatives_buys_second_order() {
    let s = setup("foh");
    for coupling in [Coupling::Jacobi, Coupling::GaussSeidel] {
        let coarse = run(&s, 1e-4, coupling, Hold::FirstOrder);
        let fine = run(&s, 1e-5, coupling, Hold::FirstOrder);
        for (g, p) in orders(&coarse, &fine).iter().enumerate() {
            assert!((1.8..2.3).contains(p), "{coupling:?} {}: order {p}", GROUPS[g]);
        }
        assert!(fine.worst <= 1e-4, "{coupling:?} at 1e-5 s: {:?}", fine.errors);
    }
}

#[test]
fn the_components_output_derivatives_as_input_derivatives_give_second_order_too() {
    // the master hands each component the giving FMU's exact output
    // derivatives (fmi2GetRealOutputDerivatives) instead of extrapolating
    // from the history: second order, and smaller than extrapolation
    let s = setup("dy");
    for coupling in [Coupling::Jacobi, Coupling::GaussSeidel] {
        let coarse = run(&s, 1e-4, coupling, Hold::OutputDerivatives);
        let fine = run(&s, 1e-5, coupling, Hold::OutputDerivatives);
        for (g, p) in orders(&coarse, &fine).iter().enumerate() {
            assert!((1.8..2.3).contains(p), "{coupling:?} {}: order {p}", GROUPS[g]);
        }
        let extrapolated = run(&s, 1e-4, coupling, Hold::FirstOrder);
        assert!(
            coarse.errors[0] < extrapolated.errors[0],
            "{coupling:?}: forces {:e} with output derivatives, {:e} extrapolated",
            coarse.errors[0],
            extrapolated.errors[0]
        );
    }
}

#[test]
fn a_system_input_drives_the_source_like_the_monolithic_input() {
    // a step of the system input source.Fz (the SSP's excitation off) against
    // the monolithic FMU's source.Fz input: first order in h as well
    let s = setup("input");
    let names: Vec<String> = isolator_model::WRENCH
        .iter()
        .map(|w| format!("source.excitation.{w}"))
        .collect();
    let off: Vec<(&str, ParamValue)> = names.iter().map(|n| (n.as_str(), ParamValue::Real(0.0))).collect();
    let mut errs = Vec::new();
    for h in [1e-4f64, 1e-5] {
        let mut m = Master::new(
            &s.ssp,
            &s.fmus,
            Coupling::Jacobi,
            Hold::Zero,
            0.0,
            &off,
            vec![("source.Fz".to_string(), Box::new(|_: f64| 5.0))],
        )
        .unwrap();
        let mono = s.mono.instantiate("mono").unwrap();
        mono.initialize(0.0);
        assert_eq!(mono.set_real(&[("source.Fz", 5.0)]), OK);
        let at = m.locate("mount", "limb[1].f").unwrap();
        let steps = (0.05 / h).round() as usize;
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for k in 0..steps {
            assert_eq!(mono.do_step(k as f64 * h, h), OK);
            m.step(h).unwrap();
            let want = mono.get_real(&["limb[1].f"])[0];
            worst = worst.max((m.output(at) - want).abs());
            scale = scale.max(want.abs());
        }
        errs.push(worst / scale);
    }
    let order = (errs[0] / errs[1]).log10();
    assert!((0.8..1.3).contains(&order), "order {order} from {errs:?}");
    assert!(errs[1] < 0.01, "{errs:?}");
}

/// The system's output connectors: named as `MultiDimIsolator`'s outputs,
/// each fed by an output of a component with the same unit.
#[test]
fn the_system_outputs_are_multidimisolators_and_fed_by_the_components() {
    let s = setup("sysout");
    assert_eq!(s.ssp.system_outputs.len(), 24, "{:?}", s.ssp.system_outputs);
    let mono = &s.mono.md;
    for (name, element, from) in &s.ssp.system_outputs {
        let k = s.ssp.components.iter().position(|c| &c.name == element).unwrap();
        let v = s.fmus[k]
            .md
            .variable(from)
            .unwrap_or_else(|| panic!("{element} has no {from}"));
        assert_eq!(v.causality.as_deref(), Some("output"), "{element}.{from}");
        let m = mono
            .variable(name)
            .unwrap_or_else(|| panic!("MultiDimIsolator has no {name}"));
        assert_eq!(m.causality.as_deref(), Some("output"));
        let unit = |x: &ScalarVariable| x.real.as_ref().and_then(|r| r.unit.clone());
        assert_eq!(unit(v), unit(m), "{name}");
    }
}

/// The preload's geometric stiffness split over the components: with the
/// stiffnesses read as N/mm (a mount stable with its preload, docs/table1.md) and
/// `limbs.preloadStiffness` on the mount and on the monolithic FMU, the
/// co-simulated system converges at second order (output derivatives as
/// input derivatives) to the monolithic one, and agrees with it far more
/// closely than the preload moves it.
#[test]
fn the_mount_carries_the_preload_stiffness_into_the_co_simulation() {
    let mut s = setup("preload");
    // the limbs of the paper-n-per-mm preset: stiffnesses × 1000
    let cfg = isolator_model::IsolatorConfig::paper();
    let limbs: Vec<(String, ParamValue)> = (0..6)
        .map(|i| {
            (
                format!("limb[{}].k", i + 1),
                ParamValue::Real(1e3 * cfg.limbs[i].stiffness),
            )
        })
        .collect();
    let preload = ("limbs.preloadStiffness".to_string(), ParamValue::Boolean(true));
    for (name, value) in limbs.iter().chain([&preload]) {
        s.ssp.parameters.push((format!("mount.{name}"), *value));
    }
    let named = |with_preload: bool| -> Vec<(&str, ParamValue)> {
        limbs
            .iter()
            .chain(with_preload.then_some(&preload))
            .map(|(n, v)| (n.as_str(), *v))
            .collect()
    };
    let reference = |h: f64, with_preload: bool| {
        monolithic_with(&s.ssp, &s.mono, &named(with_preload), h, T_END, WINDOW, false).unwrap()
    };
    let run = |h: f64| {
        agreement(
            &s.ssp,
            &s.fmus,
            &reference(h, true),
            h,
            Coupling::Jacobi,
            Hold::OutputDerivatives,
            T_END,
        )
        .unwrap()
    };
    let (coarse, fine) = (run(2e-5), run(1e-5));
    let shift = distance(&reference(1e-5, false), &reference(1e-5, true));
    for (g, p) in orders(&coarse, &fine).iter().enumerate() {
        assert!((1.7..2.4).contains(p), "{}: order {p}", GROUPS[g]);
    }
    for g in 0..GROUPS.len() {
        assert!(
            fine.errors[g] < 0.05 * shift[g],
            "{}: {:e} off, the preload moves it by {:e}",
            GROUPS[g],
            fine.errors[g],
            shift[g]
        );
    }
}

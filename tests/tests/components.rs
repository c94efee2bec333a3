//! The three component FMUs (IsolatorMount, RigidSource, PlateFoundation)
//! through their C API: model descriptions that tell the truth (tables,
//! GUIDs, dependencies), the lifecycle and bad input, stored states, and
//! the physics of each one against an independent solution — the mount's
//! limb impedances, the source's Newton–Euler equations, the plate's
//! mobility from the frequency-domain model.

use fmi_harness::*;
use isolator_fmu::instance::guid_of;
use isolator_fmu::variables::{ModelKind, describe};
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector3;
use std::f64::consts::PI;

const COMPONENTS: [ModelKind; 3] = [
    ModelKind::IsolatorMount,
    ModelKind::RigidSource,
    ModelKind::PlateFoundation,
];

const XYZ: [&str; 3] = ["x", "y", "z"];

fn error_naming(i: &Instance, status: i32, words: &[&str]) {
    i.assert_error_naming(status, words);
}

fn inputs(fmu: &Fmu) -> Vec<String> {
    fmu.md.names_with("input")
}

fn outputs(fmu: &Fmu) -> Vec<String> {
    fmu.md.names_with("output")
}

#[test]
fn each_component_has_the_model_description_of_its_table() {
    let cfg = IsolatorConfig::paper();
    for kind in COMPONENTS {
        let id = kind.identifier();
        let fmu = load_built(id, "md");
        let t = describe(kind, &cfg, false).unwrap().rows;
        assert_eq!(fmu.md.co_simulation.model_identifier, id);
        assert_eq!(fmu.md.model_name, id);
        assert_eq!(fmu.md.guid, guid_of(kind, &t), "{id}");
        assert_eq!(fmu.md.co_simulation.interpolate_inputs, Some(true), "{id}");
        let vars = &fmu.md.model_variables.variables;
        assert_eq!(vars.len(), t.len(), "{id}");
        for (x, v) in vars.iter().zip(&t) {
            assert_eq!((x.name.as_str(), x.vr), (v.name.as_str(), v.vr), "{id}");
            assert!(
                x.description.as_deref().is_some_and(|d| !d.is_empty()),
                "{id}: {}",
                x.name
            );
        }
        // one binary serves the four FMUs: another component's GUID makes
        // it that component (the GUID names the model), a GUID of none of
        // them is refused
        for other in COMPONENTS.iter().filter(|k| **k != kind) {
            let g = guid_of(*other, &describe(*other, &cfg, false).unwrap().rows);
            let i = fmu
                .instantiate_with("x", &g, 1, Some(&fmu.resource_uri()))
                .unwrap_or_else(|log| panic!("{id}'s binary refused {}'s GUID: {log:?}", other.identifier()));
            let said = format!("fmi2Instantiate: {} instance", other.identifier());
            assert!(
                i.take_log().iter().any(|m| m.message.starts_with(&said)),
                "{id} as {}",
                other.identifier()
            );
        }
        let forged = format!("{{{}}}", "0".repeat(8) + "-0000-0000-0000-" + &"0".repeat(12));
        let refused = fmu
            .instantiate_with("x", &forged, 1, Some(&fmu.resource_uri()))
            .err()
            .unwrap_or_else(|| panic!("{id} took the GUID {forged}"));
        assert!(
            refused
                .iter()
                .any(|m| m.message.contains("Wrong GUID") && m.message.contains(id)),
            "{refused:?}"
        );
    }
}

/// The 1-based indices an output's `dependencies` lists.
fn dependencies(fmu: &Fmu, output: &str) -> Vec<String> {
    let vars = &fmu.md.model_variables.variables;
    let index = vars.iter().position(|v| v.name == output).unwrap() + 1;
    let u = fmu
        .md
        .model_structure
        .outputs
        .as_ref()
        .unwrap()
        .unknowns
        .iter()
        .find(|u| u.index == index)
        .unwrap_or_else(|| panic!("{output} is listed in Outputs"));
    let mut names: Vec<String> = u
        .dependencies
        .as_deref()
        .expect("dependencies are given")
        .split_whitespace()
        .map(|i| vars[i.parse::<usize>().unwrap() - 1].name.clone())
        .collect();
    names.sort();
    names
}

#[test]
fn dependencies_tell_the_truth_about_feedthrough() {
    let cfg = IsolatorConfig::paper();
    let mount = load_built("IsolatorMount", "deps");
    for i in 0..6 {
        let j = cfg.limbs[i].top_joint + 1;
        let mut want: Vec<String> = XYZ
            .iter()
            .map(|a| format!("top[{j}].v{a}"))
            .chain(XYZ.iter().map(|a| format!("bottom[{}].v{a}", i + 1)))
            .chain([format!("x[{}]", i + 1)]) // its elongation, the state
            .collect();
        want.sort();
        assert_eq!(dependencies(&mount, &format!("limb[{}].f", i + 1)), want);
        for a in XYZ {
            assert_eq!(dependencies(&mount, &format!("bottom[{}].F{a}", i + 1)), want);
        }
    }
    for j in 0..3 {
        let mut want: Vec<String> = XYZ.iter().map(|a| format!("top[{}].v{a}", j + 1)).collect();
        for i in (0..6).filter(|&i| cfg.limbs[i].top_joint == j) {
            want.extend(XYZ.iter().map(|a| format!("bottom[{}].v{a}", i + 1)));
            want.push(format!("x[{}]", i + 1));
        }
        want.sort();
        assert_eq!(dependencies(&mount, &format!("top[{}].Fz", j + 1)), want);
    }
    assert!(mount.md.has_feedthrough());
    // and the feedthrough is real: a velocity step changes the force at once
    let i = mount.instantiate("deps").unwrap();
    i.initialize(0.0);
    let before = i.get_real(&["limb[1].f"])[0];
    assert_eq!(i.set_real(&[("bottom[1].vz", 0.01)]), OK);
    let after = i.get_real(&["limb[1].f"])[0];
    assert!((after - before).abs() > 1e-3, "{before} → {after}");
    // no feedthrough in the source and the plate: empty lists, and no change
    for (id, input, output) in [
        ("RigidSource", "top[1].Fz", "top[1].vz"),
        ("PlateFoundation", "bottom[1].Fz", "bottom[1].vz"),
    ] {
        let fmu = load_built(id, "deps");
        assert!(!fmu.md.has_feedthrough(), "{id}");
        // outputs depend on states only (velocities are states or C x)
        for o in outputs(&fmu) {
            let inputs = fmu.md.names_with("input");
            assert!(dependencies(&fmu, &o).iter().all(|d| !inputs.contains(d)), "{id}: {o}");
            // (the plate's in-plane velocities are identically zero)
            let in_plane = id == "PlateFoundation" && !o.ends_with("vz");
            assert_eq!(dependencies(&fmu, &o).is_empty(), in_plane, "{id}: {o}");
        }
        let i = fmu.instantiate("deps").unwrap();
        i.initialize(0.0);
        let before = i.get_real(&[output])[0];
        assert_eq!(i.set_real(&[(input, 50.0)]), OK);
        assert_eq!(i.get_real(&[output])[0], before, "{id}");
    }
}

#[test]
fn lifecycle_and_bad_input_of_each_component() {
    for kind in COMPONENTS {
        let id = kind.identifier();
        // loading resolves all 34 fmi2 functions, or fails
        let fmu = load_built(id, "life");
        let i = fmu.instantiate(id).unwrap();
        let input = inputs(&fmu)[0].clone();
        let output = outputs(&fmu)[0].clone();
        // illegal before initialization
        error_naming(&i, i.do_step(0.0, 1e-3), &["fmi2DoStep", "Illegal call sequence"]);
        i.reset();
        // non-finite input; unknown value reference; an output set
        error_naming(
            &i,
            i.set_real(&[(input.as_str(), f64::NAN)]),
            &[input.as_str(), "finite"],
        );
        i.reset();
        let s = unsafe { (fmu.fns.fmi2SetReal)(i.c, [77_777u32].as_ptr(), 1, [0.0].as_ptr()) };
        error_naming(&i, s, &["unknown value reference 77777"]);
        i.reset();
        error_naming(&i, i.set_real(&[(output.as_str(), 1.0)]), &[output.as_str(), "output"]);
        i.reset();
        // input derivatives: order 1 only, inputs only, finite
        let vr = [fmu.vr(&input)];
        error_naming(
            &i,
            i.set_input_derivatives_vr(&vr, &[2], &[1.0]),
            &[input.as_str(), "order 2", "first derivatives only"],
        );
        i.reset();
        error_naming(
            &i,
            i.set_input_derivatives_vr(&[fmu.vr(&output)], &[1], &[1.0]),
            &[output.as_str(), "not an input"],
        );
        i.reset();
        error_naming(
            &i,
            i.set_input_derivatives_vr(&vr, &[1], &[f64::INFINITY]),
            &[input.as_str(), "finite"],
        );
        i.reset();
        assert_eq!(i.set_input_derivatives_vr(&vr, &[1], &[1.0]), OK);
        // a parameter out of range, and after initialization
        let (par, bad, why) = match kind {
            ModelKind::IsolatorMount => ("limb[2].k", -1.0, "> 0"),
            ModelKind::RigidSource => ("source.radius", 0.0, "> 0"),
            _ => ("plate.thickness", -0.003, "> 0"),
        };
        i.reset();
        error_naming(&i, i.set_real(&[(par, bad)]), &[par, why]);
        i.reset();
        i.initialize(0.0);
        // after initialization: a fixed parameter is refused, a tunable one
        // (the mount's k) is taken, range-checked as before
        let fixed = match kind {
            ModelKind::IsolatorMount => "B[1].x",
            _ => par,
        };
        error_naming(&i, i.set_real(&[(fixed, 1.0)]), &[fixed, "fixed parameter"]);
        if kind == ModelKind::IsolatorMount {
            i.reset();
            i.initialize(0.0);
            assert_eq!(i.set_real(&[(par, 1500.0)]), OK);
            error_naming(&i, i.set_real(&[(par, bad)]), &[par, why]);
        }
        i.reset();
        // a full run, with terminate
        i.initialize(0.0);
        for k in 0..10 {
            assert_eq!(i.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        assert!(i.get_real(&[output.as_str()])[0].is_finite());
        assert_eq!(i.terminate(), OK);
        // a wrong GUID and an unknown fmuType are refused
        assert!(
            fmu.instantiate_with("x", "{nope}", 1, Some(&fmu.resource_uri()))
                .is_err()
        );
        assert!(
            fmu.instantiate_with("x", &fmu.md.guid.clone(), 2, Some(&fmu.resource_uri()))
                .is_err()
        );
    }
}

#[test]
fn model_errors_at_initialization_name_the_parameter() {
    // the plate alone needs mass at its joints while the residual is on
    let plate = load_built("PlateFoundation", "init");
    let i = plate.instantiate("init").unwrap();
    assert_eq!(i.set_real(&[("joint[3].mass", 0.0)]), OK);
    i.setup(0.0, None);
    i.enter_init();
    error_naming(&i, i.exit_init(), &["joint[3].mass", "mass at every joint"]);
    // the mount: two limbs on one line make G singular
    let mount = load_built("IsolatorMount", "init");
    let i = mount.instantiate("init").unwrap();
    // A3 onto A2: limbs 2 and 3 would run on one line; the message names
    // both joints by their FMU variables
    let cfg = IsolatorConfig::paper();
    assert_eq!(cfg.limbs[2].top_joint, cfg.limbs[1].top_joint);
    assert_eq!(
        i.set_real(&[("A[3].x", cfg.bottom[1].x), ("A[3].y", cfg.bottom[1].y)]),
        OK
    );
    i.setup(0.0, None);
    i.enter_init();
    error_naming(
        &i,
        i.exit_init(),
        &["fmi2ExitInitializationMode", "A[3]", "coincides with A[2]"],
    );
}

#[test]
fn stored_states_continue_bit_identically() {
    for kind in COMPONENTS {
        let id = kind.identifier();
        let fmu = load_built(id, "state");
        let ins = inputs(&fmu);
        let vrs: Vec<u32> = ins.iter().map(|n| fmu.vr(n)).collect();
        let outs = outputs(&fmu);
        let ovrs: Vec<u32> = outs.iter().map(|n| fmu.vr(n)).collect();
        let drive = |i: &Instance, k: usize| {
            let t = k as f64 * 1e-4;
            let u: Vec<f64> = (0..vrs.len())
                .map(|j| (j as f64 + 1.0) * (700.0 * t + j as f64).sin())
                .collect();
            let du: Vec<f64> = (0..vrs.len())
                .map(|j| 700.0 * (j as f64 + 1.0) * (700.0 * t + j as f64).cos())
                .collect();
            assert_eq!(i.set_real_vr(&vrs, &u), OK);
            assert_eq!(i.set_input_derivatives_vr(&vrs, &vec![1; vrs.len()], &du), OK);
            assert_eq!(i.do_step(t, 1e-4), OK);
        };
        let a = fmu.instantiate("a").unwrap();
        a.initialize(0.0);
        for k in 0..50 {
            drive(&a, k);
        }
        let st = a.get_state();
        let bytes = a.serialize(st);
        let b = fmu.instantiate("b").unwrap();
        b.initialize(0.0);
        let st_b = b.deserialize(&bytes).unwrap();
        assert_eq!(b.set_state(st_b), OK, "{id}: {:?}", b.take_log());
        for k in 50..100 {
            drive(&a, k);
            drive(&b, k);
            let (mut ya, mut yb) = (vec![0.0; ovrs.len()], vec![0.0; ovrs.len()]);
            assert_eq!(a.get_real_vr(&ovrs, &mut ya), OK);
            assert_eq!(b.get_real_vr(&ovrs, &mut yb), OK);
            assert!(
                ya.iter().zip(&yb).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{id} at step {k}"
            );
        }
        // a state of another component is refused with a reason
        let other = load_built(
            if kind == ModelKind::RigidSource {
                "IsolatorMount"
            } else {
                "RigidSource"
            },
            "st",
        );
        let o = other.instantiate("o").unwrap();
        o.initialize(0.0);
        let foreign = o.serialize(o.get_state());
        assert!(a.deserialize(&foreign).is_err(), "{id} took a foreign state");
    }
}

/// `S_i`, `k_i`, `c_i` and the top joint of each limb, from the paper preset
/// (computed here from the joint coordinates, not by the FMU's code).
fn limbs() -> Vec<(Vector3<f64>, f64, f64, usize)> {
    let cfg = IsolatorConfig::paper();
    (0..6)
        .map(|i| {
            let l = &cfg.limbs[i];
            let d = cfg.top[l.top_joint] - cfg.bottom[i];
            (d / d.norm(), l.stiffness, l.damping, l.top_joint)
        })
        .collect()
}

#[test]
fn the_mount_gives_exactly_the_forces_of_the_limb_impedances() {
    // prescribed velocities V cos(ωt) at every joint; the exact axial force
    // is Re[(c + k/(jω)) S·(V_B − V_A) e^{jωt}]. The master hands over, per
    // step, the value at t and the slope whose ramp has the exact integral
    // of the cosine over the step, so the elongations are exact at every
    // communication point.
    let fmu = load_built("IsolatorMount", "impedance");
    let i = fmu.instantiate("impedance").unwrap();
    i.initialize(0.0);
    let w = 2.0 * PI * 120.0;
    let vel = |name: &str, k: usize| -> f64 {
        let seed = name.bytes().map(|b| b as f64).sum::<f64>() + k as f64;
        0.01 * (seed * 0.37).sin()
    };
    let ins = inputs(&fmu);
    let vrs: Vec<u32> = ins.iter().map(|n| fmu.vr(n)).collect();
    let amp: Vec<f64> = ins.iter().enumerate().map(|(k, n)| vel(n, k)).collect();
    let joint_v = |name: &str| -> Vector3<f64> {
        Vector3::from_fn(|a, _| amp[ins.iter().position(|n| *n == format!("{name}.v{}", XYZ[a])).unwrap()])
    };
    let limbs = limbs();
    // elongation-rate amplitudes r_i = S_i·(V_B − V_A) (real: all in phase)
    let rate: Vec<f64> = (0..6)
        .map(|i| {
            let (s, _, _, j) = limbs[i];
            s.dot(&(joint_v(&format!("top[{}]", j + 1)) - joint_v(&format!("bottom[{}]", i + 1))))
        })
        .collect();
    // |Z_i r_i| with the limb impedance Z = c + k/(jω)
    let axial_amp: Vec<f64> = (0..6)
        .map(|i| ((C64::new(limbs[i].2, 0.0) + C64::new(limbs[i].1, 0.0) / C64::new(0.0, w)) * rate[i]).norm())
        .collect();
    let names: Vec<String> = (1..=6)
        .map(|i| format!("limb[{i}].f"))
        .chain((1..=6).flat_map(|i| XYZ.map(|a| format!("bottom[{i}].F{a}"))))
        .chain((1..=3).flat_map(|j| XYZ.map(|a| format!("top[{j}].F{a}"))))
        .collect();
    let ovrs: Vec<u32> = names.iter().map(|n| fmu.vr(n)).collect();
    let scale = axial_amp.iter().copied().fold(0.0, f64::max);
    let h = 1e-4;
    let mut worst: f64 = 0.0;
    let mut y = vec![0.0; ovrs.len()];
    for step in 0..=2000 {
        let t = step as f64 * h;
        let u: Vec<f64> = amp.iter().map(|a| a * (w * t).cos()).collect();
        // slope r with h·u(t) + h²/2·r = ∫_t^{t+h} u
        let du: Vec<f64> = amp
            .iter()
            .zip(&u)
            .map(|(a, u0)| {
                let integral = a * ((w * (t + h)).sin() - (w * t).sin()) / w;
                2.0 * (integral - h * u0) / (h * h)
            })
            .collect();
        assert_eq!(i.set_real_vr(&vrs, &u), OK);
        assert_eq!(i.get_real_vr(&ovrs, &mut y), OK);
        // ė = r cos ωt from e(0) = 0: e = r sin(ωt)/ω, f = k e + c ė — the
        // time-domain form of Re[Z r e^{jωt}] started at rest; the bottom
        // joint gets +f S
        for l in 0..6 {
            let (s, k, c, _) = limbs[l];
            let f = k * rate[l] * (w * t).sin() / w + c * rate[l] * (w * t).cos();
            worst = worst.max((y[l] - f).abs());
            for a in 0..3 {
                worst = worst.max((y[6 + 3 * l + a] - s[a] * f).abs());
            }
        }
        // every top force is minus the sum of its limbs' S f
        for jj in 0..3 {
            for a in 0..3 {
                let sum: f64 = (0..6)
                    .filter(|&l| limbs[l].3 == jj)
                    .map(|l| -limbs[l].0[a] * y[l])
                    .sum();
                worst = worst.max((y[24 + 3 * jj + a] - sum).abs());
            }
        }
        assert_eq!(i.set_input_derivatives_vr(&vrs, &vec![1; vrs.len()], &du), OK);
        assert_eq!(i.do_step(t, h), OK);
    }
    assert!(scale > 1.0, "a meaningful force amplitude: {scale}");
    assert!(worst <= 1e-9 * scale, "max deviation {worst:e} N of {scale:e} N");
}

#[test]
fn the_source_obeys_newton_euler_under_ramps_and_its_internal_cosine() {
    let fmu = load_built("RigidSource", "source");
    let i = fmu.instantiate("source").unwrap();
    // an internal cosine of 2 N along z at 50 Hz
    let (a, w) = (2.0, 2.0 * PI * 50.0);
    assert_eq!(i.set_real(&[("excitation.frequency", 50.0), ("excitation.Fz", a)]), OK);
    i.initialize(0.0);
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let mass = model.source.M[(0, 0)];
    let arm = model.config.top[1] - model.source.centre;
    // a force at B2 rising linearly from 0 at 3 N/s along x
    let h = 1e-3;
    let vr = [fmu.vr("top[2].Fx")];
    for k in 0..400 {
        let t = k as f64 * h;
        assert_eq!(i.set_real_vr(&vr, &[3.0 * t]), OK);
        assert_eq!(i.set_input_derivatives_vr(&vr, &[1], &[3.0]), OK);
        assert_eq!(i.do_step(t, h), OK);
    }
    let t = 0.4;
    let impulse = 1.5 * t * t; // ∫ 3 s ds
    let y = i.get_real(&["source.vx", "source.vz", "source.wy", "source.wz", "top[2].vx"]);
    let vz = a * (w * t).sin() / w / mass;
    let moment = arm.cross(&Vector3::new(impulse, 0.0, 0.0));
    let want = [
        impulse / mass,
        vz,
        moment.y / model.source.M[(4, 4)],
        moment.z / model.source.M[(5, 5)],
    ];
    let scale = want.iter().map(|x| x.abs()).fold(0.0, f64::max);
    for (got, want) in y.iter().zip(want) {
        assert!((got - want).abs() <= 1e-12 * scale, "{got} vs {want}");
    }
    // the joint velocity is v + ω × r
    let wv = Vector3::new(0.0, y[2], y[3]);
    let vb = y[0] + wv.cross(&arm).x;
    assert!((y[4] - vb).abs() < 1e-12, "{} vs {vb}", y[4]);
}

#[test]
fn the_plate_follows_the_foundation_mobility_of_the_frequency_domain_model() {
    // cosine forces at A1 and A4 from rest; after the transient the joint
    // velocities are Re[γ F e^{jωt}] with γ from Model::foundation_mobility
    // (modal sum, residual flexibility and joint masses, docs/model.md §3). The
    // plate alone has only its modal damping ζ = η/2 = 0.01, and its lowest
    // mode, loaded by the joint masses, is at a few hertz: 32 s bring the
    // transient below the O((ωh)²) ≈ 2e-4 of the first-order hold of the
    // cosine at h = 5e-5 s (2 % after 2 s, 7e-4 after 16 s)
    let fmu = load_built("PlateFoundation", "plate");
    let i = fmu.instantiate("plate").unwrap();
    i.initialize(0.0);
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let w = 2.0 * PI * 120.0;
    let gamma = model.foundation_mobility(w).unwrap();
    let force = [1.0, 0.0, 0.0, 0.5, 0.0, 0.0];
    let vrs = [fmu.vr("bottom[1].Fz"), fmu.vr("bottom[4].Fz")];
    let out: Vec<u32> = (1..=6).map(|k| fmu.vr(&format!("bottom[{k}].vz"))).collect();
    let (h, t_end): (f64, f64) = (5e-5, 32.0);
    let n = (t_end / h).round() as usize;
    let amp: Vec<C64> = (0..6).map(|r| (0..6).map(|c| gamma[(r, c)] * force[c]).sum()).collect();
    let scale = amp.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    let mut y = [0.0; 6];
    for k in 0..=n {
        let t = k as f64 * h;
        if t > t_end - 1.0 / 60.0 {
            assert_eq!(i.get_real_vr(&out, &mut y), OK);
            for r in 0..6 {
                let want = (amp[r] * C64::from_polar(1.0, w * t)).re;
                worst = worst.max((y[r] - want).abs());
            }
        }
        let c = (w * t).cos();
        let s = -(w * t).sin() * w;
        assert_eq!(i.set_real_vr(&vrs, &[force[0] * c, force[3] * c]), OK);
        assert_eq!(
            i.set_input_derivatives_vr(&vrs, &[1, 1], &[force[0] * s, force[3] * s]),
            OK
        );
        assert_eq!(i.do_step(t, h), OK);
    }
    assert!(worst <= 5e-4 * scale, "max deviation {worst:e} of {scale:e} m/s");
}

#[test]
fn output_derivatives_are_the_time_derivatives_of_the_outputs() {
    // inputs ramping u(t) = u₀ + r t (rates handed over as input
    // derivatives), run to T − δ, then compare fmi2GetRealOutputDerivatives
    // at T with the central difference of the outputs over T ± δ
    for kind in COMPONENTS {
        let id = kind.identifier();
        let fmu = load_built(id, "dy");
        assert_eq!(fmu.md.co_simulation.max_output_derivative_order, Some(1), "{id}");
        let i = fmu.instantiate("dy").unwrap();
        if kind == ModelKind::RigidSource {
            assert_eq!(i.set_real(&[("excitation.Fz", 2.0), ("excitation.Mx", 0.3)]), OK);
        }
        i.initialize(0.0);
        let ins = inputs(&fmu);
        let vrs: Vec<u32> = ins.iter().map(|n| fmu.vr(n)).collect();
        let outs = outputs(&fmu);
        let ovrs: Vec<u32> = outs.iter().map(|n| fmu.vr(n)).collect();
        let scale_in = match kind {
            ModelKind::IsolatorMount => 1e-3,
            _ => 1.0,
        };
        let u0: Vec<f64> = (0..vrs.len())
            .map(|k| scale_in * ((k as f64 * 0.7).sin() + 0.2))
            .collect();
        let r: Vec<f64> = (0..vrs.len())
            .map(|k| scale_in * 40.0 * (k as f64 * 1.3).cos())
            .collect();
        let at = |t: f64| -> Vec<f64> { u0.iter().zip(&r).map(|(a, b)| a + b * t).collect() };
        let ones = vec![1; vrs.len()];
        let set = |t: f64| {
            assert_eq!(i.set_real_vr(&vrs, &at(t)), OK);
            assert_eq!(i.set_input_derivatives_vr(&vrs, &ones, &r), OK);
        };
        let (h, delta) = (1e-4, 1e-7);
        let mut t = 0.0;
        for _ in 0..100 {
            set(t);
            assert_eq!(i.do_step(t, h), OK);
            t += h;
        }
        let mut y = [vec![0.0; ovrs.len()], vec![0.0; ovrs.len()]];
        let mut dy = vec![0.0; ovrs.len()];
        set(t);
        assert_eq!(i.get_real_vr(&ovrs, &mut y[0]), OK);
        assert_eq!(i.do_step(t, delta), OK);
        set(t + delta);
        assert_eq!(i.get_output_derivatives_vr(&ovrs, &vec![1; ovrs.len()], &mut dy), OK);
        assert_eq!(i.do_step(t + delta, delta), OK);
        set(t + 2.0 * delta);
        assert_eq!(i.get_real_vr(&ovrs, &mut y[1]), OK);
        let scale = dy.iter().map(|x| x.abs()).fold(0.0, f64::max);
        assert!(scale > 0.0, "{id}: derivatives are not all zero");
        for (k, name) in outs.iter().enumerate() {
            let fd = (y[1][k] - y[0][k]) / (2.0 * delta);
            assert!(
                (dy[k] - fd).abs() <= 1e-5 * scale,
                "{id} {name}: {} vs central difference {fd}",
                dy[k]
            );
        }
        // after a jump of the inputs the derivatives are the right-hand ones
        // (the plate's joints feel a force change as acceleration at once):
        // one-sided difference (−3y₀ + 4y₁ − y₂)/(2δ)
        let t2 = t + 2.0 * delta;
        let jumped = |t: f64| -> Vec<f64> {
            at(t)
                .iter()
                .enumerate()
                .map(|(k, x)| x + scale_in * (1.0 + k as f64 % 3.0))
                .collect()
        };
        let mut z = [vec![0.0; ovrs.len()], vec![0.0; ovrs.len()], vec![0.0; ovrs.len()]];
        for (n, zn) in z.iter_mut().enumerate() {
            let tn = t2 + n as f64 * delta;
            assert_eq!(i.set_real_vr(&vrs, &jumped(tn)), OK);
            assert_eq!(i.set_input_derivatives_vr(&vrs, &ones, &r), OK);
            if n == 0 {
                assert_eq!(i.get_output_derivatives_vr(&ovrs, &vec![1; ovrs.len()], &mut dy), OK);
            }
            assert_eq!(i.get_real_vr(&ovrs, zn), OK);
            assert_eq!(i.do_step(tn, delta), OK);
        }
        let scale = dy.iter().map(|x| x.abs()).fold(0.0, f64::max);
        for (k, name) in outs.iter().enumerate() {
            let fd = (-3.0 * z[0][k] + 4.0 * z[1][k] - z[2][k]) / (2.0 * delta);
            assert!(
                (dy[k] - fd).abs() <= 1e-5 * scale,
                "{id} {name} after a jump: {} vs one-sided difference {fd}",
                dy[k]
            );
        }
        // bad requests name the variable and the reason
        let vr_in = [vrs[0]];
        let mut one = [0.0];
        error_naming(
            &i,
            i.get_output_derivatives_vr(&[ovrs[0]], &[2], &mut one),
            &[outs[0].as_str(), "order 2"],
        );
        i.reset();
        i.initialize(0.0);
        error_naming(
            &i,
            i.get_output_derivatives_vr(&vr_in, &[1], &mut one),
            &[ins[0].as_str(), "not an output"],
        );
    }
}

//! Corners an importer or a long run reaches: the stop time leaves the
//! instance in *stepFailed* (where fmi2Terminate is legal), output
//! derivatives are not available in initialization mode, a communication
//! point that is not the FMU's time is refused whatever the step size, the
//! time follows the master's communication points (no drift over 10⁷
//! steps), and FMU states are the instance's own: a freed or foreign
//! pointer is refused, a larger serialization buffer is accepted.

use fmi_harness::*;
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;
use std::f64::consts::PI;
use test_support::XorShift64;

const ALL: [&str; 4] = ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"];

#[test]
fn after_the_stop_time_discard_terminate_and_the_queries_are_legal() {
    for id in ALL {
        let fmu = load_built(id, "stepfailed");
        let i = fmu.instantiate("stepfailed").unwrap();
        assert_eq!(i.setup(0.0, Some(0.0105)), OK);
        assert_eq!(i.enter_init(), OK);
        assert_eq!(i.exit_init(), OK);
        let mut t = 0.0;
        let mut last = OK;
        for k in 0..11 {
            t = k as f64 * 1e-3;
            last = i.do_step(t, 1e-3);
            if last != OK {
                break;
            }
        }
        assert_eq!(last, DISCARD, "{id}: the step past the stop time");
        assert!((t - 0.010).abs() < 1e-15, "{id}: discarded at {t}");
        // stepFailed: the status queries and Get* answer …
        let (mut term, mut time) = (0, 0.0);
        unsafe {
            assert_eq!((fmu.fns.fmi2GetBooleanStatus)(i.c, 3, &mut term), OK, "{id}");
            assert_eq!((fmu.fns.fmi2GetRealStatus)(i.c, 2, &mut time), OK, "{id}");
        }
        assert_eq!(term, 1, "{id}: fmi2Terminated");
        assert!((time - 0.0105).abs() < 1e-15, "{id}: stopped at {time}");
        let out = fmu.md.names_with("output");
        assert!(i.get_real(&[out[0].as_str()])[0].is_finite(), "{id}");
        // … no further step …
        i.assert_error_naming(i.do_step(0.0105, 1e-3), &["fmi2DoStep", "Illegal call sequence"]);
        // … (that error put it into the error state; start over to terminate)
        let j = fmu.instantiate("stepfailed2").unwrap();
        assert_eq!(j.setup(0.0, Some(0.0105)), OK);
        assert_eq!(j.enter_init(), OK);
        assert_eq!(j.exit_init(), OK);
        for k in 0..10 {
            assert_eq!(j.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        assert_eq!(j.do_step(0.010, 1e-3), DISCARD);
        // … and fmi2Terminate is legal (fmpy's terminate() after a Discard)
        assert_eq!(j.terminate(), OK, "{id}: {:?}", j.take_log());
        assert_eq!(j.reset(), OK, "{id}");
    }
}

#[test]
fn output_derivatives_are_refused_in_initialization_mode() {
    for id in ["IsolatorMount", "RigidSource", "PlateFoundation"] {
        let fmu = load_built(id, "derinit");
        let i = fmu.instantiate("derinit").unwrap();
        let out = fmu.md.names_with("output");
        let vr = [fmu.vr(&out[0])];
        let mut v = [0.0];
        assert_eq!(i.setup(0.0, None), OK);
        assert_eq!(i.enter_init(), OK);
        i.assert_error_naming(
            i.get_output_derivatives_vr(&vr, &[1], &mut v),
            &["fmi2GetRealOutputDerivatives", "Illegal call sequence"],
        );
        let j = fmu.instantiate("derinit2").unwrap();
        j.initialize(0.0);
        assert_eq!(j.get_output_derivatives_vr(&vr, &[1], &mut v), OK, "{id}");
        assert!(v[0].is_finite());
    }
}

#[test]
fn a_communication_point_off_the_fmus_time_is_refused_whatever_the_step() {
    for id in ALL {
        let fmu = load_built(id, "commpoint");
        for (t, h) in [(123.0, 1e308), (0.5e-6, 1.0), (1e-9, 1e3), (-1e-6, 1e-3)] {
            let i = fmu.instantiate("commpoint").unwrap();
            i.initialize(0.0);
            i.assert_error_naming(i.do_step(t, h), &["currentCommunicationPoint", "is not the FMU's time"]);
        }
        // rounding of the master's own sums is not an error
        let i = fmu.instantiate("commpoint").unwrap();
        i.initialize(0.0);
        assert_eq!(i.do_step(1e-17, 1e-3), OK, "{id}");
        assert_eq!(i.do_step(1e-3 * (1.0 + 1e-12), 1e-3), OK, "{id}");
    }
}

/// The largest difference of the axial forces and joint velocities from
/// the periodic 120 Hz solution at the master's time, relative to each
/// group's largest amplitude, over the first and over the last 1000 of `n`
/// steps of `h` from the steady state.
fn drift_over(n: usize, h: f64) -> (f64, f64) {
    let fmu = load_default("drift");
    let i = fmu.instantiate("drift").unwrap();
    assert_eq!(
        i.set_real(&[
            ("excitation.frequency", 120.0),
            ("excitation.Fx", 1.0),
            ("excitation.Fz", 1.0),
            ("excitation.My", 1.0)
        ]),
        OK
    );
    assert_eq!(i.set_boolean(&[("excitation.startSteady", true)]), OK);
    i.initialize(0.0);
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let f = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let r = model.solve(120.0, &f).unwrap();
    let mut names = Vec::new();
    let mut amps = Vec::new();
    let mut scales = Vec::new();
    for (group, x) in [("limb[{}].f", r.axial_force), ("joint[{}].v", r.joint_velocity)] {
        let scale = x.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for k in 0..6 {
            names.push(group.replace("{}", &(k + 1).to_string()));
            amps.push(x[k]);
            scales.push(scale);
        }
    }
    let vrs: Vec<u32> = names.iter().map(|n| fmu.vr(n)).collect();
    let mut y = vec![0.0; vrs.len()];
    let (mut early, mut late): (f64, f64) = (0.0, 0.0);
    for k in 0..n {
        // the master's communication points, one rounding each
        let t = k as f64 * h;
        assert_eq!(i.do_step(t, h), OK, "step {k}");
        let (first, last) = (k < 1000, k + 1000 >= n);
        if first || last {
            let t1 = (k + 1) as f64 * h;
            assert_eq!(i.get_real_vr(&vrs, &mut y), OK);
            let rot = C64::from_polar(1.0, 2.0 * PI * 120.0 * t1);
            for ((v, a), s) in y.iter().zip(&amps).zip(&scales) {
                let e = (v - (a * rot).re).abs() / s;
                if first {
                    early = early.max(e);
                }
                if last {
                    late = late.max(e);
                }
            }
        }
    }
    (early, late)
}

#[test]
fn ten_million_steps_stay_on_the_periodic_solution() {
    // 10⁷ steps of 0.1 ms: 1000 s; time accumulated by t += h was 1.8e-7 s
    // off by then, 1.35e-4 of the amplitude; following the master's
    // communication points it stays where it started
    let (early, late) = drift_over(10_000_000, 1e-4);
    println!("first 1000 steps: {early:.2e}, last 1000 of 1e7: {late:.2e} of the amplitude");
    // the level is the realisation's own accuracy at 120 Hz (2.5e-8 of the
    // amplitude, set by the conditioning of its modal basis); what must not
    // happen is growth
    assert!(late < 5e-8, "{late:e}");
    assert!(late < early + time_resolution(1e3), "grows from {early:e} to {late:e}");
}

#[test]
fn fmu_states_are_the_instances_own() {
    for id in ALL {
        let fmu = load_built(id, "states");
        let i = fmu.instantiate("states").unwrap();
        i.initialize(0.0);
        let s = i.get_state();
        assert_eq!(i.set_state(s), OK, "{id}");
        // a larger buffer than needed serializes, and the whole buffer
        // deserializes to the same state
        let exact = i.serialize(s);
        let mut big = vec![0xAAu8; exact.len() + 100];
        assert_eq!(i.serialize_into(s, &mut big), OK, "{id}: {:?}", i.take_log());
        // too small a buffer is refused with the size needed
        let mut small = vec![0u8; exact.len() - 1];
        i.assert_error_naming(i.serialize_into(s, &mut small), &["fmi2SerializeFMUstate", "needs"]);
        assert_eq!(&big[..exact.len()], exact.as_slice());
        let back = i
            .deserialize(&big)
            .unwrap_or_else(|e| panic!("{id}: {e} {:?}", i.take_log()));
        assert_eq!(i.serialize(back), exact, "{id}");
        assert_eq!(i.free_state(back), OK);
        // a freed state, and one of another instance, are refused
        assert_eq!(i.free_state(s), OK);
        i.assert_error_naming(i.set_state(s), &["fmi2SetFMUstate", "not a live FMU state"]);
        let j = fmu.instantiate("other").unwrap();
        j.initialize(0.0);
        let theirs = j.get_state();
        let k = fmu.instantiate("third").unwrap();
        k.initialize(0.0);
        k.assert_error_naming(k.set_state(theirs), &["fmi2SetFMUstate", "not a live FMU state"]);
        // states never freed by the importer go with the instance (valgrind
        // in scripts/test-all checks there is no leak)
        for _ in 0..20 {
            j.get_state();
        }
    }
}

/// An input that would overflow the model's state (the energies it
/// integrates) is refused at the step with Discard naming the input, and the
/// instance steps on once the input is sound; so is a step of 1e308 s, and
/// one too small to change the time.
#[test]
fn a_step_that_would_overflow_is_discarded_naming_its_cause() {
    let fmu = load_default("overflow");
    let i = fmu.instantiate("overflow").unwrap();
    i.initialize(0.0);
    assert_eq!(i.set_real(&[("source.Fz", 1e308)]), OK);
    assert_eq!(i.do_step(0.0, 1e-3), DISCARD);
    let log = format!("{:?}", i.take_log());
    assert!(log.contains("source.Fz") && log.contains("refused"), "{log}");
    assert_eq!(i.set_real(&[("source.Fz", 1.0)]), OK);
    assert_eq!(i.do_step(0.0, 1e308), DISCARD);
    let log = format!("{:?}", i.take_log());
    assert!(log.contains("communicationStepSize"), "{log}");
    assert_eq!(i.do_step(0.0, 1e-3), OK);
    assert_eq!(i.do_step(1e-3, 1e-300), DISCARD);
    assert!(format!("{:?}", i.take_log()).contains("does not advance"));
    assert_eq!(i.do_step(1e-3, 1e-3), OK);
    let outputs: Vec<u32> = fmu.md.names_with("output").iter().map(|n| fmu.vr(n)).collect();
    let mut y = vec![f64::NAN; outputs.len()];
    assert_eq!(i.get_real_vr(&outputs, &mut y), OK);
    assert!(y.iter().all(|x| x.is_finite()));
}

/// A serialized state whose content is changed and whose checksum is made
/// to match again (what anyone can do: the checksum is FNV-1a) is refused
/// or restored, never a crash or a hang: each restore takes what a genuine
/// one takes, and the instance is restored from the genuine state after it.
#[test]
fn forged_serialized_states_are_refused_or_harmless() {
    let (mut refused, mut taken) = (0, 0);
    for id in ALL {
        let fmu = load_built(id, "forged");
        let i = fmu.instantiate("forged").unwrap();
        i.initialize(0.0);
        for k in 0..5 {
            assert_eq!(i.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        let genuine = i.get_state();
        let bytes = i.serialize(genuine);
        let room = forgeable(&bytes);
        let outputs: Vec<u32> = fmu.md.names_with("output").iter().map(|n| fmu.vr(n)).collect();
        let mut rng = XorShift64::new(0x5eed_f0e9 + id.len() as u64);
        for n in 0..300 {
            let at = room.start + (rng.next_u64() as usize % room.len());
            let value = match n % 3 {
                0 => rng.next_u64() as u8,
                1 => 0xff,
                _ => bytes[at] ^ 0x80,
            };
            let b = forged_state(&bytes, at, value);
            let started = std::time::Instant::now();
            match i.deserialize(&b) {
                Err(_) => refused += 1,
                Ok(forged) => {
                    let s = i.set_state(forged);
                    assert!(s == OK || s == ERROR, "{id}: byte {at}: status {s}");
                    if s == OK {
                        taken += 1;
                        let mut t = f64::NAN;
                        // SAFETY: a live instance of this FMU.
                        unsafe { (fmu.fns.fmi2GetRealStatus)(i.c, 2, &mut t) };
                        let _ = i.do_step(t, 1e-3);
                        let mut y = vec![0.0; outputs.len()];
                        let _ = i.get_real_vr(&outputs, &mut y);
                    } else {
                        refused += 1;
                    }
                    assert_eq!(i.free_state(forged), OK);
                }
            }
            assert!(
                started.elapsed().as_secs_f64() < 2.0,
                "{id}: byte {at} of the state: {:.1} s",
                started.elapsed().as_secs_f64()
            );
            i.take_log();
            assert_eq!(i.set_state(genuine), OK, "{id}: the genuine state after byte {at}");
        }
    }
    println!("forged states: {refused} refused, {taken} restored (values still in range)");
    assert!(refused > 0 && taken > 0, "{refused} refused, {taken} restored");
}

#[test]
fn corrupted_serialized_states_are_refused_through_the_c_api() {
    // a state with the stepper inside: every byte of it is covered
    for id in ALL {
        let fmu = load_built(id, "corrupt");
        let i = fmu.instantiate("corrupt").unwrap();
        i.initialize(0.0);
        for k in 0..20 {
            assert_eq!(i.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        let s = i.get_state();
        let bytes = i.serialize(s);
        let mut rng = XorShift64::new(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.next_u64();
        for _ in 0..500 {
            let mut b = bytes.clone();
            let bit = (next() % (8 * b.len() as u64)) as usize;
            b[bit / 8] ^= 1 << (bit % 8);
            assert!(i.deserialize(&b).is_err(), "{id}: bit {bit} flipped was accepted");
            i.take_log();
        }
        for n in [0, 1, 8, 16, bytes.len() / 2, bytes.len() - 8, bytes.len() - 1] {
            assert!(i.deserialize(&bytes[..n]).is_err(), "{id}: truncated to {n}");
            i.take_log();
        }
        // another FMU's state
        let other = load_built(
            if id == "IsolatorMount" {
                "RigidSource"
            } else {
                "IsolatorMount"
            },
            "corrupt2",
        );
        let j = other.instantiate("other").unwrap();
        j.initialize(0.0);
        let foreign = j.serialize(j.get_state());
        assert!(i.deserialize(&foreign).is_err(), "{id} took another FMU's state");
        i.take_log();
        let back = i.deserialize(&bytes).unwrap();
        assert_eq!(i.set_state(back), OK, "{id}");
    }
}

/// What double-precision time itself allows at `t` seconds: the phase of
/// the 120 Hz cosine is known to ω·ε·t (the master's points and the
/// reference alike), a few times over.
fn time_resolution(t: f64) -> f64 {
    4.0 * 2.0 * PI * 120.0 * f64::EPSILON * t
}

#[test]
fn a_symmetric_hexapod_set_through_the_parameters_runs_and_equals_the_mobility_model() {
    // a mirror-symmetric 6-3 hexapod, exact to the last bit (repeated
    // poles), given to the default FMU through its parameters
    let mut cfg = IsolatorConfig::paper();
    let mut params: Vec<(String, f64)> = Vec::new();
    let mut tops: Vec<(String, i32)> = Vec::new();
    for (j, phi) in [90.0f64, 210.0, 330.0].iter().enumerate() {
        let p = phi.to_radians();
        let b = [0.13 * p.cos(), 0.13 * p.sin(), -0.37];
        for (a, x) in ["x", "y", "z"].iter().zip(b) {
            params.push((format!("B[{}].{a}", j + 1), x));
        }
        cfg.top[j] = nalgebra::Vector3::from(b);
        for (s, side) in [-1.0, 1.0].iter().enumerate() {
            let i = 2 * j + s;
            let q = p + side * 0.45;
            let a3 = [0.22 * q.cos(), 0.22 * q.sin(), 0.0];
            for (a, x) in ["x", "y", "z"].iter().zip(a3) {
                params.push((format!("A[{}].{a}", i + 1), x));
            }
            cfg.bottom[i] = nalgebra::Vector3::from(a3);
            cfg.limbs[i].top_joint = j;
            cfg.limbs[i].stiffness = 3e6;
            cfg.limbs[i].damping = 300.0;
            params.push((format!("limb[{}].k", i + 1), 3e6));
            params.push((format!("limb[{}].c", i + 1), 300.0));
            tops.push((format!("limb[{}].topJoint", i + 1), j as i32 + 1));
        }
    }
    let f0 = 120.0;
    params.extend([
        ("excitation.frequency".to_string(), f0),
        ("excitation.Fx".to_string(), 1.0),
        ("excitation.Fz".to_string(), 1.0),
        ("excitation.My".to_string(), 1.0),
    ]);
    let fmu = load_built("MultiDimIsolator", "hexapod");
    let i = fmu.instantiate("hexapod").unwrap();
    let named: Vec<(&str, f64)> = params.iter().map(|(n, x)| (n.as_str(), *x)).collect();
    assert_eq!(i.set_real(&named), OK, "{:?}", i.take_log());
    let named: Vec<(&str, i32)> = tops.iter().map(|(n, x)| (n.as_str(), *x)).collect();
    assert_eq!(i.set_integer(&named), OK);
    assert_eq!(i.set_boolean(&[("excitation.startSteady", true)]), OK);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK, "{:?}", i.take_log());
    let model = Model::new(&cfg).unwrap();
    let r = model
        .solve(
            f0,
            &Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0)),
        )
        .unwrap();
    let worst = steady_deviation(
        &i,
        f0,
        &[("joint[{k}].v", r.joint_velocity), ("limb[{k}].f", r.axial_force)],
    );
    assert!(worst < 1e-8, "{worst:e}");
}

/// `plate.nModes` at its permitted maximum, 400 (826 states): the FMU
/// assembles it through the structured modal form (docs/model.md §5; how
/// long that takes is the `instantiate_to_first_step_400_modes` bench, not a
/// test) and its 120 Hz steady state equals the mobility model with as
/// many modes.
#[test]
fn the_permitted_400_plate_modes_give_the_mobility_models_steady_state() {
    let mut cfg = IsolatorConfig::paper();
    if let isolator_model::config::FoundationKind::ClampedPlate(p) = &mut cfg.foundation.kind {
        p.modes = 400;
    }
    let fmu = load_built("MultiDimIsolator", "modes");
    let i = fmu.instantiate("modes").unwrap();
    assert_eq!(i.set_integer(&[("plate.nModes", 400)]), OK);
    assert_eq!(
        i.set_real(&[("excitation.Fx", 1.0), ("excitation.Fz", 1.0), ("excitation.My", 1.0)]),
        OK
    );
    assert_eq!(i.set_boolean(&[("excitation.startSteady", true)]), OK);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK, "{:?}", i.take_log());
    let model = Model::new(&cfg).unwrap();
    let force = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let r = model.solve(120.0, &force).unwrap();
    let worst = steady_deviation(
        &i,
        120.0,
        &[
            ("limb[{k}].f", r.axial_force),
            ("joint[{k}].v", r.joint_velocity),
            ("joint[{k}].F", r.joint_force),
        ],
    );
    assert!(worst < 1e-11, "{worst:e}");
}

/// Steps `i` 200 times by 0.1 ms from 0 and returns the largest deviation
/// of the outputs named by each pattern (`{k}` = 1…6) from the steady state
/// `Re(X e^{j2πf0 t})` of their amplitudes X, relative to each group's
/// largest amplitude.
fn steady_deviation(i: &Instance, f0: f64, groups: &[(&str, Vector6<C64>)]) -> f64 {
    let names: Vec<String> = groups
        .iter()
        .flat_map(|(pattern, _)| (1..=6).map(move |k| pattern.replace("{k}", &k.to_string())))
        .collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let scales: Vec<f64> = groups
        .iter()
        .map(|(_, x)| x.iter().map(|z| z.norm()).fold(0.0, f64::max))
        .collect();
    let h = 1e-4;
    let mut worst: f64 = 0.0;
    for k in 0..=200 {
        if k > 0 {
            assert_eq!(i.do_step((k - 1) as f64 * h, h), OK);
        }
        let y = i.get_real(&refs);
        let rot = C64::from_polar(1.0, 2.0 * PI * f0 * k as f64 * h);
        for (g, ((_, x), scale)) in groups.iter().zip(&scales).enumerate() {
            for m in 0..6 {
                worst = worst.max((y[6 * g + m] - (x[m] * rot).re).abs() / scale);
            }
        }
    }
    worst
}

#[test]
fn parameters_beyond_double_precision_are_refused_promptly_naming_the_parameter() {
    // each once hung fmi2ExitInitializationMode (an eigenvalue iteration
    // that never converged on the overflowing state matrix)
    let fmu = load_default("extreme");
    let outputs: Vec<u32> = fmu.output_vrs();
    for (name, x) in [
        ("limb[1].k", 1e308),
        ("limb[1].c", 1e308),
        ("limb[1].k", 1e200),
        ("plate.E", 1e300),
        ("source.density", 1e300),
        ("joint[1].mass", 1e300),
    ] {
        let i = fmu.instantiate("extreme").unwrap();
        assert_eq!(i.set_real(&[(name, x)]), OK, "{name}");
        assert_eq!(i.setup(0.0, None), OK);
        assert_eq!(i.enter_init(), OK);
        match i.exit_init() {
            OK => {
                // then every output is finite, or an error naming it
                assert_eq!(i.do_step(0.0, 1e-3), OK);
                let mut y = vec![0.0; outputs.len()];
                let s = i.get_real_vr(&outputs, &mut y);
                if s == OK {
                    assert!(y.iter().all(|v| v.is_finite()), "{name} = {x:e}: {y:?}");
                } else {
                    i.assert_error_naming(s, &["overflows double precision"]);
                }
            }
            s => i.assert_error_naming(s, &["fmi2ExitInitializationMode", name]),
        }
    }
}

#[test]
fn the_preset_s_large_static_strain_and_its_instability_are_logged_as_warnings_at_instantiation() {
    for id in ALL {
        let fmu = load_built(id, "strain");
        let i = fmu.instantiate("strain").unwrap();
        let log = i.take_log();
        let w: Vec<_> = log.iter().filter(|m| m.status == 1).collect();
        assert_eq!(w.len(), 2, "{id}: {log:?}");
        assert!(w.iter().all(|m| m.category == "logStatusWarning"));
        assert!(
            w[0].message.contains("limb 6 is shortened by 37 %"),
            "{id}: {}",
            w[0].message
        );
        assert!(
            w[1].message.contains("unstable") && w[1].message.contains("4 of the six eigenvalues"),
            "{id}: {}",
            w[1].message
        );
    }
}

/// `limbs.preloadStiffness` through the FMU: with the preset's limbs read
/// as N/mm (a stable mount) and the preload stiffness on, the 120 Hz steady
/// state equals the mobility model with the preload, joint forces included
/// (they carry the turned static forces). (The component FMUs with it:
/// tests/cosim.rs.)
#[test]
fn the_preload_stiffness_parameter_gives_the_mobility_models_steady_state() {
    let mut cfg = IsolatorConfig::paper();
    cfg.preload_stiffness = true;
    let mut params: Vec<(String, f64)> = Vec::new();
    for i in 0..6 {
        cfg.limbs[i].stiffness *= 1000.0;
        cfg.limbs[i].damping *= 1000.0;
        params.push((format!("limb[{}].k", i + 1), cfg.limbs[i].stiffness));
        params.push((format!("limb[{}].c", i + 1), cfg.limbs[i].damping));
    }
    let f0 = 120.0;
    params.extend([
        ("excitation.Fx".to_string(), 1.0),
        ("excitation.Fz".to_string(), 1.0),
        ("excitation.My".to_string(), 1.0),
    ]);
    let fmu = load_built("MultiDimIsolator", "preload");
    let i = fmu.instantiate("preload").unwrap();
    let named: Vec<(&str, f64)> = params.iter().map(|(n, x)| (n.as_str(), *x)).collect();
    assert_eq!(i.set_real(&named), OK, "{:?}", i.take_log());
    assert_eq!(
        i.set_boolean(&[("excitation.startSteady", true), ("limbs.preloadStiffness", true)]),
        OK
    );
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK, "{:?}", i.take_log());
    let model = Model::new(&cfg).unwrap();
    let plain = {
        let mut c = cfg.clone();
        c.preload_stiffness = false;
        Model::new(&c).unwrap()
    };
    let force = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let (r, p) = (model.solve(f0, &force).unwrap(), plain.solve(f0, &force).unwrap());
    let sf = r.joint_force.iter().map(|z| z.norm()).fold(0.0, f64::max);
    // the preload is visible in the joint forces at 120 Hz
    let shift = (r.joint_force - p.joint_force)
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        / sf;
    assert!(shift > 1e-5, "{shift:e}");
    let worst = steady_deviation(
        &i,
        f0,
        &[("joint[{k}].v", r.joint_velocity), ("joint[{k}].F", r.joint_force)],
    );
    assert!(
        worst < 1e-8 && worst < 1e-3 * shift,
        "{worst:e} (preload shift {shift:e})"
    );
}

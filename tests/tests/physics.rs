//! The FMU's physics through its C API: the 120 Hz steady case against the
//! mobility model, held inputs against an exact solution computed here from
//! M, C, K, energies, independent instances, reset, serialized states,
//! variable steps, the stop time.

mod common;

use common::Exact;
use fmi_harness::*;
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::{DVector, Vector6};
use std::f64::consts::PI;
use test_support::Lcg;

const F0: f64 = 120.0;

const OUT: [&str; 24] = [
    "source.vx",
    "source.vy",
    "source.vz",
    "source.wx",
    "source.wy",
    "source.wz",
    "limb[1].f",
    "limb[2].f",
    "limb[3].f",
    "limb[4].f",
    "limb[5].f",
    "limb[6].f",
    "joint[1].v",
    "joint[2].v",
    "joint[3].v",
    "joint[4].v",
    "joint[5].v",
    "joint[6].v",
    "joint[1].F",
    "joint[2].F",
    "joint[3].F",
    "joint[4].F",
    "joint[5].F",
    "joint[6].F",
];

fn excite(i: &Instance, steady: bool) {
    assert_eq!(
        i.set_real(&[
            ("excitation.frequency", F0),
            ("excitation.Fx", 1.0),
            ("excitation.Fz", 1.0),
            ("excitation.My", 1.0)
        ]),
        OK
    );
    assert_eq!(i.set_boolean(&[("excitation.startSteady", steady)]), OK);
}

/// Complex amplitudes of the 24 outputs from the mobility model.
fn mobility_amplitudes() -> Vec<C64> {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let f = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let r = model.solve(F0, &f).unwrap();
    let mut v = Vec::new();
    for x in [r.source_velocity, r.axial_force, r.joint_velocity, r.joint_force] {
        v.extend(x.iter().copied());
    }
    v
}

#[test]
fn steady_120_hz_equals_the_mobility_model_at_every_communication_point() {
    let fmu = load_default("steady");
    let amp = mobility_amplitudes();
    // scale per group of six (velocities, forces, …)
    let scale: Vec<f64> = (0..4)
        .map(|g| amp[6 * g..6 * g + 6].iter().map(|z| z.norm()).fold(0.0, f64::max))
        .collect();
    for h in [1e-5, 1e-4, 1e-3, 5e-3] {
        let i = fmu.instantiate("steady").unwrap();
        excite(&i, true);
        i.initialize(0.0);
        let mut t = 0.0;
        let mut worst: f64 = 0.0;
        for k in 0..=300 {
            if k > 0 {
                assert_eq!(i.do_step(t, h), OK);
                t = k as f64 * h;
            }
            let y = i.get_real(&OUT);
            let rot = C64::from_polar(1.0, 2.0 * PI * F0 * t);
            for (n, (yv, a)) in y.iter().zip(&amp).enumerate() {
                worst = worst.max((yv - (a * rot).re).abs() / scale[n / 6]);
            }
        }
        assert!(worst < 1e-9, "h = {h}: {worst:e}");
    }
}

#[test]
fn steady_energies_balance_and_match_the_harmonic_power() {
    let fmu = load_default("energy");
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let f = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let r = model.solve(F0, &f).unwrap();
    let i = fmu.instantiate("energy").unwrap();
    excite(&i, true);
    i.initialize(0.0);
    let h = 1.0 / (F0 * 16.0);
    let mut t = 0.0;
    for k in 1..=16 * 30 {
        assert_eq!(i.do_step(t, h), OK);
        t = k as f64 * h;
    }
    let e = i.get_real(&["energy.in", "energy.out", "energy.diss"]);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(e[0], e[1] + e[2]) < 1e-6, "{e:?}");
    assert!(
        rel(e[0], r.power_in * t) < 1e-6,
        "E_in {} vs P_in t {}",
        e[0],
        r.power_in * t
    );
    assert!(rel(e[1], r.power_out * t) < 1e-6);
    assert!(rel(e[2], r.power_dissipated * t) < 1e-6);
}

/// The 24 outputs of OUT from the exact solution's state.
fn exact_outputs(exact: &Exact, x: &DVector<f64>) -> Vec<f64> {
    let v = exact.values(x);
    let mut y: Vec<f64> = v.qd[..6].to_vec();
    y.extend(&v.f);
    y.extend(&v.vc);
    y.extend(&v.fc);
    y
}

#[test]
fn piecewise_constant_inputs_give_the_exact_held_input_solution() {
    let fmu = load_default("held");
    let h = 2e-3;
    let exact = Exact::new(&IsolatorConfig::paper(), h);
    let i = fmu.instantiate("held").unwrap();
    i.initialize(0.0);
    let mut x = DVector::zeros(2 * exact.n);
    let mut rng = Lcg::new(11);
    let mut rnd = || rng.centred();
    let names = [
        "source.Fx",
        "source.Fy",
        "source.Fz",
        "source.Mx",
        "source.My",
        "source.Mz",
    ];
    let mut u = [0.0; 6];
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    let mut t = 0.0;
    for k in 0..500 {
        if k % 20 == 0 {
            u = [
                20.0 * rnd(),
                20.0 * rnd(),
                50.0 * rnd(),
                2.0 * rnd(),
                2.0 * rnd(),
                2.0 * rnd(),
            ];
            let pairs: Vec<(&str, f64)> = names.iter().copied().zip(u).collect();
            assert_eq!(i.set_real(&pairs), OK);
        }
        assert_eq!(i.do_step(t, h), OK);
        t = (k + 1) as f64 * h;
        x = exact.step(&x, &u);
        let want = exact_outputs(&exact, &x);
        let got = i.get_real(&OUT);
        for (g, w) in got.iter().zip(&want) {
            worst = worst.max((g - w).abs());
            scale = scale.max(w.abs());
        }
    }
    assert!(worst < 1e-9 * scale, "deviation {worst:e} of {scale:e}");
}

/// First-order hold through fmi2SetRealInputDerivatives: inputs that ramp
/// over each step (a new rate every few steps, continuous values) give the
/// exact solution of M, C, K under the piecewise-linear wrench, and the
/// energies still close the balance E_in − E_out − E_diss = E_stored.
#[test]
fn ramped_inputs_give_the_exact_first_order_hold_solution() {
    let fmu = load_default("ramp");
    let h = 2e-3;
    let exact = Exact::new(&IsolatorConfig::paper(), h);
    let i = fmu.instantiate("ramp").unwrap();
    i.initialize(0.0);
    let names = [
        "source.Fx",
        "source.Fy",
        "source.Fz",
        "source.Mx",
        "source.My",
        "source.Mz",
    ];
    let vrs: Vec<u32> = names.iter().map(|n| fmu.vr(n)).collect();
    let mut x = DVector::zeros(2 * exact.n);
    let mut u = [0.0; 6];
    let mut rng = Lcg::new(5);
    let mut rnd = || rng.centred();
    let mut r = [0.0; 6];
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for k in 0..300 {
        if k % 15 == 0 {
            r = [
                2e3 * rnd(),
                2e3 * rnd(),
                5e3 * rnd(),
                2e2 * rnd(),
                2e2 * rnd(),
                2e2 * rnd(),
            ];
            assert_eq!(i.set_input_derivatives_vr(&vrs, &[1; 6], &r), OK);
        }
        assert_eq!(i.set_real_vr(&vrs, &u), OK);
        assert_eq!(i.do_step(k as f64 * h, h), OK);
        x = exact.step_ramp(&x, &u, &r);
        for j in 0..6 {
            u[j] += r[j] * h;
        }
        // the outputs at the step's end belong to the inputs there
        assert_eq!(i.set_real_vr(&vrs, &u), OK);
        let want = exact_outputs(&exact, &x);
        for (g, w) in i.get_real(&OUT).iter().zip(&want) {
            worst = worst.max((g - w).abs());
            scale = scale.max(w.abs());
        }
    }
    assert!(worst < 1e-9 * scale, "deviation {worst:e} of {scale:e}");
    let e = i.get_real(&["energy.in", "energy.out", "energy.diss", "energy.stored"]);
    assert!((e[0] - e[1] - e[2] - e[3]).abs() <= 1e-7 * e[0].abs(), "{e:?}");
}

fn run(i: &Instance, steps: usize, h: f64, t0: f64) -> Vec<f64> {
    let mut t = t0;
    for k in 0..steps {
        assert_eq!(i.do_step(t, h), OK);
        t = t0 + (k + 1) as f64 * h;
    }
    i.get_real(&OUT)
}

#[test]
fn instances_are_independent_interleaved_and_on_two_threads() {
    let fmu = load_default("instances");
    let setup = |i: &Instance, k: f64| {
        excite(i, false);
        assert_eq!(i.set_real(&[("limb[1].k", k), ("source.Fz", 3.0)]), OK);
        i.initialize(0.0);
    };
    // each alone
    let a = fmu.instantiate("a").unwrap();
    setup(&a, 3000.0);
    let alone_a = run(&a, 200, 1e-3, 0.0);
    drop(a);
    let b = fmu.instantiate("b").unwrap();
    setup(&b, 5000.0);
    let alone_b = run(&b, 200, 1e-3, 0.0);
    drop(b);
    assert_ne!(alone_a, alone_b, "different parameters give different results");
    // interleaved
    let a = fmu.instantiate("a").unwrap();
    let b = fmu.instantiate("b").unwrap();
    setup(&a, 3000.0);
    setup(&b, 5000.0);
    let mut t = 0.0;
    for k in 0..200 {
        assert_eq!(a.do_step(t, 1e-3), OK);
        assert_eq!(b.do_step(t, 1e-3), OK);
        t = (k + 1) as f64 * 1e-3;
    }
    assert_eq!(a.get_real(&OUT), alone_a);
    assert_eq!(b.get_real(&OUT), alone_b);
    drop((a, b));
    // on two threads
    std::thread::scope(|s| {
        let ta = s.spawn(|| {
            let a = fmu.instantiate("a").unwrap();
            setup(&a, 3000.0);
            run(&a, 200, 1e-3, 0.0)
        });
        let tb = s.spawn(|| {
            let b = fmu.instantiate("b").unwrap();
            setup(&b, 5000.0);
            run(&b, 200, 1e-3, 0.0)
        });
        assert_eq!(ta.join().unwrap(), alone_a);
        assert_eq!(tb.join().unwrap(), alone_b);
    });
}

#[test]
fn reset_gives_a_fresh_instance() {
    let fmu = load_default("reset");
    let fresh = fmu.instantiate("fresh").unwrap();
    excite(&fresh, false);
    fresh.initialize(0.0);
    let want = run(&fresh, 100, 1e-3, 0.0);
    let i = fmu.instantiate("used").unwrap();
    assert_eq!(i.set_real(&[("limb[2].k", 9999.0)]), OK);
    i.initialize(0.0);
    assert_eq!(i.set_real(&[("source.Fx", 4.0)]), OK);
    run(&i, 50, 1e-3, 0.0);
    assert_eq!(i.reset(), OK);
    assert_eq!(
        i.get_real_vr(&[fmu.vr("limb[2].k")], &mut [0.0]),
        ERROR,
        "Get is illegal right after Reset"
    );
    i.take_log();
    assert_eq!(i.reset(), OK);
    excite(&i, false);
    i.initialize(0.0);
    assert_eq!(
        i.get_real(&["limb[2].k", "source.Fx"]),
        vec![1500.0, 0.0],
        "defaults again"
    );
    assert_eq!(run(&i, 100, 1e-3, 0.0), want);
}

#[test]
fn a_serialized_state_continues_bit_identically_in_a_new_instance() {
    let fmu = load_default("serialize");
    let a = fmu.instantiate("a").unwrap();
    excite(&a, false);
    assert_eq!(a.set_real(&[("limb[4].c", 170.0)]), OK);
    a.initialize(0.0);
    run(&a, 137, 7e-4, 0.0);
    assert_eq!(a.set_real(&[("source.My", 0.3)]), OK);
    let t = 137.0 * 7e-4;
    let st = a.get_state();
    let bytes = a.serialize(st);
    let b = fmu.instantiate("b").unwrap();
    let restored = b.deserialize(&bytes).expect("deserializes");
    assert_eq!(b.set_state(restored), OK);
    let ya = run(&a, 250, 7e-4, t);
    let yb = run(&b, 250, 7e-4, t);
    assert_eq!(ya, yb, "bit-identical continuation");
    let ea = a.get_real(&["energy.in", "energy.diss", "energy.out", "limb[4].c"]);
    let eb = b.get_real(&["energy.in", "energy.diss", "energy.out", "limb[4].c"]);
    assert_eq!(ea, eb);
    // get/set in the same instance: back in time
    assert_eq!(a.set_state(st), OK);
    assert_eq!(run(&a, 250, 7e-4, t), ya);
    assert_eq!(a.free_state(st), OK);
    assert_eq!(b.free_state(restored), OK);
    // garbage is refused
    let mut bad = bytes.clone();
    bad[0] ^= 0xff;
    assert_eq!(b.deserialize(&bad).err(), Some(ERROR));
    assert!(b.logged(&["not a serialized state"]));
}

#[test]
fn variable_step_sizes_land_on_the_fixed_step_trajectory() {
    let fmu = load_default("varstep");
    let fixed = fmu.instantiate("fixed").unwrap();
    let var = fmu.instantiate("var").unwrap();
    for i in [&fixed, &var] {
        excite(i, false);
        assert_eq!(i.set_real(&[("source.Fz", -2.0)]), OK);
        i.initialize(0.0);
    }
    let base = 5e-4;
    let pattern = [1usize, 3, 2, 7, 1, 4, 10];
    let (mut tf, mut tv) = (0.0, 0.0);
    let mut n = 0usize;
    for round in 0..40 {
        let m = pattern[round % pattern.len()];
        for _ in 0..m {
            assert_eq!(fixed.do_step(tf, base), OK);
            n += 1;
            tf = n as f64 * base;
        }
        assert_eq!(var.do_step(tv, base * m as f64), OK);
        tv += base * m as f64;
        let (a, b) = (fixed.get_real(&OUT), var.get_real(&OUT));
        let scale = a.iter().map(|x| x.abs()).fold(0.0, f64::max);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9 * scale, "after {n} base steps: {x} vs {y}");
        }
    }
}

#[test]
fn the_stop_time_is_respected() {
    let fmu = load_default("stop");
    let i = fmu.instantiate("stop").unwrap();
    assert_eq!(i.setup(0.0, Some(0.01)), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.do_step(0.0, 0.006), OK);
    assert_eq!(i.do_step(0.006, 0.006), DISCARD);
    let mut term = 0;
    let mut last = 0.0;
    unsafe {
        assert_eq!((fmu.fns.fmi2GetBooleanStatus)(i.c, 3, &mut term), OK);
        assert_eq!((fmu.fns.fmi2GetRealStatus)(i.c, 2, &mut last), OK);
    }
    assert_eq!(term, 1);
    assert!((last - 0.01).abs() < 1e-15, "{last}");
    // time accumulated as an importer does (t += h) is accepted
    let j = fmu.instantiate("acc").unwrap();
    j.initialize(0.0);
    let mut t = 0.0;
    for _ in 0..1000 {
        assert_eq!(j.do_step(t, 0.1), OK);
        t += 0.1;
    }
}

#[test]
fn initial_outputs_are_available_in_initialization_mode() {
    // importers read InitialUnknowns between Enter- and ExitInitializationMode
    let fmu = load_default("init-get");
    let amp = mobility_amplitudes();
    let i = fmu.instantiate("init").unwrap();
    assert_eq!(
        i.set_real(&[("source.Fz", 0.0)]),
        OK,
        "inputs may be set before SetupExperiment"
    );
    excite(&i, true);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_init(), OK);
    let y = i.get_real(&OUT);
    let scale: Vec<f64> = (0..4)
        .map(|g| amp[6 * g..6 * g + 6].iter().map(|z| z.norm()).fold(0.0, f64::max))
        .collect();
    for (n, (yv, a)) in y.iter().zip(&amp).enumerate() {
        assert!((yv - a.re).abs() < 1e-6 * scale[n / 6], "{}: {yv} vs {}", OUT[n], a.re);
    }
    // a parameter set in initialization mode is honoured at exit
    assert_eq!(
        i.set_real(&[("excitation.Fz", 0.0), ("excitation.Fx", 0.0), ("excitation.My", 0.0)]),
        OK
    );
    assert_eq!(i.exit_init(), OK);
    let z = i.get_real(&["source.vx", "energy.in"]);
    assert_eq!(z, vec![0.0, 0.0], "no excitation, at rest");
}

//! Tunable parameters (the excitation, each limb's k and c) changed during
//! a run, and the derived centre of mass, through the C API: a mid-run
//! change of k and c equals the exact solution of M q̈ + C q̇ + K q = F with
//! the new matrices from the physical state at that instant; an excitation
//! change obeys superposition; model exchange reports the new states at the
//! event and then follows co-simulation.

mod common;

use common::Exact;
use fmi_harness::integrate::Gauss2;
use fmi_harness::*;
use isolator_model::IsolatorConfig;
use nalgebra::DVector;

const OUT: [&str; 12] = [
    "source.vx",
    "source.vz",
    "source.wy",
    "limb[1].f",
    "limb[3].f",
    "limb[6].f",
    "joint[2].v",
    "joint[5].v",
    "joint[1].F",
    "joint[4].F",
    "source.z",
    "limb[2].e",
];

/// The outputs of OUT from the exact solution's state.
fn exact_outputs(exact: &Exact, x: &DVector<f64>) -> Vec<f64> {
    let v = exact.values(x);
    vec![
        v.qd[0], v.qd[2], v.qd[4], v.f[0], v.f[2], v.f[5], v.vc[1], v.vc[4], v.fc[0], v.fc[3], v.q[2], v.e[1],
    ]
}

fn worst(got: &[f64], want: &[f64]) -> (f64, f64) {
    got.iter().zip(want).fold((0.0f64, 0.0f64), |(w, s), (g, x)| {
        (w.max((g - x).abs()), s.max(x.abs()))
    })
}

#[test]
fn a_mid_run_change_of_k_and_c_equals_the_exact_solution_from_that_state() {
    let fmu = load_built("MultiDimIsolator", "tune-k");
    let h = 2e-3;
    let cfg0 = IsolatorConfig::paper();
    let mut cfg1 = cfg0.clone();
    cfg1.limbs[1].stiffness *= 3.0;
    cfg1.limbs[4].damping *= 0.25;
    let (e0, e1) = (Exact::new(&cfg0, h), Exact::new(&cfg1, h));
    let u = [5.0, -3.0, 20.0, 0.4, -0.2, 0.1];
    let names = [
        "source.Fx",
        "source.Fy",
        "source.Fz",
        "source.Mx",
        "source.My",
        "source.Mz",
    ];
    let i = fmu.instantiate("tune").unwrap();
    let pairs: Vec<(&str, f64)> = names.iter().copied().zip(u).collect();
    assert_eq!(i.set_real(&pairs), OK);
    i.initialize(0.0);
    let mut x = DVector::zeros(2 * e0.n);
    let (mut w, mut s) = (0.0f64, 0.0f64);
    let mut jump = 0.0;
    for k in 0..200 {
        if k == 80 {
            let before = i.get_real(&["energy.stored", "limb[2].e"]);
            // between steps: the new values take effect from this instant
            let set = [
                ("limb[2].k", cfg1.limbs[1].stiffness),
                ("limb[5].c", cfg1.limbs[4].damping),
            ];
            assert_eq!(i.set_real(&set), OK, "{:?}", i.take_log());
            assert!(i.logged(&["tunable parameters changed", "carries over"]));
            // the stiffer spring holds ½ Δk e² more at the same elongation
            let after = i.get_real(&["energy.stored", "limb[2].e"]);
            assert!(
                (after[1] - before[1]).abs() <= 1e-12 * before[1].abs(),
                "the elongation carries over"
            );
            jump = after[0] - before[0];
            let dk = cfg1.limbs[1].stiffness - cfg0.limbs[1].stiffness;
            let want = 0.5 * dk * before[1] * before[1];
            assert!((jump - want).abs() <= 1e-9 * want.abs(), "{jump:e} vs {want:e}");
        }
        assert_eq!(i.do_step(k as f64 * h, h), OK);
        x = if k < 80 { e0.step(&x, &u) } else { e1.step(&x, &u) };
        let want = exact_outputs(if k < 80 { &e0 } else { &e1 }, &x);
        let (a, b) = worst(&i.get_real(&OUT), &want);
        w = w.max(a);
        s = s.max(b);
    }
    assert!(w <= 1e-9 * s, "{w:e} of {s:e}");
    // the energies carry over: the balance closes but for the step change
    // of the stored energy at the retune (work of the tuner, not of F_S)
    let e = i.get_real(&["energy.in", "energy.out", "energy.diss", "energy.stored"]);
    assert!(
        (e[0] - e[1] - e[2] - (e[3] - jump)).abs() <= 1e-7 * e[0].abs(),
        "{e:?}, jump {jump:e}"
    );
}

/// The response is linear in the excitation: switching the amplitudes from
/// a₁ to a₂ at t₁ gives the run with a₁ throughout plus the run at rest
/// until t₁ and excited with a₂ − a₁ from then on (phase from the absolute
/// time, state continuous).
#[test]
fn an_excitation_change_obeys_superposition() {
    let fmu = load_built("MultiDimIsolator", "tune-exc");
    let h = 1e-3;
    let set = |i: &Instance, a: [f64; 3], f: f64| {
        assert_eq!(
            i.set_real(&[
                ("excitation.frequency", f),
                ("excitation.Fx", a[0]),
                ("excitation.Fz", a[1]),
                ("excitation.My", a[2])
            ]),
            OK,
            "{:?}",
            i.take_log()
        );
    };
    let (a1, a2) = ([1.0, 0.5, 0.1], [-0.3, 2.0, 0.05]);
    let (f, t1) = (37.0, 40);
    let d = [a2[0] - a1[0], a2[1] - a1[1], a2[2] - a1[2]];
    let runs: Vec<Instance> = (0..3).map(|k| fmu.instantiate(&format!("r{k}")).unwrap()).collect();
    set(&runs[0], a1, f);
    set(&runs[1], a1, f);
    set(&runs[2], [0.0; 3], f);
    for r in &runs {
        r.initialize(0.0);
    }
    let (mut w, mut s) = (0.0f64, 0.0f64);
    for k in 0..150 {
        if k == t1 {
            set(&runs[0], a2, f);
            set(&runs[2], d, f);
        }
        for r in &runs {
            assert_eq!(r.do_step(k as f64 * h, h), OK);
        }
        let y: Vec<Vec<f64>> = runs.iter().map(|r| r.get_real(&OUT)).collect();
        let sum: Vec<f64> = y[1].iter().zip(&y[2]).map(|(a, b)| a + b).collect();
        let (a, b) = worst(&y[0], &sum);
        w = w.max(a);
        s = s.max(b);
    }
    assert!(w <= 1e-9 * s, "{w:e} of {s:e}");
}

/// Model exchange: a tunable parameter is set in event mode (in
/// continuous-time mode it is refused, naming the way), the event iteration
/// reports the new state values and nominals, and the run then follows
/// the co-simulation instance that made the same change.
#[test]
fn model_exchange_takes_tunable_parameters_at_events() {
    let fmu = load_built("MultiDimIsolator", "tune-me");
    let u = [("source.Fz", 20.0), ("source.Mx", 0.3)];
    let me = fmu.instantiate_me("me").unwrap();
    assert_eq!(me.set_real(&u), OK);
    me.initialize_me(0.0);
    let h = 2e-5;
    let mut g = Gauss2::new(&me, 0.0, h);
    for _ in 0..500 {
        g.step();
    }
    let t1 = g.t;
    me.assert_error_naming(
        me.set_real(&[("limb[3].k", 4000.0)]),
        &["limb[3].k", "fmi2EnterEventMode"],
    );
    // (an error leaves the instance in the error state: the run goes on in
    // a fresh one from a stored state)
    let me = fmu.instantiate_me("me2").unwrap();
    assert_eq!(me.set_real(&u), OK);
    me.initialize_me(0.0);
    let mut g = Gauss2::new(&me, 0.0, h);
    for _ in 0..500 {
        g.step();
    }
    assert_eq!(me.enter_event_mode(), OK);
    assert_eq!(me.set_real(&[("limb[3].k", 4000.0)]), OK, "{:?}", me.take_log());
    let (s, info) = me.new_discrete_states();
    assert_eq!(s, OK);
    assert_eq!((info.values_changed, info.nominals_changed), (1, 1));
    let (_, again) = me.new_discrete_states();
    assert_eq!(again.values_changed, 0, "reported once");
    assert_eq!(me.enter_continuous_time_mode(), OK);
    let mut g = Gauss2::new(&me, t1, h);
    for _ in 0..1000 {
        g.step();
    }
    let cs = fmu.instantiate("cs").unwrap();
    assert_eq!(cs.set_real(&u), OK);
    cs.initialize(0.0);
    assert_eq!(cs.do_step(0.0, t1), OK);
    assert_eq!(cs.set_real(&[("limb[3].k", 4000.0)]), OK);
    assert_eq!(cs.do_step(t1, g.t - t1), OK);
    let (w, s) = worst(&me.get_real(&OUT), &cs.get_real(&OUT));
    assert!(w <= 1e-7 * s, "{w:e} of {s:e}");
}

/// The centre of mass follows the source's height unless given; giving it
/// (any of source.c.*) keeps it where it was put.
#[test]
fn the_centre_of_mass_is_derived_unless_given() {
    let fmu = load_built("MultiDimIsolator", "centre");
    let i = fmu.instantiate("c").unwrap();
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_init(), OK);
    let b1z = i.get_real(&["B[1].z"])[0];
    let c0 = i.get_real(&["source.c.z"])[0];
    let h0 = i.get_real(&["source.height"])[0];
    assert!((c0 - (b1z - h0 / 2.0)).abs() < 1e-12, "{c0} vs {b1z} − {h0}/2");
    assert_eq!(i.set_real(&[("source.height", 0.3)]), OK);
    let c1 = i.get_real(&["source.c.z"])[0];
    assert!((c1 - (b1z - 0.15)).abs() < 1e-12, "c.z = {c1}");
    assert_eq!(i.set_real(&[("source.c.z", -0.5)]), OK);
    assert_eq!(i.set_real(&[("source.height", 0.2)]), OK);
    assert_eq!(i.get_real(&["source.c.z"])[0], -0.5);
    assert!(i.get_boolean_named("source.centreGiven"));
    assert_eq!(i.exit_init(), OK, "{:?}", i.take_log());
    assert_eq!(i.do_step(0.0, 1e-3), OK);
}

//! The four FMUs as model exchange, through the C API as an importer drives
//! them: the state machine, the harness's own integrator (two-stage
//! Gauss–Legendre with the FMU's Jacobian) against the same FMU in
//! co-simulation and against the mobility model at 120 Hz, exact
//! directional derivatives against central differences, and the model
//! structure against the Jacobian.

use fmi_harness::integrate::{Gauss2, derivative_vrs, jacobian};
use fmi_harness::*;
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;
use std::f64::consts::PI;

const ALL: [&str; 4] = ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"];

fn input_names(fmu: &Fmu) -> Vec<String> {
    fmu.md.names_with("input")
}

fn output_names(fmu: &Fmu) -> Vec<String> {
    fmu.md.names_with("output")
}

/// Distinct, deterministic input values of realistic size.
fn some_inputs(fmu: &Fmu) -> Vec<(String, f64)> {
    input_names(fmu)
        .into_iter()
        .enumerate()
        .map(|(k, n)| {
            let scale = if n.contains(".v") { 1e-3 } else { 1.0 };
            (n, scale * (0.3 + 0.17 * ((k * 7) % 11) as f64 - 0.8))
        })
        .collect()
}

fn set_inputs(i: &Instance, u: &[(String, f64)]) {
    let pairs: Vec<(&str, f64)> = u.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    assert_eq!(i.set_real(&pairs), OK, "{:?}", i.take_log());
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn the_model_exchange_state_machine() {
    for id in ALL {
        let fmu = load_built(id, "me-sm");
        let me = fmu.md.model_exchange.as_ref().expect("a ModelExchange element");
        assert_eq!(me.model_identifier, id);
        assert_eq!(me.directional_derivative, Some(true));
        let n = fmu.n_states();
        assert!(n >= 6, "{id}: {n} states");
        let i = fmu.instantiate_me("sm").unwrap();
        // co-simulation functions are refused, naming the interface
        assert_eq!(i.setup(0.0, None), OK);
        assert_eq!(i.enter_init(), OK);
        let mut x = vec![0.0; n];
        assert_eq!(i.get_states(&mut x), OK, "{id}: initial states in initialization mode");
        assert_eq!(i.exit_init(), OK, "{:?}", i.take_log());
        // event mode: no continuous states to set yet (an error leaves the
        // instance in the error state, so a fresh one goes on)
        i.assert_error_naming(i.set_states(&x), &["fmi2SetContinuousStates", "Illegal call sequence"]);
        let i = fmu.instantiate_me("sm").unwrap();
        i.initialize(0.0);
        let (s, info) = i.new_discrete_states();
        assert_eq!(s, OK);
        assert_eq!(
            (
                info.new_discrete_states_needed,
                info.terminate_simulation,
                info.next_event_time_defined
            ),
            (0, 0, 0)
        );
        assert_eq!(i.enter_continuous_time_mode(), OK);
        // continuous-time mode: the sizes are checked, NaN states refused
        // (each error leaves its instance in the error state)
        let fresh = || {
            let j = fmu.instantiate_me("sm").unwrap();
            j.initialize_me(0.0);
            j
        };
        let j = fresh();
        j.assert_error_naming(j.get_derivatives(&mut vec![0.0; n + 1]), &["nx", &format!("{n}")]);
        let mut bad = x.clone();
        bad[0] = f64::NAN;
        let j = fresh();
        j.assert_error_naming(j.set_states(&bad), &["must be finite"]);
        let j = fresh();
        j.assert_error_naming(j.get_event_indicators(&mut [0.0]), &["no event indicators"]);
        assert_eq!(i.get_event_indicators(&mut []), OK);
        let mut nominal = vec![0.0; n];
        assert_eq!(i.get_nominals(&mut nominal), OK);
        assert!(nominal.iter().all(|v| *v > 0.0 && v.is_finite()), "{id}: {nominal:?}");
        assert_eq!(i.set_states(&x), OK);
        assert_eq!(i.set_time(1e-3), OK);
        let mut dx = vec![0.0; n];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        assert_eq!(i.completed_integrator_step(), (OK, false, false));
        // input derivatives belong to co-simulation
        let vr = fmu.vr(&input_names(&fmu)[0]);
        let j = fmu.instantiate_me("sm").unwrap();
        j.assert_error_naming(j.set_input_derivatives_vr(&[vr], &[1], &[1.0]), &["co-simulation"]);
        // back to event mode and out
        assert_eq!(i.enter_event_mode(), OK);
        assert_eq!(i.terminate(), OK);
        // no steps in model exchange
        let i = fmu.instantiate_me("sm").unwrap();
        i.initialize_me(0.0);
        i.assert_error_naming(i.do_step(0.0, 1e-3), &["fmi2DoStep", "co-simulation function"]);
        // a co-simulation instance refuses the model-exchange functions
        let cs = fmu.instantiate("cs").unwrap();
        cs.initialize(0.0);
        cs.assert_error_naming(cs.get_derivatives(&mut dx), &["model-exchange function"]);
    }
}

/// The harness integrates each FMU as model exchange from rest under
/// constant inputs and lands where the same FMU's exact co-simulation
/// stepper does.
#[test]
fn model_exchange_follows_co_simulation() {
    for id in ALL {
        let fmu = load_built(id, "me-cs");
        let u = some_inputs(&fmu);
        let outs = output_names(&fmu);
        let outs: Vec<&str> = outs.iter().map(|s| s.as_str()).collect();
        let (t_end, h) = (0.02, 2e-5);
        let me = fmu.instantiate_me("me").unwrap();
        set_inputs(&me, &u);
        me.initialize_me(0.0);
        let mut g = Gauss2::new(&me, 0.0, h);
        let steps = (t_end / h).round() as usize;
        for _ in 0..steps {
            g.step();
        }
        let ym = me.get_real(&outs);
        let cs = fmu.instantiate("cs").unwrap();
        set_inputs(&cs, &u);
        cs.initialize(0.0);
        for k in 0..20 {
            assert_eq!(cs.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        let yc = cs.get_real(&outs);
        let d: Vec<f64> = ym.iter().zip(&yc).map(|(a, b)| a - b).collect();
        assert!(
            max_abs(&d) <= 1e-7 * max_abs(&yc),
            "{id}: {:e} of {:e}",
            max_abs(&d),
            max_abs(&yc)
        );
    }
}

/// `MultiDimIsolator` as model exchange started on the 120 Hz steady state
/// stays on the mobility model's steady response (docs/model.md §4).
#[test]
fn model_exchange_reproduces_the_120_hz_steady_state() {
    let fmu = load_built("MultiDimIsolator", "me-steady");
    let names = [
        "source.vx",
        "source.vz",
        "source.wy",
        "limb[1].f",
        "limb[4].f",
        "joint[2].v",
        "joint[5].F",
    ];
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let f = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let r = model.solve(120.0, &f).unwrap();
    let amp = [
        r.source_velocity[0],
        r.source_velocity[2],
        r.source_velocity[4],
        r.axial_force[0],
        r.axial_force[3],
        r.joint_velocity[1],
        r.joint_force[4],
    ];
    let me = fmu.instantiate_me("steady").unwrap();
    assert_eq!(
        me.set_real(&[
            ("excitation.frequency", 120.0),
            ("excitation.Fx", 1.0),
            ("excitation.Fz", 1.0),
            ("excitation.My", 1.0)
        ]),
        OK
    );
    assert_eq!(me.set_boolean(&[("excitation.startSteady", true)]), OK);
    me.initialize_me(0.0);
    let h = 2e-5;
    let mut g = Gauss2::new(&me, 0.0, h);
    let mut worst = 0.0f64;
    for k in 0..=1250 {
        if k > 0 {
            g.step();
        }
        if k % 25 == 0 {
            let y = me.get_real(&names);
            let rot = C64::from_polar(1.0, 2.0 * PI * 120.0 * g.t);
            for (yv, a) in y.iter().zip(&amp) {
                worst = worst.max((yv - (a * rot).re).abs() / a.norm());
            }
        }
    }
    assert!(worst < 1e-6, "{worst:e}");
}

/// fmi2GetDirectionalDerivative equals central differences of
/// fmi2GetDerivatives and fmi2GetReal, with respect to every state and
/// every input, at a point off the equilibrium, in model exchange; and in
/// co-simulation ∂outputs/∂inputs equals the difference of fmi2GetReal.
#[test]
fn directional_derivatives_are_exact() {
    for id in ALL {
        let fmu = load_built(id, "me-dd");
        let u = some_inputs(&fmu);
        let i = fmu.instantiate_me("dd").unwrap();
        set_inputs(&i, &u);
        i.initialize_me(0.0);
        let mut g = Gauss2::new(&i, 0.0, 1e-4);
        for _ in 0..30 {
            g.step();
        }
        let states: Vec<u32> = fmu.md.states().iter().map(|v| v.vr).collect();
        let ders = derivative_vrs(&i);
        let outs: Vec<u32> = output_names(&fmu).iter().map(|n| fmu.vr(n)).collect();
        let ins: Vec<u32> = input_names(&fmu).iter().map(|n| fmu.vr(n)).collect();
        let n = states.len();
        let mut nominal = vec![0.0; n];
        assert_eq!(i.get_nominals(&mut nominal), OK);
        let x0 = g.x.clone();
        let eval = |x: &[f64], du: Option<(usize, f64)>| -> (Vec<f64>, Vec<f64>) {
            let mut uu: Vec<f64> = u.iter().map(|p| p.1).collect();
            if let Some((k, d)) = du {
                uu[k] += d;
            }
            assert_eq!(i.set_real_vr(&ins, &uu), OK);
            assert_eq!(i.set_states(x), OK);
            let mut dx = vec![0.0; n];
            assert_eq!(i.get_derivatives(&mut dx), OK);
            let mut y = vec![0.0; outs.len()];
            assert_eq!(i.get_real_vr(&outs, &mut y), OK, "{:?}", i.take_log());
            (dx, y)
        };
        let unknowns: Vec<u32> = ders.iter().chain(&outs).copied().collect();
        let check = |column: &[f64], plus: &(Vec<f64>, Vec<f64>), minus: &(Vec<f64>, Vec<f64>), e: f64, what: &str| {
            let fd: Vec<f64> = plus
                .0
                .iter()
                .chain(&plus.1)
                .zip(minus.0.iter().chain(&minus.1))
                .map(|(p, m)| (p - m) / (2.0 * e))
                .collect();
            let scale = max_abs(&fd).max(max_abs(column));
            let diff: Vec<f64> = fd.iter().zip(column).map(|(a, b)| a - b).collect();
            assert!(
                max_abs(&diff) <= 1e-6 * scale + 1e-300,
                "{id} {what}: {:e} of {scale:e}",
                max_abs(&diff)
            );
        };
        for k in (0..n).step_by((n / 12).max(1)) {
            eval(&x0, None);
            let mut col = vec![0.0; unknowns.len()];
            assert_eq!(i.directional_vr(&unknowns, &[states[k]], &[1.0], &mut col), OK);
            let e = 1e-3 * nominal[k];
            let mut xp = x0.clone();
            xp[k] += e;
            let mut xm = x0.clone();
            xm[k] -= e;
            let (p, m) = (eval(&xp, None), eval(&xm, None));
            check(&col, &p, &m, e, &format!("state {k}"));
        }
        for k in 0..ins.len() {
            eval(&x0, None);
            let mut col = vec![0.0; unknowns.len()];
            assert_eq!(i.directional_vr(&unknowns, &[ins[k]], &[1.0], &mut col), OK);
            let e = 0.1;
            let (p, m) = (eval(&x0, Some((k, e))), eval(&x0, Some((k, -e))));
            check(&col, &p, &m, e, &input_names(&fmu)[k]);
        }
        // parameters are not knowns: a clear error
        let par = fmu.md.names_with("parameter")[0].clone();
        let mut one = [0.0];
        i.assert_error_naming(
            i.directional_vr(&[outs[0]], &[fmu.vr(&par)], &[1.0], &mut one),
            &[&par, "not a known"],
        );
        // co-simulation: outputs with respect to inputs at a fixed state
        let cs = fmu.instantiate("dd-cs").unwrap();
        set_inputs(&cs, &u);
        cs.initialize(0.0);
        assert_eq!(cs.do_step(0.0, 3e-3), OK);
        for k in 0..ins.len() {
            let mut col = vec![0.0; outs.len()];
            assert_eq!(cs.directional_vr(&outs, &[ins[k]], &[1.0], &mut col), OK);
            let base: Vec<f64> = u.iter().map(|p| p.1).collect();
            let at = |d: f64| {
                let mut uu = base.clone();
                uu[k] += d;
                assert_eq!(cs.set_real_vr(&ins, &uu), OK);
                let mut y = vec![0.0; outs.len()];
                assert_eq!(cs.get_real_vr(&outs, &mut y), OK);
                y
            };
            let (p, m) = (at(0.1), at(-0.1));
            check(
                &col,
                &(vec![], p),
                &(vec![], m),
                0.1,
                &format!("CS {}", input_names(&fmu)[k]),
            );
            at(0.0);
        }
    }
}

/// The model structure is the Jacobian's pattern: an output or state
/// derivative lists exactly the inputs and states whose directional
/// derivative does not vanish.
#[test]
fn the_model_structure_is_the_jacobians_pattern() {
    for id in ALL {
        let fmu = load_built(id, "me-ms");
        let u = some_inputs(&fmu);
        let i = fmu.instantiate_me("ms").unwrap();
        set_inputs(&i, &u);
        i.initialize_me(0.0);
        let mut g = Gauss2::new(&i, 0.0, 1e-4);
        for _ in 0..10 {
            g.step();
        }
        let vars = &fmu.md.model_variables.variables;
        let ms = &fmu.md.model_structure;
        let knowns: Vec<usize> = (0..vars.len())
            .filter(|&k| {
                vars[k].causality.as_deref() == Some("input") || fmu.md.states().iter().any(|s| s.vr == vars[k].vr)
            })
            .collect();
        let rows = ms
            .outputs
            .as_ref()
            .unwrap()
            .unknowns
            .iter()
            .chain(&ms.derivatives.as_ref().unwrap().unknowns);
        for unknown in rows {
            let listed: Vec<usize> = unknown
                .dependencies
                .as_deref()
                .unwrap_or_default()
                .split_whitespace()
                .map(|d| d.parse::<usize>().unwrap() - 1)
                .collect();
            let mut found = Vec::new();
            for &k in &knowns {
                let mut d = [0.0];
                let s = i.directional_vr(&[vars[unknown.index - 1].vr], &[vars[k].vr], &[1.0], &mut d);
                assert_eq!(s, OK);
                if d[0] != 0.0 {
                    found.push(k);
                }
            }
            assert_eq!(listed, found, "{id}: {}", vars[unknown.index - 1].name);
        }
        // and the Jacobian the integrator uses is square, finite
        let j = jacobian(&i);
        assert!(j.iter().all(|v| v.is_finite()));
    }
}

/// A parameter that changes the number of states cannot be given to a
/// model-exchange instance: the error names the parameters and the way out;
/// co-simulation takes it.
#[test]
fn a_different_state_count_is_refused_in_model_exchange_only() {
    let fmu = load_built("MultiDimIsolator", "me-count");
    let i = fmu.instantiate_me("count").unwrap();
    assert_eq!(i.set_integer(&[("plate.nModes", 12)]), OK);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_init(), OK);
    i.assert_error_naming(i.exit_init(), &["plate.nModes", "continuous states", "co-simulation"]);
    let cs = fmu.instantiate("count").unwrap();
    assert_eq!(cs.set_integer(&[("plate.nModes", 12)]), OK);
    cs.initialize(0.0);
    assert_eq!(cs.do_step(0.0, 1e-3), OK);
    // the mount's preload stiffness brings 15 states more (21)
    let mount = load_built("IsolatorMount", "me-count");
    let i = mount.instantiate_me("count").unwrap();
    assert_eq!(i.set_boolean(&[("limbs.preloadStiffness", true)]), OK);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_init(), OK);
    i.assert_error_naming(
        i.exit_init(),
        &["21 continuous states", "declares 6", "limbs.preloadStiffness"],
    );
    let cs = mount.instantiate("count").unwrap();
    assert_eq!(cs.set_boolean(&[("limbs.preloadStiffness", true)]), OK);
    cs.initialize(0.0);
    assert_eq!(cs.do_step(0.0, 1e-3), OK);
    let state = cs.get_state();
    let bytes = cs.serialize(state);
    assert!(cs.deserialize(&bytes).is_ok(), "the 21-state mount's state round-trips");
}

/// An FMU state taken in model exchange restores the same trajectory; a
/// co-simulation instance refuses it.
#[test]
fn model_exchange_states_round_trip() {
    for id in ALL {
        let fmu = load_built(id, "me-state");
        let u = some_inputs(&fmu);
        let i = fmu.instantiate_me("st").unwrap();
        set_inputs(&i, &u);
        i.initialize_me(0.0);
        let mut g = Gauss2::new(&i, 0.0, 1e-4);
        for _ in 0..20 {
            g.step();
        }
        let n = fmu.n_states();
        let mut x1 = vec![0.0; n];
        assert_eq!(i.get_states(&mut x1), OK);
        let s = i.get_state();
        let bytes = i.serialize(s);
        for _ in 0..20 {
            g.step();
        }
        assert_eq!(i.set_state(s), OK, "{:?}", i.take_log());
        let mut x2 = vec![0.0; n];
        assert_eq!(i.get_states(&mut x2), OK);
        let d: Vec<f64> = x1.iter().zip(&x2).map(|(a, b)| a - b).collect();
        assert!(max_abs(&d) <= 1e-12 * max_abs(&x1), "{id}: {:e}", max_abs(&d));
        let cs = fmu.instantiate("st-cs").unwrap();
        let back = cs.deserialize(&bytes).expect("deserializes");
        cs.assert_error_naming(cs.set_state(back), &["other interface"]);
    }
}

/// Derivatives that overflow under states the importer set are an error
/// naming the state whose derivative it is and the largest state, not the
/// output that happens to be that derivative (an energy's is a power).
#[test]
fn overflowing_derivatives_name_the_states() {
    let mut named = 0;
    for id in ALL {
        let fmu = load_built(id, "me-overflow");
        let n = fmu.n_states();
        let i = fmu.instantiate_me("overflow").unwrap();
        i.initialize_me(0.0);
        let mut x = vec![0.0; n];
        assert_eq!(i.get_states(&mut x), OK);
        for v in x.iter_mut() {
            *v = 1e300;
        }
        assert_eq!(i.set_states(&x), OK);
        let mut dx = vec![0.0; n];
        let s = i.get_derivatives(&mut dx);
        if s == OK {
            assert!(dx.iter().all(|d| d.is_finite()), "{id}");
            continue;
        }
        i.assert_error_naming(s, &["the derivative of the state", "the largest state is", "overflows"]);
        named += 1;
    }
    assert!(named > 0, "no FMU's derivatives overflowed at states of 1e300");
}

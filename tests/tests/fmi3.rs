//! The FMI 3.0 FMUs (`target/fmu/fmi3/`) through their C API, as an
//! importer drives them: the variables are the FMI 2.0 rows as arrays; co-
//! simulation (held and ramped inputs, tunables, the stop time, event
//! mode) equals the FMI 2.0 sibling to the last bit; the 120 Hz case
//! against the mobility model as co-simulation and as model exchange
//! (integrated here); Jacobians (directional against finite differences,
//! adjoint against directional); FMU states; bad input refused naming
//! the element and the reason.

use fmi_harness::fmi3::*;
use fmi_harness::*;
use fmu_schema::fmi3::{Role, Table3, table3};
use fmu_schema::variables::{Causality, ModelKind, Variable, describe};
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;
use std::f64::consts::PI;
use test_support::XorShift64;

struct Pair {
    fmu2: Fmu,
    fmu3: Fmu3,
    rows: Vec<Variable>,
    t3: Table3,
}

fn pair(kind: ModelKind, tag: &str) -> Pair {
    let rows = describe(kind, &IsolatorConfig::paper(), false).unwrap().rows;
    let t3 = table3(&rows);
    Pair {
        fmu2: load_built(kind.identifier(), tag),
        fmu3: load_built3(kind.identifier(), tag),
        rows,
        t3,
    }
}

impl Pair {
    fn rows_of(&self, c: Causality) -> Vec<usize> {
        (0..self.rows.len()).filter(|r| self.rows[*r].causality == c).collect()
    }

    /// The FMI 3.0 variables holding rows of causality `c`.
    fn vars_of(&self, c: Causality) -> Vec<&fmu_schema::fmi3::Var3> {
        self.t3
            .vars
            .iter()
            .filter(|v| v.role == Role::Rows && self.rows[v.rows[0]].causality == c)
            .collect()
    }

    /// Sets input rows `u` (and their rates `du`) on both instances.
    fn set_inputs(&self, i2: &Instance, i3: &Instance3, u: &[f64], du: Option<&[f64]>) {
        let rows: Vec<u32> = self.rows_of(Causality::Input).iter().map(|r| *r as u32).collect();
        assert_eq!(i2.set_real_vr(&rows, u), OK);
        if let Some(du) = du {
            assert_eq!(i2.set_input_derivatives_vr(&rows, &vec![1; rows.len()], du), OK);
        }
        let (mut vrs, mut vals) = (Vec::new(), Vec::new());
        for v in self.vars_of(Causality::Input) {
            vrs.push(v.vr);
            for r in &v.rows {
                vals.push(u[rows.iter().position(|x| *x as usize == *r).unwrap()]);
            }
            if let Some(du) = du {
                vrs.push(v.vr + 1);
                assert_eq!(self.t3.vars[v.vr as usize + 1].role, Role::InputRates);
                for r in &v.rows {
                    vals.push(du[rows.iter().position(|x| *x as usize == *r).unwrap()]);
                }
            }
        }
        assert_eq!(i3.set_f64_vr(&vrs, &vals), OK, "{:?}", i3.take_log());
    }

    /// Every output row from both: (FMI 2.0, FMI 3.0 in row order).
    fn outputs(&self, i2: &Instance, i3: &Instance3) -> (Vec<f64>, Vec<f64>) {
        let rows = self.rows_of(Causality::Output);
        let vrs: Vec<u32> = rows.iter().map(|r| *r as u32).collect();
        let mut y2 = vec![0.0; rows.len()];
        assert_eq!(i2.get_real_vr(&vrs, &mut y2), OK);
        let vars = self.vars_of(Causality::Output);
        let n: usize = vars.iter().map(|v| v.len()).sum();
        let mut flat = vec![0.0; n];
        let v3: Vec<u32> = vars.iter().map(|v| v.vr).collect();
        assert_eq!(i3.get_f64_vr(&v3, &mut flat), OK, "{:?}", i3.take_log());
        let mut by_row = vec![f64::NAN; self.rows.len()];
        let mut pos = 0;
        for v in &vars {
            for r in &v.rows {
                by_row[*r] = flat[pos];
                pos += 1;
            }
        }
        (y2, rows.iter().map(|r| by_row[*r]).collect())
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn the_fmi3_variables_are_the_fmi2_rows_as_arrays() {
    for kind in ModelKind::set(false) {
        let p = pair(kind, "vars3");
        let md = &p.fmu3.md;
        assert!(md.has_me && md.has_cs, "{kind:?}");
        assert_ne!(
            md.token, p.fmu2.md.guid,
            "{kind:?}: the token is the FMI 3.0 description's own"
        );
        assert_eq!(md.vars.len(), p.t3.vars.len(), "{kind:?}");
        for (v, s) in md.vars.iter().zip(&p.t3.vars) {
            assert_eq!(
                (v.name.as_str(), v.vr, v.len()),
                (s.name.as_str(), s.vr, s.len()),
                "{kind:?}"
            );
            if s.role == Role::Rows {
                let row = &p.fmu2.md.model_variables.variables[s.rows[0]];
                assert_eq!(v.unit, row.real.as_ref().and_then(|r| r.unit.clone()), "{}", v.name);
            }
        }
        assert_eq!(md.var("time").map(|v| v.causality.as_str()), Some("independent"));
        assert_eq!(md.n_states(), p.fmu2.n_states(), "{kind:?}: the same states");
        for d in &md.derivatives {
            let der = md.by_vr(*d).unwrap();
            let of = md.by_vr(der.derivative.expect("a derivative names its state")).unwrap();
            assert_eq!(der.len(), of.len(), "{} is the derivative of {}", der.name, of.name);
        }
    }
}

#[test]
fn co_simulation_equals_the_fmi2_sibling_to_the_bit_held_and_ramped() {
    for kind in ModelKind::set(false) {
        let p = pair(kind, "cs3");
        let n_in = p.rows_of(Causality::Input).len();
        let mut rng = XorShift64::new(0x9e37_79b9_7f4a_7c15 ^ kind as u64);
        let mut worst_ramp_effect: f64 = 0.0;
        for ramped in [false, true] {
            let i2 = p.fmu2.instantiate("cs2").unwrap();
            let i3 = p.fmu3.instantiate_cs("cs3").unwrap();
            let held = p.fmu2.instantiate("held").unwrap();
            i2.initialize(0.0);
            i3.initialize(0.0);
            held.initialize(0.0);
            let (h, mut t) = (1e-3, 0.0);
            for k in 0..60 {
                if k % 10 == 0 {
                    let u: Vec<f64> = (0..n_in).map(|_| rng.signed()).collect();
                    let du: Vec<f64> = (0..n_in).map(|_| 50.0 * rng.signed()).collect();
                    p.set_inputs(&i2, &i3, &u, ramped.then_some(&du[..]));
                    let rows: Vec<u32> = p.rows_of(Causality::Input).iter().map(|r| *r as u32).collect();
                    assert_eq!(held.set_real_vr(&rows, &u), OK);
                }
                let s = i3.do_step(t, h);
                assert_eq!(s.status, OK, "{:?}", i3.take_log());
                assert!(!s.terminate && !s.early_return && !s.event_handling_needed);
                assert_eq!(s.last_successful_time, t + h);
                assert_eq!(i2.do_step(t, h), OK);
                assert_eq!(held.do_step(t, h), OK);
                t += h;
                let (y2, y3) = p.outputs(&i2, &i3);
                let scale = max_abs(&y2).max(1e-300);
                let diff: Vec<f64> = y2.iter().zip(&y3).map(|(a, b)| a - b).collect();
                assert!(
                    max_abs(&diff) <= 1e-13 * scale,
                    "{kind:?} ramped={ramped} step {k}: FMI 3.0 differs by {:e} (scale {scale:e})",
                    max_abs(&diff)
                );
                let (yh, _) = p.outputs(&held, &i3);
                let effect: Vec<f64> = yh.iter().zip(&y3).map(|(a, b)| a - b).collect();
                if ramped {
                    worst_ramp_effect = worst_ramp_effect.max(max_abs(&effect) / scale);
                }
            }
            assert_eq!(i3.get_f64(&["time"]), [t]);
        }
        // the input derivatives act (the comparison above would not see
        // them ignored on both sides otherwise)
        assert!(
            worst_ramp_effect > 1e-6,
            "{kind:?}: der(u) changes nothing ({worst_ramp_effect:e})"
        );
    }
}

const F0: f64 = 120.0;
const OUT3: [&str; 5] = ["source.v", "source.w", "limb.f", "joint.v", "joint.F"];

/// Complex amplitudes of source.v, source.w, limb.f, joint.v, joint.F.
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

fn excite(i: &Instance3) {
    assert_eq!(
        i.set_f64(&[
            ("excitation.frequency", &[F0]),
            ("excitation.F", &[1.0, 0.0, 1.0]),
            ("excitation.M", &[0.0, 1.0, 0.0]),
        ]),
        OK
    );
    assert_eq!(i.set_bool("excitation.startSteady", true), OK);
}

/// The largest deviation of the 24 outputs now from the steady state at
/// `t`, per group of six relative to the group's amplitude.
fn steady_error(i: &Instance3, amp: &[C64], t: f64) -> f64 {
    let y = i.get_f64(&OUT3);
    let rot = C64::from_polar(1.0, 2.0 * PI * F0 * t);
    let mut worst: f64 = 0.0;
    for (n, (yv, a)) in y.iter().zip(amp).enumerate() {
        let g = n / 6;
        let scale = amp[6 * g..6 * g + 6].iter().map(|z| z.norm()).fold(0.0, f64::max);
        worst = worst.max((yv - (a * rot).re).abs() / scale);
    }
    worst
}

#[test]
fn the_120_hz_case_equals_the_mobility_model_as_co_simulation_and_model_exchange() {
    let fmu = load_built3("MultiDimIsolator", "steady3");
    let amp = mobility_amplitudes();
    let cs = fmu.instantiate_cs("cs").unwrap();
    excite(&cs);
    cs.initialize(0.0);
    let (h, mut worst) = (1e-4, steady_error(&cs, &amp, 0.0));
    for k in 1..=200 {
        assert_eq!(cs.do_step((k - 1) as f64 * h, h).status, OK);
        worst = worst.max(steady_error(&cs, &amp, k as f64 * h));
    }
    assert!(worst < 1e-6, "co-simulation: {worst:e}");

    // model exchange, integrated here by the classical Runge–Kutta method
    // (h = 5 µs: stable for the stiffest plate mode kept, 1e-9 accurate at
    // 120 Hz), over one period
    let me = fmu.instantiate_me("me").unwrap();
    excite(&me);
    me.initialize(0.0);
    let (s, flags) = me.update_discrete_states();
    assert_eq!((s, flags), (OK, [false; 5]));
    assert_eq!(me.enter_continuous_time_mode(), OK);
    let n = me.n_states();
    assert_eq!(n, fmu.md.n_states());
    let mut x = vec![0.0; n];
    assert_eq!(me.get_states(&mut x), OK);
    let rhs = |t: f64, x: &[f64]| -> Vec<f64> {
        assert_eq!(me.set_time(t), OK);
        assert_eq!(me.set_states(x), OK);
        let mut dx = vec![0.0; n];
        assert_eq!(me.get_derivatives(&mut dx), OK, "{:?}", me.take_log());
        dx
    };
    let (h, steps) = (5e-6, 1667);
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let t = k as f64 * h;
        let add = |x: &[f64], d: &[f64], c: f64| x.iter().zip(d).map(|(a, b)| a + c * b).collect::<Vec<_>>();
        let k1 = rhs(t, &x);
        let k2 = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
        let k3 = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
        let k4 = rhs(t + h, &add(&x, &k3, h));
        for j in 0..n {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        assert_eq!(me.set_time(t + h), OK);
        assert_eq!(me.set_states(&x), OK);
        assert_eq!(me.completed_integrator_step(), (OK, false, false));
        if k % 100 == 99 {
            worst = worst.max(steady_error(&me, &amp, t + h));
        }
    }
    assert!(worst < 1e-6, "model exchange: {worst:e}");
}

#[test]
fn model_exchange_equals_the_fmi2_sibling_at_any_state() {
    for kind in ModelKind::set(false) {
        let p = pair(kind, "me3");
        let i2 = p.fmu2.instantiate_me("me2").unwrap();
        let i3 = p.fmu3.instantiate_me("me3").unwrap();
        i2.initialize_me(0.0);
        i3.initialize(0.0);
        assert_eq!(i3.update_discrete_states().0, OK);
        assert_eq!(i3.enter_continuous_time_mode(), OK);
        let n = p.fmu2.n_states();
        assert_eq!(i3.n_states(), n);
        let mut rng = XorShift64::new(77 + kind as u64);
        let n_in = p.rows_of(Causality::Input).len();
        let mut nominal = vec![0.0; n];
        assert_eq!(i3.get_nominals(&mut nominal), OK);
        assert!(nominal.iter().all(|s| *s > 0.0));
        for _ in 0..5 {
            let u: Vec<f64> = (0..n_in).map(|_| rng.signed()).collect();
            p.set_inputs(&i2, &i3, &u, None);
            let x: Vec<f64> = nominal.iter().map(|s| s * rng.signed()).collect();
            let t = 0.01 * (rng.signed() + 1.0);
            assert_eq!(i2.set_time(t), OK);
            assert_eq!(i3.set_time(t), OK);
            assert_eq!(i2.set_states(&x), OK);
            assert_eq!(i3.set_states(&x), OK);
            let (mut d2, mut d3) = (vec![0.0; n], vec![1.0; n]);
            assert_eq!(i2.get_derivatives(&mut d2), OK);
            assert_eq!(i3.get_derivatives(&mut d3), OK);
            assert_eq!(d2, d3, "{kind:?}: derivatives");
            let mut back = vec![0.0; n];
            assert_eq!(i3.get_states(&mut back), OK);
            assert_eq!(back, x);
            let (y2, y3) = p.outputs(&i2, &i3);
            assert_eq!(y2, y3, "{kind:?}: outputs");
        }
    }
}

#[test]
fn adjoint_derivatives_are_the_transpose_of_the_directional_ones_and_these_are_finite_differences() {
    let p = pair(ModelKind::MultiDimIsolator, "adj3");
    let i3 = p.fmu3.instantiate_cs("adj").unwrap();
    excite(&i3);
    i3.initialize(0.0);
    for k in 0..7 {
        assert_eq!(i3.do_step(k as f64 * 1e-3, 1e-3).status, OK);
    }
    let f = p.fmu3.md.var("source.F").unwrap().vr;
    let m = p.fmu3.md.var("source.M").unwrap().vr;
    let unknowns: Vec<u32> = ["limb.f", "source.v", "power.in"]
        .iter()
        .map(|n| p.fmu3.vr(n))
        .collect();
    let nu = 6 + 3 + 1;
    // J column by column
    let mut j = vec![vec![0.0; 6]; nu];
    for c in 0..6 {
        let mut seed = vec![0.0; 6];
        seed[c] = 1.0;
        let (s, col) = i3.directional(&unknowns, &[f, m], &seed, nu);
        assert_eq!(s, OK, "{:?}", i3.take_log());
        for r in 0..nu {
            j[r][c] = col[r];
        }
    }
    // against central differences of the outputs in the inputs (linear,
    // but for the power: quadratic, so central differences are exact too)
    let y0 = i3.get_f64(&["limb.f", "source.v", "power.in"]);
    let scale = max_abs(&y0).max(1.0);
    for c in 0..6 {
        let d = 1e-3;
        let mut u = [0.0; 6];
        u[c] = d;
        assert_eq!(i3.set_f64(&[("source.F", &u[..3]), ("source.M", &u[3..])]), OK);
        let yp = i3.get_f64(&["limb.f", "source.v", "power.in"]);
        u[c] = -d;
        assert_eq!(i3.set_f64(&[("source.F", &u[..3]), ("source.M", &u[3..])]), OK);
        let ym = i3.get_f64(&["limb.f", "source.v", "power.in"]);
        for r in 0..nu {
            let fd = (yp[r] - ym[r]) / (2.0 * d);
            assert!(
                (fd - j[r][c]).abs() <= 1e-7 * scale.max(j[r][c].abs()),
                "J[{r}][{c}] = {} vs {fd}",
                j[r][c]
            );
        }
    }
    assert_eq!(i3.set_f64(&[("source.F", &[0.0; 3]), ("source.M", &[0.0; 3])]), OK);
    let mut rng = XorShift64::new(5);
    for _ in 0..3 {
        let w: Vec<f64> = (0..nu).map(|_| rng.signed()).collect();
        let (s, a) = i3.adjoint(&unknowns, &[f, m], &w, 6);
        assert_eq!(s, OK, "{:?}", i3.take_log());
        for c in 0..6 {
            let jt: f64 = (0..nu).map(|r| j[r][c] * w[r]).sum();
            assert!(
                (a[c] - jt).abs() <= 1e-12 * jt.abs().max(1.0),
                "adjoint[{c}] = {} vs {jt}",
                a[c]
            );
        }
    }
}

#[test]
fn fmu_states_round_trip_and_serialize_into_a_new_instance() {
    let fmu = load_built3("MultiDimIsolator", "state3");
    let i = fmu.instantiate_cs("a").unwrap();
    excite(&i);
    i.initialize(0.0);
    let h = 1e-3;
    for k in 0..5 {
        assert_eq!(i.do_step(k as f64 * h, h).status, OK);
    }
    let s = i.get_state();
    let bytes = i.serialize(s);
    let run = |inst: &Instance3, from: usize| -> Vec<f64> {
        for k in from..from + 7 {
            assert_eq!(inst.do_step(k as f64 * h, h).status, OK, "{:?}", inst.take_log());
        }
        inst.get_f64(&["limb.f", "source.v", "energy.in", "x"])
    };
    let first = run(&i, 5);
    assert_eq!(i.set_state(s), OK);
    assert_eq!(run(&i, 5), first, "the state restores exactly");
    let j = fmu.instantiate_cs("b").unwrap();
    let t = j.deserialize(&bytes).expect("deserializes");
    assert_eq!(j.set_state(t), OK, "{:?}", j.take_log());
    assert_eq!(
        run(&j, 5),
        first,
        "a serialized state continues bit-identically elsewhere"
    );
    assert_eq!(i.free_state(s), OK);
    assert_eq!(j.free_state(t), OK);
    // an FMI 2.0 state of the same model is not this FMU's
    let fmu2 = load_built("MultiDimIsolator", "state2");
    let i2 = fmu2.instantiate("c").unwrap();
    i2.initialize(0.0);
    let s2 = i2.get_state();
    let b2 = i2.serialize(s2);
    assert_eq!(j.deserialize(&b2).unwrap_err(), ERROR);
    assert!(j.logged(&["fmi3DeserializeFMUState"]), "{:?}", j.take_log());
}

/// fmi3DoStep refuses a step that would overflow the model's arithmetic
/// (1e308 s) or not advance the time with fmi3Discard: nothing moved, the
/// simulation not asked to end, no early return, lastSuccessfulTime the
/// current time; the next step is taken.
#[test]
fn a_step_that_would_overflow_is_discarded_and_the_instance_steps_on() {
    const DISCARD3: i32 = 2;
    let fmu = load_built3("MultiDimIsolator", "overflow3");
    let i = fmu.instantiate_cs("overflow").unwrap();
    i.initialize(0.0);
    let s = i.do_step(0.0, 1e-3);
    assert_eq!(s.status, OK, "{:?}", i.take_log());
    for h in [1e308, 1e-300] {
        let s = i.do_step(1e-3, h);
        let log = format!("{:?}", i.take_log());
        assert_eq!(s.status, DISCARD3, "h = {h}: {log}");
        assert!(
            !s.terminate && !s.early_return && !s.event_handling_needed,
            "h = {h}: {s:?}"
        );
        assert_eq!(s.last_successful_time, 1e-3, "h = {h}");
        assert!(log.contains("refused"), "h = {h}: {log}");
        assert_eq!(i.get_f64(&["time"]), [1e-3]);
    }
    let s = i.do_step(1e-3, 1e-3);
    assert_eq!(s.status, OK, "{:?}", i.take_log());
    assert_eq!(i.get_f64(&["time"]), [2e-3]);
}

#[test]
fn the_stop_time_ends_the_simulation_exactly_there() {
    let fmu = load_built3("IsolatorMount", "stop3");
    let i = fmu.instantiate_cs("stop").unwrap();
    assert_eq!(i.enter_init(0.0, Some(0.0105)), OK);
    assert_eq!(i.exit_init(), OK);
    let h = 1e-3;
    let mut k = 0;
    let last = loop {
        let s = i.do_step(k as f64 * h, h);
        assert_eq!(s.status, OK, "{:?}", i.take_log());
        k += 1;
        if s.terminate {
            break s;
        }
        assert!(k < 20, "never stopped");
    };
    assert_eq!(k, 11);
    assert_eq!(last.last_successful_time, 0.0105);
    assert!(!last.early_return, "earlyReturn was not allowed");
    assert_eq!(i.get_f64(&["time"]), [0.0105]);
    assert_eq!(i.terminate(), OK, "{:?}", i.take_log());
}

#[test]
fn tunable_parameters_act_between_steps_and_at_events() {
    let p = pair(ModelKind::MultiDimIsolator, "tune3");
    let i2 = p.fmu2.instantiate("t2").unwrap();
    let i3 = p.fmu3.instantiate_cs("t3").unwrap();
    i2.initialize(0.0);
    i3.initialize(0.0);
    let n_in = p.rows_of(Causality::Input).len();
    p.set_inputs(&i2, &i3, &vec![1.0; n_in], None);
    let h = 1e-3;
    for k in 0..20 {
        if k == 10 {
            let k6 = [1500.0, 2500.0, 2500.0, 3500.0, 3500.0, 3500.0];
            assert_eq!(i3.set_f64(&[("limb.k", &k6)]), OK, "{:?}", i3.take_log());
            let pairs: Vec<(String, f64)> = (0..6).map(|j| (format!("limb[{}].k", j + 1), k6[j])).collect();
            let named: Vec<(&str, f64)> = pairs.iter().map(|(n, x)| (n.as_str(), *x)).collect();
            assert_eq!(i2.set_real(&named), OK);
            assert_eq!(i3.get_f64(&["limb.k"]), k6);
        }
        assert_eq!(i3.do_step(k as f64 * h, h).status, OK);
        assert_eq!(i2.do_step(k as f64 * h, h), OK);
    }
    let (y2, y3) = p.outputs(&i2, &i3);
    assert_eq!(y2, y3);
    // a fixed parameter is not settable while running; nothing changes
    let before = i3.get_f64(&["plate.radius"]);
    i3.assert_error_naming(i3.set_f64(&[("plate.radius", &[0.4])]), &["plate.radius", "fixed"]);
    let i3 = p.fmu3.instantiate_cs("t4").unwrap();
    assert_eq!(i3.get_f64(&["plate.radius"]), before);

    // model exchange: at events only
    let me = p.fmu3.instantiate_me("me").unwrap();
    me.initialize(0.0);
    assert_eq!(me.update_discrete_states().0, OK);
    assert_eq!(me.enter_continuous_time_mode(), OK);
    me.assert_error_naming(
        me.set_f64(&[("limb.c", &[10.0; 6])]),
        &["limb.c[1]", "fmi3EnterEventMode"],
    );
    // (after an error the instance takes nothing but a reset)
    assert_eq!(me.enter_event_mode(), ERROR);
    assert_eq!(me.reset(), OK);
    me.initialize(0.0);
    assert_eq!(me.update_discrete_states().0, OK);
    assert_eq!(me.enter_continuous_time_mode(), OK);
    assert_eq!(me.enter_event_mode(), OK);
    assert_eq!(me.set_f64(&[("limb.c", &[10.0; 6])]), OK, "{:?}", me.take_log());
    let (s, flags) = me.update_discrete_states();
    assert_eq!(s, OK);
    assert!(
        flags[2] && flags[3],
        "nominals and values of the states changed: {flags:?}"
    );
    assert_eq!(me.update_discrete_states().1, [false; 5], "and only once");
}

#[test]
fn co_simulation_with_event_mode_follows_the_fmi3_state_machine() {
    let fmu = load_built3("RigidSource", "event3");
    let i = fmu
        .instantiate("ev", &fmu.md.token.clone(), false, true)
        .unwrap_or_else(|l| panic!("{l:?}"));
    i.initialize(0.0);
    // event mode first: no step until fmi3EnterStepMode
    i.assert_error_naming(i.do_step(0.0, 1e-3).status, &["fmi3DoStep", "Illegal call sequence"]);
    let i = fmu.instantiate("ev", &fmu.md.token.clone(), false, true).unwrap();
    i.initialize(0.0);
    assert_eq!(i.update_discrete_states(), (OK, [false; 5]));
    assert_eq!(i.enter_step_mode(), OK);
    assert_eq!(i.do_step(0.0, 1e-3).status, OK);
    assert_eq!(i.enter_event_mode(), OK);
    assert_eq!(
        i.set_f64(&[("excitation.frequency", &[50.0])]),
        OK,
        "tunable in event mode"
    );
    assert_eq!(i.update_discrete_states().0, OK);
    assert_eq!(i.enter_step_mode(), OK);
    assert_eq!(i.do_step(1e-3, 1e-3).status, OK);
    // without eventModeUsed there is no event mode
    let j = fmu.instantiate_cs("noev").unwrap();
    j.initialize(0.0);
    j.assert_error_naming(j.enter_event_mode(), &["eventModeUsed"]);
}

#[test]
fn output_derivatives_are_the_fmi2_siblings() {
    let p = pair(ModelKind::IsolatorMount, "od3");
    let i2 = p.fmu2.instantiate("o2").unwrap();
    let i3 = p.fmu3.instantiate_cs("o3").unwrap();
    i2.initialize(0.0);
    i3.initialize(0.0);
    let n_in = p.rows_of(Causality::Input).len();
    let mut rng = XorShift64::new(11);
    let u: Vec<f64> = (0..n_in).map(|_| rng.signed()).collect();
    let du: Vec<f64> = (0..n_in).map(|_| rng.signed()).collect();
    p.set_inputs(&i2, &i3, &u, Some(&du));
    assert_eq!(i3.do_step(0.0, 1e-3).status, OK);
    assert_eq!(i2.do_step(0.0, 1e-3), OK);
    let names: Vec<String> = (1..=3)
        .flat_map(|j| ["x", "y", "z"].map(|a| format!("top[{j}].F{a}")))
        .collect();
    let vrs: Vec<u32> = names.iter().map(|n| p.fmu2.vr(n)).collect();
    let mut d2 = vec![0.0; 9];
    assert_eq!(i2.get_output_derivatives_vr(&vrs, &[1; 9], &mut d2), OK);
    let (s, d3) = i3.output_derivatives(&[p.fmu3.vr("top.F")], &[1], 9);
    assert_eq!(s, OK, "{:?}", i3.take_log());
    assert_eq!(d2, d3);
    assert!(max_abs(&d3) > 0.0);
}

#[test]
fn bad_input_is_refused_naming_the_element_and_the_reason() {
    let fmu = load_built3("MultiDimIsolator", "bad3");
    let token = fmu.md.token.clone();
    let log = fmu
        .instantiate("x", "{00000000-0000-0000-0000-000000000000}", false, false)
        .err()
        .expect("refused");
    assert!(log.iter().any(|m| m.message.contains("instantiationToken")), "{log:?}");
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    let version = unsafe { std::ffi::CStr::from_ptr((fmu.fns.fmi3GetVersion)()) };
    assert_eq!(version.to_str(), Ok("3.0"));
    i.assert_error_naming(i.do_step(0.0, 1e-3).status, &["fmi3DoStep", "Illegal call sequence"]);
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    let k0 = i.get_f64(&["limb.k"]);
    i.assert_error_naming(
        i.set_f64(&[("limb.k", &[1000.0, 2000.0, -1.0, 3000.0, 3000.0, 3000.0])]),
        &["fmi3SetFloat64", "limb.k[3]", "must be > 0"],
    );
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    assert_eq!(i.get_f64(&["limb.k"]), k0, "a refused set changes nothing");
    let vr = fmu.vr("limb.k");
    i.assert_error_naming(i.set_f64_vr(&[vr], &[1.0; 5]), &["nValues = 5", "6 values"]);
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    i.assert_error_naming(
        i.set_f64(&[("source.F", &[0.0, f64::NAN, 0.0])]),
        &["source.F[2]", "finite"],
    );
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    i.assert_error_naming(i.set_f64(&[("time", &[1.0])]), &["time", "independent"]);
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    i.assert_error_naming(
        i.set_f64(&[("plate.nModes", &[3.0])]),
        &["plate.nModes", "Int32", "not Float64"],
    );
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    let mut f = [0f32; 1];
    let s = unsafe { (fmu.fns.fmi3GetFloat32)(i.c, &vr, 1, f.as_mut_ptr(), 1) };
    i.assert_error_naming(s, &["limb.k", "no Float32 variables"]);
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    i.initialize(0.0);
    let mut x = [0.0; 3];
    let s = i.get_states(&mut x);
    i.assert_error_naming(
        s,
        &["fmi3GetContinuousStates", "model-exchange function", "co-simulation"],
    );
    let i = fmu.instantiate("bad", &token, false, false).unwrap();
    i.initialize(0.0);
    let s = i.do_step(1.0, 1e-3);
    i.assert_error_naming(s.status, &["currentCommunicationPoint 1"]);
    let i = fmu.instantiate_me("bad").unwrap();
    i.initialize(0.0);
    let mut x = vec![0.0; 3];
    i.assert_error_naming(i.get_states(&mut x), &["nx = 3"]);
    // FMI 3.0's start values are readable right after instantiation
    let i = fmu.instantiate("start", &token, false, false).unwrap();
    assert_eq!(i.get_f64(&["limb.k"]), k0);
    assert_eq!(i.get_i32("plate.nModes").len(), 1);
    assert!(!i.get_bool("excitation.startSteady"));
}

#[test]
fn logging_speaks_fmi3_and_follows_the_categories() {
    let fmu = load_built3("PlateFoundation", "log3");
    let i = fmu.instantiate_cs("log").unwrap();
    i.initialize(0.0);
    assert_eq!(i.do_step(0.0, 1e-3).status, OK);
    let log = i.take_log();
    assert!(
        log.iter()
            .any(|m| m.category == "logEvents" && m.message.starts_with("fmi3InstantiateCoSimulation:")),
        "{log:?}"
    );
    assert!(
        log.iter()
            .any(|m| m.message.starts_with("fmi3ExitInitializationMode: model assembled")),
        "{log:?}"
    );
    i.assert_error_naming(
        i.set_f64(&[("bottom.F", &[f64::INFINITY; 18])]),
        &["bottom.F[1,1]", "finite"],
    );
    let all: Vec<String> = log.iter().map(|m| m.message.clone()).collect();
    assert!(
        all.iter().all(|m| !m.contains("fmi2")),
        "FMI 2.0 words in an FMI 3.0 log: {all:?}"
    );
    // categories: off silences the events, never the errors
    let i = fmu.instantiate_cs("quiet").unwrap();
    assert_eq!(i.set_debug_logging(false, &[]), OK);
    i.take_log();
    i.initialize(0.0);
    assert!(i.take_log().is_empty(), "events logged with logging off");
    i.assert_error_naming(i.do_step(0.0, -1.0).status, &["fmi3DoStep", "communicationStepSize"]);
    let i = fmu.instantiate_cs("cats").unwrap();
    i.assert_error_naming(
        i.set_debug_logging(true, &["logNoSuch"]),
        &["fmi3SetDebugLogging", "logNoSuch", "logEvents"],
    );
    // the core words its messages in the caller's API (none is rewritten
    // afterwards): a refused token, as model exchange and co-simulation
    for (me, instantiate) in [
        (false, "fmi3InstantiateCoSimulation"),
        (true, "fmi3InstantiateModelExchange"),
    ] {
        let refused = fmu
            .instantiate("wrong", "{00000000-0000-0000-0000-000000000000}", me, false)
            .err()
            .expect("a wrong instantiation token is refused");
        let said = format!("{instantiate}: Wrong instantiationToken");
        assert!(refused.iter().any(|m| m.message.starts_with(&said)), "{refused:?}");
        assert!(refused.iter().all(|m| !m.message.contains("fmi2")), "{refused:?}");
    }
}

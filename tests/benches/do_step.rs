//! `cargo bench --bench do_step` (needs `cargo xtask fmu` first): the built
//! MultiDimIsolator FMU through its C API, loaded by the harness.
//!
//! * `do_step` — one fmi2DoStep of the default FMU (84 states, 120 Hz
//!   internal excitation) at a step size seen before;
//! * `do_step_and_get_outputs` — the same plus fmi2GetReal of all 30 outputs;
//! * `do_step_and_get_joint_forces` — the same plus the six forces on the
//!   foundation (no energies asked for, so none computed);
//! * `me_set_states_and_get_derivatives` — model exchange: fmi2SetTime,
//!   fmi2SetContinuousStates and fmi2GetDerivatives (87 states), one
//!   right-hand side of the importer's integrator;
//! * `me_jacobian_column` — one column of ∂ẋ/∂x by fmi2GetDirectionalDerivative;
//! * `retune_limb_stiffness` — fmi2SetReal of a tunable `limb[2].k` between
//!   steps: the model re-assembled, the state carried over;
//! * `instantiate_to_first_step` — instantiate, initialize (model assembly),
//!   the first step, free.
//! * `instantiate_to_first_step_400_modes` — the same with `plate.nModes`
//!   at its permitted maximum (826 states).

use criterion::{Criterion, criterion_group, criterion_main};
use fmi_harness::{Instance, OK, load_default};
use std::hint::black_box;

fn excited(i: &Instance) {
    assert_eq!(
        i.set_real(&[("excitation.Fx", 1.0), ("excitation.Fz", 1.0), ("excitation.My", 1.0)]),
        OK
    );
    assert_eq!(i.set_boolean(&[("excitation.startSteady", true)]), OK);
    i.initialize(0.0);
}

fn benches(c: &mut Criterion) {
    let fmu = load_default("bench");
    let i = fmu.instantiate("bench").expect("instantiate");
    excited(&i);
    let h = 1e-3;
    let mut t = 0.0;
    c.bench_function("do_step", |b| {
        b.iter(|| {
            let s = unsafe { (fmu.fns.fmi2DoStep)(i.c, black_box(t), h, 1) };
            debug_assert_eq!(s, OK);
            t += h;
        })
    });
    let outputs: Vec<u32> = fmu.output_vrs();
    let mut values = vec![0.0; outputs.len()];
    // a fresh instance: `t` above kept counting
    let j = fmu.instantiate("bench2").expect("instantiate");
    excited(&j);
    let mut t = 0.0;
    c.bench_function("do_step_and_get_outputs", |b| {
        b.iter(|| {
            unsafe { (fmu.fns.fmi2DoStep)(j.c, t, h, 1) };
            t += h;
            j.get_real_vr(&outputs, &mut values);
            black_box(&values);
        })
    });
    // what a system simulation typically reads: the forces on the foundation
    let forces: Vec<u32> = (1..=6).map(|i| fmu.vr(&format!("joint[{i}].F"))).collect();
    let mut fv = vec![0.0; 6];
    let k = fmu.instantiate("bench3").expect("instantiate");
    excited(&k);
    let mut t = 0.0;
    c.bench_function("do_step_and_get_joint_forces", |b| {
        b.iter(|| {
            unsafe { (fmu.fns.fmi2DoStep)(k.c, t, h, 1) };
            t += h;
            k.get_real_vr(&forces, &mut fv);
            black_box(&fv);
        })
    });
    // model exchange: one derivative evaluation as an integrator makes it
    let m = fmu.instantiate_me("bench-me").expect("instantiate");
    assert_eq!(
        m.set_real(&[("excitation.Fx", 1.0), ("excitation.Fz", 1.0), ("excitation.My", 1.0)]),
        OK
    );
    m.initialize_me(0.0);
    let n = fmu.n_states();
    let mut x = vec![0.0; n];
    assert_eq!(m.get_states(&mut x), OK);
    let mut dx = vec![0.0; n];
    let mut t = 0.0;
    c.bench_function("me_set_states_and_get_derivatives", |b| {
        b.iter(|| {
            unsafe {
                (fmu.fns.fmi2SetTime)(m.c, t);
                (fmu.fns.fmi2SetContinuousStates)(m.c, x.as_ptr(), n);
                (fmu.fns.fmi2GetDerivatives)(m.c, dx.as_mut_ptr(), n);
            }
            t += 1e-6;
            black_box(&dx);
        })
    });
    let states: Vec<u32> = fmu.md.states().iter().map(|v| v.vr).collect();
    let ders = fmi_harness::integrate::derivative_vrs(&m);
    let mut col = vec![0.0; n];
    c.bench_function("me_jacobian_column", |b| {
        b.iter(|| {
            m.directional_vr(&ders, &states[..1], &[1.0], &mut col);
            black_box(&col);
        })
    });
    // a tunable stiffness changed between steps: re-assembly and state carry-over
    let r = fmu.instantiate("bench-retune").expect("instantiate");
    excited(&r);
    assert_eq!(r.do_step(0.0, h), OK);
    let mut k = 1000.0;
    c.bench_function("retune_limb_stiffness", |b| {
        b.iter(|| {
            k += 1.0;
            assert_eq!(r.set_real(&[("limb[2].k", k)]), OK);
        })
    });
    c.bench_function("instantiate_to_first_step", |b| {
        b.iter(|| {
            let k = fmu.instantiate("first").expect("instantiate");
            excited(&k);
            assert_eq!(k.do_step(0.0, h), OK);
        })
    });
}

fn many_modes(c: &mut Criterion) {
    let fmu = load_default("bench");
    c.bench_function("instantiate_to_first_step_400_modes", |b| {
        b.iter(|| {
            let k = fmu.instantiate("first").expect("instantiate");
            assert_eq!(k.set_integer(&[("plate.nModes", 400)]), OK);
            excited(&k);
            assert_eq!(k.do_step(0.0, 1e-3), OK);
        })
    });
}

criterion_group!(name = group; config = Criterion::default().sample_size(30); targets = benches);
criterion_group!(name = slow; config = Criterion::default().sample_size(10); targets = many_modes);
criterion_main!(group, slow);

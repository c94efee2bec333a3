//! The three components (mount, source, plate) against the monolithic
//! model: each is exact on its own, and coupled explicitly (zero-order hold
//! between components) they converge to the monolithic time-domain model at
//! first order in the step.

use isolator_model::components::{Mount, PlateFoundation, RigidSource};
use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
use isolator_model::{IsolatorConfig, Model};
use nalgebra::Vector3;
use std::sync::Arc;

const A: [f64; 6] = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];

#[test]
fn the_mount_obeys_its_constitutive_law_and_is_in_equilibrium() {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let mut m = Mount::new(&model).unwrap();
    let top = [
        Vector3::new(0.01, -0.02, 0.03),
        Vector3::new(0.0, 0.01, -0.01),
        Vector3::new(-0.02, 0.0, 0.02),
    ];
    let bottom: [Vector3<f64>; 6] = std::array::from_fn(|i| Vector3::new(0.0, 0.0, 0.001 * i as f64));
    let edot = m.elongation_rates(&top, &bottom);
    for _ in 0..1000 {
        m.step(1e-3, &top, &bottom);
    }
    let f = m.forces(&top, &bottom);
    for i in 0..6 {
        // e = ė t exactly for held velocities; f = k e + c ė
        let k = model.limbs[i].stiffness;
        let c = model.limbs[i].damping;
        let want = k * edot[i] * 1.0 + c * edot[i];
        assert!(
            (f.axial[i] - want).abs() < 1e-12 * want.abs().max(1.0),
            "limb {}",
            i + 1
        );
    }
    // massless limbs: what the mount exerts on top and bottom sums to zero
    let total: Vector3<f64> = f.top.iter().sum::<Vector3<f64>>() + f.bottom.iter().sum::<Vector3<f64>>();
    assert!(total.norm() < 1e-12 * f.axial.iter().map(|x| x.abs()).fold(0.0, f64::max));
}

/// Max over the 0.05 s run of |F_C,z(co-sim) − F_C(monolithic)| / amplitude.
fn cosim_error(model: &Model, h: f64) -> f64 {
    let td = Arc::new(
        TimeDomainModel::new(
            model,
            Some(CosineExcitation {
                frequency_hz: 120.0,
                amplitude: A,
            }),
        )
        .unwrap(),
    );
    let mut mono = Stepper::new(td, 0.0, [0.0; 6], false);
    let mut source = RigidSource::new(model, 120.0, A).unwrap();
    let mut mount = Mount::new(model).unwrap();
    let mut plate = PlateFoundation::new(model).unwrap();
    let steps = (0.05 / h).round() as usize;
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for _ in 0..steps {
        // Jacobi: every component reads the others' outputs at t
        let vb = source.joint_velocities();
        let va = plate.joint_velocities();
        let f = mount.forces(&vb, &va);
        let o = mono.outputs();
        for i in 0..6 {
            worst = worst.max((f.bottom[i].z - o.joint_force[i]).abs());
            scale = scale.max(o.joint_force[i].abs());
        }
        source.step(h, &f.top, &[0.0; 6]);
        plate.step(h, &f.bottom);
        mount.step(h, &vb, &va);
        mono.step(h);
    }
    worst / scale
}

#[test]
fn explicit_coupling_converges_to_the_monolithic_model_at_first_order() {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let errors: Vec<f64> = [4e-5, 2e-5, 1e-5].iter().map(|&h| cosim_error(&model, h)).collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((0.8..1.3).contains(&order), "observed order {order} from {errors:?}");
    }
    assert!(errors[2] < 0.01, "at h = 1e-5 s: {}", errors[2]);
}

#[test]
#[ignore = "prints the convergence table for the docs: cargo test --release -- --ignored --nocapture"]
fn convergence_table() {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    for h in [5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5] {
        println!(
            "h = {h:e} s: max |ΔF_C| / amplitude over 0.05 s = {:.3e}",
            cosim_error(&model, h)
        );
    }
}

/// Transverse joint forces varying linearly, `F(t) = F₀ + Ḟ t`.
fn ramp(t: f64) -> ([Vector3<f64>; 6], [Vector3<f64>; 6]) {
    let f0 = [3.0, -1.0, 0.5, 2.0, -2.5, 1.0];
    let rate = [400.0, 150.0, -300.0, 50.0, 250.0, -100.0];
    (
        std::array::from_fn(|i| Vector3::new(0.7, -0.2, f0[i] + rate[i] * t)),
        std::array::from_fn(|i| Vector3::new(-9.0, 4.0, rate[i])),
    )
}

#[test]
fn the_plate_is_exact_for_forces_varying_linearly_over_a_step() {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let h = 2e-3;
    // one ramp step of h, four of h/4 (the ramp's value at each start):
    // exact integration makes them agree to rounding
    let mut one = PlateFoundation::new(&model).unwrap();
    let (f, r) = ramp(0.0);
    one.step_ramp(h, &f, &r);
    let mut four = PlateFoundation::new(&model).unwrap();
    for k in 0..4 {
        let (f, r) = ramp(k as f64 * h / 4.0);
        four.step_ramp(h / 4.0, &f, &r);
    }
    // and many held steps at the mid-step values converge to it (O(δ²))
    let n = 4000;
    let mut held = PlateFoundation::new(&model).unwrap();
    for k in 0..n {
        let (f, _) = ramp((k as f64 + 0.5) * h / n as f64);
        held.step(h / n as f64, &f);
    }
    let (v1, v4, vh) = (one.joint_velocities(), four.joint_velocities(), held.joint_velocities());
    let scale = v1.iter().map(|v| v.z.abs()).fold(0.0, f64::max);
    assert!(scale > 1e-6, "the ramp moves the plate: {scale}");
    for i in 0..6 {
        assert_eq!((v1[i].x, v1[i].y), (0.0, 0.0), "in-plane joint velocities are zero");
        assert!(
            (v1[i].z - v4[i].z).abs() < 1e-11 * scale,
            "joint {}: {} vs {}",
            i + 1,
            v1[i].z,
            v4[i].z
        );
        assert!(
            (v1[i].z - vh[i].z).abs() < 1e-5 * scale,
            "joint {}: {} vs {}",
            i + 1,
            v1[i].z,
            vh[i].z
        );
    }
    // a ramp of zero rate is the held step
    let mut a = PlateFoundation::new(&model).unwrap();
    let mut b = PlateFoundation::new(&model).unwrap();
    let (f, _) = ramp(0.0);
    a.step(h, &f);
    b.step_ramp(h, &f, &[Vector3::zeros(); 6]);
    assert_eq!(a.joint_velocities(), b.joint_velocities());
}

#[test]
fn the_source_and_the_mount_are_exact_for_linear_inputs() {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    // source: a ramp force at B1 and a ramp moment; M Δtwist = ∫ wrench dt
    let mut s = RigidSource::new(&model, 120.0, [0.0; 6]).unwrap();
    let f0 = [Vector3::new(1.0, -2.0, 3.0), Vector3::zeros(), Vector3::zeros()];
    let f1 = [Vector3::new(10.0, 5.0, -20.0), Vector3::zeros(), Vector3::zeros()];
    let w0 = [0.0, 0.0, 0.0, 0.1, -0.2, 0.3];
    let w1 = [0.0, 0.0, 0.0, 1.0, 2.0, -3.0];
    let h = 0.01;
    s.step_ramp(h, &f0, &w0, &f1, &w1);
    let arm = model.config.top[0] - model.source.centre;
    let m = s.mass();
    let force = f0[0] * h + f1[0] * (h * h / 2.0);
    let moment = arm.cross(&force);
    for a in 0..3 {
        let want_v = force[a] / m[a];
        let want_w = (moment[a] + w0[3 + a] * h + w1[3 + a] * h * h / 2.0) / m[3 + a];
        assert!((s.twist[a] - want_v).abs() < 1e-14 * want_v.abs().max(1e-12));
        assert!((s.twist[3 + a] - want_w).abs() < 1e-12 * want_w.abs().max(1e-12));
    }
    // mount: e = ė₀ h + ë h²/2 for velocities linear in time
    let mut mount = Mount::new(&model).unwrap();
    let top = [
        Vector3::new(0.01, 0.0, 0.02),
        Vector3::new(0.0, -0.01, 0.0),
        Vector3::zeros(),
    ];
    let bottom: [Vector3<f64>; 6] = std::array::from_fn(|i| Vector3::new(0.0, 0.0, 1e-3 * i as f64));
    let top_rate = [
        Vector3::new(1.0, 2.0, -1.0),
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, 3.0),
    ];
    let bottom_rate: [Vector3<f64>; 6] = std::array::from_fn(|i| Vector3::new(0.0, 0.0, -0.5 * i as f64));
    let e0 = mount.elongation_rates(&top, &bottom);
    let e1 = mount.elongation_rates(&top_rate, &bottom_rate);
    mount.step_ramp(h, &top, &bottom, &top_rate, &bottom_rate);
    for i in 0..6 {
        let want = e0[i] * h + e1[i] * h * h / 2.0;
        assert!((mount.elongation[i] - want).abs() < 1e-15, "limb {}", i + 1);
    }
}

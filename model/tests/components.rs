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

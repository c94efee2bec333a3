//! Symmetric mounts and many plate modes in the time domain. A
//! mirror-symmetric 6-3 hexapod has repeated poles (split only by
//! rounding), which the real modal form must turn into well-conditioned
//! modal vectors rather than nearly parallel ones. Over a family of
//! symmetric and near-symmetric hexapods on the paper's plate (two
//! orientations of the bottom pairs, soft and stiff limbs, the symmetry
//! broken by 0 to 1e-3 of a coordinate), the time-domain steady state at
//! 120 Hz equals the mobility model to 1e-8 of each output group's
//! amplitude, and the modal basis stays well conditioned. Lightly damped
//! soft mounts beside the plate's stiff modes, which need the state matrix
//! balanced. And 200 and 400 plate modes, through the structured modal form.

use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::{Vector3, Vector6};
use std::f64::consts::PI;
use std::sync::Arc;

/// A 6-3 hexapod: top joints on r = 0.13 m at 90°, 210°, 330°, bottom
/// joints in pairs on r = 0.22 m at each top joint's angle + `offset` ±
/// 0.45 rad (under the top joint for offset 0, between two for 60°); limbs
/// of stiffness `k` and damping `k / 1e4`; A1.x moved by `delta`.
fn hexapod(offset: f64, k: f64, delta: f64) -> IsolatorConfig {
    let mut cfg = IsolatorConfig::paper();
    for (j, phi) in [90.0f64, 210.0, 330.0].iter().enumerate() {
        let p = phi.to_radians();
        cfg.top[j] = Vector3::new(0.13 * p.cos(), 0.13 * p.sin(), -0.37);
        for (s, side) in [-1.0, 1.0].iter().enumerate() {
            let q = p + offset + side * 0.45;
            cfg.bottom[2 * j + s] = Vector3::new(0.22 * q.cos(), 0.22 * q.sin(), 0.0);
            // between the top joints (offset 60°) a pair's limbs go to
            // the two top joints beside it
            cfg.limbs[2 * j + s].top_joint = if offset == 0.0 || s == 0 { j } else { (j + 1) % 3 };
            cfg.limbs[2 * j + s].stiffness = k;
            cfg.limbs[2 * j + s].damping = k * 1e-4;
        }
    }
    cfg.bottom[0].x += delta;
    cfg.source.centre = None;
    cfg
}

/// The largest deviation of the steady time-domain outputs from the
/// mobility model's at 120 Hz over 200 steps of 0.1 ms, per group relative
/// to the group's amplitude; and the modal basis's condition number.
fn steady_error(cfg: &IsolatorConfig) -> (f64, f64) {
    let model = Model::new(cfg).unwrap();
    let (f0, a) = (120.0, [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]);
    let r = model.solve(f0, &Vector6::from_fn(|k, _| C64::new(a[k], 0.0))).unwrap();
    let td = TimeDomainModel::new(
        &model,
        Some(CosineExcitation {
            frequency_hz: f0,
            amplitude: a,
        }),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", cfg.name));
    let svd = td.modal_basis().clone().svd(false, false);
    let cond = svd.singular_values.max() / svd.singular_values.min();
    let mut s = Stepper::new(Arc::new(td), 0.0, [0.0; 6], true);
    let groups = [r.source_velocity, r.axial_force, r.joint_velocity, r.joint_force];
    let scales: Vec<f64> = groups
        .iter()
        .map(|g| g.iter().map(|z| z.norm()).fold(0.0, f64::max))
        .collect();
    let h = 1e-4;
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        let o = s.outputs();
        let rot = C64::from_polar(1.0, 2.0 * PI * f0 * k as f64 * h);
        let got = [o.source_velocity, o.axial_force, o.joint_velocity, o.joint_force];
        for g in 0..4 {
            for i in 0..6 {
                worst = worst.max((got[g][i] - (groups[g][i] * rot).re).abs() / scales[g]);
            }
        }
        s.step(h);
    }
    (worst, cond)
}

#[test]
fn symmetric_and_near_symmetric_hexapods_keep_the_time_domain_exact() {
    let mut worst_case = (0.0, String::new());
    for offset in [0.0, 60f64.to_radians()] {
        for k in [3e3, 3e6] {
            for delta in [0.0, 1e-12, 1e-9, 1e-6, 1e-3] {
                let mut cfg = hexapod(offset, k, delta);
                cfg.name = format!("offset {offset:.3}, k {k:e}, delta {delta:e}");
                let (e, cond) = steady_error(&cfg);
                assert!(cond < 1e5, "{}: modal basis condition number {cond:e}", cfg.name);
                if e > worst_case.0 {
                    worst_case = (e, cfg.name.clone());
                }
            }
        }
    }
    assert!(worst_case.0 < 1e-8, "{}: {:e}", worst_case.1, worst_case.0);
}

#[test]
fn lightly_damped_soft_mounts_on_the_stiff_plate_too() {
    // soft, nearly undamped mount modes beside the plate's stiff ones: the
    // modal form is computed on the balanced state matrix, so rounding is
    // relative to each mode's own scale (3e-6 without balancing)
    let mut cfg = IsolatorConfig::paper();
    for l in cfg.limbs.iter_mut() {
        l.damping = l.stiffness * 1e-4;
    }
    let (e, cond) = steady_error(&cfg);
    assert!(e < 1e-8 && cond < 1e5, "{e:e} (condition number {cond:e})");
    let (e, _) = steady_error(&IsolatorConfig::paper());
    assert!(e < 1e-10, "the paper preset: {e:e}");
}

#[test]
fn many_plate_modes_keep_the_time_domain_exact() {
    // 200 and 400 modes (426 and 826 states) take the structured modal form
    // (docs/model.md §5): the stepped steady state equals the mobility
    // model with as many modes as closely as the paper's 30 modes do
    for n in [200, 400] {
        let mut cfg = IsolatorConfig::paper();
        if let isolator_model::config::FoundationKind::ClampedPlate(p) = &mut cfg.foundation.kind {
            p.modes = n;
        }
        let (e, cond) = steady_error(&cfg);
        assert!(e < 1e-11 && cond < 1e8, "{n} modes: {e:e} (condition number {cond:e})");
    }
}

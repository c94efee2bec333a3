//! Shared builders for the integration tests.
#![allow(dead_code)]

use isolator_model::config::{FoundationKind, JointMasses, PlateConfig};
use isolator_model::{C64, IsolatorConfig};
use nalgebra::{Vector3, Vector6};

pub fn paper() -> IsolatorConfig {
    IsolatorConfig::paper()
}

pub fn plate_of(cfg: &IsolatorConfig) -> PlateConfig {
    match &cfg.foundation.kind {
        FoundationKind::ClampedPlate(p) => p.clone(),
        _ => panic!("not a plate"),
    }
}

pub fn with_plate(mut cfg: IsolatorConfig, f: impl FnOnce(&mut PlateConfig)) -> IsolatorConfig {
    if let FoundationKind::ClampedPlate(p) = &mut cfg.foundation.kind {
        f(p);
    }
    cfg
}

pub fn rigid(mut cfg: IsolatorConfig) -> IsolatorConfig {
    cfg.foundation.kind = FoundationKind::Rigid;
    cfg.foundation.joint_masses = JointMasses::None;
    cfg
}

pub fn with_rods(mut cfg: IsolatorConfig, masses: [f64; 6]) -> IsolatorConfig {
    for (l, m) in cfg.limbs.iter_mut().zip(masses) {
        l.mass = m;
    }
    cfg
}

pub fn paper_force() -> Vector6<C64> {
    Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0))
}

/// A general complex wrench, all six components non-zero.
pub fn general_force() -> Vector6<C64> {
    Vector6::new(
        C64::new(0.7, -0.2),
        C64::new(-0.4, 0.3),
        C64::new(1.1, 0.05),
        C64::new(0.02, -0.03),
        C64::new(-0.05, 0.01),
        C64::new(0.03, 0.04),
    )
}

/// max_k |a_k − b_k| / max_k |b_k|
pub fn rel(a: &Vector6<C64>, b: &Vector6<C64>) -> f64 {
    let scale = b.iter().map(|z| z.norm()).fold(0.0, f64::max);
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max) / scale
}

pub fn rel_scalar(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A mirror-symmetric 6-3 hexapod (limbs paired at each top joint), whose
/// vertical translation decouples from every other rigid-body motion.
pub fn symmetric_hexapod(k: f64, c: f64) -> IsolatorConfig {
    let mut cfg = rigid(paper());
    let (r1, r2, h) = (0.13, 0.22, 0.37);
    let mut top = [Vector3::zeros(); 3];
    let mut bottom = [Vector3::zeros(); 6];
    for j in 0..3 {
        let th = std::f64::consts::FRAC_PI_2 + j as f64 * 2.0 * std::f64::consts::PI / 3.0;
        top[j] = Vector3::new(r1 * th.cos(), r1 * th.sin(), -h);
        for (s, sign) in [(0usize, -1.0), (1, 1.0)] {
            let a = th + sign * 0.45;
            bottom[2 * j + s] = Vector3::new(r2 * a.cos(), r2 * a.sin(), 0.0);
        }
    }
    cfg.top = top;
    cfg.bottom = bottom;
    for i in 0..6 {
        cfg.limbs[i].top_joint = i / 2;
        cfg.limbs[i].stiffness = k;
        cfg.limbs[i].damping = c;
        cfg.limbs[i].mass = 0.0;
    }
    cfg
}

/// Asserts that the time-domain realisation of `model` has the mobility
/// model's frequency response at each of `freqs` (v_S, f, v_C, F_C under
/// [`general_force`], 1e-9 relative; an exactly zero amplitude must come
/// out below 1e-15).
pub fn assert_realisation_matches_the_mobility_model(model: &isolator_model::Model, freqs: &[f64], name: &str) {
    use isolator_model::statespace::{Realisation, response_vector};
    let real = Realisation::new(model).unwrap();
    for &f in freqs {
        let r = model.solve(f, &general_force()).unwrap();
        let y = response_vector(&real, f, &general_force()).unwrap();
        let part = |k: usize| Vector6::from_fn(|i, _| y[6 * k + i]);
        for (what, a, b) in [
            ("v_S", part(0), r.source_velocity),
            ("f", part(1), r.axial_force),
            ("v_C", part(2), r.joint_velocity),
            ("F_C", part(3), r.joint_force),
        ] {
            if b.norm() == 0.0 {
                assert!(a.norm() < 1e-15, "{name}: {what} at {f} Hz should vanish");
                continue;
            }
            assert!(rel(&a, &b) < 1e-9, "{name}: {what} at {f} Hz: {:e}", rel(&a, &b));
        }
    }
}

/// The source's Newton–Euler balance about the fixed point c with the
/// preload stiffness: what the limbs must pass on to the foundation at f_hz
/// for the wrench `force` and the twist `v_s`,
/// `W_C = F_S − jω M_S v_S + [0; δu × W]` (the weight's own lever arm about
/// c changes as the source moves by δu = v/(jω), a term the geometric
/// stiffness alone carries).
pub fn newton_euler(
    model: &isolator_model::Model,
    f_hz: f64,
    force: &Vector6<C64>,
    v_s: &Vector6<C64>,
) -> Vector6<C64> {
    let jw = C64::new(0.0, 2.0 * std::f64::consts::PI * f_hz);
    let m = model.source.M.map(|x| C64::new(x, 0.0));
    let mut newton = force - m * v_s * jw;
    let du = v_s.fixed_rows::<3>(0) / jw;
    let weight =
        Vector3::new(0.0, 0.0, model.source.mass * isolator_model::config::STANDARD_GRAVITY).map(|x| C64::new(x, 0.0));
    let lever = du.cross(&weight);
    for k in 0..3 {
        newton[3 + k] += lever[k];
    }
    newton
}

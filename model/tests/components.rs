//! The three components (mount, source, plate) against the monolithic
//! model: each is exact on its own, and coupled explicitly (zero-order hold
//! between components) they converge to the monolithic time-domain model at
//! first order in the step.

use isolator_model::components::{FoundationComponent, Mount, RigidSource};
use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
use isolator_model::{IsolatorConfig, Model};
use nalgebra::{DMatrix, Vector3};
use num_complex::Complex64 as C64;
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
    let mut plate = FoundationComponent::new(model).unwrap();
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
    let mut one = FoundationComponent::new(&model).unwrap();
    let (f, r) = ramp(0.0);
    one.step_ramp(h, &f, &r);
    let mut four = FoundationComponent::new(&model).unwrap();
    for k in 0..4 {
        let (f, r) = ramp(k as f64 * h / 4.0);
        four.step_ramp(h / 4.0, &f, &r);
    }
    // and many held steps at the mid-step values converge to it (O(δ²))
    let n = 4000;
    let mut held = FoundationComponent::new(&model).unwrap();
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
    let mut a = FoundationComponent::new(&model).unwrap();
    let mut b = FoundationComponent::new(&model).unwrap();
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
        assert!((mount.elongation()[i] - want).abs() < 1e-15, "limb {}", i + 1);
    }
}

/// `A, B, C, D` of a model read through `directional` at rest.
fn jacobians(d: &mut dyn isolator_model::dynamics::Dynamics) -> [DMatrix<f64>; 4] {
    let (n, ni, no) = (d.n_states(), d.n_inputs(), d.n_outputs());
    let (u, x0) = (vec![0.0; ni], vec![0.0; n]);
    d.set_states(&u, &x0);
    let mut m = [
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, ni),
        DMatrix::zeros(no, n),
        DMatrix::zeros(no, ni),
    ];
    let (mut jr, mut jy) = (vec![0.0; n], vec![0.0; no]);
    for k in 0..n + ni {
        let (mut dx, mut du) = (vec![0.0; n], vec![0.0; ni]);
        if k < n {
            dx[k] = 1.0;
        } else {
            du[k - n] = 1.0;
        }
        d.directional(&u, &dx, &du, &mut jr, &mut jy);
        let (a, c) = if k < n { (0, 2) } else { (1, 3) };
        let col = if k < n { k } else { k - n };
        for i in 0..n {
            m[a][(i, col)] = jr[i];
        }
        for i in 0..no {
            m[c][(i, col)] = jy[i];
        }
    }
    m
}

/// The three components connected as the SSP connects them, solved in the
/// frequency domain from their Jacobians: the 24 × 6 response (source twist,
/// axial forces, transverse joint velocities and forces over a wrench at c),
/// in the realisation's order.
fn coupled_response(model: &Model, f_hz: f64) -> DMatrix<C64> {
    use isolator_model::dynamics::{FoundationDynamics, MountDynamics, SourceDynamics};
    let mut parts: [Box<dyn isolator_model::dynamics::Dynamics>; 3] = [
        Box::new(SourceDynamics(RigidSource::new(model, 120.0, [0.0; 6]).unwrap())),
        Box::new(MountDynamics {
            mount: Mount::new(model).unwrap(),
            t: 0.0,
        }),
        Box::new(FoundationDynamics::new(model, 0.0).unwrap()),
    ];
    let jac: Vec<[DMatrix<f64>; 4]> = parts.iter_mut().map(|d| jacobians(d.as_mut())).collect();
    let ns: Vec<usize> = jac.iter().map(|j| j[0].nrows()).collect();
    let ni: Vec<usize> = jac.iter().map(|j| j[1].ncols()).collect();
    let no: Vec<usize> = jac.iter().map(|j| j[2].nrows()).collect();
    let (nx, nu, ny) = (
        ns.iter().sum::<usize>(),
        ni.iter().sum::<usize>(),
        no.iter().sum::<usize>(),
    );
    let (mut a, mut b, mut c, mut d) = (
        DMatrix::<f64>::zeros(nx, nx),
        DMatrix::<f64>::zeros(nx, nu),
        DMatrix::<f64>::zeros(ny, nx),
        DMatrix::<f64>::zeros(ny, nu),
    );
    let (mut ox, mut ou, mut oy) = (0, 0, 0);
    for (k, j) in jac.iter().enumerate() {
        a.view_mut((ox, ox), (ns[k], ns[k])).copy_from(&j[0]);
        b.view_mut((ox, ou), (ns[k], ni[k])).copy_from(&j[1]);
        c.view_mut((oy, ox), (no[k], ns[k])).copy_from(&j[2]);
        d.view_mut((oy, ou), (no[k], ni[k])).copy_from(&j[3]);
        (ox, ou, oy) = (ox + ns[k], ou + ni[k], oy + no[k]);
    }
    // u = P y + E w: source ← mount's top forces (and w), mount ← source's
    // top velocities and plate's velocities, plate ← mount's bottom forces
    let (su, mu, pu) = (0, ni[0], ni[0] + ni[1]);
    let (sy, my, py) = (0, no[0], no[0] + no[1]);
    let mut p = DMatrix::<f64>::zeros(nu, ny);
    let mut e = DMatrix::<f64>::zeros(nu, 6);
    for r in 0..9 {
        p[(su + r, my + r)] = 1.0; // top[j].F
        p[(mu + r, sy + r)] = 1.0; // top[j].v
    }
    for r in 0..18 {
        p[(mu + 9 + r, py + r)] = 1.0; // bottom[i].v
        p[(pu + r, my + 9 + r)] = 1.0; // bottom[i].F
    }
    for k in 0..6 {
        e[(su + 9 + k, k)] = 1.0;
    }
    // (jω − A) x − B P y = B E w,  −C x + (I − D P) y = D E w
    let om = 2.0 * std::f64::consts::PI * f_hz;
    let mut sys = DMatrix::<C64>::zeros(nx + ny, nx + ny);
    let cx = |m: &DMatrix<f64>| m.map(|v| C64::new(v, 0.0));
    sys.view_mut((0, 0), (nx, nx)).copy_from(&(-cx(&a)));
    for i in 0..nx {
        sys[(i, i)] += C64::new(0.0, om);
    }
    sys.view_mut((0, nx), (nx, ny)).copy_from(&(-cx(&(&b * &p))));
    sys.view_mut((nx, 0), (ny, nx)).copy_from(&(-cx(&c)));
    sys.view_mut((nx, nx), (ny, ny))
        .copy_from(&cx(&(DMatrix::identity(ny, ny) - &d * &p)));
    let mut rhs = DMatrix::<C64>::zeros(nx + ny, 6);
    rhs.view_mut((0, 0), (nx, 6)).copy_from(&cx(&(&b * &e)));
    rhs.view_mut((nx, 0), (ny, 6)).copy_from(&cx(&(&d * &e)));
    let sol = sys
        .lu()
        .solve(&rhs)
        .expect("the coupled system is regular off its poles");
    let y = sol.rows(nx, ny);
    let mut out = DMatrix::<C64>::zeros(24, 6);
    for k in 0..6 {
        for i in 0..6 {
            out[(i, k)] = y[(sy + 9 + i, k)]; // twist
            out[(6 + i, k)] = y[(my + 27 + i, k)]; // axial forces
            out[(12 + i, k)] = y[(py + 3 * i + 2, k)]; // v_C (z)
            out[(18 + i, k)] = y[(my + 9 + 3 * i + 2, k)]; // F_C (z)
        }
    }
    out
}

/// The components carry the preload's geometric stiffness between them:
/// source, mount (with its sideways displacements and the source's
/// rotation) and plate, connected as the SSP connects them and linearised
/// through their Jacobians, have the frequency response of the whole
/// system's realisation — with the preload stiffness and without, and the
/// preload moves that response by far more than the agreement.
#[test]
fn the_coupled_components_are_the_whole_system_with_the_preload_stiffness_and_without() {
    let text = isolator_model::config::PAPER_N_PER_MM_TOML;
    for preload in [false, true] {
        let mut cfg = IsolatorConfig::from_toml_str(text, "paper-n-per-mm", None).unwrap();
        cfg.preload_stiffness = preload;
        let model = Model::new(&cfg).unwrap();
        let plain = {
            let mut c = cfg.clone();
            c.preload_stiffness = false;
            isolator_model::statespace::Realisation::new(&Model::new(&c).unwrap()).unwrap()
        };
        let real = isolator_model::statespace::Realisation::new(&model).unwrap();
        assert_eq!(Mount::new(&model).unwrap().n_states(), if preload { 21 } else { 6 });
        for f_hz in [3.0, 40.0, 120.0] {
            let ours = coupled_response(&model, f_hz);
            let theirs = real.frequency_response(f_hz).unwrap();
            let without = plain.frequency_response(f_hz).unwrap();
            // per output group, relative to the group's largest entry
            for g in 0..4 {
                let (mut worst, mut scale, mut shift) = (0.0f64, 0.0f64, 0.0f64);
                for i in 6 * g..6 * g + 6 {
                    for j in 0..6 {
                        worst = worst.max((ours[(i, j)] - theirs[(i, j)]).norm());
                        scale = scale.max(theirs[(i, j)].norm());
                        shift = shift.max((theirs[(i, j)] - without[(i, j)]).norm());
                    }
                }
                assert!(
                    worst <= 1e-9 * scale,
                    "preload {preload}, {f_hz} Hz, group {g}: {worst:e} of {scale:e}"
                );
                if preload {
                    assert!(
                        shift > 1e-4 * scale,
                        "{f_hz} Hz, group {g}: the preload moves it by {shift:e}"
                    );
                }
            }
        }
    }
}

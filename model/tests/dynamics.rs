//! The one contract of the four time-domain models (model/src/dynamics.rs):
//! exact Jacobians (against central differences and against the
//! realisation's frequency response), model exchange against co-simulation,
//! and the representation switch.

use isolator_model::components::{Mount, RigidSource};
use isolator_model::dynamics::{Dynamics, FoundationDynamics, IsolatorDynamics, MountDynamics, SourceDynamics};
use isolator_model::statespace::Realisation;
use isolator_model::timedomain::CosineExcitation;
use isolator_model::{IsolatorConfig, Model};
use nalgebra::DMatrix;
use num_complex::Complex64 as C64;
use test_support::Lcg;

const EXCITATION: CosineExcitation = CosineExcitation {
    frequency_hz: 120.0,
    amplitude: [0.4, -0.3, 1.0, 0.02, -0.01, 0.005],
};

/// The four models of the paper preset, and the mount with the preload
/// stiffness (its 21 states).
fn every_model() -> Vec<(&'static str, Box<dyn Dynamics>)> {
    let model = Model::new(&IsolatorConfig::paper()).expect("paper preset");
    vec![
        (
            "isolator",
            Box::new(IsolatorDynamics::new(&model, EXCITATION, 0.0).unwrap()) as Box<dyn Dynamics>,
        ),
        (
            "mount",
            Box::new(MountDynamics {
                mount: Mount::new(&model).unwrap(),
                t: 0.0,
            }),
        ),
        (
            "source",
            Box::new(SourceDynamics(
                RigidSource::new(&model, 120.0, EXCITATION.amplitude).unwrap(),
            )),
        ),
        ("plate", Box::new(FoundationDynamics::new(&model, 0.0).unwrap())),
        ("mount with the preload stiffness", {
            let mut cfg = IsolatorConfig::paper();
            cfg.preload_stiffness = true;
            let model = Model::new(&cfg).expect("paper preset with the preload");
            Box::new(MountDynamics {
                mount: Mount::new(&model).unwrap(),
                t: 0.0,
            })
        }),
    ]
}

/// A random state of realistic size and random inputs.
fn random_point(d: &mut dyn Dynamics, rng: &mut Lcg) -> (Vec<f64>, Vec<f64>) {
    let n = d.n_states();
    let mut nominal = vec![0.0; n];
    d.nominals(&mut nominal);
    let x = rng.signed_vec(n, &nominal);
    let u = rng.signed_vec(d.n_inputs(), &[1.0, 0.5, 2.0]);
    (x, u)
}

fn eval(d: &mut dyn Dynamics, u: &[f64], x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    d.set_states(u, x);
    let mut dx = vec![0.0; d.n_states()];
    let mut y = vec![0.0; d.n_outputs()];
    d.derivatives(u, &mut dx);
    d.outputs(u, &mut y, true);
    (dx, y)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The directional derivatives equal central differences of the
/// derivatives and outputs (exact for a system at most quadratic, up to
/// rounding), at random points, in random directions.
#[test]
fn directional_derivatives_match_central_differences() {
    let mut rng = Lcg::new(7);
    for (name, mut d) in every_model() {
        d.set_time(0.0123);
        for _ in 0..5 {
            let (x, u) = random_point(d.as_mut(), &mut rng);
            let n = d.n_states();
            let mut nominal = vec![0.0; n];
            d.nominals(&mut nominal);
            let dx = rng.signed_vec(n, &nominal);
            let du = rng.signed_vec(d.n_inputs(), &[1.0]);
            d.set_states(&u, &x);
            let mut jr = vec![0.0; n];
            let mut jy = vec![0.0; d.n_outputs()];
            d.directional(&u, &dx, &du, &mut jr, &mut jy);
            let eps = 1e-3;
            let shift =
                |s: f64, a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(p, q)| p + s * q).collect() };
            let (rp, yp) = eval(d.as_mut(), &shift(eps, &u, &du), &shift(eps, &x, &dx));
            let (rm, ym) = eval(d.as_mut(), &shift(-eps, &u, &du), &shift(-eps, &x, &dx));
            let fr: Vec<f64> = rp.iter().zip(&rm).map(|(p, m)| (p - m) / (2.0 * eps)).collect();
            let fy: Vec<f64> = yp.iter().zip(&ym).map(|(p, m)| (p - m) / (2.0 * eps)).collect();
            let er: Vec<f64> = fr.iter().zip(&jr).map(|(a, b)| a - b).collect();
            let ey: Vec<f64> = fy.iter().zip(&jy).map(|(a, b)| a - b).collect();
            let (sr, sy) = (max_abs(&jr).max(max_abs(&fr)), max_abs(&jy).max(max_abs(&fy)));
            assert!(
                max_abs(&er) <= 1e-8 * sr,
                "{name}: state rates off by {:e} of {sr:e}",
                max_abs(&er)
            );
            assert!(
                max_abs(&ey) <= 1e-8 * sy,
                "{name}: outputs off by {:e} of {sy:e}",
                max_abs(&ey)
            );
        }
    }
}

/// The Jacobians A, B, C, D read through `directional` are a realisation
/// of the same system: `C (jΩ − A)⁻¹ B + D` from twist and joint outputs
/// to the source wrench equals the physical realisation's frequency
/// response (docs/model.md §5) — invariant under the modal change of
/// coordinates.
#[test]
fn jacobians_give_the_realisations_frequency_response() {
    let cfg = IsolatorConfig::paper();
    let model = Model::new(&cfg).unwrap();
    let mut d = IsolatorDynamics::new(&model, EXCITATION, 0.0).unwrap();
    let n = d.n_states() - 3; // the modal part; the energies are not a realisation's states
    let (ni, no) = (d.n_inputs(), d.n_outputs());
    let u = vec![0.0; ni];
    let x0 = vec![0.0; n + 3];
    d.set_states(&u, &x0);
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut c = DMatrix::<f64>::zeros(24, n);
    let mut b = DMatrix::<f64>::zeros(n, ni);
    let mut dm = DMatrix::<f64>::zeros(24, ni);
    let (mut jr, mut jy) = (vec![0.0; n + 3], vec![0.0; no]);
    for k in 0..n {
        let mut dx = vec![0.0; n + 3];
        dx[k] = 1.0;
        d.directional(&u, &dx, &vec![0.0; ni], &mut jr, &mut jy);
        for i in 0..n {
            a[(i, k)] = jr[i];
        }
        for i in 0..24 {
            c[(i, k)] = jy[i];
        }
    }
    for k in 0..ni {
        let mut du = vec![0.0; ni];
        du[k] = 1.0;
        d.directional(&u, &vec![0.0; n + 3], &du, &mut jr, &mut jy);
        for i in 0..n {
            b[(i, k)] = jr[i];
        }
        for i in 0..24 {
            dm[(i, k)] = jy[i];
        }
    }
    let real = Realisation::new(&model).unwrap();
    for f_hz in [3.0, 40.0, 120.0] {
        let om = 2.0 * std::f64::consts::PI * f_hz;
        let mut sys = a.map(|v| C64::new(-v, 0.0));
        for i in 0..n {
            sys[(i, i)] += C64::new(0.0, om);
        }
        let x = sys.lu().solve(&b.map(|v| C64::new(v, 0.0))).unwrap();
        let ours = c.map(|v| C64::new(v, 0.0)) * x + dm.map(|v| C64::new(v, 0.0));
        let theirs = real.frequency_response(f_hz).unwrap();
        // both output orders are v_S, f, v_C, F_C; the wrench is input 0..6
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        for i in 0..24 {
            for j in 0..6 {
                worst = worst.max((ours[(i, j)] - theirs[(i, j)]).norm());
                scale = scale.max(theirs[(i, j)].norm());
            }
        }
        assert!(worst <= 1e-8 * scale, "{f_hz} Hz: {worst:e} of {scale:e}");
    }
}

/// Model exchange against co-simulation: integrating `derivatives` from
/// the states the exact stepper reaches (classical Runge–Kutta, small step)
/// arrives where the stepper does, states and outputs, for held inputs.
#[test]
fn model_exchange_follows_the_exact_stepper() {
    let mut rng = Lcg::new(11);
    for (name, mut cs) in every_model() {
        let ni = cs.n_inputs();
        let u = rng.signed_vec(ni, &[1.0, 0.5, 2.0]);
        let zero = vec![0.0; ni];
        cs.restart(0.0, &u, false);
        for _ in 0..20 {
            cs.step(1e-3, &u, &zero);
        }
        let n = cs.n_states();
        let mut x = vec![0.0; n];
        cs.states(&u, &mut x);
        let mut me = cs.boxed();
        me.set_states(&u, &x);
        let (t0, t1) = (cs.time(), cs.time() + 0.01);
        for _ in 0..10 {
            cs.step(1e-3, &u, &zero);
        }
        let steps = 4000;
        let h = (t1 - t0) / steps as f64;
        let f = |d: &mut Box<dyn Dynamics>, t: f64, x: &[f64]| -> Vec<f64> {
            d.set_time(t);
            d.set_states(&u, x);
            let mut dx = vec![0.0; n];
            d.derivatives(&u, &mut dx);
            dx
        };
        let axpy = |a: &[f64], s: f64, b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(p, q)| p + s * q).collect() };
        for k in 0..steps {
            let t = t0 + k as f64 * h;
            let k1 = f(&mut me, t, &x);
            let k2 = f(&mut me, t + h / 2.0, &axpy(&x, h / 2.0, &k1));
            let k3 = f(&mut me, t + h / 2.0, &axpy(&x, h / 2.0, &k2));
            let k4 = f(&mut me, t + h, &axpy(&x, h, &k3));
            for i in 0..n {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        me.set_time(t1);
        me.set_states(&u, &x);
        let mut xc = vec![0.0; n];
        cs.states(&u, &mut xc);
        let no = cs.n_outputs();
        let (mut ym, mut yc) = (vec![0.0; no], vec![0.0; no]);
        me.outputs(&u, &mut ym, true);
        cs.outputs(&u, &mut yc, true);
        let dxs: Vec<f64> = x.iter().zip(&xc).map(|(a, b)| a - b).collect();
        let dys: Vec<f64> = ym.iter().zip(&yc).map(|(a, b)| a - b).collect();
        assert!(
            max_abs(&dxs) <= 1e-7 * max_abs(&xc),
            "{name}: states off by {:e} of {:e}",
            max_abs(&dxs),
            max_abs(&xc)
        );
        assert!(
            max_abs(&dys) <= 1e-7 * max_abs(&yc),
            "{name}: outputs off by {:e} of {:e}",
            max_abs(&dys),
            max_abs(&yc)
        );
    }
}

/// Reading the state and handing it back changes nothing: the outputs of
/// the model-exchange representation equal the stepper's, and stepping on
/// from it equals stepping on without the detour.
#[test]
fn the_representation_switch_is_invisible() {
    let mut rng = Lcg::new(3);
    for (name, mut a) in every_model() {
        let ni = a.n_inputs();
        let u = rng.signed_vec(ni, &[1.0, 0.5, 2.0]);
        let du = vec![0.0; ni];
        a.restart(0.0, &u, true);
        for _ in 0..7 {
            a.step(1.3e-3, &u, &du);
        }
        let mut b = a.boxed();
        let mut x = vec![0.0; a.n_states()];
        b.states(&u, &mut x);
        b.set_states(&u, &x);
        let no = a.n_outputs();
        let (mut ya, mut yb) = (vec![0.0; no], vec![0.0; no]);
        a.outputs(&u, &mut ya, true);
        b.outputs(&u, &mut yb, true);
        let scale = max_abs(&ya);
        let diff: Vec<f64> = ya.iter().zip(&yb).map(|(p, q)| p - q).collect();
        assert!(
            max_abs(&diff) <= 1e-11 * scale,
            "{name}: outputs differ by {:e}",
            max_abs(&diff)
        );
        for _ in 0..5 {
            a.step(2e-3, &u, &du);
            b.step(2e-3, &u, &du);
        }
        a.outputs(&u, &mut ya, true);
        b.outputs(&u, &mut yb, true);
        let diff: Vec<f64> = ya.iter().zip(&yb).map(|(p, q)| p - q).collect();
        assert!(
            max_abs(&diff) <= 1e-11 * max_abs(&ya),
            "{name}: after steps {:e}",
            max_abs(&diff)
        );
    }
}

/// The state count known before assembly equals the assembled model's, for
/// plates with and without residual flexibility, joint masses static,
/// given or partly zero, a rigid foundation, and (for the mount) the
/// preload stiffness.
#[test]
fn the_state_count_is_known_before_assembly() {
    use isolator_model::config::{FoundationKind, JointMasses};
    use isolator_model::dynamics::{Which, state_count};
    let mut cases = Vec::new();
    for modes in [1usize, 7, 30] {
        for residual in [false, true] {
            for masses in [JointMasses::Static, JointMasses::Given([1.0, 0.0, 2.0, 0.0, 0.0, 3.0])] {
                let mut cfg = IsolatorConfig::paper();
                if let FoundationKind::ClampedPlate(p) = &mut cfg.foundation.kind {
                    p.modes = modes;
                    p.residual_flexibility = residual;
                }
                cfg.foundation.joint_masses = masses;
                cases.push(cfg);
            }
        }
    }
    let mut rigid = IsolatorConfig::paper();
    rigid.foundation.kind = FoundationKind::Rigid;
    rigid.foundation.joint_masses = JointMasses::None;
    cases.push(rigid);
    let mut preload = IsolatorConfig::paper();
    preload.preload_stiffness = true;
    cases.push(preload);
    for cfg in cases {
        let model = Model::new(&cfg).unwrap();
        let d = IsolatorDynamics::new(&model, EXCITATION, 0.0).unwrap();
        assert_eq!(
            state_count(Which::Isolator, &model),
            d.n_states(),
            "{:?}",
            cfg.foundation
        );
        if let Ok(p) = FoundationDynamics::new(&model, 0.0) {
            assert_eq!(
                state_count(Which::Foundation, &model),
                p.n_states(),
                "{:?}",
                cfg.foundation
            );
        }
        let mount = Mount::new(&model).unwrap();
        assert_eq!(
            state_count(Which::Mount, &model),
            mount.n_states(),
            "preload {}",
            cfg.preload_stiffness
        );
    }
}

/// The isolator's outputs hang together as physics says: displacements
/// integrate to velocities and velocities to accelerations (central
/// differences in time of the exact trajectory), elongations to their
/// rates, the stored energy closes the power balance
/// `E_stored = E_in − E_out − E_diss`, the resultant on the foundation is
/// the sum of the joint forces, its transverse components are `F_C`.
#[test]
fn the_isolators_outputs_are_consistent() {
    use isolator_model::dynamics::layout::*;
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let mut d = IsolatorDynamics::new(&model, EXCITATION, 0.0).unwrap();
    let u = [0.3, -0.2, 0.5, 0.01, 0.02, -0.01];
    let zero = [0.0; 6];
    d.restart(0.0, &u, false);
    let h = 1e-6;
    let read = |d: &mut IsolatorDynamics| {
        let mut y = vec![0.0; SYS_OUTPUTS];
        d.outputs(&u, &mut y, true);
        y
    };
    for _ in 0..3 {
        for _ in 0..37 {
            d.step(1e-3, &u, &zero);
        }
        let y0 = read(&mut d);
        d.step(h, &u, &zero);
        let y1 = read(&mut d);
        d.step(h, &u, &zero);
        let y2 = read(&mut d);
        let rate = |k: usize| (y2[k] - y0[k]) / (2.0 * h);
        let pairs = [
            (SYS_DISPLACEMENT, SYS_TWIST, "q_S / v_S"),
            (SYS_TWIST, SYS_ACCEL, "v_S / a_S"),
            (SYS_ELONGATION, SYS_ELONGATION_RATE, "e / ė"),
            (SYS_JOINT_W, SYS_JOINT_V, "w / v_C"),
            (SYS_JOINT_V, SYS_JOINT_A, "v_C / a_C"),
        ];
        for (of, is, what) in pairs {
            let scale = (0..6).fold(0.0f64, |m, i| m.max(y1[is + i].abs()));
            for i in 0..6 {
                let err = (rate(of + i) - y1[is + i]).abs();
                assert!(err <= 1e-5 * scale, "{what} [{i}]: {err:e} of {scale:e}");
            }
        }
        let balance = y1[SYS_ENERGY] - y1[SYS_ENERGY + 1] - y1[SYS_ENERGY + 2];
        let stored_gain = y1[SYS_STORED]; // the start is at rest: nothing stored then
        assert!(
            (balance - stored_gain).abs() <= 1e-7 * y1[SYS_ENERGY].abs(),
            "stored {stored_gain:e} vs balance {balance:e}"
        );
        let fz: f64 = (0..6).map(|i| y1[SYS_JOINT_F + i]).sum();
        assert!((y1[SYS_RESULTANT + 2] - fz).abs() <= 1e-12 * fz.abs().max(1e-12));
        let fx: f64 = (0..6).map(|i| y1[SYS_JOINT_F_INPLANE + 2 * i]).sum();
        assert!((y1[SYS_RESULTANT] - fx).abs() <= 1e-12 * fx.abs().max(1e-12));
        // moment about the plate centre: Σ A_i × F_i, here its z part
        let mz: f64 = (0..6)
            .map(|i| {
                let a = model.config.bottom[i];
                a.x * y1[SYS_JOINT_F_INPLANE + 2 * i + 1] - a.y * y1[SYS_JOINT_F_INPLANE + 2 * i]
            })
            .sum();
        assert!((y1[SYS_RESULTANT + 5] - mz).abs() <= 1e-12 * mz.abs().max(1e-12));
    }
}

/// First-order hold is exact, energies included: co-simulation steps under
/// inputs that ramp (a different rate each step, continuous across steps)
/// land where Runge–Kutta on the model-exchange right-hand side with the
/// same piecewise-linear input does — states, the three energies, outputs.
#[test]
fn ramping_inputs_are_stepped_exactly() {
    let mut rng = Lcg::new(23);
    for (name, mut cs) in every_model() {
        let ni = cs.n_inputs();
        let n = cs.n_states();
        let scale: Vec<f64> = (0..ni).map(|k| if k % 3 == 2 { 2.0 } else { 1.0 }).collect();
        let mut u: Vec<f64> = rng.signed_vec(ni, &scale);
        cs.restart(0.0, &u, false);
        let mut me = cs.boxed();
        let mut x = vec![0.0; n];
        me.states(&u, &mut x);
        let h = 2e-3;
        let mut t = 0.0;
        for _ in 0..12 {
            let du: Vec<f64> = rng.signed_vec(ni, &[200.0, 100.0, 400.0]);
            cs.step(h, &u, &du);
            // the reference: RK4 on ẋ = f(t, x, u + du τ)
            let sub = 400;
            let hs = h / sub as f64;
            let f = |d: &mut Box<dyn Dynamics>, tau: f64, x: &[f64]| -> Vec<f64> {
                let uu: Vec<f64> = u.iter().zip(&du).map(|(a, b)| a + b * tau).collect();
                d.set_time(t + tau);
                d.set_states(&uu, x);
                let mut dx = vec![0.0; n];
                d.derivatives(&uu, &mut dx);
                dx
            };
            let axpy = |a: &[f64], s: f64, b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(p, q)| p + s * q).collect() };
            for k in 0..sub {
                let tau = k as f64 * hs;
                let k1 = f(&mut me, tau, &x);
                let k2 = f(&mut me, tau + hs / 2.0, &axpy(&x, hs / 2.0, &k1));
                let k3 = f(&mut me, tau + hs / 2.0, &axpy(&x, hs / 2.0, &k2));
                let k4 = f(&mut me, tau + hs, &axpy(&x, hs, &k3));
                for i in 0..n {
                    x[i] += hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            for (a, b) in u.iter_mut().zip(&du) {
                *a += b * h;
            }
            t += h;
        }
        me.set_time(t);
        me.set_states(&u, &x);
        let mut xc = vec![0.0; n];
        cs.states(&u, &mut xc);
        let d: Vec<f64> = x.iter().zip(&xc).map(|(a, b)| a - b).collect();
        assert!(
            max_abs(&d) <= 1e-7 * max_abs(&xc),
            "{name}: states off by {:e} of {:e}",
            max_abs(&d),
            max_abs(&xc)
        );
        if name == "isolator" {
            // the energies, each against its own size
            for k in n - 3..n {
                assert!(
                    (x[k] - xc[k]).abs() <= 1e-7 * xc[k].abs(),
                    "{name}: energy {k}: {} vs {}",
                    x[k],
                    xc[k]
                );
            }
        }
        let no = cs.n_outputs();
        let (mut ym, mut yc) = (vec![0.0; no], vec![0.0; no]);
        me.outputs(&u, &mut ym, true);
        cs.outputs(&u, &mut yc, true);
        let d: Vec<f64> = ym.iter().zip(&yc).map(|(a, b)| a - b).collect();
        assert!(
            max_abs(&d) <= 1e-7 * max_abs(&yc),
            "{name}: outputs off by {:e}",
            max_abs(&d)
        );
    }
}

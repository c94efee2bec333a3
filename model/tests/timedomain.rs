//! The exact stepper against the mobility model and against an independent
//! dense zero-order-hold solution built here from M, C, K (docs/model.md §5–§6).

mod common;

use common::*;
use isolator_model::statespace::Realisation;
use isolator_model::timedomain::{CosineExcitation, Outputs, Stepper, TimeDomainModel};
use isolator_model::{C64, Model, Response};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::sync::Arc;
use test_support::Lcg;

const F0: f64 = 120.0;
const A: [f64; 6] = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];

fn excited(model: &Model) -> Arc<TimeDomainModel> {
    Arc::new(
        TimeDomainModel::new(
            model,
            Some(CosineExcitation {
                frequency_hz: F0,
                amplitude: A,
            }),
        )
        .unwrap(),
    )
}

/// max over the quantities of |y(t) − Re(X e^{jωt})| / |X|
fn steady_error(o: &Outputs, r: &Response, t: f64) -> f64 {
    let rot = C64::from_polar(1.0, 2.0 * PI * F0 * t);
    let mut worst: f64 = 0.0;
    for (got, amp) in [
        (o.source_velocity, r.source_velocity),
        (o.axial_force, r.axial_force),
        (o.joint_velocity, r.joint_velocity),
        (o.joint_force, r.joint_force),
    ] {
        let scale = amp.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for i in 0..6 {
            worst = worst.max((got[i] - (amp[i] * rot).re).abs() / scale);
        }
    }
    worst
}

#[test]
fn steady_start_equals_the_mobility_model_at_every_step_size() {
    let model = Model::new(&paper()).unwrap();
    let r = model.solve(F0, &paper_force()).unwrap();
    let td = excited(&model);
    assert_eq!(td.n_states(), 84);
    for h in [1e-5, 1e-4, 7.3e-4, 1e-3, 5e-3] {
        let mut s = Stepper::new(td.clone(), 0.0, [0.0; 6], true);
        let mut worst = steady_error(&s.outputs(), &r, 0.0);
        for _ in 0..400 {
            s.step(h);
            let t = s.time();
            worst = worst.max(steady_error(&s.outputs(), &r, t));
        }
        assert!(worst < 1e-9, "h = {h}: {worst:e}");
    }
}

#[test]
fn a_start_from_rest_settles_onto_the_steady_state() {
    let model = Model::new(&paper()).unwrap();
    let r = model.solve(F0, &paper_force()).unwrap();
    let mut s = Stepper::new(excited(&model), 0.0, [0.0; 6], false);
    let o = s.outputs();
    assert!(o.source_velocity.iter().all(|v| v.abs() < 1e-15), "starts at rest");
    assert!(steady_error(&o, &r, 0.0) > 0.5, "not yet steady");
    let h = 5e-3;
    for _ in 0..60_000 {
        s.step(h); // 300 s: the 0.145 Hz mode decays by e^{-18}
    }
    // what is left of the transient (e^-18 ≈ 1.5e-8 of the start's), not
    // round-off, sets this tolerance
    assert!(steady_error(&s.outputs(), &r, s.time()) < 1e-6);
}

#[test]
fn steady_energies_over_whole_periods_match_the_mobility_powers() {
    let model = Model::new(&paper()).unwrap();
    let r = model.solve(F0, &paper_force()).unwrap();
    for (h, steps_per_period) in [(1.0 / (F0 * 40.0), 40), (1.0 / (F0 * 3.0), 3)] {
        let mut s = Stepper::new(excited(&model), 0.0, [0.0; 6], true);
        let periods = 50;
        for _ in 0..periods * steps_per_period {
            s.step(h);
        }
        let t = s.time();
        let o = s.outputs();
        assert_harmonic_energies(&o, &r, t, &format!("h {h}"), 1e-9);
        // instantaneous powers average to the harmonic ones: p_in = F_S·v_S at t
        let fs = A.map(|a| a * (2.0 * PI * F0 * t).cos());
        let p: f64 = (0..6).map(|i| fs[i] * o.source_velocity[i]).sum();
        assert!((p - o.power_in).abs() < 1e-12 * r.power_in * 10.0);
    }
}

/// Over whole periods of the steady state the energies are the harmonic
/// powers times the time (E_out to `out_tol`: P_out is a small active part
/// of nearly reactive joint forces, so the models' 1e-9 agreement in
/// amplitude shows there magnified), and balance.
fn assert_harmonic_energies(o: &Outputs, r: &Response, t: f64, what: &str, out_tol: f64) {
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    for (name, e, p, tol) in [
        ("E_in", o.energy_in, r.power_in, 1e-6),
        ("E_out", o.energy_out, r.power_out, out_tol),
        ("E_diss", o.energy_dissipated, r.power_dissipated, 1e-6),
    ] {
        // nothing flows into a rigid foundation: then absolutely, against E_in
        let err = if p == 0.0 {
            e.abs() / (r.power_in * t)
        } else {
            rel(e, p * t)
        };
        assert!(err < tol, "{what}: {name} {e} vs {}", p * t);
    }
    assert!(
        rel(o.energy_in, o.energy_out + o.energy_dissipated) < 1e-6,
        "{what}: balance"
    );
}

/// Dense first-order form from M, C, K (all joints with mass), independent
/// of the library's massless-joint elimination and modal form.
struct Dense {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    real: Realisation,
}

fn dense(model: &Model) -> Dense {
    let real = Realisation::new(model).unwrap();
    let n = real.M.nrows();
    let minv = real.M.clone().try_inverse().unwrap();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &real.K));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * &real.C));
    let mut b = DMatrix::zeros(2 * n, 6);
    b.view_mut((n, 0), (n, 6)).copy_from(&(&minv * real.Bq.columns(0, 6)));
    Dense { a, b, real }
}

impl Dense {
    /// exp([[A, B], [0, 0]] h) = [[Φ, Γ], [0, I]]
    fn zoh(&self, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.a.nrows();
        let mut m = DMatrix::zeros(n + 6, n + 6);
        m.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        m.view_mut((0, n), (n, 6)).copy_from(&(&self.b * h));
        let e = m.exp();
        (e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, 6)).into_owned())
    }

    fn p_out(&self, x: &DVector<f64>) -> f64 {
        let (_, f, vc, _) = self.outputs(x);
        (0..6).map(|i| self.real.d[i] * f[i] * vc[i]).sum()
    }

    fn outputs(&self, x: &DVector<f64>) -> ([f64; 6], [f64; 6], [f64; 6], f64) {
        let n = self.real.M.nrows();
        let q = x.rows(0, n);
        let qd = x.rows(n, n);
        let e = &self.real.L * q;
        let ed = &self.real.L * qd;
        let vc = &self.real.Wq * qd;
        let f: [f64; 6] = std::array::from_fn(|i| self.real.k[i] * e[i] + self.real.c[i] * ed[i]);
        let pd = (0..6).map(|i| self.real.c[i] * ed[i] * ed[i]).sum();
        (std::array::from_fn(|i| qd[i]), f, std::array::from_fn(|i| vc[i]), pd)
    }
}

#[test]
fn held_inputs_give_the_exact_zero_order_hold_solution() {
    let model = Model::new(&paper()).unwrap();
    let d = dense(&model);
    let td = Arc::new(TimeDomainModel::new(&model, None).unwrap());
    let mut s = Stepper::new(td, 0.0, [0.0; 6], false);
    let mut x = DVector::zeros(d.a.nrows());
    let h = 2e-3;
    let (phi, gam) = d.zoh(h);
    let (phi_fine, gam_fine) = d.zoh(h / 64.0);
    let mut rng = Lcg::new(7);
    let mut rnd = || rng.centred();
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    let mut e_diss_quadrature = 0.0;
    let mut e_out_quadrature = 0.0;
    let mut e_in_quadrature = 0.0;
    let mut u = [0.0; 6];
    for step in 0..600 {
        if step % 25 == 0 {
            u = [10.0 * rnd(), 10.0 * rnd(), 30.0 * rnd(), rnd(), rnd(), rnd()];
            s.set_input(u);
        }
        let uv = DVector::from_row_slice(&u);
        // composite Simpson on 64 sub-steps for ∫ p_diss (independent check)
        let mut xf = x.clone();
        let mut p = Vec::with_capacity(65);
        let mut po = Vec::with_capacity(65);
        let mut pi = Vec::with_capacity(65);
        let p_in = |x: &DVector<f64>| -> f64 { (0..6).map(|i| u[i] * d.outputs(x).0[i]).sum() };
        p.push(d.outputs(&xf).3);
        po.push(d.p_out(&xf));
        pi.push(p_in(&xf));
        for _ in 0..64 {
            xf = &phi_fine * &xf + &gam_fine * &uv;
            p.push(d.outputs(&xf).3);
            po.push(d.p_out(&xf));
            pi.push(p_in(&xf));
        }
        let hs = h / 64.0;
        let simpson = |p: &[f64]| {
            hs / 3.0 * (p[0] + p[64] + (1..64).map(|k| if k % 2 == 1 { 4.0 } else { 2.0 } * p[k]).sum::<f64>())
        };
        e_diss_quadrature += simpson(&p);
        e_out_quadrature += simpson(&po);
        e_in_quadrature += simpson(&pi);
        x = &phi * &x + &gam * &uv;
        s.step(h);
        let o = s.outputs();
        let (vs, f, vc, _) = d.outputs(&x);
        for i in 0..6 {
            for (a, b) in [
                (o.source_velocity[i], vs[i]),
                (o.axial_force[i], f[i]),
                (o.joint_velocity[i], vc[i]),
            ] {
                worst = worst.max((a - b).abs());
                scale = scale.max(b.abs());
            }
        }
    }
    assert!(worst < 1e-9 * scale, "max deviation {worst:e} of {scale:e}");
    let o = s.outputs();
    assert!(
        (o.energy_dissipated - e_diss_quadrature).abs() < 1e-6 * e_diss_quadrature,
        "E_diss {} vs quadrature {}",
        o.energy_dissipated,
        e_diss_quadrature
    );
    // E_out against quadrature; its scale is the work the inputs did
    assert!(
        (o.energy_out - e_out_quadrature).abs() < 1e-6 * o.energy_in.abs(),
        "E_out {} vs quadrature {}",
        o.energy_out,
        e_out_quadrature
    );
    // E_in too (the stepper's telescopes to u·Δq_S; E_diss closes the
    // balance with it, so all three are checked against their powers)
    assert!(
        (o.energy_in - e_in_quadrature).abs() < 1e-6 * e_in_quadrature.abs(),
        "E_in {} vs quadrature {}",
        o.energy_in,
        e_in_quadrature
    );
}

#[test]
fn variable_steps_land_on_the_fixed_step_trajectory() {
    let model = Model::new(&paper()).unwrap();
    let td = excited(&model);
    let mut fixed = Stepper::new(td.clone(), 0.0, [0.0; 6], false);
    let mut var = Stepper::new(td, 0.0, [0.0; 6], false);
    let base = 2.5e-4;
    let pattern = [1usize, 4, 2, 1, 8, 3];
    let mut k = 0;
    for round in 0..60 {
        let m = pattern[round % pattern.len()];
        if round == 20 {
            fixed.set_input([0.0, 0.0, 5.0, 0.0, 0.0, 0.0]);
            var.set_input([0.0, 0.0, 5.0, 0.0, 0.0, 0.0]);
        }
        for _ in 0..m {
            fixed.step(base);
        }
        var.step(base * m as f64);
        k += m;
        let (a, b) = (fixed.outputs(), var.outputs());
        for i in 0..6 {
            let scale = a.axial_force.iter().map(|x| x.abs()).fold(1e-30, f64::max);
            assert!(
                (a.axial_force[i] - b.axial_force[i]).abs() < 1e-9 * scale,
                "after {k} base steps"
            );
        }
        assert!((a.energy_in - b.energy_in).abs() < 1e-9 * a.energy_in.abs().max(1e-30));
        assert!((a.energy_dissipated - b.energy_dissipated).abs() < 1e-9 * a.energy_dissipated.abs().max(1e-30));
    }
}

#[test]
fn a_restored_state_continues_bit_identically() {
    let model = Model::new(&paper()).unwrap();
    let td = excited(&model);
    let mut a = Stepper::new(td.clone(), 0.0, [0.0; 6], false);
    for _ in 0..100 {
        a.step(1e-3);
    }
    a.set_input([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
    let saved = a.state().clone();
    let mut b = Stepper::new(td, 0.0, [0.0; 6], true);
    b.set_state(&saved).unwrap();
    for _ in 0..100 {
        a.step(1e-3);
        b.step(1e-3);
    }
    assert_eq!(a.outputs(), b.outputs());
    assert_eq!(a.state(), b.state());
}

#[test]
fn every_realisable_variant_steps_onto_its_mobility_model() {
    use isolator_model::config::JointMasses;
    let mut none = paper();
    none.foundation.joint_masses = JointMasses::None;
    let mut some = paper();
    some.foundation.joint_masses = JointMasses::Given([1.0, 0.0, 2.0, 0.0, 0.5, 3.0]);
    for (name, cfg) in [
        ("massless joints (first-order states)", none),
        ("some massless joints", some),
        ("rigid foundation", rigid(paper())),
        (
            "no residual flexibility",
            with_plate(paper(), |p| p.residual_flexibility = false),
        ),
        ("60 modes", with_plate(paper(), |p| p.modes = 60)),
        ("preload stiffness (N/m: unstable)", preloaded(1.0)),
        ("preload stiffness (N/mm: stable)", preloaded(1000.0)),
    ] {
        let model = Model::new(&cfg).unwrap();
        let r = model.solve(F0, &paper_force()).unwrap();
        let mut s = Stepper::new(excited(&model), 0.0, [0.0; 6], true);
        let mut worst = steady_error(&s.outputs(), &r, 0.0);
        // ten whole periods at 25 steps per period
        for _ in 0..250 {
            s.step(1.0 / (F0 * 25.0));
            worst = worst.max(steady_error(&s.outputs(), &r, s.time()));
        }
        assert!(worst < 1e-6, "{name}: {worst:e}");
        let o = s.outputs();
        let t = s.time();
        assert_harmonic_energies(&o, &r, t, name, 1e-5);
    }
}

/// The paper preset with the preload stiffness, its limbs' stiffness and
/// damping scaled by `factor`.
fn preloaded(factor: f64) -> isolator_model::IsolatorConfig {
    let mut c = paper();
    c.preload_stiffness = true;
    for l in c.limbs.iter_mut() {
        l.stiffness *= factor;
        l.damping *= factor;
    }
    c
}

/// Under held random inputs, with the preload stiffness, the dissipated
/// energy (which the stepper takes from the power balance of source and
/// limbs, its stored energy including the preload stiffness's `½ xᵀ K_g x`)
/// equals composite Simpson quadrature of `p_diss` along the independent
/// dense zero-order-hold solution, to 1e-6; leaving the K_g term out of
/// the stored energy breaks it.
#[test]
fn with_the_preload_stiffness_the_dissipated_energy_is_the_quadrature_of_its_power() {
    let model = Model::new(&preloaded(1000.0)).unwrap();
    let d = dense(&model);
    let td = Arc::new(TimeDomainModel::new(&model, None).unwrap());
    assert!(td.has_preload());
    let mut s = Stepper::new(td, 0.0, [0.0; 6], false);
    let mut rng = Lcg::new(11);
    let mut rnd = || rng.centred();
    let h = 2e-3;
    const SUB: usize = 256;
    let (phi_fine, gam_fine) = d.zoh(h / SUB as f64);
    let mut x = DVector::zeros(d.a.nrows());
    let mut u = [0.0; 6];
    let mut quadrature = 0.0;
    for step in 0..400 {
        if step % 25 == 0 {
            u = [10.0 * rnd(), 10.0 * rnd(), 30.0 * rnd(), rnd(), rnd(), rnd()];
            s.set_input(u);
        }
        let uv = DVector::from_row_slice(&u);
        let mut p = Vec::with_capacity(SUB + 1);
        p.push(d.outputs(&x).3);
        for _ in 0..SUB {
            x = &phi_fine * &x + &gam_fine * &uv;
            p.push(d.outputs(&x).3);
        }
        let hs = h / SUB as f64;
        quadrature +=
            hs / 3.0 * (p[0] + p[SUB] + (1..SUB).map(|k| if k % 2 == 1 { 4.0 } else { 2.0 } * p[k]).sum::<f64>());
        s.step(h);
    }
    let o = s.outputs();
    assert!(
        (o.energy_dissipated - quadrature).abs() < 1e-6 * quadrature,
        "E_diss {} vs quadrature {quadrature} (in {}, out {})",
        o.energy_dissipated,
        o.energy_in,
        o.energy_out
    );
}

/// The sensors' accelerations are the time derivatives of the
/// velocities (a central difference over ±h of the exact stepper, 1e-6 of
/// their largest), and [`Stepper::step_mean`]'s means over a step are
/// composite Simpson quadrature of the instantaneous samples over 2000
/// sub-steps (1e-9) — with joint masses and without (then the joints are
/// first-order states with poles near 4e4 1/s, far faster than the step),
/// under held and ramped inputs and the internal excitation.
#[test]
fn sampled_accelerations_and_step_means_are_exact() {
    use isolator_model::config::JointMasses;
    use isolator_model::timedomain::Sample;
    let mut none = paper();
    none.foundation.joint_masses = JointMasses::None;
    for k in none.limbs.iter_mut() {
        k.stiffness *= 1000.0; // N/mm: the fast poles
    }
    let u = [3.0, -2.0, 40.0, 0.5, -0.3, 0.2];
    for (name, cfg) in [("joint masses", paper()), ("massless joints", none)] {
        let model = Model::new(&cfg).unwrap();
        let start = || {
            let mut s = Stepper::new(excited(&model), 0.0, [0.0; 6], false);
            s.set_input(u);
            for _ in 0..37 {
                s.step(1.3e-3);
            }
            s
        };
        let s = start();
        let h = 1e-6;
        let mid = s.sample();
        let mut ahead = s.clone();
        ahead.step(h);
        let mut early = Stepper::new(excited(&model), 0.0, [0.0; 6], false);
        early.set_input(u);
        for _ in 0..36 {
            early.step(1.3e-3);
        }
        early.step(1.3e-3 - h);
        let (a, b) = (ahead.sample(), early.sample());
        for (what, got, va, vb) in [
            ("source", mid.source_acceleration, a.source_velocity, b.source_velocity),
            ("joint", mid.joint_acceleration, a.joint_velocity, b.joint_velocity),
        ] {
            let want: [f64; 6] = std::array::from_fn(|i| (va[i] - vb[i]) / (2.0 * h));
            let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for i in 0..6 {
                assert!(
                    (got[i] - want[i]).abs() < 1e-6 * scale,
                    "{name}: {what} acceleration {i}: {} vs {}",
                    got[i],
                    want[i]
                );
            }
        }
        // the means over one step of 5e-4 s, held and then ramped
        for rate in [[0.0; 6], [500.0, 0.0, -3000.0, 10.0, 0.0, -20.0]] {
            let mut fine = start();
            let mut coarse = fine.clone();
            fine.set_input_rate(u, rate);
            coarse.set_input_rate(u, rate);
            let (step, n) = (5e-4, 2000);
            let mut samples: Vec<Sample> = vec![fine.sample()];
            for _ in 0..n {
                fine.step(step / n as f64);
                samples.push(fine.sample());
            }
            let got = coarse.step_mean(step);
            let simpson = |f: &dyn Fn(&Sample) -> f64| {
                (f(&samples[0])
                    + f(&samples[n])
                    + (1..n)
                        .map(|k| if k % 2 == 1 { 4.0 } else { 2.0 } * f(&samples[k]))
                        .sum::<f64>())
                    / (3.0 * n as f64)
            };
            let field = |s: &Sample, c: usize| -> [f64; 6] {
                [
                    s.source_velocity,
                    s.joint_velocity,
                    s.joint_force,
                    s.source_acceleration,
                    s.joint_acceleration,
                ][c]
            };
            for (c, what) in ["v_S", "v_C", "F_C", "a_S", "a_C"].iter().enumerate() {
                let want: [f64; 6] = std::array::from_fn(|i| simpson(&|s| field(s, c)[i]));
                let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                for i in 0..6 {
                    let e = (field(&got, c)[i] - want[i]).abs() / scale;
                    assert!(e < 1e-9, "{name}, rate {:?}: mean {what}[{i}] off by {e:e}", rate[0]);
                }
            }
            assert!(((coarse.time() - fine.time()) / step).abs() < 1e-9);
        }
    }
}

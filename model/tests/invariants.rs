//! docs/model.md §6: the invariants every implementation must pass (those that
//! need no time stepping), each with an explicit tolerance.

mod common;

use common::*;
use isolator_model::config::{DampingModel, JointMasses};
use isolator_model::geometry::wrench_about_origin;
use isolator_model::plate::{ClampedPlate, clamped_norm, lowest_modes, radial_norm, static_green};
use isolator_model::system::Foundation;
use isolator_model::{C64, Model};
use nalgebra::{Vector3, Vector6};

const BAND: [f64; 9] = [0.3, 2.0, 9.5, 15.0, 42.0, 87.0, 120.0, 143.0, 199.0];

#[test]
fn sequential_and_dual_assembly_agree_for_rod_limbs() {
    for masses in [[0.2; 6], [0.05, 0.3, 0.1, 0.0, 0.4, 0.2]] {
        let model = Model::new(&with_rods(paper(), masses)).unwrap();
        for f in BAND {
            let seq = model.solve(f, &general_force()).unwrap();
            let dual = model.solve_dual(f, &general_force(), &Vector6::zeros()).unwrap();
            for (name, a, b) in [
                ("v_S", seq.source_velocity, dual.source_velocity),
                ("v_C", seq.joint_velocity, dual.joint_velocity),
                ("F_C", seq.joint_force, dual.joint_force),
                ("f_top", seq.axial_force, dual.axial_force),
                ("f_bottom", seq.axial_force_bottom, dual.axial_force_bottom),
            ] {
                assert!(
                    rel(&a, &b) < 1e-9,
                    "{name} at {f} Hz, masses {masses:?}: {}",
                    rel(&a, &b)
                );
            }
            // the literal Eq. 29–36 chain: F_A = Θ F_S, F_C,ax = −Ξ Θ F_S
            let (xi, theta) = model.xi_theta(f).unwrap();
            let f_a = theta * general_force();
            assert!(rel(&(-f_a), &dual.axial_force) < 1e-9, "Θ at {f} Hz");
            assert!(rel(&(-(xi * f_a)), &dual.axial_force_bottom) < 1e-9, "Ξ at {f} Hz");
        }
    }
}

#[test]
fn rods_carry_inertia_so_their_end_forces_differ() {
    // guards the test above against comparing two copies of the massless path
    let model = Model::new(&with_rods(paper(), [0.5; 6])).unwrap();
    let r = model.solve(120.0, &paper_force()).unwrap();
    assert!(rel(&r.axial_force, &r.axial_force_bottom) > 1e-3);
}

#[test]
fn rod_tends_to_the_spring_damper_as_its_mass_vanishes() {
    let spring = Model::new(&paper()).unwrap();
    for f in [5.0, 120.0, 180.0] {
        let reference = spring.solve(f, &general_force()).unwrap();
        let mut errors = Vec::new();
        for m in [1e-2, 1e-3, 1e-4] {
            let rod = Model::new(&with_rods(paper(), [m; 6])).unwrap();
            let r = rod.solve(f, &general_force()).unwrap();
            errors.push(
                rel(&r.joint_velocity, &reference.joint_velocity).max(rel(&r.axial_force, &reference.axial_force)),
            );
        }
        // first order in the rod mass: each tenfold reduction cuts the error about tenfold
        for w in errors.windows(2) {
            assert!(w[1] < 0.2 * w[0], "{f} Hz: errors {errors:?}");
        }
        assert!(errors[2] < 5e-4, "{f} Hz: errors {errors:?}");
    }
}

#[test]
fn massless_sequential_equals_dual_assembly() {
    for cfg in [paper(), rigid(paper())] {
        let model = Model::new(&cfg).unwrap();
        for f in BAND {
            let a = model.solve(f, &general_force()).unwrap();
            let b = model.solve_dual(f, &general_force(), &Vector6::zeros()).unwrap();
            assert!(rel(&a.source_velocity, &b.source_velocity) < 1e-10, "{f} Hz");
            assert!(rel(&a.axial_force, &b.axial_force) < 1e-10, "{f} Hz");
        }
    }
}

#[test]
fn power_balance_holds_for_every_limb_and_foundation_model() {
    let cases = [
        paper(),
        with_rods(paper(), [0.3; 6]),
        with_plate(paper(), |p| p.damping_model = DampingModel::Hysteretic),
        with_plate(paper(), |p| p.residual_flexibility = false),
        {
            let mut c = paper();
            c.foundation.joint_masses = JointMasses::None;
            c
        },
    ];
    for cfg in cases {
        let model = Model::new(&cfg).unwrap();
        for f in BAND {
            let r = model.solve(f, &general_force()).unwrap();
            let balance = (r.power_in - r.power_out - r.power_dissipated).abs() / r.power_in;
            assert!(
                balance < 1e-9,
                "{f} Hz: P_in {} P_out {} P_diss {}",
                r.power_in,
                r.power_out,
                r.power_dissipated
            );
            assert!(r.power_out > 0.0 && r.power_dissipated > 0.0, "passive at {f} Hz");
        }
    }
}

#[test]
fn coupled_mobility_is_reciprocal() {
    for cfg in [paper(), with_rods(paper(), [0.2; 6])] {
        let model = Model::new(&cfg).unwrap();
        for f in [1.0, 42.0, 120.0] {
            let g = model.coupled_mobility(f).unwrap();
            let scale = g.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let asym = (g - g.transpose()).iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(asym < 1e-12 * scale, "{f} Hz: asymmetry {asym:e} of {scale:e}");
        }
    }
}

#[test]
fn coupled_mobility_reproduces_the_harmonic_response() {
    let model = Model::new(&paper()).unwrap();
    let g = model.coupled_mobility(120.0).unwrap();
    let r = model.solve(120.0, &general_force()).unwrap();
    let mut u = nalgebra::SVector::<C64, 12>::zeros();
    for k in 0..6 {
        u[k] = general_force()[k];
    }
    let v = g * u;
    let vs = Vector6::from_fn(|k, _| v[k]);
    let vc = Vector6::from_fn(|k, _| v[6 + k]);
    assert!(rel(&vs, &r.source_velocity) < 1e-10);
    assert!(rel(&vc, &r.joint_velocity) < 1e-10);
}

#[test]
fn quasi_static_limit_on_a_rigid_foundation_is_the_axial_force_solution() {
    let model = Model::new(&rigid(paper())).unwrap();
    let w = Vector6::new(3.0, -2.0, 50.0, 0.4, -0.7, 0.2);
    let expected = model
        .geometry
        .axial_forces(&wrench_about_origin(&model.source.centre, &w));
    let force = w.map(|x| C64::new(x, 0.0));
    let mut last = f64::INFINITY;
    for f in [1e-3, 1e-4, 1e-5] {
        let r = model.solve(f, &force).unwrap();
        let err = rel(&r.axial_force, &expected.map(|x| C64::new(x, 0.0)));
        assert!(err < 0.5 * last, "error must fall with frequency: {err} after {last}");
        last = err;
    }
    assert!(last < 1e-6, "f(ω→0) vs G⁻¹W: {last}");
}

#[test]
fn single_dof_limit_gives_the_classic_transmissibility() {
    let (k, c) = (2500.0, 40.0);
    let model = Model::new(&symmetric_hexapod(k, c)).unwrap();
    let keq: f64 = model.d.iter().map(|s| k * s * s).sum();
    let ceq: f64 = model.d.iter().map(|s| c * s * s).sum();
    let m = model.source.mass;
    let fz = Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0).map(|x| C64::new(x, 0.0));
    for f in [0.2, 0.8, 1.0, 1.2, 3.0, 10.0, 50.0] {
        let w = 2.0 * std::f64::consts::PI * f;
        let r = model.solve(f, &fz).unwrap();
        let transmitted: C64 = r.axial_force.iter().zip(model.d.iter()).map(|(f, s)| f * *s).sum();
        let t = transmitted.norm();
        let classic = ((keq * keq + (ceq * w).powi(2)) / ((keq - m * w * w).powi(2) + (ceq * w).powi(2))).sqrt();
        assert!(rel_scalar(t, classic) < 1e-9, "{f} Hz: {t} vs {classic}");
        // and the motion is purely vertical
        let v = r.source_velocity;
        let off = [0, 1, 3, 4, 5].iter().map(|&i| v[i].norm()).fold(0.0, f64::max);
        assert!(off < 1e-9 * v[2].norm(), "{f} Hz: coupled motion {off:e}");
    }
}

#[test]
fn clamped_plate_eigenvalues_match_leissa() {
    let leissa = [
        (0, 10.2158),
        (1, 21.260),
        (2, 34.877),
        (0, 39.771),
        (3, 51.030),
        (1, 60.829),
        (4, 69.666),
        (2, 84.583),
        (0, 89.104),
        (5, 90.739),
    ];
    let modes = lowest_modes(&plate_of(&paper()), 18);
    let mut distinct: Vec<(usize, f64)> = Vec::new();
    for md in &modes {
        if !md.sin {
            distinct.push((md.m, md.lambda * md.lambda));
        }
    }
    for (k, (m, l2)) in leissa.iter().enumerate() {
        assert_eq!(distinct[k].0, *m, "mode {} nodal diameters", k + 1);
        // Leissa prints five significant digits
        assert!(rel_scalar(distinct[k].1, *l2) < 1e-4, "λ² {} vs {l2}", distinct[k].1);
    }
}

#[test]
fn the_closed_form_radial_norm_is_the_quadrature() {
    // ∫₀¹ R² ρ dρ = J_m(λ)² at the roots (the modes' normalisation) against
    // composite Gauss–Legendre quadrature, for every mode up to the
    // permitted 400; off a root the identity fails, which the second
    // check shows is not a tautology
    let modes = lowest_modes(&plate_of(&paper()), 400);
    assert!(modes.len() >= 400);
    let mut worst: f64 = 0.0;
    for md in modes.iter().filter(|md| !md.sin) {
        let (q, c) = (radial_norm(md.m, md.lambda), clamped_norm(md.m, md.lambda));
        worst = worst.max((q - c).abs() / q);
        let off = md.lambda + 0.3;
        assert!(
            (radial_norm(md.m, off) - clamped_norm(md.m, off)).abs() > 1e-6 * radial_norm(md.m, off),
            "m = {}: the identity holds off the root too?",
            md.m
        );
    }
    assert!(worst < 1e-11, "closed form against quadrature: {worst:e}");
}

#[test]
fn modes_are_mass_normalised_and_orthogonal() {
    // ∫ρh W_p W_q dA by polar quadrature: identity
    let p = plate_of(&paper());
    let modes = lowest_modes(&p, 12);
    let rho_h = p.density * p.thickness;
    let (nr, nt) = (400, 256);
    let a = p.radius;
    let mut gram = vec![vec![0.0; modes.len()]; modes.len()];
    for ir in 0..nr {
        let r = (ir as f64 + 0.5) / nr as f64 * a;
        for it in 0..nt {
            let th = 2.0 * std::f64::consts::PI * it as f64 / nt as f64;
            let (x, y) = (r * th.cos(), r * th.sin());
            let w: Vec<f64> = modes.iter().map(|m| m.shape(a, x, y)).collect();
            let da = r * (a / nr as f64) * (2.0 * std::f64::consts::PI / nt as f64);
            for i in 0..w.len() {
                for j in 0..w.len() {
                    gram[i][j] += rho_h * w[i] * w[j] * da;
                }
            }
        }
    }
    for i in 0..modes.len() {
        for j in 0..modes.len() {
            let expect = if i == j { 1.0 } else { 0.0 };
            assert!((gram[i][j] - expect).abs() < 1e-4, "gram[{i}][{j}] = {}", gram[i][j]);
        }
    }
}

#[test]
fn residual_flexibility_completes_the_static_compliance() {
    let cfg = paper();
    let plate = ClampedPlate::new(&plate_of(&cfg), &cfg.bottom).unwrap();
    let total = plate.modal_static_compliance() + plate.residual;
    let g = plate.static_compliance;
    assert!((total - g).abs().max() < 1e-14 * g.abs().max());
    let ratio = |n: usize| {
        let p = ClampedPlate::new(&plate_of(&with_plate(paper(), |p| p.modes = n)), &cfg.bottom).unwrap();
        p.modal_static_compliance().trace() / p.static_compliance.trace()
    };
    let (r30, r60, r240) = (ratio(30), ratio(60), ratio(240));
    // r30 and r60 are pins of the code's own output (the figures
    // docs/verification.md quotes); what ties them to the physics is
    // independent of the code: the exact identity above (the modal sum and
    // R make the closed-form static Green's function) and the approach to 1
    // below, and the numpy reference's plate (tests/python/reference_model.py,
    // its own Bessel roots and Green's function) gives the same mobilities
    // to round-off in tests/python/check_cli.py
    assert!((0.90..0.93).contains(&r30), "30 modes: {r30}");
    assert!((0.94..0.965).contains(&r60), "60 modes: {r60}");
    // the modal sum tends to the exact Green's function
    assert!(r240 > r60 && 1.0 - r240 < 0.5 * (1.0 - r60), "240 modes: {r240}");
}

#[test]
fn green_function_is_symmetric_clamped_and_textbook_at_the_centre() {
    let (a, d) = (0.32, 164.0);
    let o = Vector3::zeros();
    let centre = static_green(a, d, &o, &o);
    assert!(rel_scalar(centre, a * a / (16.0 * std::f64::consts::PI * d)) < 1e-14);
    let p = Vector3::new(0.1, -0.05, 0.0);
    let q = Vector3::new(-0.12, 0.2, 0.0);
    assert!(rel_scalar(static_green(a, d, &p, &q), static_green(a, d, &q, &p)) < 1e-14);
    let edge = Vector3::new(a * 0.6, a * 0.8, 0.0);
    assert!(static_green(a, d, &p, &edge).abs() < 1e-14 * centre);
}

fn max_rel_change(a: &Model, b: &Model, fmax: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let n = 60;
    for k in 0..n {
        let f = 1.0 * (fmax / 1.0f64).powf(k as f64 / (n - 1) as f64);
        let ra = a.solve(f, &paper_force()).unwrap();
        let rb = b.solve(f, &paper_force()).unwrap();
        worst = worst
            .max(rel_scalar(ra.power_in, rb.power_in))
            .max(rel_scalar(ra.power_out, rb.power_out))
            .max(rel(&ra.joint_velocity, &rb.joint_velocity))
            .max(rel(&ra.axial_force, &rb.axial_force));
    }
    worst
}

#[test]
fn modal_convergence_with_residual_flexibility() {
    let m = |n: usize| Model::new(&with_plate(paper(), |p| p.modes = n)).unwrap();
    let (m30, m60, m120) = (m(30), m(60), m(120));
    let c1 = max_rel_change(&m30, &m60, 150.0);
    let c2 = max_rel_change(&m60, &m120, 150.0);
    assert!(c1 < 0.03, "30 → 60 modes: {c1}");
    assert!(c2 < 0.01, "60 → 120 modes: {c2}");
    // without R the same comparison is far worse: R is what buys convergence
    let n = |n: usize| {
        Model::new(&with_plate(paper(), |p| {
            p.modes = n;
            p.residual_flexibility = false
        }))
        .unwrap()
    };
    assert!(max_rel_change(&n(30), &n(60), 150.0) > 3.0 * c1);
}

#[test]
fn high_frequency_mean_point_mobility_tends_to_the_infinite_plate() {
    // band average of Re(γ_b) at joint A1 over many resonances, with extra
    // damping to smooth the peaks (the limit does not depend on damping)
    let cfg = with_plate(paper(), |p| {
        p.modes = 400;
        p.loss_factor = 0.2;
    });
    let mut cfg = cfg;
    cfg.foundation.joint_masses = JointMasses::None;
    let model = Model::new(&cfg).unwrap();
    let Foundation::Plate(plate) = &model.foundation else {
        unreachable!()
    };
    let top = plate.modes.last().unwrap().omega;
    let (w0, w1) = (0.25 * top, 0.6 * top);
    let n = 20_000;
    let mut sum = 0.0;
    for k in 0..n {
        let w = w0 + (w1 - w0) * (k as f64 + 0.5) / n as f64;
        let g = model.foundation_mobility(w).unwrap();
        sum += g[(0, 0)].re;
    }
    let mean = sum / n as f64;
    let infinite = 1.0 / (8.0 * (plate.D * plate.rho_h).sqrt());
    assert!(
        rel_scalar(mean, infinite) < 0.1,
        "mean {mean:e} vs infinite plate {infinite:e}"
    );
}

#[test]
fn time_domain_realisation_has_the_frequency_response_of_section_4() {
    let mut none = paper();
    none.foundation.joint_masses = JointMasses::None;
    let mut some_massless = paper();
    some_massless.foundation.joint_masses = JointMasses::Given([1.0, 0.0, 2.0, 0.0, 0.5, 3.0]);
    let cases = [
        ("paper", paper()),
        ("massless joints", none),
        ("some massless joints", some_massless),
        ("no residual", with_plate(paper(), |p| p.residual_flexibility = false)),
        ("rigid", rigid(paper())),
    ];
    for (name, cfg) in cases {
        assert_realisation_matches_the_mobility_model(&Model::new(&cfg).unwrap(), &BAND, name);
    }
}

#[test]
fn static_joint_masses_sum_to_the_source_mass() {
    let model = Model::new(&paper()).unwrap();
    let total: f64 = model.joint_mass.iter().sum();
    assert!(rel_scalar(total, model.source.mass) < 1e-12);
    assert!(model.joint_mass.iter().all(|&m| m > 0.0));
    // source mass of the preset: ρπr²h
    assert!(rel_scalar(model.source.mass, 80.003) < 1e-4);
}

#[test]
fn paper_geometry_reproduces_table_1_lengths() {
    let model = Model::new(&paper()).unwrap();
    let expected = [0.382, 0.440, 0.440, 0.440, 0.382, 0.440];
    for i in 0..6 {
        assert!((model.geometry.length[i] - expected[i]).abs() < 1e-6, "l{}", i + 1);
        assert!(model.geometry.S[i].z < 0.0, "S_{} points up", i + 1);
        assert!(model.static_axial_force[i] < 0.0, "limb {} in compression", i + 1);
    }
}

/// The transmitted resultant is the source's Newton–Euler balance,
/// `W_C = F_S − jω M_S v_S` for massless limbs (nothing is stored between
/// the source and the foundation), on the plate and on a rigid base, and the
/// force transmissibility tends to 1 in every direction as ω → 0.
#[test]
fn the_transmitted_wrench_balances_the_source_and_passes_whole_at_low_frequency() {
    let mut rigid = paper();
    rigid.foundation.kind = isolator_model::config::FoundationKind::Rigid;
    for cfg in [paper(), rigid] {
        let model = Model::new(&cfg).unwrap();
        let m = model.source.M.map(|x| C64::new(x, 0.0));
        for f in BAND {
            let r = model.solve(f, &general_force()).unwrap();
            let w = 2.0 * std::f64::consts::PI * f;
            let newton = general_force() - m * r.source_velocity * C64::new(0.0, w);
            let e = rel(&r.transmitted_wrench, &newton);
            assert!(e < 1e-9, "W_C at {f} Hz: {e:e}");
            // its vertical force is the sum of the transverse joint forces
            let fz: C64 = r.joint_force.iter().sum();
            assert!((r.transmitted_wrench[2] - fz).norm() < 1e-9 * fz.norm().max(1e-300) + 1e-300);
        }
        let r = model.solve(1e-5, &general_force()).unwrap();
        for (k, t) in r.force_transmissibility().iter().enumerate() {
            let t = t.expect("every direction is excited");
            assert!((t - 1.0).abs() < 1e-6, "T_F[{k}] at 1e-5 Hz: {t}");
        }
    }
    // an unexcited direction has no T_F
    let model = Model::new(&paper()).unwrap();
    let r = model.solve(120.0, &paper_force()).unwrap();
    let t = r.force_transmissibility();
    assert!(t[1].is_none() && t[3].is_none() && t[5].is_none() && t[0].is_some_and(|x| x > 0.0));
}

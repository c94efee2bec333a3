//! The geometric (preload) stiffness against a finite-difference Hessian of
//! the exact potential energy of the limbs and gravity (docs/model.md §3.1).

mod common;

use common::*;
use isolator_model::Model;
use isolator_model::config::STANDARD_GRAVITY;
use isolator_model::preload::geometric_stiffness;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Rodrigues' rotation matrix of the rotation vector θ.
fn rotation(theta: &Vector3<f64>) -> Matrix3<f64> {
    let a = theta.norm();
    if a == 0.0 {
        return Matrix3::identity();
    }
    let k = theta / a;
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Matrix3::identity() + kx * a.sin() + kx * kx * (1.0 - a.cos())
}

/// The exact potential of springs (free lengths from the static forces) and
/// gravity, at x = [u; θ; w].
fn potential(model: &Model, x: &[f64; 12]) -> f64 {
    potential_at(model, x, |i| Vector3::new(0.0, 0.0, x[6 + i]))
}

/// The same with bottom joint i displaced by `moved(i)`.
fn potential_at(model: &Model, x: &[f64], moved: impl Fn(usize) -> Vector3<f64>) -> f64 {
    let g = &model.geometry;
    let c = model.source.centre;
    let u = Vector3::new(x[0], x[1], x[2]);
    let r = rotation(&Vector3::new(x[3], x[4], x[5]));
    let mut v = -model.source.mass * STANDARD_GRAVITY * u.z;
    for i in 0..6 {
        let k = model.limbs[i].stiffness;
        let free = g.length[i] - model.static_axial_force[i] / k;
        let top = c + u + r * (g.top[g.top_joint[i]] - c);
        let bottom = g.bottom[i] + moved(i);
        v += 0.5 * k * ((top - bottom).norm() - free).powi(2);
    }
    v
}

/// The central-difference Hessian of `v` over N coordinates, step h.
fn fd_hessian_of<const N: usize>(v: impl Fn(&[f64; N]) -> f64, h: f64) -> SMatrix<f64, N, N> {
    let at = |a: usize, sa: f64, b: usize, sb: f64| {
        let mut x = [0.0; N];
        x[a] += sa * h;
        x[b] += sb * h;
        v(&x)
    };
    SMatrix::from_fn(|a, b| {
        (at(a, 1.0, b, 1.0) - at(a, 1.0, b, -1.0) - at(a, -1.0, b, 1.0) + at(a, -1.0, b, -1.0)) / (4.0 * h * h)
    })
}

fn fd_hessian(model: &Model, h: f64) -> SMatrix<f64, 12, 12> {
    fd_hessian_of::<12>(|x| potential(model, x), h)
}

/// The axial (elastic) stiffness over the same coordinates: k_i (Sᵀ δd_i)².
fn elastic(model: &Model) -> SMatrix<f64, 12, 12> {
    let mut k = SMatrix::<f64, 12, 12>::zeros();
    for i in 0..6 {
        let mut row = SMatrix::<f64, 1, 12>::zeros();
        for j in 0..6 {
            row[j] = model.J_S[(i, j)];
        }
        row[6 + i] = -model.d[i];
        k += row.transpose() * row * model.limbs[i].stiffness;
    }
    k
}

/// The paper's isolator with moved top joints, limbs regrouped and the
/// centre of mass off the axis: no symmetry left to hide an error.
fn tilted() -> isolator_model::IsolatorConfig {
    let mut cfg = paper();
    cfg.top = [
        Vector3::new(0.02, 0.15, -0.30),
        Vector3::new(-0.13, -0.06, -0.31),
        Vector3::new(0.12, -0.08, -0.29),
    ];
    cfg.limbs[1].top_joint = 0;
    cfg.limbs[3].top_joint = 1;
    cfg.source.centre = Some(Vector3::new(0.01, -0.005, -0.43));
    cfg
}

#[test]
fn elastic_plus_geometric_stiffness_is_the_hessian_of_the_exact_potential() {
    for cfg in [paper(), tilted()] {
        let model = Model::new(&cfg).unwrap();
        let kg = geometric_stiffness(&model.geometry, &model.source.centre, &model.static_axial_force);
        let want = fd_hessian(&model, 1e-4);
        let got = elastic(&model) + kg;
        let scale = want.abs().max();
        let err = (got - want).abs().max() / scale;
        assert!(err < 1e-6, "Hessian mismatch {err:e}\n{got}\n{want}");
        assert!((kg - kg.transpose()).abs().max() < 1e-12 * kg.abs().max());
        // the geometric part is not small for the paper's soft limbs
        assert!(kg.abs().max() > 0.05 * scale, "{}", kg.abs().max() / scale);
    }
}

/// With the joints moving in x, y and z (a modal foundation): the elastic
/// stiffness `k_i (S_iᵀ δd_i)²` with `δd_i = J_S,i q_S − S_i · u_A,i` plus
/// `geometric_stiffness_xyz` is the Hessian of the exact potential over
/// `[u; θ; u_A]`, and its joints' z rows and columns are the transverse
/// one's.
#[test]
fn the_geometric_stiffness_with_joints_moving_in_three_directions_is_the_hessian() {
    use isolator_model::preload::geometric_stiffness_xyz;
    for cfg in [paper(), tilted()] {
        let model = Model::new(&cfg).unwrap();
        let g = &model.geometry;
        let f = &model.static_axial_force;
        let kg = geometric_stiffness_xyz(g, &model.source.centre, f);
        let mut elastic = SMatrix::<f64, 24, 24>::zeros();
        for i in 0..6 {
            let mut row = SMatrix::<f64, 1, 24>::zeros();
            for j in 0..6 {
                row[j] = model.J_S[(i, j)];
            }
            for k in 0..3 {
                row[6 + 3 * i + k] = -g.S[i][k];
            }
            elastic += row.transpose() * row * model.limbs[i].stiffness;
        }
        let want = fd_hessian_of::<24>(
            |x| potential_at(&model, x, |i| Vector3::new(x[6 + 3 * i], x[7 + 3 * i], x[8 + 3 * i])),
            1e-4,
        );
        let got = elastic + kg;
        let err = (got - want).abs().max() / want.abs().max();
        assert!(err < 1e-6, "Hessian mismatch {err:e}");
        assert!((kg - kg.transpose()).abs().max() < 1e-12 * kg.abs().max());
        // the joints' in-plane coupling is there (a limb's lateral spring
        // f/L across it), and the z part is the plate's matrix
        let lateral = (0..6).map(|i| kg[(6 + 3 * i, 6 + 3 * i)].abs()).fold(0.0, f64::max);
        assert!(lateral > 1e-3 * kg.abs().max(), "{lateral:e}");
        let kz = geometric_stiffness(g, &model.source.centre, f);
        let z = |a: usize| if a < 6 { a } else { 6 + 3 * (a - 6) + 2 };
        let e = (0..12)
            .flat_map(|a| (0..12).map(move |b| (a, b)))
            .map(|(a, b)| (kz[(a, b)] - kg[(z(a), z(b))]).abs())
            .fold(0.0, f64::max);
        assert!(e <= 1e-12 * kz.abs().max(), "z part off by {e:e}");
    }
}

#[test]
fn the_geometric_stiffness_vanishes_with_the_preload() {
    let base = Model::new(&paper()).unwrap();
    let kg0 = geometric_stiffness(&base.geometry, &base.source.centre, &base.static_axial_force);
    for scale in [1e-3, 1e-6] {
        let mut cfg = paper();
        cfg.source.density *= scale;
        let m = Model::new(&cfg).unwrap();
        let kg = geometric_stiffness(&m.geometry, &m.source.centre, &m.static_axial_force);
        // linear in the preload: the lighter source scales it exactly
        let err = (kg - kg0 * scale).abs().max() / (kg0.abs().max() * scale);
        assert!(err < 1e-9, "scale {scale}: {err:e}");
    }
}

fn with_preload(mut cfg: isolator_model::IsolatorConfig) -> isolator_model::IsolatorConfig {
    cfg.preload_stiffness = true;
    cfg
}

/// The preload stiffness in the coupled frequency response: power still
/// balances (it is conservative, and the plate's share of its forces is in
/// F_C), the transmitted resultant is still the source's Newton–Euler
/// balance (so the rotation term and the turned forces agree), Γ stays
/// reciprocal, and on a rigid base the quasi-static response is
/// `(K + K_g)⁻¹ F_S`.
///
/// The transmitted resultant is taken about the fixed point c, so with the
/// preload it includes the weight's moment about c as the source moves
/// (`δu × W`), a term the geometric stiffness is the only source of.
#[test]
fn the_preload_stiffness_in_the_frequency_domain_balances_and_is_reciprocal() {
    let mut rigid = with_preload(paper());
    rigid.foundation.kind = isolator_model::config::FoundationKind::Rigid;
    for cfg in [with_preload(paper()), rigid.clone()] {
        let model = Model::new(&cfg).unwrap();
        let plain = Model::new(&IsolatorConfigExt::without_preload(&cfg)).unwrap();
        for f in [0.3, 2.0, 15.0, 120.0, 199.0] {
            let r = model.solve(f, &general_force()).unwrap();
            let balance = (r.power_in - r.power_out - r.power_dissipated).abs() / r.power_in.abs();
            assert!(balance < 1e-9, "power balance at {f} Hz: {balance:e}");
            // about the fixed point c the weight's own lever arm changes as
            // the source moves
            let newton = newton_euler(&model, f, &general_force(), &r.source_velocity);
            let e = rel(&r.transmitted_wrench, &newton);
            assert!(e < 1e-9, "W_C at {f} Hz: {e:e}");
            let g = model.coupled_mobility(f).unwrap();
            let asym = (g - g.transpose()).map(|z| z.norm()).max() / g.map(|z| z.norm()).max();
            assert!(asym < 1e-9, "Γ reciprocal at {f} Hz: {asym:e}");
            // and it changes the answer near the mount's modes (far above
            // them the source's inertia dominates any stiffness)
            let p = plain.solve(f, &general_force()).unwrap();
            let change = rel(&r.source_velocity, &p.source_velocity);
            assert!(f > 20.0 || change > 1e-2, "at {f} Hz: {change:e}");
        }
    }
    let model = Model::new(&rigid).unwrap();
    let st = isolator_model::statics::static_state(&model);
    let kg = isolator_model::preload::source_block(model.preload.as_ref().unwrap());
    // far below every mode and where the dampers carry nothing (ωc/k ~ 1e-9)
    let f = 1e-9;
    let w = 2.0 * std::f64::consts::PI * f;
    let r = model.solve(f, &general_force()).unwrap();
    let x = r.source_velocity / isolator_model::C64::new(0.0, w);
    let k = (st.stiffness + kg).map(|v| isolator_model::C64::new(v, 0.0));
    let e = rel(&(k * x), &general_force());
    assert!(e < 1e-6, "quasi-static (K + K_g) x = F_S: {e:e}");
}

/// As the preload vanishes (a light source), the preload model tends to
/// the paper's.
#[test]
fn the_preload_model_tends_to_the_papers_as_the_preload_vanishes() {
    let mut cfg = paper();
    cfg.source.density *= 1e-9;
    let plain = Model::new(&cfg).unwrap();
    let model = Model::new(&with_preload(cfg)).unwrap();
    for f in [2.0, 120.0] {
        let (a, b) = (
            model.solve(f, &general_force()).unwrap(),
            plain.solve(f, &general_force()).unwrap(),
        );
        let e = rel(&a.source_velocity, &b.source_velocity).max(rel(&a.joint_force, &b.joint_force));
        assert!(e < 1e-6, "at {f} Hz: {e:e}");
    }
}

trait IsolatorConfigExt {
    fn without_preload(&self) -> isolator_model::IsolatorConfig;
}

impl IsolatorConfigExt for isolator_model::IsolatorConfig {
    fn without_preload(&self) -> isolator_model::IsolatorConfig {
        let mut c = self.clone();
        c.preload_stiffness = false;
        c
    }
}

/// The time-domain realisation with the preload stiffness has the mobility
/// model's frequency response (1e-9), and its poles say what the statics
/// say: the paper preset read with N/m is unstable with its preload (on the
/// plate and on a rigid base), read with N/mm it is stable.
#[test]
fn the_realisation_with_the_preload_matches_the_mobility_model_and_its_stability() {
    use isolator_model::statespace::Realisation;
    let mut rigid = with_preload(paper());
    rigid.foundation.kind = isolator_model::config::FoundationKind::Rigid;
    let mut stiff = with_preload(paper());
    for l in stiff.limbs.iter_mut() {
        l.stiffness *= 1000.0;
        l.damping *= 1000.0;
    }
    for (cfg, stable) in [(with_preload(paper()), false), (rigid, false), (stiff, true)] {
        let model = Model::new(&cfg).unwrap();
        assert_realisation_matches_the_mobility_model(&model, &[0.3, 2.0, 15.0, 42.0, 120.0, 199.0], "preload");
        let real = Realisation::new(&model).unwrap();
        let poles = real.poles().unwrap();
        let growing = poles.iter().filter(|p| p.s.re > 0.0).count();
        assert_eq!(growing == 0, stable, "poles with Re s > 0: {growing}");
        assert_eq!(isolator_model::statics::static_state(&model).stable, stable);
    }
}

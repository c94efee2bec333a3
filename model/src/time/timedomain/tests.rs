//! Unit tests of the time-domain model.

#![allow(non_snake_case)]

use super::*;

#[test]
fn phi1_is_accurate_near_zero_and_far() {
    let h = 0.01;
    // tiny |s h|: (e^{sh} − 1)/s → h (1 + sh/2)
    let s = C64::new(1e-9, 2e-9);
    let approx = h * (1.0 + s * h * 0.5);
    assert!((phi1(s, h) - approx).norm() < 1e-15 * h);
    for s in [C64::new(-3.0, 40.0), C64::new(0.5, -7.0), C64::new(-200.0, 0.0)] {
        let exact = ((s * h).exp() - 1.0) / s;
        assert!((phi1(s, h) - exact).norm() < 1e-13 * exact.norm());
    }
}

fn paper_excited(frequency_hz: f64) -> std::sync::Arc<TimeDomainModel> {
    let model = Model::new(&crate::IsolatorConfig::paper()).expect("paper preset");
    let ex = CosineExcitation {
        frequency_hz,
        amplitude: [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
    };
    std::sync::Arc::new(TimeDomainModel::new(&model, Some(ex)).expect("realisation"))
}

#[test]
fn the_rows_derived_from_the_base_rows_are_the_realisations_rows() {
    // e = J_S q_S − D q_C and ė = J_S v_S − D v_C against the rows of
    // the realisation itself (L P_q, L V_x through T), with the plate's
    // joint DOFs and without (the joints on the modes), at a random
    // modal state
    use crate::config::FoundationKind;
    let mut no_residual = crate::IsolatorConfig::paper();
    if let FoundationKind::ClampedPlate(p) = &mut no_residual.foundation.kind {
        p.residual_flexibility = false;
    }
    for cfg in [crate::IsolatorConfig::paper(), no_residual] {
        let td = TimeDomainModel::new(&Model::new(&cfg).expect("model"), None).expect("realisation");
        let n = td.n;
        let z: Vec<f64> = (0..n).map(|j| ((7 * j + 3) as f64).sin() * td.nominal[j]).collect();
        let mut rows = [0.0; ROWS];
        td.total_rows(&z, &[0.0; 6], &mut rows);
        for r in 0..ROWS {
            let terms = (0..n).map(|j| td.R[(r, j)] * z[j]);
            let (direct, scale) = terms.fold((0.0, 0.0), |(s, a), x: f64| (s + x, a + x.abs()));
            assert!(
                (rows[r] - direct).abs() <= 1e-12 * scale,
                "row {r}: {} against {direct} (scale {scale:.3e})",
                rows[r]
            );
        }
    }
}

#[test]
fn the_excitation_phase_is_periodic_and_reduced_however_long_the_run() {
    let td = paper_excited(128.0);
    let ex = td.excitation.as_ref().expect("excited");
    for t in [0.001, 0.37, 1e3 + 0.001, 1e6 + 0.001] {
        let p = ex.phase(t);
        assert!(p.abs() <= std::f64::consts::PI, "t = {t}: phase {p}");
        // 128 Hz: a whole number of cycles in 1e3 s and 1e6 s, so the phase
        // at 1e6 + 0.001 s is that at 0.001 s, to the resolution of t
        // there (1.2e-10 s: 1e-7 rad at 128 Hz)
        // against Ω t wrapped into [−π, π) directly, exact enough where Ω t
        // is small; at the long times against the phase of t's fraction
        let pi = std::f64::consts::PI;
        let small = if t < 1.0 {
            (ex.omega * t + pi).rem_euclid(std::f64::consts::TAU) - pi
        } else {
            ex.phase(t.fract())
        };
        let tol = 1e-15 * 128.0 * t * std::f64::consts::TAU + 1e-15;
        assert!((p - small).abs() <= tol.max(4e-15), "t = {t}: {p} against {small}");
        assert!(
            (portable::cos(p) - portable::cos(ex.omega * t)).abs() <= 1e-7,
            "t = {t}"
        );
    }
}

#[test]
fn a_decayed_transient_leaves_zeros_not_subnormal_numbers() {
    // from rest, without the steady start: the transient decays with
    // every pole, the fast ones by e^{-σh} ~ 1e-20 per step
    let td = paper_excited(120.0);
    let mut s = Stepper::new(td, 0.0, [0.0; 6], false);
    let mut zeros = 0;
    for k in 0..4000 {
        s.step(0.25);
        for (i, x) in s.state().w.iter().enumerate() {
            assert!(
                *x == 0.0 || x.abs() >= crate::modal::DECAYED,
                "step {k}: w[{i}] = {x:e} kept instead of set to 0"
            );
        }
        zeros = s.state().w.iter().filter(|x| **x == 0.0).count();
    }
    assert!(zeros > 0, "no coordinate decayed in 1000 s");
    let o = s.outputs();
    assert!(o.energy_dissipated.is_finite() && o.energy_dissipated > 0.0);
}

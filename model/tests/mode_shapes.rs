//! Where each coupled mode's kinetic energy is: the shares over the
//! source's DOFs, the plate and the joints sum to 1 and are non-negative
//! (M is diagonal), the modes are the system's poles (against an
//! independent eigenvalue computation), and for the paper preset the six
//! slowest modes are the source on its soft limbs, far below the plate.
//! And the static strain the preload gives, warned about above 5 %.

use isolator_model::statespace::Realisation;
use isolator_model::{IsolatorConfig, Model};
use nalgebra::{Matrix6, Vector3, Vector6};

#[test]
fn kinetic_energy_shares_sum_to_one_and_the_modes_are_the_poles() {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let real = Realisation::new(&model).unwrap();
    let shapes = real.mode_shapes().unwrap();
    let poles = real.poles().unwrap();
    assert_eq!(shapes.len(), poles.len());
    for (m, p) in shapes.iter().zip(&poles) {
        let sum = m.source.iter().sum::<f64>() + m.plate + m.joints;
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "{} Hz: shares sum to {sum}",
            m.pole.frequency_hz
        );
        assert!(
            m.source.iter().chain([&m.plate, &m.joints]).all(|x| *x > -1e-9),
            "{} Hz: a negative share",
            m.pole.frequency_hz
        );
        let d = (m.pole.s - p.s).norm() / p.s.norm().max(1.0);
        assert!(d < 1e-7, "{} Hz vs the pole {}: {d:e}", m.pole.frequency_hz, p.s);
    }
    for m in &shapes[..6] {
        assert_eq!(m.kind(), "source", "{} Hz", m.pole.frequency_hz);
        assert!(
            m.source.iter().sum::<f64>() > 0.99,
            "{} Hz: {:?}",
            m.pole.frequency_hz,
            m.source
        );
    }
    assert_ne!(
        shapes[6].kind(),
        "source",
        "the seventh mode ({} Hz) is the plate's",
        shapes[6].pole.frequency_hz
    );
}

#[test]
fn the_static_strain_warning_speaks_only_for_large_strains() {
    use isolator_model::statics::{static_state, strain_warning};
    let paper = Model::new(&IsolatorConfig::paper()).unwrap();
    let st = static_state(&paper);
    // the strains against an independent solve of G f = W (Eq. 11) written
    // out here from the preset's numbers: line vectors S_i = (B − A)/|B − A|,
    // G's columns [S_i; A_i × S_i], the weight m g (z down) at the centre of
    // mass, e_i = f_i / (k_i L_i)
    let cfg = IsolatorConfig::paper();
    let s = &cfg.source;
    let mass = s.density * std::f64::consts::PI * s.radius * s.radius * s.height;
    let cm = s
        .centre
        .unwrap_or(Vector3::new(0.0, 0.0, cfg.top[0].z - 0.5 * s.height));
    let mut g = Matrix6::zeros();
    let mut len = [0.0; 6];
    for i in 0..6 {
        let d = cfg.top[cfg.limbs[i].top_joint] - cfg.bottom[i];
        len[i] = d.norm();
        let si = d / len[i];
        let m = cfg.bottom[i].cross(&si);
        for r in 0..3 {
            g[(r, i)] = si[r];
            g[(r + 3, i)] = m[r];
        }
    }
    let weight = Vector3::new(0.0, 0.0, mass * 9.80665);
    let moment = cm.cross(&weight);
    let w = Vector6::new(weight.x, weight.y, weight.z, moment.x, moment.y, moment.z);
    let f = g.lu().solve(&w).unwrap();
    for i in 0..6 {
        let e = f[i] / (cfg.limbs[i].stiffness * len[i]);
        assert!(
            (st.strain[i] - e).abs() <= 1e-9 * e.abs().max(1e-3),
            "limb {}: {} vs {e}",
            i + 1,
            st.strain[i]
        );
    }
    // and the figure the docs quote (a pin of the output checked just above)
    let worst = st.strain.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!((0.36..0.38).contains(&worst));
    assert!(
        strain_warning(&paper, &static_state(&paper))
            .unwrap()
            .contains("limb 6 is shortened by 37 %")
    );
    // the same mount a thousand times stiffer (N/mm read as N/m): 0.04 %
    let mut cfg = IsolatorConfig::paper();
    for l in cfg.limbs.iter_mut() {
        l.stiffness *= 1e3;
    }
    let stiff = Model::new(&cfg).unwrap();
    assert!(strain_warning(&stiff, &static_state(&stiff)).is_none());
    let st = static_state(&stiff);
    assert!(st.strain.iter().all(|e| e.abs() < 1e-3), "{:?}", st.strain);
}

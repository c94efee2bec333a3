//! `cargo bench --bench sweep`: the paper preset's 10,000-point, log-spaced
//! 0.5–200 Hz sweep, single-threaded, all quantities of `isolator sweep`.

use criterion::{Criterion, criterion_group, criterion_main};
use isolator_model::sweep::{SweepPoint, frequencies, sweep_into};
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;
use std::hint::black_box;

fn paper_10k(c: &mut Criterion) {
    let model = Model::new(&IsolatorConfig::paper()).expect("paper preset");
    let freqs = frequencies(0.5, 200.0, 10_000, true).expect("band");
    let force = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let mut out = vec![SweepPoint::default(); freqs.len()];
    c.bench_function("paper_10k", |b| {
        b.iter(|| {
            sweep_into(&model, black_box(&force), black_box(&freqs), &mut out).expect("sweep");
            black_box(&out);
        })
    });
}

fn assembly(c: &mut Criterion) {
    let cfg = IsolatorConfig::paper();
    c.bench_function("assemble_paper", |b| {
        b.iter(|| Model::new(black_box(&cfg)).expect("paper preset"))
    });
}

criterion_main!(benches, variant_benches, modal_benches);
/// Breakdown of a frequency point: the foundation alone.
fn parts(c: &mut Criterion) {
    let model = Model::new(&IsolatorConfig::paper()).expect("paper preset");
    let freqs = frequencies(0.5, 200.0, 10_000, true).expect("band");
    c.bench_function("foundation_mobility_10k", |b| {
        b.iter(|| {
            for f in &freqs {
                black_box(model.foundation_mobility(2.0 * std::f64::consts::PI * f).unwrap());
            }
        })
    });
    if let isolator_model::system::Foundation::Plate(p) = &model.foundation {
        c.bench_function("bare_plate_mobility_10k", |b| {
            b.iter(|| {
                let mut g = nalgebra::Matrix6::zeros();
                for f in &freqs {
                    p.mobility_into(2.0 * std::f64::consts::PI * f, &mut g);
                    black_box(&g);
                }
            })
        });
    }
}
criterion_group!(benches, paper_10k, assembly, parts, stepper, assembly_by_modes);

/// The exact stepper of the paper preset (84 states) with the 120 Hz
/// internal excitation: one step at a cached step size, and one step with
/// every output evaluated.
fn stepper(c: &mut Criterion) {
    use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
    let model = Model::new(&IsolatorConfig::paper()).expect("paper preset");
    let td = std::sync::Arc::new(
        TimeDomainModel::new(
            &model,
            Some(CosineExcitation {
                frequency_hz: 120.0,
                amplitude: [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
            }),
        )
        .expect("realisation"),
    );
    let mut s = Stepper::new(td.clone(), 0.0, [0.0; 6], true);
    c.bench_function("stepper_step", |b| b.iter(|| s.step(black_box(1e-3))));
    c.bench_function("stepper_step_and_outputs", |b| {
        b.iter(|| {
            s.step(black_box(1e-3));
            black_box(s.outputs())
        })
    });
    // the FMU's dynamics (every output of MultiDimIsolator, the
    // accelerations and energies included), without the C API
    {
        use isolator_model::dynamics::{Dynamics, IsolatorDynamics, layout};
        let ex = CosineExcitation {
            frequency_hz: 120.0,
            amplitude: [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
        };
        let mut d = IsolatorDynamics::new(&model, ex, 0.0).expect("dynamics");
        let (u, du) = ([0.0; 6], [0.0; 6]);
        let mut y = vec![0.0; layout::SYS_OUTPUTS];
        c.bench_function("dynamics_step_and_all_outputs", |b| {
            b.iter(|| {
                d.step(black_box(1e-3), &u, &du);
                d.outputs(&u, &mut y, true);
                black_box(&y);
            })
        });
    }
    c.bench_function("time_domain_assembly", |b| {
        b.iter(|| {
            let m = Model::new(black_box(&IsolatorConfig::paper())).expect("paper");
            TimeDomainModel::new(&m, None).expect("realisation")
        })
    });
}

/// The time-domain assembly (what an FMU does in its exit-initialization)
/// as the plate's mode count grows to the permitted 400.
fn assembly_by_modes(c: &mut Criterion) {
    use isolator_model::timedomain::TimeDomainModel;
    let mut g = c.benchmark_group("time_domain_assembly_modes");
    g.sample_size(10);
    for n in [100, 200, 400] {
        let mut cfg = IsolatorConfig::paper();
        if let isolator_model::config::FoundationKind::ClampedPlate(p) = &mut cfg.foundation.kind {
            p.modes = n;
        }
        g.bench_function(format!("{n}"), |b| {
            b.iter(|| {
                let m = Model::new(black_box(&cfg)).expect("plate");
                TimeDomainModel::new(&m, None).expect("realisation")
            })
        });
    }
    g.finish();
}

/// A limb-stiffness variant of the paper preset at 400 frequencies, piece
/// by piece: the edited description read and validated (and the same
/// change read directly), its model sharing the base's plate, and its
/// powers over the grid by the springs' kernel.
fn variants(c: &mut Criterion) {
    use isolator_model::variants::{Powers, Shared};
    let text = include_str!("../../presets/paper.toml");
    let base = IsolatorConfig::from_toml_str(text, "paper", None).expect("paper preset");
    let freqs = frequencies(5.0, 200.0, 400, true).expect("band");
    let force = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let shared = Shared::new(Model::new(&base).expect("paper preset"), &freqs, &force).expect("grid");
    let k: Vec<f64> = base.limbs.iter().map(|l| l.stiffness * 1.05).collect();
    let value: toml_edit::Value = k.iter().copied().collect::<toml_edit::Array>().into();
    let changes = vec![("limbs.stiffness".to_string(), Some(value))];
    let edited = isolator_model::edit::edit(text, &changes).expect("edit");
    let config = IsolatorConfig::from_toml_str(&edited, "replace", None).expect("variant");
    c.bench_function("variant_edit", |b| {
        b.iter(|| isolator_model::edit::edit(black_box(text), &changes))
    });
    c.bench_function("variant_read", |b| {
        b.iter(|| IsolatorConfig::from_toml_str(black_box(&edited), "replace", None))
    });
    c.bench_function("variant_model", |b| b.iter(|| shared.model(black_box(&config))));
    let mut out = vec![Powers::default(); freqs.len()];
    c.bench_function("variant_powers_400", |b| {
        b.iter(|| shared.powers_into(black_box(&config), &mut out))
    });
    c.bench_function("variant_springs", |b| {
        b.iter(|| isolator_model::edit::limb_springs(black_box(&base), &changes))
    });
}
criterion_group!(variant_benches, variants);

/// A modal foundation of 500 modes (shapes in all three directions at the
/// paper preset's joints, 5 Hz to about 2 kHz, no joint masses): a sweep
/// point, the assembly of the model from its data, and the time domain's
/// assembly. The mass-normalised shapes at the joints are up to 0.05 /√kg,
/// a structure of some hundred kilograms under the 80 kg source (ten times
/// larger, a structure of a few kilograms, makes some of the modes
/// overdamped through the limbs' dampers, which the structured modal form
/// does not follow: the dense one then takes 9 s, docs/verification.md).
fn modal_500(c: &mut Criterion) {
    use isolator_model::config::{FoundationKind, JointMasses};
    use isolator_model::modal_foundation::{ModalConfig, ModalData};
    let mut cfg = IsolatorConfig::paper();
    let mut seed = 7u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let n = 500;
    let data = ModalData {
        numbers: (1..=n as i64).collect(),
        omega: (0..n)
            .map(|r| 2.0 * std::f64::consts::PI * (5.0 + 4.0 * r as f64))
            .collect(),
        zeta: vec![0.02; n],
        shapes: (0..n)
            .map(|_| std::array::from_fn(|_| nalgebra::Vector3::new(0.1 * rnd(), 0.1 * rnd(), 0.1 * rnd())))
            .collect(),
        nodes: cfg.bottom,
        static_compliance: None,
    };
    cfg.foundation.kind = FoundationKind::Modal(Box::new(ModalConfig {
        file: "bench.unv".into(),
        joint_nodes: [1, 2, 3, 4, 5, 6],
        modes: None,
        damping_ratio: None,
        static_compliance_file: None,
        data,
    }));
    cfg.foundation.joint_masses = JointMasses::None;
    let model = Model::new(&cfg).expect("a modal foundation");
    let freqs = frequencies(0.5, 200.0, 10_000, true).expect("band");
    let force = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let mut out = vec![SweepPoint::default(); freqs.len()];
    c.bench_function("modal_500_10k", |b| {
        b.iter(|| {
            sweep_into(&model, black_box(&force), black_box(&freqs), &mut out).expect("sweep");
            black_box(&out);
        })
    });
    c.bench_function("assemble_modal_500", |b| {
        b.iter(|| Model::new(black_box(&cfg)).expect("assembles"))
    });
    // the time domain's assembly: the realisation (2 × 506 states) in real
    // modal form, its output rows and the Lyapunov form of the energy out
    let mut g = c.benchmark_group("time_domain");
    g.sample_size(10);
    g.bench_function("assemble_time_domain_modal_500", |b| {
        b.iter(|| isolator_model::timedomain::TimeDomainModel::new(black_box(&model), None).expect("assembles"))
    });
    g.finish();
}
criterion_group!(modal_benches, modal_500);

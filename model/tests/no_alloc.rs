//! The hot paths allocate nothing: the frequency loop of a sweep and a step
//! of the time-domain model at a step size seen before (counted by a global
//! allocator that exists only in this test binary).

use isolator_model::sweep::{SweepPoint, frequencies, sweep_into};
use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;
use test_support::allocations_in;

#[global_allocator]
static A: test_support::Counting = test_support::Counting;

// one test function: the counter is global to the binary
#[test]
fn hot_paths_do_not_allocate() {
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let freqs = frequencies(0.5, 200.0, 2000, true).unwrap();
    let force = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    let mut out = vec![SweepPoint::default(); freqs.len()];
    let n = allocations_in(|| sweep_into(&model, &force, &freqs, &mut out).unwrap());
    assert_eq!(n, 0, "the sweep allocated {n} times for {} frequencies", freqs.len());
    assert!(out.iter().all(|p| p.power_in > 0.0), "and computed something");

    let td = std::sync::Arc::new(
        TimeDomainModel::new(
            &model,
            Some(CosineExcitation {
                frequency_hz: 120.0,
                amplitude: [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
            }),
        )
        .unwrap(),
    );
    let mut s = Stepper::new(td, 0.0, [0.0; 6], true);
    s.step(1e-3); // first use of this step size fills a cache slot
    s.step(2e-3);
    let n = allocations_in(|| {
        for k in 0..1000 {
            s.step(if k % 2 == 0 { 1e-3 } else { 2e-3 });
            if k % 10 == 0 {
                s.set_input([0.0, 0.0, k as f64, 0.0, 0.0, 0.0]);
            }
        }
        std::hint::black_box(s.outputs());
    });
    assert_eq!(n, 0, "stepping allocated {n} times");

    // the FMU's paths through the one contract: a step and every output
    // (co-simulation), a right-hand side and a Jacobian column (model
    // exchange), once the buffers exist
    use isolator_model::dynamics::{Dynamics, IsolatorDynamics, layout::SYS_OUTPUTS};
    let excitation = CosineExcitation {
        frequency_hz: 120.0,
        amplitude: [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
    };
    let mut d = IsolatorDynamics::new(&model, excitation, 0.0).unwrap();
    let nx = d.n_states();
    let (u, du) = ([0.0, 0.0, 3.0, 0.0, 0.0, 0.0], [0.0; 6]);
    let mut y = vec![0.0; SYS_OUTPUTS];
    let (mut x, mut dx, mut seed) = (vec![0.0; nx], vec![0.0; nx], vec![0.0; nx]);
    seed[0] = 1.0;
    d.step(1e-3, &u, &du);
    d.states(&u, &mut x);
    d.set_states(&u, &x);
    d.step(1e-3, &u, &du);
    let n = allocations_in(|| {
        for _ in 0..100 {
            d.step(1e-3, &u, &du);
            d.outputs(&u, &mut y, true);
        }
        for _ in 0..100 {
            d.set_states(&u, &x);
            d.derivatives(&u, &mut dx);
            d.directional(&u, &seed, &du, &mut dx, &mut y);
        }
    });
    assert_eq!(n, 0, "the FMU's paths allocated {n} times");
    assert!(y.iter().all(|v| v.is_finite()));
}

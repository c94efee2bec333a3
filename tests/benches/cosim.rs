//! `cargo bench --bench cosim` (needs `cargo xtask fmu` first): one
//! communication step of the SSP system (RigidSource + IsolatorMount +
//! PlateFoundation) with the harness master, all values through the FMUs'
//! C API: per component fmi2SetReal of its inputs (and with first-order
//! hold fmi2SetRealInputDerivatives), fmi2DoStep, fmi2GetReal of its
//! outputs, and the feedthrough update of the mount at the new point.

use criterion::{Criterion, criterion_group, criterion_main};
use fmi_harness::cosim::{Coupling, Hold, Master, Ssp};
use fmi_harness::{built, scratch_dir};

fn benches(c: &mut Criterion) {
    let ssp = Ssp::load(&built("IsolatorSystem.ssp"), &scratch_dir("bench-cosim")).expect("the SSP");
    let fmus = ssp.load_fmus().expect("the components");
    for (name, coupling, hold) in [
        ("cosim_step_jacobi_zoh", Coupling::Jacobi, Hold::Zero),
        ("cosim_step_gauss_seidel_foh", Coupling::GaussSeidel, Hold::FirstOrder),
    ] {
        let mut m = Master::new(&ssp, &fmus, coupling, hold, 0.0, &[], Vec::new()).expect("master");
        c.bench_function(name, |b| b.iter(|| m.step(1e-5).expect("step")));
    }
}

criterion_group!(name = group; config = Criterion::default().sample_size(30); targets = benches);
criterion_main!(group);

//! fmi2GetReal remembers the lists of outputs an importer reads (one
//! comparison and one copy or gathering pass each step instead of looking
//! every reference up). Whatever list is read — all outputs in order, a
//! permutation, a run from the middle, a single one, more distinct lists
//! than are remembered — and however often, each value must be the one the
//! uncached path gives (a list mixing an output with a parameter), bit for
//! bit, at every step.

use isolator_fmu::ffi2::*;
use isolator_fmu::variables::{Causality, ModelKind, describe};
use isolator_model::IsolatorConfig;

#[test]
fn remembered_output_lists_read_what_the_uncached_path_reads() {
    let rows = describe(ModelKind::MultiDimIsolator, &IsolatorConfig::paper(), false)
        .unwrap()
        .rows;
    let by = |c: Causality| -> Vec<u32> { rows.iter().filter(|v| v.causality == c).map(|v| v.vr).collect() };
    let (inputs, outputs) = (by(Causality::Input), by(Causality::Output));
    let parameter = rows
        .iter()
        .find(|v| v.causality == Causality::Parameter && v.name == "limb[1].k")
        .map(|v| v.vr)
        .expect("a real parameter");
    let n = outputs.len();
    let mut lists: Vec<Vec<u32>> = vec![
        outputs.clone(),
        outputs.iter().rev().copied().collect(),
        outputs[n / 3..2 * n / 3].to_vec(),
        vec![outputs[n - 1]],
        // every other one: not a run
        outputs.iter().step_by(2).copied().collect(),
    ];
    // more distinct lists than an instance remembers
    lists.extend((0..40).map(|k| vec![outputs[k % n], outputs[(7 * k + 3) % n]]));
    let guid = std::ffi::CString::new(isolator_fmu::guid::guid_of(ModelKind::MultiDimIsolator, &rows)).unwrap();
    unsafe {
        let c = fmi2Instantiate(
            c"plans".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) as i32, 0);
        assert_eq!(fmi2EnterInitializationMode(c) as i32, 0);
        assert_eq!(fmi2ExitInitializationMode(c) as i32, 0);
        let mut t = 0.0;
        for step in 0..6 {
            let u: Vec<f64> = (0..inputs.len()).map(|k| ((k + step) as f64).sin()).collect();
            assert_eq!(fmi2SetReal(c, inputs.as_ptr(), inputs.len(), u.as_ptr()) as i32, 0);
            assert_eq!(fmi2DoStep(c, t, 1e-3, 1) as i32, 0);
            t += 1e-3;
            // the reference: every output beside a parameter (not an
            // outputs-only list, so never remembered)
            let mut all = outputs.clone();
            all.push(parameter);
            let mut reference = vec![0.0; all.len()];
            assert_eq!(
                fmi2GetReal(c, all.as_ptr(), all.len(), reference.as_mut_ptr()) as i32,
                0
            );
            let value_of = |vr: u32| reference[all.iter().position(|&v| v == vr).unwrap()];
            // each list twice (remembered the first time it is read)
            for list in lists.iter().chain(&lists) {
                let mut got = vec![f64::NAN; list.len()];
                assert_eq!(fmi2GetReal(c, list.as_ptr(), list.len(), got.as_mut_ptr()) as i32, 0);
                for (vr, x) in list.iter().zip(&got) {
                    assert_eq!(
                        x.to_bits(),
                        value_of(*vr).to_bits(),
                        "step {step}, value reference {vr} in a list of {}: {x} against {}",
                        list.len(),
                        value_of(*vr)
                    );
                }
            }
        }
        fmi2FreeInstance(c);
    }
}

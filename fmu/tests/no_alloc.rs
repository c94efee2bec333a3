//! The importer's hot loop allocates nothing, through the C API of both
//! standards: set the inputs, step, read every output (co-simulation, FMI
//! 2.0 and 3.0); set the time and the states, read the derivatives (FMI 3.0
//! model exchange). Counted by a global
//! allocator that exists only in this test binary.

use isolator_fmu::ffi2::*;
use isolator_fmu::ffi3::*;
use test_support::allocations_in;

#[global_allocator]
static A: test_support::Counting = test_support::Counting;

// one test function: the counter is global to the binary
#[test]
fn the_hot_loop_of_either_api_allocates_nothing() {
    use isolator_fmu::variables::{Causality, ModelKind, describe};
    use isolator_model::IsolatorConfig;
    let rows = describe(ModelKind::MultiDimIsolator, &IsolatorConfig::paper(), false)
        .unwrap()
        .rows;
    let inputs: Vec<u32> = rows
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.vr)
        .collect();
    let outputs: Vec<u32> = rows
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.vr)
        .collect();
    let guid = isolator_fmu::guid::guid_of(ModelKind::MultiDimIsolator, &rows);
    let name = c"hot";
    unsafe {
        // FMI 2.0 co-simulation
        let g = std::ffi::CString::new(guid).unwrap();
        let c = fmi2Instantiate(name.as_ptr(), 1, g.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) as i32, 0);
        assert_eq!(fmi2EnterInitializationMode(c) as i32, 0);
        assert_eq!(fmi2ExitInitializationMode(c) as i32, 0);
        let (u, mut y) = (vec![1.0; inputs.len()], vec![0.0; outputs.len()]);
        let mut t = 0.0;
        let mut step = |t: &mut f64| {
            assert_eq!(fmi2SetReal(c, inputs.as_ptr(), inputs.len(), u.as_ptr()) as i32, 0);
            assert_eq!(fmi2DoStep(c, *t, 1e-3, 1) as i32, 0);
            assert_eq!(
                fmi2GetReal(c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr()) as i32,
                0
            );
            *t += 1e-3;
        };
        step(&mut t);
        assert_eq!(
            allocations_in(|| (0..10).for_each(|_| step(&mut t))),
            0,
            "FMI 2.0 co-simulation"
        );
        fmi2FreeInstance(c);

        // FMI 3.0 co-simulation: every output array, the input arrays and
        // their derivatives
        let t3 = fmu_schema::fmi3::table3(&rows);
        let token = isolator_fmu::guid::guid_of(ModelKind::MultiDimIsolator, &fmu_schema::fmi3::element_table(&rows));
        let tk = std::ffi::CString::new(token).unwrap();
        let vars = |pick: &dyn Fn(&fmu_schema::fmi3::Var3) -> bool| -> (Vec<u32>, usize) {
            let v: Vec<&fmu_schema::fmi3::Var3> = t3.vars.iter().filter(|v| pick(v)).collect();
            (v.iter().map(|v| v.vr).collect(), v.iter().map(|v| v.len()).sum())
        };
        let (out3, n_out) =
            vars(&|v| v.role == fmu_schema::fmi3::Role::Rows && rows[v.rows[0]].causality == Causality::Output);
        let (in3, n_in) =
            vars(&|v| v.role != fmu_schema::fmi3::Role::Time && rows[v.rows[0]].causality == Causality::Input);
        let c = fmi3InstantiateCoSimulation(
            name.as_ptr(),
            tk.as_ptr(),
            std::ptr::null(),
            0,
            0,
            0,
            0,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        );
        assert!(!c.is_null());
        assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi3ExitInitializationMode(c), 0);
        let (u, mut y) = (vec![0.5; n_in], vec![0.0; n_out]);
        let (mut e, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
        let mut t = 0.0;
        let mut step = |t: &mut f64| {
            assert_eq!(fmi3SetFloat64(c, in3.as_ptr(), in3.len(), u.as_ptr(), u.len()), 0);
            assert_eq!(fmi3DoStep(c, *t, 1e-3, 1, &mut e, &mut term, &mut early, &mut last), 0);
            assert_eq!(fmi3GetFloat64(c, out3.as_ptr(), out3.len(), y.as_mut_ptr(), y.len()), 0);
            *t += 1e-3;
        };
        step(&mut t);
        assert_eq!(
            allocations_in(|| (0..10).for_each(|_| step(&mut t))),
            0,
            "FMI 3.0 co-simulation"
        );
        assert!(y.iter().all(|v| v.is_finite()) && y.iter().any(|v| *v != 0.0));
        fmi3FreeInstance(c);

        // FMI 3.0 model exchange: the integrator's right-hand side
        let c = fmi3InstantiateModelExchange(
            name.as_ptr(),
            tk.as_ptr(),
            std::ptr::null(),
            0,
            0,
            std::ptr::null_mut(),
            None,
        );
        assert!(!c.is_null());
        assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi3ExitInitializationMode(c), 0);
        let null = std::ptr::null_mut();
        assert_eq!(
            fmi3UpdateDiscreteStates(c, null, null, null, null, null, std::ptr::null_mut()),
            0
        );
        assert_eq!(fmi3EnterContinuousTimeMode(c), 0);
        let mut n = 0;
        assert_eq!(fmi3GetNumberOfContinuousStates(c, &mut n), 0);
        let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
        assert_eq!(fmi3GetContinuousStates(c, x.as_mut_ptr(), n), 0);
        let mut rhs = |k: usize| {
            x[k % n] += 1e-9;
            assert_eq!(fmi3SetTime(c, k as f64 * 1e-4), 0);
            assert_eq!(fmi3SetContinuousStates(c, x.as_ptr(), n), 0);
            assert_eq!(fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), n), 0);
        };
        rhs(0);
        assert_eq!(
            allocations_in(|| (1..11).for_each(&mut rhs)),
            0,
            "FMI 3.0 model exchange"
        );
        fmi3FreeInstance(c);
    }
}

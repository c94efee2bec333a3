//! The FMU driven by a C importer (tests/c/importer.c) as system simulators
//! are written: dlopen (LoadLibrary on Windows), a genuinely C-variadic
//! logger formatting with vsnprintf, the standard call sequence. On Linux
//! the test compiles it with the C compiler (`$CC`, else `cc`); on Windows
//! it runs the importer.exe that `$ISOLATOR_C_IMPORTER` names
//! (scripts/test-windows compiles it for x86_64-windows-gnu). Its 120 Hz steady outputs must
//! equal the mobility model, and a bad input must come back through the
//! variadic logger.

use fmi_harness::load_default;
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;
use std::f64::consts::PI;
use std::process::Command;

#[test]
fn a_c_importer_with_a_variadic_logger_runs_the_fmu() {
    let fmu = load_default("c-importer");
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("c/importer.c");
    let exe = match std::env::var_os("ISOLATOR_C_IMPORTER") {
        Some(p) => std::path::PathBuf::from(p),
        None if cfg!(windows) => panic!("set ISOLATOR_C_IMPORTER to tests/c/importer.c compiled for Windows"),
        None => {
            let exe = fmu.dir.join("importer");
            let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
            let build = Command::new(&cc)
                .args(["-O1", "-Wall", "-Wextra", "-Werror", "-o"])
                .arg(&exe)
                .arg(&src)
                .arg("-ldl")
                .output()
                .unwrap_or_else(|e| panic!("cannot run the C compiler {cc}: {e}"));
            assert!(build.status.success(), "{}", String::from_utf8_lossy(&build.stderr));
            exe
        }
    };
    let vr = |n: &str| fmu.vr(n).to_string();
    let out = Command::new(&exe)
        .arg(&fmu.dir)
        .arg(&fmu.md.guid)
        .args([
            vr("limb[1].f"),
            vr("joint[4].v"),
            vr("power.in"),
            vr("excitation.Fx"),
            vr("excitation.Fz"),
            vr("excitation.My"),
            vr("excitation.startSteady"),
            vr("source.Fz"),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}\n{stderr}", out.status.code());
    assert!(
        stderr.contains("[logStatusError]") && stderr.contains("source.Fz"),
        "{stderr}"
    );
    // the mobility model's amplitudes
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let a = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
    let r = model
        .solve(120.0, &Vector6::from_fn(|k, _| C64::new(a[k], 0.0)))
        .unwrap();
    let (f1, v4) = (r.axial_force[0], r.joint_velocity[3]);
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 65);
    // the instantaneous power's own scale: Σ |a_k| |V_k|
    let pin_scale: f64 = (0..6).map(|k| a[k] * r.source_velocity[k].norm()).sum();
    for row in rows {
        let rot = C64::from_polar(1.0, 2.0 * PI * 120.0 * row[0]);
        assert!(
            (row[1] - (f1 * rot).re).abs() < 1e-6 * f1.norm(),
            "limb[1].f at {}",
            row[0]
        );
        assert!(
            (row[2] - (v4 * rot).re).abs() < 1e-6 * v4.norm(),
            "joint[4].v at {}",
            row[0]
        );
        let pin: f64 = (0..6).map(|k| a[k] * rot.re * (r.source_velocity[k] * rot).re).sum();
        assert!((row[3] - pin).abs() < 1e-6 * pin_scale, "power.in at {}", row[0]);
    }
}

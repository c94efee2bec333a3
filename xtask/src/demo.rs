//! The README's main job, part 2: the config's harmonic case through the
//! built FMU (loaded and driven by the loader harness, as an importer does)
//! and through the mobility model, side by side.

use fmi_harness::{Fmu, OK};
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use isolator_model::{TWIST, WRENCH};

pub fn compare(fmu_path: &Path, config: Option<&Path>, out: &Path) -> Result<(), String> {
    let cfg = match config {
        Some(p) => IsolatorConfig::from_file(p).map_err(|e| e.to_string())?,
        None => IsolatorConfig::paper(),
    };
    let model = Model::new(&cfg).map_err(|e| e.to_string())?;
    let f0 = cfg.excitation.frequency;
    let a = cfg.excitation.amplitude;
    let force = Vector6::from_fn(|k, _| C64::new(a[k], 0.0));
    let r = model.solve(f0, &force).map_err(|e| e.to_string())?;

    let dir = out.join("fmu-unpacked");
    let _ = std::fs::remove_dir_all(&dir);
    let fmu = Fmu::load(fmu_path, &dir)?;
    let inst = fmu
        .instantiate("demo")
        .map_err(|log| format!("fmi2Instantiate failed: {log:?}"))?;
    let mut starts: Vec<(String, f64)> = vec![("excitation.frequency".into(), f0)];
    for k in 0..6 {
        starts.push((format!("excitation.{}", WRENCH[k]), a[k]));
    }
    let pairs: Vec<(&str, f64)> = starts.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    if inst.set_real(&pairs) != OK || inst.set_boolean(&[("excitation.startSteady", true)]) != OK {
        return Err(format!("setting the excitation failed: {:?}", inst.take_log()));
    }
    inst.initialize(0.0);

    let mut names: Vec<String> = TWIST.iter().map(|s| format!("source.{s}")).collect();
    names.extend((1..=6).map(|i| format!("limb[{i}].f")));
    names.extend((1..=6).map(|i| format!("joint[{i}].v")));
    names.extend((1..=6).map(|i| format!("joint[{i}].F")));
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut amps: Vec<C64> = Vec::new();
    for x in [r.source_velocity, r.axial_force, r.joint_velocity, r.joint_force] {
        amps.extend(x.iter().copied());
    }
    let scale: Vec<f64> = (0..4)
        .map(|g| amps[6 * g..6 * g + 6].iter().map(|z| z.norm()).fold(0.0, f64::max))
        .collect();

    // ten periods at 64 steps per period
    let steps_per_period = 64;
    let h = 1.0 / (f0 * steps_per_period as f64);
    let mut csv = String::from("time [s]");
    for n in &names {
        let _ = write!(csv, ",{n} (FMU),{n} (mobility model)");
    }
    csv.push('\n');
    let mut worst: f64 = 0.0;
    let mut t = 0.0;
    let total = 10 * steps_per_period;
    let mut last = Vec::new();
    for k in 0..=total {
        if k > 0 {
            if inst.do_step(t, h) != OK {
                return Err(format!("fmi2DoStep failed: {:?}", inst.take_log()));
            }
            t = k as f64 * h;
        }
        let y = inst.get_real(&refs);
        let rot = C64::from_polar(1.0, 2.0 * PI * f0 * t);
        let _ = write!(csv, "{t:e}");
        for (n, (yv, amp)) in y.iter().zip(&amps).enumerate() {
            let m = (amp * rot).re;
            worst = worst.max((yv - m).abs() / scale[n / 6]);
            let _ = write!(csv, ",{yv:e},{m:e}");
        }
        csv.push('\n');
        last = y;
    }
    let rot = C64::from_polar(1.0, 2.0 * PI * f0 * t);
    println!(
        "{} at {f0} Hz, F_S = {a:?}, steady start; values at t = {t:.6} s (10 periods, {steps_per_period} steps per period):\n",
        cfg.name
    );
    println!(
        "  {:<12} {:>16} {:>16} {:>10}",
        "output", "FMU", "mobility model", "rel. diff"
    );
    for (n, (yv, amp)) in names.iter().zip(last.iter().zip(&amps)) {
        let m = (amp * rot).re;
        let g = names.iter().position(|x| x == n).unwrap_or(0) / 6;
        println!(
            "  {:<12} {:>16.9e} {:>16.9e} {:>10.1e}",
            n,
            yv,
            m,
            (yv - m).abs() / scale[g]
        );
    }
    let e = inst.get_real(&["energy.in", "energy.out", "energy.diss"]);
    println!(
        "\n  {:<12} {:>16} {:>16} {:>10}",
        "energy", "FMU [J]", "P × t [J]", "rel. diff"
    );
    for (name, got, p) in [
        ("energy.in", e[0], r.power_in),
        ("energy.out", e[1], r.power_out),
        ("energy.diss", e[2], r.power_dissipated),
    ] {
        println!(
            "  {:<12} {:>16.9e} {:>16.9e} {:>10.1e}",
            name,
            got,
            p * t,
            (got - p * t).abs() / (p * t)
        );
    }
    println!(
        "\nlargest difference over all {} communication points and 24 outputs: {worst:.2e} of the amplitude ({})",
        total + 1,
        if worst <= 1e-6 { "within 1e-6" } else { "EXCEEDS 1e-6" }
    );
    std::fs::write(out.join("fmu-vs-mobility.csv"), csv).map_err(|e| e.to_string())?;
    if worst > 1e-6 {
        return Err("the FMU and the mobility model disagree".into());
    }
    Ok(())
}

//! The `isolator` command as a user runs it: JSON parsed back, CSV and SVG
//! outputs checked, errors with field, line and a non-zero exit, nothing
//! written half.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the command; whatever a test expects of it, it exits 0 (done) or 2
/// (refused, with its message), never by a panic (101) or a signal.
fn isolator(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_isolator"))
        .args(args)
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        matches!(out.status.code(), Some(0 | 2)) && !err.contains("panicked"),
        "{args:?}: {:?}: {err}",
        out.status
    );
    out
}

/// [`isolator`] for a command that must succeed.
fn ok(args: &[&str]) -> Output {
    let out = isolator(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A fresh folder for one test's files, removed when the test ends (passed
/// or failed).
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("isolator-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

fn c(v: &serde_json::Value) -> (f64, f64) {
    let a = v.as_array().expect("[re, im]");
    assert_eq!(a.len(), 2, "complex numbers are [re, im]");
    (a[0].as_f64().unwrap(), a[1].as_f64().unwrap())
}

#[test]
fn case_json_is_exactly_the_documented_object_and_balances_power() {
    let out = isolator(&["case", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "axial_force",
            "frequency_hz",
            "joint_force",
            "joint_velocity",
            "power_dissipated",
            "power_in",
            "power_out",
            "source_velocity",
            "transmissibility"
        ]
    );
    assert_eq!(v["frequency_hz"].as_f64(), Some(120.0));
    for k in ["axial_force", "source_velocity", "joint_velocity", "joint_force"] {
        assert_eq!(v[k].as_array().unwrap().len(), 6, "{k}");
    }
    // P_in = ½ Re(F_Sᴴ v_S) from the printed numbers, F_S = [1,0,1,0,1,0]
    let vs: Vec<(f64, f64)> = v["source_velocity"].as_array().unwrap().iter().map(c).collect();
    let p_in = 0.5 * (vs[0].0 + vs[2].0 + vs[4].0);
    let printed = v["power_in"].as_f64().unwrap();
    assert!((p_in - printed).abs() < 1e-12 * printed.abs(), "{p_in} vs {printed}");
    // P_out = ½ Re(F_Cᴴ v_C)
    let fc: Vec<(f64, f64)> = v["joint_force"].as_array().unwrap().iter().map(c).collect();
    let vc: Vec<(f64, f64)> = v["joint_velocity"].as_array().unwrap().iter().map(c).collect();
    let p_out: f64 = 0.5 * fc.iter().zip(&vc).map(|(f, v)| f.0 * v.0 + f.1 * v.1).sum::<f64>();
    let printed_out = v["power_out"].as_f64().unwrap();
    assert!((p_out - printed_out).abs() < 1e-12 * printed_out.abs());
    let p_diss = v["power_dissipated"].as_f64().unwrap();
    assert!((printed - printed_out - p_diss).abs() < 1e-9 * printed);
    assert!((v["transmissibility"].as_f64().unwrap() - printed_out / printed).abs() < 1e-15);
}

#[test]
fn case_options_override_frequency_and_force() {
    let out = isolator(&["case", "--json", "--freq", "60", "--force", "0,0,2,0,0,0"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frequency_hz"].as_f64(), Some(60.0));
    // linear: twice the force of a unit vertical case gives four times the power
    let unit = ok(&["case", "--json", "--freq", "60", "--force", "0,0,1,0,0,0"]);
    let u: serde_json::Value = serde_json::from_slice(&unit.stdout).unwrap();
    let ratio = v["power_in"].as_f64().unwrap() / u["power_in"].as_f64().unwrap();
    assert!((ratio - 4.0).abs() < 1e-12, "{ratio}");
}

#[test]
fn table_output_names_quantities_and_units() {
    let out = ok(&["case"]);
    let s = String::from_utf8(out.stdout).unwrap();
    for w in ["P_in", "P_out", "P_diss", "T_P", "dB", "axial force f [N]", "m/s"] {
        assert!(s.contains(w), "{w} missing from\n{s}");
    }
}

#[test]
fn bad_inputs_exit_non_zero_with_field_and_line() {
    let d = scratch("bad");
    let preset = String::from_utf8(ok(&["preset"]).stdout).unwrap();
    let bad = preset.replace("thickness = 0.003", "thickness = -0.003");
    let line = bad.lines().position(|l| l.starts_with("thickness")).unwrap() + 1;
    let f = d.join("bad.toml");
    std::fs::write(&f, &bad).unwrap();
    let out = isolator(&["case", "--config", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains(&format!("bad.toml:{line}: foundation.thickness: must be > 0")),
        "{err}"
    );
    for (args, word) in [
        (vec!["case", "--freq", "-1"], "--freq"),
        (vec!["case", "--freq", "0"], "--freq"),
        (vec!["case", "--force", "1,2,3"], "--force"),
        (vec!["case", "--force", "1,2,3,4,5,x"], "--force"),
        (vec!["static", "--wrench", "1,2,3,4,5,inf"], "--wrench"),
    ] {
        let out = isolator(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(word), "{args:?}");
    }
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|x| if x.is_empty() { f64::NAN } else { x.parse().unwrap() })
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn sweep_writes_a_consistent_csv_and_threads_do_not_change_it() {
    let d = scratch("sweep");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    let svg = d.join("t.svg");
    let sweep = |threads: &str, csv: &Path, plot: Option<&Path>| {
        let mut args = vec![
            "sweep",
            "--from",
            "1",
            "--to",
            "150",
            "--points",
            "300",
            "--log",
            "--threads",
            threads,
        ];
        args.extend(["--csv", csv.to_str().unwrap()]);
        if let Some(p) = plot {
            args.extend(["--plot", p.to_str().unwrap()]);
        }
        let out = isolator(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    sweep("1", &a, Some(&svg));
    sweep("2", &b, None);
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same bytes on 1 and 2 threads"
    );
    let (header, rows) = read_csv(&a);
    // 24 magnitudes, 18 phases, 6 transmitted-wrench moduli, T_F of the
    // paper's three excited directions (Fx, Fz, My)
    assert_eq!(header.len(), 24 + 18 + 6 + 3, "{header:?}");
    assert_eq!(header[0], "frequency [Hz]");
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    let tf: Vec<usize> = ["Fx", "Fz", "My"]
        .iter()
        .map(|k| col(&format!("T_F {k} [1]")))
        .collect();
    let wc: Vec<usize> = ["Fx", "Fz", "My"]
        .iter()
        .zip(["N", "N", "N m"])
        .map(|(k, u)| col(&format!("|W_C {k}| [{u}]")))
        .collect();
    assert!(
        header.iter().all(|h| h.contains('[')),
        "every column names its unit: {header:?}"
    );
    assert_eq!(rows.len(), 300);
    assert_eq!(rows[0][0], 1.0);
    assert_eq!(rows[299][0], 150.0);
    for r in &rows {
        assert!((r[1] - r[2] - r[3]).abs() < 1e-9 * r[1], "power balance at {} Hz", r[0]);
        assert!((r[4] - r[2] / r[1]).abs() < 1e-12 * r[4]);
        assert!((r[5] - 10.0 * r[4].log10()).abs() < 1e-9);
        // the paper's amplitudes are 1 N and 1 N m: T_F is |W_C| itself
        for (&t, &w) in tf.iter().zip(&wc) {
            assert!((r[t] - r[w]).abs() <= 1e-15 * r[w], "T_F at {} Hz", r[0]);
        }
        for i in 0..6 {
            for (m, a) in [(6, 24), (12, 30), (18, 36)] {
                assert!(
                    r[a + i].abs() <= 180.0 && r[m + i] > 0.0,
                    "phase of column {} at {} Hz",
                    a + i,
                    r[0]
                );
            }
        }
    }
    // at 1 Hz, near the mount's own modes, the wrench passes (T_F ≥ 1);
    // at 150 Hz, far above them, the mount isolates (the model crate's
    // tests check the static limit T_F → 1)
    let (lo, hi) = (&rows[0], &rows[299]);
    for &t in &tf {
        assert!(
            hi[t] < 0.1 * lo[t],
            "T_F falls from 1 to 150 Hz: {} -> {}",
            lo[t],
            hi[t]
        );
    }
    well_formed_svg(&svg, &["T_P"]);
}

#[test]
fn a_failing_sweep_writes_nothing() {
    let d = scratch("fail");
    let f = d.join("out.csv");
    let out = isolator(&["sweep", "--from", "10", "--to", "5", "--csv", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!f.exists());
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "no temporary left behind");
}

fn well_formed_svg(p: &Path, words: &[&str]) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut elements = 0;
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Eof) => break,
            Ok(quick_xml::events::Event::Start(_) | quick_xml::events::Event::Empty(_)) => elements += 1,
            Ok(_) => {}
            Err(e) => panic!("{}: not well-formed XML: {e}", p.display()),
        }
    }
    assert!(elements > 20, "{}: only {elements} elements", p.display());
    for w in words {
        assert!(text.contains(w), "{} lacks {w}", p.display());
    }
}

#[test]
fn plot_writes_the_papers_figures() {
    let d = scratch("plot");
    let out = isolator(&["plot", "--points", "200", "--log", "--out-dir", d.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    well_formed_svg(&d.join("transmissibility.svg"), &["T_P [dB]", "frequency [Hz]"]);
    well_formed_svg(&d.join("power.svg"), &["P_in", "P_out", "P_diss"]);
    well_formed_svg(
        &d.join("joint-velocity-locus.svg"),
        &["A1", "A6", "Re [m/s]", "Im [m/s]", "120 Hz"],
    );
    well_formed_svg(&d.join("joint-force-locus.svg"), &["A1", "Re [N]"]);
    well_formed_svg(&d.join("axial-force-locus.svg"), &["limb 1", "limb 6"]);
    // the excitation marked on T_P, its note with units; no tick like 6.9e-18
    well_formed_svg(
        &d.join("transmissibility.svg"),
        &["excitation 120 Hz: Fx 1 N", "My 1 N m", "<circle"],
    );
    for f in [
        "joint-force-locus.svg",
        "axial-force-locus.svg",
        "joint-velocity-locus.svg",
    ] {
        let text = std::fs::read_to_string(d.join(f)).unwrap();
        // one panel per joint or limb, each clipped to its own plot
        assert_eq!(text.matches("<clipPath").count(), 6, "{f}");
        assert!(
            !text.contains("e-17") && !text.contains("e-18"),
            "{f}: a tick next to 0"
        );
    }
    // P_diss lies on P_in: dashed, both visible
    assert!(
        std::fs::read_to_string(d.join("power.svg"))
            .unwrap()
            .contains("stroke-dasharray")
    );
    // the geometry: every joint and limb named, both views, the axes
    let mut words: Vec<String> = (1..=6).map(|i| format!(">A{i}<")).collect();
    words.extend((1..=3).map(|j| format!(">B{j}<")));
    words.extend((1..=6).map(|i| format!(">{i}</text>")));
    words.extend(["top view", "side view", ">x<", ">y<", ">z<"].map(String::from));
    let refs: Vec<&str> = words.iter().map(String::as_str).collect();
    well_formed_svg(&d.join("geometry.svg"), &refs);
    let g = d.join("geometry-only");
    let out = isolator(&["plot", "--geometry", "--out-dir", g.to_str().unwrap()]);
    assert!(out.status.success());
    assert_eq!(
        std::fs::read_dir(&g).unwrap().count(),
        1,
        "--geometry writes only geometry.svg"
    );
}

#[test]
fn static_and_modes_report_the_papers_numbers() {
    let s = String::from_utf8(ok(&["static", "--wrench", "0,0,100,0,0,0"]).stdout).unwrap();
    assert!(s.contains("G condition number"), "{s}");
    assert!(s.contains("f under wrench"), "{s}");
    let m = String::from_utf8(ok(&["modes"]).stdout).unwrap();
    // Leissa's first clamped-plate eigenvalue and the 84-state coupled system
    assert!(m.contains("10.2158"), "{m}");
    assert!(m.contains("84 first-order states"), "{m}");
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["case", "static", "modes", "sweep", "plot", "preset"] {
        let out = isolator(&[sub, "--help"]);
        assert!(out.status.success(), "{sub} --help");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"), "{sub}");
    }
}

#[test]
fn virtual_test_then_experiment_reproduce_the_model() {
    let d = scratch("lab");
    let rec = d.join("rec");
    let out = isolator(&[
        "virtual-test",
        "--out-dir",
        rec.to_str().unwrap(),
        "--directions",
        "z,ry",
        "--duration",
        "60",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["z.csv", "ry.csv", "experiment.toml"] {
        assert!(rec.join(f).exists(), "{f}");
    }
    let res = d.join("res");
    let out = isolator(&[
        "experiment",
        rec.join("experiment.toml").to_str().unwrap(),
        "--out-dir",
        res.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(table.contains("bins with coherence ≥ 0.9"), "{table}");
    for f in [
        "z-spectra.csv",
        "ry-power.svg",
        "ry-transmissibility.svg",
        "combined-transmissibility.svg",
    ] {
        assert!(res.join(f).exists(), "{f}");
    }
    well_formed_svg(&res.join("combined-power.svg"), &["P_in measured", "P_out model"]);
    // the CSV: where the coherence of T_P is ≥ 0.9, measured and model T_P within 1 dB
    let (header, rows) = read_csv(&res.join("z-spectra.csv"));
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.starts_with(name))
            .unwrap_or_else(|| panic!("{name}"))
    };
    let (tm, tmod, coh) = (col("T_P measured [dB]"), col("T_P model [dB]"), col("coherence T_P"));
    let good: Vec<&Vec<f64>> = rows.iter().filter(|r| r[coh] >= 0.9).collect();
    assert!(good.len() * 2 > rows.len(), "{} of {} bins", good.len(), rows.len());
    for r in good {
        assert!(
            (r[tm] - r[tmod]).abs() < 1.0,
            "{} Hz: {} vs {} dB",
            r[0],
            r[tm],
            r[tmod]
        );
    }
}

#[test]
fn experiment_errors_name_the_file_and_line() {
    let d = scratch("labbad");
    let desc = d.join("e.toml");
    std::fs::write(&desc, "[[test]]\ndirection = \"x\"\nfile = \"missing.csv\"\n").unwrap();
    let out = isolator(&[
        "experiment",
        desc.to_str().unwrap(),
        "--out-dir",
        d.join("o").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("missing.csv") && err.contains("cannot read"), "{err}");
    std::fs::write(d.join("x.csv"), "time [s],F [N]\n0,1\n0.1,nan\n").unwrap();
    std::fs::write(&desc, "[[test]]\ndirection = \"x\"\nfile = \"x.csv\"\n").unwrap();
    let out = isolator(&[
        "experiment",
        desc.to_str().unwrap(),
        "--out-dir",
        d.join("o").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("x.csv:3: channel F: must be finite"), "{err}");
    assert!(!d.join("o").exists(), "nothing written");
    // a type error names its key and line, as in an isolator description
    std::fs::write(
        &desc,
        "[welch]\nsegment = \"4\"\n\n[[test]]\ndirection = \"x\"\nfile = \"x.csv\"\n",
    )
    .unwrap();
    let out = isolator(&[
        "experiment",
        desc.to_str().unwrap(),
        "--out-dir",
        d.join("o").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("e.toml:2: welch.segment: expected a number"), "{err}");
}

#[test]
fn the_shipped_example_experiment_runs() {
    let d = scratch("example");
    let desc = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/hammer-test/experiment.toml");
    let out = isolator(&[
        "experiment",
        desc.to_str().unwrap(),
        "--out-dir",
        d.to_str().unwrap(),
        "--from",
        "2",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(d.join("z-spectra.csv").exists());
    // it is long enough to give confident bins, which agree with the model
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let row = text
        .lines()
        .find(|l| l.trim_start().starts_with("z "))
        .expect("a row for z");
    let cols: Vec<&str> = row.split_whitespace().collect();
    let confident: usize = cols[2].parse().unwrap_or(0);
    assert!(confident >= 5, "{text}");
    // a record too short for any confident bin says so instead of zeros
    let short = d.join("short");
    std::fs::create_dir_all(&short).unwrap();
    let csv = std::fs::read_to_string(desc.with_file_name("z.csv")).unwrap();
    // the old example: 2 s in 0.5 s segments
    let head: Vec<&str> = csv.lines().take(2 + 800).collect();
    std::fs::write(short.join("z.csv"), head.join("\n")).unwrap();
    let spec = std::fs::read_to_string(&desc)
        .unwrap()
        .replace("segment = 4.0", "segment = 0.5");
    std::fs::write(short.join("experiment.toml"), spec).unwrap();
    let out = isolator(&[
        "experiment",
        short.join("experiment.toml").to_str().unwrap(),
        "--out-dir",
        short.join("o").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        text.contains("no bin reaches coherence 0.9") && text.contains("record longer") && !text.contains("0.000 dB"),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn limits_and_write_errors_are_reported_not_suffered() {
    // a sweep too large to hold is refused, naming the option
    let d = scratch("limits");
    let csv = d.join("never.csv");
    let out = isolator(&[
        "sweep",
        "--from",
        "1",
        "--to",
        "100",
        "--points",
        "1000000000",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--points") && err.contains("at most"), "{err}");
    assert!(!csv.exists());
    // results that overflow are an error naming the input, never null
    let out = isolator(&["case", "--json", "--force", "1e308,0,1e308,0,0,0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--force") && err.contains("overflow"), "{err}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("null"));
    // a config that never ends is refused promptly
    #[cfg(unix)]
    {
        let out = isolator(&["case", "--config", "/dev/zero"]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("/dev/zero") && err.contains("NUL byte at byte 0"), "{err}");
    }
    // an encoding error names its position
    let d = scratch("utf8");
    let f = d.join("latin1.toml");
    std::fs::write(&f, b"name = \"ok\"\nnote = \"na\xefve\"\n").unwrap();
    let out = isolator(&["case", "--config", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("latin1.toml") && err.contains("line 2, column 11"),
        "{err}"
    );
    // a full device: the CSV is not silently lost
    #[cfg(target_os = "linux")]
    {
        let out = isolator(&[
            "sweep",
            "--from",
            "1",
            "--to",
            "10",
            "--points",
            "50",
            "--csv",
            "/dev/full",
        ]);
        assert_ne!(out.status.code(), Some(0), "writing to /dev/full must fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("cannot write"), "{err}");
        assert!(
            std::fs::metadata("/dev/full").is_ok_and(|m| !m.is_file()),
            "/dev/full was replaced"
        );
    }
}

#[cfg(unix)]
#[test]
fn a_reader_that_stops_early_ends_the_command_quietly() {
    use std::process::{Command, Stdio};
    for args in [vec!["preset"], vec!["case"], vec!["case", "--json"]] {
        // the reader is gone before the command writes (as `… | head -0`)
        let mut child = Command::new(env!("CARGO_BIN_EXE_isolator"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let result = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&result.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn the_exported_state_space_model_has_the_mobility_models_frequency_response() {
    use nalgebra::{Complex, DMatrix, DVector};
    let dir = scratch("statespace");
    let path = dir.join("isolator.json");
    let out = isolator(&["statespace", "--out", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ss: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mat = |k: &str| -> DMatrix<f64> {
        let rows: Vec<Vec<f64>> = serde_json::from_value(ss[k].clone()).unwrap();
        DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
    };
    let (a, b, cm, d) = (mat("A"), mat("B"), mat("C"), mat("D"));
    let names = |k: &str| ss[k].as_array().unwrap().len();
    assert_eq!(
        (names("states"), names("inputs"), names("outputs")),
        (a.nrows(), b.ncols(), cm.nrows())
    );
    assert_eq!(
        (a.ncols(), b.nrows(), cm.ncols(), d.shape()),
        (a.nrows(), a.nrows(), a.nrows(), (24, 12))
    );
    // y(jω) = C (jωI − A)⁻¹ B u + D u at the case's frequency and wrench
    let case: serde_json::Value = serde_json::from_slice(&ok(&["case", "--json"]).stdout).unwrap();
    let omega = 2.0 * std::f64::consts::PI * case["frequency_hz"].as_f64().unwrap();
    let n = a.nrows();
    let mut sys = a.map(|x| Complex::new(-x, 0.0));
    for i in 0..n {
        sys[(i, i)] += Complex::new(0.0, omega);
    }
    let wrench = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
    let u = DVector::from_fn(12, |k, _| Complex::new(if k < 6 { wrench[k] } else { 0.0 }, 0.0));
    let x = sys.lu().solve(&(b.map(|v| Complex::new(v, 0.0)) * &u)).unwrap();
    let y = cm.map(|v| Complex::new(v, 0.0)) * x + d.map(|v| Complex::new(v, 0.0)) * &u;
    for (g, key) in ["source_velocity", "axial_force", "joint_velocity", "joint_force"]
        .iter()
        .enumerate()
    {
        let want: Vec<(f64, f64)> = case[key].as_array().unwrap().iter().map(c).collect();
        let scale = want.iter().map(|(re, im)| re.hypot(*im)).fold(0.0, f64::max);
        for (i, (re, im)) in want.iter().enumerate() {
            let got = y[6 * g + i];
            let err = (got.re - re).hypot(got.im - im) / scale;
            assert!(err < 1e-9, "{key}[{i}]: {got} vs {re}+{im}j ({err:e})");
        }
    }
}

#[test]
fn paper_cuts_name_the_key_in_a_users_words() {
    let dir = scratch("cuts");
    let preset = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../presets/paper.toml")).unwrap();
    let line = preset.lines().position(|l| l.starts_with("radius = 0.32")).unwrap() + 1;
    for (bad, words) in [
        (
            "radius = \"0.32\"",
            vec!["foundation.radius", "expected a number", "string \"0.32\""],
        ),
        ("radius = 0.3.2", vec!["foundation.radius", "`0.3.2` is not valid TOML"]),
    ] {
        let path = dir.join("bad.toml");
        std::fs::write(&path, preset.replace("radius = 0.32", bad)).unwrap();
        let out = isolator(&["case", "--config", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{bad}");
        assert!(err.contains(&format!("bad.toml:{line}:")), "{bad}: the line: {err}");
        for w in words {
            assert!(err.contains(w), "{bad}: {w:?} in {err}");
        }
        assert!(!err.contains("f64"), "Rust words: {err}");
    }
    let out = isolator(&["modes", "--count", "0"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--count"));
    let out = isolator(&["preset", "--config", "whatever.toml"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("reads no config"));
    let out = isolator(&["static"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("c = (0, 0, -0.459) m"), "{text}");
}

#[test]
fn modes_json_names_every_coupled_mode_and_its_energy_shares_sum_to_one() {
    let out = isolator(&["modes", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let d: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(d["plate_modes"].as_array().unwrap().len(), 30);
    let coupled = d["coupled"].as_array().unwrap();
    assert_eq!(coupled.len(), 42, "84 first-order states, 42 pole pairs");
    let mut last = 0.0;
    for m in coupled {
        let f = m["frequency_hz"].as_f64().unwrap();
        assert!(f >= last, "sorted by frequency");
        last = f;
        let src: f64 = m["source_share"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .sum();
        let sum = src + m["plate_share"].as_f64().unwrap() + m["joint_share"].as_f64().unwrap();
        assert!((sum - 1.0).abs() < 1e-9, "{f} Hz: {sum}");
        let name = m["name"].as_str().unwrap();
        assert!(
            name.starts_with("source ") || name.starts_with("plate (") || name.starts_with("joint masses on plate ("),
            "{f} Hz: {name}"
        );
    }
    assert_eq!(coupled[0]["name"], "source sway along x", "the 0.145 Hz mode");
    // the paper's model is stable; with the preload's geometric stiffness
    // four poles grow (the four negative stiffnesses of isolator static),
    // and read as N/mm none does
    assert!(coupled.iter().all(|m| m["stable"] == true));
    assert_eq!(d["preload"]["in_model"], false);
    assert_eq!(d["preload"]["growing_poles"], 4, "{}", d["preload"]);
    let stiff = d_scaled_stiffness(1000.0);
    let out = isolator(&["modes", "--json", "--config", stiff.path.to_str().unwrap()]);
    let e: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(e["preload"]["stable"], true, "{}", e["preload"]);
}

#[test]
fn static_json_tells_the_static_state_and_the_preset_is_warned_about() {
    let out = isolator(&["static", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let d: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = |k: &str| -> Vec<f64> { d[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    let (f, len, strain, w, defl) = (
        v("axial_force"),
        v("limb_length"),
        v("limb_strain"),
        v("weight"),
        v("source_deflection"),
    );
    let k: Vec<Vec<f64>> = serde_json::from_value(d["stiffness"].clone()).unwrap();
    let ks = [3000.0, 1500.0, 1500.0, 1000.0, 1000.0, 1000.0]; // the preset's limbs
    for i in 0..6 {
        // strain = f / (k L): Hooke's law per limb
        assert!((strain[i] - f[i] / (ks[i] * len[i])).abs() < 1e-12, "limb {i}");
        for j in 0..6 {
            assert!(
                (k[i][j] - k[j][i]).abs() <= 1e-9 * k[i][i].abs().max(k[j][j].abs()),
                "K symmetric"
            );
        }
        // K d = W: the deflection is the static solution
        let kd: f64 = (0..6).map(|j| k[i][j] * defl[j]).sum();
        assert!((kd - w[i]).abs() <= 1e-9 * w[2], "(K d)[{i}] = {kd} vs W = {}", w[i]);
    }
    assert!((w[2] - d["mass"].as_f64().unwrap() * 9.80665).abs() < 1e-9);
    // the preset as printed strains limb 6 by 37 %: said, once, where it matters
    let worst = strain.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!((0.36..0.38).contains(&worst), "{worst}");
    let case = isolator(&["case"]);
    let err = String::from_utf8_lossy(&case.stderr);
    assert_eq!(
        err.matches("warning: under the source's weight limb 6 is shortened by 37 %")
            .count(),
        1,
        "{err}"
    );
    let text = String::from_utf8_lossy(&ok(&["static"]).stdout).to_string();
    assert!(
        text.contains("limb strain under the weight") && text.contains("-37.0 %"),
        "{text}"
    );
    // with the preload's geometric stiffness four of the six stiffnesses at
    // c are negative: unstable, said in the JSON, by static and once by case
    assert_eq!(d["stable"], false);
    let ev = v("preload_eigenvalues");
    assert_eq!(ev.iter().filter(|&&x| x < 0.0).count(), 4, "{ev:?}");
    let kg: Vec<Vec<f64>> = serde_json::from_value(d["preload_stiffness"].clone()).unwrap();
    // the eigenvalues are those of K + K_g: their sum is its trace
    let trace: f64 = (0..6).map(|i| k[i][i] + kg[i][i]).sum();
    assert!(
        (ev.iter().sum::<f64>() - trace).abs() < 1e-9 * trace.abs().max(1.0),
        "trace"
    );
    assert!(text.contains("UNSTABLE"), "{text}");
    assert_eq!(err.matches("the mount is unstable").count(), 1, "{err}");
    // read as N/mm the same mount is stable
    let stiff = d_scaled_stiffness(1000.0);
    let out = isolator(&["static", "--json", "--config", stiff.path.to_str().unwrap()]);
    let d: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(d["stable"], true, "{d}");
}

/// The paper preset with its limb stiffnesses (and dampings) scaled.
struct ScaledPreset {
    path: PathBuf,
    _dir: Scratch,
}

fn d_scaled_stiffness(factor: f64) -> ScaledPreset {
    let dir = scratch(&format!("scaled{factor}"));
    let preset = String::from_utf8(ok(&["preset"]).stdout).unwrap();
    let scaled: String = preset
        .lines()
        .map(|l| {
            for key in ["stiffness = [", "damping = ["] {
                if let Some(rest) = l.strip_prefix(key) {
                    let inner = rest.split(']').next().unwrap();
                    let v: Vec<String> = inner
                        .split(',')
                        .map(|x| format!("{:?}", x.trim().parse::<f64>().unwrap() * factor))
                        .collect();
                    return format!("{key}{}]", v.join(", "));
                }
            }
            l.to_string()
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join("scaled.toml");
    std::fs::write(&path, scaled).unwrap();
    ScaledPreset { path, _dir: dir }
}

#[test]
fn a_tabulated_foundation_names_its_file_sets_the_sweep_band_and_a_lossless_one_has_no_db() {
    let dir = scratch("tab");
    // a lossless foundation: 10 kg at each joint, Y = 1/(jωm), 10–200 Hz
    let mut rows = String::new();
    for f in [10.0f64, 50.0, 120.0, 200.0] {
        let w = 2.0 * std::f64::consts::PI * f;
        rows.push_str(&format!("{f}"));
        for i in 0..6 {
            for j in 0..6 {
                let im = if i == j { -1.0 / (w * 10.0) } else { 0.0 };
                rows.push_str(&format!(",0,{im}"));
            }
        }
        rows.push('\n');
    }
    std::fs::write(dir.join("mass.csv"), rows).unwrap();
    let preset = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../presets/paper.toml")).unwrap();
    let (a, b) = (
        preset.find("[foundation]").unwrap(),
        preset.find("[excitation]").unwrap(),
    );
    let cfg = format!(
        "{}[foundation]\nkind = \"tabulated\"\nfile = \"mass.csv\"\njoint_masses = \"none\"\n\n{}",
        &preset[..a],
        &preset[b..]
    );
    let path = dir.join("tab.toml");
    std::fs::write(&path, cfg).unwrap();
    let p = path.to_str().unwrap();
    let out = isolator(&["case", "--config", p]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("no dB") && !text.contains("NaN"),
        "{text}"
    );
    let out = isolator(&["case", "--config", p, "--freq", "300"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("[10, 200] Hz") && err.contains("mass.csv"),
        "{err}"
    );
    let csv = dir.join("s.csv");
    let out = isolator(&["sweep", "--config", p, "--points", "20", "--csv", csv.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "the default band fits the table: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("10–200 Hz"));
    // nor in the CSV: T_P [dB] is empty where T_P rounds to ≤ 0
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    let (header, rows) = read_csv(&csv);
    let db = header.iter().position(|h| h == "T_P [dB]").unwrap();
    for r in &rows {
        assert!(r[4] > 0.0 || r[db].is_nan(), "T_P {} gave a dB value {}", r[4], r[db]);
    }
}

/// `isolator frf` writes the four CSV/UFF pairs (their content is checked
/// against pyuff and the numpy reference in tests/python/check_frf.py) and
/// refuses a grid the UFF abscissa cannot hold, naming the option, writing
/// nothing.
#[test]
fn frf_writes_four_csv_uff_pairs_and_refuses_what_the_uff_cannot_hold() {
    let d = scratch("frf");
    let out_dir = d.join("out");
    let out = isolator(&["frf", "--points", "50", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for (set, n) in [("coupled", 144), ("source", 36), ("limbs", 6), ("foundation", 36)] {
        let (header, rows) = read_csv(&out_dir.join(format!("{set}.csv")));
        assert_eq!(header.len(), 1 + 2 * n, "{set}");
        assert_eq!(rows.len(), 50, "{set}");
        let uff = std::fs::read_to_string(out_dir.join(format!("{set}.uff"))).unwrap();
        assert_eq!(uff.matches("\n    58\n").count(), n, "{set}: one dataset 58 per FRF");
        assert!(
            uff.lines().all(|l| l.len() <= 80 && l.is_ascii()),
            "{set}: 80-column ASCII"
        );
    }
    let fresh = d.join("none");
    for (args, word) in [
        (vec!["--points", "30000"], "--points"),
        (
            vec!["--from", "100", "--to", "100.001", "--points", "1000"],
            "six significant digits",
        ),
        (vec!["--from", "0"], "--from"),
    ] {
        let mut all = vec!["frf", "--out", fresh.to_str().unwrap()];
        all.extend(args.iter());
        let out = isolator(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(word), "{args:?}: {err}");
    }
    assert!(!fresh.exists(), "nothing written on an error");
}

/// The two readings of Table 1 (docs/table1.md): `paper-n-per-mm` is the
/// paper preset with its stiffnesses × 1000 and nothing else changed; read
/// so, T_P is almost constant below 5 Hz as the paper says (within 2 dB;
/// as printed it rises by more than 8 dB), the static strain is small and
/// the mount is stable with its preload.
#[test]
fn the_n_per_mm_reading_is_flat_below_5_hz_small_strain_and_stable() {
    let d = scratch("readings");
    let mut paths = Vec::new();
    for name in ["paper", "paper-n-per-mm"] {
        let out = isolator(&["preset", name]);
        assert!(out.status.success(), "{name}");
        let p = d.join(format!("{name}.toml"));
        std::fs::write(&p, &out.stdout).unwrap();
        paths.push(p);
    }
    let a = isolator_model::IsolatorConfig::from_file(&paths[0]).unwrap();
    let b = isolator_model::IsolatorConfig::from_file(&paths[1]).unwrap();
    for i in 0..6 {
        assert_eq!(b.limbs[i].stiffness, 1000.0 * a.limbs[i].stiffness);
        assert_eq!(b.limbs[i].damping, a.limbs[i].damping);
    }
    let (mut a2, mut b2) = (a.clone(), b.clone());
    for l in a2.limbs.iter_mut().chain(b2.limbs.iter_mut()) {
        l.stiffness = 1.0;
    }
    a2.name = b2.name.clone();
    assert_eq!(a2, b2, "nothing else differs");
    let mut ranges = Vec::new();
    for p in &paths {
        let csv = d.join("s.csv");
        let out = isolator(&[
            "--config",
            p.to_str().unwrap(),
            "sweep",
            "--from",
            "0.5",
            "--to",
            "5",
            "--points",
            "200",
            "--log",
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert!(out.status.success());
        let (header, rows) = read_csv(&csv);
        let db = header.iter().position(|h| h == "T_P [dB]").unwrap();
        let (lo, hi) = rows
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), r| (l.min(r[db]), h.max(r[db])));
        ranges.push(hi - lo);
        let out = isolator(&["--config", p.to_str().unwrap(), "static", "--json"]);
        let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let strain = s["limb_strain"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().abs())
            .fold(0.0, f64::max);
        let stable = s["stable"].as_bool().unwrap();
        if p.ends_with("paper.toml") {
            assert!(strain > 0.3 && !stable, "as printed: {strain} {stable}");
        } else {
            assert!(strain < 1e-3 && stable, "N/mm: {strain} {stable}");
        }
    }
    assert!(
        ranges[0] > 8.0 && ranges[1] < 2.0,
        "T_P ranges below 5 Hz: {ranges:?} dB"
    );
}

/// `statespace --out F.mo`: a Modelica class named after the file around
/// Modelica.Blocks.Continuous.StateSpace, whose A, B, C, D read back to the
/// JSON export's numbers exactly; a file name that is no Modelica
/// identifier is refused, naming --out.
#[test]
fn statespace_as_modelica_holds_the_same_matrices() {
    let dir = scratch("modelica");
    let (json, mo) = (dir.join("ss.json"), dir.join("PaperIsolator.mo"));
    for p in [&json, &mo] {
        let out = isolator(&["statespace", "--out", p.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let text = std::fs::read_to_string(&mo).unwrap();
    assert!(text.starts_with("model PaperIsolator \"") && text.trim_end().ends_with("end PaperIsolator;"));
    assert!(text.contains("extends Modelica.Blocks.Interfaces.MIMO(final nin = 12, final nout = 24);"));
    assert!(text.contains("Modelica.Blocks.Continuous.StateSpace stateSpace(final A = A"));
    let n = j["states"].as_array().unwrap().len();
    assert_eq!(text.matches("\n  // x[").count(), n);
    for (name, rows) in [("A", n), ("B", n), ("C", 24), ("D", 24)] {
        let head = format!("parameter Real {name}[");
        let start = text.find(&head).unwrap_or_else(|| panic!("no {name}"));
        let body = &text[start..];
        let (open, close) = (body.find("= [").unwrap() + 3, body.find("];").unwrap());
        let parsed: Vec<Vec<f64>> = body[open..close]
            .split(';')
            .map(|r| r.split(',').map(|x| x.trim().parse::<f64>().unwrap()).collect())
            .collect();
        let want: Vec<Vec<f64>> = serde_json::from_value(j[name].clone()).unwrap();
        assert_eq!(parsed.len(), rows, "{name}");
        // to the last bit but one: serde_json's default float parser may
        // round the JSON's shortest digits one ulp away
        for (r, (a, b)) in parsed.iter().zip(&want).enumerate() {
            assert_eq!(a.len(), b.len(), "{name} row {r}");
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 2.0 * f64::EPSILON * y.abs(), "{name}[{r}]: {x} vs {y}");
            }
        }
    }
    let out = isolator(&["statespace", "--out", dir.join("my-isolator.mo").to_str().unwrap()]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--out"));
}

/// `isolator study`: a grid over one limb's damping and the plate's loss
/// factor writes its table (CSV and NumPy, one row per grid point), the
/// summary, the best design (which `--config` reads back, and whose T_P is
/// its row's) and the figures; bad arguments and bad studies exit non-zero
/// naming the option or key.
#[test]
fn study_writes_its_table_summary_best_design_and_figures() {
    let d = scratch("study");
    let study = d.join("s.toml");
    std::fs::write(
        &study,
        r#"
isolator = "paper"
frequencies = { from = 100.0, to = 140.0, points = 5 }
[[vary]]
path = "limbs.damping[0]"
low = 100
high = 900
points = 3
[[vary]]
path = "foundation.loss_factor"
low = 0.01
high = 0.03
points = 2
[[metric]]
name = "tp"
kind = "transmissibility-db"
[[metric]]
name = "strain"
kind = "max-strain"
[run]
method = "grid"
minimise = "tp"
"#,
    )
    .unwrap();
    let out = d.join("out");
    let o = isolator(&["study", study.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("variants.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "index,limbs.damping[0],foundation.loss_factor,tp,strain,feasible,reason"
    );
    assert_eq!(lines.len(), 7);
    let rows: Vec<Vec<f64>> = lines[1..]
        .iter()
        .map(|l| l.split(',').take(6).map(|c| c.parse().unwrap()).collect())
        .collect();
    // the grid's points, the last value fastest; every row feasible
    let grid: Vec<(f64, f64)> = rows.iter().map(|r| (r[1], r[2])).collect();
    assert_eq!(grid[0], (100.0, 0.01));
    assert_eq!(grid[1], (100.0, 0.03));
    assert_eq!(grid[5], (900.0, 0.03));
    assert!(rows.iter().all(|r| r[5] == 1.0));
    // the limbs' static strain does not depend on damping or the plate's loss
    assert!(rows.iter().all(|r| r[4] == rows[0][4]));
    let npy = std::fs::read(out.join("variants.npy")).unwrap();
    assert!(npy.starts_with(b"\x93NUMPY\x01\x00"));
    assert_eq!(
        npy.len() % 64,
        6 * 6 * 8 % 64,
        "a 64-byte aligned header, then 6 rows of 6 doubles"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["method"], "grid");
    assert_eq!(summary["evaluated"], 6);
    let tp: Vec<f64> = rows.iter().map(|r| r[3]).collect();
    let best = tp.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
    assert_eq!(summary["best"]["index"], best);
    assert_eq!(summary["metrics"]["tp"]["min"].as_f64().unwrap(), tp[best]);
    for f in ["histograms.svg", "sensitivity.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{f}");
    }
    // the best design reads back: its band mean of T_P over the grid is its row's
    let best_toml = out.join("best.toml");
    let mut sum = 0.0;
    for f in [100.0, 110.0, 120.0, 130.0, 140.0] {
        let o = isolator(&[
            "--config",
            best_toml.to_str().unwrap(),
            "case",
            "--freq",
            &f.to_string(),
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        sum += 10.0 * v["transmissibility"].as_f64().unwrap().log10();
    }
    assert!((sum / 5.0 - tp[best]).abs() < 1e-9, "{} vs {}", sum / 5.0, tp[best]);
    // bad arguments and a bad study
    let o = isolator(&[
        "study",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads: must be ≥ 1"));
    let o = isolator(&[
        "--config",
        "presets/paper.toml",
        "study",
        study.to_str().unwrap(),
        "--out",
        "x",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--config: a study names its isolator"));
    std::fs::write(
        &study,
        std::fs::read_to_string(&study)
            .unwrap()
            .replace("points = 2", "points = 2\nlog = 3"),
    )
    .unwrap();
    let o = isolator(&["study", study.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("s.toml:") && e.contains("log"), "{e}");
}

/// Ctrl-C during a study: the variants done are written (the summary says
/// it was interrupted and how many were evaluated, the table has those
/// rows) and the command exits non-zero.
#[cfg(unix)]
#[test]
fn an_interrupted_study_keeps_what_is_done() {
    let d = scratch("study-interrupted");
    let study = d.join("s.toml");
    std::fs::write(
        &study,
        r#"
isolator = "paper"
frequencies = { from = 1.0, to = 200.0, points = 2000 }
[[vary]]
path = "foundation.thickness"
low = 0.0029
high = 0.0031
[[metric]]
name = "tp"
kind = "transmissibility-db"
[run]
method = "monte-carlo"
samples = 1000000
"#,
    )
    .unwrap();
    let out = d.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_isolator"))
        .args(["study", study.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(3000));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("interrupted (Ctrl-C)"), "{e}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["interrupted"], true);
    let evaluated = summary["evaluated"].as_u64().unwrap();
    assert!(evaluated > 0 && evaluated < 1_000_000, "{evaluated}");
    let csv = std::fs::read_to_string(out.join("variants.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, evaluated + 1);
}

/// What the command was asked is honoured or refused, in every mode: a
/// full stdout is an error (exit 2, naming stdout), never a panic; the
/// static wrench reaches the JSON (and its bad values are refused there);
/// a one-frequency band of many points, a tone above the sampling's
/// Nyquist frequency, a noise that would overflow, an experiment band
/// without a frequency of its spectra and a pool of 10⁵ threads are
/// refused naming their option; a tabulated foundation or a recording
/// that never ends (/dev/zero) is refused where it stops being text, not
/// read until memory runs out.
#[test]
fn options_are_honoured_or_refused_in_every_mode() {
    let fails = |args: &[&str], name: &str| {
        let out = isolator(args);
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(name) && !err.contains("panicked"), "{args:?}: {err}");
        err
    };
    #[cfg(target_os = "linux")]
    for args in [
        &["case"][..],
        &["case", "--json"],
        &["static"],
        &["static", "--json"],
        &["modes"],
        &["preset", "paper"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_isolator"))
            .args(args)
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("stdout") && !err.contains("panicked"), "{args:?}: {err}");
    }
    // the wrench's axial forces in JSON: the weight given as the wrench is the
    // weight's solution, and a wrench twice as large gives twice the forces
    let json = |args: &[&str]| -> serde_json::Value {
        let out = isolator(args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let plain = json(&["static", "--json"]);
    assert!(plain.get("axial_force_under_wrench").is_none());
    let weight = plain["mass"].as_f64().unwrap() * 9.80665;
    let w = format!("0,0,{weight},0,0,0");
    let w2 = format!("0,0,{},0,0,0", 2.0 * weight);
    let one = json(&["static", "--json", "--wrench", &w]);
    let two = json(&["static", "--json", "--wrench", &w2]);
    let f0: Vec<f64> = serde_json::from_value(plain["axial_force"].clone()).unwrap();
    let f1: Vec<f64> = serde_json::from_value(one["axial_force_under_wrench"].clone()).unwrap();
    let f2: Vec<f64> = serde_json::from_value(two["axial_force_under_wrench"].clone()).unwrap();
    let scale = f0.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..6 {
        assert!((f1[i] - f0[i]).abs() <= 1e-9 * scale, "{f1:?} vs {f0:?}");
        assert!((f2[i] - 2.0 * f0[i]).abs() <= 1e-9 * scale, "{f2:?} vs {f0:?}");
    }
    // a zero wrench is refused naming it (T_P would be 0/0), not called an overflow
    let err = fails(&["case", "--force", "0,0,0,0,0,0"], "--force");
    assert!(
        err.contains("all six components are 0") && !err.contains("overflow"),
        "{err}"
    );
    // a foundation too thin for double precision is the foundation's fault, not the frequency's
    let preset = String::from_utf8(ok(&["preset"]).stdout).unwrap();
    let thin = preset
        .lines()
        .map(|l| {
            if l.starts_with("thickness") {
                "thickness = 1e-200".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let d0 = scratch("thin");
    std::fs::write(d0.join("thin.toml"), thin).unwrap();
    let err = fails(
        &["case", "--config", d0.join("thin.toml").to_str().unwrap()],
        "foundation: the foundation",
    );
    assert!(!err.contains("frequency:"), "{err}");
    fails(
        &[
            "plot",
            "--band-fraction",
            "1e-17",
            "--out-dir",
            d0.join("p").to_str().unwrap(),
        ],
        "--band-fraction",
    );
    fails(&["static", "--json", "--wrench", "nan,0,0,0,0,0"], "--wrench");
    fails(&["static", "--json", "--wrench", "1,2"], "--wrench");
    let d = scratch("refused");
    let csv = d.join("s.csv");
    let csv = csv.to_str().unwrap();
    fails(
        &["sweep", "--from", "10", "--to", "10", "--points", "5", "--csv", csv],
        "--points",
    );
    fails(
        &["sweep", "--points", "5", "--threads", "100000", "--csv", csv],
        "--threads",
    );
    assert!(!Path::new(csv).exists());
    let vt = d.join("vt");
    let vt = vt.to_str().unwrap();
    fails(
        &["virtual-test", "--tone", "1e9", "--duration", "1", "--out-dir", vt],
        "--tone",
    );
    fails(
        &["virtual-test", "--noise", "1e308", "--duration", "1", "--out-dir", vt],
        "--noise",
    );
    let desc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/hammer-test/experiment.toml");
    let out_dir = d.join("exp");
    let err = fails(
        &[
            "experiment",
            desc.to_str().unwrap(),
            "--out-dir",
            out_dir.to_str().unwrap(),
            "--from",
            "1e-300",
            "--to",
            "1e-299",
        ],
        "--from/--to",
    );
    assert!(err.contains("none of the spectra's frequencies"), "{err}");
    assert!(!out_dir.exists());
    #[cfg(unix)]
    {
        let preset =
            std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../presets/paper.toml")).unwrap();
        let (a, b) = (
            preset.find("[foundation]").unwrap(),
            preset.find("[excitation]").unwrap(),
        );
        let cfg = d.join("zero.toml");
        std::fs::write(
            &cfg,
            format!(
                "{}[foundation]\nkind = \"tabulated\"\nfile = \"/dev/zero\"\n\n{}",
                &preset[..a],
                &preset[b..]
            ),
        )
        .unwrap();
        let err = fails(&["case", "--config", cfg.to_str().unwrap()], "/dev/zero");
        assert!(err.contains("not a text file"), "{err}");
        let spec = std::fs::read_to_string(&desc).unwrap().replace("z.csv", "/dev/zero");
        let zero = d.join("zero-experiment.toml");
        std::fs::write(&zero, spec).unwrap();
        let err = fails(
            &[
                "experiment",
                zero.to_str().unwrap(),
                "--out-dir",
                out_dir.to_str().unwrap(),
            ],
            "/dev/zero",
        );
        assert!(err.contains("not a text file"), "{err}");
    }
}

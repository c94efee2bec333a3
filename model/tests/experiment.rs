//! docs/model.md §7: processing a virtual hammer test of the paper preset
//! recovers the model's power flow and transmissibility; noise shows in the
//! coherence; a pure tone gives the harmonic powers; bad recordings and
//! descriptions are refused with file, line and channel.

use isolator_model::experiment::*;
use isolator_model::rig::{RigOptions, virtual_test};
use isolator_model::{C64, IsolatorConfig, Model};
use nalgebra::Vector6;

fn paper() -> Model {
    Model::new(&IsolatorConfig::paper()).unwrap()
}

fn run(model: &Model, d: Direction, noise: f64, seed: u64) -> PowerSpectra {
    let o = RigOptions {
        duration: 120.0,
        noise,
        seed,
        ..Default::default()
    };
    let rec = virtual_test(model, d, &o).unwrap();
    process(
        model,
        &rec,
        "virtual",
        d,
        &Channels::default(),
        &Welch::default(),
        Some([1.0 / 6.0; 6]),
    )
    .unwrap()
}

/// (bins with coherence ≥ 0.9, all bins, worst |ΔT_P| dB, worst |ΔP_in|/P_in, mean |ΔT_P| dB over all bins)
fn score(sp: &PowerSpectra) -> (usize, usize, f64, f64, f64) {
    let tp = sp.transmissibility();
    let tm = sp.model_transmissibility();
    let (mut n, mut all, mut wdb, mut win, mut mean) = (0, 0, 0.0f64, 0.0f64, 0.0);
    for k in 0..sp.frequency.len() {
        let f = sp.frequency[k];
        if !(1.0..=150.0).contains(&f) {
            continue;
        }
        all += 1;
        // negative measured powers count as a 30 dB miss in the mean
        let e = if tp[k] > 0.0 {
            (10.0 * (tp[k] / tm[k]).log10()).abs().min(30.0)
        } else {
            30.0
        };
        mean += e;
        if sp.coherence[k] >= 0.9 {
            n += 1;
            wdb = wdb.max(e);
            win = win.max((sp.p_in[k] - sp.model_p_in[k]).abs() / sp.model_p_in[k]);
        }
    }
    (n, all, wdb, win, mean / all as f64)
}

#[test]
fn a_virtual_test_recovers_the_model_where_coherence_is_high() {
    let model = paper();
    let mut parts = Vec::new();
    for (k, d) in Direction::ALL.into_iter().enumerate() {
        let sp = run(&model, d, 0.0, 11 + k as u64);
        let (n, all, wdb, win, _) = score(&sp);
        assert!(n * 2 > all, "{}: only {n} of {all} bins have coherence ≥ 0.9", d.name());
        // an estimate from a finite record (Welch, Hann windows: bias and
        // variance, not round-off), hence a tolerance in dB
        assert!(wdb < 1.0, "{}: T_P off by {wdb} dB where coherence ≥ 0.9", d.name());
        assert!(win < 0.05, "{}: P_in off by {win} where coherence ≥ 0.9", d.name());
        // Table 3-style split: the limbs' shares add up to P_in
        let limbs = sp.limb_p_in.as_ref().unwrap();
        let k = 100;
        let total: f64 = limbs.iter().map(|l| l[k]).sum();
        assert!((total - sp.p_in[k]).abs() < 1e-12 * sp.p_in[k].abs());
        parts.push(sp);
    }
    let c = PowerSpectra::combine(&parts).unwrap();
    let (n, all, wdb, win, _) = score(&c);
    assert!(
        n * 2 > all && wdb < 1.0 && win < 0.05,
        "combined: {n}/{all}, {wdb} dB, {win}"
    );
}

/// With massless joints the joints are first-order states whose poles
/// (4e4 1/s on the N/mm preset) are far faster than the rig's sub-steps:
/// the recorded means must still be exact, or the measured P_out is
/// biased (it was, by 4.3 dB in z, when the rig took a trapezoidal rule
/// over its sub-steps).
#[test]
fn a_virtual_test_with_massless_joints_recovers_the_model() {
    let mut cfg = IsolatorConfig::paper();
    cfg.foundation.joint_masses = isolator_model::config::JointMasses::None;
    for l in cfg.limbs.iter_mut() {
        l.stiffness *= 1000.0; // the paper-n-per-mm preset's limbs
    }
    let model = Model::new(&cfg).unwrap();
    let (n, all, wdb, win, _) = score(&run(&model, Direction::Z, 0.0, 5));
    assert!(n * 2 > all, "only {n} of {all} bins have coherence ≥ 0.9");
    assert!(wdb < 1.0, "T_P off by {wdb} dB where coherence ≥ 0.9");
    assert!(win < 0.1, "P_in off by {win} where coherence ≥ 0.9");
}

#[test]
fn noise_degrades_the_estimate_and_the_coherence_shows_where() {
    let model = paper();
    for d in [Direction::Z, Direction::RotY] {
        let clean = score(&run(&model, d, 0.0, 3));
        let noisy = score(&run(&model, d, 0.02, 3));
        let noisier = score(&run(&model, d, 0.1, 3));
        assert!(
            noisy.4 > clean.4 && noisier.4 > noisy.4,
            "{}: mean error {} {} {}",
            d.name(),
            clean.4,
            noisy.4,
            noisier.4
        );
        assert!(
            noisy.0 < clean.0 && noisier.0 <= noisy.0,
            "{}: bins passing {} {} {}",
            d.name(),
            clean.0,
            noisy.0,
            noisier.0
        );
        // where the coherence still vouches for it, T_P is still within 1 dB
        assert!(
            noisy.2 < 1.0,
            "{}: {} dB with noise where coherence ≥ 0.9",
            d.name(),
            noisy.2
        );
    }
}

#[test]
fn a_pure_tone_gives_the_harmonic_powers() {
    let model = paper();
    for (d, f0) in [(Direction::X, 120.0), (Direction::Z, 42.5), (Direction::RotY, 87.0)] {
        let o = RigOptions {
            duration: 24.0,
            tone: Some(f0),
            peak_force: 2.0,
            ..Default::default()
        };
        let rec = virtual_test(&model, d, &o).unwrap();
        let sp = process(&model, &rec, "tone", d, &Channels::default(), &Welch::default(), None).unwrap();
        let k0 = (f0 / sp.df).round() as usize - 1; // grid starts at Δf
        let sum = |v: &[f64]| (k0 - 3..=k0 + 3).map(|k| v[k] * sp.df).sum::<f64>();
        let (ra, _) = radii(&model);
        let mut f = Vector6::zeros();
        f[d.dof()] = C64::new(2.0 * if d == Direction::RotY { ra } else { 1.0 }, 0.0);
        let r = model.solve(f0, &f).unwrap();
        let (pin, pout) = (sum(&sp.p_in), sum(&sp.p_out));
        assert!(
            (pin - r.power_in).abs() < 1e-3 * r.power_in,
            "{}: P_in {pin} vs {}",
            d.name(),
            r.power_in
        );
        assert!(
            (pout - r.power_out).abs() < 1e-3 * r.power_out,
            "{}: P_out {pout} vs {}",
            d.name(),
            r.power_out
        );
    }
}

#[test]
fn recordings_round_trip_through_csv() {
    let model = paper();
    let o = RigOptions {
        duration: 2.0,
        rate: 500.0,
        bandwidth: 100.0,
        ..Default::default()
    };
    let rec = virtual_test(&model, Direction::Z, &o).unwrap();
    let back = Recording::parse(&rec.to_csv(), "x.csv").unwrap();
    assert_eq!(back, rec);
    assert_eq!(back.channels[0].1, "N");
}

fn csv(rows: &[&str]) -> String {
    rows.join("\n")
}

fn good_rows(n: usize) -> Vec<String> {
    let mut v = vec!["time [s],F [N],a [m/s2]".to_string()];
    for k in 0..n {
        v.push(format!("{},{},{}", k as f64 * 0.01, (k as f64).sin(), (k as f64).cos()));
    }
    v
}

#[test]
fn bad_recordings_name_file_line_and_channel() {
    let rows = good_rows(40);
    let r: Vec<&str> = rows.iter().map(String::as_str).collect();
    assert!(Recording::parse(&csv(&r), "ok.csv").is_ok());
    // NaN sample
    let mut bad = rows.clone();
    bad[5] = "0.04,nan,1.0".into();
    let e = Recording::parse(&bad.join("\n"), "rec.csv").unwrap_err();
    assert_eq!((e.line, e.path.as_str()), (Some(6), "channel F"), "{e}");
    assert!(e.to_string().starts_with("rec.csv:6:"), "{e}");
    // time going back
    let mut bad = rows.clone();
    bad[10] = "0.05,0,0".into();
    let e = Recording::parse(&bad.join("\n"), "rec.csv").unwrap_err();
    assert_eq!(e.line, Some(11));
    assert!(e.to_string().contains("time must increase"), "{e}");
    // non-uniform sampling
    let mut bad = rows.clone();
    bad[20] = "0.1905,0,0".into();
    let e = Recording::parse(&bad.join("\n"), "rec.csv").unwrap_err();
    assert!(e.to_string().contains("not uniform"), "{e}");
    // wrong column count, header without time, duplicate channel
    let mut bad = rows.clone();
    bad[3] = "0.02,1".into();
    assert_eq!(Recording::parse(&bad.join("\n"), "rec.csv").unwrap_err().line, Some(4));
    let e = Recording::parse("t,F\n0,1\n", "rec.csv").unwrap_err();
    assert!(e.to_string().contains("time"), "{e}");
    let e = Recording::parse("time,F,F\n0,1,1\n", "rec.csv").unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");
    // missing or misnamed channel at processing
    let rec = Recording::parse(&csv(&r), "ok.csv").unwrap();
    let e = process(
        &paper(),
        &rec,
        "ok.csv",
        Direction::X,
        &Channels::default(),
        &Welch {
            segment: 0.2,
            overlap: 0.5,
        },
        None,
    )
    .unwrap_err();
    assert_eq!(e.path, "channel F_C1", "{e}");
    assert!(e.to_string().contains("it has F, a"), "{e}");
    // too short for the requested resolution
    let model = paper();
    let full = virtual_test(
        &model,
        Direction::X,
        &RigOptions {
            duration: 2.0,
            ..Default::default()
        },
    )
    .unwrap();
    let e = process(
        &model,
        &full,
        "short.csv",
        Direction::X,
        &Channels::default(),
        &Welch::default(),
        None,
    )
    .unwrap_err();
    assert_eq!(e.path, "welch.segment", "{e}");
    assert!(e.to_string().contains("needs 8000 samples"), "{e}");
}

#[test]
fn experiment_descriptions_are_checked() {
    let ok = "[[test]]\ndirection = \"x\"\nfile = \"x.csv\"\n";
    let spec = ExperimentSpec::from_toml_str(ok, "e.toml", Some(std::path::Path::new("/data"))).unwrap();
    assert_eq!(spec.tests[0].file, std::path::Path::new("/data/x.csv"));
    assert_eq!(
        spec.conversion[2],
        Some(TABLE3_RY),
        "Table 3 by default for the rotational test"
    );
    assert!(
        (TABLE3_RY.iter().sum::<f64>() - 1.0).abs() < 1e-15,
        "Table 3 splits all of M_y"
    );
    let e =
        ExperimentSpec::from_toml_str("[[test]]\ndirection = \"y\"\nfile = \"x.csv\"\n", "e.toml", None).unwrap_err();
    assert_eq!((e.path.as_str(), e.line), ("test[0].direction", Some(2)), "{e}");
    let e = ExperimentSpec::from_toml_str(
        "[welch]\noverlap = 1.5\n[[test]]\ndirection = \"x\"\nfile = \"x.csv\"\n",
        "e.toml",
        None,
    )
    .unwrap_err();
    assert_eq!((e.path.as_str(), e.line), ("welch.overlap", Some(2)), "{e}");
    let e = ExperimentSpec::from_toml_str(
        "[[test]]\ndirection = \"x\"\nfile = \"x.csv\"\ncolour = 1\n",
        "e.toml",
        None,
    )
    .unwrap_err();
    assert!(e.to_string().contains("colour") && e.line == Some(4), "{e}");
    let e = ExperimentSpec::from_toml_str(
        "[conversion]\nry = [0.5, 0.5]\n[[test]]\ndirection = \"ry\"\nfile = \"r.csv\"\n",
        "e.toml",
        None,
    )
    .unwrap_err();
    assert_eq!(e.path, "conversion.ry", "{e}");
}

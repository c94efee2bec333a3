//! Design studies: the study file's checks, the variants it makes (random
//! streams per variant, the grid's combinations) and each row's metrics
//! against the model computed directly.

use isolator_model::config::{FoundationKind, IsolatorConfig};
use isolator_model::statics::static_state;
use isolator_model::study::{Method, Study};
use isolator_model::{C64, Model};
use nalgebra::Vector6;

const EXAMPLE: &str = r#"
isolator = "paper-n-per-mm"
force = [0, 0, 1, 0, 0.3, 0]
frequencies = { from = 5.0, to = 200.0, points = 60, log = true }

[[vary]]
path = "limbs.stiffness"
low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]
high = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6]

[[metric]]
name = "tp"
kind = "transmissibility-db"
band = [5.0, 60.0]
[[metric]]
name = "deflection"
kind = "static-deflection"

[[constraint]]
metric = "deflection"
max = 2.4e-4

[run]
method = "monte-carlo"
samples = 40
seed = 1
"#;

fn read(text: &str) -> Result<Study, isolator_model::Error> {
    Study::from_toml_str(text, "study.toml", None)
}

fn error(text: &str) -> String {
    read(text).expect_err("a bad study").to_string()
}

/// Every bad study names its key (and line) and the reason.
#[test]
fn bad_studies_name_the_key_and_the_reason() {
    let cases: [(&str, &str, &[&str]); 9] = [
        ("samples = 40", "samples = 40\nsampels = 3", &["study.toml:", "sampels"]),
        (
            "path = \"limbs.stiffness\"",
            "path = \"limbs.stifness\"",
            &["vary[0].path", "limbs.stifness", "nearest", "`limbs.stiffness`"],
        ),
        (
            "low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]",
            "low = [9e7, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]",
            &["vary[0].low", "element 1", "above high"],
        ),
        (
            "low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]",
            "low = [9e5, 4.5e5]",
            &["vary[0].low", "has 6 values: got 2"],
        ),
        (
            "band = [5.0, 60.0]",
            "band = [300.0, 400.0]",
            &["metric[0].band", "holds no frequency", "5 to 200 Hz"],
        ),
        (
            "metric = \"deflection\"",
            "metric = \"deflexion\"",
            &["constraint[0].metric", "\"deflexion\" is no metric", "tp, deflection"],
        ),
        (
            "kind = \"static-deflection\"",
            "kind = \"static\"",
            &["metric[1].kind", "none of", "static-deflection"],
        ),
        (
            "method = \"monte-carlo\"",
            "method = \"anneal\"",
            &["run.method", "anneal"],
        ),
        (
            "isolator = \"paper-n-per-mm\"",
            "isolator = \"no-such.toml\"",
            &["isolator", "no preset", "no-such.toml"],
        ),
    ];
    for (from, to, want) in cases {
        assert!(EXAMPLE.contains(from), "{from}");
        let e = error(&EXAMPLE.replacen(from, to, 1));
        for w in want {
            assert!(e.contains(w), "{to}: {e}");
        }
    }
    // the line of the offending key
    let e = error(&EXAMPLE.replacen("band = [5.0, 60.0]", "band = [300.0, 400.0]", 1));
    let line = EXAMPLE.lines().position(|l| l.starts_with("band")).unwrap() + 1;
    assert!(e.starts_with(&format!("study.toml:{line}: ")), "{e}");
}

/// Monte-Carlo: variant 0 is the base design, every other draw lies within
/// its bounds, and a variant's values depend on the seed and its index
/// alone (asked in any order, the same bits; another seed, other values).
#[test]
fn monte_carlo_variants_are_their_own_streams() {
    let s = read(EXAMPLE).unwrap();
    assert_eq!(s.len(), 40);
    assert_eq!(s.value_columns()[0], "limbs.stiffness[1]");
    assert_eq!(s.value_columns()[5], "limbs.stiffness[6]");
    let base: Vec<f64> = s.base.limbs.iter().map(|l| l.stiffness).collect();
    assert_eq!(s.values(0), base);
    let forward: Vec<Vec<f64>> = (0..40).map(|i| s.values(i)).collect();
    let backward: Vec<Vec<f64>> = (0..40).rev().map(|i| s.values(i)).collect();
    for (i, v) in forward.iter().enumerate() {
        assert_eq!(v, &backward[39 - i]);
        if i > 0 {
            for (e, x) in v.iter().enumerate() {
                let (lo, hi) = (
                    [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5][e],
                    [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6][e],
                );
                assert!((lo..hi).contains(x), "variant {i} element {e}: {x}");
            }
        }
    }
    let other = read(&EXAMPLE.replace("seed = 1", "seed = 2")).unwrap();
    assert_ne!(other.values(1), s.values(1));
    assert_eq!(other.values(0), s.values(0));
}

/// Normal tolerances: 20,000 draws of `relative_sd = 0.05` have the mean
/// and the standard deviation asked (within 4 standard errors).
#[test]
fn normal_tolerances_have_their_mean_and_spread() {
    let text = EXAMPLE
        .replace(
            "low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]\nhigh = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6]",
            "relative_sd = [0.05, 0.05, 0.05, 0.05, 0.05, 0.1]",
        )
        .replace("samples = 40", "samples = 20001");
    let s = read(&text).unwrap();
    let n = 20_000.0;
    for e in [0, 5] {
        let x: Vec<f64> = (1..=20_000).map(|i| s.values(i)[e]).collect();
        let k0 = s.base.limbs[e].stiffness;
        let sd = if e == 5 { 0.1 } else { 0.05 } * k0;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
        assert!(
            (mean - k0).abs() < 4.0 * sd / n.sqrt(),
            "element {e}: mean {mean} vs {k0}"
        );
        // the standard error of a normal sample's sd is sd / √(2(n−1))
        assert!(
            (var.sqrt() - sd).abs() < 4.0 * sd / (2.0 * (n - 1.0)).sqrt(),
            "element {e}: sd {} vs {sd}",
            var.sqrt()
        );
    }
}

/// A grid is every combination of its points once, the last element
/// fastest, from low to high.
#[test]
fn a_grid_is_every_combination_once() {
    let text = EXAMPLE
        .replace(
            "path = \"limbs.stiffness\"\nlow = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]\nhigh = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6]",
            "path = \"limbs.damping[0]\"\nlow = 100\nhigh = 900\npoints = 3\n\n[[vary]]\npath = \"foundation.loss_factor\"\nlow = 0.01\nhigh = 0.04\npoints = 4",
        )
        .replace("method = \"monte-carlo\"\nsamples = 40\nseed = 1", "method = \"grid\"");
    let s = read(&text).unwrap();
    assert_eq!(s.run.method, Method::Grid);
    assert_eq!(s.len(), 12);
    assert_eq!(s.value_columns(), ["limbs.damping[0]", "foundation.loss_factor"]);
    let all: Vec<Vec<f64>> = (0..12).map(|i| s.values(i)).collect();
    let near = |a: &[f64], b: [f64; 2]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-15 * y.abs());
    assert!(near(&all[0], [100.0, 0.01]), "{:?}", all[0]);
    assert!(near(&all[1], [100.0, 0.02]), "{:?}", all[1]);
    assert!(near(&all[4], [500.0, 0.01]), "{:?}", all[4]);
    assert!(near(&all[11], [900.0, 0.04]), "{:?}", all[11]);
    for i in 0..12 {
        for j in 0..i {
            assert_ne!(all[i], all[j]);
        }
    }
}

/// Each row's metrics are the model's, computed directly: the band mean of
/// 10 log10 T_P from each variant's own model (its description edited by
/// hand), the static deflection's length from `static_state`; the
/// deflection halves when every stiffness doubles (an analytic property
/// of the linear mount); the constraint decides feasibility.
#[test]
fn rows_are_the_models_own_numbers() {
    let s = read(EXAMPLE).unwrap();
    let ev = s.evaluator().unwrap();
    let force = Vector6::from_fn(|k, _| C64::new([0.0, 0.0, 1.0, 0.0, 0.3, 0.0][k], 0.0));
    let band: Vec<f64> = s
        .frequencies
        .iter()
        .copied()
        .filter(|f| (5.0..=60.0).contains(f))
        .collect();
    for i in [0, 1, 7, 39] {
        let row = ev.row(i);
        assert_eq!(row.index, i);
        let mut cfg = s.base.clone();
        for (l, k) in cfg.limbs.iter_mut().zip(&row.values) {
            l.stiffness = *k;
        }
        let model = Model::new(&cfg).unwrap();
        let tp: f64 = band
            .iter()
            .map(|&f| 10.0 * model.solve(f, &force).unwrap().transmissibility.log10())
            .sum::<f64>()
            / band.len() as f64;
        assert!(
            (row.metrics[0] - tp).abs() < 1e-9,
            "variant {i}: {} vs {tp} dB",
            row.metrics[0]
        );
        let d = static_state(&model).deflection.unwrap();
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        assert!((row.metrics[1] - len).abs() <= 1e-14 * len, "variant {i}");
        let mut stiff = cfg.clone();
        for l in stiff.limbs.iter_mut() {
            l.stiffness *= 2.0;
        }
        let d2 = static_state(&Model::new(&stiff).unwrap()).deflection.unwrap();
        let len2 = (d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]).sqrt();
        assert!((len2 - 0.5 * len).abs() < 1e-12 * len, "variant {i}: {len2} vs {len}/2");
        assert_eq!(row.feasible, len <= 2.4e-4, "variant {i}: {:?}", row.reason);
        if !row.feasible {
            assert!(
                row.reason.as_deref().unwrap().starts_with("deflection = "),
                "{:?}",
                row.reason
            );
        }
    }
}

/// A variant the isolator refuses (a normal spread wide enough to make a
/// stiffness negative) is a row that is not feasible, with the
/// description's reason; the study goes on.
#[test]
fn a_refused_variant_is_an_infeasible_row() {
    let text = EXAMPLE
        .replace(
            "low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]\nhigh = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6]",
            "relative_sd = [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]",
        )
        .replace("samples = 40", "samples = 30");
    let s = read(&text).unwrap();
    let ev = s.evaluator().unwrap();
    let rows: Vec<_> = (0..30).map(|i| ev.row(i)).collect();
    let refused: Vec<_> = rows.iter().filter(|r| r.values.iter().any(|&k| k <= 0.0)).collect();
    assert!(!refused.is_empty(), "a ±200 % spread makes some stiffness negative");
    for r in refused {
        assert!(!r.feasible);
        let why = r.reason.as_deref().unwrap();
        assert!(why.contains("limbs.stiffness[") && why.contains("must be > 0"), "{why}");
        assert!(r.metrics.iter().all(|m| m.is_nan()));
    }
    assert!(rows[0].metrics.iter().all(|m| m.is_finite()));
}

/// Every metric kind on the paper preset's base design against the
/// model's own routes to it: the force transmissibility from each
/// frequency's response, the strain and the stability from the static
/// state, the first mode from the realisation's poles.
#[test]
fn every_metric_kind_is_the_models() {
    let text = r#"
isolator = "paper"
frequencies = { from = 20.0, to = 200.0, points = 10 }
[[vary]]
path = "foundation.thickness"
low = 0.003
high = 0.004
[[metric]]
name = "peak"
kind = "peak-transmissibility-db"
[[metric]]
name = "pout"
kind = "power-out"
band = [40.0, 100.0]
[[metric]]
name = "tf"
kind = "force-transmissibility"
[[metric]]
name = "strain"
kind = "max-strain"
[[metric]]
name = "stable"
kind = "stable"
[[metric]]
name = "f1"
kind = "first-mode-hz"
[run]
method = "monte-carlo"
samples = 2
"#;
    let s = read(text).unwrap();
    let row = s.evaluator().unwrap().row(0);
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    assert!(matches!(model.config.foundation.kind, FoundationKind::ClampedPlate(_)));
    let force = s.force;
    let rs: Vec<_> = s.frequencies.iter().map(|&f| model.solve(f, &force).unwrap()).collect();
    let peak = rs
        .iter()
        .map(|r| 10.0 * r.transmissibility.log10())
        .fold(f64::MIN, f64::max);
    let band: Vec<_> = rs.iter().filter(|r| (40.0..=100.0).contains(&r.frequency_hz)).collect();
    let pout = band.iter().map(|r| r.power_out).sum::<f64>() / band.len() as f64;
    let tf = rs
        .iter()
        .map(|r| {
            let t: Vec<f64> = r.force_transmissibility().iter().flatten().copied().collect();
            t.iter().sum::<f64>() / t.len() as f64
        })
        .sum::<f64>()
        / rs.len() as f64;
    let st = static_state(&model);
    let strain = st.strain.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    let poles = isolator_model::statespace::Realisation::new(&model)
        .unwrap()
        .poles()
        .unwrap();
    let f1 = poles
        .iter()
        .filter(|p| p.s.im > 0.0)
        .map(|p| p.frequency_hz)
        .fold(f64::MAX, f64::min);
    let want = [peak, pout, tf, strain, if st.stable { 1.0 } else { 0.0 }, f1];
    for (k, (got, want)) in row.metrics.iter().zip(want).enumerate() {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{}: {got} vs {want}",
            s.metrics[k].name
        );
    }
    // the paper's soft limbs are unstable with the preload (docs/model.md §3.1)
    assert_eq!(row.metrics[4], 0.0);
    assert!(row.feasible, "{:?}", row.reason);
}

/// The issue's design question as an optimisation: the least band mean of
/// T_P (5–60 Hz) for limb stiffnesses within their bounds with the static
/// deflection at most 2.4e-4 m, on the paper-n-per-mm preset (the example's
/// study on 120 frequencies).
fn optimise_study() -> String {
    EXAMPLE.replace("points = 60", "points = 120").replace(
        "method = \"monte-carlo\"\nsamples = 40\nseed = 1",
        "method = \"optimise\"\nminimise = \"tp\"\nbudget = 3000\nseed = 1",
    )
}

/// The optimiser keeps to its budget and bounds, gives the same search
/// whatever order its evaluations run in, ends feasible, and its answer is
/// a local optimum: a projected-gradient polish from it (central
/// differences in the bounds' unit cube, a backtracking line search, the
/// constraint kept) gains less than 0.1 dB. It improves on the base design
/// by several dB.
#[test]
fn the_optimiser_finds_a_feasible_local_optimum() {
    let s = read(&optimise_study()).unwrap();
    let ev = s.evaluator().unwrap();
    let mut serial = |first: usize, points: &[Vec<f64>]| {
        Some(
            points
                .iter()
                .enumerate()
                .map(|(k, v)| ev.row_of(first + k, v.clone()))
                .collect(),
        )
    };
    let o = s.optimise(&mut serial);
    let mut backwards = |first: usize, points: &[Vec<f64>]| {
        let mut rows: Vec<_> = points
            .iter()
            .enumerate()
            .rev()
            .map(|(k, v)| ev.row_of(first + k, v.clone()))
            .collect();
        rows.reverse();
        Some(rows)
    };
    let again = s.optimise(&mut backwards);
    assert_eq!(
        o.rows, again.rows,
        "the search does not depend on the order of its evaluations"
    );
    assert!(o.rows.len() <= 3000, "{} evaluations", o.rows.len());
    let low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5];
    let high = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6];
    for r in &o.rows {
        for e in 0..6 {
            assert!(
                (low[e]..=high[e]).contains(&r.values[e]),
                "row {}: {:?}",
                r.index,
                r.values
            );
        }
    }
    let best = s.best(&o.rows).expect("a feasible design");
    let base = &o.rows[0];
    assert_eq!(base.values, s.values(0), "the first point is the base design");
    let gain = base.metrics[0] - best.metrics[0];
    eprintln!(
        "base {:.3} dB, best {:.3} dB (gain {gain:.2} dB) after {} evaluations, converged {}: {:?}",
        base.metrics[0],
        best.metrics[0],
        o.rows.len(),
        o.converged,
        best.values
    );
    assert!(gain > 3.0, "the optimum is {gain} dB below the base design");
    assert!(best.metrics[1] <= 2.4e-4);
    // the polish: projected gradient descent in the unit cube
    let f = |u: &[f64]| -> (f64, bool) {
        let v: Vec<f64> = (0..6)
            .map(|e| low[e] + u[e].clamp(0.0, 1.0) * (high[e] - low[e]))
            .collect();
        let r = ev.row_of(0, v);
        (r.metrics[0], r.feasible)
    };
    let mut u: Vec<f64> = (0..6).map(|e| (best.values[e] - low[e]) / (high[e] - low[e])).collect();
    let (mut fu, _) = f(&u);
    let start = fu;
    for _ in 0..20 {
        let h = 1e-4;
        let g: Vec<f64> = (0..6)
            .map(|e| {
                let (mut a, mut b) = (u.clone(), u.clone());
                a[e] = (a[e] + h).min(1.0);
                b[e] = (b[e] - h).max(0.0);
                (f(&a).0 - f(&b).0) / (a[e] - b[e])
            })
            .collect();
        let mut t = 0.1;
        let mut moved = false;
        while t > 1e-6 {
            let w: Vec<f64> = (0..6).map(|e| (u[e] - t * g[e]).clamp(0.0, 1.0)).collect();
            let (fw, ok) = f(&w);
            if ok && fw < fu {
                u = w;
                fu = fw;
                moved = true;
                break;
            }
            t *= 0.5;
        }
        if !moved {
            break;
        }
    }
    assert!(start - fu < 0.1, "the polish gained {} dB", start - fu);
}

/// What a study cannot vary or name is refused when it is read: counts and
/// indices, the excitation, a path varied twice, a metric named as a
/// column; a normal spread in a grid is named at the key written; a
/// method's typo before anything else.
#[test]
fn paths_and_names_a_study_refuses() {
    let cases: [(&str, &str, &[&str]); 7] = [
        (
            "path = \"limbs.stiffness\"",
            "path = \"foundation.modes\"",
            &["vary[0].path", "whole numbers"],
        ),
        (
            "path = \"limbs.stiffness\"",
            "path = \"excitation.amplitude\"",
            &["vary[0].path", "`force`"],
        ),
        (
            "[[metric]]\nname = \"tp\"",
            "[[vary]]\npath = \"limbs.stiffness\"\nrelative_sd = 0.1\n\n[[metric]]\nname = \"tp\"",
            &["vary[1].path", "varied already by vary[0]"],
        ),
        (
            "name = \"deflection\"",
            "name = \"feasible\"",
            &["metric[1].name", "a column of the variants' table"],
        ),
        (
            "name = \"deflection\"",
            "name = \"limbs.stiffness[2]\"",
            &["metric[1].name", "a column"],
        ),
        (
            "name = \"deflection\"",
            "name = \"a,b\"",
            &["metric[1].name", "without commas"],
        ),
        (
            "method = \"monte-carlo\"",
            "method = \"Grid\"",
            &["run.method", "\"Grid\" is none of"],
        ),
    ];
    for (from, to, want) in cases {
        assert!(EXAMPLE.contains(from), "{from}");
        let e = error(&EXAMPLE.replacen(from, to, 1));
        for w in want {
            assert!(e.contains(w), "{to}: {e}");
        }
    }
    let grid = EXAMPLE
        .replace(
            "low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]\nhigh = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6]",
            "relative_sd = 0.05",
        )
        .replace("method = \"monte-carlo\"\nsamples = 40\nseed = 1", "method = \"grid\"");
    let e = error(&grid);
    assert!(
        e.contains("vary[0].relative_sd") && e.contains("needs low and high"),
        "{e}"
    );
}

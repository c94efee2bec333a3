//! Bad input: every error names the field, the line where it stands, and
//! the reason; nothing panics.

use isolator_model::config::PAPER_PRESET_TOML;
use isolator_model::tabulated::TabulatedMobility;
use isolator_model::{C64, Error, IsolatorConfig, Model};
use nalgebra::Vector6;

/// The preset with one line replaced (the first line starting with `key`).
fn edited(key: &str, replacement: &str) -> (String, usize) {
    let mut line_no = 0;
    let text: Vec<String> = PAPER_PRESET_TOML
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if line_no == 0 && l.trim_start().starts_with(key) {
                line_no = i + 1;
                replacement.to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(line_no > 0, "{key} not in the preset");
    (text.join("\n"), line_no)
}

fn build(text: &str) -> Result<Model, Error> {
    let cfg = IsolatorConfig::from_toml_str(text, "test.toml", None)?;
    Model::new(&cfg).map_err(|e| Error {
        line: isolator_model::config::locate(text, &e.path),
        ..e
    })
}

fn expect_err(text: &str, path: &str, line: usize, words: &[&str]) -> Error {
    let e = build(text).expect_err("must be rejected");
    assert_eq!(e.path, path, "{e}");
    assert_eq!(e.line, Some(line), "{e}");
    let shown = e.to_string();
    for w in words {
        assert!(shown.contains(w), "{shown:?} should mention {w:?}");
    }
    e
}

#[test]
fn the_preset_itself_is_valid() {
    assert!(build(PAPER_PRESET_TOML).is_ok());
}

#[test]
fn unknown_key() {
    let (t, l) = edited("density = 7850.0          # kg/m³", "densty = 7850.0");
    let e = build(&t).expect_err("unknown key");
    assert_eq!(e.line, Some(l), "{e}");
    assert!(e.to_string().contains("densty"), "{e}");
    assert!(e.to_string().starts_with("test.toml:"), "{e}");
}

#[test]
fn wrong_count() {
    let (t, l) = edited("stiffness", "stiffness = [3000.0, 1500.0, 1500.0, 1000.0, 1000.0]");
    expect_err(&t, "limbs.stiffness", l, &["expected 6", "got 5"]);
    let (t, l) = edited("top = ", "top = [[0.0, 0.13, -0.37], [-0.112583, -0.065]]");
    expect_err(&t, "joints.top", l, &["expected 3"]);
}

#[test]
fn non_finite_and_non_positive_values() {
    let (t, l) = edited("radius = 0.135", "radius = nan");
    expect_err(&t, "source.radius", l, &["finite"]);
    let (t, l) = edited("thickness", "thickness = 0.0");
    expect_err(&t, "foundation.thickness", l, &["> 0", "got 0"]);
    let (t, l) = edited(
        "stiffness",
        "stiffness = [3000.0, -1500.0, 1500.0, 1000.0, 1000.0, 1000.0]",
    );
    expect_err(&t, "limbs.stiffness[1]", l, &["> 0", "-1500"]);
    let (t, l) = edited("poisson_ratio", "poisson_ratio = 0.7");
    expect_err(&t, "foundation.poisson_ratio", l, &["0.5"]);
    let (t, l) = edited("modes", "modes = 0");
    expect_err(&t, "foundation.modes", l, &["between 1"]);
}

#[test]
fn frequency_must_be_positive() {
    let (t, l) = edited("frequency", "frequency = 0.0");
    expect_err(&t, "excitation.frequency", l, &["> 0"]);
    let model = Model::new(&IsolatorConfig::paper()).unwrap();
    let f = Vector6::from_element(C64::new(1.0, 0.0));
    for bad in [0.0, -3.0, f64::NAN, f64::INFINITY] {
        let e = model.solve(bad, &f).expect_err("bad frequency");
        assert_eq!(e.path, "frequency", "{e}");
    }
    let mut nan = f;
    nan[4] = C64::new(f64::NAN, 0.0);
    assert_eq!(model.solve(10.0, &nan).unwrap_err().path, "force.My");
}

#[test]
fn coincident_joints() {
    let (t, l) = edited(
        "bottom = ",
        "bottom = [[-0.039384, 0.216446, 0.0], [-0.137395, 0.171821, 0.0], [-0.039384, 0.216446, 0.0],",
    );
    expect_err(&t, "joints.bottom[2]", l, &["coincides with joints.bottom[0]"]);
}

#[test]
fn singular_g_reports_its_condition_number() {
    // all six limbs meet at B1: their lines have no moment about it
    let (t, l) = edited("top_joint", "top_joint = [1, 1, 1, 1, 1, 1]");
    let e = build(&t).expect_err("singular");
    assert_eq!(e.path, "joints");
    assert!(e.to_string().contains("condition number"), "{e}");
    // `joints` is a table header: its line
    let header = t.lines().position(|x| x.starts_with("[joints]")).unwrap() + 1;
    assert_eq!(e.line, Some(header), "{e} (limbs edited at line {l})");
}

#[test]
fn negative_static_joint_masses() {
    // a centre of mass far outside the joints puts limbs in tension
    let (t, _) = edited(
        "density = 7850.0          # kg/m³",
        "density = 7850.0\ncentre = [0.6, 0.0, -0.459]",
    );
    let line = t.lines().position(|x| x.starts_with("joint_masses")).unwrap() + 1;
    expect_err(&t, "foundation.joint_masses", line, &["negative mass", "tension"]);
    // explicit masses make it legal
    let t2 = t.replace(
        "joint_masses = \"static\"",
        "joint_masses = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
    );
    assert!(build(&t2).is_ok());
    let t3 = t.replace(
        "joint_masses = \"static\"",
        "joint_masses = [1.0, 1.0, -1.0, 1.0, 1.0, 1.0]",
    );
    let e = build(&t3).expect_err("negative given mass");
    assert_eq!(e.path, "foundation.joint_masses[2]", "{e}");
}

#[test]
fn joints_must_be_on_the_plate() {
    let (t, l) = edited("radius = 0.32", "radius = 0.2");
    let e = build(&t).expect_err("outside the plate");
    assert!(e.path.starts_with("joints.bottom["), "{e}");
    assert!(e.to_string().contains("inside the clamped plate"), "{e}");
    let _ = l;
}

#[test]
fn foundation_kind_and_its_keys() {
    let (t, l) = edited("kind", "kind = \"granite\"");
    expect_err(&t, "foundation.kind", l, &["clamped-plate", "rigid", "tabulated"]);
    let (t, _) = edited("kind", "kind = \"rigid\"");
    let e = build(&t).expect_err("plate keys on a rigid foundation");
    assert_eq!(e.path, "foundation.radius", "{e}");
    assert!(e.to_string().contains("not used by kind = \"rigid\""), "{e}");
    let (t, l) = edited("damping_model", "damping_model = \"coulomb\"");
    expect_err(&t, "foundation.damping_model", l, &["viscous"]);
    let (t, l) = edited("joint_masses", "joint_masses = \"heavy\"");
    expect_err(&t, "foundation.joint_masses", l, &["static"]);
}

#[test]
fn missing_field_names_it() {
    let (t, _) = edited("height", "");
    let e = build(&t).expect_err("missing height");
    assert!(e.to_string().contains("height"), "{e}");
    assert!(e.line.is_some(), "{e}");
}

#[test]
fn top_joint_out_of_range() {
    let (t, l) = edited("top_joint", "top_joint = [1, 2, 2, 3, 3, 4]");
    expect_err(&t, "limbs.top_joint[5]", l, &["1, 2 or 3", "got 4"]);
}

fn table_row(f: f64) -> String {
    let mut s = format!("{f}");
    for k in 0..72 {
        s.push_str(&format!(",{}", if k % 14 == 0 { 1e-4 } else { 0.0 }));
    }
    s
}

#[test]
fn tabulated_file_errors_name_line_and_reason() {
    let good = format!("{}\n{}\n", table_row(1.0), table_row(2.0));
    assert!(TabulatedMobility::parse(&good).is_ok());
    let short = format!("{}\n1.5,0.0,0.0\n", table_row(1.0));
    let e = TabulatedMobility::parse(&short).unwrap_err();
    assert_eq!(e.line, Some(2));
    assert!(e.to_string().contains("73"), "{e}");
    let back = format!("{}\n{}\n{}\n", table_row(1.0), table_row(3.0), table_row(2.0));
    let e = TabulatedMobility::parse(&back).unwrap_err();
    assert_eq!(e.line, Some(3));
    assert!(e.to_string().contains("increase"), "{e}");
    let nan = format!("{}\n{}\n", table_row(1.0), table_row(2.0).replacen(",0", ",nan", 1));
    let e = TabulatedMobility::parse(&nan).unwrap_err();
    assert_eq!(e.line, Some(2));
    let one = format!("{}\n", table_row(1.0));
    assert!(TabulatedMobility::parse(&one).unwrap_err().to_string().contains("two"));
}

#[test]
fn tabulated_foundation_out_of_range_and_missing_file() {
    let dir = std::env::temp_dir().join(format!("isolator-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("y.csv"), format!("{}\n{}\n", table_row(1.0), table_row(50.0))).unwrap();
    let text = r#"
name = "on a measured floor"
[source]
radius = 0.135
height = 0.178
density = 7850.0
[joints]
top = [[0.0, 0.13, -0.37], [-0.112583, -0.065, -0.37], [0.112583, -0.065, -0.37]]
bottom = [[-0.039384, 0.216446, 0.0], [-0.137395, 0.171821, 0.0], [0.080104, -0.204898, 0.0],
          [0.137395, 0.171821, 0.0], [0.167756, -0.14233, 0.0], [-0.080104, -0.204898, 0.0]]
[limbs]
top_joint = [1, 2, 2, 3, 3, 3]
stiffness = [3000.0, 1500.0, 1500.0, 1000.0, 1000.0, 1000.0]
damping = [450.0, 225.0, 225.0, 150.0, 150.0, 150.0]
[foundation]
kind = "tabulated"
file = "y.csv"
"#
    .to_string();
    std::fs::write(dir.join("iso.toml"), &text).unwrap();
    let cfg = IsolatorConfig::from_file(&dir.join("iso.toml")).unwrap();
    let model = Model::new(&cfg).unwrap();
    let f = Vector6::from_element(C64::new(1.0, 0.0));
    assert!(model.solve(20.0, &f).is_ok());
    let e = model.solve(120.0, &f).unwrap_err();
    assert_eq!(e.path, "foundation.file");
    assert!(e.to_string().contains("outside the table"), "{e}");
    std::fs::write(dir.join("iso2.toml"), text.replace("y.csv", "missing.csv")).unwrap();
    let e = IsolatorConfig::from_file(&dir.join("iso2.toml")).unwrap_err();
    assert_eq!(e.path, "foundation.file");
    assert!(e.line.is_some(), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_type_error_inside_a_multi_line_array_names_its_table_and_line() {
    // the continuation line of `bottom` starts with '[' like a table header
    let (t, l) = edited(
        "[0.137395, 0.171821, 0.0]",
        "          [0.137395, \"north\", 0.0], [0.167756, -0.14233, 0.0], [-0.080104, -0.204898, 0.0]]",
    );
    let e = build(&t).expect_err("a string where a coordinate belongs");
    assert_eq!(e.path, "joints", "{e}");
    assert_eq!(e.line, Some(l), "{e}");
}

/// A misspelt table is an unknown *table* at the level it stands on (the
/// top level for `[fundation]`), not a field of the table above it.
#[test]
fn an_unknown_table_is_named_at_its_own_level() {
    let (text, line) = edited("[foundation]", "[fundation]");
    let e = expect_err(&text, "", line, &["unknown table `fundation`", "`foundation`"]);
    assert!(!e.to_string().contains("limbs: unknown"), "{e}");
    let (text, line) = edited("[foundation]", "[foundation.extra]\nx = 1\n[foundation]");
    expect_err(&text, "foundation", line, &["unknown table `extra`"]);
}

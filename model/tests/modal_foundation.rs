//! A foundation from modal data (`kind = "modal"`, docs/foundations.md):
//! the clamped plate written as a universal file gives the plate's results
//! to round-off (whatever the file's units and modal masses), a foundation
//! that moves in its plane takes power the transverse-only model cannot
//! see, the power balances, γ₃ is reciprocal, and bad descriptions are
//! refused naming the field.

mod common;

use common::*;
use isolator_model::config::IsolatorConfig;
use isolator_model::system::Foundation;
use isolator_model::uff::{self, UffMode, Units};
use isolator_model::{C64, Model};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const FREQS: [f64; 7] = [0.7, 5.0, 23.0, 37.5, 61.0, 120.0, 200.0];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("isolator-modal-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

/// The paper preset's text with its `[foundation]` table replaced.
fn with_foundation(foundation: &str, keep_bottom: bool) -> String {
    let text = isolator_model::config::PAPER_PRESET_TOML;
    let start = text.find("[foundation]").expect("a foundation table");
    let end = text.find("[excitation]").expect("an excitation table");
    let mut t = format!("{}{foundation}\n\n{}", &text[..start], &text[end..]);
    if !keep_bottom {
        let b = t.find("bottom = ").expect("bottom joints");
        let e = b + t[b..].find("]]").expect("their end") + 2;
        t.replace_range(b..e, "");
    }
    t
}

/// The paper's plate as a universal file in `units` with modal masses
/// `mass` (file units), node labels 11…16 at the joints and one node
/// elsewhere, and its static compliance as the 18×18 CSV; returns the
/// `[foundation]` table that reads them.
fn plate_files(dir: &Path, units: Units, mass: f64, joint_masses: &str) -> String {
    let base = Model::new(&paper()).expect("paper");
    let Foundation::Plate(p) = &base.foundation else {
        panic!("the paper stands on a plate")
    };
    let bottom = &base.config.bottom;
    let mut nodes: Vec<(i64, [f64; 3])> = (0..6)
        .map(|i| (11 + i as i64, (bottom[i] * units.length).into()))
        .collect();
    nodes.push((99, [0.01 * units.length, 0.02 * units.length, 0.0]));
    let scale = units.length * (mass / units.mass()).sqrt();
    let modes: Vec<UffMode> = p
        .modes
        .iter()
        .zip(&p.phi)
        .enumerate()
        .map(|(r, (md, phi))| {
            let mut shape: BTreeMap<i64, [f64; 3]> =
                (0..6).map(|i| (11 + i as i64, [0.0, 0.0, phi[i] * scale])).collect();
            shape.insert(99, [0.0, 0.0, 0.3 * scale]);
            UffMode {
                number: 100 + r as i64,
                frequency_hz: md.omega / (2.0 * std::f64::consts::PI),
                modal_mass: mass,
                damping_ratio: p.config.loss_factor / 2.0,
                hysteretic: 0.0,
                shape,
                line: 0,
            }
        })
        .collect();
    std::fs::write(dir.join("plate.unv"), uff::write(units, &nodes, &modes)).expect("write the file");
    let mut csv = String::from("# the plate's static compliance at the joints, m/N: x, y, z of A1, then A2, ...\n");
    for a in 0..18 {
        let row: Vec<String> = (0..18)
            .map(|b| {
                let v = if a % 3 == 2 && b % 3 == 2 {
                    p.static_compliance[(a / 3, b / 3)]
                } else {
                    0.0
                };
                format!("{v:e}")
            })
            .collect();
        csv.push_str(&row.join(", "));
        csv.push('\n');
    }
    std::fs::write(dir.join("static.csv"), csv).expect("write the compliance");
    format!(
        "[foundation]\nkind = \"modal\"\nfile = \"plate.unv\"\njoint_nodes = [11, 12, 13, 14, 15, 16]\n\
         static_compliance = \"static.csv\"\njoint_masses = {joint_masses}\n"
    )
}

/// The largest modulus of a matrix's entries.
fn biggest<'a>(m: impl IntoIterator<Item = &'a C64>) -> f64 {
    m.into_iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// `max |want(i, j) − got(i, j)|` over `n × n` entries, relative to `scale`
/// (`asymmetry`: `got` the transpose of `want`).
fn block_off(n: usize, got: impl Fn(usize, usize) -> C64, want: impl Fn(usize, usize) -> C64, scale: f64) -> f64 {
    (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| (got(i, j) - want(i, j)).norm())
        .fold(0.0, f64::max)
        / scale
}

fn read(dir: &Path, text: &str) -> Result<IsolatorConfig, isolator_model::Error> {
    IsolatorConfig::from_toml_str(text, "modal.toml", Some(dir))
}

#[test]
fn the_plate_written_as_modal_data_is_the_plate() {
    let si = Units {
        length: 1.0,
        force: 1.0,
    };
    let mm = Units {
        length: 1000.0,
        force: 1.0,
    };
    // with the preload's geometric stiffness too: on a modal foundation it
    // acts on the joints' x, y and z (24 × 24), which the plate's zero
    // in-plane shapes reduce to the plate's 12 × 12
    for (name, units, mass, masses, keep_bottom, preload) in [
        ("si", si, 1.0, "\"static\"", true, false),
        ("mm", mm, 2.5e-3, "\"static\"", false, false),
        ("none", si, 4.0, "\"none\"", true, false),
        ("si-preload", si, 1.0, "\"static\"", true, true),
        ("none-preload", si, 4.0, "\"none\"", true, true),
    ] {
        let dir = scratch(name);
        let table = plate_files(&dir, units, mass, masses);
        let mut text = with_foundation(&table, keep_bottom);
        if preload {
            text = text.replace("top_joint = [", "preload_stiffness = true\ntop_joint = [");
        }
        let modal = Model::new(&read(&dir, &text).expect("reads")).expect("assembles");
        assert_eq!(modal.preload_xyz.is_some(), preload, "{name}");
        let mut cfg = paper();
        cfg.preload_stiffness = preload;
        if masses == "\"none\"" {
            cfg.foundation.joint_masses = isolator_model::config::JointMasses::None;
        }
        let plate = Model::new(&cfg).expect("paper");
        assert_eq!(modal.joint_mass, plate.joint_mass, "{name}");
        let mut worst: f64 = 0.0;
        for f in FREQS {
            let a = modal.solve(f, &general_force()).expect("modal");
            let b = plate.solve(f, &general_force()).expect("plate");
            for (x, y) in [
                (a.power_in, b.power_in),
                (a.power_out, b.power_out),
                (a.power_dissipated, b.power_dissipated),
                (a.transmissibility, b.transmissibility),
            ] {
                worst = worst.max(rel_scalar(x, y));
            }
            for (x, y) in [
                (&a.axial_force, &b.axial_force),
                (&a.joint_velocity, &b.joint_velocity),
                (&a.joint_force, &b.joint_force),
                (&a.source_velocity, &b.source_velocity),
                (&a.transmitted_wrench, &b.transmitted_wrench),
            ] {
                worst = worst.max(rel(x, y));
            }
            // rigid in its plane: the joints move along z only, as the plate's
            for i in 0..6 {
                assert!(
                    a.joint_velocity_xyz[i][0] == C64::new(0.0, 0.0),
                    "{name} {f} Hz A{}",
                    i + 1
                );
                assert!(
                    a.joint_velocity_xyz[i][1] == C64::new(0.0, 0.0),
                    "{name} {f} Hz A{}",
                    i + 1
                );
                let scale = b.joint_force_xyz.iter().map(|v| v.norm()).fold(0.0, f64::max);
                worst = worst.max((a.joint_force_xyz[i] - b.joint_force_xyz[i]).norm() / scale);
                assert_eq!(
                    b.joint_velocity_xyz[i][2], b.joint_velocity[i],
                    "the plate's joints move along z"
                );
            }
        }
        eprintln!("{name}: the modal path agrees with the plate path to {worst:.1e}");
        assert!(
            worst < 1e-10,
            "{name}: the modal path differs from the plate's by {worst:e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

/// Twelve modes of a foundation that is not rigid in its plane (shapes in
/// all three directions at every joint), as a universal file in SI.
fn flexible_files(dir: &Path, in_plane: f64, transverse: f64) -> String {
    let base = paper();
    let nodes: Vec<(i64, [f64; 3])> = (0..6).map(|i| (1 + i as i64, base.bottom[i].into())).collect();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let modes: Vec<UffMode> = (0..12)
        .map(|r| UffMode {
            number: r + 1,
            frequency_hz: 8.0 + 14.0 * r as f64,
            modal_mass: 3.0,
            damping_ratio: 0.015,
            hysteretic: 0.0,
            shape: (1..=6)
                .map(|n| (n, [in_plane * rnd(), in_plane * rnd(), transverse * rnd()]))
                .collect(),
            line: 0,
        })
        .collect();
    std::fs::write(
        dir.join("frame.unv"),
        uff::write(
            Units {
                length: 1.0,
                force: 1.0,
            },
            &nodes,
            &modes,
        ),
    )
    .expect("write");
    "[foundation]\nkind = \"modal\"\nfile = \"frame.unv\"\njoint_nodes = [1, 2, 3, 4, 5, 6]\n".to_string()
}

/// The isolator on the frame of `table` (in `dir`) four ways: without and
/// with joint masses, massless limbs and rods (limbs with distributed mass:
/// two internal end DOFs each) among massless ones; with a label each.
fn frame_variants(dir: &Path, table: &str) -> Vec<(String, Model)> {
    let rods = "mass = [0.4, 0.0, 0.25, 0.0, 0.0, 0.3]\n";
    [
        ("\"none\"", ""),
        ("[0.3, 0.2, 0.2, 0.1, 0.1, 0.1]", ""),
        ("\"none\"", rods),
        ("[0.3, 0.2, 0.2, 0.1, 0.1, 0.1]", rods),
    ]
    .into_iter()
    .map(|(masses, limbs)| {
        let text = with_foundation(&format!("{table}joint_masses = {masses}\n"), true).replacen(
            "top_joint",
            &format!("{limbs}top_joint"),
            1,
        );
        let model = Model::new(&read(dir, &text).expect("reads")).expect("assembles");
        assert_eq!(
            model.limbs[0].model != isolator_model::system::LimbModel::SpringDamper,
            !limbs.is_empty()
        );
        (format!("joint masses {masses}, limbs {limbs:?}"), model)
    })
    .collect()
}

#[test]
fn a_foundation_that_moves_in_its_plane_balances_its_power_and_is_reciprocal() {
    let dir = scratch("frame");
    let table = flexible_files(&dir, 1.0, 1.0);
    for (variant, model) in frame_variants(&dir, &table) {
        for f in FREQS {
            let r = model.solve(f, &general_force()).expect("solves");
            // what goes in is dissipated in the limbs or goes into the foundation (3-D)
            let balance = (r.power_in - r.power_out - r.power_dissipated).abs() / r.power_in;
            assert!(balance < 1e-9, "{variant} {f} Hz: power balance off by {balance:e}");
            assert!(r.power_out > 0.0, "{variant} {f} Hz: a damped foundation takes power");
            // γ₃ is symmetric (reciprocity), with the joint masses too
            let g = model.modal_mobility(f).expect("mobility").expect("modal");
            let asym = block_off(18, |a, b| g[(b, a)], |a, b| g[(a, b)], biggest(g.iter()));
            assert!(
                asym < 1e-12,
                "{variant} {f} Hz: γ₃ asymmetric by {asym:e} of its largest entry"
            );
        }
    }
    // the same modes without their in-plane parts: the power into the
    // foundation changes, so the in-plane motion is not negligible here
    let transverse_dir = scratch("frame-z");
    let z_only = flexible_files(&transverse_dir, 0.0, 1.0);
    let full = Model::new(&read(&dir, &with_foundation(&table, true)).expect("reads")).expect("assembles");
    let flat = Model::new(&read(&transverse_dir, &with_foundation(&z_only, true)).expect("reads")).expect("assembles");
    let (a, b) = (
        full.solve(61.0, &paper_force()).expect("solves"),
        flat.solve(61.0, &paper_force()).expect("solves"),
    );
    assert!(
        rel_scalar(b.power_out, a.power_out) > 0.05,
        "{} vs {}",
        a.power_out,
        b.power_out
    );
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&transverse_dir).ok();
}

/// The preload's geometric stiffness on a foundation that moves in its
/// plane (docs/model.md §3.1 with the joints' x, y, z): it is conservative,
/// so power still balances with its turned forces in P_out; Γ stays
/// reciprocal; the transmitted resultant is still the source's
/// Newton–Euler balance about c (with the weight's lever arm as the source
/// moves); it changes the answer near the mount's modes; the 3-D joint
/// forces are the limbs' `f_bot S_i` and the turned static forces; and
/// the time domain, which does not carry it, refuses it by name.
#[test]
fn the_preload_stiffness_on_a_modal_foundation_balances_and_is_reciprocal() {
    let dir = scratch("preload");
    let table = flexible_files(&dir, 1.0, 1.0);
    for (name, plain) in frame_variants(&dir, &table) {
        let mut cfg = plain.config.clone();
        cfg.preload_stiffness = true;
        let model = Model::new(&cfg).expect("assembles");
        let massless = plain
            .limbs
            .iter()
            .all(|l| l.model == isolator_model::system::LimbModel::SpringDamper);
        let mut changed: f64 = 0.0;
        for f in FREQS {
            let r = model.solve(f, &general_force()).expect("solves");
            let balance = (r.power_in - r.power_out - r.power_dissipated).abs() / r.power_in.abs();
            assert!(balance < 1e-9, "{name}: power balance at {f} Hz: {balance:e}");
            // the forces on the foundation are the limbs' and the turned
            // static ones, across the limbs: not small
            let across = (0..6)
                .map(|i| {
                    let s = model.geometry.S[i].map(|x| C64::new(x, 0.0));
                    (r.joint_force_xyz[i] - s * r.axial_force_bottom[i]).norm()
                })
                .fold(0.0, f64::max);
            let largest = r.joint_force_xyz.iter().map(|v| v.norm()).fold(0.0, f64::max);
            assert!(
                across > 1e-6 * largest,
                "{name}: the turned forces are there ({across:e} of {largest:e})"
            );
            if massless {
                let newton = newton_euler(&model, f, &general_force(), &r.source_velocity);
                let e = rel(&r.transmitted_wrench, &newton);
                assert!(e < 1e-9, "{name}: W_C at {f} Hz: {e:e}");
            }
            let g = model.coupled_mobility_matrix(f).expect("Γ");
            let scale = g.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let asym = (&g - g.transpose()).iter().map(|z| z.norm()).fold(0.0, f64::max) / scale;
            assert!(asym < 1e-9, "{name}: Γ reciprocal at {f} Hz: {asym:e}");
            // Γ's first six columns are the case's response to F_S
            let u = g.columns(0, 6) * nalgebra::DVector::from_iterator(6, general_force().iter().copied());
            let want: Vec<C64> = r
                .source_velocity
                .iter()
                .copied()
                .chain(r.joint_velocity_xyz.iter().flat_map(|v| v.iter().copied()))
                .collect();
            let e = off(u.as_slice(), &want);
            assert!(e < 1e-9, "{name}: Γ [F_S; 0] at {f} Hz: {e:e}");
            let p = plain.solve(f, &general_force()).expect("solves");
            changed = changed.max(rel(&r.source_velocity, &p.source_velocity));
        }
        assert!(changed > 1e-2, "{name}: the preload changes the answer ({changed:e})");
        if massless {
            let e = isolator_model::statespace::Realisation::new(&model).expect_err("not in the time domain");
            assert_eq!(e.path, "limbs.preload_stiffness", "{e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn stiff_modes_approach_the_rigid_foundation_as_their_compliance() {
    // modes at f_r: the foundation's compliance ~ 1/ω_r², so the departure
    // from the rigid foundation falls a hundredfold per decade of f_r
    let dir = scratch("stiff");
    let base = paper();
    let nodes: Vec<(i64, [f64; 3])> = (0..6).map(|i| (1 + i as i64, base.bottom[i].into())).collect();
    let rigid = Model::new(&rigid(paper())).expect("rigid");
    let departure = |scale: f64| -> f64 {
        let modes: Vec<UffMode> = (0..3)
            .map(|r| UffMode {
                number: r + 1,
                frequency_hz: scale * (1.0 + r as f64),
                modal_mass: 1.0,
                damping_ratio: 0.01,
                hysteretic: 0.0,
                shape: (1..=6).map(|n| (n, [0.3, -0.2 * r as f64, 1.0])).collect(),
                line: 0,
            })
            .collect();
        std::fs::write(
            dir.join("stiff.unv"),
            uff::write(
                Units {
                    length: 1.0,
                    force: 1.0,
                },
                &nodes,
                &modes,
            ),
        )
        .expect("write");
        let text = with_foundation(
            "[foundation]\nkind = \"modal\"\nfile = \"stiff.unv\"\njoint_nodes = [1, 2, 3, 4, 5, 6]\n",
            true,
        );
        let modal = Model::new(&read(&dir, &text).expect("reads")).expect("assembles");
        let (a, b) = (
            modal.solve(10.0, &general_force()).expect("modal"),
            rigid.solve(10.0, &general_force()).expect("rigid"),
        );
        rel(&a.axial_force, &b.axial_force)
    };
    let (near, far) = (departure(1e3), departure(1e4));
    assert!(near < 1e-2 && far > 0.0, "{near:e} {far:e}");
    let ratio = near / far;
    assert!(
        (70.0..140.0).contains(&ratio),
        "a decade of f_r changes the departure {ratio}x, not ~100x"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_modal_descriptions_name_the_field() {
    let dir = scratch("bad");
    let table = plate_files(
        &dir,
        Units {
            length: 1.0,
            force: 1.0,
        },
        1.0,
        "\"none\"",
    );
    let fails = |text: String, path: &str, says: &str| {
        let e = read(&dir, &text).expect_err("refused");
        assert!(
            e.path.contains(path) && e.to_string().contains(says),
            "{e} should name {path} and say {says:?}"
        );
    };
    fails(
        with_foundation(&table.replace("11, 12", "11, 77"), true),
        "foundation.joint_nodes[1]",
        "node 77",
    );
    fails(
        with_foundation(&table.replace("11, 12", "11, 11"), true),
        "foundation.joint_nodes[1]",
        "A1 already",
    );
    fails(
        with_foundation(&table.replace("plate.unv", "gone.unv"), true),
        "foundation.file",
        "cannot read",
    );
    fails(
        with_foundation(&(table.clone() + "modes = 31\n"), true),
        "foundation.modes",
        "has 30 normal modes",
    );
    fails(
        with_foundation(&(table.clone() + "damping_ratio = 1.5\n"), true),
        "foundation.damping_ratio",
        "[0, 1)",
    );
    fails(
        with_foundation(&(table.clone() + "thickness = 0.003\n"), true),
        "foundation.thickness",
        "not used",
    );
    fails(
        with_foundation(
            &table.replace("kind = \"modal\"\nfile = \"plate.unv\"\n", "kind = \"modal\"\n"),
            true,
        ),
        "foundation.file",
        "needs file",
    );
    // the joints of the description and the file's nodes must agree
    let moved = with_foundation(&table, true).replacen("-0.039384", "-0.039", 1);
    fails(moved, "joints.bottom[0]", "from its node 11");
    // the static compliance: its size and its symmetry
    std::fs::write(dir.join("short.csv"), "1, 2\n").expect("write");
    fails(
        with_foundation(&table.replace("static.csv", "short.csv"), true),
        "foundation.static_compliance",
        "18 numbers",
    );
    // fewer modes kept: the residual takes up what they leave (the plate's own rule)
    let kept = Model::new(&read(&dir, &with_foundation(&(table.clone() + "modes = 12\n"), true)).expect("reads"))
        .expect("assembles");
    let Foundation::Modal(m) = &kept.foundation else {
        panic!("modal")
    };
    assert_eq!(m.data.omega.len(), 12);
    assert!(
        m.data.omega.windows(2).all(|w| w[0] <= w[1]),
        "the lowest modes, in order"
    );
    // modes --json lists them, from the file, in SI
    let doc = isolator_model::documents::modes(&kept).expect("modes");
    let listed = doc["foundation_modes"].as_array().expect("a list");
    assert_eq!(listed.len(), 12);
    for (r, v) in listed.iter().enumerate() {
        let hz = v["frequency_hz"].as_f64().expect("Hz");
        assert!((hz * 2.0 * std::f64::consts::PI - m.data.omega[r]).abs() <= 1e-12 * m.data.omega[r]);
        assert_eq!(v["mode"].as_i64(), Some(m.data.numbers[r]));
    }
    // and the coupled modes of its time-domain realisation, as its poles
    let poles = isolator_model::statespace::Realisation::new(&kept)
        .expect("a realisation")
        .poles()
        .expect("poles");
    let coupled = doc["coupled"].as_array().expect("coupled modes");
    assert_eq!(coupled.len(), poles.len());
    for (c, p) in coupled.iter().zip(&poles) {
        assert!((c["frequency_hz"].as_f64().expect("Hz") - p.frequency_hz).abs() <= 1e-9 * p.frequency_hz);
    }
    // a residual with joint masses needs a mass at every joint: a massless
    // one is refused by name
    let some = with_foundation(
        &table.replace(
            "joint_masses = \"none\"",
            "joint_masses = [0.3, 0.0, 0.2, 0.1, 0.1, 0.1]",
        ),
        true,
    );
    let model = Model::new(&read(&dir, &some).expect("reads")).expect("assembles");
    let e = isolator_model::statespace::Realisation::new(&model).expect_err("refused");
    assert!(
        e.path == "foundation.joint_masses[1]" && e.reason.contains("residual"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_coupled_mobility_has_the_joints_three_directions() {
    let dir = scratch("gamma");
    let table = flexible_files(&dir, 1.0, 1.0);
    for (variant, model) in frame_variants(&dir, &table) {
        assert_eq!(model.joint_dofs(), 18);
        for f in FREQS {
            let g = model.coupled_mobility_matrix(f).expect("Γ");
            assert_eq!(g.shape(), (24, 24));
            // Γ [F_S; 0] is the case's [v_S; v_A]
            let r = model.solve(f, &general_force()).expect("case");
            let v = g.columns(0, 6) * general_force();
            let mut want = Vec::with_capacity(24);
            want.extend(r.source_velocity.iter().copied());
            for i in 0..6 {
                want.extend(r.joint_velocity_xyz[i].iter().copied());
            }
            let off = (0..24).map(|k| (v[k] - want[k]).norm()).fold(0.0, f64::max) / biggest(&want);
            assert!(off < 1e-10, "{variant} {f} Hz: Γ F differs from the case by {off:e}");
            // reciprocity
            let asym = block_off(24, |a, b| g[(b, a)], |a, b| g[(a, b)], biggest(g.iter()));
            assert!(
                asym < 1e-11,
                "{variant} {f} Hz: Γ asymmetric by {asym:e} of its largest entry"
            );
        }
    }
    // the plate as modal data: its Γ's z block is the plate's Γ
    let pdir = scratch("gamma-plate");
    let ptable = plate_files(
        &pdir,
        Units {
            length: 1.0,
            force: 1.0,
        },
        1.0,
        "\"static\"",
    );
    let with_rods = |text: String| text.replacen("top_joint", "mass = [0.4, 0.0, 0.25, 0.0, 0.0, 0.3]\ntop_joint", 1);
    for rod in [false, true] {
        let mut modal_text = with_foundation(&ptable, true);
        let mut plate_text = isolator_model::config::PAPER_PRESET_TOML.to_string();
        if rod {
            modal_text = with_rods(modal_text);
            plate_text = with_rods(plate_text);
        }
        let modal = Model::new(&read(&pdir, &modal_text).expect("reads")).expect("assembles");
        let plate = Model::new(&read(&pdir, &plate_text).expect("reads")).expect("paper");
        assert_eq!(
            plate.limbs[0].model != isolator_model::system::LimbModel::SpringDamper,
            rod
        );
        let z: Vec<usize> = (0..6).chain((0..6).map(|i| 6 + 3 * i + 2)).collect();
        for f in [3.0, 40.0, 120.0] {
            let (a, b) = (
                modal.coupled_mobility_matrix(f).expect("modal Γ"),
                plate.coupled_mobility_matrix(f).expect("Γ"),
            );
            let off = block_off(12, |i, j| a[(z[i], z[j])], |i, j| b[(i, j)], biggest(b.iter()));
            assert!(
                off < 1e-10,
                "{f} Hz: the plate's Γ through the modal path differs by {off:e}"
            );
            let g3 = modal.joint_mobility(f).expect("γ₃");
            let g = plate.joint_mobility(f).expect("γ");
            let off = block_off(
                6,
                |i, j| g3[(3 * i + 2, 3 * j + 2)],
                |i, j| g[(i, j)],
                biggest(g.iter()),
            );
            assert!(off < 1e-10, "{f} Hz: γ₃'s z block differs from γ by {off:e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&pdir).ok();
}

/// The frame of [`flexible_files`] with a static compliance: its modes'
/// part `Σ φ φᵀ/ω_r²` plus a positive definite residual of about a tenth
/// of it; returns the `[foundation]` table.
fn flexible_with_residual(dir: &Path) -> String {
    flexible_with_compliance(dir, 0.1)
}

/// [`flexible_with_residual`] with a residual of `share` of the modes' part
/// (0: the modes' own sum, whose residual is round-off).
fn flexible_with_compliance(dir: &Path, share: f64) -> String {
    let table = flexible_files(dir, 1.0, 1.0);
    let cfg = read(dir, &with_foundation(&table, true)).expect("reads");
    let isolator_model::config::FoundationKind::Modal(m) = &cfg.foundation.kind else {
        panic!("modal")
    };
    let modal = m.data.modal_static_compliance();
    let scale = modal.iter().fold(0.0, |a: f64, x| a.max(x.abs()));
    let mut rng = test_support::Lcg::new(3);
    let b = nalgebra::DMatrix::from_fn(18, 18, |_, _| rng.centred());
    let extra = (&b * b.transpose() / 18.0 + nalgebra::DMatrix::identity(18, 18) * 0.5) * (share * scale);
    let mut csv = String::from("# the frame's static compliance at the joints, m/N\n");
    for a in 0..18 {
        let row: Vec<String> = (0..18)
            .map(|c| format!("{:e}", modal[(a, c)] + extra[(a, c)]))
            .collect();
        csv.push_str(&row.join(", "));
        csv.push('\n');
    }
    std::fs::write(dir.join("frame-static.csv"), csv).expect("write the compliance");
    format!("{table}static_compliance = \"frame-static.csv\"\n")
}

/// `|a − b| / max|b|` over six complex amplitudes.
fn off(a: &[C64], b: &[C64]) -> f64 {
    let scale = b.iter().map(|z| z.norm()).fold(0.0, f64::max);
    a.iter().zip(b).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max) / scale
}

#[test]
fn the_time_domain_of_a_modal_foundation_is_its_mobility_model() {
    use isolator_model::statespace::{Realisation, response_vector};
    use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
    use std::sync::Arc;
    let dir = scratch("time");
    let frame = flexible_files(&dir, 1.0, 1.0);
    let residual = flexible_with_residual(&dir);
    // a static compliance that is the kept modes' own sum: its residual is
    // round-off of either sign, which the time domain must take as none
    // (inverted, it would be springs of ±1e22 N/m: poles far in the right
    // half-plane)
    let own = {
        let sub = dir.join("own");
        std::fs::create_dir_all(&sub).expect("a folder");
        flexible_with_compliance(&sub, 0.0).replace("\"frame", "\"own/frame")
    };
    let plate = plate_files(
        &dir,
        Units {
            length: 1.0,
            force: 1.0,
        },
        1.0,
        "\"none\"",
    );
    let masses = "joint_masses = [0.3, 0.2, 0.2, 0.1, 0.1, 0.1]\n";
    for (name, table, states) in [
        ("frame", frame.clone(), 2 * 18),
        ("frame with its modes' own compliance", own, 2 * 18),
        ("frame with joint masses", format!("{frame}{masses}"), 2 * 18),
        ("frame with a residual", residual.clone(), 2 * 18 + 6),
        // the joints' 18 directions as DOFs of their own on the residual spring
        (
            "frame with a residual and joint masses",
            format!("{residual}{masses}"),
            2 * (18 + 18),
        ),
        ("plate as modal data", plate, 2 * 36 + 6),
    ] {
        let model = Model::new(&read(&dir, &with_foundation(&table, true)).expect("reads")).expect("assembles");
        let real = Realisation::new(&model).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(real.n_states(), states, "{name}");
        // what the FMU declares before it assembles: these and the three energies
        assert_eq!(
            isolator_model::dynamics::state_count(isolator_model::dynamics::Which::Isolator, &model),
            states + 3,
            "{name}"
        );
        let s = &model.geometry.S;
        // the realisation's frequency response is the 3-D mobility model's:
        // its joint rows are the bottom ends' velocities and forces along the limbs
        for f in FREQS {
            let r = model.solve(f, &general_force()).expect("solves");
            let y = response_vector(&real, f, &general_force()).expect("responds");
            let along: Vec<C64> = (0..6)
                .map(|i| (0..3).map(|k| r.joint_velocity_xyz[i][k] * s[i][k]).sum())
                .collect();
            let part = |k: usize| y.rows(6 * k, 6).iter().copied().collect::<Vec<C64>>();
            for (what, got, want) in [
                ("v_S", part(0), r.source_velocity.iter().copied().collect::<Vec<_>>()),
                ("f", part(1), r.axial_force.iter().copied().collect()),
                ("S·v_A", part(2), along),
                ("F_C", part(3), r.axial_force_bottom.iter().copied().collect()),
            ] {
                let e = off(&got, &want);
                assert!(e < 1e-9, "{name}: {what} at {f} Hz off by {e:e}");
            }
        }
        // its inputs 7–12, forces on the foundation along the limbs, as the
        // coupled mobility Γ over the joints' three directions gives them
        // (the frequency domain's dual assembly): the source's twist and the
        // joints' velocities along the limbs under f S_i at joint i
        for f in [5.0, 61.0, 200.0] {
            let (g, h) = (
                model.coupled_mobility_matrix(f).expect("Γ"),
                real.frequency_response(f).expect("H"),
            );
            for i in 0..6 {
                let from_i = |row: usize| (0..3).map(|k| g[(row, 6 + 3 * i + k)] * s[i][k]).sum::<C64>();
                let want: Vec<C64> = (0..6)
                    .map(from_i)
                    .chain((0..6).map(|j| (0..3).map(|l| from_i(6 + 3 * j + l) * s[j][l]).sum::<C64>()))
                    .collect();
                let got: Vec<C64> = (0..6).chain(12..18).map(|r| h[(r, 6 + i)]).collect();
                let e = off(&got, &want);
                assert!(e < 1e-9, "{name}: input {} at {f} Hz off by {e:e}", 7 + i);
            }
        }
        // the exact stepper on its steady state: the mobility model at every
        // step, and the energy into the foundation the 3-D P_out times t
        let f0 = 61.0;
        let amplitude = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
        let r = model
            .solve(f0, &nalgebra::Vector6::from_fn(|k, _| C64::new(amplitude[k], 0.0)))
            .expect("solves");
        let td = Arc::new(
            TimeDomainModel::new(
                &model,
                Some(CosineExcitation {
                    frequency_hz: f0,
                    amplitude,
                }),
            )
            .expect("a time-domain model"),
        );
        let mut st = Stepper::new(td, 0.0, [0.0; 6], true);
        let mut worst: f64 = 0.0;
        for _ in 0..250 {
            st.step(1.0 / (f0 * 25.0));
            let o = st.outputs();
            let rot = C64::from_polar(1.0, 2.0 * std::f64::consts::PI * f0 * st.time());
            for (got, amp) in [(o.source_velocity, r.source_velocity), (o.axial_force, r.axial_force)] {
                let scale = amp.iter().map(|z| z.norm()).fold(0.0, f64::max);
                for i in 0..6 {
                    worst = worst.max((got[i] - (amp[i] * rot).re).abs() / scale);
                }
            }
        }
        assert!(worst < 1e-8, "{name}: the steady state off by {worst:e}");
        let (o, t) = (st.outputs(), st.time());
        for (what, e, p) in [
            ("E_in", o.energy_in, r.power_in),
            ("E_out", o.energy_out, r.power_out),
            ("E_diss", o.energy_dissipated, r.power_dissipated),
        ] {
            let e = (e - p * t).abs() / (r.power_in * t);
            assert!(e < 1e-8, "{name}: {what} off by {e:e} of E_in");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_plates_time_domain_through_the_modal_path_is_the_plates() {
    use isolator_model::statespace::Realisation;
    let dir = scratch("time-plate");
    let table = plate_files(
        &dir,
        Units {
            length: 1.0,
            force: 1.0,
        },
        1.0,
        "\"none\"",
    );
    let modal = Model::new(&read(&dir, &with_foundation(&table, true)).expect("reads")).expect("assembles");
    let mut cfg = paper();
    cfg.foundation.joint_masses = isolator_model::config::JointMasses::None;
    let plate = Model::new(&cfg).expect("paper");
    let (a, b) = (
        Realisation::new(&modal).expect("modal"),
        Realisation::new(&plate).expect("plate"),
    );
    // the same poles, to 1e-9 of each plus what an eigensolver promises
    // absolutely (ε ‖A‖: the fastest pole sets the scale); the joint rows
    // differ by S_iz (along the limb against transverse)
    let (pa, pb) = (a.poles().expect("poles"), b.poles().expect("poles"));
    assert_eq!(pa.len(), pb.len());
    let fastest = pb.iter().map(|p| p.s.norm()).fold(0.0, f64::max);
    for (x, y) in pa.iter().zip(&pb) {
        let e = (x.s - y.s).norm();
        assert!(
            e < 1e-9 * y.s.norm() + 1e-12 * fastest,
            "pole {} vs {}: {e:e}",
            x.s,
            y.s
        );
    }
    for f in FREQS {
        let (ha, hb) = (a.frequency_response(f).expect("H"), b.frequency_response(f).expect("H"));
        for row in 0..24 {
            // joint rows: along = S_iz × transverse velocity; F_C = f against S_iz f
            let i = row % 6;
            let factor = match row / 6 {
                2 => plate.d[i],
                3 => 1.0 / plate.d[i],
                _ => 1.0,
            };
            let scale = (0..6)
                .map(|c| hb[(row, c)].norm() * factor.abs())
                .fold(1e-300, f64::max);
            for c in 0..6 {
                let e = (ha[(row, c)] - hb[(row, c)] * factor).norm() / scale;
                assert!(e < 1e-9, "{f} Hz, H[{row}, {c}] off by {e:e}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn held_inputs_on_a_modal_foundation_step_exactly() {
    use isolator_model::statespace::Realisation;
    use isolator_model::timedomain::{Stepper, TimeDomainModel};
    use nalgebra::{DMatrix, DVector};
    use std::sync::Arc;
    let dir = scratch("held");
    let frame = flexible_files(&dir, 1.0, 1.0);
    let residual = flexible_with_residual(&dir);
    for (name, table) in [
        (
            "joint masses",
            format!("{frame}joint_masses = [0.3, 0.2, 0.2, 0.1, 0.1, 0.1]\n"),
        ),
        ("a residual", residual.clone()),
        (
            "a residual and joint masses",
            format!("{residual}joint_masses = [0.3, 0.2, 0.2, 0.1, 0.1, 0.1]\n"),
        ),
    ] {
        let model = Model::new(&read(&dir, &with_foundation(&table, true)).expect("reads")).expect("assembles");
        // the zero-order hold from the dense first-order form, exp([[A, B], [0, 0]] h)
        // (the stepper goes through the real modal form instead)
        let real = Realisation::new(&model).expect("a realisation");
        let (cy, dy) = real.output_matrices();
        let n = real.n_states();
        let h = 2e-3;
        let mut m = DMatrix::zeros(n + 6, n + 6);
        m.view_mut((0, 0), (n, n)).copy_from(&(&real.A * h));
        m.view_mut((0, n), (n, 6)).copy_from(&(real.B.columns(0, 6) * h));
        let e = m.exp();
        let (phi, gam) = (e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, 6)).into_owned());
        let td = Arc::new(TimeDomainModel::new(&model, None).expect("a time-domain model"));
        let mut s = Stepper::new(td, 0.0, [0.0; 6], false);
        let mut x = DVector::zeros(n);
        let mut rng = test_support::Lcg::new(11);
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        let mut u = [0.0; 6];
        for step in 0..400 {
            if step % 25 == 0 {
                u = std::array::from_fn(|k| if k < 3 { 20.0 } else { 1.0 } * rng.centred());
                s.set_input(u);
            }
            let uv = DVector::from_row_slice(&u);
            x = &phi * &x + &gam * &uv;
            s.step(h);
            let y = &cy * &x + dy.columns(0, 6) * &uv;
            let o = s.outputs();
            for i in 0..6 {
                for (a, b) in [
                    (o.source_velocity[i], y[i]),
                    (o.axial_force[i], y[6 + i]),
                    (o.joint_velocity[i], y[12 + i]),
                    (o.joint_force[i], y[18 + i]),
                ] {
                    worst = worst.max((a - b).abs());
                    scale = scale.max(b.abs());
                }
            }
        }
        assert!(worst < 1e-9 * scale, "{name}: off by {worst:e} of {scale:e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_self_contained_copy_reads_as_the_original() {
    let dir = scratch("portable");
    let table = flexible_with_residual(&dir) + "modes = 9\ndamping_ratio = 0.03\n";
    let text = with_foundation(&table, true);
    let cfg = read(&dir, &text).expect("reads");
    let (copy, files) = cfg.self_contained(&text).expect("self-contained");
    assert_eq!(files.len(), 2, "the modes and the static compliance");
    // elsewhere, the original files gone from view
    let there = scratch("portable-copy");
    for (name, contents) in &files {
        std::fs::write(there.join(name), contents).expect("write");
    }
    let back = read(&there, &copy).expect("the copy reads");
    let (a, b) = match (&cfg.foundation.kind, &back.foundation.kind) {
        (isolator_model::config::FoundationKind::Modal(a), isolator_model::config::FoundationKind::Modal(b)) => {
            (&a.data, &b.data)
        }
        _ => panic!("modal"),
    };
    assert_eq!(a.numbers, b.numbers);
    assert_eq!(a.numbers.len(), 9);
    assert_eq!(a.shapes, b.shapes, "shapes to the bit");
    assert_eq!(a.zeta, b.zeta);
    assert_eq!(a.nodes, b.nodes);
    assert_eq!(a.static_compliance, b.static_compliance, "compliance to the bit");
    for (x, y) in a.omega.iter().zip(&b.omega) {
        assert!((x - y).abs() <= 4.0 * f64::EPSILON * x, "{x} vs {y}");
    }
    let (ma, mb) = (Model::new(&cfg).expect("model"), Model::new(&back).expect("model"));
    for f in FREQS {
        let (ra, rb) = (
            ma.solve(f, &general_force()).expect("solves"),
            mb.solve(f, &general_force()).expect("solves"),
        );
        assert!(rel(&ra.source_velocity, &rb.source_velocity) < 1e-13, "{f} Hz");
        assert!(rel_scalar(ra.power_out, rb.power_out) < 1e-12, "{f} Hz");
    }
    // the text's other keys, comments included, are as they were
    assert!(copy.contains("modes = 9") && copy.contains("# N/m"), "{copy}");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&there).ok();
}

/// The state-space matrices `(A, B, C)` of a foundation component, read
/// column by column from its exact directional derivatives
/// (`A δx + B δu`, `C δx`).
fn component_matrices(
    d: &mut isolator_model::dynamics::FoundationDynamics,
) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
    use isolator_model::dynamics::Dynamics;
    let n = d.n_states();
    let (mut a, mut b, mut c) = (
        nalgebra::DMatrix::zeros(n, n),
        nalgebra::DMatrix::zeros(n, 18),
        nalgebra::DMatrix::zeros(18, n),
    );
    let u = [0.0; 18];
    let (mut rate, mut y) = (vec![0.0; n], vec![0.0; 18]);
    for k in 0..n + 18 {
        let mut dx = vec![0.0; n];
        let mut du = [0.0; 18];
        if k < n {
            dx[k] = 1.0;
        } else {
            du[k - n] = 1.0;
        }
        d.directional(&u, &dx, &du, &mut rate, &mut y);
        for r in 0..n {
            if k < n {
                a[(r, k)] = rate[r];
            } else {
                b[(r, k - n)] = rate[r];
            }
        }
        if k < n {
            for r in 0..18 {
                c[(r, k)] = y[r];
            }
        } else {
            assert!(y.iter().all(|&x| x == 0.0), "no feedthrough");
        }
    }
    (a, b, c)
}

#[test]
fn a_modal_foundation_alone_is_its_mobility_in_three_directions() {
    use isolator_model::dynamics::{FoundationDynamics, Which, state_count};
    let dir = scratch("component");
    let frame = flexible_files(&dir, 1.0, 1.0);
    let residual = flexible_with_residual(&dir);
    let own = {
        let sub = dir.join("own");
        std::fs::create_dir_all(&sub).expect("a folder");
        flexible_with_compliance(&sub, 0.0).replace("\"frame", "\"own/frame")
    };
    let masses = "joint_masses = [0.4, 0.6, 0.5, 0.3, 0.7, 0.45]\n";
    // (table, states): without a residual the joint masses collapse onto the
    // 12 modes; with one the joints' 18 directions are DOFs of their own
    for (name, table, states) in [
        ("frame, massless joints", frame.clone(), 24),
        ("frame, joint masses", format!("{frame}{masses}"), 24),
        ("the modes' own compliance", own.clone(), 24),
        ("residual, joint masses", format!("{residual}{masses}"), 60),
    ] {
        let cfg = read(&dir, &with_foundation(&table, true)).expect(name);
        let model = Model::new(&cfg).expect(name);
        let Foundation::Modal(m) = &model.foundation else {
            panic!("modal")
        };
        let mut d = FoundationDynamics::new(&model, 0.0).expect(name);
        assert_eq!(
            (d.component().n_states(), state_count(Which::Foundation, &model)),
            (states, states),
            "{name}"
        );
        let (a, b, c) = component_matrices(&mut d);
        let n = a.nrows();
        let mut worst: f64 = 0.0;
        let mut in_plane: f64 = 0.0;
        for f in FREQS {
            let w = 2.0 * std::f64::consts::PI * f;
            let want = m.mobility_with_masses(w, &model.joint_mass).expect("mobility");
            let jw = nalgebra::DMatrix::<C64>::from_diagonal_element(n, n, C64::new(0.0, w));
            let lhs = jw - a.map(|x| C64::new(x, 0.0));
            let got = c.map(|x| C64::new(x, 0.0)) * lhs.lu().solve(&b.map(|x| C64::new(x, 0.0))).expect("regular");
            let scale = biggest(want.iter());
            worst = worst.max(block_off(18, |i, j| got[(i, j)], |i, j| want[(i, j)], scale));
            // a force along x moves the joints along z too: all three directions live
            in_plane = in_plane.max(got[(2, 0)].norm() / scale);
        }
        assert!(worst < 1e-9, "{name}: C(jω − A)⁻¹B against γ₃ off by {worst:e}");
        assert!(in_plane > 1e-3, "{name}: x-to-z coupling {in_plane:e}");
    }
    // a residual with a massless joint: the velocity would follow the
    // force's rate, refused naming the joint
    let cfg = read(&dir, &with_foundation(&residual, true)).expect("reads");
    let model = Model::new(&cfg).expect("the whole system has it");
    let e = FoundationDynamics::new(&model, 0.0).err().expect("refused");
    assert_eq!(e.path, "foundation.joint_masses[0]", "{e}");
}

#[test]
fn the_modal_foundation_alone_steps_ramps_exactly_and_couples_to_the_whole() {
    use isolator_model::components::{FoundationComponent, Mount, RigidSource};
    use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
    use nalgebra::Vector3;
    use std::sync::Arc;
    let dir = scratch("component-steps");
    let frame = flexible_files(&dir, 1.0, 1.0);
    let cfg = read(&dir, &with_foundation(&frame, true)).expect("reads");
    let model = Model::new(&cfg).expect("model");
    // one ramp step of h and four of h/4 agree to rounding
    let f0: [Vector3<f64>; 6] = std::array::from_fn(|i| Vector3::new(0.7 - 0.1 * i as f64, -0.2, 3.0 + i as f64));
    let rate: [Vector3<f64>; 6] = std::array::from_fn(|i| Vector3::new(-9.0, 40.0 * i as f64, 400.0 - 50.0 * i as f64));
    let at = |t: f64| -> [Vector3<f64>; 6] { std::array::from_fn(|i| f0[i] + rate[i] * t) };
    let h = 2e-3;
    let mut one = FoundationComponent::new(&model).expect("component");
    one.step_ramp(h, &f0, &rate);
    let mut four = FoundationComponent::new(&model).expect("component");
    for k in 0..4 {
        four.step_ramp(h / 4.0, &at(k as f64 * h / 4.0), &rate);
    }
    let (v1, v4) = (one.joint_velocities(), four.joint_velocities());
    let scale = v1.iter().map(|v| v.amax()).fold(0.0, f64::max);
    assert!(
        scale > 1e-6 && v1.iter().all(|v| v.x != 0.0 && v.y != 0.0),
        "it moves in its plane too"
    );
    for i in 0..6 {
        assert!(
            (v1[i] - v4[i]).amax() < 1e-11 * scale,
            "joint {}: {} vs {}",
            i + 1,
            v1[i],
            v4[i]
        );
    }
    // source, mount and foundation coupled explicitly (Jacobi, held
    // values) converge to the whole system at first order in the step
    let amplitude = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
    let error = |h: f64| -> f64 {
        let exc = CosineExcitation {
            frequency_hz: 120.0,
            amplitude,
        };
        let td = Arc::new(TimeDomainModel::new(&model, Some(exc)).expect("time domain"));
        let mut mono = Stepper::new(td, 0.0, [0.0; 6], false);
        let mut source = RigidSource::new(&model, 120.0, amplitude).expect("source");
        let mut mount = Mount::new(&model).expect("mount");
        let mut found = FoundationComponent::new(&model).expect("foundation");
        // per group (axial forces, joint velocities along the limbs): the
        // largest difference and the largest value
        let (mut worst, mut scale) = ([0.0f64; 2], [0.0f64; 2]);
        for _ in 0..(0.05 / h).round() as usize {
            let vb = source.joint_velocities();
            let va = found.joint_velocities();
            let f = mount.forces(&vb, &va);
            let o = mono.outputs();
            for i in 0..6 {
                // the whole system's joint velocity is along the limb
                let along = model.geometry.S[i].dot(&va[i]);
                for (g, (x, y)) in [(f.axial[i], o.axial_force[i]), (along, o.joint_velocity[i])]
                    .into_iter()
                    .enumerate()
                {
                    worst[g] = worst[g].max((x - y).abs());
                    scale[g] = scale[g].max(y.abs());
                }
            }
            source.step(h, &f.top, &[0.0; 6]);
            found.step(h, &f.bottom);
            mount.step(h, &vb, &va);
            mono.step(h);
        }
        (worst[0] / scale[0]).max(worst[1] / scale[1])
    };
    let errors: Vec<f64> = [4e-5, 2e-5, 1e-5].iter().map(|&h| error(h)).collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((0.8..1.3).contains(&order), "observed order {order} from {errors:?}");
    }
    assert!(errors[2] < 0.01, "at h = 1e-5 s: {}", errors[2]);
}

/// The sweep's passes over the modes take four frequencies at a time (the
/// command's with the joints' z components alone): every point keeps the
/// bits of its own `solve`, wherever it falls in a pass, and a bad
/// frequency is reported as such.
#[test]
fn four_frequencies_per_pass_are_each_their_own_solve() {
    use isolator_model::sweep::{SweepPoint, sweep_into};
    let dir = scratch("passes");
    let table = flexible_files(&dir, 1.0, 1.0);
    let model = Model::new(&read(&dir, &with_foundation(&table, true)).expect("reads")).expect("assembles");
    let force = general_force();
    // 11 frequencies: two passes of four and three one by one; then shifted by one
    let freqs: Vec<f64> = (0..11).map(|k| 3.0 + 17.3 * k as f64).collect();
    for shift in [0usize, 1] {
        let fs = &freqs[shift..];
        let mut seen = 0;
        model
            .solve_each(fs, &force, |k, r| {
                let alone = model.solve(fs[k], &force).expect("solves");
                assert_eq!(format!("{:?}", r?), format!("{alone:?}"), "point {k} of the passes");
                seen += 1;
                Ok::<(), isolator_model::Error>(())
            })
            .expect("solves");
        assert_eq!(seen, fs.len());
        let mut out = vec![SweepPoint::default(); fs.len()];
        sweep_into(&model, &force, fs, &mut out).expect("sweeps");
        for (k, p) in out.iter().enumerate() {
            let want = SweepPoint::from(&model.solve(fs[k], &force).expect("solves"));
            assert_eq!(format!("{p:?}"), format!("{want:?}"), "sweep point {k}");
        }
    }
    let mut bad = freqs.clone();
    bad[5] = -1.0;
    let mut out = vec![SweepPoint::default(); bad.len()];
    let e = sweep_into(&model, &force, &bad, &mut out).expect_err("a negative frequency");
    assert_eq!(e.path, "frequency", "{e}");
}

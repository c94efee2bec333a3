//! A foundation given by its normal modes (`[foundation] kind = "modal"`,
//! docs/foundations.md): a finite-element or test model's universal file
//! read at the six joint nodes, in SI, the shapes mass-normalised, the
//! three translations of each joint kept (a frame or a deck is not rigid in
//! its own plane), with an optional static compliance at the joints for the
//! residual flexibility of the modes left out.

use crate::error::Error;
use crate::uff::UffModal;
use nalgebra::{SMatrix, Vector3};
use std::path::{Path, PathBuf};

/// The 18 joint directions: x, y, z of A1, then of A2, … (the order of
/// the static compliance's rows and columns).
pub const JOINT_DOFS: usize = 18;

/// An 18×18 real matrix over [`JOINT_DOFS`].
pub type M18 = SMatrix<f64, JOINT_DOFS, JOINT_DOFS>;

/// The modal data at the joints, as the model uses them.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalData {
    /// The file's mode numbers, of the modes kept (lowest frequency first).
    pub numbers: Vec<i64>,
    /// Natural frequencies ω_r, rad/s.
    pub omega: Vec<f64>,
    /// Viscous damping ratios ζ_r: `d_r = ω_r² − ω² + 2jζ_r ω_r ω`.
    pub zeta: Vec<f64>,
    /// Mass-normalised translations at the joints, `shapes[r][i]` at A_i:
    /// the file's shape over √(modal mass), in 1/√kg, so that
    /// `Σ_r φ_r φ_rᵀ/ω_r²` is a compliance in m/N.
    pub shapes: Vec<[Vector3<f64>; 6]>,
    /// The joint nodes' coordinates, m.
    pub nodes: [Vector3<f64>; 6],
    /// The static compliance between the joints' 18 directions, m/N, if
    /// given (the residual flexibility is this minus the kept modes' share).
    pub static_compliance: Option<M18>,
}

/// `[foundation] kind = "modal"` as read.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalConfig {
    /// The universal file, as resolved.
    pub file: PathBuf,
    /// The node labels of A1…A6.
    pub joint_nodes: [i64; 6],
    /// `modes = N`: the lowest N kept (all if `None`).
    pub modes: Option<usize>,
    /// `damping_ratio`: every mode's ζ, replacing the file's, if given.
    pub damping_ratio: Option<f64>,
    /// `static_compliance = "file.csv"`, as resolved, if given.
    pub static_compliance_file: Option<PathBuf>,
    /// What the files hold at the joints.
    pub data: ModalData,
}

/// The universal file of a self-contained copy ([`ModalConfig::portable_files`]).
pub const PORTABLE_FILE: &str = "foundation.unv";

/// The static compliance of a self-contained copy.
pub const PORTABLE_COMPLIANCE: &str = "static_compliance.csv";

impl ModalConfig {
    /// What the model uses of this foundation, as files of their own (an
    /// FMU carries them in its resources): a universal file of the six
    /// joint nodes and the kept modes — SI, mass-normalised, the damping
    /// ratios in use, the file's mode numbers, every digit — and the static
    /// compliance as CSV (`None` without one). Read back they give the
    /// same modal data, the frequencies to the round-off of their trip
    /// through hertz (a test); the original files may then be gone.
    pub fn portable_files(&self) -> (String, Option<String>) {
        let d = &self.data;
        let nodes: Vec<(i64, [f64; 3])> = (0..6).map(|i| (self.joint_nodes[i], d.nodes[i].into())).collect();
        let modes: Vec<crate::uff::UffMode> = (0..d.omega.len())
            .map(|r| crate::uff::UffMode {
                number: d.numbers[r],
                frequency_hz: d.omega[r] / (2.0 * std::f64::consts::PI),
                modal_mass: 1.0,
                damping_ratio: d.zeta[r],
                hysteretic: 0.0,
                shape: (0..6).map(|i| (self.joint_nodes[i], d.shapes[r][i].into())).collect(),
                line: 0,
            })
            .collect();
        let si = crate::uff::Units {
            length: 1.0,
            force: 1.0,
        };
        let unv = crate::uff::write(si, &nodes, &modes);
        let csv = d.static_compliance.map(|g| {
            let mut t =
                String::from("# static compliance at the joints, m/N: rows and columns x, y, z of A1, then A2, ...\n");
            for a in 0..JOINT_DOFS {
                let row: Vec<String> = (0..JOINT_DOFS).map(|b| format!("{:e}", g[(a, b)])).collect();
                t.push_str(&row.join(", "));
                t.push('\n');
            }
            t
        });
        (unv, csv)
    }
}

/// The most modes one foundation keeps.
pub const MAX_MODES: usize = 20_000;

impl ModalData {
    /// The modal data of `uff` at `joint_nodes`: the lowest `modes` (all
    /// if `None`), SI (dataset 164's factors), shapes divided by √(modal
    /// mass), ζ replaced by `damping_ratio` if given. `file` names the
    /// universal file in errors.
    pub fn from_uff(
        uff: &UffModal,
        joint_nodes: &[i64; 6],
        modes: Option<usize>,
        damping_ratio: Option<f64>,
    ) -> Result<ModalData, Error> {
        let Some(units) = uff.units else {
            return Err(Error::field(
                "foundation.file",
                "no units dataset (164): the nodes, shapes and modal masses could be in any units; \
                 add a dataset 164 (SI: code 1 with the factors 1)",
            ));
        };
        let mut nodes = [Vector3::zeros(); 6];
        for (i, id) in joint_nodes.iter().enumerate() {
            let Some(x) = uff.nodes.get(id) else {
                return Err(Error::field(
                    format!("foundation.joint_nodes[{i}]"),
                    format!(
                        "node {id} (joint A{}) is not among the file's {} nodes (datasets 15 or 2411)",
                        i + 1,
                        uff.nodes.len()
                    ),
                ));
            };
            nodes[i] = Vector3::from(*x) / units.length;
        }
        if modes.is_none() && uff.modes.len() > MAX_MODES {
            return Err(Error::field(
                "foundation.modes",
                format!(
                    "the file has {} modes, more than {MAX_MODES}: keep the lowest with modes = N",
                    uff.modes.len()
                ),
            ));
        }
        if damping_ratio.is_none()
            && let Some(m) = uff.modes.iter().find(|m| m.hysteretic != 0.0 && m.damping_ratio == 0.0)
        {
            return Err(Error {
                origin: None,
                path: format!("dataset 55 (mode {})", m.number),
                line: Some(m.line),
                reason: format!(
                    "the mode gives a hysteretic damping ratio ({}) and no viscous one; the model takes viscous \
                     ratios: give foundation.damping_ratio",
                    m.hysteretic
                ),
            });
        }
        let mut order: Vec<usize> = (0..uff.modes.len()).collect();
        order.sort_by(|&a, &b| uff.modes[a].frequency_hz.total_cmp(&uff.modes[b].frequency_hz));
        let keep = modes.unwrap_or(order.len());
        if keep > order.len() {
            return Err(Error::field(
                "foundation.modes",
                format!("the file has {} normal modes, {keep} asked for", order.len()),
            ));
        }
        let mut data = ModalData {
            numbers: Vec::with_capacity(keep),
            omega: Vec::with_capacity(keep),
            zeta: Vec::with_capacity(keep),
            shapes: Vec::with_capacity(keep),
            nodes,
            static_compliance: None,
        };
        let mass_factor = units.mass();
        for &k in order.iter().take(keep) {
            let m = &uff.modes[k];
            let scale = 1.0 / (units.length * (m.modal_mass / mass_factor).sqrt());
            let mut shape = [Vector3::zeros(); 6];
            for (i, id) in joint_nodes.iter().enumerate() {
                let Some(v) = m.shape.get(id) else {
                    return Err(Error {
                        origin: None,
                        path: format!("dataset 55 (mode {})", m.number),
                        line: Some(m.line),
                        reason: format!("the mode gives no values at node {id} (joint A{})", i + 1),
                    });
                };
                shape[i] = Vector3::from(*v) * scale;
                if !shape[i].iter().all(|x| x.is_finite()) {
                    return Err(Error {
                        origin: None,
                        path: format!("dataset 55 (mode {})", m.number),
                        line: Some(m.line),
                        reason: "the mass-normalised shape leaves double precision".into(),
                    });
                }
            }
            data.numbers.push(m.number);
            data.omega.push(2.0 * std::f64::consts::PI * m.frequency_hz);
            data.zeta.push(damping_ratio.unwrap_or(m.damping_ratio));
            data.shapes.push(shape);
        }
        Ok(data)
    }

    /// The modes' share of the static compliance, `Σ_r φ_r φ_rᵀ/ω_r²`, m/N.
    pub fn modal_static_compliance(&self) -> M18 {
        let mut s = M18::zeros();
        for (phi, w) in self.shapes.iter().zip(&self.omega) {
            let v: SMatrix<f64, JOINT_DOFS, 1> = SMatrix::from_fn(|k, _| phi[k / 3][k % 3]);
            s += v * v.transpose() / (w * w);
        }
        s
    }

    /// Checks the static compliance against the modes: a compliance has no
    /// negative diagonal entry, and what the kept modes leave of it, the
    /// residual R, is positive semi-definite (the modes left out can only
    /// add flexibility) to 1e-9 of G's largest entry. A G in the wrong
    /// units (mm/N for m/N) or of another structure fails here.
    pub fn check_static_compliance(&self) -> Result<(), Error> {
        let Some(g) = &self.static_compliance else {
            return Ok(());
        };
        let scale = g.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if let Some(k) = (0..JOINT_DOFS).find(|&k| g[(k, k)] < 0.0) {
            return Err(Error::field(
                "foundation.static_compliance",
                format!(
                    "its diagonal entry {} ({} of A{}) is negative: {:e} m/N",
                    k + 1,
                    ["x", "y", "z"][k % 3],
                    k / 3 + 1,
                    g[(k, k)]
                ),
            ));
        }
        let r = self.residual();
        let r = (r + r.transpose()) * 0.5;
        let low = r.symmetric_eigenvalues().iter().fold(f64::INFINITY, |a, &x| a.min(x));
        if low.is_nan() || low < -1e-9 * scale {
            return Err(Error::field(
                "foundation.static_compliance",
                format!(
                    "the kept modes alone are more flexible at the joints than this static compliance: the \
                     residual G − Σ φφᵀ/ω² has the eigenvalue {low:.3e} m/N (G's largest entry {scale:.3e} m/N); \
                     check its units (m/N) and that it is the same structure at the same joints"
                ),
            ));
        }
        Ok(())
    }

    /// The residual flexibility of the modes left out,
    /// `R = G_st − Σ_r φ_r φ_rᵀ/ω_r²` (zero without a static compliance).
    pub fn residual(&self) -> M18 {
        match &self.static_compliance {
            Some(g) => g - self.modal_static_compliance(),
            None => M18::zeros(),
        }
    }
}

/// Checks the bottom joints `bottom` against the joint nodes of `m` (to
/// 1e-6 m: the file and the description must describe the same joints).
pub fn check_joints(bottom: &[Vector3<f64>; 6], m: &ModalConfig) -> Result<(), Error> {
    for (i, (b, n)) in bottom.iter().zip(&m.data.nodes).enumerate() {
        let off = (b - n).norm();
        if off > 1e-6 {
            return Err(Error::field(
                format!("joints.bottom[{i}]"),
                format!(
                    "A{} at {:?} m is {off:.3e} m from its node {} at {:?} m in {} (more than 1e-6 m); \
                     give the node's coordinates or leave joints.bottom out",
                    i + 1,
                    b.as_slice(),
                    m.joint_nodes[i],
                    n.as_slice(),
                    m.file.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Reads an 18×18 static compliance (m/N): 18 rows of 18 comma-separated
/// numbers, `#` comment lines, the directions x, y, z of A1, then A2, …
pub fn read_compliance(path: &Path) -> Result<M18, Error> {
    let origin = path.display().to_string();
    let text = crate::config::read_text(path, crate::config::MAX_CONFIG_BYTES)
        .map_err(|e| Error::field("foundation.static_compliance", e).with_origin(&origin))?;
    parse_compliance(&text).map_err(|e| e.with_origin(&origin))
}

/// [`read_compliance`] of a text.
pub fn parse_compliance(text: &str) -> Result<M18, Error> {
    let mut m = M18::zeros();
    let mut row = 0;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let at = |reason: String| Error {
            origin: None,
            path: "foundation.static_compliance".into(),
            line: Some(n + 1),
            reason,
        };
        if row == JOINT_DOFS {
            return Err(at(format!("more than {JOINT_DOFS} rows")));
        }
        let cells: Vec<&str> = t.split(',').map(str::trim).collect();
        if cells.len() != JOINT_DOFS {
            return Err(at(format!("expected {JOINT_DOFS} numbers, got {}", cells.len())));
        }
        for (j, c) in cells.iter().enumerate() {
            let v: f64 = c
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| at(format!("column {}: \"{c}\" is not a finite number", j + 1)))?;
            m[(row, j)] = v;
        }
        row += 1;
    }
    if row != JOINT_DOFS {
        return Err(Error::field(
            "foundation.static_compliance",
            format!("expected {JOINT_DOFS} rows (x, y, z of A1…A6), got {row}"),
        ));
    }
    let asym = (0..JOINT_DOFS)
        .flat_map(|i| (0..JOINT_DOFS).map(move |j| (i, j)))
        .map(|(i, j)| (m[(i, j)] - m[(j, i)]).abs())
        .fold(0.0, f64::max);
    let scale = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if asym > 1e-6 * scale {
        return Err(Error::field(
            "foundation.static_compliance",
            format!("not symmetric (a static compliance is, by reciprocity): |G_ij − G_ji| up to {asym:.3e} m/N"),
        ));
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uff::{UffMode, Units, write};
    use std::collections::BTreeMap;

    /// Six nodes 100 mm apart and one mode, in millimetres, newtons and
    /// seconds (mass in tonnes, N·s²/mm), written out by hand.
    fn mm_file(modal_mass: f64, hysteretic: f64, zeta: f64) -> UffModal {
        let nodes: Vec<(i64, [f64; 3])> = (1..=6).map(|n| (n, [100.0 * n as f64, -50.0, 0.0])).collect();
        let shape: BTreeMap<i64, [f64; 3]> = (1..=6).map(|n| (n, [10.0, 0.0, -2.0 * n as f64])).collect();
        let mode = UffMode {
            number: 7,
            frequency_hz: 12.5,
            modal_mass,
            damping_ratio: zeta,
            hysteretic,
            shape,
            line: 0,
        };
        UffModal::parse(&write(
            Units {
                length: 1000.0,
                force: 1.0,
            },
            &nodes,
            &[mode],
        ))
        .expect("reads")
    }

    #[test]
    fn units_and_modal_mass_give_si_mass_normalised_shapes() {
        // 2 t = 2000 kg of modal mass; 10 mm of x at node 1 = 0.01 m
        let d = ModalData::from_uff(&mm_file(2.0, 0.0, 0.01), &[1, 2, 3, 4, 5, 6], None, None).expect("data");
        assert_eq!(d.nodes[0], Vector3::new(0.1, -0.05, 0.0));
        let want = 0.01 / 2000f64.sqrt();
        assert!(
            (d.shapes[0][0].x - want).abs() <= 1e-15 * want,
            "{} vs {want}",
            d.shapes[0][0].x
        );
        assert!((d.shapes[0][5].z - (-0.012 / 2000f64.sqrt())).abs() <= 1e-15);
        assert_eq!((d.numbers[0], d.zeta[0]), (7, 0.01));
        assert!((d.omega[0] - 2.0 * std::f64::consts::PI * 12.5).abs() < 1e-12);
    }

    #[test]
    fn hysteretic_damping_alone_is_refused_unless_a_ratio_is_given() {
        let u = mm_file(1.0, 0.04, 0.0);
        let e = ModalData::from_uff(&u, &[1, 2, 3, 4, 5, 6], None, None).expect_err("refused");
        assert!(e.path.contains("mode 7") && e.reason.contains("hysteretic"), "{e}");
        let d = ModalData::from_uff(&u, &[1, 2, 3, 4, 5, 6], None, Some(0.02)).expect("the given ratio");
        assert_eq!(d.zeta[0], 0.02);
    }

    #[test]
    fn a_static_compliance_the_modes_exceed_is_refused() {
        let mut d = ModalData::from_uff(&mm_file(2.0, 0.0, 0.01), &[1, 2, 3, 4, 5, 6], None, None).expect("data");
        let modal = d.modal_static_compliance();
        // the modes' own share plus a little: a residual that is positive
        d.static_compliance = Some(modal + M18::identity() * 1e-9);
        d.check_static_compliance().expect("consistent");
        // the same in mm/N read as m/N (a thousandth): the modes exceed it
        d.static_compliance = Some((modal + M18::identity() * 1e-9) * 1e-3);
        let e = d.check_static_compliance().expect_err("refused");
        assert!(e.reason.contains("eigenvalue") && e.reason.contains("units"), "{e}");
        let mut g = modal + M18::identity() * 1e-9;
        g[(4, 4)] = -1e-9;
        d.static_compliance = Some(g);
        let e = d.check_static_compliance().expect_err("refused");
        assert!(e.reason.contains("y of A2") && e.reason.contains("negative"), "{e}");
    }
}

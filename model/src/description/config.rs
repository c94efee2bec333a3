//! Isolator descriptions as data: the TOML schema (docs/configuration.md), its
//! validation, and the paper preset embedded from `presets/paper.toml`.
//!
//! Every error names the field as a TOML path and, when the description came
//! from a file, the line where that field stands.

use crate::error::{Error, finite, non_negative, positive};
use crate::tabulated::TabulatedMobility;
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The paper preset (docs/model.md §2), as shipped in `presets/paper.toml`.
pub const PAPER_PRESET_TOML: &str = include_str!("../../../presets/paper.toml");

/// A reading of the paper preset: Table 1's stiffnesses as N/mm
/// (presets/paper-n-per-mm.toml, docs/table1.md).
pub const PAPER_N_PER_MM_TOML: &str = include_str!("../../../presets/paper-n-per-mm.toml");

/// The shipped presets, by name.
pub const PRESETS: [(&str, &str); 2] = [("paper", PAPER_PRESET_TOML), ("paper-n-per-mm", PAPER_N_PER_MM_TOML)];

/// Standard gravity used for the static preload (docs/model.md §2), m/s².
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Solid cylinder source standing on the plane of the top joints.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceConfig {
    /// Cylinder radius r_A, m.
    pub radius: f64,
    /// Cylinder height, m.
    pub height: f64,
    /// Density, kg/m³.
    pub density: f64,
    /// Centre of mass c, m; `None` puts it on the z axis, half a height above
    /// the plane of the top joints (docs/model.md §2).
    pub centre: Option<Vector3<f64>>,
}

/// One limb: spring ∥ damper, optionally with distributed mass (a rod).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbConfig {
    /// Index (0-based) of the top joint B_j the limb runs to (Eq. 9).
    pub top_joint: usize,
    /// Axial stiffness k_i, N/m.
    pub stiffness: f64,
    /// Axial damping c_i, N·s/m.
    pub damping: f64,
    /// Distributed mass m_l, kg; 0 for a massless spring-damper.
    pub mass: f64,
}

/// How the plate's modal damping is modelled (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DampingModel {
    /// `d_n = ω_n² − ω² + j η ω_n ω` (ζ = η/2); realisable in the time domain.
    Viscous,
    /// `d_n = ω_n²(1 + jη) − ω²`; frequency domain only.
    Hysteretic,
}

/// Concentrated masses at the bottom joints (paper §2.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointMasses {
    /// `m_i = f_i⁰ S_iz / g` from the static axial forces under the source's weight.
    Static,
    /// No joint masses.
    None,
    /// Given masses, kg.
    Given([f64; 6]),
}

/// The clamped circular plate foundation.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateConfig {
    /// Radius a, m.
    pub radius: f64,
    /// Thickness h, m.
    pub thickness: f64,
    /// Density ρ, kg/m³.
    pub density: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
    /// Loss factor η.
    pub loss_factor: f64,
    /// Modal damping model.
    pub damping_model: DampingModel,
    /// Number of modes kept (a degenerate pair is never split).
    pub modes: usize,
    /// Add the residual flexibility R of the modes left out.
    pub residual_flexibility: bool,
}

/// What the bottom joints stand on.
#[derive(Debug, Clone, PartialEq)]
pub enum FoundationKind {
    /// γ = 0.
    Rigid,
    /// Clamped thin circular plate (docs/model.md §3).
    ClampedPlate(PlateConfig),
    /// Normal modes read from a universal file at six joint nodes, the
    /// joints moving in three directions (docs/foundations.md).
    Modal(Box<crate::modal_foundation::ModalConfig>),
    /// A 6×6 joint mobility read from a CSV file, interpolated in frequency.
    Tabulated {
        /// The file, as resolved when the config was read.
        file: PathBuf,
        /// Its contents.
        data: TabulatedMobility,
    },
}

/// The foundation and its joint masses.
#[derive(Debug, Clone, PartialEq)]
pub struct FoundationConfig {
    /// The substructure.
    pub kind: FoundationKind,
    /// Masses added at the joints.
    pub joint_masses: JointMasses,
}

/// The harmonic excitation of the source (paper §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// Frequency, Hz.
    pub frequency: f64,
    /// Amplitude of F_S = [Fx, Fy, Fz, Mx, My, Mz] at the centre of mass (N, N·m).
    pub amplitude: [f64; 6],
}

/// One isolator, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct IsolatorConfig {
    /// Name of the description.
    pub name: String,
    /// The rigid source.
    pub source: SourceConfig,
    /// Top joints B1–B3, m (z down).
    pub top: [Vector3<f64>; 3],
    /// Bottom joints A1–A6, m, on the plate's mid-plane z = 0.
    pub bottom: [Vector3<f64>; 6],
    /// The six limbs.
    pub limbs: [LimbConfig; 6],
    /// `[limbs] preload_stiffness`: add the geometric stiffness of the static
    /// preload (the exact linearisation of the limbs' axial forces under the
    /// source's weight, docs/model.md §3.1); default false, the paper's model.
    pub preload_stiffness: bool,
    /// The foundation.
    pub foundation: FoundationConfig,
    /// The harmonic case.
    pub excitation: Excitation,
}

// ---------------------------------------------------------------------------
// Raw serde schema

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    name: Option<String>,
    source: RawSource,
    joints: RawJoints,
    limbs: RawLimbs,
    foundation: RawFoundation,
    excitation: Option<RawExcitation>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSource {
    radius: f64,
    height: f64,
    density: f64,
    centre: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoints {
    top: Vec<Vec<f64>>,
    bottom: Option<Vec<Vec<f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimbs {
    top_joint: Vec<i64>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    mass: Option<Vec<f64>>,
    preload_stiffness: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFoundation {
    kind: String,
    radius: Option<f64>,
    thickness: Option<f64>,
    density: Option<f64>,
    youngs_modulus: Option<f64>,
    poisson_ratio: Option<f64>,
    loss_factor: Option<f64>,
    damping_model: Option<String>,
    modes: Option<i64>,
    residual_flexibility: Option<bool>,
    joint_masses: Option<toml::Value>,
    file: Option<String>,
    joint_nodes: Option<Vec<i64>>,
    damping_ratio: Option<f64>,
    static_compliance: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExcitation {
    frequency: Option<f64>,
    amplitude: Option<Vec<f64>>,
}

fn exactly<const N: usize>(path: &str, what: &str, v: &[f64]) -> Result<[f64; N], Error> {
    if v.len() != N {
        return Err(Error::field(path, format!("expected {N} {what}, got {}", v.len())));
    }
    let mut out = [0.0; N];
    for (i, x) in v.iter().enumerate() {
        out[i] = finite(&format!("{path}[{i}]"), *x)?;
    }
    Ok(out)
}

fn points<const N: usize>(path: &str, v: &[Vec<f64>]) -> Result<[Vector3<f64>; N], Error> {
    if v.len() != N {
        return Err(Error::field(
            path,
            format!("expected {N} joints [x, y, z], got {}", v.len()),
        ));
    }
    let mut out = [Vector3::zeros(); N];
    for (i, p) in v.iter().enumerate() {
        let a: [f64; 3] = exactly(&format!("{path}[{i}]"), "coordinates [x, y, z]", p)?;
        out[i] = Vector3::from(a);
    }
    Ok(out)
}

/// The largest isolator description read (a real one is a few kB).
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// The largest tabulated foundation mobility read (10⁵ frequencies of the
/// 73 columns are about 180 MB).
pub const MAX_TABLE_BYTES: u64 = 256 << 20;

/// The largest experiment recording read (a 120 s test at 2 kHz with its
/// 14 channels is about 80 MB).
pub const MAX_RECORDING_BYTES: u64 = 1 << 30;

/// The text of `path`, at most `max` bytes (a device such as /dev/zero, or a
/// wrong file, is refused instead of read without bound: a NUL byte, which
/// no text holds, ends the read where it is met), as UTF-8; an encoding
/// error names its line and column.
pub fn read_text(path: &Path, max: u64) -> Result<String, String> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read the file: {e}"))?;
    let mut reader = file.take(max + 1);
    let mut bytes = Vec::new();
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let n = match reader.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(format!("cannot read the file: {e}")),
        };
        if let Some(k) = chunk[..n].iter().position(|&b| b == 0) {
            let at = bytes.len() + k;
            bytes.extend_from_slice(&chunk[..k]);
            let line = bytes.iter().filter(|b| **b == b'\n').count() + 1;
            return Err(format!(
                "not a text file: a NUL byte at byte {at} (line {line}); binary, or UTF-16 text (save it as UTF-8)"
            ));
        }
        bytes.extend_from_slice(&chunk[..n]);
    }
    if bytes.len() as u64 > max {
        return Err(format!("the file is larger than {max} bytes; is it the right file?"));
    }
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = good.iter().filter(|b| **b == b'\n').count() + 1;
        let col = good.iter().rev().take_while(|b| **b != b'\n').count() + 1;
        format!("not UTF-8 text: invalid byte at line {line}, column {col}")
    })
}

impl IsolatorConfig {
    /// `text` (this description's TOML) made self-contained: a modal
    /// foundation's data written as files of their own
    /// ([`crate::modal_foundation::ModalConfig::portable_files`]) and the
    /// text's `foundation.file` and `foundation.static_compliance` naming
    /// them, everything else of the text as it was. Returns the text and
    /// the files (name, contents) to place in the same folder; any other
    /// foundation keeps its text and needs no files.
    pub fn self_contained(&self, text: &str) -> Result<(String, Vec<(String, String)>), Error> {
        use crate::modal_foundation::{PORTABLE_COMPLIANCE, PORTABLE_FILE};
        let FoundationKind::Modal(m) = &self.foundation.kind else {
            return Ok((text.to_string(), Vec::new()));
        };
        let (unv, csv) = m.portable_files();
        let mut files = vec![(PORTABLE_FILE.to_string(), unv)];
        let compliance = match csv {
            Some(c) => {
                files.push((PORTABLE_COMPLIANCE.to_string(), c));
                PORTABLE_COMPLIANCE
            }
            None => "none",
        };
        let text = crate::edit::edit(
            text,
            &[
                ("foundation.file".into(), Some(PORTABLE_FILE.into())),
                ("foundation.static_compliance".into(), Some(compliance.into())),
            ],
        )?;
        Ok((text, files))
    }
    /// The paper preset (docs/model.md §2).
    pub fn paper() -> Self {
        Self::from_toml_str(PAPER_PRESET_TOML, "paper preset", None).expect("the embedded paper preset is valid")
    }

    /// Reads a config file; a tabulated foundation's file is resolved
    /// relative to the config's folder.
    pub fn from_file(path: &Path) -> Result<Self, Error> {
        let origin = path.display().to_string();
        let text = read_text(path, MAX_CONFIG_BYTES).map_err(|e| Error::field("", e).with_origin(&origin))?;
        Self::from_toml_str(&text, &origin, path.parent())
    }

    /// Parses and validates a TOML description. `origin` names it in errors;
    /// `base_dir` resolves relative file names (tabulated foundations).
    pub fn from_toml_str(text: &str, origin: &str, base_dir: Option<&Path>) -> Result<Self, Error> {
        let raw: RawConfig = toml::from_str(text).map_err(|e| toml_error(text, origin, &e))?;
        Self::from_raw(raw, base_dir).map_err(|e| attach_line(e, text, origin))
    }

    fn from_raw(raw: RawConfig, base_dir: Option<&Path>) -> Result<Self, Error> {
        let s = &raw.source;
        let centre = match &s.centre {
            None => None,
            Some(v) => Some(Vector3::from(exactly::<3>("source.centre", "coordinates", v)?)),
        };
        let source = SourceConfig {
            radius: positive("source.radius", s.radius)?,
            height: positive("source.height", s.height)?,
            density: positive("source.density", s.density)?,
            centre,
        };
        let top: [Vector3<f64>; 3] = points("joints.top", &raw.joints.top)?;
        let foundation = foundation_from_raw(&raw.foundation, base_dir)?;
        let bottom: [Vector3<f64>; 6] = match (&raw.joints.bottom, &foundation.kind) {
            // a modal foundation's nodes are checked against them in validate
            (Some(b), _) => points("joints.bottom", b)?,
            (None, FoundationKind::Modal(m)) => m.data.nodes,
            (None, _) => {
                return Err(Error::field(
                    "joints.bottom",
                    "missing: six bottom joints [x, y, z] (only a modal foundation's nodes can stand in for them)",
                ));
            }
        };

        let l = &raw.limbs;
        if l.top_joint.len() != 6 {
            return Err(Error::field(
                "limbs.top_joint",
                format!("expected 6 entries (one per limb), got {}", l.top_joint.len()),
            ));
        }
        let stiffness: [f64; 6] = exactly("limbs.stiffness", "entries (one per limb)", &l.stiffness)?;
        let damping: [f64; 6] = exactly("limbs.damping", "entries (one per limb)", &l.damping)?;
        let mass: [f64; 6] = match &l.mass {
            None => [0.0; 6],
            Some(m) => exactly("limbs.mass", "entries (one per limb)", m)?,
        };
        let mut limbs = [LimbConfig {
            top_joint: 0,
            stiffness: 0.0,
            damping: 0.0,
            mass: 0.0,
        }; 6];
        for i in 0..6 {
            let tj = l.top_joint[i];
            if !(1..=3).contains(&tj) {
                return Err(Error::field(
                    format!("limbs.top_joint[{i}]"),
                    format!("limb {}: top joint must be 1, 2 or 3, got {tj}", i + 1),
                ));
            }
            limbs[i] = LimbConfig {
                top_joint: (tj - 1) as usize,
                stiffness: positive(&format!("limbs.stiffness[{i}]"), stiffness[i])?,
                damping: non_negative(&format!("limbs.damping[{i}]"), damping[i])?,
                mass: non_negative(&format!("limbs.mass[{i}]"), mass[i])?,
            };
        }

        let excitation = match &raw.excitation {
            None => Excitation {
                frequency: 120.0,
                amplitude: [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
            },
            Some(e) => Excitation {
                frequency: positive("excitation.frequency", e.frequency.unwrap_or(120.0))?,
                amplitude: match &e.amplitude {
                    None => [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
                    Some(a) => exactly("excitation.amplitude", "entries [Fx, Fy, Fz, Mx, My, Mz]", a)?,
                },
            },
        };

        let cfg = IsolatorConfig {
            name: raw.name.clone().unwrap_or_else(|| "unnamed".to_string()),
            source,
            top,
            bottom,
            limbs,
            preload_stiffness: l.preload_stiffness.unwrap_or(false),
            foundation,
            excitation,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks what the schema alone cannot: coincident joints, zero-length
    /// limbs, bottom joints off the plate, a source whose centre is undefined.
    /// Called by every constructor; call it again after editing fields.
    pub fn validate(&self) -> Result<(), Error> {
        let s = &self.source;
        positive("source.radius", s.radius)?;
        positive("source.height", s.height)?;
        positive("source.density", s.density)?;
        // all nine joints distinct
        let mut all: Vec<(String, Vector3<f64>)> = Vec::with_capacity(9);
        for (j, p) in self.top.iter().enumerate() {
            all.push((format!("joints.top[{j}]"), *p));
        }
        for (i, p) in self.bottom.iter().enumerate() {
            all.push((format!("joints.bottom[{i}]"), *p));
        }
        let scale = all.iter().map(|(_, p)| p.norm()).fold(0.0, f64::max).max(1e-3);
        for a in 0..all.len() {
            for b in a + 1..all.len() {
                if (all[a].1 - all[b].1).norm() <= 1e-9 * scale {
                    return Err(Error::field(
                        all[b].0.clone(),
                        format!("coincides with {} at {:?}", all[a].0, all[b].1.as_slice()),
                    ));
                }
            }
        }
        // a modal foundation's joints are where its nodes are
        let on_mid_plane = !matches!(self.foundation.kind, FoundationKind::Modal(_));
        for (i, p) in self.bottom.iter().enumerate() {
            if on_mid_plane && p.z.abs() > 1e-9 * scale {
                return Err(Error::field(
                    format!("joints.bottom[{i}]"),
                    format!(
                        "bottom joint A{} must lie on the foundation's mid-plane z = 0, got z = {}",
                        i + 1,
                        p.z
                    ),
                ));
            }
        }
        if self.source.centre.is_none() {
            let z0 = self.top[0].z;
            if self.top.iter().any(|p| (p.z - z0).abs() > 1e-9 * scale) {
                return Err(Error::field(
                    "joints.top",
                    "the top joints are not in one horizontal plane, so the cylinder's base is undefined: \
                     make their z equal or give source.centre",
                ));
            }
        }
        for (i, l) in self.limbs.iter().enumerate() {
            if l.top_joint > 2 {
                return Err(Error::field(
                    format!("limbs.top_joint[{i}]"),
                    "top joint must be 1, 2 or 3",
                ));
            }
            positive(&format!("limbs.stiffness[{i}]"), l.stiffness)?;
            non_negative(&format!("limbs.damping[{i}]"), l.damping)?;
            non_negative(&format!("limbs.mass[{i}]"), l.mass)?;
            let len = (self.top[l.top_joint] - self.bottom[i]).norm();
            if len <= 1e-9 * scale {
                return Err(Error::field(
                    format!("limbs.top_joint[{i}]"),
                    format!("limb {} has zero length", i + 1),
                ));
            }
        }
        if let FoundationKind::ClampedPlate(p) = &self.foundation.kind {
            for (i, b) in self.bottom.iter().enumerate() {
                let r = (b.x * b.x + b.y * b.y).sqrt();
                if r >= p.radius {
                    return Err(Error::field(
                        format!("joints.bottom[{i}]"),
                        format!(
                            "bottom joint A{} at radius {r} m is not inside the clamped plate (foundation.radius = {} m)",
                            i + 1,
                            p.radius
                        ),
                    ));
                }
            }
        }
        if let FoundationKind::Modal(m) = &self.foundation.kind {
            crate::modal_foundation::check_joints(&self.bottom, m)?;
        }
        if let JointMasses::Given(m) = self.foundation.joint_masses {
            for (i, v) in m.iter().enumerate() {
                non_negative(&format!("foundation.joint_masses[{i}]"), *v)?;
            }
        }
        positive("excitation.frequency", self.excitation.frequency)?;
        for (i, a) in self.excitation.amplitude.iter().enumerate() {
            finite(&format!("excitation.amplitude[{i}]"), *a)?;
        }
        Ok(())
    }
}

/// A file named in a description: relative to the description's folder.
fn resolve(base_dir: Option<&Path>, name: &str) -> PathBuf {
    match base_dir {
        Some(d) if Path::new(name).is_relative() => d.join(name),
        _ => PathBuf::from(name),
    }
}

fn foundation_from_raw(f: &RawFoundation, base_dir: Option<&Path>) -> Result<FoundationConfig, Error> {
    const PLATE_KEYS: [&str; 9] = [
        "radius",
        "thickness",
        "density",
        "youngs_modulus",
        "poisson_ratio",
        "loss_factor",
        "damping_model",
        "modes",
        "residual_flexibility",
    ];
    let present = |k: &str| -> bool {
        match k {
            "radius" => f.radius.is_some(),
            "thickness" => f.thickness.is_some(),
            "density" => f.density.is_some(),
            "youngs_modulus" => f.youngs_modulus.is_some(),
            "poisson_ratio" => f.poisson_ratio.is_some(),
            "loss_factor" => f.loss_factor.is_some(),
            "damping_model" => f.damping_model.is_some(),
            "modes" => f.modes.is_some(),
            "residual_flexibility" => f.residual_flexibility.is_some(),
            "file" => f.file.is_some(),
            "joint_nodes" => f.joint_nodes.is_some(),
            "damping_ratio" => f.damping_ratio.is_some(),
            "static_compliance" => f.static_compliance.is_some(),
            _ => false,
        }
    };
    let not_for = |kind: &str, keys: &[&str]| -> Result<(), Error> {
        for k in keys {
            if present(k) {
                return Err(Error::field(
                    format!("foundation.{k}"),
                    format!("not used by kind = \"{kind}\"; remove it"),
                ));
            }
        }
        Ok(())
    };
    const MODAL_KEYS: [&str; 3] = ["joint_nodes", "damping_ratio", "static_compliance"];
    let joint_masses = match &f.joint_masses {
        // a modal foundation's joints carry what its model has (default none)
        None if f.kind == "modal" => JointMasses::None,
        None => JointMasses::Static,
        Some(toml::Value::String(s)) if s == "static" => JointMasses::Static,
        Some(toml::Value::String(s)) if s == "none" => JointMasses::None,
        Some(toml::Value::Array(a)) => {
            let mut v = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                let val = match x {
                    toml::Value::Float(x) => *x,
                    toml::Value::Integer(x) => *x as f64,
                    other => {
                        return Err(Error::field(
                            format!("foundation.joint_masses[{i}]"),
                            format!("expected a mass in kg, got {}", other.type_str()),
                        ));
                    }
                };
                v.push(non_negative(&format!("foundation.joint_masses[{i}]"), val)?);
            }
            JointMasses::Given(exactly("foundation.joint_masses", "masses (one per bottom joint)", &v)?)
        }
        Some(other) => {
            return Err(Error::field(
                "foundation.joint_masses",
                format!("expected \"static\", \"none\" or a list of six masses, got {other}"),
            ));
        }
    };
    let kind = match f.kind.as_str() {
        "rigid" => {
            not_for("rigid", &PLATE_KEYS)?;
            not_for("rigid", &["file"])?;
            not_for("rigid", &MODAL_KEYS)?;
            FoundationKind::Rigid
        }
        "tabulated" => {
            not_for("tabulated", &PLATE_KEYS)?;
            not_for("tabulated", &MODAL_KEYS)?;
            let Some(name) = &f.file else {
                return Err(Error::field(
                    "foundation.file",
                    "kind = \"tabulated\" needs file = \"mobility.csv\" (6×6 joint mobility against frequency)",
                ));
            };
            let path = resolve(base_dir, name);
            let data = TabulatedMobility::from_file(&path).map_err(|e| Error {
                origin: None,
                path: "foundation.file".into(),
                line: None,
                reason: e.to_string(),
            })?;
            FoundationKind::Tabulated { file: path, data }
        }
        "clamped-plate" => {
            not_for("clamped-plate", &["file"])?;
            not_for("clamped-plate", &MODAL_KEYS)?;
            let need = |k: &str, v: Option<f64>| -> Result<f64, Error> {
                v.ok_or_else(|| Error::field(format!("foundation.{k}"), "missing: kind = \"clamped-plate\" needs it"))
            };
            let nu = finite("foundation.poisson_ratio", need("poisson_ratio", f.poisson_ratio)?)?;
            if !(-1.0 < nu && nu < 0.5) {
                return Err(Error::field(
                    "foundation.poisson_ratio",
                    format!("must be in (−1, 0.5), got {nu}"),
                ));
            }
            let modes = f.modes.unwrap_or(30);
            if !(1..=2000).contains(&modes) {
                return Err(Error::field(
                    "foundation.modes",
                    format!("must be between 1 and 2000, got {modes}"),
                ));
            }
            let damping_model = match f.damping_model.as_deref() {
                None | Some("viscous") => DampingModel::Viscous,
                Some("hysteretic") => DampingModel::Hysteretic,
                Some(other) => {
                    return Err(Error::field(
                        "foundation.damping_model",
                        format!("expected \"viscous\" or \"hysteretic\", got \"{other}\""),
                    ));
                }
            };
            FoundationKind::ClampedPlate(PlateConfig {
                radius: positive("foundation.radius", need("radius", f.radius)?)?,
                thickness: positive("foundation.thickness", need("thickness", f.thickness)?)?,
                density: positive("foundation.density", need("density", f.density)?)?,
                youngs_modulus: positive("foundation.youngs_modulus", need("youngs_modulus", f.youngs_modulus)?)?,
                poisson_ratio: nu,
                loss_factor: non_negative("foundation.loss_factor", f.loss_factor.unwrap_or(0.0))?,
                damping_model,
                modes: modes as usize,
                residual_flexibility: f.residual_flexibility.unwrap_or(true),
            })
        }
        "modal" => {
            not_for("modal", &PLATE_KEYS[..7])?;
            not_for("modal", &["residual_flexibility"])?;
            let Some(name) = &f.file else {
                return Err(Error::field(
                    "foundation.file",
                    "kind = \"modal\" needs file = \"model.unv\" (a universal file: datasets 164, 15 or 2411, 55)",
                ));
            };
            let Some(nodes) = &f.joint_nodes else {
                return Err(Error::field(
                    "foundation.joint_nodes",
                    "kind = \"modal\" needs joint_nodes = [n1, …, n6], the file's node labels of A1…A6",
                ));
            };
            let joint_nodes: [i64; 6] = nodes.as_slice().try_into().map_err(|_| {
                Error::field(
                    "foundation.joint_nodes",
                    format!("expected 6 node labels (one per bottom joint), got {}", nodes.len()),
                )
            })?;
            for a in 0..6 {
                for b in a + 1..6 {
                    if joint_nodes[a] == joint_nodes[b] {
                        return Err(Error::field(
                            format!("foundation.joint_nodes[{b}]"),
                            format!("node {} is joint A{} already", joint_nodes[b], a + 1),
                        ));
                    }
                }
            }
            let modes = match f.modes {
                None => None,
                Some(n) if (1..=crate::modal_foundation::MAX_MODES as i64).contains(&n) => Some(n as usize),
                Some(n) => {
                    return Err(Error::field(
                        "foundation.modes",
                        format!("must be between 1 and {}, got {n}", crate::modal_foundation::MAX_MODES),
                    ));
                }
            };
            let damping_ratio = match f.damping_ratio {
                None => None,
                Some(z) if (0.0..1.0).contains(&z) => Some(z),
                Some(z) => {
                    return Err(Error::field(
                        "foundation.damping_ratio",
                        format!("must be in [0, 1), got {z}"),
                    ));
                }
            };
            let file = resolve(base_dir, name);
            let in_file = |e: Error| Error {
                origin: Some(file.display().to_string()),
                ..e
            };
            let text = read_text(&file, MAX_TABLE_BYTES).map_err(|e| Error::field("foundation.file", e))?;
            let uff = crate::uff::UffModal::parse(&text).map_err(in_file)?;
            let mut data = crate::modal_foundation::ModalData::from_uff(&uff, &joint_nodes, modes, damping_ratio)
                .map_err(|e| if e.path.starts_with("dataset") { in_file(e) } else { e })?;
            let static_compliance_file = match f.static_compliance.as_deref() {
                None | Some("none") => None,
                Some(name) => {
                    let path = resolve(base_dir, name);
                    data.static_compliance = Some(crate::modal_foundation::read_compliance(&path)?);
                    data.check_static_compliance()
                        .map_err(|e| e.with_origin(path.display().to_string()))?;
                    Some(path)
                }
            };
            FoundationKind::Modal(Box::new(crate::modal_foundation::ModalConfig {
                file,
                joint_nodes,
                modes,
                damping_ratio,
                static_compliance_file,
                data,
            }))
        }
        other => {
            return Err(Error::field(
                "foundation.kind",
                format!("expected \"clamped-plate\", \"rigid\", \"tabulated\" or \"modal\", got \"{other}\""),
            ));
        }
    };
    Ok(FoundationConfig { kind, joint_masses })
}

// ---------------------------------------------------------------------------
// Locating fields in the source text

/// 1-based line of byte offset `pos` in `text`.
pub(crate) fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

/// A TOML reader's error as the project's: the origin, the line, the key
/// as a dotted path (`limbs.stiffness`) and the reason in plain words.
pub(crate) fn toml_error(text: &str, origin: &str, e: &toml::de::Error) -> Error {
    let line = e.span().map(|s| line_of(text, s.start));
    let table = locate_serde_path(text, e.span());
    let (path, msg) = match key_at(text, e.span()) {
        Some((key, value)) => (
            if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            },
            plain_reason(e.message(), value),
        ),
        None => (
            table,
            match e.message().strip_prefix("unknown field ") {
                Some(rest) if header_at(text, e.span()) => format!("unknown table {rest}"),
                _ => e.message().to_string(),
            },
        ),
    };
    Error {
        origin: Some(origin.to_string()),
        path,
        line,
        reason: msg,
    }
}

/// Adds the line of `e.path` in `text` (if the field is written there) and the origin.
pub(crate) fn attach_line(mut e: Error, text: &str, origin: &str) -> Error {
    if e.line.is_none() {
        e.line = locate(text, &e.path);
    }
    e.with_origin(origin)
}

/// Line of a TOML path like `limbs.stiffness[2]` or `test[0].file` in
/// `text`, or of the nearest enclosing field written there.
pub fn locate(text: &str, path: &str) -> Option<usize> {
    use toml_edit::{Item, TableLike, Value};
    enum Node<'a> {
        Tbl(&'a dyn TableLike),
        Val(&'a Value),
        Aot(&'a toml_edit::ArrayOfTables),
    }
    let doc = toml_edit::Document::parse(text.to_string()).ok()?;
    let mut best: Option<std::ops::Range<usize>> = None;
    let mut node = Node::Tbl(doc.as_table());
    for part in path.split('.') {
        let mut it = part.split('[');
        let key = it.next().unwrap_or("");
        let idx: Vec<usize> = it.filter_map(|s| s.trim_end_matches(']').parse().ok()).collect();
        let Node::Tbl(table) = node else { break };
        let Some((k, item)) = table.get_key_value(key) else {
            break;
        };
        best = k.span().or_else(|| item.span()).or(best);
        node = match item {
            Item::Table(t) => Node::Tbl(t),
            Item::ArrayOfTables(a) => Node::Aot(a),
            Item::Value(Value::InlineTable(t)) => Node::Tbl(t),
            Item::Value(v) => Node::Val(v),
            Item::None => break,
        };
        for i in idx {
            node = match node {
                Node::Aot(a) => match a.get(i) {
                    Some(t) => {
                        best = t.span().or(best);
                        Node::Tbl(t)
                    }
                    None => break,
                },
                Node::Val(Value::Array(a)) => match a.get(i) {
                    Some(v) => {
                        best = v.span().or(best);
                        match v {
                            Value::InlineTable(t) => Node::Tbl(t),
                            v => Node::Val(v),
                        }
                    }
                    None => break,
                },
                other => other,
            };
        }
    }
    best.map(|r| line_of(text, r.start))
}

/// The dotted path of the innermost table around a serde error's span.
/// The `key = value` on the line of the error's position, if the position
/// lies in the value: (key, the value's text without a comment).
fn key_at(text: &str, span: Option<std::ops::Range<usize>>) -> Option<(&str, &str)> {
    let start = span?.start.min(text.len());
    let (line_start, line) = line_at(text, start);
    let eq = line.find('=')?;
    let key = line[..eq].trim();
    let bare = !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-'));
    if !bare || start < line_start + eq {
        return None;
    }
    let value = line[eq + 1..].split('#').next().unwrap_or("").trim();
    Some((key, value))
}

/// A deserializer's message in a user's words: the type a key needs, or a
/// TOML syntax slip with the text that caused it.
fn plain_reason(message: &str, value: &str) -> String {
    fn wanted(rust: &str) -> &str {
        match rust {
            "f64" | "f32" => "a number",
            "usize" | "u32" | "u64" | "i64" | "i32" => "a whole number",
            "a boolean" | "bool" => "true or false",
            "a string" => "a string in quotes",
            "a sequence" => "a list [ … ]",
            other => other,
        }
    }
    if let Some(rest) = message.strip_prefix("invalid type: ")
        && let Some((got, expected)) = rest.split_once(", expected ")
    {
        let _ = value;
        return format!("expected {}, got {got}", wanted(expected.trim()));
    }
    if message.contains("expected nothing") || message.starts_with("invalid ") {
        let what = message.split(", expected").next().unwrap_or(message);
        return format!("`{value}` is not valid TOML here ({what})");
    }
    message.to_string()
}

/// The line of `text` around byte `pos`: where it starts, and its text.
fn line_at(text: &str, pos: usize) -> (usize, &str) {
    let start = text[..pos].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let end = text[pos..].find('\n').map(|i| pos + i).unwrap_or(text.len());
    (start, &text[start..end])
}

/// Whether the line of a serde error's position is a table header.
fn header_at(text: &str, span: Option<std::ops::Range<usize>>) -> bool {
    let Some(span) = span else { return false };
    let line = line_at(text, span.start.min(text.len()))
        .1
        .split('#')
        .next()
        .unwrap_or("")
        .trim();
    line.starts_with('[') && line.ends_with(']')
}

fn locate_serde_path(text: &str, span: Option<std::ops::Range<usize>>) -> String {
    let Some(span) = span else {
        return String::new();
    };
    // the last table header ([name] or [[name]]) above the error's position;
    // continuation lines of inline arrays also start with '[', so the name
    // must be a bare dotted key
    let start = span.start.min(text.len());
    // an error on a table header itself (an unknown table: `[fundation]`)
    // belongs to the table around the header, not to the one above it
    let line = line_at(text, start).1.split('#').next().unwrap_or("").trim();
    if let Some(inner) = line.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
        let inner = inner.trim_matches(|c| c == '[' || c == ']').trim();
        if !inner.is_empty()
            && inner
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            return inner
                .rsplit_once('.')
                .map(|(parent, _)| parent.to_string())
                .unwrap_or_default();
        }
    }
    let head = &text[..start];
    head.lines()
        .rev()
        .find_map(|l| {
            let t = l.split('#').next().unwrap_or("").trim();
            let inner = t.strip_prefix("[[").and_then(|r| r.strip_suffix("]]"));
            let inner = inner
                .or_else(|| t.strip_prefix('[').and_then(|r| r.strip_suffix(']')))?
                .trim();
            let bare = !inner.is_empty()
                && inner
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
            bare.then(|| inner.to_string())
        })
        .unwrap_or_default()
}

//! The experiment description: tests, channels and the conversion
//! coefficients of Table 3.

use super::*;
use crate::error::Error;

/// Table 3's default conversion coefficients for the rotational test: the
/// shares of M_y at the upper end of each limb (limb 1: 1/2; limbs 2, 3:
/// 1/8; limbs 4–6: 1/12).
pub const TABLE3_RY: [f64; 6] = [0.5, 0.125, 0.125, 1.0 / 12.0, 1.0 / 12.0, 1.0 / 12.0];

// ------------------------------------------------------------------ description

/// One test of an experiment description.
#[derive(Debug, Clone, PartialEq)]
pub struct TestSpec {
    /// Direction.
    pub direction: Direction,
    /// The recording, resolved against the description's folder.
    pub file: std::path::PathBuf,
    /// Channel names.
    pub channels: Channels,
}

/// An experiment: which isolator, how to estimate, which tests.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentSpec {
    /// The isolator config file (None: the paper preset).
    pub config: Option<std::path::PathBuf>,
    /// Welch settings.
    pub welch: Welch,
    /// Table 3 conversion coefficients per direction, if any.
    pub conversion: [Option<[f64; 6]>; 3],
    /// The tests.
    pub tests: Vec<TestSpec>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    config: Option<String>,
    welch: Option<RawWelch>,
    conversion: Option<RawConversion>,
    test: Vec<RawTest>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWelch {
    segment: Option<f64>,
    overlap: Option<f64>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConversion {
    x: Option<Vec<f64>>,
    z: Option<Vec<f64>>,
    ry: Option<Vec<f64>>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTest {
    direction: String,
    file: String,
    channels: Option<RawChannels>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannels {
    force: Option<String>,
    acceleration: Option<String>,
    joint_forces: Option<Vec<String>>,
    joint_accelerations: Option<Vec<String>>,
}

impl ExperimentSpec {
    /// Parses an experiment description (TOML); `base` resolves file names.
    pub fn from_toml_str(text: &str, origin: &str, base: Option<&std::path::Path>) -> Result<Self, Error> {
        // a type error names its key, as in an isolator description
        let raw: RawExperiment = toml::from_str(text).map_err(|e| crate::config::toml_error(text, origin, &e))?;
        Self::from_raw(raw, base).map_err(|e| crate::config::attach_line(e, text, origin))
    }

    /// Reads an experiment description file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, Error> {
        let origin = path.display().to_string();
        let text = crate::config::read_text(path, crate::config::MAX_CONFIG_BYTES)
            .map_err(|e| Error::field("", e).with_origin(&origin))?;
        Self::from_toml_str(&text, &origin, path.parent())
    }

    fn from_raw(raw: RawExperiment, base: Option<&std::path::Path>) -> Result<Self, Error> {
        let resolve = |f: &str| match base {
            Some(b) if std::path::Path::new(f).is_relative() => b.join(f),
            _ => std::path::PathBuf::from(f),
        };
        let mut welch = Welch::default();
        if let Some(w) = raw.welch {
            if let Some(s) = w.segment {
                crate::error::positive("welch.segment", s)?;
                welch.segment = s;
            }
            if let Some(o) = w.overlap {
                if !(0.0..=0.95).contains(&o) {
                    return Err(Error::field("welch.overlap", format!("must be in [0, 0.95], got {o}")));
                }
                welch.overlap = o;
            }
        }
        let coeff = |name: &str, v: &Option<Vec<f64>>| -> Result<Option<[f64; 6]>, Error> {
            match v {
                None => Ok(None),
                Some(v) if v.len() == 6 && v.iter().all(|x| x.is_finite()) => Ok(Some(std::array::from_fn(|i| v[i]))),
                Some(v) => Err(Error::field(
                    format!("conversion.{name}"),
                    format!("expected six finite coefficients (one per limb), got {}", v.len()),
                )),
            }
        };
        let mut conversion = [None, None, Some(TABLE3_RY)];
        if let Some(c) = &raw.conversion {
            conversion[0] = coeff("x", &c.x)?;
            conversion[1] = coeff("z", &c.z)?;
            if c.ry.is_some() {
                conversion[2] = coeff("ry", &c.ry)?;
            }
        }
        if raw.test.is_empty() {
            return Err(Error::field("test", "no [[test]] given"));
        }
        let mut tests = Vec::new();
        for (i, t) in raw.test.iter().enumerate() {
            let direction = Direction::parse(&t.direction, &format!("test[{i}].direction"))?;
            let mut ch = Channels::default();
            if let Some(c) = &t.channels {
                if let Some(f) = &c.force {
                    ch.force = f.clone();
                }
                if let Some(a) = &c.acceleration {
                    ch.acceleration = a.clone();
                }
                for (key, src, dst) in [
                    ("joint_forces", &c.joint_forces, &mut ch.joint_forces),
                    (
                        "joint_accelerations",
                        &c.joint_accelerations,
                        &mut ch.joint_accelerations,
                    ),
                ] {
                    if let Some(v) = src {
                        if v.len() != 6 {
                            return Err(Error::field(
                                format!("test[{i}].channels.{key}"),
                                format!("expected six channel names (A1–A6), got {}", v.len()),
                            ));
                        }
                        *dst = std::array::from_fn(|j| v[j].clone());
                    }
                }
            }
            tests.push(TestSpec {
                direction,
                file: resolve(&t.file),
                channels: ch,
            });
        }
        Ok(ExperimentSpec {
            config: raw.config.as_deref().map(resolve),
            welch,
            conversion,
            tests,
        })
    }
}

/// Conversion index of a direction in [`ExperimentSpec::conversion`].
pub fn conversion_index(d: Direction) -> usize {
    match d {
        Direction::X => 0,
        Direction::Z => 1,
        Direction::RotY => 2,
    }
}

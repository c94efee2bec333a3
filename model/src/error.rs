//! One error type for everything a user can get wrong: it names the field
//! (a TOML-style path such as `limbs.stiffness[2]`), the line of the config
//! file where it is known, and the reason.

use std::fmt;

/// An input error: which field, where, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// The file or other origin of the input (`"paper preset"`, a path), if known.
    pub origin: Option<String>,
    /// The field, as a TOML path (`foundation.thickness`, `limbs.stiffness[2]`),
    /// or a command-line name (`--freq`).
    pub path: String,
    /// 1-based line in the origin, where the parser knows it.
    pub line: Option<usize>,
    /// What is wrong, with the offending value.
    pub reason: String,
}

impl Error {
    /// An error on `path` for `reason`, origin and line unknown.
    pub fn field(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Error {
            origin: None,
            path: path.into(),
            line: None,
            reason: reason.into(),
        }
    }

    /// The same error, attributed to `origin`.
    pub fn with_origin(mut self, origin: impl Into<String>) -> Self {
        if self.origin.is_none() {
            self.origin = Some(origin.into());
        }
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.origin, self.line) {
            (Some(o), Some(l)) => write!(f, "{o}:{l}: ")?,
            (Some(o), None) => write!(f, "{o}: ")?,
            (None, Some(l)) => write!(f, "line {l}: ")?,
            (None, None) => {}
        }
        if self.path.is_empty() {
            write!(f, "{}", self.reason)
        } else {
            write!(f, "{}: {}", self.path, self.reason)
        }
    }
}

impl std::error::Error for Error {}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive(path: &str, value: f64) -> Result<f64, Error> {
    if !value.is_finite() {
        return Err(Error::field(path, format!("must be finite, got {value}")));
    }
    if value <= 0.0 {
        return Err(Error::field(path, format!("must be > 0, got {value}")));
    }
    Ok(value)
}

/// Checks that `value` is finite and `≥ 0`.
pub(crate) fn non_negative(path: &str, value: f64) -> Result<f64, Error> {
    if !value.is_finite() {
        return Err(Error::field(path, format!("must be finite, got {value}")));
    }
    if value < 0.0 {
        return Err(Error::field(path, format!("must be ≥ 0, got {value}")));
    }
    Ok(value)
}

/// Checks that `value` is finite.
pub(crate) fn finite(path: &str, value: f64) -> Result<f64, Error> {
    if !value.is_finite() {
        return Err(Error::field(path, format!("must be finite, got {value}")));
    }
    Ok(value)
}

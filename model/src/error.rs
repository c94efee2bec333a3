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
        if !self.path.is_empty() {
            write!(f, "{}: ", readable(&self.path))?;
        }
        write!(f, "{}", readable(&self.reason))
    }
}

/// The most characters of a path or a reason an error shows (a message
/// quoting a whole pathological file would otherwise be megabytes long).
pub const SHOWN: usize = 2000;

/// `s`, cut after [`SHOWN`] characters with how much was left out.
fn readable(s: &str) -> std::borrow::Cow<'_, str> {
    match s.char_indices().nth(SHOWN) {
        None => s.into(),
        Some((at, _)) => format!("{} … ({} more characters)", &s[..at], s[at..].chars().count()).into(),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A megabyte-long reason is shown cut, with the count of what was
    /// left out; a short one whole.
    #[test]
    fn long_errors_are_cut_to_a_readable_length() {
        let e = Error::field("foundation.file", "ü".repeat(1_000_000)).with_origin("big.toml");
        let shown = e.to_string();
        assert!(shown.chars().count() < SHOWN + 100, "{}", shown.len());
        assert!(shown.starts_with("big.toml: foundation.file: üü"));
        assert!(
            shown.ends_with(&format!("… ({} more characters)", 1_000_000 - SHOWN)),
            "{}",
            shown.chars().skip(shown.chars().count() - 60).collect::<String>()
        );
        let short = Error::field("limbs.stiffness[2]", "must be > 0, got -1");
        assert_eq!(short.to_string(), "limbs.stiffness[2]: must be > 0, got -1");
    }
}

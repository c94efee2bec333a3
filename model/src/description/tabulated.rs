//! A foundation given as a table: the 6×6 transverse mobility at the bottom
//! joints against frequency (measured, or from a finite-element model),
//! interpolated linearly in frequency (docs/model.md §3, "tabulated").
//!
//! File format (CSV, `#` starts a comment line, an optional header line):
//! one row per frequency, strictly increasing, 73 columns:
//!
//! ```text
//! frequency_hz, Y11_re, Y11_im, Y12_re, Y12_im, …, Y66_re, Y66_im
//! ```
//!
//! `Yij` is the transverse velocity at joint i (m/s, +z down) per unit
//! transverse force at joint j (N): frequency first, then output, then input.

use crate::C64;
use crate::error::Error;
use nalgebra::Matrix6;
use std::path::Path;

/// The table, with frequencies strictly increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedMobility {
    /// Frequencies, Hz.
    pub frequency: Vec<f64>,
    /// Mobility matrices, m/(N·s), one per frequency.
    pub mobility: Vec<Matrix6<C64>>,
    /// Where the table came from (the file, for messages), if known.
    pub source: Option<String>,
}

impl TabulatedMobility {
    /// Reads the CSV file described in the module documentation.
    pub fn from_file(path: &Path) -> Result<Self, Error> {
        let origin = path.display().to_string();
        let text = crate::config::read_text(path, crate::config::MAX_TABLE_BYTES)
            .map_err(|e| Error::field("", e).with_origin(&origin))?;
        let mut t = Self::parse(&text).map_err(|e| e.with_origin(&origin))?;
        t.source = Some(origin);
        Ok(t)
    }

    /// Parses the CSV text of the module documentation.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let mut frequency = Vec::new();
        let mut mobility = Vec::new();
        let mut header_seen = false;
        for (n, line) in text.lines().enumerate() {
            let lineno = n + 1;
            let t = line.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = t.split(',').map(str::trim).collect();
            let at = |col: usize, reason: String| Error {
                origin: None,
                path: format!("column {}", col + 1),
                line: Some(lineno),
                reason,
            };
            if frequency.is_empty() && !header_seen && cells[0].parse::<f64>().is_err() {
                header_seen = true;
                if cells.len() != 73 {
                    return Err(at(
                        0,
                        format!(
                            "header has {} columns; expected 73 (frequency_hz and the real and imaginary parts of the 36 entries of the 6×6 mobility)",
                            cells.len()
                        ),
                    ));
                }
                continue;
            }
            if cells.len() != 73 {
                return Err(at(
                    0,
                    format!(
                        "row has {} columns; expected 73 (frequency_hz, then Y11_re, Y11_im, …, Y66_re, Y66_im)",
                        cells.len()
                    ),
                ));
            }
            let mut vals = [0.0; 73];
            for (c, s) in cells.iter().enumerate() {
                let v: f64 = s.parse().map_err(|_| at(c, format!("not a number: \"{s}\"")))?;
                if !v.is_finite() {
                    return Err(at(c, format!("must be finite, got {v}")));
                }
                vals[c] = v;
            }
            let f = vals[0];
            if f < 0.0 {
                return Err(at(0, format!("frequency must be ≥ 0, got {f}")));
            }
            if let Some(&last) = frequency.last()
                && f <= last
            {
                return Err(at(
                    0,
                    format!("frequencies must increase strictly: {f} Hz follows {last} Hz"),
                ));
            }
            let mut y = Matrix6::zeros();
            for i in 0..6 {
                for j in 0..6 {
                    let k = 1 + 2 * (6 * i + j);
                    y[(i, j)] = C64::new(vals[k], vals[k + 1]);
                }
            }
            frequency.push(f);
            mobility.push(y);
        }
        if frequency.len() < 2 {
            return Err(Error::field(
                "",
                format!(
                    "needs at least two frequency rows to interpolate, found {}",
                    frequency.len()
                ),
            ));
        }
        Ok(TabulatedMobility {
            frequency,
            mobility,
            source: None,
        })
    }

    /// Mobility at `f` Hz by linear interpolation of real and imaginary parts.
    /// Outside the table it is an error: no extrapolation.
    pub fn at(&self, f: f64) -> Result<Matrix6<C64>, Error> {
        let first = self.frequency[0];
        let last = *self.frequency.last().expect("at least two rows");
        if !(first..=last).contains(&f) {
            return Err(Error::field(
                "foundation.file",
                format!(
                    "frequency {f} Hz is outside the table's range [{first}, {last}] Hz{}",
                    self.source.as_ref().map(|s| format!(" ({s})")).unwrap_or_default()
                ),
            ));
        }
        let k = self
            .frequency
            .partition_point(|&x| x <= f)
            .clamp(1, self.frequency.len() - 1);
        let (f0, f1) = (self.frequency[k - 1], self.frequency[k]);
        let t = (f - f0) / (f1 - f0);
        Ok(self.mobility[k - 1] * C64::new(1.0 - t, 0.0) + self.mobility[k] * C64::new(t, 0.0))
    }

    /// Writes the table in the format [`TabulatedMobility::parse`] reads
    /// (shortest round-trip representation of every number).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("frequency_hz");
        for i in 1..=6 {
            for j in 1..=6 {
                s.push_str(&format!(",Y{i}{j}_re,Y{i}{j}_im"));
            }
        }
        s.push('\n');
        for (f, y) in self.frequency.iter().zip(&self.mobility) {
            s.push_str(&format!("{f:?}"));
            for i in 0..6 {
                for j in 0..6 {
                    s.push_str(&format!(",{:?},{:?}", y[(i, j)].re, y[(i, j)].im));
                }
            }
            s.push('\n');
        }
        s
    }
}

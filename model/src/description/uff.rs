//! Universal files (ASCII): the modal data of a finite-element or test
//! model as other tools write it (docs/foundations.md). Read here:
//!
//! * dataset **164**, units: the factors that turn the file's values into SI
//!   (an SI value is the file's divided by the factor: length, force,
//!   temperature; time is always in seconds, so mass is force·s²/length);
//! * dataset **15** or **2411**, nodes: label and x, y, z in the global
//!   frame (coordinate system 0 or 1);
//! * dataset **55**, data at nodes, normal modes (analysis type 2): real
//!   shapes, three translations or six values per node (the rotations are
//!   not used), with the mode's frequency (Hz), modal mass and viscous
//!   damping ratio.
//!
//! Numbers separated by blanks are read as they are (a file written with
//! wider fields keeps every digit); otherwise the fixed-width fields are
//! read as the format writes them (I10, E13.5, D25.17; a Fortran `D`
//! exponent is an `E`), so values that touch ("-1.000000E+00-2.000000E+00")
//! are read apart. Other datasets are skipped. Every error names the
//! dataset, its line and what is wrong.

use crate::error::Error;
use std::collections::BTreeMap;

/// Unit factors of dataset 164 (SI value = file value / factor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units {
    /// Length factor.
    pub length: f64,
    /// Force factor.
    pub force: f64,
}

impl Units {
    /// The mass factor: mass is force·s²/length.
    pub fn mass(&self) -> f64 {
        self.force / self.length
    }
}

/// One normal mode of dataset 55, in the file's units.
#[derive(Debug, Clone, PartialEq)]
pub struct UffMode {
    /// Mode number (record 7).
    pub number: i64,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal mass (file units).
    pub modal_mass: f64,
    /// Viscous damping ratio ζ.
    pub damping_ratio: f64,
    /// Hysteretic damping ratio (record 8's fourth value; not used by the
    /// model: a mode with it and no viscous ratio is refused unless the
    /// description gives `damping_ratio`).
    pub hysteretic: f64,
    /// Translations per node label (file units).
    pub shape: BTreeMap<i64, [f64; 3]>,
    /// The 1-based line of the dataset's first line (for messages).
    pub line: usize,
}

/// What a universal file holds for a modal foundation.
#[derive(Debug, Clone, PartialEq)]
pub struct UffModal {
    /// Dataset 164, if present.
    pub units: Option<Units>,
    /// Node coordinates (file units), by label.
    pub nodes: BTreeMap<i64, [f64; 3]>,
    /// Normal modes, in the order of the file.
    pub modes: Vec<UffMode>,
}

/// A `-1` delimiter line.
fn delimiter(line: &str) -> bool {
    line.trim() == "-1"
}

/// Fixed-width fields of `width` characters (the last may be shorter);
/// blank fields are left out.
fn fields(line: &str, width: usize) -> Vec<&str> {
    let line = line.trim_end_matches(['\r', '\n']);
    let mut out = Vec::new();
    let mut start = 0;
    let bytes = line.as_bytes();
    while start < bytes.len() {
        let end = (start + width).min(bytes.len());
        // the fields are ASCII; a non-ASCII byte makes the line unreadable
        let f = line.get(start..end).unwrap_or("\u{fffd}").trim();
        if !f.is_empty() {
            out.push(f);
        }
        start = end;
    }
    out
}

struct Reader<'a> {
    lines: Vec<&'a str>,
    /// Index of the next line.
    at: usize,
    /// The dataset being read and its first line.
    dataset: i64,
    start: usize,
}

impl<'a> Reader<'a> {
    fn error(&self, line: usize, reason: impl Into<String>) -> Error {
        Error {
            origin: None,
            path: format!("dataset {} (from line {})", self.dataset, self.start),
            line: Some(line),
            reason: reason.into(),
        }
    }

    /// The next line of the dataset and its 1-based number; the dataset's
    /// end or the file's is an error.
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), Error> {
        let n = self.at + 1;
        match self.lines.get(self.at) {
            Some(l) if !delimiter(l) => {
                self.at += 1;
                Ok((n, l))
            }
            _ => Err(self.error(n, format!("the dataset ends where {what} should be"))),
        }
    }

    fn ints(&mut self, what: &str, need: usize) -> Result<(usize, Vec<i64>), Error> {
        let (n, l) = self.next(what)?;
        // blank-separated as they are, else the format's I10 fields: a
        // number wider than its field is refused, not split
        let blank: Vec<&str> = l.split_whitespace().collect();
        let f = if blank.len() >= need && blank.iter().all(|x| x.parse::<i64>().is_ok()) {
            blank
        } else {
            fields(l, 10)
        };
        // exactly: a number wider than its field would otherwise read as two
        if f.len() != need {
            return Err(self.error(n, format!("{what}: expected {need} integers (I10), got {:?}", l.trim())));
        }
        let mut v = Vec::with_capacity(f.len());
        for x in f {
            v.push(
                x.parse::<i64>()
                    .map_err(|_| self.error(n, format!("{what}: \"{x}\" is not an integer")))?,
            );
        }
        Ok((n, v))
    }

    fn reals(&mut self, what: &str, width: usize, need: usize) -> Result<(usize, Vec<f64>), Error> {
        let (n, l) = self.next(what)?;
        // blank-separated numbers as they are (a file written wider, to full
        // precision), else the format's fixed fields (which may touch)
        let blank: Vec<&str> = l.split_whitespace().collect();
        let readable = |x: &&str| x.replace(['D', 'd'], "E").parse::<f64>().is_ok();
        let f = if blank.len() >= need && blank.iter().all(readable) {
            blank
        } else {
            fields(l, width)
        };
        if f.len() < need {
            return Err(self.error(n, format!("{what}: expected {need} numbers, got {:?}", l.trim())));
        }
        let mut v = Vec::with_capacity(f.len());
        for x in f {
            let r = x
                .replace(['D', 'd'], "E")
                .parse::<f64>()
                .map_err(|_| self.error(n, format!("{what}: \"{x}\" is not a number")))?;
            if !r.is_finite() {
                return Err(self.error(n, format!("{what}: {x} is not a finite number")));
            }
            v.push(r);
        }
        Ok((n, v))
    }

    /// Skips to the dataset's closing delimiter.
    fn skip(&mut self) -> Result<(), Error> {
        while let Some(l) = self.lines.get(self.at) {
            self.at += 1;
            if delimiter(l) {
                return Ok(());
            }
        }
        Err(self.error(self.lines.len(), "the file ends inside the dataset (no closing -1)"))
    }

    fn at_end(&self) -> bool {
        self.lines.get(self.at).is_none_or(|l| delimiter(l))
    }

    fn units(&mut self) -> Result<Units, Error> {
        let _ = self.next("record 1 (units code and name)")?;
        let (n, f) = self.reals("record 2 (length, force and temperature factors)", 25, 2)?;
        for (k, name) in [(0, "length"), (1, "force")] {
            if f[k] <= 0.0 {
                return Err(self.error(n, format!("the {name} factor must be > 0, got {}", f[k])));
            }
        }
        let _ = self.next("record 3 (temperature offset)")?;
        Ok(Units {
            length: f[0],
            force: f[1],
        })
    }

    fn system(&self, n: usize, which: &str, cs: i64) -> Result<(), Error> {
        if cs == 0 || cs == 1 {
            Ok(())
        } else {
            Err(self.error(
                n,
                format!(
                    "{which} coordinate system {cs}: only the global frame (0 or 1) is read; \
                     export the nodes and shapes in global coordinates"
                ),
            ))
        }
    }

    fn node(&self, nodes: &mut BTreeMap<i64, [f64; 3]>, n: usize, label: i64, x: [f64; 3]) -> Result<(), Error> {
        if nodes.insert(label, x).is_some() {
            return Err(self.error(n, format!("node {label} is defined twice")));
        }
        Ok(())
    }

    fn nodes15(&mut self, nodes: &mut BTreeMap<i64, [f64; 3]>) -> Result<(), Error> {
        while !self.at_end() {
            let (n, l) = self.next("a node")?;
            let ints = fields(l.get(..40.min(l.len())).unwrap_or(""), 10);
            let reals = fields(l.get(40.min(l.len())..).unwrap_or(""), 13);
            if ints.len() < 4 || reals.len() < 3 {
                return Err(self.error(n, format!("a node: expected 4I10, 3E13.5, got {:?}", l.trim())));
            }
            let i: Vec<i64> = ints
                .iter()
                .map(|x| {
                    x.parse()
                        .map_err(|_| self.error(n, format!("a node: \"{x}\" is not an integer")))
                })
                .collect::<Result<_, _>>()?;
            let mut x = [0.0; 3];
            for k in 0..3 {
                x[k] = reals[k]
                    .replace(['D', 'd'], "E")
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| self.error(n, format!("node {}: \"{}\" is not a finite number", i[0], reals[k])))?;
            }
            self.system(n, "the node's definition", i[1])?;
            self.system(n, "the node's displacement", i[2])?;
            self.node(nodes, n, i[0], x)?;
        }
        Ok(())
    }

    fn nodes2411(&mut self, nodes: &mut BTreeMap<i64, [f64; 3]>) -> Result<(), Error> {
        while !self.at_end() {
            let (n, i) = self.ints("record 1 of a node (label, coordinate systems, colour)", 4)?;
            let (_, x) = self.reals("record 2 of a node (x, y, z)", 25, 3)?;
            self.system(n, "the node's export", i[1])?;
            self.system(n, "the node's displacement", i[2])?;
            self.node(nodes, n, i[0], [x[0], x[1], x[2]])?;
        }
        Ok(())
    }

    /// Dataset 55; `None` for data that are not a normal mode (skipped).
    fn mode(&mut self) -> Result<Option<UffMode>, Error> {
        for r in 1..=5 {
            self.next(&format!("record {r} (an identification line)"))?;
        }
        let (n6, r6) = self.ints("record 6 (model type, analysis type, data characteristic, …)", 6)?;
        let (analysis, characteristic, specific, data_type, per_node) = (r6[1], r6[2], r6[3], r6[4], r6[5]);
        if analysis != 2 {
            self.skip()?;
            return Ok(None);
        }
        if matches!(specific, 11 | 12) {
            return Err(self.error(
                n6,
                format!(
                    "specific data type {specific} ({}): mode shapes are read as displacements (8, or 0/1 unknown)",
                    if specific == 11 { "velocity" } else { "acceleration" }
                ),
            ));
        }
        if data_type == 5 {
            return Err(self.error(
                n6,
                "complex mode shapes (data type 5): a modal foundation takes real normal modes; \
                 export the undamped modes with their damping ratios",
            ));
        }
        if data_type != 2 && data_type != 4 {
            return Err(self.error(n6, format!("data type {data_type}: expected 2 or 4 (real)")));
        }
        if !matches!((characteristic, per_node), (2, 3) | (3, 6)) {
            return Err(self.error(
                n6,
                format!(
                    "data characteristic {characteristic} with {per_node} values per node: expected \
                     2 with 3 (translations) or 3 with 6 (translations and rotations)"
                ),
            ));
        }
        let (n7, r7) = self.ints("record 7 (the integer values: counts, load case, mode number)", 4)?;
        let number = r7[3];
        let (n8, r8) = self.reals("record 8 (frequency, modal mass, damping ratios)", 13, 3)?;
        let (frequency_hz, modal_mass, damping_ratio) = (r8[0], r8[1], r8[2]);
        let hysteretic = r8.get(3).copied().unwrap_or(0.0);
        if frequency_hz <= 0.0 {
            return Err(self.error(
                n8,
                format!("mode {number}: the frequency must be > 0 Hz, got {frequency_hz}"),
            ));
        }
        // a structure that stands must not move freely: what is below is a
        // rigid-body mode (of a free FE model), what is above no structure's
        if frequency_hz < MIN_MODE_HZ {
            return Err(self.error(
                n8,
                format!(
                    "mode {number} at {frequency_hz:e} Hz: below {MIN_MODE_HZ} Hz it is a rigid-body mode (the FE \
                     model is free); a foundation is held: leave such modes out of the file"
                ),
            ));
        }
        if frequency_hz > MAX_MODE_HZ {
            return Err(self.error(
                n8,
                format!("mode {number} at {frequency_hz:e} Hz: above {MAX_MODE_HZ:e} Hz no structure has modes"),
            ));
        }
        if modal_mass <= 0.0 {
            return Err(self.error(
                n8,
                format!("mode {number}: the modal mass must be > 0 (1 for mass-normalised shapes), got {modal_mass}"),
            ));
        }
        if !(0.0..1.0).contains(&damping_ratio) {
            return Err(self.error(
                n8,
                format!("mode {number}: the viscous damping ratio must be in [0, 1), got {damping_ratio}"),
            ));
        }
        let _ = n7;
        let mut shape = BTreeMap::new();
        while !self.at_end() {
            let (n9, r9) = self.ints("record 9 (a node label)", 1)?;
            let (_, v) = self.reals(&format!("record 10 (node {}'s values)", r9[0]), 13, per_node as usize)?;
            if shape.insert(r9[0], [v[0], v[1], v[2]]).is_some() {
                return Err(self.error(n9, format!("mode {number}: node {} is given twice", r9[0])));
            }
        }
        Ok(Some(UffMode {
            number,
            frequency_hz,
            modal_mass,
            damping_ratio,
            hysteretic,
            shape,
            line: self.start,
        }))
    }
}

impl UffModal {
    /// Reads the datasets of the module documentation from `text`.
    pub fn parse(text: &str) -> Result<UffModal, Error> {
        let mut r = Reader {
            lines: text.lines().collect(),
            at: 0,
            dataset: 0,
            start: 0,
        };
        let mut units = None;
        let mut nodes = BTreeMap::new();
        let mut modes: Vec<UffMode> = Vec::new();
        while r.at < r.lines.len() {
            let l = r.lines[r.at];
            r.at += 1;
            if l.trim().is_empty() {
                continue;
            }
            if !delimiter(l) {
                return Err(Error {
                    origin: None,
                    path: "universal file".into(),
                    line: Some(r.at),
                    reason: format!("expected a dataset's opening -1, got {:?}", l.trim()),
                });
            }
            r.start = r.at;
            let Some(head) = r.lines.get(r.at) else {
                break;
            };
            let n = r.at + 1;
            let number = fields(head, 6).first().and_then(|x| x.parse::<i64>().ok());
            let Some(number) = number else {
                return Err(Error {
                    origin: None,
                    path: "universal file".into(),
                    line: Some(n),
                    reason: format!("expected a dataset number after -1, got {:?}", head.trim()),
                });
            };
            r.at += 1;
            r.dataset = number;
            match number {
                164 => {
                    if units.is_some() {
                        return Err(r.error(n, "a second units dataset (164)"));
                    }
                    units = Some(r.units()?);
                    r.skip()?;
                }
                15 => {
                    r.nodes15(&mut nodes)?;
                    r.skip()?;
                }
                2411 => {
                    r.nodes2411(&mut nodes)?;
                    r.skip()?;
                }
                55 => {
                    if let Some(m) = r.mode()? {
                        if let Some(first) = modes.iter().find(|o| o.number == m.number) {
                            return Err(r.error(
                                r.start,
                                format!(
                                    "mode number {} is given twice (also from line {})",
                                    m.number, first.line
                                ),
                            ));
                        }
                        modes.push(m);
                        r.skip()?;
                    }
                }
                _ => r.skip()?,
            }
        }
        if modes.is_empty() {
            return Err(Error::field(
                "universal file",
                "no normal modes: expected datasets 55 with analysis type 2",
            ));
        }
        Ok(UffModal { units, nodes, modes })
    }
}

/// Modes below this frequency (Hz) are refused as rigid-body modes: a
/// foundation is held (op2_to_unv.py leaves them out with `--min-frequency`).
pub const MIN_MODE_HZ: f64 = 1e-3;

/// Modes above this frequency (Hz) are refused: no structure has them.
pub const MAX_MODE_HZ: f64 = 1e9;

/// Writes a universal file of `nodes` (dataset 2411) and real normal
/// `modes` (dataset 55, three translations per node) in `units` (dataset
/// 164), every number to full precision (fields 25 wide, blank-separated):
/// what the tests and examples give the reader.
pub fn write(units: Units, nodes: &[(i64, [f64; 3])], modes: &[UffMode]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "    -1\n   164");
    let si = units
        == Units {
            length: 1.0,
            force: 1.0,
        };
    let _ = writeln!(
        s,
        "{:>10}{:<20}{:>10}",
        if si { 1 } else { 0 },
        if si { "SI" } else { "user" },
        2
    );
    let _ = writeln!(s, "{}{}{}", d25(units.length), d25(units.force), d25(1.0));
    let _ = writeln!(s, "{}", d25(273.15));
    let _ = writeln!(s, "    -1\n    -1\n  2411");
    for (label, x) in nodes {
        let _ = writeln!(s, "{label:>10}{:>10}{:>10}{:>10}", 1, 1, 11);
        let _ = writeln!(s, "{}{}{}", d25(x[0]), d25(x[1]), d25(x[2]));
    }
    let _ = writeln!(s, "    -1");
    for m in modes {
        let _ = writeln!(s, "    -1\n    55");
        for id in ["modes", "written by the isolator project", "NONE", "NONE", "NONE"] {
            let _ = writeln!(s, "{id}");
        }
        let _ = writeln!(s, "{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}", 1, 2, 2, 8, 2, 3);
        let _ = writeln!(s, "{:>10}{:>10}{:>10}{:>10}", 2, 4, 1, m.number);
        let _ = writeln!(
            s,
            "{}{}{}{}",
            e25(m.frequency_hz),
            e25(m.modal_mass),
            e25(m.damping_ratio),
            e25(m.hysteretic)
        );
        for (label, v) in &m.shape {
            let _ = writeln!(s, "{label:>10}");
            let _ = writeln!(s, "{}{}{}", e25(v[0]), e25(v[1]), e25(v[2]));
        }
        let _ = writeln!(s, "    -1");
    }
    s
}

/// `x` as 1PE25.16: every digit of a double.
fn e25(x: f64) -> String {
    fortran(x, 16, 25)
}

/// `x` as Fortran's 1PE13.5 writes it (`-1.23457E+00`).
pub fn e13(x: f64) -> String {
    fortran(x, 5, 13)
}

/// `x` as 1PD25.16 (`-1.2345678901234567D+00`): every digit of a double.
fn d25(x: f64) -> String {
    fortran(x, 16, 25).replace('E', "D")
}

fn fortran(x: f64, digits: usize, width: usize) -> String {
    let s = format!("{x:.digits$E}");
    // Rust writes 1.5E0 / 1.5E-7: the exponent signed, two digits at least
    let (mant, exp) = s.split_once('E').unwrap_or((&s, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let sign = if exp < 0 { '-' } else { '+' };
    format!("{:>width$}", format!("{mant}E{sign}{:02}", exp.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_modes() -> String {
        let nodes = [(1, [0.0, 0.0, 0.0]), (7, [0.5, -0.25, 1e-3])];
        let mode = |number, f: f64, shape: [[f64; 3]; 2]| UffMode {
            number,
            frequency_hz: f,
            modal_mass: 2.0,
            damping_ratio: 0.01,
            hysteretic: 0.0,
            shape: BTreeMap::from([(1, shape[0]), (7, shape[1])]),
            line: 0,
        };
        write(
            Units {
                length: 1.0,
                force: 1.0,
            },
            &nodes,
            &[
                mode(1, 12.5, [[0.0, 0.0, 1.0], [-0.5, 0.25, 2.0]]),
                mode(2, 31.0, [[1.0, 0.0, -1.0], [0.0, 1.5e-7, 3.0]]),
            ],
        )
    }

    #[test]
    fn what_is_written_is_read_back() {
        let u = UffModal::parse(&two_modes()).expect("reads");
        assert_eq!(
            u.units,
            Some(Units {
                length: 1.0,
                force: 1.0
            })
        );
        assert_eq!(u.nodes[&7], [0.5, -0.25, 1e-3]);
        assert_eq!(u.modes.len(), 2);
        let m = &u.modes[1];
        assert_eq!(
            (m.number, m.frequency_hz, m.modal_mass, m.damping_ratio),
            (2, 31.0, 2.0, 0.01)
        );
        assert_eq!(m.shape[&7], [0.0, 1.5e-7, 3.0]);
    }

    #[test]
    fn fields_that_touch_are_read_apart() {
        assert_eq!(e13(-1.0), " -1.00000E+00");
        assert_eq!(e13(1.5e-7), "  1.50000E-07");
        assert_eq!(d25(-1.0), "  -1.0000000000000000D+00");
        // the last node's values as E13.5 writes them, and with fields that touch
        let last = two_modes().lines().rev().nth(1).map(str::to_string).unwrap_or_default();
        for (line, want) in [
            (format!("{}{}{}", e13(0.0), e13(1.5e-7), e13(3.0)), [0.0, 1.5e-7, 3.0]),
            ("-1.000000E+00-2.000000E+00  3.00000E+00".to_string(), [-1.0, -2.0, 3.0]),
        ] {
            let u = UffModal::parse(&two_modes().replace(&last, &line)).expect("reads");
            assert_eq!(u.modes[1].shape[&7], want, "{line}");
        }
    }

    fn fails(text: &str, says: &[&str]) {
        let e = UffModal::parse(text).expect_err("refused").to_string();
        for s in says {
            assert!(e.contains(s), "{e:?} should say {s:?}");
        }
    }

    #[test]
    fn bad_files_name_the_dataset_the_line_and_the_problem() {
        let good = two_modes();
        // a rigid-body mode of a free model, and an absurd frequency
        fails(
            &good.replacen(&e25(12.5), &e25(1e-200), 1),
            &["dataset 55", "line", "rigid-body mode", "leave such modes out"],
        );
        fails(
            &good.replacen(&e25(12.5), &e25(1e12), 1),
            &["dataset 55", "no structure"],
        );
        // complex shapes (data type 5)
        fails(
            &good.replacen(
                "         1         2         2         8         2         3",
                "         1         2         2         8         5         3",
                1,
            ),
            &["dataset 55", "complex mode shapes"],
        );
        // a repeated mode number
        fails(
            &good.replace(
                "         2         4         1         2",
                "         2         4         1         1",
            ),
            &["mode number 1 is given twice"],
        );
        // NaN
        fails(
            &good.replacen(&e25(-0.5), "  NaN", 1),
            &["dataset 55", "line", "not a finite number"],
        );
        // no modes at all
        let nodes_only = good.split("    -1\n    55").next().unwrap_or_default().to_string();
        fails(&nodes_only, &["no normal modes"]);
        // a mode cut short
        let cut = good
            .rsplit_once("         7\n")
            .map(|(a, _)| format!("{a}         7\n    -1\n"))
            .unwrap_or_default();
        fails(&cut, &["dataset 55", "record 10"]);
        // a zero modal mass, a local coordinate system
        fails(
            &good.replacen(
                &format!("{}{}", e25(2.0), e25(0.01)),
                &format!("{}{}", e25(0.0), e25(0.01)),
                1,
            ),
            &["modal mass must be > 0"],
        );
        fails(
            &good.replacen(
                "         7         1         1        11",
                "         7         3         1        11",
                1,
            ),
            &["dataset 2411", "coordinate system 3"],
        );
        // something that is not a universal file
        fails("hello\n", &["universal file", "opening -1"]);
        // a mode number wider than its field is refused, not split
        fails(
            &good.replace(
                "         2         4         1         2",
                "         2         4         1 99999999999999999999999",
            ),
            &["dataset 55", "record 7"],
        );
        // velocity shapes are not displacements
        fails(
            &good.replacen(
                "         1         2         2         8         2         3",
                "         1         2         2        11         2         3",
                1,
            ),
            &["specific data type 11", "velocity"],
        );
    }
}

//! `isolator frf`: the complex mobilities of the coupled isolator and of its
//! three substructures, as CSV and as Universal File Format dataset 58
//! (docs/frf.md): Γ (Eq. 37), α (Eq. 22), β (Eq. 27, per limb) and the
//! foundation's γ with its joint masses.

use crate::write_atomic;
use clap::Args;
use isolator_model::system::LimbModel;
use isolator_model::{C64, Error, Model};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Args)]
pub struct FrfArgs {
    /// Lowest frequency, Hz [default: 0.5, or a tabulated foundation's first
    /// frequency if higher].
    #[arg(long, allow_negative_numbers = true)]
    from: Option<f64>,
    /// Highest frequency, Hz [default: 200, or a tabulated foundation's last
    /// frequency if lower].
    #[arg(long, allow_negative_numbers = true)]
    to: Option<f64>,
    /// Number of frequencies (rounded to six significant digits, the UFF
    /// abscissa's precision, so that CSV and UFF hold the same points).
    #[arg(long, default_value_t = 500)]
    points: usize,
    /// Logarithmic spacing.
    #[arg(long)]
    log: bool,
    /// Folder for coupled, source, limbs and foundation .csv/.uff (created
    /// if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Most frequencies of one export (the coupled UFF holds 144 records of
/// one line per frequency: 20,000 points make about 160 MB).
const MAX_POINTS: usize = 20_000;

/// What a DOF is, for its units and UFF codes.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// Translation: velocity m/s, force N.
    Translation,
    /// Rotation: angular velocity rad/s, moment N·m.
    Rotation,
}

/// One response or reference DOF of an FRF.
#[derive(Clone)]
struct Dof {
    /// Response name (a velocity), e.g. `vS_z`, `vC3`.
    response: String,
    /// Reference name (a force), e.g. `FS_z`, `FC3`.
    reference: String,
    /// UFF entity name (10 characters at most).
    entity: String,
    /// UFF node.
    node: u32,
    /// UFF direction: 1–3 translations, 4–6 rotations, 0 scalar (axial).
    dir: i32,
    kind: Kind,
}

impl Dof {
    fn velocity_unit(&self) -> &'static str {
        match self.kind {
            Kind::Translation => "m/s",
            Kind::Rotation => "rad/s",
        }
    }

    fn force_unit(&self) -> &'static str {
        match self.kind {
            Kind::Translation => "N",
            Kind::Rotation => "N m",
        }
    }
}

/// The source's centre of mass: node 1, directions 1–6 of the project's
/// frame (z down).
fn source_dofs() -> Vec<Dof> {
    const AXIS: [&str; 3] = ["x", "y", "z"];
    (0..6)
        .map(|k| Dof {
            response: format!("{}S_{}", if k < 3 { "v" } else { "w" }, AXIS[k % 3]),
            reference: format!("{}S_{}", if k < 3 { "F" } else { "M" }, AXIS[k % 3]),
            entity: "SOURCE".into(),
            node: 1,
            dir: k as i32 + 1,
            kind: if k < 3 { Kind::Translation } else { Kind::Rotation },
        })
        .collect()
}

/// The bottom joints A1–A6: nodes 11–16, direction 3 (transverse, +z);
/// on a modal foundation, whose joints move in three directions, x, y, z
/// of each (directions 1–3, `vA1_x`, `FA1_x`, …).
fn joint_dofs(model: &Model) -> Vec<Dof> {
    if model.joint_dofs() == 18 {
        const AXIS: [&str; 3] = ["x", "y", "z"];
        return (1..=6)
            .flat_map(|i| {
                (0..3).map(move |k| Dof {
                    response: format!("vA{i}_{}", AXIS[k]),
                    reference: format!("FA{i}_{}", AXIS[k]),
                    entity: format!("JOINT_A{i}"),
                    node: 10 + i,
                    dir: k as i32 + 1,
                    kind: Kind::Translation,
                })
            })
            .collect();
    }
    (1..=6)
        .map(|i| Dof {
            response: format!("vC{i}"),
            reference: format!("FC{i}"),
            entity: format!("JOINT_A{i}"),
            node: 10 + i,
            dir: 3,
            kind: Kind::Translation,
        })
        .collect()
}

/// A limb end along its axis S_i: nodes 21–26 (top) and 31–36 (bottom),
/// direction 0 (a scalar DOF along the limb).
fn limb_end(i: usize, top: bool) -> Dof {
    let end = if top { "top" } else { "bot" };
    Dof {
        response: format!("v{i}_{end}"),
        reference: format!("f{i}_{end}"),
        entity: format!("LIMB{i}"),
        node: if top { 20 } else { 30 } + i as u32,
        dir: 0,
        kind: Kind::Translation,
    }
}

/// One FRF: response and reference DOF.
struct Frf {
    response: Dof,
    reference: Dof,
}

/// A file's worth of FRFs and their values, `values[point][frf]`.
struct Set {
    file: &'static str,
    /// What the set is, for the UFF's first ID line.
    what: &'static str,
    frfs: Vec<Frf>,
    values: Vec<Vec<C64>>,
}

fn all_pairs(rows: &[Dof], cols: &[Dof]) -> Vec<Frf> {
    rows.iter()
        .flat_map(|r| {
            cols.iter().map(|c| Frf {
                response: r.clone(),
                reference: c.clone(),
            })
        })
        .collect()
}

/// `n` frequencies from `from` to `to`, each rounded to six significant
/// digits (the first upwards, the last downwards, so that they stay in the
/// band); refused when rounding makes two of them equal.
fn frequencies(from: f64, to: f64, n: usize, log: bool) -> Result<Vec<f64>, Error> {
    if n > MAX_POINTS {
        return Err(Error::field(
            "--points",
            format!("at most {MAX_POINTS} frequencies in one export, got {n}"),
        ));
    }
    let raw = isolator_model::sweep::frequencies(from, to, n, log)?;
    let six = |x: f64| -> f64 { format!("{x:.5e}").parse().expect("a formatted number parses") };
    let step = |x: f64| 10f64.powi(x.abs().log10().floor() as i32 - 5);
    let last = raw.len() - 1;
    let mut out = Vec::with_capacity(raw.len());
    for (k, &f) in raw.iter().enumerate() {
        let mut r = six(f);
        if k == 0 && r < from {
            r = six(r + step(r));
        }
        if k == last && r > to {
            r = six(r - step(r));
        }
        if let Some(&prev) = out.last()
            && r <= prev
        {
            return Err(Error::field(
                "--points",
                format!(
                    "{n} frequencies in {from}–{to} Hz are closer than six significant digits \
                         (the UFF abscissa's precision) near {f} Hz: give fewer"
                ),
            ));
        }
        out.push(r);
    }
    Ok(out)
}

/// The four sets at `freqs`, computed in parallel over the frequencies.
fn compute(model: &Model, freqs: &[f64]) -> Result<Vec<Set>, Error> {
    let (s, j) = (source_dofs(), joint_dofs(model));
    let (nc, nj) = (6 + j.len(), j.len());
    let sj: Vec<Dof> = s.iter().chain(&j).cloned().collect();
    let mut limbs = Vec::new();
    for (i, l) in model.limbs.iter().enumerate() {
        let (top, bot) = (limb_end(i + 1, true), limb_end(i + 1, false));
        match l.model {
            LimbModel::SpringDamper => limbs.push(Frf {
                response: Dof {
                    response: format!("de{}", i + 1),
                    reference: String::new(),
                    ..top.clone()
                },
                reference: Dof {
                    response: String::new(),
                    reference: format!("f{}", i + 1),
                    ..top
                },
            }),
            LimbModel::Rod { .. } => {
                limbs.push(Frf {
                    response: top.clone(),
                    reference: top.clone(),
                });
                limbs.push(Frf {
                    response: top,
                    reference: bot,
                });
            }
        }
    }
    let per_point: Vec<[Vec<C64>; 4]> = freqs
        .par_iter()
        .map(|&f| -> Result<[Vec<C64>; 4], Error> {
            let omega = Model::omega(f)?;
            let gamma = model.coupled_mobility_matrix(f)?;
            let alpha = model.source.mobility(omega);
            let found = model.joint_mobility(f)?;
            let mut beta = Vec::with_capacity(12);
            for l in &model.limbs {
                match l.rod_mobility(omega) {
                    None => beta.push(l.flexibility(omega)),
                    Some((b11, b12)) => beta.extend([b11, b12]),
                }
            }
            let rows = |n: usize, at: &dyn Fn(usize, usize) -> C64| -> Vec<C64> {
                (0..n * n).map(|k| at(k / n, k % n)).collect()
            };
            Ok([
                rows(nc, &|r, c| gamma[(r, c)]),
                rows(6, &|r, c| alpha[(r, c)]),
                beta,
                rows(nj, &|r, c| found[(r, c)]),
            ])
        })
        .collect::<Result<_, _>>()?;
    // per point [Γ, α, β, γ] into one list per set, moved, not copied
    let mut columns: [Vec<Vec<C64>>; 4] = std::array::from_fn(|_| Vec::with_capacity(freqs.len()));
    for point in per_point {
        for (column, values) in columns.iter_mut().zip(point) {
            column.push(values);
        }
    }
    let [gamma_c, alpha_c, beta_c, found_c] = columns;
    let sets = vec![
        Set {
            file: "coupled",
            what: "coupled mobility Gamma (Eq. 37)",
            frfs: all_pairs(&sj, &sj),
            values: gamma_c,
        },
        Set {
            file: "source",
            what: "source mobility alpha = Y_S (Eq. 22)",
            frfs: all_pairs(&s, &s),
            values: alpha_c,
        },
        Set {
            file: "limbs",
            what: "limb axial mobility beta (Eq. 27)",
            frfs: limbs,
            values: beta_c,
        },
        Set {
            file: "foundation",
            what: "foundation mobility gamma, joint masses incl.",
            frfs: all_pairs(&j, &j),
            values: found_c,
        },
    ];
    for set in &sets {
        debug_assert!(set.values.iter().all(|v| v.len() == set.frfs.len()));
        if let Some((k, _)) = set
            .values
            .iter()
            .enumerate()
            .find(|(_, v)| v.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()))
        {
            return Err(Error::field(
                "frf",
                format!(
                    "the {} at {} Hz leaves double precision (a stiffness, damping or mass is too large or too small)",
                    set.what, freqs[k]
                ),
            ));
        }
    }
    Ok(sets)
}

/// The CSV: `frequency [Hz]`, then `Re <response>/<reference> [unit]` and
/// `Im …` per FRF; every number in Rust's shortest round-trip form.
fn csv(set: &Set, freqs: &[f64]) -> String {
    let mut s = String::from("frequency [Hz]");
    for f in &set.frfs {
        let force = match f.reference.kind {
            Kind::Translation => "N",
            Kind::Rotation => "(N m)",
        };
        let unit = format!("({})/{force}", f.response.velocity_unit());
        let name = format!("{}/{}", f.response.response, f.reference.reference);
        let _ = write!(s, ",Re {name} [{unit}],Im {name} [{unit}]");
    }
    s.push('\n');
    for (f, v) in freqs.iter().zip(&set.values) {
        let _ = write!(s, "{f:e}");
        for z in v {
            let _ = write!(s, ",{:e},{:e}", z.re, z.im);
        }
        s.push('\n');
    }
    s
}

/// `x` in a Fortran-style `E` field of `width` with `decimals` digits after
/// the point (`d.dddE±XX`, right-aligned): UFF's `E13.5` and `E20.12`.
fn e_field(x: f64, width: usize, decimals: usize) -> String {
    let t = format!("{x:.decimals$e}");
    let (mantissa, exp) = t.split_once('e').expect("exponent form");
    let exp: i32 = exp.parse().expect("an exponent");
    let sign = if exp < 0 { '-' } else { '+' };
    format!("{:>width$}", format!("{mantissa}E{sign}{:02}", exp.abs()))
}

/// One UFF-58 record (ASCII, complex double precision, abscissa given per
/// point): function type 4 (FRF), ordinate velocity (11) over excitation
/// force (13), abscissa frequency (18) in Hz.
fn uff_record(out: &mut String, set: &Set, k: usize, id: usize, freqs: &[f64], origin: &str) {
    let f = &set.frfs[k];
    let (r, c) = (&f.response, &f.reference);
    let line = |out: &mut String, text: &str| {
        let text: String = text.chars().filter(char::is_ascii).take(80).collect();
        let _ = writeln!(out, "{text:<80}");
    };
    let _ = writeln!(out, "{:>6}\n{:>6}", -1, 58);
    line(out, &format!("{}: {}/{}", set.what, r.response, c.reference));
    line(out, &format!("isolator {}: {origin}", env!("CARGO_PKG_VERSION")));
    line(out, "NONE");
    line(
        out,
        "node 1 source centre of mass (dir 1-6), 11-16 joints A1-A6 (dir 3), z down",
    );
    line(out, "nodes 21-26 / 31-36 limb tops / bottoms (dir 0: along the limb)");
    let _ = writeln!(
        out,
        "{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}",
        4, id, 0, 0, r.entity, r.node, r.dir, c.entity, c.node, c.dir
    );
    let _ = writeln!(
        out,
        "{:>10}{:>10}{:>10}{}{}{}",
        6,
        freqs.len(),
        0,
        e_field(0.0, 13, 5),
        e_field(0.0, 13, 5),
        e_field(0.0, 13, 5)
    );
    let axis = |out: &mut String, code: i32, length: i32, force: i32, label: &str, unit: &str| {
        let _ = writeln!(out, "{code:>10}{length:>5}{force:>5}{:>5} {label:<20} {unit:<20}", 0);
    };
    axis(out, 18, 0, 0, "Frequency", "Hz");
    let rotation = r.kind == Kind::Rotation;
    axis(out, 11, if rotation { 0 } else { 1 }, 0, "Velocity", r.velocity_unit());
    let moment = c.kind == Kind::Rotation;
    axis(out, 13, if moment { 1 } else { 0 }, 1, "Force", c.force_unit());
    axis(out, 0, 0, 0, "NONE", "NONE");
    for (fq, v) in freqs.iter().zip(&set.values) {
        let z = v[k];
        let _ = writeln!(
            out,
            "{}{}{}",
            e_field(*fq, 13, 5),
            e_field(z.re, 20, 12),
            e_field(z.im, 20, 12)
        );
    }
    let _ = writeln!(out, "{:>6}", -1);
}

fn uff(set: &Set, freqs: &[f64], origin: &str) -> String {
    let mut out = String::with_capacity(set.frfs.len() * (freqs.len() + 14) * 60);
    for k in 0..set.frfs.len() {
        uff_record(&mut out, set, k, k + 1, freqs, origin);
    }
    out
}

/// `isolator frf`: computes the four sets and writes `<set>.csv` and
/// `<set>.uff` into `--out`; nothing is written if any frequency fails.
pub fn frf_cmd(model: &Model, origin: &str, a: &FrfArgs) -> Result<(), Error> {
    let (lo, hi) = super::default_band(model);
    let (from, to) = (a.from.unwrap_or(lo), a.to.unwrap_or(hi));
    let freqs = frequencies(from, to, a.points, a.log)?;
    let sets = compute(model, &freqs)?;
    let files: Vec<(String, String)> = sets
        .par_iter()
        .flat_map(|s| {
            [
                (format!("{}.csv", s.file), csv(s, &freqs)),
                (format!("{}.uff", s.file), uff(s, &freqs, origin)),
            ]
        })
        .collect();
    for (name, text) in &files {
        write_atomic(&a.out.join(name), text.as_bytes())?;
    }
    eprintln!(
        "wrote {} FRFs at {} frequencies {}–{} Hz to {}/{{coupled,source,limbs,foundation}}.{{csv,uff}}",
        sets.iter().map(|s| s.frfs.len()).sum::<usize>(),
        freqs.len(),
        freqs[0],
        freqs[freqs.len() - 1],
        a.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fortran_fields_have_their_width_and_round_trip_their_digits() {
        for (x, w, d) in [
            (0.0, 13, 5),
            (-1.5e-7, 20, 12),
            (123.456789, 13, 5),
            (-9.999999999999e99, 20, 12),
            (1e-120, 20, 12),
        ] {
            let s = e_field(x, w, d);
            assert_eq!(s.len(), w, "{s:?}");
            let back: f64 = s.trim().parse().unwrap();
            assert!(
                (back - x).abs() <= 0.5 * 10f64.powi(-(d as i32)) * x.abs() * 10.0,
                "{x} -> {s}"
            );
        }
        assert_eq!(e_field(-1.5e-7, 20, 12), " -1.500000000000E-07");
    }

    #[test]
    fn frequencies_have_six_digits_stay_in_the_band_and_stay_distinct() {
        let f = frequencies(0.123456789, 199.9999999, 300, true).unwrap();
        assert!(f[0] >= 0.123456789 && f[299] <= 199.9999999, "{} {}", f[0], f[299]);
        assert!(f.windows(2).all(|w| w[1] > w[0]));
        for x in &f {
            assert_eq!(format!("{x:.5e}").parse::<f64>().unwrap(), *x);
        }
        let e = frequencies(100.0, 100.01, 1000, false).unwrap_err();
        assert!(e.to_string().contains("--points"), "{e}");
    }
}

//! The writers of the command's outputs: JSON values of complex numbers and
//! of a harmonic case, the sweep's CSV and NumPy files, the Modelica class
//! of the state-space model.

pub(crate) use isolator_model::documents::{sweep_columns, sweep_row};
use isolator_model::sweep::SweepPoint;
use isolator_model::{C64, Error, Model};
pub(crate) use isolator_model::{TWIST, WRENCH};
use nalgebra::Vector6;
use rayon::prelude::*;
use std::path::Path;
pub(crate) const TWIST_UNIT: [&str; 6] = ["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"];

pub(crate) fn polar(z: &C64) -> String {
    format!("{:>12.5e} ∠{:>8.2}°", z.norm(), z.arg().to_degrees())
}

/// The sweep's CSV ([`sweep_columns`]); a NaN is written as an empty field.
pub(crate) fn sweep_csv(points: &[SweepPoint], force: &Vector6<C64>) -> String {
    let columns = sweep_columns(force);
    let mut s = columns.join(",");
    s.push('\n');
    // rows formatted in parallel chunks, each into one buffer (the text is
    // most of a large sweep's cost)
    let chunks: Vec<String> = points
        .par_chunks(4096)
        .map(|chunk| {
            use std::fmt::Write as _;
            let mut t = String::with_capacity(chunk.len() * 900);
            let mut row = Vec::with_capacity(columns.len());
            for p in chunk {
                sweep_row(p, force, &mut row);
                for (k, v) in row.iter().enumerate() {
                    if k > 0 {
                        t.push(',');
                    }
                    if !v.is_nan() {
                        let _ = write!(t, "{v:e}");
                    }
                }
                t.push('\n');
            }
            t
        })
        .collect();
    s.reserve(chunks.iter().map(String::len).sum());
    for c in chunks {
        s.push_str(&c);
    }
    s
}

/// The sweep as a NumPy `.npy` file (format 1.0): a structured array of one
/// little-endian float64 field per column, named as the CSV's header
/// (`np.load(f)["T_P [dB]"]`, `pandas.DataFrame(np.load(f))`); NaN where
/// the CSV is empty.
pub(crate) fn sweep_npy(points: &[SweepPoint], force: &Vector6<C64>) -> Vec<u8> {
    let columns = sweep_columns(force);
    let mut body = Vec::with_capacity(points.len() * columns.len());
    let mut row = Vec::with_capacity(columns.len());
    for p in points {
        sweep_row(p, force, &mut row);
        body.extend_from_slice(&row);
    }
    structured_npy(&columns, points.len(), &body)
}

/// A NumPy file (format 1.0) of a structured float64 array: `rows` records
/// of the fields `names`, from `body` row by row.
pub(crate) fn structured_npy(names: &[String], rows: usize, body: &[f64]) -> Vec<u8> {
    debug_assert_eq!(body.len(), rows * names.len());
    let fields: Vec<String> = names
        .iter()
        .map(|c| format!("('{}', '<f8')", c.replace('\\', "\\\\").replace('\'', "\\'")))
        .collect();
    let mut header = format!(
        "{{'descr': [{}], 'fortran_order': False, 'shape': ({rows},), }}",
        fields.join(", ")
    );
    // magic (6) + version (2) + length (2) + header, padded to 64 bytes
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + body.len() * 8);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in body {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// The state-space model as a Modelica class named after the file
/// (`Modelica.Blocks.Interfaces.MIMO` with u[12], y[24] around a
/// `Modelica.Blocks.Continuous.StateSpace`), the names of its states, inputs
/// and outputs in comments; numbers in their shortest exact form.
#[allow(clippy::too_many_arguments)]
pub(crate) fn modelica_statespace(
    model: &Model,
    path: &Path,
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
    c: &nalgebra::DMatrix<f64>,
    d: &nalgebra::DMatrix<f64>,
    states: &[String],
    inputs: &[String],
    outputs: &[String],
) -> Result<String, Error> {
    use std::fmt::Write as _;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("Isolator");
    let ok = !stem.is_empty()
        && stem.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && stem.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        return Err(Error::field(
            "--out",
            format!(
                "a Modelica file is named after its class: \"{stem}\" is not a Modelica identifier \
                 (letters, digits and _, not starting with a digit), e.g. Isolator.mo"
            ),
        ));
    }
    let matrix = |m: &nalgebra::DMatrix<f64>| -> String {
        let mut t = String::from("[");
        for r in 0..m.nrows() {
            if r > 0 {
                t.push_str(";\n    ");
            }
            for col in 0..m.ncols() {
                if col > 0 {
                    t.push_str(", ");
                }
                let _ = write!(t, "{:e}", m[(r, col)]);
            }
        }
        t.push(']');
        t
    };
    let esc = |x: &str| x.replace('\\', "\\\\").replace('"', "\\\"");
    let mut o = String::new();
    let _ = writeln!(
        o,
        "model {stem} \"Linear state-space model of the isolator \\\"{}\\\" about its static equilibrium (isolator statespace): \
         dx/dt = A x + B u, y = C x + D u; SI units, global axes z down, axial forces positive in tension\"",
        esc(&model.config.name)
    );
    let _ = writeln!(
        o,
        "  extends Modelica.Blocks.Interfaces.MIMO(final nin = {}, final nout = {});",
        b.ncols(),
        c.nrows()
    );
    for (what, names) in [("u", inputs), ("y", outputs), ("x", states)] {
        for (k, n) in names.iter().enumerate() {
            let _ = writeln!(o, "  // {what}[{}]: {n}", k + 1);
        }
    }
    for (name, m) in [("A", a), ("B", b), ("C", c), ("D", d)] {
        let _ = writeln!(
            o,
            "  parameter Real {name}[{}, {}] = {};",
            m.nrows(),
            m.ncols(),
            matrix(m)
        );
    }
    let _ = writeln!(
        o,
        "  Modelica.Blocks.Continuous.StateSpace stateSpace(final A = A, final B = B, final C = C, final D = D, \
         initType = Modelica.Blocks.Types.Init.InitialState);"
    );
    o.push_str("equation\n  connect(u, stateSpace.u);\n  connect(stateSpace.y, y);\n");
    let _ = writeln!(o, "end {stem};");
    Ok(o)
}

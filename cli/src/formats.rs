//! The writers of the command's outputs: JSON values of complex numbers and
//! of a harmonic case, the sweep's CSV and NumPy files, the Modelica class
//! of the state-space model.

use isolator_model::sweep::{SweepPoint, degrees, modulus};
use isolator_model::system::force_transmissibility;
use isolator_model::{C64, Error, Model, Response};
pub(crate) use isolator_model::{TWIST, WRENCH};
use nalgebra::Vector6;
use rayon::prelude::*;
use std::path::Path;
pub(crate) const TWIST_UNIT: [&str; 6] = ["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"];

pub(crate) fn cjson(z: &C64) -> serde_json::Value {
    serde_json::json!([z.re, z.im])
}

pub(crate) fn vjson(v: &Vector6<C64>) -> serde_json::Value {
    serde_json::Value::Array(v.iter().map(cjson).collect())
}

/// The `case --json` object.
pub(crate) fn case_json(r: &Response) -> serde_json::Value {
    serde_json::json!({
        "frequency_hz": r.frequency_hz,
        "axial_force": vjson(&r.axial_force),
        "source_velocity": vjson(&r.source_velocity),
        "joint_velocity": vjson(&r.joint_velocity),
        "joint_force": vjson(&r.joint_force),
        "power_in": r.power_in,
        "power_out": r.power_out,
        "power_dissipated": r.power_dissipated,
        "transmissibility": r.transmissibility,
    })
}

pub(crate) fn polar(z: &C64) -> String {
    format!("{:>12.5e} ∠{:>8.2}°", z.norm(), z.arg().to_degrees())
}

/// The sweep's columns: magnitudes, then (appended, so that the first 24
/// columns keep their places) the phases of the complex quantities, the
/// moduli of the transmitted resultant `W_C` and the force transmissibility
/// `T_F,k = |W_C,k| / |F_S,k|` of each excited direction.
pub(crate) fn sweep_columns(force: &Vector6<C64>) -> Vec<String> {
    const UNIT: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];
    let mut c: Vec<String> = [
        "frequency [Hz]",
        "P_in [W]",
        "P_out [W]",
        "P_diss [W]",
        "T_P [1]",
        "T_P [dB]",
    ]
    .map(String::from)
    .into();
    for (name, unit) in [
        ("|f", "| [N]"),
        ("|v_C", "| [m/s]"),
        ("|F_C", "| [N]"),
        ("arg f", " [deg]"),
        ("arg v_C", " [deg]"),
        ("arg F_C", " [deg]"),
    ] {
        c.extend((1..=6).map(|i| format!("{name}{i}{unit}")));
    }
    for (k, name) in WRENCH.iter().enumerate() {
        c.push(format!("|W_C {name}| [{}]", UNIT[k]));
    }
    // the directions with a T_F are those force_transmissibility gives one
    let excited = force_transmissibility(force, &Vector6::from_element(1.0));
    c.extend(
        (0..6)
            .filter(|&k| excited[k].is_some())
            .map(|k| format!("T_F {} [1]", WRENCH[k])),
    );
    c
}

/// One sweep point's values in the order of [`sweep_columns`]; `T_P [dB]`
/// is NaN where T_P ≤ 0 (a lossless foundation's rounding around 0).
pub(crate) fn sweep_row(p: &SweepPoint, force: &Vector6<C64>, out: &mut Vec<f64>) {
    out.clear();
    out.extend([
        p.frequency_hz,
        p.power_in,
        p.power_out,
        p.power_dissipated,
        p.transmissibility,
        if p.transmissibility > 0.0 {
            10.0 * p.transmissibility.log10()
        } else {
            f64::NAN
        },
    ]);
    let amplitudes = [&p.axial_force, &p.joint_velocity, &p.joint_force];
    for v in amplitudes {
        out.extend(v.iter().map(modulus));
    }
    for v in amplitudes {
        out.extend(v.iter().map(degrees));
    }
    let transmitted = Vector6::from(p.transmitted.map(|z| modulus(&z)));
    out.extend_from_slice(transmitted.as_slice());
    out.extend(force_transmissibility(force, &transmitted).iter().flatten());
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
    let fields: Vec<String> = columns
        .iter()
        .map(|c| format!("('{}', '<f8')", c.replace('\\', "\\\\").replace('\'', "\\'")))
        .collect();
    let mut header = format!(
        "{{'descr': [{}], 'fortran_order': False, 'shape': ({},), }}",
        fields.join(", "),
        points.len()
    );
    // magic (6) + version (2) + length (2) + header, padded to 64 bytes
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + points.len() * columns.len() * 8);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    let mut row = Vec::with_capacity(columns.len());
    for p in points {
        sweep_row(p, force, &mut row);
        for v in &row {
            out.extend_from_slice(&v.to_le_bytes());
        }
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

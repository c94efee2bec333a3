//! `isolator statespace`: A, B, C, D of the realisation as JSON or Modelica.

use super::*;

#[derive(Args)]
pub(crate) struct StatespaceArgs {
    /// Output file: JSON, or a Modelica class if it ends in .mo (named after
    /// the file, using Modelica.Blocks.Continuous.StateSpace).
    #[arg(long, value_name = "FILE.json|FILE.mo")]
    pub(crate) out: PathBuf,
}

/// `isolator statespace`: A, B, C, D of the realisation (docs/model.md §5)
/// and the names of its states, inputs and outputs, as JSON.
pub(crate) fn statespace(model: &Model, a: &StatespaceArgs) -> Result<(), Error> {
    let real = Realisation::new(model)?;
    let (c_y, d_y) = real.output_matrices();
    let nq = real.Pq.nrows();
    let axes = ["x", "y", "z", "rx", "ry", "rz"];
    let q_name = |i: usize| -> String {
        if i < 6 {
            format!("source.{}", axes[i])
        } else if i < 6 + real.n_modes {
            format!("plate.eta[{}]", i - 5)
        } else {
            format!("joint[{}].w", i - 5 - real.n_modes)
        }
    };
    // each state is one coordinate of q (q = Pq x) or one velocity (q̇ = Vx x)
    let mut states = Vec::with_capacity(real.n_states());
    for j in 0..real.n_states() {
        let find = |m: &nalgebra::DMatrix<f64>| (0..nq).find(|&i| m[(i, j)] == 1.0);
        let name = match (find(&real.Pq), find(&real.Vx)) {
            (Some(i), _) => q_name(i),
            (None, Some(i)) => format!("der({})", q_name(i)),
            (None, None) => format!("x[{}]", j + 1),
        };
        states.push(name);
    }
    let mut inputs: Vec<String> = WRENCH.iter().map(|w| format!("source.{w}")).collect();
    inputs.extend((1..=6).map(|i| format!("plate.F[{i}]")));
    let mut outputs: Vec<String> = TWIST.iter().map(|w| format!("source.{w}")).collect();
    outputs.extend((1..=6).map(|i| format!("limb[{i}].f")));
    outputs.extend((1..=6).map(|i| format!("joint[{i}].v")));
    outputs.extend((1..=6).map(|i| format!("joint[{i}].F")));
    let rows = |m: &nalgebra::DMatrix<f64>| -> serde_json::Value {
        (0..m.nrows())
            .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>()
            .into()
    };
    let doc = serde_json::json!({
        "description": "linear state-space model of the isolator's time-domain realisation about the static \
            equilibrium: dx/dt = A x + B u, y = C x + D u (SI units, global axes z down, axial forces + in tension; \
            inputs: the wrench on the source at its centre of mass and transverse forces on the plate at the \
            joints; outputs: the source's twist, the axial forces, the joints' transverse velocities and the \
            forces on the plate)",
        "config": model.config.name,
        "states": states,
        "inputs": inputs,
        "outputs": outputs,
        "A": rows(&real.A),
        "B": rows(&real.B),
        "C": rows(&c_y),
        "D": rows(&d_y),
    });
    let modelica = a.out.extension().and_then(|e| e.to_str()) == Some("mo");
    let text = if modelica {
        modelica_statespace(model, &a.out, &real.A, &real.B, &c_y, &d_y, &states, &inputs, &outputs)?
    } else {
        serde_json::to_string_pretty(&doc).map_err(|e| Error::field("statespace", e.to_string()))?
    };
    write_atomic(&a.out, text.as_bytes())?;
    println!(
        "wrote {}: {} states, {} inputs, {} outputs",
        a.out.display(),
        real.n_states(),
        real.B.ncols(),
        c_y.nrows()
    );
    Ok(())
}

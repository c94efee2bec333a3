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
    let ss = isolator_model::documents::StateSpace::of(model)?;
    let (states, inputs, outputs) = (&ss.states, &ss.inputs, &ss.outputs);
    let doc = ss.document(model);
    let modelica = a.out.extension().and_then(|e| e.to_str()) == Some("mo");
    let text = if modelica {
        modelica_statespace(model, &a.out, &ss.a, &ss.b, &ss.c, &ss.d, states, inputs, outputs)?
    } else {
        serde_json::to_string_pretty(&doc).map_err(|e| Error::field("statespace", e.to_string()))?
    };
    write_atomic(&a.out, text.as_bytes())?;
    outln!(
        "wrote {}: {} states, {} inputs, {} outputs",
        a.out.display(),
        ss.a.nrows(),
        ss.b.ncols(),
        ss.c.nrows()
    );
    Ok(())
}

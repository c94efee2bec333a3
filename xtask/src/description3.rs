//! Renders the FMI 3.0 `modelDescription.xml` (from the same variable table
//! as the FMI 2.0 one, grouped into array variables by
//! [`fmu_schema::fmi3`], and `modelDescription-template/modelDescription3.xml.in`).
//! The model structure is the FMI 2.0 one's (the exact Jacobian's pattern)
//! gathered per FMI 3.0 variable.

use crate::description::{
    attributes, bounds, description_of, escape_attr, log_categories, structure, unit_definitions_of,
};
use crate::xml::{close, fragment, open};
use fmu_schema::fmi3::{Role, Table3, Var3, rate_unit, start_text, table3, type_name};
use fmu_schema::variables::{Causality, DISPLAY_UNITS, ModelKind, Params, Variable};
use quick_xml::events::{BytesStart, Event};

/// The unit of FMI 3.0 variable `v`.
fn unit_of(table: &[Variable], v: &Var3) -> Option<&'static str> {
    match v.role {
        Role::Time => Some("s"),
        Role::Rows => table[v.rows[0]].unit,
        Role::InputRates => table[v.rows[0]].unit.map(rate_unit).filter(|u| !u.is_empty()),
    }
}

fn model_variables(table: &[Variable], t3: &Table3) -> Result<String, String> {
    fragment(2, |w| {
        open(w, "ModelVariables", &[])?;
        for v in &t3.vars {
            let (tag, causality, variability, initial) = match v.role {
                Role::Time => ("Float64", "independent", "continuous", None),
                Role::InputRates => ("Float64", "input", "continuous", None),
                Role::Rows => {
                    let r = &table[v.rows[0]];
                    let (c, var, init) = attributes(r);
                    (type_name(r.kind), c, var, init)
                }
            };
            let vr = v.vr.to_string();
            let mut e = BytesStart::new(tag);
            e.push_attribute(("name", v.name.as_str()));
            e.push_attribute(("valueReference", vr.as_str()));
            e.push_attribute(("description", v.description.as_str()));
            e.push_attribute(("causality", causality));
            e.push_attribute(("variability", variability));
            if let Some(i) = initial {
                e.push_attribute(("initial", i));
            }
            let unit = unit_of(table, v);
            if let Some(u) = unit {
                e.push_attribute(("unit", u));
                if let Some((_, display, _)) = DISPLAY_UNITS.iter().find(|d| d.0 == u) {
                    e.push_attribute(("displayUnit", *display));
                }
            }
            if v.role == Role::Rows {
                let (min, max) = bounds(table[v.rows[0]].range);
                if let Some(m) = &min {
                    e.push_attribute(("min", m.as_str()));
                }
                if let Some(m) = &max {
                    e.push_attribute(("max", m.as_str()));
                }
            }
            let derivative_of = match v.role {
                Role::InputRates => Some(t3.of_row[v.rows[0]].0),
                Role::Rows => table[v.rows[0]]
                    .derivative
                    .and_then(|k| table.iter().position(|r| r.state == Some(k)))
                    .map(|r| t3.of_row[r].0),
                Role::Time => None,
            }
            .map(|k| k.to_string());
            if let Some(d) = &derivative_of {
                e.push_attribute(("derivative", d.as_str()));
            }
            let start = start_text(table, v);
            if let Some(s) = &start {
                e.push_attribute(("start", s.as_str()));
            }
            if v.dims.is_empty() {
                w.write_event(Event::Empty(e))?;
            } else {
                w.write_event(Event::Start(e))?;
                for d in &v.dims {
                    let d = d.to_string();
                    w.write_event(Event::Empty(
                        BytesStart::new("Dimension").with_attributes([("start", d.as_str())]),
                    ))?;
                }
                close(w, tag)?;
            }
        }
        close(w, "ModelVariables")
    })
}

/// The FMI 3.0 variables (value references) of 1-based FMI 2.0 indices.
fn vars_of(t3: &Table3, indices: &[usize]) -> Vec<u32> {
    let mut v: Vec<u32> = indices.iter().map(|i| t3.of_row[i - 1].0 as u32).collect();
    v.sort_unstable();
    v.dedup();
    v
}

fn model_structure(kind: ModelKind, p: &Params, table: &[Variable], t3: &Table3) -> Result<String, String> {
    let st = structure(kind, p, table)?;
    // per FMI 3.0 variable: the union of its rows' dependencies
    let gather = |rows: &[(usize, Vec<usize>)]| -> Vec<(u32, Vec<u32>)> {
        let mut out: Vec<(u32, Vec<u32>)> = Vec::new();
        for (i, deps) in rows {
            let k = t3.of_row[i - 1].0 as u32;
            let d = vars_of(t3, deps);
            match out.iter_mut().find(|o| o.0 == k) {
                Some(o) => {
                    o.1.extend(d);
                    o.1.sort_unstable();
                    o.1.dedup();
                }
                None => out.push((k, d)),
            }
        }
        out
    };
    let mut outputs = gather(&st.outputs);
    outputs.sort_by_key(|o| o.0);
    // in state order: the order of the state vector
    let derivatives = gather(&st.derivatives);
    let initial: Vec<u32> = t3
        .vars
        .iter()
        .filter(|v| v.role == Role::Rows && matches!(table[v.rows[0]].causality, Causality::Output | Causality::Local))
        .map(|v| v.vr)
        .collect();
    fragment(2, |w| {
        open(w, "ModelStructure", &[])?;
        for (tag, rows) in [("Output", &outputs), ("ContinuousStateDerivative", &derivatives)] {
            for (vr, deps) in rows.iter() {
                let vr = vr.to_string();
                let deps: Vec<String> = deps.iter().map(|d| d.to_string()).collect();
                let deps = deps.join(" ");
                w.write_event(Event::Empty(BytesStart::new(tag).with_attributes([
                    ("valueReference", vr.as_str()),
                    ("dependencies", deps.as_str()),
                ])))?;
            }
        }
        for vr in &initial {
            let vr = vr.to_string();
            w.write_event(Event::Empty(
                BytesStart::new("InitialUnknown").with_attributes([("valueReference", vr.as_str())]),
            ))?;
        }
        close(w, "ModelStructure")
    })
}

/// The rendered FMI 3.0 modelDescription.xml of FMU `kind` with defaults
/// `p`, the FMI 2.0 rows `table` and instantiation token `token`.
pub fn render3(
    template: &str,
    kind: ModelKind,
    p: &Params,
    table: &[Variable],
    token: &str,
    date: &str,
) -> Result<String, String> {
    let t3 = table3(table);
    let id = kind.identifier();
    let mut used: Vec<&str> = t3.vars.iter().filter_map(|v| unit_of(table, v)).collect();
    used.sort_unstable();
    used.dedup();
    let pieces = [
        ("{{modelName}}", escape_attr(id)),
        ("{{modelIdentifier}}", escape_attr(id)),
        ("{{instantiationToken}}", escape_attr(token)),
        ("{{description}}", escape_attr(description_of(kind, p.modal.is_some()))),
        (
            "{{maxOutputDerivativeOrder}}",
            kind.max_output_derivative_order().to_string(),
        ),
        ("{{version}}", escape_attr(env!("CARGO_PKG_VERSION"))),
        ("{{generationDateAndTime}}", escape_attr(date)),
        ("{{stopTime}}", "1.0".to_string()),
        ("{{stepSize}}", "0.001".to_string()),
        ("{{UnitDefinitions}}", unit_definitions_of(&used)?),
        ("{{LogCategories}}", log_categories()?.replace("fmi2", "fmi3")),
        ("{{ModelVariables}}", model_variables(table, &t3)?),
        ("{{ModelStructure}}", model_structure(kind, p, table, &t3)?),
    ];
    crate::description::fill(template, &pieces, "the FMI 3.0 template")
}

/// documentation/index.html of the FMI 3.0 FMU: the FMI 2.0 sibling's, its
/// variables listed as FMI 3.0 elements, its functions named as FMI 3.0's.
pub fn documentation3(
    kind: ModelKind,
    table: &[Variable],
    token: &str,
    config_name: &str,
    platforms: &[(&str, &str)],
) -> String {
    let elements = fmu_schema::fmi3::element_table(table);
    crate::description::documentation(kind, &elements, token, config_name, platforms)
        .replace(
            "with fmi2SetRealInputDerivatives",
            "with the input-derivative variables <code>der(…)</code>",
        )
        .replace("fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives")
        .replace("fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative (and fmi3GetAdjointDerivative)")
        .replace("fmi2", "fmi3")
        .replace("<p>This FMU carries", "<p>FMI 3.0: rows of a vector are the elements of one array variable (<code>limb.k[3]</code> is the FMI 2.0 <code>limb[3].k</code>). This FMU carries")
}

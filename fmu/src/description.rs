//! Renders `modelDescription.xml` (from the variable table and the template
//! in `modelDescription-template/`) and `documentation/index.html`.

use crate::instance::LOG_CATEGORIES;
use crate::variables::{Causality, Kind, Out, Slot, Start, Variability, Variable, MODEL_IDENTIFIER, UNITS};
use quick_xml::events::{BytesEnd, BytesStart, Event};
use quick_xml::Writer;

/// What the FMU is, in one sentence (modelDescription's description).
pub const DESCRIPTION: &str = "Weakly coupled parallel multi-DIM isolator: a rigid cylindrical source on six \
spring-damper limbs (3-2-1) on a clamped circular plate, integrated exactly for held inputs";

fn start_text(s: &Start) -> Option<String> {
    match s {
        Start::Real(x) => Some(format!("{x:?}")),
        Start::Integer(i) => Some(i.to_string()),
        Start::Boolean(b) => Some(b.to_string()),
        Start::None => None,
    }
}

fn fragment(indent: usize, f: impl FnOnce(&mut Writer<Vec<u8>>) -> std::io::Result<()>) -> Result<String, String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    f(&mut w).map_err(|e| e.to_string())?;
    let text = String::from_utf8(w.into_inner()).map_err(|e| e.to_string())?;
    let pad = " ".repeat(indent);
    Ok(text.lines().map(|l| format!("{pad}{l}")).collect::<Vec<_>>().join("\n"))
}

fn unit_definitions(table: &[Variable]) -> Result<String, String> {
    fragment(2, |w| {
        w.write_event(Event::Start(BytesStart::new("UnitDefinitions")))?;
        for (name, exp) in UNITS {
            if !table.iter().any(|v| v.unit == Some(name)) {
                continue;
            }
            w.write_event(Event::Start(BytesStart::new("Unit").with_attributes([("name", name)])))?;
            let labels = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
            let attrs: Vec<(String, String)> = labels
                .iter()
                .zip(exp)
                .filter(|(_, e)| *e != 0)
                .map(|(l, e)| (l.to_string(), e.to_string()))
                .collect();
            let mut b = BytesStart::new("BaseUnit");
            for (k, v) in &attrs {
                b.push_attribute((k.as_str(), v.as_str()));
            }
            w.write_event(Event::Empty(b))?;
            w.write_event(Event::End(BytesEnd::new("Unit")))?;
        }
        w.write_event(Event::End(BytesEnd::new("UnitDefinitions")))
    })
}

fn log_categories() -> Result<String, String> {
    fragment(2, |w| {
        w.write_event(Event::Start(BytesStart::new("LogCategories")))?;
        for (name, description) in LOG_CATEGORIES {
            w.write_event(Event::Empty(
                BytesStart::new("Category").with_attributes([("name", name), ("description", description)]),
            ))?;
        }
        w.write_event(Event::End(BytesEnd::new("LogCategories")))
    })
}

fn model_variables(table: &[Variable]) -> Result<String, String> {
    fragment(2, |w| {
        w.write_event(Event::Start(BytesStart::new("ModelVariables")))?;
        for (i, v) in table.iter().enumerate() {
            w.write_event(Event::Comment(quick_xml::events::BytesText::new(&format!(
                " index {} ",
                i + 1
            ))))?;
            let vr = v.vr.to_string();
            let (causality, variability, initial) = match (v.causality, v.variability) {
                (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
                (Causality::Input, _) => (
                    "input",
                    if v.kind == Kind::Real { "continuous" } else { "discrete" },
                    None,
                ),
                (Causality::Output, Variability::Continuous) => ("output", "continuous", Some("calculated")),
                (Causality::Output, Variability::Fixed) => ("output", "fixed", Some("calculated")),
            };
            let mut sv = BytesStart::new("ScalarVariable");
            sv.push_attribute(("name", v.name.as_str()));
            sv.push_attribute(("valueReference", vr.as_str()));
            sv.push_attribute(("description", v.description.as_str()));
            sv.push_attribute(("causality", causality));
            sv.push_attribute(("variability", variability));
            if let Some(init) = initial {
                sv.push_attribute(("initial", init));
            }
            w.write_event(Event::Start(sv))?;
            let tag = match v.kind {
                Kind::Real => "Real",
                Kind::Integer => "Integer",
                Kind::Boolean => "Boolean",
            };
            let mut t = BytesStart::new(tag);
            if let Some(u) = v.unit {
                t.push_attribute(("unit", u));
            }
            let start = start_text(&v.start);
            if let Some(s) = &start {
                t.push_attribute(("start", s.as_str()));
            }
            w.write_event(Event::Empty(t))?;
            w.write_event(Event::End(BytesEnd::new("ScalarVariable")))?;
        }
        w.write_event(Event::End(BytesEnd::new("ModelVariables")))
    })
}

/// 1-based indices of the variables an output depends on directly
/// (feedthrough): only `power.in = F_S·v_S` depends on the inputs.
pub fn dependencies(table: &[Variable], v: &Variable) -> Vec<usize> {
    match v.slot {
        Slot::Output(Out::PowerIn) => table
            .iter()
            .enumerate()
            .filter(|(_, x)| x.causality == Causality::Input)
            .map(|(i, _)| i + 1)
            .collect(),
        _ => Vec::new(),
    }
}

fn model_structure(table: &[Variable]) -> Result<String, String> {
    let outputs: Vec<(usize, &Variable)> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| (i + 1, v))
        .collect();
    fragment(2, |w| {
        w.write_event(Event::Start(BytesStart::new("ModelStructure")))?;
        w.write_event(Event::Start(BytesStart::new("Outputs")))?;
        for (index, v) in &outputs {
            let deps = dependencies(table, v)
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(" ");
            let idx = index.to_string();
            w.write_event(Event::Empty(
                BytesStart::new("Unknown").with_attributes([("index", idx.as_str()), ("dependencies", deps.as_str())]),
            ))?;
        }
        w.write_event(Event::End(BytesEnd::new("Outputs")))?;
        w.write_event(Event::Start(BytesStart::new("InitialUnknowns")))?;
        for (index, _) in &outputs {
            let idx = index.to_string();
            w.write_event(Event::Empty(
                BytesStart::new("Unknown").with_attributes([("index", idx.as_str())]),
            ))?;
        }
        w.write_event(Event::End(BytesEnd::new("InitialUnknowns")))?;
        w.write_event(Event::End(BytesEnd::new("ModelStructure")))
    })
}

fn escape_attr(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// The rendered modelDescription.xml.
pub fn render(template: &str, table: &[Variable], guid: &str, date: &str) -> Result<String, String> {
    let pieces = [
        ("{{modelName}}", escape_attr(MODEL_IDENTIFIER)),
        ("{{modelIdentifier}}", escape_attr(MODEL_IDENTIFIER)),
        ("{{guid}}", escape_attr(guid)),
        ("{{description}}", escape_attr(DESCRIPTION)),
        ("{{version}}", escape_attr(env!("CARGO_PKG_VERSION"))),
        ("{{generationDateAndTime}}", escape_attr(date)),
        ("{{stopTime}}", "1.0".to_string()),
        ("{{stepSize}}", "0.001".to_string()),
        ("{{UnitDefinitions}}", unit_definitions(table)?),
        ("{{LogCategories}}", log_categories()?),
        ("{{ModelVariables}}", model_variables(table)?),
        ("{{ModelStructure}}", model_structure(table)?),
    ];
    let mut out = template.to_string();
    for (k, v) in pieces {
        if !out.contains(k) {
            return Err(format!("the template has no placeholder {k}"));
        }
        out = out.replace(k, &v);
    }
    if let Some(p) = out.find("{{") {
        return Err(format!(
            "unknown placeholder in the template: {}",
            &out[p..(p + 40).min(out.len())]
        ));
    }
    Ok(out)
}

fn html(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// documentation/index.html: what the FMU models, its variables, assumptions.
pub fn documentation(table: &[Variable], guid: &str, config_name: &str) -> String {
    let mut rows = String::new();
    for v in table {
        let start = start_text(&v.start).unwrap_or_default();
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            html(&v.name),
            v.causality,
            html(v.unit.unwrap_or("")),
            match v.kind {
                Kind::Real => "Real",
                Kind::Integer => "Integer",
                Kind::Boolean => "Boolean",
            },
            html(&start),
            html(&v.description)
        ));
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{id}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style>
</head><body>
<h1>{id}</h1>
<p>{desc}. Built from the isolator description <code>{cfg}</code> (in <code>resources/config.toml</code>); GUID <code>{guid}</code>.</p>
<h2>What it models</h2>
<p>A rigid source (solid cylinder) at its centre of mass c stands on six limbs, each a massless spring ∥ damper between a
top joint B<sub>j</sub> and a bottom joint A<sub>i</sub> (spherical joints: axial forces only). The bottom joints stand on a
clamped thin circular plate, represented by its lowest modes (Bessel-function shapes, viscous modal damping ζ = η/2), the
static residual flexibility of the modes left out, and concentrated joint masses (by default the static preload of the
source's weight). The model is linear about the static equilibrium: gravity is not an input.</p>
<h2>Conventions</h2>
<ul>
<li>SI units; global frame with z pointing down (along gravity); origin at the centre of the plate's mid-plane.</li>
<li>Axial forces <code>limb[i].f</code> are positive in tension. <code>joint[i].F</code> is the transverse (+z) force the isolator
exerts on the plate; <code>joint[i].v</code> the transverse velocity of bottom joint i.</li>
<li>The inputs <code>source.Fx</code> … <code>source.Mz</code> are a wrench at the source's centre of mass, held constant over each
communication step (zero-order hold). The internal excitation <code>excitation.*</code> adds
<code>amplitude·cos(2π f t)</code>, integrated exactly; <code>excitation.startSteady</code> starts on its periodic steady state.</li>
</ul>
<h2>Numerics</h2>
<p>The linear system is integrated exactly for held inputs (real modal form, one rotation per pole pair per step), for any
communication step size, which may vary from step to step. Energies are exact integrals of the powers. Parameters are fixed:
the model is assembled once, in fmi2ExitInitializationMode. FMU states can be stored, restored and serialized.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>causality</th><th>unit</th><th>type</th><th>start</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        id = MODEL_IDENTIFIER,
        desc = html(DESCRIPTION),
        cfg = html(config_name),
        guid = html(guid),
        rows = rows
    )
}

//! `IsolatorSystem.ssp` (System Structure and Parameterization 1.0): the
//! three component FMUs wired into the paper's system, with the config's
//! values as the system's parameter set. Every input and output of every
//! component is a connector, so a master records them all; the excitation
//! wrench `source.Fx` … `source.Mz` is also a system-level input, and the
//! system has output connectors named as `MultiDimIsolator`'s outputs
//! (source twist, axial forces, joint velocities and forces) for tools that
//! expose a system by its own connectors only. `IsolatorSystemExcited.ssp`
//! is the same system for tools that ignore parameter sets: its source FMU
//! (same binary, its own GUID) defaults to the config's excitation, from a
//! `resources/defaults.toml`.

use crate::archive::zip_bytes;
use fmu_schema::variables::{table_with, Causality, Kind, ModelKind, Slot, Start, Variable, UNITS};
use isolator_model::IsolatorConfig;
use quick_xml::escape::escape;

/// The element name of each component in the system.
pub const COMPONENTS: [(&str, ModelKind); 3] = [
    ("source", ModelKind::RigidSource),
    ("mount", ModelKind::IsolatorMount),
    ("plate", ModelKind::PlateFoundation),
];

/// One connection: from element (`None`: the system), from connector, to
/// element, to connector.
pub type Link = (Option<String>, String, String, String);

/// The system's outputs: (system connector, component, its output), named
/// as `MultiDimIsolator`'s, so the SSP and the whole-system FMU can be
/// compared name by name.
pub fn system_outputs() -> Vec<(String, &'static str, String)> {
    let mut out = Vec::new();
    for t in ["vx", "vy", "vz", "wx", "wy", "wz"] {
        out.push((format!("source.{t}"), "source", format!("source.{t}")));
    }
    for i in 1..=6 {
        out.push((format!("limb[{i}].f"), "mount", format!("limb[{i}].f")));
    }
    for i in 1..=6 {
        out.push((format!("joint[{i}].v"), "plate", format!("bottom[{i}].vz")));
    }
    for i in 1..=6 {
        out.push((format!("joint[{i}].F"), "mount", format!("bottom[{i}].Fz")));
    }
    out
}

/// The connections `(from element, from connector, to element, to connector)`:
/// every input of every component gets exactly one, by equal port names
/// (the source's wrench from the system input of the same name).
pub fn connections(tables: &[(&str, Vec<Variable>)]) -> Result<Vec<Link>, String> {
    let mut out = Vec::new();
    for (to, table) in tables {
        for v in table.iter().filter(|v| v.causality == Causality::Input) {
            let from: Vec<&str> = tables
                .iter()
                .filter(|(other, t)| {
                    other != to && t.iter().any(|w| w.causality == Causality::Output && w.name == v.name)
                })
                .map(|(other, _)| *other)
                .collect();
            match (from.as_slice(), v.name.starts_with("source.")) {
                ([], true) => out.push((None, v.name.clone(), to.to_string(), v.name.clone())),
                ([one], false) => out.push((Some(one.to_string()), v.name.clone(), to.to_string(), v.name.clone())),
                _ => return Err(format!("input {to}.{} has {} sources", v.name, from.len())),
            }
        }
    }
    Ok(out)
}

fn connector(v: &Variable, pad: &str) -> String {
    let kind = match v.causality {
        Causality::Input => "input",
        Causality::Output => "output",
        // states and their derivatives are not connectors (filtered out)
        Causality::Parameter | Causality::Local => "parameter",
    };
    let unit = v.unit.map(|u| format!(" unit=\"{}\"", escape(u))).unwrap_or_default();
    format!(
        "{pad}<ssd:Connector name=\"{}\" kind=\"{kind}\" description=\"{}\"><ssc:Real{unit}/></ssd:Connector>\n",
        escape(&v.name),
        escape(&v.description)
    )
}

fn parameter(element: &str, v: &Variable) -> Option<String> {
    let value = match (v.kind, v.start) {
        (Kind::Real, Start::Real(x)) => format!(
            "<ssv:Real value=\"{x:?}\"{}/>",
            v.unit.map(|u| format!(" unit=\"{u}\"")).unwrap_or_default()
        ),
        (Kind::Integer, Start::Integer(i)) => format!("<ssv:Integer value=\"{i}\"/>"),
        // Booleans keep the FMU's defaults: fmpy's SSP runner reads any
        // Boolean value as true, so the set leaves them out
        _ => return None,
    };
    Some(format!(
        "            <ssv:Parameter name=\"{}.{}\">{value}</ssv:Parameter>\n",
        escape(element),
        escape(&v.name)
    ))
}

/// SystemStructure.ssd for `config`; `excited`: the variant whose source
/// FMU defaults to the config's excitation (named `IsolatorSystemExcited`).
pub fn ssd(config: &IsolatorConfig, date: &str, excited: bool) -> Result<String, String> {
    let mut tables = Vec::new();
    for (name, kind) in COMPONENTS {
        let (_, mut table) =
            table_with(kind, config, excited && kind == ModelKind::RigidSource).map_err(|e| e.to_string())?;
        // the system's parameter set carries the config's excitation (the
        // FMU's own default amplitude is 0)
        if kind == ModelKind::RigidSource {
            for v in table.iter_mut() {
                if let Some(k) = [
                    "excitation.Fx",
                    "excitation.Fy",
                    "excitation.Fz",
                    "excitation.Mx",
                    "excitation.My",
                    "excitation.Mz",
                ]
                .iter()
                .position(|n| *n == v.name)
                {
                    v.start = Start::Real(config.excitation.amplitude[k]);
                }
            }
        }
        tables.push((name, table));
    }
    let system = if excited {
        "IsolatorSystemExcited"
    } else {
        "IsolatorSystem"
    };
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str(&format!(
        "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{system}\" \
description=\"{}\" generationTool=\"isolator xtask {}\" generationDateAndTime=\"{date}\">\n",
        escape(format!(
            "The multi-DIM isolator ({}) as three FMUs: RigidSource on IsolatorMount on PlateFoundation{}",
            config.name,
            if excited {
                "; the source FMU's own defaults carry the excitation of the parameter set"
            } else {
                ""
            }
        )),
        env!("CARGO_PKG_VERSION")
    ));
    s.push_str(&format!("  <ssd:System name=\"{system}\">\n    <ssd:Connectors>\n"));
    let source_table = &tables[0].1;
    for v in source_table
        .iter()
        .filter(|v| matches!(v.slot, Slot::Input(k) if k >= 9))
    {
        s.push_str(&connector(v, "      "));
    }
    let find = |element: &str, name: &str| -> Result<&Variable, String> {
        tables
            .iter()
            .find(|(e, _)| *e == element)
            .and_then(|(_, t)| t.iter().find(|v| v.name == name && v.causality == Causality::Output))
            .ok_or_else(|| format!("{element} has no output {name}"))
    };
    let outputs = system_outputs();
    for (name, element, from) in &outputs {
        let mut v = find(element, from)?.clone();
        v.name = name.clone();
        v.description = format!("{} ({element}.{from})", v.description);
        s.push_str(&connector(&v, "      "));
    }
    s.push_str("    </ssd:Connectors>\n");
    s.push_str(&format!(
        "    <ssd:ParameterBindings>\n      <ssd:ParameterBinding>\n        <ssd:ParameterValues>\n          \
<ssv:ParameterSet version=\"1.0\" name=\"{}\">\n          <ssv:Parameters>\n",
        escape(&config.name)
    ));
    for (name, table) in &tables {
        for v in table.iter().filter(|v| v.causality == Causality::Parameter) {
            if let Some(p) = parameter(name, v) {
                s.push_str(&p);
            }
        }
    }
    s.push_str("          </ssv:Parameters>\n          </ssv:ParameterSet>\n        </ssd:ParameterValues>\n      </ssd:ParameterBinding>\n    </ssd:ParameterBindings>\n");
    s.push_str("    <ssd:Elements>\n");
    for ((name, kind), (_, table)) in COMPONENTS.iter().zip(&tables) {
        s.push_str(&format!(
            "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">\n        <ssd:Connectors>\n",
            kind.identifier()
        ));
        for v in table
            .iter()
            .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
        {
            s.push_str(&connector(v, "          "));
        }
        s.push_str("        </ssd:Connectors>\n      </ssd:Component>\n");
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (from, fc, to, tc) in connections(&tables)? {
        let start = from.map(|f| format!(" startElement=\"{f}\"")).unwrap_or_default();
        s.push_str(&format!(
            "      <ssd:Connection{start} startConnector=\"{}\" endElement=\"{to}\" endConnector=\"{}\"/>\n",
            escape(&fc),
            escape(&tc)
        ));
    }
    for (name, element, from) in &outputs {
        s.push_str(&format!(
            "      <ssd:Connection startElement=\"{element}\" startConnector=\"{}\" endConnector=\"{}\"/>\n",
            escape(from),
            escape(name)
        ));
    }
    s.push_str("    </ssd:Connections>\n  </ssd:System>\n  <ssd:Units>\n");
    for (name, exp) in UNITS {
        if !tables.iter().any(|(_, t)| t.iter().any(|v| v.unit == Some(name))) {
            continue;
        }
        let labels = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
        let attrs: String = labels
            .iter()
            .zip(exp)
            .filter(|(_, e)| *e != 0)
            .map(|(l, e)| format!(" {l}=\"{e}\""))
            .collect();
        s.push_str(&format!(
            "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>\n",
            escape(name)
        ));
    }
    s.push_str("  </ssd:Units>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"1\"/>\n</ssd:SystemStructureDescription>\n");
    Ok(s)
}

/// The SSP archive: the SSD and the three component FMUs (from `archives`).
pub fn archive(
    config: &IsolatorConfig,
    archives: &[(ModelKind, Vec<u8>)],
    date: &str,
    excited: bool,
) -> Result<Vec<u8>, String> {
    let text = ssd(config, date, excited)?;
    let mut entries: Vec<(String, &[u8], u32)> = vec![("SystemStructure.ssd".into(), text.as_bytes(), 0o644)];
    for (_, kind) in COMPONENTS {
        let (_, bytes) = archives
            .iter()
            .find(|(k, _)| *k == kind)
            .ok_or_else(|| format!("{} was not built", kind.identifier()))?;
        entries.push((format!("resources/{}.fmu", kind.identifier()), bytes, 0o644));
    }
    zip_bytes(&entries)
}

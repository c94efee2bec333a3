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
use fmu_schema::variables::{Causality, Kind, ModelKind, Slot, Start, UNITS, Variable, table_with};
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
    for t in isolator_model::TWIST {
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

/// The system outputs of the FMI 3.0 system: (system connector, its
/// dimension, component, component array, the component element of each
/// system element as 1-based indices), named as `MultiDimIsolator`'s FMI 3.0
/// arrays.
pub type Output3 = (&'static str, usize, &'static str, &'static str, Vec<Vec<usize>>);

/// [`system_outputs`] for the FMI 3.0 system.
pub fn system_outputs3() -> Vec<Output3> {
    let same = |n: usize| (1..=n).map(|i| vec![i]).collect::<Vec<_>>();
    let z_of = |n: usize| (1..=n).map(|i| vec![i, 3]).collect::<Vec<_>>();
    vec![
        ("source.v", 3, "source", "source.v", same(3)),
        ("source.w", 3, "source", "source.w", same(3)),
        ("limb.f", 6, "mount", "limb.f", same(6)),
        ("joint.v", 6, "plate", "bottom.v", z_of(6)),
        ("joint.F", 6, "mount", "bottom.F", z_of(6)),
    ]
}

/// `IsolatorSystem.ssp` of the FMI 3.0 components (SSP 2.0: array
/// connectors, `ssc:Float64`, element-wise connections by indices). The
/// source is the variant whose defaults carry the config's excitation
/// (resources/defaults.toml), so the system needs no parameter set.
pub fn archive3(config: &IsolatorConfig, archives: &[(ModelKind, Vec<u8>)], date: &str) -> Result<Vec<u8>, String> {
    use fmu_schema::fmi3::{Role, table3};
    let mut comps = Vec::new();
    for (name, kind) in COMPONENTS {
        let (_, rows) = table_with(kind, config, kind == ModelKind::RigidSource).map_err(|e| e.to_string())?;
        let t3 = table3(&rows);
        comps.push((name, kind, rows, t3));
    }
    let dims_text = |dims: &[usize], pad: &str| -> String {
        dims.iter()
            .map(|d| format!("{pad}  <ssc:Dimension size=\"{d}\"/>\n"))
            .collect()
    };
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str(&format!(
        "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" version=\"2.0\" name=\"IsolatorSystem\" \
description=\"{}\" generationTool=\"isolator xtask {}\" generationDateAndTime=\"{date}\">\n",
        escape(format!(
            "The multi-DIM isolator ({}) as three FMI 3.0 FMUs: RigidSource on IsolatorMount on PlateFoundation; the \
             source FMU's own defaults carry the excitation",
            config.name
        )),
        env!("CARGO_PKG_VERSION")
    ));
    s.push_str("  <ssd:System name=\"IsolatorSystem\">\n    <ssd:Connectors>\n");
    let source = &comps[0];
    for v in source
        .3
        .vars
        .iter()
        .filter(|v| v.role == Role::Rows && matches!(source.2[v.rows[0]].slot, Slot::Input(k) if k >= 9))
    {
        s.push_str(&format!(
            "      <ssd:Connector name=\"{}\" kind=\"input\" description=\"{}\"><ssc:Float64 unit=\"{}\"/>\n{}      </ssd:Connector>\n",
            escape(&v.name),
            escape(&v.description),
            source.2[v.rows[0]].unit.unwrap_or("1"),
            dims_text(&v.dims, "      ")
        ));
    }
    let outputs = system_outputs3();
    for (name, n, element, from, _) in &outputs {
        let (_, _, rows, t3) = comps.iter().find(|c| c.0 == *element).ok_or("no such element")?;
        let v = t3
            .vars
            .iter()
            .find(|v| v.name == *from)
            .ok_or_else(|| format!("{element} has no {from}"))?;
        s.push_str(&format!(
            "      <ssd:Connector name=\"{name}\" kind=\"output\" description=\"{}\"><ssc:Float64 unit=\"{}\"/>\n{}      </ssd:Connector>\n",
            escape(format!("{} ({element}.{from})", v.description)),
            rows[v.rows[0]].unit.unwrap_or("1"),
            dims_text(&[*n], "      ")
        ));
    }
    s.push_str("    </ssd:Connectors>\n    <ssd:Elements>\n");
    for (name, kind, rows, t3) in &comps {
        s.push_str(&format!(
            "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">\n        <ssd:Connectors>\n",
            kind.identifier()
        ));
        for v in t3.vars.iter().filter(|v| v.role != Role::Time) {
            let r = &rows[v.rows[0]];
            let kind = match (v.role, r.causality) {
                (Role::InputRates, _) | (_, Causality::Input) => "input",
                (_, Causality::Output) => "output",
                _ => continue,
            };
            let unit = match v.role {
                Role::InputRates => r.unit.map(fmu_schema::fmi3::rate_unit),
                _ => r.unit,
            };
            let unit = unit
                .filter(|u| !u.is_empty())
                .map(|u| format!(" unit=\"{u}\""))
                .unwrap_or_default();
            s.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:Float64{unit}/>\n{}          </ssd:Connector>\n",
                escape(&v.name),
                dims_text(&v.dims, "          ")
            ));
        }
        s.push_str("        </ssd:Connectors>\n      </ssd:Component>\n");
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    // every (non-derivative) input array from the output array of the same
    // name in another component, or from the system's input
    for (to, _, rows, t3) in &comps {
        for v in t3
            .vars
            .iter()
            .filter(|v| v.role == Role::Rows && rows[v.rows[0]].causality == Causality::Input)
        {
            let from: Vec<&str> = comps
                .iter()
                .filter(|c| {
                    c.0 != *to
                        && c.3.vars.iter().any(|w| {
                            w.name == v.name && w.role == Role::Rows && c.2[w.rows[0]].causality == Causality::Output
                        })
                })
                .map(|c| c.0)
                .collect();
            let start = match (from.as_slice(), v.name.starts_with("source.")) {
                ([], true) => String::new(),
                ([one], false) => format!(" startElement=\"{one}\""),
                _ => return Err(format!("input {to}.{} has {} sources", v.name, from.len())),
            };
            s.push_str(&format!(
                "      <ssd:Connection{start} startConnector=\"{0}\" endElement=\"{to}\" endConnector=\"{0}\"/>\n",
                escape(&v.name)
            ));
        }
    }
    for (name, _, element, from, elements) in &outputs {
        for (i, idx) in elements.iter().enumerate() {
            let idx: Vec<String> = idx.iter().map(|k| k.to_string()).collect();
            s.push_str(&format!(
                "      <ssd:Connection startElement=\"{element}\" startConnector=\"{from}\" startIndices=\"{}\" endConnector=\"{name}\" endIndices=\"{}\"/>\n",
                idx.join(" "),
                i + 1
            ));
        }
    }
    s.push_str("    </ssd:Connections>\n  </ssd:System>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"1\"/>\n</ssd:SystemStructureDescription>\n");
    let mut entries: Vec<(String, &[u8], u32)> = vec![("SystemStructure.ssd".into(), s.as_bytes(), 0o644)];
    for (_, kind) in COMPONENTS {
        let (_, bytes) = archives
            .iter()
            .find(|(k, _)| *k == kind)
            .ok_or_else(|| format!("{} was not built", kind.identifier()))?;
        entries.push((format!("resources/{}.fmu", kind.identifier()), bytes, 0o644));
    }
    zip_bytes(&entries)
}

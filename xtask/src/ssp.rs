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
use crate::xml::{Xml, close, document, empty, open};
use fmu_schema::variables::{Causality, Kind, ModelKind, Slot, Start, UNITS, Variable, describe};
use isolator_model::IsolatorConfig;

/// The element name of each component in the system of `config`: the
/// source, the mount and the foundation (`plate`: PlateFoundation, or
/// `foundation`: ModalFoundation).
pub fn components(config: &IsolatorConfig) -> [(&'static str, ModelKind); 3] {
    [
        ("source", ModelKind::RigidSource),
        ("mount", ModelKind::IsolatorMount),
        if is_modal(config) {
            ("foundation", ModelKind::ModalFoundation)
        } else {
            ("plate", ModelKind::PlateFoundation)
        },
    ]
}

/// Whether `config`'s foundation is modal.
fn is_modal(config: &IsolatorConfig) -> bool {
    matches!(config.foundation.kind, isolator_model::config::FoundationKind::Modal(_))
}

/// One connection: from element (`None`: the system), from connector, to
/// element, to connector.
pub type Link = (Option<String>, String, String, String);

/// The system's outputs: (system connector, component, its output), named
/// as `MultiDimIsolator`'s, so the SSP and the whole-system FMU can be
/// compared name by name. On a modal foundation the joints move in three
/// directions: `joint[i].vx` … `joint[i].Fz` (MultiDimIsolator gives them
/// along the limbs).
pub fn system_outputs(modal: bool) -> Vec<(String, &'static str, String)> {
    let mut out = Vec::new();
    for t in isolator_model::TWIST {
        out.push((format!("source.{t}"), "source", format!("source.{t}")));
    }
    for i in 1..=6 {
        out.push((format!("limb[{i}].f"), "mount", format!("limb[{i}].f")));
    }
    for (q, element) in [("v", if modal { "foundation" } else { "plate" }), ("F", "mount")] {
        for i in 1..=6 {
            if modal {
                for a in ["x", "y", "z"] {
                    out.push((format!("joint[{i}].{q}{a}"), element, format!("bottom[{i}].{q}{a}")));
                }
            } else {
                out.push((format!("joint[{i}].{q}"), element, format!("bottom[{i}].{q}z")));
            }
        }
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

/// `<ssd:Connector>` of `v` with its `<ssc:Real>` type.
fn connector(w: &mut Xml, v: &Variable) -> std::io::Result<()> {
    let kind = match v.causality {
        Causality::Input => "input",
        Causality::Output => "output",
        // states and their derivatives are not connectors (filtered out)
        Causality::Parameter | Causality::Local => "parameter",
    };
    open(
        w,
        "ssd:Connector",
        &[("name", &v.name), ("kind", kind), ("description", &v.description)],
    )?;
    match v.unit {
        Some(u) => empty(w, "ssc:Real", &[("unit", u)])?,
        None => empty(w, "ssc:Real", &[])?,
    }
    close(w, "ssd:Connector")
}

/// `<ssv:Parameter>` of element `element`'s parameter `v`, if the set
/// carries it.
fn parameter(w: &mut Xml, element: &str, v: &Variable) -> std::io::Result<()> {
    let name = format!("{element}.{}", v.name);
    match (v.kind, v.start) {
        (Kind::Real, Start::Real(x)) => {
            let value = format!("{x:?}");
            open(w, "ssv:Parameter", &[("name", &name)])?;
            match v.unit {
                Some(u) => empty(w, "ssv:Real", &[("value", &value), ("unit", u)])?,
                None => empty(w, "ssv:Real", &[("value", &value)])?,
            }
            close(w, "ssv:Parameter")
        }
        (Kind::Integer, Start::Integer(i)) => {
            open(w, "ssv:Parameter", &[("name", &name)])?;
            empty(w, "ssv:Integer", &[("value", &i.to_string())])?;
            close(w, "ssv:Parameter")
        }
        // Booleans keep the FMU's defaults: fmpy's SSP runner reads any
        // Boolean value as true, so the set leaves them out
        _ => Ok(()),
    }
}

/// `<ssd:Units>` of the units the tables use.
fn units(w: &mut Xml, tables: &[(&str, Vec<Variable>)]) -> std::io::Result<()> {
    open(w, "ssd:Units", &[])?;
    for (name, exp) in UNITS {
        if !tables.iter().any(|(_, t)| t.iter().any(|v| v.unit == Some(name))) {
            continue;
        }
        let labels = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
        let values: Vec<(&str, String)> = labels
            .iter()
            .zip(exp)
            .filter(|(_, e)| *e != 0)
            .map(|(l, e)| (*l, e.to_string()))
            .collect();
        let attrs: Vec<(&str, &str)> = values.iter().map(|(l, e)| (*l, e.as_str())).collect();
        open(w, "ssc:Unit", &[("name", name)])?;
        empty(w, "ssc:BaseUnit", &attrs)?;
        close(w, "ssc:Unit")?;
    }
    close(w, "ssd:Units")
}

/// Opens `<ssd:Component>` of the FMU of `kind` in `resources/` and its
/// `<ssd:Connectors>`.
fn open_component(w: &mut Xml, name: &str, kind: ModelKind) -> std::io::Result<()> {
    let source = format!("resources/{}.fmu", kind.identifier());
    open(
        w,
        "ssd:Component",
        &[
            ("name", name),
            ("type", "application/x-fmu-sharedlibrary"),
            ("source", &source),
        ],
    )?;
    open(w, "ssd:Connectors", &[])
}

/// The SSP archive: `SystemStructure.ssd` and the three component FMUs
/// (from `archives`) in `resources/`.
fn ssp_archive(
    ssd: &str,
    archives: &[(ModelKind, Vec<u8>)],
    components: &[(&str, ModelKind); 3],
) -> Result<Vec<u8>, String> {
    let mut entries: Vec<(String, &[u8], u32)> = vec![("SystemStructure.ssd".into(), ssd.as_bytes(), 0o644)];
    for &(_, kind) in components {
        let (_, bytes) = archives
            .iter()
            .find(|(k, _)| *k == kind)
            .ok_or_else(|| format!("{} was not built", kind.identifier()))?;
        entries.push((format!("resources/{}.fmu", kind.identifier()), bytes, 0o644));
    }
    zip_bytes(&entries)
}

/// The root element's attributes (namespaces, version, name, description,
/// generator).
fn root_attributes<'a>(
    version: &'a str,
    name: &'a str,
    description: &'a str,
    tool: &'a str,
    date: &'a str,
) -> Vec<(&'static str, &'a str)> {
    let mut a = vec![
        ("xmlns:ssc", "http://ssp-standard.org/SSP1/SystemStructureCommon"),
        ("xmlns:ssd", "http://ssp-standard.org/SSP1/SystemStructureDescription"),
    ];
    if version == "1.0" {
        a.push((
            "xmlns:ssv",
            "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
        ));
    }
    a.extend([
        ("version", version),
        ("name", name),
        ("description", description),
        ("generationTool", tool),
        ("generationDateAndTime", date),
    ]);
    a
}

/// SystemStructure.ssd for `config`; `excited`: the variant whose source
/// FMU defaults to the config's excitation (named `IsolatorSystemExcited`).
pub fn ssd(config: &IsolatorConfig, date: &str, excited: bool) -> Result<String, String> {
    let mut tables = Vec::new();
    let components = components(config);
    for (name, kind) in components {
        let (_, mut table) = describe(kind, config, excited && kind == ModelKind::RigidSource)
            .map(|d| (d.defaults, d.rows))
            .map_err(|e| e.to_string())?;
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
    let description = format!(
        "The multi-DIM isolator ({}) as three FMUs: RigidSource on IsolatorMount on {}{}",
        config.name,
        components[2].1.identifier(),
        if excited {
            "; the source FMU's own defaults carry the excitation of the parameter set"
        } else {
            ""
        }
    );
    let tool = format!("isolator xtask {}", env!("CARGO_PKG_VERSION"));
    let find = |element: &str, name: &str| -> Result<&Variable, String> {
        tables
            .iter()
            .find(|(e, _)| *e == element)
            .and_then(|(_, t)| t.iter().find(|v| v.name == name && v.causality == Causality::Output))
            .ok_or_else(|| format!("{element} has no output {name}"))
    };
    // the system's connectors: the excitation inputs of the source, and the
    // outputs named as MultiDimIsolator's
    let mut system_connectors: Vec<Variable> = tables[0]
        .1
        .iter()
        .filter(|v| matches!(v.slot, Slot::Input(k) if k >= 9))
        .cloned()
        .collect();
    let outputs = system_outputs(is_modal(config));
    for (name, element, from) in &outputs {
        let mut v = find(element, from)?.clone();
        v.name = name.clone();
        v.description = format!("{} ({element}.{from})", v.description);
        system_connectors.push(v);
    }
    let links = connections(&tables)?;
    document(|w| {
        open(
            w,
            "ssd:SystemStructureDescription",
            &root_attributes("1.0", system, &description, &tool, date),
        )?;
        open(w, "ssd:System", &[("name", system)])?;
        open(w, "ssd:Connectors", &[])?;
        for v in &system_connectors {
            connector(w, v)?;
        }
        close(w, "ssd:Connectors")?;
        open(w, "ssd:ParameterBindings", &[])?;
        open(w, "ssd:ParameterBinding", &[])?;
        open(w, "ssd:ParameterValues", &[])?;
        open(w, "ssv:ParameterSet", &[("version", "1.0"), ("name", &config.name)])?;
        open(w, "ssv:Parameters", &[])?;
        for (name, table) in &tables {
            for v in table.iter().filter(|v| v.causality == Causality::Parameter) {
                parameter(w, name, v)?;
            }
        }
        close(w, "ssv:Parameters")?;
        close(w, "ssv:ParameterSet")?;
        close(w, "ssd:ParameterValues")?;
        close(w, "ssd:ParameterBinding")?;
        close(w, "ssd:ParameterBindings")?;
        open(w, "ssd:Elements", &[])?;
        for ((name, kind), (_, table)) in components.iter().zip(&tables) {
            open_component(w, name, *kind)?;
            for v in table
                .iter()
                .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
            {
                connector(w, v)?;
            }
            close(w, "ssd:Connectors")?;
            close(w, "ssd:Component")?;
        }
        close(w, "ssd:Elements")?;
        open(w, "ssd:Connections", &[])?;
        for (from, fc, to, tc) in &links {
            let mut a: Vec<(&str, &str)> = Vec::new();
            if let Some(f) = from {
                a.push(("startElement", f));
            }
            a.extend([
                ("startConnector", fc.as_str()),
                ("endElement", to.as_str()),
                ("endConnector", tc.as_str()),
            ]);
            empty(w, "ssd:Connection", &a)?;
        }
        for (name, element, from) in &outputs {
            empty(
                w,
                "ssd:Connection",
                &[
                    ("startElement", element),
                    ("startConnector", from),
                    ("endConnector", name),
                ],
            )?;
        }
        close(w, "ssd:Connections")?;
        close(w, "ssd:System")?;
        units(w, &tables)?;
        empty(w, "ssd:DefaultExperiment", &[("startTime", "0"), ("stopTime", "1")])?;
        close(w, "ssd:SystemStructureDescription")
    })
}

/// The SSP archive: the SSD and the three component FMUs (from `archives`).
pub fn archive(
    config: &IsolatorConfig,
    archives: &[(ModelKind, Vec<u8>)],
    date: &str,
    excited: bool,
) -> Result<Vec<u8>, String> {
    let text = ssd(config, date, excited)?;
    ssp_archive(&text, archives, &components(config))
}

/// The system outputs of the FMI 3.0 system: (system connector, its
/// dimension, component, component array, the component element of each
/// system element as 1-based indices), named as `MultiDimIsolator`'s FMI 3.0
/// arrays.
pub type Output3 = (&'static str, usize, &'static str, &'static str, Vec<Vec<usize>>);

/// [`system_outputs`] for the FMI 3.0 system (on a modal foundation the
/// joints' 18 components, x, y, z per joint).
pub fn system_outputs3(modal: bool) -> Vec<Output3> {
    let same = |n: usize| (1..=n).map(|i| vec![i]).collect::<Vec<_>>();
    let z_of = |n: usize| (1..=n).map(|i| vec![i, 3]).collect::<Vec<_>>();
    let all = || {
        (1..=6)
            .flat_map(|i| (1..=3).map(move |a| vec![i, a]))
            .collect::<Vec<_>>()
    };
    let mut out = vec![
        ("source.v", 3, "source", "source.v", same(3)),
        ("source.w", 3, "source", "source.w", same(3)),
        ("limb.f", 6, "mount", "limb.f", same(6)),
    ];
    if modal {
        out.push(("joint.v", 18, "foundation", "bottom.v", all()));
        out.push(("joint.F", 18, "mount", "bottom.F", all()));
    } else {
        out.push(("joint.v", 6, "plate", "bottom.v", z_of(6)));
        out.push(("joint.F", 6, "mount", "bottom.F", z_of(6)));
    }
    out
}

/// `IsolatorSystem.ssp` of the FMI 3.0 components (SSP 2.0: array
/// connectors, `ssc:Float64`, element-wise connections by indices). The
/// source is the variant whose defaults carry the config's excitation
/// (resources/defaults.toml), so the system needs no parameter set.
pub fn archive3(config: &IsolatorConfig, archives: &[(ModelKind, Vec<u8>)], date: &str) -> Result<Vec<u8>, String> {
    use fmu_schema::fmi3::{Role, table3};
    let mut comps = Vec::new();
    let components = components(config);
    for (name, kind) in components {
        let (_, rows) = describe(kind, config, kind == ModelKind::RigidSource)
            .map(|d| (d.defaults, d.rows))
            .map_err(|e| e.to_string())?;
        let t3 = table3(&rows);
        comps.push((name, kind, rows, t3));
    }
    let description = format!(
        "The multi-DIM isolator ({}) as three FMI 3.0 FMUs: RigidSource on IsolatorMount on {}; the source FMU's \
         own defaults carry the excitation",
        config.name,
        components[2].1.identifier()
    );
    let tool = format!("isolator xtask {}", env!("CARGO_PKG_VERSION"));
    /// An array connector: `<ssc:Float64 unit>` and its dimensions.
    fn connector3(w: &mut Xml, attrs: &[(&str, &str)], unit: Option<&str>, dims: &[usize]) -> std::io::Result<()> {
        open(w, "ssd:Connector", attrs)?;
        match unit {
            Some(u) => empty(w, "ssc:Float64", &[("unit", u)])?,
            None => empty(w, "ssc:Float64", &[])?,
        }
        for d in dims {
            empty(w, "ssc:Dimension", &[("size", &d.to_string())])?;
        }
        close(w, "ssd:Connector")
    }
    let outputs = system_outputs3(is_modal(config));
    let mut system_outputs = Vec::new();
    for (name, n, element, from, _) in &outputs {
        let (_, _, rows, t3) = comps.iter().find(|c| c.0 == *element).ok_or("no such element")?;
        let v = t3
            .vars
            .iter()
            .find(|v| v.name == *from)
            .ok_or_else(|| format!("{element} has no {from}"))?;
        system_outputs.push((
            *name,
            format!("{} ({element}.{from})", v.description),
            rows[v.rows[0]].unit.unwrap_or("1"),
            *n,
        ));
    }
    // every (non-derivative) input array from the output array of the same
    // name in another component, or from the system's input
    let mut links: Vec<(Option<&str>, String, &str)> = Vec::new();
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
                ([], true) => None,
                ([one], false) => Some(*one),
                _ => return Err(format!("input {to}.{} has {} sources", v.name, from.len())),
            };
            links.push((start, v.name.clone(), to));
        }
    }
    let text = document(|w| {
        open(
            w,
            "ssd:SystemStructureDescription",
            &root_attributes("2.0", "IsolatorSystem", &description, &tool, date),
        )?;
        open(w, "ssd:System", &[("name", "IsolatorSystem")])?;
        open(w, "ssd:Connectors", &[])?;
        let source = &comps[0];
        for v in source
            .3
            .vars
            .iter()
            .filter(|v| v.role == Role::Rows && matches!(source.2[v.rows[0]].slot, Slot::Input(k) if k >= 9))
        {
            connector3(
                w,
                &[("name", &v.name), ("kind", "input"), ("description", &v.description)],
                Some(source.2[v.rows[0]].unit.unwrap_or("1")),
                &v.dims,
            )?;
        }
        for (name, description, unit, n) in &system_outputs {
            connector3(
                w,
                &[("name", name), ("kind", "output"), ("description", description)],
                Some(unit),
                &[*n],
            )?;
        }
        close(w, "ssd:Connectors")?;
        open(w, "ssd:Elements", &[])?;
        for (name, kind, rows, t3) in &comps {
            open_component(w, name, *kind)?;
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
                connector3(
                    w,
                    &[("name", &v.name), ("kind", kind)],
                    unit.filter(|u| !u.is_empty()),
                    &v.dims,
                )?;
            }
            close(w, "ssd:Connectors")?;
            close(w, "ssd:Component")?;
        }
        close(w, "ssd:Elements")?;
        open(w, "ssd:Connections", &[])?;
        for (start, name, to) in &links {
            let mut a: Vec<(&str, &str)> = Vec::new();
            if let Some(f) = start {
                a.push(("startElement", f));
            }
            a.extend([
                ("startConnector", name.as_str()),
                ("endElement", to),
                ("endConnector", name.as_str()),
            ]);
            empty(w, "ssd:Connection", &a)?;
        }
        for (name, _, element, from, elements) in &outputs {
            for (i, idx) in elements.iter().enumerate() {
                let idx: Vec<String> = idx.iter().map(|k| k.to_string()).collect();
                let (start, end) = (idx.join(" "), (i + 1).to_string());
                empty(
                    w,
                    "ssd:Connection",
                    &[
                        ("startElement", element),
                        ("startConnector", from),
                        ("startIndices", &start),
                        ("endConnector", name),
                        ("endIndices", &end),
                    ],
                )?;
            }
        }
        close(w, "ssd:Connections")?;
        close(w, "ssd:System")?;
        empty(w, "ssd:DefaultExperiment", &[("startTime", "0"), ("stopTime", "1")])?;
        close(w, "ssd:SystemStructureDescription")
    })?;
    ssp_archive(&text, archives, &components)
}

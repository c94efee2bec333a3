//! The SSP reader: an SSP (System Structure and Parameterization 1.0)
//! file's system — its components, their FMUs, the named connections and
//! the parameter set — unpacked and its component FMUs loaded through the
//! FMI 2.0 importer.

use crate::{Fmu, Scratch, unpack};
use quick_xml::events::Event;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A parameter value from the SSD's parameter set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// `<ssv:Real>`.
    Real(f64),
    /// `<ssv:Integer>`.
    Integer(i32),
    /// `<ssv:Boolean>`.
    Boolean(bool),
}

/// `<ssd:Component>`.
#[derive(Debug, Clone, PartialEq)]
pub struct SspComponent {
    /// Element name.
    pub name: String,
    /// The FMU inside the SSP (`resources/….fmu`).
    pub source: String,
}

/// `<ssd:Connection>`: from an element's output (or a system input) to an
/// element's input.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// Start element, `None` for the system itself.
    pub from: Option<String>,
    /// Start connector.
    pub from_connector: String,
    /// End element.
    pub to: String,
    /// End connector.
    pub to_connector: String,
}

/// An unpacked SSP.
#[derive(Debug, Clone)]
pub struct Ssp {
    /// Extraction folder.
    pub dir: PathBuf,
    /// System name.
    pub name: String,
    /// Components, in the SSD's order.
    pub components: Vec<SspComponent>,
    /// Connections.
    pub connections: Vec<Connection>,
    /// The system's parameter set, names relative to the system (`mount.limb[1].k`).
    pub parameters: Vec<(String, ParamValue)>,
    /// The system's input connectors.
    pub system_inputs: Vec<String>,
    /// The extraction folder when it is the harness's own: removed when the
    /// last of this SSP and the FMUs loaded from it is dropped.
    scratch: Option<Arc<Scratch>>,
    /// The system's output connectors: (name, component, its output).
    pub system_outputs: Vec<(String, String, String)>,
}

fn attr(e: &quick_xml::events::BytesStart, key: &str) -> Result<Option<String>, String> {
    for a in e.attributes() {
        let a = a.map_err(|e| e.to_string())?;
        let local = a.key.local_name();
        let name: &str = local.as_ref();
        if name == key {
            let v = a
                .normalized_value(quick_xml::XmlVersion::Explicit1_0)
                .map_err(|e| e.to_string())?;
            return Ok(Some(v.into_owned()));
        }
    }
    Ok(None)
}

impl Ssp {
    /// Unpacks `ssp` into `dir` and reads its SystemStructure.ssd.
    pub fn load(ssp: &Path, dir: &Path) -> Result<Ssp, String> {
        unpack(ssp, dir)?;
        let text = std::fs::read_to_string(dir.join("SystemStructure.ssd"))
            .map_err(|e| format!("{}: no SystemStructure.ssd: {e}", ssp.display()))?;
        let mut ssp = Ssp::parse(&text)?;
        ssp.dir = dir.to_path_buf();
        Ok(ssp)
    }

    /// As [`Ssp::load`], into `scratch`, which is removed once this SSP and
    /// every FMU loaded from it are dropped.
    pub fn load_scratch(ssp: &Path, scratch: Scratch) -> Result<Ssp, String> {
        let mut s = Ssp::load(ssp, scratch.path())?;
        s.scratch = Some(Arc::new(scratch));
        Ok(s)
    }

    /// Reads an SSD's text.
    pub fn parse(text: &str) -> Result<Ssp, String> {
        let mut reader = quick_xml::Reader::from_str(text);
        let mut stack: Vec<String> = Vec::new();
        let mut out = Ssp {
            dir: PathBuf::new(),
            name: String::new(),
            components: Vec::new(),
            connections: Vec::new(),
            parameters: Vec::new(),
            system_inputs: Vec::new(),
            scratch: None,
            system_outputs: Vec::new(),
        };
        let mut parameter: Option<String> = None;
        loop {
            let ev = reader.read_event().map_err(|e| format!("SystemStructure.ssd: {e}"))?;
            let (e, empty) = match &ev {
                Event::Start(e) => (e.clone(), false),
                Event::Empty(e) => (e.clone(), true),
                Event::End(_) => {
                    stack.pop();
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let local: String = AsRef::<str>::as_ref(&e.local_name()).to_string();
            let parent = |k: usize| {
                stack
                    .len()
                    .checked_sub(k)
                    .and_then(|i| stack.get(i))
                    .map(String::as_str)
            };
            match local.as_str() {
                "System" if out.name.is_empty() => out.name = attr(&e, "name")?.unwrap_or_default(),
                "Component" => out.components.push(SspComponent {
                    name: attr(&e, "name")?.ok_or("a Component without a name")?,
                    source: attr(&e, "source")?.ok_or("a Component without a source")?,
                }),
                "Connector"
                    if parent(1) == Some("Connectors")
                        && parent(2) == Some("System")
                        && attr(&e, "kind")?.as_deref() == Some("input") =>
                {
                    out.system_inputs.push(attr(&e, "name")?.unwrap_or_default());
                }
                "Connection" => {
                    let from = attr(&e, "startElement")?;
                    let from_connector = attr(&e, "startConnector")?.ok_or("a Connection without startConnector")?;
                    let to_connector = attr(&e, "endConnector")?.ok_or("a Connection without endConnector")?;
                    match attr(&e, "endElement")? {
                        Some(to) => out.connections.push(Connection {
                            from,
                            from_connector,
                            to,
                            to_connector,
                        }),
                        // to the system's output connector
                        None => out.system_outputs.push((
                            to_connector,
                            from.ok_or("a Connection from the system straight to the system")?,
                            from_connector,
                        )),
                    }
                }
                "Parameter" => parameter = attr(&e, "name")?,
                "Real" | "Integer" | "Boolean" if parent(1) == Some("Parameter") => {
                    let name = parameter.clone().ok_or("a parameter value outside a Parameter")?;
                    let v = attr(&e, "value")?.ok_or_else(|| format!("parameter {name} has no value"))?;
                    let bad = || format!("parameter {name}: cannot read \"{v}\"");
                    let value = match local.as_str() {
                        "Real" => ParamValue::Real(v.parse().map_err(|_| bad())?),
                        "Integer" => ParamValue::Integer(v.parse().map_err(|_| bad())?),
                        _ => ParamValue::Boolean(v == "true" || v == "1"),
                    };
                    out.parameters.push((name, value));
                }
                _ => {}
            }
            if !empty {
                stack.push(local);
            }
        }
        Ok(out)
    }

    /// Loads every component's FMU (extracted under the SSP's folder).
    pub fn load_fmus(&self) -> Result<Vec<Fmu>, String> {
        self.components
            .iter()
            .map(|c| {
                let fmu = self.dir.join(&c.source);
                let dir = self.dir.join("unpacked").join(&c.name);
                match &self.scratch {
                    Some(s) => Fmu::load_shared(&fmu, &dir, s.clone()),
                    None => Fmu::load(&fmu, &dir),
                }
                .map_err(|e| format!("{}: {e}", c.name))
            })
            .collect()
    }
}

/// A Real parameter of the SSP's parameter set.
pub fn real_parameter(ssp: &Ssp, name: &str) -> Result<f64, String> {
    match ssp.parameters.iter().find(|(n, _)| n == name) {
        Some((_, ParamValue::Real(x))) => Ok(*x),
        _ => Err(format!("the SSP's parameter set has no Real {name}")),
    }
}

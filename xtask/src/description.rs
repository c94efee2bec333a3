//! Renders `modelDescription.xml` (from the variable table and the template
//! in `modelDescription-template/`) and `documentation/index.html`. The
//! model structure (which output and which state derivative depends on
//! which input and state) is read off the assembled model's exact
//! Jacobian.

use crate::xml::{close, comment, fragment, open};
use fmu_schema::api::LOG_CATEGORIES;
use fmu_schema::variables::{
    Causality, DISPLAY_UNITS, Kind, ModelKind, Params, Range, Slot, Start, UNITS, Variability, Variable, assemble,
};
use quick_xml::events::{BytesStart, Event};

/// What the whole-system FMU is, in one sentence (modelDescription's description).
pub const DESCRIPTION: &str = "Weakly coupled parallel multi-DIM isolator: a rigid cylindrical source on six \
spring-damper limbs (3-2-1) on a clamped circular plate, integrated exactly for held inputs";

/// What the whole-system FMU of an isolator on a modal foundation is, in
/// one sentence.
pub const DESCRIPTION_MODAL: &str = "Weakly coupled parallel multi-DIM isolator: a rigid cylindrical source on six \
spring-damper limbs (3-2-1) on a foundation given by its modes at the joints (a finite-element model, the joints moving \
in three directions), integrated exactly for held inputs";

/// What FMU `kind` is, in one sentence (`modal`: of an isolator on a modal
/// foundation).
pub fn description_of(kind: ModelKind, modal: bool) -> &'static str {
    match kind {
        ModelKind::MultiDimIsolator if modal => DESCRIPTION_MODAL,
        ModelKind::MultiDimIsolator => DESCRIPTION,
        ModelKind::IsolatorMount => {
            "The six spring-damper limbs of the multi-DIM isolator as a two-port with spherical joints: joint \
             velocities in, joint forces out; exact for inputs held or varying linearly over a step"
        }
        ModelKind::RigidSource => {
            "The rigid cylindrical source of the multi-DIM isolator: top-joint forces and an external wrench in, \
             top-joint velocities and the twist at the centre of mass out; exact for inputs held or linear over a step"
        }
        ModelKind::PlateFoundation => {
            "The clamped circular plate under the multi-DIM isolator, with joint masses and residual flexibility: \
             forces at the six bottom joints in, their velocities out; exact for inputs held or linear over a step"
        }
        ModelKind::ModalFoundation => {
            "A foundation given by its modes at the six bottom joints (from a finite-element model), all three \
             directions: forces at the joints in, their velocities out; exact for inputs held or linear over a step"
        }
    }
}

fn start_text(s: &Start) -> Option<String> {
    match s {
        Start::Real(x) => Some(format!("{x:?}")),
        Start::Integer(i) => Some(i.to_string()),
        Start::Boolean(b) => Some(b.to_string()),
        Start::None => None,
    }
}

fn unit_definitions(table: &[Variable]) -> Result<String, String> {
    let used: Vec<&str> = table.iter().filter_map(|v| v.unit).collect();
    unit_definitions_of(&used)
}

/// `UnitDefinitions` with the units of `used` (the same element in FMI 2.0
/// and FMI 3.0).
pub(crate) fn unit_definitions_of(used: &[&str]) -> Result<String, String> {
    fragment(2, |w| {
        open(w, "UnitDefinitions", &[])?;
        for (name, exp) in UNITS {
            if !used.contains(&name) {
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
            for (unit, display, factor) in DISPLAY_UNITS {
                if unit == name {
                    let f = format!("{factor:?}");
                    w.write_event(Event::Empty(
                        BytesStart::new("DisplayUnit").with_attributes([("name", display), ("factor", f.as_str())]),
                    ))?;
                }
            }
            close(w, "Unit")?;
        }
        close(w, "UnitDefinitions")
    })
}

pub(crate) fn log_categories() -> Result<String, String> {
    fragment(2, |w| {
        open(w, "LogCategories", &[])?;
        for (name, description) in LOG_CATEGORIES {
            w.write_event(Event::Empty(
                BytesStart::new("Category").with_attributes([("name", name), ("description", description)]),
            ))?;
        }
        close(w, "LogCategories")
    })
}

/// A row's `causality`, `variability` and `initial` (the same in FMI 2.0
/// and FMI 3.0).
pub(crate) fn attributes(v: &Variable) -> (&'static str, &'static str, Option<&'static str>) {
    match (v.causality, v.variability) {
        (Causality::Parameter, Variability::Tunable) => ("parameter", "tunable", Some("exact")),
        (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
        (Causality::Input, _) => (
            "input",
            if v.kind == Kind::Real { "continuous" } else { "discrete" },
            None,
        ),
        (Causality::Output, Variability::Continuous) => ("output", "continuous", Some("calculated")),
        (Causality::Output, _) => ("output", "fixed", Some("calculated")),
        (Causality::Local, _) => ("local", "continuous", Some("calculated")),
    }
}

/// `min` and `max` of the range the FMU enforces (FMI bounds are inclusive:
/// a positive quantity shows min="0" and is refused at 0 itself).
pub(crate) fn bounds(range: Range) -> (Option<String>, Option<String>) {
    match range {
        Range::Positive | Range::NonNegative => (Some("0".to_string()), None),
        Range::Open(a, b) => (Some(format!("{a:?}")), Some(format!("{b:?}"))),
        Range::Int(a, b) => (Some(a.to_string()), Some(b.to_string())),
        Range::Finite | Range::Any => (None, None),
    }
}

fn model_variables(table: &[Variable]) -> Result<String, String> {
    fragment(2, |w| {
        open(w, "ModelVariables", &[])?;
        for (i, v) in table.iter().enumerate() {
            comment(w, &format!(" index {} ", i + 1))?;
            let vr = v.vr.to_string();
            let (causality, variability, initial) = attributes(v);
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
                if let Some((_, display, _)) = DISPLAY_UNITS.iter().find(|d| d.0 == u) {
                    t.push_attribute(("displayUnit", *display));
                }
            }
            // the ranges the FMU enforces (FMI bounds are inclusive: a
            // positive quantity shows min="0" and is refused at 0 itself)
            let (min, max) = bounds(v.range);
            if let Some(m) = &min {
                t.push_attribute(("min", m.as_str()));
            }
            if let Some(m) = &max {
                t.push_attribute(("max", m.as_str()));
            }
            let of_state = v
                .derivative
                .and_then(|k| table.iter().position(|w| w.state == Some(k)))
                .map(|i| (i + 1).to_string());
            if let Some(i) = &of_state {
                t.push_attribute(("derivative", i.as_str()));
            }
            let start = start_text(&v.start);
            if let Some(s) = &start {
                t.push_attribute(("start", s.as_str()));
            }
            w.write_event(Event::Empty(t))?;
            close(w, "ScalarVariable")?;
        }
        close(w, "ModelVariables")
    })
}

/// Which knowns (inputs and continuous states, as 1-based variable
/// indices) each output and each state derivative depends on.
pub struct Structure {
    /// (variable index of the output, its dependencies).
    pub outputs: Vec<(usize, Vec<usize>)>,
    /// (variable index of the derivative, its dependencies), in state order.
    pub derivatives: Vec<(usize, Vec<usize>)>,
}

type Column = (usize, Vec<f64>, Vec<f64>);

/// The model structure of FMU `kind` with defaults `p`: the nonzero
/// pattern of its exact Jacobian `[A B; C D]` (and of the powers' gradients)
/// at a generic point — pseudo-random states, inputs and time, so that no
/// entry vanishes by accident of the point. The system is linear (the
/// powers quadratic), so the pattern is the same everywhere.
pub fn structure(kind: ModelKind, p: &Params, table: &[Variable]) -> Result<Structure, String> {
    let (mut d, _) = assemble(kind, p, "structure", 0.0, None).map_err(|e| e.to_string())?;
    let (n, ni, no) = (d.n_states(), d.n_inputs(), d.n_outputs());
    let declared = table.iter().filter(|v| v.state.is_some()).count();
    if declared != n {
        return Err(format!(
            "{}: the table declares {declared} states, the model has {n}",
            kind.identifier()
        ));
    }
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        0.5 + (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut nominal = vec![0.0; n];
    d.nominals(&mut nominal);
    let x: Vec<f64> = nominal.iter().map(|s| s * next()).collect();
    let u: Vec<f64> = (0..ni).map(|_| next()).collect();
    d.set_time(0.0137 * next());
    d.set_states(&u, &x);
    let index_of = |pred: &dyn Fn(&Variable) -> bool| table.iter().position(pred).map(|i| i + 1);
    // columns of the Jacobian, one per known: (its variable index, the
    // change of the state derivatives, the change of the outputs)
    let mut knowns: Vec<Column> = Vec::new();
    for k in 0..ni {
        let mut du = vec![0.0; ni];
        du[k] = 1.0;
        let (mut dr, mut dy) = (vec![0.0; n], vec![0.0; no]);
        d.directional(&u, &vec![0.0; n], &du, &mut dr, &mut dy);
        let i = index_of(&|v| matches!(v.slot, Slot::Input(j) if j == k)).ok_or("an input without a variable")?;
        knowns.push((i, dr, dy));
    }
    for k in 0..n {
        let mut dx = vec![0.0; n];
        dx[k] = 1.0;
        let (mut dr, mut dy) = (vec![0.0; n], vec![0.0; no]);
        d.directional(&u, &dx, &vec![0.0; ni], &mut dr, &mut dy);
        let i = index_of(&|v| v.state == Some(k)).ok_or("a state without a variable")?;
        knowns.push((i, dr, dy));
    }
    knowns.sort_by_key(|k| k.0);
    let deps =
        |f: &dyn Fn(&Column) -> f64| -> Vec<usize> { knowns.iter().filter(|k| f(k) != 0.0).map(|k| k.0).collect() };
    let mut outputs = Vec::new();
    let mut derivatives = Vec::new();
    for (i, v) in table.iter().enumerate() {
        if let (Causality::Output, Slot::Output(j)) = (v.causality, v.slot) {
            outputs.push((i + 1, deps(&|k| k.2[j])));
        }
    }
    for k in 0..n {
        let i = index_of(&|v| v.derivative == Some(k)).ok_or("a state without a derivative")?;
        derivatives.push((i, deps(&|c| c.1[k])));
    }
    Ok(Structure { outputs, derivatives })
}

fn unknowns(w: &mut crate::xml::Xml, tag: &str, rows: &[(usize, Option<&[usize]>)]) -> std::io::Result<()> {
    w.write_event(Event::Start(BytesStart::new(tag)))?;
    for (index, deps) in rows {
        let idx = index.to_string();
        let mut u = BytesStart::new("Unknown");
        u.push_attribute(("index", idx.as_str()));
        let text;
        if let Some(d) = deps {
            text = d.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" ");
            u.push_attribute(("dependencies", text.as_str()));
        }
        w.write_event(Event::Empty(u))?;
    }
    close(w, tag)
}

fn model_structure(kind: ModelKind, p: &Params, table: &[Variable]) -> Result<String, String> {
    let st = structure(kind, p, table)?;
    // the initial unknowns: every output and every state and derivative
    // (all are calculated), in index order; dependencies left to the
    // default (all knowns)
    let mut initial: Vec<usize> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| matches!(v.causality, Causality::Output | Causality::Local))
        .map(|(i, _)| i + 1)
        .collect();
    initial.sort_unstable();
    fragment(2, |w| {
        open(w, "ModelStructure", &[])?;
        let rows: Vec<(usize, Option<&[usize]>)> = st.outputs.iter().map(|(i, d)| (*i, Some(d.as_slice()))).collect();
        unknowns(w, "Outputs", &rows)?;
        let rows: Vec<(usize, Option<&[usize]>)> =
            st.derivatives.iter().map(|(i, d)| (*i, Some(d.as_slice()))).collect();
        unknowns(w, "Derivatives", &rows)?;
        let rows: Vec<(usize, Option<&[usize]>)> = initial.iter().map(|i| (*i, None)).collect();
        unknowns(w, "InitialUnknowns", &rows)?;
        close(w, "ModelStructure")
    })
}

pub(crate) fn escape_attr(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// The rendered modelDescription.xml of FMU `kind` with defaults `p`.
pub fn render(
    template: &str,
    kind: ModelKind,
    p: &Params,
    table: &[Variable],
    guid: &str,
    date: &str,
) -> Result<String, String> {
    let id = kind.identifier();
    let pieces = [
        ("{{modelName}}", escape_attr(id)),
        ("{{modelIdentifier}}", escape_attr(id)),
        ("{{guid}}", escape_attr(guid)),
        ("{{description}}", escape_attr(description_of(kind, p.modal.is_some()))),
        ("{{canInterpolateInputs}}", kind.can_interpolate_inputs().to_string()),
        (
            "{{maxOutputDerivativeOrder}}",
            kind.max_output_derivative_order().to_string(),
        ),
        ("{{version}}", escape_attr(env!("CARGO_PKG_VERSION"))),
        ("{{generationDateAndTime}}", escape_attr(date)),
        ("{{stopTime}}", "1.0".to_string()),
        ("{{stepSize}}", "0.001".to_string()),
        ("{{UnitDefinitions}}", unit_definitions(table)?),
        ("{{LogCategories}}", log_categories()?),
        ("{{ModelVariables}}", model_variables(table)?),
        ("{{ModelStructure}}", model_structure(kind, p, table)?),
    ];
    fill(template, &pieces, "the template")
}

/// `template` with each `{{placeholder}}` of `pieces` replaced; an error
/// for a placeholder the template lacks or one left unfilled.
pub(crate) fn fill(template: &str, pieces: &[(&str, String)], what: &str) -> Result<String, String> {
    let mut out = template.to_string();
    for (k, v) in pieces {
        if !out.contains(k) {
            return Err(format!("{what} has no placeholder {k}"));
        }
        out = out.replace(k, v);
    }
    if let Some(p) = out.find("{{") {
        return Err(format!(
            "unknown placeholder in {what}: {}",
            &out[p..(p + 40).min(out.len())]
        ));
    }
    Ok(out)
}

pub(crate) fn html(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// What FMU `kind` models, as HTML paragraphs (`modal`: on a modal
/// foundation).
pub(crate) fn models(kind: ModelKind, modal: bool) -> &'static str {
    match kind {
        ModelKind::MultiDimIsolator if modal => {
            r#"<p>A rigid source (solid cylinder) at its centre of mass c stands on six limbs, each a massless spring ∥ damper between a
top joint B<sub>j</sub> and a bottom joint A<sub>i</sub> (spherical joints: axial forces only). The bottom joints stand on a
foundation given by its normal modes at the six joints (a universal file of a finite-element model, carried in resources/ with
the static compliance when there is one): mass-normalised shapes in x, y and z, viscous modal damping, the residual flexibility
of the modes left out, optional joint masses. Each limb pushes its joint along its own axis and feels the joint's motion along
it, so the joints move in three directions. The model is linear about the static equilibrium: gravity is not an input.</p>"#
        }
        ModelKind::MultiDimIsolator => {
            r#"<p>A rigid source (solid cylinder) at its centre of mass c stands on six limbs, each a massless spring ∥ damper between a
top joint B<sub>j</sub> and a bottom joint A<sub>i</sub> (spherical joints: axial forces only). The bottom joints stand on a
clamped thin circular plate, represented by its lowest modes (Bessel-function shapes, viscous modal damping ζ = η/2), the
static residual flexibility of the modes left out, and concentrated joint masses (by default the static preload of the
source's weight). The model is linear about the static equilibrium: gravity is not an input.</p>"#
        }
        ModelKind::IsolatorMount => {
            r#"<p>The six limbs alone, each a massless spring k<sub>i</sub> ∥ damper c<sub>i</sub> on the fixed line S<sub>i</sub> from
A<sub>i</sub> to its top joint B<sub>j</sub>. Inputs: the 3-D velocities of the three top joints (from the source) and of
the six bottom joints (from the foundation). The state is the six elongations e<sub>i</sub>, ė<sub>i</sub> = S<sub>i</sub>·(v<sub>B</sub> − v<sub>A</sub>);
the axial force is f<sub>i</sub> = k<sub>i</sub> e<sub>i</sub> + c<sub>i</sub> ė<sub>i</sub> (tension positive); the mount exerts
−f<sub>i</sub> S<sub>i</sub> on the top joint and +f<sub>i</sub> S<sub>i</sub> on the bottom joint. Causality: velocities in, forces
out — the dampers are direct feedthrough, declared in the outputs' dependencies. Connect it to components that take forces
and give velocities (a mass, a structure with mass at its attachment points) and the system has no algebraic loop.</p>
<p>With limbs.preloadStiffness the mount also carries the geometric stiffness of the limbs' static preload under the
source's weight (the source.* parameters give that weight and its centre c): the static force f<sup>0</sup><sub>i</sub> turns
with the limb, (f<sup>0</sup><sub>i</sub>/L<sub>i</sub>)(I − S<sub>i</sub>S<sub>i</sub><sup>T</sup>) times the sideways relative
displacement of its ends, and the top joints get forces with no resultant and the moment −K<sub>θθ</sub>θ about c, θ the
source's rotation recovered from the top joints' displacements. The state then has 21 entries: the elongations, two
sideways displacements per limb, and θ. Source and plate are the same with it or without.</p>"#
        }
        ModelKind::RigidSource => {
            r#"<p>The source cylinder as a free rigid body at its centre of mass c (mass matrix diag(m, m, m, J<sub>x</sub>, J<sub>y</sub>,
J<sub>z</sub>)), linear about rest. Inputs: the forces on it at the three top joints B<sub>j</sub> (connect the mount's
<code>top[j].F*</code>) and an external wrench at c, plus the internal cosine excitation <code>excitation.*</code>,
integrated exactly. Outputs: the top-joint velocities v + ω × (B<sub>j</sub> − c) (connect to the mount's <code>top[j].v*</code>)
and the twist at c. No feedthrough: velocities are states.</p>"#
        }
        ModelKind::PlateFoundation => {
            r#"<p>The clamped thin circular plate with a mass at each bottom joint A<sub>i</sub>: its lowest modes, viscous modal damping
ζ = η/2, and the static residual flexibility of the modes left out (a spring between each joint mass and the modal plate).
Inputs: the 3-D forces on the plate at the six joints (connect the mount's <code>bottom[i].F*</code>); the in-plane components
go into the rigid in-plane support. Outputs: the joint velocities (in-plane components are zero). No feedthrough: the joints
carry mass — every joint needs a positive mass while the residual flexibility is on.</p>"#
        }
        ModelKind::ModalFoundation => {
            r#"<p>A foundation given by its normal modes at the six bottom joints A<sub>i</sub> (a universal file of a finite-element
model, carried in resources/ with the static compliance when there is one): the modes' 18 × N mass-normalised shapes Φ at
the joints' x, y, z, their frequencies and viscous damping ratios. Inputs: the 3-D forces on the foundation at the six
joints (connect the mount's <code>bottom[i].F*</code>); outputs: the joints' 3-D velocities, all three directions live.
Without a residual compliance the joint masses (joint[i].mass, in x, y and z) collapse onto the modes, M = I + Φ<sup>T</sup>M<sub>18</sub>Φ;
with one the joints' 18 displacements are DOFs of their own on the residual stiffness, and every joint needs a positive
mass (a massless joint on the residual spring would move with the force's rate: no state). No feedthrough.</p>"#
        }
    }
}

/// What each FMI 2.0 platform folder holds, for the documentation.
fn platform_text(folder: &str) -> &'static str {
    match folder {
        "linux64" | "x86_64-linux" => {
            "x86-64 Linux with any glibc at least as new as the newest symbol version the binary needs"
        }
        "win64" | "x86_64-windows" => {
            "x86-64 Windows 10 and later (only DLLs that ship with Windows; no runtime DLLs beside it)"
        }
        "darwin64" | "x86_64-darwin" | "aarch64-darwin" => {
            "macOS 11 and later (a universal binary: Intel and Apple silicon); built and checked (architectures, exports, imports from libSystem only) but not run by the project's tests"
        }
        _ => "",
    }
}

/// documentation/index.html: what the FMU models, its variables, assumptions,
/// and the `platforms` it carries binaries for, as (folder, what the binary
/// needs).
pub fn documentation(
    kind: ModelKind,
    table: &[Variable],
    guid: &str,
    config_name: &str,
    platforms: &[(&str, &str)],
) -> String {
    // an isolator on a modal foundation: its FMUs carry the data's mode count
    let modal = table.iter().any(|v| v.name == "foundation.nModes");
    let mut binaries = String::new();
    for (folder, needs) in platforms {
        binaries.push_str(&format!(
            "<tr><td><code>binaries/{}/</code></td><td>{}</td><td>{}</td></tr>\n",
            html(folder),
            html(platform_text(folder)),
            html(needs)
        ));
    }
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
{models}
<h2>Conventions</h2>
<ul>
<li>SI units; global frame with z pointing down (along gravity); {origin}.</li>
{conventions}
</ul>
<h2>Numerics</h2>
{numerics}
<h2>Model exchange</h2>
{me}
<h2>Platforms</h2>
<p>This FMU carries binaries for exactly these platforms (one library each, the same physics and the same numbers):</p>
<table><tr><th>folder</th><th>platform</th><th>the binary</th></tr>
{binaries}</table>
<h2>Variables</h2>
<table><tr><th>name</th><th>causality</th><th>unit</th><th>type</th><th>start</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        id = kind.identifier(),
        desc = html(description_of(kind, modal)),
        models = models(kind, modal),
        origin = if modal {
            "origin and axes those of the finite-element model's nodes (z down)"
        } else {
            "origin at the centre of the plate's mid-plane"
        },
        conventions = if kind == ModelKind::MultiDimIsolator && modal {
            r#"<li>Axial forces <code>limb[i].f</code> are positive in tension. <code>joint[i].F</code> is the force limb i exerts on the
foundation along its axis (the 3-D force is it times S<sub>i</sub>); <code>joint[i].v</code> the velocity of bottom joint i along
the limb, S<sub>i</sub>·v<sub>A,i</sub>; <code>power.out</code> is the 3-D power into the foundation.</li>
<li>The inputs <code>source.Fx</code> … <code>source.Mz</code> are a wrench at the source's centre of mass, held constant over each
communication step (zero-order hold) or, with fmi2SetRealInputDerivatives, varying linearly over it (first-order hold), integrated
exactly either way, energies included. The internal excitation <code>excitation.*</code> adds
<code>amplitude·cos(2π f t)</code>, integrated exactly; <code>excitation.startSteady</code> starts on its periodic steady state.</li>"#
        } else if kind == ModelKind::MultiDimIsolator {
            r#"<li>Axial forces <code>limb[i].f</code> are positive in tension. <code>joint[i].F</code> is the transverse (+z) force the isolator
exerts on the plate; <code>joint[i].v</code> the transverse velocity of bottom joint i.</li>
<li>The inputs <code>source.Fx</code> … <code>source.Mz</code> are a wrench at the source's centre of mass, held constant over each
communication step (zero-order hold) or, with fmi2SetRealInputDerivatives, varying linearly over it (first-order hold), integrated
exactly either way, energies included. The internal excitation <code>excitation.*</code> adds
<code>amplitude·cos(2π f t)</code>, integrated exactly; <code>excitation.startSteady</code> starts on its periodic steady state.</li>"#
        } else {
            r#"<li>Ports are named alike on both sides: the mount's <code>top[j].F*</code> feed the source's <code>top[j].F*</code>, the source's
<code>top[j].v*</code> feed the mount's <code>top[j].v*</code>; the mount's <code>bottom[i].F*</code> feed the plate's, the plate's
<code>bottom[i].v*</code> feed the mount's. Forces are what the giving component exerts on the receiving one.</li>
<li>Inputs are held over a communication step unless the master sets first derivatives with fmi2SetRealInputDerivatives
(<code>canInterpolateInputs="true"</code>): then they vary linearly over the step, and keep the derivative until it is set
again. Higher derivative orders are refused.</li>
<li>fmi2GetRealOutputDerivatives gives the exact first derivatives of the outputs now (<code>maxOutputDerivativeOrder="1"</code>):
the joint accelerations of the source and the plate under the inputs set now, the mount's force rates k ė + c ë under the
input derivatives set now. A master can hand them to the connected component as its input derivatives.</li>"#
        },
        numerics = if kind == ModelKind::MultiDimIsolator {
            r#"<p>The linear system is integrated exactly for held inputs (real modal form, one rotation per pole pair per step), for any
communication step size, which may vary from step to step. Energies are exact integrals of the powers. The model is assembled
in fmi2ExitInitializationMode; the tunable parameters (the excitation, each limb's k and c) may change between steps, and the
state carries over in physical coordinates. FMU states can be stored, restored and serialized.</p>"#
        } else {
            r#"<p>The component is integrated exactly for inputs that are held or vary linearly over the step, for any communication
step size, which may vary from step to step. The only error of a co-simulation built from the components is the master's
coupling: zero-order hold of the exchanged values gives an error of first order in the step, first-order hold (input
derivatives extrapolated from the last two communication points) second order. The model is assembled in
fmi2ExitInitializationMode; tunable parameters may change between steps, the state carrying over. FMU states can be stored,
restored and serialized.</p>"#
        },
        me = r#"<p>The same binary is a model-exchange FMU: the continuous states <code>x[k]</code> (the modal coordinates of the
realisation, the limbs' elongations or the source's twist), their derivatives, no event indicators; exact Jacobians through
fmi2GetDirectionalDerivative; tunable parameters set in event mode. A model-exchange instance keeps the number of states its
model description declares.</p>"#,
        cfg = html(config_name),
        guid = html(guid),
        binaries = binaries,
        rows = rows
    )
}

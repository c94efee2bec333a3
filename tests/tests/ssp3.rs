//! The FMI 3.0 system `target/fmu/fmi3/IsolatorSystem.ssp` (SSP 2.0: array
//! connectors, element-wise system outputs) co-simulated by a master here
//! against the FMI 3.0 `MultiDimIsolator`, from rest: zero-order hold
//! converges at first order and agrees to 1 % at h = 1e-5 s; handing each
//! component the giving one's output derivatives as its `der(…)` inputs
//! (first-order hold) buys second order. And the SSD itself: every
//! non-derivative input of every component connected exactly once, by
//! arrays of the same name and size.

use fmi_harness::fmi3::*;
use fmi_harness::*;
use quick_xml::events::Event;
use std::collections::HashMap;

/// One `ssd:Connection`.
#[derive(Debug, Clone)]
struct Conn {
    from: Option<String>,
    from_conn: String,
    from_idx: Option<Vec<usize>>,
    to: Option<String>,
    to_conn: String,
    to_idx: Option<Vec<usize>>,
}

struct System {
    version: String,
    components: Vec<(String, String)>,
    connections: Vec<Conn>,
    fmus: Vec<Fmu3>,
    // last: removed after the FMUs are unloaded
    _scratch: Scratch,
}

fn attr(e: &quick_xml::events::BytesStart, key: &str) -> Option<String> {
    e.attributes().flatten().find_map(|a| {
        let k: &str = a.key.as_ref();
        (k == key).then(|| {
            a.normalized_value(quick_xml::XmlVersion::Explicit1_0)
                .map(|v| v.into_owned())
                .unwrap_or_default()
        })
    })
}

fn load(tag: &str) -> System {
    let path = built3("IsolatorSystem.ssp");
    assert!(path.exists(), "{} is missing: run `cargo xtask fmu`", path.display());
    let scratch = Scratch::new(tag);
    let dir = scratch.path().to_path_buf();
    unpack(&path, &dir).unwrap();
    let xml = std::fs::read_to_string(dir.join("SystemStructure.ssd")).unwrap();
    let mut r = quick_xml::Reader::from_str(&xml);
    let (mut version, mut components, mut connections) = (String::new(), Vec::new(), Vec::new());
    let idx = |s: Option<String>| s.map(|s| s.split_whitespace().map(|x| x.parse().unwrap()).collect::<Vec<usize>>());
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) | Event::Empty(e) => {
                let n = e.name();
                let name: &str = n.as_ref();
                match name {
                    "ssd:SystemStructureDescription" => version = attr(&e, "version").unwrap_or_default(),
                    "ssd:Component" => components.push((attr(&e, "name").unwrap(), attr(&e, "source").unwrap())),
                    "ssd:Connection" => connections.push(Conn {
                        from: attr(&e, "startElement"),
                        from_conn: attr(&e, "startConnector").unwrap(),
                        from_idx: idx(attr(&e, "startIndices")),
                        to: attr(&e, "endElement"),
                        to_conn: attr(&e, "endConnector").unwrap(),
                        to_idx: idx(attr(&e, "endIndices")),
                    }),
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let fmus = components
        .iter()
        .map(|(name, src)| Fmu3::load(&dir.join(src), &dir.join(format!("unpacked-{name}"))).unwrap())
        .collect();
    System {
        version,
        components,
        connections,
        fmus,
        _scratch: scratch,
    }
}

#[test]
fn the_ssd_connects_every_input_once_by_arrays_of_the_same_size() {
    let s = load("ssd3");
    assert_eq!(s.version, "2.0");
    assert_eq!(
        s.components.iter().map(|c| c.0.as_str()).collect::<Vec<_>>(),
        ["source", "mount", "plate"]
    );
    for ((name, _), fmu) in s.components.iter().zip(&s.fmus) {
        for v in fmu.md.vars.iter().filter(|v| v.causality == "input") {
            let n = s
                .connections
                .iter()
                .filter(|c| c.to.as_deref() == Some(name) && c.to_conn == v.name)
                .count();
            let expected = usize::from(!v.name.starts_with("der("));
            assert_eq!(n, expected, "{name}.{} has {n} connections", v.name);
        }
    }
    for c in &s.connections {
        let size = |el: &Option<String>, conn: &str| -> Option<usize> {
            let k = s.components.iter().position(|x| Some(&x.0) == el.as_ref())?;
            Some(s.fmus[k].var(conn).len())
        };
        match (size(&c.from, &c.from_conn), size(&c.to, &c.to_conn), &c.from_idx) {
            (Some(a), Some(b), None) => assert_eq!(a, b, "{c:?}"),
            (Some(_), None, Some(i)) => assert!(
                c.to.is_none() && c.to_idx.as_ref().map(|v| v.len()) == Some(1),
                "{c:?} {i:?}"
            ),
            (None, Some(_), None) => assert!(c.from.is_none(), "a system input: {c:?}"),
            other => panic!("{c:?}: {other:?}"),
        }
    }
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Hold {
    Zero,
    OutputDerivatives,
}

const T_END: f64 = 0.1;
const WINDOW: f64 = 2.0 / 120.0;
const OUT: [&str; 5] = ["joint.F", "joint.v", "limb.f", "source.v", "source.w"];

/// The system co-simulated from rest at step `h`: the system outputs over
/// the last `WINDOW`, per output, one row per communication point.
fn cosimulate(s: &System, h: f64, hold: Hold) -> HashMap<&'static str, Vec<Vec<f64>>> {
    let inst: Vec<Instance3> = s.fmus.iter().map(|f| f.instantiate_cs("c").unwrap()).collect();
    for i in &inst {
        i.initialize(0.0);
    }
    let k_of = |name: &str| s.components.iter().position(|c| c.0 == name).unwrap();
    // the mount has feedthrough (velocities in, damper forces out): its
    // inputs first, then what it gives
    let links: Vec<&Conn> = s
        .connections
        .iter()
        .filter(|c| c.from.is_some() && c.to.is_some())
        .collect();
    let (first, then): (Vec<&Conn>, Vec<&Conn>) = links.iter().partition(|c| c.from.as_deref() != Some("mount"));
    let exchange = |group: &[&Conn]| {
        for c in group {
            let (a, b) = (k_of(c.from.as_ref().unwrap()), k_of(c.to.as_ref().unwrap()));
            let y = inst[a].get_f64(&[&c.from_conn]);
            assert_eq!(inst[b].set_f64(&[(&c.to_conn, &y)]), OK);
            if hold == Hold::OutputDerivatives {
                let n = y.len();
                let (st, dy) = inst[a].output_derivatives(&[s.fmus[a].vr(&c.from_conn)], &[1], n);
                assert_eq!(st, OK, "{:?}", inst[a].take_log());
                let der = format!("der({})", c.to_conn);
                assert_eq!(inst[b].set_f64(&[(&der, &dy)]), OK);
            }
        }
    };
    let outputs: Vec<&Conn> = s.connections.iter().filter(|c| c.to.is_none()).collect();
    let steps = (T_END / h).round() as usize;
    let keep = (WINDOW / h).round() as usize;
    let mut rows: HashMap<&'static str, Vec<Vec<f64>>> = OUT.iter().map(|n| (*n, Vec::new())).collect();
    for k in 0..=steps {
        exchange(&first);
        exchange(&then);
        if k + keep >= steps {
            for name in OUT {
                let mut row = Vec::new();
                for c in outputs.iter().filter(|c| c.to_conn == name) {
                    let a = k_of(c.from.as_ref().unwrap());
                    let v = s.fmus[a].var(&c.from_conn);
                    let all = inst[a].get_f64(&[&c.from_conn]);
                    let ix = c.from_idx.as_ref().unwrap();
                    let flat = ix.iter().zip(&v.dims).fold(0, |f, (i, d)| f * d + (i - 1));
                    row.push(all[flat]);
                }
                rows.get_mut(name).unwrap().push(row);
            }
        }
        if k < steps {
            for (j, i) in inst.iter().enumerate() {
                let st = i.do_step(k as f64 * h, h);
                assert_eq!(st.status, OK, "{}: {:?}", s.components[j].0, i.take_log());
            }
        }
    }
    rows
}

/// The FMI 3.0 MultiDimIsolator with the source FMU's excitation, from
/// rest, over the same window.
fn monolithic(s: &System, h: f64) -> HashMap<&'static str, Vec<Vec<f64>>> {
    let mono = load_built3("MultiDimIsolator", "mono3");
    let i = mono.instantiate_cs("mono").unwrap();
    let src = &s.fmus[0];
    let start = |n: &str| -> Vec<f64> {
        src.var(n)
            .start
            .as_ref()
            .unwrap()
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let (f, m, fr) = (
        start("excitation.F"),
        start("excitation.M"),
        start("excitation.frequency"),
    );
    assert!(
        f.iter().chain(&m).any(|x| *x != 0.0),
        "the system's source carries an excitation"
    );
    assert_eq!(
        i.set_f64(&[
            ("excitation.F", &f),
            ("excitation.M", &m),
            ("excitation.frequency", &fr)
        ]),
        OK
    );
    i.initialize(0.0);
    let steps = (T_END / h).round() as usize;
    let keep = (WINDOW / h).round() as usize;
    let mut rows: HashMap<&'static str, Vec<Vec<f64>>> = OUT.iter().map(|n| (*n, Vec::new())).collect();
    for k in 0..=steps {
        if k + keep >= steps {
            for name in OUT {
                rows.get_mut(name).unwrap().push(i.get_f64(&[name]));
            }
        }
        if k < steps {
            assert_eq!(i.do_step(k as f64 * h, h).status, OK);
        }
    }
    rows
}

/// Relative distance per output array: max |Δ| / max |reference|.
fn errors(a: &HashMap<&str, Vec<Vec<f64>>>, b: &HashMap<&str, Vec<Vec<f64>>>) -> Vec<f64> {
    OUT.iter()
        .map(|n| {
            let (mut d, mut s) = (0.0f64, 0.0f64);
            assert_eq!(a[n].len(), b[n].len());
            for (x, y) in a[n].iter().zip(&b[n]) {
                assert_eq!(x.len(), y.len(), "{n}");
                for (p, q) in x.iter().zip(y) {
                    d = d.max((p - q).abs());
                    s = s.max(q.abs());
                }
            }
            d / s
        })
        .collect()
}

#[test]
fn the_fmi3_system_converges_to_multidimisolator() {
    let s = load("conv3");
    for hold in [Hold::Zero, Hold::OutputDerivatives] {
        let (coarse, fine) = (1e-4, 1e-5);
        let ec = errors(&cosimulate(&s, coarse, hold), &monolithic(&s, coarse));
        let ef = errors(&cosimulate(&s, fine, hold), &monolithic(&s, fine));
        for (g, name) in OUT.iter().enumerate() {
            let order = (ec[g] / ef[g]).log10();
            let range = match hold {
                Hold::Zero => 0.9..1.15,
                Hold::OutputDerivatives => 1.8..2.3,
            };
            assert!(
                range.contains(&order),
                "{hold:?} {name}: order {order} ({:e} → {:e})",
                ec[g],
                ef[g]
            );
            let bound = match hold {
                Hold::Zero => 0.01,
                Hold::OutputDerivatives => 1e-4,
            };
            assert!(ef[g] <= bound, "{hold:?} {name} at 1e-5 s: {:e}", ef[g]);
        }
    }
}

//! The FMI 3.0 view of a variable table (docs/fmus.md §6): the same rows,
//! grouped into array variables where a quantity is a vector, plus the
//! independent variable `time` and one input-derivative variable per
//! input (FMI 3.0 has no `fmi2SetRealInputDerivatives`: the derivative of
//! an input is an input of its own, declared with `derivative`).
//!
//! Two groupings, both of consecutive rows with the same type, causality,
//! variability, unit, range and config field:
//!
//! * **axes** — `S x`, `S y`, `S z` become `S` with three elements
//!   (`source.Fx|Fy|Fz` → `source.F`, `B[1].x|y|z` → `B[1]`);
//! * **indices** — `P[1]S` … `P[n]S` become `PS` with `n` elements, or
//!   `n × 3` after the axis grouping (`limb[i].k` → `limb.k[6]`,
//!   `top[j].vx…` → `top.v[3,3]`, `x[k]` → `x[84]`).
//!
//! Elements are serialized row-major (the last index fastest), which is the
//! order of the FMI 2.0 rows: `top.v[2,3]` is `top[2].vz`. Everything else
//! (pairs such as the in-plane `joint[i].Fx|Fy`, single quantities) stays
//! a scalar under its FMI 2.0 name.

use crate::variables::{Causality, Kind, Slot, Start, Variable};

/// What an FMI 3.0 variable stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The independent variable `time`.
    Time,
    /// Rows of the FMI 2.0 table (values of parameters, inputs, outputs,
    /// states, derivatives).
    Rows,
    /// The first time derivatives of the input rows (`der(u)`).
    InputRates,
}

/// One FMI 3.0 variable: a scalar or an array of table rows.
#[derive(Debug, Clone)]
pub struct Var3 {
    /// Name (`limb.k`, `der(source.F)`, `time`).
    pub name: String,
    /// FMI 3.0 value reference.
    pub vr: u32,
    /// What it stands for.
    pub role: Role,
    /// The rows of the FMI 2.0 table, in serialization order (empty for
    /// `time`).
    pub rows: Vec<usize>,
    /// Array dimensions (empty: a scalar).
    pub dims: Vec<usize>,
    /// Description.
    pub description: String,
}

impl Var3 {
    /// Number of values (1 for a scalar).
    pub fn len(&self) -> usize {
        self.rows.len().max(1)
    }

    /// Whether it has no values (never: a scalar has one).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// The FMI 3.0 variables of a table.
#[derive(Debug, Clone)]
pub struct Table3 {
    /// Variables in the order of `ModelVariables`; `vars[k].vr == k`.
    pub vars: Vec<Var3>,
    /// For each row of the FMI 2.0 table: its FMI 3.0 variable and element
    /// (0-based, serialization order).
    pub of_row: Vec<(usize, usize)>,
}

/// A group being built: rows, dimensions, name, description.
#[derive(Debug, Clone)]
struct Item {
    name: String,
    rows: Vec<usize>,
    dims: Vec<usize>,
    description: String,
}

/// Whether rows `a` and `b` may be elements of one array.
fn compatible(a: &Variable, b: &Variable) -> bool {
    a.kind == b.kind
        && a.causality == b.causality
        && a.variability == b.variability
        && a.unit == b.unit
        && a.range == b.range
        && a.config.map(|c| c.0) == b.config.map(|c| c.0)
        && a.state.is_some() == b.state.is_some()
        && a.derivative.is_some() == b.derivative.is_some()
        && std::mem::discriminant(&a.slot) == std::mem::discriminant(&b.slot)
}

/// Replaces the words `from` (as whole words, trailing punctuation
/// aside) in `text` by `to`; appends ` (to)` if there is none.
fn generalise(text: &str, is_word: &dyn Fn(&str) -> Option<String>, fallback: &str) -> String {
    let mut changed = false;
    let words: Vec<String> = text
        .split(' ')
        .map(|w| {
            let core = w.trim_end_matches([',', ';', ':', ')', '.']);
            let tail = &w[core.len()..];
            match is_word(core) {
                Some(r) if !changed => {
                    changed = true;
                    format!("{r}{tail}")
                }
                _ => w.to_string(),
            }
        })
        .collect();
    let out = words.join(" ");
    if changed { out } else { format!("{out} ({fallback})") }
}

/// Splits `P[k]S` into (P, k, S).
fn indexed(name: &str) -> Option<(&str, usize, &str)> {
    let open = name.find('[')?;
    let close = open + name[open..].find(']')?;
    let k = name[open + 1..close].parse().ok()?;
    Some((&name[..open], k, &name[close + 1..]))
}

/// The name of the axis group `S x|y|z`: `S` without a trailing dot; the
/// source's displacement (FMI 2.0 `source.x|y|z`) is `source.u`.
fn axis_name(stem: &str) -> String {
    match stem.trim_end_matches('.') {
        "source" => "source.u".into(),
        s => s.to_string(),
    }
}

/// The stem and suffix of an axis-`x` name: `source.Fx` → (`source.F`,
/// ``), `der(source.vx)` → (`der(source.v`, `)`).
fn x_stem(name: &str) -> Option<(&str, &str)> {
    ["", ")"].into_iter().find_map(|suffix| {
        let body = name.strip_suffix(suffix)?.strip_suffix('x')?;
        (!body.is_empty()).then_some((body, suffix))
    })
}

fn axes(table: &[Variable]) -> Vec<Item> {
    let mut items = Vec::new();
    let mut i = 0;
    while i < table.len() {
        let v = &table[i];
        let triple = x_stem(&v.name).filter(|(stem, suffix)| {
            i + 2 < table.len()
                && table[i + 1].name == format!("{stem}y{suffix}")
                && table[i + 2].name == format!("{stem}z{suffix}")
                && compatible(v, &table[i + 1])
                && compatible(v, &table[i + 2])
        });
        if let Some((stem, suffix)) = triple {
            let description = generalise(
                &v.description,
                &|w| {
                    if w == "x" {
                        Some("(x, y, z)".to_string())
                    } else if w.ends_with('x') && w.len() > 1 && w.starts_with(stem.rsplit('.').next().unwrap_or("")) {
                        Some(format!("{}(x, y, z)", &w[..w.len() - 1]))
                    } else {
                        None
                    }
                },
                "elements x, y, z",
            );
            items.push(Item {
                name: format!("{}{suffix}", axis_name(stem)),
                rows: vec![i, i + 1, i + 2],
                dims: vec![3],
                description,
            });
            i += 3;
        } else {
            items.push(Item {
                name: v.name.clone(),
                rows: vec![i],
                dims: vec![],
                description: v.description.clone(),
            });
            i += 1;
        }
    }
    items
}

/// The generalised description of an index group (`limb 1` → `limb i`).
fn index_description(first: &str, n: usize) -> String {
    let d = generalise(
        first,
        &|w| {
            if w == "1" {
                Some("i".into())
            } else if w.len() == 2 && w.ends_with('1') && w.starts_with(|c: char| c.is_ascii_uppercase()) {
                Some(format!("{}i", &w[..1]))
            } else if w.contains("[1]") {
                Some(w.replacen("[1]", "[i]", 1))
            } else {
                None
            }
        },
        "element i",
    );
    format!("{d}; element i = 1…{n}")
}

/// Groups runs `P[1]S_1 … P[1]S_m, P[2]S_1 … P[2]S_m, …, P[n]S_m` (a block
/// of `m` quantities per index, `m ≥ 1`) into the `m` arrays `PS_j`.
fn indices(table: &[Variable], items: Vec<Item>) -> Vec<Item> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let Some((p, 1, _)) = indexed(&items[i].name) else {
            out.push(items[i].clone());
            i += 1;
            continue;
        };
        let m = items[i..]
            .iter()
            .take_while(|it| matches!(indexed(&it.name), Some((q, 1, _)) if q == p))
            .count();
        let fits = |b: usize, j: usize| -> bool {
            let (first, Some(next)) = (&items[i + j], items.get(i + b * m + j)) else {
                return false;
            };
            let (_, _, s) = indexed(&first.name).expect("indexed");
            matches!(indexed(&next.name), Some((q, k, t)) if q == p && t == s && k == b + 1)
                && next.dims == first.dims
                && compatible(&table[first.rows[0]], &table[next.rows[0]])
        };
        let mut n = 1;
        while (0..m).all(|j| fits(n, j)) {
            n += 1;
        }
        if n < 2 {
            out.push(items[i].clone());
            i += 1;
            continue;
        }
        for j in 0..m {
            let first = &items[i + j];
            let (_, _, s) = indexed(&first.name).expect("indexed");
            let mut dims = vec![n];
            dims.extend(&first.dims);
            out.push(Item {
                name: format!("{p}{s}"),
                rows: (0..n).flat_map(|b| items[i + b * m + j].rows.clone()).collect(),
                dims,
                description: index_description(&first.description, n),
            });
        }
        i += n * m;
    }
    out
}

/// The FMI 3.0 variables of `table`: `time` (value reference 0), the
/// grouped rows, each input followed by its derivative `der(…)`.
pub fn table3(table: &[Variable]) -> Table3 {
    let items = indices(table, axes(table));
    let mut vars = vec![Var3 {
        name: "time".into(),
        vr: 0,
        role: Role::Time,
        rows: vec![],
        dims: vec![],
        description: "simulation time".into(),
    }];
    let mut of_row = vec![(0, 0); table.len()];
    for it in items {
        let input = table[it.rows[0]].causality == Causality::Input;
        let k = vars.len();
        for (e, r) in it.rows.iter().enumerate() {
            of_row[*r] = (k, e);
        }
        vars.push(Var3 {
            name: it.name.clone(),
            vr: k as u32,
            role: Role::Rows,
            rows: it.rows.clone(),
            dims: it.dims.clone(),
            description: it.description.clone(),
        });
        if input {
            let k = vars.len();
            vars.push(Var3 {
                name: format!("der({})", it.name),
                vr: k as u32,
                role: Role::InputRates,
                rows: it.rows,
                dims: it.dims,
                description: format!(
                    "time derivative of {} over the following steps (co-simulation: the input varies linearly, exactly \
                     integrated; 0: held)",
                    it.name
                ),
            });
        }
    }
    Table3 { vars, of_row }
}

/// The name of element `e` (serialization order) of `v`: `limb.k[3]`,
/// `top.v[2,3]`; a scalar's own name.
pub fn element_name(v: &Var3, e: usize) -> String {
    if v.dims.is_empty() {
        return v.name.clone();
    }
    let mut idx = Vec::with_capacity(v.dims.len());
    let mut rest = e;
    for d in v.dims.iter().rev() {
        idx.push(rest % d + 1);
        rest /= d;
    }
    idx.reverse();
    let list: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
    format!("{}[{}]", v.name, list.join(","))
}

/// `table` with every row named as its FMI 3.0 element (`limb[3].k` →
/// `limb.k[3]`): what an FMI 3.0 instance names in its messages, and what
/// its instantiation token is computed from.
pub fn element_table(table: &[Variable]) -> Vec<Variable> {
    let t3 = table3(table);
    table
        .iter()
        .enumerate()
        .map(|(r, v)| {
            let (k, e) = t3.of_row[r];
            Variable {
                name: element_name(&t3.vars[k], e),
                ..v.clone()
            }
        })
        .collect()
}

/// The FMI 3.0 type name of a row kind.
pub fn type_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "Float64",
        Kind::Integer => "Int32",
        Kind::Boolean => "Boolean",
    }
}

/// The unit of the time derivative of an input in `unit` (`der(u)`).
pub fn rate_unit(unit: &str) -> &'static str {
    match unit {
        "N" => "N/s",
        "N.m" => "N.m/s",
        "m/s" => "m/s2",
        "rad/s" => "rad/s2",
        _ => "",
    }
}

/// The start values of `v` as FMI 3.0 writes them (space-separated for an
/// array), if it has any.
pub fn start_text(table: &[Variable], v: &Var3) -> Option<String> {
    match v.role {
        Role::Time => None,
        Role::InputRates => Some(vec!["0"; v.rows.len()].join(" ")),
        Role::Rows => {
            let parts: Option<Vec<String>> = v
                .rows
                .iter()
                .map(|r| match table[*r].start {
                    Start::Real(x) => Some(format!("{x:?}")),
                    Start::Integer(i) => Some(i.to_string()),
                    Start::Boolean(b) => Some(b.to_string()),
                    Start::None => None,
                })
                .collect();
            parts.map(|p| p.join(" "))
        }
    }
}

/// Whether row `r` is an input (its rate variable exists).
pub fn is_input(table: &[Variable], r: usize) -> bool {
    matches!(table[r].slot, Slot::Input(_))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::{ModelKind, describe};
    use isolator_model::IsolatorConfig;

    fn t3(kind: ModelKind) -> (Vec<Variable>, Table3) {
        let t = describe(kind, &IsolatorConfig::paper(), false).unwrap().rows;
        let t3 = table3(&t);
        (t, t3)
    }

    #[test]
    fn every_row_is_in_exactly_one_variable_in_order() {
        for kind in ModelKind::set(false) {
            let (t, t3) = t3(kind);
            let mut seen = vec![0; t.len()];
            for v in t3.vars.iter().filter(|v| v.role == Role::Rows) {
                assert_eq!(v.rows.len(), v.dims.iter().product::<usize>().max(1), "{}", v.name);
                for r in &v.rows {
                    seen[*r] += 1;
                }
            }
            assert!(seen.iter().all(|s| *s == 1), "{kind:?}: a row in none or two variables");
            for (k, v) in t3.vars.iter().enumerate() {
                assert_eq!(v.vr as usize, k);
            }
            let names: std::collections::HashSet<&str> = t3.vars.iter().map(|v| v.name.as_str()).collect();
            assert_eq!(names.len(), t3.vars.len(), "{kind:?}: duplicate names");
        }
    }

    #[test]
    fn vectors_become_arrays_with_the_fmi2_rows_in_serialization_order() {
        let (t, t3) = t3(ModelKind::MultiDimIsolator);
        let by = |n: &str| t3.vars.iter().find(|v| v.name == n).unwrap_or_else(|| panic!("no {n}"));
        let names = |v: &Var3| v.rows.iter().map(|r| t[*r].name.clone()).collect::<Vec<_>>();
        assert_eq!(names(by("source.F")), ["source.Fx", "source.Fy", "source.Fz"]);
        assert_eq!(by("limb.f").dims, [6]);
        assert_eq!(names(by("limb.k"))[2], "limb[3].k");
        assert_eq!(by("A").dims, [6, 3]);
        assert_eq!(names(by("A"))[4], "A[2].y");
        assert_eq!(element_name(by("A"), 4), "A[2,2]");
        assert_eq!(by("source.u").dims, [3]);
        assert_eq!(by("der(source.F)").role, Role::InputRates);
        assert!(by("joint.Fx").dims == [6], "in-plane pairs group by joint");
        assert_eq!(by("x").dims, [t.iter().filter(|v| v.name.starts_with("x[")).count()]);
        assert_eq!(by("der(x)").dims, by("x").dims);
        let (t, t3) = self::t3(ModelKind::IsolatorMount);
        let top = t3.vars.iter().find(|v| v.name == "top.v").unwrap();
        assert_eq!(top.dims, [3, 3]);
        assert_eq!(t[top.rows[5]].name, "top[2].vz");
        assert_eq!(element_name(top, 5), "top.v[2,3]");
    }
}

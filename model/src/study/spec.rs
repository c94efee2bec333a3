//! Reading a study file: the TOML schema of docs/studies.md, every value
//! checked and every error naming its key (and the line where it is).

use super::*;
use crate::config::{MAX_CONFIG_BYTES, PRESETS, read_text, toml_error};
use crate::error::Error;
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    isolator: String,
    force: Option<Vec<f64>>,
    frequencies: RawGrid,
    #[serde(default)]
    vary: Vec<RawVary>,
    #[serde(default)]
    metric: Vec<RawMetric>,
    #[serde(default)]
    constraint: Vec<RawConstraint>,
    run: RawRun,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    from: f64,
    to: f64,
    points: usize,
    log: Option<bool>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Numbers {
    One(f64),
    Many(Vec<f64>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVary {
    path: String,
    low: Option<Numbers>,
    high: Option<Numbers>,
    relative_sd: Option<Numbers>,
    sd: Option<Numbers>,
    points: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMetric {
    name: String,
    kind: String,
    band: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraint {
    metric: String,
    min: Option<f64>,
    max: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    method: String,
    samples: Option<usize>,
    seed: Option<u64>,
    minimise: Option<String>,
    budget: Option<usize>,
}

impl Study {
    /// Reads a study file; its `isolator`, if a path, is relative to the
    /// study's folder.
    pub fn from_file(path: &Path) -> Result<Study, Error> {
        let origin = path.display().to_string();
        let text = read_text(path, MAX_CONFIG_BYTES).map_err(|e| Error::field("", e).with_origin(&origin))?;
        Study::from_toml_str(&text, &origin, path.parent())
    }

    /// Reads a study's TOML; `origin` names it in errors, `base_dir`
    /// resolves the isolator's path.
    pub fn from_toml_str(text: &str, origin: &str, base_dir: Option<&Path>) -> Result<Study, Error> {
        let raw: RawStudy = toml::from_str(text).map_err(|e| toml_error(text, origin, &e))?;
        Study::from_raw(raw, text, origin, base_dir).map_err(|e| crate::config::attach_line(e, text, origin))
    }

    fn from_raw(raw: RawStudy, text: &str, origin: &str, base_dir: Option<&Path>) -> Result<Study, Error> {
        // the isolator: a preset's name, else a file
        let (isolator_text, isolator_origin, isolator_dir) = match PRESETS.iter().find(|(n, _)| *n == raw.isolator) {
            Some((name, t)) => (t.to_string(), name.to_string(), None),
            None => {
                let path = match base_dir {
                    Some(d) => d.join(&raw.isolator),
                    None => PathBuf::from(&raw.isolator),
                };
                let t = read_text(&path, MAX_CONFIG_BYTES).map_err(|e| {
                    let presets: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
                    Error::field(
                        "isolator",
                        format!(
                            "\"{}\" is no preset ({}) and {}: {e}",
                            raw.isolator,
                            presets.join(", "),
                            path.display()
                        ),
                    )
                })?;
                (t, path.display().to_string(), path.parent().map(Path::to_path_buf))
            }
        };
        let base = IsolatorConfig::from_toml_str(&isolator_text, &isolator_origin, isolator_dir.as_deref())?;
        let force = match &raw.force {
            None if base.excitation.amplitude.iter().all(|&x| x == 0.0) => {
                return Err(Error::field(
                    "force",
                    "the isolator's [excitation] amplitude is zero: give the study's force (no power flows, T_P is undefined)",
                ));
            }
            None => Vector6::from_fn(|k, _| C64::new(base.excitation.amplitude[k], 0.0)),
            Some(f) => {
                if f.len() != 6 {
                    return Err(Error::field(
                        "force",
                        format!("expected six components [Fx, Fy, Fz, Mx, My, Mz], got {}", f.len()),
                    ));
                }
                if let Some(k) = f.iter().position(|x| !x.is_finite()) {
                    return Err(Error::field(
                        format!("force[{k}]"),
                        format!("must be finite, got {}", f[k]),
                    ));
                }
                if f.iter().all(|&x| x == 0.0) {
                    return Err(Error::field("force", "is zero: no power flows, T_P is undefined"));
                }
                Vector6::from_fn(|k, _| C64::new(f[k], 0.0))
            }
        };
        let g = &raw.frequencies;
        let frequencies = crate::sweep::frequencies(g.from, g.to, g.points, g.log.unwrap_or(false)).map_err(|e| {
            let key = e.path.trim_start_matches("--");
            Error::field(format!("frequencies.{key}"), e.reason.replace("--", "frequencies."))
        })?;
        if frequencies.len() > 100_000 {
            return Err(Error::field(
                "frequencies.points",
                format!("{} points: a study takes at most 100000 per variant", frequencies.len()),
            ));
        }
        let doc: toml_edit::DocumentMut = isolator_text
            .parse()
            .map_err(|_| Error::field("isolator", "is not TOML"))?;
        let method = raw.run.method.as_str();
        if !["monte-carlo", "grid", "optimise"].contains(&method) {
            return Err(Error::field(
                "run.method",
                format!("\"{method}\" is none of monte-carlo, grid, optimise"),
            ));
        }
        let vary = raw
            .vary
            .iter()
            .enumerate()
            .map(|(n, v)| vary(n, v, &doc, method))
            .collect::<Result<Vec<_>, _>>()?;
        if vary.is_empty() {
            return Err(Error::field("vary", "a study needs at least one [[vary]]"));
        }
        for (n, v) in vary.iter().enumerate() {
            if let Some(m) = vary[..n].iter().position(|w| w.path == v.path) {
                return Err(Error::field(
                    format!("vary[{n}].path"),
                    format!("`{}` is varied already by vary[{m}]", v.path),
                ));
            }
        }
        let value_columns = super::value_columns(&vary);
        let mut names: Vec<&str> = Vec::new();
        let metrics = raw
            .metric
            .iter()
            .enumerate()
            .map(|(n, m)| {
                let at = |k: &str| format!("metric[{n}].{k}");
                if m.name.is_empty() || names.contains(&m.name.as_str()) {
                    return Err(Error::field(
                        at("name"),
                        format!("\"{}\" is empty or given twice: each metric needs its own name", m.name),
                    ));
                }
                if ["index", "feasible", "reason"].contains(&m.name.as_str()) || value_columns.contains(&m.name) {
                    return Err(Error::field(
                        at("name"),
                        format!(
                            "\"{}\" is a column of the variants' table already: choose another name",
                            m.name
                        ),
                    ));
                }
                if m.name
                    .chars()
                    .any(|c| c == ',' || c == '"' || c == '\'' || c.is_control())
                {
                    return Err(Error::field(
                        at("name"),
                        format!(
                            "{:?}: a column name without commas, quotes or control characters",
                            m.name
                        ),
                    ));
                }
                names.push(&m.name);
                let kind = MetricKind::ALL
                    .iter()
                    .find(|(_, k)| *k == m.kind)
                    .map(|(k, _)| *k)
                    .ok_or_else(|| {
                        let all: Vec<&str> = MetricKind::ALL.iter().map(|(_, n)| *n).collect();
                        Error::field(at("kind"), format!("\"{}\" is none of {}", m.kind, all.join(", ")))
                    })?;
                let (band, in_band) = match (&m.band, kind.in_band()) {
                    (None, false) => (None, Vec::new()),
                    (Some(_), false) => {
                        return Err(Error::field(at("band"), format!("a {} metric has no band", m.kind)));
                    }
                    (None, true) => (
                        Some([frequencies[0], frequencies[frequencies.len() - 1]]),
                        (0..frequencies.len()).collect(),
                    ),
                    (Some(b), true) => {
                        if b.len() != 2 || !(b[0].is_finite() && b[1].is_finite() && b[0] <= b[1]) {
                            return Err(Error::field(
                                at("band"),
                                format!("expected [low, high] in Hz with low ≤ high, got {b:?}"),
                            ));
                        }
                        let idx: Vec<usize> = (0..frequencies.len())
                            .filter(|&k| frequencies[k] >= b[0] && frequencies[k] <= b[1])
                            .collect();
                        if idx.is_empty() {
                            return Err(Error::field(
                                at("band"),
                                format!(
                                    "[{}, {}] Hz holds no frequency of the grid ({} to {} Hz, {} points)",
                                    b[0],
                                    b[1],
                                    g.from,
                                    g.to,
                                    frequencies.len()
                                ),
                            ));
                        }
                        (Some([b[0], b[1]]), idx)
                    }
                };
                Ok(Metric {
                    name: m.name.clone(),
                    kind,
                    band,
                    in_band,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        if metrics.is_empty() {
            return Err(Error::field("metric", "a study needs at least one [[metric]]"));
        }
        let metric_index = |path: String, name: &str| {
            metrics.iter().position(|m| m.name == name).ok_or_else(|| {
                let all: Vec<&str> = metrics.iter().map(|m| m.name.as_str()).collect();
                Error::field(
                    path,
                    format!("\"{name}\" is no metric of the study ({})", all.join(", ")),
                )
            })
        };
        let constraints = raw
            .constraint
            .iter()
            .enumerate()
            .map(|(n, c)| {
                let metric = metric_index(format!("constraint[{n}].metric"), &c.metric)?;
                for (k, v) in [("min", c.min), ("max", c.max)] {
                    if let Some(v) = v
                        && !v.is_finite()
                    {
                        return Err(Error::field(
                            format!("constraint[{n}].{k}"),
                            format!("must be finite, got {v}"),
                        ));
                    }
                }
                match (c.min, c.max) {
                    (None, None) => Err(Error::field(format!("constraint[{n}]"), "needs min, max or both")),
                    (Some(lo), Some(hi)) if lo > hi => Err(Error::field(
                        format!("constraint[{n}].min"),
                        format!("{lo} is above max = {hi}"),
                    )),
                    _ => Ok(Constraint {
                        metric,
                        min: c.min,
                        max: c.max,
                    }),
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        let minimise = raw
            .run
            .minimise
            .as_ref()
            .map(|m| metric_index("run.minimise".into(), m))
            .transpose()?;
        let method = match method {
            "monte-carlo" => {
                let samples = raw
                    .run
                    .samples
                    .ok_or_else(|| Error::field("run.samples", "monte-carlo needs the number of samples"))?;
                if samples == 0 || samples > MAX_VARIANTS {
                    return Err(Error::field(
                        "run.samples",
                        format!("must be 1 to {MAX_VARIANTS}, got {samples}"),
                    ));
                }
                Method::MonteCarlo {
                    samples,
                    seed: raw.run.seed.unwrap_or(1),
                }
            }
            "grid" => {
                for (key, given) in [("samples", raw.run.samples.is_some()), ("seed", raw.run.seed.is_some())] {
                    if given {
                        return Err(Error::field(
                            format!("run.{key}"),
                            "a grid has no samples or seed: its size is the product of the [[vary]] points",
                        ));
                    }
                }
                Method::Grid
            }
            "optimise" => {
                if minimise.is_none() {
                    return Err(Error::field("run.minimise", "optimise needs the metric to minimise"));
                }
                if raw.run.samples.is_some() {
                    return Err(Error::field(
                        "run.samples",
                        "optimise takes a budget of evaluations, not samples",
                    ));
                }
                let elements: usize = vary.iter().map(|v| v.base.len()).sum();
                let least = (12 * elements).max(50);
                let budget = raw.run.budget.unwrap_or(3000);
                if budget < least || budget > MAX_VARIANTS {
                    return Err(Error::field(
                        "run.budget",
                        format!(
                            "must be {least} to {MAX_VARIANTS} evaluations for {elements} varied values, got {budget}"
                        ),
                    ));
                }
                Method::Optimise {
                    budget,
                    seed: raw.run.seed.unwrap_or(1),
                }
            }
            _ => unreachable!("run.method is checked before the [[vary]] entries"),
        };
        if raw.run.budget.is_some() && !matches!(method, Method::Optimise { .. }) {
            return Err(Error::field("run.budget", "a budget is for method = \"optimise\""));
        }
        let study = Study {
            text: text.to_string(),
            origin: origin.to_string(),
            isolator_text,
            isolator_origin,
            isolator_dir,
            base,
            force,
            frequencies,
            vary,
            metrics,
            constraints,
            run: Run { method, minimise },
        };
        if study.run.method == Method::Grid {
            let mut total: usize = 1;
            for (n, &p) in study.grid_points().iter().enumerate() {
                total = total.checked_mul(p).filter(|&t| t <= MAX_VARIANTS).ok_or_else(|| {
                    Error::field(
                        "vary",
                        format!(
                            "the grid has more than {MAX_VARIANTS} points (at element {n}): fewer points per value"
                        ),
                    )
                })?;
            }
        }
        Ok(study)
    }
}

/// One `[[vary]]` entry against the base design's TOML.
fn vary(n: usize, v: &RawVary, doc: &toml_edit::DocumentMut, method: &str) -> Result<Vary, Error> {
    let at = |k: &str| format!("vary[{n}].{k}");
    if v.path == "excitation" || v.path.starts_with("excitation.") || v.path.starts_with("excitation[") {
        return Err(Error::field(
            at("path"),
            format!(
                "`{}`: the study's wrench is its `force` (the isolator's excitation is not varied)",
                v.path
            ),
        ));
    }
    let (base, scalar) = value_at(doc, &v.path).map_err(|reason| Error::field(at("path"), reason))?;
    let len = base.len();
    let numbers = |key: &str, x: &Option<Numbers>| -> Result<Option<Vec<f64>>, Error> {
        let Some(x) = x else { return Ok(None) };
        let xs = match x {
            // one number for an array applies to every element
            Numbers::One(a) => vec![*a; len],
            Numbers::Many(a) if !scalar && a.len() == len => a.clone(),
            Numbers::Many(a) => {
                return Err(Error::field(
                    at(key),
                    if scalar {
                        format!("`{}` is a single number: give one value, not {}", v.path, a.len())
                    } else {
                        format!("`{}` has {len} values: got {}", v.path, a.len())
                    },
                ));
            }
        };
        if let Some(k) = xs.iter().position(|x| !x.is_finite()) {
            return Err(Error::field(
                at(key),
                format!("must be finite, got {} (element {})", xs[k], k + 1),
            ));
        }
        Ok(Some(xs))
    };
    let low = numbers("low", &v.low)?;
    let high = numbers("high", &v.high)?;
    let rel = numbers("relative_sd", &v.relative_sd)?;
    let sd = numbers("sd", &v.sd)?;
    let spread = match (low, high, rel, sd) {
        (Some(low), Some(high), None, None) => {
            if let Some(k) = (0..len).find(|&k| low[k] > high[k]) {
                return Err(Error::field(
                    at("low"),
                    format!("element {}: low = {} is above high = {}", k + 1, low[k], high[k]),
                ));
            }
            Spread::Bounds { low, high }
        }
        (None, None, Some(rel), None) => {
            if let Some(k) = rel.iter().position(|&r| r < 0.0) {
                return Err(Error::field(
                    at("relative_sd"),
                    format!("must be ≥ 0, got {} (element {})", rel[k], k + 1),
                ));
            }
            Spread::Normal {
                sd: (0..len).map(|k| rel[k] * base[k].abs()).collect(),
            }
        }
        (None, None, None, Some(sd)) => {
            if let Some(k) = sd.iter().position(|&r| r < 0.0) {
                return Err(Error::field(
                    at("sd"),
                    format!("must be ≥ 0, got {} (element {})", sd[k], k + 1),
                ));
            }
            Spread::Normal { sd }
        }
        _ => {
            return Err(Error::field(
                format!("vary[{n}]"),
                "give either low and high (bounds), or relative_sd, or sd (normal about the base value)",
            ));
        }
    };
    match (method, &spread, v.points) {
        ("grid" | "optimise", Spread::Normal { .. }, _) => {
            return Err(Error::field(
                at(if v.sd.is_some() { "sd" } else { "relative_sd" }),
                format!("{method} needs low and high, not a standard deviation"),
            ));
        }
        ("grid", _, None) => return Err(Error::field(at("points"), "a grid needs the points per value")),
        ("grid", _, Some(0)) => return Err(Error::field(at("points"), "must be ≥ 1, got 0")),
        ("grid", _, Some(_)) => {}
        (_, _, Some(_)) => {
            return Err(Error::field(at("points"), "points are for method = \"grid\""));
        }
        _ => {}
    }
    Ok(Vary {
        path: v.path.clone(),
        base,
        scalar,
        spread,
        points: v.points,
    })
}

/// The number(s) at `path` of the isolator TOML: a number, or an array of
/// numbers; else why not, with the nearest path that holds numbers.
fn value_at(doc: &toml_edit::DocumentMut, path: &str) -> Result<(Vec<f64>, bool), String> {
    let number = |v: &toml_edit::Value| match v {
        toml_edit::Value::Float(f) => Some(*f.value()),
        toml_edit::Value::Integer(i) => Some(*i.value() as f64),
        _ => None,
    };
    let found = crate::edit::lookup(doc, path);
    let whole = |v: &toml_edit::Value| match v {
        toml_edit::Value::Integer(_) => true,
        toml_edit::Value::Array(a) => a.iter().all(|x| x.is_integer()) && !a.is_empty(),
        _ => false,
    };
    if let Some(v) = found
        && whole(v)
        && is_count(path)
    {
        return Err(format!(
            "`{path}` holds whole numbers (a count or an index), which a study does not vary"
        ));
    }
    match found {
        Some(toml_edit::Value::Array(a)) => {
            let xs: Option<Vec<f64>> = a.iter().map(number).collect();
            match xs {
                Some(xs) if !xs.is_empty() => Ok((xs, false)),
                _ => Err(format!(
                    "`{path}` is not an array of numbers (an array of arrays is varied one row at a time: `{path}[0]`)"
                )),
            }
        }
        Some(v) => match number(v) {
            Some(x) => Ok((vec![x], true)),
            None => Err(format!("`{path}` holds {v}, not a number")),
        },
        None => {
            let all = numeric_paths(doc);
            let nearest = all.iter().min_by_key(|p| distance(p, path));
            Err(match nearest {
                Some(p) => format!("the isolator has no number at `{path}`; the nearest path that has is `{p}`"),
                None => format!("the isolator has no number at `{path}`"),
            })
        }
    }
}

/// Whether `path` names a key the isolator reads as a whole number (a
/// count or an index): `foundation.modes`, `limbs.top_joint`.
fn is_count(path: &str) -> bool {
    let key = path.split('[').next().unwrap_or(path);
    matches!(key, "foundation.modes" | "limbs.top_joint")
}

/// Every path of `doc` that holds a number or an array of numbers (rows of
/// an array of arrays by index).
fn numeric_paths(doc: &toml_edit::DocumentMut) -> Vec<String> {
    fn walk(prefix: &str, t: &dyn toml_edit::TableLike, out: &mut Vec<String>) {
        for (k, item) in t.iter() {
            let p = if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            };
            match item {
                toml_edit::Item::Table(t) => walk(&p, t, out),
                toml_edit::Item::Value(toml_edit::Value::InlineTable(t)) => walk(&p, t, out),
                toml_edit::Item::Value(toml_edit::Value::Array(_)) if is_count(&p) => {}
                toml_edit::Item::Value(toml_edit::Value::Array(a)) => {
                    if a.iter().all(|v| v.is_float() || v.is_integer()) {
                        out.push(p);
                    } else {
                        for (i, v) in a.iter().enumerate() {
                            if v.as_array()
                                .is_some_and(|r| r.iter().all(|v| v.is_float() || v.is_integer()))
                            {
                                out.push(format!("{p}[{i}]"));
                            }
                        }
                    }
                }
                toml_edit::Item::Value(v) if (v.is_float() || v.is_integer()) && !is_count(&p) => out.push(p),
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    walk("", doc.as_table(), &mut out);
    out
}

/// Levenshtein distance, for the nearest valid path.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1).min(row[j] + 1).min(prev + usize::from(ca != cb));
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

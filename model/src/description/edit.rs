//! Changes to an isolator description by dotted paths of its TOML
//! (`limbs.stiffness`, `foundation.loss_factor`, `limbs.stiffness[2]`): the
//! text with the changed values, everything else (comments, layout, the
//! values not named) as it was. The edited text is then read like any
//! other ([`crate::config::IsolatorConfig::from_toml_str`]), so a change is
//! validated exactly as a file would be.

use crate::config::{IsolatorConfig, LimbConfig};
use crate::error::Error;
use toml_edit::{DocumentMut, Item, Table, Value};

/// One change: a dotted path and the value to write there, as TOML would
/// hold it; `None` removes the key (a table given as an inline table
/// replaces the table's contents).
pub type Change = (String, Option<Value>);

/// `text` with every change of `changes` applied in order. A path names a
/// key of a table (`limbs.damping`, created with its table if missing, so
/// that a description without `[excitation]` can be given one), optionally
/// followed by 0-based indices into an array value (`joints.bottom[2][0]`),
/// or a whole table (`foundation`, given as a table: its keys replace the
/// table's, so `{kind = "rigid"}` makes a plate rigid); errors name the
/// path and the reason (a key that is not a table, an index beyond the
/// array, a path that is not one, a key to remove that is not there).
pub fn edit(text: &str, changes: &[Change]) -> Result<String, Error> {
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| Error::field("", format!("not TOML: {}", e.message())))?;
    for (path, value) in changes {
        set(&mut doc, path, value.clone())?;
    }
    Ok(doc.to_string())
}

/// `config` with `changes` applied directly, when every change sets the
/// limbs' springs — `limbs.stiffness` or `limbs.damping` as an array of
/// six numbers, or one element of either by its 0-based index — and the
/// result passes [`IsolatorConfig::validate`]: the common variant of a
/// study, read without writing and parsing the text again. `None` for any
/// other change and for values the description refuses; the caller then
/// takes [`edit`], whose reading names the key and the reason. Where it
/// gives a description, it is the one [`edit`]'s text reads as (a test).
pub fn limb_springs(config: &IsolatorConfig, changes: &[Change]) -> Option<IsolatorConfig> {
    let number = |v: &Value| match v {
        Value::Float(f) => Some(*f.value()),
        Value::Integer(i) => Some(*i.value() as f64),
        _ => None,
    };
    let mut out = config.clone();
    for (path, value) in changes {
        let (keys, indices) = parse(path).ok()?;
        let field: fn(&mut LimbConfig) -> &mut f64 = match keys.as_slice() {
            ["limbs", "stiffness"] => |l: &mut LimbConfig| &mut l.stiffness,
            ["limbs", "damping"] => |l: &mut LimbConfig| &mut l.damping,
            _ => return None,
        };
        match (indices.as_slice(), value.as_ref()?) {
            ([], Value::Array(a)) if a.len() == 6 => {
                for (limb, v) in out.limbs.iter_mut().zip(a.iter()) {
                    *field(limb) = number(v)?;
                }
            }
            ([i], v) if *i < 6 => *field(&mut out.limbs[*i]) = number(v)?,
            _ => return None,
        }
    }
    out.validate().ok()?;
    Some(out)
}

/// The value at `path` of `doc` (keys, then 0-based indices, as for
/// [`edit`]), if there is one there.
pub fn lookup<'a>(doc: &'a DocumentMut, path: &str) -> Option<&'a Value> {
    let (keys, indices) = parse(path).ok()?;
    let mut table: &dyn toml_edit::TableLike = doc.as_table();
    let (last, inner) = keys.split_last()?;
    for key in inner {
        table = table.get(key)?.as_table_like()?;
    }
    let mut value = table.get(last)?.as_value()?;
    for &i in &indices {
        value = value.as_array()?.get(i)?;
    }
    Some(value)
}

/// A path's keys and the indices after the last one.
fn parse(path: &str) -> Result<(Vec<&str>, Vec<usize>), Error> {
    let bad = || {
        Error::field(
            path,
            "not a dotted path of the isolator TOML (keys separated by dots, then optional 0-based \
             indices: limbs.stiffness, limbs.stiffness[2], joints.bottom[0][2])",
        )
    };
    let (keys, rest) = match path.find('[') {
        Some(i) => (&path[..i], &path[i..]),
        None => (path, ""),
    };
    let keys: Vec<&str> = keys.split('.').collect();
    let key_ok = |k: &&str| !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !keys.iter().all(key_ok) {
        return Err(bad());
    }
    let mut indices = Vec::new();
    let mut rest = rest;
    while !rest.is_empty() {
        let close = rest.find(']').ok_or_else(bad)?;
        if !rest.starts_with('[') {
            return Err(bad());
        }
        indices.push(rest[1..close].trim().parse::<usize>().map_err(|_| bad())?);
        rest = &rest[close + 1..];
    }
    Ok((keys, indices))
}

fn set(doc: &mut DocumentMut, path: &str, value: Option<Value>) -> Result<(), Error> {
    let (keys, indices) = parse(path)?;
    let mut table: &mut dyn toml_edit::TableLike = doc.as_table_mut();
    for (n, key) in keys.iter().enumerate() {
        let prefix = keys[..=n].join(".");
        if n + 1 < keys.len() {
            if table.get(key).is_none() {
                table.insert(key, Item::Table(Table::new()));
            }
            table = table
                .get_mut(key)
                .and_then(Item::as_table_like_mut)
                .ok_or_else(|| Error::field(path, format!("`{prefix}` is a value, not a table")))?;
            continue;
        }
        if indices.is_empty() {
            let Some(value) = value else {
                return match table.remove(key) {
                    Some(_) => Ok(()),
                    None => Err(Error::field(path, format!("there is no `{prefix}` to remove"))),
                };
            };
            match (table.get_mut(key), value) {
                (Some(Item::Value(old)), value) => replace(old, value),
                (Some(Item::Table(t)), Value::InlineTable(new)) => {
                    t.clear();
                    for (k, v) in new.iter() {
                        t.insert(k, Item::Value(v.clone()));
                    }
                }
                (Some(_), _) => {
                    return Err(Error::field(
                        path,
                        format!("`{prefix}` is a table: name one of its keys, or give a whole table"),
                    ));
                }
                (None, value) => {
                    table.insert(key, Item::Value(value));
                }
            }
            return Ok(());
        }
        let Some(value) = value else {
            return Err(Error::field(
                path,
                "an element of an array cannot be removed; give the whole array",
            ));
        };
        let mut slot = match table.get_mut(key) {
            Some(Item::Value(v)) => v,
            Some(_) => return Err(Error::field(path, format!("`{prefix}` is a table, not an array"))),
            None => return Err(Error::field(path, format!("there is no `{prefix}` to index"))),
        };
        let mut here = prefix;
        for &i in &indices {
            let Value::Array(a) = slot else {
                return Err(Error::field(path, format!("`{here}` is not an array")));
            };
            let len = a.len();
            slot = a.get_mut(i).ok_or_else(|| {
                Error::field(
                    path,
                    format!("index {i} is beyond `{here}`, which has {len} entries (indices are 0-based)"),
                )
            })?;
            here = format!("{here}[{i}]");
        }
        replace(slot, value);
        return Ok(());
    }
    unreachable!("a parsed path has at least one key")
}

/// Writes `value` where `old` was, keeping the spaces and comment around it.
fn replace(old: &mut Value, mut value: Value) {
    *value.decor_mut() = old.decor().clone();
    *old = value;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{IsolatorConfig, PAPER_PRESET_TOML};

    fn floats(v: &[f64]) -> Value {
        Value::Array(v.iter().copied().collect())
    }

    /// A list, an element and a new table: each change reaches the value
    /// it names and no other, and comments stay.
    #[test]
    fn a_change_reaches_its_value_and_no_other() {
        let base = IsolatorConfig::paper();
        let text = edit(
            PAPER_PRESET_TOML,
            &[
                ("limbs.damping".into(), Some(floats(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]))),
                ("limbs.stiffness[2]".into(), Some(Value::from(1.5e6))),
                ("joints.bottom[0][0]".into(), Some(Value::from(-0.04))),
            ],
        )
        .unwrap();
        let c = IsolatorConfig::from_toml_str(&text, "edited", None).unwrap();
        let d: Vec<f64> = c.limbs.iter().map(|l| l.damping).collect();
        assert_eq!(d, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        for i in 0..6 {
            let k = if i == 2 { 1.5e6 } else { base.limbs[i].stiffness };
            assert_eq!(c.limbs[i].stiffness, k);
        }
        assert_eq!(c.bottom[0].x, -0.04);
        assert_eq!((c.bottom[0].y, c.bottom[0].z), (base.bottom[0].y, base.bottom[0].z));
        assert_eq!(
            (&c.source, c.top, &c.bottom[1..]),
            (&base.source, base.top, &base.bottom[1..])
        );
        let comments = |t: &str| t.lines().filter(|l| l.trim_start().starts_with('#')).count();
        assert_eq!(comments(&text), comments(PAPER_PRESET_TOML));
        // a missing table is created
        let t = edit(PAPER_PRESET_TOML, &[("limbs.mass".into(), Some(floats(&[0.1; 6])))]).unwrap();
        let c = IsolatorConfig::from_toml_str(&t, "edited", None).unwrap();
        assert!(c.limbs.iter().all(|l| l.mass == 0.1));
        // a key removed takes its default; a table given whole replaces the table
        let t = edit(PAPER_PRESET_TOML, &[("excitation.amplitude".into(), None)]).unwrap();
        let c = IsolatorConfig::from_toml_str(&t, "edited", None).unwrap();
        assert_eq!(c.excitation.amplitude, [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]);
        assert!(!t.contains("amplitude ="));
        let mut rigid = toml_edit::InlineTable::new();
        rigid.insert("kind", Value::from("rigid"));
        let t = edit(
            PAPER_PRESET_TOML,
            &[("foundation".into(), Some(Value::InlineTable(rigid)))],
        )
        .unwrap();
        let c = IsolatorConfig::from_toml_str(&t, "edited", None).unwrap();
        assert_eq!(c.foundation.kind, crate::config::FoundationKind::Rigid);
        assert_eq!(c.limbs, base.limbs);
    }

    /// Paths that cannot be written name themselves and say why.
    #[test]
    fn a_bad_path_is_named() {
        for (path, says) in [
            ("limbs.stiffness[6]", "beyond"),
            ("limbs.stiffness[1][0]", "not an array"),
            ("limbs", "is a table"),
            ("limbs.nothing", "no `limbs.nothing` to remove"),
            ("limbs.stiffness.x", "is a value"),
            ("limbs..stiffness", "not a dotted path"),
            ("limbs.stiffness[x]", "not a dotted path"),
            ("nothing[0]", "no `nothing`"),
        ] {
            let value = (path != "limbs.nothing").then(|| Value::from(1.0));
            let e = edit(PAPER_PRESET_TOML, &[(path.into(), value)]).unwrap_err();
            assert_eq!(e.path, path);
            assert!(e.reason.contains(says), "{path}: {e}");
        }
    }
}

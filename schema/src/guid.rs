//! The GUID: a hash of the variable table (names, references, types,
//! causalities, units, start values, descriptions), never random, so the
//! same inputs give the same FMU and any change of the interface or of the
//! defaults gives a new GUID.

use crate::variables::{ModelKind, Start, Variable};

/// FNV-1a, 64 bit, from a given offset basis.
fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    let mut h = basis;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The canonical text the GUID is computed from.
pub fn canonical(model_identifier: &str, table: &[Variable]) -> String {
    let mut s = format!("{model_identifier}\n{}\n", env!("CARGO_PKG_VERSION"));
    for v in table {
        let start = match v.start {
            Start::Real(x) => format!("{:e}", x),
            Start::Integer(i) => i.to_string(),
            Start::Boolean(b) => b.to_string(),
            Start::None => "-".into(),
        };
        s.push_str(&format!(
            "{}|{}|{:?}|{:?}|{:?}|{}|{}|{}\n",
            v.name,
            v.vr,
            v.kind,
            v.causality,
            v.variability,
            v.unit.unwrap_or(""),
            start,
            v.description
        ));
    }
    s
}

/// A 64-bit FNV-1a fingerprint of numbers, bit for bit (the modal data an
/// FMU carries in its resources enters its variable table, and so its
/// GUID, by this).
pub fn fingerprint(numbers: impl IntoIterator<Item = f64>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    for x in numbers {
        h = fnv1a(&x.to_bits().to_le_bytes(), h);
    }
    h
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from two FNV-1a hashes.
pub fn guid(model_identifier: &str, table: &[Variable]) -> String {
    let text = canonical(model_identifier, table);
    let a = fnv1a(text.as_bytes(), 0xcbf2_9ce4_8422_2325);
    let b = fnv1a(text.as_bytes(), 0x6c62_272e_07bb_0142);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// GUID of the FMU `kind` with this table.
pub fn guid_of(kind: ModelKind, table: &[Variable]) -> String {
    guid(kind.identifier(), table)
}

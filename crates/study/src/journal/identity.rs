//! The identity of a study's rows: the journal's header, the settings hash
//! of a study (FNV-1a of its canonical settings JSON) and the checksum of
//! one row.

use super::*;

/// The first line of a journal (format 2: rows with a settings hash and a
/// checksum).
pub const JOURNAL_HEADER: &str = "# dualctl journal 2: trial,controller,cost,load_mass,load_offset,friction_r,friction_l,max_torque,diverged,diverged_at,partial_cost,settings_hash,checksum";

/// The settings hash of a study: 64-bit FNV-1a of its settings JSON
/// (`montecarlo.json`'s text) in canonical form (keys sorted, no
/// whitespace, serde_json's shortest round-trip numbers), with the number
/// of trials left out (a trial's result does not depend on how many there
/// are). Text that is not JSON is hashed as it is.
#[must_use]
pub fn settings_hash(meta: &str) -> u64 {
    match serde_json::from_str::<Value>(meta) {
        Ok(mut v) => {
            if let Some(o) = v.as_object_mut() {
                o.remove("trials");
                if let Some(mc) = o
                    .get_mut("scenario")
                    .and_then(|s| s.get_mut("montecarlo"))
                    .and_then(Value::as_object_mut)
                {
                    mc.remove("trials");
                }
            }
            fnv1a64(canonical(&v).as_bytes())
        }
        Err(_) => fnv1a64(meta.trim().as_bytes()),
    }
}

/// `v` as compact JSON with the keys of every object sorted.
pub(super) fn canonical(v: &Value) -> String {
    match v {
        Value::Object(o) => {
            let mut keys: Vec<&String> = o.keys().collect();
            keys.sort();
            let inner: Vec<String> = keys
                .iter()
                .map(|k| format!("{}:{}", Value::String((*k).clone()), canonical(&o[*k])))
                .collect();
            format!("{{{}}}", inner.join(","))
        }
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(canonical).collect::<Vec<_>>().join(",")
        ),
        other => other.to_string(),
    }
}

/// The checksum of a journal row: FNV-1a 64 of `<hash>,<row>` (the settings
/// hash in 16 hex digits, then the row's CSV text).
pub(super) fn checksum(identity: &str, csv: &str) -> u64 {
    fnv1a64(format!("{identity},{csv}").as_bytes())
}

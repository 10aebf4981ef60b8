//! Writing and reading JSON sidecars with their wall-clock timings kept apart.
//!
//! A seeded training writes the same bytes every time, sidecars included; wall-clock
//! timings are the one thing that differs between identical runs, so [`write_sidecar`] moves
//! every timing field (see [`TIMING_KEYS`]) into `<name>.timing.json` beside the sidecar and
//! [`read_sidecar`] puts them back.
use serde::Serialize;
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

/// A sidecar that could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SidecarError {
    /// The value does not serialise to JSON (a map with non-string keys, say).
    #[error("{}: cannot be written as JSON: {reason}", path.display())]
    Serialize {
        /// The sidecar.
        path: PathBuf,
        /// The serialiser's message.
        reason: String,
    },
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The sidecar.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON.
    #[error("{}: not JSON: {reason}", path.display())]
    Json {
        /// The sidecar.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// The file (or its timings) could not be written atomically.
    #[error(transparent)]
    File(#[from] vtlift_files::FileError),
}

/// Field names that hold wall-clock timings (seconds), wherever they sit in a sidecar.
pub const TIMING_KEYS: [&str; 4] = ["wall_s", "wall_time_s", "mean_update_s", "elapsed_s"];

/// `dir/model.json` → `dir/model.timing.json`.
pub fn timing_path(sidecar: &Path) -> PathBuf {
    let stem = sidecar
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    sidecar.with_file_name(format!("{stem}.timing.json"))
}

/// Removes the timing fields from `v`, returning them as a tree of the same shape (objects
/// and arrays kept only where they hold a timing).
fn split(v: &mut Value) -> Option<Value> {
    match v {
        Value::Object(m) => {
            let mut out = Map::new();
            for k in TIMING_KEYS {
                if let Some(t) = m.remove(k) {
                    out.insert(k.to_string(), t);
                }
            }
            for (k, child) in m.iter_mut() {
                if let Some(t) = split(child) {
                    out.insert(k.clone(), t);
                }
            }
            (!out.is_empty()).then_some(Value::Object(out))
        }
        Value::Array(a) => {
            let parts: Vec<Value> = a
                .iter_mut()
                .map(|c| split(c).unwrap_or(Value::Null))
                .collect();
            parts
                .iter()
                .any(|p| !p.is_null())
                .then_some(Value::Array(parts))
        }
        _ => None,
    }
}

/// Puts a tree from [`split`] back into `v` (entries that no longer fit are dropped).
fn merge(v: &mut Value, t: Value) {
    match (v, t) {
        (Value::Object(m), Value::Object(tm)) => {
            for (k, tv) in tm {
                match m.get_mut(&k) {
                    Some(child) if !TIMING_KEYS.contains(&k.as_str()) => merge(child, tv),
                    _ if TIMING_KEYS.contains(&k.as_str()) => {
                        m.insert(k, tv);
                    }
                    _ => {}
                }
            }
        }
        (Value::Array(a), Value::Array(ta)) => {
            for (child, tv) in a.iter_mut().zip(ta) {
                merge(child, tv);
            }
        }
        _ => {}
    }
}

/// Writes `value` as pretty JSON to `path` without its timings, and the timings to
/// [`timing_path`]; both atomically, timings first (a sidecar marks a finished run).
pub fn write_sidecar(path: &Path, value: &impl Serialize) -> Result<(), SidecarError> {
    let mut v = serde_json::to_value(value).map_err(|e| SidecarError::Serialize {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let timing = split(&mut v).unwrap_or(Value::Object(Map::new()));
    let text = |v: &Value| serde_json::to_string_pretty(v).expect("JSON values serialise");
    vtlift_files::write_atomic(timing_path(path), text(&timing).as_bytes())?;
    Ok(vtlift_files::write_atomic(path, text(&v).as_bytes())?)
}

/// Reads a sidecar written by [`write_sidecar`] as a JSON value, timings merged back when
/// their file is present (a missing or unreadable timing file only loses the timings).
pub fn read_sidecar(path: &Path) -> Result<Value, SidecarError> {
    let text = std::fs::read_to_string(path).map_err(|source| SidecarError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut v: Value = serde_json::from_str(&text).map_err(|e| SidecarError::Json {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    if let Some(t) = std::fs::read_to_string(timing_path(path))
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
    {
        merge(&mut v, t);
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn timings_go_to_their_own_file_and_come_back() {
        let dir = std::env::temp_dir().join(format!("vtlift-sidecar-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let side = dir.join("model.json");
        let v = json!({"seed": 1, "wall_time_s": 3.5, "curve": [{"val": 1.0, "elapsed_s": 0.25}, {"val": 0.5, "elapsed_s": 0.5}], "iql": {"updates": 3, "wall_s": 9.0}});
        write_sidecar(&side, &v).unwrap();
        let plain: Value = serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
        assert_eq!(
            plain,
            json!({"seed": 1, "curve": [{"val": 1.0}, {"val": 0.5}], "iql": {"updates": 3}})
        );
        assert_eq!(read_sidecar(&side).unwrap(), v);
        std::fs::remove_file(timing_path(&side)).unwrap();
        assert_eq!(read_sidecar(&side).unwrap(), plain);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_or_corrupt_sidecar_is_an_error_naming_the_file() {
        let dir = std::env::temp_dir().join(format!("vtlift-sidecar-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("none.json");
        let e = read_sidecar(&missing).unwrap_err();
        assert!(matches!(e, SidecarError::Read { .. }), "{e:?}");
        assert!(e.to_string().contains("none.json"), "{e}");
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{ not json").unwrap();
        let e = read_sidecar(&bad).unwrap_err();
        assert!(matches!(e, SidecarError::Json { .. }), "{e:?}");
        assert!(e.to_string().contains("bad.json: not JSON"), "{e}");
        let keys = std::collections::BTreeMap::from([((1, 2), 3)]);
        let e = write_sidecar(&dir.join("k.json"), &keys).unwrap_err();
        assert!(matches!(e, SidecarError::Serialize { .. }), "{e:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

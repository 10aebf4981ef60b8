//! Residual banks: per-trajectory normal-force residual sequences and their file format.
//!
//! # File format (version 1)
//!
//! A UTF-8 JSON object:
//!
//! ```json
//! {
//!   "format": "vtlift-residual-bank",
//!   "version": 1,
//!   "synthetic": false,
//!   "provenance": "TacBench GelSight Mini / ATI Nano17, held-out ID, CNN seed 17",
//!   "license": "CC BY-NC 4.0",
//!   "units": "N",
//!   "trajectories": [
//!     { "id": "traj_0001", "frames": 3, "residuals": [0.012, -0.034, 0.051] }
//!   ]
//! }
//! ```
//!
//! * `format` must be `"vtlift-residual-bank"` and `version` must be `1`.
//! * `synthetic` (bool) says whether the residuals were generated rather than measured;
//!   `provenance` (non-empty string) says where they come from; `license` is optional.
//! * `units` must be `"N"`: every residual is a normal-force error in newtons,
//!   *prediction minus label*, one value per 20 Hz observation, in trajectory order.
//! * `trajectories` is a non-empty array; each entry has a non-empty, unique `id`, its
//!   length `frames` (≥ 1) and exactly `frames` finite `residuals`, each within
//!   ±[`MAX_RESIDUAL_N`] (100 N).
//! * A bank whose `provenance` begins `SYNTHETIC` (what the generator writes) must say
//!   `"synthetic": true`.
//! * Unknown fields are rejected (a misspelled field is an error, not a silent default).
//!
//! Trajectories shorter than [`BLOCK_LEN`] (93) frames are kept, as in the study's bank
//! (116 trajectories, of which 47 admit a 93-frame block), but are never sampled; a bank in
//! which *no* trajectory is long enough is rejected as too short.
//!
//! JSON has no NaN or infinity; files written by Python's `json.dump` may still contain
//! `NaN` / `Infinity` tokens, and the loader names the trajectory and residual index of
//! such a token. From Python:
//!
//! ```text
//! json.dump({"format": "vtlift-residual-bank", "version": 1, "synthetic": False,
//!            "provenance": "...", "units": "N",
//!            "trajectories": [{"id": k, "frames": len(r), "residuals": list(map(float, r))}
//!                             for k, r in residuals.items()]}, f, allow_nan=False)
//! ```
use super::BLOCK_LEN;
use crate::report::write_atomic;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::path::Path;

/// The `format` tag of a residual-bank file.
pub const FORMAT_TAG: &str = "vtlift-residual-bank";
/// The file-format version this code reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// Largest residual magnitude a bank may hold (N): far beyond any sensor error at the
/// study's forces (caps ≤ 20 N); a larger value is a unit or export mistake.
pub const MAX_RESIDUAL_N: f64 = 100.0;
/// Origin named in errors of banks built in memory.
const MEMORY: &str = "<memory>";

/// Errors of loading or validating a bank; every message names the file (or `<memory>`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BankError {
    /// The file could not be read or written.
    #[error("{origin}: {message}")]
    Io {
        /// File.
        origin: String,
        /// Problem.
        message: String,
    },
    /// Not a version-1 residual bank (syntax, tag, version, units, top-level fields).
    #[error("{origin}: not a valid residual bank: {message}")]
    Format {
        /// File.
        origin: String,
        /// Problem.
        message: String,
    },
    /// One trajectory is invalid.
    #[error("{origin}: trajectory `{id}` (entry #{index}): {message}")]
    Trajectory {
        /// File.
        origin: String,
        /// Position in `trajectories` (0-based).
        index: usize,
        /// Its id (`?` when it has none).
        id: String,
        /// Problem.
        message: String,
    },
    /// The bank as a whole is unusable (no trajectories, none long enough).
    #[error("{origin}: {message}")]
    Bank {
        /// File.
        origin: String,
        /// Problem.
        message: String,
    },
}

/// One trajectory's residuals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResidualTrajectory {
    /// Unique id within the bank.
    pub id: String,
    /// Normal-force residuals, prediction minus label (N), one per observation.
    pub residuals: Vec<f64>,
}

impl ResidualTrajectory {
    /// Number of 93-frame block starts it admits (`len − 92`, or 0 when shorter).
    pub fn n_starts(&self) -> usize {
        (self.residuals.len() + 1).saturating_sub(BLOCK_LEN)
    }
}

/// A validated residual bank.
#[derive(Clone, Debug, PartialEq)]
pub struct ResidualBank {
    synthetic: bool,
    provenance: String,
    license: Option<String>,
    trajectories: Vec<ResidualTrajectory>,
    eligible: Vec<usize>,
}

/// Size statistics of a bank (study: 116 trajectories, 9,003 frames, 47 eligible, 951
/// starts).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BankStats {
    /// Generated (true) or measured residuals.
    pub synthetic: bool,
    /// Where the residuals come from.
    pub provenance: String,
    /// Licence, if given.
    pub license: Option<String>,
    /// Number of trajectories.
    pub trajectories: usize,
    /// Total frames.
    pub frames: usize,
    /// Trajectories admitting a 93-frame block.
    pub eligible: usize,
    /// Possible block starts over the eligible trajectories.
    pub starts: usize,
    /// Mean residual (N).
    pub mean_n: f64,
    /// Residual standard deviation (N).
    pub std_n: f64,
    /// Smallest and largest residual (N).
    pub range_n: [f64; 2],
    /// [`ResidualBank::fingerprint`].
    pub fingerprint: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTrajectory {
    id: String,
    frames: usize,
    residuals: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileHeader {
    format: String,
    version: u32,
    synthetic: bool,
    provenance: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    license: Option<String>,
    units: String,
    trajectories: serde_json::Value,
}

impl ResidualBank {
    /// A validated bank from trajectories (see the module docs for the rules).
    pub fn new(
        synthetic: bool,
        provenance: impl Into<String>,
        license: Option<String>,
        trajectories: Vec<ResidualTrajectory>,
    ) -> Result<Self, BankError> {
        Self::validated(synthetic, provenance.into(), license, trajectories, MEMORY)
    }

    fn validated(
        synthetic: bool,
        provenance: String,
        license: Option<String>,
        trajectories: Vec<ResidualTrajectory>,
        origin: &str,
    ) -> Result<Self, BankError> {
        let bank_err = |message: String| BankError::Bank {
            origin: origin.into(),
            message,
        };
        if provenance.trim().is_empty() {
            return Err(BankError::Format {
                origin: origin.into(),
                message: "`provenance` is empty: say where the residuals come from".into(),
            });
        }
        if !synthetic && provenance.trim_start().starts_with("SYNTHETIC") {
            return Err(BankError::Format {
                origin: origin.into(),
                message: "`synthetic` is false but `provenance` says SYNTHETIC: a generated \
                          bank cannot be declared measured"
                    .into(),
            });
        }
        if trajectories.is_empty() {
            return Err(bank_err("the bank has no trajectories".into()));
        }
        let mut seen = HashSet::new();
        for (index, t) in trajectories.iter().enumerate() {
            let err = |message: String| BankError::Trajectory {
                origin: origin.into(),
                index,
                id: if t.id.is_empty() {
                    "?".into()
                } else {
                    t.id.clone()
                },
                message,
            };
            if t.id.trim().is_empty() {
                return Err(err("empty id".into()));
            }
            if !seen.insert(t.id.as_str()) {
                return Err(err("duplicate id (ids must be unique)".into()));
            }
            if t.residuals.is_empty() {
                return Err(err("no residuals (empty trajectory)".into()));
            }
            if let Some((k, v)) = t.residuals.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(err(format!(
                    "residual #{k} is {v}: residuals must be finite (N)"
                )));
            }
            if let Some((k, v)) = t
                .residuals
                .iter()
                .enumerate()
                .find(|(_, v)| v.abs() > MAX_RESIDUAL_N)
            {
                return Err(err(format!(
                    "residual #{k} is {v} N, beyond ±{MAX_RESIDUAL_N} N (a unit or export mistake?)"
                )));
            }
        }
        let eligible: Vec<usize> = (0..trajectories.len())
            .filter(|&i| trajectories[i].n_starts() > 0)
            .collect();
        if eligible.is_empty() {
            let longest = trajectories
                .iter()
                .map(|t| t.residuals.len())
                .max()
                .unwrap_or(0);
            return Err(bank_err(format!(
                "too short: no trajectory admits a {BLOCK_LEN}-frame block (observations 42..=134); the longest has {longest} frames"
            )));
        }
        Ok(ResidualBank {
            synthetic,
            provenance,
            license,
            trajectories,
            eligible,
        })
    }

    /// Loads and validates a bank file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, BankError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| BankError::Io {
            origin: origin.clone(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_json_str(&text, &origin)
    }

    /// Parses and validates a bank from JSON text; `origin` names it in errors.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Self, BankError> {
        let format_err = |message: String| BankError::Format {
            origin: origin.into(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| syntax_error(text, origin, &e))?;
        // Tag and version first, so a future version is reported as such, not as a shape error.
        match value.get("format").and_then(|v| v.as_str()) {
            Some(FORMAT_TAG) => {}
            Some(other) => {
                return Err(format_err(format!(
                    "`format` is `{other}`, expected `{FORMAT_TAG}`"
                )))
            }
            None => return Err(format_err(format!("missing `format: \"{FORMAT_TAG}\"`"))),
        }
        match value.get("version") {
            Some(v) if v.as_u64() == Some(FORMAT_VERSION as u64) => {}
            Some(v) => {
                return Err(format_err(format!(
                    "unsupported version {v} (this vtlift reads version {FORMAT_VERSION})"
                )))
            }
            None => return Err(format_err("missing `version`".into())),
        }
        let header: FileHeader =
            serde_json::from_value(value).map_err(|e| format_err(e.to_string()))?;
        if header.units != "N" {
            return Err(format_err(format!(
                "`units` is `{}`, expected `N` (residuals in newtons)",
                header.units
            )));
        }
        let entries = header
            .trajectories
            .as_array()
            .ok_or_else(|| format_err("`trajectories` must be an array".into()))?;
        let mut trajectories = Vec::with_capacity(entries.len());
        for (index, entry) in entries.iter().enumerate() {
            let id = entry
                .get("id")
                .and_then(|v| v.as_str())
                .unwrap_or("?")
                .to_string();
            let err = |message: String| BankError::Trajectory {
                origin: origin.into(),
                index,
                id: id.clone(),
                message,
            };
            let t: FileTrajectory =
                serde_json::from_value(entry.clone()).map_err(|e| err(e.to_string()))?;
            if t.frames != t.residuals.len() {
                return Err(err(format!(
                    "`frames` is {} but there are {} residuals",
                    t.frames,
                    t.residuals.len()
                )));
            }
            trajectories.push(ResidualTrajectory {
                id: t.id,
                residuals: t.residuals,
            });
        }
        Self::validated(
            header.synthetic,
            header.provenance,
            header.license,
            trajectories,
            origin,
        )
    }

    /// The bank as version-1 JSON (one trajectory per line).
    pub fn to_json(&self) -> String {
        let head = serde_json::json!({
            "format": FORMAT_TAG,
            "version": FORMAT_VERSION,
            "synthetic": self.synthetic,
            "provenance": self.provenance,
            "license": self.license,
            "units": "N",
        });
        let mut s = serde_json::to_string(&head).expect("header serialises");
        s.pop(); // the closing brace
        s.push_str(",\"trajectories\":[\n");
        for (i, t) in self.trajectories.iter().enumerate() {
            let entry = FileTrajectory {
                id: t.id.clone(),
                frames: t.residuals.len(),
                residuals: t.residuals.clone(),
            };
            s.push_str(&serde_json::to_string(&entry).expect("trajectories serialise"));
            s.push_str(if i + 1 < self.trajectories.len() {
                ",\n"
            } else {
                "\n"
            });
        }
        s.push_str("]}\n");
        s
    }

    /// Writes the bank atomically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), BankError> {
        let path = path.as_ref();
        write_atomic(path, self.to_json().as_bytes()).map_err(|e| BankError::Io {
            origin: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Whether the residuals were generated.
    pub fn synthetic(&self) -> bool {
        self.synthetic
    }

    /// Where the residuals come from.
    pub fn provenance(&self) -> &str {
        &self.provenance
    }

    /// Licence, if given.
    pub fn license(&self) -> Option<&str> {
        self.license.as_deref()
    }

    /// All trajectories, in file order.
    pub fn trajectories(&self) -> &[ResidualTrajectory] {
        &self.trajectories
    }

    /// Indices of the trajectories admitting a 93-frame block, ascending.
    pub fn eligible(&self) -> &[usize] {
        &self.eligible
    }

    /// Total frames.
    pub fn n_frames(&self) -> usize {
        self.trajectories.iter().map(|t| t.residuals.len()).sum()
    }

    /// Possible 93-frame block starts over all trajectories.
    pub fn n_starts(&self) -> usize {
        self.trajectories.iter().map(|t| t.n_starts()).sum()
    }

    /// FNV-1a hash (hex) of the synthetic flag, ids and residual bits: records of a stress
    /// run carry it, so a rerun with another bank cannot mix with them.
    pub fn fingerprint(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01B3);
            }
        };
        eat(&[self.synthetic as u8]);
        for t in &self.trajectories {
            eat(t.id.as_bytes());
            eat(&(t.residuals.len() as u64).to_le_bytes());
            for v in &t.residuals {
                eat(&v.to_le_bytes());
            }
        }
        format!("{h:016x}")
    }

    /// Size and distribution statistics.
    pub fn stats(&self) -> BankStats {
        let all = || self.trajectories.iter().flat_map(|t| t.residuals.iter());
        let n = self.n_frames() as f64;
        let mean = all().sum::<f64>() / n;
        let var = all().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        let range = all().fold([f64::INFINITY, f64::NEG_INFINITY], |r, &v| {
            [r[0].min(v), r[1].max(v)]
        });
        BankStats {
            synthetic: self.synthetic,
            provenance: self.provenance.clone(),
            license: self.license.clone(),
            trajectories: self.trajectories.len(),
            frames: self.n_frames(),
            eligible: self.eligible.len(),
            starts: self.n_starts(),
            mean_n: mean,
            std_n: var.sqrt(),
            range_n: range,
            fingerprint: self.fingerprint(),
        }
    }
}

/// A JSON syntax error, made specific for `NaN` / `Infinity` tokens (named by trajectory
/// and residual index).
fn syntax_error(text: &str, origin: &str, e: &serde_json::Error) -> BankError {
    let offset = byte_offset(text, e.line(), e.column());
    // serde_json reports the column of the offending token's first (or last read) byte.
    let lo = offset.saturating_sub(2);
    let near = &text.as_bytes()[lo..(offset + 10).min(text.len())];
    let near = String::from_utf8_lossy(near).to_ascii_lowercase();
    let token = ["nan", "infinity", "inf"]
        .into_iter()
        .find(|t| near.contains(t));
    let what = match token {
        Some(t) => format!("a non-finite value (`{t}`)"),
        None if e.to_string().contains("out of range") => {
            "a number outside the f64 range".to_string()
        }
        None => {
            return BankError::Format {
                origin: origin.into(),
                message: format!("invalid JSON: {e}"),
            }
        }
    };
    let before = &text[..offset.min(text.len())];
    let index = before.matches("\"id\"").count().saturating_sub(1);
    let id = before
        .rfind("\"id\"")
        .and_then(|p| {
            let rest = &text[p + 4..];
            let q0 = rest.find('"')? + 1;
            let q1 = rest[q0..].find('"')?;
            Some(rest[q0..q0 + q1].to_string())
        })
        .unwrap_or_else(|| "?".into());
    let frame = before
        .rfind('[')
        .map(|p| before[p..].matches(',').count())
        .unwrap_or(0);
    BankError::Trajectory {
        origin: origin.into(),
        index,
        id,
        message: format!(
            "residual #{frame} is {what} at line {}, column {}: residuals must be finite numbers (N)",
            e.line(),
            e.column()
        ),
    }
}

/// Byte offset of a 1-based (line, column) position, clamped to the text.
fn byte_offset(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
}

#[cfg(test)]
mod tests;

//! Episode recordings as MCAP files that open in Foxglove Studio, and their exact reader.
//!
//! [`write_mcap`] stores one [`Trajectory`] as JSON messages (schema encoding `jsonschema`,
//! every field documented with its unit), [`read_mcap`] gets the identical trajectory back
//! (every `f64` bit for bit, images byte for byte) and [`validate`] checks a file without keeping
//! its images, e.g. to tell whether an episode of an interrupted collection is complete.
//!
//! # Format (version [`FORMAT_VERSION`])
//!
//! Log and publish times are nanoseconds from the episode start: observation `i` at
//! `i · 50 ms`, action `t` at `t · 50 ms` (when it is applied), substep `j` of action `t` at
//! `t · 50 ms + (j + 1) · 2 ms` (when it ends). Messages are JSON objects; chunks are
//! uncompressed and indexed.
//!
//! | topic | schema | one message per | content |
//! | --- | --- | --- | --- |
//! | [`TOPIC_RGB`] | `foxglove.RawImage` | observation (rendered episodes only) | 64 × 64 `rgb8`, row 0 on top, base64 |
//! | [`TOPIC_TACTILE`] | `vtlift.Tactile` | observation | per finger normal, t1, t2 (N) |
//! | [`TOPIC_PROPRIO`] | `vtlift.Proprio` | observation | grip site (m), hand quaternion, finger q (m) |
//! | [`TOPIC_CUBE`] | `vtlift.Cube` | observation | box height, pose, velocity, support, contacts, flags |
//! | [`TOPIC_PHASE`] | `vtlift.Phase` | observation | index, phase, substep normal peak (N), reward, time (s) |
//! | [`TOPIC_ACTION`] | `vtlift.Action` | action | the 7 executed action dimensions |
//! | [`TOPIC_SUBSTEP`] | `vtlift.SubstepForces` | substep | tactile, support and actuator forces (N) |
//!
//! Two metadata records: [`METADATA_FORMAT`] (`format` = `vtlift-episode`, `version`) and
//! [`METADATA_EPISODE`] (`condition` as JSON, `method`, `backend`, `rendered`, and the expected
//! counts `observations`, `actions`, `substeps_per_action`).
//!
//! Files are written to `<name>.tmp` next to the target, synced and renamed, so a file under
//! the final name is always complete.
//!
//! JSON numbers are read back with a correctly rounded parser (Rust's `str::parse::<f64>`):
//! `serde_json` without its `float_roundtrip` feature may misround the last bit of a parsed
//! float, which would break the exact round trip.
use crate::condition::Condition;
use crate::episode::Trajectory;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod json;
mod read;
mod schema;
mod write;

/// Version of the recording layout written by this build and the only one it reads.
pub const FORMAT_VERSION: u32 = 1;
/// Value of the `format` key of the [`METADATA_FORMAT`] record.
pub const FORMAT_NAME: &str = "vtlift-episode";
/// Name of the metadata record holding `format` and `version`.
pub const METADATA_FORMAT: &str = "vtlift.format";
/// Name of the metadata record holding the condition, method and backend.
pub const METADATA_EPISODE: &str = "vtlift.episode";
/// Camera images (`foxglove.RawImage`).
pub const TOPIC_RGB: &str = "/camera/rgb";
/// Tactile reading per observation.
pub const TOPIC_TACTILE: &str = "/tactile";
/// Proprioception per observation.
pub const TOPIC_PROPRIO: &str = "/proprio";
/// Privileged box state per observation.
pub const TOPIC_CUBE: &str = "/cube";
/// Phase, reward and time per observation.
pub const TOPIC_PHASE: &str = "/phase";
/// Executed actions.
pub const TOPIC_ACTION: &str = "/action";
/// Per-substep forces.
pub const TOPIC_SUBSTEP: &str = "/substep/forces";
/// Every topic, in the order the writer creates them.
pub const TOPICS: [&str; 7] = [
    TOPIC_RGB,
    TOPIC_TACTILE,
    TOPIC_PROPRIO,
    TOPIC_CUBE,
    TOPIC_PHASE,
    TOPIC_ACTION,
    TOPIC_SUBSTEP,
];
/// Time between observations (ns): 50 ms.
pub const OBSERVATION_PERIOD_NS: u64 = 50_000_000;
/// Duration of one physics substep (ns): 2 ms.
pub const SUBSTEP_PERIOD_NS: u64 = 2_000_000;

pub use read::{content_sha256, read_mcap, validate};
pub use write::{write_mcap, write_mcap_into};

/// What went wrong writing or reading a recording; every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The file could not be opened, read, written, synced or renamed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic bytes.
    #[error("{path}: not an MCAP file ({detail})")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        detail: String,
    },
    /// The file starts like an MCAP file but ends early (no footer, or a record cut off).
    #[error("{path}: truncated MCAP file ({detail})")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where it ends.
        detail: String,
    },
    /// The MCAP structure is damaged (bad CRC, bad index, unparsable record).
    #[error("{path}: corrupt MCAP file: {detail}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The MCAP library's diagnosis.
        detail: String,
    },
    /// A channel the format requires is absent.
    #[error("{path}: missing channel `{topic}`")]
    MissingChannel {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
    },
    /// A metadata record the format requires is absent, or lacks a key.
    #[error("{path}: missing metadata `{name}`")]
    MissingMetadata {
        /// The file.
        path: PathBuf,
        /// Record name, or `record.key`.
        name: String,
    },
    /// The file is a recording of another format version (or not a vtlift recording).
    #[error("{path}: unsupported recording format {found} (this build reads {FORMAT_NAME} version {expected})")]
    FormatVersion {
        /// The file.
        path: PathBuf,
        /// The format and version found.
        found: String,
        /// [`FORMAT_VERSION`].
        expected: u32,
    },
    /// A metadata value does not parse.
    #[error("{path}: malformed metadata `{name}`: {detail}")]
    MalformedMetadata {
        /// The file.
        path: PathBuf,
        /// Record name and key.
        name: String,
        /// The parser's message.
        detail: String,
    },
    /// A message does not decode, or sits at a log time the format does not allow.
    #[error("{path}: malformed message on `{topic}` at log time {log_time_ns} ns: {detail}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// The channel's topic.
        topic: String,
        /// Log time of the message (ns).
        log_time_ns: u64,
        /// What is wrong.
        detail: String,
    },
    /// A channel holds the wrong number of messages (or an observation lacks one).
    #[error("{path}: wrong count on `{topic}`: expected {expected} messages, found {found}")]
    Count {
        /// The file.
        path: PathBuf,
        /// The channel's topic.
        topic: String,
        /// Messages the format requires.
        expected: usize,
        /// Messages present.
        found: usize,
    },
    /// The trajectory cannot be recorded (wrong shape, non-finite value).
    #[error("cannot record trajectory to {path}: {detail}")]
    InvalidTrajectory {
        /// The target file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// The MCAP writer failed.
    #[error("{path}: MCAP writer: {source}")]
    Write {
        /// The file being written (the `.tmp` file).
        path: PathBuf,
        /// The library's error.
        source: mcap::McapError,
    },
}

/// Result with [`RecordError`].
pub type Result<T, E = RecordError> = std::result::Result<T, E>;

/// What [`validate`] found in a complete, well-formed recording.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingSummary {
    /// The recording format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// The episode's condition; `condition.episode_id` identifies it.
    pub condition: Condition,
    /// Method name.
    pub method: String,
    /// Physics engine.
    pub backend: String,
    /// Whether the episode carries camera images.
    pub rendered: bool,
    /// What produced it (absent in recordings of versions before provenance).
    pub provenance: Option<crate::provenance::Provenance>,
    /// Observations (151 for the protocol).
    pub observations: usize,
    /// Actions (150).
    pub actions: usize,
    /// Substeps per action (25).
    pub substeps_per_action: usize,
    /// Messages per topic (every topic of [`TOPICS`] present in the file).
    pub channel_counts: BTreeMap<String, usize>,
    /// Log time of the last message minus that of the first (ns): 7.5 s for the protocol.
    pub duration_ns: u64,
    /// File size (bytes).
    pub file_bytes: u64,
}

impl RecordingSummary {
    /// The condition's episode id (e.g. `id_000`).
    pub fn episode_id(&self) -> &str {
        &self.condition.episode_id
    }
}

/// Path of the temporary file [`write_mcap`] writes before renaming: `<path>.tmp`.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Log time of observation `i` (ns).
pub fn observation_time_ns(i: usize) -> u64 {
    i as u64 * OBSERVATION_PERIOD_NS
}

/// Log time of substep `j` of action `t` (ns): when the substep ends.
pub fn substep_time_ns(t: usize, j: usize) -> u64 {
    t as u64 * OBSERVATION_PERIOD_NS + (j as u64 + 1) * SUBSTEP_PERIOD_NS
}

/// Observations of a protocol episode (151).
pub(crate) const OBSERVATIONS: usize = crate::protocol::HORIZON + 1;
/// Actions of a protocol episode (150).
pub(crate) const ACTIONS: usize = crate::protocol::HORIZON;
/// Substeps per action (25).
pub(crate) const SUBSTEPS: usize = crate::scene::SUBSTEPS;

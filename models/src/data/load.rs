//! Loading a directory of recordings.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::episode::{Episode, Split};
use super::{DataError, Result};

/// What [`Dataset::load_dir`] keeps.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Read only files whose name starts with one of these prefixes (e.g. `calibration_`);
    /// empty: every `*.mcap`. Cheap: applied before reading.
    pub name_prefixes: Vec<String>,
    /// Keep only episodes of these splits (after reading); empty: all.
    pub splits: Vec<Split>,
    /// Keep at most this many episodes per split, the first in file-name order (smoke
    /// presets); `None`: all. Applied after the split filter, before reading.
    pub max_per_split: Option<usize>,
    /// Worker threads (0: the current rayon pool).
    pub threads: usize,
}

/// Episodes in file-name order.
#[derive(Clone, Debug, Default)]
pub struct Dataset {
    /// The episodes.
    pub episodes: Vec<Episode>,
    /// The directory they were read from (empty for in-memory datasets).
    pub root: PathBuf,
}

/// The `*.mcap` files of `dir`, sorted by name (temporary `*.tmp` files are skipped).
pub fn list_recordings(dir: &Path) -> Result<Vec<PathBuf>> {
    let io = |source| DataError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "mcap") {
            out.push(path);
        }
    }
    out.sort();
    Ok(out)
}

fn read_one(path: &Path) -> Result<Episode> {
    let traj = vtlift_sim::record::read_mcap(path).map_err(|source| DataError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Episode::from_trajectory(&traj, &path.display().to_string())
}

/// The split a protocol file name implies (`train_0000.mcap` → train, `id_000.mcap` →
/// test), used only to cap episodes per split before reading; the episode's own
/// `condition.split` is authoritative.
fn split_from_name(path: &Path) -> Split {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    let head = stem.rsplit_once('_').map_or(&*stem, |(h, _)| h);
    match head {
        "train" => Split::Train,
        "val" => Split::Val,
        "calibration" => Split::Calibration,
        "id" | "geometry_ood" | "physics_ood" | "combined_ood" => Split::Test,
        other => Split::Other(other.to_string()),
    }
}

impl Dataset {
    /// An in-memory dataset.
    pub fn from_episodes(episodes: Vec<Episode>) -> Dataset {
        Dataset {
            episodes,
            root: PathBuf::new(),
        }
    }

    /// Reads the recordings of `dir` (see [`LoadOptions`]) in parallel. The first file, in
    /// name order, that cannot be read or used is the error.
    pub fn load_dir(dir: &Path, opts: &LoadOptions) -> Result<Dataset> {
        let mut paths = list_recordings(dir)?;
        if !opts.name_prefixes.is_empty() {
            paths.retain(|p| {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy())
                    .unwrap_or_default();
                opts.name_prefixes
                    .iter()
                    .any(|pre| name.starts_with(pre.as_str()))
            });
        }
        if let Some(max) = opts.max_per_split {
            let mut seen: std::collections::BTreeMap<Split, usize> = Default::default();
            paths.retain(|p| {
                let n = seen.entry(split_from_name(p)).or_default();
                *n += 1;
                *n <= max
            });
        }
        let mut ds = Self::load_files(&paths, opts.threads)?;
        ds.root = dir.to_path_buf();
        if !opts.splits.is_empty() {
            ds.episodes.retain(|e| opts.splits.contains(&e.split));
        }
        Ok(ds)
    }

    /// Reads the given recordings in parallel, keeping their order.
    pub fn load_files(paths: &[PathBuf], threads: usize) -> Result<Dataset> {
        let read = || -> Vec<Result<Episode>> { paths.par_iter().map(|p| read_one(p)).collect() };
        let results = if threads == 0 {
            read()
        } else {
            crate::pool(threads)?.install(read)
        };
        let episodes = results.into_iter().collect::<Result<Vec<_>>>()?;
        Ok(Dataset::from_episodes(episodes))
    }

    /// Indices of the episodes of `split`, in dataset order.
    pub fn indices(&self, split: Split) -> Vec<usize> {
        (0..self.episodes.len())
            .filter(|&i| self.episodes[i].split == split)
            .collect()
    }

    /// Number of episodes.
    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    /// Whether there are no episodes.
    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }

    /// Hash of the listed episodes (their content hashes in order), 16 hex digits.
    pub fn hash_of(&self, indices: &[usize]) -> String {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for &i in indices {
            for b in self.episodes[i].hash.to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01B3);
            }
        }
        format!("{h:016x}")
    }

    /// Episode ids of the listed episodes.
    pub fn ids(&self, indices: &[usize]) -> Vec<String> {
        indices
            .iter()
            .map(|&i| self.episodes[i].id.clone())
            .collect()
    }
}

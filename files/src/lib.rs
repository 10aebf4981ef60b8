//! vtlift's file infrastructure, one implementation each:
//! * [`write_atomic`]: a reader sees the old file or the new one, never a partial file;
//! * [`sha256_hex`] / [`sha256_file`] / [`Sha256`]: content hashes for provenance
//!   (checkpoints, conditions, physics parameters, recordings);
//! * [`check_output_dir`]: an output folder is creatable and writable, checked before any
//!   long work starts;
//! * [`resolve_inside`]: a path read from a sidecar stays inside its folder.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Errors of file operations, with the path and operation that failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// A file-system operation failed.
    #[error("{op} {}: {source}", path.display())]
    Io {
        /// What was being done (e.g. `"create directory"`, `"rename"`).
        op: &'static str,
        /// The path it was done to.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
}

/// Shorthand for file results.
pub type Result<T> = std::result::Result<T, FileError>;

fn io_err<'a>(op: &'static str, path: &'a Path) -> impl FnOnce(io::Error) -> FileError + 'a {
    move |source| FileError::Io {
        op,
        path: path.to_path_buf(),
        source,
    }
}

/// Distinguishes temporary files of concurrent writers in one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Write `bytes` to `path` atomically.
///
/// 1. Create the parent directories (`create_dir_all`).
/// 2. Write to a new temporary file `.<name>.tmp-<pid>-<counter>` in the **same directory**
///    (so the rename cannot cross file systems), opened with `create_new`.
/// 3. `fsync` the temporary file, then `rename` it over `path` (atomic on POSIX).
/// 4. `fsync` the directory so the rename itself is durable (best effort: a failure here
///    is ignored, the new file is already in place).
///
/// On any error before the rename, the temporary file is removed and an existing file at
/// `path` is left untouched. The new file gets default permissions, not the old file's.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<()> {
    let path = path.as_ref();
    let name = path.file_name().ok_or_else(|| FileError::Io {
        op: "write",
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&dir).map_err(io_err("create directory", &dir))?;

    let (tmp, mut file) = create_temp(&dir, &name.to_string_lossy())?;
    let written = file
        .write_all(bytes)
        .and_then(|_| file.sync_all())
        .map_err(io_err("write temporary file", &tmp));
    drop(file);
    let renamed = written.and_then(|_| fs::rename(&tmp, path).map_err(io_err("rename into", path)));
    if let Err(e) = renamed {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    if let Ok(d) = File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let mut h = Sha256::default();
    h.update(bytes);
    h.finish()
}

/// An SHA-256 fed in pieces (a digest over many parts without one buffer of them all).
#[derive(Default)]
pub struct Sha256(sha2::Sha256);

impl Sha256 {
    /// Feeds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        sha2::Digest::update(&mut self.0, bytes);
    }

    /// Feeds `bytes` preceded by their length (as 8 little-endian bytes), so that a sequence
    /// of parts cannot hash like another sequence with the same concatenation.
    pub fn part(&mut self, bytes: &[u8]) {
        self.update(&(bytes.len() as u64).to_le_bytes());
        self.update(bytes);
    }

    /// The lowercase hex digest.
    pub fn finish(self) -> String {
        let digest = sha2::Digest::finalize(self.0);
        let mut s = String::with_capacity(64);
        for b in digest {
            s.push_str(&format!("{b:02x}"));
        }
        s
    }
}

/// Lowercase hex SHA-256 of the file at `path`.
pub fn sha256_file(path: impl AsRef<Path>) -> Result<String> {
    let path = path.as_ref();
    let bytes = fs::read(path).map_err(io_err("read", path))?;
    Ok(sha256_hex(&bytes))
}

/// Checks that `dir` can hold a run's output: it is (or can be created as) a directory and a
/// file can be written in it. Creates it; call before any long work so a bad `--out` fails
/// in milliseconds, not after hours.
pub fn check_output_dir(dir: impl AsRef<Path>) -> Result<()> {
    let dir = dir.as_ref();
    if dir.exists() && !dir.is_dir() {
        return Err(FileError::Io {
            op: "check output directory",
            path: dir.to_path_buf(),
            source: io::Error::new(
                io::ErrorKind::AlreadyExists,
                "it is a file, not a directory",
            ),
        });
    }
    fs::create_dir_all(dir).map_err(io_err("create directory", dir))?;
    let (tmp, file) = create_temp(dir, "write-check")?;
    drop(file);
    fs::remove_file(&tmp).map_err(io_err("remove", &tmp))?;
    Ok(())
}

/// [`check_output_dir`] for the folder of a single output file `path`, which must not be a
/// directory itself.
pub fn check_output_file(path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    if path.is_dir() {
        return Err(FileError::Io {
            op: "check output file",
            path: path.to_path_buf(),
            source: io::Error::new(
                io::ErrorKind::AlreadyExists,
                "it is a directory, not a file",
            ),
        });
    }
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => check_output_dir(d),
        _ => check_output_dir("."),
    }
}

/// `rel` (a path read from a file inside `dir`) joined onto `dir`, refused unless it is a
/// plain relative path that stays inside `dir` (no root, no `..`, no drive prefix).
pub fn resolve_inside(dir: impl AsRef<Path>, rel: &str) -> Result<PathBuf> {
    use std::path::Component;
    let dir = dir.as_ref();
    let p = Path::new(rel);
    let plain = !rel.is_empty()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if !plain {
        return Err(FileError::Io {
            op: "resolve",
            path: dir.join(rel),
            source: io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("`{rel}` must be a relative path inside {}", dir.display()),
            ),
        });
    }
    Ok(dir.join(p))
}

fn create_temp(dir: &Path, name: &str) -> Result<(PathBuf, File)> {
    let pid = std::process::id();
    loop {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.tmp-{pid}-{n}"));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            // A stale file from an earlier process with the same pid: try the next name.
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(io_err("create temporary file", &tmp)(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh scratch directory per test (removed at the end of each test).
    fn scratch(test: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vtlift-files-{}-{test}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect()
    }

    #[test]
    fn writes_overwrites_and_creates_parents() {
        let d = scratch("write");
        let p = d.join("a/b/table.csv");
        write_atomic(&p, b"old").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"old");
        write_atomic(&p, b"new contents").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"new contents");
        assert!(leftovers(p.parent().unwrap()).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn parent_that_is_a_file_fails_and_leaves_it_untouched() {
        let d = scratch("parent-file");
        let existing = d.join("out.csv");
        fs::write(&existing, b"keep me").unwrap();
        let err = write_atomic(existing.join("inner.svg"), b"x").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("create directory") && msg.contains("out.csv"),
            "{msg}"
        );
        assert_eq!(fs::read(&existing).unwrap(), b"keep me");
        assert!(leftovers(&d).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn failed_rename_removes_the_temporary_file() {
        // The target is a non-empty directory: rename fails after the data was written.
        let d = scratch("rename");
        let target = d.join("plot.svg");
        fs::create_dir_all(&target).unwrap();
        fs::write(target.join("inside"), b"still here").unwrap();
        let err = write_atomic(&target, b"<svg/>").unwrap_err();
        assert!(err.to_string().contains("rename into"), "{err}");
        assert_eq!(fs::read(target.join("inside")).unwrap(), b"still here");
        assert!(leftovers(&d).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn paths_without_a_file_name_are_rejected() {
        assert!(write_atomic("/", b"x").is_err());
        assert!(write_atomic("", b"x").is_err());
    }

    #[test]
    fn sha256_matches_the_standard_vectors() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn output_dirs_that_are_files_are_refused() {
        let d = scratch("outdir");
        check_output_dir(d.join("new/nested")).unwrap();
        assert!(d.join("new/nested").is_dir());
        let f = d.join("a-file");
        fs::write(&f, b"x").unwrap();
        let e = check_output_dir(&f).unwrap_err().to_string();
        assert!(e.contains("a-file") && e.contains("not a directory"), "{e}");
        assert!(check_output_dir(f.join("below")).is_err());
        assert!(leftovers(&d.join("new/nested")).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn sidecar_paths_stay_inside_their_folder() {
        let d = Path::new("/models/wm-vt-s0");
        assert_eq!(
            resolve_inside(d, "model.safetensors").unwrap(),
            d.join("model.safetensors")
        );
        assert_eq!(resolve_inside(d, "sub/x.bin").unwrap(), d.join("sub/x.bin"));
        for bad in ["../../../etc/passwd", "/etc/passwd", "a/../../b", ""] {
            let e = resolve_inside(d, bad).unwrap_err().to_string();
            assert!(e.contains("relative path inside"), "{bad}: {e}");
        }
    }
}

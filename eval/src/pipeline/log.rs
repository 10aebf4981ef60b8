//! `stages.json`: what ran, for how long, and the hash of every file each stage produced,
//! so a rerun reuses exactly what is unchanged.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use vtlift_sim::provenance::FileHash;

use super::{BoxError, PipelineError, Stage};
use crate::progress::Progress;
use crate::report::write_atomic;

/// One stage's entry in `stages.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StageLog {
    /// The stage's name (`collect`, `world models`, `evaluate 34 policies`, …).
    pub name: String,
    /// Wall time of the run that finished the stage, seconds.
    pub wall_s: f64,
    /// Units (models, episodes) the stage produced in that run.
    pub produced: usize,
    /// Units it found finished and reused.
    pub reused: usize,
    /// Whether every unit is done (a killed run leaves the units it finished logged).
    #[serde(default)]
    pub complete: bool,
    /// SHA-256 over the logged outputs (path and hash) of the stages it read.
    #[serde(default)]
    pub inputs_sha256: String,
    /// The stages it read, in the order they enter `inputs_sha256` (absent in a log
    /// written before [`HASHES`] 2, until the stage is next reached).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Every file it produced or reused, relative to the run folder, with its SHA-256 — for
    /// a recording, of its content ([`vtlift_sim::record::content_sha256`]: the program that
    /// wrote it left out, so a run carried to another build reuses what that build records
    /// alike).
    #[serde(default)]
    pub outputs: Vec<FileHash>,
}

/// How `stages.json` hashes files: 1 — every file by its bytes; 2 — recordings by their
/// content ([`vtlift_sim::record::content_sha256`]), everything else by its bytes.
pub const HASHES: u32 = 2;

/// The hash scheme of a log that names none: the first.
fn first_hashes() -> u32 {
    1
}

/// Whether `path` names a recording (logged by its content).
fn is_recording(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "mcap")
}

/// The logged hash of the file `path`: a recording's content hash, else its bytes' SHA-256.
pub(crate) fn logged_hash(path: &Path) -> Result<String, PipelineError> {
    if is_recording(path) {
        Ok(vtlift_sim::record::content_sha256(path)?)
    } else {
        Ok(vtlift_files::sha256_file(path)?)
    }
}

/// The whole `stages.json`.
#[derive(Serialize, Deserialize)]
pub struct StagesFile {
    /// The preset that made the folder.
    pub preset: String,
    /// Its hash scheme ([`HASHES`]).
    #[serde(default = "first_hashes")]
    pub hashes: u32,
    /// Recordings whose logged hash was converted from scheme 1 (path → the file hash they
    /// were logged with), verified against the file at the conversion: a stage log not yet
    /// reached since then still holds an inputs digest over these. Emptied once every stage
    /// log names its inputs.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub converted: BTreeMap<String, String>,
    /// Its stages in the order they first ran.
    pub stages: Vec<StageLog>,
    /// Every full run on the folder, in order (stage-only runs are not logged).
    #[serde(default)]
    pub sittings: Vec<Sitting>,
}

/// One run of the pipeline on a folder: when, what program on which machine, and which
/// stages it finished. A long preset takes several.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Sitting {
    /// Start, UTC (`YYYY-MM-DDTHH:MM:SSZ`).
    pub started_utc: String,
    /// The program (`vtlift <version> (git <commit>)`).
    pub program: String,
    /// The machine.
    pub machine: vtlift_models::Machine,
    /// Worker threads asked for (0: all cores).
    pub threads: usize,
    /// Wall time until its last write of the log (s); for a sitting that was stopped inside
    /// a unit of work, until its last heartbeat (see [`Self::stopped`]).
    pub wall_s: f64,
    /// The stages it ran to completion (reused ones are not listed).
    pub finished: Vec<String>,
    /// It ended without its last write of the log (killed, machine gone): its wall time is
    /// that of its last heartbeat (`sitting.alive`, rewritten every minute while it ran),
    /// adopted by the next sitting.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stopped: bool,
}

impl StagesFile {
    /// The empty log of a new folder made by `preset`.
    pub fn new(preset: &str) -> Self {
        StagesFile {
            preset: preset.into(),
            hashes: HASHES,
            converted: BTreeMap::new(),
            stages: Vec::new(),
            sittings: Vec::new(),
        }
    }

    /// Brings a log of an older hash scheme to [`HASHES`]: each logged recording in `out`
    /// whose bytes still hash as logged is logged by its content hash instead (one that
    /// does not keeps its old hash, so it counts as changed). The inputs digests follow
    /// when each stage is next reached.
    pub fn upgrade(&mut self, out: &Path) -> Result<(), PipelineError> {
        if self.hashes >= HASHES {
            return Ok(());
        }
        for log in &mut self.stages {
            for f in &mut log.outputs {
                let path = out.join(&f.path);
                if !is_recording(&path)
                    || vtlift_files::sha256_file(&path).ok().as_ref() != Some(&f.sha256)
                {
                    continue;
                }
                let content = logged_hash(&path)?;
                self.converted
                    .insert(f.path.clone(), std::mem::replace(&mut f.sha256, content));
            }
        }
        self.hashes = HASHES;
        Ok(())
    }
}

impl Sitting {
    /// A sitting starting now.
    pub fn now(threads: usize) -> Self {
        Sitting {
            started_utc: utc_now(),
            program: vtlift_sim::provenance::program(),
            machine: vtlift_models::machine(),
            threads,
            wall_s: 0.0,
            finished: Vec::new(),
            stopped: false,
        }
    }
}

/// The heartbeat file of a running sitting, in the run folder.
pub(crate) const HEARTBEAT_FILE: &str = "sitting.alive";
/// How often the heartbeat is rewritten.
const HEARTBEAT_PERIOD: std::time::Duration = std::time::Duration::from_secs(60);

/// What the heartbeat file holds: which sitting, and how long it had run.
#[derive(Debug, Serialize, Deserialize)]
struct Heartbeat {
    started_utc: String,
    wall_s: f64,
}

/// Rewrites the heartbeat of the sitting that started at `started_utc` (at `t0`) every
/// minute until dropped; dropping it (the sitting ended and logged its own time) removes
/// the file. The stage log's wall time is written only when a unit of work finishes, so a
/// sitting stopped inside a long one (an hour of IQL) would otherwise be logged short.
pub(crate) struct HeartbeatGuard {
    path: PathBuf,
    stop: std::sync::Arc<(std::sync::Mutex<bool>, std::sync::Condvar)>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl HeartbeatGuard {
    pub fn start(out: &Path, started_utc: String, t0: Instant) -> Self {
        let path = out.join(HEARTBEAT_FILE);
        let stop = std::sync::Arc::new((std::sync::Mutex::new(false), std::sync::Condvar::new()));
        let (p, st) = (path.clone(), stop.clone());
        let thread = std::thread::spawn(move || loop {
            let beat = Heartbeat {
                started_utc: started_utc.clone(),
                wall_s: t0.elapsed().as_secs_f64(),
            };
            let text = serde_json::to_string(&beat).expect("a heartbeat serialises");
            // A lost beat only makes a stopped sitting's time a minute shorter.
            let _ = write_atomic(&p, text.as_bytes());
            let (lock, cv) = &*st;
            let stopped = lock.lock().unwrap_or_else(|e| e.into_inner());
            let (stopped, _) = cv
                .wait_timeout_while(stopped, HEARTBEAT_PERIOD, |s| !*s)
                .unwrap_or_else(|e| e.into_inner());
            if *stopped {
                return;
            }
        });
        HeartbeatGuard {
            path,
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for HeartbeatGuard {
    fn drop(&mut self) {
        let (lock, cv) = &*self.stop;
        *lock.lock().unwrap_or_else(|e| e.into_inner()) = true;
        cv.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        let _ = std::fs::remove_file(&self.path);
    }
}

impl StagesFile {
    /// Gives the last sitting the wall time of its heartbeat in `out` when the heartbeat is
    /// that sitting's and longer than what it logged (it was stopped inside a unit of work).
    pub fn adopt_heartbeat(&mut self, out: &Path) {
        let Some(beat) = std::fs::read_to_string(out.join(HEARTBEAT_FILE))
            .ok()
            .and_then(|t| serde_json::from_str::<Heartbeat>(&t).ok())
        else {
            return;
        };
        if let Some(last) = self.sittings.last_mut() {
            if last.started_utc == beat.started_utc && beat.wall_s > last.wall_s {
                last.wall_s = beat.wall_s;
                last.stopped = true;
            }
        }
    }
}

/// The current time, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
fn utc_now() -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, secs) = (t.div_euclid(86_400), t.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// A run folder and its stage log.
pub(crate) struct RunDir {
    pub out: PathBuf,
    pub threads: usize,
    pub progress: Progress,
    pub stages: StagesFile,
    /// `--stage`: run only this stage, without the stage log.
    pub only: Option<Stage>,
    /// `--shard`: only these units of it.
    pub shard: Option<crate::runner::Shard>,
    /// When this run started (its [`Sitting`]'s wall time).
    pub started: Instant,
}

/// What a stage body returns: units (produced, reused).
pub(crate) type Counts = (usize, usize);

impl RunDir {
    /// Whether unit `k` of the running stage is this run's.
    pub fn owns(&self, k: usize) -> bool {
        crate::runner::owns(self.shard, k)
    }

    /// Where a finished unit's file hashes are kept apart from `stages.json`, so shards
    /// running at once never write the same file.
    fn marker(&self, dir: &Path) -> PathBuf {
        self.out
            .join("units")
            .join(format!("{}.json", self.rel(dir)))
    }

    pub fn data(&self) -> PathBuf {
        self.out.join("data")
    }

    pub fn models(&self) -> PathBuf {
        self.out.join("models")
    }

    fn rel(&self, p: &Path) -> String {
        p.strip_prefix(&self.out)
            .unwrap_or(p)
            .to_string_lossy()
            .replace('\\', "/")
    }

    fn log(&self, name: &str) -> Option<&StageLog> {
        self.stages.stages.iter().find(|s| s.name == name)
    }

    /// SHA-256 over the logged outputs of the stages `names` (each finished by now).
    fn inputs_digest(&self, names: &[&str]) -> String {
        self.digest_with(names, |f| &f.sha256)
    }

    /// [`RunDir::inputs_digest`] as a log of hash scheme 1 computed it (converted
    /// recordings by their old file hashes).
    fn first_scheme_digest(&self, names: &[&str]) -> String {
        let converted = &self.stages.converted;
        self.digest_with(names, |f| converted.get(&f.path).unwrap_or(&f.sha256))
    }

    fn digest_with<'a>(
        &'a self,
        names: &[&str],
        hash: impl Fn(&'a FileHash) -> &'a String,
    ) -> String {
        let mut text = String::new();
        for n in names {
            for f in self.log(n).map(|l| l.outputs.as_slice()).unwrap_or(&[]) {
                text += &format!("{n}\t{}\t{}\n", f.path, hash(f));
            }
        }
        vtlift_files::sha256_hex(text.as_bytes())
    }

    /// A stage log from before hash scheme 2 meets its inputs again: if its digest is the
    /// one scheme 1 gives for them, it is the same inputs, now digested by scheme 2. Either
    /// way the log names its inputs from now on.
    fn name_inputs(&mut self, name: &str, inputs: &[&str], digest: &str) {
        let Some(i) = self.stages.stages.iter().position(|s| s.name == name) else {
            return;
        };
        if self.stages.stages[i].inputs.is_some() {
            return;
        }
        let same = self.stages.stages[i].inputs_sha256 == self.first_scheme_digest(inputs);
        let log = &mut self.stages.stages[i];
        if same {
            log.inputs_sha256 = digest.to_string();
        }
        log.inputs = Some(owned(inputs));
        if self.stages.stages.iter().all(|s| s.inputs.is_some()) {
            self.stages.converted.clear();
        }
    }

    /// Why the logged outputs `files` no longer hold (`None`: all present with their hashes).
    fn changed(&self, files: &[FileHash]) -> Option<String> {
        for f in files {
            let p = self.out.join(&f.path);
            if !p.is_file() {
                return Some(format!("{} is missing", f.path));
            }
            match logged_hash(&p) {
                Err(e) => return Some(format!("{} is unreadable ({e})", f.path)),
                Ok(h) if h != f.sha256 => return Some(format!("{} has changed", f.path)),
                Ok(_) => {}
            }
        }
        None
    }

    pub fn save(&mut self) -> Result<(), PipelineError> {
        if let (None, Some(s)) = (self.only, self.stages.sittings.last_mut()) {
            s.wall_s = self.started.elapsed().as_secs_f64();
        }
        let path = self.out.join("stages.json");
        let text = serde_json::to_string_pretty(&self.stages).expect("the stage log serialises");
        write_atomic(&path, text.as_bytes())?;
        Ok(())
    }

    fn current(&mut self, name: &str) -> &mut StageLog {
        self.stages
            .stages
            .iter_mut()
            .find(|s| s.name == name)
            .expect("stage begun")
    }

    /// The verified file hashes of the finished unit directory `dir` of stage `name`, and
    /// whether they came from the stage log (else from the unit's marker, written by a
    /// sharded run): its files must be exactly the recorded ones, with their hashes (a
    /// missing, changed or never-recorded file means it is trained again).
    fn finished(&self, name: &str, dir: &Path) -> Option<(Vec<FileHash>, bool)> {
        let prefix = format!("{}/", self.rel(dir));
        let (recorded, in_log): (Vec<FileHash>, bool) = match self.log(name) {
            Some(log) if log.outputs.iter().any(|f| f.path.starts_with(&prefix)) => (
                log.outputs
                    .iter()
                    .filter(|f| f.path.starts_with(&prefix))
                    .cloned()
                    .collect(),
                true,
            ),
            _ => (
                std::fs::read_to_string(self.marker(dir))
                    .ok()
                    .and_then(|t| serde_json::from_str(&t).ok())
                    .unwrap_or_default(),
                false,
            ),
        };
        (!recorded.is_empty()
            && self.changed(&recorded).is_none()
            && unit_files(dir).len() == recorded.len())
        .then_some((recorded, in_log))
    }

    /// Whether the unit directory `dir` of stage `name` is finished ([`RunDir::finished`]); a
    /// unit found through its marker enters the stage log with the hashes just verified.
    pub fn unit_done(&mut self, name: &str, dir: &Path) -> Result<bool, PipelineError> {
        match self.finished(name, dir) {
            None => Ok(false),
            Some((hashes, in_log)) => {
                if !in_log {
                    self.record(name, dir, hashes)?;
                }
                Ok(true)
            }
        }
    }

    /// Puts a unit's file hashes into the stage log (not in a stage-only run).
    fn record(
        &mut self,
        name: &str,
        dir: &Path,
        hashes: Vec<FileHash>,
    ) -> Result<(), PipelineError> {
        if self.only.is_some() {
            return Ok(());
        }
        let prefix = format!("{}/", self.rel(dir));
        let log = self.current(name);
        log.outputs.retain(|f| !f.path.starts_with(&prefix));
        log.outputs.extend(hashes);
        log.outputs.sort();
        self.save()
    }

    /// The logged form of the file `f`: its path relative to the run folder and its hash.
    fn hash(&self, f: &Path) -> Result<FileHash, PipelineError> {
        Ok(FileHash {
            path: self.rel(f),
            sha256: logged_hash(f)?,
        })
    }

    /// Records the files of the just-finished unit directory `dir` of stage `name`: its
    /// marker, and the stage log.
    pub fn unit_finished(&mut self, name: &str, dir: &Path) -> Result<(), PipelineError> {
        let hashes = unit_files(dir)
            .iter()
            .map(|f| self.hash(f))
            .collect::<Result<Vec<_>, _>>()?;
        let text = serde_json::to_string_pretty(&hashes).expect("hashes serialise");
        write_atomic(self.marker(dir), text.as_bytes())?;
        self.record(name, dir, hashes)
    }

    /// Runs stage `name` unless it is logged complete with the same inputs (the outputs of
    /// the stages `inputs`) and every output it logged is on disk with its hash. `body`
    /// logs its units ([`RunDir::unit_finished`]); `outputs(OUT)` lists further files to log
    /// when it returns.
    pub fn stage(
        &mut self,
        name: &str,
        inputs: &[&str],
        outputs: impl Fn(&Path) -> Vec<PathBuf>,
        body: impl FnOnce(&mut RunDir) -> Result<Counts, BoxError>,
    ) -> Result<(), PipelineError> {
        let failed = |source| PipelineError::Stage {
            stage: name.to_string(),
            source,
        };
        if let Some(only) = self.only {
            // A stage-only run: that stage's (shard of) units, nothing logged.
            if Stage::of_log_name(name) != Some(only) {
                return Ok(());
            }
            let shard = self
                .shard
                .map(|s| format!(" shard {s}"))
                .unwrap_or_default();
            self.progress.line(&format!("== {name}{shard}"));
            let t0 = Instant::now();
            let (produced, reused) = body(self).map_err(failed)?;
            self.progress.line(&format!(
                "== {name}{shard}: {produced} produced, {reused} reused, {:.1} s",
                t0.elapsed().as_secs_f64()
            ));
            return Ok(());
        }
        let digest = self.inputs_digest(inputs);
        self.name_inputs(name, inputs, &digest);
        let why = match self.log(name) {
            None => None,
            Some(l) if l.inputs_sha256 != digest => {
                Some("its inputs changed since it ran".to_string())
            }
            Some(l) if !l.complete => Some("an earlier run stopped inside it".to_string()),
            Some(l) => self.changed(&l.outputs),
        };
        if let (Some(l), None) = (self.log(name), &why) {
            self.progress.line(&format!(
                "== {name}: finished earlier ({:.1} s), outputs verified, reused",
                l.wall_s
            ));
            return Ok(());
        }
        self.progress.line(&match &why {
            Some(w) => format!("== {name}: running again ({w})"),
            None => format!("== {name}"),
        });
        // A log of other inputs describes units that no longer count.
        if self.log(name).is_some_and(|l| l.inputs_sha256 != digest) {
            self.stages.stages.retain(|s| s.name != name);
        }
        if self.log(name).is_none() {
            self.stages.stages.push(StageLog {
                name: name.into(),
                wall_s: 0.0,
                produced: 0,
                reused: 0,
                complete: false,
                inputs_sha256: digest,
                inputs: Some(owned(inputs)),
                outputs: Vec::new(),
            });
        }
        self.current(name).complete = false;
        let t0 = Instant::now();
        let (produced, reused) = body(self).map_err(failed)?;
        let extra = outputs(&self.out)
            .iter()
            .map(|f| self.hash(f))
            .collect::<Result<Vec<_>, _>>()?;
        let wall_s = t0.elapsed().as_secs_f64();
        let log = self.current(name);
        log.outputs
            .retain(|f| !extra.iter().any(|e| e.path == f.path));
        log.outputs.extend(extra);
        log.outputs.sort();
        (log.wall_s, log.produced, log.reused, log.complete) = (wall_s, produced, reused, true);
        if let Some(s) = self.stages.sittings.last_mut() {
            s.finished.push(name.to_string());
        }
        self.progress.line(&format!(
            "== {name}: {produced} produced, {reused} reused, {wall_s:.1} s"
        ));
        self.save()
    }
}

/// Stage names as the log keeps them.
fn owned(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// The entries directly in `dir` that `keep` accepts, sorted (none if `dir` is unreadable).
pub(crate) fn entries(dir: &Path, keep: impl Fn(&Path) -> bool) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.flatten().map(|e| e.path()).filter(|p| keep(p)).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// The files of a unit directory that identify it: all but the wall-clock timings.
fn unit_files(dir: &Path) -> Vec<PathBuf> {
    entries(dir, |p| {
        p.is_file() && !p.to_string_lossy().ends_with(".timing.json")
    })
}

/// The files directly in `dir` with extension `ext`, sorted.
pub(crate) fn files_with(dir: &Path, ext: &str) -> Vec<PathBuf> {
    entries(dir, |p| {
        p.is_file() && p.extension().is_some_and(|x| x == ext)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sitting stopped inside a unit of work is logged with its heartbeat's wall time by
    /// the next sitting; a finished one, or another sitting's heartbeat, changes nothing.
    #[test]
    fn a_stopped_sitting_takes_its_heartbeat_time() {
        let out = std::env::temp_dir().join(format!("vtlift-heartbeat-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        // A running sitting beats at once; one that ends removes its heartbeat.
        let file = out.join(HEARTBEAT_FILE);
        let guard = HeartbeatGuard::start(&out, "2026-12-24T22:55:29Z".into(), Instant::now());
        for _ in 0..500 {
            if file.exists() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        assert!(file.exists(), "no heartbeat written");
        drop(guard);
        assert!(!file.exists(), "an ended sitting left its heartbeat");

        // A killed sitting leaves its last beat behind.
        let beat = |started: &str, wall_s: f64| {
            let t = serde_json::to_string(&Heartbeat {
                started_utc: started.into(),
                wall_s,
            })
            .unwrap();
            std::fs::write(&file, t).unwrap();
        };
        let mut log = StagesFile::new("study");
        let mut s = Sitting::now(2);
        s.started_utc = "2026-12-24T19:13:32Z".into();
        s.wall_s = 8947.0;
        log.sittings.push(s);

        beat("2026-12-24T16:37:12Z", 9966.0);
        log.adopt_heartbeat(&out);
        assert_eq!(log.sittings[0].wall_s, 8947.0, "another sitting's beat");
        beat("2026-12-24T19:13:32Z", 8000.0);
        log.adopt_heartbeat(&out);
        assert_eq!(
            log.sittings[0].wall_s, 8947.0,
            "it logged more than it beat"
        );
        assert!(!log.sittings[0].stopped);
        beat("2026-12-24T19:13:32Z", 9966.0);
        log.adopt_heartbeat(&out);
        assert_eq!(log.sittings[0].wall_s, 9966.0);
        assert!(log.sittings[0].stopped);
        let json = serde_json::to_string(&log.sittings[0]).unwrap();
        assert!(json.contains("\"stopped\":true"), "{json}");
        assert!(!serde_json::to_string(&Sitting::now(1))
            .unwrap()
            .contains("stopped"));
        let _ = std::fs::remove_dir_all(&out);
    }
}

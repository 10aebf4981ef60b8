//! The study's networks and how they learn.
#![warn(missing_docs)]

pub mod bench;
pub mod data;
pub mod imagination;
mod modality;
pub mod nets;
pub mod reactive;
pub mod sidecar;
pub mod world_model;

pub use modality::Modality;

/// Splits a method name's training-seed suffix: `iql-vt-s2` → (`iql-vt`, Some("2")); a name
/// without a `-s<digits>` suffix is returned whole with `None`.
pub fn split_seed_suffix(name: &str) -> (&str, Option<&str>) {
    match name.rsplit_once("-s") {
        Some((base, s)) if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) => {
            (base, Some(s))
        }
        _ => (name, None),
    }
}

/// The training seed of a method name (0 without a suffix); `None` when the suffix does not
/// fit a `u64`.
pub fn method_seed(suffix: Option<&str>) -> Option<u64> {
    suffix.map_or(Some(0), |s| s.parse().ok())
}

/// The [`FileHash`](vtlift_sim::provenance::FileHash) of a checkpoint a policy loaded, named
/// `<its directory>/<file>` (e.g. `wm-vt-s0/model.safetensors`) so that the same models in
/// another folder give the same provenance.
pub fn checkpoint_hash(
    file: &std::path::Path,
) -> Result<vtlift_sim::provenance::FileHash, vtlift_files::FileError> {
    let name = |p: Option<&std::path::Path>| {
        p.and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    Ok(vtlift_sim::provenance::FileHash {
        path: format!("{}/{}", name(file.parent()), name(Some(file))),
        sha256: vtlift_files::sha256_file(file)?,
    })
}

/// The provenance of a learned policy `name` that loaded `checkpoints`, run by this
/// process's neural-network kernels.
pub fn learned_source(
    name: impl Into<String>,
    checkpoints: Vec<vtlift_sim::provenance::FileHash>,
) -> vtlift_sim::provenance::PolicySource {
    vtlift_sim::provenance::PolicySource::learned(name, checkpoints)
        .with_kernels(format!("{:?}", vtlift_learning::kernels::simd::level()))
}

/// A learner's (and the collection's) budget: the study's, or a small one that runs every
/// stage quickly (not evidence).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    /// The study's budgets.
    Study,
    /// Minutes: every stage at small budgets.
    Quick,
    /// Seconds: every stage at tiny budgets (tests, CI).
    Smoke,
}

impl Preset {
    /// Every preset, in the order of [`Preset::pick`].
    pub const ALL: [Preset; 3] = [Preset::Study, Preset::Quick, Preset::Smoke];

    /// The name on the command line and in sidecars (`study`, `quick`, `smoke`).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Study => "study",
            Preset::Quick => "quick",
            Preset::Smoke => "smoke",
        }
    }

    /// One of a learner's three presets, `[study, quick, smoke]`.
    pub fn pick<T>(self, [study, quick, smoke]: [fn() -> T; 3]) -> T {
        match self {
            Preset::Study => study(),
            Preset::Quick => quick(),
            Preset::Smoke => smoke(),
        }
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Preset {
    type Err = String;

    /// `study`, `quick` or `smoke`; the error names the choices.
    fn from_str(s: &str) -> Result<Self, String> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown preset `{s}` (study, quick, smoke)"))
    }
}

/// Runs `f(threads)` inside a rayon pool of `threads` workers, 0 meaning one per core; `f`
/// gets the resolved count (learners pick sequential kernels for 1).
pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce(usize) -> T + Send) -> Result<T, PoolError> {
    let pool = pool(threads)?;
    let n = pool.current_num_threads();
    Ok(pool.install(|| f(n)))
}

/// A worker-thread count as every `--threads` means it: `0` is one per core.
pub fn threads(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

/// The rayon pool of `threads` workers (0: one per core) that every parallel stage runs in:
/// the one place the project builds a pool, so a thread count means the same everywhere.
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, PoolError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(self::threads(threads))
        .build()
}

/// A worker pool the operating system would not start (threads it refused).
pub use rayon::ThreadPoolBuildError as PoolError;

/// Parameter counts of every network the project defines, by name (see `vtlift params`).
pub fn param_counts() -> Vec<(&'static str, usize)> {
    let (_, wm) = nets::WorldModel::new(0, false);
    let (_, actor) = nets::ReactiveActor::new(0, false);
    let (_, twin_q) = nets::TwinQ::new(0, false);
    let (_, value) = nets::ValueNet::new(0, false);
    let (a, q, v) = (actor.num_params(), twin_q.num_params(), value.num_params());
    let (_, wm_actor) = nets::WmActor::new(0);
    let (_, wm_value) = nets::WmValue::new(0);
    vec![
        ("world_model", wm.num_params()),
        ("reactive_actor", a),
        ("reactive_twin_q", q),
        ("reactive_value", v),
        ("iql_trainable", a + q + v),
        // The target critic is a frozen copy of the twin-Q, encoder included.
        ("target_critic", twin_q.clone().num_params()),
        ("wm_actor", wm_actor.num_params()),
        // WM-RL's value; its EMA target copy has as many frozen parameters again.
        ("wm_value", wm_value.num_params()),
    ]
}

/// The machine a result was computed on: what every figure of speed and every published run
/// names beside it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Machine {
    /// The CPU's model name (`/proc/cpuinfo`; `unknown` elsewhere).
    pub cpu: String,
    /// Cores available to this process.
    pub cores: usize,
    /// The SIMD level the neural-network kernels run at (`VTLIFT_SIMD` or detected).
    pub simd: String,
}

/// This machine ([`Machine`]).
pub fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    Machine {
        cpu,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        simd: format!("{:?}", vtlift_learning::kernels::simd::level()),
    }
}

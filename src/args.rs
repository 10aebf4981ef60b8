//! Value parsers shared by the subcommands' arguments: bounds that fail at parse time, before
//! any work starts.

use std::path::PathBuf;
use vtlift_sim::backend::{BackendKind, Engine};

/// A physics engine, as `--backend` names it.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineName {
    /// rapier3d (pure Rust, default).
    Rapier,
    /// MuJoCo 3.3.7 (needs a build with `--features mujoco`).
    Mujoco,
}

impl From<EngineName> for BackendKind {
    fn from(e: EngineName) -> Self {
        match e {
            EngineName::Rapier => BackendKind::Rapier,
            EngineName::Mujoco => BackendKind::Mujoco,
        }
    }
}

/// `--backend` and `--rapier-params`: the engine and its settings.
#[derive(clap::Args, Clone, Debug)]
pub struct EngineArgs {
    /// Physics engine.
    #[arg(long, value_enum, default_value_t = EngineName::Rapier)]
    pub backend: EngineName,
    /// rapier settings as JSON: any subset of the fields of `RapierParams` (see
    /// `sim/CALIBRATION.md`), the rest at their defaults. Checked before anything runs.
    #[arg(long, value_name = "FILE")]
    pub rapier_params: Option<PathBuf>,
}

impl EngineArgs {
    /// The engine, its settings file read and checked.
    pub fn engine(&self) -> anyhow::Result<Engine> {
        let mut e = Engine::from(BackendKind::from(self.backend));
        if let Some(path) = &self.rapier_params {
            if e.kind != BackendKind::Rapier {
                anyhow::bail!(
                    "--rapier-params sets rapier's physics; it does nothing with --backend mujoco"
                );
            }
            e.rapier = vtlift_sim::backend::rapier::RapierParams::from_file(path)?;
        }
        Ok(e)
    }
}

/// How a command that runs many episodes runs them: `--threads`, `--replace`, `--shard`,
/// `--quiet` (eval, stress, collect).
#[derive(clap::Args, Clone, Debug)]
pub struct RunArgs {
    /// Worker threads (0: all cores; at most 1,024).
    #[arg(long, default_value_t = 0, value_parser = threads)]
    pub threads: usize,
    /// Recompute and overwrite stored results this run would not reproduce (another
    /// checkpoint, condition, physics or code version) instead of stopping.
    #[arg(long)]
    pub replace: bool,
    /// Run only shard I of N of the executions and write their records (`slurm`: the array
    /// task's; see `vtlift plan`); rerun without it to merge and tabulate.
    #[arg(long, value_name = "I/N", value_parser = shard)]
    pub shard: Option<vtlift_eval::runner::Shard>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Most worker threads a command accepts (far above any machine's cores; a typo such as
/// `--threads 100000` must not start a runaway pool).
pub const MAX_THREADS: usize = 1024;
/// Most bootstrap resamples a command accepts.
pub const MAX_RESAMPLES: usize = 1_000_000;

fn bounded(s: &str, lo: usize, hi: usize, what: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if n < lo || n > hi {
        return Err(format!("{what} must be between {lo} and {hi}, got {n}"));
    }
    Ok(n)
}

/// `--threads`: 0 (all cores) to [`MAX_THREADS`].
pub fn threads(s: &str) -> Result<usize, String> {
    bounded(s, 0, MAX_THREADS, "threads (0: all cores)")
}

/// `--resamples`: 1 to [`MAX_RESAMPLES`].
pub fn resamples(s: &str) -> Result<usize, String> {
    bounded(s, 1, MAX_RESAMPLES, "resamples")
}

fn bounded_f64(s: &str, lo: f64, hi: f64, what: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if !(x.is_finite() && lo <= x && x <= hi) {
        return Err(format!("{what} must be between {lo} and {hi}, got {s}"));
    }
    Ok(x)
}

/// `--per-domain`: 1 to 30 (a study domain has 30 test conditions).
pub fn per_domain(s: &str) -> Result<usize, String> {
    bounded(s, 1, 30, "conditions per domain")
}

/// A gripper rate command: −1 (open) to 1 (close at full rate).
pub fn gripper_rate(s: &str) -> Result<f64, String> {
    bounded_f64(s, -1.0, 1.0, "the gripper rate")
}

/// A lift height of the grip site: up to 0.25 m (the arm's reach above the table in the
/// lift scene; the study lifts 0.12–0.18 m).
pub fn lift_height(s: &str) -> Result<f64, String> {
    bounded_f64(s, 0.001, 0.25, "the lift height (m)")
}

/// `--shard I/N`: `0 <= I < N`; `slurm` reads the array task (`SLURM_ARRAY_TASK_ID` of
/// `SLURM_ARRAY_TASK_COUNT`, with `SLURM_ARRAY_TASK_MIN` as the first index).
pub fn shard(s: &str) -> Result<vtlift_eval::runner::Shard, String> {
    if s != "slurm" {
        return vtlift_eval::runner::Shard::parse(s).map_err(|e| e.to_string());
    }
    let var = |name: &str| -> Result<usize, String> {
        std::env::var(name)
            .map_err(|_| {
                format!("--shard slurm: {name} is not set (not inside a Slurm array task)")
            })?
            .parse()
            .map_err(|_| format!("--shard slurm: {name} is not a whole number"))
    };
    let min = var("SLURM_ARRAY_TASK_MIN").unwrap_or(0);
    let id = var("SLURM_ARRAY_TASK_ID")?;
    vtlift_eval::runner::Shard::new(id.saturating_sub(min), var("SLURM_ARRAY_TASK_COUNT")?)
        .map_err(|e| e.to_string())
}

/// `--preset` of a learner, the forecast or the collection: `study`, `quick` or `smoke`.
pub fn preset(s: &str) -> Result<vtlift_models::Preset, String> {
    s.parse()
}

/// `reproduce`/`plan --preset`: headline, study, quick or smoke.
pub fn run_preset(s: &str) -> Result<vtlift_eval::pipeline::RunPreset, String> {
    s.parse()
}

/// `--modality`: v or vt.
pub fn modality(s: &str) -> Result<vtlift_models::Modality, String> {
    s.parse()
}

/// `--stage`: one of the pipeline's stages that have units (listed in `--help`).
pub fn stage() -> impl clap::builder::TypedValueParser<Value = vtlift_eval::pipeline::Stage> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(vtlift_eval::pipeline::Stage::ALL.map(|s| s.arg()))
        .map(|s| s.parse().expect("a listed stage"))
}

/// `bench learning --only`: wm, enc or iql (listed in `--help`).
pub fn bench_part() -> impl clap::builder::TypedValueParser<Value = vtlift_models::bench::BenchPart>
{
    use clap::builder::TypedValueParser;
    use vtlift_models::bench::BenchPart;
    clap::builder::PossibleValuesParser::new(BenchPart::ALL.map(BenchPart::name))
        .map(|s| s.parse().expect("a listed part"))
}

#[cfg(test)]
mod tests {
    #[test]
    fn bounds_are_enforced_with_the_value_named() {
        assert_eq!(super::threads("0"), Ok(0));
        assert_eq!(super::threads("1024"), Ok(1024));
        assert!(super::threads("100000").unwrap_err().contains("100000"));
        assert!(super::threads("-1")
            .unwrap_err()
            .contains("not a whole number"));
        assert!(super::resamples("0").unwrap_err().contains("between 1"));
        assert_eq!(super::resamples("2000"), Ok(2000));
        assert!(super::per_domain("31")
            .unwrap_err()
            .contains("between 1 and 30"));
        assert!(super::gripper_rate("5").unwrap_err().contains("got 5"));
        assert!(super::gripper_rate("NaN").is_err());
        assert_eq!(super::gripper_rate("-0.5"), Ok(-0.5));
        assert!(super::lift_height("5").unwrap_err().contains("0.25"));
    }

    #[test]
    fn shards_parse_and_partition_every_unit_once() {
        use super::shard;
        use vtlift_eval::runner::{Shard, ShardError};
        assert!(shard("0/0").is_err() && shard("3/3").is_err() && shard("1").is_err());
        assert_eq!(
            Shard::parse("3/3"),
            Err(ShardError::Range { index: 3, count: 3 })
        );
        assert_eq!(Shard::parse("1"), Err(ShardError::Format("1".into())));
        assert_eq!(
            shard("a/2").unwrap_err(),
            "`a/2`: `a` is not a whole number"
        );
        for n in 1..7 {
            for units in 0..20 {
                let mut owners = vec![0; units];
                for i in 0..n {
                    let s = shard(&format!("{i}/{n}")).unwrap();
                    for (k, o) in owners.iter_mut().enumerate() {
                        *o += s.owns(k) as usize;
                    }
                }
                assert!(owners.iter().all(|&o| o == 1), "{n} shards, {units} units");
            }
        }
    }

    #[test]
    fn presets_parse_by_name_and_name_the_choices() {
        for p in vtlift_models::Preset::ALL {
            assert_eq!(super::preset(p.name()).unwrap(), p);
        }
        let e = super::preset("huge").unwrap_err();
        assert!(
            e.contains("huge") && e.contains("study, quick, smoke"),
            "{e}"
        );
    }
}

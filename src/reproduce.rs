//! `vtlift reproduce`: the whole study as one command.
//!
//! collect → world models (V/VT × seeds 0–2) → WM-BC and WM-RL on each → reactive BC + IQL
//! (V/VT × seeds) → the 34 policies on the test conditions → executed branches (Figure 2) →
//! the stress test on a synthetic residual bank → forecasts (Table 2) → Tables 1 and 3 from
//! `episodes.jsonl`, and `summary.md`.
//!
//! Layout of `OUT`: `data/` (MCAP recordings), `models/` (one directory per network, the
//! names `vtlift eval --models` reads), `eval/` (records, `episodes.jsonl`, Tables 1 and 3),
//! `branches/` (Figure 2), `stress/` and `stress_bank.json` (the stress test and its labelled
//! synthetic bank), `forecast/` (Table 2), `stages.json` (what ran, for how long) and `summary.md`.
//!
//! Reuse: `stages.json` logs, per stage, the SHA-256 of every file it produced and of the
//! outputs of the stages it read. A stage is skipped only when it is logged complete, its
//! inputs are unchanged and every logged file is on disk with its hash; a model directory is
//! reused only when its files are the logged ones (a deleted or edited model is trained
//! again; a killed run keeps the models it finished). Episodes and recordings are reused by
//! their provenance (see `vtlift_sim::provenance`), and what the current code would not
//! reproduce is recomputed. The tables are always rebuilt from `eval/episodes.jsonl`, so
//! they show exactly what the records say.
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde::{Deserialize, Serialize};
use vtlift_eval::report::write_atomic;
use vtlift_eval::{methods, runner};
use vtlift_models::Preset;
use vtlift_sim::condition::{study_test_conditions, Condition};
use vtlift_sim::provenance::FileHash;

#[derive(Args)]
pub struct ReproduceArgs {
    /// headline (default): the study's data, one VT and one vision world model at its budget,
    /// Script/FFB/Reactive+guard/Model+guard on the 120 test conditions, forecasts (about 13
    /// minutes on 2 cores); study: the whole study (hours); quick, smoke: every stage at small
    /// budgets (not evidence).
    #[arg(long, default_value = "headline")]
    pub preset: String,
    /// Output directory (default `runs/<preset>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// No progress bars (stage lines still go to stderr).
    #[arg(long)]
    pub quiet: bool,
    /// Run only this stage's units (with `--shard`, only that shard's), then stop: no
    /// stage log, tables or report. A later run without it finds the units done and merges
    /// (what `vtlift plan` schedules).
    #[arg(long, value_enum)]
    pub stage: Option<StageName>,
    /// With `--stage`: only shard I of N of its units (`slurm`: the array task's).
    #[arg(long, value_name = "I/N", value_parser = crate::args::shard, requires = "stage")]
    pub shard: Option<runner::Shard>,
}

/// The stages a sharded run can be asked for (`--stage`); the rest (forecast, tables,
/// summary, report) belong to the merging run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StageName {
    /// Record the collection episodes (one unit per episode).
    Collect,
    /// Train the world models (one unit per model).
    WorldModels,
    /// Train the imagined actors, WM-BC and WM-RL (one unit per world model).
    Actors,
    /// Train reactive BC + IQL (one unit per modality and seed).
    Reactive,
    /// Run the policies on the test conditions (one unit per execution).
    Evaluate,
    /// Executed alternative-action branches, Figure 2 (one unit per branch condition).
    Branches,
    /// The tactile stress test on the synthetic bank (one unit per execution).
    Stress,
}

impl StageName {
    /// The name on the command line.
    pub fn arg(self) -> &'static str {
        match self {
            StageName::Collect => "collect",
            StageName::WorldModels => "world-models",
            StageName::Actors => "actors",
            StageName::Reactive => "reactive",
            StageName::Evaluate => "evaluate",
            StageName::Branches => "branches",
            StageName::Stress => "stress",
        }
    }
}

/// One stage's entry in `stages.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct StageLog {
    name: String,
    /// Wall time of the run that finished the stage, seconds.
    wall_s: f64,
    /// Units (models, episodes) the stage produced in that run.
    produced: usize,
    /// Units it found finished and reused.
    reused: usize,
    /// Whether every unit is done (a killed run leaves the units it finished logged).
    #[serde(default)]
    complete: bool,
    /// SHA-256 over the outputs of the stages it read ([`Ctx::inputs_digest`]).
    #[serde(default)]
    inputs_sha256: String,
    /// Every file it produced or reused, relative to `OUT`, with its SHA-256.
    #[serde(default)]
    outputs: Vec<FileHash>,
}

#[derive(Default, Serialize, Deserialize)]
struct StagesFile {
    preset: String,
    stages: Vec<StageLog>,
}

/// What a preset runs.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Plan {
    /// Collection preset (`vtlift collect --preset`).
    pub collect_preset: Preset,
    /// Each learner's own `--preset` and the forecast's.
    pub learner_preset: Preset,
    /// World models trained, as (modality, seed).
    pub world_models: Vec<(&'static str, u64)>,
    /// Whether the imagined actors and reactive BC + IQL learners are trained.
    pub learners: bool,
    /// Methods evaluated (`vtlift eval --methods`).
    pub methods: &'static str,
    /// Test conditions per domain, the first in protocol order.
    pub per_domain: usize,
    /// Bootstrap resamples of the tables.
    pub resamples: usize,
    /// Branch conditions of the Figure 2 diagnostic (the first of the study's 12; 0: none).
    pub branch_conditions: usize,
    /// Whether the stress test runs (the study's 11 configurations on the ID test
    /// conditions of the preset, synthetic residual bank).
    pub stress: bool,
    /// The study's conditions and training budgets: its numbers are shown beside ours.
    pub comparable: bool,
}

const MODALITIES: [&str; 2] = ["v", "vt"];
/// Stage names of the full study's learners.
const ACTORS: &str = "imagined actors";
const REACTIVE: &str = "reactive BC + IQL";
const SEEDS: [u64; 3] = [0, 1, 2];
/// Seed of the synthetic residual bank of the stress stage (`vtlift stress`'s default).
const STRESS_BANK_SEED: u64 = 17;

/// The headline's four policies: the study's central comparison.
pub(crate) const HEADLINE_METHODS: &str = "script,ffb,reactive-guard,model-guard-s0";

fn all_world_models() -> Vec<(&'static str, u64)> {
    MODALITIES
        .iter()
        .flat_map(|m| SEEDS.iter().map(move |s| (*m, *s)))
        .collect()
}

pub(crate) fn plan(preset: &str) -> Result<Plan> {
    let full =
        |collect_preset, learner_preset, per_domain, resamples, comparable, branch_conditions| {
            Plan {
                branch_conditions,
                stress: true,
                collect_preset,
                learner_preset,
                world_models: all_world_models(),
                learners: true,
                methods: "study",
                per_domain,
                resamples,
                comparable,
            }
        };
    Ok(match preset {
        // The study's headline in minutes: its data, one VT and one vision world model at
        // its budget, the model-assisted selector against its bases on all 120 conditions.
        "headline" => Plan {
            collect_preset: Preset::Study,
            learner_preset: Preset::Study,
            world_models: vec![("vt", 0), ("v", 0)],
            learners: false,
            methods: HEADLINE_METHODS,
            per_domain: 30,
            branch_conditions: 0,
            stress: false,
            resamples: 2000,
            comparable: true,
        },
        "smoke" => full(Preset::Smoke, Preset::Smoke, 1, 200, false, 2),
        "quick" => full(Preset::Quick, Preset::Quick, 2, 2000, false, 4),
        "study" => full(Preset::Study, Preset::Study, 30, 2000, true, 12),
        p => bail!("unknown preset `{p}` (headline, study, quick, smoke)"),
    })
}

struct Ctx {
    out: PathBuf,
    preset: String,
    threads: usize,
    quiet: bool,
    stages: StagesFile,
    /// `--stage`: run only this stage, without the stage log.
    only: Option<StageName>,
    /// `--shard`: only these units of it.
    shard: Option<runner::Shard>,
}

impl Ctx {
    /// Whether unit `k` of the running stage is this run's.
    fn owns(&self, k: usize) -> bool {
        runner::owns(self.shard, k)
    }

    /// Where a finished unit's file hashes are kept apart from `stages.json`, so shards
    /// running at once never write the same file.
    fn marker(&self, dir: &Path) -> PathBuf {
        self.out
            .join("units")
            .join(format!("{}.json", self.rel(dir)))
    }

    fn data(&self) -> PathBuf {
        self.out.join("data")
    }
    fn models(&self) -> PathBuf {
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
        let mut text = String::new();
        for n in names {
            for f in self.log(n).map(|l| l.outputs.as_slice()).unwrap_or(&[]) {
                text += &format!("{n}\t{}\t{}\n", f.path, f.sha256);
            }
        }
        vtlift_files::sha256_hex(text.as_bytes())
    }

    /// Why the logged outputs `files` no longer hold (`None`: all present with their hashes).
    fn changed(&self, files: &[FileHash]) -> Option<String> {
        for f in files {
            let p = self.out.join(&f.path);
            match vtlift_files::sha256_file(&p) {
                Err(_) => return Some(format!("{} is missing", f.path)),
                Ok(h) if h != f.sha256 => return Some(format!("{} has changed", f.path)),
                Ok(_) => {}
            }
        }
        None
    }

    fn save(&self) -> Result<()> {
        let path = self.out.join("stages.json");
        write_atomic(
            &path,
            serde_json::to_string_pretty(&self.stages)?.as_bytes(),
        )?;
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

    /// Whether the unit directory `dir` of stage `name` is finished ([`Ctx::finished`]); a
    /// unit found through its marker enters the stage log with the hashes just verified.
    fn unit_done(&mut self, name: &str, dir: &Path) -> Result<bool> {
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
    fn record(&mut self, name: &str, dir: &Path, hashes: Vec<FileHash>) -> Result<()> {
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

    /// The logged form of the file `f`: its path relative to `OUT` and its hash.
    fn hash(&self, f: &Path) -> Result<FileHash> {
        Ok(FileHash {
            path: self.rel(f),
            sha256: vtlift_files::sha256_file(f)?,
        })
    }

    /// Records the files of the just-finished unit directory `dir` of stage `name`: its
    /// marker, and the stage log.
    fn unit_finished(&mut self, name: &str, dir: &Path) -> Result<()> {
        let hashes = unit_files(dir)
            .iter()
            .map(|f| self.hash(f))
            .collect::<Result<Vec<_>>>()?;
        write_atomic(
            self.marker(dir),
            serde_json::to_string_pretty(&hashes)?.as_bytes(),
        )?;
        self.record(name, dir, hashes)
    }

    /// Runs stage `name` unless it is logged complete with the same inputs (the outputs of
    /// the stages `inputs`) and every output it logged is on disk with its hash. `body`
    /// logs its units ([`Ctx::unit_finished`]); `outputs(OUT)` lists further files to log
    /// when it returns.
    fn stage(
        &mut self,
        name: &str,
        inputs: &[&str],
        outputs: impl Fn(&Path) -> Vec<PathBuf>,
        body: impl FnOnce(&mut Ctx) -> Result<(usize, usize)>,
    ) -> Result<()> {
        if let Some(only) = self.only {
            // A stage-only run: that stage's (shard of) units, nothing logged.
            if stage_name(name) != Some(only) {
                return Ok(());
            }
            let shard = self
                .shard
                .map(|s| format!(" shard {s}"))
                .unwrap_or_default();
            eprintln!("== {name}{shard}");
            let t0 = Instant::now();
            let (produced, reused) = body(self).with_context(|| format!("stage `{name}`"))?;
            eprintln!(
                "== {name}{shard}: {produced} produced, {reused} reused, {:.1} s",
                t0.elapsed().as_secs_f64()
            );
            return Ok(());
        }
        let digest = self.inputs_digest(inputs);
        let why = match self.log(name) {
            None => None,
            Some(l) if l.inputs_sha256 != digest => {
                Some("its inputs changed since it ran".to_string())
            }
            Some(l) if !l.complete => Some("an earlier run stopped inside it".to_string()),
            Some(l) => self.changed(&l.outputs),
        };
        if let (Some(l), None) = (self.log(name), &why) {
            eprintln!(
                "== {name}: finished earlier ({:.1} s), outputs verified, reused",
                l.wall_s
            );
            return Ok(());
        }
        match &why {
            Some(w) => eprintln!("== {name}: running again ({w})"),
            None => eprintln!("== {name}"),
        }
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
                outputs: Vec::new(),
            });
        }
        self.current(name).complete = false;
        let t0 = Instant::now();
        let (produced, reused) = body(self).with_context(|| format!("stage `{name}`"))?;
        let extra = outputs(&self.out)
            .iter()
            .map(|f| self.hash(f))
            .collect::<Result<Vec<_>>>()?;
        let wall_s = t0.elapsed().as_secs_f64();
        let log = self.current(name);
        log.outputs
            .retain(|f| !extra.iter().any(|e| e.path == f.path));
        log.outputs.extend(extra);
        log.outputs.sort();
        (log.wall_s, log.produced, log.reused, log.complete) = (wall_s, produced, reused, true);
        eprintln!("== {name}: {produced} produced, {reused} reused, {wall_s:.1} s");
        self.save()
    }
}

/// The `--stage` a logged stage name answers to.
fn stage_name(name: &str) -> Option<StageName> {
    Some(match name {
        "collect" => StageName::Collect,
        "world models" => StageName::WorldModels,
        ACTORS => StageName::Actors,
        REACTIVE => StageName::Reactive,
        n if n.starts_with("evaluate") => StageName::Evaluate,
        "branches" => StageName::Branches,
        "stress" => StageName::Stress,
        _ => return None,
    })
}

/// The entries directly in `dir` that `keep` accepts, sorted (none if `dir` is unreadable).
fn entries(dir: &Path, keep: impl Fn(&Path) -> bool) -> Vec<PathBuf> {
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
fn files_with(dir: &Path, ext: &str) -> Vec<PathBuf> {
    entries(dir, |p| {
        p.is_file() && p.extension().is_some_and(|x| x == ext)
    })
}

/// The test conditions of a preset: the first `per_domain` of each domain.
fn test_conditions(per_domain: usize) -> Vec<Condition> {
    study_test_conditions()
        .into_iter()
        .filter(|c| c.index < per_domain)
        .collect()
}

pub fn run(a: ReproduceArgs) -> Result<()> {
    let plan = plan(&a.preset)?;
    if let Some(w) = not_evidence(&plan) {
        eprintln!("{w}");
    }
    let backend = a.engine.engine()?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&a.preset));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let stages_path = out.join("stages.json");
    let stages: StagesFile = if stages_path.exists() {
        let text = std::fs::read_to_string(&stages_path)?;
        serde_json::from_str(&text).with_context(|| format!("reading {}", stages_path.display()))?
    } else {
        StagesFile {
            preset: a.preset.clone(),
            stages: Vec::new(),
        }
    };
    if stages.preset != a.preset {
        bail!(
            "{} was made by preset `{}`, not `{}`: use another --out",
            out.display(),
            stages.preset,
            a.preset
        );
    }
    let t_all = Instant::now();
    let mut ctx = Ctx {
        out: out.clone(),
        preset: a.preset.clone(),
        threads: a.threads,
        quiet: a.quiet,
        stages,
        only: a.stage,
        shard: a.shard,
    };
    let lp = plan.learner_preset;

    ctx.stage(
        "collect",
        &[],
        |out| files_with(&out.join("data"), "mcap"),
        |c| {
            let conds = crate::protocol_cmd::collection_conditions(plan.collect_preset);
            let before = files_with(&c.data(), "mcap").len();
            let recs = vtlift_eval::collect::collect(
                &conds,
                &c.data(),
                backend.clone(),
                c.threads,
                &crate::progress::bars(c.quiet),
                true,
                c.shard,
            )
            .map_err(anyhow::Error::msg)?;
            Ok((recs.len().saturating_sub(before), before.min(recs.len())))
        },
    )?;

    ctx.stage(
        "world models",
        &["collect"],
        |_| Vec::new(),
        |c| {
            let mut n = (0, 0);
            for (k, &(m, s)) in plan.world_models.iter().enumerate() {
                if !c.owns(k) {
                    continue;
                }
                let dir = c.models().join(format!("wm-{m}-s{s}"));
                if c.unit_done("world models", &dir)? {
                    n.1 += 1;
                    continue;
                }
                crate::train_wm::run(crate::train_wm::WmArgs {
                    modality: m.into(),
                    seed: s,
                    data: c.data(),
                    out: dir.clone(),
                    preset: lp,
                    threads: c.threads,
                    profile_updates: None,
                    quiet: c.quiet,
                })?;
                c.unit_finished("world models", &dir)?;
                n.0 += 1;
            }
            Ok(n)
        },
    )?;

    if plan.learners {
        learners(&mut ctx, lp)?;
    }
    let inputs: &[&str] = if plan.learners {
        &["world models", ACTORS, REACTIVE]
    } else {
        &["world models"]
    };
    let eval_stage = if plan.methods == "study" {
        "evaluate 34 policies".to_string()
    } else {
        format!("evaluate {}", plan.methods.replace(',', ", "))
    };

    let eval_dir = out.join("eval");
    let records_of = |out: &Path| {
        entries(&out.join("eval").join("records"), Path::is_dir)
            .iter()
            .flat_map(|m| files_with(m, "json"))
            .collect()
    };
    ctx.stage(&eval_stage, inputs, records_of, |c| {
        let ms = methods::resolve_with(plan.methods, Some(&c.models()))?;
        let conds = test_conditions(plan.per_domain);
        // reproduce owns its folder: what the current code and models would not
        // reproduce is recomputed.
        let cfg = runner::RunConfig {
            threads: c.threads,
            progress: crate::progress::bars(c.quiet),
            replace: true,
            shard: c.shard,
            ..runner::RunConfig::new(backend.clone(), eval_dir.clone())
        };
        let (_, reuse) = runner::run_protocol_counted(&ms, &conds, &cfg)?;
        Ok((
            reuse.new + reuse.replaced.values().sum::<usize>(),
            reuse.reused,
        ))
    })?;

    let branch_dir = out.join("branches");
    if plan.branch_conditions > 0 {
        ctx.stage(
            "branches",
            &["world models"],
            |out| entries(&out.join("branches"), |p| p.is_file()),
            |c| {
                let conds = vtlift_sim::condition::study_branch_conditions();
                let conds = &conds[..plan.branch_conditions.min(conds.len())];
                let cfg = vtlift_eval::branches::ExecConfig {
                    threads: c.threads,
                    progress: crate::progress::bars(c.quiet),
                    backend: backend.clone(),
                    units: Some(branch_dir.join("units")),
                    shard: c.shard,
                    ..Default::default()
                };
                if c.shard.is_some() {
                    let d = vtlift_eval::branches::execute_all(conds, &cfg)?;
                    return Ok((d.conditions.len(), 0));
                }
                let mut predictors = vtlift_eval::branches::persistence_predictors();
                predictors.extend(vtlift_eval::branches::world_model_predictors(&c.models())?);
                vtlift_eval::branches::run_branches(conds, &cfg, &predictors, &branch_dir)?;
                Ok((conds.len(), 0))
            },
        )?;
    }
    let stress_dir = out.join("stress");
    if plan.stress {
        ctx.stage(
            "stress",
            &["world models", ACTORS, REACTIVE],
            |out| entries(&out.join("stress"), |p| p.is_file()),
            |c| {
                use vtlift_eval::stress;
                // The study's residual bank is not public: a labelled synthetic one of its
                // sizes, from a fixed seed (the same bytes for every shard).
                let bank_path = c.out.join("stress_bank.json");
                if !bank_path.exists() {
                    stress::SyntheticSpec::study_like(STRESS_BANK_SEED)
                        .generate()?
                        .save(&bank_path)?;
                }
                let bank = stress::ResidualBank::load(&bank_path)?;
                let names: Vec<String> = stress::STUDY_METHODS.map(String::from).to_vec();
                let methods = stress::run::resolve_methods(&names, Some(&c.models()))?;
                let conds: Vec<Condition> = test_conditions(plan.per_domain)
                    .into_iter()
                    .filter(|c| c.domain == vtlift_sim::condition::Domain::Id)
                    .collect();
                let cfg = stress::StressConfig {
                    threads: c.threads,
                    progress: crate::progress::bars(c.quiet),
                    resamples: plan.resamples,
                    replace: true,
                    shard: c.shard,
                    ..stress::StressConfig::study(backend.clone(), &stress_dir)
                };
                if c.shard.is_some() {
                    let n = stress::run::run_shard(&methods, &conds, &bank, &cfg)?;
                    return Ok((2 * n, 0));
                }
                let s = stress::run_experiment(&methods, &conds, &bank, &cfg)?;
                Ok((2 * s.executions, 0))
            },
        )?;
    }

    if let Some(only) = ctx.only {
        eprintln!(
            "stage {}{} done; run `vtlift reproduce --preset {} --out {}` without --stage to merge",
            only.arg(),
            ctx.shard.map(|s| format!(" shard {s}")).unwrap_or_default(),
            a.preset,
            out.display()
        );
        return Ok(());
    }

    let forecast_dir = out.join("forecast");
    ctx.stage(
        "forecast",
        &["collect", "world models"],
        |out| {
            ["table2.md", "table2.csv", "forecast.json"]
                .iter()
                .map(|f| out.join("forecast").join(f))
                .collect()
        },
        |c| {
            crate::forecast_cmd::run(crate::forecast_cmd::ForecastArgs {
                models: c.models(),
                data: c.data(),
                test_data: None,
                out: forecast_dir.clone(),
                preset: lp,
                threads: c.threads,
                quiet: c.quiet,
            })?;
            Ok((1, 0))
        },
    )?;

    // Tables 1 and 3 from the records as they are on disk now.
    eprintln!("== tables");
    let episodes = eval_dir.join("episodes.jsonl");
    let records = runner::read_episodes(&episodes)?;
    crate::protocol_cmd::write_table_files(
        &records,
        &eval_dir,
        backend.name(),
        plan.resamples,
        false,
        plan.comparable,
    )?;
    let groups = vtlift_eval::table1::group_outcomes(&records);
    let headline = vtlift_eval::table1::headline(
        &groups,
        plan.resamples,
        vtlift_eval::stats::bootstrap::STUDY_BOOTSTRAP_SEED,
    );
    let summary = summary_markdown(
        &ctx,
        &plan,
        &headline,
        &eval_dir,
        &forecast_dir,
        t_all.elapsed().as_secs_f64(),
    )?;
    write_atomic(out.join("summary.md"), summary.as_bytes())?;
    println!("{summary}");
    if let Some(w) = not_evidence(&plan) {
        println!("{w}\n");
    }
    for line in &headline {
        println!("{line}");
    }
    let report = vtlift_eval::explorer::write_run_report(&out, backend.clone(), 1)
        .map_err(anyhow::Error::msg)
        .context("writing the report")?;
    println!(
        "Report: {} (summary {}; tables in {}, {})",
        report.display(),
        out.join("summary.md").display(),
        eval_dir.display(),
        forecast_dir.display()
    );
    Ok(())
}

/// The imagined actors (WM-BC, WM-RL) and the reactive BC + IQL learners of every world model
/// and seed (the full study's learners).
fn learners(ctx: &mut Ctx, lp: Preset) -> Result<()> {
    ctx.stage(
        ACTORS,
        &["collect", "world models"],
        |_| Vec::new(),
        |c| {
            let mut n = (0, 0);
            for (k, (m, s)) in all_world_models().into_iter().enumerate() {
                if !c.owns(k) {
                    continue;
                }
                let dir = |stage: &str| c.models().join(format!("wm-{stage}-{m}-s{s}"));
                let (bc, rl) = (dir("bc"), dir("rl"));
                let mode = match (c.unit_done(ACTORS, &bc)?, c.unit_done(ACTORS, &rl)?) {
                    (true, true) => {
                        n.1 += 2;
                        continue;
                    }
                    (true, false) => {
                        n.1 += 1;
                        n.0 += 1;
                        "rl"
                    }
                    _ => {
                        n.0 += 2;
                        "both"
                    }
                };
                crate::train_actor::run(crate::train_actor::ActorArgs {
                    wm: c.models().join(format!("wm-{m}-s{s}")),
                    mode: mode.into(),
                    seed: s,
                    data: c.data(),
                    out: c.models(),
                    bc: None,
                    preset: lp,
                    threads: c.threads,
                    profile_updates: None,
                    quiet: c.quiet,
                })?;
                c.unit_finished(ACTORS, &bc)?;
                c.unit_finished(ACTORS, &rl)?;
            }
            Ok(n)
        },
    )?;

    ctx.stage(
        REACTIVE,
        &["collect"],
        |_| Vec::new(),
        |c| {
            let mut n = (0, 0);
            for (k, (m, s)) in all_world_models().into_iter().enumerate() {
                if !c.owns(k) {
                    continue;
                }
                let dirs = ["bc", "iql"].map(|algo| c.models().join(format!("{algo}-{m}-s{s}")));
                if c.unit_done(REACTIVE, &dirs[0])? & c.unit_done(REACTIVE, &dirs[1])? {
                    n.1 += 2;
                    continue;
                }
                crate::train_reactive::run(crate::train_reactive::ReactiveArgs {
                    modality: m.into(),
                    seed: s,
                    data: c.data(),
                    out: c.models(),
                    preset: lp,
                    threads: c.threads,
                    bc_updates: None,
                    iql_updates: None,
                    batch: None,
                    quiet: c.quiet,
                })?;
                for d in &dirs {
                    c.unit_finished(REACTIVE, d)?;
                }
                n.0 += 2;
            }
            Ok(n)
        },
    )?;

    Ok(())
}

/// The warning a preset too small to mean anything prints first.
fn not_evidence(plan: &Plan) -> Option<String> {
    (!plan.comparable).then(|| {
        format!(
            "NOT EVIDENCE: this preset ({} training budgets, {} test condition(s) per domain) \
             checks that every stage runs; its numbers say nothing about the study, and the \
             study's are not shown beside them. Run `--preset headline` or `--preset study` \
             for results.",
            plan.learner_preset, plan.per_domain
        )
    })
}

fn summary_markdown(
    ctx: &Ctx,
    plan: &Plan,
    headline: &[String],
    eval_dir: &Path,
    forecast_dir: &Path,
    this_run_s: f64,
) -> Result<String> {
    let mut s = format!("# vtlift reproduce --preset {}\n\n", ctx.preset);
    if let Some(w) = not_evidence(plan) {
        s += &format!("> **{w}**\n\n");
    }
    if !headline.is_empty() {
        s += "## Headline\n\n";
        for l in headline {
            s += &format!("- {l}\n");
        }
        s += "\n";
    }
    s += &format!(
        "Policies: {}; {} study test condition(s) per domain; world models {}.\n\n",
        plan.methods,
        plan.per_domain,
        plan.world_models
            .iter()
            .map(|(m, k)| format!("{m}-s{k}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s += "## Stages\n\n| stage | wall s | produced | reused |\n|---|---:|---:|---:|\n";
    let mut total = 0.0;
    for st in &ctx.stages.stages {
        total += st.wall_s;
        s += &format!(
            "| {} | {:.1} | {} | {} |\n",
            st.name, st.wall_s, st.produced, st.reused
        );
    }
    s += &format!(
        "| total (runs that finished each stage) | {total:.1} | | |\n\nThis invocation: {this_run_s:.1} s.\n\n"
    );
    for (title, path) in [
        ("Table 1", eval_dir.join("table1.md")),
        ("Table 3", eval_dir.join("contrasts.md")),
        ("Training-seed variation", eval_dir.join("seeds.md")),
        ("Table 2", forecast_dir.join("table2.md")),
        (
            "Figure 2: executed branches (figure2.svg beside it)",
            ctx.out.join("branches").join("comparison.md"),
        ),
        (
            "Stress test on a synthetic residual bank (labelled: the study's bank is not public)",
            ctx.out.join("stress").join("stress_table.md"),
        ),
        (
            "Stress test per policy",
            ctx.out.join("stress").join("stress_policies.md"),
        ),
    ] {
        let own = path.starts_with(eval_dir) || path.starts_with(forecast_dir);
        // Stages a preset does not run leave no file; the branch and stress tables carry
        // the study's columns, which a preset that is not evidence does not show.
        if !own && (!path.exists() || !plan.comparable) {
            continue;
        }
        let body = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        // A table without rows (e.g. seed variation with one seed per group) is left out.
        let rows = body.lines().filter(|l| l.starts_with('|')).count();
        if rows <= 2 {
            continue;
        }
        s += &format!("## {title}\n\n{}\n\n", body.trim_end());
    }
    if !plan.comparable && plan.branch_conditions > 0 {
        s += "Figure 2 and the stress test are in `branches/` and `stress/` (beside the study's numbers, which a run that is not evidence does not show here).\n";
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 24: the headline is the study's data, one VT and one vision world model at the
    /// study's budget, and the four policies of its central comparison on all 120 conditions.
    #[test]
    fn the_headline_plan_is_the_studys_central_comparison() {
        let p = plan("headline").unwrap();
        assert_eq!(p.collect_preset, Preset::Study);
        assert_eq!(
            crate::protocol_cmd::collection_conditions(p.collect_preset).len(),
            336
        );
        assert_eq!(p.learner_preset, Preset::Study);
        assert_eq!(p.world_models, vec![("vt", 0), ("v", 0)]);
        assert!(!p.learners);
        let ms = vtlift_eval::methods::study_methods();
        let names: Vec<&str> = p.methods.split(',').collect();
        assert_eq!(names, ["script", "ffb", "reactive-guard", "model-guard-s0"]);
        assert!(names.iter().all(|n| ms.iter().any(|m| m == n)));
        assert_eq!(test_conditions(p.per_domain).len(), 120);
        assert!(p.comparable && not_evidence(&p).is_none());
        assert_eq!(p.resamples, 2000);
        // The default of `reproduce` is the headline.
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            a: ReproduceArgs,
        }
        assert_eq!(Cli::parse_from(["x"]).a.preset, "headline");
    }

    #[test]
    fn small_presets_say_they_are_not_evidence() {
        for name in ["smoke", "quick"] {
            let p = plan(name).unwrap();
            assert!(!p.comparable && p.learners && p.methods == "study");
            assert!(not_evidence(&p).unwrap().contains("NOT EVIDENCE"));
        }
        let s = plan("study").unwrap();
        assert!(s.comparable && s.world_models.len() == 6 && s.per_domain == 30);
        assert!(plan("huge").unwrap_err().to_string().contains("headline"));
    }
}

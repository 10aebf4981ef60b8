//! The whole study as one resumable pipeline (what `vtlift reproduce` runs).
//!
//! collect → world models (V/VT × seeds 0–2) → WM-BC and WM-RL on each → reactive BC + IQL
//! (V/VT × seeds) → the 34 policies on the test conditions → executed branches (Figure 2) →
//! the stress test on a synthetic residual bank → forecasts (Table 2) → Tables 1 and 3 from
//! `episodes.jsonl`, `summary.md` and the HTML report. A [`RunPreset`] names what runs
//! ([`plan`]); [`run`] runs it into a folder and reports through a [`Progress`].
//!
//! Layout of the run folder: `data/` (MCAP recordings), `models/` (one directory per network,
//! the names `vtlift eval --models` reads), `eval/` (records, `episodes.jsonl`, Tables 1 and
//! 3), `branches/` (Figure 2), `stress/` and `stress_bank.json` (the stress test and its
//! labelled synthetic bank), `forecast/` (Table 2), `stages.json` (what ran, for how long),
//! `summary.md` and `report/`.
//!
//! Reuse: `stages.json` logs, per stage, the SHA-256 of every file it produced (of a
//! recording, its content: the program that wrote it is left out, so a run carried to
//! another build reuses what records alike) and of the outputs of the stages it read. A
//! stage is skipped only when it is logged complete, its inputs are unchanged and every
//! logged file is on disk with its hash; a model directory is reused only when its files
//! are the logged ones (a deleted or edited model is trained again; a killed run keeps the
//! models it finished). Episodes and recordings are reused by their provenance (see
//! `vtlift_sim::provenance`), and what the current code would not reproduce is recomputed. The tables are always rebuilt from `eval/episodes.jsonl`, so
//! they show exactly what the records say.
//!
//! A run can be split for a cluster: [`RunOptions::only`] runs one [`Stage`]'s units (and
//! [`RunOptions::shard`] one shard of them) without touching the stage log; a later full
//! run finds the units done and merges.
use std::path::{Path, PathBuf};
use std::time::Instant;

use vtlift_models::imagination::Stage as ActorStage;
use vtlift_models::{Modality, Preset};
use vtlift_sim::backend::Engine;
use vtlift_sim::condition::{study_test_conditions, Condition};

use crate::progress::Progress;
use crate::report::write_atomic;
use crate::{methods, runner};

pub mod learn;
mod log;
mod summary;

use log::{entries, files_with, Counts, RunDir};
pub use log::{Sitting, StageLog, StagesFile, HASHES};
pub use summary::not_evidence;

/// Any error of a stage's body, kept with its chain.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// Why a pipeline run stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// The run cannot start (a bad preset or folder); checked before any work.
    #[error("{0}")]
    Setup(String),
    /// A stage failed.
    #[error("stage `{stage}`: {source}")]
    Stage {
        /// The stage's logged name.
        stage: String,
        /// What went wrong.
        #[source]
        source: BoxError,
    },
    /// Writing the stage log, the summary or the tables failed.
    #[error(transparent)]
    File(#[from] vtlift_files::FileError),
    /// A recording to be logged could not be read.
    #[error(transparent)]
    Record(#[from] vtlift_sim::record::RecordError),
}

/// What `vtlift reproduce --preset` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RunPreset {
    /// The study's data, one VT and one vision world model at its budget, Script, FFB,
    /// Reactive+guard and Model+guard on the 120 test conditions, forecasts (minutes).
    Headline,
    /// The whole study (hours).
    Study,
    /// Every stage at small budgets (not evidence).
    Quick,
    /// Every stage at the smallest budgets (seconds to minutes; not evidence).
    Smoke,
}

impl RunPreset {
    /// Every preset, in the order the help lists them.
    pub const ALL: [RunPreset; 4] = [
        RunPreset::Headline,
        RunPreset::Study,
        RunPreset::Quick,
        RunPreset::Smoke,
    ];

    /// The name on the command line and in `stages.json`.
    pub fn name(self) -> &'static str {
        match self {
            RunPreset::Headline => "headline",
            RunPreset::Study => "study",
            RunPreset::Quick => "quick",
            RunPreset::Smoke => "smoke",
        }
    }
}

impl std::fmt::Display for RunPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for RunPreset {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        RunPreset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown preset `{s}` (headline, study, quick, smoke)"))
    }
}

/// The stages a sharded run can be asked for ([`RunOptions::only`]); the rest (forecast,
/// tables, summary, report) belong to the merging run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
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

/// Logged names of the full study's learner stages.
const ACTORS: &str = "imagined actors";
const REACTIVE: &str = "reactive BC + IQL";

impl Stage {
    /// Every stage, in pipeline order.
    pub const ALL: [Stage; 7] = [
        Stage::Collect,
        Stage::WorldModels,
        Stage::Actors,
        Stage::Reactive,
        Stage::Evaluate,
        Stage::Branches,
        Stage::Stress,
    ];

    /// The name on the command line (`--stage`).
    pub fn arg(self) -> &'static str {
        match self {
            Stage::Collect => "collect",
            Stage::WorldModels => "world-models",
            Stage::Actors => "actors",
            Stage::Reactive => "reactive",
            Stage::Evaluate => "evaluate",
            Stage::Branches => "branches",
            Stage::Stress => "stress",
        }
    }

    /// The stage a logged stage name belongs to.
    fn of_log_name(name: &str) -> Option<Stage> {
        Some(match name {
            "collect" => Stage::Collect,
            "world models" => Stage::WorldModels,
            ACTORS => Stage::Actors,
            REACTIVE => Stage::Reactive,
            n if n.starts_with("evaluate") => Stage::Evaluate,
            "branches" => Stage::Branches,
            "stress" => Stage::Stress,
            _ => return None,
        })
    }
}

impl std::str::FromStr for Stage {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Stage::ALL
            .into_iter()
            .find(|x| x.arg() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Stage::ALL.iter().map(|x| x.arg()).collect();
                format!("unknown stage `{s}` ({})", names.join(", "))
            })
    }
}

/// What a preset runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The preset.
    pub preset: RunPreset,
    /// Collection preset (`vtlift collect --preset`).
    pub collect_preset: Preset,
    /// Each learner's own `--preset` and the forecast's.
    pub learner_preset: Preset,
    /// World models trained, as (modality, seed).
    pub world_models: Vec<(Modality, u64)>,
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

const SEEDS: [u64; 3] = [0, 1, 2];
/// Seed of the synthetic residual bank of the stress stage (`vtlift stress`'s default).
const STRESS_BANK_SEED: u64 = 17;

/// The headline's four policies: the study's central comparison.
pub const HEADLINE_METHODS: &str = "script,ffb,reactive-guard,model-guard-s0";

/// Every (modality, seed) the full study trains, vision first.
fn all_world_models() -> Vec<(Modality, u64)> {
    Modality::ALL
        .iter()
        .flat_map(|&m| SEEDS.iter().map(move |&s| (m, s)))
        .collect()
}

/// What `preset` runs.
pub fn plan(preset: RunPreset) -> Plan {
    let full =
        |collect_preset, learner_preset, per_domain, resamples, comparable, branch_conditions| {
            Plan {
                preset,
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
    match preset {
        // The study's headline in minutes: its data, one VT and one vision world model at
        // its budget, the model-assisted selector against its bases on all 120 conditions.
        RunPreset::Headline => Plan {
            preset,
            collect_preset: Preset::Study,
            learner_preset: Preset::Study,
            world_models: vec![(Modality::Vt, 0), (Modality::V, 0)],
            learners: false,
            methods: HEADLINE_METHODS,
            per_domain: 30,
            branch_conditions: 0,
            stress: false,
            resamples: 2000,
            comparable: true,
        },
        RunPreset::Smoke => full(Preset::Smoke, Preset::Smoke, 1, 200, false, 2),
        RunPreset::Quick => full(Preset::Quick, Preset::Quick, 2, 2000, false, 4),
        RunPreset::Study => full(Preset::Study, Preset::Study, 30, 2000, true, 12),
    }
}

/// The test conditions of a plan: the first `per_domain` of each domain.
pub fn test_conditions(per_domain: usize) -> Vec<Condition> {
    study_test_conditions()
        .into_iter()
        .filter(|c| c.index < per_domain)
        .collect()
}

/// How to run a plan.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The run folder.
    pub out: PathBuf,
    /// Physics engine of every episode.
    pub engine: Engine,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Where stage lines, counts and the learners' logs go.
    pub progress: Progress,
    /// Run only this stage's units (with `shard`, only that shard's), then stop: no stage
    /// log, tables or report. A later full run finds the units done and merges.
    pub only: Option<Stage>,
    /// With `only`: only this shard of its units.
    pub shard: Option<runner::Shard>,
}

/// What a finished full run wrote.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `summary.md`'s text.
    pub summary: String,
    /// The headline comparisons, one line each (empty when its methods did not run).
    pub headline: Vec<String>,
    /// The report's index page.
    pub report: PathBuf,
    /// `eval/` (Tables 1 and 3) and `forecast/` (Table 2).
    pub tables: (PathBuf, PathBuf),
}

/// Runs `plan` into `opts.out`, reusing what is unchanged; `None` after a stage-only run.
pub fn run(plan: &Plan, opts: &RunOptions) -> Result<Option<Outcome>, PipelineError> {
    let out = &opts.out;
    std::fs::create_dir_all(out)
        .map_err(|e| PipelineError::Setup(format!("creating {}: {e}", out.display())))?;
    let mut stages: StagesFile = if out.join("stages.json").exists() {
        read_stages(out)?
    } else {
        StagesFile::new(plan.preset.name())
    };
    if stages.preset != plan.preset.name() {
        return Err(PipelineError::Setup(format!(
            "{} was made by preset `{}`, not `{}`: use another --out",
            out.display(),
            stages.preset,
            plan.preset
        )));
    }
    if opts.only.is_none() {
        stages.upgrade(out)?;
    }
    let t_all = Instant::now();
    let mut ctx = RunDir {
        out: out.clone(),
        threads: opts.threads,
        progress: opts.progress.clone(),
        stages,
        only: opts.only,
        shard: opts.shard,
        started: t_all,
    };
    // A full run logs its sitting at once (one stopped before its first stage ends still
    // counts) and keeps a heartbeat, so that one stopped inside a unit is logged whole.
    let _heartbeat = if opts.only.is_none() {
        ctx.stages.adopt_heartbeat(out);
        let sitting = log::Sitting::now(opts.threads);
        let started = sitting.started_utc.clone();
        ctx.stages.sittings.push(sitting);
        ctx.save()?;
        Some(log::HeartbeatGuard::start(out, started, t_all))
    } else {
        None
    };
    let engine = &opts.engine;
    let lp = plan.learner_preset;

    ctx.stage(
        "collect",
        &[],
        |out| files_with(&out.join("data"), "mcap"),
        |c| {
            let conds = crate::collect::collection_conditions(plan.collect_preset);
            let before = files_with(&c.data(), "mcap").len();
            let recs = crate::collect::collect(
                &conds,
                &c.data(),
                engine.clone(),
                c.threads,
                &c.progress,
                true,
                c.shard,
            )?;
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
                let dir = learn::wm_dir(&c.models(), m, s);
                if c.unit_done("world models", &dir)? {
                    n.1 += 1;
                    continue;
                }
                let job = learn::WmJob {
                    data: c.data(),
                    out: dir.clone(),
                    modality: m,
                    seed: s,
                    preset: lp,
                    threads: c.threads,
                    profile_updates: None,
                };
                learn::world_model(&job, &c.progress)?;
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
        // The pipeline owns its folder: what the current code and models would not
        // reproduce is recomputed.
        let cfg = runner::RunConfig {
            threads: c.threads,
            progress: c.progress.clone(),
            replace: true,
            shard: c.shard,
            ..runner::RunConfig::new(engine.clone(), eval_dir.clone())
        };
        let (_, reuse) = runner::run_protocol_counted(&ms, &conds, &cfg)?;
        Ok((
            reuse.new + reuse.replaced.values().sum::<usize>(),
            reuse.reused,
        ))
    })?;

    if plan.branch_conditions > 0 {
        branches(&mut ctx, plan, engine)?;
    }
    if plan.stress {
        stress(&mut ctx, plan, engine)?;
    }

    if let Some(only) = ctx.only {
        ctx.progress.line(&format!(
            "stage {}{} done; run `vtlift reproduce --preset {} --out {}` without --stage to merge",
            only.arg(),
            ctx.shard.map(|s| format!(" shard {s}")).unwrap_or_default(),
            plan.preset,
            out.display()
        ));
        return Ok(None);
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
            let mut cfg = crate::forecast::ForecastConfig::of(lp);
            cfg.threads = vtlift_models::threads(c.threads);
            let t0 = Instant::now();
            let report = crate::forecast::run_forecast(
                &c.models(),
                &c.data(),
                &c.data().join("test"),
                &forecast_dir,
                &cfg,
                &c.progress,
            )?;
            for line in report.summary_lines() {
                c.progress.line(&line);
            }
            c.progress.line(&format!(
                "wrote {}/table2.md, table2.csv, forecast.json in {:.1} s",
                forecast_dir.display(),
                t0.elapsed().as_secs_f64()
            ));
            Ok((1, 0))
        },
    )?;

    // Tables 1 and 3 from the records as they are on disk now.
    ctx.progress.line("== tables");
    let headline = write_tables(plan, out, &eval_dir)?;
    let summary = summary::markdown(
        &ctx,
        plan,
        &headline,
        &eval_dir,
        &forecast_dir,
        t_all.elapsed().as_secs_f64(),
    )
    .map_err(|e| PipelineError::Stage {
        stage: "summary".into(),
        source: e,
    })?;
    write_atomic(out.join("summary.md"), summary.as_bytes())?;
    let report = crate::explorer::write_run_report(out, engine.clone(), 1).map_err(|e| {
        PipelineError::Stage {
            stage: "report".into(),
            source: format!("writing the report: {e}").into(),
        }
    })?;
    ctx.save()?;
    Ok(Some(Outcome {
        summary,
        headline,
        report,
        tables: (eval_dir, forecast_dir),
    }))
}

/// The plan of an existing run folder: the preset its `stages.json` names.
pub fn plan_of(run_dir: &Path) -> Result<Plan, PipelineError> {
    plan_of_log(run_dir, &read_stages(run_dir)?)
}

/// The plan of the preset a stage log names.
pub fn plan_of_log(run_dir: &Path, stages: &StagesFile) -> Result<Plan, PipelineError> {
    let preset = stages
        .preset
        .parse()
        .map_err(|e| PipelineError::Setup(format!("{}/stages.json: {e}", run_dir.display())))?;
    Ok(plan(preset))
}

/// The stage log (`stages.json`) of a run folder.
pub fn read_stages(run_dir: &Path) -> Result<StagesFile, PipelineError> {
    let path = run_dir.join("stages.json");
    let bad = |e: String| PipelineError::Setup(format!("reading {}: {e}", path.display()));
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| bad(e.to_string()))
}

/// Tables 1 and 3 and the seed table (md, csv, tex) of the run folder `run_dir`, written into
/// `out` from its `eval/episodes.jsonl` exactly as the pipeline writes them (what `vtlift
/// tables` reruns to check a published run); returns the headline comparisons.
pub fn write_tables(plan: &Plan, run_dir: &Path, out: &Path) -> Result<Vec<String>, PipelineError> {
    let failed = |source: BoxError| PipelineError::Stage {
        stage: "tables".into(),
        source,
    };
    let records = runner::read_episodes(&run_dir.join("eval").join("episodes.jsonl"))
        .map_err(|e| failed(e.into()))?;
    std::fs::create_dir_all(out)
        .map_err(|e| failed(format!("creating {}: {e}", out.display()).into()))?;
    // Every record of a run names the engine it ran on.
    let backend = records.first().map_or("none", |r| r.backend.as_str());
    crate::tables::write_table_files(
        &records,
        out,
        backend,
        plan.resamples,
        false,
        plan.comparable,
    )?;
    crate::tables::imagined::write_imagined(&records, run_dir, out).map_err(failed)?;
    let groups = crate::tables::group_outcomes(&records);
    Ok(crate::tables::headline(
        &groups,
        plan.resamples,
        crate::stats::bootstrap::STUDY_BOOTSTRAP_SEED,
    ))
}

/// The imagined actors (WM-BC, WM-RL) and the reactive BC + IQL learners of every world model
/// and seed (the full study's learners).
fn learners(ctx: &mut RunDir, lp: Preset) -> Result<(), PipelineError> {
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
                let stages = match (c.unit_done(ACTORS, &bc)?, c.unit_done(ACTORS, &rl)?) {
                    (true, true) => {
                        n.1 += 2;
                        continue;
                    }
                    (true, false) => {
                        n.1 += 1;
                        n.0 += 1;
                        vec![ActorStage::Rl]
                    }
                    _ => {
                        n.0 += 2;
                        vec![ActorStage::Bc, ActorStage::Rl]
                    }
                };
                let job = learn::ActorJob {
                    wm: learn::wm_dir(&c.models(), m, s),
                    stages,
                    seed: s,
                    data: c.data(),
                    out: c.models(),
                    bc: None,
                    preset: lp,
                    threads: c.threads,
                    profile_updates: None,
                };
                learn::actors(&job, &c.progress)?;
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
                let job = learn::ReactiveJob {
                    modality: m,
                    seed: s,
                    data: c.data(),
                    out: c.models(),
                    config: vtlift_models::reactive::ReactiveConfig::of(lp),
                    threads: c.threads,
                };
                learn::reactive(&job, &c.progress)?;
                for d in &dirs {
                    c.unit_finished(REACTIVE, d)?;
                }
                n.0 += 2;
            }
            Ok(n)
        },
    )
}

/// Figure 2's executed branches on the first branch conditions of the plan.
fn branches(ctx: &mut RunDir, plan: &Plan, engine: &Engine) -> Result<(), PipelineError> {
    let branch_dir = ctx.out.join("branches");
    ctx.stage(
        "branches",
        &["world models"],
        |out| entries(&out.join("branches"), |p| p.is_file()),
        |c| {
            let conds = vtlift_sim::condition::study_branch_conditions();
            let conds = &conds[..plan.branch_conditions.min(conds.len())];
            let cfg = crate::branches::ExecConfig {
                threads: c.threads,
                progress: c.progress.clone(),
                backend: engine.clone(),
                units: Some(branch_dir.join("units")),
                shard: c.shard,
                ..Default::default()
            };
            if c.shard.is_some() {
                let d = crate::branches::execute_all(conds, &cfg)?;
                return Ok((d.conditions.len(), 0));
            }
            let mut predictors = crate::branches::persistence_predictors();
            predictors.extend(crate::branches::world_model_predictors(&c.models())?);
            crate::branches::run_branches(conds, &cfg, &predictors, &branch_dir)?;
            Ok((conds.len(), 0))
        },
    )
}

/// The stress test of the study's 11 configurations on the plan's ID test conditions.
fn stress(ctx: &mut RunDir, plan: &Plan, engine: &Engine) -> Result<(), PipelineError> {
    let stress_dir = ctx.out.join("stress");
    ctx.stage(
        "stress",
        &["world models", ACTORS, REACTIVE],
        |out| entries(&out.join("stress"), |p| p.is_file()),
        |c| -> Result<Counts, BoxError> {
            use crate::stress;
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
                progress: c.progress.clone(),
                resamples: plan.resamples,
                replace: true,
                shard: c.shard,
                ..stress::StressConfig::study(engine.clone(), &stress_dir)
            };
            if c.shard.is_some() {
                let n = stress::run::run_shard(&methods, &conds, &bank, &cfg)?;
                return Ok((2 * n, 0));
            }
            let s = stress::run_experiment(&methods, &conds, &bank, &cfg)?;
            Ok((2 * s.executions, 0))
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 24: the headline is the study's data, one VT and one vision world model at the
    /// study's budget, and the four policies of its central comparison on all 120 conditions.
    #[test]
    fn the_headline_plan_is_the_studys_central_comparison() {
        let p = plan(RunPreset::Headline);
        assert_eq!(p.collect_preset, Preset::Study);
        assert_eq!(
            crate::collect::collection_conditions(p.collect_preset).len(),
            336
        );
        assert_eq!(p.learner_preset, Preset::Study);
        assert_eq!(p.world_models, vec![(Modality::Vt, 0), (Modality::V, 0)]);
        assert!(!p.learners);
        let ms = methods::study_methods();
        let names: Vec<&str> = p.methods.split(',').collect();
        assert_eq!(names, ["script", "ffb", "reactive-guard", "model-guard-s0"]);
        assert!(names.iter().all(|n| ms.iter().any(|m| m == n)));
        assert_eq!(test_conditions(p.per_domain).len(), 120);
        assert!(p.comparable && not_evidence(&p).is_none());
        assert_eq!(p.resamples, 2000);
    }

    #[test]
    fn small_presets_say_they_are_not_evidence() {
        for preset in [RunPreset::Smoke, RunPreset::Quick] {
            let p = plan(preset);
            assert!(!p.comparable && p.learners && p.methods == "study");
            assert!(not_evidence(&p).unwrap().contains("NOT EVIDENCE"));
        }
        let s = plan(RunPreset::Study);
        assert!(s.comparable && s.world_models.len() == 6 && s.per_domain == 30);
        assert_eq!(
            s.world_models[..4],
            [
                (Modality::V, 0),
                (Modality::V, 1),
                (Modality::V, 2),
                (Modality::Vt, 0)
            ]
        );
    }

    #[test]
    fn presets_and_stages_parse_from_their_names() {
        for p in RunPreset::ALL {
            assert_eq!(p.name().parse::<RunPreset>(), Ok(p));
        }
        let e = "huge".parse::<RunPreset>().unwrap_err();
        assert!(
            e.contains("unknown preset `huge` (headline, study, quick, smoke)"),
            "{e}"
        );
        for s in Stage::ALL {
            assert_eq!(s.arg().parse::<Stage>(), Ok(s));
        }
        assert!("train"
            .parse::<Stage>()
            .unwrap_err()
            .contains("world-models"));
        // Every stage a sharded run can ask for is a logged stage name of the pipeline.
        for (name, s) in [
            ("collect", Stage::Collect),
            ("world models", Stage::WorldModels),
            (ACTORS, Stage::Actors),
            (REACTIVE, Stage::Reactive),
            ("evaluate 34 policies", Stage::Evaluate),
            ("branches", Stage::Branches),
            ("stress", Stage::Stress),
        ] {
            assert_eq!(Stage::of_log_name(name), Some(s));
        }
        assert_eq!(Stage::of_log_name("forecast"), None);
    }
}

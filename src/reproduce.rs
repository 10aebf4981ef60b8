//! `vtlift reproduce`: the whole study as one command.
//!
//! collect → world models (V/VT × seeds 0–2) → WM-BC and WM-RL on each → reactive BC + IQL
//! (V/VT × seeds) → the 34 policies on the test conditions → forecasts (Table 2) → Tables 1
//! and 3 from `episodes.jsonl`, and `summary.md`.
//!
//! Layout of `OUT`: `data/` (MCAP recordings), `models/` (one directory per network, the
//! names `vtlift eval --models` reads), `eval/` (records, `episodes.jsonl`, Tables 1 and 3),
//! `forecast/` (Table 2), `stages.json` (what ran, for how long) and `summary.md`.
//!
//! Reuse: a finished model (its sidecar exists) is never retrained, finished episodes are
//! never rerun, and a stage logged as finished in `stages.json` is skipped. The tables are
//! always rebuilt from `eval/episodes.jsonl`, so they show exactly what the records say.
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde::{Deserialize, Serialize};
use vtlift_eval::report::write_atomic;
use vtlift_eval::{methods, runner};
use vtlift_sim::condition::{study_test_conditions, Condition};

#[derive(Args)]
pub struct ReproduceArgs {
    /// smoke: every stage in about a minute (CI); quick: real small training, under 15
    /// minutes on 2 cores; study: the study's data, training budgets and 120 test conditions.
    #[arg(long, default_value = "quick")]
    pub preset: String,
    /// Output directory (default `runs/<preset>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Physics engine: rapier or mujoco (needs `--features mujoco`).
    #[arg(long, default_value = "rapier")]
    pub backend: String,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// No progress bars (stage lines still go to stderr).
    #[arg(long)]
    pub quiet: bool,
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
}

#[derive(Default, Serialize, Deserialize)]
struct StagesFile {
    preset: String,
    stages: Vec<StageLog>,
}

/// What a preset runs.
struct Plan {
    /// Name passed to each learner's own `--preset`.
    learner_preset: &'static str,
    /// Test conditions per domain, the first in protocol order.
    per_domain: usize,
    /// Bootstrap resamples of the tables.
    resamples: usize,
}

fn plan(preset: &str) -> Result<Plan> {
    Ok(match preset {
        "smoke" => Plan {
            learner_preset: "smoke",
            per_domain: 1,
            resamples: 200,
        },
        "quick" => Plan {
            learner_preset: "quick",
            per_domain: 2,
            resamples: 2000,
        },
        "study" => Plan {
            learner_preset: "study",
            per_domain: 30,
            resamples: 2000,
        },
        p => bail!("unknown preset `{p}` (smoke, quick, study)"),
    })
}

const MODALITIES: [&str; 2] = ["v", "vt"];
const SEEDS: [u64; 3] = [0, 1, 2];

struct Ctx {
    out: PathBuf,
    preset: String,
    threads: usize,
    quiet: bool,
    stages: StagesFile,
}

impl Ctx {
    fn data(&self) -> PathBuf {
        self.out.join("data")
    }
    fn models(&self) -> PathBuf {
        self.out.join("models")
    }
    fn finished(&self, name: &str) -> Option<&StageLog> {
        self.stages.stages.iter().find(|s| s.name == name)
    }
    /// Runs `body` unless the stage is logged as finished; logs it when it returns.
    fn stage(
        &mut self,
        name: &str,
        body: impl FnOnce(&Ctx) -> Result<(usize, usize)>,
    ) -> Result<()> {
        if let Some(s) = self.finished(name) {
            eprintln!("== {name}: finished earlier ({:.1} s), reused", s.wall_s);
            return Ok(());
        }
        eprintln!("== {name}");
        let t0 = Instant::now();
        let (produced, reused) = body(self).with_context(|| format!("stage `{name}`"))?;
        let log = StageLog {
            name: name.into(),
            wall_s: t0.elapsed().as_secs_f64(),
            produced,
            reused,
        };
        eprintln!(
            "== {name}: {produced} produced, {reused} reused, {:.1} s",
            log.wall_s
        );
        self.stages.stages.push(log);
        let path = self.out.join("stages.json");
        write_atomic(
            &path,
            serde_json::to_string_pretty(&self.stages)?.as_bytes(),
        )?;
        Ok(())
    }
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
    let backend = vtlift_sim::backend::BackendKind::parse(&a.backend)
        .with_context(|| format!("unknown backend `{}` (rapier or mujoco)", a.backend))?;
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
    };
    let lp = plan.learner_preset;

    ctx.stage("collect", |c| {
        let conds = crate::protocol_cmd::collection_conditions(&c.preset)?;
        let before = count_files(&c.data(), "mcap");
        let recs =
            vtlift_eval::collect::collect(&conds, &c.data(), backend, c.threads, !c.quiet, true)
                .map_err(anyhow::Error::msg)?;
        Ok((recs.len().saturating_sub(before), before.min(recs.len())))
    })?;

    ctx.stage("world models", |c| {
        let mut n = (0, 0);
        for m in MODALITIES {
            for s in SEEDS {
                let dir = c.models().join(format!("wm-{m}-s{s}"));
                if dir.join("model.json").exists() {
                    n.1 += 1;
                    continue;
                }
                crate::train_wm::run(crate::train_wm::WmArgs {
                    modality: m.into(),
                    seed: s,
                    data: c.data(),
                    out: dir,
                    preset: lp.into(),
                    threads: c.threads,
                    profile_updates: None,
                    quiet: c.quiet,
                })?;
                n.0 += 1;
            }
        }
        Ok(n)
    })?;

    ctx.stage("imagined actors", |c| {
        let mut n = (0, 0);
        for m in MODALITIES {
            for s in SEEDS {
                let done = |stage: &str| {
                    c.models()
                        .join(format!("wm-{stage}-{m}-s{s}"))
                        .join("actor.json")
                        .exists()
                };
                let mode = match (done("bc"), done("rl")) {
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
                    preset: lp.into(),
                    threads: c.threads,
                    profile_updates: None,
                    quiet: c.quiet,
                })?;
            }
        }
        Ok(n)
    })?;

    ctx.stage("reactive BC + IQL", |c| {
        let mut n = (0, 0);
        for m in MODALITIES {
            for s in SEEDS {
                let done = ["bc", "iql"].iter().all(|algo| {
                    c.models()
                        .join(format!("{algo}-{m}-s{s}"))
                        .join("reactive.json")
                        .exists()
                });
                if done {
                    n.1 += 2;
                    continue;
                }
                crate::train_reactive::run(crate::train_reactive::ReactiveArgs {
                    modality: m.into(),
                    seed: s,
                    data: c.data(),
                    out: c.models(),
                    preset: lp.into(),
                    threads: c.threads,
                    bc_updates: None,
                    iql_updates: None,
                    batch: None,
                    quiet: c.quiet,
                })?;
                n.0 += 2;
            }
        }
        Ok(n)
    })?;

    let eval_dir = out.join("eval");
    ctx.stage("evaluate 34 policies", |c| {
        let ms = methods::resolve_with("study", Some(&c.models()))?;
        let conds = test_conditions(plan.per_domain);
        let before = count_files(&eval_dir.join("records"), "json");
        // reproduce owns its folder: what the current code and models would not reproduce
        // is recomputed.
        let cfg = runner::RunConfig {
            threads: c.threads,
            progress: !c.quiet,
            replace: true,
            ..runner::RunConfig::new(backend, eval_dir.clone())
        };
        let recs = runner::run_protocol(&ms, &conds, &cfg)?;
        Ok((recs.len().saturating_sub(before), before.min(recs.len())))
    })?;

    let forecast_dir = out.join("forecast");
    ctx.stage("forecast", |c| {
        crate::forecast_cmd::run(crate::forecast_cmd::ForecastArgs {
            models: c.models(),
            data: c.data(),
            test_data: None,
            out: forecast_dir.clone(),
            preset: lp.into(),
            threads: c.threads,
            quiet: c.quiet,
        })?;
        Ok((1, 0))
    })?;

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
    )?;
    let summary = summary_markdown(
        &ctx,
        &eval_dir,
        &forecast_dir,
        t_all.elapsed().as_secs_f64(),
    )?;
    write_atomic(out.join("summary.md"), summary.as_bytes())?;
    println!("{summary}");
    eprintln!("wrote {}", out.join("summary.md").display());
    Ok(())
}

fn count_files(dir: &Path, ext: &str) -> usize {
    fn walk(dir: &Path, ext: &str) -> usize {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return 0;
        };
        rd.flatten()
            .map(|e| {
                let p = e.path();
                if p.is_dir() {
                    walk(&p, ext)
                } else {
                    usize::from(p.extension().is_some_and(|x| x == ext))
                }
            })
            .sum()
    }
    walk(dir, ext)
}

fn summary_markdown(
    ctx: &Ctx,
    eval_dir: &Path,
    forecast_dir: &Path,
    this_run_s: f64,
) -> Result<String> {
    let mut s = format!(
        "# vtlift reproduce --preset {}\n\n## Stages\n\n| stage | wall s | produced | reused |\n|---|---:|---:|---:|\n",
        ctx.preset
    );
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
    ] {
        let body = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        s += &format!("## {title}\n\n{}\n\n", body.trim_end());
    }
    Ok(s)
}

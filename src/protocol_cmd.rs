//! `vtlift eval`, `vtlift episode`, `vtlift collect`: the protocol as commands.
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use vtlift_eval::{collect, conditions, methods, report::write_atomic, runner, table1};
use vtlift_models::Preset;
use vtlift_sim::condition::Domain;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};

#[derive(Args)]
pub struct EvalArgs {
    /// Comma-separated methods (fixed: script, ffb, reactive, reactive-guard).
    #[arg(long, default_value = "script,ffb,reactive,reactive-guard")]
    pub methods: String,
    /// Condition set: study-test, study-test:DOMAIN, study-branch, sample:DOMAIN:SEED:COUNT or a CSV.
    #[arg(long, default_value = "study-test")]
    pub conditions: String,
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
    /// Output directory (episodes.jsonl, per-episode records, tables).
    #[arg(long)]
    pub out: PathBuf,
    /// Directory of trained models (for learned and model-assisted methods).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Worker threads (0: all cores; at most 1,024).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Bootstrap resamples (1 to 1,000,000).
    #[arg(long, default_value_t = 2000, value_parser = crate::args::resamples)]
    pub resamples: usize,
    /// Recompute and overwrite stored records this run would not reproduce (another
    /// checkpoint, condition, physics or code version) instead of stopping.
    #[arg(long)]
    pub replace: bool,
    /// Run only shard I of N of the method × condition executions and write their records,
    /// not `episodes.jsonl` or tables (see `vtlift plan`); rerun without it to merge.
    #[arg(long, value_name = "I/N", value_parser = crate::args::shard)]
    pub shard: Option<vtlift_eval::runner::Shard>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn eval(a: EvalArgs) -> Result<()> {
    let engine = a.engine.engine()?;
    let conds = conditions::resolve(&a.conditions).map_err(anyhow::Error::msg)?;
    let ms = methods::resolve_with(&a.methods, a.models.as_deref())?;
    vtlift_files::check_output_dir(&a.out)?;
    let cfg = runner::RunConfig {
        threads: a.threads,
        progress: crate::progress::bars(a.quiet),
        replace: a.replace,
        shard: a.shard,
        ..runner::RunConfig::new(engine.clone(), a.out.clone())
    };
    let t0 = std::time::Instant::now();
    let records = runner::run_protocol(&ms, &conds, &cfg)?;
    eprintln!(
        "{} executions in {:.1} s",
        records.len(),
        t0.elapsed().as_secs_f64()
    );
    if let Some(s) = a.shard {
        eprintln!("shard {s}: records written; run without --shard to merge and tabulate");
        return Ok(());
    }
    // The study's numbers go beside ours only on its own test conditions.
    let comparable = a.conditions == "study-test";
    write_tables(&records, &a.out, engine.name(), a.resamples, comparable)
}

/// Table 1 and the contrasts from records: printed, and written as md/csv/tex into `out`.
pub fn write_tables(
    records: &[vtlift_sim::episode::EpisodeRecord],
    out: &std::path::Path,
    backend: &str,
    resamples: usize,
    comparable: bool,
) -> Result<()> {
    let (t1, t3) = write_table_files(records, out, backend, resamples, true, comparable)?;
    println!("{}", t1.to_markdown());
    println!("{}", t3.to_markdown());
    Ok(())
}

/// Table 1 and the contrasts (Table 3) from records, written as `table1.*` and
/// `contrasts.*` (md, csv, tex) into `out`; returns both. The contrasts are the study's ten
/// where both groups ran, and with `extra` every method against script, FFB and the
/// reactive bases too. The study's rows and columns are shown beside ours only when
/// `comparable` (the study's conditions and training budgets).
pub fn write_table_files(
    records: &[vtlift_sim::episode::EpisodeRecord],
    out: &std::path::Path,
    backend: &str,
    resamples: usize,
    extra: bool,
    comparable: bool,
) -> Result<(vtlift_eval::report::Table, vtlift_eval::report::Table)> {
    let groups = table1::group_outcomes(records);
    let mut t1 = table1::table1(&groups, backend);
    let names: Vec<String> = groups.keys().cloned().collect();
    let mut pairs = Vec::new();
    for i in 0..names.len() {
        for j in 0..names.len() {
            if extra
                && i != j
                && (names[i] != "script")
                && (names[j] == "script" || names[j] == "ffb" || names[j].starts_with("reactive"))
            {
                pairs.push((names[i].clone(), names[j].clone()));
            }
        }
    }
    let mut t3 = table1::contrast_table(
        &groups,
        &pairs,
        resamples,
        vtlift_eval::stats::bootstrap::STUDY_BOOTSTRAP_SEED,
    );
    if !comparable {
        t1.rows.retain(|r| r.get(1).is_none_or(|s| s != "study"));
        t1.drop_columns("source");
        t1.caption = format!("{} Not comparable with the study (smaller budgets or other conditions): its rows are left out.", t1.caption);
        t3.drop_columns("study");
    }
    let seeds = table1::seed_table(records);
    for (name, t) in [("table1", &t1), ("contrasts", &t3), ("seeds", &seeds)] {
        write_atomic(out.join(format!("{name}.md")), t.to_markdown().as_bytes())?;
        write_atomic(out.join(format!("{name}.csv")), t.to_csv().as_bytes())?;
        write_atomic(out.join(format!("{name}.tex")), t.to_latex().as_bytes())?;
    }
    Ok((t1, t3))
}

#[derive(Args)]
pub struct EpisodeArgs {
    /// Method name.
    #[arg(long, default_value = "ffb")]
    pub method: String,
    /// Domain of the study test condition.
    #[arg(long, default_value = "id")]
    pub domain: String,
    /// Index within the domain (0–29).
    #[arg(long, default_value_t = 0)]
    pub index: usize,
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
    /// Print the record as JSON (default: a short summary).
    #[arg(long)]
    pub json: bool,
    /// Also write the episode as an MCAP recording.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Also write the camera frames as PNGs into this directory.
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// Also write the episode as a self-contained explorer page (HTML).
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Directory of trained models (for learned and model-assisted methods).
    #[arg(long)]
    pub models: Option<PathBuf>,
}

pub fn episode(a: EpisodeArgs) -> Result<()> {
    let domain =
        Domain::parse(&a.domain).with_context(|| format!("unknown domain `{}`", a.domain))?;
    let c = vtlift_sim::condition::study_test_conditions()
        .into_iter()
        .find(|c| c.domain == domain && c.index == a.index)
        .with_context(|| format!("no study condition {}:{}", a.domain, a.index))?;
    let m = methods::resolve_with(&a.method, a.models.as_deref())?
        .pop()
        .context("no method given")?;
    let mut env = LiftEnv::new(a.engine.engine()?, false)?;
    let mut p = m.policy().map_err(anyhow::Error::msg)?;
    for f in a.record.iter().chain(&a.html) {
        vtlift_files::check_output_file(f)?;
    }
    let want_traj = a.record.is_some() || a.frames.is_some() || a.html.is_some();
    // A page gets the close-up and, for a learned policy, the reactive base beside it.
    let ep = if a.html.is_some() {
        vtlift_eval::explorer::run_for_page(&mut env, p.as_mut(), &c, &m.group)
            .map_err(anyhow::Error::msg)?
    } else {
        run_episode(
            &mut env,
            p.as_mut(),
            &c,
            RunOptions {
                trajectory: want_traj,
                group: Some(m.group.clone()),
                ..Default::default()
            },
        )?
    };
    if let (Some(path), Some(t)) = (&a.record, &ep.trajectory) {
        vtlift_sim::record::write_mcap(t, path)?;
        eprintln!("recorded {}", path.display());
    }
    if let (Some(dir), Some(t)) = (&a.frames, &ep.trajectory) {
        let n =
            vtlift_eval::frames::write_frames(dir, &t.observations).map_err(anyhow::Error::msg)?;
        eprintln!("wrote {n} frames to {}", dir.display());
    }
    if let (Some(path), Some(t)) = (&a.html, &ep.trajectory) {
        let page = vtlift_eval::explorer::explorer_html(
            &format!("vtlift episode: {} on {}", ep.record.method, c.episode_id),
            &[vtlift_eval::explorer::ExplorerEpisode {
                label: ep.record.method.clone(),
                trajectory: t,
                record: &ep.record,
                ghost: None,
            }],
        )
        .map_err(anyhow::Error::msg)?;
        write_atomic(path, page.as_bytes())?;
        eprintln!("wrote {}", path.display());
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&ep.record)?);
    } else {
        let o = &ep.record.outcome;
        println!(
            "{} {} on {} ({}): joint_success {} strict_lift {} force_violation {} peak_n {:.2} (setup {:.2}, intervention {:.2}, lowering {:.2}) max_height_m {:.3}",
            ep.record.method, c.episode_id, ep.record.backend, c.geometry, o.joint_success, o.strict_lift, o.force_violation, o.peak_n, o.setup_peak_n, o.intervention_peak_n, o.lower_peak_n, o.max_height_m
        );
    }
    Ok(())
}

#[derive(Args)]
pub struct CollectArgs {
    /// Output directory for the MCAP recordings.
    #[arg(long)]
    pub out: PathBuf,
    /// smoke: 8 episodes (4 train, 2 val, 2 calibration); study: the 336 collection episodes.
    #[arg(long, default_value = "smoke", value_parser = crate::args::preset)]
    pub preset: vtlift_models::Preset,
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
    /// Worker threads (0: all cores; at most 1,024).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Re-record recordings this run would not reproduce instead of stopping.
    #[arg(long)]
    pub replace: bool,
    /// Record only shard I of N (see `vtlift plan`); without it, every episode and the
    /// merged `collection.jsonl`.
    #[arg(long, value_name = "I/N", value_parser = crate::args::shard)]
    pub shard: Option<vtlift_eval::runner::Shard>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The collection conditions of a preset.
pub fn collection_conditions(preset: Preset) -> Vec<vtlift_sim::condition::Condition> {
    let all = vtlift_sim::condition::study_collection_conditions();
    let per = match preset {
        Preset::Study => return all,
        Preset::Quick => [24, 6, 6],
        Preset::Smoke => [4, 2, 2],
    };
    ["train", "val", "calibration"]
        .iter()
        .zip(per)
        .flat_map(|(s, n)| all.iter().filter(move |c| c.split == *s).take(n).cloned())
        .collect()
}

pub fn collect_cmd(a: CollectArgs) -> Result<()> {
    let conds = collection_conditions(a.preset);
    let engine = a.engine.engine()?;
    let t0 = std::time::Instant::now();
    let recs = collect::collect(
        &conds,
        &a.out,
        engine,
        a.threads,
        &crate::progress::bars(a.quiet),
        a.replace,
        a.shard,
    )
    .map_err(anyhow::Error::msg)?;
    let lifted = recs.iter().filter(|r| r.outcome.strict_lift).count();
    eprintln!(
        "{} episodes in {} ({} strict lifts) in {:.1} s",
        recs.len(),
        a.out.display(),
        lifted,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

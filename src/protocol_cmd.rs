//! `vtlift eval`, `vtlift episode`, `vtlift collect`: the protocol as commands.
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use vtlift_eval::{collect, conditions, methods, report::write_atomic, runner, tables};
use vtlift_sim::condition::Domain;
use vtlift_sim::env::LiftEnv;
use vtlift_sim::episode::{run_episode, RunOptions};

#[derive(Args)]
pub struct EvalArgs {
    /// Comma-separated methods (fixed: script, ffb, reactive, reactive-guard).
    #[arg(long, default_value = "script,ffb,reactive,reactive-guard")]
    pub methods: String,
    /// Condition set: study-test, study-test:DOMAIN, study-branch, sample:DOMAIN:SEED:COUNT or a CSV; several joined by `+` are their union.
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
    /// Bootstrap resamples (1 to 1,000,000).
    #[arg(long, default_value_t = 2000, value_parser = crate::args::resamples)]
    pub resamples: usize,
    #[command(flatten)]
    pub run: crate::args::RunArgs,
}

pub fn eval(a: EvalArgs) -> Result<()> {
    let engine = a.engine.engine()?;
    let conds = conditions::resolve(&a.conditions)?;
    let ms = methods::resolve_with(&a.methods, a.models.as_deref())?;
    vtlift_files::check_output_dir(&a.out)?;
    let cfg = runner::RunConfig {
        threads: a.run.threads,
        progress: crate::progress::bars(a.run.quiet),
        replace: a.run.replace,
        shard: a.run.shard,
        ..runner::RunConfig::new(engine.clone(), a.out.clone())
    };
    let t0 = std::time::Instant::now();
    let records = runner::run_protocol(&ms, &conds, &cfg)?;
    eprintln!(
        "{} executions in {:.1} s",
        records.len(),
        t0.elapsed().as_secs_f64()
    );
    if let Some(s) = a.run.shard {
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
    let (t1, t3) = tables::write_table_files(records, out, backend, resamples, true, comparable)?;
    println!("{}", t1.to_markdown());
    println!("{}", t3.to_markdown());
    Ok(())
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
    let mut p = m.policy()?;
    for f in a.record.iter().chain(&a.html) {
        vtlift_files::check_output_file(f)?;
    }
    let want_traj = a.record.is_some() || a.frames.is_some() || a.html.is_some();
    // A page gets the close-up and, for a learned policy, the reactive base beside it.
    let ep = if a.html.is_some() {
        vtlift_eval::explorer::run_for_page(&mut env, p.as_mut(), &c, &m.group)?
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
        let n = vtlift_eval::frames::write_frames(dir, &t.observations)?;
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
        )?;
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
    #[command(flatten)]
    pub run: crate::args::RunArgs,
}

pub fn collect_cmd(a: CollectArgs) -> Result<()> {
    let conds = collect::collection_conditions(a.preset);
    let engine = a.engine.engine()?;
    let t0 = std::time::Instant::now();
    let recs = collect::collect(
        &conds,
        &a.out,
        engine,
        a.run.threads,
        &crate::progress::bars(a.run.quiet),
        a.run.replace,
        a.run.shard,
    )?;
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

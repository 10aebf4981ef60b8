//! `vtlift branches`: the executed alternative-action diagnostic (study §V-C, Figure 2).
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use vtlift_eval::branches::{self, ExecConfig};

#[derive(Args)]
pub struct BranchesArgs {
    /// Output directory (branches.csv, summary.json, figure2.svg, figure2_height.svg,
    /// comparison.md).
    #[arg(long)]
    pub out: PathBuf,
    /// Directory of trained world models (each sub-directory with a model.json); without
    /// it only the persistence predictors run.
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Condition set (see `vtlift eval --help`); the study uses its 12 branch environments.
    #[arg(long, default_value = "study-branch")]
    pub conditions: String,
    /// Comma-separated prefix lengths (branch steps).
    #[arg(long, default_value = "44,78,112")]
    pub prefixes: String,
    /// Execute only shard I of N of the conditions (`slurm`: the array task's) into
    /// `OUT/units/`; rerun without it to merge, score and plot.
    #[arg(long, value_name = "I/N", value_parser = crate::args::shard)]
    pub shard: Option<vtlift_eval::runner::Shard>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: BranchesArgs) -> Result<()> {
    vtlift_files::check_output_dir(&a.out)?;
    let conditions = vtlift_eval::conditions::resolve(&a.conditions)?;
    let prefixes = a
        .prefixes
        .split(',')
        .map(|s| s.trim().parse::<usize>())
        .collect::<std::result::Result<Vec<_>, _>>()
        .with_context(|| format!("--prefixes `{}`", a.prefixes))?;
    let mut predictors = branches::persistence_predictors();
    if let Some(dir) = &a.models {
        predictors.extend(branches::world_model_predictors(dir)?);
    }
    let cfg = ExecConfig {
        prefixes,
        threads: a.threads,
        progress: crate::progress::bars(a.quiet),
        units: Some(a.out.join("units")),
        shard: a.shard,
        ..ExecConfig::default()
    };
    let t0 = std::time::Instant::now();
    if let Some(s) = a.shard {
        let data = branches::execute_all(&conditions, &cfg)?;
        eprintln!(
            "shard {s}: {} branches on {} conditions in {:.1} s; run without --shard to merge",
            data.branches.len(),
            data.conditions.len(),
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let summary = branches::run_branches(&conditions, &cfg, &predictors, &a.out)?;
    eprintln!(
        "{} branches ({} distinct) on {} conditions in {:.1} s; outputs in {}",
        summary.branches,
        summary.distinct_branches,
        summary.conditions,
        t0.elapsed().as_secs_f64(),
        a.out.display()
    );
    println!(
        "{}",
        std::fs::read_to_string(a.out.join("comparison.md")).unwrap_or_default()
    );
    Ok(())
}

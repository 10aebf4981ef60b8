//! `vtlift report RUN_DIR`: the run as one self-contained HTML page with episode explorers.
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct ReportArgs {
    /// A `vtlift reproduce` output folder (or a `vtlift eval` one).
    pub run_dir: PathBuf,
    /// Conditions with explorer pages: those on which the methods disagree most.
    #[arg(long, default_value_t = 2)]
    pub episodes: usize,
    /// Physics engine the episodes are re-run on (the run's own).
    #[arg(long, default_value = "rapier")]
    pub backend: String,
}

pub fn run(a: ReportArgs) -> Result<()> {
    let backend = vtlift_sim::backend::BackendKind::parse(&a.backend)
        .with_context(|| format!("unknown backend `{}` (rapier or mujoco)", a.backend))?;
    let path = vtlift_eval::explorer::write_run_report(&a.run_dir, backend, a.episodes)
        .map_err(anyhow::Error::msg)?;
    println!("Open {} in a browser (offline).", path.display());
    Ok(())
}

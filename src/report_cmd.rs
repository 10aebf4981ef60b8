//! `vtlift report RUN_DIR`: the run as one self-contained HTML page with episode explorers.
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct ReportArgs {
    /// A `vtlift reproduce` output folder (or a `vtlift eval` one).
    pub run_dir: PathBuf,
    /// Conditions with explorer pages: those on which the methods disagree most.
    #[arg(long, default_value_t = 2)]
    pub episodes: usize,
    /// The engine (and rapier settings) the episodes are re-run on: the run's own.
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
}

pub fn run(a: ReportArgs) -> Result<()> {
    let path = vtlift_eval::explorer::write_run_report(&a.run_dir, a.engine.engine()?, a.episodes)?;
    println!("Open {} in a browser (offline).", path.display());
    Ok(())
}

//! `vtlift diff`: the same episodes on rapier and MuJoCo, compared (needs `--features mujoco`).
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct DiffArgs {
    /// Comma-separated methods.
    #[arg(long, default_value = "script,ffb,reactive")]
    pub methods: String,
    /// Condition set (see `vtlift eval --help`).
    #[arg(long, default_value = "study-test")]
    pub conditions: String,
    /// Output directory (summary.json, rows.csv, episodes_ENGINE.jsonl, traces/*.svg).
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = crate::args::threads)]
    pub threads: usize,
    /// Force-trace figures per method (first conditions of the set).
    #[arg(long, default_value_t = 3)]
    pub traces: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: DiffArgs) -> Result<()> {
    if !cfg!(feature = "mujoco") {
        anyhow::bail!(
            "`vtlift diff` compares against MuJoCo: rebuild with `--features mujoco` after `eval \"$(bash scripts/get_mujoco.sh)\"`"
        );
    }
    vtlift_files::check_output_dir(&a.out)?;
    let ms = vtlift_eval::methods::resolve(&a.methods)?;
    let conds = vtlift_eval::conditions::resolve(&a.conditions).map_err(anyhow::Error::msg)?;
    let t0 = std::time::Instant::now();
    let s = vtlift_eval::diff::run_diff(&ms, &conds, &a.out, a.threads, a.traces, !a.quiet)
        .map_err(anyhow::Error::msg)?;
    eprintln!(
        "{} pairs in {:.1} s",
        s.episodes,
        t0.elapsed().as_secs_f64()
    );
    println!("{}", serde_json::to_string_pretty(&s)?);
    Ok(())
}

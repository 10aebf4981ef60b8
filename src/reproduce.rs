//! `vtlift reproduce`: the whole study as one command — argument parsing and printing
//! around [`vtlift_eval::pipeline`], which holds the plan, the stages and their reuse.
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use vtlift_eval::pipeline::{self, not_evidence, RunPreset, Stage};
use vtlift_eval::runner;

#[derive(Args)]
pub struct ReproduceArgs {
    /// headline (default): the study's data, one VT and one vision world model at its budget,
    /// Script/FFB/Reactive+guard/Model+guard on the 120 test conditions, forecasts (about 13
    /// minutes on 2 cores); study: the whole study (hours); quick, smoke: every stage at small
    /// budgets (not evidence).
    #[arg(long, default_value = "headline", value_parser = crate::args::run_preset)]
    pub preset: RunPreset,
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
    #[arg(long, value_parser = crate::args::stage())]
    pub stage: Option<Stage>,
    /// With `--stage`: only shard I of N of its units (`slurm`: the array task's).
    #[arg(long, value_name = "I/N", value_parser = crate::args::shard, requires = "stage")]
    pub shard: Option<runner::Shard>,
}

pub fn run(a: ReproduceArgs) -> Result<()> {
    let plan = pipeline::plan(a.preset);
    if let Some(w) = not_evidence(&plan) {
        eprintln!("{w}");
    }
    let opts = pipeline::RunOptions {
        out: a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("runs").join(a.preset.name())),
        engine: a.engine.engine()?,
        threads: a.threads,
        progress: crate::progress::bars(a.quiet),
        only: a.stage,
        shard: a.shard,
    };
    let Some(done) = pipeline::run(&plan, &opts)? else {
        return Ok(());
    };
    println!("{}", done.summary);
    if let Some(w) = not_evidence(&plan) {
        println!("{w}\n");
    }
    for line in &done.headline {
        println!("{line}");
    }
    println!(
        "Report: {} (summary {}; tables in {}, {})",
        done.report.display(),
        opts.out.join("summary.md").display(),
        done.tables.0.display(),
        done.tables.1.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduce_runs_the_headline_by_default_and_names_its_choices() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            a: ReproduceArgs,
        }
        assert_eq!(Cli::parse_from(["x"]).a.preset, RunPreset::Headline);
        let c = Cli::parse_from(["x", "--preset", "smoke", "--stage", "world-models"]);
        assert_eq!(
            (c.a.preset, c.a.stage),
            (RunPreset::Smoke, Some(Stage::WorldModels))
        );
        let e = Cli::try_parse_from(["x", "--preset", "huge"])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("unknown preset `huge` (headline, study, quick, smoke)"),
            "{e}"
        );
        let e = Cli::try_parse_from(["x", "--stage", "train"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("world-models"), "{e}");
    }
}

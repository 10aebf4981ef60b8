//! `vtlift stress`: the tactile residual stress test (study §V-D).
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;
use vtlift_eval::stress::{self, ResidualBank, StressConfig, SyntheticSpec};

/// The study's 11 configurations (`vtlift_eval::stress::STUDY_METHODS`).
const STUDY_METHODS: &str = "wm-rl-vt-s0,wm-rl-vt-s1,wm-rl-vt-s2,iql-vt-s0,iql-vt-s1,iql-vt-s2,model-guard-s0,model-guard-s1,model-guard-s2,ffb,reactive-guard";

#[derive(Args)]
pub struct StressArgs {
    /// Write a synthetic, study-sized residual bank (labelled synthetic) to FILE and exit.
    #[arg(long, value_name = "FILE", conflicts_with = "bank")]
    pub make_synthetic_bank: Option<PathBuf>,
    /// Seed of the synthetic bank.
    #[arg(long, default_value_t = 17)]
    pub synthetic_seed: u64,
    /// Residual bank (JSON, format in `vtlift_eval::stress::bank`); the study's is not shipped.
    #[arg(long, value_name = "FILE")]
    pub bank: Option<PathBuf>,
    /// Only validate the bank and print its statistics.
    #[arg(long)]
    pub check_bank: bool,
    /// Comma-separated methods (default: the study's 11 configurations).
    #[arg(long, default_value = STUDY_METHODS)]
    pub methods: String,
    /// Directory of trained models (for learned and model-assisted methods).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Condition set (see `vtlift eval --help`).
    #[arg(long, default_value = "study-test:id")]
    pub conditions: String,
    #[command(flatten)]
    pub engine: crate::args::EngineArgs,
    /// Output directory (clean/, stress/, bank.json, blocks.json, tables, summary.json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Bootstrap resamples (1 to 1,000,000).
    #[arg(long, default_value_t = 2000, value_parser = crate::args::resamples)]
    pub resamples: usize,
    #[command(flatten)]
    pub run: crate::args::RunArgs,
}

fn describe(b: &ResidualBank) -> String {
    let s = b.stats();
    format!(
        "{} bank: {} trajectories, {} frames, {} eligible with {} block starts; residual mean {:+.3} N, std {:.3} N, range [{:.3}, {:.3}] N; fingerprint {}\n  provenance: {}",
        if s.synthetic { "SYNTHETIC" } else { "declared measured (`synthetic: false` in the file)" },
        s.trajectories,
        s.frames,
        s.eligible,
        s.starts,
        s.mean_n,
        s.std_n,
        s.range_n[0],
        s.range_n[1],
        s.fingerprint,
        s.provenance
    )
}

pub fn run(a: StressArgs) -> Result<()> {
    if let Some(path) = &a.make_synthetic_bank {
        let bank = SyntheticSpec::study_like(a.synthetic_seed).generate()?;
        bank.save(path)?;
        eprintln!("wrote {}\n{}", path.display(), describe(&bank));
        return Ok(());
    }
    let Some(bank_path) = &a.bank else {
        bail!("give --bank FILE (a residual bank; `vtlift stress --make-synthetic-bank FILE` writes a synthetic one)");
    };
    let bank = ResidualBank::load(bank_path)?;
    eprintln!("{}", describe(&bank));
    if a.check_bank {
        return Ok(());
    }
    let Some(out) = &a.out else {
        bail!("give --out DIR");
    };
    vtlift_files::check_output_dir(out)?;
    let names: Vec<String> = a
        .methods
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect();
    let methods = stress::run::resolve_methods(&names, a.models.as_deref())?;
    let conds = vtlift_eval::conditions::resolve(&a.conditions)?;
    let backend = a.engine.engine()?;
    let cfg = StressConfig {
        threads: a.run.threads,
        progress: crate::progress::bars(a.run.quiet),
        resamples: a.resamples,
        replace: a.run.replace,
        shard: a.run.shard,
        ..StressConfig::study(backend, out)
    };
    let t0 = std::time::Instant::now();
    if let Some(s) = a.run.shard {
        let n = stress::run::run_shard(&methods, &conds, &bank, &cfg)?;
        eprintln!(
            "shard {s}: {n} clean + {n} stressed executions in {:.1} s; run without --shard to merge and tabulate",
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let summary = stress::run_experiment(&methods, &conds, &bank, &cfg)?;
    eprintln!(
        "{} clean + {} stressed executions in {:.1} s; tables and summary.json in {}",
        summary.executions,
        summary.executions,
        t0.elapsed().as_secs_f64(),
        out.display()
    );
    println!("{}", stress::tables::stress_table(&summary).to_markdown());
    println!("{}", stress::tables::policy_table(&summary).to_markdown());
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_default_methods_are_the_studys_eleven() {
        assert_eq!(
            super::STUDY_METHODS,
            vtlift_eval::stress::STUDY_METHODS.join(",")
        );
    }
}

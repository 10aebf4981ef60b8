//! `vtlift bench …`: throughput benchmarks printed as JSON.
use clap::{Args, Subcommand};

#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Neural-network engine: world-model training steps, encoder images/s, IQL updates, GFLOP/s.
    Learning {
        /// Print one JSON object (the default output is the same object, pretty-printed).
        #[arg(long)]
        json: bool,
        /// Timed iterations per measurement.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Worker threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.what {
        BenchWhat::Learning { json, steps, threads } => {
            let report = vtlift_models::bench::learning_bench(steps, threads).map_err(anyhow::Error::msg)?;
            print_json(&report, json)
        }
    }
}

fn print_json(v: &serde_json::Value, compact: bool) -> anyhow::Result<()> {
    if compact {
        println!("{}", serde_json::to_string(v)?);
    } else {
        println!("{}", serde_json::to_string_pretty(v)?);
    }
    Ok(())
}

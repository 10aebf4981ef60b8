//! The vtlift command line: each subcommand is a thin call into a library crate.
use clap::{Parser, Subcommand};

mod bench;

#[derive(Parser)]
#[command(name = "vtlift", version, about = "A pure-Rust laboratory for visuotactile robot lifting")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Benchmarks that print JSON objects of rates and ratios.
    Bench(bench::BenchArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Bench(args) => bench::run(args),
    }
}

//! The vtlift command line.
use clap::Parser;

#[derive(Parser)]
#[command(name = "vtlift", version, about = "A pure-Rust laboratory for visuotactile robot lifting")]
struct Cli {}

fn main() -> anyhow::Result<()> {
    let _cli = Cli::parse();
    Ok(())
}

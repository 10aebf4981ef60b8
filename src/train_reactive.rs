//! `vtlift train reactive` (not built yet).
use clap::Args;

#[derive(Args)]
pub struct ReactiveArgs {}

pub fn run(_a: ReactiveArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vtlift train reactive` is not implemented yet")
}

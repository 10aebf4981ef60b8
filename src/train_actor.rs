//! `vtlift train actor` (not built yet).
use clap::Args;

#[derive(Args)]
pub struct ActorArgs {}

pub fn run(_a: ActorArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vtlift train actor` is not implemented yet")
}

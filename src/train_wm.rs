//! `vtlift train wm` (not built yet).
use clap::Args;

#[derive(Args)]
pub struct WmArgs {}

pub fn run(_a: WmArgs) -> anyhow::Result<()> {
    anyhow::bail!("`vtlift train wm` is not implemented yet")
}

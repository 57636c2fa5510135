//! `refshare render` (being written).

/// Arguments of `refshare render`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `refshare render`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("refshare render is not implemented yet")
}

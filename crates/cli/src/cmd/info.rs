//! `refshare info` (being written).

/// Arguments of `refshare info`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `refshare info`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("refshare info is not implemented yet")
}

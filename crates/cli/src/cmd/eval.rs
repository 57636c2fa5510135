//! `refshare eval` (being written).

/// Arguments of `refshare eval`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `refshare eval`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("refshare eval is not implemented yet")
}

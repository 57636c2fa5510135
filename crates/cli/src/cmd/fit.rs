//! `refshare fit` (being written).

/// Arguments of `refshare fit`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `refshare fit`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("refshare fit is not implemented yet")
}

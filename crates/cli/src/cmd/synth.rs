//! `refshare synth` (being written).

/// Arguments of `refshare synth`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `refshare synth`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("refshare synth is not implemented yet")
}

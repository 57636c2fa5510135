//! `refshare demo` (being written).

/// Arguments of `refshare demo`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `refshare demo`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("refshare demo is not implemented yet")
}

//! The `refshare` command-line tool: parses, calls the library, prints. No modelling lives here.

mod cmd;
mod util;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// refshare: reflectance sharing — appearance capture from a sparse set of images.
#[derive(Parser)]
#[command(name = "refshare", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate a synthetic capture (scenes S1, S2 of docs/protocol.md).
    Synth(cmd::synth::Args),
    /// Make a capture directory from a DiLiGenT folder or one's own photos and a lights table.
    #[command(subcommand)]
    Capture(cmd::capture::Command),
    /// Calibrate lights from photos of a mirror ball, intensities from a matte ball.
    #[command(subcommand)]
    Calibrate(cmd::calibrate::Command),
    /// Estimate a capture's normals by photometric stereo.
    Normals(cmd::normals::Args),
    /// Fit a reflectance model to a capture.
    Fit(cmd::fit::Args),
    /// Render a model under new lights or views.
    Render(cmd::render::Args),
    /// Write an interactive WebGL2 viewer of a model (one self-contained HTML file).
    View(cmd::view::Args),
    /// Precompute a view's SH transfer for relighting by environment maps.
    Transfer(cmd::envlight::TransferArgs),
    /// Relight a precomputed transfer by an environment map (a dot product per pixel).
    Relight(cmd::envlight::RelightArgs),
    /// Write a synthetic HDR environment map: sky gradient + sun.
    Sky(cmd::envlight::SkyArgs),
    /// Measure a model's error against a capture's images.
    Eval(cmd::eval::Args),
    /// Describe a model file.
    Info(cmd::info::Args),
    /// The main job on the built-in default scene: S2, 5 inputs, 40 test lights.
    Demo(cmd::demo::Args),
    /// Run the paper's experiments E2-E7 (CSV, plot and image strip each).
    Experiment(cmd::experiment::Args),
}

/// Die quietly when stdout's reader goes away (`refshare info M | head`), as Unix tools do,
/// instead of panicking in `println!` on the broken pipe (Rust ignores SIGPIPE by default).
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default at start-up, before any thread runs.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    restore_sigpipe();
    let matches = Cli::command().get_matches();
    let flags = subcommand_flags(&matches);
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let result = match cli.command {
        Command::Synth(a) => cmd::synth::run(a),
        Command::Capture(c) => cmd::capture::run(c),
        Command::Calibrate(c) => cmd::calibrate::run(c),
        Command::Normals(a) => cmd::normals::run(a),
        Command::Fit(a) => cmd::fit::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::View(a) => cmd::view::run(a),
        Command::Transfer(a) => cmd::envlight::run_transfer(a),
        Command::Relight(a) => cmd::envlight::run_relight(a),
        Command::Sky(a) => cmd::envlight::run_sky(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Info(a) => cmd::info::run(a),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Experiment(a) => cmd::experiment::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_message(&e, &flags));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, leaving out a cause whose text the message already
/// holds (the library's I/O errors print their OS reason and also expose it as their source).
/// A library error about a setting (`centres: …`) is said with the flag that sets it
/// (`--centres: …`) when the command has that flag.
fn error_message(e: &anyhow::Error, flags: &[String]) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = match cause.downcast_ref::<refshare::Error>() {
            Some(refshare::Error::Invalid { what, problem }) if flags.contains(&what.replace('_', "-")) => {
                format!("--{}: {problem}", what.replace('_', "-"))
            }
            _ => cause.to_string(),
        };
        if msg.contains(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg
}

/// The long flags of the (sub)command that `matches` ran, without their dashes.
fn subcommand_flags(matches: &clap::ArgMatches) -> Vec<String> {
    let mut command = Cli::command();
    let mut at = matches;
    while let Some((name, sub)) = at.subcommand() {
        match command.find_subcommand(name) {
            Some(c) => command = c.clone(),
            None => break,
        }
        at = sub;
    }
    command.get_arguments().filter_map(|a| a.get_long().map(str::to_string)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_library_setting_is_named_as_the_flag_of_the_command_that_has_it() {
        let flags: Vec<String> = ["centres", "m-w"].map(String::from).to_vec();
        let e = anyhow::Error::from(refshare::Error::invalid("m_w", "-1 must be finite and > 0"));
        assert_eq!(error_message(&e, &flags), "--m-w: -1 must be finite and > 0");
        let e = e.context("fitting");
        assert_eq!(error_message(&e, &flags), "fitting: --m-w: -1 must be finite and > 0");
        // Not a flag of this command: said as the library says it.
        let e = anyhow::Error::from(refshare::Error::invalid("camera", "orthographic only"));
        assert_eq!(error_message(&e, &flags), "camera: orthographic only");
    }

    #[test]
    fn the_flags_are_those_of_the_subcommand_that_ran() {
        let matches = Cli::command().get_matches_from(["refshare", "sky", "--out", "s.exr"]);
        let flags = subcommand_flags(&matches);
        assert!(
            flags.contains(&"sun-radius".to_string()) && flags.contains(&"height".to_string()),
            "{flags:?}"
        );
        assert!(!flags.contains(&"centres".to_string()), "{flags:?}");
        let matches = Cli::command()
            .get_matches_from(["refshare", "capture", "new", "--from", "d", "--k", "3", "--out", "o"]);
        assert!(subcommand_flags(&matches).contains(&"normals".to_string()));
    }
}

//! One module per subcommand: its clap arguments and its `run`.

pub mod calibrate;
pub mod capture;
pub mod demo;
pub mod envlight;
pub mod eval;
pub mod experiment;
pub mod fit;
pub mod info;
pub mod multiview;
pub mod normals;
pub mod relight;
pub mod render;
mod render_target;
pub mod synth;
pub mod view;

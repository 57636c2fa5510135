//! refshare-lab: the application code that measures refshare — the paper's experiments, the
//! real-photograph benchmark, the figures they draw and the validation runs they make. The
//! library (`refshare`) knows nothing of it.
//!
//! - [`experiments`]: E2–E7 (CSV, plot and image strip each) and the docs/RESULTS.md writer.
//! - [`real_bench`]: ER, the DiLiGenT benchmark (ball, cat, reading).
//! - [`markdown`]: generated blocks inside hand-written docs/RESULTS.md.
//! - [`csv_file`]: CSV written with the `csv` crate, atomically.
//! - [`figures`]: PNG canvases with an embedded 5×7 font, colour maps, picture grids, line plots.

pub mod csv_file;
pub mod experiments;
pub mod figures;
pub mod markdown;
pub mod materials;
pub mod real_bench;

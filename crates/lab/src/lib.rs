//! refshare-lab: the application code that measures refshare — the paper's experiments, the
//! real-photograph benchmark, the figures they draw and the validation runs they make. The
//! library (`refshare`) knows nothing of it.
//!
//! - [`experiments`]: E2–E7 (CSV, plot and image strip each) and the docs/RESULTS.md writer.
//! - [`real_bench`]: ER, the DiLiGenT benchmark.
//! - [`validation`]: leave-one-out over the input images.
//! - [`figures`]: PNG canvases with an embedded 5×7 font, colour maps, picture grids, line plots.

pub mod experiments;
pub mod figures;
pub mod real_bench;
pub mod validation;

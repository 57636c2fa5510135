//! refshare: reflectance sharing — image-based appearance capture from a sparse set of images.
//!
//! Layers (each knows only those below it; see ARCHITECTURE.md):
//! - [`render`]: any [`Reflectance`] + camera + geometry + lights → radiance images.
//! - [`synth`]: the synthetic scenes S1 and S2 of docs/protocol.md.
//! - [`samples`]: reflectance samples `(x, y, u, v, w) → f` from a capture.
//! - [`sharing`]: the reflectance-sharing estimators (homogeneous, spatial, albedo, dichromatic,
//!   single image, regions) on top of `refshare-rbf`.
//! - [`baselines`]: Lambertian, parametric (Ward, Cook–Torrance, Lafortune) and no-sharing fits.
//! - [`registry`]: every model kind by name, `fit`, `load_model`, `save_model`.
//! - [`model_file`]: the versioned, Python-readable model file.
//! - [`limits`]: memory estimate of a fit, and the refusal of one that cannot fit in memory.
//! - [`eval`]: error metrics (relative RMS radiance error, PSNR) and error maps.
//! - [`figures`]: picture grids, error maps and line plots as PNG, with an embedded font.

pub mod auto;
pub mod baselines;
pub mod eval;
pub mod fitting;
mod kinds;
pub mod limits;
pub mod model_file;
pub mod registry;
pub mod render;
pub mod robust;
pub mod samples;
pub mod shadows;
pub mod sharing;
pub mod stats;
pub mod synth;
pub mod texture;

pub use refshare_capture as capture;
pub use refshare_core as core;
pub use refshare_core::{Error, Reflectance, Result, ShadingPoint};

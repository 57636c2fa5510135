//! refshare: reflectance sharing — image-based appearance capture from a sparse set of images.
//!
//! Layers (each knows only those below it; see ARCHITECTURE.md):
//! - [`render`]: any [`Reflectance`] + camera + geometry + lights → radiance images.
//! - [`synth`]: the synthetic scenes S1 and S2 of docs/protocol.md.
//! - [`samples`]: reflectance samples `(x, y, u, v, w) → f` from a capture.
//! - [`sharing`]: the reflectance-sharing estimators (homogeneous, spatial, albedo, dichromatic,
//!   single image, regions, diffuse-base, hybrid) on top of `refshare-rbf`.
//! - [`auto`]: the model chosen by cross-validation over the input images.
//! - [`shadows`]: a height field from the normals and shadow rays; [`segment`]: materials by
//!   clustering, for the regions model.
//! - [`baselines`]: Lambertian, parametric (Ward, Cook–Torrance, Lafortune) and no-sharing fits.
//! - [`kinds`]-generated [`registry`]: every model kind by name, `fit`, `load_model`, `save_model`.
//! - [`model_file`]: the versioned, Python-readable model file.
//! - [`limits`]: memory estimate of a fit, and the refusal of one that cannot fit in memory.
//! - [`multiview`]: fitting, rendering and scoring multi-view (mesh + pinhole) captures.
//! - [`eval`]: predictions and error metrics (relative RMS radiance error, PSNR).
//!
//! Experiments, benchmarks and figures live in the `refshare-lab` crate, not here.

pub mod auto;
pub mod baselines;
pub mod env_method;
pub mod env_product;
pub mod eval;
pub mod fitting;
pub mod gpu_form;
pub mod gpu_mesh;
mod kinds;
pub mod limits;
pub mod model_file;
pub mod multiview;
pub mod refine;
pub mod registry;
pub mod render;
pub mod render_env;
pub mod robust;
pub mod samples;
pub mod screen;
pub mod segment;
pub mod shadows;
pub mod sharing;
pub mod stats;
pub mod synth;
pub mod texture;
pub mod transfer;

pub use refshare_capture as capture;
pub use refshare_core as core;
pub use refshare_core::{Error, Reflectance, Result, ShadingPoint};

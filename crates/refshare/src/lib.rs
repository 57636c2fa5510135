//! refshare: reflectance sharing — image-based appearance capture from a sparse set of images.
//!
//! This crate models: samples from captures, the estimators, baselines, `auto`, model files.
//! Rendering (any [`Reflectance`] at a capture's geometry: point lights, environment maps, SH
//! transfer, cast shadows, mesh views, the synthetic scenes, and the predictions' error metrics)
//! is the `refshare-render` crate below it, re-exported here under its module names
//! ([`render`], [`render_env`], [`transfer`], [`shadows`], [`synth`], [`eval`], …) so that one
//! `refshare` dependency reaches both.
//!
//! Layers (each knows only those below it; see ARCHITECTURE.md):
//! - [`samples`]: reflectance samples `(x, y, u, v, w) → f` from a capture.
//! - [`sharing`]: the reflectance-sharing estimators (homogeneous, spatial, albedo, dichromatic,
//!   single image, regions, diffuse-base, hybrid) on top of `refshare-rbf`.
//! - [`auto`]: the model chosen by cross-validation over the input images.
//! - [`segment`]: materials by clustering, for the regions model.
//! - [`baselines`]: Lambertian, parametric (Ward, Cook–Torrance, Lafortune) and no-sharing fits.
//! - [`registry`]: every model kind by name (each kind's file registers it), `fit`,
//!   `load_model`, `save_model`.
//! - [`gpu`]: each kind's GPU form (the viewer's shader programs and the tensors they take).
//! - [`model_file`] (from `refshare-core`): the versioned, Python-readable model file.
//! - [`limits`]: memory estimate of a fit, and the refusal of one that cannot fit in memory.
//! - [`multiview`]: fitting and scoring multi-view (mesh + pinhole) captures.
//! - [`scene`]: a capture of one view or many behind one interface (images, predictions,
//!   scores).
//! - [`policy`]: the choices the CLI and Python share: a fit's inputs, the test images.
//!
//! Experiments, benchmarks and figures live in the `refshare-lab` crate, not here.

pub mod auto;
pub mod baselines;
pub mod fitting;
pub mod gpu;
pub mod limits;
pub mod multiview;
pub mod normals;
pub mod policy;
pub mod refine;
pub mod registry;
pub mod robust;
pub mod samples;
pub mod scene;
pub mod screen;
pub mod segment;
pub mod sharing;
pub mod stats;
pub mod texture;

pub use refshare_capture as capture;
pub use refshare_core as core;
pub use refshare_core::model_file;
pub use refshare_core::{Error, Reflectance, Result, ShadingPoint};
pub use refshare_render::{
    env_method, env_product, env_sampler, eval, render, render_env, shadows, synth, transfer,
};

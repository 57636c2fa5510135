//! refshare-render: images from any [`Reflectance`], knowing nothing of how it was fitted.
//!
//! Layers (each knows only those below it; see ARCHITECTURE.md):
//! - [`shadows`]: a height field from the normals, and the [`shadows::Occluder`] shadow rays
//!   every renderer takes.
//! - [`render`]: a model at a capture's camera and geometry under point or directional lights.
//! - [`render_env`], [`env_sampler`], [`env_product`] and [`env_lobe`]: under an environment map,
//!   Monte Carlo to a noise target; the map's own sampler, the map × cosine product sampler and
//!   the model's lobe, tabulated from the model.
//! - [`transfer`]: the precomputed spherical-harmonic transfer of a view, relit in milliseconds.
//! - [`env_method`]: which of the two renders a view under a map (`auto`'s pilot).
//! - [`mesh_views`]: views of a multi-view capture, shadowed by the mesh's rays.
//! - [`synth`]: the synthetic scenes of docs/protocol.md (S1–S4) and their sky.
//! - [`eval`]: a model's predictions of a capture's images and their errors (relative RMS
//!   radiance error, PSNR).

pub mod env_lobe;
pub mod env_method;
pub mod env_product;
pub mod env_sampler;
pub mod eval;
pub mod mesh_views;
pub mod render;
pub mod render_env;
pub mod shadows;
pub mod synth;
pub mod transfer;

pub use refshare_core::{Error, Reflectance, Result, ShadingPoint};

//! Captures: photographs (or synthetic images) of an object with known geometry under known lights.
//!
//! This crate knows files and pixels, and nothing of how reflectance is modelled.
//!
//! - [`types`]: [`Capture`], [`CaptureImage`], [`Light`], [`Camera`], [`Geometry`].
//! - [`image_io`]: reading PNG (8/16-bit, linear or sRGB), OpenEXR (half/f32), TGA; writing EXR
//!   radiance and PNG previews.
//! - [`fsutil`]: atomic file writes, shared by every writer of refshare files.
//! - [`manifest`]: refshare's own capture directory (`capture.json` + images).
//! - [`diligent`]: DiLiGenT's photometric-stereo layout.

pub mod checks;
pub mod diligent;
pub mod fsutil;
pub mod image_io;
pub mod manifest;
pub mod types;

#[cfg(test)]
mod test_support;

pub use types::{Camera, Capture, CaptureImage, Geometry, ImageRole, Light, LightKind};

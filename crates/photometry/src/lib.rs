//! Photometry of one's own photographs: what a capture needs that a camera on a tripod does not
//! give — the lights' directions (from a mirror ball), their relative intensities (from a matte
//! ball) and the object's normals (photometric stereo).
//!
//! This crate knows images, masks, spheres and Lambertian shading; nothing of refshare's
//! reflectance models. Conventions (docs/own-photos.md): pixel `(c, r)` has its centre at
//! `(c + ½, r + ½)`, row 0 at the top; directions are in the capture frame — x right, y up, z
//! towards the camera; the camera is orthographic along −z unless a [`Projection::Perspective`]
//! is given.
//!
//! - [`sphere`]: a calibration sphere's disc from its mask, normals on it.
//! - [`highlight`]: the mirror reflection of a light in a photo of a mirror ball.
//! - [`calibrate`]: light directions from a mirror ball, intensities from a matte ball.
//! - [`stereo`]: photometric stereo, least squares and robust.
//! - [`own_photos`]: a lights table from the balls; a capture's normals from photometric stereo.

pub mod calibrate;
pub mod highlight;
pub mod own_photos;
pub mod sphere;
pub mod stereo;

pub use calibrate::{calibrate_intensities, calibrate_lights, CalibratedLight};
pub use sphere::{Disc, Projection, SphereView};
pub use stereo::{photometric_stereo, StereoMethod, StereoSettings};

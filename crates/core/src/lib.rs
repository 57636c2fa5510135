//! Foundations of refshare that know nothing of images or of RBFs.
//!
//! - [`error`]: the one error type of the refshare library.
//! - [`fsutil`]: atomic file writes, shared by every writer of refshare files.
//! - [`math`]: a small `f64` 3-vector and orthonormal frames.
//! - [`angles`]: Rusinkiewicz halfway/difference angles and the paper's `(u, v, w)` map.
//! - [`reflectance`]: the [`Reflectance`] trait every model (analytic, measured, fitted) implements.
//! - [`model_file`]: the versioned, Python-readable file (safetensors + JSON) that fitted models,
//!   transfers and every other stored result are written in.
//! - [`models`]: the reference reflectance models (Lambertian, Oren–Nayar, Cook–Torrance, Ward,
//!   Lafortune, the measured MERL materials through their neural fits) and spatially varying versions.

pub mod angles;
pub mod error;
pub mod fsutil;
pub mod math;
pub mod model_file;
pub mod models;
pub mod reflectance;

pub use angles::{uvw, uvw_from_directions, HalfDiff, HorizonError, IsoAngles};
pub use error::{Error, Result};
pub use math::{Frame, Vec3};
pub use models::material_by_name;
pub use reflectance::{Reflectance, ShadingPoint};

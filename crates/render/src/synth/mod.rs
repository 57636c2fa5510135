//! The synthetic scenes S1 and S2 of docs/protocol.md: analytic geometry, known lights, a ground-truth
//! reflectance model, and the images the renderer makes of them.
//!
//! - **S1**: a homogeneous unit sphere filling the image (default 100×100), orthographic from `+z`,
//!   `n` input lights and 21 test lights in the x–z plane (see [`lights`]); material by name
//!   (default the measured MERL `blue-metallic-paint`; any name `material_by_name` knows).
//! - **S2**: the unit hemisphere (default 128×128) with Cook–Torrance (Beckmann, Schlick F0 = 0.04,
//!   `ks = 0.5`) over a Lambertian base of albedo 0.4, roughness linear in `x` from 0.40 at the left
//!   edge to 0.08 at the right ([`s2_roughness`]); 10 input and 40 test lights of elevation ≥ 20°.
//! - **sphere**: S1's sphere and material under S2's lights, spread over the hemisphere (a
//!   coloured glossy material's polarization pairs are tested on it).
//! - [`s2_novel_views`]: S2 from cameras rotated about `y` (E7), ray-cast so that each pixel keeps
//!   the surface coordinates of the point it sees.
//!
//! Everything here is deterministic: the seed is the only source of randomness (the rotation of
//! S2's light spirals).

pub mod geometry;
pub mod lights;
pub mod s3;
mod scenes;
pub mod sky;

pub use geometry::{ball_view, hemisphere_geometry, sphere_geometry, Solid};
pub use refshare_core::models::s2_roughness;
pub use scenes::{
    add_cross_polarized, provenance, s2_model, s2_novel_views, synthesize, NovelView, Scene, SynthSpec,
    MAX_LIGHTS, S1_DEFAULT_MATERIAL,
};
pub use sky::{sky_map, SkySpec};

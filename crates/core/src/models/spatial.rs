//! Spatially varying reflectance: any local model whose parameters are a function of the surface
//! coordinates `(x, y)`, e.g. PROTOCOL S2's Cook–Torrance whose roughness falls linearly in `x`.
//!
//! The map is evaluated once per query, so it should be cheap (it builds the model by value).
//!
//! ```
//! use refshare_core::models::{CookTorrance, SpatiallyVarying};
//! // Roughness linear in x, as in PROTOCOL S2 (see also `s2_cook_torrance`).
//! let sv = SpatiallyVarying::new("ct-ramp", |xy: [f64; 2]| CookTorrance {
//!     kd: [0.4; 3], ks: [0.5; 3], roughness: 0.40 + (0.08 - 0.40) * xy[0], f0: 0.04,
//! });
//! assert!((sv.at([1.0, 0.0]).roughness - 0.08).abs() < 1e-12);
//! ```

use super::{CookTorrance, LocalBrdf};
use crate::reflectance::{Reflectance, ShadingPoint};
use std::marker::PhantomData;

/// A model `M` whose parameters come from a map of the surface coordinates `(x, y) ∈ [0, 1]²`.
pub struct SpatiallyVarying<M, F> {
    /// The parameter map: surface coordinates → the model at that point.
    pub map: F,
    /// The name reported by [`Reflectance::name`].
    pub name: String,
    _model: PhantomData<fn() -> M>,
}

impl<M, F> SpatiallyVarying<M, F>
where
    M: LocalBrdf,
    F: Fn([f64; 2]) -> M + Send + Sync,
{
    /// A spatially varying model named `name` with parameter map `map`.
    pub fn new(name: impl Into<String>, map: F) -> Self {
        SpatiallyVarying { map, name: name.into(), _model: PhantomData }
    }

    /// The model at surface coordinates `xy`.
    #[inline]
    pub fn at(&self, xy: [f64; 2]) -> M {
        (self.map)(xy)
    }
}

impl<M, F> Reflectance for SpatiallyVarying<M, F>
where
    M: LocalBrdf,
    F: Fn([f64; 2]) -> M + Send + Sync,
{
    fn name(&self) -> String {
        self.name.clone()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        debug_assert_eq!(queries.len(), out.len(), "eval_batch: one output per query");
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = super::eval_world(&self.at(q.xy), q);
        }
    }
}

impl<M, F> std::fmt::Debug for SpatiallyVarying<M, F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpatiallyVarying").field("name", &self.name).finish_non_exhaustive()
    }
}

/// S2's roughness at surface coordinate `x ∈ [0, 1]`: linear from 0.40 at `x = 0` to 0.08 at
/// `x = 1` (clamped outside).
#[inline]
pub fn s2_roughness(x: f64) -> f64 {
    let t = x.clamp(0.0, 1.0);
    0.40 + (0.08 - 0.40) * t
}

fn s2_map(xy: [f64; 2]) -> CookTorrance {
    CookTorrance { kd: [0.4; 3], ks: [0.5; 3], roughness: s2_roughness(xy[0]), f0: 0.04 }
}

/// PROTOCOL S2's material: Cook–Torrance (Beckmann, Schlick F0 = 0.04), `ks = 0.5` over a
/// Lambertian base of albedo 0.4, roughness linear in `x` from 0.40 (left) to 0.08 (right).
pub fn s2_cook_torrance() -> SpatiallyVarying<CookTorrance, fn([f64; 2]) -> CookTorrance> {
    SpatiallyVarying::new(
        "s2-cook-torrance(m=0.40..0.08 in x, ks=0.5, kd=0.4, f0=0.04)",
        s2_map as fn(_) -> _,
    )
}

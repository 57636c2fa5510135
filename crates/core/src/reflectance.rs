//! The one reflectance trait that serves rendering, evaluation and every baseline.
//!
//! A model answers "BRDF value at these surface points for these lights and views", batched over
//! a slice of queries so that the RBF models can evaluate with SIMD while the analytic ones loop.

use crate::math::Vec3;

/// One BRDF query: where on the surface, and the three unit directions in world space, all
/// pointing *away* from the surface (docs/method.md §4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint {
    /// Surface coordinates `(x, y)` in `[0, 1]²` (image-plane position for a height field seen
    /// from a fixed view, or the mesh's UV map). Spatially varying models look up parameters here.
    pub xy: [f64; 2],
    /// Unit outward normal.
    pub n: Vec3,
    /// Unit direction towards the light.
    pub l: Vec3,
    /// Unit direction towards the camera.
    pub v: Vec3,
}

/// A reflectance model: RGB BRDF values (1/sr, linear) at batches of shading points.
///
/// Implementations must be deterministic and must not return NaN for any unit inputs, including
/// `n·l ≤ 0` or `n·v ≤ 0` (return 0 there unless the model is defined below the horizon).
/// Callers (the renderer) handle attached shadows and the `cos θi` factor.
pub trait Reflectance: Send + Sync {
    /// A short human-readable name, e.g. `cook-torrance(m=0.2)` or `rbf-spatial(2000 centres)`.
    fn name(&self) -> String;

    /// BRDF values for each query, RGB. `out.len() == queries.len()`.
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]);

    /// One query: a convenience over [`Reflectance::eval_batch`].
    fn eval(&self, query: &ShadingPoint) -> [f32; 3] {
        let mut out = [[0.0; 3]];
        self.eval_batch(std::slice::from_ref(query), &mut out);
        out[0]
    }
}

impl<R: Reflectance + ?Sized> Reflectance for Box<R> {
    fn name(&self) -> String {
        (**self).name()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        (**self).eval_batch(queries, out)
    }
}

impl<R: Reflectance + ?Sized> Reflectance for std::sync::Arc<R> {
    fn name(&self) -> String {
        (**self).name()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        (**self).eval_batch(queries, out)
    }
}

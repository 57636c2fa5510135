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

    /// True when the model has a light-independent term ([`Reflectance::ambient_at`]).
    fn has_ambient(&self) -> bool {
        false
    }

    /// Radiance per unit light intensity that the point at `xy` shows whatever the light's
    /// direction — in attached and cast shadow too (light the surface receives indirectly, from
    /// the rest of the object and the room). The renderer adds `E · ambient` to every pixel.
    /// Physical BRDFs have none (the default, 0).
    fn ambient_at(&self, _xy: [f64; 2]) -> [f32; 3] {
        [0.0; 3]
    }

    /// True when the model was fitted with cast-shadowed samples left out, so that rendering it
    /// faithfully needs the geometry's cast shadows (the evaluator then supplies them).
    fn casts_shadows(&self) -> bool {
        false
    }
}

macro_rules! forward_reflectance {
    ($($pointer:ident)::+) => {
        impl<R: Reflectance + ?Sized> Reflectance for $($pointer)::+<R> {
            fn name(&self) -> String {
                (**self).name()
            }
            fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
                (**self).eval_batch(queries, out)
            }
            fn has_ambient(&self) -> bool {
                (**self).has_ambient()
            }
            fn ambient_at(&self, xy: [f64; 2]) -> [f32; 3] {
                (**self).ambient_at(xy)
            }
            fn casts_shadows(&self) -> bool {
                (**self).casts_shadows()
            }
        }
    };
}

forward_reflectance!(Box);
forward_reflectance!(std::sync::Arc);

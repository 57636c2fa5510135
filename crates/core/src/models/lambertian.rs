//! The Lambertian (ideal diffuse) BRDF, `f = ρ/π`.
//!
//! | parameter | meaning | range |
//! |---|---|---|
//! | `albedo` | diffuse reflectance ρ per RGB channel | `[0, 1]` |

use super::{above_horizon, reflectance_via_local, LocalBrdf};
use crate::math::Vec3;
use std::f64::consts::FRAC_1_PI;

/// Ideal diffuse reflection: `albedo / π` above the horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambertian {
    /// Diffuse reflectance per channel.
    pub albedo: [f64; 3],
}

impl Lambertian {
    /// RGB BRDF value for local unit directions (`n = +z`); 0 below the horizon.
    #[inline]
    pub fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        if !above_horizon(l, v) {
            return [0.0; 3];
        }
        self.albedo.map(|a| a * FRAC_1_PI)
    }
}

impl LocalBrdf for Lambertian {
    fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        Lambertian::eval_local(self, l, v)
    }
    fn name(&self) -> String {
        format!("lambertian(albedo={:?})", self.albedo)
    }
}

reflectance_via_local!(Lambertian);

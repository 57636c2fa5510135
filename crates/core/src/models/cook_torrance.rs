//! The Cook–Torrance microfacet BRDF (Cook & Torrance 1982) with a Lambertian base:
//!
//! ```text
//! f = kd/π + ks · D · G · F / (4 cos θi cos θo)
//! D = exp(−tan²θh / m²) / (π m² cos⁴θh)                        (Beckmann)
//! G = min(1, 2 (n·h)(n·v)/(v·h), 2 (n·h)(n·l)/(v·h))            (V-cavity masking/shadowing)
//! F = F0 + (1 − F0)(1 − v·h)⁵                                   (Schlick)
//! ```
//!
//! | parameter | meaning | range |
//! |---|---|---|
//! | `kd` | diffuse albedo per RGB channel | `[0, 1]`; PROTOCOL S2: 0.4 |
//! | `ks` | specular scale per RGB channel | `[0, 1]`; S2: 0.5 |
//! | `roughness` | Beckmann RMS slope m | `> 0`; S2: 0.40 … 0.08 |
//! | `f0` | Fresnel reflectance at normal incidence | `[0, 1]`; S2: 0.04 |

use super::{above_horizon, reflectance_via_local, LocalBrdf};
use crate::math::Vec3;
use std::f64::consts::{FRAC_1_PI, PI};

/// Cook–Torrance: Lambertian base plus a Beckmann/V-cavity/Schlick specular lobe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CookTorrance {
    /// Diffuse albedo per channel.
    pub kd: [f64; 3],
    /// Specular scale per channel.
    pub ks: [f64; 3],
    /// Beckmann RMS slope m.
    pub roughness: f64,
    /// Fresnel reflectance at normal incidence.
    pub f0: f64,
}

impl CookTorrance {
    /// The scalar specular factor `D·G·F / (4 cos θi cos θo)` (multiply by `ks`).
    #[inline]
    pub fn specular_local(&self, l: Vec3, v: Vec3) -> f64 {
        if !above_horizon(l, v) {
            return 0.0;
        }
        // l and v above the horizon: h is well defined with h.z > 0.
        let h = (l + v).normalize();
        let (nh, vh) = (h.z, v.dot(h));
        let m2 = (self.roughness * self.roughness).max(1e-12);
        let nh2 = nh * nh;
        let exponent = -(1.0 - nh2) / (nh2 * m2);
        if exponent < -700.0 {
            // D underflows to 0 long before nh⁴ does; skipping avoids 0/0 near the horizon.
            return 0.0;
        }
        let d = exponent.exp() / (PI * m2 * nh2 * nh2);
        // G / (cos θi cos θo), written so that a cosine that underflows gives a large finite
        // value instead of 0/0.
        let g_over_cos = (1.0 / (l.z * v.z)).min(2.0 * nh / (vh * l.z)).min(2.0 * nh / (vh * v.z));
        let f = self.f0 + (1.0 - self.f0) * (1.0 - vh).max(0.0).powi(5);
        d * f * g_over_cos / 4.0
    }

    /// RGB BRDF value for local unit directions (`n = +z`); 0 below the horizon.
    #[inline]
    pub fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        if !above_horizon(l, v) {
            return [0.0; 3];
        }
        let spec = self.specular_local(l, v);
        std::array::from_fn(|c| self.kd[c] * FRAC_1_PI + self.ks[c] * spec)
    }
}

impl LocalBrdf for CookTorrance {
    fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        CookTorrance::eval_local(self, l, v)
    }
    fn name(&self) -> String {
        format!("cook-torrance(m={}, f0={}, kd={:?}, ks={:?})", self.roughness, self.f0, self.kd, self.ks)
    }
}

reflectance_via_local!(CookTorrance);

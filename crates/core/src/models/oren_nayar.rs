//! The Oren–Nayar rough diffuse BRDF: the *full qualitative* model of Oren & Nayar (1994,
//! "Generalization of Lambert's reflectance model", eqs. 27–30): the direct term with the `C1`,
//! `C2`, `C3` coefficients plus the interreflection term `L2`. With `σ = 0` it is Lambertian.
//!
//! | parameter | meaning | range |
//! |---|---|---|
//! | `albedo` | facet albedo ρ per RGB channel | `[0, 1]` |
//! | `sigma` | standard deviation of facet slopes σ (radians) | `≥ 0`; PROTOCOL S1 uses 0.35 |
//!
//! With `α = max(θi, θr)`, `β = min(θi, θr)`, `c = cos(φr − φi)`, `s = σ²`:
//!
//! ```text
//! C1 = 1 − 0.5 s/(s + 0.33)
//! C2 = 0.45 s/(s + 0.09) · sin α                  if c ≥ 0
//!      0.45 s/(s + 0.09) · (sin α − (2β/π)³)      otherwise
//! C3 = 0.125 s/(s + 0.09) · (4αβ/π²)²
//! f  = ρ/π · [C1 + c C2 tan β + (1 − |c|) C3 tan((α + β)/2)]
//!    + 0.17 ρ²/π · s/(s + 0.13) · [1 − c (2β/π)²]
//! ```
//!
//! The qualitative model is not exactly energy-conserving: with ρ = 1 and σ = 0.35 its
//! directional albedo reaches about 1.025 at θi ≈ 85° (numerical integration in the tests); with
//! PROTOCOL S1's ρ = 0.8 it stays below 1.
//!
//! The azimuth difference is undefined when either direction is along `n`; there `β = 0` makes
//! every `c`-dependent term vanish, so `c = 0` is used.

use super::{above_horizon, reflectance_via_local, LocalBrdf};
use crate::math::Vec3;
use std::f64::consts::{FRAC_1_PI, PI};

/// Oren–Nayar rough diffuse reflection (full qualitative model with interreflections).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrenNayar {
    /// Facet albedo per channel.
    pub albedo: [f64; 3],
    /// Facet slope standard deviation σ, radians.
    pub sigma: f64,
}

impl OrenNayar {
    /// RGB BRDF value for local unit directions (`n = +z`); 0 below the horizon.
    #[inline]
    pub fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        if !above_horizon(l, v) {
            return [0.0; 3];
        }
        let s = self.sigma * self.sigma;
        let (sin_i, sin_r) = (l.x.hypot(l.y), v.x.hypot(v.y));
        let (theta_i, theta_r) = (sin_i.atan2(l.z), sin_r.atan2(v.z));
        let cos_phi = if sin_i * sin_r > 1e-12 {
            ((l.x * v.x + l.y * v.y) / (sin_i * sin_r)).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let (alpha, beta) = (theta_i.max(theta_r), theta_i.min(theta_r));
        // tan β from the larger cosine, finite because both directions are above the horizon.
        let tan_beta = beta.sin() / l.z.max(v.z);
        let c1 = 1.0 - 0.5 * s / (s + 0.33);
        let k2 = 0.45 * s / (s + 0.09);
        let two_beta_pi = 2.0 * beta / PI;
        let c2 = if cos_phi >= 0.0 { k2 * alpha.sin() } else { k2 * (alpha.sin() - two_beta_pi.powi(3)) };
        let c3 = 0.125 * s / (s + 0.09) * (4.0 * alpha * beta / (PI * PI)).powi(2);
        let direct = c1 + cos_phi * c2 * tan_beta + (1.0 - cos_phi.abs()) * c3 * (0.5 * (alpha + beta)).tan();
        let inter = 0.17 * s / (s + 0.13) * (1.0 - cos_phi * two_beta_pi * two_beta_pi);
        self.albedo.map(|rho| FRAC_1_PI * (rho * direct + rho * rho * inter))
    }
}

impl LocalBrdf for OrenNayar {
    fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        OrenNayar::eval_local(self, l, v)
    }
    fn name(&self) -> String {
        format!("oren-nayar(sigma={}, albedo={:?})", self.sigma, self.albedo)
    }
}

reflectance_via_local!(OrenNayar);

//! The isotropic Lafortune model (Lafortune et al. 1997, "Non-linear approximation of reflectance
//! functions") with N generalized cosine lobes over a Lambertian base:
//!
//! ```text
//! f = kd/π + Σ_lobes ρ · max(0, cxy (lx vx + ly vy) + cz lz vz)^n
//! ```
//!
//! Symmetric in `l` and `v`, so reciprocal for any parameters. `cxy = −1, cz = 1` is a Phong lobe
//! about the mirror direction; `cxy > 0` gives retro-reflection, `|cxy| < cz` off-specular peaks.
//! Not energy-conserving in general: the lobe's peak is ρ, not its albedo.
//!
//! | parameter | meaning | range |
//! |---|---|---|
//! | `kd` | diffuse albedo per RGB channel | `[0, 1]` |
//! | `lobes[i].cxy` | weight of the tangential product | any (usually `< 0`) |
//! | `lobes[i].cz` | weight of the normal product | any (usually `> 0`) |
//! | `lobes[i].exponent` | lobe exponent n | `> 0` |
//! | `lobes[i].rho` | lobe scale per RGB channel | `≥ 0` |

use super::{above_horizon, reflectance_via_local, LocalBrdf};
use crate::math::Vec3;
use std::f64::consts::FRAC_1_PI;

/// One generalized cosine lobe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LafortuneLobe {
    /// Weight of `lx vx + ly vy`.
    pub cxy: f64,
    /// Weight of `lz vz`.
    pub cz: f64,
    /// Exponent n.
    pub exponent: f64,
    /// Scale per channel.
    pub rho: [f64; 3],
}

impl LafortuneLobe {
    /// The lobe's scalar shape `max(0, cxy (lx vx + ly vy) + cz lz vz)^n` (multiply by `rho`).
    #[inline]
    pub fn shape(&self, l: Vec3, v: Vec3) -> f64 {
        let base = self.cxy * (l.x * v.x + l.y * v.y) + self.cz * l.z * v.z;
        if base > 0.0 {
            base.powf(self.exponent)
        } else {
            0.0
        }
    }
}

/// Isotropic Lafortune: Lambertian base plus N generalized cosine lobes.
#[derive(Clone, Debug, PartialEq)]
pub struct Lafortune {
    /// Diffuse albedo per channel.
    pub kd: [f64; 3],
    /// The lobes.
    pub lobes: Vec<LafortuneLobe>,
}

impl Lafortune {
    /// RGB BRDF value for local unit directions (`n = +z`); 0 below the horizon.
    #[inline]
    pub fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        if !above_horizon(l, v) {
            return [0.0; 3];
        }
        let mut f = self.kd.map(|k| k * FRAC_1_PI);
        for lobe in &self.lobes {
            let s = lobe.shape(l, v);
            for (fc, rho) in f.iter_mut().zip(lobe.rho) {
                *fc += rho * s;
            }
        }
        f
    }
}

impl LocalBrdf for Lafortune {
    fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3] {
        Lafortune::eval_local(self, l, v)
    }
    fn name(&self) -> String {
        format!("lafortune({} lobes, kd={:?})", self.lobes.len(), self.kd)
    }
}

reflectance_via_local!(Lafortune);

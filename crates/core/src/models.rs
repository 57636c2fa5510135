//! Reference reflectance models: Lambertian, Oren–Nayar, Cook–Torrance, isotropic Ward,
//! isotropic Lafortune with N lobes, the measured MERL materials through small neural fits, and
//! spatially varying versions of any of them driven by a parameter map.
//!
//! Every model is a plain struct with public parameters, a `eval_local(l, v) -> [f64; 3]` in the
//! local frame (`n = +z`, RGB, 1/sr, 0 when `l.z ≤ 0` or `v.z ≤ 0`), and an implementation of the
//! one [`Reflectance`] trait that takes world-space queries to that frame. Parametric baselines
//! build these structs from parameter vectors and call `eval_local` in their inner loop, so it is
//! allocation-free and `#[inline]`.

mod cook_torrance;
mod lafortune;
mod lambertian;
mod nbrdf;
mod oren_nayar;
mod spatial;
mod ward;

pub use cook_torrance::CookTorrance;
pub use lafortune::{Lafortune, LafortuneLobe};
pub use lambertian::Lambertian;
pub use nbrdf::{Nbrdf, NBRDF_MATERIALS};
pub use oren_nayar::OrenNayar;
pub use spatial::{s2_cook_torrance, s2_roughness, SpatiallyVarying};
pub use ward::Ward;

use crate::error::{Error, Result};
use crate::math::{Frame, Vec3};
use crate::reflectance::{Reflectance, ShadingPoint};

/// A BRDF evaluated in its local frame: what [`SpatiallyVarying`] needs of the model that its
/// parameter map produces.
pub trait LocalBrdf: Send + Sync {
    /// RGB BRDF value (1/sr) for local unit directions (`n = +z`); 0 below the horizon.
    fn eval_local(&self, l: Vec3, v: Vec3) -> [f64; 3];
    /// A short name with the parameters, e.g. `cook-torrance(m=0.2)`.
    fn name(&self) -> String;
}

/// One world-space query through a local-frame model. A normal that cannot be normalized gives 0
/// (no frame exists), never NaN; values beyond `f32::MAX` (grazing peaks of the microfacet
/// models) are clamped to it rather than becoming infinite.
#[inline]
pub(crate) fn eval_world<M: LocalBrdf + ?Sized>(model: &M, q: &ShadingPoint) -> [f32; 3] {
    let Some(n) = q.n.try_normalize() else { return [0.0; 3] };
    let frame = Frame::from_normal(n);
    let f = model.eval_local(frame.to_local(q.l), frame.to_local(q.v));
    f.map(|x| x.min(f32::MAX as f64) as f32)
}

/// Implements [`Reflectance`] for a type with an inherent `eval_local` and [`LocalBrdf`].
macro_rules! reflectance_via_local {
    ($t:ty) => {
        impl $crate::reflectance::Reflectance for $t {
            fn name(&self) -> String {
                $crate::models::LocalBrdf::name(self)
            }
            fn eval_batch(&self, queries: &[$crate::reflectance::ShadingPoint], out: &mut [[f32; 3]]) {
                debug_assert_eq!(queries.len(), out.len(), "eval_batch: one output per query");
                for (q, o) in queries.iter().zip(out.iter_mut()) {
                    *o = $crate::models::eval_world(self, q);
                }
            }
        }
    };
}
pub(crate) use reflectance_via_local;

/// `true` when both local directions are strictly above the horizon.
#[inline]
pub(crate) fn above_horizon(l: Vec3, v: Vec3) -> bool {
    l.z > 0.0 && v.z > 0.0
}

/// Names known to [`material_by_name`], in the order they are listed in error messages.
pub fn material_names() -> Vec<&'static str> {
    let mut names = vec![
        "lambertian",
        "oren-nayar",
        "cook-torrance",
        "ward",
        "lafortune",
        "s2-cook-torrance",
        "red-plastic",
    ];
    names.extend(NBRDF_MATERIALS.iter().map(|(name, _)| *name));
    names
}

/// The diffuse albedo of the analytic glossy materials (and of S2's Cook–Torrance).
const GLOSSY_KD: [f64; 3] = [0.4; 3];
/// `red-plastic`'s diffuse albedo.
const RED_PLASTIC_KD: [f64; 3] = [0.45, 0.25, 0.15];

/// The diffuse part of the material `name`: what a camera sees of it through a polariser
/// crossed with the light's (the single-bounce specular reflection keeps the light's
/// polarisation and is blocked), at the diffuse level of the unfiltered image. The diffuse
/// materials are their own diffuse part; the analytic glossy ones their `kd / π`; the measured
/// (MERL) materials have none that is known, an error.
pub fn diffuse_part_by_name(name: &str) -> Result<Box<dyn Reflectance>> {
    match analytic_material(name) {
        Some((_, diffuse)) => Ok(diffuse),
        None => {
            material_by_name(name)?;
            Err(Error::invalid(
                "material",
                format!("{name} is a measured BRDF: its diffuse part is not known, so it has no cross-polarized image"),
            ))
        }
    }
}

/// An analytic material of [`material_by_name`] and its diffuse part ([`diffuse_part_by_name`]),
/// side by side so that neither list can miss a material; None for any other name.
fn analytic_material(name: &str) -> Option<(Box<dyn Reflectance>, Box<dyn Reflectance>)> {
    let lambertian = |albedo| Box::new(Lambertian { albedo }) as Box<dyn Reflectance>;
    Some(match name {
        "lambertian" => (lambertian([0.8; 3]), lambertian([0.8; 3])),
        "oren-nayar" => {
            let model = || Box::new(OrenNayar { albedo: [0.8; 3], sigma: 0.35 });
            (model(), model())
        }
        "cook-torrance" => (
            Box::new(CookTorrance { kd: GLOSSY_KD, ks: [0.5; 3], roughness: 0.2, f0: 0.04 }),
            lambertian(GLOSSY_KD),
        ),
        "ward" => (Box::new(Ward { kd: GLOSSY_KD, ks: [0.4; 3], alpha: 0.15 }), lambertian(GLOSSY_KD)),
        "red-plastic" => (
            Box::new(CookTorrance { kd: RED_PLASTIC_KD, ks: [0.5; 3], roughness: 0.4, f0: 0.04 }),
            lambertian(RED_PLASTIC_KD),
        ),
        "lafortune" => {
            let exponent = 30.0;
            let rho = 0.5 * (exponent + 2.0) / (2.0 * std::f64::consts::PI);
            let lobes = vec![LafortuneLobe { cxy: -1.0, cz: 1.0, exponent, rho: [rho; 3] }];
            (Box::new(Lafortune { kd: GLOSSY_KD, lobes }), lambertian(GLOSSY_KD))
        }
        "s2-cook-torrance" => (Box::new(s2_cook_torrance()), lambertian(GLOSSY_KD)),
        _ => return None,
    })
}

/// A reference material by name, with these defaults:
///
/// | name | model |
/// |---|---|
/// | `lambertian` | [`Lambertian`], albedo 0.8 |
/// | `oren-nayar` | [`OrenNayar`], σ = 0.35, albedo 0.8 (PROTOCOL S1) |
/// | `cook-torrance` | [`CookTorrance`], kd 0.4, ks 0.5, m 0.2, F0 0.04 |
/// | `ward` | [`Ward`], kd 0.4, ks 0.4, α 0.15 |
/// | `lafortune` | [`Lafortune`], kd 0.4, one Phong-like lobe (cxy −1, cz 1, n 30) of specular albedo ≈ 0.5 |
/// | `s2-cook-torrance` | [`s2_cook_torrance`]: PROTOCOL S2's spatially varying Cook–Torrance |
/// | `red-plastic` | [`CookTorrance`], kd (0.45, 0.25, 0.15), ks 0.5 (white), roughness 0.4: a coloured glossy material |
/// | `blue-metallic-paint`, … | [`Nbrdf::builtin`]: the seven vendored MERL fits |
///
/// Unknown names give [`Error::invalid`] listing the known ones.
pub fn material_by_name(name: &str) -> Result<Box<dyn Reflectance>> {
    if let Some((model, _)) = analytic_material(name) {
        return Ok(model);
    }
    match Nbrdf::builtin(name) {
        Some(model) => Ok(Box::new(model)),
        None => Err(Error::invalid(
            "material",
            format!("unknown material {name:?}; known: {}", material_names().join(", ")),
        )),
    }
}

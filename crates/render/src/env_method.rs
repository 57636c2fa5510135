//! Which integrator renders a view under an environment map: the sampled render
//! ([`crate::render_env`]) or the precomputed SH transfer ([`crate::transfer`]), and `auto`'s
//! choice between them by a pilot on a few pixels.
//!
//! The transfer costs about `directions / 2` model queries per pixel whatever the map, and is
//! noise-free but band-limited (a glossy highlight under a sun is blurred); the sampled render
//! costs what its noise target asks. `auto` renders up to [`PILOT_PIXELS`] pixels spread over the mask
//! both ways, at the render's own noise target and transfer settings, and takes the transfer only
//! when it is both accurate there — its difference from the sampled pilot, less the pilot's own
//! noise, at most the noise target — and cheaper in queries per pixel. Otherwise (and whenever in
//! doubt) the sampled render, which converges to the right image.

use crate::render::Progress;
use crate::render_env::{render_env_stats, EnvSettings, EnvStats};
use crate::shadows::Occluder;
use crate::transfer::{Transfer, TransferSettings};
use crate::Reflectance;
use refshare_capture::envmap::EnvMap;
use refshare_capture::{Camera, Geometry};
use refshare_core::Result;

/// Pixels of `auto`'s pilot.
pub const PILOT_PIXELS: usize = 512;

/// How to integrate under an environment map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvMethod {
    /// Monte Carlo to the noise target ([`crate::render_env`]).
    Sampled,
    /// The SH transfer, relit ([`crate::transfer`]).
    Transfer,
    /// A pilot decides (module docs).
    Auto,
}

/// What `auto`'s pilot measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pilot {
    /// Pixels rendered both ways.
    pub pixels: usize,
    /// Mean samples per pixel the sampled render took to its target.
    pub sampled_samples: f64,
    /// Its estimated relative noise.
    pub sampled_noise: f64,
    /// Samples per pixel it would need for the target: `sampled_samples × (noise / target)²`
    /// when it stopped at the cap above the target.
    pub sampled_needed: f64,
    /// Model queries per pixel the transfer made.
    pub transfer_queries: f64,
    /// Relative RMS difference of the transfer from the sampled pilot.
    pub difference: f64,
    /// The transfer's own error estimated from it: `√max(difference² − noise², 0)`.
    pub transfer_error: f64,
    /// Whether the transfer was chosen.
    pub chose_transfer: bool,
}

/// The scene an environment render draws: the model seen by a camera at a geometry, with an
/// optional occluder, under a map.
pub struct EnvScene<'a> {
    /// The reflectance.
    pub model: &'a dyn Reflectance,
    /// Who looks.
    pub camera: &'a Camera,
    /// The pixels.
    pub geometry: &'a Geometry,
    /// Cast shadows, if any.
    pub shadows: Option<&'a dyn Occluder>,
    /// The lighting.
    pub map: &'a EnvMap,
}

/// An image under an environment map and how it was made.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvRender {
    /// `width × height` radiance (unmasked pixels 0).
    pub image: Vec<[f32; 3]>,
    /// What the sampling did, when it was sampled.
    pub stats: Option<EnvStats>,
    /// `auto`'s pilot, when there was one.
    pub pilot: Option<Pilot>,
}

/// The image by `method` (auto: by the pilot).
pub fn render(
    scene: &EnvScene<'_>,
    method: EnvMethod,
    env: &EnvSettings,
    transfer: &TransferSettings,
    progress: Option<Progress<'_>>,
) -> Result<EnvRender> {
    let pilot = match method {
        EnvMethod::Auto => {
            let (p, (sampled, stats), relit) = run_pilot(scene, env, transfer)?;
            if p.pixels == scene.geometry.mask_count() {
                // The pilot was the whole image: keep what it rendered.
                let (image, stats) = if p.chose_transfer { (relit, None) } else { (sampled, Some(stats)) };
                return Ok(EnvRender { image, stats, pilot: Some(p) });
            }
            Some(p)
        }
        _ => None,
    };
    if method == EnvMethod::Transfer || pilot.is_some_and(|p| p.chose_transfer) {
        let t =
            Transfer::compute(scene.model, scene.camera, scene.geometry, transfer, scene.shadows, progress)?;
        let image = crate::transfer::relight(&t, scene.map, env.rotate);
        return Ok(EnvRender { image, stats: None, pilot });
    }
    let (image, stats) =
        render_env_stats(scene.model, scene.camera, scene.geometry, scene.map, env, scene.shadows, progress);
    Ok(EnvRender { image, stats: Some(stats), pilot })
}

/// Render at most [`PILOT_PIXELS`] pixels (every k-th of the mask) both ways and decide (module docs).
pub fn pilot(scene: &EnvScene<'_>, env: &EnvSettings, transfer: &TransferSettings) -> Result<Pilot> {
    Ok(run_pilot(scene, env, transfer)?.0)
}

/// A sampled image and what the sampling did.
type Sampled = (Vec<[f32; 3]>, EnvStats);

/// [`pilot`], with its sampled and relit images (the pilot pixels only).
fn run_pilot(
    scene: &EnvScene<'_>,
    env: &EnvSettings,
    transfer: &TransferSettings,
) -> Result<(Pilot, Sampled, Vec<[f32; 3]>)> {
    transfer.validate()?;
    let masked: Vec<usize> = (0..scene.geometry.len()).filter(|&i| scene.geometry.mask[i]).collect();
    let step = masked.len().div_ceil(PILOT_PIXELS).max(1);
    let chosen: Vec<usize> = masked.iter().copied().step_by(step).collect();
    let mut few = scene.geometry.clone();
    few.mask.iter_mut().for_each(|m| *m = false);
    chosen.iter().for_each(|&i| few.mask[i] = true);
    let (sampled, stats) =
        render_env_stats(scene.model, scene.camera, &few, scene.map, env, scene.shadows, None);
    let counter = Counting { inner: scene.model, queries: Default::default() };
    let t = Transfer::compute(&counter, scene.camera, &few, transfer, scene.shadows, None)?;
    let relit = crate::transfer::relight(&t, scene.map, env.rotate);
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for &i in &chosen {
        for k in 0..3 {
            num += ((relit[i][k] - sampled[i][k]) as f64).powi(2);
            den += (sampled[i][k] as f64).powi(2);
        }
    }
    let difference = if den > 0.0 { (num / den).sqrt() } else { 0.0 };
    let noise = if stats.noise.is_finite() { stats.noise } else { 0.0 };
    let transfer_error = (difference * difference - noise * noise).max(0.0).sqrt();
    let transfer_queries = counter.queries.into_inner() as f64 / chosen.len().max(1) as f64;
    let target = env.noise.unwrap_or(0.0);
    // What sampling would take to reach the target (noise falls as 1/√samples), cap or not.
    let needed = stats.mean_samples * if target > 0.0 { (noise / target).powi(2).max(1.0) } else { 1.0 };
    let pilot = Pilot {
        pixels: chosen.len(),
        sampled_samples: stats.mean_samples,
        sampled_noise: noise,
        transfer_queries,
        difference,
        transfer_error,
        sampled_needed: needed,
        chose_transfer: transfer_error <= target && transfer_queries < needed,
    };
    Ok((pilot, (sampled, stats), relit))
}

/// A model that counts the queries it answers (the transfer's cost in the pilot).
struct Counting<'a> {
    inner: &'a dyn Reflectance,
    queries: std::sync::atomic::AtomicUsize,
}

impl Reflectance for Counting<'_> {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn eval_batch(&self, q: &[crate::ShadingPoint], out: &mut [[f32; 3]]) {
        self.queries.fetch_add(q.len(), std::sync::atomic::Ordering::Relaxed);
        self.inner.eval_batch(q, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare_core::models::Lambertian;

    fn sphere(size: usize) -> Geometry {
        crate::synth::hemisphere_geometry(size).unwrap()
    }

    #[test]
    fn auto_keeps_the_sampled_render_under_a_sun_and_takes_the_transfer_when_it_is_exact_and_cheap() {
        let g = sphere(48);
        let model = Lambertian { albedo: [0.5; 3] };
        let sunny =
            crate::synth::sky_map(&crate::synth::SkySpec { height: 64, ..Default::default() }).unwrap();
        let scene =
            EnvScene { model: &model, camera: &Camera::CANONICAL, geometry: &g, shadows: None, map: &sunny };
        let env = EnvSettings::converged(0.01, 4096);
        // A small sun: order 2 cannot hold it, and the transfer's error shows.
        let coarse = TransferSettings { order: 2, directions: 64 };
        let p = pilot(&scene, &env, &coarse).unwrap();
        assert!(!p.chose_transfer && p.transfer_error > 0.01, "{p:?}");
        // A constant map: the transfer is exact at order 1 up to its quadrature, and its ~512
        // queries per pixel are fewer than the sampled render needs for 0.3 %.
        let flat = EnvMap::new(16, 8, vec![[1.0; 3]; 128], std::path::Path::new("flat")).unwrap();
        let scene = EnvScene { map: &flat, ..scene };
        let fine = EnvSettings::converged(0.003, 1 << 16);
        let exact = TransferSettings { order: 1, directions: 1024 };
        let p = pilot(&scene, &fine, &exact).unwrap();
        assert!(p.pixels > 400 && p.pixels <= PILOT_PIXELS, "{p:?}");
        assert!(p.transfer_queries < 600.0, "{p:?}");
        eprintln!("{p:?}");
        assert!(p.chose_transfer, "{p:?}");
        let EnvRender { image, stats, pilot } = render(&scene, EnvMethod::Auto, &fine, &exact, None).unwrap();
        assert!(stats.is_none() && pilot.is_some_and(|c| c.chose_transfer));
        let inside: Vec<f32> = (0..g.len()).filter(|&i| g.mask[i]).map(|i| image[i][1]).collect();
        let mean = inside.iter().sum::<f32>() / inside.len() as f32;
        assert!((mean - 0.5).abs() < 0.02, "albedo × L: {mean}");
    }

    #[test]
    fn a_pilot_that_covers_the_image_is_the_render() {
        let g = sphere(16);
        let model = Lambertian { albedo: [0.5; 3] };
        let sunny =
            crate::synth::sky_map(&crate::synth::SkySpec { height: 32, ..Default::default() }).unwrap();
        let scene =
            EnvScene { model: &model, camera: &Camera::CANONICAL, geometry: &g, shadows: None, map: &sunny };
        let env = EnvSettings::converged(0.02, 1024);
        let t = TransferSettings { order: 2, directions: 64 };
        let auto = render(&scene, EnvMethod::Auto, &env, &t, None).unwrap();
        let pilot = auto.pilot.expect("auto has a pilot");
        assert_eq!(pilot.pixels, g.mask_count());
        assert!(!pilot.chose_transfer, "{pilot:?}");
        let sampled = render(&scene, EnvMethod::Sampled, &env, &t, None).unwrap();
        assert!(sampled.pilot.is_none());
        assert_eq!((auto.image, auto.stats), (sampled.image, sampled.stats));
    }
}

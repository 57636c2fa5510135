//! Rendering under an environment map by Monte Carlo integration with multiple importance
//! sampling:
//!
//! ```text
//! I(x) = ∫ f(x, n, l, v) · L_env(R⁻¹ l) · max(n·l, 0) dl
//!      ≈ Σ_j f(l_j) L(l_j) (n·l_j) / (N_e p_e(l_j) + N_c p_c(l_j))      (balance heuristic)
//! ```
//!
//! over `N_e` directions drawn from the map by luminance × `sin θ` (texel solid angle) and `N_c`
//! directions drawn cosine-weighted about the normal (the BRDF-aware strategy for any model: a
//! model is a black box here), `N_e = ⌈N/2⌉`, `N_c = N − N_e`. Each pixel draws from its own
//! SplitMix64 stream seeded by `(seed, pixel)`, so the image does not depend on the thread count.
//! `R` rotates the map about `+y` by `rotate` degrees ([`crate::render::rotate_about_y`]: a
//! positive angle turns `+z` towards `+x`). Directions below the horizon (`n·l ≤ 0`) and, with an
//! occluder, directions in cast shadow contribute 0. A model's light-independent term (its
//! "ambient", defined per unit directional light) is not added under an environment.

use crate::render::AboutY;
use crate::shadows::Occluder;
use crate::{Reflectance, ShadingPoint};
use rayon::prelude::*;
use refshare_capture::envmap::EnvMap;
use refshare_capture::{Camera, Geometry};
use refshare_core::{Frame, Vec3};
use refshare_rbf::SplitMix64;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Luminance weights of linear RGB (Rec. 709).
const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// Draws directions from an environment map in proportion to luminance × solid angle.
pub struct EnvSampler<'a> {
    map: &'a EnvMap,
    /// Cumulative weights of the rows (marginal), normalized to end at 1.
    rows: Vec<f64>,
    /// Per row, cumulative weights of its columns, normalized to end at 1.
    cols: Vec<f64>,
    /// Probability of each texel.
    texel_p: Vec<f64>,
}

impl<'a> EnvSampler<'a> {
    /// The sampler of `map`; a black map is sampled uniformly over the sphere.
    pub fn new(map: &'a EnvMap) -> EnvSampler<'a> {
        let (w, h) = (map.width, map.height);
        let mut weight: Vec<f64> = (0..w * h)
            .map(|i| {
                let sin_t = (PI * ((i / w) as f64 + 0.5) / h as f64).sin();
                let t = map.texels[i];
                sin_t * (0..3).map(|k| LUMINANCE[k] * t[k] as f64).sum::<f64>()
            })
            .collect();
        if weight.iter().sum::<f64>() <= 0.0 {
            weight = (0..w * h).map(|i| (PI * ((i / w) as f64 + 0.5) / h as f64).sin()).collect();
        }
        let total: f64 = weight.iter().sum();
        let texel_p: Vec<f64> = weight.iter().map(|x| x / total).collect();
        let mut rows = Vec::with_capacity(h);
        let mut cols = Vec::with_capacity(w * h);
        let mut acc = 0.0;
        for r in 0..h {
            let row = &texel_p[r * w..(r + 1) * w];
            let row_total: f64 = row.iter().sum();
            acc += row_total;
            rows.push(acc);
            let mut c_acc = 0.0;
            for &p in row {
                c_acc += p;
                cols.push(if row_total > 0.0 { c_acc / row_total } else { 0.0 });
            }
        }
        let last = *rows.last().unwrap_or(&1.0);
        rows.iter_mut().for_each(|x| *x /= last);
        EnvSampler { map, rows, cols, texel_p }
    }

    /// A direction (map frame) and its density per unit solid angle, from four uniforms in [0, 1):
    /// row, column, and the position within the texel.
    pub fn sample(&self, u1: f64, u2: f64, u3: f64, u4: f64) -> (Vec3, f64) {
        let (w, h) = (self.map.width, self.map.height);
        let row = self.rows.partition_point(|&c| c < u1).min(h - 1);
        let row_cdf = &self.cols[row * w..(row + 1) * w];
        let col = row_cdf.partition_point(|&c| c < u2).min(w - 1);
        let (u, v) = ((col as f64 + u3) / w as f64, (row as f64 + u4) / h as f64);
        let d = EnvMap::direction_at(u, v);
        (d, self.pdf_at(row * w + col, v))
    }

    /// Density per unit solid angle of drawing direction `d` (map frame).
    pub fn pdf(&self, d: Vec3) -> f64 {
        self.pdf_at(self.map.texel_of(d), EnvMap::uv_of(d).1)
    }

    /// [`EnvSampler::pdf`] and the map's radiance at `d`, from one mapping of `d`.
    pub fn pdf_and_radiance(&self, d: Vec3) -> (f64, [f32; 3]) {
        let (u, v) = EnvMap::uv_of(d);
        let texel = self.map.texel_at(u, v);
        (self.pdf_at(texel, v), self.map.texels[texel])
    }

    fn pdf_at(&self, texel: usize, v: f64) -> f64 {
        // dω = 2π² sin θ du dv, and a texel spans 1/W × 1/H of (u, v).
        let sin_t = (PI * v).sin().max(1e-12);
        self.texel_p[texel] * (self.map.width * self.map.height) as f64 / (2.0 * PI * PI * sin_t)
    }
}

/// What to render under an environment.
#[derive(Clone, Copy, Debug)]
pub struct EnvSettings {
    /// Samples per pixel (≥ 1).
    pub samples: usize,
    /// Rotation of the map about `+y`, degrees.
    pub rotate: f64,
    /// Seed of every pixel's random stream.
    pub seed: u64,
}

/// Render `model` seen by `camera` over `geometry` under the environment `map` (module docs).
/// `progress(done, total)` is called per tile of pixels.
pub fn render_env(
    model: &dyn Reflectance,
    camera: &Camera,
    geometry: &Geometry,
    map: &EnvMap,
    settings: &EnvSettings,
    shadows: Option<&dyn Occluder>,
    progress: Option<crate::render::Progress<'_>>,
) -> Vec<[f32; 3]> {
    let sampler = EnvSampler::new(map);
    let scene = Scene {
        camera,
        geometry,
        sampler: &sampler,
        settings,
        shadows,
        to_world: AboutY::new(settings.rotate),
        to_map: AboutY::new(-settings.rotate),
    };
    let total = geometry.len();
    let mut image = vec![[0.0f32; 3]; total];
    let done = AtomicUsize::new(0);
    // Pixels per batch: enough queries per model call (16 × samples) for the SIMD evaluator to
    // run at its block rate, few enough for tiles to spread over the threads.
    const TILE: usize = 16;
    image.par_chunks_mut(TILE).enumerate().for_each_init(Batch::default, |batch, (t, out)| {
        batch.clear();
        for offset in 0..out.len() {
            draw_pixel(&scene, t * TILE + offset, offset, batch);
        }
        batch.brdf.resize(batch.queries.len(), [0.0; 3]);
        model.eval_batch(&batch.queries, &mut batch.brdf);
        out.iter_mut().for_each(|p| *p = [0.0; 3]);
        let mut sums = vec![[0.0f64; 3]; out.len()];
        for ((f, w), &o) in batch.brdf.iter().zip(&batch.weights).zip(&batch.owner) {
            for k in 0..3 {
                if f[k].is_finite() {
                    sums[o][k] += (f[k].max(0.0) * w[k]) as f64;
                }
            }
        }
        for (p, s) in out.iter_mut().zip(&sums) {
            *p = s.map(|x| x as f32);
        }
        if let Some(report) = progress {
            report(done.fetch_add(out.len(), Ordering::Relaxed) + out.len(), total);
        }
    });
    image
}

/// The queries of a tile of pixels, with their MIS weights and the pixel each belongs to.
#[derive(Default)]
struct Batch {
    queries: Vec<ShadingPoint>,
    weights: Vec<[f32; 3]>,
    owner: Vec<usize>,
    brdf: Vec<[f32; 3]>,
}

impl Batch {
    fn clear(&mut self) {
        self.queries.clear();
        self.weights.clear();
        self.owner.clear();
        self.brdf.clear();
    }
}

/// What every pixel of a render under an environment shares.
struct Scene<'a> {
    camera: &'a Camera,
    geometry: &'a Geometry,
    sampler: &'a EnvSampler<'a>,
    settings: &'a EnvSettings,
    shadows: Option<&'a dyn Occluder>,
    /// The map's rotation, and its inverse (computed once, not per sample).
    to_world: AboutY,
    to_map: AboutY,
}

/// Pixel `i`'s sample directions into `batch` (as pixel `slot` of the tile), each with its
/// weight `L(l) (n·l) / (N_e p_e + N_c p_c)`; directions below the horizon or in cast shadow are
/// left out (they contribute 0).
fn draw_pixel(scene: &Scene<'_>, i: usize, slot: usize, batch: &mut Batch) {
    let Scene { camera, geometry, sampler, settings, shadows, to_world, to_map } = *scene;
    if !geometry.mask[i] {
        return;
    }
    let Some(n) = Vec3::from_f32(geometry.normal[i]).try_normalize() else { return };
    let p = Vec3::from_f32(geometry.position[i]);
    let v = camera.towards(p);
    let xy = geometry.surface[i].map(|c| c as f64);
    let frame = Frame::from_normal(n);
    // Not `seed ^ i·γ`: with SplitMix64's own increment γ, neighbouring pixels would draw the same
    // stream shifted by one number, and their errors would not average out.
    let start = settings.seed.wrapping_add((i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let mut rng = SplitMix64::new(SplitMix64::new(start).next_u64());
    let n_env = settings.samples.div_ceil(2);
    let n_cos = settings.samples - n_env;
    for j in 0..settings.samples {
        let l = if j < n_env {
            let (d, _) = sampler.sample(rng.unit_f64(), rng.unit_f64(), rng.unit_f64(), rng.unit_f64());
            to_world.apply(d)
        } else {
            let (r, phi) = (rng.unit_f64().sqrt(), 2.0 * PI * rng.unit_f64());
            let z = (1.0 - r * r).max(0.0).sqrt();
            frame.to_world(Vec3::new(r * phi.cos(), r * phi.sin(), z))
        };
        let cos_i = n.dot(l);
        if cos_i <= 0.0 || shadows.is_some_and(|s| s.occluded(i, l)) {
            continue;
        }
        let (pdf_env, radiance) = sampler.pdf_and_radiance(to_map.apply(l));
        let mis = n_env as f64 * pdf_env + n_cos as f64 * cos_i / PI;
        if mis <= 0.0 || mis.is_nan() {
            continue; // a map sample rounded onto a texel it cannot draw, with no cosine samples
        }
        batch.weights.push(radiance.map(|c| (c as f64 * cos_i / mis) as f32));
        batch.queries.push(ShadingPoint { xy, n, l, v });
        batch.owner.push(slot);
    }
}

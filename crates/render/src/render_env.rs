//! Rendering under an environment map by Monte Carlo integration with multiple importance
//! sampling:
//!
//! ```text
//! I(x) = ∫ f(x, n, l, v) · L_env(R⁻¹ l) · max(n·l, 0) dl
//!      ≈ Σ_j f(l_j) L(l_j) (n·l_j) / (N_e p_e(l_j) + N_l p_l(l_j) + N_c p_c(l_j))   (balance heuristic)
//! ```
//!
//! over `N_e` directions drawn from the map times a clamped cosine about the pixel's normal
//! ([`ProductSampler`]: the map's luminance × solid angle, per bin of normals), `N_l` from the
//! model's lobe where its bin's tabulated lobe is sharp ([`LobeGuide`]; `N_l = ⌊N / LOBE_SHARE⌋`
//! there, 0 elsewhere) and `N_c = ⌈N / COSINE_SHARE⌉` drawn cosine-weighted about the normal
//! ([`EnvSettings::cosine_share`], [`EnvSettings::lobe_share`]). The cosine
//! samples are a defensive share: they reach every direction above the horizon, so the estimate
//! is unbiased wherever the other tables are coarse, and a sample's weight is at most
//! `π L / N_c`. Measured against an even split (docs/RESULTS.md, "Environment lighting by
//! default"), the product carries most of the variance reduction: under a sky with a sun an even
//! split needed 2.5× the samples for the same noise. Within a pass, each strategy's draws are
//! stratified in the uniform that picks their table cell. Each pixel draws from its own
//! SplitMix64 stream seeded by `(seed, pixel)`, so the image does not depend on the thread count.
//! `R` rotates the map about `+y` by `rotate` degrees ([`crate::render::rotate_about_y`]: a
//! positive angle turns `+z` towards `+x`). Directions below the horizon (`n·l ≤ 0`) and, with an
//! occluder, directions in cast shadow contribute 0. A model's light-independent term (its
//! "ambient", defined per unit directional light) is not added under an environment.
//!
//! **Adaptive sampling** ([`EnvSettings::noise`]): tiles of [`TILE`] pixels render in passes of
//! [`PASS_SAMPLES`] samples, each pass an independent estimate from its own streams (seeded by
//! `(seed, pixel, pass)`). After [`MIN_PASSES`] passes of every tile, the image's mean value
//! `m` is known; a tile then stops when `Σ Var(mean) ≤ t² · max(Σ mean², 3n (FLOOR_SHARE·m)²)`
//! over its `n` pixels and their 3 channels (`Var(mean)` the variance of the pass estimates
//! divided by the passes), or at the cap: the relative RMS of docs/protocol.md, over all channels
//! (a luminance estimate was 20–30 % below it under a sun in a blue sky: chromatic noise). The
//! estimate pools each tile's pixels, so one noisy pixel does not hold a tile; the floor keeps a
//! tile in deep shadow from sampling to the cap for noise nobody can see. The achieved noise is
//! reported ([`EnvStats`]). Passes are drawn in steps: the minimum passes at
//! once, then as many as the tile's estimate says it still needs (at most as many as it has), so
//! one model call holds a pixel's queries of several passes side by side and a spatial kind shares
//! their `(x, y)` part (the grouped kernel takes runs of 32 or more).

use crate::env_lobe::{mirror, LobeGuide};
use crate::env_product::ProductSampler;
use crate::env_sampler::{EnvSampler, LUMINANCE};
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

/// What to render under an environment.
#[derive(Clone, Copy, Debug)]
pub struct EnvSettings {
    /// Samples per pixel (≥ 1).
    pub samples: usize,
    /// Rotation of the map about `+y`, degrees.
    pub rotate: f64,
    /// Seed of every pixel's random stream.
    pub seed: u64,
    /// Russian roulette before the model is queried: a sample whose weight (luminance of
    /// `L (n·l) / (N_e p_e + N_l p_l + N_c p_c)`, known before the BRDF) is below `roulette ×` the pixel's
    /// mean weight is kept with probability `weight / (roulette × mean)` and its weight divided
    /// by that probability (unbiased). 0 keeps every sample.
    pub roulette: f64,
    /// Target relative noise: `Some(t)` renders in passes of [`PASS_SAMPLES`] until each tile's
    /// estimated relative noise is at most `t` (module docs, "Adaptive sampling"), `samples`
    /// being the cap; `None` draws exactly `samples` per pixel.
    pub noise: Option<f64>,
    /// One sample in `cosine_share` (rounded up) is drawn cosine-weighted, the rest from the
    /// product sampler ([`COSINE_SHARE`] by default; 2 is an even split, 1 cosine sampling alone,
    /// 0 the product alone).
    pub cosine_share: usize,
    /// One sample in `lobe_share` (rounded down) is drawn from the model's tabulated lobe
    /// ([`crate::env_lobe`]; [`LOBE_SHARE`] by default, 0 never), taken from the product's share.
    pub lobe_share: usize,
}

impl EnvSettings {
    /// `samples` per pixel, no rotation, seed 0, roulette [`DEFAULT_ROULETTE`] (off), a fixed
    /// count (no noise target).
    pub fn new(samples: usize) -> EnvSettings {
        EnvSettings {
            samples,
            rotate: 0.0,
            seed: 0,
            roulette: DEFAULT_ROULETTE,
            noise: None,
            cosine_share: COSINE_SHARE,
            lobe_share: LOBE_SHARE,
        }
    }

    /// Adaptive: until the relative noise is at most `noise`, at most `cap` samples per pixel.
    pub fn converged(noise: f64, cap: usize) -> EnvSettings {
        EnvSettings { noise: Some(noise), ..EnvSettings::new(cap) }
    }
}

/// One sample in this many (rounded up) is drawn cosine-weighted, the rest from the product
/// sampler: a defensive mixture (module docs), one sample per pass of [`PASS_SAMPLES`]. The
/// default of [`EnvSettings::cosine_share`].
pub const COSINE_SHARE: usize = 32;

/// One sample in this many (rounded down) is drawn from the model's tabulated lobe: the default
/// of [`EnvSettings::lobe_share`].
pub const LOBE_SHARE: usize = 4;

/// Samples per pixel in one pass of an adaptive render. Stratified draws make a pass's variance
/// fall faster than 1 / its samples, so larger passes carry more per sample; 32 with 2 passes
/// first (the same floor of 64 samples as 16 × 4 before) needed 14–16 % fewer samples for 1 %
/// under the synthetic skies and about as many under a constant map (101 against 98;
/// docs/RESULTS.md, "Passes").
pub const PASS_SAMPLES: usize = 32;
/// Passes before an adaptive render trusts its noise estimate (pooled over a tile's pixels and
/// channels: 48 values with one degree of freedom each).
pub const MIN_PASSES: usize = 2;
/// A tile's noise is relative to `max(its RMS value, FLOOR_SHARE × the image's mean)`: a
/// tile in deep shadow is done when its noise is small against the image, not against itself.
pub const FLOOR_SHARE: f64 = 0.1;

/// What a render under an environment did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvStats {
    /// Mean samples per object pixel.
    pub mean_samples: f64,
    /// Most samples of any pixel.
    pub max_samples: usize,
    /// Estimated relative RMS noise of the image: the pooled variance of each object pixel's
    /// mean, all channels, over the mean squared value, square-rooted (NaN: a fixed-count render,
    /// which has no estimate).
    pub noise: f64,
    /// Share of the tiles (with object pixels) that stopped at the cap above the target.
    pub capped: f64,
}

/// The default roulette threshold: off. Measured on S2 under the synthetic sky, 0.5 saved 9 % of
/// the model queries and raised the glossy ground truth's noise at 256 samples from 0.112 to
/// 0.139 (relative RMS): not worth it there (docs/method.md, "Environment lighting").
pub const DEFAULT_ROULETTE: f64 = 0.0;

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
    render_env_stats(model, camera, geometry, map, settings, shadows, progress).0
}

/// [`render_env`], with what it did: samples drawn and the noise reached.
pub fn render_env_stats(
    model: &dyn Reflectance,
    camera: &Camera,
    geometry: &Geometry,
    map: &EnvMap,
    settings: &EnvSettings,
    shadows: Option<&dyn Occluder>,
    progress: Option<crate::render::Progress<'_>>,
) -> (Vec<[f32; 3]>, EnvStats) {
    let sampler = EnvSampler::new(map);
    let to_map = AboutY::new(-settings.rotate);
    // Each rendered pixel's normal in the map's frame, as `draw_pixel` bins it.
    let map_normal = |i: usize| {
        let n = Vec3::from_f32(geometry.normal[i]).try_normalize()?;
        geometry.mask[i].then(|| to_map.apply(n))
    };
    let product = ProductSampler::for_normals(&sampler, (0..geometry.len()).filter_map(map_normal));
    let lobes = (settings.lobe_share > 0).then(|| {
        LobeGuide::measure(model, camera, geometry, product.bins(), &|i| {
            map_normal(i).map(|n| product.bin_of(n))
        })
    });
    let scene = Scene {
        camera,
        geometry,
        sampler: &product,
        lobes: lobes.as_ref(),
        settings,
        shadows,
        to_world: AboutY::new(settings.rotate),
        to_map,
    };
    match settings.noise {
        None => {
            let image = render_fixed(model, &scene, progress);
            let stats = EnvStats {
                mean_samples: settings.samples as f64,
                max_samples: settings.samples,
                noise: f64::NAN,
                capped: 0.0,
            };
            (image, stats)
        }
        Some(target) => render_adaptive(model, &scene, target, progress),
    }
}

/// Pixels per batch: enough queries per model call (16 × samples) for the SIMD evaluator to run
/// at its block rate, few enough for tiles to spread over the threads.
const TILE: usize = 16;

/// Exactly `samples` per pixel.
fn render_fixed(
    model: &dyn Reflectance,
    scene: &Scene<'_>,
    progress: Option<crate::render::Progress<'_>>,
) -> Vec<[f32; 3]> {
    let total = scene.geometry.len();
    let mut image = vec![[0.0f32; 3]; total];
    let done = AtomicUsize::new(0);
    image.par_chunks_mut(TILE).enumerate().for_each_init(Batch::default, |batch, (t, out)| {
        let sums = tile_passes(model, scene, batch, t * TILE, out.len(), scene.settings.samples, 0, 1);
        for (p, s) in out.iter_mut().zip(sums) {
            *p = s.map(|x| x as f32);
        }
        if let Some(report) = progress {
            report(done.fetch_add(out.len(), Ordering::Relaxed) + out.len(), total);
        }
    });
    image
}

/// `passes` passes over the `len` pixels from `first`, `count` samples each from the streams of
/// passes `first_pass..`: each pixel's estimate per pass, at `offset × passes + pass`. A pixel's
/// queries of all the passes lie side by side, so a spatial kind evaluates their shared `(x, y)`
/// part once per run (`Evaluator::eval_grouped` takes runs of 32 or more).
#[allow(clippy::too_many_arguments)]
fn tile_passes<'b>(
    model: &dyn Reflectance,
    scene: &Scene<'_>,
    batch: &'b mut Batch,
    first: usize,
    len: usize,
    count: usize,
    first_pass: u64,
    passes: usize,
) -> &'b [[f64; 3]] {
    batch.clear();
    for offset in 0..len {
        for p in 0..passes {
            draw_pixel(scene, first + offset, offset * passes + p, count, first_pass + p as u64, batch);
        }
    }
    batch.brdf.resize(batch.queries.len(), [0.0; 3]);
    if !batch.queries.is_empty() {
        model.eval_batch(&batch.queries, &mut batch.brdf);
    }
    batch.sums.clear();
    batch.sums.resize(len * passes, [0.0; 3]);
    for ((f, w), &o) in batch.brdf.iter().zip(&batch.weights).zip(&batch.owner) {
        for k in 0..3 {
            if f[k].is_finite() {
                batch.sums[o as usize][k] += (f[k].max(0.0) * w[k]) as f64;
            }
        }
    }
    &batch.sums
}

/// A tile's running sums over its passes: per pixel and channel the sum of the pass estimates
/// and the sum of their squares.
#[derive(Clone, Default)]
struct TileRun {
    rgb: Vec<[f64; 3]>,
    squares: Vec<[f64; 3]>,
    passes: usize,
}

impl TileRun {
    /// Add one pass: each pixel's estimate, in order.
    fn add<'e>(&mut self, estimates: impl ExactSizeIterator<Item = &'e [f64; 3]>) {
        if self.rgb.is_empty() {
            self.rgb = vec![[0.0; 3]; estimates.len()];
            self.squares = vec![[0.0; 3]; estimates.len()];
        }
        for ((sums, squares), e) in self.rgb.iter_mut().zip(&mut self.squares).zip(estimates) {
            for ((s, q), &x) in sums.iter_mut().zip(squares.iter_mut()).zip(e) {
                *s += x;
                *q += x * x;
            }
        }
        self.passes += 1;
    }

    /// `(Σ variance of each pixel's mean, Σ mean²)` over the tile's pixels and channels: the
    /// relative RMS of docs/protocol.md, squared, is their ratio.
    fn noise_terms(&self) -> (f64, f64) {
        let n = self.passes as f64;
        if self.passes < 2 {
            return (f64::NAN, 0.0);
        }
        let mut var = 0.0;
        let mut signal = 0.0;
        for (sums, squares) in self.rgb.iter().zip(&self.squares) {
            for (&s, &s2) in sums.iter().zip(squares) {
                let mean = s / n;
                var += ((s2 - s * mean) / (n - 1.0)).max(0.0) / n;
                signal += mean * mean;
            }
        }
        (var, signal)
    }

    /// Σ over the tile's pixels of each pixel's mean value (over passes and channels).
    fn summed_means(&self) -> f64 {
        self.rgb.iter().flatten().sum::<f64>() / (self.passes.max(1) * 3) as f64
    }

    /// The tile's summed variance and what it is relative to: its summed squared mean, or the
    /// floor per value where that is larger.
    fn noise_against(&self, floor: f64) -> (f64, f64) {
        let (var, signal) = self.noise_terms();
        (var, signal.max(floor * floor * (3 * self.rgb.len()) as f64))
    }

    /// How many more passes the tile likely needs for `target` (its variance falls as 1 /
    /// passes), at most as many as it has: the step grows at most geometrically, so a poor early
    /// estimate costs at most twice the samples.
    fn passes_to(&self, target: f64, floor: f64) -> usize {
        let (var, reference) = self.noise_against(floor);
        let needed = self.passes as f64 * var / (target * target * reference);
        if needed.is_finite() {
            ((needed.ceil() as usize).saturating_sub(self.passes)).clamp(1, self.passes)
        } else {
            1
        }
    }

    /// Whether the tile's relative noise is at most `target`, against `floor` per value.
    fn converged(&self, target: f64, floor: f64) -> bool {
        let (var, reference) = self.noise_against(floor);
        reference <= 0.0 || var <= target * target * reference
    }
}

/// Passes of [`PASS_SAMPLES`] until every tile's noise is at most `target` or the cap is reached
/// (module docs, "Adaptive sampling").
fn render_adaptive(
    model: &dyn Reflectance,
    scene: &Scene<'_>,
    target: f64,
    progress: Option<crate::render::Progress<'_>>,
) -> (Vec<[f32; 3]>, EnvStats) {
    let total = scene.geometry.len();
    let count = PASS_SAMPLES.min(scene.settings.samples.max(1));
    let cap = (scene.settings.samples / count).max(1);
    let tiles = total.div_ceil(TILE);
    let lit = |t: usize| (t * TILE..((t + 1) * TILE).min(total)).any(|i| scene.geometry.mask[i]);
    // Passes are drawn in steps, `step(run)` of them at once (their queries evaluated together).
    let run_tile = |batch: &mut Batch,
                    t: usize,
                    run: &mut TileRun,
                    until: &dyn Fn(&TileRun) -> bool,
                    step: &dyn Fn(&TileRun) -> usize| {
        let len = ((t + 1) * TILE).min(total) - t * TILE;
        while run.passes < cap && !until(run) {
            let passes = step(run).clamp(1, cap - run.passes);
            let sums = tile_passes(model, scene, batch, t * TILE, len, count, run.passes as u64, passes);
            for p in 0..passes {
                run.add(sums.iter().skip(p).step_by(passes));
            }
        }
    };
    // First every tile's minimum passes, for the image's mean value (the noise floor).
    let mut runs = vec![TileRun::default(); tiles];
    runs.par_iter_mut()
        .enumerate()
        .filter(|(t, _)| lit(*t))
        .for_each_init(Batch::default, |batch, (t, run)| {
            run_tile(batch, t, run, &|r| r.passes >= MIN_PASSES, &|r| MIN_PASSES - r.passes)
        });
    let (sum, pixels) = runs
        .iter()
        .filter(|r| r.passes > 0)
        .fold((0.0, 0usize), |(s, c), r| (s + r.summed_means(), c + r.rgb.len()));
    let floor = FLOOR_SHARE * sum / pixels.max(1) as f64;
    let done = AtomicUsize::new(0);
    runs.par_iter_mut().enumerate().for_each_init(Batch::default, |batch, (t, run)| {
        if lit(t) {
            run_tile(batch, t, run, &|r| r.converged(target, floor), &|r| r.passes_to(target, floor));
        }
        if let Some(report) = progress {
            let len = ((t + 1) * TILE).min(total) - t * TILE;
            report(done.fetch_add(len, Ordering::Relaxed) + len, total);
        }
    });
    assemble(scene, &runs, target, floor, count)
}

/// The image and its statistics from the tiles' runs.
fn assemble(
    scene: &Scene<'_>,
    runs: &[TileRun],
    target: f64,
    floor: f64,
    count: usize,
) -> (Vec<[f32; 3]>, EnvStats) {
    let total = scene.geometry.len();
    let mut image = vec![[0.0f32; 3]; total];
    let (mut var, mut signal, mut samples, mut pixels, mut capped, mut lit) =
        (0.0, 0.0, 0usize, 0usize, 0usize, 0usize);
    let mut max_samples = 0;
    for (t, run) in runs.iter().enumerate().filter(|(_, r)| r.passes > 0) {
        for (j, rgb) in run.rgb.iter().enumerate() {
            image[t * TILE + j] = rgb.map(|c| (c / run.passes as f64) as f32);
        }
        let (v, s) = run.noise_terms();
        if v.is_finite() {
            var += v;
            signal += s;
        }
        let masked = (t * TILE..t * TILE + run.rgb.len()).filter(|&i| scene.geometry.mask[i]).count();
        samples += masked * run.passes * count;
        pixels += masked;
        max_samples = max_samples.max(run.passes * count);
        lit += 1;
        capped += !run.converged(target, floor) as usize;
    }
    let stats = EnvStats {
        mean_samples: samples as f64 / pixels.max(1) as f64,
        max_samples,
        noise: if signal > 0.0 { (var / signal).sqrt() } else { f64::NAN },
        capped: capped as f64 / lit.max(1) as f64,
    };
    (image, stats)
}

/// The queries of a tile of pixels, with their MIS weights and the pixel each belongs to.
#[derive(Default)]
struct Batch {
    queries: Vec<ShadingPoint>,
    weights: Vec<[f32; 3]>,
    owner: Vec<u32>,
    brdf: Vec<[f32; 3]>,
    /// Per pixel of the tile, its sum.
    sums: Vec<[f64; 3]>,
}

impl Batch {
    fn clear(&mut self) {
        self.queries.clear();
        self.weights.clear();
        self.owner.clear();
        self.brdf.clear();
        self.sums.clear();
    }
}

/// What every pixel of a render under an environment shares.
struct Scene<'a> {
    camera: &'a Camera,
    geometry: &'a Geometry,
    sampler: &'a ProductSampler<'a>,
    /// The model's tabulated lobes, per bin of `sampler` (None: no lobe samples).
    lobes: Option<&'a LobeGuide>,
    settings: &'a EnvSettings,
    shadows: Option<&'a dyn Occluder>,
    /// The map's rotation, and its inverse (computed once, not per sample).
    to_world: AboutY,
    to_map: AboutY,
}

/// Pixel `i`'s `count` sample directions of pass `pass` into `batch` (as pixel `slot` of the
/// tile), each with its
/// weight `L(l) (n·l) / (N_e p_e + N_l p_l + N_c p_c)`; directions below the horizon or in cast shadow are
/// left out (they contribute 0).
fn draw_pixel(scene: &Scene<'_>, i: usize, slot: usize, count: usize, pass: u64, batch: &mut Batch) {
    let Scene { camera, geometry, sampler, lobes, settings, shadows, to_world, to_map } = *scene;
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
    // Pass 0 is the fixed-count render's stream; later passes are offset by a second odd constant.
    let start = settings
        .seed
        .wrapping_add((i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03))
        .wrapping_add(pass.wrapping_mul(0x8CB9_2BA7_2F3D_8DD7));
    let mut rng = SplitMix64::new(SplitMix64::new(start).next_u64());
    let bin = sampler.bin_of(to_map.apply(n));
    let split = Split::of(settings, count, sampler.can_draw(bin), lobes.filter(|g| g.can_draw(bin)));
    // Only a pixel that draws lobe samples needs the frame about its mirror direction.
    let lobe = split.lobes.map(|guide| (guide, Frame::from_normal(mirror(n, v))));
    let first = batch.queries.len();
    for j in 0..count {
        let (l, pdf_env, radiance) = if j < split.env {
            // Stratified over the cells (the sampler inverts its table): each pixel's pass
            // draws a sun and the sky in proportion, not by chance.
            let stratum = (j as f64 + rng.unit_f64()) / split.env as f64;
            let u = [stratum, rng.unit_f64(), rng.unit_f64(), rng.unit_f64()];
            let draw = sampler.sample(bin, u);
            (to_world.apply(draw.direction), draw.pdf, draw.radiance)
        } else {
            let l = match &lobe {
                Some((guide, lobe_frame)) if j < split.env + split.lobe => {
                    let stratum = ((j - split.env) as f64 + rng.unit_f64()) / split.lobe as f64;
                    guide.sample(bin, lobe_frame, [stratum, rng.unit_f64(), rng.unit_f64()]).0
                }
                _ => {
                    // Stratified in the radius: nearest the normal first.
                    let k = j - split.env - split.lobe;
                    let stratum = (k as f64 + rng.unit_f64()) / split.cosine as f64;
                    let (r, phi) = (stratum.sqrt(), 2.0 * PI * rng.unit_f64());
                    let z = (1.0 - r * r).max(0.0).sqrt();
                    frame.to_world(Vec3::new(r * phi.cos(), r * phi.sin(), z))
                }
            };
            let (pdf, radiance) = sampler.pdf_and_radiance(bin, to_map.apply(l));
            (l, pdf, radiance)
        };
        let cos_i = n.dot(l);
        // Below the horizon, from a black texel or in cast shadow: the term is 0, no query.
        if cos_i <= 0.0 || radiance == [0.0; 3] || shadows.is_some_and(|s| s.occluded(i, l)) {
            continue;
        }
        let pdf_lobe = lobe.as_ref().map_or(0.0, |(g, f)| g.pdf(bin, f, l));
        let mis =
            split.env as f64 * pdf_env + split.cosine as f64 * cos_i / PI + split.lobe as f64 * pdf_lobe;
        if mis <= 0.0 || mis.is_nan() {
            continue; // a map sample rounded onto a texel it cannot draw, with no cosine samples
        }
        batch.weights.push(radiance.map(|c| (c as f64 * cos_i / mis) as f32));
        batch.queries.push(ShadingPoint { xy, n, l, v });
        batch.owner.push(slot as u32);
    }
    if settings.roulette > 0.0 {
        roulette(batch, first, settings.roulette, &mut rng);
    }
}

/// How one pixel's `count` samples of a pass are split: the first `env` from the product
/// sampler, the next `lobe` from the tabulated lobe, the last `cosine` cosine-weighted.
struct Split<'a> {
    env: usize,
    lobe: usize,
    cosine: usize,
    lobes: Option<&'a LobeGuide>,
}

impl<'a> Split<'a> {
    /// The split for a pixel whose bin the product sampler can (or cannot) draw, with its bin's
    /// lobe table if it has one. A bin that sees only black above its horizon gets cosine
    /// samples alone: they find the 0.
    fn of(settings: &EnvSettings, count: usize, product: bool, lobes: Option<&'a LobeGuide>) -> Split<'a> {
        if !product {
            return Split { env: 0, lobe: 0, cosine: count, lobes: None };
        }
        let cosine = match settings.cosine_share {
            0 => 0,
            share => count.div_ceil(share),
        };
        let lobe = match (lobes, settings.lobe_share) {
            (Some(_), share) if share > 0 => (count / share).min(count - cosine),
            _ => 0,
        };
        Split { env: count - cosine - lobe, lobe, cosine, lobes: lobes.filter(|_| lobe > 0) }
    }
}

/// Russian roulette over the queries `first..` of `batch` (one pixel's; see
/// [`EnvSettings::roulette`]): compacts the survivors in place and rescales their weights.
fn roulette(batch: &mut Batch, first: usize, factor: f64, rng: &mut SplitMix64) {
    let lum = |w: &[f32; 3]| (0..3).map(|k| LUMINANCE[k] * w[k] as f64).sum::<f64>();
    let count = batch.weights.len() - first;
    if count == 0 {
        return;
    }
    let mean = batch.weights[first..].iter().map(lum).sum::<f64>() / count as f64;
    let threshold = factor * mean;
    let mut kept = first;
    for j in first..batch.weights.len() {
        let l = lum(&batch.weights[j]);
        let mut w = batch.weights[j];
        if l < threshold {
            let p = l / threshold;
            if rng.unit_f64() >= p {
                continue;
            }
            w = w.map(|c| (c as f64 / p) as f32);
        }
        batch.weights[kept] = w;
        batch.queries[kept] = batch.queries[j];
        batch.owner[kept] = batch.owner[j];
        kept += 1;
    }
    batch.weights.truncate(kept);
    batch.queries.truncate(kept);
    batch.owner.truncate(kept);
}

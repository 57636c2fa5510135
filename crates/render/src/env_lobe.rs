//! Drawing directions from **the model's own lobe**, tabulated from the model itself: the third
//! sampling strategy of [`crate::render_env`].
//!
//! The product sampler draws the map times a cosine; a glossy model's highlight reflects the
//! part of a broad sky around the mirror direction `r = 2 (n·v) n − v`, which that sampler
//! draws only as often as the sky's share of the map. The models are black boxes to the
//! renderer, so their lobe is measured, not read: per bin of normals (the product sampler's),
//! up to [`REPRESENTATIVES`] of the bin's pixels are queried at the centre of each cell of a
//! polar grid **about each pixel's own mirror direction**, and the bin's table is the mean of
//! their normalised tables:
//!
//! ```text
//! P_b(cell) = mean over representatives of  w(cell) / Σ w,   w = lum f(l_cell) · max(n·l_cell, 0) · Ω(cell)
//! p(l)      = P_b(cell(l)) / Ω(cell(l))     with cell(l) read in the frame of the pixel's own r
//! ```
//!
//! Cells: [`ALPHA_BANDS`] bands of the angle `α` from `r`, edges at `π (i / ALPHA_BANDS)²` (fine
//! near the peak: the first is 0.7° wide), each cut into [`SECTORS`] azimuth sectors; a draw is
//! uniform in its cell's solid angle. Since each pixel reads the table about its own mirror
//! direction, a lobe that moves with the normal within a bin moves with it. A table is only a
//! guide: the renderer weights every sample by the balance heuristic over all three strategies
//! (cosine samples reach every direction above the horizon), so a table that is wrong for some
//! pixel of the bin costs noise there, never bias. A bin whose table is no more concentrated than
//! [`MIN_SHARPNESS`] × a clamped cosine keeps none (its pixels draw no lobe samples): the product
//! sampler already follows so broad a lobe. The table costs `ALPHA_BANDS × SECTORS ×
//! REPRESENTATIVES` model queries per occupied bin, ≈ 512 (against hundreds per pixel).

use crate::env_product::cumulative_into;
use crate::env_sampler::LUMINANCE;
use crate::{Reflectance, ShadingPoint};
use refshare_capture::{Camera, Geometry};
use refshare_core::{Frame, Vec3};
use std::f64::consts::PI;

/// Bands of the angle from the mirror direction.
pub const ALPHA_BANDS: usize = 16;
/// Azimuth sectors per band.
pub const SECTORS: usize = 8;
/// Pixels of a bin whose lobes are averaged into its table.
pub const REPRESENTATIVES: usize = 4;
const CELLS: usize = ALPHA_BANDS * SECTORS;
/// A bin whose table is less concentrated than this ([`sharpness`]) gets no lobe samples: the
/// product sampler's clamped cosine already follows a lobe that broad, and lobe samples taken
/// from its share cost more noise than they save (docs/RESULTS.md, "How the samples are split").
pub const MIN_SHARPNESS: f64 = 2.0;

/// The tabulated lobes of one render (module docs).
pub struct LobeGuide {
    /// Per bin, per cell: the cumulative probability up to and including the cell (all 0 for a
    /// bin without a table; 1 from the last positive cell on) and `P_b(cell) / Ω(cell)`.
    cdf: Vec<f32>,
    density: Vec<f32>,
    /// `cos α` at the band edges, `[0] = 1` down to `[ALPHA_BANDS] = −1`.
    cos_edges: [f64; ALPHA_BANDS + 1],
}

/// The mirror direction of `v` about `n`, as the lobe tables' pole.
#[inline]
pub fn mirror(n: Vec3, v: Vec3) -> Vec3 {
    n * (2.0 * n.dot(v)) - v
}

impl LobeGuide {
    /// Tables for `bins` bins of normals, each pixel's bin given by `bin_of(i)` (None: not
    /// rendered), from `model` seen by `camera` over `geometry`.
    pub fn measure(
        model: &dyn Reflectance,
        camera: &Camera,
        geometry: &Geometry,
        bins: usize,
        bin_of: &dyn Fn(usize) -> Option<usize>,
    ) -> LobeGuide {
        let cos_edges = band_cos_edges();
        let representatives = representatives(geometry.len(), bins, bin_of);
        let mut queries = Vec::new();
        let mut cosines = Vec::new();
        for pixels in &representatives {
            for &i in pixels {
                let (xy, n, v) = shading(camera, geometry, i);
                let frame = Frame::from_normal(mirror(n, v));
                for cell in 0..CELLS {
                    let l = frame.to_world(cell_centre(&cos_edges, cell));
                    cosines.push(n.dot(l).max(0.0));
                    queries.push(ShadingPoint { xy, n, l, v });
                }
            }
        }
        let mut brdf = vec![[0.0f32; 3]; queries.len()];
        if !queries.is_empty() {
            model.eval_batch(&queries, &mut brdf);
        }
        let mut cdf = Vec::with_capacity(bins * CELLS);
        let mut density = Vec::with_capacity(bins * CELLS);
        let mut next = 0;
        for pixels in &representatives {
            let mut p = [0.0f64; CELLS];
            let mut tables = 0;
            for _ in pixels {
                let rows = next..next + CELLS;
                next += CELLS;
                let w: Vec<f64> = rows
                    .map(|q| lum(brdf[q]) * cosines[q] * cell_solid_angle(&cos_edges, q % CELLS))
                    .collect();
                let total: f64 = w.iter().sum();
                if total > 0.0 && total.is_finite() {
                    p.iter_mut().zip(&w).for_each(|(p, w)| *p += w / total);
                    tables += 1;
                }
            }
            p.iter_mut().for_each(|x| *x /= tables.max(1) as f64);
            if tables == 0 || sharpness(&cos_edges, &p) < MIN_SHARPNESS {
                cdf.extend([0.0f32; CELLS]);
                density.extend([0.0f32; CELLS]);
                continue;
            }
            // The density is the table's own steps, so it is exactly what the draws follow.
            let mut table = [0.0f32; CELLS];
            cumulative_into(&p, &mut table);
            density.extend((0..CELLS).map(|c| {
                let step = table[c] as f64 - if c > 0 { table[c - 1] as f64 } else { 0.0 };
                (step / cell_solid_angle(&cos_edges, c)) as f32
            }));
            cdf.extend(table);
        }
        LobeGuide { cdf, density, cos_edges }
    }

    /// Whether bin `bin` has a table.
    #[inline]
    pub fn can_draw(&self, bin: usize) -> bool {
        self.cdf[(bin + 1) * CELLS - 1] > 0.0
    }

    /// A direction drawn from bin `bin`'s table about the mirror direction of `frame` (a frame
    /// whose `n` is that direction), and its density, from three uniforms in [0, 1). The cell is
    /// `u[0]`'s by inversion (stratified `u[0]`, stratified cells: nearest the pole first).
    #[inline]
    pub fn sample(&self, bin: usize, frame: &Frame, u: [f64; 3]) -> (Vec3, f64) {
        let cdf = &self.cdf[bin * CELLS..(bin + 1) * CELLS];
        let cell = cdf.partition_point(|&c| c as f64 <= u[0]).min(CELLS - 1);
        let (band, sector) = (cell / SECTORS, cell % SECTORS);
        let c = self.cos_edges[band] + (self.cos_edges[band + 1] - self.cos_edges[band]) * u[1];
        let phi = 2.0 * PI * (sector as f64 + u[2]) / SECTORS as f64;
        let s = (1.0 - c * c).max(0.0).sqrt();
        let l = frame.to_world(Vec3::new(s * phi.cos(), s * phi.sin(), c));
        (l, self.density[bin * CELLS + cell] as f64)
    }

    /// The density per unit solid angle of drawing `l` for bin `bin` about `frame`'s pole.
    #[inline]
    pub fn pdf(&self, bin: usize, frame: &Frame, l: Vec3) -> f64 {
        let local = frame.to_local(l);
        // The band from the edges the draws use (no `acos` per sample): the first edge below.
        let band = self.cos_edges[1..].partition_point(|&c| c > local.z);
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let sector = ((phi / (2.0 * PI) * SECTORS as f64) as usize).min(SECTORS - 1);
        self.density[bin * CELLS + band.min(ALPHA_BANDS - 1) * SECTORS + sector] as f64
    }
}

/// Pixel `i`'s surface coordinates, unit normal and view direction.
fn shading(camera: &Camera, geometry: &Geometry, i: usize) -> ([f64; 2], Vec3, Vec3) {
    let n = Vec3::from_f32(geometry.normal[i]).normalize();
    let v = camera.towards(Vec3::from_f32(geometry.position[i]));
    (geometry.surface[i].map(|c| c as f64), n, v)
}

/// Up to [`REPRESENTATIVES`] pixels per bin, spread evenly over the bin's pixels in raster order.
fn representatives(pixels: usize, bins: usize, bin_of: &dyn Fn(usize) -> Option<usize>) -> Vec<Vec<usize>> {
    let mut members = vec![Vec::new(); bins];
    for i in 0..pixels {
        if let Some(b) = bin_of(i) {
            members[b].push(i);
        }
    }
    members
        .into_iter()
        .map(|m| {
            let k = m.len().min(REPRESENTATIVES);
            (0..k).map(|j| m[(2 * j + 1) * m.len() / (2 * k)]).collect()
        })
        .collect()
}

/// `cos α` at the band edges `α_i = π (i / ALPHA_BANDS)²`.
fn band_cos_edges() -> [f64; ALPHA_BANDS + 1] {
    std::array::from_fn(|i| {
        let t = i as f64 / ALPHA_BANDS as f64;
        if i == ALPHA_BANDS {
            -1.0
        } else {
            (PI * t * t).cos()
        }
    })
}

fn cell_solid_angle(cos_edges: &[f64; ALPHA_BANDS + 1], cell: usize) -> f64 {
    let band = cell / SECTORS;
    (cos_edges[band] - cos_edges[band + 1]) * 2.0 * PI / SECTORS as f64
}

/// A cell's centre in the pole's frame (local `+z` the mirror direction).
fn cell_centre(cos_edges: &[f64; ALPHA_BANDS + 1], cell: usize) -> Vec3 {
    let (band, sector) = (cell / SECTORS, cell % SECTORS);
    let c = 0.5 * (cos_edges[band] + cos_edges[band + 1]);
    let s = (1.0 - c * c).max(0.0).sqrt();
    let phi = 2.0 * PI * (sector as f64 + 0.5) / SECTORS as f64;
    Vec3::new(s * phi.cos(), s * phi.sin(), c)
}

fn lum(f: [f32; 3]) -> f64 {
    (0..3).map(|k| LUMINANCE[k] * f[k].max(0.0) as f64).filter(|x| x.is_finite()).sum()
}

/// How concentrated a table is against a clamped cosine about its pole: `∫ p² dω` over the
/// cosine's `2 / (3π)`. A Lambertian surface seen along its normal scores 1; S2's Cook–Torrance
/// (Beckmann roughness 0.40 to 0.08 across the surface) scores up to 15, a model fitted to S2's
/// ten photographs about 1 (it has not learned the highlight).
fn sharpness(cos_edges: &[f64; ALPHA_BANDS + 1], p: &[f64]) -> f64 {
    let integral: f64 = (0..CELLS).map(|c| p[c] * p[c] / cell_solid_angle(cos_edges, c)).sum();
    integral * 1.5 * PI
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Phong-like lobe about the mirror direction, plus a little diffuse.
    struct Glossy;
    impl Reflectance for Glossy {
        fn name(&self) -> String {
            "glossy".into()
        }
        fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
            for (q, o) in queries.iter().zip(out) {
                let c = mirror(q.n, q.v).dot(q.l).max(0.0);
                *o = [(0.05 + 20.0 * c.powi(200)) as f32; 3];
            }
        }
    }

    fn one_pixel(n: Vec3) -> Geometry {
        Geometry {
            width: 1,
            height: 1,
            mask: vec![true],
            normal: vec![n.to_f32()],
            position: vec![[0.0; 3]],
            surface: vec![[0.5, 0.5]],
        }
    }

    #[test]
    fn the_density_integrates_to_one_and_draws_follow_it() {
        let n = Vec3::new(0.3, 0.2, 0.9).normalize();
        let geometry = one_pixel(n);
        let guide = LobeGuide::measure(&Glossy, &Camera::CANONICAL, &geometry, 1, &|_| Some(0));
        assert!(guide.can_draw(0));
        let v = Camera::CANONICAL.towards(Vec3::new(0.0, 0.0, 0.0));
        let frame = Frame::from_normal(mirror(n, v));
        // ∫ p dω by a fine midpoint rule over the sphere.
        let (m, k) = (800, 400);
        let mut integral = 0.0;
        for a in 0..m {
            let c = 1.0 - 2.0 * (a as f64 + 0.5) / m as f64;
            let s = (1.0 - c * c).sqrt();
            for b in 0..k {
                let phi = 2.0 * PI * (b as f64 + 0.5) / k as f64;
                let l = Vec3::new(s * phi.cos(), s * phi.sin(), c);
                integral += guide.pdf(0, &frame, l) * 4.0 * PI / (m * k) as f64;
            }
        }
        assert!((integral - 1.0).abs() < 0.01, "∫ p = {integral}");
        // Each draw reports the density that pdf() gives its direction, and most land near r.
        let mut rng = refshare_rbf::SplitMix64::new(7);
        let r = mirror(n, v);
        let mut near = 0;
        for _ in 0..2000 {
            let (l, p) = guide.sample(0, &frame, [rng.unit_f64(), rng.unit_f64(), rng.unit_f64()]);
            assert!((l.length() - 1.0).abs() < 1e-9);
            let q = guide.pdf(0, &frame, l);
            assert!((p - q).abs() <= 1e-6 * p.max(q), "{p} vs {q}");
            near += (r.dot(l) > (10f64).to_radians().cos()) as usize;
        }
        assert!(near > 1400, "{near} of 2000 draws within 10° of the mirror direction");
    }

    #[test]
    fn a_black_model_leaves_its_bins_without_a_table() {
        struct Black;
        impl Reflectance for Black {
            fn name(&self) -> String {
                "black".into()
            }
            fn eval_batch(&self, _: &[ShadingPoint], out: &mut [[f32; 3]]) {
                out.fill([0.0; 3]);
            }
        }
        let geometry = one_pixel(Vec3::new(0.0, 0.0, 1.0));
        let guide = LobeGuide::measure(&Black, &Camera::CANONICAL, &geometry, 2, &|_| Some(1));
        assert!(!guide.can_draw(0) && !guide.can_draw(1));
    }
}

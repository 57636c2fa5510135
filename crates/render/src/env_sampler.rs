//! Directions drawn from an environment map in proportion to its luminance × solid angle
//! ([`EnvSampler`]), with the alias tables it and the product sampler ([`crate::env_product`])
//! draw from.

use refshare_capture::envmap::EnvMap;
use refshare_core::Vec3;
use std::f64::consts::PI;

/// Luminance weights of linear RGB (Rec. 709).
pub(crate) const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// Draws directions from an environment map in proportion to luminance × solid angle: a texel
/// by its probability, then a direction uniformly (in solid angle) within it, so the density is
/// `P(texel) / Ω(texel)` on the whole texel.
///
/// A texel is drawn in O(1) by Walker's alias method (one uniform picks a slot and whether to keep
/// it or take its alias): a binary search over cumulative rows and columns was a third of a render,
/// its dependent loads missing the cache on every sample. Within the texel, `cos θ` is uniform
/// between the row's bounds and the azimuth uniform across the column, turned from the column's
/// edge by a short polynomial instead of a call to `sin_cos`.
pub struct EnvSampler<'a> {
    map: &'a EnvMap,
    /// Per texel: the probability of keeping it when its slot is drawn, and its alias.
    alias: Vec<(f32, u32)>,
    /// Per texel: `P(texel) / Ω(texel)`, the density per unit solid angle.
    density: Vec<f64>,
    /// `cos θ` at the row edges `0..=H` (1 at the top).
    row_y: Vec<f64>,
    /// `(sin a, cos a)` at the column edges `a = 2π c / W`, `c = 0..=W`.
    col_edge: Vec<(f64, f64)>,
}

impl<'a> EnvSampler<'a> {
    /// The sampler of `map`; a black map is sampled uniformly over the sphere.
    pub fn new(map: &'a EnvMap) -> EnvSampler<'a> {
        let (w, h) = (map.width, map.height);
        let row_y: Vec<f64> = (0..=h).map(|r| (PI * r as f64 / h as f64).cos()).collect();
        let col_edge = (0..=w).map(|c| (2.0 * PI * c as f64 / w as f64).sin_cos()).collect();
        let omega = |i: usize| 2.0 * PI / w as f64 * (row_y[i / w] - row_y[i / w + 1]);
        let mut weight: Vec<f64> = (0..w * h)
            .map(|i| omega(i) * (0..3).map(|k| LUMINANCE[k] * map.texels[i][k] as f64).sum::<f64>())
            .collect();
        if weight.iter().sum::<f64>() <= 0.0 {
            weight = (0..w * h).map(omega).collect();
        }
        let total: f64 = weight.iter().sum();
        let texel_p: Vec<f64> = weight.iter().map(|x| x / total).collect();
        let density = texel_p.iter().enumerate().map(|(i, p)| p / omega(i)).collect();
        EnvSampler { map, alias: alias_table(&texel_p), density, row_y, col_edge }
    }

    /// A direction (map frame), its texel and its density per unit solid angle, from three
    /// uniforms in [0, 1): the texel (alias slot and choice), then the position within the texel.
    #[inline]
    pub fn sample(&self, u1: f64, u2: f64, u3: f64) -> (Vec3, usize, f64) {
        let n = self.alias.len();
        let x = u1 * n as f64;
        let slot = (x as usize).min(n - 1);
        let (keep, other) = self.alias[slot];
        let texel = if ((x - slot as f64) as f32) < keep { slot } else { other as usize };
        (self.point_in_texel(texel, u2, u3), texel, self.density[texel])
    }

    /// A direction uniform in texel `texel`'s solid angle, from two uniforms in [0, 1).
    #[inline]
    pub fn point_in_texel(&self, texel: usize, u2: f64, u3: f64) -> Vec3 {
        let w = self.map.width;
        // (texel + ½) / W is never an integer: the row is exact without an integer division.
        let row = ((texel as f64 + 0.5) / w as f64) as usize;
        let col = texel - row * w;
        let y = self.row_y[row] + u3 * (self.row_y[row + 1] - self.row_y[row]);
        let r = (1.0 - y * y).max(0.0).sqrt();
        let (sin_a, cos_a) = self.azimuth(col, u2);
        Vec3::new(r * sin_a, y, -r * cos_a)
    }

    /// The map it draws from.
    pub fn map(&self) -> &'a EnvMap {
        self.map
    }

    /// `(sin a, cos a)` of `a = 2π (col + t) / W`.
    #[inline]
    fn azimuth(&self, col: usize, t: f64) -> (f64, f64) {
        let delta = 2.0 * PI * t / self.map.width as f64;
        if delta > 0.05 {
            return (2.0 * PI * (col as f64 + t) / self.map.width as f64).sin_cos();
        }
        // Taylor to δ⁵ / δ⁴: below 1e-11 for δ ≤ 0.05.
        let d2 = delta * delta;
        let (sd, cd) = (delta * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0)), 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0));
        let (s0, c0) = self.col_edge[col];
        (s0 * cd + c0 * sd, c0 * cd - s0 * sd)
    }

    /// Density per unit solid angle of drawing direction `d` (map frame).
    pub fn pdf(&self, d: Vec3) -> f64 {
        self.density[self.map.texel_of(d)]
    }

    /// [`EnvSampler::pdf`] and the map's radiance at `d`, from one mapping of `d`.
    #[inline]
    pub fn pdf_and_radiance(&self, d: Vec3) -> (f64, [f32; 3]) {
        let texel = self.map.texel_of(d);
        (self.density[texel], self.map.texels[texel])
    }

    /// The radiance of texel `texel`.
    #[inline]
    pub fn radiance(&self, texel: usize) -> [f32; 3] {
        self.map.texels[texel]
    }
}

/// Walker's alias table of the distribution `p` (summing to 1), by Vose's stable construction.
pub(crate) fn alias_table(p: &[f64]) -> Vec<(f32, u32)> {
    let n = p.len();
    let mut scaled: Vec<f64> = p.iter().map(|x| x * n as f64).collect();
    let mut table: Vec<(f32, u32)> = (0..n as u32).map(|i| (1.0, i)).collect();
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
    while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
        small.pop();
        table[s] = (scaled[s] as f32, l as u32);
        scaled[l] -= 1.0 - scaled[s];
        if scaled[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // Whatever is left is 1 up to rounding: always kept.
    table
}

//! Drawing environment-map directions in proportion to the map **times a clamped cosine about
//! the pixel's normal**: the product sampler of [`crate::render_env`].
//!
//! A direction drawn from the whole map lands below a pixel's horizon about half the time, and
//! above it ignores the cosine, so a diffuse pixel under a smooth sky is sampled hardly better
//! than uniformly. A distribution per pixel would cost a table per pixel; instead the normals are
//! binned and each bin holds one table over coarse **cells** of the map:
//!
//! ```text
//! P_b(cell) ∝ Φ(cell) · (max(c, 0) + HORIZON_FLOOR)  where c = cos(n_b, d_cell) > −s, else 0
//! p_b(d)    = P_b(cell(d)) · P(texel(d) | cell) / Ω(texel(d)),  P(texel | cell) ∝ luminance · Ω
//! ```
//!
//! with `Φ(cell)` the cell's luminance × solid angle, `n_b` the bin's centre, `d_cell` the cell's,
//! and the slack `s = sin(r_bin + r_cell)` (the largest angle from a normal to its bin's centre
//! plus from a direction to its cell's): every direction above the horizon of every normal in the
//! bin keeps a positive weight, and the floor keeps a bright source just above some normal's
//! horizon (but below the bin centre's) in reach. A draw picks a
//! cell by the bin's alias table, a texel by the cell's, then a point uniform in the texel's solid
//! angle ([`EnvSampler::point_in_texel`]). The renderer pairs it with cosine sampling by the balance
//! heuristic, so the estimate stays unbiased even where a bin's table is coarse; the bins only
//! decide how much of the budget lands where it matters.
//!
//! Bins: `BANDS` bands of equal polar angle about `+y` (map frame), each cut into
//! `max(1, round(2 · BANDS · sin θ))` equal azimuth sectors, about 7.5° square. Cells: at most
//! `CELLS_W × CELLS_H` blocks of texels (the texels themselves on a smaller map).

use crate::env_sampler::{alias_table, EnvSampler, LUMINANCE};
use rayon::prelude::*;
use refshare_capture::envmap::EnvMap;
use refshare_core::Vec3;
use std::f64::consts::PI;

/// Polar bands of normal bins.
pub const BANDS: usize = 24;
/// The weight of a cell within the slack of the horizon, as a cosine (see `cell_weight`).
pub const HORIZON_FLOOR: f64 = 0.05;
/// Most cell columns across the map.
pub const CELLS_W: usize = 64;
/// Most cell rows down the map.
pub const CELLS_H: usize = 32;

/// The product sampler of one map (module docs).
pub struct ProductSampler<'a> {
    sphere: &'a EnvSampler<'a>,
    /// First bin of each band, and the band's sector count.
    bands: Vec<(usize, usize)>,
    /// Per texel: its cell.
    cell_of: Vec<u32>,
    /// Texels grouped by cell: the cell's run is `cell_start[c]..cell_start[c + 1]`.
    cell_texels: Vec<u32>,
    cell_start: Vec<u32>,
    /// Per cell run position: the alias table over the cell's texels (local indices).
    texel_alias: Vec<(f32, u32)>,
    /// Per texel: `P(texel | cell) / Ω(texel)`.
    texel_density: Vec<f64>,
    /// Per bin, per cell: the alias table and the probability `P_b(cell)` (0 for a bin whose
    /// cells are all black: nothing above its horizon to draw).
    bin_alias: Vec<(f32, u32)>,
    bin_prob: Vec<f32>,
    cells: usize,
}

impl<'a> ProductSampler<'a> {
    /// The sampler of `sphere`'s map.
    pub fn new(sphere: &'a EnvSampler<'a>) -> ProductSampler<'a> {
        let map = sphere.map();
        let (w, h) = (map.width, map.height);
        let (cw, ch) = (w.min(CELLS_W), h.min(CELLS_H));
        let cells = cw * ch;
        let cell_of: Vec<u32> =
            (0..w * h).map(|t| ((t / w * ch / h) * cw + (t % w) * cw / w) as u32).collect();
        let (cell_texels, cell_start) = group_by_cell(&cell_of, cells);
        let power: Vec<f64> =
            (0..w * h).map(|t| luminance(map.texels[t]) * texel_solid_angle(map, t)).collect();
        let (texel_alias, texel_density, cell_power) = within_cells(map, &power, &cell_texels, &cell_start);
        let bands = band_layout();
        let slack = (bin_radius(&bands) + cell_radius(cw, ch)).min(PI / 2.0).sin();
        let cell_dirs: Vec<Vec3> = (0..cells)
            .map(|c| {
                EnvMap::direction_at(((c % cw) as f64 + 0.5) / cw as f64, ((c / cw) as f64 + 0.5) / ch as f64)
            })
            .collect();
        let bins = bands.last().map_or(0, |&(first, n)| first + n);
        let tables: Vec<BinTable> = (0..bins)
            .into_par_iter()
            .map(|b| bin_table(bin_centre(&bands, b), &cell_dirs, &cell_power, slack))
            .collect();
        let (mut bin_alias, mut bin_prob) =
            (Vec::with_capacity(bins * cells), Vec::with_capacity(bins * cells));
        for (alias, prob) in tables {
            bin_alias.extend(alias);
            bin_prob.extend(prob);
        }
        ProductSampler {
            sphere,
            bands,
            cell_of,
            cell_texels,
            cell_start,
            texel_alias,
            texel_density,
            bin_alias,
            bin_prob,
            cells,
        }
    }

    /// The map it draws from.
    #[inline]
    pub fn map(&self) -> &'a EnvMap {
        self.sphere.map()
    }

    /// The bin of unit normal `n` (map frame).
    #[inline]
    pub fn bin_of(&self, n: Vec3) -> usize {
        let theta = n.y.clamp(-1.0, 1.0).acos();
        let band = ((theta / PI * BANDS as f64) as usize).min(BANDS - 1);
        let (first, sectors) = self.bands[band];
        first + ((azimuth(n) / (2.0 * PI) * sectors as f64) as usize).min(sectors - 1)
    }

    /// Whether bin `bin` has anything to draw (a map black over its whole upper side has not).
    #[inline]
    pub fn can_draw(&self, bin: usize) -> bool {
        self.bin_alias[bin * self.cells].0 >= 0.0
    }

    /// A direction (map frame), its texel and its density (as
    /// [`ProductSampler::pdf_and_radiance`]), from four uniforms in [0, 1): the cell, the texel
    /// within it, the point within the texel. Only for a bin that [`ProductSampler::can_draw`].
    #[inline]
    pub fn sample(&self, bin: usize, u: [f64; 4]) -> (Vec3, usize, f64) {
        let table = &self.bin_alias[bin * self.cells..(bin + 1) * self.cells];
        let cell = pick(table, u[0]);
        let (start, end) = (self.cell_start[cell] as usize, self.cell_start[cell + 1] as usize);
        let texel = self.cell_texels[start + pick(&self.texel_alias[start..end], u[1])] as usize;
        let d = self.sphere.point_in_texel(texel, u[2], u[3]);
        (d, texel, self.bin_prob[bin * self.cells + cell] as f64 * self.texel_density[texel])
    }

    /// Density per unit solid angle of drawing direction `d` (map frame) for a normal of `bin`,
    /// and the map's radiance there.
    #[inline]
    pub fn pdf_and_radiance(&self, bin: usize, d: Vec3) -> (f64, [f32; 3]) {
        let texel = self.sphere.map().texel_of(d);
        let cell = self.cell_of[texel] as usize;
        let p = self.bin_prob[bin * self.cells + cell] as f64 * self.texel_density[texel];
        (p, self.sphere.radiance(texel))
    }
}

/// One alias-table draw from `u` in [0, 1): the slot, kept or sent to its alias.
#[inline]
fn pick(table: &[(f32, u32)], u: f64) -> usize {
    let x = u * table.len() as f64;
    let slot = (x as usize).min(table.len() - 1);
    let (keep, other) = table[slot];
    if ((x - slot as f64) as f32) < keep {
        slot
    } else {
        other as usize
    }
}

fn luminance(c: [f32; 3]) -> f64 {
    (0..3).map(|k| LUMINANCE[k] * c[k] as f64).sum()
}

/// The azimuth of `d` in the map's convention (`direction_at`: `u = a / 2π`), in [0, 2π).
fn azimuth(d: Vec3) -> f64 {
    let a = d.x.atan2(-d.z);
    if a < 0.0 {
        a + 2.0 * PI
    } else {
        a
    }
}

fn texel_solid_angle(map: &EnvMap, t: usize) -> f64 {
    let row = (t / map.width) as f64;
    let h = map.height as f64;
    2.0 * PI / map.width as f64 * ((PI * row / h).cos() - (PI * (row + 1.0) / h).cos())
}

/// Texel indices grouped by cell (counting sort) and each cell's start in that list.
fn group_by_cell(cell_of: &[u32], cells: usize) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; cells + 1];
    for &c in cell_of {
        start[c as usize + 1] += 1;
    }
    for c in 0..cells {
        start[c + 1] += start[c];
    }
    let mut next = start.clone();
    let mut texels = vec![0u32; cell_of.len()];
    for (t, &c) in cell_of.iter().enumerate() {
        texels[next[c as usize] as usize] = t as u32;
        next[c as usize] += 1;
    }
    (texels, start)
}

/// Per cell: the alias table over its texels by power (by solid angle in a black cell), each
/// texel's `P(texel | cell) / Ω`, and the cell's power.
fn within_cells(
    map: &EnvMap,
    power: &[f64],
    cell_texels: &[u32],
    cell_start: &[u32],
) -> (Vec<(f32, u32)>, Vec<f64>, Vec<f64>) {
    let mut alias = Vec::with_capacity(cell_texels.len());
    let mut density = vec![0.0; power.len()];
    let mut cell_power = Vec::with_capacity(cell_start.len() - 1);
    for run in cell_start.windows(2) {
        let texels = &cell_texels[run[0] as usize..run[1] as usize];
        let total: f64 = texels.iter().map(|&t| power[t as usize]).sum();
        let weight =
            |t: u32| if total > 0.0 { power[t as usize] } else { texel_solid_angle(map, t as usize) };
        let sum: f64 = texels.iter().map(|&t| weight(t)).sum();
        let p: Vec<f64> = texels.iter().map(|&t| weight(t) / sum).collect();
        for (&t, &q) in texels.iter().zip(&p) {
            density[t as usize] = q / texel_solid_angle(map, t as usize);
        }
        alias.extend(alias_table(&p));
        cell_power.push(total);
    }
    (alias, density, cell_power)
}

/// Each band's first bin and sector count.
fn band_layout() -> Vec<(usize, usize)> {
    let mut first = 0;
    (0..BANDS)
        .map(|b| {
            let theta = PI * (b as f64 + 0.5) / BANDS as f64;
            let sectors = ((2.0 * BANDS as f64 * theta.sin()).round() as usize).max(1);
            let band = (first, sectors);
            first += sectors;
            band
        })
        .collect()
}

/// The centre of bin `bin` (map frame).
fn bin_centre(bands: &[(usize, usize)], bin: usize) -> Vec3 {
    let band = bands.iter().rposition(|&(first, _)| first <= bin).expect("bin 0 is in band 0");
    let (first, sectors) = bands[band];
    EnvMap::direction_at(((bin - first) as f64 + 0.5) / sectors as f64, (band as f64 + 0.5) / BANDS as f64)
}

/// An upper bound of the angle from a normal to its bin's centre: half the band's polar width and
/// half a sector's arc where the band is widest, combined.
fn bin_radius(bands: &[(usize, usize)]) -> f64 {
    let dt = PI / BANDS as f64;
    bands
        .iter()
        .enumerate()
        .map(|(b, &(_, sectors))| {
            let widest = (dt * b as f64).sin().max((dt * (b + 1) as f64).sin());
            let widest =
                if (dt * b as f64) < PI / 2.0 && (dt * (b + 1) as f64) > PI / 2.0 { 1.0 } else { widest };
            (dt / 2.0).hypot(widest * PI / sectors as f64)
        })
        .fold(0.0, f64::max)
}

/// An upper bound of the angle from a direction to its cell's centre.
fn cell_radius(cw: usize, ch: usize) -> f64 {
    (PI / (2 * ch) as f64).hypot(PI / cw as f64)
}

/// A bin's alias table over the cells and each cell's probability.
type BinTable = (Vec<(f32, u32)>, Vec<f32>);

/// The cosine factor of a cell at cosine `c` from the bin's centre: the clamped cosine, plus a
/// floor of [`HORIZON_FLOOR`] within the slack, so a bright source just above the horizon of
/// some normal of the bin is still drawn (module docs).
fn cell_weight(c: f64, slack: f64) -> f64 {
    if c > -slack {
        c.max(0.0) + HORIZON_FLOOR
    } else {
        0.0
    }
}

/// A bin's alias table and probabilities over the cells (module docs); a first entry of −1 marks a
/// bin with nothing to draw.
fn bin_table(n: Vec3, cell_dirs: &[Vec3], cell_power: &[f64], slack: f64) -> BinTable {
    let weight: Vec<f64> =
        cell_dirs.iter().zip(cell_power).map(|(d, &p)| p * cell_weight(n.dot(*d), slack)).collect();
    let total: f64 = weight.iter().sum();
    if total <= 0.0 {
        let mut alias = vec![(0.0, 0); weight.len()];
        alias[0].0 = -1.0;
        return (alias, vec![0.0; weight.len()]);
    }
    let p: Vec<f64> = weight.iter().map(|w| w / total).collect();
    (alias_table(&p), p.iter().map(|&x| x as f32).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn sunny() -> EnvMap {
        let (w, h) = (96, 48);
        let texels = (0..w * h)
            .map(|i| {
                let (row, col) = (i / w, i % w);
                let up = 1.0 - row as f32 / h as f32;
                if (row, col) == (9, 30) {
                    [300.0, 280.0, 200.0]
                } else if row > h * 3 / 4 {
                    [0.0; 3] // a black ground
                } else {
                    [0.2 + up, 0.3 + up, 0.5 + up]
                }
            })
            .collect();
        EnvMap::new(w, h, texels, Path::new("sunny")).unwrap()
    }

    /// Directions of a fine Fibonacci sphere, each of solid angle 4π / n.
    fn sphere(n: usize) -> Vec<Vec3> {
        crate::transfer::fibonacci_sphere(n)
    }

    #[test]
    fn every_bins_density_integrates_to_one_and_covers_the_upper_side_of_its_normals() {
        let map = sunny();
        let sphere_sampler = EnvSampler::new(&map);
        let s = ProductSampler::new(&sphere_sampler);
        let dirs = sphere(400_000);
        for n in [Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.6, 0.0, -0.8), Vec3::new(0.3, -0.9, 0.3).normalize()]
        {
            let bin = s.bin_of(n);
            let total: f64 =
                dirs.iter().map(|d| s.pdf_and_radiance(bin, *d).0 * 4.0 * PI / dirs.len() as f64).sum();
            assert!((total - 1.0).abs() < 0.01, "normal {n:?}: ∫ p = {total}");
        }
        // Above the horizon of any normal, where the map is not black, the density is > 0: 1500
        // normals (about two per bin) against 20 000 directions, and 16 directions just above
        // the horizon of each.
        let dirs = sphere(20_000);
        let mut rng = refshare_rbf::SplitMix64::new(11);
        for n in sphere(1500) {
            let bin = s.bin_of(n);
            let frame = refshare_core::Frame::from_normal(n);
            let grazing = (0..16).map(|_| {
                let phi = 2.0 * PI * rng.unit_f64();
                frame.to_world(Vec3::new(phi.cos(), phi.sin(), 1e-3).normalize())
            });
            for d in dirs.iter().copied().chain(grazing) {
                let (p, radiance) = s.pdf_and_radiance(bin, d);
                assert!(
                    n.dot(d) <= 0.0 || luminance(radiance) <= 0.0 || p > 0.0,
                    "normal {n:?}, direction {d:?}: above the horizon, lit, and p = 0"
                );
            }
        }
    }

    #[test]
    fn draws_follow_the_density_they_report() {
        let map = sunny();
        let sphere_sampler = EnvSampler::new(&map);
        let s = ProductSampler::new(&sphere_sampler);
        let n = Vec3::new(0.5, 0.5, 0.7).normalize();
        let bin = s.bin_of(n);
        assert!(s.can_draw(bin));
        let mut rng = refshare_rbf::SplitMix64::new(3);
        let draws = 400_000;
        let mut counts = vec![0usize; s.cells];
        for _ in 0..draws {
            let u = [rng.unit_f64(), rng.unit_f64(), rng.unit_f64(), rng.unit_f64()];
            let (d, texel, p) = s.sample(bin, u);
            assert!((d.length() - 1.0).abs() < 1e-9);
            assert_eq!(map.texel_of(d), texel, "{d:?}");
            let (q, _) = s.pdf_and_radiance(bin, d);
            assert!((p - q).abs() <= 1e-9 * p, "{p} vs {q}");
            counts[s.cell_of[texel] as usize] += 1;
        }
        // Each cell is drawn in proportion to its probability: Pearson's χ² over the cells
        // expected 5 times or more is within 6 standard deviations of its degrees of freedom,
        // and the cells expected less than that are drawn about as rarely.
        let probs = &s.bin_prob[bin * s.cells..(bin + 1) * s.cells];
        let (mut chi2, mut dof, mut rare, mut rare_expected) = (0.0f64, 0.0f64, 0usize, 0.0f64);
        for (&c, &p) in counts.iter().zip(probs) {
            let expected = p as f64 * draws as f64;
            if expected >= 5.0 {
                chi2 += (c as f64 - expected).powi(2) / expected;
                dof += 1.0;
            } else {
                rare += c;
                rare_expected += expected;
            }
        }
        dof -= 1.0;
        assert!(
            dof > 500.0 && chi2 < dof + 6.0 * (2.0 * dof).sqrt(),
            "χ² {chi2} on {dof} degrees of freedom"
        );
        assert!((rare as f64) < 2.0 * rare_expected + 20.0, "{rare} rare draws, {rare_expected} expected");
    }

    #[test]
    fn a_bin_facing_only_black_has_nothing_to_draw() {
        let (w, h) = (32, 16);
        // Bright only within 45° of the zenith: beyond the slack of a normal facing down.
        let texels = (0..w * h).map(|i| if i / w < h / 4 { [1.0; 3] } else { [0.0; 3] }).collect();
        let map = EnvMap::new(w, h, texels, Path::new("a cap")).unwrap();
        let sphere_sampler = EnvSampler::new(&map);
        let s = ProductSampler::new(&sphere_sampler);
        assert!(s.can_draw(s.bin_of(Vec3::new(0.0, 1.0, 0.0))));
        assert!(!s.can_draw(s.bin_of(Vec3::new(0.0, -1.0, 0.0))));
    }
}

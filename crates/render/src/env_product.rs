//! Drawing environment-map directions in proportion to the map **times a clamped cosine about
//! the pixel's normal**: the product sampler of [`crate::render_env`].
//!
//! A direction drawn from the whole map lands below a pixel's horizon about half the time, and
//! above it ignores the cosine, so a diffuse pixel under a smooth sky is sampled hardly better
//! than uniformly. A distribution per pixel would cost a table per pixel; instead the normals are
//! binned and each bin holds one table over coarse **cells** of the map:
//!
//! ```text
//! P_b(cell) ∝ Φ(cell) · κ(c),   c = cos(n_b, d_cell)
//! κ(c)      = c where c ≥ s,  (c + s)² / 4s where |c| < s,  0 where c ≤ −s
//! p_b(d)    = P_b(cell(d)) · P(texel(d) | cell) / Ω(texel(d)),  P(texel | cell) ∝ power
//! ```
//!
//! with `Φ(cell)` the cell's power (its texels' radiance per channel over the map's power in that
//! channel, summed over channels, × solid angle: `texel_power`), `n_b` the bin's centre, `d_cell` the cell's,
//! and the slack `s = sin(r_bin + r_cell)` (the largest angle from a normal to its bin's centre
//! plus from a direction to its cell's). `κ` is the clamped cosine averaged over a cosine offset
//! spread evenly over `±s`, what a bin's normals and a cell's directions see on average: every
//! direction above the horizon of every normal in the bin keeps a positive weight, so a bright
//! source just above some normal's horizon (but below the bin centre's) stays in reach, and away
//! from the horizon the weight is the cosine itself. (An earlier `max(c, 0) + 0.05` over-weighted
//! every low cell: 1.4× the samples for the same noise on S2 under the sky.) A draw picks a
//! cell by inverting the bin's cumulative table over the cells ordered brightest first (not an
//! alias table: inversion keeps stratified uniforms stratified, and a sun is one run of the
//! table, so a pixel's samples of one pass split between the sun and the sky in proportion,
//! not by chance; a guide of `GUIDE` places per table narrows the search to a short
//! stretch), a texel by the cell's alias table, then a point uniform in the
//! texel's solid angle ([`EnvSampler::point_in_texel`]). The renderer pairs it with cosine
//! sampling by the balance heuristic, so the estimate stays unbiased even where a bin's table is
//! coarse; the bins only decide how much of the budget lands where it matters.
//!
//! Bins: `BANDS` bands of equal polar angle about `+y` (map frame), each cut into
//! `max(1, round(2 · BANDS · sin θ))` equal azimuth sectors, about 3.75° square; the renderer
//! builds tables only for the bins its pixels use ([`ProductSampler::for_normals`]). Cells: at
//! most `CELLS_W × CELLS_H` blocks of texels (the texels themselves on a smaller map). Bins and
//! cells were refined together from 24 bands and 64 × 32 cells, against the samples S2 needs
//! for 1 % noise under the sky (docs/RESULTS.md, "The sampler").

use crate::env_sampler::{alias_table, EnvSampler};
use rayon::prelude::*;
use refshare_capture::envmap::EnvMap;
use refshare_core::Vec3;
use std::f64::consts::PI;

/// Polar bands of normal bins.
pub const BANDS: usize = 48;
/// Most cell columns across the map.
pub const CELLS_W: usize = 128;
/// Most cell rows down the map.
pub const CELLS_H: usize = 64;

/// The product sampler of one map (module docs).
pub struct ProductSampler<'a> {
    sphere: &'a EnvSampler<'a>,
    /// First bin of each band, and the band's sector count.
    bands: Vec<(usize, usize)>,
    /// Per texel: its cell.
    cell_of: Vec<u32>,
    /// Per place in table order: the run of [`ProductSampler::slots`] of that cell's texels.
    runs: Vec<(u32, u32)>,
    /// Texels grouped by cell, each with what a draw of it reads (one record, not four lookups
    /// in four texel-sized arrays: those loads missed the cache on nearly every sample).
    slots: Vec<TexelSlot>,
    /// Per texel: `P(texel | cell) / Ω(texel)`.
    texel_density: Vec<f64>,
    /// Per bin, the index of its table, or [`NO_TABLE`] for a bin not asked for.
    table_of: Vec<u32>,
    /// Per table, per cell: the cumulative probability up to and including the cell, 1 from the
    /// last positive cell on (all 0 for a bin whose cells are all black: nothing above its
    /// horizon to draw). `P_b(cell)` is the step at the cell: the draw inverts this very table,
    /// so the density it reports is exactly the one it draws from, rounding included.
    cdf: Vec<f32>,
    /// Per table, [`GUIDE`] + 1 places: where in its cumulative table `u = k / GUIDE` lands, so
    /// that inverting the table searches one short stretch instead of all of it.
    guide: Vec<u32>,
    /// Each cell's place in table order, brightest (radiance per solid angle) first: a sun's
    /// cells are one run of the table, not one per row of cells, so stratified draws split
    /// between the sun and the sky by its share, not by chance.
    rank: Vec<u32>,
    cells: usize,
}

impl<'a> ProductSampler<'a> {
    /// The sampler of `sphere`'s map, with a table for every bin.
    pub fn new(sphere: &'a EnvSampler<'a>) -> ProductSampler<'a> {
        ProductSampler::build(sphere, None)
    }

    /// The sampler of `sphere`'s map with tables only for the bins of `normals` (unit, map
    /// frame): an image's normals face its camera, so about half the bins.
    pub fn for_normals(
        sphere: &'a EnvSampler<'a>,
        normals: impl Iterator<Item = Vec3>,
    ) -> ProductSampler<'a> {
        let bands = band_layout();
        let mut wanted = vec![false; bin_count(&bands)];
        normals.for_each(|n| wanted[bin_index(&bands, n)] = true);
        ProductSampler::build(sphere, Some(wanted))
    }

    fn build(sphere: &'a EnvSampler<'a>, wanted: Option<Vec<bool>>) -> ProductSampler<'a> {
        let map = sphere.map();
        let (w, h) = (map.width, map.height);
        let (cw, ch) = (w.min(CELLS_W), h.min(CELLS_H));
        let cells = cw * ch;
        let cell_of: Vec<u32> =
            (0..w * h).map(|t| ((t / w * ch / h) * cw + (t % w) * cw / w) as u32).collect();
        let (cell_texels, cell_start) = group_by_cell(&cell_of, cells);
        let power = texel_power(map);
        let (texel_alias, texel_density, cell_power) = within_cells(map, &power, &cell_texels, &cell_start);
        let slots = cell_texels
            .iter()
            .zip(&texel_alias)
            .map(|(&t, &(keep, other))| TexelSlot {
                keep,
                other,
                texel: t,
                radiance: map.texels[t as usize],
                density: texel_density[t as usize],
            })
            .collect();
        let bands = band_layout();
        let slack = (bin_radius(&bands) + cell_radius(cw, ch)).min(PI / 2.0).sin();
        let cell_dirs: Vec<Vec3> = (0..cells)
            .map(|c| {
                EnvMap::direction_at(((c % cw) as f64 + 0.5) / cw as f64, ((c / cw) as f64 + 0.5) / ch as f64)
            })
            .collect();
        let bins = bin_count(&bands);
        let built: Vec<usize> = (0..bins).filter(|&b| wanted.as_ref().is_none_or(|w| w[b])).collect();
        let mut table_of = vec![NO_TABLE; bins];
        for (t, &b) in built.iter().enumerate() {
            table_of[b] = t as u32;
        }
        let order = brightest_first(map, &cell_power, &cell_texels, &cell_start);
        let mut rank = vec![0u32; cells];
        for (r, &c) in order.iter().enumerate() {
            rank[c as usize] = r as u32;
        }
        let runs = order.iter().map(|&c| (cell_start[c as usize], cell_start[c as usize + 1])).collect();
        let mut cdf = vec![0.0f32; built.len() * cells];
        // Cell directions and powers in table order, so a bin's weights are one pass over both.
        let ordered: Vec<(Vec3, f64)> =
            order.iter().map(|&c| (cell_dirs[c as usize], cell_power[c as usize])).collect();
        cdf.par_chunks_mut(cells.max(1)).zip(&built).for_each_init(Vec::new, |weights, (table, &b)| {
            let n = bin_centre(&bands, b);
            weights.clear();
            weights.extend(ordered.iter().map(|&(d, power)| power * cell_weight(n.dot(d), slack)));
            cumulative_into(weights, table)
        });
        let guide = cdf.par_chunks(cells.max(1)).flat_map_iter(guide_of).collect();
        ProductSampler {
            sphere,
            bands,
            cell_of,
            runs,
            slots,
            texel_density,
            table_of,
            cdf,
            guide,
            rank,
            cells,
        }
    }

    /// Bin `bin`'s cumulative table (None: not built).
    #[inline]
    fn table(&self, bin: usize) -> Option<&[f32]> {
        self.table_and_guide(bin).map(|(cdf, _)| cdf)
    }

    /// Bin `bin`'s cumulative table and its guide (None: not built).
    #[inline]
    fn table_and_guide(&self, bin: usize) -> Option<(&[f32], &[u32])> {
        let t = self.table_of[bin] as usize;
        (self.table_of[bin] != NO_TABLE).then(|| {
            (
                &self.cdf[t * self.cells..(t + 1) * self.cells],
                &self.guide[t * (GUIDE + 1)..(t + 1) * (GUIDE + 1)],
            )
        })
    }

    /// `P_b(cell)`: the step of bin `bin`'s cumulative table at `cell` (0 for a bin not built).
    #[inline]
    pub fn cell_probability(&self, bin: usize, cell: usize) -> f64 {
        self.table(bin).map_or(0.0, |cdf| step(cdf, self.rank[cell] as usize))
    }

    /// The map it draws from.
    #[inline]
    pub fn map(&self) -> &'a EnvMap {
        self.sphere.map()
    }

    /// How many bins of normals.
    #[inline]
    pub fn bins(&self) -> usize {
        self.table_of.len()
    }

    /// The bin of unit normal `n` (map frame).
    #[inline]
    pub fn bin_of(&self, n: Vec3) -> usize {
        bin_index(&self.bands, n)
    }

    /// Whether bin `bin` has anything to draw (a map black over its whole upper side has not,
    /// nor a bin [`ProductSampler::for_normals`] was not asked for).
    #[inline]
    pub fn can_draw(&self, bin: usize) -> bool {
        self.table(bin).is_some_and(|cdf| cdf[self.cells - 1] > 0.0)
    }

    /// A direction (map frame), its texel, its density (as
    /// [`ProductSampler::pdf_and_radiance`]) and the map's radiance there, from four uniforms in
    /// [0, 1): the cell, the texel within it, the point within the texel. Only for a bin that
    /// [`ProductSampler::can_draw`]. The cell is `u[0]`'s by inversion, so stratified `u[0]` give
    /// stratified cells.
    #[inline]
    pub fn sample(&self, bin: usize, u: [f64; 4]) -> Draw {
        let (cdf, guide) = self.table_and_guide(bin).expect("sample() only for a bin that can draw");
        let r = invert(cdf, guide, u[0]).min(self.cells - 1);
        let (start, end) = self.runs[r];
        let run = &self.slots[start as usize..end as usize];
        let slot = &run[pick(run, u[1])];
        Draw {
            direction: self.sphere.point_in_texel(slot.texel as usize, u[2], u[3]),
            texel: slot.texel as usize,
            pdf: step(cdf, r) * slot.density,
            radiance: slot.radiance,
        }
    }

    /// Density per unit solid angle of drawing direction `d` (map frame) for a normal of `bin`,
    /// and the map's radiance there.
    #[inline]
    pub fn pdf_and_radiance(&self, bin: usize, d: Vec3) -> (f64, [f32; 3]) {
        let texel = self.sphere.map().texel_of(d);
        let cell = self.cell_of[texel] as usize;
        let p = self.cell_probability(bin, cell) * self.texel_density[texel];
        (p, self.sphere.radiance(texel))
    }
}

/// A draw of [`ProductSampler::sample`].
#[derive(Clone, Copy, Debug)]
pub struct Draw {
    /// Unit direction, map frame.
    pub direction: Vec3,
    /// The texel it lies in.
    pub texel: usize,
    /// Its density per unit solid angle.
    pub pdf: f64,
    /// The map's radiance there.
    pub radiance: [f32; 3],
}

/// One texel of a cell's run: its alias-table slot (`keep`, and `other` within the run), the
/// texel, its radiance and `P(texel | cell) / Ω(texel)`.
#[derive(Clone, Copy)]
struct TexelSlot {
    keep: f32,
    other: u32,
    texel: u32,
    radiance: [f32; 3],
    density: f64,
}

/// Places in each table's guide (a power of two, so `u · GUIDE` and `k / GUIDE` are exact).
const GUIDE: usize = 256;

/// A table's guide: for `k = 0..=GUIDE`, how many of its entries are `≤ k / GUIDE`.
fn guide_of(cdf: &[f32]) -> impl Iterator<Item = u32> + '_ {
    (0..=GUIDE).map(|k| cdf.partition_point(|&c| c as f64 <= k as f64 / GUIDE as f64) as u32)
}

/// How many entries of `cdf` are `≤ u` (`u` in [0, 1)): what `partition_point` over the whole
/// table gives, searched between the guide's bounds for `u`'s stretch. The count is monotone in
/// `u`, so for `k / GUIDE ≤ u < (k + 1) / GUIDE` it lies between `guide[k]` and `guide[k + 1]`.
#[inline]
fn invert(cdf: &[f32], guide: &[u32], u: f64) -> usize {
    let k = ((u * GUIDE as f64) as usize).min(GUIDE - 1);
    let (lo, hi) = (guide[k] as usize, guide[k + 1] as usize);
    lo + cdf[lo..hi].partition_point(|&c| c as f64 <= u)
}

/// The probability of place `r` of a cumulative table: its step.
#[inline]
fn step(cdf: &[f32], r: usize) -> f64 {
    cdf[r] as f64 - if r > 0 { cdf[r - 1] as f64 } else { 0.0 }
}

/// One alias-table draw from `u` in [0, 1): the slot, kept or sent to its alias.
#[inline]
fn pick(run: &[TexelSlot], u: f64) -> usize {
    let x = u * run.len() as f64;
    let slot = (x as usize).min(run.len() - 1);
    if ((x - slot as f64) as f32) < run[slot].keep {
        slot
    } else {
        run[slot].other as usize
    }
}

/// Each texel's **power** as the sampler weighs it: its radiance in each channel over the map's
/// whole power in that channel, summed over the channels, × its solid angle. One sample serves
/// all three channels, and a white sun in a blue sky holds a larger share of the red light than
/// of the blue; weighing each channel by its own share (the mixture of the three channels'
/// densities) needed 7–10 % fewer samples than luminance on S2 under `refshare sky` with and
/// without its sun. A map black in a channel leaves that channel out.
fn texel_power(map: &EnvMap) -> Vec<f64> {
    let n = map.texels.len();
    let total: [f64; 3] =
        std::array::from_fn(|k| (0..n).map(|t| map.texels[t][k] as f64 * texel_solid_angle(map, t)).sum());
    let scale = total.map(|p| if p > 0.0 { 1.0 / p } else { 0.0 });
    (0..n)
        .map(|t| {
            let c = map.texels[t];
            (0..3).map(|k| c[k] as f64 * scale[k]).sum::<f64>() * texel_solid_angle(map, t)
        })
        .collect()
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

/// A bin index that no table has.
const NO_TABLE: u32 = u32::MAX;

fn bin_count(bands: &[(usize, usize)]) -> usize {
    bands.last().map_or(0, |&(first, n)| first + n)
}

/// The bin of unit normal `n` (map frame).
fn bin_index(bands: &[(usize, usize)], n: Vec3) -> usize {
    let theta = n.y.clamp(-1.0, 1.0).acos();
    let band = ((theta / PI * BANDS as f64) as usize).min(BANDS - 1);
    let (first, sectors) = bands[band];
    first + ((azimuth(n) / (2.0 * PI) * sectors as f64) as usize).min(sectors - 1)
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

/// The cosine factor `κ(c)` of a cell at cosine `c` from the bin's centre (module docs).
fn cell_weight(c: f64, slack: f64) -> f64 {
    if c >= slack {
        c
    } else if c > -slack {
        (c + slack) * (c + slack) / (4.0 * slack)
    } else {
        0.0
    }
}

/// The cumulative table of `weights` into `cdf` (module docs): 1 from the last positive entry
/// on, so every `u` in [0, 1) finds an entry that can be drawn; all 0 where every weight is 0
/// (a bin with nothing to draw).
pub(crate) fn cumulative_into(weights: &[f64], cdf: &mut [f32]) {
    let total: f64 = weights.iter().sum();
    if total <= 0.0 {
        return;
    }
    let mut sum = 0.0;
    for (out, &w) in cdf.iter_mut().zip(weights) {
        sum += w;
        *out = (sum / total).min(1.0) as f32;
    }
    let last = weights.iter().rposition(|&w| w > 0.0).expect("a positive total has a positive weight");
    cdf[last..].fill(1.0);
}

/// The cells by radiance (power over solid angle), brightest first; ties in index order.
fn brightest_first(map: &EnvMap, cell_power: &[f64], cell_texels: &[u32], cell_start: &[u32]) -> Vec<u32> {
    let radiance: Vec<f64> = cell_start
        .windows(2)
        .zip(cell_power)
        .map(|(run, &power)| {
            let texels = &cell_texels[run[0] as usize..run[1] as usize];
            power / texels.iter().map(|&t| texel_solid_angle(map, t as usize)).sum::<f64>()
        })
        .collect();
    let mut order: Vec<u32> = (0..cell_power.len() as u32).collect();
    order.sort_by(|&a, &b| radiance[b as usize].total_cmp(&radiance[a as usize]).then(a.cmp(&b)));
    order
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
        // normals (one per two bins) against 20 000 directions, and 16 directions just above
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
                    n.dot(d) <= 0.0 || radiance.iter().sum::<f32>() <= 0.0 || p > 0.0,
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
            let crate::env_product::Draw { direction: d, texel, pdf: p, radiance } = s.sample(bin, u);
            assert_eq!(radiance, map.texels[texel]);
            assert!((d.length() - 1.0).abs() < 1e-9);
            assert_eq!(map.texel_of(d), texel, "{d:?}");
            let (q, _) = s.pdf_and_radiance(bin, d);
            assert!((p - q).abs() <= 1e-9 * p, "{p} vs {q}");
            counts[s.cell_of[texel] as usize] += 1;
        }
        // Each cell is drawn in proportion to its probability: Pearson's χ² over the cells
        // expected 5 times or more is within 6 standard deviations of its degrees of freedom,
        // and the cells expected less than that are drawn about as rarely.
        let (mut chi2, mut dof, mut rare, mut rare_expected) = (0.0f64, 0.0f64, 0usize, 0.0f64);
        for (cell, &c) in counts.iter().enumerate() {
            let p = s.cell_probability(bin, cell);
            let expected = p * draws as f64;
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
    fn the_guided_inversion_finds_what_a_search_of_the_whole_table_finds() {
        let map = sunny();
        let sphere_sampler = EnvSampler::new(&map);
        let s = ProductSampler::new(&sphere_sampler);
        let mut rng = refshare_rbf::SplitMix64::new(5);
        // Every 16th table: the tables differ only in their weights.
        for t in (0..s.cdf.len() / s.cells).step_by(16) {
            let cdf = &s.cdf[t * s.cells..(t + 1) * s.cells];
            let guide = &s.guide[t * (GUIDE + 1)..(t + 1) * (GUIDE + 1)];
            // Random points, the guide's own edges, and every table entry's value and the
            // floats either side of it: where a search could step off by one.
            let edges = (0..GUIDE).map(|k| k as f64 / GUIDE as f64);
            let entries = cdf.iter().filter(|&&c| c < 1.0).flat_map(|&c| {
                [c.next_down(), c, c.next_up()].into_iter().map(f64::from).filter(|u| (0.0..1.0).contains(u))
            });
            let random = (0..200).map(|_| rng.unit_f64());
            for u in edges.chain(entries).chain(random) {
                let whole = cdf.partition_point(|&c| c as f64 <= u);
                assert_eq!(invert(cdf, guide, u), whole, "table {t}, u = {u}");
            }
        }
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

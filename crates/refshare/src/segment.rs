//! Automatic segmentation into materials: a label map from the samples alone, for the regions
//! model when no label map is given.
//!
//! Each texel with samples gets a feature vector from its own samples (`f` = BRDF value):
//!
//! | feature | what it separates |
//! |---|---|
//! | chromaticity `(r, g) / (r + g + b)` of the per-channel median of `f` | coloured materials |
//! | `log` of the median of `r + g + b` | dark from light materials |
//! | `log(max / median)` of `r + g + b` over the texel's samples | glossy from matte |
//!
//! Features are averaged over the 3×3 neighbourhood (a texel sees only K samples, one per input),
//! scaled to unit spread (median absolute deviation), clipped at ±3 and clustered by k-means
//! (k-means++ start, seeded). Labels are then cleaned by two passes of a 3×3 majority filter,
//! which also labels texels without samples from their neighbours; texels far from any sample
//! get the largest cluster. Labels are `0..k`, ordered by cluster size (0 largest).

use crate::samples::SampleSet;
use crate::stats::median;
use crate::texture::{Grid, TexelMap};
use refshare_rbf::SplitMix64;

const FEATURES: usize = 4;
const ITERATIONS: usize = 30;
/// Weights of the features after standardizing (chromaticity r, g, brightness, gloss). With the
/// gloss feature DiLiGenT reading (K = 5, 2 segments, diffuse-base per region) scored 0.3050,
/// without it 0.3070.
const WEIGHTS: [f64; FEATURES] = [1.0, 1.0, 1.0, 1.0];
/// Standardized features are clipped to ±this many robust standard deviations: a few hundred
/// texels far out (grazing, shadowed) otherwise draw a k-means centre of their own and the
/// materials end up in one cluster (DiLiGenT ball and cat side by side, K = 5: 595 texels against
/// the rest; with the clip the two objects split with 45 pixels on the wrong side; docs/RESULTS.md,
/// "Two objects side by side"). 3 is the usual outlier bound, not tuned.
const CLIP: f64 = 3.0;

/// Cluster the samples' texels into at most `segments` materials (module docs).
pub fn segment(samples: &SampleSet, segments: usize, seed: u64) -> TexelMap<u8> {
    let grid = samples.grid;
    let raw = texel_features(samples);
    let smooth = neighbourhood_mean(grid, &raw);
    let present: Vec<usize> = (0..grid.len()).filter(|&t| smooth[t].is_some()).collect();
    let mut points: Vec<[f64; FEATURES]> = present.iter().map(|&t| smooth[t].unwrap_or_default()).collect();
    standardize(&mut points);
    let k = segments.clamp(1, 255).min(points.len().max(1));
    let assignment = kmeans(&points, k, seed);
    let mut labels: Vec<Option<u8>> = vec![None; grid.len()];
    for (&t, &a) in present.iter().zip(&assignment) {
        labels[t] = Some(a);
    }
    let labels = relabel_by_size(labels, k);
    let labels = majority_filter(grid, &majority_filter(grid, &labels));
    TexelMap { grid, texels: labels.into_iter().map(|l| l.unwrap_or(0)).collect() }
}

/// Per texel: the module's features from its own samples (`None` without samples).
fn texel_features(samples: &SampleSet) -> Vec<Option<[f64; FEATURES]>> {
    let grid = samples.grid;
    let mut of_texel: Vec<Vec<[f32; 3]>> = vec![Vec::new(); grid.len()];
    for (xy, v) in samples.xy.iter().zip(&samples.value) {
        of_texel[grid.texel_of([xy[0] as f64, xy[1] as f64])].push(*v);
    }
    of_texel
        .into_iter()
        .map(|values| {
            if values.is_empty() {
                return None;
            }
            let channel = |k: usize| median(&mut values.iter().map(|v| v[k].max(0.0)).collect::<Vec<_>>());
            let m = [channel(0), channel(1), channel(2)].map(f64::from);
            let mut sums: Vec<f32> = values.iter().map(|v| (v[0] + v[1] + v[2]).max(0.0)).collect();
            let peak = sums.iter().copied().fold(0.0f32, f32::max) as f64;
            let total = (m[0] + m[1] + m[2]).max(1e-6);
            let typical = (median(&mut sums) as f64).max(1e-6);
            Some([m[0] / total, m[1] / total, total.ln(), (peak.max(typical) / typical).ln()])
        })
        .collect()
}

/// The mean of the features over each texel's 3×3 neighbourhood (texels with samples only).
fn neighbourhood_mean(grid: Grid, raw: &[Option<[f64; FEATURES]>]) -> Vec<Option<[f64; FEATURES]>> {
    (0..grid.len())
        .map(|t| {
            raw[t]?;
            let mut sum = [0.0; FEATURES];
            let mut n = 0.0;
            for u in neighbours(grid, t) {
                if let Some(f) = raw[u] {
                    (0..FEATURES).for_each(|i| sum[i] += f[i]);
                    n += 1.0;
                }
            }
            Some(sum.map(|s| s / n))
        })
        .collect()
}

/// Texel `t` and its 8 neighbours inside the grid.
fn neighbours(grid: Grid, t: usize) -> impl Iterator<Item = usize> {
    let (r, c) = grid.row_col(t);
    let rows = r.saturating_sub(1)..=(r + 1).min(grid.height - 1);
    rows.flat_map(move |rr| {
        let cols = c.saturating_sub(1)..=(c + 1).min(grid.width - 1);
        cols.map(move |cc| rr * grid.width + cc)
    })
}

/// Centre each feature on its median and scale it by its median absolute deviation, so no
/// feature's units dominate the distances, clipped at ±[`CLIP`]; then weight it ([`WEIGHTS`]).
fn standardize(points: &mut [[f64; FEATURES]]) {
    for i in 0..FEATURES {
        let mut col: Vec<f32> = points.iter().map(|p| p[i] as f32).collect();
        let centre = median(&mut col) as f64;
        let mut dev: Vec<f32> = points.iter().map(|p| (p[i] - centre).abs() as f32).collect();
        let spread = (1.4826 * median(&mut dev) as f64).max(1e-6);
        points.iter_mut().for_each(|p| p[i] = WEIGHTS[i] * ((p[i] - centre) / spread).clamp(-CLIP, CLIP));
    }
}

fn distance2(a: &[f64; FEATURES], b: &[f64; FEATURES]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Lloyd's k-means from a k-means++ start; the cluster index of each point.
fn kmeans(points: &[[f64; FEATURES]], k: usize, seed: u64) -> Vec<u8> {
    if points.is_empty() {
        return Vec::new();
    }
    let mut centres = kmeans_plus_plus(points, k, seed);
    let mut assignment = vec![0u8; points.len()];
    for _ in 0..ITERATIONS {
        let mut changed = false;
        for (p, a) in points.iter().zip(assignment.iter_mut()) {
            let best = nearest(&centres, p);
            changed |= best != *a;
            *a = best;
        }
        let mut sums = vec![([0.0; FEATURES], 0usize); centres.len()];
        for (p, &a) in points.iter().zip(&assignment) {
            let (s, n) = &mut sums[a as usize];
            (0..FEATURES).for_each(|i| s[i] += p[i]);
            *n += 1;
        }
        for (c, (s, n)) in centres.iter_mut().zip(&sums) {
            if *n > 0 {
                *c = s.map(|x| x / *n as f64);
            }
        }
        if !changed {
            break;
        }
    }
    assignment
}

fn nearest(centres: &[[f64; FEATURES]], p: &[f64; FEATURES]) -> u8 {
    let d = |i: usize| distance2(&centres[i], p);
    (0..centres.len()).min_by(|&a, &b| d(a).total_cmp(&d(b))).unwrap_or(0) as u8
}

/// k-means++: each next centre drawn with probability proportional to the squared distance to
/// the nearest centre so far.
fn kmeans_plus_plus(points: &[[f64; FEATURES]], k: usize, seed: u64) -> Vec<[f64; FEATURES]> {
    let mut rng = SplitMix64::new(seed ^ 0x5E65_4D45_4E54);
    let mut centres = vec![points[rng.below(points.len())]];
    let mut d2: Vec<f64> = points.iter().map(|p| distance2(p, &centres[0])).collect();
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        if total <= 0.0 {
            break; // fewer distinct points than clusters
        }
        let mut target = rng.unit_f64() * total;
        let pick = d2.iter().position(|&d| {
            target -= d;
            target <= 0.0
        });
        let c = points[pick.unwrap_or(points.len() - 1)];
        d2.iter_mut().zip(points).for_each(|(d, p)| *d = d.min(distance2(p, &c)));
        centres.push(c);
    }
    centres
}

/// Renumber clusters so label 0 is the largest, 1 the next, ...
fn relabel_by_size(labels: Vec<Option<u8>>, k: usize) -> Vec<Option<u8>> {
    let mut count = vec![0usize; k];
    labels.iter().flatten().for_each(|&l| count[l as usize] += 1);
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by_key(|&c| (std::cmp::Reverse(count[c]), c));
    let mut new_of = vec![0u8; k];
    for (new, &old) in order.iter().enumerate() {
        new_of[old] = new as u8;
    }
    labels.into_iter().map(|l| l.map(|l| new_of[l as usize])).collect()
}

/// Each texel takes the most common label of its 3×3 neighbourhood (ties: its own, then the
/// smaller label); a texel with no labelled neighbour stays unlabelled.
fn majority_filter(grid: Grid, labels: &[Option<u8>]) -> Vec<Option<u8>> {
    (0..grid.len())
        .map(|t| {
            let mut count = [0u16; 256];
            neighbours(grid, t).filter_map(|u| labels[u]).for_each(|l| count[l as usize] += 1);
            let best = (0..256).max_by_key(|&l| (count[l], std::cmp::Reverse(l)))?;
            match (count[best], labels[t]) {
                (0, own) => own,
                (n, Some(own)) if count[own as usize] == n => Some(own),
                _ => Some(best as u8),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample set over a `w × h` grid whose left half is red and matte, right half grey and
    /// glossy (one of four samples per texel is a bright highlight).
    fn two_materials(w: usize, h: usize) -> SampleSet {
        let grid = Grid::new(w, h, "test").unwrap();
        let mut set = SampleSet { grid, ..SampleSet::default() };
        for t in 0..grid.len() {
            let (r, c) = grid.row_col(t);
            let xy = [(c as f32 + 0.5) / w as f32, 1.0 - (r as f32 + 0.5) / h as f32];
            for s in 0..4 {
                let value = if c < w / 2 {
                    [0.2, 0.05, 0.05]
                } else if s == 0 {
                    [2.0, 2.0, 2.0]
                } else {
                    [0.1, 0.1, 0.1]
                };
                set.xy.push(xy);
                set.value.push(value);
            }
        }
        set
    }

    #[test]
    fn two_materials_split_at_their_border_and_every_texel_is_labelled() {
        let (w, h) = (20, 10);
        let labels = segment(&two_materials(w, h), 2, 3);
        let left = labels.texels[0];
        for t in 0..w * h {
            let expected = if t % w < w / 2 { left } else { 1 - left };
            assert_eq!(labels.texels[t], expected, "texel {t}");
        }
        assert_eq!(segment(&two_materials(w, h), 2, 3), labels, "seeded");
        // One material asked for one segment; more segments than materials leave spare labels unused.
        assert!(segment(&two_materials(w, h), 1, 3).texels.iter().all(|&l| l == 0));
    }

    #[test]
    fn a_few_extreme_texels_do_not_take_a_cluster_from_the_materials() {
        // One texel in 23 a thousand times too bright (as grazing or badly shadowed texels can
        // be): without the clip they drew the second centre and both materials shared the first.
        let (w, h) = (40, 20);
        let mut set = two_materials(w, h);
        for (s, v) in set.value.iter_mut().enumerate() {
            if (s / 4) % 23 == 0 {
                *v = v.map(|x| x * 1000.0);
            }
        }
        let labels = segment(&set, 2, 3);
        let left = labels.texels[w + 1];
        let wrong =
            (0..w * h).filter(|&t| labels.texels[t] != if t % w < w / 2 { left } else { 1 - left }).count();
        assert!(wrong <= w * h / 50, "{wrong} of {} texels on the wrong side", w * h);
    }

    #[test]
    fn the_majority_filter_removes_speckle_and_fills_holes() {
        let grid = Grid::new(5, 5, "test").unwrap();
        let mut labels = vec![Some(0u8); 25];
        labels[12] = Some(1); // a lone speck
        labels[6] = None; // a texel without samples
        let out = majority_filter(grid, &labels);
        assert!(out.iter().all(|&l| l == Some(0)), "{out:?}");
    }
}

//! Sample preparation shared by the baselines: local-frame directions, deterministic subsets,
//! grouping by surface point, and the radiance residual every fit minimizes.

use crate::samples::SampleSet;
use refshare_core::{Frame, Vec3};

/// Samples in the local frame of their normal (`n = +z`), ready for `eval_local`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LocalSamples {
    /// Unit direction to the light, local frame.
    pub l: Vec<Vec3>,
    /// Unit direction to the camera, local frame.
    pub v: Vec<Vec3>,
    /// BRDF value per channel.
    pub value: Vec<[f64; 3]>,
    /// `cos θi`: the residual `(f_model − f)·cos θi` is a radiance residual.
    pub weight: Vec<f64>,
}

impl LocalSamples {
    /// The samples of `set` at `indices`, rotated into their normals' frames. Samples with a
    /// non-finite value or a weight ≤ 0 are skipped (extraction already leaves them out).
    pub fn from_indices(set: &SampleSet, indices: impl IntoIterator<Item = usize>) -> LocalSamples {
        let mut out = LocalSamples::default();
        for i in indices {
            let w = set.weight[i] as f64;
            let value = set.value[i].map(|c| c as f64);
            if !(w > 0.0 && w.is_finite() && value.iter().all(|c| c.is_finite())) {
                continue;
            }
            let frame = Frame::from_normal(set.normal[i]);
            out.l.push(frame.to_local(set.light[i]));
            out.v.push(frame.to_local(set.view[i]));
            out.value.push(value);
            out.weight.push(w);
        }
        out
    }

    /// All samples of `set`.
    pub fn all(set: &SampleSet) -> LocalSamples {
        LocalSamples::from_indices(set, 0..set.len())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.value.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.value.is_empty()
    }
}

pub use refshare_rbf::SplitMix64;

/// The generator of a baseline's random choices from `seed`: salted, so that a baseline's
/// subsets and starts do not repeat the greedy RBF fit's choices under the same seed.
pub fn baseline_rng(seed: u64) -> SplitMix64 {
    SplitMix64::new(seed ^ 0x5851_f42d_4c95_7f2d)
}

/// `max` of the indices `0..n`, chosen by a seeded partial shuffle and returned sorted (all of
/// them when `n ≤ max`). A random subset, not a stride: a stride can alias with the pixel grid.
pub fn subsample(n: usize, max: usize, seed: u64) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = baseline_rng(seed);
    for i in 0..max {
        let j = i + (rng.next_u64() % (n - i) as u64) as usize;
        idx.swap(i, j);
    }
    idx.truncate(max);
    idx.sort_unstable();
    idx
}

/// Sample indices grouped by source pixel, ascending by pixel; within a group by sample index.
pub fn group_by_pixel(set: &SampleSet) -> Vec<(u32, Vec<usize>)> {
    let mut order: Vec<usize> = (0..set.pixel.len()).collect();
    order.sort_by_key(|&i| (set.pixel[i], i));
    let mut groups: Vec<(u32, Vec<usize>)> = Vec::new();
    for i in order {
        match groups.last_mut() {
            Some((p, members)) if *p == set.pixel[i] => members.push(i),
            _ => groups.push((set.pixel[i], vec![i])),
        }
    }
    groups
}

/// Sum over samples and channels of the squared radiance residual `((f̂ − f)·cos θi)²` of a
/// model given as a local-frame evaluation.
pub fn radiance_cost(data: &LocalSamples, eval: impl Fn(Vec3, Vec3) -> [f64; 3] + Sync) -> f64 {
    use rayon::prelude::*;
    const CHUNK: usize = 4096;
    let partial: Vec<f64> = (0..data.len().div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut s = 0.0;
            for i in c * CHUNK..((c + 1) * CHUNK).min(data.len()) {
                let f = eval(data.l[i], data.v[i]);
                for (fk, vk) in f.iter().zip(&data.value[i]) {
                    let r = (fk - vk) * data.weight[i];
                    s += r * r;
                }
            }
            s
        })
        .collect();
    // Summed in a fixed order: the same bits whatever the thread count.
    partial.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsample_is_deterministic_sorted_and_distinct() {
        let a = subsample(1000, 100, 7);
        assert_eq!(a, subsample(1000, 100, 7));
        assert_ne!(a, subsample(1000, 100, 8));
        assert_eq!(a.len(), 100);
        assert!(a.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(subsample(10, 100, 7), (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn groups_collect_every_sample_of_a_pixel() {
        let set = SampleSet { pixel: vec![5, 2, 5, 9, 2, 5], ..Default::default() };
        let g = group_by_pixel(&set);
        assert_eq!(g, vec![(2, vec![1, 4]), (5, vec![0, 2, 5]), (9, vec![3])]);
    }
}

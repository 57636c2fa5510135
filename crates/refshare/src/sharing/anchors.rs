//! Zero anchors: pseudo-samples that pull a shared residual back to its base where no sample is.
//!
//! A linear kernel with a degree-1 polynomial grows linearly outside its samples' hull, and a
//! few input lights sample only thin sheets of the angular domain `(u, v, w)`: away from them a
//! residual fitted to the samples alone is whatever the polynomial and the nearest weights make
//! it (measured on the DiLiGenT cat at K = 10: one albedo 2.71, relative RMS, on new lights). The
//! anchors are points of the physical domain — the `(u, v, w)` of `(l, v)` pairs spread over the
//! upper hemisphere — farther than `radius` (in the fit's metric) from every sample; each is a
//! pseudo-sample of residual 0 with the mean sample weight. Near the data they have no say; far
//! from it the residual tapers to the base (the albedo, or a hybrid's lobe), which is physical
//! on its own.

use refshare_core::{uvw_from_directions, Vec3};
use refshare_rbf::SplitMix64;

/// Candidate directions pairs drawn over the hemisphere (a few thousand cover the domain at
/// the radii used, ~0.1 of its extent).
const CANDIDATES: usize = 3000;
/// Samples compared with each candidate (a seeded random subset: enough to find a near one).
const PROBE: usize = 20_000;

/// The anchors' `(u, v, w)` rows: candidates farther than `radius` (metric distance) from every
/// probed sample of `points` (`(u, v, w)` rows). Empty when `radius ≤ 0`.
pub fn zero_anchors(points: &[f64], metric: &[f64; 3], radius: f64, seed: u64) -> Vec<f64> {
    let n = points.len() / 3;
    if radius <= 0.0 || n == 0 {
        return Vec::new();
    }
    let mut rng = SplitMix64::new(seed ^ 0xa9c4_0125);
    let stride = n.div_ceil(PROBE).max(1);
    let start = rng.below(stride);
    let probe: Vec<[f64; 3]> =
        (start..n).step_by(stride).map(|i| std::array::from_fn(|k| points[3 * i + k] * metric[k])).collect();
    let r2 = radius * radius;
    let mut out = Vec::new();
    for _ in 0..CANDIDATES {
        let Some(q) = random_uvw(&mut rng) else { continue };
        let scaled: [f64; 3] = std::array::from_fn(|k| q[k] * metric[k]);
        let far = probe.iter().all(|p| (0..3).map(|k| (p[k] - scaled[k]).powi(2)).sum::<f64>() > r2);
        if far {
            out.extend_from_slice(&q);
        }
    }
    out
}

/// The `(u, v, w)` of a light and a view drawn uniformly over the upper hemisphere.
fn random_uvw(rng: &mut SplitMix64) -> Option<[f64; 3]> {
    let mut direction = || {
        let z = rng.range(1e-3, 1.0);
        let phi = rng.range(0.0, 2.0 * std::f64::consts::PI);
        let r = (1.0 - z * z).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    let (l, v) = (direction(), direction());
    uvw_from_directions(Vec3::Z, l, v).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchors_keep_their_distance_and_fill_the_empty_domain() {
        // Samples only near the specular axis (u, v ≈ 0): anchors fill the rest, none near them.
        let mut rng = SplitMix64::new(3);
        let points: Vec<f64> = (0..2000)
            .flat_map(|_| [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05), rng.range(0.0, 1.0)])
            .collect();
        let metric = [1.0, 1.0, 0.55];
        let anchors = zero_anchors(&points, &metric, 0.1, 1);
        assert!(anchors.len() / 3 > 1000, "{} anchors", anchors.len() / 3);
        for a in anchors.chunks_exact(3) {
            let nearest = points
                .chunks_exact(3)
                .map(|p| (0..3).map(|k| ((p[k] - a[k]) * metric[k]).powi(2)).sum::<f64>())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest > 0.01, "anchor {a:?} within the radius of a sample");
            assert!(
                a[0].hypot(a[1]) <= 1.0 + 1e-9 && (0.0..=1.0).contains(&a[2]),
                "{a:?} outside the domain"
            );
        }
        assert!(zero_anchors(&points, &metric, 0.0, 1).is_empty());
    }
}

//! Choosing which images of a capture are fitting inputs.
//!
//! [`spread_lights`] picks `k` images whose lights are spread over the set: farthest-point
//! sampling on the light directions (angle between unit directions), the first pick drawn from
//! the seed. Deterministic: the same capture, candidates, `k` and seed give the same picks.

use crate::types::Capture;
use refshare_core::Vec3;

/// SplitMix64: a tiny, well-mixed generator so that the first pick depends on every seed bit.
fn splitmix64(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The unit direction towards the light of image `i`, seen from the centre of the mask's
/// positions (for point lights; directional lights have one direction everywhere).
fn light_direction(capture: &Capture, i: usize) -> Vec3 {
    let g = &capture.geometry;
    let (mut sum, mut count) = (Vec3::default(), 0usize);
    for (p, _) in g.position.iter().zip(&g.mask).filter(|(_, &m)| m) {
        sum = sum + Vec3::from_f32(*p);
        count += 1;
    }
    let centre = if count > 0 { sum / count as f64 } else { Vec3::default() };
    capture.images[i].light.towards(centre).0
}

/// Pick `min(k, candidates.len())` of the image indices in `candidates` whose light directions
/// are spread out: the first pick is `candidates[seed-derived index]`, each next one is the
/// candidate whose smallest angle to the picks so far is largest (ties go to the earlier
/// candidate). Returned in pick order. Duplicated candidates are considered once.
pub fn spread_lights(capture: &Capture, candidates: &[usize], k: usize, seed: u64) -> Vec<usize> {
    let mut pool: Vec<usize> = Vec::with_capacity(candidates.len());
    for &c in candidates {
        if c < capture.images.len() && !pool.contains(&c) {
            pool.push(c);
        }
    }
    let k = k.min(pool.len());
    if k == 0 {
        return Vec::new();
    }
    let dirs: Vec<Vec3> = pool.iter().map(|&i| light_direction(capture, i)).collect();
    let angle = |a: Vec3, b: Vec3| a.dot(b).clamp(-1.0, 1.0).acos();
    let first = (splitmix64(seed) % pool.len() as u64) as usize;
    let mut picked = vec![first];
    let mut nearest: Vec<f64> = dirs.iter().map(|&d| angle(d, dirs[first])).collect();
    while picked.len() < k {
        let mut best: Option<usize> = None;
        for j in 0..pool.len() {
            if picked.contains(&j) {
                continue;
            }
            if best.is_none_or(|b| nearest[j] > nearest[b]) {
                best = Some(j);
            }
        }
        let b = best.expect("k ≤ pool size leaves a candidate");
        picked.push(b);
        for j in 0..pool.len() {
            nearest[j] = nearest[j].min(angle(dirs[j], dirs[b]));
        }
    }
    picked.into_iter().map(|j| pool[j]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::sphere_capture;

    fn lights() -> Vec<[f64; 3]> {
        // A ring of 12 lights at 45° elevation plus the frontal light.
        let mut l: Vec<[f64; 3]> = (0..12)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 12.0;
                let e = std::f64::consts::FRAC_1_SQRT_2;
                [a.cos() * e, a.sin() * e, e]
            })
            .collect();
        l.push([0.0, 0.0, 1.0]);
        l
    }

    #[test]
    fn picks_are_deterministic_distinct_and_spread() {
        let cap = sphere_capture(8, 8, &lights());
        let all: Vec<usize> = (0..cap.images.len()).collect();
        for seed in 0..20 {
            let a = spread_lights(&cap, &all, 4, seed);
            assert_eq!(a, spread_lights(&cap, &all, 4, seed), "same seed, same picks");
            let mut sorted = a.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), 4);
            // Farthest-point sampling is a 2-approximation of the best spread: its minimum pairwise
            // angle is at least half the optimum. On a 12-ring, 4 lights can be 90° apart in
            // azimuth (≥ 60° apart as directions); check against the brute-force best.
            let dirs: Vec<Vec3> = all.iter().map(|&i| light_direction(&cap, i)).collect();
            let min_angle = |s: &[usize]| {
                let mut m = f64::INFINITY;
                for (x, &i) in s.iter().enumerate() {
                    for &j in &s[x + 1..] {
                        m = m.min(dirs[i].dot(dirs[j]).clamp(-1.0, 1.0).acos());
                    }
                }
                m
            };
            let mut best = 0.0f64;
            let n = all.len();
            for i in 0..n {
                for j in i + 1..n {
                    for k in j + 1..n {
                        for l in k + 1..n {
                            best = best.max(min_angle(&[i, j, k, l]));
                        }
                    }
                }
            }
            assert!(min_angle(&a) >= 0.5 * best - 1e-12, "seed {seed}: {a:?}");
        }
    }

    #[test]
    fn the_seed_changes_the_first_pick_and_candidates_are_respected() {
        let cap = sphere_capture(8, 8, &lights());
        let all: Vec<usize> = (0..cap.images.len()).collect();
        let firsts: std::collections::BTreeSet<usize> =
            (0..50).map(|s| spread_lights(&cap, &all, 3, s)[0]).collect();
        assert!(firsts.len() > 3, "seeds should vary the first pick: {firsts:?}");
        let some = [1, 3, 5, 7, 3, 99];
        let picks = spread_lights(&cap, &some, 10, 1);
        assert_eq!(picks.len(), 4, "only distinct, existing candidates");
        assert!(picks.iter().all(|p| [1, 3, 5, 7].contains(p)));
        assert!(spread_lights(&cap, &[], 3, 0).is_empty());
    }

    #[test]
    fn second_pick_is_the_farthest_from_the_first() {
        let cap = sphere_capture(8, 8, &lights());
        let all: Vec<usize> = (0..12).collect(); // the ring only
        let p = spread_lights(&cap, &all, 2, 5);
        assert_eq!(p[1], (p[0] + 6) % 12, "opposite on the ring");
    }
}

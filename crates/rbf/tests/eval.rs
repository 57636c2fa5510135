//! The f32 evaluator agrees with the f64 reference on every SIMD path this CPU has.

use refshare_rbf::{Interpolant, SimdPath, SplitMix64};

const NOISE: f64 = 0.0;
fn check_paths(n: usize, dim: usize, ch: usize, m: usize, seed: u64) {
    let mut rng = SplitMix64::new(seed);
    let pts: Vec<f64> = (0..n * dim).map(|_| rng.unit_f64()).collect();
    let vals: Vec<f64> = (0..n * ch)
        .map(|k| (3.0 * pts[(k / ch) * dim] + (k % ch) as f64).sin() + rng.unit_f64() * NOISE)
        .collect();
    let metric: Vec<f64> = (0..dim).map(|j| if j == dim - 1 { 0.3 } else { 1.0 }).collect();
    let f = Interpolant::fit(&pts, dim, &vals, ch, &metric, 0.0).unwrap();
    // Queries: random, plus some exactly on centres (r = 0 must give no NaN).
    let mut q: Vec<f32> = (0..m * dim).map(|_| (rng.unit_f64() * 1.2 - 0.1) as f32).collect();
    for i in 0..10.min(m) {
        for j in 0..dim {
            q[i * dim + j] = pts[i * dim + j] as f32;
        }
    }
    let mut reference = vec![0.0f64; m * ch];
    for i in 0..m {
        let qi: Vec<f64> = q[i * dim..(i + 1) * dim].iter().map(|&x| x as f64).collect();
        f.eval_f64(&qi, &mut reference[i * ch..(i + 1) * ch]);
    }
    let scale = reference.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let lsum: f64 = f.lambda().iter().map(|l| l.abs()).sum();
    eprintln!("n={n} dim={dim} sum|lambda|={lsum:e} scale={scale:e}");
    let ev = f.evaluator();
    let paths = SimdPath::available();
    for path in [SimdPath::Avx512, SimdPath::Avx2] {
        if !path.is_available() {
            eprintln!("note: {path:?} not available on this CPU; path skipped");
        }
    }
    for path in paths.into_iter().chain([SimdPath::Auto]) {
        let mut out = vec![0.0f32; m * ch];
        ev.eval_with(path, &q, &mut out);
        let worst = out.iter().zip(&reference).map(|(a, b)| (*a as f64 - b).abs()).fold(0.0, f64::max);
        assert!(out.iter().all(|x| x.is_finite()), "{path:?}: non-finite output");
        assert!(
            worst <= 1e-5 * scale,
            "{path:?} n={n} dim={dim} ch={ch}: max error {worst:e} vs scale {scale:e}"
        );
    }
}

#[test]
fn every_path_matches_reference_small() {
    for (dim, ch) in [(2, 1), (3, 3), (4, 1), (5, 3), (6, 2), (9, 5)] {
        check_paths(300, dim, ch, 77, dim as u64);
    }
}

#[test]
fn every_path_matches_reference_ten_thousand_centres() {
    check_paths(10_000, 5, 1, 200, 11);
}

/// Queries in runs that share their first `shared` coordinates (lengths below, at and far above
/// the grouping threshold, tails either side of the padded one, and single queries between
/// them).
fn queries_in_runs(dim: usize, shared: usize, rng: &mut SplitMix64) -> Vec<f32> {
    let mut q = Vec::new();
    for len in [1, 5, 15, 16, 17, 40, 1, 1, 300, 2, 1100, 33, 24, 25, 31, 61, 1, 1048, 1049] {
        let prefix: Vec<f32> = (0..shared).map(|_| rng.unit_f64() as f32).collect();
        for _ in 0..len {
            q.extend_from_slice(&prefix);
            q.extend((shared..dim).map(|_| (rng.unit_f64() * 1.2 - 0.1) as f32));
        }
    }
    q
}

#[test]
fn grouped_evaluation_is_bitwise_the_plain_one_on_every_path() {
    for (dim, ch, shared) in [(5, 3, 2), (5, 1, 2), (3, 2, 1), (4, 4, 3), (9, 5, 4)] {
        let mut rng = SplitMix64::new(dim as u64 * 7 + shared as u64);
        let n = 700;
        let pts: Vec<f64> = (0..n * dim).map(|_| rng.unit_f64()).collect();
        let vals: Vec<f64> =
            (0..n * ch).map(|k| (3.0 * pts[(k / ch) * dim] + (k % ch) as f64).sin()).collect();
        let metric: Vec<f64> = (0..dim).map(|j| 0.5 + j as f64 * 0.25).collect();
        let f = Interpolant::fit(&pts, dim, &vals, ch, &metric, 0.0).unwrap();
        let ev = f.evaluator();
        let q = queries_in_runs(dim, shared, &mut rng);
        let m = q.len() / dim;
        for path in SimdPath::available().into_iter().chain([SimdPath::Auto]) {
            let (mut plain, mut grouped) = (vec![0.0f32; m * ch], vec![1.0f32; m * ch]);
            ev.eval_with(path, &q, &mut plain);
            ev.eval_grouped_with(path, shared, &q, &mut grouped);
            let differ = plain.iter().zip(&grouped).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
            assert_eq!(
                differ,
                0,
                "{path:?} dim={dim} ch={ch} shared={shared}: {differ} of {} values differ",
                m * ch
            );
        }
    }
}

#[test]
fn grouped_evaluation_of_a_polynomial_without_centres_is_the_plain_one() {
    let (dim, ch) = (5, 3);
    let poly: Vec<f64> = (0..(dim + 1) * ch).map(|k| k as f64 * 0.1 - 0.4).collect();
    let f = Interpolant::from_parts(dim, ch, vec![1.0; dim], vec![], vec![], poly).unwrap();
    let q = queries_in_runs(dim, 2, &mut SplitMix64::new(3));
    let m = q.len() / dim;
    let (mut plain, mut grouped) = (vec![0.0f32; m * ch], vec![1.0f32; m * ch]);
    f.evaluator().eval(&q, &mut plain);
    f.evaluator().eval_grouped(2, &q, &mut grouped);
    assert!(plain.iter().zip(&grouped).all(|(a, b)| a.to_bits() == b.to_bits()));
}

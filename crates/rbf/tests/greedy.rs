//! The greedy fit: error falls, targets are met, duplicates never both join, runs are reproducible.

use std::collections::HashSet;

use refshare_rbf::{fit_greedy, GreedyOptions, SplitMix64};

fn smooth(q: &[f64]) -> f64 {
    (2.0 * q[0] + q[1]).sin() * (1.5 * q[2]).cos() + 0.3 * q[0] * q[1]
}

fn samples(n: usize, dim: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = SplitMix64::new(seed);
    let pts: Vec<f64> = (0..n * dim).map(|_| rng.unit_f64() * 2.0 - 1.0).collect();
    let vals: Vec<f64> = pts.chunks(dim).flat_map(|q| [smooth(q), 1.0 + q[0] * q[2]]).collect();
    let w: Vec<f64> = (0..n).map(|_| 0.2 + 0.8 * rng.unit_f64()).collect();
    (pts, vals, w)
}

#[test]
fn weighted_rms_falls_and_meets_its_target() {
    let (pts, vals, w) = samples(4000, 3, 1);
    let opts = GreedyOptions {
        initial_centres: 20,
        max_centres: 1500,
        target_rms: Some(2e-3),
        ..GreedyOptions::default()
    };
    let mut seen = Vec::new();
    let fit =
        fit_greedy(&pts, 3, &vals, 2, &w, &[1.0, 1.0, 0.7], &opts, &mut |r| seen.push(r.clone())).unwrap();
    assert_eq!(seen, fit.rounds);
    let last = fit.rounds.last().unwrap();
    assert!(last.weighted_rms <= 2e-3, "target not met: {last:?}");
    assert!(fit.rounds.len() >= 3);
    assert!(fit.rounds[0].weighted_rms > 5.0 * last.weighted_rms);
    for pair in fit.rounds.windows(2) {
        assert!(pair[1].centres > pair[0].centres);
    }
    assert_eq!(fit.interpolant.len(), fit.centre_indices.len());
    assert_eq!(last.centres, fit.centre_indices.len());
    // Recompute the reported RMS independently with the f64 reference.
    let mut sum = 0.0;
    let mut out = [0.0; 2];
    for i in 0..4000 {
        fit.interpolant.eval_f64(&pts[i * 3..i * 3 + 3], &mut out);
        for c in 0..2 {
            sum += ((vals[i * 2 + c] - out[c]) * w[i]).powi(2);
        }
    }
    let rms = (sum / 8000.0).sqrt();
    assert!((rms - last.weighted_rms).abs() < 1e-5, "{rms} vs {}", last.weighted_rms);
}

#[test]
fn budget_stops_the_run_and_duplicates_never_both_join() {
    // Half the samples are exact copies of others (like light = view in S1), with different values.
    let (mut pts, mut vals, mut w) = samples(1500, 3, 2);
    for i in 0..1500 {
        pts.extend_from_within(i * 3..i * 3 + 3);
        vals.extend_from_slice(&[vals[2 * i] + 0.01, vals[2 * i + 1]]);
        w.push(1.0);
    }
    let opts =
        GreedyOptions { max_centres: 700, min_spacing: 0.0, initial_centres: 400, ..Default::default() };
    let fit = fit_greedy(&pts, 3, &vals, 2, &w, &[1.0; 3], &opts, &mut |_| {}).unwrap();
    assert_eq!(fit.centre_indices.len(), 700);
    let distinct: HashSet<Vec<u64>> = fit
        .centre_indices
        .iter()
        .map(|&i| pts[i * 3..i * 3 + 3].iter().map(|x| x.to_bits()).collect())
        .collect();
    assert_eq!(distinct.len(), 700);
}

#[test]
fn same_seed_same_bits_whatever_the_thread_count() {
    let (pts, vals, w) = samples(3000, 3, 3);
    let opts = GreedyOptions { max_centres: 400, seed: 9, ..Default::default() };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| fit_greedy(&pts, 3, &vals, 2, &w, &[1.0; 3], &opts, &mut |_| {}).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.centre_indices, b.centre_indices);
    assert_eq!(a.interpolant, b.interpolant);
    let other =
        fit_greedy(&pts, 3, &vals, 2, &w, &[1.0; 3], &GreedyOptions { seed: 10, ..opts }, &mut |_| {})
            .unwrap();
    assert_ne!(other.centre_indices, a.centre_indices);
}

#[test]
fn smoothing_does_not_stall_the_loop() {
    let (pts, vals, w) = samples(2000, 3, 4);
    let opts = GreedyOptions { max_centres: 300, smoothing: 1e-3, ..Default::default() };
    let fit = fit_greedy(&pts, 3, &vals, 2, &w, &[1.0; 3], &opts, &mut |_| {}).unwrap();
    assert_eq!(fit.centre_indices.len(), 300);
    let mut unique = fit.centre_indices.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), 300, "a centre was added twice");
    assert!(fit.rounds.last().unwrap().weighted_rms < 0.5 * fit.rounds[0].weighted_rms);
}

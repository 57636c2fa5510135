//! Laws that hold for all inputs, checked with proptest: affine reproduction and interpolation
//! at the centres for random point sets, dimensions and metrics.

use proptest::prelude::*;
use refshare_rbf::{Interpolant, SplitMix64};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn any_affine_function_is_reproduced(
        dim in 1usize..6,
        extra in 0usize..30,
        seed in any::<u64>(),
        coef in prop::collection::vec(-3.0f64..3.0, 7),
        metric in prop::collection::vec(0.1f64..3.0, 6),
    ) {
        let n = dim + 1 + extra;
        let mut rng = SplitMix64::new(seed);
        let pts: Vec<f64> = (0..n * dim).map(|_| rng.unit_f64() * 4.0 - 2.0).collect();
        let affine = |q: &[f64]| coef[0] + q.iter().zip(&coef[1..]).map(|(x, c)| x * c).sum::<f64>();
        let vals: Vec<f64> = pts.chunks(dim).map(affine).collect();
        let f = Interpolant::fit(&pts, dim, &vals, 1, &metric[..dim], 0.0).unwrap();
        let mut out = [0.0];
        for _ in 0..5 {
            let q: Vec<f64> = (0..dim).map(|_| rng.unit_f64() * 6.0 - 3.0).collect();
            f.eval_f64(&q, &mut out);
            prop_assert!((out[0] - affine(&q)).abs() < 1e-7 * (1.0 + affine(&q).abs()));
        }
    }

    #[test]
    fn interpolates_any_values_at_the_centres(
        dim in 1usize..5,
        n in 8usize..60,
        seed in any::<u64>(),
    ) {
        let mut rng = SplitMix64::new(seed);
        let pts: Vec<f64> = (0..n * dim).map(|_| rng.unit_f64()).collect();
        let vals: Vec<f64> = (0..n).map(|_| rng.unit_f64() * 2.0 - 1.0).collect();
        let f = Interpolant::fit(&pts, dim, &vals, 1, &vec![1.0; dim], 0.0).unwrap();
        let mut out = [0.0];
        for i in 0..n {
            f.eval_f64(&pts[i * dim..(i + 1) * dim], &mut out);
            prop_assert!((out[0] - vals[i]).abs() < 1e-6, "point {} of {}: {} vs {}", i, n, out[0], vals[i]);
        }
    }
}

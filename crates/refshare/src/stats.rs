//! Order statistics shared by the robust steps (albedo maps, outlier tests, levels).

/// Median of `v` (reordered in place; NaN sorts last by `total_cmp`); the lower middle for an
/// even count, 0 for an empty slice.
pub fn median(v: &mut [f32]) -> f32 {
    quantile(v, 0.5)
}

/// The `q`-quantile of `v` (`q ∈ [0, 1]`, nearest rank on `(len − 1)·q`, rounded down at 0.5
/// for the median), reordering `v`; 0 for an empty slice.
pub fn quantile(v: &mut [f32], q: f64) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    let last = v.len() - 1;
    let at = if q == 0.5 { last / 2 } else { ((last as f64 * q.clamp(0.0, 1.0)).round() as usize).min(last) };
    *v.select_nth_unstable_by(at, f32::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_quantiles_of_known_sets() {
        assert_eq!(median(&mut []), 0.0);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.0);
        let mut v: Vec<f32> = (0..101).map(|i| i as f32).collect();
        assert_eq!(quantile(&mut v, 0.99), 99.0);
        assert_eq!(quantile(&mut v, 0.0), 0.0);
        assert_eq!(quantile(&mut v, 1.0), 100.0);
    }
}

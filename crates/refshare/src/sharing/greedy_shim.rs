//! A plain greedy centre selection (Carr et al. 2001) on top of `Interpolant::fit`, standing in
//! for `refshare_rbf::fit_greedy` until that lands; same names and meaning, so switching is one
//! `use` line. Each round refits from scratch (no factor update) — correct, not fast.

use refshare_rbf::Interpolant;
use std::collections::HashSet;

/// Options of the greedy fit (mirrors `refshare_rbf::GreedyOptions`).
#[derive(Clone, Debug)]
pub struct GreedyOptions {
    /// Random centres to start from.
    pub initial_centres: usize,
    /// Centre budget.
    pub max_centres: usize,
    /// Stop at this weighted RMS residual.
    pub target_rms: Option<f64>,
    /// Stop at this max absolute weighted residual.
    pub target_max: Option<f64>,
    /// Fraction of the current centre count added per round.
    pub add_fraction: f64,
    /// New centres of one round keep at least this metric distance from each other.
    pub min_spacing: f64,
    /// Seed of the initial subset.
    pub seed: u64,
    /// Spline smoothing.
    pub smoothing: f64,
}

impl Default for GreedyOptions {
    fn default() -> Self {
        GreedyOptions {
            initial_centres: 64,
            max_centres: 1000,
            target_rms: None,
            target_max: None,
            add_fraction: 0.5,
            min_spacing: 0.02,
            seed: 0,
            smoothing: 0.0,
        }
    }
}

/// One greedy round (mirrors `refshare_rbf::GreedyRound`).
#[derive(Clone, Debug, PartialEq)]
pub struct GreedyRound {
    /// Round number from 0.
    pub round: usize,
    /// Centres in this round's fit.
    pub centres: usize,
    /// Weighted RMS residual over all samples and channels.
    pub weighted_rms: f64,
    /// Largest absolute weighted residual.
    pub max_abs: f64,
    /// Seconds since the start.
    pub seconds: f64,
}

/// The result (mirrors `refshare_rbf::GreedyFit`).
pub struct GreedyFit {
    /// The final interpolant.
    pub interpolant: Interpolant,
    /// Indices of the samples that are centres.
    pub centre_indices: Vec<usize>,
    /// Every round.
    pub rounds: Vec<GreedyRound>,
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Greedy fit (see `refshare_rbf::fit_greedy`). Errors are the direct fit's, as text.
#[allow(clippy::too_many_arguments)]
pub fn fit_greedy(
    points: &[f64],
    dim: usize,
    values: &[f64],
    channels: usize,
    weights: &[f64],
    metric: &[f64],
    options: &GreedyOptions,
    on_round: &mut dyn FnMut(&GreedyRound),
) -> Result<GreedyFit, String> {
    let start = std::time::Instant::now();
    let n = weights.len();
    let key = |i: usize| -> Vec<u64> { points[i * dim..(i + 1) * dim].iter().map(|x| x.to_bits()).collect() };
    let mut seen: HashSet<Vec<u64>> = HashSet::new();
    let mut centres: Vec<usize> = Vec::new();
    let budget = options.max_centres.min(n);
    // Seeded partial Fisher–Yates for the initial subset, skipping exact duplicates.
    let mut order: Vec<usize> = (0..n).collect();
    let mut state = options.seed ^ 0x5EED;
    let initial = options.initial_centres.max(dim + 2).min(budget);
    let mut k = 0;
    while centres.len() < initial && k < n {
        let j = k + (splitmix(&mut state) % (n - k) as u64) as usize;
        order.swap(k, j);
        if seen.insert(key(order[k])) {
            centres.push(order[k]);
        }
        k += 1;
    }
    let mut rounds = Vec::new();
    let queries: Vec<f32> = points.iter().map(|&x| x as f32).collect();
    let mut pred = vec![0.0f32; n * channels];
    loop {
        let mut cp = Vec::with_capacity(centres.len() * dim);
        let mut cv = Vec::with_capacity(centres.len() * channels);
        for &c in &centres {
            cp.extend_from_slice(&points[c * dim..(c + 1) * dim]);
            cv.extend_from_slice(&values[c * channels..(c + 1) * channels]);
        }
        let ip = Interpolant::fit(&cp, dim, &cv, channels, metric, options.smoothing)
            .map_err(|e| e.to_string())?;
        ip.evaluator().eval(&queries, &mut pred);
        let mut resid = vec![0.0f64; n];
        let mut sum2 = 0.0;
        for i in 0..n {
            let mut worst = 0.0f64;
            for c in 0..channels {
                let e = (values[i * channels + c] - pred[i * channels + c] as f64) * weights[i];
                sum2 += e * e;
                worst = worst.max(e.abs());
            }
            resid[i] = worst;
        }
        let round = GreedyRound {
            round: rounds.len(),
            centres: centres.len(),
            weighted_rms: (sum2 / (n * channels) as f64).sqrt(),
            max_abs: resid.iter().cloned().fold(0.0, f64::max),
            seconds: start.elapsed().as_secs_f64(),
        };
        on_round(&round);
        let done = centres.len() >= budget
            || options.target_rms.is_some_and(|t| round.weighted_rms <= t)
            || options.target_max.is_some_and(|t| round.max_abs <= t);
        rounds.push(round);
        if done {
            return Ok(GreedyFit { interpolant: ip, centre_indices: centres, rounds });
        }
        let add = ((centres.len() as f64 * options.add_fraction).ceil() as usize)
            .max(1)
            .min(budget - centres.len());
        let is_centre: HashSet<usize> = centres.iter().copied().collect();
        let mut ranked: Vec<usize> = (0..n).filter(|i| !is_centre.contains(i)).collect();
        ranked.sort_by(|&a, &b| resid[b].total_cmp(&resid[a]).then(a.cmp(&b)));
        let mut added: Vec<usize> = Vec::new();
        let spacing2 = options.min_spacing * options.min_spacing;
        for &cand in &ranked {
            if added.len() >= add {
                break;
            }
            if seen.contains(&key(cand)) {
                continue;
            }
            let close = added.iter().any(|&a| {
                (0..dim)
                    .map(|j| (metric[j] * (points[cand * dim + j] - points[a * dim + j])).powi(2))
                    .sum::<f64>()
                    < spacing2
            });
            if close {
                continue;
            }
            seen.insert(key(cand));
            added.push(cand);
        }
        if added.is_empty() {
            return Ok(GreedyFit { interpolant: ip, centre_indices: centres, rounds });
        }
        centres.extend(added);
    }
}

//! Greedy centre selection (after Carr et al. 2001): start from a small seeded random subset of the
//! samples, fit, evaluate the weighted residual at every sample, add the worst samples as centres
//! (with a spacing rule), repeat until a target or the centre budget is met.
//!
//! The reduced system's Cholesky factor grows as centres join (see `saddle.rs`), so a run to `N`
//! centres costs about one factorization of size `N` plus one evaluation over all samples per round.

use std::collections::HashSet;
use std::time::Instant;

use rayon::prelude::*;

use crate::geometry::{check_metric, check_samples, choose_anchors, scale};
use crate::interpolant::{check_smoothing, gather};
use crate::saddle::Saddle;
use crate::{Interpolant, RbfError, SplitMix64};

/// Settings of [`fit_greedy`].
#[derive(Debug, Clone, PartialEq)]
pub struct GreedyOptions {
    /// Centres of the first fit: the `dim + 1` spread-out anchors plus seeded random samples
    /// (default 100).
    pub initial_centres: usize,
    /// Centre budget: the run stops once it is reached (default 2000).
    pub max_centres: usize,
    /// Stop when the weighted RMS residual `sqrt(Σᵢ Σ_c εᵢ_c² / (n · channels))` is at or below this.
    pub target_rms: Option<f64>,
    /// Stop when the largest `|εᵢ_c|` is at or below this.
    pub target_max: Option<f64>,
    /// Each round adds `ceil(add_fraction × current centres)` new centres (at least `min_add`),
    /// so rounds grow geometrically (default 0.25: about 17 rounds from 100 to 5000 centres).
    pub add_fraction: f64,
    /// Smallest number of centres added per round (default 16).
    pub min_add: usize,
    /// Spacing rule: centres added in the same round are at least `min_spacing · h` apart (metric
    /// scaled), `h = (V / N)^(1/d′)` the mean spacing of `N` centres (after the round) in the
    /// bounding box of the samples (`V` its volume over the `d′` coordinates that vary). If too few
    /// samples pass, the spacing is halved (up to 4 times). 0 turns the rule off (default 0.5).
    pub min_spacing: f64,
    /// Seed of the random initial subset (default 0).
    pub seed: u64,
    /// Smoothing `ρ ≥ 0` of each fit (default 0: interpolate the centres exactly).
    pub smoothing: f64,
}

impl Default for GreedyOptions {
    fn default() -> Self {
        Self {
            initial_centres: 100,
            max_centres: 2000,
            target_rms: None,
            target_max: None,
            add_fraction: 0.25,
            min_add: 16,
            min_spacing: 0.5,
            seed: 0,
            smoothing: 0.0,
        }
    }
}

/// Progress after one fit of the greedy loop.
#[derive(Debug, Clone, PartialEq)]
pub struct GreedyRound {
    /// Round number, from 0.
    pub round: usize,
    /// Centres in this round's fit.
    pub centres: usize,
    /// `sqrt(Σᵢ Σ_c ((fᵢ_c − f̂ᵢ_c) wᵢ)² / (n · channels))` over all samples.
    pub weighted_rms: f64,
    /// `max |(fᵢ_c − f̂ᵢ_c) wᵢ|` over all samples and channels.
    pub max_abs: f64,
    /// Seconds since the start of the run.
    pub seconds: f64,
}

/// Result of [`fit_greedy`].
#[derive(Debug, Clone)]
pub struct GreedyFit {
    /// The final interpolant (its centres are `points[centre_indices]`, in that order).
    pub interpolant: Interpolant,
    /// Sample index of every centre.
    pub centre_indices: Vec<usize>,
    /// Every round, in order (the last one describes `interpolant`).
    pub rounds: Vec<GreedyRound>,
}

/// Greedy fit of `points` (`n × dim`), `values` (`n × channels`), per-sample `weights` (`n`, the
/// residual is `(f − f̂)·w`; refshare passes `cos θi`) under a diagonal `metric`.
///
/// Exact duplicates (after metric scaling) never both become centres. With smoothing, existing
/// centres are left out of the ranking (their residual no longer vanishes). The same inputs and
/// seed give the same result on one machine.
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
) -> Result<GreedyFit, RbfError> {
    let start = Instant::now();
    let n = check_inputs(points, dim, values, channels, weights, metric, options)?;
    let scaled = scale(points, metric);
    let Initial { mut taken, mut is_centre, mut centre_indices } = initial_centres(&scaled, dim, options)?;

    let m = dim + 1;
    let (anchor_coords, anchor_values) = gather(&scaled, dim, values, channels, &centre_indices[..m]);
    let mut saddle = Saddle::new(
        dim,
        channels,
        options.smoothing,
        anchor_coords,
        anchor_values,
        faer::get_global_parallelism(),
    )
    .ok_or(RbfError::Hyperplane { points: n, dim })?;
    let (c, v) = gather(&scaled, dim, values, channels, &centre_indices[m..]);
    saddle.add(&c, &v)?;

    let queries: Vec<f32> = points.iter().map(|&x| x as f32).collect();
    let spacing_unit = mean_spacing_volume(&scaled, dim);
    let mut rounds = Vec::new();
    let mut predicted = vec![0.0f32; n * channels];
    let mut score = vec![0.0f64; n];
    loop {
        let (lambda, poly) = saddle.solve();
        let (centres, _) = gather(points, dim, values, channels, &centre_indices);
        let interpolant = Interpolant::assemble(dim, channels, metric.to_vec(), centres, lambda, &poly);
        interpolant.evaluator().eval(&queries, &mut predicted);
        let (sum_sq, max_abs) = residuals(values, &predicted, weights, channels, &is_centre, &mut score);
        let round = GreedyRound {
            round: rounds.len(),
            centres: centre_indices.len(),
            weighted_rms: (sum_sq / (n * channels) as f64).sqrt(),
            max_abs,
            seconds: start.elapsed().as_secs_f64(),
        };
        on_round(&round);
        let done = options.target_rms.is_some_and(|t| round.weighted_rms <= t)
            || options.target_max.is_some_and(|t| round.max_abs <= t)
            || centre_indices.len() >= options.max_centres
            || centre_indices.len() >= n;
        rounds.push(round);
        if done {
            return Ok(GreedyFit { interpolant, centre_indices, rounds });
        }
        let (k, h) = next_batch(options, centre_indices.len(), spacing_unit);
        let new = pick_new(&score, k, h, &scaled, dim, &mut taken);
        if new.is_empty() {
            // Every sample is a centre or a duplicate of one: nothing left to add.
            return Ok(GreedyFit { interpolant, centre_indices, rounds });
        }
        let (c, v) = gather(&scaled, dim, values, channels, &new);
        saddle.add(&c, &v)?;
        for &i in &new {
            is_centre[i] = true;
        }
        centre_indices.extend_from_slice(&new);
    }
}

/// Checks the shapes and values of [`fit_greedy`]'s inputs; the number of points.
fn check_inputs(
    points: &[f64],
    dim: usize,
    values: &[f64],
    channels: usize,
    weights: &[f64],
    metric: &[f64],
    options: &GreedyOptions,
) -> Result<usize, RbfError> {
    let n = check_samples(points, dim, values, channels, weights)?;
    check_metric(metric, dim)?;
    check_options(options, dim)?;
    if n < dim + 1 {
        return Err(RbfError::TooFewPoints { points: n, dim });
    }
    Ok(n)
}

/// The initial centres: the polynomial's anchors first, then seeded random distinct samples.
struct Initial {
    /// Bit patterns of the scaled coordinates already used (duplicates are refused).
    taken: HashSet<Vec<u64>>,
    /// Per sample: whether it is a centre.
    is_centre: Vec<bool>,
    /// The centres, anchors first.
    centre_indices: Vec<usize>,
}

fn initial_centres(scaled: &[f64], dim: usize, options: &GreedyOptions) -> Result<Initial, RbfError> {
    let n = scaled.len() / dim;
    let key = |i: usize| -> Vec<u64> { scaled[i * dim..(i + 1) * dim].iter().map(|x| x.to_bits()).collect() };
    let mut pool: Vec<usize> = (0..n).collect();
    let anchors = choose_anchors(scaled, dim, &pool).ok_or(RbfError::Hyperplane { points: n, dim })?;
    let mut init = Initial { taken: HashSet::new(), is_centre: vec![false; n], centre_indices: Vec::new() };
    for &a in &anchors {
        init.taken.insert(key(a));
        init.is_centre[a] = true;
        init.centre_indices.push(a);
    }
    let mut rng = SplitMix64::new(options.seed);
    let want = options.initial_centres.max(dim + 1).min(options.max_centres);
    let mut drawn = 0;
    while init.centre_indices.len() < want && drawn < n {
        let j = drawn + rng.below(n - drawn);
        pool.swap(drawn, j);
        let i = pool[drawn];
        drawn += 1;
        if !init.is_centre[i] && init.taken.insert(key(i)) {
            init.is_centre[i] = true;
            init.centre_indices.push(i);
        }
    }
    Ok(init)
}

/// How many centres the next round adds to `current`, and their minimum spacing.
fn next_batch(options: &GreedyOptions, current: usize, spacing_unit: Option<(f64, usize)>) -> (usize, f64) {
    let k = ((options.add_fraction * current as f64).ceil() as usize)
        .max(options.min_add)
        .min(options.max_centres - current);
    let h = spacing_unit
        .map(|(volume, dims)| options.min_spacing * (volume / (current + k) as f64).powf(1.0 / dims as f64))
        .unwrap_or(0.0);
    (k, h)
}

fn check_options(o: &GreedyOptions, dim: usize) -> Result<(), RbfError> {
    let bad = |name, reason: String| Err(RbfError::Option { name, reason });
    if o.max_centres < dim + 1 {
        return bad("max_centres", format!("{} is below dim + 1 = {}", o.max_centres, dim + 1));
    }
    if !(o.add_fraction.is_finite() && o.add_fraction >= 0.0) {
        return bad("add_fraction", format!("{} is not finite and ≥ 0", o.add_fraction));
    }
    if o.add_fraction == 0.0 && o.min_add == 0 {
        return bad("min_add", "0 together with add_fraction 0 would add nothing".into());
    }
    if !(o.min_spacing.is_finite() && o.min_spacing >= 0.0) {
        return bad("min_spacing", format!("{} is not finite and ≥ 0", o.min_spacing));
    }
    for (name, t) in [("target_rms", o.target_rms), ("target_max", o.target_max)] {
        if let Some(t) = t {
            if !(t.is_finite() && t >= 0.0) {
                return bad(name, format!("{t} is not finite and ≥ 0"));
            }
        }
    }
    check_smoothing(o.smoothing)
}

/// Volume of the bounding box over the coordinates that vary, and how many vary.
fn mean_spacing_volume(scaled: &[f64], dim: usize) -> Option<(f64, usize)> {
    let mut lo = vec![f64::INFINITY; dim];
    let mut hi = vec![f64::NEG_INFINITY; dim];
    for x in scaled.chunks_exact(dim) {
        for j in 0..dim {
            lo[j] = lo[j].min(x[j]);
            hi[j] = hi[j].max(x[j]);
        }
    }
    let spread = lo.iter().zip(&hi).map(|(l, h)| h - l).fold(0.0f64, f64::max);
    let extents: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| h - l).filter(|&e| e > 1e-12 * spread).collect();
    (!extents.is_empty()).then(|| (extents.iter().product(), extents.len()))
}

/// Sum of squared weighted residuals and their maximum (all samples); writes each non-centre
/// sample's ranking score (max over channels of `|ε|`, centres get −1). Chunks are fixed-size and
/// summed in order, so the result does not depend on the thread count.
fn residuals(
    values: &[f64],
    predicted: &[f32],
    weights: &[f64],
    channels: usize,
    is_centre: &[bool],
    score: &mut [f64],
) -> (f64, f64) {
    const CHUNK: usize = 4096;
    let partial: Vec<(f64, f64)> = score
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, s)| {
            let (mut sum, mut max) = (0.0f64, 0.0f64);
            for (k, slot) in s.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                let mut worst = 0.0f64;
                for ch in 0..channels {
                    let e = ((values[i * channels + ch] - predicted[i * channels + ch] as f64) * weights[i])
                        .abs();
                    sum += e * e;
                    worst = worst.max(e);
                }
                max = max.max(worst);
                *slot = if is_centre[i] { -1.0 } else { worst };
            }
            (sum, max)
        })
        .collect();
    partial.iter().fold((0.0, 0.0), |(s, m), (ps, pm)| (s + ps, m.max(*pm)))
}

/// The `k` worst samples (by `score`, ties to the lower index) that are not centres, not exact
/// duplicates of a centre or of each other, and at least `h` apart (metric scaled). Inserts their
/// coordinates into `taken`.
fn pick_new(
    score: &[f64],
    k: usize,
    h: f64,
    scaled: &[f64],
    dim: usize,
    taken: &mut HashSet<Vec<u64>>,
) -> Vec<usize> {
    let row = |i: usize| &scaled[i * dim..(i + 1) * dim];
    let by_score = |a: &usize, b: &usize| score[*b].total_cmp(&score[*a]).then(a.cmp(b));
    let mut order: Vec<usize> = (0..score.len()).filter(|&i| score[i] >= 0.0).collect();
    let shortlist = (k * 32).max(4096).min(order.len());
    if shortlist < order.len() {
        order.select_nth_unstable_by(shortlist, by_score);
        order.truncate(shortlist);
    }
    order.sort_unstable_by(by_score);
    let mut chosen: Vec<usize> = Vec::with_capacity(k);
    let mut used = vec![false; order.len()];
    let mut spacing = h;
    for attempt in 0..5 {
        let h2 = spacing * spacing;
        for (pos, &i) in order.iter().enumerate() {
            if chosen.len() >= k {
                break;
            }
            if used[pos] {
                continue;
            }
            let x = row(i);
            let far = h2 == 0.0
                || chosen
                    .iter()
                    .all(|&c| row(c).iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() >= h2);
            if far {
                used[pos] = true;
                if taken.insert(x.iter().map(|v| v.to_bits()).collect()) {
                    chosen.push(i);
                }
            }
        }
        if chosen.len() >= k || spacing == 0.0 {
            break;
        }
        spacing = if attempt == 3 { 0.0 } else { spacing * 0.5 };
    }
    chosen
}

//! The fast f32 evaluator: `f(q)` at many query points.
//!
//! Why it is fast: centres are pre-scaled by the metric and stored packed (`x₀…x_{d−1}, λ₀…λ_{c−1}`
//! per centre) so that one centre is a few broadcasts; 32 queries sit in SIMD lanes; the square
//! root is `rsqrt14` + one Newton step on AVX-512. Why it is accurate: coordinates are shifted to
//! the centroid before rounding to f32, differences are taken exactly (never `‖a‖² + ‖b‖² − 2a·b`),
//! partial sums over blocks of [`BLOCK`] centres are accumulated in f64, and the polynomial is
//! evaluated in f64. Rayon splits the queries into chunks; the result does not depend on the
//! number of threads because every chunk is summed in the same order.

mod portable;
#[cfg(target_arch = "x86_64")]
mod x86;

use rayon::prelude::*;

use crate::Interpolant;

/// Queries processed together (in SIMD lanes) by one kernel call.
pub(crate) const GROUP: usize = 32;
/// Centres summed in f32 before the partial sum is added to the f64 accumulator.
pub(crate) const BLOCK: usize = 128;
/// Queries per rayon task.
const CHUNK: usize = 8 * GROUP;

/// Which code path evaluates the kernel sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// The fastest path this CPU supports.
    Auto,
    /// AVX-512F (`rsqrt14` + one Newton step).
    Avx512,
    /// AVX2 + FMA (`rsqrt` + one Newton step).
    Avx2,
    /// Plain Rust (auto-vectorized by the compiler, exact `sqrt`); works everywhere.
    Portable,
}

impl SimdPath {
    /// Whether this CPU can run the path (`Auto` and `Portable` always can).
    pub fn is_available(self) -> bool {
        match self {
            SimdPath::Auto | SimdPath::Portable => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The concrete paths this CPU can run, fastest first (always ends with `Portable`).
    pub fn available() -> Vec<SimdPath> {
        [SimdPath::Avx512, SimdPath::Avx2, SimdPath::Portable]
            .into_iter()
            .filter(|p| p.is_available())
            .collect()
    }

    /// The path `Auto` resolves to; an unavailable explicit path falls back to the best available.
    pub fn resolve(self) -> SimdPath {
        match self {
            SimdPath::Auto => SimdPath::available()[0],
            p if p.is_available() => p,
            _ => SimdPath::available()[0],
        }
    }
}

/// A ready-to-run f32 evaluator for one [`Interpolant`]. Cheap to share between threads.
#[derive(Debug, Clone)]
pub struct Evaluator {
    dim: usize,
    channels: usize,
    /// Metric (f64) and shift (centroid of the scaled centres): `s = q·m − shift`.
    metric: Vec<f64>,
    shift: Vec<f64>,
    /// Packed centres: per centre `dim` scaled, shifted coordinates then `channels` weights λ/2.
    packed: Vec<f32>,
    poly: Vec<f64>,
}

impl Evaluator {
    /// Pre-scales and packs the interpolant's centres.
    pub fn new(interp: &Interpolant) -> Self {
        let (d, ch) = (interp.dim(), interp.channels());
        let n = interp.len();
        let metric = interp.metric().to_vec();
        let mut shift = vec![0.0; d];
        for x in interp.centres().chunks_exact(d) {
            for j in 0..d {
                shift[j] += x[j] * metric[j];
            }
        }
        if n > 0 {
            shift.iter_mut().for_each(|s| *s /= n as f64);
        }
        let mut packed = Vec::with_capacity(n * (d + ch));
        for (x, lam) in interp.centres().chunks_exact(d).zip(interp.lambda().chunks_exact(ch)) {
            packed.extend((0..d).map(|j| (x[j] * metric[j] - shift[j]) as f32));
            // Halved (exactly) so that the SIMD kernels can skip the ½ of their Newton step.
            packed.extend(lam.iter().map(|&l| (0.5 * l) as f32));
        }
        Self { dim: d, channels: ch, metric, shift, packed, poly: interp.poly().to_vec() }
    }

    /// Dimension of the queries.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Channels per output row.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Evaluates at `queries` (`m × dim`, raw coordinates) into `out` (`m × channels`) on the
    /// fastest available path. Uses rayon (fine to call from inside a rayon task).
    ///
    /// # Panics
    /// If the slice lengths do not match `dim` and `channels` (a programming error).
    pub fn eval(&self, queries: &[f32], out: &mut [f32]) {
        self.eval_with(SimdPath::Auto, queries, out)
    }

    /// As [`Evaluator::eval`], on a chosen path (an unavailable path falls back to the best one).
    pub fn eval_with(&self, path: SimdPath, queries: &[f32], out: &mut [f32]) {
        let (d, ch) = (self.dim, self.channels);
        assert_eq!(queries.len() % d, 0, "queries length is not a multiple of dim");
        let m = queries.len() / d;
        assert_eq!(out.len(), m * ch, "output length is not queries × channels");
        let path = path.resolve();
        queries.par_chunks(CHUNK * d).zip(out.par_chunks_mut(CHUNK * ch)).for_each(|(q, o)| {
            self.eval_chunk(path, q, o);
        });
    }

    /// One rayon task: up to `CHUNK` queries.
    fn eval_chunk(&self, path: SimdPath, queries: &[f32], out: &mut [f32]) {
        let (d, ch) = (self.dim, self.channels);
        let m = queries.len() / d;
        let groups = m.div_ceil(GROUP);
        // Scaled, shifted queries, SoA per group: [group][dim][GROUP]; padding repeats the last query.
        let mut qs = vec![0.0f32; groups * d * GROUP];
        for g in 0..groups {
            for lane in 0..GROUP {
                let i = (g * GROUP + lane).min(m - 1);
                for j in 0..d {
                    let s = queries[i * d + j] as f64 * self.metric[j] - self.shift[j];
                    qs[(g * d + j) * GROUP + lane] = s as f32;
                }
            }
        }
        let mut acc = vec![0.0f64; groups * ch * GROUP];
        let stride = d + ch;
        for block in self.packed.chunks(BLOCK * stride) {
            for g in 0..groups {
                let q = &qs[g * d * GROUP..(g + 1) * d * GROUP];
                let a = &mut acc[g * ch * GROUP..(g + 1) * ch * GROUP];
                self.block(path, q, block, a);
            }
        }
        for i in 0..m {
            let (g, lane) = (i / GROUP, i % GROUP);
            for c in 0..ch {
                let mut v = self.poly[c] + acc[(g * ch + c) * GROUP + lane];
                for j in 0..d {
                    v += self.poly[(1 + j) * ch + c] * queries[i * d + j] as f64;
                }
                out[i * ch + c] = v as f32;
            }
        }
    }

    /// Adds `Σ λ r` over one block of packed centres to the f64 accumulators of one query group.
    fn block(&self, path: SimdPath, q: &[f32], block: &[f32], acc: &mut [f64]) {
        match path {
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => x86::block_avx512(self.dim, self.channels, q, block, acc),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => x86::block_avx2(self.dim, self.channels, q, block, acc),
            _ => portable::block(self.dim, self.channels, q, block, acc),
        }
    }
}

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
/// The shortest tail of a run (fewer than [`GROUP`] queries) that the grouped kernel takes,
/// padded to a whole group, rather than the plain one: with 2 shared of 5 coordinates a padded
/// group costs 13 vector operations per centre and 8 lanes where each of its queries would cost
/// 17 in the plain kernel, so from 25 of 32 lanes on padding is cheaper.
const PADDED_TAIL: usize = 25;

/// What the queries of one kernel call share: their first `skip` coordinates, whose squared
/// distance to each centre of the block is `offsets[i]` (`skip = 0`: nothing shared).
#[derive(Clone, Copy)]
pub(crate) struct Shared<'a> {
    pub(crate) offsets: &'a [f32],
    pub(crate) skip: usize,
}

impl Shared<'_> {
    const NONE: Shared<'static> = Shared { offsets: &[], skip: 0 };
}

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
    /// The packed coordinates again, column by column (`dim × n`), for the shared parts of
    /// [`Evaluator::eval_grouped`].
    columns: Vec<f32>,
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
        let columns = (0..d).flat_map(|j| packed.chunks_exact(d + ch).map(move |c| c[j])).collect();
        Self { dim: d, channels: ch, metric, shift, packed, columns, poly: interp.poly().to_vec() }
    }

    /// Dimension of the queries.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Channels per output row.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The centroid of the metric-scaled centres, subtracted from every scaled coordinate.
    pub fn shift(&self) -> &[f64] {
        &self.shift
    }

    /// The centres as the kernels hold them (`n × dim`, scaled by the metric, shifted, f32): for
    /// an evaluator elsewhere (a fragment shader) that must compute what this one computes.
    pub fn scaled_centres(&self) -> Vec<f32> {
        self.packed.chunks_exact(self.dim + self.channels).flat_map(|c| &c[..self.dim]).copied().collect()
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

    /// As [`Evaluator::eval`], for queries that come in runs sharing their first `shared`
    /// coordinates (many directions at one surface point, say). Per run and centre the squared
    /// distance over the shared coordinates is computed once, and the kernel adds only the rest:
    /// for 2 shared of 5 coordinates, 26 instead of 34 vector operations per centre and 32
    /// queries. Runs are maximal stretches of consecutive queries whose shared coordinates are
    /// bitwise equal, found here (no promise asked of the caller); whole groups of 32 take the
    /// grouped kernel, and so does a run's tail of 25 to 31 (padded), the rest of each run (and
    /// runs shorter than 25) the plain one. The result is **bitwise** that of
    /// [`Evaluator::eval`]: the shared part is summed in the order and with the (fused or plain)
    /// operations of the kernel it stands in for.
    ///
    /// # Panics
    /// As [`Evaluator::eval`], and if `shared >= dim`.
    pub fn eval_grouped(&self, shared: usize, queries: &[f32], out: &mut [f32]) {
        self.eval_grouped_with(SimdPath::Auto, shared, queries, out)
    }

    /// As [`Evaluator::eval_grouped`], on a chosen path.
    pub fn eval_grouped_with(&self, path: SimdPath, shared: usize, queries: &[f32], out: &mut [f32]) {
        let (d, ch) = (self.dim, self.channels);
        assert!(shared < d, "shared coordinates must leave at least one");
        assert_eq!(queries.len() % d, 0, "queries length is not a multiple of dim");
        assert_eq!(out.len(), queries.len() / d * ch, "output length is not queries × channels");
        // Where the plain evaluation would fall back to the portable kernel (dimensions or channels
        // outside the monomorphized range), so does this one: same kernel, same bits.
        let path = match path.resolve() {
            p if (1..=8).contains(&d) && (1..=4).contains(&ch) => p,
            _ => SimdPath::Portable,
        };
        if self.packed.is_empty() {
            return self.eval_with(path, queries, out); // a polynomial alone: nothing to share
        }
        let runs = full_group_runs(queries, d, shared);
        // The queries outside the runs (short runs, and the last < 32 of each long one) are
        // gathered and evaluated the plain way: in place, each would pad a group of its own.
        let mut leftover = Vec::new();
        let mut next = 0;
        for r in runs.iter().chain(std::iter::once(&(queries.len() / d..queries.len() / d))) {
            leftover.extend(next..r.start);
            next = r.end;
        }
        let (grouped, plain) = rayon::join(
            || {
                runs.par_iter()
                    .map(|r| {
                        let mut o = vec![0.0f32; r.len() * ch];
                        self.eval_run(path, shared, &queries[r.start * d..r.end * d], &mut o);
                        o
                    })
                    .collect::<Vec<_>>()
            },
            || {
                let q: Vec<f32> =
                    leftover.iter().flat_map(|&i| &queries[i * d..(i + 1) * d]).copied().collect();
                let mut o = vec![0.0f32; leftover.len() * ch];
                self.eval_with(path, &q, &mut o);
                o
            },
        );
        for (r, o) in runs.iter().zip(grouped) {
            out[r.start * ch..r.end * ch].copy_from_slice(&o);
        }
        for (&i, o) in leftover.iter().zip(plain.chunks_exact(ch)) {
            out[i * ch..(i + 1) * ch].copy_from_slice(o);
        }
    }

    /// A run of queries sharing their first `shared` coordinates.
    fn eval_run(&self, path: SimdPath, shared: usize, queries: &[f32], out: &mut [f32]) {
        let prefix: Vec<f32> = (0..shared).map(|j| self.scaled(j, queries[j])).collect();
        let offsets = self.shared_offsets(path, &prefix);
        let qs = self.scaled_groups(queries, shared);
        let acc = self.kernel_sums(path, &qs, self.dim - shared, Shared { offsets: &offsets, skip: shared });
        self.finish(queries, &acc, out);
    }

    /// Per centre, the squared distance over the first `prefix.len()` coordinates, summed as the
    /// kernel that runs on `path` would: from 1e-30 with FMA on x86, from 0 with `+ t·t` portable.
    fn shared_offsets(&self, path: SimdPath, prefix: &[f32]) -> Vec<f32> {
        let n = self.columns.len() / self.dim;
        let columns = &self.columns[..prefix.len() * n];
        if path != SimdPath::Portable {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the features were just checked.
                return unsafe { fused_offsets_x86(columns, prefix) };
            }
            return fused_offsets(columns, prefix); // libm's fmaf: slower, the same bits
        }
        let mut s = vec![0.0f32; n];
        for (column, &p) in self.columns.chunks_exact(n).zip(prefix) {
            for (s, &c) in s.iter_mut().zip(column) {
                let t = p - c;
                *s += t * t;
            }
        }
        s
    }

    /// One rayon task: up to `CHUNK` queries.
    fn eval_chunk(&self, path: SimdPath, queries: &[f32], out: &mut [f32]) {
        let qs = self.scaled_groups(queries, 0);
        let acc = self.kernel_sums(path, &qs, self.dim, Shared::NONE);
        self.finish(queries, &acc, out);
    }

    /// The queries' coordinates `skip..dim`, scaled and shifted, SoA per group of [`GROUP`]:
    /// `[group][coordinate][lane]`; padding repeats the last query.
    fn scaled_groups(&self, queries: &[f32], skip: usize) -> Vec<f32> {
        let d = self.dim;
        let kept = d - skip;
        let m = queries.len() / d;
        let groups = m.div_ceil(GROUP);
        let mut qs = vec![0.0f32; groups * kept * GROUP];
        for g in 0..groups {
            for lane in 0..GROUP {
                let i = (g * GROUP + lane).min(m - 1);
                for j in skip..d {
                    qs[(g * kept + j - skip) * GROUP + lane] = self.scaled(j, queries[i * d + j]);
                }
            }
        }
        qs
    }

    /// Coordinate `j` of a query as the packed centres hold theirs (scaled, shifted, then f32).
    #[inline]
    fn scaled(&self, j: usize, x: f32) -> f32 {
        (x as f64 * self.metric[j] - self.shift[j]) as f32
    }

    /// `Σ λ r` per query lane (f64, `[group][channel][lane]`) over the packed centres, the
    /// queries holding `dim` coordinates (those after the `shared` ones), in blocks of [`BLOCK`].
    fn kernel_sums(&self, path: SimdPath, qs: &[f32], dim: usize, shared: Shared<'_>) -> Vec<f64> {
        let ch = self.channels;
        let groups = qs.len() / (dim * GROUP);
        let mut acc = vec![0.0f64; groups * ch * GROUP];
        for (b, block) in self.packed.chunks(BLOCK * (self.dim + ch)).enumerate() {
            let part = match shared.skip {
                0 => Shared::NONE,
                skip => Shared { offsets: &shared.offsets[b * BLOCK..], skip },
            };
            for g in 0..groups {
                let q = &qs[g * dim * GROUP..(g + 1) * dim * GROUP];
                let a = &mut acc[g * ch * GROUP..(g + 1) * ch * GROUP];
                self.block(path, dim, q, block, part, a);
            }
        }
        acc
    }

    /// `out = poly(q) + Σ λ r` from the kernel sums, in f64, rounded once.
    fn finish(&self, queries: &[f32], acc: &[f64], out: &mut [f32]) {
        let (d, ch) = (self.dim, self.channels);
        for (i, q) in queries.chunks_exact(d).enumerate() {
            let (g, lane) = (i / GROUP, i % GROUP);
            for c in 0..ch {
                let mut v = self.poly[c] + acc[(g * ch + c) * GROUP + lane];
                for j in 0..d {
                    v += self.poly[(1 + j) * ch + c] * q[j] as f64;
                }
                out[i * ch + c] = v as f32;
            }
        }
    }

    /// Adds `Σ λ r` over one block of packed centres to the f64 accumulators of one query group.
    fn block(
        &self,
        path: SimdPath,
        dim: usize,
        q: &[f32],
        block: &[f32],
        shared: Shared<'_>,
        acc: &mut [f64],
    ) {
        let ch = self.channels;
        match path {
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => x86::block_avx512(dim, ch, q, block, shared, acc),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => x86::block_avx2(dim, ch, q, block, shared, acc),
            _ => portable::block(dim, ch, q, block, shared, acc),
        }
    }
}

/// The whole groups of the runs of queries with bitwise equal first `shared` coordinates: per run
/// of length `L`, its first `32 ⌊L/32⌋` queries, or all `L` where the tail is at least
/// [`PADDED_TAIL`], cut into pieces of at most `4 × CHUNK` (whole groups, the last piece with the
/// tail) to spread over the threads.
fn full_group_runs(queries: &[f32], dim: usize, shared: usize) -> Vec<std::ops::Range<usize>> {
    let m = queries.len() / dim;
    let key = |i: usize| &queries[i * dim..i * dim + shared];
    let same = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    let mut out = Vec::new();
    let mut i = 0;
    while i < m {
        let mut j = i + 1;
        while j < m && same(key(i), key(j)) {
            j += 1;
        }
        let whole = match i + (j - i) / GROUP * GROUP {
            w if j - w >= PADDED_TAIL => j,
            w => w,
        };
        let mut s = i;
        while s < whole {
            let e = (s + 4 * CHUNK).min(whole);
            let e = if whole - e < GROUP { whole } else { e }; // the tail rides with the last piece
            out.push(s..e);
            s = e;
        }
        i = j;
    }
    out
}

/// [`fused_offsets`] where `mul_add` compiles to `vfmadd` and the loop vectorizes over centres.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fused_offsets_x86(columns: &[f32], prefix: &[f32]) -> Vec<f32> {
    fused_offsets(columns, prefix)
}

/// The x86 kernels' shared part: from 1e-30, one FMA per coordinate (`columns` = `prefix.len()`
/// columns of `n` centres).
#[inline(always)]
fn fused_offsets(columns: &[f32], prefix: &[f32]) -> Vec<f32> {
    let n = columns.len() / prefix.len().max(1);
    let mut s = vec![1e-30f32; n];
    for (column, &p) in columns.chunks_exact(n).zip(prefix) {
        for (s, &c) in s.iter_mut().zip(column) {
            let t = p - c;
            *s = t.mul_add(t, *s);
        }
    }
    s
}

//! Hand-written x86-64 kernels: AVX-512F (`rsqrt14` + one Newton step) and AVX2 + FMA (`rsqrt` +
//! one Newton step). 32 queries sit in SIMD lanes (2 × 16 or 4 × 8); each centre is a handful of
//! broadcasts. The squared distance starts at 1e-30 (a free clamp), so a query exactly on a centre
//! gives `r ≈ 1e-15`, never NaN. The kernels compute `2r` (the Newton step without its ½) against
//! the packed `λ/2`, saving one multiply per pair; halving is exact in binary floating point.
//!
//! With shared coordinates (`O`), the sum starts from each centre's squared distance over the
//! coordinates all queries of the call share (computed once per centre by the caller) and the
//! kernel adds the rest; see `Evaluator::eval_grouped`.
//!
//! Safety: the public functions are only called after `SimdPath::resolve` checked the CPU features
//! with `is_x86_feature_detected!`; the slices have the lengths the portable kernel documents.

use std::arch::x86_64::*;

use super::{Shared, GROUP};

/// Dispatches `(dim, channels, offset)` to a monomorphized kernel, or to the portable dynamic
/// kernel.
macro_rules! dispatch {
    ($kernel:ident, $dim:expr, $channels:expr, $shared:expr, $q:expr, $block:expr, $acc:expr) => {
        if $shared.skip > 0 {
            dispatch!(@d $kernel, true, $dim, $channels, $shared, $q, $block, $acc, [1, 2, 3, 4, 5, 6, 7, 8])
        } else {
            dispatch!(@d $kernel, false, $dim, $channels, $shared, $q, $block, $acc, [1, 2, 3, 4, 5, 6, 7, 8])
        }
    };
    (@d $kernel:ident, $o:literal, $dim:expr, $channels:expr, $shared:expr, $q:expr, $block:expr, $acc:expr, [$($d:literal),*]) => {
        match $dim {
            $($d => match $channels {
                1 => unsafe { $kernel::<$d, 1, $o>($q, $block, $shared, $acc) },
                2 => unsafe { $kernel::<$d, 2, $o>($q, $block, $shared, $acc) },
                3 => unsafe { $kernel::<$d, 3, $o>($q, $block, $shared, $acc) },
                4 => unsafe { $kernel::<$d, 4, $o>($q, $block, $shared, $acc) },
                _ => super::portable::block($dim, $channels, $q, $block, $shared, $acc),
            },)*
            _ => super::portable::block($dim, $channels, $q, $block, $shared, $acc),
        }
    };
}

/// AVX-512 block kernel; requires `avx512f` (checked by the caller).
pub(crate) fn block_avx512(
    dim: usize,
    channels: usize,
    q: &[f32],
    block: &[f32],
    shared: Shared<'_>,
    acc: &mut [f64],
) {
    debug_assert!(std::arch::is_x86_feature_detected!("avx512f"));
    assert!(q.len() >= dim * GROUP && acc.len() >= channels * GROUP);
    dispatch!(kernel_avx512, dim, channels, shared, q, block, acc)
}

/// AVX2 block kernel; requires `avx2` and `fma` (checked by the caller).
pub(crate) fn block_avx2(
    dim: usize,
    channels: usize,
    q: &[f32],
    block: &[f32],
    shared: Shared<'_>,
    acc: &mut [f64],
) {
    debug_assert!(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"));
    assert!(q.len() >= dim * GROUP && acc.len() >= channels * GROUP);
    dispatch!(kernel_avx2, dim, channels, shared, q, block, acc)
}

#[target_feature(enable = "avx512f")]
unsafe fn kernel_avx512<const D: usize, const C: usize, const O: bool>(
    q: &[f32],
    block: &[f32],
    shared: Shared<'_>,
    acc: &mut [f64],
) {
    let k = shared.skip;
    const V: usize = GROUP / 16;
    let mut qv = [[_mm512_setzero_ps(); V]; D];
    for j in 0..D {
        for g in 0..V {
            // SAFETY: q holds D × GROUP floats (asserted by the caller).
            qv[j][g] = unsafe { _mm512_loadu_ps(q.as_ptr().add(j * GROUP + g * 16)) };
        }
    }
    let mut sum = [[_mm512_setzero_ps(); V]; C];
    let tiny = _mm512_set1_ps(1e-30);
    let three = _mm512_set1_ps(3.0);
    for (i, centre) in block.chunks_exact(k + D + C).enumerate() {
        // Starting the sum at 1e-30 clamps r² away from 0 at no cost; with an offset, the sum
        // starts from the centre's precomputed shared part (which itself started at 1e-30).
        let mut r2 = [if O { _mm512_set1_ps(shared.offsets[i]) } else { tiny }; V];
        for j in 0..D {
            let x = _mm512_set1_ps(centre[k + j]);
            for g in 0..V {
                let t = _mm512_sub_ps(qv[j][g], x);
                r2[g] = _mm512_fmadd_ps(t, t, r2[g]);
            }
        }
        for g in 0..V {
            let x = r2[g];
            let y = _mm512_rsqrt14_ps(x);
            // 2r = x·y·(3 − x·y²): one Newton step on y ≈ 1/√x, times x; the packed λ are halved.
            let xy = _mm512_mul_ps(x, y);
            let corr = _mm512_fnmadd_ps(xy, y, three);
            let r = _mm512_mul_ps(xy, corr);
            for c in 0..C {
                sum[c][g] = _mm512_fmadd_ps(_mm512_set1_ps(centre[k + D + c]), r, sum[c][g]);
            }
        }
    }
    for c in 0..C {
        for g in 0..V {
            let lo = _mm512_cvtps_pd(_mm512_castps512_ps256(sum[c][g]));
            let hi =
                _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(sum[c][g]))));
            let base = c * GROUP + g * 16;
            // SAFETY: acc holds C × GROUP doubles (asserted by the caller).
            unsafe {
                let p = acc.as_mut_ptr().add(base);
                _mm512_storeu_pd(p, _mm512_add_pd(_mm512_loadu_pd(p), lo));
                _mm512_storeu_pd(p.add(8), _mm512_add_pd(_mm512_loadu_pd(p.add(8)), hi));
            }
        }
    }
}

#[target_feature(enable = "avx2,fma")]
unsafe fn kernel_avx2<const D: usize, const C: usize, const O: bool>(
    q: &[f32],
    block: &[f32],
    shared: Shared<'_>,
    acc: &mut [f64],
) {
    let k = shared.skip;
    const V: usize = GROUP / 8;
    let mut sum = [[_mm256_setzero_ps(); V]; C];
    let tiny = _mm256_set1_ps(1e-30);
    let three = _mm256_set1_ps(3.0);
    for (i, centre) in block.chunks_exact(k + D + C).enumerate() {
        for g in 0..V {
            let mut r2 = if O { _mm256_set1_ps(shared.offsets[i]) } else { tiny };
            for j in 0..D {
                // SAFETY: q holds D × GROUP floats (asserted by the caller).
                let qj = unsafe { _mm256_loadu_ps(q.as_ptr().add(j * GROUP + g * 8)) };
                let t = _mm256_sub_ps(qj, _mm256_set1_ps(centre[k + j]));
                r2 = _mm256_fmadd_ps(t, t, r2);
            }
            let x = r2;
            let y = _mm256_rsqrt_ps(x);
            let xy = _mm256_mul_ps(x, y);
            let corr = _mm256_fnmadd_ps(xy, y, three);
            let r = _mm256_mul_ps(xy, corr);
            for c in 0..C {
                sum[c][g] = _mm256_fmadd_ps(_mm256_set1_ps(centre[k + D + c]), r, sum[c][g]);
            }
        }
    }
    for c in 0..C {
        for g in 0..V {
            let lo = _mm256_cvtps_pd(_mm256_castps256_ps128(sum[c][g]));
            let hi = _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(sum[c][g]));
            let base = c * GROUP + g * 8;
            // SAFETY: acc holds C × GROUP doubles (asserted by the caller).
            unsafe {
                let p = acc.as_mut_ptr().add(base);
                _mm256_storeu_pd(p, _mm256_add_pd(_mm256_loadu_pd(p), lo));
                _mm256_storeu_pd(p.add(4), _mm256_add_pd(_mm256_loadu_pd(p.add(4)), hi));
            }
        }
    }
}

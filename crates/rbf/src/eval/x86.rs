//! AVX-512 and AVX2 kernels (placeholders delegating to the portable kernel until the
//! hand-written versions land).

pub(crate) fn block_avx512(dim: usize, channels: usize, q: &[f32], block: &[f32], acc: &mut [f64]) {
    super::portable::block(dim, channels, q, block, acc)
}

pub(crate) fn block_avx2(dim: usize, channels: usize, q: &[f32], block: &[f32], acc: &mut [f64]) {
    super::portable::block(dim, channels, q, block, acc)
}

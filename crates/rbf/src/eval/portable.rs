//! Portable kernel: plain Rust over fixed-size lane arrays, which the compiler vectorizes for the
//! baseline target. Exact `sqrt`. Also the reference shape for the hand-written x86 kernels.

use super::{Shared, GROUP};

/// Adds `Σ_centres λ · ‖q − x‖` (f32 within the block, then f64) to `acc` (`channels × GROUP`).
/// `q` is `dim × GROUP` (SoA), `block` packed centres (`shared.skip` shared coordinates, `dim`
/// coordinates, then `channels` weights); with shared coordinates, each centre's sum starts from
/// its `shared.offsets` entry.
pub(crate) fn block(
    dim: usize,
    channels: usize,
    q: &[f32],
    block: &[f32],
    shared: Shared<'_>,
    acc: &mut [f64],
) {
    macro_rules! fixed {
        ($($d:literal),*; $($c:literal),*) => {
            fixed!(@d [$($d),*] [$($c),*])
        };
        (@d [$($d:literal),*] $cs:tt) => {
            match dim {
                $($d => fixed!(@c $d $cs),)*
                _ => dynamic(dim, channels, q, block, shared, acc),
            }
        };
        (@c $d:literal [$($c:literal),*]) => {
            match channels {
                $($c => if shared.skip > 0 {
                    kernel::<$d, $c, true>(q, block, shared, acc)
                } else {
                    kernel::<$d, $c, false>(q, block, shared, acc)
                },)*
                _ => dynamic(dim, channels, q, block, shared, acc),
            }
        };
    }
    fixed!(1, 2, 3, 4, 5, 6, 7, 8; 1, 2, 3, 4)
}

/// Monomorphized kernel for `D` coordinates, `C` channels, with or without an offset `O`.
fn kernel<const D: usize, const C: usize, const O: bool>(
    q: &[f32],
    block: &[f32],
    shared: Shared<'_>,
    acc: &mut [f64],
) {
    let k = shared.skip;
    let mut qv = [[0.0f32; GROUP]; D];
    for j in 0..D {
        qv[j].copy_from_slice(&q[j * GROUP..(j + 1) * GROUP]);
    }
    let mut sum = [[0.0f32; GROUP]; C];
    for (i, centre) in block.chunks_exact(k + D + C).enumerate() {
        let mut r2 = [if O { shared.offsets[i] } else { 0.0f32 }; GROUP];
        for j in 0..D {
            let x = centre[k + j];
            for lane in 0..GROUP {
                let t = qv[j][lane] - x;
                r2[lane] += t * t;
            }
        }
        let mut r = [0.0f32; GROUP];
        for lane in 0..GROUP {
            r[lane] = r2[lane].sqrt();
        }
        for c in 0..C {
            let l = centre[k + D + c];
            for lane in 0..GROUP {
                sum[c][lane] += l * r[lane];
            }
        }
    }
    // The packed weights are λ/2 (see mod.rs): double the block sum (exact).
    for c in 0..C {
        for lane in 0..GROUP {
            acc[c * GROUP + lane] += 2.0 * sum[c][lane] as f64;
        }
    }
}

/// Any dimension and channel count (slower; used outside the monomorphized range).
fn dynamic(dim: usize, channels: usize, q: &[f32], block: &[f32], shared: Shared<'_>, acc: &mut [f64]) {
    let k = shared.skip;
    let mut sum = vec![0.0f32; channels * GROUP];
    for (i, centre) in block.chunks_exact(k + dim + channels).enumerate() {
        for lane in 0..GROUP {
            let start = if k > 0 { shared.offsets[i] } else { 0.0 };
            let r2: f32 = (0..dim).fold(start, |s, j| s + (q[j * GROUP + lane] - centre[k + j]).powi(2));
            let r = r2.sqrt();
            for c in 0..channels {
                sum[c * GROUP + lane] += centre[k + dim + c] * r;
            }
        }
    }
    for (a, s) in acc.iter_mut().zip(&sum) {
        *a += 2.0 * *s as f64;
    }
}

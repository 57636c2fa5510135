//! Linear-kernel (biharmonic) RBF interpolation in any dimension.
//!
//! `f(q) = p(q) + Σᵢ λᵢ ‖M(q − qᵢ)‖` with a degree-1 polynomial `p` and a diagonal metric `M`,
//! scalar or multi-channel values sharing one set of centres. This crate knows nothing of BRDFs or
//! images: it is the numerical engine under refshare's reflectance models.
//!
//! - [`Interpolant::fit`]: direct solve of the saddle-point system by the null-space method
//!   (a Cholesky factor of the reduced, positive definite system; see `saddle.rs`).
//! - [`fit_greedy`]: greedy centre selection after Carr et al. 2001, growing that factor as centres join.
//! - [`fit_least_squares`]: least-squares regression on a fixed set of centres (noisy data), and
//!   [`farthest_points`] to choose them.
//! - [`Evaluator`]: f32 evaluation at many points, SIMD (AVX-512 / AVX2 / portable) and rayon.

// Index loops over coordinates and channels mirror the formulas; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

mod error;
mod eval;
mod geometry;
mod greedy;
mod interpolant;
mod regression;
mod rng;
mod saddle;

pub use error::RbfError;
pub use eval::{Evaluator, SimdPath};
pub use greedy::{fit_greedy, GreedyFit, GreedyOptions, GreedyRound};
pub use interpolant::Interpolant;
pub use regression::{farthest_points, fit_least_squares};
pub use rng::SplitMix64;

//! The reflectance-sharing estimators (docs/method.md §1): RBF interpolants over a joint spatial and
//! angular domain, each one a [`Reflectance`](refshare_core::Reflectance) model.
//! The shared pieces (domains, settings, one fitted RBF part) are documented in `shared.rs`,
//! re-exported here.

pub mod albedo;
pub mod anchors;
pub mod dichromatic;
pub mod diffuse_base;
pub mod hybrid;
pub mod plain;
pub mod regions;
pub mod residual_scale;
mod shared;
pub mod single_image;

// The greedy fit (Carr et al. 2001) of the RBF engine, re-exported for the models' signatures.
pub use refshare_rbf::{fit_greedy, GreedyFit, GreedyOptions, GreedyRound};
pub use shared::*;

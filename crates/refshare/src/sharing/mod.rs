//! The reflectance-sharing estimators (DESIGN.md §1). Temporarily compiled out until
//! `refshare_rbf::fit_greedy` lands (it is being written in parallel); the code is in
//! `shared.rs`, `plain.rs` and `albedo.rs`.

#[cfg(any())]
pub mod albedo;
#[cfg(any())]
pub mod plain;
#[cfg(any())]
mod shared;
#[cfg(any())]
pub use shared::*;

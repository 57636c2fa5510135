//! The baselines that reflectance sharing is judged against (DESIGN.md §2), fitted from the same
//! samples as the RBF models and usable by the same renderer and evaluator.
//!
//! - [`lm`]: a small Levenberg–Marquardt solver (dense normal equations, Cholesky).
//! - [`data`]: local-frame samples, seeded subsets, grouping by surface point.
//! - [`point_map`]: nearest fitted point by surface coordinates.
//! - [`lambertian`]: per-point albedo, closed form.
//! - [`parametric`]: any analytic family with linear RGB coefficients, homogeneous or per point.
//! - [`analytic`]: the Ward and Cook–Torrance families; [`lafortune`]: Lafortune with N lobes.
pub mod analytic;
pub mod data;
pub mod lafortune;
pub mod lambertian;
pub mod lm;
pub mod parametric;
pub mod point_map;

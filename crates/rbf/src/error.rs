//! The one error type of the RBF engine.
//!
//! Every failure names the input (points, values, metric, option) and the problem, so that a caller
//! several layers up (a CLI fitting a capture) can show it to a user unchanged.

/// Why a fit, a rebuild from parts or an option check failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RbfError {
    /// Slice lengths or sizes that do not agree with each other.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// A NaN or infinite number in an input array.
    #[error("non-finite value in {what} at row {row}, column {column}")]
    NonFinite {
        /// Which input (`points`, `values`, `weights`, `metric`, ...).
        what: &'static str,
        /// Row (point index) of the bad number.
        row: usize,
        /// Column (coordinate or channel) of the bad number.
        column: usize,
    },
    /// A metric entry that is not strictly positive.
    #[error("metric entry {index} is {value}; every entry must be finite and > 0")]
    Metric {
        /// Coordinate index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// Fewer points than a degree-1 polynomial in `dim` dimensions needs.
    #[error("degenerate centre set: {points} points in {dim}-D, at least {} are needed", dim + 1)]
    TooFewPoints {
        /// Number of points given.
        points: usize,
        /// Dimension of the domain.
        dim: usize,
    },
    /// All points lie in one affine hyperplane, so the polynomial part is not determined.
    #[error("degenerate centre set: all {points} points lie in a hyperplane of {dim}-D space")]
    Hyperplane {
        /// Number of points given.
        points: usize,
        /// Dimension of the domain.
        dim: usize,
    },
    /// Two points coincide after scaling by the metric, so the system is singular.
    #[error("degenerate centre set: points {first} and {second} coincide (after metric scaling)")]
    Duplicate {
        /// Index of the first copy.
        first: usize,
        /// Index of the second copy.
        second: usize,
    },
    /// The factorization failed although the inputs passed the checks (severe ill-conditioning).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// An option outside its documented range.
    #[error("invalid option {name}: {reason}")]
    Option {
        /// Option name.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

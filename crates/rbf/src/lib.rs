//! Linear-kernel RBF interpolation (being written).

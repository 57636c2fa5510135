//! Rusinkiewicz halfway/difference angles and the paper's (u, v, w) map. (Being written.)

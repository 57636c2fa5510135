//! Reference reflectance models. (Being written.)

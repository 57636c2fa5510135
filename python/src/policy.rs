//! The choices the CLI makes the same way (`refshare::policy`): which images a model is scored on.

use crate::capture::PyCapture;
use crate::model::PyModel;
use crate::to_py;
use pyo3::prelude::*;
use refshare::policy::{self, ImageChoice};

/// The images `choice` (`"all"` or `"test"`) names for `model` on `capture`: `test` is the images
/// marked test, else every image that was not one of the model's inputs; none left is an error.
#[pyfunction]
pub fn choose_images(model: &PyModel, capture: &PyCapture, choice: &str) -> PyResult<Vec<usize>> {
    policy::choose_images(&capture.inner, &ImageChoice::parse(choice), &model.provenance.inputs)
        .map_err(to_py)
}

/// The test images for `model` on `capture` (maybe none).
#[pyfunction]
pub fn test_images(model: &PyModel, capture: &PyCapture) -> Vec<usize> {
    let images = capture.inner.images.iter().map(|im| (im.name.as_str(), im.role));
    policy::test_images(images, &model.provenance.inputs)
}

/// The indices of the images called `names`; an unknown name is an error naming the nearest.
#[pyfunction]
pub fn images_by_name(capture: &PyCapture, names: Vec<String>) -> PyResult<Vec<usize>> {
    policy::images_by_name(&capture.inner, &names, "images").map_err(to_py)
}

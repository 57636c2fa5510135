//! A toy kind for counting the places a new kind touches: Lambertian under another name.

use super::lambertian::LambertianKind;
use crate::fitting::{FitContext, Kind, ModelKind, SavedModel, SubLoader};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::Result;

/// The toy kind.
pub struct ToyKind;

impl Kind for ToyKind {
    const KIND: ModelKind = ModelKind::Toy;
    type Settings = <LambertianKind as Kind>::Settings;

    fn fit(samples: &SampleSet, settings: &Self::Settings, ctx: &mut FitContext<'_>) -> Result<Box<dyn SavedModel>> {
        LambertianKind::fit(samples, settings, ctx)
    }
    fn load(file: &ModelFile, sub: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        LambertianKind::load(file, sub)
    }
}

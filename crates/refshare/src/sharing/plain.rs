//! The plain reflectance-sharing models: one RGB interpolant of the BRDF value over the
//! homogeneous domain `(u, v, w)` or the spatial domain `(x, y, u, v, w)` (DESIGN.md §1).
//!
//! | parameter | meaning | default |
//! |---|---|---|
//! | `centres` | greedy centre budget | 1000 |
//! | `m_w` | metric weight of `w = 2θd/π` | [`DEFAULT_M_W`](super::DEFAULT_M_W) |
//! | `m_xy` | metric weight of `(x, y)` (spatial only) | [`DEFAULT_M_XY`](super::DEFAULT_M_XY) |
//! | `smoothing` | spline smoothing `ρ` | 0 |
//!
//! The fit weights each sample by `cos θi`, so the greedy residual is a radiance residual; the
//! three channels share centres. Predicted values are clamped at 0.

use super::shared::{clamp_brdf, Domain, RbfPart, RbfSettings};
use super::GreedyRound;
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};

/// An RGB BRDF interpolated over a homogeneous or spatial domain.
pub struct RbfModel {
    /// The fitted interpolant (3 channels).
    pub rbf: RbfPart,
    /// The settings it was fitted with.
    pub settings: RbfSettings,
}

impl RbfModel {
    /// Fit to the samples over `domain` ([`Domain::Homogeneous`] or [`Domain::Spatial`]).
    pub fn fit(
        domain: Domain,
        samples: &SampleSet,
        settings: &RbfSettings,
        on_round: &mut dyn FnMut(&GreedyRound),
    ) -> Result<(RbfModel, Vec<GreedyRound>)> {
        let values: Vec<f64> = samples.value.iter().flat_map(|v| v.map(f64::from)).collect();
        let weights: Vec<f64> = samples.weight.iter().map(|&w| w as f64).collect();
        let what = format!("{} fit", domain.name());
        let (rbf, rounds) = RbfPart::fit(&what, domain, samples, &values, 3, &weights, settings, on_round)?;
        Ok((RbfModel { rbf, settings: settings.clone() }, rounds))
    }

    /// Number of centres.
    pub fn centres(&self) -> usize {
        self.rbf.interpolant.len()
    }

    /// The model file: kind = the domain name, tensors `rbf.*` (see [`RbfPart::to_file`]).
    pub fn to_file(&self) -> ModelFile {
        let mut f = ModelFile::new(
            self.rbf.domain.name(),
            serde_json::json!({
                "domain": self.rbf.domain.name(),
                "channels": 3,
                "metric": self.rbf.interpolant.metric(),
                "m_xy": self.settings.m_xy,
                "m_w": self.settings.m_w,
                "smoothing": self.settings.smoothing,
                "centres": self.centres(),
                "seed": self.settings.seed,
                "value": "RGB BRDF (1/sr), clamped at 0 when evaluated",
            }),
        );
        self.rbf.to_file(&mut f, "rbf.");
        f
    }

    /// Read a model file written by [`RbfModel::to_file`].
    pub fn from_file(file: &ModelFile) -> Result<RbfModel> {
        let domain_name = file.meta_str("domain")?;
        let domain = Domain::from_name(domain_name)
            .filter(|d| matches!(d, Domain::Homogeneous | Domain::Spatial))
            .ok_or_else(|| Error::format(&file.path, format!("unknown RBF domain `{domain_name}`")))?;
        let rbf = RbfPart::from_file(file, "rbf.", domain, 3)?;
        let settings = RbfSettings::from_file_meta(file, rbf.interpolant.len());
        Ok(RbfModel { rbf, settings })
    }
}

impl Reflectance for RbfModel {
    fn name(&self) -> String {
        format!("rbf-{}({} centres)", self.rbf.domain.name(), self.centres())
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        let flat = out.as_flattened_mut();
        self.rbf.eval_points(queries, flat);
        for x in flat.iter_mut() {
            *x = clamp_brdf(*x);
        }
    }
}

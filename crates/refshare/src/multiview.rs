//! Fitting, rendering and scoring on multi-view captures (docs/multiview.md).
//!
//! The samples of a multi-view capture are the union of every view's samples, extracted per view
//! by the single-view code with the **mesh's shadow rays** as the occluder: a pixel whose point
//! does not see its image's light is left out and counted as `cast_shadowed` (no threshold). The
//! union's `grid` is a texel grid over the shared surface coordinates and each sample's `pixel`
//! is its texel, so the per-point models (per-pixel Lambertian, diffuse-base `per-pixel`) become
//! per-texel and pool one surface point's samples from every view. Every model kind fits the
//! union unchanged (`registry::fit_samples`).
//!
//! Rendering a view (`refshare-render`'s `mesh_views`, re-exported here) casts its geometry from
//! the mesh and shades it with cast shadows from the same shadow rays.

use crate::auto::{default_candidates, Candidate};
use crate::eval::{image_sums, score_sums, EvalReport};
use crate::fitting::{FitProgress, FitReport, FitSettings, SavedModel};
use crate::samples::{extract_image, SampleSet};
use crate::texture::Grid;
use crate::Reflectance;
use rayon::prelude::*;
use refshare_capture::multiview::MultiView;
use refshare_core::{Error, Result};
pub use refshare_render::mesh_views::{
    render_view, render_view_env, render_view_env_stats, shadowed_fraction, shadowed_fraction_at,
    transfer_view, MeshShadows,
};

/// The texel grid of the union's per-point maps: about as many texels as the largest view has
/// object pixels (so a texel is about a pixel's footprint), at least 16 × 16.
pub fn texel_grid(mv: &MultiView) -> Grid {
    let pixels = mv.views.iter().map(|v| v.capture.geometry.mask_count()).max().unwrap_or(1);
    let side = ((pixels as f64).sqrt().round() as usize).max(16);
    Grid { width: side, height: side }
}

/// Global index of `(view, image)`: the images numbered view by view in manifest order.
pub fn global_index(mv: &MultiView, view: usize, image: usize) -> usize {
    mv.views[..view].iter().map(|v| v.capture.images.len()).sum::<usize>() + image
}

/// The samples of the listed `(view, image)` pairs, with mesh cast shadows excluded (module docs).
/// `image` in the set is [`global_index`]; `pixel` the texel in [`texel_grid`].
pub fn extract(mv: &MultiView, images: &[(usize, usize)], settings: &FitSettings) -> Result<SampleSet> {
    if images.is_empty() {
        return Err(Error::invalid(
            "input images",
            format!("no input images chosen from {}", mv.source.display()),
        ));
    }
    let grid = texel_grid(mv);
    let parts: Vec<SampleSet> = images
        .par_iter()
        .map(|&(v, i)| {
            let view = &mv.views[v];
            let shadows = MeshShadows::new(&mv.bvh, &view.capture.geometry, &view.capture.images[i].light);
            let mut part = extract_image(&view.capture, i, &settings.samples, Some(&shadows));
            part.image.iter_mut().for_each(|k| *k = global_index(mv, v, i) as u32);
            for (p, xy) in part.pixel.iter_mut().zip(&part.xy) {
                *p = grid.texel_of([xy[0] as f64, xy[1] as f64]) as u32;
            }
            part
        })
        .collect();
    let mut set = SampleSet { grid, without_cast_shadows: true, ..SampleSet::default() };
    for p in parts {
        set.append(p);
    }
    if set.is_empty() {
        return Err(Error::numerical(
            format!("samples from {}", mv.source.display()),
            format!("no usable pixel in {} image(s): {}", images.len(), set.report),
        ));
    }
    Ok(set)
}

/// Fit `settings.kind` to the union of the listed images' samples (module docs).
pub fn fit(
    mv: &MultiView,
    images: &[(usize, usize)],
    settings: &FitSettings,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport)> {
    let start = std::time::Instant::now();
    let settings = &mesh_settings(settings);
    crate::registry::resolved_settings(settings)?;
    for &(v, i) in images {
        refshare_capture::checks::check_input_usable(&mv.views[v].capture, i)?;
    }
    progress(&FitProgress::Stage(format!(
        "extracting samples from {} images of {} views",
        images.len(),
        mv.views.len()
    )));
    let samples = extract(mv, images, settings)?;
    let mut report = FitReport { samples: samples.report, ..FitReport::default() };
    let model = crate::registry::fit_samples(&samples, settings, &mut report, progress)?;
    report.notes.push("cast shadows: found by shadow rays at the mesh".into());
    report.seconds = start.elapsed().as_secs_f64();
    Ok((model, report))
}

/// Score `model` on the listed `(view, image)` pairs: each predicted at its view under its light
/// with mesh cast shadows, all pooled into one report (rows named by image).
pub fn evaluate(model: &dyn Reflectance, mv: &MultiView, images: &[(usize, usize)]) -> Result<EvalReport> {
    Ok(evaluate_keeping(model, mv, images)?.0)
}

/// [`evaluate`], also returning the predicted images (in the order of `images`).
pub fn evaluate_keeping(
    model: &dyn Reflectance,
    mv: &MultiView,
    images: &[(usize, usize)],
) -> Result<(EvalReport, Vec<Vec<[f32; 3]>>)> {
    if images.is_empty() {
        return Err(Error::invalid("images", "no images to evaluate on"));
    }
    let predicted: Vec<Vec<[f32; 3]>> = images.iter().map(|&at| predict(model, mv, at)).collect();
    Ok((score(mv, images, &predicted)?, predicted))
}

/// `model` rendered at image `(view, image)`'s view under its light, with mesh cast shadows.
pub fn predict(model: &dyn Reflectance, mv: &MultiView, (v, i): (usize, usize)) -> Vec<[f32; 3]> {
    render_view(model, mv, &mv.views[v], &mv.views[v].capture.images[i].light)
}

/// The listed `(view, image)` pairs scored against their predictions (same order), pooled into
/// one report (rows named by image).
pub fn score<P: AsRef<[[f32; 3]]>>(
    mv: &MultiView,
    images: &[(usize, usize)],
    predicted: &[P],
) -> Result<EvalReport> {
    if images.is_empty() {
        return Err(Error::invalid("images", "no images to evaluate on"));
    }
    crate::eval::check_prediction_count(predicted.len(), images.len())?;
    let mut rows = Vec::with_capacity(images.len());
    for (&(v, i), p) in images.iter().zip(predicted) {
        let c = &mv.views[v].capture;
        rows.push((
            global_index(mv, v, i),
            c.images[i].name.clone(),
            crate::eval::checked_sums(c, i, p.as_ref())?,
        ));
    }
    Ok(score_sums(rows))
}

/// `auto`'s candidates on a multi-view capture (a mesh seen from calibrated views): as
/// [`default_candidates`] but the albedo prior's variant, with the mesh's settings
/// ([`mesh_settings`]: no light-independent term), then the per-texel albedo under one shared RBF (`albedo`, the kind
/// that shares best on S3); the hybrid is validated whatever leads, since on a mesh the views
/// sample the lobe from many more directions than one camera does.
pub fn auto_candidates(seed: u64) -> Vec<Candidate> {
    // The albedo prior's variant was measured on images only (its window is in texel space,
    // which an atlas cuts into charts).
    let mut candidates: Vec<Candidate> =
        default_candidates(seed).into_iter().filter(|c| c.stands_in_for.is_none()).collect();
    for c in &mut candidates {
        c.settings = mesh_settings(&c.settings);
        c.refines = None;
    }
    candidates.insert(
        3,
        Candidate::new(
            "albedo (per texel) + shared RBF",
            FitSettings::new(crate::fitting::ModelKind::Albedo).seeded(seed),
        ),
    );
    candidates
}

/// `auto` on a multi-view capture: cross-validation over its input images, every view's, among
/// [`auto_candidates`].
pub fn fit_auto(
    mv: &MultiView,
    inputs: &[(usize, usize)],
    seed: u64,
    progress: &mut dyn FnMut(&FitProgress),
) -> Result<(Box<dyn SavedModel>, FitReport, crate::auto::AutoReport)> {
    let on = ViewInputs::new(mv, inputs)?;
    crate::auto::fit_on(&on, &auto_candidates(seed), progress)
}

/// The settings a fit on a mesh uses: `settings` without the light-independent term `e(x)` of
/// the diffuse-base kinds (diffuse-base, and the hybrid's rest) unless it was set explicitly,
/// and without the height field's cast shadows (the mesh's shadow rays replace them).
///
/// Why: `e(x)` is fitted where a texel is lit and added to it in every view and under every
/// light, cast shadow included; on a mesh the views' own shadows and the view-dependent
/// highlights it absorbs make it wrong there (S3: diffuse-base 0.203 with it, 0.066 without,
/// per-texel Lambertian 0.101).
pub fn mesh_settings(settings: &FitSettings) -> FitSettings {
    let mut s = settings.clone();
    s.samples.cast_shadows = false;
    match s.kind {
        crate::fitting::ModelKind::DiffuseBase if !s.params.contains_key("ambient") => {
            s.params.insert("ambient".into(), false.into());
        }
        crate::fitting::ModelKind::Hybrid => {
            let mut params: crate::sharing::hybrid::HybridParams =
                serde_json::from_value(serde_json::Value::Object(s.params.clone())).unwrap_or_default();
            if params.base.ambient.is_none() {
                params.base.ambient = Some(false);
                if let Ok(serde_json::Value::Object(map)) = serde_json::to_value(&params) {
                    s.params = map;
                }
            }
        }
        _ => {}
    }
    s
}

/// The input images of a multi-view capture, as `auto` validates on them
/// ([`crate::auto::Inputs`]): the samples of every input view, mesh cast shadows excluded, each
/// input predicted at its own view with the mesh's shadow rays.
pub struct ViewInputs<'a> {
    mv: &'a MultiView,
    inputs: Vec<(usize, usize)>,
    samples: SampleSet,
}

impl<'a> ViewInputs<'a> {
    /// Check the inputs and extract their samples.
    pub fn new(mv: &'a MultiView, inputs: &[(usize, usize)]) -> Result<ViewInputs<'a>> {
        for &(v, i) in inputs {
            refshare_capture::checks::check_input_usable(&mv.views[v].capture, i)?;
        }
        let settings = mesh_settings(&FitSettings::new(crate::fitting::ModelKind::Lambertian));
        let samples = extract(mv, inputs, &settings)?;
        Ok(ViewInputs { mv, inputs: inputs.to_vec(), samples })
    }
}

impl crate::auto::Inputs for ViewInputs<'_> {
    fn count(&self) -> usize {
        self.inputs.len()
    }
    fn samples(&self) -> &SampleSet {
        &self.samples
    }
    fn sample_image(&self, j: usize) -> u32 {
        let (v, i) = self.inputs[j];
        global_index(self.mv, v, i) as u32
    }
    fn sample_options(&self) -> crate::samples::SampleOptions {
        mesh_settings(&FitSettings::new(crate::fitting::ModelKind::Lambertian)).samples
    }
    fn held_out_sums(&self, model: &dyn SavedModel, j: usize) -> Result<crate::eval::ErrorSums> {
        let (v, i) = self.inputs[j];
        let view = &self.mv.views[v];
        let predicted = render_view(model, self.mv, view, &view.capture.images[i].light);
        // Censored, as on a single view (crate::auto's module docs).
        Ok(image_sums(&view.capture, i, &predicted).censored)
    }
}

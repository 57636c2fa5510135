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
//! Rendering a view (an input view, a held-out one, or a new camera) casts its geometry from the
//! mesh and shades it with cast shadows from the same shadow rays; under an environment map, a
//! shadow ray per sampled direction, and the precomputed transfer of a view ([`transfer_view`]) a
//! shadow ray per quadrature direction.

use crate::eval::{image_sums, score_sums, EvalReport};
use crate::fitting::{FitProgress, FitReport, FitSettings, SavedModel};
use crate::render::{render_with, Progress, RenderSettings};
use crate::render_env::{render_env_stats, EnvSettings};
use crate::samples::{extract_image, SampleSet};
use crate::shadows::Occluder;
use crate::texture::Grid;
use crate::transfer::{Transfer, TransferSettings};
use crate::Reflectance;
use rayon::prelude::*;
use refshare_capture::envmap::EnvMap;
use refshare_capture::multiview::{MultiView, View};
use refshare_capture::{Geometry, Light, LightKind, MeshBvh};
use refshare_core::{Error, Result, Vec3};

/// Shadow rays of one view's pixels against the mesh: towards one light, or (for environment
/// lighting) towards any direction without limit.
pub struct MeshShadows<'a> {
    bvh: &'a MeshBvh,
    geometry: &'a Geometry,
    /// A point light's position: rays stop there. `None`: rays go on without limit (directional
    /// lights, environment maps).
    point: Option<Vec3>,
}

impl<'a> MeshShadows<'a> {
    /// The occluder of `geometry`'s pixels for `light`.
    pub fn new(bvh: &'a MeshBvh, geometry: &'a Geometry, light: &Light) -> MeshShadows<'a> {
        let point = match light.kind {
            LightKind::Directional { .. } => None,
            LightKind::Point { position } => Some(position),
        };
        MeshShadows { bvh, geometry, point }
    }

    /// The occluder of `geometry`'s pixels for light from infinitely far in any direction (an
    /// environment map): "is the ray from the pixel's point along `l` blocked by the mesh".
    pub fn towards_directions(bvh: &'a MeshBvh, geometry: &'a Geometry) -> MeshShadows<'a> {
        MeshShadows { bvh, geometry, point: None }
    }
}

impl Occluder for MeshShadows<'_> {
    fn occluded(&self, pixel: usize, towards_light: Vec3) -> bool {
        let p = Vec3::from_f32(self.geometry.position[pixel]);
        let n = Vec3::from_f32(self.geometry.normal[pixel]);
        // Start off the surface on the light's side, so the point does not shadow itself.
        let side = if n.dot(towards_light) >= 0.0 { 1.0 } else { -1.0 };
        let origin = p + n * (side * self.bvh.epsilon());
        let t_max = self.point.map_or(f64::INFINITY, |position| (position - origin).length());
        self.bvh.occluded(origin, towards_light, t_max)
    }
}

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
    report.seconds = start.elapsed().as_secs_f64();
    Ok((model, report))
}

/// Render `model` at a view's geometry under `light`, cast shadows from the mesh's shadow rays.
pub fn render_view(model: &dyn Reflectance, mv: &MultiView, view: &View, light: &Light) -> Vec<[f32; 3]> {
    let shadows = MeshShadows::new(&mv.bvh, &view.capture.geometry, light);
    let c = &view.capture;
    render_with(model, &c.camera, &c.geometry, light, &RenderSettings::default(), Some(&shadows), None)
}

/// Render `model` at a view's geometry under the environment `map` (`render_env`: the view's
/// pinhole gives each pixel's `v`), every sampled direction tested against the mesh
/// ([`MeshShadows::towards_directions`]), so concave parts are darker than the closed form of an
/// unoccluded point.
pub fn render_view_env(
    model: &dyn Reflectance,
    mv: &MultiView,
    view: &View,
    map: &EnvMap,
    settings: &EnvSettings,
    progress: Option<Progress<'_>>,
) -> Vec<[f32; 3]> {
    render_view_env_stats(model, mv, view, map, settings, progress).0
}

/// [`render_view_env`], with what the sampling did.
pub fn render_view_env_stats(
    model: &dyn Reflectance,
    mv: &MultiView,
    view: &View,
    map: &EnvMap,
    settings: &EnvSettings,
    progress: Option<Progress<'_>>,
) -> (Vec<[f32; 3]>, crate::render_env::EnvStats) {
    let c = &view.capture;
    let shadows = MeshShadows::towards_directions(&mv.bvh, &c.geometry);
    render_env_stats(model, &c.camera, &c.geometry, map, settings, Some(&shadows), progress)
}

/// The precomputed SH transfer of a view ([`Transfer::compute`] at its camera and geometry), with
/// the mesh's shadow ray towards every quadrature direction when `shadows` (the visibility
/// [`render_view_env`] samples), so relighting it matches the sampled render of the same view.
pub fn transfer_view(
    model: &dyn Reflectance,
    mv: &MultiView,
    view: &View,
    settings: &TransferSettings,
    shadows: bool,
    progress: Option<Progress<'_>>,
) -> Result<Transfer> {
    let c = &view.capture;
    let mesh = MeshShadows::towards_directions(&mv.bvh, &c.geometry);
    let occluder = shadows.then_some(&mesh as &dyn Occluder);
    Transfer::compute(model, &c.camera, &c.geometry, settings, occluder, progress)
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
        return Err(Error::invalid("--images", "no images to evaluate on"));
    }
    let predicted: Vec<Vec<[f32; 3]>> = images
        .iter()
        .map(|&(v, i)| render_view(model, mv, &mv.views[v], &mv.views[v].capture.images[i].light))
        .collect();
    let rows = images
        .iter()
        .zip(&predicted)
        .map(|(&(v, i), p)| {
            let c = &mv.views[v].capture;
            (global_index(mv, v, i), c.images[i].name.clone(), image_sums(c, i, p))
        })
        .collect();
    Ok((score_sums(rows), predicted))
}

/// Fraction of a view's object pixels in cast shadow of `light` (for reports and warnings).
pub fn shadowed_fraction(mv: &MultiView, view: &View, light: &Light) -> f64 {
    let g = &view.capture.geometry;
    let shadows = MeshShadows::new(&mv.bvh, g, light);
    let (mut lit, mut shadowed) = (0usize, 0usize);
    for px in (0..g.len()).filter(|&px| g.mask[px]) {
        let (l, _) = light.towards(Vec3::from_f32(g.position[px]));
        if Vec3::from_f32(g.normal[px]).dot(l) > 0.0 {
            lit += 1;
            shadowed += shadows.occluded(px, l) as usize;
        }
    }
    if lit == 0 {
        1.0
    } else {
        shadowed as f64 / lit as f64
    }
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
        Ok(image_sums(&view.capture, i, &predicted).counted)
    }
}

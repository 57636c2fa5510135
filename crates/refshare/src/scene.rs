//! A capture of one view or of many, behind one interface (what the front ends score and show):
//! a single-view capture is one view whose cast shadows come from its height field; a
//! multi-view capture is its views of one mesh, whose cast shadows come from the mesh's shadow
//! rays (docs/multiview.md). Images are `(view, image)` pairs, the views in capture order.

use crate::auto::AutoReport;
use crate::eval::{self, EvalReport};
use crate::fitting::{FitProgress, FitReport, FitSettings, SavedModel};
use crate::policy::{self, ImageChoice};
use crate::render::Progress;
use crate::shadows::{HeightField, Occluder};
use crate::transfer::{Transfer, TransferSettings};
use crate::Reflectance;
use refshare_capture::multiview::{MultiView, View};
use refshare_capture::{Capture, CaptureKind, MeshBvh, Pinhole};
use refshare_core::{Error, Result};
use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;

/// A capture folder of either kind, as read. Shared (`Arc`), so that a front end holding the
/// capture (Python's objects) hands it over without a copy.
pub enum Scene {
    /// One view: its own geometry, cast shadows by its height field.
    OneView(Arc<Capture>),
    /// Views of one mesh, cast shadows by the mesh's shadow rays.
    Views(Arc<MultiView>),
}

/// An image of a scene: `(view, image within the view)`.
pub type ImageAt = (usize, usize);

impl Scene {
    /// Read a capture folder (or its manifest) of any kind refshare reads
    /// ([`refshare_capture::capture_kind`]).
    pub fn load(path: &Path) -> Result<Scene> {
        Ok(match refshare_capture::capture_kind(path) {
            CaptureKind::OneView => Scene::OneView(Arc::new(refshare_capture::load_capture(path)?)),
            CaptureKind::Views => Scene::Views(Arc::new(refshare_capture::load_multiview(path)?)),
        })
    }

    /// Where it was read from.
    pub fn source(&self) -> &Path {
        match self {
            Scene::OneView(c) => &c.source,
            Scene::Views(mv) => &mv.source,
        }
    }

    /// Each view's name and its capture (a single view is named after its folder).
    pub fn views(&self) -> Vec<(&str, &Capture)> {
        match self {
            Scene::OneView(c) => {
                let name = c.source.file_name().and_then(|n| n.to_str()).unwrap_or("view");
                vec![(name, c)]
            }
            Scene::Views(mv) => mv.views.iter().map(|v| (v.name.as_str(), &v.capture)).collect(),
        }
    }

    /// The capture that holds image `at`.
    pub fn capture(&self, at: ImageAt) -> &Capture {
        match self {
            Scene::OneView(c) => c,
            Scene::Views(mv) => &mv.views[at.0].capture,
        }
    }

    /// The reader's notes (warnings) of every view.
    pub fn notes(&self) -> Vec<&str> {
        self.views().iter().flat_map(|(_, c)| c.notes.iter().map(String::as_str)).collect()
    }

    /// The input images of a fit, by the library's rule ([`policy::choose_inputs`]): `names`,
    /// else `k` spread-out lights (a single view only), else the marked inputs.
    pub fn choose_inputs(
        &self,
        names: Option<&[String]>,
        k: Option<usize>,
        seed: u64,
    ) -> Result<Vec<ImageAt>> {
        match self {
            Scene::OneView(c) => {
                Ok(policy::choose_inputs(c, names, k, seed)?.into_iter().map(|i| (0, i)).collect())
            }
            Scene::Views(_) if k.is_some() => Err(Error::invalid(
                "k",
                "not available for multi-view captures; mark inputs in the manifest or name them as the inputs",
            )),
            Scene::Views(mv) => policy::choose_view_inputs(mv, names),
        }
    }

    /// The settings a fit on this scene uses and records. On a single view: as given, with the
    /// samples in cast shadow left out when `cast_shadows` says so, else when the kind renders
    /// cast shadows ([`crate::registry::predicts_cast_shadows`]). On views: a mesh's changes
    /// ([`crate::multiview::mesh_settings`]), whose samples always leave out the mesh's shadows,
    /// so a `cast_shadows` given is refused rather than ignored.
    pub fn fit_settings(&self, settings: &FitSettings, cast_shadows: Option<bool>) -> Result<FitSettings> {
        match self {
            Scene::OneView(_) => {
                let mut settings = settings.clone();
                settings.samples.cast_shadows = match cast_shadows {
                    Some(on) => on,
                    None => crate::registry::predicts_cast_shadows(&settings)?,
                };
                Ok(settings)
            }
            Scene::Views(_) if cast_shadows.is_some() => Err(Error::invalid(
                "cast_shadows",
                "not for a multi-view capture: its samples always leave out the mesh's shadows",
            )),
            Scene::Views(_) => Ok(crate::multiview::mesh_settings(settings)),
        }
    }

    /// Fit `settings.kind` to the input images ([`crate::registry::fit`] on a single view,
    /// [`crate::multiview::fit`] on views).
    pub fn fit(
        &self,
        inputs: &[ImageAt],
        settings: &FitSettings,
        progress: &mut dyn FnMut(&FitProgress),
    ) -> Result<(Box<dyn SavedModel>, FitReport)> {
        match self {
            Scene::OneView(c) => crate::registry::fit(c, &indices(inputs), settings, progress),
            Scene::Views(mv) => crate::multiview::fit(mv, inputs, settings, progress),
        }
    }

    /// `auto`: the model chosen by cross-validation over the input images among the scene's
    /// candidates ([`crate::auto::default_candidates`], or on views
    /// [`crate::multiview::auto_candidates`]).
    pub fn fit_auto(
        &self,
        inputs: &[ImageAt],
        seed: u64,
        progress: &mut dyn FnMut(&FitProgress),
    ) -> Result<(Box<dyn SavedModel>, FitReport, AutoReport)> {
        match self {
            Scene::OneView(c) => {
                crate::auto::fit(c, &indices(inputs), &crate::auto::default_candidates(seed), progress)
            }
            Scene::Views(mv) => crate::multiview::fit_auto(mv, inputs, seed, progress),
        }
    }

    /// The pixel grid a single view's per-point models are fitted on (recorded in a model's
    /// provenance); `None` on views, whose per-point models live on the surface's texel grid.
    pub fn capture_size(&self) -> Option<(usize, usize)> {
        match self {
            Scene::OneView(c) => Some((c.width(), c.height())),
            Scene::Views(_) => None,
        }
    }

    /// The images `choice` names, by the library's rule ([`policy::choose_images`]): the test
    /// images are the marked ones, else every image that was not one of `model_inputs`.
    pub fn choose_images(&self, choice: &ImageChoice, model_inputs: &[String]) -> Result<Vec<ImageAt>> {
        match self {
            Scene::OneView(c) => {
                Ok(policy::choose_images(c, choice, model_inputs)?.into_iter().map(|i| (0, i)).collect())
            }
            Scene::Views(mv) => policy::choose_view_images(mv, choice, model_inputs),
        }
    }

    /// `model` rendered at each listed image's view under its light, with the scene's cast
    /// shadows (a single view's height field only for a model that asks for it,
    /// [`Reflectance::casts_shadows`]); `done` is called after each image.
    pub fn predict(
        &self,
        model: &dyn Reflectance,
        images: &[ImageAt],
        done: &mut dyn FnMut(),
    ) -> Result<Vec<Vec<[f32; 3]>>> {
        match self {
            Scene::OneView(c) => {
                let heights = eval::shadows_for(model, c)?;
                let mut out = Vec::with_capacity(images.len());
                for &(_, i) in images {
                    out.extend(eval::predict_with(model, c, &[i], heights.as_ref())?);
                    done();
                }
                Ok(out)
            }
            Scene::Views(mv) => Ok(images
                .iter()
                .map(|&at| {
                    let image = crate::multiview::predict(model, mv, at);
                    done();
                    image
                })
                .collect()),
        }
    }

    /// The name of image `at`.
    pub fn image_name(&self, at: ImageAt) -> &str {
        &self.capture(at).images[at.1].name
    }

    /// The listed images scored against their predictions (same order), pooled into one report.
    pub fn score<P: AsRef<[[f32; 3]]>>(&self, images: &[ImageAt], predicted: &[P]) -> Result<EvalReport> {
        match self {
            Scene::OneView(c) => eval::score(c, &indices(images), predicted),
            Scene::Views(mv) => crate::multiview::score(mv, images, predicted),
        }
    }
}

/// The image indices of a single view's `(0, i)` pairs.
fn indices(images: &[ImageAt]) -> Vec<usize> {
    images.iter().map(|&(_, i)| i).collect()
}

/// Which view of a scene to work at.
#[derive(Clone, Copy, Debug)]
pub enum ViewChoice<'a> {
    /// The first view (a single view's own).
    First,
    /// The view of this name (multi-view captures).
    Named(&'a str),
    /// A new pinhole camera of this size, its geometry cast from the mesh (multi-view captures).
    Camera(&'a Pinhole, (usize, usize)),
}

/// Whether cast shadows darken a view's transfer or render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shadows {
    /// A mesh's always; a single view's height field for a model that asks for it
    /// ([`Reflectance::casts_shadows`]).
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

/// One view of a scene: its camera and geometry, and where its cast shadows come from.
pub struct SceneView<'a> {
    /// The view as a capture: its camera, geometry and images (none for a new camera).
    pub capture: Cow<'a, Capture>,
    /// The mesh whose shadow rays cast its shadows; `None`: its own height field.
    bvh: Option<&'a MeshBvh>,
}

impl Scene {
    /// The view `choice` names, and how to say which (`""` for a single view's own).
    pub fn view(&self, choice: ViewChoice<'_>) -> Result<(SceneView<'_>, String)> {
        match (self, choice) {
            (Scene::OneView(c), ViewChoice::First) => {
                Ok((SceneView { capture: Cow::Borrowed(c), bvh: None }, String::new()))
            }
            (Scene::OneView(_), ViewChoice::Named(_)) => Err(needs_views("view_of")),
            (Scene::OneView(_), ViewChoice::Camera(..)) => Err(needs_views("camera")),
            (Scene::Views(mv), choice) => {
                let (view, from) = mesh_view(mv, choice)?;
                Ok((SceneView { capture: view, bvh: Some(&mv.bvh) }, from))
            }
        }
    }
}

fn needs_views(setting: &str) -> Error {
    Error::invalid(
        setting,
        "needs a multi-view capture (manifest version 2 or DiLiGenT-MV, docs/multiview.md)",
    )
}

/// A multi-view capture's view by `choice`, with how to say which.
fn mesh_view<'a>(mv: &'a MultiView, choice: ViewChoice<'_>) -> Result<(Cow<'a, Capture>, String)> {
    let borrowed = |v: &'a View| (Cow::Borrowed(&v.capture), format!("the camera of view {}", v.name));
    match choice {
        ViewChoice::First => Ok(borrowed(&mv.views[0])),
        ViewChoice::Named(name) => mv.view(name).map(borrowed).ok_or_else(|| {
            let names: Vec<&str> = mv.views.iter().map(|v| v.name.as_str()).collect();
            Error::invalid("view_of", format!("{name}: no such view (the capture has {})", names.join(", ")))
        }),
        ViewChoice::Camera(camera, size) => {
            let cast = refshare_capture::multiview::cast_view;
            let view = cast(&mv.mesh, &mv.bvh, "camera", camera, size, mv.domain, &mv.source)?;
            Ok((
                Cow::Owned(view.capture),
                format!("a new pinhole camera at {:?}", camera.centre().to_array()),
            ))
        }
    }
}

impl SceneView<'_> {
    /// The occluder of light from any direction (environment lighting, transfer), by `shadows`.
    fn towards_directions(
        &self,
        model: &dyn Reflectance,
        shadows: Shadows,
    ) -> Result<Option<Box<dyn Occluder + '_>>> {
        let c = &self.capture;
        Ok(match (self.bvh, shadows) {
            (_, Shadows::Off) => None,
            (Some(bvh), _) => {
                Some(Box::new(crate::multiview::MeshShadows::towards_directions(bvh, &c.geometry)))
            }
            (None, Shadows::Auto) if !model.casts_shadows() => None,
            (None, _) => Some(Box::new(HeightField::from_geometry(&c.geometry, &c.camera)?)),
        })
    }

    /// The precomputed SH transfer of `model` at this view ([`Transfer::compute`]), cast shadows
    /// by `shadows`.
    pub fn transfer(
        &self,
        model: &dyn Reflectance,
        settings: &TransferSettings,
        shadows: Shadows,
        progress: Option<Progress<'_>>,
    ) -> Result<Transfer> {
        let occluder = self.towards_directions(model, shadows)?;
        let c = &self.capture;
        Transfer::compute(model, &c.camera, &c.geometry, settings, occluder.as_deref(), progress)
    }
}

//! A capture of one view or of many, behind one interface (what the front ends score and show):
//! a single-view capture is one view whose cast shadows come from its height field; a
//! multi-view capture is its views of one mesh, whose cast shadows come from the mesh's shadow
//! rays (docs/multiview.md). Images are `(view, image)` pairs, the views in capture order.

use crate::eval::{self, EvalReport};
use crate::policy::{self, ImageChoice};
use crate::Reflectance;
use refshare_capture::multiview::MultiView;
use refshare_capture::{Capture, CaptureKind};
use refshare_core::Result;
use std::path::Path;

/// A capture folder of either kind, as read.
pub enum Scene {
    /// One view: its own geometry, cast shadows by its height field.
    OneView(Capture),
    /// Views of one mesh, cast shadows by the mesh's shadow rays.
    Views(MultiView),
}

/// An image of a scene: `(view, image within the view)`.
pub type ImageAt = (usize, usize);

impl Scene {
    /// Read a capture folder (or its manifest) of any kind refshare reads
    /// ([`refshare_capture::capture_kind`]).
    pub fn load(path: &Path) -> Result<Scene> {
        Ok(match refshare_capture::capture_kind(path) {
            CaptureKind::OneView => Scene::OneView(refshare_capture::load_capture(path)?),
            CaptureKind::Views => Scene::Views(refshare_capture::load_multiview(path)?),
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

    /// The listed images scored against their predictions (same order), pooled into one report.
    pub fn score(&self, images: &[ImageAt], predicted: &[Vec<[f32; 3]>]) -> Result<EvalReport> {
        match self {
            Scene::OneView(c) => {
                let indices: Vec<usize> = images.iter().map(|&(_, i)| i).collect();
                eval::score(c, &indices, predicted)
            }
            Scene::Views(mv) => crate::multiview::score(mv, images, predicted),
        }
    }
}

//! What `render` renders at ([`Target`]): a capture of one view read without its pixels (at
//! `--view` if given), or a multi-view capture's chosen view (`--camera`, `--view-of`), with where
//! its cast shadows come from.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::{Camera, CaptureGeometry, Geometry, ImageInfo, Light, MultiView};
use refshare::model_file::ModelFile;
use refshare::multiview::MeshShadows;
use refshare::scene::Scene;
use refshare::shadows::{HeightField, Occluder};
use refshare::synth::{ball_view, Scene as Synthetic, Solid, SynthSpec};
use refshare::Reflectance;
use refshare_core::Vec3;
use std::path::Path;

/// Which analytic object a synthetic capture shows, from its manifest provenance (`spec`, the
/// [`SynthSpec`] that `refshare synth` records).
fn synthetic_solid(dir: &Path) -> Option<(Solid, usize)> {
    let prov = refshare::capture::manifest::read_provenance(dir).ok()?;
    let spec: SynthSpec = serde_json::from_value(prov.get("spec")?.clone()).ok()?;
    let solid = match spec.scene {
        Synthetic::S1 { .. } | Synthetic::Sphere { .. } => Solid::Sphere,
        Synthetic::S2 => Solid::Hemisphere,
        Synthetic::Bump => return None,
    };
    Some((solid, spec.size))
}

/// The camera and geometry for `--view` from a capture's camera and geometry: re-ray-cast for
/// synthetic captures, else the capture's geometry seen along the new direction (same pixels,
/// new `v`).
fn view_of(
    camera: Camera,
    geometry: Geometry,
    dir: &Path,
    view: Option<Vec3>,
) -> Result<(Camera, Geometry, &'static str)> {
    let Some(view) = view else {
        return Ok((camera, geometry, "the capture's camera"));
    };
    let camera = Camera::Orthographic { direction: view };
    if let Some((solid, size)) = synthetic_solid(dir) {
        let geometry = ball_view(size, view, solid).context("--view")?;
        return Ok((camera, geometry, "synthetic object ray-cast from the new view"));
    }
    Ok((camera, geometry, "the capture's pixels shaded with the new view direction"))
}

/// The view `render` was asked for: `--capture` and `--view` (a single view), `--camera`,
/// `--view-of` and `--size` (a multi-view capture).
pub(super) struct ViewFlags<'a> {
    pub capture: &'a Path,
    pub view: Option<&'a str>,
    pub camera: Option<&'a str>,
    pub view_of: Option<&'a str>,
    pub size: Option<(usize, usize)>,
}

/// What `render` renders at: the chosen view's camera and geometry, the capture's images (their
/// names, roles and lights: the default light is the first test image's), and where cast shadows
/// come from.
pub(super) struct Target {
    /// The view, as a capture without pixels; its `images` are every view's.
    pub scene: CaptureGeometry,
    /// A multi-view capture: its mesh's shadow rays cast the shadows. `None`: the height field of
    /// a single view's own camera, for a model that asks for it.
    pub mesh: Option<std::sync::Arc<MultiView>>,
    /// The capture's own camera (a single view's height field exists only there).
    own_view: bool,
    /// How the view was chosen, for the output line.
    pub view_from: String,
}

impl Target {
    /// The capture at the view `--camera`/`--view-of` (multi-view) or `--view` (single view)
    /// names. A single view is read without its pixels: a render needs none.
    pub fn load(args: &ViewFlags<'_>, file: &ModelFile) -> Result<Target> {
        // Read as `Scene::load` does, but a single view without its pixels.
        if refshare::capture::capture_kind(args.capture) == refshare::capture::CaptureKind::OneView {
            if args.camera.is_some() || args.view_of.is_some() {
                bail!("--camera and --view-of need a multi-view capture (manifest version 2, docs/multiview.md)");
            }
            let scene = util::load_capture_geometry(args.capture)?;
            util::warn_if_other_capture(file, (scene.geometry.width, scene.geometry.height), args.capture);
            let view = args.view.map(|t| util::parse_direction("--view", t)).transpose()?;
            let (camera, geometry, from) = view_of(scene.camera, scene.geometry, args.capture, view)?;
            let scene = CaptureGeometry { camera, geometry, ..scene };
            return Ok(Target { scene, mesh: None, own_view: view.is_none(), view_from: from.into() });
        }
        if args.view.is_some() {
            bail!("--view: not available on a multi-view capture: use --camera or --view-of");
        }
        let scene = super::multiview::load_scene(args.capture)?;
        let (view, view_from) = super::multiview::scene_view(&scene, args.camera, args.view_of, args.size)?;
        let (camera, geometry) = (view.capture.camera, view.capture.geometry.clone());
        drop(view);
        let Scene::Views(mv) = scene else { unreachable!("read as a multi-view capture") };
        let info = |im: &refshare::capture::CaptureImage| ImageInfo {
            name: im.name.clone(),
            role: im.role,
            light: im.light,
        };
        let scene = CaptureGeometry {
            source: mv.source.clone(),
            camera,
            geometry,
            images: mv.views.iter().flat_map(|v| v.capture.images.iter().map(info)).collect(),
            preview_exposure: Some(mv.views[0].capture.preview_exposure()),
            notes: Vec::new(),
        };
        Ok(Target { scene, mesh: Some(mv), own_view: false, view_from })
    }

    /// The height field a single view's render is shadowed by: `model`'s choice, on the capture's
    /// own view only.
    pub fn height_field(&self, model: &dyn Reflectance) -> Result<Option<HeightField>> {
        let wanted = self.mesh.is_none() && self.own_view && model.casts_shadows();
        Ok(wanted
            .then(|| HeightField::from_geometry(&self.scene.geometry, &self.scene.camera))
            .transpose()?)
    }

    /// `model` under each of `lights`, with this target's cast shadows (`heights` from
    /// [`Target::height_field`]): a mesh's shadow rays per light, or one height field for all.
    pub fn render(
        &self,
        model: &dyn Reflectance,
        lights: &[Light],
        heights: Option<&HeightField>,
    ) -> Vec<Vec<[f32; 3]>> {
        let (camera, geometry) = (&self.scene.camera, &self.scene.geometry);
        let settings = refshare::render::RenderSettings::default();
        match &self.mesh {
            Some(mv) => lights
                .iter()
                .map(|light| {
                    let shadows = MeshShadows::new(&mv.bvh, geometry, light);
                    refshare::render::render_with(
                        model,
                        camera,
                        geometry,
                        light,
                        &settings,
                        Some(&shadows),
                        None,
                    )
                })
                .collect(),
            None => {
                let occluder = heights.map(|h| h as &dyn Occluder);
                refshare::render::render_lights(model, camera, geometry, lights, &settings, occluder, None)
            }
        }
    }

    /// The fraction of `light`'s lit pixels in the mesh's cast shadow (`None` for a single view).
    pub fn shadowed(&self, light: &Light) -> Option<f64> {
        self.mesh
            .as_ref()
            .map(|mv| refshare::multiview::shadowed_fraction_at(&mv.bvh, &self.scene.geometry, light))
    }
}

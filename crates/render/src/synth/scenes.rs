//! The scenes themselves: [`SynthSpec`] → capture + ground-truth model, and S2's novel views.

use super::geometry::{self, ball_view, hemisphere_geometry, sphere_geometry, Solid};
use super::lights;
use crate::render::{render, render_with, rotate_about_y, RenderSettings};
use crate::shadows::{HeightField, Occluder};
use crate::Reflectance;
use refshare_capture::{Camera, Capture, CaptureImage, Geometry, ImageRole, Light};
use refshare_core::models::{diffuse_part_by_name, material_by_name, s2_cook_torrance};
use refshare_core::{Error, Result, Vec3};
use std::path::PathBuf;

/// S1's default material: the paper's measured metallic blue.
pub const S1_DEFAULT_MATERIAL: &str = "blue-metallic-paint";

/// The largest number of input or test lights a spec may ask for.
pub const MAX_LIGHTS: usize = 100_000;

/// Which synthetic scene.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "id", rename_all = "lowercase")]
pub enum Scene {
    /// The homogeneous sphere, with a material name known to `material_by_name`.
    S1 {
        /// Material name, e.g. `blue-metallic-paint`, `oren-nayar`, `lambertian`.
        material: String,
    },
    /// The spatially varying hemisphere.
    S2,
    /// S1's sphere and material under S2's lights, spread over the upper hemisphere instead of
    /// S1's one plane (new lights then ask interpolation, not extrapolation, of the fit).
    Sphere {
        /// Material name, as for S1.
        material: String,
    },
    /// S2's material on a plate with a bump that casts shadows on it
    /// ([`geometry::bump_geometry`]); rendered with the capture's height-field cast shadows.
    Bump,
}

impl Scene {
    /// The scene's name: `s1`, `s2`, `sphere` or `bump`.
    pub fn id(&self) -> &'static str {
        match self {
            Scene::S1 { .. } => "s1",
            Scene::S2 => "s2",
            Scene::Sphere { .. } => "sphere",
            Scene::Bump => "bump",
        }
    }
}

/// What to synthesize: scene, image size, numbers of lights, seed.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SynthSpec {
    /// The scene.
    pub scene: Scene,
    /// Image side in pixels (square images).
    pub size: usize,
    /// Number of input images.
    pub input_lights: usize,
    /// Number of test images.
    pub test_lights: usize,
    /// Seed for the scene's random choices.
    pub seed: u64,
}

impl SynthSpec {
    /// S1 with docs/protocol.md's defaults: 100×100, 10 inputs, 21 tests, seed 0.
    pub fn s1(material: &str) -> SynthSpec {
        SynthSpec {
            scene: Scene::S1 { material: material.to_string() },
            size: 100,
            input_lights: 10,
            test_lights: 21,
            seed: 0,
        }
    }

    /// S2 with docs/protocol.md's defaults: 128×128, 10 inputs, 40 tests, seed 0.
    pub fn s2() -> SynthSpec {
        SynthSpec { scene: Scene::S2, size: 128, input_lights: 10, test_lights: 40, seed: 0 }
    }

    /// The sphere scene: S1's geometry and `material` under S2's default lights, 100×100, 10
    /// inputs, 40 tests, seed 0.
    pub fn sphere(material: &str) -> SynthSpec {
        SynthSpec { scene: Scene::Sphere { material: material.to_string() }, size: 100, ..SynthSpec::s2() }
    }

    /// Check sizes and counts; errors name the setting as the CLI spells it.
    pub fn validate(&self) -> Result<()> {
        if self.size == 0 || self.size > geometry::MAX_SIZE {
            return Err(Error::invalid(
                "size",
                format!("{} is not in 1..={}", self.size, geometry::MAX_SIZE),
            ));
        }
        for (what, n) in [("lights", self.input_lights), ("test_lights", self.test_lights)] {
            if n > MAX_LIGHTS {
                return Err(Error::invalid(what, format!("{n} is more than {MAX_LIGHTS}")));
            }
        }
        if self.input_lights + self.test_lights == 0 {
            return Err(Error::invalid("lights", "a capture needs at least one image (input or test)"));
        }
        Ok(())
    }
}

/// Render the scene: the capture (images named `input-00.exr`…, `test-00.exr`…, marked
/// [`ImageRole::Input`] / [`ImageRole::Test`]) and its ground-truth reflectance model.
pub fn synthesize(spec: &SynthSpec) -> Result<(Capture, Box<dyn Reflectance>)> {
    spec.validate()?;
    let (geometry, model, (inputs, tests)) = match &spec.scene {
        Scene::S1 { material } => (
            sphere_geometry(spec.size)?,
            material_by_name(material)?,
            lights::s1_lights(spec.input_lights, spec.test_lights),
        ),
        Scene::Sphere { material } => (
            sphere_geometry(spec.size)?,
            material_by_name(material)?,
            lights::s2_lights(spec.input_lights, spec.test_lights, spec.seed),
        ),
        Scene::S2 => (
            hemisphere_geometry(spec.size)?,
            s2_model(),
            lights::s2_lights(spec.input_lights, spec.test_lights, spec.seed),
        ),
        Scene::Bump => (
            geometry::bump_geometry(spec.size)?,
            s2_model(),
            lights::s2_lights(spec.input_lights, spec.test_lights, spec.seed),
        ),
    };
    let camera = Camera::CANONICAL;
    // The bump's shadows are the ones refshare itself computes from the normals, so a model that
    // leaves cast-shadowed pixels out sees exactly the shadowed ones.
    let heights = match spec.scene {
        Scene::Bump => Some(HeightField::from_geometry(&geometry, &camera)?),
        _ => None,
    };
    let mut images = Vec::with_capacity(inputs.len() + tests.len());
    for (role, prefix, set) in [(ImageRole::Input, "input", &inputs), (ImageRole::Test, "test", &tests)] {
        let digits = (set.len().saturating_sub(1)).to_string().len().max(2);
        for (i, light) in set.iter().enumerate() {
            images.push(CaptureImage {
                name: format!("{prefix}-{i:0digits$}.exr"),
                path: PathBuf::new(),
                role,
                light: *light,
                pixels: render_with(
                    model.as_ref(),
                    &camera,
                    &geometry,
                    light,
                    &RenderSettings::default(),
                    heights.as_ref().map(|h| h as &dyn Occluder),
                    None,
                ),
                saturation: None,
                cross_polarized: None,
            });
        }
    }
    let capture = Capture {
        source: PathBuf::from(format!("<synthetic {}>", spec.scene.id())),
        camera,
        geometry,
        images,
        notes: Vec::new(),
    };
    capture.validate()?;
    Ok((capture, model))
}

/// Give every image of `capture` (made by [`synthesize`] from `spec`) its cross-polarized
/// exposure: the scene's material's diffuse part ([`diffuse_part_by_name`]) under the same light,
/// with the same cast shadows. A measured material has no known diffuse part: an error.
pub fn add_cross_polarized(spec: &SynthSpec, capture: &mut Capture) -> Result<()> {
    let diffuse = match &spec.scene {
        Scene::S1 { material } | Scene::Sphere { material } => diffuse_part_by_name(material)?,
        Scene::S2 | Scene::Bump => diffuse_part_by_name("s2-cook-torrance")?,
    };
    let heights = match spec.scene {
        Scene::Bump => Some(HeightField::from_geometry(&capture.geometry, &capture.camera)?),
        _ => None,
    };
    for im in &mut capture.images {
        im.cross_polarized = Some(render_with(
            diffuse.as_ref(),
            &capture.camera,
            &capture.geometry,
            &im.light,
            &RenderSettings::default(),
            heights.as_ref().map(|h| h as &dyn Occluder),
            None,
        ));
    }
    capture.validate()
}

/// docs/protocol.md's S2 ground truth: Cook–Torrance with roughness linear in `x`
/// (`refshare_core::models::s2_cook_torrance`).
pub fn s2_model() -> Box<dyn Reflectance> {
    Box::new(s2_cook_torrance())
}

/// What made a synthetic capture, for the manifest's free-form `provenance` object.
pub fn provenance(spec: &SynthSpec, model: &dyn Reflectance) -> serde_json::Value {
    let lights = match spec.scene {
        Scene::S1 { .. } => serde_json::json!({
            "rule": "inputs theta_d = (pi/2) i/n, tests theta_d = (pi/2)(j + o)/T, l = (sin 2theta_d, 0, cos 2theta_d)",
            "test_offset_o": lights::s1_test_offset(spec.input_lights),
        }),
        Scene::S2 | Scene::Bump | Scene::Sphere { .. } => serde_json::json!({
            "rule": "Fibonacci spirals on the cap of elevation >= 20 deg; tests rotated by pi from inputs",
            "min_elevation_deg": lights::S2_MIN_ELEVATION_DEG,
        }),
    };
    serde_json::json!({
        "generator": format!("refshare {}", env!("CARGO_PKG_VERSION")),
        "spec": spec,
        "model": model.name(),
        "lights": lights,
    })
}

/// One novel view of S2 (E7): the camera, what it sees, and the ground-truth image.
#[derive(Clone, Debug)]
pub struct NovelView {
    /// Rotation of the canonical camera about `y`, degrees.
    pub angle_deg: f64,
    /// The rotated orthographic camera.
    pub camera: Camera,
    /// The hemisphere as this camera sees it (surface coordinates of the visible points).
    pub geometry: Geometry,
    /// The ground-truth radiance under `light`.
    pub pixels: Vec<[f32; 3]>,
}

/// S2 seen from the canonical camera rotated about `y` by each of `angles_deg` (each in
/// `(−90°, 90°)`), all under one `light`, rendered with the ground-truth model.
pub fn s2_novel_views(size: usize, light: &Light, angles_deg: &[f64]) -> Result<Vec<NovelView>> {
    let model = s2_model();
    angles_deg
        .iter()
        .map(|&angle_deg| {
            let direction = rotate_about_y(Vec3::Z, angle_deg);
            let camera = Camera::Orthographic { direction };
            let geometry = ball_view(size, direction, Solid::Hemisphere)
                .map_err(|e| Error::invalid(format!("novel view at {angle_deg}°"), e.to_string()))?;
            let pixels = render(model.as_ref(), &camera, &geometry, light, None);
            Ok(NovelView { angle_deg, camera, geometry, pixels })
        })
        .collect()
}

//! Rendering a view of a multi-view capture (an input view, a held-out one, or a new camera): its
//! geometry is cast from the mesh and shaded with cast shadows from the mesh's shadow rays
//! ([`MeshShadows`]); under an environment map, a shadow ray per sampled direction, and the
//! precomputed transfer of a view ([`transfer_view`]) a shadow ray per quadrature direction.

use crate::render::{render_with, Progress, RenderSettings};
use crate::render_env::{render_env_stats, EnvSettings, EnvStats};
use crate::shadows::Occluder;
use crate::transfer::{Transfer, TransferSettings};
use refshare_capture::envmap::EnvMap;
use refshare_capture::multiview::{MultiView, View};
use refshare_capture::{Geometry, Light, LightKind, MeshBvh};
use refshare_core::{Reflectance, Result, Vec3};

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
) -> (Vec<[f32; 3]>, EnvStats) {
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

/// Fraction of a view's object pixels in cast shadow of `light` (for reports and warnings).
pub fn shadowed_fraction(mv: &MultiView, view: &View, light: &Light) -> f64 {
    shadowed_fraction_at(&mv.bvh, &view.capture.geometry, light)
}

/// [`shadowed_fraction`] of the lit pixels of `g` (a view's geometry cast from the mesh of `bvh`).
pub fn shadowed_fraction_at(bvh: &MeshBvh, g: &Geometry, light: &Light) -> f64 {
    let shadows = MeshShadows::new(bvh, g, light);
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

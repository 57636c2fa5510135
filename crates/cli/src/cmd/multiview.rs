//! What the commands share on captures of one view or many (a multi-view capture: manifest
//! version 2 or a DiLiGenT-MV folder, docs/multiview.md): reading either kind and saying what was
//! read, and choosing a view (`--camera`, `--view-of`). Every command has one path for both
//! kinds; the differences live in `refshare::scene::Scene`.

use crate::util;
use anyhow::{bail, Context, Result};
use refshare::capture::multiview::MultiView;
use refshare::capture::Pinhole;
use refshare::scene::{Scene, SceneView, ViewChoice};
use refshare_core::Vec3;
use std::path::Path;

/// Read a capture of either kind and say what was read (a multi-view capture's line; either's
/// reader notes as warnings).
pub(crate) fn load_scene(path: &Path) -> Result<Scene> {
    let start = std::time::Instant::now();
    let scene = Scene::load(path).with_context(|| format!("cannot load capture {}", path.display()))?;
    scene.notes().iter().for_each(|note| util::warn(note));
    if let Scene::Views(mv) = &scene {
        say_read(mv, start.elapsed().as_secs_f64());
    }
    Ok(scene)
}

fn say_read(mv: &MultiView, seconds: f64) {
    let images: usize = mv.views.iter().map(|v| v.capture.images.len()).sum();
    eprintln!(
        "read {}: {} views, {} images, mesh {} triangles ({} surface coordinates), geometry cast in {seconds:.2} s",
        mv.source.display(),
        mv.views.len(),
        images,
        mv.mesh.triangles.len(),
        if mv.domain == refshare::capture::SurfaceDomain::Uv { "UV" } else { "spherical" },
    );
}

/// The camera of `render --camera`: `look-at:EX,EY,EZ,TX,TY,TZ,UX,UY,UZ,FOV` (vertical field of
/// view in degrees) or `krt:FX,FY,CX,CY,R11,…,R33,T1,T2,T3`, with `--size W,H`.
pub fn parse_camera(text: &str, size: (usize, usize)) -> Result<Pinhole> {
    let (kind, rest) =
        text.split_once(':').with_context(|| format!("--camera {text}: expected look-at:… or krt:…"))?;
    let v: Vec<f64> = rest
        .split(',')
        .map(|s| s.trim().parse::<f64>().with_context(|| format!("--camera: {s:?} is not a number")))
        .collect::<Result<_>>()?;
    let camera = match (kind, v.len()) {
        ("look-at", 10) => Pinhole::look_at(
            Vec3::new(v[0], v[1], v[2]),
            Vec3::new(v[3], v[4], v[5]),
            Vec3::new(v[6], v[7], v[8]),
            v[9],
            size.0,
            size.1,
        )?,
        ("krt", 16) => Pinhole {
            fx: v[0],
            fy: v[1],
            cx: v[2],
            cy: v[3],
            r: [[v[4], v[5], v[6]], [v[7], v[8], v[9]], [v[10], v[11], v[12]]],
            t: [v[13], v[14], v[15]],
        },
        ("look-at", n) => bail!("--camera look-at: {n} numbers, expected 10 (eye, target, up, fov)"),
        ("krt", n) => bail!("--camera krt: {n} numbers, expected 16 (fx, fy, cx, cy, R row by row, t)"),
        _ => bail!("--camera {kind}: expected look-at or krt"),
    };
    camera.validate("--camera")?;
    Ok(camera)
}

/// The view `--camera` (a new pinhole of `--size`, by default the first view's) or `--view-of`
/// names on `scene`, else its first; and how to say which (`""` for a single view's own).
pub(crate) fn scene_view<'a>(
    scene: &'a Scene,
    camera: Option<&str>,
    view_of: Option<&str>,
    size: Option<(usize, usize)>,
) -> Result<(SceneView<'a>, String)> {
    let first = &scene.views()[0].1;
    let size = size.unwrap_or((first.width(), first.height()));
    let pinhole = camera.map(|text| parse_camera(text, size)).transpose()?;
    let choice = match (&pinhole, view_of) {
        (Some(p), _) => ViewChoice::Camera(p, size),
        (None, Some(name)) => ViewChoice::Named(name),
        (None, None) => ViewChoice::First,
    };
    Ok(scene.view(choice)?)
}

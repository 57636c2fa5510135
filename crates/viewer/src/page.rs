//! The viewer's pages: one self-contained HTML file that renders a model with WebGL2, the light
//! moved by dragging (docs/viewer.md). The model's GPU form ([`crate::gpu_form`]) and the geometry
//! are embedded as base64 f32 textures, the captured photographs as PNG previews; the page loads
//! nothing from anywhere.
//!
//! One page serves both kinds of capture (`assets/viewer.html` with `viewer_page.js`: the
//! controls, URL hash and text lines); what differs is its view module — `view_capture.js`, the
//! capture's fixed view, or for a multi-view capture `view_mesh.js`: any pinhole camera, orbited
//! by dragging, the model's per-point data on its texel grid ([`crate::gpu_mesh`]) and cast
//! shadows from a shadow map.

use crate::gpu_form::{
    glsl_program_constants, gpu_form, GpuLobe, GpuModel, GpuRbf, GpuRegions, GpuShadows, LobeFamily,
};
use crate::gpu_mesh::{mesh_gpu_form, MeshGpuModel};
use base64::Engine as _;
use refshare::capture::multiview::MultiView;
use refshare::capture::{Capture, Light, LightKind};
use refshare::model_file::ModelFile;
use refshare::policy::ImageChoice;
use refshare::scene::Scene;
use refshare::{Error, Reflectance, Result};
use serde_json::json;

/// The one page: `/*REFSHARE_DATA*/` is replaced by the JSON of the model, geometry and photos,
/// `/*REFSHARE_COMMON*/` by the shared script, `/*REFSHARE_VIEW*/` by the capture's view module
/// and `/*REFSHARE_PAGE*/` by the page's script.
const TEMPLATE: &str = include_str!("../assets/viewer.html");
/// What the page's script and both view modules share (constants, shaders, lights' syntax, texture
/// loading).
const COMMON_SCRIPT: &str = include_str!("../assets/viewer_common.js");
/// The controls, URL hash and text lines around either view module.
const PAGE_SCRIPT: &str = include_str!("../assets/viewer_page.js");
/// The view module of a single-view capture: its fixed view, one pixel a capture pixel.
const CAPTURE_VIEW: &str = include_str!("../assets/view_capture.js");
/// The view module of a multi-view capture: the mesh from any camera, shadow-mapped.
const MESH_VIEW: &str = include_str!("../assets/view_mesh.js");
/// Both view modules, for the tests that read every script.
#[cfg(test)]
const VIEWS: [&str; 2] = [CAPTURE_VIEW, MESH_VIEW];
/// Most mesh triangles a page takes: 32 bytes a corner, so 1 M triangles are 96 MB of vertices
/// (128 MB in base64), half of [`MAX_BYTES`].
pub const MAX_TRIANGLES: usize = 1_000_000;
/// Captured photographs embedded beside the render, at most (spread over the lights).
pub const MAX_PHOTOS: usize = 48;
/// Largest page made (browsers struggle with larger data URLs and script blocks).
pub const MAX_BYTES: usize = 256 << 20;
/// Texels per row of the centre textures (the page's `ROW`).
const ROW: usize = 1024;
/// Texels per row of the mesh texture (two a triangle corner).
const MESH_ROW: usize = 4096;
/// The shadow map's side (texels); its texel size sets the bias (docs/viewer.md, "Cast shadows").
const SHADOW_SIDE: usize = 2048;
/// A point light inside the bounding sphere: six 90-degree faces (+x, −x, +y, −y, +z, −z) in tiles
/// of this many texels, 3 by 2, of the shadow map.
const FACE_SIDE: usize = SHADOW_SIDE / 3;

/// The one table of the numbers the pages' scripts and shaders share: each page gets
/// `const NAME = value;` in its script and `const int NAME = value;` in every shader.
const PAGE_CONSTANTS: &[(&str, usize)] = &[
    ("ROW", ROW),
    ("MAX_REGIONS", crate::gpu_form::MAX_REGIONS),
    ("MESH_ROW", MESH_ROW),
    ("SHADOW_SIDE", SHADOW_SIDE),
    ("FACE_SIDE", FACE_SIDE),
];

/// The shaders (`assets/glsl/`), by the name the pages' scripts know them under (`SHADERS.name`).
const SHADER_FILES: &[(&str, &str)] = &[
    ("capture_vert", include_str!("../assets/glsl/capture.vert")),
    ("capture_frag", include_str!("../assets/glsl/capture.frag")),
    ("mesh_vert", include_str!("../assets/glsl/mesh.vert")),
    ("mesh_frag", include_str!("../assets/glsl/mesh.frag")),
    ("shadow_vert", include_str!("../assets/glsl/shadow.vert")),
    ("shadow_frag", include_str!("../assets/glsl/shadow.frag")),
];
/// The BRDF code the fragment shaders include at `#pragma refshare_brdf`.
const BRDF_GLSL: &str = include_str!("../assets/glsl/brdf.glsl");

/// A page and a line saying what it shows.
pub struct Page {
    /// The whole HTML file.
    pub html: String,
    /// What it shows, e.g. `spatial at 128x128`.
    pub what: String,
}

/// The page of `model` (read from `file`) on `scene`: a single view's fixed view, or a mesh from
/// any camera lit as its first test image (the images `eval` scores by default).
pub fn scene_page(file: &ModelFile, model: &dyn Reflectance, scene: &Scene) -> Result<Page> {
    match scene {
        Scene::OneView(capture) => capture_page(file, model, capture),
        Scene::Views(mv) => {
            let tests = scene.choose_images(&ImageChoice::Test, &file.provenance.inputs)?;
            let Some(&at) = tests.first().or(mv.all_images().first()) else {
                return Err(Error::invalid("capture", "has no image to take the light from"));
            };
            multiview_page(file, model, mv, &scene.capture(at).images[at.1].light)
        }
    }
}

/// The page of `model` (read from `file`) at a single-view `capture`'s view.
pub fn capture_page(file: &ModelFile, model: &dyn Reflectance, capture: &Capture) -> Result<Page> {
    let form = gpu_form(file, model, &capture.geometry, &capture.camera)?;
    let html = page(capture, &form, &model.name())?;
    checked(Page { html, what: format!("{} at {}x{}", model.name(), capture.width(), capture.height()) })
}

/// The mesh page of `model` (read from `file`) on a multi-view capture, `light` its first light.
pub fn multiview_page(
    file: &ModelFile,
    model: &dyn Reflectance,
    mv: &MultiView,
    light: &Light,
) -> Result<Page> {
    check_triangle_count(mv.mesh.triangles.len(), &mv.mesh.label())?;
    let grid = refshare::multiview::texel_grid(mv);
    let form = mesh_gpu_form(file, model, grid)?;
    let html = mesh_page(mv, &form, &model.name(), light)?;
    checked(Page {
        html,
        what: format!("{} on a mesh of {} triangles", model.name(), mv.mesh.triangles.len()),
    })
}

/// A page over [`MAX_BYTES`] is refused.
fn checked(page: Page) -> Result<Page> {
    if page.html.len() > MAX_BYTES {
        return Err(Error::invalid(
            "page",
            format!(
                "it would be {} MB, more than {} MB (a smaller capture or mesh, or fewer centres)",
                page.html.len() >> 20,
                MAX_BYTES >> 20
            ),
        ));
    }
    Ok(page)
}

fn check_triangle_count(triangles: usize, mesh: &std::path::Path) -> Result<()> {
    if triangles > MAX_TRIANGLES {
        return Err(Error::invalid(
            mesh.display().to_string(),
            format!("{triangles} triangles is more than the viewer's {MAX_TRIANGLES} (simplify the mesh for viewing)"),
        ));
    }
    Ok(())
}

fn b64(values: impl IntoIterator<Item = f32>) -> String {
    let bytes: Vec<u8> = values.into_iter().flat_map(f32::to_le_bytes).collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// RGBA f32 texels from RGB-ish per-pixel values, `alpha(i)` in the fourth channel.
fn rgba(pixels: &[[f32; 3]], alpha: impl Fn(usize) -> f32) -> String {
    b64(pixels.iter().enumerate().flat_map(|(i, p)| [p[0], p[1], p[2], alpha(i)]))
}

/// The factor map's alpha: the RBF term's scale `S` of the shaders' `P + S · rbf` (1 without one).
fn scale_alpha(scale: Option<&[f32]>) -> impl Fn(usize) -> f32 + '_ {
    move |i| scale.map_or(1.0, |s| s[i])
}

/// The page with its data.
fn page(capture: &Capture, form: &GpuModel, title: &str) -> Result<String> {
    let g = &capture.geometry;
    let geometry = b64((0..g.len()).flat_map(|i| {
        let n = g.normal[i];
        [n[0], n[1], n[2], if g.mask[i] { 1.0 } else { 0.0 }]
    }));
    let surface = b64(g.surface.iter().flat_map(|s| [s[0], s[1], 0.0, 0.0]));
    // Point lights: each pixel's own direction and distance, as `Light::towards`.
    let position = b64(g.position.iter().flat_map(|p| [p[0], p[1], p[2], 0.0]));
    let centre = object_centre(g);
    let light = default_light(capture);
    let view = match capture.camera {
        refshare::capture::Camera::Orthographic { direction } => direction.to_array(),
        refshare::capture::Camera::Perspective { .. } => {
            return Err(Error::invalid("camera", "the viewer renders orthographic captures only"))
        }
    };
    let exposure = capture.preview_exposure();
    let data = json!({
        "title": title,
        "width": g.width,
        "height": g.height,
        "program": form.program.id(),
        "geometry": geometry,
        "surface": surface,
        "perPixel": form.per_pixel.as_ref().map(|p| rgba(p, scale_alpha(form.rbf_scale.as_deref()))),
        "ambient": form.ambient.as_ref().map(|p| rgba(p, |_| 0.0)),
        "rbf": centre_textures(&form.rbfs()),
        "specular": form.specular.as_ref().and_then(|r| centre_textures(&[r])),
        "regions": form.regions.as_ref().map(region_texture),
        "lobe": form.lobe.as_ref().map(lobe_layers),
        "shadows": form.shadows.as_ref().map(height_texture),
        "position": position,
        "centre": centre.to_array(),
        "view": view,
        "light": light_text(&light),
        "intensity": light.intensity,
        "exposure": exposure,
        "photos": photos(capture, centre, exposure)?,
    });
    Ok(fill(CAPTURE_VIEW, &data))
}

/// The page with its data, the shared script, the view module `view` and the page's script, each
/// at its placeholder (in the template's order, so that nothing filled in is searched again).
fn fill(view: &str, data: &serde_json::Value) -> String {
    // `</` cannot end the script block early: JSON escapes of '<' keep the data inert.
    let text = data.to_string().replace('<', "\\u003c");
    let parts = [
        ("/*REFSHARE_DATA*/", text.as_str()),
        ("/*REFSHARE_COMMON*/", &common_script()),
        ("/*REFSHARE_VIEW*/", view),
        ("/*REFSHARE_PAGE*/", PAGE_SCRIPT),
    ];
    let (mut page, mut rest) = (String::with_capacity(TEMPLATE.len() + text.len()), TEMPLATE);
    for (marker, with) in parts {
        let (before, after) = rest.split_once(marker).expect("the template holds its placeholders in order");
        page.push_str(before);
        page.push_str(with);
        rest = after;
    }
    page.push_str(rest);
    page
}

/// The shared script with the constants and the assembled shaders filled in.
fn common_script() -> String {
    let constants: String = PAGE_CONSTANTS.iter().map(|(name, v)| format!("const {name} = {v};\n")).collect();
    let shaders: serde_json::Map<String, serde_json::Value> =
        SHADER_FILES.iter().map(|&(name, text)| (name.to_string(), json!(shader_source(text)))).collect();
    let shaders = serde_json::Value::Object(shaders).to_string().replace('<', "\\u003c");
    COMMON_SCRIPT.replacen("/*REFSHARE_CONSTANTS*/", &constants, 1).replacen(
        "/*REFSHARE_SHADERS*/",
        &shaders,
        1,
    )
}

/// A shader file as the page compiles it: the shared constants right after its `#version` line
/// (which WebGL2 wants first), and the BRDF code with the program constants at its pragma.
fn shader_source(text: &str) -> String {
    let (version, rest) = text.split_once('\n').unwrap_or((text, ""));
    let constants: String =
        PAGE_CONSTANTS.iter().map(|(name, v)| format!("const int {name} = {v};\n")).collect();
    let brdf = at_pragma(BRDF_GLSL, "refshare_programs", &glsl_program_constants());
    format!("{version}\n{constants}{}", at_pragma(rest, "refshare_brdf", &brdf))
}

/// `text` with its line `#pragma NAME` (if any) replaced by `with`.
fn at_pragma(text: &str, name: &str, with: &str) -> String {
    let line = format!("#pragma {name}");
    text.lines()
        .map(|l| if l.trim() == line { with.trim_end().to_string() } else { l.to_string() } + "\n")
        .collect()
}

/// The mesh page: vertices, the model's texel grid and RBF, the first view's camera and
/// `light` as the defaults, the capture previews' exposure.
fn mesh_page(mv: &MultiView, form: &MeshGpuModel, title: &str, light: &Light) -> Result<String> {
    let view = &mv.views[0];
    let c = &view.camera;
    let r = c.r;
    let camera = format!(
        "krt:{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        c.fx,
        c.fy,
        c.cx,
        c.cy,
        r[0][0],
        r[0][1],
        r[0][2],
        r[1][0],
        r[1][1],
        r[1][2],
        r[2][0],
        r[2][1],
        r[2][2],
        c.t[0],
        c.t[1],
        c.t[2]
    );
    let intensity = light.intensity;
    let light = light_text(light);
    let (lo, hi) = mv.mesh.bounds();
    let centre = (lo + hi) * 0.5;
    let radius = mv.mesh.positions.iter().map(|p| (*p - centre).length()).fold(0.0, f64::max);
    let grid = form.grid.map(|g| [g.width, g.height]);
    let points = form.points.as_ref().map(|points| {
        b64(points.iter().flat_map(|p| match p {
            Some(xy) => [xy[0], xy[1], 1.0, 0.0],
            None => [0.0; 4],
        }))
    });
    let data = json!({
        "title": title,
        "size": [view.capture.width(), view.capture.height()],
        "camera": camera,
        "light": light,
        "intensity": intensity,
        "exposure": view.capture.preview_exposure(),
        "program": form.program.id(),
        "mesh": {
            "vertices": mesh_vertices(mv),
            "corners": 3 * drawn_triangles(mv).count(),
            "sphere": centre.to_array(),
            "radius": radius,
            "boxCentre": centre.to_array(),
            "spherical": mv.domain == refshare::capture::SurfaceDomain::Spherical,
        },
        "grid": grid,
        "texels": form.texels.as_ref().map(|t| rgba(&t.texels, scale_alpha(form.rbf_scale.as_ref().map(|s| &s.texels[..])))),
        "ambient": form.ambient.as_ref().map(|t| rgba(&t.texels, |_| 0.0)),
        "points": points,
        "rbf": centre_textures(&form.rbfs()),
        "specular": form.specular.as_ref().and_then(|r| centre_textures(&[r])),
        "regions": form.regions.as_ref().map(region_texture),
        "lobe": form.lobe.as_ref().map(lobe_layers),
        "lobeOnGrid": form.lobe_on_grid(),
    });
    Ok(fill(MESH_VIEW, &data))
}

/// The triangles the CPU ray cast can hit (the BVH leaves out degenerate ones) with their face
/// normals.
fn drawn_triangles(mv: &MultiView) -> impl Iterator<Item = (usize, refshare_core::Vec3)> + '_ {
    (0..mv.mesh.triangles.len()).filter_map(|t| mv.mesh.face_normal(t).map(|n| (t, n)))
}

/// 8 f32 a triangle corner: position, the shading normal the ray cast interpolates (the vertex
/// normal, or the face normal on a mesh without normals), surface `uv` (0 without UVs).
fn mesh_vertices(mv: &MultiView) -> String {
    let mesh = &mv.mesh;
    b64(drawn_triangles(mv).flat_map(|(t, face)| {
        mesh.triangles[t].into_iter().flat_map(move |i| {
            let i = i as usize;
            let p = mesh.positions[i];
            let n = mesh.normals.as_ref().map_or(face, |n| n[i]);
            let uv = mesh.uvs.as_ref().map_or([0.0; 2], |uv| uv[i]);
            [p.x, p.y, p.z, n.x, n.y, n.z, uv[0], uv[1]].map(|v| v as f32)
        })
    }))
}

/// RBFs (one, or a `regions` model's one a region, all of one dimension) for the shader: their
/// centres one after the other as two RGBA f32 textures of [`ROW`] texels a row, `(c0, c1, c2,
/// c3)` and `(c4, λr, λg, λb)` (coordinates past the dimension 0: they add nothing to a
/// distance), each one's first centre and count, and per RBF 32 floats of parameters
/// (viewer_common.js's `uRbfPar`): the polynomial (18, zero-padded) at 0, the metric at 20 and
/// the shift at 25. `None` without an RBF.
fn centre_textures(rbfs: &[&GpuRbf]) -> Option<serde_json::Value> {
    let first = rbfs.first()?;
    let total: usize = rbfs.iter().map(|r| r.len()).sum();
    let texels = total.div_ceil(ROW).max(1) * ROW;
    let mut c0 = Vec::with_capacity(4 * texels);
    let mut c1 = Vec::with_capacity(4 * texels);
    let mut params = Vec::with_capacity(32 * rbfs.len());
    for r in rbfs {
        let coord = |i: usize, j: usize| if j < r.dim { r.centres[i * r.dim + j] } else { 0.0 };
        for i in 0..r.len() {
            c0.extend([coord(i, 0), coord(i, 1), coord(i, 2), coord(i, 3)]);
            c1.extend([coord(i, 4), r.lambda[i * 3], r.lambda[i * 3 + 1], r.lambda[i * 3 + 2]]);
        }
        let mut block = [0.0f32; 32];
        block[..r.poly.len()].copy_from_slice(&r.poly);
        block[20..20 + r.dim].copy_from_slice(&r.metric);
        block[25..25 + r.dim].copy_from_slice(&r.shift);
        params.extend(block);
    }
    c0.resize(4 * texels, 0.0);
    c1.resize(4 * texels, 0.0);
    let n: Vec<usize> = rbfs.iter().map(|r| r.len()).collect();
    let start: Vec<usize> = n.iter().scan(0, |at, &k| Some(std::mem::replace(at, *at + k))).collect();
    Some(json!({"n": n, "start": start, "dim": first.dim, "c0": b64(c0), "c1": b64(c1), "params": params}))
}

/// A regions model's region index per pixel or texel as an RGBA f32 texture (index in red).
fn region_texture(r: &GpuRegions) -> String {
    b64(r.index.iter().flat_map(|&i| [i as f32, 0.0, 0.0, 0.0]))
}

/// The cast shadows' heights as an RGBA f32 texture (height in red), with the march's constants.
fn height_texture(s: &GpuShadows) -> serde_json::Value {
    use refshare::shadows::{MARGIN, MIN_HORIZONTAL, START, STEP};
    json!({
        "heights": b64(s.heights.iter().flat_map(|&z| [z, 0.0, 0.0, 0.0])),
        "top": s.top,
        "outside": GpuShadows::OUTSIDE,
        "start": START,
        "step": STEP,
        "margin": MARGIN,
        "minHorizontal": MIN_HORIZONTAL,
    })
}

/// A lobe's per-pixel parameters as the layers of an RGBA f32 texture array: parameter `j` of
/// pixel `i` is component `j % 4` of layer `j / 4`'s texel `i` (past the last parameter 0).
fn lobe_layers(lobe: &GpuLobe) -> serde_json::Value {
    let stride = lobe.family.params();
    let pixels = lobe.params.len() / stride;
    let layers = stride.div_ceil(4);
    let value = |i: usize, j: usize| if j < stride { lobe.params[i * stride + j] } else { 0.0 };
    let texels = b64((0..layers)
        .flat_map(|layer| (0..pixels).flat_map(move |i| (0..4).map(move |c| value(i, 4 * layer + c)))));
    let (family, lobes) = match lobe.family {
        LobeFamily::Ward => (0, 0),
        LobeFamily::CookTorrance => (1, 0),
        LobeFamily::Lafortune { lobes } => (2, lobes),
    };
    json!({"family": family, "lobes": lobes, "layers": layers, "params": texels})
}

/// The first test image's light and intensity (what `render` uses without `--light`; the first
/// image when none is marked test).
fn default_light(capture: &Capture) -> Light {
    let test = capture.with_role(refshare::capture::ImageRole::Test);
    capture.images[test.first().copied().unwrap_or(0)].light
}

/// `light` in `render --light`'s syntax (`point:x,y,z` or `dir:x,y,z`), as the pages read it.
pub fn light_text(light: &Light) -> String {
    match light.kind {
        LightKind::Point { position } => format!("point:{},{},{}", position.x, position.y, position.z),
        LightKind::Directional { direction } => {
            format!("dir:{},{},{}", direction.x, direction.y, direction.z)
        }
    }
}

/// The mean position of the object's pixels (where a dragged point light stays at its distance
/// from, and where photos' point lights are seen from).
fn object_centre(g: &refshare::capture::Geometry) -> refshare_core::Vec3 {
    let inside = (0..g.len()).filter(|&i| g.mask[i]).map(|i| refshare_core::Vec3::from_f32(g.position[i]));
    let zero = refshare_core::Vec3::new(0.0, 0.0, 0.0);
    let (sum, count) = inside.fold((zero, 0usize), |(s, n), p| (s + p, n + 1));
    sum * (1.0 / count.max(1) as f64)
}

/// Up to [`MAX_PHOTOS`] photographs (spread over the lights) as PNG previews at `exposure`, each
/// with its light direction (a point light's from the object's `centre`).
fn photos(capture: &Capture, centre: refshare_core::Vec3, exposure: f32) -> Result<Vec<serde_json::Value>> {
    let all: Vec<usize> = (0..capture.images.len()).collect();
    let chosen = if all.len() > MAX_PHOTOS {
        refshare::capture::spread_lights(capture, &all, MAX_PHOTOS, 0)
    } else {
        all
    };
    let (w, h) = (capture.width(), capture.height());
    chosen
        .into_iter()
        .map(|i| {
            let im = &capture.images[i];
            let png = refshare::capture::image_io::png_preview_bytes(w, h, &im.pixels, exposure)?;
            let light = match im.light.kind {
                LightKind::Directional { direction } => direction,
                LightKind::Point { position } => (position - centre).try_normalize().unwrap_or(refshare_core::Vec3::Z),
            };
            Ok(json!({"name": im.name, "light": light.to_array(), "png": base64::engine::general_purpose::STANDARD.encode(png)}))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mesh_over_the_triangle_limit_is_refused_naming_the_file_and_the_limit() {
        assert!(check_triangle_count(MAX_TRIANGLES, std::path::Path::new("m.obj")).is_ok());
        let err = check_triangle_count(MAX_TRIANGLES + 1, std::path::Path::new("big/m.obj")).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("big/m.obj") && text.contains("1000001 triangles") && text.contains("1000000"),
            "{text}"
        );
    }

    #[test]
    fn the_pages_constants_and_shaders_come_from_the_rust_tables() {
        let common = common_script();
        for (name, value) in PAGE_CONSTANTS {
            assert!(common.contains(&format!("const {name} = {value};")), "{name}");
            for page in [TEMPLATE, COMMON_SCRIPT, PAGE_SCRIPT, CAPTURE_VIEW, MESH_VIEW] {
                assert!(!page.contains(&format!("const {name} =")), "{name} defined by hand in a page");
            }
        }
        for (name, text) in SHADER_FILES {
            let source = shader_source(text);
            assert!(source.starts_with("#version 300 es\n"), "{name}: #version must come first");
            assert!(!source.contains("#pragma refshare_") && !source.contains("${"), "{name}");
            for (constant, value) in PAGE_CONSTANTS {
                assert!(source.contains(&format!("const int {constant} = {value};")), "{name}");
            }
            let shades = matches!(*name, "capture_frag" | "mesh_frag");
            assert_eq!(shades, source.contains("vec3 rbfOf("), "{name}: the BRDF code where it shades");
        }
        // Every shader a page links is one of the table's, and every one of the table's is used.
        for (name, _) in SHADER_FILES {
            let used = VIEWS.iter().any(|p| p.contains(&format!("SHADERS.{name}")));
            assert!(used, "{name} is linked by no page");
        }
        for page in VIEWS {
            for (at, _) in page.match_indices("SHADERS.") {
                let name: String =
                    page[at + 8..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                assert!(SHADER_FILES.iter().any(|(n, _)| *n == name), "SHADERS.{name}: no such shader");
            }
        }
    }

    #[test]
    fn one_page_takes_either_view_module_and_fills_each_placeholder_once() {
        // Data that names a placeholder must stay data.
        let data = json!({"title": "/*REFSHARE_COMMON*/ </script>"});
        for view in VIEWS {
            let page = fill(view, &data);
            assert!(page.contains(view) && page.contains(PAGE_SCRIPT), "the module and the page's script");
            assert!(page.contains("\"/*REFSHARE_COMMON*/ \\u003c/script>\""), "the data as given, inert");
            assert_eq!(page.matches("function makeView(").count(), 1, "one view module");
            let rest = page.replace("/*REFSHARE_COMMON*/ \\u003c", "");
            assert!(!rest.contains("/*REFSHARE_"), "a placeholder left");
        }
    }

    #[test]
    fn the_shaders_compare_their_program_only_with_the_tables_constants() {
        let constants = glsl_program_constants();
        for (i, p) in crate::gpu_form::Program::ALL.iter().enumerate() {
            assert_eq!(p.id() as usize, i);
            assert!(constants.contains(&format!("const int {} = {i};", p.glsl_constant())), "{constants}");
        }
        let capture = shader_source(SHADER_FILES[1].1);
        assert!(capture.contains("const int PROGRAM_PLUS_GLOSS = 7;"), "the constants reach the shaders");
        for (name, text) in SHADER_FILES.iter().filter(|(n, _)| n.ends_with("_frag")) {
            let mut uses = 0;
            for (at, _) in text.match_indices("uProgram") {
                let rest = text[at + "uProgram".len()..].trim_start();
                if rest.starts_with(',') || rest.starts_with(';') {
                    continue; // its declaration
                }
                let operand = rest.trim_start_matches(['=', '!', '<', '>']).trim_start();
                let known = crate::gpu_form::Program::ALL.iter().any(|p| {
                    operand.strip_prefix(p.glsl_constant()).is_some_and(|tail| !tail.starts_with('_'))
                });
                assert!(
                    known,
                    "{name}: uProgram compared with something other than a PROGRAM_ constant: {rest:.60}"
                );
                uses += 1;
            }
            assert!(name == &"shadow_frag" || uses >= 6, "{name}: {uses}");
        }
    }

    #[test]
    fn centre_textures_put_the_rbfs_one_after_the_other() {
        let rbf = |n: usize, v: f32| GpuRbf {
            dim: 3,
            centres: vec![v; 3 * n],
            lambda: vec![v; 3 * n],
            poly: vec![v; 12],
            metric: vec![1.0; 3],
            shift: vec![v; 3],
        };
        let (a, b) = (rbf(2, 1.0), rbf(3, 2.0));
        let t = centre_textures(&[&a, &b]).unwrap();
        assert_eq!(t["n"], json!([2, 3]));
        assert_eq!(t["start"], json!([0, 2]));
        let params: Vec<f32> = serde_json::from_value(t["params"].clone()).unwrap();
        assert_eq!(params.len(), 64);
        assert_eq!((params[11], params[12], params[20], params[25]), (1.0, 0.0, 1.0, 1.0));
        assert_eq!((params[32 + 11], params[32 + 25], params[32 + 28]), (2.0, 2.0, 0.0));
        assert!(centre_textures(&[]).is_none());
    }
}

//! S3, the synthetic multi-view scene (docs/multiview.md §6): a textured height-field plate with
//! a crater (a Gaussian pit ringed by a ridge, so walls cast shadows on the floor and the ridge
//! on the plate), seen by pinhole cameras around it, lit by point lights.
//!
//! - Mesh: `z = h(x, y)` over `[−1, 1]²`, `h = −0.45·exp(−(r/0.32)²) + 0.22·exp(−((r−0.62)/0.14)²)`,
//!   a `(cells+1)²` vertex grid, analytic vertex normals, UVs `((x+1)/2, (y+1)/2)`.
//! - Material ([`s3_model`]): Cook–Torrance, roughness linear in `u` as S2's, albedo textured in
//!   `(u, v)` (smooth stripes between 0.2 and 0.6, tinted per channel).
//! - Views `v00…`: cameras at elevation 50°, distance 4, looking at the origin, 36° field of
//!   view. The first `input_views` are input views, spread evenly in azimuth; the held-out views
//!   lie halfway between consecutive input views ([`s3_camera`]).
//! - Lights: point lights at distance 5, elevation 25–70°, azimuths from a seeded spiral;
//!   `input_lights` for the input views' input images, `test_lights` (different) for the test
//!   images of **every** view. So held-out views are only seen under held-out lights.

use crate::render::RenderSettings;
use crate::Reflectance;
use refshare_capture::multiview::{cast_view, MultiView};
use refshare_capture::{CaptureImage, ImageRole, Light, LightKind, Mesh, MeshBvh, Pinhole, SurfaceDomain};
use refshare_core::models::{s2_roughness, CookTorrance, SpatiallyVarying};
use refshare_core::{Error, Result, Vec3};
use std::path::PathBuf;

/// What to synthesize for S3.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct S3Spec {
    /// Image side of every view, pixels.
    pub size: usize,
    /// Views whose images under input lights are inputs.
    pub input_views: usize,
    /// Further views, held out (test images only).
    pub heldout_views: usize,
    /// Input lights (per input view).
    pub input_lights: usize,
    /// Test lights (per view).
    pub test_lights: usize,
    /// Grid cells per side of the mesh (2·cells² triangles).
    pub cells: usize,
    /// Seed of the light azimuths.
    pub seed: u64,
    /// The plate's relief and material (absent from S3's earlier specs: the crater).
    #[serde(default)]
    pub shape: S3Shape,
}

/// The relief and material of the multi-view plate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum S3Shape {
    /// S3: a crater (a Gaussian pit ringed by a ridge) under S2's roughness range (module docs).
    #[default]
    Crater,
    /// S4: a deep, steep-walled bowl, `h = −0.55·exp(−(r/0.45)⁴)`, under a glossier
    /// Cook–Torrance (roughness 0.08–0.18 in `u`, `ks` 0.6, striped `kd` 0.1–0.4): concave and
    /// glossy, its walls shadowing its floor.
    Bowl,
}

impl Default for S3Spec {
    fn default() -> Self {
        S3Spec {
            size: 96,
            input_views: 4,
            heldout_views: 2,
            input_lights: 8,
            test_lights: 4,
            cells: 96,
            seed: 0,
            shape: S3Shape::Crater,
        }
    }
}

/// Height of the plate of `shape` at `(x, y)` and its gradient.
fn height(shape: S3Shape, x: f64, y: f64) -> (f64, [f64; 2]) {
    match shape {
        S3Shape::Crater => crater(x, y),
        S3Shape::Bowl => bowl(x, y),
    }
}

/// S4's bowl (see [`S3Shape::Bowl`]) and its gradient.
fn bowl(x: f64, y: f64) -> (f64, [f64; 2]) {
    let (depth, w) = (0.55, 0.45);
    let r = (x * x + y * y).sqrt();
    let z = -depth * (-(r / w).powi(4)).exp();
    // dz/dr = −z · (−4 r³ / w⁴) … with z < 0: the wall rises outwards.
    let dr = z * (-4.0 * r.powi(3) / w.powi(4));
    let g = if r > 1e-12 { [dr * x / r, dr * y / r] } else { [0.0, 0.0] };
    (z, g)
}

/// S3's crater and its gradient.
fn crater(x: f64, y: f64) -> (f64, [f64; 2]) {
    let r = (x * x + y * y).sqrt();
    let (a, wa) = (-0.45, 0.32);
    let (b, rb, wb) = (0.22, 0.62, 0.14);
    let pit = a * (-(r / wa).powi(2)).exp();
    let ridge = b * (-((r - rb) / wb).powi(2)).exp();
    // dh/dr, then the chain rule through r (0 at the centre by symmetry).
    let dr = pit * (-2.0 * r / (wa * wa)) + ridge * (-2.0 * (r - rb) / (wb * wb));
    let g = if r > 1e-12 { [dr * x / r, dr * y / r] } else { [0.0, 0.0] };
    (pit + ridge, g)
}

/// S3's mesh with `cells × cells` quads (module docs).
pub fn s3_mesh(cells: usize, shape: S3Shape) -> Mesh {
    let n = cells.max(2);
    let (mut positions, mut normals, mut uvs) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (-1.0 + 2.0 * i as f64 / n as f64, -1.0 + 2.0 * j as f64 / n as f64);
            let (z, g) = height(shape, x, y);
            positions.push(Vec3::new(x, y, z));
            normals.push(Vec3::new(-g[0], -g[1], 1.0).normalize());
            uvs.push([(x + 1.0) / 2.0, (y + 1.0) / 2.0]);
        }
    }
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    Mesh { source: PathBuf::new(), positions, triangles, normals: Some(normals), uvs: Some(uvs) }
}

/// The plates' smooth diagonal stripes in `(u, v)`, from 0 to 1.
fn stripes(xy: [f64; 2]) -> f64 {
    0.5 + 0.5 * (std::f64::consts::TAU * 2.0 * (xy[0] + 0.5 * xy[1])).sin()
}

fn s3_map(xy: [f64; 2]) -> CookTorrance {
    let a = 0.2 + 0.4 * stripes(xy);
    CookTorrance {
        kd: [a, 0.85 * a + 0.05, 0.6 * a + 0.1],
        ks: [0.5; 3],
        roughness: s2_roughness(xy[0]),
        f0: 0.04,
    }
}

/// S4's glossier material ([`S3Shape::Bowl`]).
fn s4_map(xy: [f64; 2]) -> CookTorrance {
    let a = 0.1 + 0.3 * stripes(xy);
    CookTorrance {
        kd: [a, 0.8 * a + 0.05, 0.5 * a + 0.1],
        ks: [0.6; 3],
        roughness: 0.08 + 0.1 * xy[0],
        f0: 0.04,
    }
}

/// S4's ground-truth material, over the mesh's UVs.
pub fn s4_model() -> Box<dyn Reflectance> {
    Box::new(SpatiallyVarying::new(
        "s4-cook-torrance(m=0.08..0.18 in u, striped kd 0.1..0.4, ks=0.6, f0=0.04)",
        s4_map as fn(_) -> _,
    ))
}

/// S3's ground-truth material (module docs), over the mesh's UVs.
pub fn s3_model() -> Box<dyn Reflectance> {
    Box::new(SpatiallyVarying::new(
        "s3-cook-torrance(m=0.40..0.08 in u, striped kd 0.2..0.6, ks=0.5, f0=0.04)",
        s3_map as fn(_) -> _,
    ))
}

/// The camera of view `k` (module docs): input views `k < inputs` spread evenly in azimuth,
/// held-out view `inputs + j` halfway between input views `j` and `j + 1`.
pub fn s3_camera(k: usize, inputs: usize, size: usize) -> Result<Pinhole> {
    let step = std::f64::consts::TAU / inputs.max(1) as f64;
    let slot = if k < inputs { k as f64 } else { (k - inputs) as f64 + 0.5 };
    let azimuth = step * (slot + 0.125);
    let elevation = 50f64.to_radians();
    let eye =
        Vec3::new(azimuth.cos() * elevation.cos(), azimuth.sin() * elevation.cos(), elevation.sin()) * 4.0;
    Pinhole::look_at(eye, Vec3::new(0.0, 0.0, -0.05), Vec3::Z, 36.0, size, size)
}

/// `n` point lights at distance 5, elevations 25–70°, azimuths on a golden-angle spiral turned by
/// `phase` (a seeded offset, so input and test lights differ).
fn s3_lights(n: usize, phase: f64) -> Vec<Light> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let t = (i as f64 + 0.5) / n as f64;
            let elevation = (25.0 + 45.0 * t).to_radians();
            let azimuth = phase + golden * i as f64;
            let d =
                Vec3::new(azimuth.cos() * elevation.cos(), azimuth.sin() * elevation.cos(), elevation.sin());
            Light { kind: LightKind::Point { position: d * 5.0 }, intensity: [25.0; 3] }
        })
        .collect()
}

/// Synthesize S3: the multi-view capture (images rendered with the ground truth and mesh cast
/// shadows) and the ground-truth model. Image names are `<view>/input-NN.exr`, `<view>/test-NN.exr`.
pub fn synthesize_s3(spec: &S3Spec) -> Result<(MultiView, Box<dyn Reflectance>)> {
    if spec.size == 0 || spec.size > 4096 {
        return Err(Error::invalid("size", format!("{} is not in 1..=4096", spec.size)));
    }
    if spec.input_views == 0 || spec.input_lights == 0 {
        return Err(Error::invalid("views", "S3 needs at least one input view and one input light"));
    }
    let mesh = s3_mesh(spec.cells, spec.shape);
    let bvh = MeshBvh::new(&mesh);
    let model = match spec.shape {
        S3Shape::Crater => s3_model(),
        S3Shape::Bowl => s4_model(),
    };
    let mut rng = refshare_rbf::SplitMix64::new(spec.seed ^ 0x53_33);
    let phase = |rng: &mut refshare_rbf::SplitMix64| {
        (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU
    };
    let inputs = s3_lights(spec.input_lights, phase(&mut rng));
    let tests = s3_lights(spec.test_lights, phase(&mut rng) + 0.5);
    let n = spec.input_views + spec.heldout_views;
    let mut mv = MultiView {
        source: PathBuf::from("<synthetic s3>"),
        mesh: mesh.clone(),
        bvh,
        domain: SurfaceDomain::Uv,
        views: Vec::with_capacity(n),
        provenance: serde_json::Value::Null,
    };
    for k in 0..n {
        let name = format!("v{k:02}");
        let camera = s3_camera(k, spec.input_views, spec.size)?;
        let mut view =
            cast_view(&mv.mesh, &mv.bvh, &name, &camera, (spec.size, spec.size), mv.domain, &mv.source)?;
        let mut sets = vec![(ImageRole::Test, "test", &tests)];
        if k < spec.input_views {
            sets.insert(0, (ImageRole::Input, "input", &inputs));
        }
        for (role, prefix, lights) in sets {
            for (i, light) in lights.iter().enumerate() {
                let shadows = crate::mesh_views::MeshShadows::new(&mv.bvh, &view.capture.geometry, light);
                let c = &view.capture;
                let pixels = crate::render::render_with(
                    model.as_ref(),
                    &c.camera,
                    &c.geometry,
                    light,
                    &RenderSettings::default(),
                    Some(&shadows),
                    None,
                );
                view.capture.images.push(CaptureImage {
                    name: format!("{name}/{prefix}-{i:02}.exr"),
                    path: PathBuf::new(),
                    role,
                    light: *light,
                    pixels,
                    saturation: None,
                    cross_polarized: None,
                });
            }
        }
        mv.views.push(view);
    }
    mv.provenance = serde_json::json!({
        "generator": format!("refshare {}", env!("CARGO_PKG_VERSION")),
        "spec": { "scene": { "id": "s3" }, "s3": spec },
        "model": model.name(),
    });
    Ok((mv, model))
}

//! Small hand-made captures for the sharing tests: a sphere or hemisphere seen orthographically
//! from +z, rendered here with a plain per-pixel loop so the tests depend only on the sample and
//! model code they check.

#![allow(dead_code)]

use refshare::capture::{Camera, Capture, CaptureImage, Geometry, ImageRole, Light};
use refshare::core::{Reflectance, ShadingPoint, Vec3};

/// Geometry of a unit sphere (or its upper hemisphere, the same from +z) filling `size × size`.
pub fn sphere_geometry(size: usize) -> Geometry {
    let mut g = Geometry {
        width: size,
        height: size,
        mask: vec![false; size * size],
        normal: vec![[0.0, 0.0, 1.0]; size * size],
        position: vec![[0.0; 3]; size * size],
        surface: Geometry::image_plane_surface(size, size),
    };
    for r in 0..size {
        for c in 0..size {
            let x = (c as f64 + 0.5) / size as f64 * 2.0 - 1.0;
            let y = 1.0 - (r as f64 + 0.5) / size as f64 * 2.0;
            let rr = x * x + y * y;
            if rr < 1.0 {
                let i = r * size + c;
                let n = Vec3::new(x, y, (1.0 - rr).sqrt()).normalize();
                g.mask[i] = true;
                g.normal[i] = n.to_f32();
                g.position[i] = n.to_f32();
            }
        }
    }
    g
}

/// `count` directional lights spread over the directions of elevation ≥ `min_elev_deg`
/// (a Fibonacci spiral, offset by `phase` so that two sets do not coincide).
pub fn spiral_lights(count: usize, min_elev_deg: f64, phase: f64) -> Vec<Vec3> {
    let zmin = min_elev_deg.to_radians().sin();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            let t = (i as f64 + 0.5 + phase) / (count as f64 + phase + 0.5);
            let z = zmin + (1.0 - zmin) * t;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64 + phase * 2.0;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// Render one image of `model` under a directional light of RGB intensity `intensity`.
pub fn render(model: &dyn Reflectance, g: &Geometry, l: Vec3, intensity: [f32; 3]) -> Vec<[f32; 3]> {
    let mut out = vec![[0.0f32; 3]; g.len()];
    for (i, px) in out.iter_mut().enumerate() {
        if !g.mask[i] {
            continue;
        }
        let n = Vec3::from_f32(g.normal[i]);
        let cos = n.dot(l);
        if cos <= 0.0 {
            continue;
        }
        let s = g.surface[i];
        let f = model.eval(&ShadingPoint { xy: [s[0] as f64, s[1] as f64], n, l, v: Vec3::Z });
        *px = std::array::from_fn(|k| (intensity[k] as f64 * f[k] as f64 * cos) as f32);
    }
    out
}

/// A capture of `model` on a `size`² sphere: `inputs` input lights then `tests` test lights.
pub fn capture(model: &dyn Reflectance, size: usize, inputs: usize, tests: usize) -> Capture {
    let g = sphere_geometry(size);
    let mut images = Vec::new();
    for (role, lights) in [
        (ImageRole::Input, spiral_lights(inputs, 20.0, 0.0)),
        (ImageRole::Test, spiral_lights(tests, 20.0, 0.37)),
    ] {
        for (j, l) in lights.into_iter().enumerate() {
            let intensity = [1.0, 1.0, 1.0];
            images.push(CaptureImage {
                name: format!("{role:?}-{j:02}.exr").to_lowercase(),
                path: Default::default(),
                role,
                light: Light::directional(l, intensity),
                pixels: render(model, &g, l, intensity),
                saturation: None,
                cross_polarized: None,
            });
        }
    }
    Capture {
        source: "in-memory-sphere".into(),
        camera: Camera::CANONICAL,
        geometry: g,
        images,
        notes: Vec::new(),
    }
}

/// Relative RMS radiance error of `model` against the listed images (docs/method.md §4).
pub fn relative_rms(model: &dyn Reflectance, cap: &Capture, images: &[usize]) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for &i in images {
        let im = &cap.images[i];
        let l = match im.light.kind {
            refshare::capture::LightKind::Directional { direction } => direction,
            _ => unreachable!("test captures are directional"),
        };
        let pred = render(model, &cap.geometry, l, im.light.intensity);
        for (p, t) in pred.iter().zip(&im.pixels) {
            for k in 0..3 {
                num += ((p[k] - t[k]) as f64).powi(2);
                den += (t[k] as f64).powi(2);
            }
        }
    }
    (num / den).sqrt()
}

/// Lambertian with an albedo map given by a function of surface coordinates.
pub struct TexturedLambertian<F: Fn([f64; 2]) -> [f64; 3] + Send + Sync>(pub F);

impl<F: Fn([f64; 2]) -> [f64; 3] + Send + Sync> Reflectance for TexturedLambertian<F> {
    fn name(&self) -> String {
        "textured-lambertian".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out) {
            let a = (self.0)(q.xy);
            let ok = q.n.dot(q.l) > 0.0 && q.n.dot(q.v) > 0.0;
            *o = if ok { a.map(|x| (x / std::f64::consts::PI) as f32) } else { [0.0; 3] };
        }
    }
}

/// Lambertian base plus a normalized Blinn–Phong lobe whose exponent grows from left to right
/// (a stand-in for S2: the highlight sharpens with x). Exactly reciprocal.
pub struct VaryingGloss {
    /// Diffuse albedo.
    pub kd: f64,
    /// Specular scale.
    pub ks: f64,
    /// Exponent at x = 0 and x = 1.
    pub exponent: [f64; 2],
}

impl Reflectance for VaryingGloss {
    fn name(&self) -> String {
        "varying-gloss".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out) {
            if q.n.dot(q.l) <= 0.0 || q.n.dot(q.v) <= 0.0 {
                *o = [0.0; 3];
                continue;
            }
            let e = self.exponent[0] + (self.exponent[1] - self.exponent[0]) * q.xy[0].clamp(0.0, 1.0);
            let h = (q.l + q.v).normalize();
            let spec = self.ks * (e + 2.0) / (2.0 * std::f64::consts::PI) * q.n.dot(h).max(0.0).powf(e);
            let f = self.kd / std::f64::consts::PI + spec;
            *o = [f as f32; 3];
        }
    }
}

/// `n` scattered shading points (positions, normals and lights) for comparing two models.
pub fn queries(n: usize) -> Vec<ShadingPoint> {
    let ls = spiral_lights(n, 10.0, 0.3);
    let ns = spiral_lights(n, 40.0, 0.6);
    (0..n)
        .map(|i| ShadingPoint {
            xy: [(i as f64 * 0.31) % 1.0, (i as f64 * 0.71) % 1.0],
            n: ns[i],
            l: ls[(i * 5) % n],
            v: Vec3::Z,
        })
        .collect()
}

/// Save `model`, load it back, and check that both evaluate identically, finite and non-negative.
pub fn assert_round_trip(model: &dyn refshare::registry::SavedModel, tag: &str) {
    let dir = std::env::temp_dir().join(format!("refshare-sharing-models-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("m.rsm");
    refshare::registry::save_model(model, &refshare::model_file::Provenance::default(), &path).unwrap();
    let loaded = refshare::registry::load_model(&path).unwrap();
    assert_eq!(loaded.kind(), model.kind());
    let q = queries(199);
    let (mut a, mut b) = (vec![[0.0f32; 3]; q.len()], vec![[0.0f32; 3]; q.len()]);
    model.eval_batch(&q, &mut a);
    loaded.eval_batch(&q, &mut b);
    assert_eq!(a, b, "{tag}: the loaded model evaluates differently");
    assert!(a.iter().flatten().all(|x| x.is_finite() && *x >= 0.0), "{tag}: NaN or negative");
    std::fs::remove_dir_all(&dir).ok();
}

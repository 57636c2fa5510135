//! The renderer against closed forms, and the synthetic scenes against PROTOCOL.md.

// Pixel loops index several parallel planes (mask, normal, image) by the same pixel index.
#![allow(clippy::needless_range_loop)]

use refshare::capture::{Camera, Geometry, Light, LightKind};
use refshare::core::Vec3;
use refshare::render::{render, render_many, render_with, RenderSettings};
use refshare::synth::{hemisphere_geometry, sphere_geometry};
use refshare::{Reflectance, ShadingPoint};
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A model given by a per-query closure, counting its `eval_batch` calls.
struct FnModel<F> {
    f: F,
    batches: AtomicUsize,
}

impl<F: Fn(&ShadingPoint) -> [f32; 3] + Send + Sync> FnModel<F> {
    fn new(f: F) -> Self {
        FnModel { f, batches: AtomicUsize::new(0) }
    }
}

impl<F: Fn(&ShadingPoint) -> [f32; 3] + Send + Sync> Reflectance for FnModel<F> {
    fn name(&self) -> String {
        "test-closure".into()
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        self.batches.fetch_add(1, Ordering::Relaxed);
        for (o, q) in out.iter_mut().zip(queries) {
            *o = (self.f)(q);
        }
    }
}

const ALBEDO: [f64; 3] = [0.8, 0.5, 0.2];

fn lambertian() -> FnModel<impl Fn(&ShadingPoint) -> [f32; 3] + Send + Sync> {
    FnModel::new(|_: &ShadingPoint| ALBEDO.map(|a| (a / PI) as f32))
}

/// A glossy, spatially varying test model: depends on every field of the query.
fn glossy() -> FnModel<impl Fn(&ShadingPoint) -> [f32; 3] + Send + Sync> {
    FnModel::new(|q: &ShadingPoint| {
        let h = (q.l + q.v).normalize();
        let lobe = q.n.dot(h).max(0.0).powf(10.0 + 40.0 * q.xy[0]);
        [(0.1 + lobe) as f32, (0.2 * q.xy[1] + lobe) as f32, 0.05]
    })
}

fn direction(theta_deg: f64, phi_deg: f64) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

#[test]
fn lambertian_sphere_renders_the_closed_form() {
    let g = sphere_geometry(40).unwrap();
    let model = lambertian();
    for l in [direction(0.0, 0.0), direction(50.0, 30.0), direction(100.0, -70.0)] {
        let light = Light::directional(l, [2.0, 1.0, 0.5]);
        let image = render(&model, &Camera::CANONICAL, &g, &light, None);
        for i in 0..g.len() {
            let cos = Vec3::from_f32(g.normal[i]).dot(l).max(0.0);
            for k in 0..3 {
                let expected = if g.mask[i] { light.intensity[k] as f64 * ALBEDO[k] / PI * cos } else { 0.0 };
                assert!((image[i][k] as f64 - expected).abs() <= 1e-6 * (1.0 + expected), "pixel {i}");
            }
        }
    }
}

#[test]
fn point_light_falls_off_as_inverse_square_distance() {
    // One pixel: a surface point at the origin facing +z; the light straight above at distance d.
    let g = Geometry {
        width: 1,
        height: 1,
        mask: vec![true],
        normal: vec![[0.0, 0.0, 1.0]],
        position: vec![[0.0, 0.0, 0.0]],
        surface: vec![[0.5, 0.5]],
    };
    let model = lambertian();
    let at = |d: f64| {
        let light =
            Light { kind: LightKind::Point { position: Vec3::new(0.0, 0.0, d) }, intensity: [1.0; 3] };
        render(&model, &Camera::CANONICAL, &g, &light, None)[0][0] as f64
    };
    let i1 = at(1.0);
    assert!((i1 - ALBEDO[0] / PI).abs() < 1e-6);
    for d in [0.5, 2.0, 3.0, 10.0] {
        assert!((at(d) * d * d - i1).abs() < 1e-5 * i1, "distance {d}");
    }
    // Off-axis on the sphere: cos θi and 1/d² both from the true position.
    let g = sphere_geometry(24).unwrap();
    let position = Vec3::new(1.0, 2.0, 3.0);
    let light = Light { kind: LightKind::Point { position }, intensity: [1.0; 3] };
    let image = render(&model, &Camera::CANONICAL, &g, &light, None);
    for i in (0..g.len()).filter(|&i| g.mask[i]) {
        let p = Vec3::from_f32(g.position[i]);
        let to_light = position - p;
        let d2 = to_light.dot(to_light);
        let cos = Vec3::from_f32(g.normal[i]).dot(to_light.normalize()).max(0.0);
        let expected = ALBEDO[1] / PI * cos / d2;
        assert!((image[i][1] as f64 - expected).abs() < 1e-6, "pixel {i}");
    }
}

#[test]
fn tiles_of_any_size_give_the_per_pixel_result() {
    let g = hemisphere_geometry(50).unwrap();
    let camera = Camera::CANONICAL;
    let light = Light::directional(direction(35.0, 120.0), [1.0, 0.7, 0.3]);
    let model = glossy();
    // Plain reference: one query at a time through `eval`.
    let mut reference = vec![[0.0f32; 3]; g.len()];
    for i in (0..g.len()).filter(|&i| g.mask[i]) {
        let n = Vec3::from_f32(g.normal[i]).normalize();
        let l = match light.kind {
            LightKind::Directional { direction } => direction,
            LightKind::Point { .. } => unreachable!(),
        };
        let cos = n.dot(l);
        if cos <= 0.0 {
            continue;
        }
        let xy = g.surface[i];
        let q = ShadingPoint { xy: [xy[0] as f64, xy[1] as f64], n, l, v: Vec3::Z };
        let f = model.eval(&q);
        reference[i] = [0, 1, 2].map(|k| light.intensity[k] * cos as f32 * f[k]);
    }
    for tile in [1, 7, 333, 4096, 1 << 20] {
        let batches_before = model.batches.load(Ordering::Relaxed);
        let settings = RenderSettings { tile, ..RenderSettings::default() };
        let image = render_with(&model, &camera, &g, &light, &settings, None);
        let batches = model.batches.load(Ordering::Relaxed) - batches_before;
        assert!(batches <= g.len().div_ceil(tile), "tile {tile}: {batches} eval_batch calls");
        for i in 0..g.len() {
            for k in 0..3 {
                assert!((image[i][k] - reference[i][k]).abs() <= 1e-6 * reference[i][k].abs().max(1.0));
            }
        }
    }
}

#[test]
fn unmasked_and_shadowed_pixels_are_black_and_lit_ones_are_not() {
    let g = sphere_geometry(30).unwrap();
    let l = direction(60.0, 0.0);
    let image = render(&glossy(), &Camera::CANONICAL, &g, &Light::directional(l, [1.0; 3]), None);
    let (mut lit, mut dark) = (0, 0);
    for i in 0..g.len() {
        let cos = Vec3::from_f32(g.normal[i]).dot(l);
        if !g.mask[i] || cos <= 0.0 {
            assert_eq!(image[i], [0.0; 3], "pixel {i}");
            dark += 1;
        } else {
            assert!(image[i].iter().all(|&c| c > 0.0), "pixel {i}");
            lit += 1;
        }
    }
    assert!(lit > 100 && dark > 100);
}

#[test]
fn negative_brdf_values_are_clamped_unless_asked_not_to() {
    let g = sphere_geometry(10).unwrap();
    let model = FnModel::new(|q: &ShadingPoint| [-0.5, q.xy[0] as f32 - 0.5, 0.25]);
    let light = Light::directional(Vec3::Z, [1.0; 3]);
    let clamped = render(&model, &Camera::CANONICAL, &g, &light, None);
    let raw = RenderSettings { clamp_negative: false, ..RenderSettings::default() };
    let unclamped = render_with(&model, &Camera::CANONICAL, &g, &light, &raw, None);
    for i in (0..g.len()).filter(|&i| g.mask[i]) {
        assert_eq!(clamped[i][0], 0.0);
        assert!(clamped[i][1] >= 0.0 && clamped[i][2] > 0.0);
        assert!(unclamped[i][0] < 0.0);
        assert_eq!(clamped[i][2], unclamped[i][2]);
    }
}

#[test]
fn render_many_is_render_per_light_and_progress_reaches_the_total() {
    let g = sphere_geometry(20).unwrap();
    let model = glossy();
    let lights: Vec<Light> = [(10.0, 0.0), (40.0, 90.0), (70.0, 200.0)]
        .map(|(t, p)| Light::directional(direction(t, p), [1.0; 3]))
        .into();
    let many = render_many(&model, &Camera::CANONICAL, &g, &lights);
    assert_eq!(many.len(), 3);
    for (image, light) in many.iter().zip(&lights) {
        assert_eq!(image, &render(&model, &Camera::CANONICAL, &g, light, None));
    }
    let last = AtomicUsize::new(0);
    let progress = |done: usize, total: usize| {
        assert_eq!(total, g.len());
        last.fetch_max(done, Ordering::Relaxed);
    };
    let settings = RenderSettings { tile: 50, ..RenderSettings::default() };
    render_with(&model, &Camera::CANONICAL, &g, &lights[0], &settings, Some(&progress));
    assert_eq!(last.load(Ordering::Relaxed), g.len());
}

//! The renderer against closed forms, and the synthetic scenes against docs/protocol.md.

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
        let image = render_with(&model, &camera, &g, &light, &settings, None, None);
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
    let unclamped = render_with(&model, &Camera::CANONICAL, &g, &light, &raw, None, None);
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
    render_with(&model, &Camera::CANONICAL, &g, &lights[0], &settings, None, Some(&progress));
    assert_eq!(last.load(Ordering::Relaxed), g.len());
}

// ---------------------------------------------------------------- synthetic scenes

use refshare::capture::{manifest, ImageRole};
use refshare::samples::{extract, SampleOptions};
use refshare::synth::{s2_model, s2_novel_views, synthesize, Scene, SynthSpec};

fn light_direction(light: &Light) -> Vec3 {
    match light.kind {
        LightKind::Directional { direction } => direction,
        LightKind::Point { .. } => panic!("synthetic lights are directional"),
    }
}

/// The brightest masked pixel of `image` and its index.
fn peak(image: &[[f32; 3]], mask: &[bool]) -> (usize, f32) {
    image
        .iter()
        .zip(mask)
        .enumerate()
        .filter(|(_, (_, &m))| m)
        .map(|(i, (p, _))| (i, p[1]))
        .fold((0, f32::MIN), |best, x| if x.1 > best.1 { x } else { best })
}

#[test]
fn s2_highlight_is_sharper_and_brighter_on_the_right() {
    let g = hemisphere_geometry(64).unwrap();
    let model = s2_model();
    let tilt = 40f64.to_radians();
    let right = Light::directional(Vec3::new(tilt.sin(), 0.0, tilt.cos()), [1.0; 3]);
    let left = Light::directional(Vec3::new(-tilt.sin(), 0.0, tilt.cos()), [1.0; 3]);
    let on_right = render(model.as_ref(), &Camera::CANONICAL, &g, &right, None);
    let on_left = render(model.as_ref(), &Camera::CANONICAL, &g, &left, None);
    let (i_right, peak_right) = peak(&on_right, &g.mask);
    let (i_left, peak_left) = peak(&on_left, &g.mask);
    // The peaks sit near the mirror normal h = normalize(l + v), i.e. at x ≈ ±sin 20°.
    let h = (light_direction(&right) + Vec3::Z).normalize();
    assert!((Vec3::from_f32(g.normal[i_right]) - h).length() < 0.1);
    let h_left = (light_direction(&left) + Vec3::Z).normalize();
    assert!((Vec3::from_f32(g.normal[i_left]) - h_left).length() < 0.15);
    // The mirrored configurations differ only by roughness (m ≈ 0.19 right, 0.29 left): the
    // specular excess over S2's Lambertian base (albedo 0.4) is higher where m is smaller, by
    // about (0.29/0.19)² ≈ 2.5 for Beckmann's peak 1/(π m²).
    let excess = |image: &[[f32; 3]], i: usize, light: &Light| {
        let cos = Vec3::from_f32(g.normal[i]).dot(light_direction(light));
        image[i][1] as f64 - 0.4 / PI * cos
    };
    let (excess_right, excess_left) = (excess(&on_right, i_right, &right), excess(&on_left, i_left, &left));
    assert!(peak_right > peak_left);
    assert!(
        excess_left > 0.0 && excess_right > 1.8 * excess_left,
        "right {excess_right} vs left {excess_left}"
    );
    // Over the default S2 capture, the right half holds the brightest highlights.
    let (capture, _) = synthesize(&SynthSpec { size: 48, ..SynthSpec::s2() }).unwrap();
    let half_max = |right_half: bool| {
        let w = capture.width();
        capture
            .images
            .iter()
            .flat_map(|im| im.pixels.iter().enumerate().filter(move |(i, _)| (i % w >= w / 2) == right_half))
            .map(|(_, p)| p[1])
            .fold(0.0f32, f32::max)
    };
    assert!(half_max(true) > half_max(false), "right {} left {}", half_max(true), half_max(false));
}

#[test]
fn s1_lambertian_sphere_matches_the_closed_form() {
    let spec = SynthSpec {
        scene: Scene::S1 { material: "lambertian".into() },
        size: 32,
        input_lights: 4,
        test_lights: 5,
        seed: 0,
    };
    let (capture, model) = synthesize(&spec).unwrap();
    assert!(model.name().to_lowercase().contains("lambert"), "{}", model.name());
    assert_eq!((capture.width(), capture.height()), (32, 32));
    assert_eq!(capture.with_role(ImageRole::Input).len(), 4);
    assert_eq!(capture.with_role(ImageRole::Test).len(), 5);
    assert_eq!(capture.images[0].name, "input-00.exr");
    assert_eq!(capture.images[4].name, "test-00.exr");
    let g = &capture.geometry;
    for im in &capture.images {
        let l = light_direction(&im.light);
        assert_eq!(im.light.intensity, [1.0; 3], "irradiance 1");
        for i in 0..g.len() {
            let expected =
                if g.mask[i] { 0.8 / PI * Vec3::from_f32(g.normal[i]).dot(l).max(0.0) } else { 0.0 };
            for k in 0..3 {
                assert!((im.pixels[i][k] as f64 - expected).abs() < 1e-6, "{} pixel {i}", im.name);
            }
        }
    }
}

#[test]
fn input_and_test_lights_are_disjoint_and_s2_lights_are_above_20_degrees() {
    let z_min = 20f64.to_radians().sin();
    for spec in [
        SynthSpec { size: 8, ..SynthSpec::s2() },
        SynthSpec { size: 8, input_lights: 5, test_lights: 40, seed: 11, ..SynthSpec::s2() },
        SynthSpec { size: 8, ..SynthSpec::s1("lambertian") },
        SynthSpec { size: 8, input_lights: 12, ..SynthSpec::s1("lambertian") },
    ] {
        let (capture, _) = synthesize(&spec).unwrap();
        let inputs = capture.with_role(ImageRole::Input);
        let tests = capture.with_role(ImageRole::Test);
        assert_eq!((inputs.len(), tests.len()), (spec.input_lights, spec.test_lights));
        for &i in &inputs {
            for &t in &tests {
                let (a, b) =
                    (light_direction(&capture.images[i].light), light_direction(&capture.images[t].light));
                assert!(a.dot(b) < 1.0 - 1e-9, "{spec:?}: input {i} and test {t} share a light");
            }
        }
        if spec.scene == Scene::S2 {
            for im in &capture.images {
                assert!(light_direction(&im.light).z >= z_min, "{}: elevation below 20°", im.name);
            }
        }
    }
}

#[test]
fn synthesize_write_read_gives_identical_pixels() {
    let dir = std::env::temp_dir().join(format!("refshare-render-synth-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let spec = SynthSpec { size: 24, input_lights: 3, test_lights: 4, seed: 5, ..SynthSpec::s2() };
    let (capture, model) = synthesize(&spec).unwrap();
    manifest::write(&capture, &dir, refshare::synth::provenance(&spec, model.as_ref())).unwrap();
    let back = refshare::capture::load_capture(&dir).unwrap();
    assert_eq!(back.camera, capture.camera);
    assert_eq!(back.geometry, capture.geometry);
    assert_eq!(back.images.len(), capture.images.len());
    for (a, b) in capture.images.iter().zip(&back.images) {
        assert_eq!((&a.name, a.role, a.light), (&b.name, b.role, b.light));
        assert!(a.pixels == b.pixels, "{}: pixels changed in the round trip", a.name);
    }
    // The same samples, and each is the ground-truth BRDF: extraction undoes rendering.
    let opts = SampleOptions::default();
    let inputs = capture.with_role(ImageRole::Input);
    let (before, after) =
        (extract(&capture, &inputs, &opts).unwrap(), extract(&back, &inputs, &opts).unwrap());
    assert_eq!((&before.uvw, &before.value, &before.xy), (&after.uvw, &after.value, &after.xy));
    assert!(before.len() > 500);
    for k in 0..before.len() {
        let xy = before.xy[k].map(|c| c as f64);
        let q = ShadingPoint { xy, n: before.normal[k], l: before.light[k], v: before.view[k] };
        let truth = model.eval(&q);
        for c in 0..3 {
            let (got, want) = (before.value[k][c], truth[c]);
            assert!((got - want).abs() <= 1e-5 * want.abs().max(1e-2), "sample {k}: {got} vs {want}");
        }
    }
    let provenance = manifest::read_provenance(&dir).unwrap();
    assert_eq!(provenance["spec"]["seed"], 5);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn s1_metallic_blue_renders_finite_non_negative_images() {
    let (capture, model) =
        synthesize(&SynthSpec { size: 20, test_lights: 3, ..SynthSpec::s1("blue-metallic-paint") }).unwrap();
    assert!(model.name().contains("blue-metallic-paint"), "{}", model.name());
    let first = &capture.images[0]; // light = view: the whole disk is lit
    let lit = first.pixels.iter().zip(&capture.geometry.mask).filter(|(p, &m)| m && p[2] > 0.0).count();
    assert_eq!(lit, capture.geometry.mask_count());
    for im in &capture.images {
        assert!(im.pixels.iter().flatten().all(|c| c.is_finite() && *c >= 0.0), "{}", im.name);
        let blue: f32 = im.pixels.iter().map(|p| p[2]).sum();
        let red: f32 = im.pixels.iter().map(|p| p[0]).sum();
        assert!(blue > red, "{}: metallic blue is blue", im.name);
    }
}

#[test]
fn bad_specs_are_errors_that_name_the_setting() {
    let message = |spec: SynthSpec| match synthesize(&spec) {
        Ok(_) => panic!("{spec:?} was accepted"),
        Err(e) => e.to_string(),
    };
    let err = message(SynthSpec { size: 0, ..SynthSpec::s2() });
    assert!(err.starts_with("size: "), "{err}");
    let err = message(SynthSpec { input_lights: 0, test_lights: 0, ..SynthSpec::s2() });
    assert!(err.starts_with("lights: "), "{err}");
    let err = message(SynthSpec::s1("unobtainium"));
    assert!(err.contains("unobtainium") && err.contains("lambertian"), "{err}");
}

#[test]
fn s2_novel_views_match_the_canonical_view_and_keep_its_symmetry() {
    let light = Light::directional(Vec3::new(0.3, 0.0, 0.954).normalize(), [1.0; 3]);
    let views = s2_novel_views(32, &light, &[0.0, 20.0, -40.0]).unwrap();
    assert_eq!(views.len(), 3);
    let canonical =
        render(s2_model().as_ref(), &Camera::CANONICAL, &hemisphere_geometry(32).unwrap(), &light, None);
    assert_eq!(views[0].pixels, canonical, "0° is the canonical view");
    for view in &views[1..] {
        assert!(view.pixels != canonical);
        // S2 and the light are symmetric under y → −y, and so is a camera rotated about y.
        for row in 0..32 {
            for col in 0..32 {
                let (a, b) = (view.pixels[row * 32 + col], view.pixels[(31 - row) * 32 + col]);
                for k in 0..3 {
                    assert!((a[k] - b[k]).abs() <= 1e-5 * a[k].abs().max(1.0), "{}°", view.angle_deg);
                }
            }
        }
    }
    assert!(s2_novel_views(8, &light, &[95.0]).is_err(), "the base is not modelled");
}

/// Many lights in one pass (`render_lights`, pixel by pixel, which sends the spatial RBF down its
/// grouped path) give each light's own render bit for bit, with and without cast shadows.
#[test]
fn lights_rendered_together_equal_each_rendered_alone_bitwise() {
    use refshare::registry::{self, FitSettings, ModelKind};
    use refshare::render::render_lights;
    use refshare::synth::{synthesize, Scene, SynthSpec};
    let spec = SynthSpec { scene: Scene::S2, size: 32, input_lights: 8, test_lights: 1, seed: 0 };
    let (capture, _) = synthesize(&spec).unwrap();
    let inputs = capture.with_role(refshare::capture::ImageRole::Input);
    let settings = FitSettings::new(ModelKind::from_name("spatial").unwrap()).with("centres", 80);
    let (fitted, _) = registry::fit(&capture, &inputs, &settings, &mut |_| {}).unwrap();
    let model = registry::model_from_file(&fitted.to_file()).unwrap();
    let mut lights: Vec<Light> = (0..20)
        .map(|k| {
            Light::directional(
                direction(20.0 + 2.0 * k as f64, 18.0 * k as f64),
                [1.0, 0.5 + k as f32 / 40.0, 2.0],
            )
        })
        .collect();
    lights.push(Light { kind: LightKind::Point { position: Vec3::new(0.3, 0.2, 2.0) }, intensity: [3.0; 3] });
    let heights = refshare::shadows::HeightField::from_geometry(&capture.geometry, &capture.camera).unwrap();
    for shadows in [None, Some(&heights as &dyn refshare::shadows::Occluder)] {
        let rs = RenderSettings::default();
        let together =
            render_lights(model.as_ref(), &capture.camera, &capture.geometry, &lights, &rs, shadows, None);
        assert_eq!(together.len(), lights.len());
        for (light, image) in lights.iter().zip(&together) {
            let alone =
                render_with(model.as_ref(), &capture.camera, &capture.geometry, light, &rs, shadows, None);
            let differ =
                alone.iter().zip(image).filter(|(a, b)| a.map(f32::to_bits) != b.map(f32::to_bits)).count();
            assert_eq!(differ, 0, "{light:?}: {differ} pixels differ");
            assert!(alone.iter().any(|p| p[0] > 0.0), "a light that lights nothing tests nothing");
        }
    }
    let many = render_many(model.as_ref(), &capture.camera, &capture.geometry, &lights);
    let again = render_lights(
        model.as_ref(),
        &capture.camera,
        &capture.geometry,
        &lights,
        &RenderSettings::default(),
        None,
        None,
    );
    assert!(many == again);
}

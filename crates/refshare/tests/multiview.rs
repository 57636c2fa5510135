//! Multi-view captures end to end in the library: S3 synthesized, written and read back as a
//! version-2 capture, a fit from 2 views predicting a third view under held-out lights, mesh cast
//! shadows excluded from the samples and predicted in renders; environment maps on meshes (a
//! pit's view factor, a near-delta map against its directional light, shadows included; a view's
//! SH transfer against its converged sampled render).

use refshare::capture::envmap::EnvMap;
use refshare::capture::multiview;
use refshare::capture::{Light, Mesh, MeshBvh, MultiView, Pinhole, SurfaceDomain};
use refshare::core::Vec3;
use refshare::fitting::{FitSettings, ModelKind};
use refshare::multiview as mvfit;
use refshare::render_env::{render_env, EnvSettings};
use refshare::synth::s3::{synthesize_s3, S3Shape, S3Spec};
use refshare::synth::{sky_map, SkySpec};
use refshare::transfer::{relight, Transfer, TransferSettings};
use std::f64::consts::PI;

fn small() -> S3Spec {
    S3Spec {
        size: 48,
        input_views: 2,
        heldout_views: 1,
        input_lights: 12,
        test_lights: 3,
        cells: 48,
        seed: 1,
        ..S3Spec::default()
    }
}

#[test]
fn a_fit_from_two_views_predicts_a_third_better_than_per_texel_lambertian() {
    let (mv, truth) = synthesize_s3(&small()).unwrap();
    let inputs: Vec<(usize, usize)> = mv
        .all_images()
        .into_iter()
        .filter(|&(v, i)| mv.views[v].capture.images[i].role == refshare::capture::ImageRole::Input)
        .collect();
    assert!(inputs.iter().all(|&(v, _)| v < 2));
    let heldout: Vec<(usize, usize)> = (0..mv.views[2].capture.images.len()).map(|i| (2, i)).collect();
    // The ground truth predicts itself exactly, cast shadows included (an independent check of
    // the shadow rays: the same rays made the images).
    let exact = mvfit::evaluate(truth.as_ref(), &mv, &heldout).unwrap();
    assert!(exact.relative_rms < 1e-6, "{}", exact.relative_rms);

    let fit = |kind, params: &[(&str, serde_json::Value)]| {
        let mut s = FitSettings::new(kind);
        for (k, v) in params {
            s = s.with(k, v.clone());
        }
        let (model, report) = mvfit::fit(&mv, &inputs, &s, &mut |_| {}).unwrap();
        assert!(report.samples.cast_shadowed > 0, "the crater shadows some input pixels: {}", report.samples);
        mvfit::evaluate(model.as_ref(), &mv, &heldout).unwrap().relative_rms
    };
    // The albedo kind: an albedo map (per texel, pooled over the views) times a shared RBF.
    let shared = fit(ModelKind::Albedo, &[]);
    let lambert = fit(ModelKind::Lambertian, &[]);
    eprintln!("held-out view: albedo {shared:.4}, lambertian {lambert:.4}");
    assert!(shared < 0.1, "{shared}");
    assert!(shared < lambert, "albedo {shared} vs lambertian {lambert}");
}

/// `(view, image)` pairs.
type Images = Vec<(usize, usize)>;

/// The input images of `mv` and the held-out view's images.
/// The relative RMS on the held-out view of a fit of `settings` to the input images.
fn heldout_error(mv: &MultiView, settings: &FitSettings) -> f64 {
    let (inputs, heldout) = inputs_and_heldout(mv);
    let (model, _) = mvfit::fit(mv, &inputs, settings, &mut |_| {}).unwrap();
    mvfit::evaluate(model.as_ref(), mv, &heldout).unwrap().relative_rms
}

fn inputs_and_heldout(mv: &MultiView) -> (Images, Images) {
    let inputs = mv
        .all_images()
        .into_iter()
        .filter(|&(v, i)| mv.views[v].capture.images[i].role == refshare::capture::ImageRole::Input)
        .collect();
    (inputs, (0..mv.views[2].capture.images.len()).map(|i| (2, i)).collect())
}

#[test]
fn diffuse_base_and_auto_on_a_mesh_beat_per_texel_lambertian_on_a_held_out_view() {
    // S3 has no light-independent term: with e(x) fitted on a mesh (lit texels, added in every
    // view's shadows too) diffuse-base lost to Lambertian (0.203 against 0.101 on the default S3).
    let (mv, _) = synthesize_s3(&small()).unwrap();
    let (inputs, heldout) = inputs_and_heldout(&mv);
    let score = |s: &FitSettings| heldout_error(&mv, s);
    let lambert = score(&FitSettings::new(ModelKind::Lambertian));
    let base = score(&FitSettings::new(ModelKind::DiffuseBase));
    let on = mvfit::ViewInputs::new(&mv, &inputs).unwrap();
    let (model, _, report) =
        refshare::auto::fit_on(&on, &refshare::multiview::auto_candidates(1), &mut |_| {}).unwrap();
    let auto = mvfit::evaluate(model.as_ref(), &mv, &heldout).unwrap().relative_rms;
    eprintln!("{}", report.lines().join("\n"));
    eprintln!("held-out view: lambertian {lambert:.4}, diffuse-base {base:.4}, auto {auto:.4}");
    assert_eq!(report.folds, 5);
    assert!(
        report.rows.iter().all(|r| r.held_out_rms.is_finite() && r.screen.is_some()),
        "every candidate validated and screened"
    );
    assert!(base < lambert, "diffuse-base {base} vs lambertian {lambert}");
    // On this small S3 (48 px, 2 input views): 0.064 and 0.066 against 0.073; on the default S3
    // auto is at 0.39x Lambertian (docs/RESULTS.md).
    assert!(auto < lambert, "auto {auto} vs lambertian {lambert}");
}

#[test]
fn s3_writes_and_reads_back_as_a_version_2_capture() {
    let (mv, _) =
        synthesize_s3(&S3Spec { size: 24, cells: 24, input_lights: 2, test_lights: 1, ..small() }).unwrap();
    let dir = std::env::temp_dir().join(format!("refshare-mv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    refshare::capture::write_obj(&mv.mesh, &dir.join("object.obj")).unwrap();
    multiview::write(&mv, &dir, "object.obj").unwrap();
    let back = multiview::read(&dir).unwrap();
    assert_eq!(back.views.len(), 3);
    for (a, b) in mv.views.iter().zip(&back.views) {
        assert_eq!(a.capture.images.len(), b.capture.images.len());
        assert_eq!(a.capture.images[0].pixels, b.capture.images[0].pixels);
        // The OBJ keeps f64 digits; the geometry re-cast from it agrees to f32 rounding.
        assert_eq!(a.capture.geometry.mask, b.capture.geometry.mask);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---- Environment maps on meshes: a shadow ray per sampled direction ----

/// Half-width and depth of the square pit in [`pit_plate`].
const PIT: (f64, f64) = (0.3, 0.3);

/// A flat plate `[−1, 1]²` at `z = 0` with a square pit `[−a, a]²` of depth `d` (vertical walls),
/// face normals from the winding, seen from straight above by one pinhole view.
fn pit_plate() -> MultiView {
    let (a, d) = PIT;
    let mut positions = Vec::new();
    for (s, z) in [(1.0, 0.0), (a, 0.0), (a, -d)] {
        positions.extend([(-s, -s), (s, -s), (s, s), (-s, s)].map(|(x, y)| Vec3::new(x, y, z)));
    }
    let (outer, top, bottom) = (0u32, 4u32, 8u32);
    let mut triangles = Vec::new();
    for k in 0..4u32 {
        let j = (k + 1) % 4;
        // Rim trapezoid (normal +z), then the wall below the inner edge (facing into the pit).
        triangles.extend([[outer + k, outer + j, top + j], [outer + k, top + j, top + k]]);
        triangles.extend([[top + k, top + j, bottom + j], [top + k, bottom + j, bottom + k]]);
    }
    triangles.extend([[bottom, bottom + 1, bottom + 2], [bottom, bottom + 2, bottom + 3]]);
    let mut mesh = Mesh { source: "pit.obj".into(), positions, triangles, normals: None, uvs: None };
    mesh.validate().unwrap();
    let bvh = MeshBvh::new(&mesh);
    // Straight down from 4 above the plate, image up = +y.
    let (eye, up) = (Vec3::new(0.0, 0.0, 4.0), Vec3::new(0.0, 1.0, 0.0));
    let camera = Pinhole::look_at(eye, eye * 0.0, up, 30.0, 64, 64).unwrap();
    let domain = SurfaceDomain::default_for(&mesh);
    let view = multiview::cast_view(&mesh, &bvh, "above", &camera, (64, 64), domain, "pit".as_ref()).unwrap();
    MultiView {
        source: "pit".into(),
        mesh,
        bvh,
        domain,
        views: vec![view],
        provenance: serde_json::Value::Null,
    }
}

/// The fraction of the cosine-weighted hemisphere a floor point at `(x, y)` sees through the
/// pit's opening: the view factor to a parallel rectangle, four rectangles with a corner above
/// the point, `f(A, B) = (1/2π)[A/√(1+A²)·atan(B/√(1+A²)) + B/√(1+B²)·atan(A/√(1+B²))]`.
fn pit_view_factor(x: f64, y: f64) -> f64 {
    let (a, d) = PIT;
    let f = |p: f64, q: f64| {
        let (sp, sq) = ((1.0 + p * p).sqrt(), (1.0 + q * q).sqrt());
        (p / sp * (q / sp).atan() + q / sq * (p / sq).atan()) / (2.0 * PI)
    };
    let mut sum = 0.0;
    for p in [(a - x) / d, (a + x) / d] {
        for q in [(a - y) / d, (a + y) / d] {
            sum += f(p, q);
        }
    }
    sum
}

#[test]
fn a_pit_in_a_mesh_under_a_constant_sky_is_darker_by_its_view_factor_and_the_rim_is_albedo_times_sky() {
    let mv = pit_plate();
    let view = &mv.views[0];
    let g = &view.capture.geometry;
    let sky = EnvMap::new(32, 16, vec![[2.0, 2.0, 2.0]; 512], "constant".as_ref()).unwrap();
    let model = refshare::core::models::Lambertian { albedo: [0.6, 0.5, 0.4] };
    let settings = EnvSettings { seed: 5, ..EnvSettings::new(256) };
    let shadowed = mvfit::render_view_env(&model, &mv, view, &sky, &settings, None);
    let open = render_env(&model, &view.capture.camera, g, &sky, &settings, None, None);
    let up = |i: usize| g.mask[i] && g.normal[i][2] > 0.999;
    let (a, d) = PIT;
    let floor: Vec<usize> =
        (0..g.len()).filter(|&i| up(i) && g.position[i][2] < -(d as f32) + 1e-3).collect();
    let rim: Vec<usize> = (0..g.len())
        .filter(|&i| up(i) && g.position[i][2].abs() < 1e-3)
        .filter(|&i| g.position[i][0].abs().max(g.position[i][1].abs()) > a as f32 + 0.02)
        .collect();
    assert!(floor.len() > 150 && rim.len() > 1500, "floor {} rim {}", floor.len(), rim.len());
    // Per pixel: radiance over its closed form `albedo · L · F` (F = 1 on the rim and without
    // shadows), averaged; 256 samples leave a few per cent of noise per pixel, well under 1 % in
    // the mean over hundreds of pixels.
    let mean_ratio = |image: &[[f32; 3]], pixels: &[usize], factor: &dyn Fn(usize) -> f64| {
        let mut sum = 0.0;
        for &i in pixels {
            for (c, a) in image[i].iter().zip(model.albedo) {
                sum += *c as f64 / (a * 2.0 * factor(i));
            }
        }
        sum / (3 * pixels.len()) as f64
    };
    let one = |_: usize| 1.0;
    let floor_factor = |i: usize| pit_view_factor(g.position[i][0] as f64, g.position[i][1] as f64);
    let rim_with = mean_ratio(&shadowed, &rim, &one);
    let floor_with = mean_ratio(&shadowed, &floor, &floor_factor);
    let floor_without = mean_ratio(&open, &floor, &one);
    let floor_dimmed = mean_ratio(&shadowed, &floor, &one);
    eprintln!(
        "rim {rim_with:.4}, floor vs view factor {floor_with:.4}, floor without shadows {floor_without:.4}, with {floor_dimmed:.4} (centre F {:.3})",
        pit_view_factor(0.0, 0.0)
    );
    assert!((rim_with - 1.0).abs() < 0.01, "the rim sees the whole sky: {rim_with}");
    assert!((floor_without - 1.0).abs() < 0.01, "without shadows the floor is flat ground: {floor_without}");
    assert!((floor_with - 1.0).abs() < 0.02, "the floor sees the sky through the opening: {floor_with}");
    assert!(floor_dimmed < 0.75, "the pit floor must be measurably darker: {floor_dimmed}");
}

#[test]
fn s3s_crater_floor_under_a_constant_sky_is_darker_with_mesh_shadows() {
    let (mv, _) = synthesize_s3(&S3Spec { test_lights: 1, input_lights: 1, ..small() }).unwrap();
    let view = &mv.views[0];
    let g = &view.capture.geometry;
    let sky = EnvMap::new(32, 16, vec![[1.0; 3]; 512], "constant".as_ref()).unwrap();
    let model = refshare::core::models::Lambertian { albedo: [0.5; 3] };
    let settings = EnvSettings { seed: 2, ..EnvSettings::new(128) };
    let with = mvfit::render_view_env(&model, &mv, view, &sky, &settings, None);
    let without = render_env(&model, &view.capture.camera, g, &sky, &settings, None, None);
    // The pit's floor (radius < 0.1, depth ≈ 0.45) sees the sky only through the crater's mouth.
    let floor: Vec<usize> =
        (0..g.len()).filter(|&i| g.mask[i] && g.position[i][0].hypot(g.position[i][1]) < 0.1).collect();
    assert!(floor.len() >= 4, "{} floor pixels", floor.len());
    let mean =
        |image: &[[f32; 3]]| floor.iter().map(|&i| image[i][1] as f64).sum::<f64>() / floor.len() as f64;
    let (w, o) = (mean(&with), mean(&without));
    eprintln!("S3 crater floor: {w:.4} with mesh shadows, {o:.4} without ({} pixels)", floor.len());
    assert!((o / 0.5 - 1.0).abs() < 0.05, "without shadows, albedo × L: {o}");
    assert!(w < 0.9 * o, "with shadows the floor is darker: {w} vs {o}");
}

/// A black 512 × 256 map with one texel of radiance `L` towards about `d`, and the directional
/// light it amounts to (irradiance `L · Ω` from the texel's centre).
fn near_delta_sky(d: Vec3) -> (EnvMap, Light) {
    let (w, h) = (512, 256);
    let mut texels = vec![[0.0f32; 3]; w * h];
    let probe = EnvMap::new(w, h, texels.clone(), "probe".as_ref()).unwrap();
    let t = probe.texel_of(d.normalize());
    let (row, col) = (t / w, t % w);
    let radiance = [400.0f32, 300.0, 200.0];
    texels[t] = radiance;
    let (v0, v1) = (row as f64 / h as f64, (row + 1) as f64 / h as f64);
    let omega = 2.0 * PI / w as f64 * ((PI * v0).cos() - (PI * v1).cos());
    let centre = EnvMap::direction_at((col as f64 + 0.5) / w as f64, (row as f64 + 0.5) / h as f64);
    let map = EnvMap::new(w, h, texels, "one texel".as_ref()).unwrap();
    (map, Light::directional(centre, radiance.map(|c| (c as f64 * omega) as f32)))
}

#[test]
fn a_near_delta_sky_on_s3_matches_the_directional_light_including_its_cast_shadows() {
    let (mv, truth) = synthesize_s3(&S3Spec { test_lights: 1, input_lights: 1, ..small() }).unwrap();
    let view = &mv.views[1];
    let g = &view.capture.geometry;
    // Low over the plate (about 20° elevation): the crater's walls and ridge cast shadows.
    let (map, light) = near_delta_sky(Vec3::new(0.7, -0.6, 0.34));
    let env = mvfit::render_view_env(truth.as_ref(), &mv, view, &map, &EnvSettings::new(16), None);
    let point = mvfit::render_view(truth.as_ref(), &mv, view, &light);
    let settings = refshare::render::RenderSettings::default();
    let c = &view.capture;
    let unshadowed =
        refshare::render::render_with(truth.as_ref(), &c.camera, g, &light, &settings, None, None);
    let lum = |p: [f32; 3]| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
    let lit: Vec<usize> = (0..g.len()).filter(|&i| g.mask[i] && lum(unshadowed[i]) > 0.0).collect();
    let in_shadow_point = |i: usize| point[i] == [0.0; 3];
    let in_shadow_env = |i: usize| lum(env[i]) < 0.5 * lum(unshadowed[i]);
    let shadowed = lit.iter().filter(|&&i| in_shadow_point(i)).count();
    let differ = lit.iter().filter(|&&i| in_shadow_point(i) != in_shadow_env(i)).count();
    eprintln!("{} lit pixels, {shadowed} in cast shadow, {differ} classified differently", lit.len());
    assert!(shadowed > lit.len() / 50, "the light must cast shadows: {shadowed} of {}", lit.len());
    // The texel is 0.7° wide: only pixels on a shadow's edge can see part of it.
    assert!(differ <= 2 + shadowed / 20, "{differ} pixels shadowed differently");
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for i in 0..g.len() {
        for k in 0..3 {
            num += ((env[i][k] - point[i][k]) as f64).powi(2);
            den += (point[i][k] as f64).powi(2);
        }
    }
    let rel = (num / den).sqrt();
    assert!(rel < 0.03, "one texel vs its directional light: relative RMS {rel}");
}

#[test]
fn a_views_transfer_with_mesh_shadows_relights_as_the_converged_sampled_render() {
    let (mv, _) = synthesize_s3(&S3Spec { test_lights: 1, input_lights: 1, ..small() }).unwrap();
    let view = &mv.views[0];
    let g = &view.capture.geometry;
    // A soft sky: band-limited enough that SH order 8 holds it for a diffuse model, lit from the
    // side so the crater's walls shadow part of it.
    let spec = SkySpec { height: 64, sun_radius_deg: 12.0, sun_radiance: 8.0, ..SkySpec::default() };
    let sky = sky_map(&SkySpec { sun: Vec3::new(0.8, 0.4, 0.3), ..spec }).unwrap();
    let model = refshare::core::models::Lambertian { albedo: [0.6, 0.5, 0.4] };
    let ts = TransferSettings { order: 8, directions: 8192 };
    let transfer = mvfit::transfer_view(&model, &mv, view, &ts, true, None).unwrap();
    let open = mvfit::transfer_view(&model, &mv, view, &ts, false, None).unwrap();
    let converged = EnvSettings { rotate: 40.0, ..EnvSettings::converged(0.003, 16384) };
    let (sampled, stats) = mvfit::render_view_env_stats(&model, &mv, view, &sky, &converged, None);
    let err = |t: &Transfer| {
        let image = relight(t, &sky, 40.0);
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for i in (0..g.len()).filter(|&i| g.mask[i]) {
            for k in 0..3 {
                num += ((image[i][k] - sampled[i][k]) as f64).powi(2);
                den += (sampled[i][k] as f64).powi(2);
            }
        }
        (num / den).sqrt()
    };
    let (with, without) = (err(&transfer), err(&open));
    eprintln!(
        "view transfer vs sampled ({:.0} spp, noise {:.2} %): {with:.4} with mesh shadows, {without:.4} without",
        stats.mean_samples,
        100.0 * stats.noise
    );
    assert!(transfer.shadows && !open.shadows);
    assert!(with <= 0.02, "transfer with mesh shadows vs the sampled render: {with}");
    assert!(without > 2.0 * with, "the shadows must matter here: {without} vs {with}");
}

#[test]
fn on_a_concave_glossy_bowl_the_diffuse_base_predicts_a_held_out_view_well_under_per_texel_lambertian() {
    // S4: a deep, steep-walled bowl under a glossier Cook–Torrance (roughness 0.08–0.18): its
    // walls shadow its floor and its highlights are sharp.
    let (mv, _) = synthesize_s3(&S3Spec { shape: S3Shape::Bowl, ..small() }).unwrap();
    let score = |s: &FitSettings| heldout_error(&mv, s);
    let lambert = score(&FitSettings::new(ModelKind::Lambertian));
    let base = score(&FitSettings::new(ModelKind::DiffuseBase));
    eprintln!("S4 held-out view: lambertian {lambert:.4}, diffuse-base {base:.4}");
    // Measured 0.122 against 0.166 (0.73x) on this small S4 (48 px, 2 input views); on the
    // default S4 (96 px, 4 input views) auto, choosing the diffuse base, is at 0.31x and 0.37x
    // on its two held-out views (docs/RESULTS.md, "Multi-view").
    assert!(base < 0.8 * lambert, "diffuse-base {base} vs lambertian {lambert}");
}

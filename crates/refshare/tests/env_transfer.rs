//! The precomputed SH transfer and cast shadows under environment maps: closed forms (constant
//! sky, a V-groove's visible sky), agreement with the sampled render, a fitted S2 model against
//! its ground truth, the transfer file, the alias sampler.

mod sharing_support;

use refshare::capture::envmap::EnvMap;
use refshare::capture::{Camera, Geometry, ImageRole};
use refshare::core::models::Lambertian;
use refshare::core::Vec3;
use refshare::env_sampler::EnvSampler;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::render_env::{render_env, EnvSettings};
use refshare::shadows::{HeightField, Occluder};
use refshare::synth::{s2_model, sky_map, synthesize, SkySpec, SynthSpec};
use refshare::transfer::{relight, Transfer, TransferSettings};
use sharing_support as support;
use std::path::Path;

const CAM: Camera = Camera::CANONICAL;

fn rel_rms(a: &[[f32; 3]], b: &[[f32; 3]], mask: &[bool]) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for ((p, q), _) in a.iter().zip(b).zip(mask).filter(|(_, &m)| m) {
        for k in 0..3 {
            num += ((p[k] - q[k]) as f64).powi(2);
            den += (q[k] as f64).powi(2);
        }
    }
    (num / den).sqrt()
}

fn lambertian(a: f64) -> Lambertian {
    Lambertian { albedo: [a, a * 0.8, a * 0.6] }
}

/// A soft sky (a large dim sun): band-limited enough that SH order 8 holds it for a diffuse model.
fn soft_sky() -> EnvMap {
    sky_map(&SkySpec { height: 64, sun_radius_deg: 12.0, sun_radiance: 8.0, ..SkySpec::default() }).unwrap()
}

#[test]
fn a_lambertian_sphere_under_a_constant_sky_relights_to_albedo_times_sky() {
    let g = support::sphere_geometry(16);
    let model = lambertian(0.5);
    let settings = TransferSettings { order: 2, directions: 4096 };
    let t = Transfer::compute(&model, &CAM, &g, &settings, None, None).unwrap();
    let sky = EnvMap::new(16, 8, vec![[2.0, 1.0, 0.5]; 128], Path::new("constant")).unwrap();
    let image = relight(&t, &sky, 33.0);
    for i in (0..g.len()).filter(|&i| g.mask[i]) {
        for k in 0..3 {
            let want = model.albedo[k] * [2.0, 1.0, 0.5][k];
            // Quadrature of the clamped cosine on 4096 Fibonacci points: well under 1 %.
            assert!((image[i][k] as f64 / want - 1.0).abs() < 0.01, "pixel {i}: {:?}", image[i]);
        }
    }
}

#[test]
fn the_transfer_agrees_with_the_sampled_render_for_a_diffuse_model() {
    let g = support::sphere_geometry(24);
    let model = lambertian(0.6);
    let sky = soft_sky();
    let sampled = render_env(&model, &CAM, &g, &sky, &EnvSettings::new(2048), None, None);
    let t = Transfer::compute(&model, &CAM, &g, &TransferSettings::default(), None, None).unwrap();
    for rotate in [0.0, 70.0] {
        let sampled = if rotate == 0.0 {
            sampled.clone()
        } else {
            let s = EnvSettings { rotate, ..EnvSettings::new(2048) };
            render_env(&model, &CAM, &g, &sky, &s, None, None)
        };
        let err = rel_rms(&relight(&t, &sky, rotate), &sampled, &g.mask);
        eprintln!("transfer vs sampled, rotate {rotate}: {err:.4}");
        // Measured 0.019 / 0.018: about the sampled render's own noise at 2048 samples per pixel
        // (docs/RESULTS.md: 0.063 at 256 under the sharper default sky, / √8 ≈ 0.022); the SH
        // truncation of a diffuse transfer at order 8 is below it (0.0224 vs 0.0213 at order 12).
        assert!(err < 0.03, "rotate {rotate}: relative RMS {err}");
    }
}

/// A V-groove along the image's columns, faces inclined by 45°: `n = (±sin β, 0, cos β)`.
fn v_groove(size: usize) -> Geometry {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let mut g = Geometry {
        width: size,
        height: size,
        mask: vec![true; size * size],
        normal: vec![[0.0, 0.0, 1.0]; size * size],
        position: vec![[0.0; 3]; size * size],
        surface: Geometry::image_plane_surface(size, size),
    };
    for i in 0..size * size {
        let left = (i % size) < size / 2;
        g.normal[i] = Vec3::new(if left { s } else { -s }, 0.0, s).to_f32();
    }
    g
}

#[test]
fn a_v_groove_shadows_itself_in_both_paths_and_sees_the_sky_the_closed_form_says() {
    let size = 40;
    let g = v_groove(size);
    let heights = HeightField::from_geometry(&g, &CAM).unwrap();
    let occluder = &heights as &dyn Occluder;
    let model = lambertian(0.5);
    let sky = EnvMap::new(32, 16, vec![[1.0; 3]; 512], Path::new("constant")).unwrap();
    let settings = EnvSettings::new(1024);
    let open = render_env(&model, &CAM, &g, &sky, &settings, None, None);
    let shadowed = render_env(&model, &CAM, &g, &sky, &settings, Some(occluder), None);
    let ts = TransferSettings { order: 8, directions: 4096 };
    let t = Transfer::compute(&model, &CAM, &g, &ts, Some(occluder), None).unwrap();
    let relit = relight(&t, &sky, 0.0);
    // Pixels next to the groove's bottom line, away from the top and bottom rows (the groove is
    // open at the image's ends). An infinite groove of faces at β = 45° lets a point of a face see
    // the wedge of directions between the two faces: a cosine-weighted fraction cos²β = 1/2 of its
    // hemisphere, so radiance ρ L / 2; walls of finite height and the tracer's 1 px margin let a
    // little more sky in (measured 0.53 to 0.61 in both paths).
    let mid = size / 2;
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for r in size / 4..3 * size / 4 {
        for c in [mid - 2, mid + 1] {
            let i = r * size + c;
            for (what, image) in [("sampled", &shadowed), ("transfer", &relit)] {
                let ratio = image[i][0] as f64 / open[i][0] as f64;
                assert!((0.45..0.65).contains(&ratio), "{what} ({r}, {c}): {ratio}");
                (lo, hi) = (lo.min(ratio), hi.max(ratio));
            }
        }
    }
    eprintln!("V-groove, shadowed / open next to the bottom: {lo:.3} to {hi:.3}");
    // Both paths trace the same visibility: they agree everywhere to the sampled render's noise
    // plus the SH truncation of a transfer with a sharp visibility edge (measured 0.024).
    let err = rel_rms(&relit, &shadowed, &g.mask);
    eprintln!("transfer vs sampled with shadows: {err:.4}");
    assert!(err < 0.05, "transfer vs sampled with shadows: {err}");
}

#[test]
fn a_fitted_s2_model_under_the_sky_is_close_to_s2_ground_truth() {
    let (cap, _) = synthesize(&SynthSpec { size: 48, ..SynthSpec::s2() }).unwrap();
    let settings = FitSettings::new(ModelKind::Spatial).with("centres", 600);
    let (fitted, _) = registry::fit(&cap, &cap.with_role(ImageRole::Input), &settings, &mut |_| {}).unwrap();
    let truth = s2_model();
    let sky = sky_map(&SkySpec { height: 64, ..SkySpec::default() }).unwrap();
    // The same seed draws the same directions for both (the weights do not depend on f); the
    // difference is still a Monte Carlo estimate of ∫ (f_fit − f_true) L cos, with its own noise.
    let s = EnvSettings { roulette: 0.0, ..EnvSettings::new(256) };
    let a = render_env(fitted.as_ref(), &CAM, &cap.geometry, &sky, &s, None, None);
    let b = render_env(truth.as_ref(), &CAM, &cap.geometry, &sky, &s, None, None);
    let err = rel_rms(&a, &b, &cap.geometry.mask);
    eprintln!("fitted vs ground truth under the sky: {err:.4}");
    // Measured 0.085 here (48², 600 centres). Far above the fit's error under S2's test lights
    // (E5: 0.3 % at 2000 centres, 128²): the sky lights the surface from every direction, also
    // from near the horizon and below the input lights' 20° elevation, where the interpolant
    // extrapolates (docs/RESULTS.md, "Environment lighting").
    assert!(err < 0.12, "fitted vs ground truth under the sky: {err}");
}

#[test]
fn a_transfer_file_round_trips_and_a_model_file_is_refused_by_name() {
    let g = support::sphere_geometry(8);
    let t = Transfer::compute(
        &lambertian(0.4),
        &CAM,
        &g,
        &TransferSettings { order: 3, directions: 256 },
        None,
        None,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("refshare-transfer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.rst");
    t.save(&path, Default::default()).unwrap();
    assert_eq!(Transfer::load(&path).unwrap(), t);
    let other = dir.join("model.rsm");
    refshare::model_file::ModelFile::new("lambertian", serde_json::json!({})).save(&other).unwrap();
    let e = Transfer::load(&other).unwrap_err().to_string();
    assert!(e.contains("model.rsm") && e.contains("not a transfer"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_alias_sampler_draws_texels_in_proportion_to_luminance_times_solid_angle() {
    let (w, h) = (16, 8);
    let texels: Vec<[f32; 3]> = (0..w * h).map(|i| [((i * 7) % 5) as f32, 1.0, (i % 3) as f32]).collect();
    let map = EnvMap::new(w, h, texels, Path::new("varied")).unwrap();
    let sampler = EnvSampler::new(&map);
    let mut counts = vec![0usize; w * h];
    let mut rng = refshare_rbf::SplitMix64::new(5);
    let n = 400_000;
    for _ in 0..n {
        let (d, texel, pdf) = sampler.sample(rng.unit_f64(), rng.unit_f64(), rng.unit_f64());
        assert_eq!(map.texel_of(d), texel, "the direction lies in its texel");
        assert!((sampler.pdf(d) - pdf).abs() <= 1e-12 * pdf);
        counts[texel] += 1;
    }
    // P(texel) = density × solid angle; each count within 5σ of its expectation.
    for (i, &c) in counts.iter().enumerate() {
        let (r, col) = (i / w, i % w);
        let d = EnvMap::direction_at((col as f64 + 0.5) / w as f64, (r as f64 + 0.5) / h as f64);
        let (t0, t1) =
            (std::f64::consts::PI * r as f64 / h as f64, std::f64::consts::PI * (r + 1) as f64 / h as f64);
        let omega = 2.0 * std::f64::consts::PI / w as f64 * (t0.cos() - t1.cos());
        let p = sampler.pdf(d) * omega;
        let (mean, sd) = (p * n as f64, (p * (1.0 - p) * n as f64).sqrt());
        assert!((c as f64 - mean).abs() <= 5.0 * sd + 1.0, "texel {i}: {c} vs {mean:.1}");
    }
}

//! Rendering under an environment map: closed forms (a constant environment, a one-texel map
//! against the directional light it amounts to), the rotation convention, reproducibility.

mod sharing_support;

use refshare::capture::envmap::EnvMap;
use refshare::capture::{Camera, Light};
use refshare::core::Vec3;
use refshare::env_sampler::EnvSampler;
use refshare::render::render;
use refshare::render_env::{render_env, EnvSettings};
use sharing_support as support;
use std::f64::consts::PI;
use std::path::Path;

fn albedo(_: [f64; 2]) -> [f64; 3] {
    [0.6, 0.4, 0.2]
}

fn settings(samples: usize) -> EnvSettings {
    EnvSettings { seed: 3, ..EnvSettings::new(samples) }
}

#[test]
fn a_lambertian_sphere_under_a_constant_sky_has_radiance_albedo_times_sky() {
    let g = support::sphere_geometry(24);
    let sky = EnvMap::new(32, 16, vec![[2.0, 1.0, 0.5]; 512], Path::new("constant")).unwrap();
    let model = support::TexturedLambertian(albedo);
    let image = render_env(&model, &Camera::CANONICAL, &g, &sky, &settings(256), None, None);
    let truth = [1.2f64, 0.4, 0.1]; // albedo × sky radiance
                                    // Per pixel the Monte Carlo noise of 256 samples is a few per cent (3σ < 15 %); the mean over
                                    // the ~450 pixels must be exact to 1 %.
    let mut mean = [0.0f64; 3];
    let inside: Vec<usize> = (0..g.len()).filter(|&i| g.mask[i]).collect();
    for &i in &inside {
        for k in 0..3 {
            let e = image[i][k] as f64 / truth[k] - 1.0;
            assert!(e.abs() < 0.15, "pixel {i} channel {k}: {} vs {}", image[i][k], truth[k]);
            mean[k] += image[i][k] as f64 / inside.len() as f64;
        }
    }
    for k in 0..3 {
        assert!((mean[k] / truth[k] - 1.0).abs() < 0.01, "mean {mean:?} vs {truth:?}");
    }
}

/// A black map with one bright texel, and the directional light it amounts to: irradiance
/// `L · Ω` from the texel's centre, `Ω` its solid angle.
fn one_texel_sky(row: usize, col: usize) -> (EnvMap, Light) {
    let (w, h) = (64, 32);
    let mut texels = vec![[0.0f32; 3]; w * h];
    texels[row * w + col] = [50.0, 40.0, 30.0];
    let map = EnvMap::new(w, h, texels.clone(), Path::new("one texel")).unwrap();
    let (v0, v1) = (row as f64 / h as f64, (row + 1) as f64 / h as f64);
    let omega = 2.0 * PI / w as f64 * ((PI * v0).cos() - (PI * v1).cos());
    let d = EnvMap::direction_at((col as f64 + 0.5) / w as f64, (row as f64 + 0.5) / h as f64);
    (map, Light::directional(d, texels[row * w + col].map(|c| (c as f64 * omega) as f32)))
}

fn assert_close(a: &[[f32; 3]], b: &[[f32; 3]], tol: f64, what: &str) {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (p, q) in a.iter().zip(b) {
        for k in 0..3 {
            num += ((p[k] - q[k]) as f64).powi(2);
            den += (q[k] as f64).powi(2);
        }
    }
    let rel = (num / den).sqrt();
    assert!(den > 0.0 && rel < tol, "{what}: relative RMS {rel}");
}

#[test]
fn a_one_texel_sky_is_the_directional_light_the_docs_say() {
    let g = support::sphere_geometry(24);
    let model = support::TexturedLambertian(albedo);
    // Row 10 of 32, column 40 of 64: up-ish, towards the camera and +x... by the mapping.
    let (map, light) = one_texel_sky(10, 40);
    let direction = match light.kind {
        refshare::capture::LightKind::Directional { direction } => direction,
        _ => unreachable!(),
    };
    assert!(direction.y > 0.0 && direction.z > 0.0, "{direction:?}");
    let env = render_env(&model, &Camera::CANONICAL, &g, &map, &settings(64), None, None);
    let point = render(&model, &Camera::CANONICAL, &g, &light, None);
    assert_close(&env, &point, 0.03, "one texel vs directional light");
}

#[test]
fn rotating_the_sky_by_90_degrees_turns_plus_z_towards_plus_x() {
    let g = support::sphere_geometry(24);
    let model = support::TexturedLambertian(albedo);
    let (map, _) = one_texel_sky(16, 32); // the texel just below the horizon... centre column: +z
    let rotated = EnvSettings { rotate: 90.0, ..settings(64) };
    let env = render_env(&model, &Camera::CANONICAL, &g, &map, &rotated, None, None);
    let (_, light) = one_texel_sky(16, 32);
    let turned = match light.kind {
        refshare::capture::LightKind::Directional { direction } => {
            refshare::render::rotate_about_y(direction, 90.0)
        }
        _ => unreachable!(),
    };
    assert!(turned.x > 0.99, "{turned:?}");
    let point = render(&model, &Camera::CANONICAL, &g, &Light::directional(turned, light.intensity), None);
    assert_close(&env, &point, 0.03, "rotated sky vs light from +x");
}

#[test]
fn renders_are_reproducible_and_the_sampler_density_integrates_to_one() {
    let g = support::sphere_geometry(12);
    let model = support::TexturedLambertian(albedo);
    let (map, _) = one_texel_sky(5, 7);
    let a = render_env(&model, &Camera::CANONICAL, &g, &map, &settings(16), None, None);
    let b = render_env(&model, &Camera::CANONICAL, &g, &map, &settings(16), None, None);
    assert_eq!(a, b);
    // ∫ pdf dω = 1, by a uniform-sphere Monte Carlo estimate of a smooth map's density.
    let texels: Vec<[f32; 3]> = (0..32 * 16).map(|i| [1.0 + (i % 32) as f32 / 8.0; 3]).collect();
    let smooth = EnvMap::new(32, 16, texels, Path::new("smooth")).unwrap();
    let s = EnvSampler::new(&smooth);
    let mut state = 9u64;
    let mut rng = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = 200_000;
    let mut sum = 0.0;
    for _ in 0..n {
        let z: f64 = 2.0 * rng() - 1.0;
        let phi = 2.0 * PI * rng();
        let r = (1.0 - z * z).max(0.0).sqrt();
        sum += s.pdf(Vec3::new(r * phi.cos(), z, r * phi.sin())) * 4.0 * PI;
    }
    assert!((sum / n as f64 - 1.0).abs() < 0.01, "{}", sum / n as f64);
}

/// A sky with a gradient and a small bright sun: noisy to integrate.
fn sunny_sky() -> EnvMap {
    let (w, h) = (64, 32);
    let texels = (0..w * h)
        .map(|i| {
            let (row, col) = (i / w, i % w);
            if (row, col) == (6, 20) {
                [400.0, 380.0, 300.0]
            } else {
                let up = 1.0 - row as f32 / h as f32;
                [0.3 + up, 0.4 + up, 0.6 + up]
            }
        })
        .collect();
    EnvMap::new(w, h, texels, Path::new("sunny")).unwrap()
}

/// Relative RMS difference of two images over all channels (docs/protocol.md), the measure the
/// adaptive render's noise estimate is in.
fn relative_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    let num: f64 =
        a.iter().zip(b).flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]) as f64)).map(|d| d * d).sum();
    let den: f64 = a.iter().flatten().map(|&x| (x as f64).powi(2)).sum();
    (num / den).sqrt()
}

#[test]
fn the_adaptive_render_s_noise_estimate_matches_the_noise_between_two_independent_renders() {
    use refshare::render_env::render_env_stats;
    let g = support::sphere_geometry(32);
    let sky = sunny_sky();
    let model = support::TexturedLambertian(albedo);
    let render = |seed| {
        let s = EnvSettings { seed, ..EnvSettings::converged(1e-6, 256) };
        render_env_stats(&model, &Camera::CANONICAL, &g, &sky, &s, None, None)
    };
    let ((a, sa), (b, sb)) = (render(1), render(2));
    // An unreachable target: every tile stops at the cap, and says so.
    assert_eq!((sa.max_samples, sa.capped), (256, 1.0));
    assert!((sa.mean_samples - 256.0).abs() < 1e-9, "{sa:?}");
    // Two independent renders differ by √2 × each one's noise.
    let measured = relative_difference(&a, &b) / 2f64.sqrt();
    let estimated = 0.5 * (sa.noise + sb.noise);
    eprintln!("noise: estimated {estimated:.4}, measured {measured:.4}");
    assert!((estimated / measured - 1.0).abs() < 0.25, "estimated {estimated}, measured {measured}");
}

#[test]
fn an_adaptive_render_stops_at_its_target_and_is_as_close_to_a_long_render_as_it_says() {
    use refshare::render_env::render_env_stats;
    let g = support::sphere_geometry(32);
    let sky = sunny_sky();
    let model = support::TexturedLambertian(albedo);
    let reference = render_env(&model, &Camera::CANONICAL, &g, &sky, &settings(8192), None, None);
    let s = EnvSettings { seed: 9, ..EnvSettings::converged(0.02, 4096) };
    let (image, stats) = render_env_stats(&model, &Camera::CANONICAL, &g, &sky, &s, None, None);
    let error = relative_difference(&image, &reference);
    eprintln!("{stats:?}; against 8192 spp: {error:.4}");
    assert_eq!(stats.capped, 0.0, "{stats:?}");
    assert!(stats.noise <= 0.02 && stats.mean_samples < 4096.0, "{stats:?}");
    // The reference has noise of its own (about 2 % × √(mean / 8192)).
    assert!(error < 0.02 * 1.3, "{error} against the long render, {stats:?}");
}

#[test]
fn lobe_samples_leave_a_glossy_render_unbiased_and_less_noisy() {
    use refshare::core::models::CookTorrance;
    use refshare::render_env::render_env_stats;
    let g = support::sphere_geometry(32);
    let sky = sunny_sky();
    let model = CookTorrance { kd: [0.2; 3], ks: [0.6; 3], roughness: 0.08, f0: 0.04 };
    let render = |lobe_share, seed| {
        let s = EnvSettings { seed, lobe_share, ..EnvSettings::converged(1e-6, 512) };
        render_env_stats(&model, &Camera::CANONICAL, &g, &sky, &s, None, None)
    };
    let ((with, sw), (without, so)) = (render(4, 1), render(0, 2));
    eprintln!("noise with lobe samples {:.4}, without {:.4}", sw.noise, so.noise);
    // Both estimate the same image: they differ by their combined noise, not more.
    let combined = sw.noise.hypot(so.noise);
    let difference = relative_difference(&with, &without);
    assert!(difference < 3.0 * combined, "differ by {difference}, combined noise {combined}");
    // A Beckmann lobe of roughness 0.08 is far sharper than a cosine: its bins take lobe
    // samples, and the same samples leave less noise.
    assert!(sw.noise < 0.8 * so.noise, "with {sw:?}, without {so:?}");
}

//! How the environment render's samples are split between the product sampler (map × clamped
//! cosine, `refshare::env_product`) and cosine-weighted directions (`EnvSettings::cosine_share`):
//! the mean samples per pixel an adaptive render needs to reach its noise target, per split; then
//! the same by the share of samples drawn from the model's tabulated lobe
//! (`EnvSettings::lobe_share`, `refshare::env_lobe`), the cosine share at its default.
//!
//! Scenes: S2's hemisphere (128²) with a spatial RBF of 2000 centres fitted to S2, and a
//! Lambertian hemisphere (albedo 0.5, 128²), under `refshare sky` (a 2.5° sun of radiance 500), a
//! constant map, the same sky without its sun (gradient and dim ground), and a soft sky (a 12°
//! sun of radiance 8). Cap 4096 samples per pixel.
//!
//! `cargo run --release -p refshare-lab --example envmap_strategies [-- lobe]` (`lobe`: the
//! second table only)

use refshare::capture::envmap::EnvMap;
use refshare::capture::{Camera, ImageRole};
use refshare::core::models::{s2_cook_torrance, Lambertian};
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::render_env::{render_env_stats, EnvSettings};
use refshare::synth::{hemisphere_geometry, sky_map, synthesize, SkySpec, SynthSpec};
use refshare::Reflectance;
use std::path::Path;

fn main() {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average at start: {}", load.trim());
    let (cap, _) = synthesize(&SynthSpec::s2()).expect("S2");
    let settings = FitSettings::new(ModelKind::Spatial).with("centres", 2000);
    let (fitted, _) =
        registry::fit(&cap, &cap.with_role(ImageRole::Input), &settings, &mut |_| {}).expect("fit");
    let lambert = Lambertian { albedo: [0.5; 3] };
    let geometry = hemisphere_geometry(128).expect("geometry");
    let sky = sky_map(&SkySpec::default()).expect("sky");
    let constant = EnvMap::new(64, 32, vec![[0.7; 3]; 64 * 32], Path::new("constant")).expect("map");
    let no_sun = sky_map(&SkySpec { height: 64, sun_radiance: 0.0, ..SkySpec::default() }).expect("sky");
    let soft =
        sky_map(&SkySpec { height: 64, sun_radius_deg: 12.0, sun_radiance: 8.0, ..SkySpec::default() })
            .expect("sky");
    let cases: [(&str, &dyn Reflectance, &EnvMap, f64); 5] = [
        ("S2 fitted (2000 centres), refshare sky, 1 %", fitted.as_ref(), &sky, 0.01),
        ("Lambertian, refshare sky, 1 %", &lambert, &sky, 0.01),
        ("Lambertian, constant map, 1 %", &lambert, &constant, 0.01),
        ("Lambertian, sky without its sun, 1 %", &lambert, &no_sun, 0.01),
        ("Lambertian, soft sky, 1 %", &lambert, &soft, 0.01),
    ];
    let lobe_only = std::env::args().nth(1).as_deref() == Some("lobe");
    if !lobe_only {
        cosine_table(&geometry, &cases);
    }
    let truth = s2_cook_torrance();
    let lobe_cases: [(&str, &dyn Reflectance, &EnvMap, f64); 6] = [
        ("S2 fitted (2000 centres), refshare sky, 1 %", fitted.as_ref(), &sky, 0.01),
        ("S2 fitted, sky without its sun, 1 %", fitted.as_ref(), &no_sun, 0.01),
        ("S2 fitted, soft sky, 1 %", fitted.as_ref(), &soft, 0.01),
        ("S2 ground truth (Cook–Torrance), refshare sky, 1 %", &truth, &sky, 0.01),
        ("Lambertian, refshare sky, 1 %", &lambert, &sky, 0.01),
        ("Lambertian, constant map, 1 %", &lambert, &constant, 0.01),
    ];
    lobe_table(&geometry, &lobe_cases);
}

type Case<'a> = (&'a str, &'a dyn Reflectance, &'a EnvMap, f64);

/// Samples to the target (and noise reached) per setting, one row per case.
fn table(geometry: &refshare::capture::Geometry, cases: &[Case<'_>], settings: &[(EnvSettings, &str)]) {
    let header: Vec<&str> = settings.iter().map(|s| s.1).collect();
    println!("| model, map, target | {} |", header.join(" | "));
    println!("|---|{}", "---|".repeat(settings.len()));
    for &(name, model, map, target) in cases {
        let cells: Vec<String> = settings
            .iter()
            .map(|(env, _)| {
                let env = EnvSettings { noise: Some(target), ..*env };
                let (_, stats) = render_env_stats(model, &Camera::CANONICAL, geometry, map, &env, None, None);
                format!("{:.0} ({:.2} %)", stats.mean_samples, 100.0 * stats.noise)
            })
            .collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
}

fn lobe_table(geometry: &refshare::capture::Geometry, cases: &[Case<'_>]) {
    let base = EnvSettings::converged(0.01, 4096);
    let shares = [(0, "no lobe samples"), (8, "1 in 8"), (4, "1 in 4 (default)"), (2, "1 in 2")];
    let settings: Vec<(EnvSettings, &str)> =
        shares.iter().map(|&(share, name)| (EnvSettings { lobe_share: share, ..base }, name)).collect();
    println!("\nby the share of lobe samples (cosine at its default): mean samples per pixel to the target");
    println!("(estimated noise reached), cap 4096\n");
    table(geometry, cases, &settings);
}

fn cosine_table(geometry: &refshare::capture::Geometry, cases: &[Case<'_>]) {
    let shares: [(usize, &str); 6] = [
        (2, "1 in 2 cosine"),
        (4, "1 in 4"),
        (8, "1 in 8"),
        (16, "1 in 16"),
        (32, "1 in 32 (default)"),
        (0, "product only"),
    ];
    let base = EnvSettings { lobe_share: 0, ..EnvSettings::converged(0.01, 4096) };
    let settings: Vec<(EnvSettings, &str)> =
        shares.iter().map(|&(share, name)| (EnvSettings { cosine_share: share, ..base }, name)).collect();
    println!("\nby the share of cosine samples (no lobe samples): mean samples per pixel to the target");
    println!("(estimated noise reached), cap 4096\n");
    table(geometry, cases, &settings);
}

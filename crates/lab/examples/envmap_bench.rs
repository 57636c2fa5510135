//! Issue 25's environment-render benchmark: S2's hemisphere at 512², a spatial RBF of 2000
//! centres fitted to S2, under `refshare sky`'s default map. One table: per setting the samples
//! per pixel, the estimated noise the render reports, the wall time, and the error against a
//! reference of 4096 samples per pixel (another seed) — the error of a converged render is the
//! reference's own noise, ≈ 1/√(4096/N) of an N-sample render's.
//!
//! `cargo run --release -p refshare-lab --example envmap_bench -- [RUNS] [REFERENCE.exr] [ROWS]`
//! (default 1 run; the reference, 6–8 minutes on 2 cores, is read from REFERENCE.exr when it
//! exists and written there otherwise; ROWS, e.g. `64,1%`, picks rows by the number in their
//! name: `64`, `256`, `1024` the fixed counts, `4%`, `2%`, `1%` the noise targets). Prints the load average: times measured at load > 1.5
//! on a 2-core machine are not comparable.

use refshare::capture::image_io::{read_image, write_exr, Encoding};
use refshare::capture::{Camera, ImageRole};
use refshare::eval::relative_rms;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::render_env::{render_env_stats, EnvSettings, EnvStats};
use refshare::synth::{hemisphere_geometry, sky_map, synthesize, SkySpec, SynthSpec};
use std::path::PathBuf;
use std::time::Instant;

/// The target of the sampled render at 1 % noise, seconds.
const TARGET_S: f64 = 15.0;
/// Samples per pixel of the reference.
const REFERENCE_SPP: usize = 4096;

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim().to_string()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1).max(1);
    let reference_path =
        PathBuf::from(args.next().unwrap_or_else(|| "/tmp/envmap_bench_reference.exr".into()));
    let rows: Option<Vec<String>> = args.next().map(|r| r.split(',').map(str::to_string).collect());
    println!("load average at start: {}", load());
    let (cap, _) = synthesize(&SynthSpec::s2()).expect("S2");
    let settings = FitSettings::new(ModelKind::Spatial).with("centres", 2000);
    let (model, report) =
        registry::fit(&cap, &cap.with_role(ImageRole::Input), &settings, &mut |_| {}).expect("fit");
    let geometry = hemisphere_geometry(512).expect("geometry");
    let map = sky_map(&SkySpec::default()).expect("sky");
    let cam = Camera::CANONICAL;
    let render = |env: &EnvSettings| render_env_stats(model.as_ref(), &cam, &geometry, &map, env, None, None);
    let reference: Vec<[f32; 3]> = match read_image(&reference_path, Encoding::Linear) {
        Ok(img) if img.width == geometry.width && img.height == geometry.height => {
            println!("reference: {} ({REFERENCE_SPP} spp, seed 1000)", reference_path.display());
            img.pixels
        }
        _ => {
            let t = Instant::now();
            let (image, _) = render(&EnvSettings { seed: 1000, ..EnvSettings::new(REFERENCE_SPP) });
            write_exr(&reference_path, geometry.width, geometry.height, &image).expect("write reference");
            println!(
                "reference: {REFERENCE_SPP} spp, seed 1000, {:.0} s, written to {}",
                t.elapsed().as_secs_f64(),
                reference_path.display()
            );
            image
        }
    };
    println!(
        "S2 spatial RBF, {} centres; 512x512, {} masked pixels; sky {}x{}; median of {runs} run(s)\n",
        report.centres,
        geometry.mask_count(),
        map.width,
        map.height
    );
    println!(
        "| setting | samples / pixel | estimated noise | wall s | wall / {TARGET_S} s | error vs reference |"
    );
    println!("|---|---|---|---|---|---|");
    let fixed = |n: usize| (n.to_string(), format!("fixed {n} spp"), EnvSettings::new(n));
    let noise = |t: f64| {
        (
            format!("{}%", 100.0 * t),
            format!("--noise {} % (cap 1024)", 100.0 * t),
            EnvSettings::converged(t, 1024),
        )
    };
    let all = [fixed(64), fixed(256), fixed(1024), noise(0.04), noise(0.02), noise(0.01)];
    for (_, name, env) in all.into_iter().filter(|(key, _, _)| rows.as_ref().is_none_or(|r| r.contains(key)))
    {
        let mut times = Vec::new();
        let mut last: Option<(Vec<[f32; 3]>, EnvStats)> = None;
        for _ in 0..runs {
            let t = Instant::now();
            last = Some(render(&env));
            times.push(t.elapsed().as_secs_f64());
        }
        let (image, stats) = last.expect("a run");
        let wall = median(times);
        let noise =
            if stats.noise.is_finite() { format!("{:.2} %", 100.0 * stats.noise) } else { "—".into() };
        println!(
            "| {name} | {:.0} | {noise} | {wall:.1} | {:.2} | {:.4} |",
            stats.mean_samples,
            wall / TARGET_S,
            relative_rms(&[image], std::slice::from_ref(&reference), std::slice::from_ref(&geometry.mask))
        );
    }
    println!("\nload average at end: {}", load());
}

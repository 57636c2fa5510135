//! Issue 25's first "done when" on spheres made here (its Mitsuba spheres are not in this
//! repository): is `render --envmap` with default flags within 1.1× of the 1024-sample error?
//!
//! Per material and map: S1's unit sphere at 160² (docs/protocol.md) photographed under 5 of its
//! lights, `auto` fitted to them (the default fit), then rendered under the map three ways — the
//! defaults of `render --envmap` (`--method auto`, 1 % noise, at most 1024 samples per pixel),
//! exactly 1024 and exactly 2048 samples per pixel — each scored against the true material under
//! the same map (4096 samples per pixel, another seed). The maps: `refshare sky`'s defaults
//! (a small bright sun) and a soft sky (a sun of radius 12°, radiance 8). Errors are relative RMS
//! over the sphere's pixels and all channels; the reference's own noise is in every column.
//!
//! `cargo run --release -p refshare-lab --example envmap_defaults`

use refshare::auto::{default_candidates, fit};
use refshare::capture::{Camera, ImageRole};
use refshare::env_method::{render as render_env_method, EnvMethod, EnvScene};
use refshare::eval::relative_rms;
use refshare::render_env::{render_env, EnvSettings};
use refshare::synth::{sky_map, synthesize, SkySpec, SynthSpec};
use refshare::transfer::TransferSettings;
use refshare::Reflectance;
use std::time::Instant;

const MATERIALS: [&str; 2] = ["red-plastic", "gold-metallic-paint"];
const REFERENCE_SPP: usize = 4096;

fn main() {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average at start: {}", load.trim());
    let sunny = sky_map(&SkySpec::default()).expect("sky");
    let soft = sky_map(&SkySpec { sun_radius_deg: 12.0, sun_radiance: 8.0, ..SkySpec::default() })
        .expect("soft sky");
    println!(
        "\n| material | map | default: method, samples / pixel, noise | s | error | 1024 spp | 2048 spp | default / 1024 |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for material in MATERIALS {
        let spec = SynthSpec { size: 160, input_lights: 5, test_lights: 1, ..SynthSpec::s1(material) };
        let (cap, truth) = synthesize(&spec).expect("S1");
        let inputs: Vec<usize> =
            (0..cap.images.len()).filter(|&i| cap.images[i].role == ImageRole::Input).collect();
        let (model, _, auto) = fit(&cap, &inputs, &default_candidates(0), &mut |_| {}).expect("auto");
        let (geometry, camera) = (&cap.geometry, Camera::CANONICAL);
        for (map_name, map) in [("sunny", &sunny), ("soft", &soft)] {
            let fixed = |m: &dyn Reflectance, samples: usize, seed: u64| {
                let s = EnvSettings { seed, ..EnvSettings::new(samples) };
                render_env(m, &camera, geometry, map, &s, None, None)
            };
            let reference = fixed(truth.as_ref(), REFERENCE_SPP, 1000);
            let error = |image: Vec<[f32; 3]>| {
                relative_rms(&[image], std::slice::from_ref(&reference), std::slice::from_ref(&geometry.mask))
            };
            let scene = EnvScene { model: model.as_ref(), camera: &camera, geometry, shadows: None, map };
            let start = Instant::now();
            let default = render_env_method(
                &scene,
                EnvMethod::Auto,
                &EnvSettings::converged(0.01, 1024),
                &TransferSettings::default(),
                None,
            )
            .expect("default render");
            let seconds = start.elapsed().as_secs_f64();
            let how = match (&default.stats, &default.pilot) {
                (Some(s), _) => format!("sampled, {:.0}, {:.2} %", s.mean_samples, 100.0 * s.noise),
                (None, _) => "transfer, -, -".to_string(),
            };
            let (e_default, e1024, e2048) = (
                error(default.image),
                error(fixed(model.as_ref(), 1024, 7)),
                error(fixed(model.as_ref(), 2048, 9)),
            );
            println!(
                "| {material} (auto: {}) | {map_name} | {how} | {seconds:.2} | {e_default:.4} | {e1024:.4} | {e2048:.4} | {:.3} |",
                auto.settings.kind.name(),
                e_default / e1024
            );
        }
    }
}

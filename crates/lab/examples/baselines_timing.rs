//! Fit times of the baselines at docs/protocol.md sizes (S1 100×100 metallic blue, 10 inputs; S2
//! 128×128, 10 inputs). Prints a table:
//! `cargo run --release -p refshare-lab --example baselines_timing`.

use refshare::registry::{self, FitSettings, ModelKind};
use refshare::samples::{extract, SampleOptions};
use refshare::synth::{synthesize, SynthSpec};
use std::time::Instant;

fn main() {
    for spec in [SynthSpec::s1("blue-metallic-paint"), SynthSpec::s2()] {
        let (capture, _) = synthesize(&spec).unwrap();
        let inputs: Vec<usize> = (0..spec.input_lights).collect();
        let samples = extract(&capture, &inputs, &SampleOptions::default()).unwrap();
        println!("{:?} size {}: {} samples", spec.scene, spec.size, samples.len());
        let cases = [
            (ModelKind::Lambertian, false, 0),
            (ModelKind::Ward, false, 0),
            (ModelKind::CookTorrance, false, 0),
            (ModelKind::Lafortune, false, 1),
            (ModelKind::Lafortune, false, 6),
            (ModelKind::Lafortune, false, 10),
            (ModelKind::Ward, true, 0),
            (ModelKind::CookTorrance, true, 0),
            (ModelKind::NoSharing, false, 0),
        ];
        for (kind, per_point, lobes) in cases {
            let mut settings = FitSettings::new(kind);
            if per_point {
                settings = settings.with("per_point", true);
            }
            if lobes > 0 {
                settings = settings.with("lobes", lobes);
            }
            let mut report = registry::FitReport::default();
            let t = Instant::now();
            let model = registry::fit_samples(&samples, &settings, &mut report, &mut |_| {}).unwrap();
            println!(
                "  {:<34} {:>7.2} s  weighted RMS {:.5}  {}",
                model.name(),
                t.elapsed().as_secs_f64(),
                report.weighted_rms,
                report.notes.join("; ")
            );
        }
    }
}

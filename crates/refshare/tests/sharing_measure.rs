//! Measurements behind the sharing defaults (`m_w`, `m_xy`, centres): ignored by default, run with
//! `cargo test -p refshare --test sharing_measure -- --ignored --nocapture` (add `--release` for
//! PROTOCOL.md sizes). Prints tables; asserts nothing beyond "the fit worked".

use refshare::capture::{Capture, ImageRole, Light};
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::synth::{synthesize, Scene, SynthSpec};
use refshare::Reflectance;

fn test_error(model: &dyn Reflectance, cap: &Capture, images: &[usize]) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for &i in images {
        let im = &cap.images[i];
        let light: &Light = &im.light;
        let pred = refshare::render::render(model, &cap.camera, &cap.geometry, light, None);
        for (p, t) in pred.iter().zip(&im.pixels) {
            for k in 0..3 {
                num += ((p[k] - t[k]) as f64).powi(2);
                den += (t[k] as f64).powi(2);
            }
        }
    }
    (num / den).sqrt()
}

fn size_from_env(default: usize) -> usize {
    std::env::var("REFSHARE_MEASURE_SIZE").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn sweep(cap: &Capture, kind: ModelKind, centres: usize, m_xy: &[f64], m_w: &[f64]) {
    let inputs = cap.with_role(ImageRole::Input);
    let tests = cap.with_role(ImageRole::Test);
    for &mxy in m_xy {
        for &mw in m_w {
            let settings = FitSettings { centres, m_xy: Some(mxy), m_w: Some(mw), ..FitSettings::new(kind) };
            let t = std::time::Instant::now();
            match registry::fit(cap, &inputs, &settings, &mut |_| {}) {
                Ok((model, report)) => println!(
                    "{:<12} {:<12} centres {:>5} m_xy {mxy:<5} m_w {mw:<5} input {:.4} test {:.4}  ({:.1} s, {} samples)",
                    cap.source.display(),
                    kind.name(),
                    report.centres,
                    test_error(model.as_ref(), cap, &inputs),
                    test_error(model.as_ref(), cap, &tests),
                    t.elapsed().as_secs_f64(),
                    report.samples.kept
                ),
                Err(e) => println!("{kind} m_xy {mxy} m_w {mw}: {e}"),
            }
        }
    }
}

#[test]
#[ignore]
fn measure_s1_m_w() {
    let size = size_from_env(100);
    for material in ["oren-nayar", "blue-metallic-paint"] {
        let spec = SynthSpec { size, ..SynthSpec::s1(material) };
        let (cap, _) = synthesize(&spec).unwrap();
        sweep(&cap, ModelKind::Homogeneous, 1000, &[1.0], &[0.1, 0.25, 0.5, 1.0, 2.0]);
    }
}

#[test]
#[ignore]
fn measure_s2_metric() {
    let size = size_from_env(128);
    let spec = SynthSpec { size, ..SynthSpec::s2() };
    let (cap, _) = synthesize(&spec).unwrap();
    assert!(matches!(spec.scene, Scene::S2));
    sweep(&cap, ModelKind::Homogeneous, 1000, &[1.0], &[0.5]);
    sweep(&cap, ModelKind::Spatial, 1000, &[0.2, 0.3, 0.4, 1.0], &[0.25, 0.5, 1.0]);
    sweep(&cap, ModelKind::Albedo, 1000, &[0.3], &[0.5]);
}

//! Measurements behind the sharing defaults (`m_w`, `m_xy`, centres) and the render and
//! evaluation timings: `cargo run --release -p refshare-lab --example sharing_measure [NAME]`,
//! NAME one of `s1-m-w`, `s2-metric`, `render-512`, `eval-breakdown` (default: all). Prints
//! tables (set `REFSHARE_MEASURE_SIZE` for smaller images).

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
            let mut settings = FitSettings::new(kind).with("centres", centres).with("m_w", mw);
            if kind != ModelKind::Homogeneous {
                settings = settings.with("m_xy", mxy);
            }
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

fn measure_s1_m_w() {
    let size = size_from_env(100);
    for material in ["oren-nayar", "blue-metallic-paint"] {
        let spec = SynthSpec { size, ..SynthSpec::s1(material) };
        let (cap, _) = synthesize(&spec).unwrap();
        sweep(&cap, ModelKind::Homogeneous, 1000, &[1.0], &[0.1, 0.25, 0.5, 1.0, 2.0]);
    }
}

fn measure_s2_metric() {
    let size = size_from_env(128);
    let spec = SynthSpec { size, ..SynthSpec::s2() };
    let (cap, _) = synthesize(&spec).unwrap();
    assert!(matches!(spec.scene, Scene::S2));
    sweep(&cap, ModelKind::Homogeneous, 1000, &[1.0], &[0.5]);
    sweep(&cap, ModelKind::Spatial, 1000, &[0.2, 0.3, 0.4, 1.0], &[0.25, 0.5, 1.0]);
    sweep(&cap, ModelKind::Albedo, 1000, &[0.3], &[0.5]);
}

/// The renderer's hot path through a fitted model's `eval_batch`: a 512×512 image of a
/// 2000-centre spatial model (docs/protocol.md target ≤ 0.1 s; benchmark it in release).
fn measure_render_512_spatial_2000() {
    let (cap, _) = synthesize(&SynthSpec { size: 128, ..SynthSpec::s2() }).unwrap();
    let settings = FitSettings::new(ModelKind::Spatial).with("centres", 2000);
    let t = std::time::Instant::now();
    let (model, report) =
        registry::fit(&cap, &cap.with_role(ImageRole::Input), &settings, &mut |_| {}).unwrap();
    println!(
        "fit: {} centres from {} samples in {:.2} s",
        report.centres,
        report.samples.kept,
        t.elapsed().as_secs_f64()
    );
    let geometry = refshare::synth::hemisphere_geometry(512).unwrap();
    let light = cap.images[cap.with_role(ImageRole::Test)[0]].light;
    let mut times = Vec::new();
    for _ in 0..5 {
        let t = std::time::Instant::now();
        let img = refshare::render::render(model.as_ref(), &cap.camera, &geometry, &light, None);
        times.push(t.elapsed().as_secs_f64());
        assert!(img.iter().flatten().all(|c| c.is_finite()));
    }
    times.sort_by(f64::total_cmp);
    println!(
        "render 512x512, {} masked pixels, 2000 centres: median {:.4} s, min {:.4} s",
        geometry.mask_count(),
        times[2],
        times[0]
    );
}

/// Where the render time goes: query coordinates, the evaluator alone, one big `eval_batch`.
fn measure_eval_batch_breakdown() {
    use refshare::core::{ShadingPoint, Vec3};
    use refshare::sharing::{plain::RbfModel, Domain};
    let (cap, _) = synthesize(&SynthSpec { size: 128, ..SynthSpec::s2() }).unwrap();
    let set =
        refshare::samples::extract(&cap, &cap.with_role(ImageRole::Input), &Default::default()).unwrap();
    let settings = refshare::sharing::RbfSettings { centres: 2000, ..Default::default() };
    let (model, _) = RbfModel::fit(Domain::Spatial, &set, &settings, &mut |_| {}).unwrap();
    let g = refshare::synth::hemisphere_geometry(512).unwrap();
    let l = Vec3::new(0.3, 0.4, 0.866).normalize();
    let queries: Vec<ShadingPoint> = (0..g.len())
        .filter(|&i| g.mask[i])
        .map(|i| {
            let s = g.surface[i];
            ShadingPoint { xy: [s[0] as f64, s[1] as f64], n: Vec3::from_f32(g.normal[i]), l, v: Vec3::Z }
        })
        .collect();
    let time = |f: &mut dyn FnMut()| {
        let mut t: Vec<f64> = (0..5)
            .map(|_| {
                let s = std::time::Instant::now();
                f();
                s.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        t[2]
    };
    let (pts, _) = Domain::Spatial.query_points(&queries);
    let mut vals = vec![0.0f32; pts.len() / 5 * 3];
    let t_coords = time(&mut || drop(Domain::Spatial.query_points(&queries)));
    let t_eval = time(&mut || model.rbf.evaluator.eval(&pts, &mut vals));
    let mut out = vec![[0.0f32; 3]; queries.len()];
    let t_batch = time(&mut || model.eval_batch(&queries, &mut out));
    let mut small = vec![[0.0f32; 3]; queries.len()];
    let t_tiles = time(&mut || {
        for (q, o) in queries.chunks(4096).zip(small.chunks_mut(4096)) {
            model.eval_batch(q, o)
        }
    });
    let pairs = queries.len() as f64 * 2000.0;
    println!(
        "{} queries x 2000 centres: coords {t_coords:.4} s, evaluator {t_eval:.4} s ({:.2e} pairs/s), \
         eval_batch {t_batch:.4} s, eval_batch in 4096 tiles (serial) {t_tiles:.4} s",
        queries.len(),
        pairs / t_eval
    );
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    let runs: [(&str, fn()); 4] = [
        ("s1-m-w", measure_s1_m_w),
        ("s2-metric", measure_s2_metric),
        ("render-512", measure_render_512_spatial_2000),
        ("eval-breakdown", measure_eval_batch_breakdown),
    ];
    for (name, run) in runs {
        if which == "all" || which == name {
            println!("== {name}");
            run();
        }
    }
}

//! Issue 12's speed targets (docs/multiview.md §8):
//! 1. geometry of 20 views at 512² from a 100k-triangle mesh: ≤ 2 s (BVH build included);
//! 2. a novel-view render at 512² with a 2000-centre model: ≤ 0.2 s for the whole process —
//!    measured in process (model file read + view cast + render) and, when the release binary
//!    exists, as `refshare render --camera ...` wall time.
//!
//! `cargo run --release -p refshare --example multiview_speed` prints a table with the ratio of
//! each time to its target (median of 3 runs). Run it at low load (`uptime`).

use refshare::capture::multiview;
use refshare::capture::{view_geometry, MeshBvh, SurfaceDomain};
use refshare::fitting::{FitSettings, ModelKind};
use refshare::synth::s3::{s3_camera, s3_mesh, synthesize_s3, S3Spec};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn geometry_20_views() -> (usize, f64) {
    let mesh = s3_mesh(224, Default::default()); // 2 · 224² = 100 352 triangles
    let times = (0..3)
        .map(|_| {
            let start = Instant::now();
            let bvh = MeshBvh::new(&mesh);
            for k in 0..20 {
                let cam = s3_camera(k, 20, 512).unwrap();
                view_geometry(&mesh, &bvh, &cam, 512, 512, SurfaceDomain::Uv, "bench").unwrap();
            }
            start.elapsed().as_secs_f64()
        })
        .collect();
    (mesh.triangles.len(), median(times))
}

fn novel_view() -> (f64, Option<f64>) {
    let dir = std::env::temp_dir().join(format!("refshare-mv-speed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = S3Spec {
        size: 64,
        input_views: 4,
        heldout_views: 0,
        input_lights: 8,
        test_lights: 1,
        ..S3Spec::default()
    };
    let (mut mv, _) = synthesize_s3(&spec).unwrap();
    refshare::capture::write_obj(&mv.mesh, &dir.join("object.obj")).unwrap();
    mv.source = dir.clone();
    multiview::write(&mv, &dir, "object.obj").unwrap();
    let inputs = mv
        .all_images()
        .into_iter()
        .filter(|&(v, i)| mv.views[v].capture.images[i].role == refshare::capture::ImageRole::Input)
        .collect::<Vec<_>>();
    let settings = FitSettings::new(ModelKind::Spatial).with("centres", 2000);
    let (model, _) = refshare::multiview::fit(&mv, &inputs, &settings, &mut |_| {}).unwrap();
    let path = dir.join("m.rsm");
    let prov =
        refshare::model_file::Provenance::now(dir.display().to_string(), vec![], serde_json::Value::Null, 0);
    refshare::registry::save_model(model.as_ref(), &prov, &path).unwrap();
    let light = mv.views[0].capture.images[0].light;
    let in_process = median(
        (0..3)
            .map(|_| {
                let start = Instant::now();
                let m = refshare::registry::load_model(&path).unwrap();
                let cam = refshare::capture::Pinhole::look_at(
                    refshare::core::Vec3::new(0.0, -3.0, 3.0),
                    refshare::core::Vec3::new(0.0, 0.0, 0.0),
                    refshare::core::Vec3::Z,
                    36.0,
                    512,
                    512,
                )
                .unwrap();
                let view = multiview::cast_view(&mv.mesh, &mv.bvh, "new", &cam, (512, 512), mv.domain, &dir)
                    .unwrap();
                let img = refshare::multiview::render_view(m.as_ref(), &mv, &view, &light);
                assert_eq!(img.len(), 512 * 512);
                start.elapsed().as_secs_f64()
            })
            .collect(),
    );
    let binary = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/release/refshare");
    let whole = binary.is_file().then(|| {
        median(
            (0..3)
                .map(|k| {
                    let out = dir.join(format!("r{k}.exr"));
                    let start = Instant::now();
                    let status = std::process::Command::new(&binary)
                        .args([
                            "render",
                            "--model",
                            path.to_str().unwrap(),
                            "--capture",
                            dir.to_str().unwrap(),
                        ])
                        .args([
                            "--camera",
                            "look-at:0,-3,3,0,0,0,0,0,1,36",
                            "--size",
                            "512,512",
                            "--out",
                            out.to_str().unwrap(),
                        ])
                        .output()
                        .unwrap()
                        .status;
                    assert!(status.success());
                    start.elapsed().as_secs_f64()
                })
                .collect(),
        )
    });
    let _ = std::fs::remove_dir_all(&dir);
    (in_process, whole)
}

fn main() {
    let (tris, geometry) = geometry_20_views();
    let (render, whole) = novel_view();
    println!("| measurement | seconds | target | ratio |");
    println!("|---|---|---|---|");
    println!(
        "| BVH + geometry of 20 views at 512², {tris} triangles | {geometry:.3} | 2.0 | {:.2} |",
        geometry / 2.0
    );
    println!("| novel view 512², 2000 centres: model read + cast + render (in process) | {render:.3} | 0.2 | {:.2} |", render / 0.2);
    match whole {
        Some(t) => println!("| novel view 512², 2000 centres: `refshare render --camera` whole process | {t:.3} | 0.2 | {:.2} |", t / 0.2),
        None => println!("| whole process | (build target/release/refshare first) | 0.2 | — |"),
    }
}

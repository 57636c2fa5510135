//! `refshare synth`: render a synthetic scene of docs/protocol.md (S1 sphere, S2 hemisphere, the
//! shadowing bump) and write it as a capture directory (capture.json, f32 EXR radiance, PNG
//! previews).

use anyhow::{bail, Context};
use refshare::capture::manifest;
use refshare::synth::{add_cross_polarized, provenance, synthesize, Scene, SynthSpec, S1_DEFAULT_MATERIAL};
use std::path::PathBuf;

/// Which synthetic scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SceneArg {
    /// Homogeneous unit sphere, 100×100, 10 input and 21 test lights in the x–z plane.
    S1,
    /// Spatially varying hemisphere (Cook–Torrance, roughness 0.40 → 0.08 in x), 128×128,
    /// 10 input and 40 test lights of elevation ≥ 20°.
    S2,
    /// S1's sphere and material (`--material`) under S2's lights, spread over the upper
    /// hemisphere instead of one plane: 100×100, 10 input and 40 test lights.
    Sphere,
    /// S2's material on a plate with a Gaussian bump that casts shadows on it (height 0.35,
    /// σ 0.18 on [-1, 1]²), rendered with refshare's height-field cast shadows; S2's lights.
    Bump,
    /// Multi-view crater plate (mesh with UVs, pinhole views, point lights, docs/multiview.md):
    /// 4 input + 2 held-out views of 96×96, 8 input and 4 test lights; a version-2 capture.
    S3,
    /// S3's views and lights on a deep, steep-walled bowl under a glossier Cook–Torrance
    /// (roughness 0.08–0.18): concave and glossy.
    S4,
}

/// Arguments of `refshare synth`.
#[derive(clap::Args)]
pub struct Args {
    /// The scene.
    #[arg(long, value_enum)]
    pub scene: SceneArg,
    /// S1's and sphere's material: any name `material_by_name` knows (lambertian, oren-nayar,
    /// cook-torrance, ward, lafortune, red-plastic, blue-metallic-paint and the other MERL fits).
    /// Default blue-metallic-paint.
    #[arg(long)]
    pub material: Option<String>,
    /// Image side in pixels (default: 100 for s1 and sphere, 128 for s2 and bump).
    #[arg(long)]
    pub size: Option<usize>,
    /// Number of input images (default 10).
    #[arg(long)]
    pub lights: Option<usize>,
    /// Number of test images (default: 21 for s1, 40 for sphere, s2 and bump).
    #[arg(long)]
    pub test_lights: Option<usize>,
    /// Seed for the scene's random choices (S2, sphere, bump: the rotation of the light spirals).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// S3: input views [default: 4].
    #[arg(long)]
    pub views: Option<usize>,
    /// S3: held-out views (test images only) [default: 2].
    #[arg(long = "heldout-views")]
    pub heldout_views: Option<usize>,
    /// S1, sphere, S2, bump: give every image its cross-polarized exposure (the material's
    /// diffuse part under the same light; docs/capture-format.md, "Polarization pairs").
    #[arg(long)]
    pub cross_polarized: bool,
    /// Output capture directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Write into an existing non-empty directory (files of the same names are replaced; other
    /// files are left alone).
    #[arg(long)]
    pub force: bool,
}

/// Run `refshare synth`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let multiview = matches!(args.scene, SceneArg::S3 | SceneArg::S4);
    if !multiview && (args.views.is_some() || args.heldout_views.is_some()) {
        bail!("--views and --heldout-views apply to --scene s3 and s4");
    }
    let mut spec = match args.scene {
        SceneArg::S3 | SceneArg::S4 => {
            if args.material.is_some() {
                bail!("--material: S3's and S4's materials are fixed (docs/multiview.md); --material applies to s1");
            }
            if args.cross_polarized {
                bail!("--cross-polarized applies to single-view scenes (s1, s2, bump); multi-view captures have no polarization pairs");
            }
            if !args.force && is_non_empty_dir(&args.out)? {
                bail!(
                    "{}: directory exists and is not empty (use --force to write into it)",
                    args.out.display()
                );
            }
            return synth_s3(&args);
        }
        SceneArg::S1 => SynthSpec::s1(args.material.as_deref().unwrap_or(S1_DEFAULT_MATERIAL)),
        SceneArg::Sphere => SynthSpec::sphere(args.material.as_deref().unwrap_or(S1_DEFAULT_MATERIAL)),
        SceneArg::S2 | SceneArg::Bump => {
            if let Some(material) = &args.material {
                bail!(
                    "--material {material}: S2's material is fixed (docs/protocol.md); --material applies to s1"
                );
            }
            let scene = if args.scene == SceneArg::Bump { Scene::Bump } else { Scene::S2 };
            SynthSpec { scene, ..SynthSpec::s2() }
        }
    };
    spec.size = args.size.unwrap_or(spec.size);
    spec.input_lights = args.lights.unwrap_or(spec.input_lights);
    spec.test_lights = args.test_lights.unwrap_or(spec.test_lights);
    spec.seed = args.seed;

    if !args.force && is_non_empty_dir(&args.out)? {
        bail!("{}: directory exists and is not empty (use --force to write into it)", args.out.display());
    }
    let (mut capture, model) = synthesize(&spec)?;
    if args.cross_polarized {
        add_cross_polarized(&spec, &mut capture)?;
    }
    manifest::write(&capture, &args.out, provenance(&spec, model.as_ref()))
        .with_context(|| format!("writing the capture to {}", args.out.display()))?;

    let mask = &capture.geometry.mask;
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for im in &capture.images {
        for (p, _) in im.pixels.iter().zip(mask).filter(|(_, &m)| m) {
            for &c in p {
                lo = lo.min(c);
                hi = hi.max(c);
            }
        }
    }
    let material = match &spec.scene {
        Scene::S1 { material } | Scene::Sphere { material } => format!(" ({material})"),
        Scene::S2 | Scene::Bump => String::new(),
    };
    println!(
        "{}{material}: {}x{}, {} input + {} test images, radiance {lo:.4}..{hi:.4} over {} mask pixels, model {} -> {}",
        spec.scene.id(),
        capture.width(),
        capture.height(),
        spec.input_lights,
        spec.test_lights,
        capture.geometry.mask_count(),
        model.name(),
        args.out.display()
    );
    Ok(())
}

/// True when `dir` exists and has any entry; an existing non-directory is an error.
fn is_non_empty_dir(dir: &std::path::Path) -> anyhow::Result<bool> {
    match std::fs::read_dir(dir) {
        Ok(mut entries) => Ok(entries.next().is_some()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e).with_context(|| format!("{}: cannot use as the output directory", dir.display())),
    }
}

/// `refshare synth --scene s3`: write the multi-view scene (mesh `object.obj`, views, images).
fn synth_s3(args: &Args) -> anyhow::Result<()> {
    let d = refshare::synth::s3::S3Spec::default();
    let spec = refshare::synth::s3::S3Spec {
        size: args.size.unwrap_or(d.size),
        input_views: args.views.unwrap_or(d.input_views),
        heldout_views: args.heldout_views.unwrap_or(d.heldout_views),
        input_lights: args.lights.unwrap_or(d.input_lights),
        test_lights: args.test_lights.unwrap_or(d.test_lights),
        cells: d.cells,
        seed: args.seed,
        shape: match args.scene {
            SceneArg::S4 => refshare::synth::s3::S3Shape::Bowl,
            _ => refshare::synth::s3::S3Shape::Crater,
        },
    };
    let start = std::time::Instant::now();
    let (mut mv, model) = refshare::synth::s3::synthesize_s3(&spec)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    refshare::capture::write_obj(&mv.mesh, &args.out.join("object.obj"))?;
    mv.source = args.out.clone();
    refshare::capture::multiview::write(&mv, &args.out, "object.obj")?;
    let images: usize = mv.views.iter().map(|v| v.capture.images.len()).sum();
    println!(
        "{}: {} input + {} held-out views of {}x{}, {images} images ({} input lights, {} test lights), mesh {} triangles, model {} -> {} ({:.1} s)",
        if spec.shape == refshare::synth::s3::S3Shape::Bowl { "s4" } else { "s3" },
        spec.input_views,
        spec.heldout_views,
        spec.size,
        spec.size,
        spec.input_lights,
        spec.test_lights,
        mv.mesh.triangles.len(),
        model.name(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

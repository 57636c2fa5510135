//! What a new user trips over, tried through the `refshare` binary as a new user would: help that
//! shows defaults, exit codes, suggestions, settings a kind does not take, regions, warnings for
//! a model used on the wrong capture, metrics that do not depend on the reader, the memory
//! estimate, dark test images, progress without a terminal, and bringing one's own photos.

use refshare::capture::{image_io, load_capture, manifest};
use refshare::registry::{self, FitSettings, ModelKind};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn refshare(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_refshare"))
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .expect("the refshare binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 test path")
}

fn text(out: &Output) -> (String, String) {
    (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn ok(args: &[&str]) -> (String, String) {
    let out = refshare(args);
    let (o, e) = text(&out);
    assert!(out.status.success(), "refshare {args:?} failed:\n{o}\n{e}");
    (o, e)
}

/// A failure with exit status 1 and one `error:` line (progress lines aside) holding `expect`.
fn fails(args: &[&str], expect: &[&str]) -> String {
    let out = refshare(args);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(1), "refshare {args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('[')).collect();
    assert_eq!(lines.len(), 1, "refshare {args:?}: {err}");
    for e in expect {
        assert!(
            lines[0].starts_with("error: ") && lines[0].contains(e),
            "refshare {args:?}: lacks {e:?}: {err}"
        );
    }
    lines[0].to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("refshare-new-user-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small S2 capture: 4 inputs, 2 tests, 20×20.
fn s2(dir: &Path) -> PathBuf {
    let cap = dir.join("s2");
    ok(&["synth", "--scene", "s2", "--size", "20", "--lights", "4", "--test-lights", "2", "--out", s(&cap)]);
    cap
}

fn mini_ball() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/diligent-ball-mini")
}

#[test]
fn fit_help_shows_the_library_defaults() {
    let (help, _) = ok(&["fit", "--help"]);
    let spatial = registry::resolved_settings(&FitSettings::new(ModelKind::Spatial)).unwrap();
    let lafortune = registry::resolved_settings(&FitSettings::new(ModelKind::Lafortune)).unwrap();
    for (flag, value) in [
        ("--centres", spatial["centres"].to_string()),
        ("--m-xy", spatial["m_xy"].to_string()),
        ("--m-w", spatial["m_w"].to_string()),
        ("--smoothing", "0".to_string()),
        ("--lobes", lafortune["lobes"].to_string()),
    ] {
        let para =
            help.split("\n\n").find(|p| p.contains(&format!("{flag} <"))).unwrap_or_else(|| panic!("{flag}"));
        assert!(
            para.contains(&format!("[default: {value}]")),
            "{flag}: expected default {value} in:\n{para}"
        );
    }
    assert_eq!(spatial["smoothing"], 0.0);
}

#[test]
fn usage_errors_exit_2_with_a_suggestion_and_failures_exit_1_with_one_line() {
    let dir = scratch("exit");
    let cap = s2(&dir);
    let out = refshare(&["fit", "--capture", s(&cap), "--model", "spatail", "--out", s(&dir.join("m.rsm"))]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("a similar value exists: 'spatial'"), "{err}");
    // Any case is accepted.
    ok(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "Spatial",
        "--centres",
        "20",
        "--out",
        s(&dir.join("m.rsm")),
    ]);
    fails(
        &["fit", "--capture", s(&dir.join("nope")), "--model", "spatial", "--out", s(&dir.join("n.rsm"))],
        &["nope"],
    );
    // `capture new` without a choice of inputs is a usage error too.
    let out = refshare(&["capture", "new", "--from", s(&cap), "--out", s(&dir.join("c"))]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--k") && err.contains("--inputs"), "{err}");
}

#[test]
fn a_setting_the_kind_does_not_take_is_an_error_naming_it() {
    let dir = scratch("settings");
    let cap = s2(&dir);
    let out = dir.join("m.rsm");
    fails(
        &["fit", "--capture", s(&cap), "--model", "spatial", "--lobes", "4", "--out", s(&out)],
        &["--lobes", "spatial", "--centres"],
    );
    fails(
        &["fit", "--capture", s(&cap), "--model", "homogeneous", "--m-xy", "0.3", "--out", s(&out)],
        &["--m-xy"],
    );
    fails(
        &["fit", "--capture", s(&cap), "--model", "ward", "--centres", "100", "--out", s(&out)],
        &["--centres"],
    );
    // A `--set` key is answered with the kind's `--set` keys.
    let e = fails(
        &["fit", "--capture", s(&cap), "--model", "spatial", "--set", "foo=1", "--out", s(&out)],
        &["--set foo", "its --set keys", "m_xy"],
    );
    assert!(!e.contains("--m-xy"), "{e}");
    assert!(!out.exists());
}

#[test]
fn regions_take_a_label_map_and_say_so() {
    let dir = scratch("regions");
    let cap = s2(&dir);
    let out = dir.join("r.rsm");
    // Without a label map the materials are found by clustering, and --labels-out shows them.
    let found = dir.join("found.png");
    let (o, e) = ok(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "regions",
        "--set",
        "segments=2",
        "--labels-out",
        s(&found),
        "--out",
        s(&dir.join("found.rsm")),
    ]);
    assert!(e.contains("segmenting into 2 materials") && o.contains("label map, labels 0..1"), "{o}\n{e}");
    fails(
        &[
            "fit",
            "--capture",
            s(&cap),
            "--model",
            "regions",
            "--set",
            "segments=0",
            "--out",
            s(&dir.join("z.rsm")),
        ],
        &["segments", "1 to 255"],
    );
    let (w, h, found_labels) = image_io::read_labels(&found).unwrap();
    assert_eq!((w, h), (20, 20));
    assert!(found_labels.iter().all(|&l| l < 2));
    fails(
        &[
            "fit",
            "--capture",
            s(&cap),
            "--model",
            "spatial",
            "--labels-out",
            s(&found),
            "--out",
            s(&dir.join("x.rsm")),
        ],
        &["--labels-out", "regions only"],
    );
    let labels = dir.join("labels.png");
    let halves: Vec<u8> = (0..400).map(|i| u8::from(i % 20 >= 10)).collect();
    image_io::write_labels_png(&labels, 20, 20, &halves).unwrap();
    let args = ["--region-model", "homogeneous", "--centres", "30", "--out", s(&out)];
    let (o, _) =
        ok(&[&["fit", "--capture", s(&cap), "--model", "regions", "--regions", s(&labels)][..], &args]
            .concat());
    assert!(o.contains("regions"), "{o}");
    let (info, _) = ok(&["info", s(&out)]);
    assert!(info.contains("regions") && info.contains("0:") && info.contains("1:"), "{info}");
    let small = dir.join("small.png");
    image_io::write_labels_png(&small, 4, 4, &[0; 16]).unwrap();
    fails(
        &[
            "fit",
            "--capture",
            s(&cap),
            "--model",
            "regions",
            "--regions",
            s(&small),
            "--out",
            s(&dir.join("x.rsm")),
        ],
        &["small.png", "4x4"],
    );
}

#[test]
fn an_image_name_without_its_extension_gets_a_suggestion() {
    let dir = scratch("names");
    let cap = s2(&dir);
    fails(
        &[
            "fit",
            "--capture",
            s(&cap),
            "--inputs",
            "input-00",
            "--model",
            "lambertian",
            "--out",
            s(&dir.join("m.rsm")),
        ],
        &["input-00", "did you mean `input-00.exr`"],
    );
}

#[test]
fn experiment_er_without_data_names_the_flag_and_leaves_nothing() {
    let dir = scratch("er");
    let out = dir.join("out");
    fails(&["experiment", "ER", "--data", s(&dir.join("missing")), "--out", s(&out)], &["--data", "missing"]);
    assert!(!out.exists(), "no empty output folder");
}

#[test]
fn a_model_used_on_another_capture_or_its_own_inputs_is_warned_about() {
    let dir = scratch("warnings");
    let cap = s2(&dir);
    let model = dir.join("m.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&model)]);
    let other = dir.join("other");
    ok(&[
        "synth",
        "--scene",
        "s2",
        "--size",
        "24",
        "--lights",
        "2",
        "--test-lights",
        "1",
        "--out",
        s(&other),
    ]);
    let (_, err) = ok(&["eval", "--model", s(&model), "--capture", s(&other)]);
    assert!(err.contains("warning:") && err.contains("20x20") && err.contains("24x24"), "{err}");
    let (_, err) =
        ok(&["eval", "--model", s(&model), "--capture", s(&cap), "--images", "input-00.exr,test-00.exr"]);
    assert!(
        err.contains("warning:") && err.contains("input-00.exr") && !err.contains("test-00.exr,"),
        "{err}"
    );
    let (_, err) = ok(&["eval", "--model", s(&model), "--capture", s(&cap)]);
    assert!(!err.contains("warning:"), "{err}");
}

#[test]
fn render_refuses_a_light_below_every_normal_and_names_the_light_it_used() {
    let dir = scratch("render");
    let cap = s2(&dir);
    let model = dir.join("m.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&model)]);
    let out = dir.join("r.exr");
    fails(
        &["render", "--model", s(&model), "--capture", s(&cap), "--light", "0,0,-1", "--out", s(&out)],
        &["--light", "below the horizon"],
    );
    assert!(!out.exists());
    let (o, _) =
        ok(&["render", "--model", s(&model), "--capture", s(&cap), "--light", "0,0,1", "--out", s(&out)]);
    assert!(o.contains("directional light towards (0, 0, 1)"), "{o}");
    // A view the synthetic hemisphere cannot be seen from: named by its flag, without Rust's
    // debug formatting.
    let e = fails(
        &[
            "render",
            "--model",
            s(&model),
            "--capture",
            s(&cap),
            "--view",
            "0,0,-1",
            "--out",
            s(&dir.join("v.exr")),
        ],
        &["--view", "(0, 0, -1)", "seen from above"],
    );
    assert!(!e.contains("Vec3"), "{e}");
}

#[test]
fn the_same_photographs_score_the_same_through_either_reader() {
    // The mini ball as DiLiGenT gives it (pixels divided by the light intensities) and as a
    // manifest that keeps the intensities in the lights (pixels as photographed).
    let dir = scratch("readers");
    let mut raw = load_capture(&mini_ball()).unwrap();
    let intensities: Vec<[f32; 3]> = std::fs::read_to_string(mini_ball().join("light_intensities.txt"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f32> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    for (im, k) in raw.images.iter_mut().zip(&intensities) {
        im.light.intensity = *k;
        im.pixels = im.pixels.iter().map(|p| [p[0] * k[0], p[1] * k[1], p[2] * k[2]]).collect();
        im.saturation = im.saturation.map(|s| [s[0] * k[0], s[1] * k[1], s[2] * k[2]]);
    }
    let manifest_dir = dir.join("manifest");
    manifest::write(&raw, &manifest_dir, serde_json::Value::Null).unwrap();
    let model = dir.join("m.rsm");
    ok(&["fit", "--capture", s(&mini_ball()), "--k", "5", "--model", "lambertian", "--out", s(&model)]);
    let score = |cap: &Path, images: &str| {
        let (o, _) = ok(&["eval", "--model", s(&model), "--capture", s(cap), "--images", images, "--json"]);
        let v: serde_json::Value = serde_json::from_str(&o).unwrap();
        (v["report"]["relative_rms"].as_f64().unwrap(), v["report"]["psnr"].as_f64().unwrap())
    };
    let (a_rms, a_psnr) = score(&mini_ball(), "001.png,019.png,067.png");
    let (b_rms, b_psnr) = score(&manifest_dir, "001.exr,019.exr,067.exr");
    assert!(
        (a_rms - b_rms).abs() < 1e-5 && (a_psnr - b_psnr).abs() < 1e-3,
        "{a_rms} {a_psnr} vs {b_rms} {b_psnr}"
    );
}

#[test]
fn the_memory_estimate_is_within_1_5x_of_the_measured_peak() {
    let dir = scratch("memory");
    let cap = dir.join("s2");
    ok(&["synth", "--scene", "s2", "--size", "96", "--out", s(&cap)]);
    let (o, _) = ok(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "spatial",
        "--centres",
        "1500",
        "--out",
        s(&dir.join("m.rsm")),
    ]);
    let mib = |line: &str, after: &str| -> f64 {
        let t = line.split(after).nth(1).unwrap().trim();
        let (v, unit) = t.split_once(' ').unwrap();
        let v: f64 = v.parse().unwrap();
        v * match &unit[..3] {
            "KiB" => 1.0 / 1024.0,
            "MiB" => 1.0,
            "GiB" => 1024.0,
            _ => panic!("{unit}"),
        }
    };
    // Estimate and peak of one fit's output; the peak includes the process's own baseline (the
    // binary, its libraries, thread stacks), which a tiny fit measures and is taken off.
    let split = |o: &str| {
        let est_line = o.lines().find(|l| l.contains("memory estimate")).unwrap();
        let samples = mib(est_line, "samples ");
        let dense = mib(est_line.split(" + ").nth(1).unwrap(), "dense system ");
        let peak = mib(o.lines().find(|l| l.contains("peak memory")).unwrap(), "(resident): ");
        (samples + dense, peak)
    };
    let tiny = dir.join("tiny");
    ok(&["synth", "--scene", "s2", "--size", "16", "--lights", "4", "--test-lights", "1", "--out", s(&tiny)]);
    let (t, _) = ok(&[
        "fit",
        "--capture",
        s(&tiny),
        "--model",
        "spatial",
        "--centres",
        "20",
        "--out",
        s(&dir.join("t.rsm")),
    ]);
    let (tiny_est, tiny_peak) = split(&t);
    let baseline = tiny_peak - tiny_est;
    let (est, peak) = split(&o);
    let ratio = est / (peak - baseline);
    assert!(
        (1.0 / 1.5..=1.5).contains(&ratio),
        "estimate {est} MiB vs peak {peak} MiB less the process's baseline {baseline} MiB:\n{o}"
    );
}

#[test]
fn a_dark_test_image_is_a_valid_measurement() {
    let dir = scratch("dark");
    let cap = dir.join("s1");
    ok(&["synth", "--scene", "s1", "--size", "24", "--out", s(&cap)]);
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&dir.join("m.rsm"))]);
    ok(&["eval", "--model", s(&dir.join("m.rsm")), "--capture", s(&cap)]);
}

#[test]
fn progress_is_a_line_per_stage_without_a_terminal() {
    let dir = scratch("progress");
    let cap = s2(&dir);
    let (_, err) = ok(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "spatial",
        "--centres",
        "20",
        "--out",
        s(&dir.join("m.rsm")),
    ]);
    assert!(err.lines().any(|l| l == "[spatial] extracting samples"), "{err}");
}

#[test]
fn own_photos_become_a_capture_with_roles() {
    // The mini ball's photographs, its .mat normals and a lights table written by hand — with
    // absolute paths, and intensities kept in the table.
    let dir = scratch("photos");
    let mini = mini_ball();
    let dirs = std::fs::read_to_string(mini.join("light_directions.txt")).unwrap();
    let ints = std::fs::read_to_string(mini.join("light_intensities.txt")).unwrap();
    let names = std::fs::read_to_string(mini.join("filenames.txt")).unwrap();
    let mut table = String::from("# file x y z r g b\n");
    for ((n, d), i) in names.lines().zip(dirs.lines()).zip(ints.lines()) {
        table += &format!("{} {d} {i}\n", s(&mini.join(n)));
    }
    let lights = dir.join("lights.txt");
    std::fs::write(&lights, table).unwrap();
    let out = dir.join("capture");
    let (o, _) = ok(&[
        "capture",
        "new",
        "--photos",
        s(&dir),
        "--lights",
        s(&lights),
        "--normals",
        s(&mini.join("Normal_gt.mat")),
        "--mask",
        s(&mini.join("mask.png")),
        "--k",
        "5",
        "--out",
        s(&out),
    ]);
    assert!(o.contains("5 input, 3 test"), "{o}");
    let photos = load_capture(&out).unwrap();
    let ball = load_capture(&mini).unwrap();
    assert_eq!(photos.geometry.normal, ball.geometry.normal);
    for (a, b) in photos.images.iter().zip(&ball.images) {
        assert_eq!(a.pixels, b.pixels, "{}", a.name);
        assert_eq!(a.saturation, b.saturation, "{}", a.name);
    }
    // Fit and evaluate with the roles it wrote, no --inputs needed.
    ok(&["fit", "--capture", s(&out), "--model", "lambertian", "--out", s(&dir.join("m.rsm"))]);
    ok(&["eval", "--model", s(&dir.join("m.rsm")), "--capture", s(&out)]);
    // From a DiLiGenT folder directly.
    let (o, _) = ok(&["capture", "new", "--from", s(&mini), "--k", "3", "--out", s(&dir.join("from"))]);
    assert!(o.contains("3 input, 5 test"), "{o}");
    fails(
        &["capture", "new", "--from", s(&mini), "--k", "3", "--out", s(&dir.join("from"))],
        &["--out", "--force"],
    );
}

#[test]
fn render_takes_an_environment_map_and_refuses_bad_ones() {
    let dir = scratch("envmap");
    let cap = s2(&dir);
    let model = dir.join("m.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&model)]);
    let sky = dir.join("sky.exr");
    image_io::write_exr(&sky, 16, 8, &vec![[1.0, 1.0, 1.0]; 128]).unwrap();
    let out = dir.join("lit.exr");
    let args = ["render", "--model", s(&model), "--capture", s(&cap), "--envmap", s(&sky), "--samples", "8"];
    let (o, _) = ok(&[&args[..], &["--rotate", "-30", "--out", s(&out)]].concat());
    assert!(o.contains("under the environment") && o.contains("rotated -30°"), "{o}");
    let img = image_io::read_image(&out, refshare::capture::Encoding::Linear).unwrap();
    assert!(img.pixels.iter().any(|p| p[0] > 0.0), "the object is lit");
    // auto's pilot says what it measured: 8 samples cost less than a transfer's ~2048 queries.
    assert!(o.contains("--method auto chose sampling (pilot of") && o.contains("queries per pixel"), "{o}");
    let (o, _) = ok(&[&args[..], &["--method", "sampled", "--out", s(&dir.join("sampled.exr"))]].concat());
    assert!(o.contains("8 samples per pixel") && !o.contains("auto chose"), "{o}");
    // The transfer under a constant sky: albedo × L, noise-free (the library's tests hold auto's
    // choice of it to a constant map where it is exact and cheaper).
    let (o, _) = ok(&[&args[..7], &["--method", "transfer", "--out", s(&dir.join("t.exr"))]].concat());
    assert!(o.contains("SH transfer of order 8") && !o.contains("auto chose"), "{o}");
    let relit = image_io::read_image(&dir.join("t.exr"), refshare::capture::Encoding::Linear).unwrap();
    let sampled =
        image_io::read_image(&dir.join("sampled.exr"), refshare::capture::Encoding::Linear).unwrap();
    let mean = |img: &image_io::RgbImage| {
        let lit: Vec<f32> = img.pixels.iter().filter(|p| p[1] > 0.0).map(|p| p[1]).collect();
        lit.iter().sum::<f32>() / lit.len() as f32
    };
    let (t, m) = (mean(&relit), mean(&sampled));
    assert!((t / m - 1.0).abs() < 0.02, "transfer {t} vs sampled {m}: the same mean radiance");
    let wide = dir.join("wide.exr");
    image_io::write_exr(&wide, 24, 8, &vec![[1.0, 1.0, 1.0]; 192]).unwrap();
    let x = dir.join("x.exr");
    let bad = ["render", "--model", s(&model), "--capture", s(&cap), "--out", s(&x)];
    fails(&[&bad[..], &["--envmap", s(&wide)]].concat(), &["wide.exr", "2:1"]);
    fails(&[&bad[..], &["--envmap", s(&dir.join("sky.png"))]].concat(), &["OpenEXR"]);
    let usage = refshare(&[&bad[..], &["--rotate", "10"]].concat());
    assert_eq!(usage.status.code(), Some(2), "--rotate without --envmap is a usage error");
}

#[test]
fn the_model_file_records_every_setting_filled_in() {
    let dir = scratch("params");
    let model = dir.join("m.rsm");
    ok(&["fit", "--capture", s(&mini_ball()), "--k", "5", "--model", "diffuse-base", "--out", s(&model)]);
    let file = refshare::model_file::ModelFile::load(&model).unwrap();
    let params = file.provenance.settings["params"].as_object().expect("params recorded").clone();
    assert!(!params.is_empty());
    for (key, value) in &params {
        assert!(!value.is_null(), "provenance.settings.params.{key} is null: {params:?}");
    }
    assert_eq!(params["albedo"], "per-pixel");
}

/// The fit report's sample line adds up: every pixel considered is kept or excluded for one
/// reason, cast shadows included (they were left out of the line and showed only in a note).
#[test]
fn the_fit_reports_sample_counts_add_up_cast_shadows_included() {
    let dir = scratch("counts");
    let out = dir.join("m.rsm");
    let ball = mini_ball();
    let (stdout, _) =
        ok(&["fit", "--capture", s(&ball), "--model", "diffuse-base", "--k", "5", "--out", s(&out)]);
    let line = stdout.lines().find(|l| l.starts_with("samples: ")).expect("a samples line");
    let number = |after: &str| -> usize {
        let at = line.find(after).unwrap_or_else(|| panic!("{after:?} in {line}")) + after.len();
        line[at..].chars().take_while(char::is_ascii_digit).collect::<String>().parse().unwrap()
    };
    let kept = number("samples: ");
    let considered = number("kept of ");
    let excluded: usize =
        ["masked ", "shadowed ", "cast shadow ", "saturated ", "dark ", "non-finite ", "outliers "]
            .iter()
            .map(|w| number(w))
            .sum();
    assert_eq!(kept + excluded, considered, "{line}");
    assert!(number("cast shadow ") > 0, "the ball's diffuse-base fit leaves cast shadows out: {line}");
}

/// `relight` and `render --envmap` give the same image the same automatic preview exposure
/// (relight took the brightest channel's percentile, render the luminance's).
#[test]
fn relight_and_render_envmap_expose_the_same_sky_alike() {
    let dir = scratch("exposure");
    let cap = s2(&dir);
    let (model, sky, t) = (dir.join("m.rsm"), dir.join("sky.exr"), dir.join("t.rst"));
    ok(&["fit", "--capture", s(&cap), "--model", "lambertian", "--out", s(&model)]);
    ok(&["sky", "--height", "32", "--out", s(&sky)]);
    let exposure = |stdout: &str| -> String {
        let at = stdout.find("(preview exposure ").unwrap_or_else(|| panic!("no exposure in {stdout}"));
        stdout[at..].split(')').next().unwrap().to_string()
    };
    let rendered = dir.join("r.exr");
    let (out, _) = ok(&[
        "render",
        "--model",
        s(&model),
        "--capture",
        s(&cap),
        "--envmap",
        s(&sky),
        "--method",
        "transfer",
        "--out",
        s(&rendered),
    ]);
    ok(&["transfer", "--model", s(&model), "--capture", s(&cap), "--out", s(&t)]);
    let (relit, _) =
        ok(&["relight", "--transfer", s(&t), "--envmap", s(&sky), "--out", s(&dir.join("l.exr"))]);
    assert_eq!(exposure(&out), exposure(&relit), "render:\n{out}\nrelight:\n{relit}");
}

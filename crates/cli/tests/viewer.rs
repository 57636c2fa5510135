//! `refshare view` in a real browser: headless Chromium (SwiftShader's WebGL2, no GPU needed)
//! loads the page with a light and exposure in the URL and takes a screenshot, which must match
//! `refshare render`'s PNG of the same light and exposure within 2/255 per channel at ≥ 99 % of
//! the object's pixels, for every kind with a GPU form, and with cast shadows on the `bump` scene
//! and (when `../shared/data` is beside the repository) on the real DiLiGenT cat. Bad inputs to
//! `view` are clear errors. On a multi-view capture the mesh page, at a camera that is none of
//! the capture's views, must match `render --camera` the same way, cast shadows included.
//!
//! Needs `chromium` (Debian: `scripts/setup-browser.sh`); `REFSHARE_CHROMIUM` names another
//! binary; `REFSHARE_SKIP_BROWSER=1` skips the browser part (docs/viewer.md).
//! `REFSHARE_VIEWER_SCREENSHOT=PATH` keeps the first screenshot (docs/img/viewer.png).

mod common;
use common::{fails, ok, s, scratch};
use refshare::capture::image_io;
use std::path::{Path, PathBuf};
use std::process::Command;

const SIZE: usize = 64;
const LIGHT: &str = "0.3,0.4,0.866";

/// The browser, or `None` when the test is told to skip it. Missing without the opt-out: a
/// failure that says how to install it.
/// Say why a test is skipped past the harness's capture of `eprintln!`, so that the skip shows in
/// the run's output instead of passing silently.
fn skip(reason: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{reason}");
}

fn chromium() -> Option<PathBuf> {
    if std::env::var("REFSHARE_SKIP_BROWSER").is_ok_and(|v| v == "1") {
        skip(format_args!("REFSHARE_SKIP_BROWSER=1: skipping the browser test"));
        return None;
    }
    let named = std::env::var("REFSHARE_CHROMIUM").ok().map(PathBuf::from);
    let found = named.or_else(|| {
        ["chromium", "chromium-browser", "google-chrome"].iter().find_map(|name| {
            std::env::var_os("PATH")
                .and_then(|paths| std::env::split_paths(&paths).map(|p| p.join(name)).find(|p| p.is_file()))
        })
    });
    match found {
        Some(p) => Some(p),
        None => panic!(
            "the viewer test needs headless Chromium: run scripts/setup-browser.sh (apt-get install -y chromium), \
             set REFSHARE_CHROMIUM=/path/to/chromium, or skip it with REFSHARE_SKIP_BROWSER=1"
        ),
    }
}

/// Screenshot of `page` with `hash` (`light=…&exposure=…`), the top-left `width × height` pixels.
fn screenshot(
    browser: &Path,
    page: &Path,
    hash: &str,
    out: &Path,
    (width, height): (usize, usize),
) -> Vec<[u8; 3]> {
    // At scale 1, so that the screenshot's pixels are the canvas's.
    let url = format!("file://{}#{hash}&scale=1", page.canonicalize().unwrap().display());
    let status = Command::new(browser)
        .args(["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        .args(["--hide-scrollbars", "--virtual-time-budget=30000"])
        .arg(format!("--window-size={},{}", width + 700, height.max(300)))
        .arg(format!("--screenshot={}", out.display()))
        .arg(&url)
        .output()
        .expect("chromium runs");
    assert!(out.is_file(), "no screenshot from {url}: {}", String::from_utf8_lossy(&status.stderr));
    let img = image_io::read_image(out, image_io::Encoding::Linear).unwrap();
    (0..width * height).map(|i| code8(img.pixels[(i / width) * img.width + i % width])).collect()
}

fn code8(p: [f32; 3]) -> [u8; 3] {
    p.map(|c| (c * 255.0).round() as u8)
}

/// Fit `kind` with `flags` to `cap`, write its page; the page must load nothing from anywhere.
fn fit_and_view(dir: &Path, cap: &Path, kind: &str, flags: &[&str]) -> (PathBuf, PathBuf) {
    fit_and_view_as(dir, cap, kind, kind, flags)
}

/// As [`fit_and_view`], the files named `name` (two fits of one kind in one folder).
fn fit_and_view_as(dir: &Path, cap: &Path, name: &str, kind: &str, flags: &[&str]) -> (PathBuf, PathBuf) {
    let model = dir.join(format!("{name}.rsm"));
    ok(&[&["fit", "--capture", s(cap), "--model", kind][..], flags, &["--out", s(&model)]].concat());
    let page = view_page(dir, cap, name, &model);
    (model, page)
}

/// The page of `model` at `cap`; it must load nothing from anywhere.
fn view_page(dir: &Path, cap: &Path, kind: &str, model: &Path) -> PathBuf {
    let page = dir.join(format!("{kind}.html"));
    ok(&["view", "--model", s(model), "--capture", s(cap), "--out", s(&page)]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !html.contains("http://") && !html.contains("https://") && !html.contains("<script src"),
        "{kind}: the page loads something"
    );
    page
}

/// `refshare render` of `model` at `cap` with `flags`, written to `png` and read back as 8-bit codes.
fn rendered(model: &Path, cap: &Path, flags: &[&str], png: &Path) -> Vec<[u8; 3]> {
    ok(&[&["render", "--model", s(model), "--capture", s(cap)][..], flags, &["--out", s(png)]].concat());
    image_io::read_image(png, image_io::Encoding::Linear).unwrap().pixels.into_iter().map(code8).collect()
}

/// Fraction of mask pixels within 2/255 in every channel, and the largest difference.
fn agreement(got: &[[u8; 3]], want: &[[u8; 3]], mask: &[bool]) -> (f64, u8) {
    let (mut close, mut total, mut worst) = (0usize, 0usize, 0u8);
    for ((g, w), &m) in got.iter().zip(want).zip(mask) {
        if !m {
            continue;
        }
        let d = (0..3).map(|k| g[k].abs_diff(w[k])).max().unwrap();
        worst = worst.max(d);
        total += 1;
        close += usize::from(d <= 2);
    }
    (close as f64 / total as f64, worst)
}

#[test]
fn the_viewer_matches_render_in_a_real_browser_for_every_gpu_kind() {
    let dir = scratch("viewer");
    let cap = dir.join("s2");
    let size = SIZE.to_string();
    ok(&["synth", "--scene", "s2", "--size", &size, "--lights", "8", "--test-lights", "2", "--out", s(&cap)]);
    let (object, _) = Object::of(&cap);
    let browser = chromium();
    let kinds: &[(&str, &[&str])] = &[
        ("spatial", &["--centres", "300"]),
        ("homogeneous", &["--centres", "200"]),
        ("albedo", &["--centres", "300"]),
        ("lambertian", &[]),
        ("diffuse-base", &["--cast-shadows", "off"]),
        ("ward", &[]),
        ("cook-torrance", &["--per-point"]),
        ("lafortune", &["--lobes", "2"]),
        ("hybrid", &["--cast-shadows", "off", "--set", "base={\"centres\":200}"]),
        ("single-image", &["--centres", "300"]),
        // Two clustered materials, a diffuse-base model each: every pixel takes its region's RBF.
        ("regions", &["--set", "region_settings={\"centres\":150}"]),
    ];
    for (i, (kind, flags)) in kinds.iter().enumerate() {
        let exposure = if i % 2 == 0 { "2" } else { "3.5" };
        let shot =
            matches_render(browser.as_deref(), &dir, &cap, &object, kind, Model::Fit(flags), LIGHT, exposure);
        if let (0, Some(shot), Ok(keep)) = (i, shot, std::env::var("REFSHARE_VIEWER_SCREENSHOT")) {
            std::fs::copy(shot.path, keep).unwrap();
        }
    }
    // The dichromatic model from a diffuse/specular pair (S2 for both, which `fit` does not
    // offer): separated by colour, grey S2's specular RBF would be zero and test nothing.
    let pair = dir.join("dichromatic-pair.rsm");
    let capture = refshare::capture::load_capture(&cap).unwrap();
    let inputs = capture.with_role(refshare::capture::ImageRole::Input);
    let kind = refshare::registry::ModelKind::Dichromatic;
    let settings = refshare::registry::FitSettings::new(kind).with("centres", 300);
    let (fitted, _) =
        refshare::sharing::dichromatic::fit_pair(&capture, &capture, &inputs, &settings, &mut |_| {})
            .unwrap();
    fitted.to_file().save(&pair).unwrap();
    matches_render(browser.as_deref(), &dir, &cap, &object, "dichromatic", Model::File(&pair), LIGHT, "2");
    // The diffuse base with its residual's scale set by hand far from 1 (0 to 3 across the
    // surface): the pages read it from the maps' alpha, and S2's own fit keeps it near 1.
    let scaled = dir.join("diffuse-base-scaled.rsm");
    let settings = refshare::registry::FitSettings::new(refshare::registry::ModelKind::DiffuseBase);
    let (fitted, _) = refshare::registry::fit(&capture, &inputs, &settings, &mut |_| {}).unwrap();
    let mut model = refshare::sharing::diffuse_base::DiffuseBaseModel::from_file(&fitted.to_file()).unwrap();
    let scale = model.residual_scale.as_mut().expect("fitted with the scale");
    let width = scale.grid.width;
    for (t, s) in scale.texels.iter_mut().enumerate() {
        *s = 3.0 * (t % width) as f32 / width as f32;
    }
    refshare::registry::SavedModel::to_file(&model).save(&scaled).unwrap();
    matches_render(
        browser.as_deref(),
        &dir,
        &cap,
        &object,
        "diffuse-base-scaled",
        Model::File(&scaled),
        LIGHT,
        "2",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scratch folder `name` with a `bump` capture of `SIZE²` and `lights` input images in it.
fn bump_capture(name: &str, lights: usize) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let cap = dir.join("bump");
    let (size, lights) = (SIZE.to_string(), lights.to_string());
    ok(&[
        "synth",
        "--scene",
        "bump",
        "--size",
        &size,
        "--lights",
        &lights,
        "--test-lights",
        "1",
        "--out",
        s(&cap),
    ]);
    (dir, cap)
}

/// The kinds that render with the capture's cast shadows (diffuse-base and the hybrid fitted with
/// them, their defaults) on the `bump` scene, whose bump shadows the plate: the page marches the
/// same height field as render.
#[test]
fn the_viewer_draws_the_height_field_cast_shadows_as_render_does() {
    let (dir, cap) = bump_capture("viewer-shadows", 10);
    let kinds = [("diffuse-base", &[][..]), ("hybrid", &["--set", "base={\"centres\":200}"][..])];
    shadows_match_render(&dir, &cap, &kinds, [0.8, 0.3, 0.5], "2.5", 50);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Point lights on a single-view capture: each pixel's own direction, `1/d²` and cast-shadow ray
/// (the bump scene with its images' lights made point lights; the fit is only something to show).
#[test]
fn the_viewer_lights_single_view_captures_with_point_lights_as_render_does() {
    let (dir, cap) = bump_capture("viewer-point", 8);
    let manifest = cap.join("capture.json");
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    for (i, image) in json["images"].as_array_mut().unwrap().iter_mut().enumerate() {
        let a = i as f64 * 2.4;
        image["light"] =
            serde_json::json!({"type": "point", "position": [2.0 * a.cos(), 2.0 * a.sin(), 1.8]});
    }
    std::fs::write(&manifest, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    let (object, capture) = Object::of(&cap);
    // The low light casts the bump's shadow on the plate (as render finds it, per pixel).
    let position = refshare_core::Vec3::new(1.6, 0.7, 0.9);
    let light = refshare::capture::Light {
        kind: refshare::capture::LightKind::Point { position },
        intensity: [1.0; 3],
    };
    let field = refshare::shadows::HeightField::from_geometry(&capture.geometry, &capture.camera).unwrap();
    let shadowed = field.shadow_mask(&capture.geometry, &light).iter().filter(|&&s| s).count();
    assert!(shadowed >= 30, "only {shadowed} pixels in cast shadow");
    let browser = chromium();
    for (kind, flags) in [("diffuse-base", &[][..]), ("albedo", &["--centres", "200"][..])] {
        matches_render(
            browser.as_deref(),
            &dir,
            &cap,
            &object,
            kind,
            Model::Fit(flags),
            "point:1.6,0.7,0.9",
            "4",
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The same on real photographs: the DiLiGenT cat of `../shared/data` (beside the repository;
/// the test says so and passes without it), whose paw and ears shadow the body. Fitted from 5
/// photographs as `refshare fit --k 5 --seed 1` does.
#[test]
fn the_viewer_draws_the_cast_shadows_of_the_real_diligent_cat_as_render_does() {
    let cat = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/diligent-cat");
    if !cat.join("light_directions.txt").is_file() {
        skip(format_args!("{}: not here, skipping the real-photograph viewer check", cat.display()));
        return;
    }
    let dir = scratch("viewer-cat");
    let k5 = &["--k", "5", "--seed", "1"][..];
    let kinds = [("diffuse-base", k5), ("hybrid", k5), ("regions", k5)];
    shadows_match_render(&dir, &cat, &kinds, [-0.45, 0.35, 0.82], "3", 200);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each of `kinds` fitted on `cap` (with its default cast shadows) matches render in the browser
/// under the directional light `l`, on the whole object and on its cast-shadowed pixels alone
/// (at least `min_shadowed` of them, or the check would not see the shadows).
fn shadows_match_render(
    dir: &Path,
    cap: &Path,
    kinds: &[(&str, &[&str])],
    l: [f64; 3],
    exposure: &str,
    min_shadowed: usize,
) {
    let (object, capture) = Object::of(cap);
    let shadowed = cast_shadowed(&capture, l);
    let count = shadowed.iter().filter(|&&s| s).count();
    assert!(count >= min_shadowed, "only {count} pixels in cast shadow: the test would not see them");
    let browser = chromium();
    let light = format!("{},{},{}", l[0], l[1], l[2]);
    for (kind, flags) in kinds {
        let Some(shot) =
            matches_render(browser.as_deref(), dir, cap, &object, kind, Model::Fit(flags), &light, exposure)
        else {
            continue;
        };
        let (close, worst) = agreement(&shot.got, &shot.want, &shadowed);
        eprintln!(
            "{kind}: {:.2} % of the {count} cast-shadowed pixels within 2/255 (largest {worst})",
            100.0 * close
        );
        assert!(close >= 0.99, "{kind}: the cast shadow differs from render's");
    }
}

/// Fit `kind` on `cap`, write its page and check that it loads nothing; with a browser, also
/// that its screenshot under `light` at `exposure` matches render's PNG within 2/255 at ≥ 99 %
/// of the object's pixels and is black outside it. When a screenshot was taken: its path, its
/// pixels and render's.
#[allow(clippy::too_many_arguments)]
fn matches_render(
    browser: Option<&Path>,
    dir: &Path,
    cap: &Path,
    object: &Object,
    kind: &str,
    model: Model<'_>,
    light: &str,
    exposure: &str,
) -> Option<Shot> {
    let (model, page) = match model {
        Model::Fit(flags) => fit_and_view(dir, cap, kind, flags),
        Model::File(file) => (file.to_path_buf(), view_page(dir, cap, kind, file)),
    };
    let browser = browser?;
    let png = dir.join(format!("{kind}-render.png"));
    let want = rendered(&model, cap, &["--light", light, "--exposure", exposure], &png);
    let shot = dir.join(format!("{kind}-shot.png"));
    let got = screenshot(browser, &page, &format!("light={light}&exposure={exposure}"), &shot, object.size);
    let (close, worst) = agreement(&got, &want, &object.mask);
    eprintln!("{kind}: {:.2} % of the object within 2/255 (largest difference {worst}/255)", 100.0 * close);
    // A regions model's regions can be much alike (S2 is one material, the cat nearly): the page
    // giving every pixel the first region's RBF still leaves 99.44 % (S2) and 99.28 % (the cat)
    // within 2/255, so it must reach 99.9 % (the right RBF per pixel gives 100 %).
    let bar = if kind == "regions" { 0.999 } else { 0.99 };
    assert!(
        close >= bar,
        "{kind}: only {:.2} % of the object within 2/255 of render (largest {worst})",
        100.0 * close
    );
    // Outside the object the page is black, as render's PNG.
    assert!(got.iter().zip(&object.mask).all(|(g, &m)| m || *g == [0; 3]), "{kind}: background not black");
    Some(Shot { path: shot, got, want })
}

/// The model a page shows: fitted by `refshare fit` with these flags, or a file made otherwise.
enum Model<'a> {
    Fit(&'a [&'a str]),
    File(&'a Path),
}

/// What a page is compared on: a capture's object mask and image size.
struct Object {
    mask: Vec<bool>,
    size: (usize, usize),
}

impl Object {
    /// The object of the capture `cap`, and the capture.
    fn of(cap: &Path) -> (Object, refshare::capture::Capture) {
        let capture = refshare::capture::load_capture(cap).unwrap();
        let g = &capture.geometry;
        (Object { mask: g.mask.clone(), size: (g.width, g.height) }, capture)
    }
}

/// The lit pixels of `capture` in cast shadow under the directional light `l`, as render finds them.
fn cast_shadowed(capture: &refshare::capture::Capture, l: [f64; 3]) -> Vec<bool> {
    let g = &capture.geometry;
    let field = refshare::shadows::HeightField::from_geometry(g, &capture.camera).unwrap();
    let l = refshare_core::Vec3::from_array(l).normalize();
    let light = refshare::capture::Light::directional(l, [1.0; 3]);
    let lit = |i: usize| refshare_core::Vec3::from_f32(g.normal[i]).dot(l) > 0.0;
    field.shadow_mask(g, &light).iter().enumerate().map(|(i, &s)| s && lit(i)).collect()
}

/// A screenshot and the render it was compared with (8-bit codes).
struct Shot {
    path: PathBuf,
    got: Vec<[u8; 3]>,
    want: Vec<[u8; 3]>,
}

#[test]
fn view_refuses_kinds_without_a_gpu_form_and_bad_models() {
    let dir = scratch("viewer-bad");
    let cap = dir.join("s2");
    ok(&["synth", "--scene", "s2", "--size", "24", "--lights", "6", "--test-lights", "1", "--out", s(&cap)]);
    let page = dir.join("v.html");
    let no_sharing = dir.join("ns.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "no-sharing", "--out", s(&no_sharing)]);
    let err = fails(&["view", "--model", s(&no_sharing), "--capture", s(&cap), "--out", s(&page)]);
    assert!(
        err.contains("`no-sharing`")
            && err.contains("spatial")
            && err.contains("hybrid")
            && err.contains("ward"),
        "{err}"
    );
    let shadowed = dir.join("db-shadowed.rsm");
    ok(&[
        "fit",
        "--capture",
        s(&cap),
        "--model",
        "diffuse-base",
        "--cast-shadows",
        "on",
        "--out",
        s(&shadowed),
    ]);
    let cut = dir.join("cut.rsm");
    let bytes = std::fs::read(&shadowed).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let err = fails(&["view", "--model", s(&cut), "--capture", s(&cap), "--out", s(&page)]);
    assert!(err.contains("cut.rsm"), "{err}");
    assert!(!page.exists(), "a failed view left a page");
    // An existing page is not replaced without --force.
    let spatial = dir.join("sp.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "spatial", "--centres", "50", "--out", s(&spatial)]);
    ok(&["view", "--model", s(&spatial), "--capture", s(&cap), "--out", s(&page)]);
    let err = fails(&["view", "--model", s(&spatial), "--capture", s(&cap), "--out", s(&page)]);
    assert!(err.contains("already exists"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Object pixels black in exactly one of the two images (a cast shadow, or the silhouette, on
/// one side only).
fn black_against_lit(got: &[[u8; 3]], want: &[[u8; 3]], mask: &[bool]) -> usize {
    got.iter().zip(want).zip(mask).filter(|((g, w), &m)| m && ((**g == [0; 3]) != (**w == [0; 3]))).count()
}

/// A camera none of S3's views has (they are at elevation 50°, distance 4, 36°).
const MESH_CAMERA: &str = "look-at:2.5,-2.0,3.0,0,0,0,0,0,1,40";
const MESH_SIZE: (usize, usize) = (64, 64);

/// `render --camera MESH_CAMERA`'s object pixels, from the same ray cast.
fn mesh_mask(cap: &Path) -> Vec<bool> {
    mask_at(cap, &mesh_pinhole())
}

/// MESH_CAMERA as a pinhole.
fn mesh_pinhole() -> refshare::capture::Pinhole {
    use refshare_core::Vec3;
    let (eye, target, up) = (Vec3::new(2.5, -2.0, 3.0), Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0));
    refshare::capture::Pinhole::look_at(eye, target, up, 40.0, MESH_SIZE.0, MESH_SIZE.1).unwrap()
}

/// The object pixels `render --camera` sees through `camera` at MESH_SIZE, from the same ray cast.
fn mask_at(cap: &Path, camera: &refshare::capture::Pinhole) -> Vec<bool> {
    use refshare::capture::{load_multiview, multiview};
    let mv = load_multiview(cap).unwrap();
    multiview::cast_view(&mv.mesh, &mv.bvh, "test", camera, MESH_SIZE, mv.domain, &mv.source)
        .unwrap()
        .capture
        .geometry
        .mask
}

/// S3 at 32² in `dir` (its manifest passed through `edit`), `albedo` (200 centres: a per-texel
/// map and a 5-D RBF) fitted, and its page.
struct SmallS3 {
    dir: PathBuf,
    cap: PathBuf,
    model: PathBuf,
    page: PathBuf,
    mask: Vec<bool>,
}

impl SmallS3 {
    fn new(name: &str, edit: impl Fn(String) -> String) -> SmallS3 {
        let dir = scratch(name);
        let cap = dir.join("s3");
        let synth = ["synth", "--scene", "s3", "--size", "32", "--lights", "6", "--test-lights", "1"];
        ok(&[&synth[..], &["--out", s(&cap)]].concat());
        let manifest = cap.join("capture.json");
        std::fs::write(&manifest, edit(std::fs::read_to_string(&manifest).unwrap())).unwrap();
        let mask = mesh_mask(&cap);
        let (model, page) = fit_and_view(&dir, &cap, "albedo", &["--centres", "200"]);
        SmallS3 { dir, cap, model, page, mask }
    }

    /// The page's screenshot at the test camera under `light` (with `extra` in its hash), and
    /// render's PNG; the share of the object within 2/255 and the largest difference.
    fn compare(&self, browser: &Path, light: &str, exposure: &str, extra: &str) -> (Vec<[u8; 3]>, f64, u8) {
        let size = format!("{},{}", MESH_SIZE.0, MESH_SIZE.1);
        let png = self.dir.join("render.png");
        for old in [png.clone(), png.with_extension("exr")] {
            let _ = std::fs::remove_file(old); // the previous comparison's
        }
        let flags = ["--camera", MESH_CAMERA, "--size", &size, "--light", light, "--exposure", exposure];
        let want = rendered(&self.model, &self.cap, &flags, &png);
        let hash = format!("camera={MESH_CAMERA}&size={size}&light={light}&exposure={exposure}{extra}");
        let got = screenshot(browser, &self.page, &hash, &self.dir.join("shot.png"), MESH_SIZE);
        let (close, worst) = agreement(&got, &want, &self.mask);
        (want, close, worst)
    }
}

/// A point light inside the mesh's bounding sphere (low over the plate's corner, the crater's rim
/// shadowing its floor): the page's six-face shadow map, not the one frustum around the sphere.
#[test]
fn the_mesh_viewer_shadows_a_point_light_inside_the_bounding_sphere_as_render_does() {
    let s3 = SmallS3::new("viewer-inside", |m| m);
    let Some(browser) = chromium() else { return };
    let light = "point:0.9,0.6,0.45";
    let (want, close, worst) = s3.compare(&browser, light, "4", "");
    let shadowed = want.iter().zip(&s3.mask).filter(|(w, &m)| m && **w == [0; 3]).count();
    eprintln!(
        "mesh, point light inside: {:.2} % of the object within 2/255 (largest {worst}/255; {shadowed} black in render)",
        100.0 * close
    );
    assert!(close >= 0.99, "point light inside: only {:.2} % within 2/255", 100.0 * close);
    let (_, close_off, _) = s3.compare(&browser, light, "4", "&shadows=off");
    eprintln!("mesh, point light inside, without cast shadows: {:.2} % within 2/255", 100.0 * close_off);
    assert!(close_off < 0.97, "point light inside: the cast shadows change nothing ({close_off})");
    std::fs::remove_dir_all(&s3.dir).unwrap();
}

/// A mesh shared over `spherical` surface coordinates (the default for meshes without UVs, as
/// DiLiGenT-MV's): the page computes them from the position as the ray cast does.
#[test]
fn the_mesh_viewer_shares_over_spherical_surface_coordinates_as_render_does() {
    let s3 = SmallS3::new("viewer-spherical", |m| {
        assert!(m.contains("\"surface\": \"uv\""), "S3's manifest names its surface coordinates");
        m.replace("\"surface\": \"uv\"", "\"surface\": \"spherical\"")
    });
    let Some(browser) = chromium() else { return };
    let (_, close, worst) = s3.compare(&browser, "dir:0.5,0.3,0.6", "6", "");
    eprintln!(
        "mesh spherical: {:.2} % of the object within 2/255 (largest difference {worst}/255)",
        100.0 * close
    );
    assert!(close >= 0.99, "mesh spherical: only {:.2} % within 2/255", 100.0 * close);
    std::fs::remove_dir_all(&s3.dir).unwrap();
}

/// A `krt:` camera with non-square pixels and its principal point off the image centre: the
/// page's projection is the pinhole's, not a symmetric frustum.
#[test]
fn the_mesh_viewer_takes_krt_cameras_with_an_off_centre_principal_point() {
    let dir = scratch("viewer-krt");
    let cap = dir.join("s3");
    ok(&["synth", "--scene", "s3", "--size", "32", "--lights", "6", "--test-lights", "1", "--out", s(&cap)]);
    let mut camera = mesh_pinhole();
    camera.fx *= 1.15;
    camera.cx += 6.0;
    camera.cy -= 4.0;
    let mut krt = vec![camera.fx, camera.fy, camera.cx, camera.cy];
    krt.extend(camera.r.iter().flatten());
    krt.extend(camera.t);
    let krt = format!("krt:{}", krt.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","));
    let mask = mask_at(&cap, &camera);
    let (model, page) = fit_and_view(&dir, &cap, "lambertian", &[]);
    let Some(browser) = chromium() else { return };
    let size = format!("{},{}", MESH_SIZE.0, MESH_SIZE.1);
    let light = "dir:0.5,0.3,0.6";
    let png = dir.join("krt-render.png");
    let want = rendered(
        &model,
        &cap,
        &["--camera", &krt, "--size", &size, "--light", light, "--exposure", "2.5"],
        &png,
    );
    let hash = format!("camera={krt}&size={size}&light={light}&exposure=2.5");
    let got = screenshot(&browser, &page, &hash, &dir.join("krt-shot.png"), MESH_SIZE);
    let (close, worst) = agreement(&got, &want, &mask);
    eprintln!("mesh krt: {:.2} % of the object within 2/255 (largest difference {worst}/255)", 100.0 * close);
    assert!(close >= 0.99, "mesh krt: only {:.2} % within 2/255", 100.0 * close);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_mesh_viewer_matches_render_at_a_new_camera_with_cast_shadows() {
    let dir = scratch("viewer-mesh");
    let cap = dir.join("s3");
    ok(&["synth", "--scene", "s3", "--size", "48", "--lights", "8", "--test-lights", "2", "--out", s(&cap)]);
    let mask = mesh_mask(&cap);
    let browser = chromium();
    let size = format!("{},{}", MESH_SIZE.0, MESH_SIZE.1);
    // Low point lights (the crater's wall and ridge cast shadows) and a directional one;
    // diffuse-base adds its ambient map.
    let cases: &[(&str, &[&str], &str, &str, &str)] = &[
        ("albedo", &["--centres", "300"], "point:2.5,1.5,1.2", "point:2.5,1.5,1.2", "30"),
        ("lambertian", &[], "0.5,0.3,0.6", "dir:0.5,0.3,0.6", "2.5"),
        ("cook-torrance", &[], "point:-1.5,2.0,2.5", "point:-1.5,2.0,2.5", "20"),
        ("diffuse-base", &[], "point:0.5,3.0,1.0", "point:0.5,3.0,1.0", "30"),
        // Per-point models answer with the nearest fitted point's lobe.
        ("cook-torrance", &["--per-point"], "point:1.0,-3.0,1.5", "point:1.0,-3.0,1.5", "20"),
        (
            "hybrid",
            &[
                "--set",
                "lobe=\"cook-torrance\"",
                "--set",
                "lobe_settings={\"per_point\":true}",
                "--set",
                "base={\"centres\":200}",
            ],
            "point:-1.5,2.0,2.5",
            "point:-1.5,2.0,2.5",
            "20",
        ),
        ("dichromatic", &[], "point:2.5,1.5,1.2", "point:2.5,1.5,1.2", "30"),
        ("single-image", &[], "point:0.5,3.0,1.0", "point:0.5,3.0,1.0", "30"),
        (
            "regions",
            &["--set", "region_settings={\"centres\":150}"],
            "point:0.5,3.0,1.0",
            "point:0.5,3.0,1.0",
            "30",
        ),
        // Regions of a kind without maps: the page still looks regions up on the label grid.
        (
            "regions",
            &["--set", "region_model=\"spatial\"", "--set", "region_settings={\"centres\":150}"],
            "dir:0.5,0.3,0.6",
            "dir:0.5,0.3,0.6",
            "6",
        ),
    ];
    let mut drawn_mask: Option<Vec<bool>> = None;
    for (i, &(kind, flags, render_light, page_light, exposure)) in cases.iter().enumerate() {
        // A kind's second fit gets its own files.
        let again = cases[..i].iter().any(|c| c.0 == kind);
        let name = if again { format!("{kind}-{i}") } else { kind.to_string() };
        let (model, page) = fit_and_view_as(&dir, &cap, &name, kind, flags);
        let kind = name.as_str();
        let Some(browser) = &browser else { continue };
        let png = dir.join(format!("{kind}-render.png"));
        let flags =
            ["--camera", MESH_CAMERA, "--size", &size, "--light", render_light, "--exposure", exposure];
        let want = rendered(&model, &cap, &flags, &png);
        let hash = format!("camera={MESH_CAMERA}&size={size}&light={page_light}&exposure={exposure}");
        // The page's own silhouette (`show=mask` draws the object white) against the ray cast's.
        let drawn = drawn_mask.get_or_insert_with(|| {
            let shot = dir.join("mask-shot.png");
            let white = screenshot(browser, &page, &format!("{hash}&show=mask"), &shot, MESH_SIZE);
            let drawn: Vec<bool> = white.iter().map(|p| p[0] > 127).collect();
            let union = drawn.iter().zip(&mask).filter(|(&d, &m)| m || d).count();
            let same = drawn.iter().zip(&mask).filter(|(&d, &m)| m && d).count();
            eprintln!("mesh mask: {same} of {union} pixels of either silhouette in both");
            assert!(same as f64 >= 0.99 * union as f64, "mesh mask: {same} of {union}");
            drawn
        });
        let shot = dir.join(format!("{kind}-shot.png"));
        let got = screenshot(browser, &page, &hash, &shot, MESH_SIZE);
        let (close, worst) = agreement(&got, &want, &mask);
        // Differences where both silhouettes have the object are the shadow map's.
        let both: Vec<bool> = mask.iter().zip(drawn.iter()).map(|(&m, &d)| m && d).collect();
        let shadow_edges = black_against_lit(&got, &want, &both);
        let silhouette = black_against_lit(&got, &want, &mask) - shadow_edges;
        let shadowed = want.iter().zip(&both).filter(|(w, &m)| m && **w == [0; 3]).count();
        eprintln!(
            "mesh {kind}: {:.2} % of the object within 2/255 (largest difference {worst}/255); black on one \
             side only: {shadow_edges} at shadow edges ({shadowed} black in render), {silhouette} on the silhouette",
            100.0 * close
        );
        assert!(
            close >= 0.99,
            "mesh {kind}: only {:.2} % of the object within 2/255 of render",
            100.0 * close
        );
        if i == 0 {
            // Without the shadow map the page is visibly not render: the shadows are what agrees.
            let off = screenshot(browser, &page, &format!("{hash}&shadows=off"), &shot, MESH_SIZE);
            let (close_off, _) = agreement(&off, &want, &mask);
            eprintln!("mesh {kind} without cast shadows: {:.2} % within 2/255", 100.0 * close_off);
            assert!(close_off < 0.95, "mesh {kind}: the cast shadows change nothing ({close_off})");
        }
        // Outside the object black, but for silhouette pixels the rasteriser covers and the ray
        // cast misses (bounded by the mask comparison).
        let stray = got.iter().zip(&mask).filter(|(g, &m)| !m && **g != [0; 3]).count();
        let object = mask.iter().filter(|&&m| m).count();
        eprintln!("mesh {kind}: {stray} lit pixels outside render's mask of {object}");
        assert!(stray as f64 <= 0.01 * object as f64, "mesh {kind}: {stray} background pixels not black");
    }
    // Kinds without a mesh form are refused naming the ones with one.
    let no_sharing = dir.join("no-sharing.rsm");
    ok(&["fit", "--capture", s(&cap), "--model", "no-sharing", "--out", s(&no_sharing)]);
    let err =
        fails(&["view", "--model", s(&no_sharing), "--capture", s(&cap), "--out", s(&dir.join("x.html"))]);
    assert!(err.contains("`no-sharing`") && err.contains("mesh captures") && err.contains("hybrid"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The page is shown at the largest whole-number scale that fits the window (here 8 for a 32-px
/// capture in a 732 × 300 window), each of its pixels an 8 × 8 block of the scale-1 page's.
#[test]
fn the_viewer_enlarges_a_small_capture_to_fit_the_window_pixel_for_pixel() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("viewer-scale");
    let cap = dir.join("s2");
    ok(&["synth", "--scene", "s2", "--size", "32", "--lights", "6", "--test-lights", "1", "--out", s(&cap)]);
    let (_, page) = fit_and_view(&dir, &cap, "lambertian", &[]);
    let one = screenshot(&browser, &page, &format!("light={LIGHT}"), &dir.join("one.png"), (32, 32));
    // Without `scale=`: the window-size rule (screenshot() always asks for scale 1).
    let url = format!("file://{}#light={LIGHT}", page.canonicalize().unwrap().display());
    let shot = dir.join("fit.png");
    Command::new(&browser)
        .args(["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        .args(["--hide-scrollbars", "--virtual-time-budget=30000", "--window-size=732,300"])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(&url)
        .output()
        .expect("chromium runs");
    let img = image_io::read_image(&shot, image_io::Encoding::Linear).unwrap();
    assert!(img.width >= 256 && img.height >= 256, "{}x{}", img.width, img.height);
    let mut differ = 0;
    for y in 0..256 {
        for x in 0..256 {
            differ += (code8(img.pixels[y * img.width + x]) != one[(y / 8) * 32 + x / 8]) as usize;
        }
    }
    assert_eq!(differ, 0, "of 65,536 enlarged pixels");
}

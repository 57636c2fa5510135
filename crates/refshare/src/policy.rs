//! Choices every front end makes the same way — the CLI and Python call these, so a capture gets
//! the same inputs, settings and test images from either: which images a fit takes, how the
//! settings given by name become a fit's settings, and which images it is scored on.
//!
//! Errors name the setting as the library knows it (`inputs`, `k`, `images`); a front end says it
//! in its own words (`--inputs`, `inputs=`).

use crate::fitting::{did_you_mean, FitSettings, ModelKind, Params};
use crate::registry;
use refshare_capture::{select::spread_lights, Capture, ImageRole, MultiView};
use refshare_core::{Error, Result};
use serde_json::Value;
use std::path::Path;

/// The images of `capture` called `names` (trimmed; blank names skipped), in that order. An
/// unknown name is an error naming `setting`, the capture and its nearest image names; a name
/// given twice is an error too.
pub fn images_by_name(capture: &Capture, names: &[String], setting: &str) -> Result<Vec<usize>> {
    let mut out = Vec::with_capacity(names.len());
    for name in names.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
        match capture.find_image(name) {
            Some(i) if out.contains(&i) => {
                return Err(Error::invalid(setting, format!("image `{name}` is listed twice")))
            }
            Some(i) => out.push(i),
            None => return Err(Error::invalid(setting, unknown_image(capture, name))),
        }
    }
    if out.is_empty() {
        return Err(Error::invalid(setting, "the list names no image"));
    }
    Ok(out)
}

/// "no image `x` in capture C (did you mean …); its images are: …".
fn unknown_image(capture: &Capture, name: &str) -> String {
    let names: Vec<&str> = capture.images.iter().map(|im| im.name.as_str()).collect();
    let stem = |n: &str| Path::new(n).file_stem().map(|s| s.to_string_lossy().into_owned());
    // A name given without its extension is the likeliest slip; then a typo.
    let by_stem: Vec<&str> = names.iter().copied().filter(|n| stem(n).as_deref() == Some(name)).collect();
    let hint = match by_stem.as_slice() {
        [one] => format!(" (did you mean `{one}`?)"),
        _ => did_you_mean(name, &names),
    };
    format!(
        "no image `{name}` in capture {}{hint}; its images are: {}",
        capture.source.display(),
        some_names(capture)
    )
}

/// Up to six image names, and how many there are in all when there are more.
fn some_names(capture: &Capture) -> String {
    let names: Vec<&str> = capture.images.iter().take(6).map(|im| im.name.as_str()).collect();
    let more = if capture.images.len() > names.len() {
        format!(", … ({} in all)", capture.images.len())
    } else {
        String::new()
    };
    format!("{}{more}", names.join(", "))
}

/// The settings of a fit of `kind` from the settings given by name (`given`: the kind's fields,
/// `centres`, `m_w`...), every one checked against the kind that takes it. A `regions` fit
/// keeps its own keys and hands the rest to each region's kind (`region_model`, default
/// diffuse-base), with `labels` the label map's path (none: materials found by clustering);
/// the two are refused for any other kind. Cast shadows are the capture's to decide
/// ([`crate::scene::Scene::fit_settings`]).
pub fn fit_settings(
    kind: ModelKind,
    given: Params,
    region_model: Option<ModelKind>,
    labels: Option<String>,
    seed: u64,
) -> Result<FitSettings> {
    let mut settings = FitSettings::new(kind).seeded(seed);
    if kind == ModelKind::Regions {
        let region_model = region_model.unwrap_or(ModelKind::DiffuseBase);
        settings.params =
            registry::regions_params(given, region_model, labels.map_or(Value::Null, Value::from))?;
    } else if region_model.is_some() || labels.is_some() {
        let which = if region_model.is_some() { "region_model" } else { "labels" };
        return Err(Error::invalid(which, format!("applies to model `regions` only, not `{kind}`")));
    } else {
        settings.params = given;
    }
    registry::resolved_settings(&settings)?;
    Ok(settings)
}

/// A fit's input images: the images called `names` when given; else `k` images with spread-out
/// lights (seeded farthest point, among the images marked input, or all when none is marked);
/// else the images the capture marks input.
pub fn choose_inputs(
    capture: &Capture,
    names: Option<&[String]>,
    k: Option<usize>,
    seed: u64,
) -> Result<Vec<usize>> {
    if let Some(names) = names {
        return images_by_name(capture, names, "inputs");
    }
    let marked = capture.with_role(ImageRole::Input);
    if let Some(k) = k {
        let candidates: Vec<usize> =
            if marked.is_empty() { (0..capture.images.len()).collect() } else { marked };
        if k == 0 || k > candidates.len() {
            return Err(Error::invalid(
                "k",
                format!("{k} is not in 1..={} (the number of candidate images)", candidates.len()),
            ));
        }
        return Ok(spread_lights(capture, &candidates, k, seed));
    }
    if marked.is_empty() {
        return Err(Error::invalid(
            "inputs",
            format!(
                "capture {} marks no image as input: name the inputs, or give k to take k images with \
                 spread-out lights (images: {})",
                capture.source.display(),
                some_names(capture)
            ),
        ));
    }
    Ok(marked)
}

/// The test images among `images` (name, role): the images marked test; when none is marked,
/// every image not among `model_inputs` (the fitted model's inputs, from its provenance).
pub fn test_images<'a>(
    images: impl Iterator<Item = (&'a str, ImageRole)> + Clone,
    model_inputs: &[String],
) -> Vec<usize> {
    let marked: Vec<usize> = images
        .clone()
        .enumerate()
        .filter(|(_, (_, role))| *role == ImageRole::Test)
        .map(|(i, _)| i)
        .collect();
    if !marked.is_empty() {
        return marked;
    }
    images
        .enumerate()
        .filter(|(_, (name, _))| !model_inputs.iter().any(|m| m == name))
        .map(|(i, _)| i)
        .collect()
}

/// Which images a model is scored on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ImageChoice {
    /// Every image.
    All,
    /// [`test_images`].
    Test,
    /// These, by name.
    Named(Vec<String>),
}

impl ImageChoice {
    /// `all`, `test`, or comma-separated names.
    pub fn parse(text: &str) -> ImageChoice {
        match text.trim() {
            "all" => ImageChoice::All,
            "test" => ImageChoice::Test,
            list => ImageChoice::Named(list.split(',').map(str::to_string).collect()),
        }
    }
}

/// The images of `capture` that `choice` names, for a model fitted to `model_inputs`; none left
/// is an error (setting `images`).
pub fn choose_images(capture: &Capture, choice: &ImageChoice, model_inputs: &[String]) -> Result<Vec<usize>> {
    let chosen = match choice {
        ImageChoice::All => (0..capture.images.len()).collect(),
        ImageChoice::Test => {
            test_images(capture.images.iter().map(|im| (im.name.as_str(), im.role)), model_inputs)
        }
        ImageChoice::Named(names) => images_by_name(capture, names, "images")?,
    };
    left_to_evaluate(chosen)
}

/// `chosen`, unless no image is left (an error naming `images`).
fn left_to_evaluate<T>(chosen: Vec<T>) -> Result<Vec<T>> {
    if chosen.is_empty() {
        return Err(Error::invalid(
            "images",
            "no image left to evaluate on (every image of the capture was an input)",
        ));
    }
    Ok(chosen)
}

/// The `(view, image)` pairs of a multi-view capture's images called `names` (paths such as
/// `v00/l00.exr`, unique across views), in that order; an unknown name is an error naming
/// `setting` and a few of the capture's names.
pub fn view_images_by_name(mv: &MultiView, names: &[String], setting: &str) -> Result<Vec<(usize, usize)>> {
    let mut out = Vec::with_capacity(names.len());
    for name in names.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
        let Some(found) = mv.find_image(name) else {
            let some: Vec<&str> = mv
                .all_images()
                .iter()
                .take(4)
                .map(|&(v, i)| mv.views[v].capture.images[i].name.as_str())
                .collect();
            let names = some.join(", ");
            return Err(Error::invalid(
                setting,
                format!("no image called {name} (names are paths like {names})"),
            ));
        };
        if out.contains(&found) {
            return Err(Error::invalid(setting, format!("image `{name}` is listed twice")));
        }
        out.push(found);
    }
    if out.is_empty() {
        return Err(Error::invalid(setting, "the list names no image"));
    }
    Ok(out)
}

/// The inputs of a fit to a multi-view capture: the images called `names`, else every image
/// marked input (none is an error naming `inputs`). No `k`: spread-out lights mean little when
/// the views see the object from different sides.
pub fn choose_view_inputs(mv: &MultiView, names: Option<&[String]>) -> Result<Vec<(usize, usize)>> {
    if let Some(names) = names {
        return view_images_by_name(mv, names, "inputs");
    }
    let marked: Vec<(usize, usize)> = mv
        .all_images()
        .into_iter()
        .filter(|&(v, i)| mv.views[v].capture.images[i].role == ImageRole::Input)
        .collect();
    if marked.is_empty() {
        return Err(Error::invalid(
            "inputs",
            format!("{}: no image is marked input; name the inputs", mv.source.display()),
        ));
    }
    Ok(marked)
}

/// [`choose_images`] over every view of a multi-view capture: the test rule ([`test_images`])
/// applies to all the views' images together.
pub fn choose_view_images(
    mv: &MultiView,
    choice: &ImageChoice,
    model_inputs: &[String],
) -> Result<Vec<(usize, usize)>> {
    let all = mv.all_images();
    let chosen = match choice {
        ImageChoice::All => all,
        ImageChoice::Test => {
            let image = |&(v, i): &(usize, usize)| &mv.views[v].capture.images[i];
            let named = all.iter().map(|p| (image(p).name.as_str(), image(p).role));
            test_images(named, model_inputs).into_iter().map(|k| all[k]).collect()
        }
        ImageChoice::Named(names) => view_images_by_name(mv, names, "images")?,
    };
    left_to_evaluate(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare_capture::{Camera, CaptureImage, Geometry, Light};
    use refshare_core::Vec3;

    /// A 1-pixel capture whose images have `roles` and four different lights, cycled.
    fn capture(roles: &[ImageRole]) -> Capture {
        let lights = [Vec3::Z, Vec3::new(1.0, 0.0, 1.0), Vec3::new(-1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0)];
        let geometry = Geometry {
            width: 1,
            height: 1,
            mask: vec![true],
            normal: vec![[0.0, 0.0, 1.0]],
            position: vec![[0.0; 3]],
            surface: Geometry::image_plane_surface(1, 1),
        };
        let images = roles
            .iter()
            .zip(lights.iter().cycle())
            .enumerate()
            .map(|(i, (&role, &l))| CaptureImage {
                name: format!("img-{i}.png"),
                path: Default::default(),
                role,
                light: Light::directional(l.normalize(), [1.0; 3]),
                pixels: vec![[0.5; 3]],
                saturation: None,
                cross_polarized: None,
            })
            .collect();
        Capture { source: "mem".into(), camera: Camera::CANONICAL, geometry, images, notes: Vec::new() }
    }

    #[test]
    fn inputs_by_name_then_k_then_the_marked_ones() {
        use ImageRole::{Input, Test, Unmarked};
        let c = capture(&[Input, Test, Input, Unmarked]);
        let names = vec!["img-3.png".to_string(), " img-1.png ".to_string()];
        assert_eq!(choose_inputs(&c, Some(&names), Some(1), 0).unwrap(), vec![3, 1]);
        let k = choose_inputs(&c, None, Some(2), 0).unwrap();
        assert_eq!(
            {
                let mut k = k;
                k.sort();
                k
            },
            vec![0, 2],
            "k picks among the marked inputs"
        );
        assert_eq!(choose_inputs(&c, None, None, 0).unwrap(), vec![0, 2]);
        let none = capture(&[Unmarked, Unmarked]);
        let e = choose_inputs(&none, None, None, 0).unwrap_err().to_string();
        assert!(e.starts_with("inputs: ") && e.contains("marks no image as input"), "{e}");
        assert_eq!(
            choose_inputs(&none, None, Some(2), 0).unwrap().len(),
            2,
            "k among all when none is marked"
        );
        let e = choose_inputs(&none, None, Some(3), 0).unwrap_err().to_string();
        assert!(e.starts_with("k: 3 is not in 1..=2"), "{e}");
    }

    #[test]
    fn bad_names_are_errors_naming_the_setting_and_the_nearest_image() {
        let c = capture(&[ImageRole::Unmarked; 3]);
        let e = images_by_name(&c, &["img-1".into()], "inputs").unwrap_err().to_string();
        assert!(e.starts_with("inputs: no image `img-1`") && e.contains("did you mean `img-1.png`"), "{e}");
        let e =
            images_by_name(&c, &["img-1.png".into(), "img-1.png".into()], "images").unwrap_err().to_string();
        assert!(e.contains("images: image `img-1.png` is listed twice"), "{e}");
        let e = images_by_name(&c, &[" ".into()], "images").unwrap_err().to_string();
        assert!(e.contains("names no image"), "{e}");
    }

    #[test]
    fn test_images_are_the_marked_ones_else_every_image_that_was_not_an_input() {
        use ImageRole::{Input, Test, Unmarked};
        let marked = capture(&[Input, Test, Unmarked, Test]);
        assert_eq!(choose_images(&marked, &ImageChoice::parse("test"), &[]).unwrap(), vec![1, 3]);
        let plain = capture(&[Unmarked; 3]);
        let inputs = vec!["img-0.png".to_string(), "img-2.png".to_string()];
        assert_eq!(choose_images(&plain, &ImageChoice::Test, &inputs).unwrap(), vec![1]);
        assert_eq!(choose_images(&plain, &ImageChoice::parse(" all "), &inputs).unwrap(), vec![0, 1, 2]);
        let all_inputs: Vec<String> = (0..3).map(|i| format!("img-{i}.png")).collect();
        let e = choose_images(&plain, &ImageChoice::Test, &all_inputs).unwrap_err().to_string();
        assert!(e.starts_with("images: no image left"), "{e}");
        assert_eq!(
            ImageChoice::parse("a.png,b.png"),
            ImageChoice::Named(vec!["a.png".into(), "b.png".into()])
        );
    }
}

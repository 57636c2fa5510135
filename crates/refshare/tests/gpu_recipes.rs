//! Each kind's GPU recipe (`Kind::GPU_FORM`) names tensors its own model file has, with the
//! shapes the viewer reads; the registry's answers agree with each other.

use refshare::capture::ImageRole;
use refshare::gpu::{Factor, GpuRecipe, StoredRbf, Terms};
use refshare::model_file::ModelFile;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::synth::{synthesize, Scene, SynthSpec};
use serde_json::json;

fn fitted(kind: ModelKind, params: &[(&str, serde_json::Value)]) -> ModelFile {
    let spec = SynthSpec { scene: Scene::S2, size: 20, input_lights: 8, test_lights: 1, seed: 0 };
    let (capture, _) = synthesize(&spec).unwrap();
    let inputs = capture.with_role(ImageRole::Input);
    let settings = params.iter().fold(FitSettings::new(kind), |s, (k, v)| s.with(k, v.clone()));
    let model = if kind == ModelKind::Dichromatic {
        let fit = refshare::sharing::dichromatic::fit_pair;
        fit(&capture, &capture, &inputs, &settings, &mut |_| {}).unwrap().0
    } else {
        registry::fit(&capture, &inputs, &settings, &mut |_| {}).unwrap().0
    };
    model.to_file()
}

fn terms(file: &ModelFile) -> Terms {
    match registry::gpu_recipe(file).unwrap() {
        Some(GpuRecipe::Terms(terms)) => *terms,
        other => panic!("{}: {other:?}", file.kind),
    }
}

fn assert_rbf_present(part: &StoredRbf, what: &str) {
    let (shape, _) = part.file.get_f64(&format!("{}centres", part.prefix), &[None, None]).unwrap();
    let dim = shape[1];
    part.file.get_f64(&format!("{}lambda", part.prefix), &[Some(shape[0]), Some(part.channels)]).unwrap();
    part.file.get_f64(&format!("{}poly", part.prefix), &[Some(dim + 1), Some(part.channels)]).unwrap();
    assert!((3..=5).contains(&dim), "{what}: dimension {dim}");
}

#[test]
fn every_recipe_names_tensors_its_model_file_has() {
    let small = json!(30);
    let cases: &[(ModelKind, &[(&str, serde_json::Value)])] = &[
        (ModelKind::Homogeneous, &[("centres", small.clone())]),
        (ModelKind::Spatial, &[("centres", small.clone())]),
        (ModelKind::Albedo, &[("centres", small.clone())]),
        (ModelKind::Dichromatic, &[("centres", small.clone())]),
        (ModelKind::DiffuseBase, &[("centres", small.clone())]),
        (ModelKind::SingleImage, &[]),
        (ModelKind::Lambertian, &[]),
        (ModelKind::Ward, &[("per_point", json!(true))]),
        (ModelKind::CookTorrance, &[]),
        (ModelKind::Lafortune, &[("lobes", json!(2))]),
        (ModelKind::Hybrid, &[("base", json!({"centres": 30}))]),
    ];
    for (kind, params) in cases {
        let file = fitted(*kind, params);
        let t = terms(&file);
        let what = kind.name();
        if let Some(part) = &t.rbf {
            assert_rbf_present(part, what);
        }
        if let Some(part) = &t.specular {
            assert_rbf_present(part, what);
            assert_eq!(part.channels, 1, "{what}: the specular RBF is one channel");
        }
        match &t.factor {
            Some(Factor::Map { file, tensor, scale }) => {
                file.get_f32(tensor, &[None, None, Some(3)]).unwrap();
                assert!(scale.is_finite() && *scale > 0.0, "{what}");
            }
            Some(Factor::NearestPoint { file }) => {
                file.get_f32("points", &[None, Some(2)]).unwrap();
            }
            None => {}
        }
        // The per-pixel diffuse base scales its residual by default (so does a hybrid over one,
        // as here: its `base` settings replace the one-albedo preset); nothing else has a scale.
        let has_base = matches!(*kind, ModelKind::DiffuseBase | ModelKind::Hybrid);
        assert!(t.rbf_scale.is_some() == has_base, "{what}: scale {:?}", t.rbf_scale.is_some());
        // The RBF term's scale: one channel on the factor map's grid.
        if let Some(scale) = &t.rbf_scale {
            let (shape, _) = scale.file.get_f32(&scale.tensor, &[None, None, Some(1)]).unwrap();
            let Some(Factor::Map { file, tensor, .. }) = &t.factor else {
                panic!("{what}: a scale without a map")
            };
            let (map, _) = file.get_f32(tensor, &[None, None, Some(3)]).unwrap();
            assert_eq!(shape[..2], map[..2], "{what}: the scale's grid is the map's");
        }
        if let Some(lobe) = &t.lobe {
            let stride = lobe.family.params();
            if lobe.per_point {
                let (shape, _) = lobe.file.get_f32("points", &[None, Some(2)]).unwrap();
                lobe.file.get_f64("params", &[Some(shape[0]), Some(stride)]).unwrap();
            } else {
                lobe.file.get_f64("params", &[Some(stride)]).unwrap();
            }
        }
        let terms_of_program = [t.rbf.is_some(), t.factor.is_some(), t.lobe.is_some()];
        assert!(terms_of_program.iter().any(|&b| b), "{what}: a recipe with no term");
    }
}

#[test]
fn a_hybrid_takes_its_lobe_from_its_lobe_part_and_the_rest_from_its_diffuse_base() {
    let file = fitted(ModelKind::Hybrid, &[("lobe", json!("lafortune")), ("base", json!({"centres": 30}))]);
    let (lobe_file, rest_file) = refshare::sharing::hybrid::parts(&file).unwrap();
    let (hybrid, lobe, rest) = (terms(&file), terms(&lobe_file), terms(&rest_file));
    assert_eq!(hybrid.program, refshare::gpu::Program::LobePlusRbf);
    assert_eq!(hybrid.lobe, lobe.lobe);
    assert_eq!((hybrid.rbf, hybrid.factor), (rest.rbf, rest.factor));
}

#[test]
fn the_kinds_without_a_form_are_the_ones_the_registry_lists_without() {
    for &kind in ModelKind::all() {
        let listed = registry::gpu_kind_names().split(", ").any(|n| n == kind.name());
        assert_eq!(registry::has_gpu_form(kind), listed, "{}", kind.name());
    }
    assert!(!registry::has_gpu_form(ModelKind::NoSharing));
    let file = fitted(ModelKind::NoSharing, &[]);
    assert_eq!(registry::gpu_recipe(&file).unwrap(), None);
    let regions = fitted(ModelKind::Regions, &[("region_settings", json!({"centres": 30}))]);
    assert_eq!(registry::gpu_recipe(&regions).unwrap(), Some(GpuRecipe::Regions));
}

//! `Scene` — one interface for a capture of one view or many — gives what the single-view and
//! multi-view evaluations give.

use refshare::capture::ImageRole;
use refshare::policy::ImageChoice;
use refshare::registry::{self, FitSettings, ModelKind};
use refshare::scene::Scene;
use refshare::synth::s3::{synthesize_s3, S3Spec};
use refshare::synth::{synthesize, Scene as Synthetic, SynthSpec};

#[test]
fn one_view_scores_as_the_single_view_evaluation() {
    let spec = SynthSpec { scene: Synthetic::S2, size: 20, input_lights: 6, test_lights: 3, seed: 0 };
    let (capture, _) = synthesize(&spec).unwrap();
    let inputs = capture.with_role(ImageRole::Input);
    let (model, _) =
        registry::fit(&capture, &inputs, &FitSettings::new(ModelKind::Lambertian), &mut |_| {}).unwrap();
    let tests = capture.with_role(ImageRole::Test);
    let want = refshare::eval::evaluate(model.as_ref(), &capture, &tests).unwrap();
    let scene = Scene::OneView(std::sync::Arc::new(capture));
    let images = scene.choose_images(&ImageChoice::Test, &[]).unwrap();
    assert_eq!(images, tests.iter().map(|&i| (0, i)).collect::<Vec<_>>());
    let mut done = 0;
    let predicted = scene.predict(model.as_ref(), &images, &mut || done += 1).unwrap();
    assert_eq!(done, images.len());
    let got = scene.score(&images, &predicted).unwrap();
    assert_eq!(got.relative_rms.to_bits(), want.relative_rms.to_bits());
    assert_eq!(got.images.len(), want.images.len());
    assert_eq!(scene.views().len(), 1);
}

#[test]
fn views_score_as_the_multi_view_evaluation_pooled_and_per_view() {
    let spec = S3Spec {
        size: 20,
        cells: 20,
        input_views: 2,
        heldout_views: 1,
        input_lights: 3,
        test_lights: 2,
        seed: 0,
        shape: Default::default(),
    };
    let mv = synthesize_s3(&spec).unwrap().0;
    let inputs: Vec<(usize, usize)> = mv
        .all_images()
        .into_iter()
        .filter(|&(v, i)| mv.views[v].capture.images[i].role == ImageRole::Input)
        .collect();
    let settings = FitSettings::new(ModelKind::Lambertian);
    let (model, _) = refshare::multiview::fit(&mv, &inputs, &settings, &mut |_| {}).unwrap();
    let tests = refshare::policy::choose_view_images(&mv, &ImageChoice::Test, &[]).unwrap();
    let (want, want_images) = refshare::multiview::evaluate_keeping(model.as_ref(), &mv, &tests).unwrap();
    let scene = Scene::Views(std::sync::Arc::new(mv));
    let images = scene.choose_images(&ImageChoice::Test, &[]).unwrap();
    assert_eq!(images, tests);
    let predicted = scene.predict(model.as_ref(), &images, &mut || {}).unwrap();
    assert_eq!(predicted, want_images);
    let got = scene.score(&images, &predicted).unwrap();
    assert_eq!(got.relative_rms.to_bits(), want.relative_rms.to_bits());
    assert_eq!(scene.views().len(), 3);
    // One view's images scored alone are that view's share.
    let first: Vec<_> = images.iter().copied().filter(|at| at.0 == 0).collect();
    let alone = scene.score(&first, &predicted[..first.len()]).unwrap();
    assert_eq!(alone.images.len(), first.len());
    assert!(scene.score(&images, &predicted[1..]).is_err(), "a prediction short is refused");
}

#[test]
fn a_views_transfer_is_the_mesh_views_and_a_single_views_its_own() {
    use refshare::scene::{Shadows, ViewChoice};
    use refshare::transfer::{Transfer, TransferSettings};
    let settings = TransferSettings { order: 2, directions: 64 };
    let spec = SynthSpec { scene: Synthetic::S2, size: 16, input_lights: 4, test_lights: 1, seed: 0 };
    let (capture, _) = synthesize(&spec).unwrap();
    let inputs = capture.with_role(ImageRole::Input);
    let (model, _) =
        registry::fit(&capture, &inputs, &FitSettings::new(ModelKind::Lambertian), &mut |_| {}).unwrap();
    let want =
        Transfer::compute(model.as_ref(), &capture.camera, &capture.geometry, &settings, None, None).unwrap();
    let scene = Scene::OneView(std::sync::Arc::new(capture));
    let (view, from) = scene.view(ViewChoice::First).unwrap();
    assert_eq!(from, "");
    let got = view.transfer(model.as_ref(), &settings, Shadows::Auto, None).unwrap();
    assert_eq!(got, want, "no shadows for a model without them");
    let e = scene.view(ViewChoice::Named("v00")).err().unwrap().to_string();
    assert!(e.contains("view_of") && e.contains("multi-view"), "{e}");

    let s3 = S3Spec {
        size: 16,
        cells: 16,
        input_views: 2,
        heldout_views: 0,
        input_lights: 2,
        test_lights: 1,
        seed: 0,
        shape: Default::default(),
    };
    let mv = synthesize_s3(&s3).unwrap().0;
    let name = mv.views[1].name.clone();
    let want =
        refshare::multiview::transfer_view(model.as_ref(), &mv, &mv.views[1], &settings, true, None).unwrap();
    let scene = Scene::Views(std::sync::Arc::new(mv));
    let (view, from) = scene.view(ViewChoice::Named(&name)).unwrap();
    assert!(from.contains(&name), "{from}");
    let got = view.transfer(model.as_ref(), &settings, Shadows::Auto, None).unwrap();
    assert_eq!(got, want, "the mesh's shadow rays, as transfer_view");
    assert!(got.shadows);
    let e = scene.view(ViewChoice::Named("nope")).err().unwrap().to_string();
    assert!(e.contains("no such view"), "{e}");
}

#[test]
fn cast_shadows_follow_the_kind_on_one_view_and_are_refused_on_views() {
    let spec = SynthSpec { scene: Synthetic::S2, size: 12, input_lights: 3, test_lights: 1, seed: 0 };
    let one = Scene::OneView(std::sync::Arc::new(synthesize(&spec).unwrap().0));
    let s3 = S3Spec {
        size: 12,
        cells: 12,
        input_views: 1,
        heldout_views: 1,
        input_lights: 2,
        test_lights: 1,
        seed: 0,
        shape: Default::default(),
    };
    let views = Scene::Views(std::sync::Arc::new(synthesize_s3(&s3).unwrap().0));
    for kind in [ModelKind::DiffuseBase, ModelKind::Lambertian] {
        let given = FitSettings::new(kind);
        let by_kind = one.fit_settings(&given, None).unwrap().samples.cast_shadows;
        assert_eq!(by_kind, registry::predicts_cast_shadows(&given).unwrap(), "{kind}");
        assert!(!one.fit_settings(&given, Some(false)).unwrap().samples.cast_shadows);
        assert!(one.fit_settings(&given, Some(true)).unwrap().samples.cast_shadows);
        let mesh = views.fit_settings(&given, None).unwrap();
        assert_eq!(mesh, refshare::multiview::mesh_settings(&given), "{kind}");
        let e = views.fit_settings(&given, Some(true)).unwrap_err().to_string();
        assert!(e.starts_with("cast_shadows: "), "{e}");
    }
    assert!(registry::predicts_cast_shadows(&FitSettings::new(ModelKind::DiffuseBase)).unwrap());
}

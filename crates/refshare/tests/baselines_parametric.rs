//! The parametric baselines recover known parameters from noise-free renders of their own
//! model, and the per-point fits fall back to the homogeneous one where samples are too few.

mod baselines_common;

use baselines_common::{max_relative, queries, scene, Lcg};
use refshare::baselines::analytic::{CookTorranceFamily, WardFamily};
use refshare::baselines::lafortune::LafortuneFamily;
use refshare::baselines::parametric::{Family, Homogeneous, ParametricOptions, PerPoint};
use refshare::core::models::{CookTorrance, Lafortune, LafortuneLobe, Ward};
use refshare::core::Vec3;
use refshare::Reflectance;

fn options() -> ParametricOptions {
    ParametricOptions { max_fit_samples: 4000, ..ParametricOptions::default() }
}

/// The fitted model and the truth agree at random local directions inside the sampled domain
/// (views within 55° of the normal: the scenes' normals are within 60° of the view).
fn assert_same_brdf<F: Family>(
    family: &F,
    fitted: &F::Model,
    truth: impl Fn(Vec3, Vec3) -> [f64; 3],
    tol: f64,
) {
    let mut rng = Lcg::new(99);
    for _ in 0..2000 {
        let (l, v) = (rng.cap(70f64.to_radians()), rng.cap(55f64.to_radians()));
        let (a, b) = (family.eval(fitted, l, v), truth(l, v));
        for k in 0..3 {
            assert!(
                (a[k] - b[k]).abs() <= tol * b[k].abs().max(0.05),
                "at l={l:?} v={v:?}: fitted {a:?}, truth {b:?}"
            );
        }
    }
}

#[test]
fn ward_recovers_its_own_parameters() {
    let truth = Ward { kd: [0.5, 0.3, 0.15], ks: [0.06, 0.08, 0.1], alpha: 0.12 };
    let samples = scene(24, 10, 1, |_, l, v| truth.eval_local(l, v));
    let (fit, report) = Homogeneous::fit(WardFamily, &samples, &options()).unwrap();
    let m = fit.model;
    assert!((m.alpha - truth.alpha).abs() < 1e-5 * truth.alpha, "{m:?}");
    for k in 0..3 {
        assert!((m.kd[k] - truth.kd[k]).abs() < 1e-5 * truth.kd[k], "{m:?}");
        assert!((m.ks[k] - truth.ks[k]).abs() < 1e-5 * truth.ks[k], "{m:?}");
    }
    assert!(report.weighted_rms < 1e-7, "{report:?}");
}

#[test]
fn cook_torrance_recovers_its_own_parameters() {
    let truth = CookTorrance { kd: [0.4, 0.4, 0.35], ks: [0.5, 0.45, 0.5], roughness: 0.22, f0: 0.04 };
    let samples = scene(24, 10, 2, |_, l, v| truth.eval_local(l, v));
    let (fit, report) = Homogeneous::fit(CookTorranceFamily::default(), &samples, &options()).unwrap();
    let m = fit.model;
    assert!((m.roughness - truth.roughness).abs() < 1e-5 * truth.roughness, "{m:?}");
    for k in 0..3 {
        assert!((m.kd[k] - truth.kd[k]).abs() < 1e-5 * truth.kd[k], "{m:?}");
        assert!((m.ks[k] - truth.ks[k]).abs() < 1e-5 * truth.ks[k], "{m:?}");
    }
    assert!(report.weighted_rms < 1e-7, "{report:?}");
}

#[test]
fn lafortune_one_lobe_recovers_its_own_brdf() {
    // An unnormalized lobe (|C| ≠ 1): the fit finds the equivalent normalized one. Its ratio
    // cxy/cz is inside the fitted family's [−1, 1] (a lobe with |cxy| > cz is not in it).
    let truth = Lafortune {
        kd: [0.3, 0.25, 0.2],
        lobes: vec![LafortuneLobe { cxy: -0.7, cz: 0.75, exponent: 18.0, rho: [0.9, 1.0, 1.1] }],
    };
    let samples = scene(24, 10, 3, |_, l, v| truth.eval_local(l, v));
    let family = LafortuneFamily::new(1).unwrap();
    let (fit, report) = Homogeneous::fit(family, &samples, &options()).unwrap();
    assert!((fit.model.lobes[0].exponent - 18.0).abs() < 1e-5, "{:?}", fit.model);
    let c = &fit.model.lobes[0];
    let ratio = c.cxy / c.cz;
    assert!((ratio - (-0.7 / 0.75)).abs() < 1e-6, "lobe direction {c:?}");
    assert_same_brdf(&family, &fit.model, |l, v| truth.eval_local(l, v), 1e-5);
    assert!(report.weighted_rms < 1e-6, "{report:?}");
}

#[test]
fn lafortune_two_lobes_recovers_its_own_brdf() {
    let truth = Lafortune {
        kd: [0.2, 0.2, 0.25],
        lobes: vec![
            LafortuneLobe { cxy: -0.70, cz: 0.72, exponent: 6.0, rho: [0.3, 0.25, 0.2] },
            LafortuneLobe { cxy: -1.0, cz: 1.0, exponent: 60.0, rho: [2.0, 2.2, 2.4] },
        ],
    };
    let samples = scene(28, 12, 4, |_, l, v| truth.eval_local(l, v));
    let family = LafortuneFamily::new(2).unwrap();
    let opts = ParametricOptions { random_starts: 8, ..options() };
    let (fit, report) = Homogeneous::fit(family, &samples, &opts).unwrap();
    eprintln!("{report:?}\n{:?}", fit.model);
    assert_same_brdf(&family, &fit.model, |l, v| truth.eval_local(l, v), 1e-3);
    assert!(report.weighted_rms < 1e-4, "{report:?}");
}

#[test]
fn fits_are_deterministic_and_seeded() {
    let truth = Ward { kd: [0.5, 0.3, 0.15], ks: [0.06, 0.08, 0.1], alpha: 0.12 };
    let samples = scene(12, 6, 5, |_, l, v| truth.eval_local(l, v));
    let opts = ParametricOptions { max_fit_samples: 200, ..options() };
    let (a, ra) = Homogeneous::fit(WardFamily, &samples, &opts).unwrap();
    let (b, rb) = Homogeneous::fit(WardFamily, &samples, &opts).unwrap();
    assert_eq!(a.model, b.model);
    assert_eq!(ra, rb);
    assert_eq!(ra.samples, samples.len(), "the cost is over all samples, not the subset");
}

#[test]
fn per_point_fits_beat_homogeneous_and_fall_back_where_samples_are_few() {
    // Roughness varies across the surface (like S2); points with index % 7 == 0 keep 3 samples.
    let side = 10;
    let material = |p: usize| {
        let x = (p % side) as f64 / (side - 1) as f64;
        Ward { kd: [0.4, 0.3, 0.2], ks: [0.1, 0.1, 0.1], alpha: 0.3 - 0.22 * x }
    };
    let mut samples = scene(side, 16, 6, |p, l, v| material(p).eval_local(l, v));
    let keep: Vec<bool> = {
        let mut seen = vec![0usize; side * side];
        samples
            .pixel
            .iter()
            .map(|&p| {
                seen[p as usize] += 1;
                p % 7 != 0 || seen[p as usize] <= 3
            })
            .collect()
    };
    samples = filter(&samples, &keep);
    let opts = ParametricOptions { min_point_samples: 6, ..options() };
    let (homogeneous, h_report) = Homogeneous::fit(WardFamily, &samples, &opts).unwrap();
    let (per_point, p_report) = PerPoint::fit(WardFamily, &samples, &opts).unwrap();
    assert!(p_report.cost < 0.01 * h_report.cost, "per point {p_report:?} vs homogeneous {h_report:?}");
    assert_eq!(p_report.samples, samples.len());
    let mut fell_back = 0;
    for (i, xy) in per_point.points().iter().enumerate() {
        let p = ((xy[1] * side as f32 - 0.5).round() as usize) * side
            + (xy[0] * side as f32 - 0.5).round() as usize;
        let few = samples.pixel.iter().filter(|&&q| q as usize == p).count() < 6;
        assert_eq!(per_point.fallback()[i], few, "point {p}");
        if few {
            fell_back += 1;
            assert_eq!(per_point.models()[i], homogeneous.model, "fallback is the homogeneous fit");
        }
    }
    assert!(fell_back >= 10, "the test must exercise the fallback ({fell_back})");
    // As a Reflectance: evaluating at the samples reproduces them where the point was fitted.
    let q = queries(&samples);
    let mut out = vec![[0.0f32; 3]; q.len()];
    per_point.eval_batch(&q, &mut out);
    let fitted: Vec<usize> = (0..q.len()).filter(|&i| samples.pixel[i] % 7 != 0).collect();
    let got: Vec<[f32; 3]> = fitted.iter().map(|&i| out[i]).collect();
    let want: Vec<[f32; 3]> = fitted.iter().map(|&i| samples.value[i]).collect();
    assert!(max_relative(&got, &want, 0.05) < 1e-3);
}

fn filter(set: &refshare::samples::SampleSet, keep: &[bool]) -> refshare::samples::SampleSet {
    set.select(|i| keep[i])
}

/// Per-point fits from ~10 noisy samples per point (one random normal per point, 11 shared
/// random lights, 3 % multiplicative noise) stay finite and bounded at directions no sample saw:
/// every point's model, at random directions and at the mirror directions of random views, stays
/// below 6× the true BRDF's largest value there. Unregularized, a third of the points put a
/// narrow lobe more than 8× too bright between their samples here.
fn per_point_fit_is_bounded_at_unseen_directions<F: Family>(
    family: F,
    truth: impl Fn(Vec3, Vec3) -> [f64; 3],
) {
    let mut noise = Lcg::new(17);
    let mut samples = scene(12, 11, 21, |_, l, v| truth(l, v));
    for value in &mut samples.value {
        for c in value.iter_mut() {
            *c *= (1.0 + 0.03 * (2.0 * noise.next() - 1.0) * 3f64.sqrt()) as f32;
        }
    }
    let per_pixel = samples.len() as f64 / 144.0;
    assert!((6.0..=11.0).contains(&per_pixel), "about 10 samples per point, got {per_pixel}");
    let (per_point, report) = PerPoint::fit(family.clone(), &samples, &options()).unwrap();
    let fitted = per_point.fallback().iter().filter(|f| !**f).count();
    assert!(fitted >= 100, "most points must be fitted, not fall back ({fitted}; {report:?})");
    let mut rng = Lcg::new(5);
    let directions: Vec<(Vec3, Vec3)> = (0..400)
        .flat_map(|_| {
            let (l, v) = (rng.cap(85f64.to_radians()), rng.cap(60f64.to_radians()));
            [(l, v), (Vec3::new(-v.x, -v.y, v.z), v)]
        })
        .collect();
    let brightest = |f: [f64; 3]| f.iter().copied().fold(0.0f64, f64::max);
    let true_max = directions.iter().map(|&(l, v)| brightest(truth(l, v))).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for model in per_point.models() {
        for &(l, v) in &directions {
            let f = family.eval(model, l, v);
            assert!(f.iter().all(|c| c.is_finite()), "{model:?} at l={l:?} v={v:?}: {f:?}");
            worst = worst.max(brightest(f));
        }
    }
    assert!(worst <= 6.0 * true_max, "largest prediction {worst} vs true max {true_max} ({report:?})");
}

#[test]
fn per_point_ward_from_ten_noisy_samples_is_bounded() {
    let truth = Ward { kd: [0.3, 0.25, 0.2], ks: [0.08, 0.08, 0.09], alpha: 0.1 };
    per_point_fit_is_bounded_at_unseen_directions(WardFamily, |l, v| truth.eval_local(l, v));
}

#[test]
fn per_point_cook_torrance_from_ten_noisy_samples_is_bounded() {
    let truth = CookTorrance { kd: [0.3, 0.25, 0.2], ks: [0.4, 0.4, 0.45], roughness: 0.12, f0: 0.04 };
    per_point_fit_is_bounded_at_unseen_directions(CookTorranceFamily::default(), |l, v| {
        truth.eval_local(l, v)
    });
}

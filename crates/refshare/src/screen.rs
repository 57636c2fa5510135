//! The screen of `auto`: a model must stay plausible away from its samples before it can be
//! chosen. Cross-validation over a handful of input photographs only asks a model about lights
//! near the inputs; a shared residual that is wrong everywhere else (a linear kernel grows
//! linearly outside its samples' hull) passes it, and a new light then shows the garbage.
//!
//! The model is evaluated at up to [`ScreenSettings::max_points`] fitted surface points (each
//! point's normal and view as sampled) under [`ScreenSettings::directions`] light directions
//! spread over the point's upper hemisphere, cosine-weighted (a spherical Fibonacci set, so the
//! evaluations are an equal-weight estimate of cosine-weighted integrals). Three tests:
//!
//! - **radiance**: `f(l, v)`, the radiance per unit irradiance, against the point's bound
//!   `k · max(f_max(x), median_x f_max)`, where `f_max(x)` is the largest BRDF value observed at
//!   the point in any input channel (the median over points stands in for points that only saw
//!   grazing or dim lights). Highlights a point never saw legitimately exceed it over a small
//!   solid angle; a model over its bound on more than [`ScreenSettings::over_share`] of all
//!   evaluations is rejected.
//! - **directional albedo**: `ρ(x, v) = ∫ f cos θi dω ≈ π/N Σ f(lᵢ)` per channel. A capture's
//!   radiance scale is arbitrary (camera gain, light units), so the limit is in the capture's
//!   own unit: `max(1, albedo_slack · ρ_obs)`, where `ρ_obs` is the largest `π · f_max(x)` among
//!   the points (what a white Lambertian surface as bright as the brightest observation would
//!   have). A model above it at more than [`ScreenSettings::over_share`] of the points is rejected.
//! - **finite**: any non-finite or negative-infinite prediction rejects.
//!
//! The constants could not be chosen by leave-one-object-out: on the eight DiLiGenT objects no
//! anchored candidate comes near them, and replaying the radiance share from 2 % to off changes
//! nothing (docs/RESULTS.md, "auto's screen"). They catch the failures the folds missed before
//! the anchors (38 % of evaluations over the bound on the cat at K = 10), with room for
//! highlights no input saw.

use crate::samples::SampleSet;
use refshare_core::{Frame, Reflectance, ShadingPoint, Vec3};
use std::f64::consts::PI;

/// The default `k` of the radiance bound; Lafortune's peak bound uses it too.
pub const RADIANCE_FACTOR: f64 = 3.0;

/// How strictly a model is screened (module docs).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScreenSettings {
    /// Light directions per point.
    pub directions: usize,
    /// Surface points screened (evenly strided over the fitted ones).
    pub max_points: usize,
    /// `k` of the radiance bound.
    pub radiance_factor: f64,
    /// Largest share of evaluations (radiance) or points (albedo) allowed over their bound.
    pub over_share: f64,
    /// Slack on the brightest observation's albedo in the directional-albedo limit.
    pub albedo_slack: f64,
}

impl Default for ScreenSettings {
    fn default() -> Self {
        ScreenSettings {
            directions: 256,
            max_points: 3000,
            radiance_factor: RADIANCE_FACTOR,
            over_share: 0.10,
            albedo_slack: 1.5,
        }
    }
}

/// What the screen measured of one model.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScreenResult {
    /// Points screened.
    pub points: usize,
    /// Directions per point.
    pub directions: usize,
    /// Share of evaluations above the radiance bound.
    pub over_radiance: f64,
    /// Largest prediction relative to its point's bound.
    pub worst_ratio: f64,
    /// Share of points whose directional albedo exceeds the limit.
    pub over_albedo: f64,
    /// The directional-albedo limit used (capture units).
    pub albedo_limit: f64,
    /// 99th percentile of the points' largest directional albedo.
    pub albedo_p99: f64,
    /// Non-finite predictions.
    pub non_finite: usize,
    /// Why the model was rejected (`None`: it passed).
    pub rejected: Option<String>,
}

impl ScreenResult {
    /// Whether the model passed.
    pub fn passed(&self) -> bool {
        self.rejected.is_none()
    }

    /// One line for a report.
    pub fn line(&self) -> String {
        let verdict = self.rejected.as_deref().map_or("passed".to_string(), |r| format!("REJECTED: {r}"));
        format!(
            "screen {}x{}: {:.1} % over radiance bound (worst {:.3e}x), directional albedo p99 {:.3} \
             (limit {:.3}, {:.1} % over); {verdict}",
            self.points,
            self.directions,
            100.0 * self.over_radiance,
            self.worst_ratio,
            self.albedo_p99,
            self.albedo_limit,
            100.0 * self.over_albedo,
        )
    }
}

/// `n` cosine-weighted directions over the local upper hemisphere (`z` up), a spherical
/// Fibonacci set: deterministic and evenly spread.
pub fn cosine_directions(n: usize) -> Vec<Vec3> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            // Uniform in the disc (r² = (i + ½)/n), lifted to the hemisphere: cosine-weighted.
            let r2 = (i as f64 + 0.5) / n as f64;
            let (r, phi) = (r2.sqrt(), golden * i as f64);
            Vec3 { x: r * phi.cos(), y: r * phi.sin(), z: (1.0 - r2).max(0.0).sqrt() }
        })
        .collect()
}

/// One screened point: where it is and what it saw.
struct Point {
    xy: [f64; 2],
    n: Vec3,
    v: Vec3,
    f_max: f64,
}

/// The fitted points of `samples`, at most `max` of them evenly strided, each with the largest
/// BRDF value observed there.
fn fitted_points(samples: &SampleSet, max: usize) -> Vec<Point> {
    let mut first: std::collections::BTreeMap<u32, (usize, f64)> = Default::default();
    for i in 0..samples.len() {
        let f = samples.value[i].iter().fold(0f64, |m, &c| m.max(c as f64));
        let e = first.entry(samples.pixel[i]).or_insert((i, f));
        e.1 = e.1.max(f);
    }
    let all: Vec<(usize, f64)> = first.into_values().collect();
    let stride = all.len().div_ceil(max.max(1)).max(1);
    all.iter()
        .step_by(stride)
        .map(|&(i, f_max)| Point {
            xy: samples.xy[i].map(|c| c as f64),
            n: samples.normal[i],
            v: samples.view[i],
            f_max,
        })
        .collect()
}

/// Screen `model` on the fitted points of `samples` (module docs).
pub fn screen(model: &dyn Reflectance, samples: &SampleSet, settings: &ScreenSettings) -> ScreenResult {
    let points = fitted_points(samples, settings.max_points);
    let mut result =
        ScreenResult { points: points.len(), directions: settings.directions, ..Default::default() };
    if points.is_empty() || settings.directions == 0 {
        result.rejected = Some("no fitted points to screen".into());
        return result;
    }
    let mut f_max: Vec<f32> = points.iter().map(|p| p.f_max as f32).collect();
    let floor = crate::stats::median(&mut f_max) as f64;
    let rho_obs = PI * points.iter().fold(0f64, |m, p| m.max(p.f_max));
    result.albedo_limit = (settings.albedo_slack * rho_obs).max(1.0);
    let local = cosine_directions(settings.directions);
    let n_dir = local.len();
    let mut queries = Vec::with_capacity(n_dir * points.len());
    for p in &points {
        let frame = Frame::from_normal(p.n);
        queries.extend(local.iter().map(|&d| ShadingPoint {
            xy: p.xy,
            n: p.n,
            l: frame.to_world(d),
            v: p.v,
        }));
    }
    let mut out = vec![[0f32; 3]; queries.len()];
    for (q, o) in queries.chunks(1 << 14).zip(out.chunks_mut(1 << 14)) {
        model.eval_batch(q, o);
    }
    let (mut over, mut over_albedo) = (0usize, 0usize);
    let mut albedo_max = Vec::with_capacity(points.len());
    for (p, values) in points.iter().zip(out.chunks_exact(n_dir)) {
        let bound = settings.radiance_factor * p.f_max.max(floor);
        let mut sum = [0f64; 3];
        for v in values {
            if v.iter().any(|c| !c.is_finite()) {
                result.non_finite += 1;
                continue;
            }
            let peak = v.iter().fold(0f64, |m, &c| m.max(c as f64));
            if peak > bound {
                over += 1;
            }
            result.worst_ratio = result.worst_ratio.max(peak / bound.max(f64::MIN_POSITIVE));
            (0..3).for_each(|k| sum[k] += v[k] as f64);
        }
        let albedo = sum.iter().fold(0f64, |m, &s| m.max(PI * s / n_dir as f64));
        if albedo > result.albedo_limit {
            over_albedo += 1;
        }
        albedo_max.push(albedo as f32);
    }
    result.over_radiance = over as f64 / out.len() as f64;
    result.over_albedo = over_albedo as f64 / points.len() as f64;
    result.albedo_p99 = crate::stats::quantile(&mut albedo_max, 0.99) as f64;
    result.rejected = verdict(&result, settings);
    result
}

/// Why `r` fails the screen, if it does.
fn verdict(r: &ScreenResult, s: &ScreenSettings) -> Option<String> {
    if r.non_finite > 0 {
        return Some(format!("{} non-finite predictions", r.non_finite));
    }
    if r.over_radiance > s.over_share {
        return Some(format!(
            "predicts more than {}x the brightest observation at {:.1} % of points x directions (allowed {:.0} %)",
            s.radiance_factor,
            100.0 * r.over_radiance,
            100.0 * s.over_share
        ));
    }
    if r.over_albedo > s.over_share {
        return Some(format!(
            "directional albedo above {:.3} at {:.1} % of points (allowed {:.0} %)",
            r.albedo_limit,
            100.0 * r.over_albedo,
            100.0 * s.over_share
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A white Lambertian surface of albedo `albedo` observed at 50 points under 4 lights.
    fn observed(albedo: f32) -> SampleSet {
        let mut set = SampleSet::default();
        for p in 0..50u32 {
            let n = Vec3::new(0.01 * p as f64, 0.0, 1.0).normalize();
            for (j, l) in
                [Vec3::Z, Vec3::new(0.3, 0.0, 1.0), Vec3::new(0.0, 0.4, 1.0), Vec3::new(-0.2, 0.2, 1.0)]
                    .into_iter()
                    .enumerate()
            {
                set.xy.push([p as f32 / 50.0, 0.5]);
                set.normal.push(n);
                set.light.push(l.normalize());
                set.view.push(Vec3::Z);
                set.value.push([albedo / std::f32::consts::PI; 3]);
                set.image.push(j as u32);
                set.pixel.push(p);
            }
        }
        set
    }

    /// `f = scale/π · g(n·l)`, per channel.
    struct Shaped<G: Fn(f64) -> f64 + Send + Sync>(G);
    impl<G: Fn(f64) -> f64 + Send + Sync> Reflectance for Shaped<G> {
        fn name(&self) -> String {
            "shaped".into()
        }
        fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
            for (q, o) in queries.iter().zip(out) {
                *o = [((self.0)(q.n.dot(q.l)) / PI) as f32; 3];
            }
        }
    }

    #[test]
    fn the_model_that_made_the_data_passes() {
        let r = screen(&Shaped(|_| 0.6), &observed(0.6), &ScreenSettings::default());
        assert!(r.passed(), "{}", r.line());
        assert_eq!((r.points, r.non_finite), (50, 0));
        assert!((r.albedo_p99 - 0.6).abs() < 1e-4 && r.worst_ratio < 1.0 / 3.0 + 1e-6, "{}", r.line());
    }

    #[test]
    fn growth_towards_grazing_lights_no_input_saw_is_rejected() {
        // Matches the data near the normal, 20x brighter at grazing incidence.
        let r = screen(
            &Shaped(|c: f64| 0.6 * (1.0 + 19.0 * (1.0 - c).powi(2))),
            &observed(0.6),
            &ScreenSettings::default(),
        );
        assert!(r.rejected.as_deref().is_some_and(|w| w.contains("brightest observation")), "{}", r.line());
    }

    #[test]
    fn a_directional_albedo_above_the_limit_is_rejected() {
        // 2.5x the observed everywhere: under the radiance bound (3x) but not the albedo limit
        // max(1, 1.5 · 0.6) = 1.
        let r = screen(&Shaped(|_| 1.5), &observed(0.6), &ScreenSettings::default());
        assert!(r.over_radiance == 0.0 && (r.albedo_limit - 1.0).abs() < 1e-9, "{}", r.line());
        assert!(r.rejected.as_deref().is_some_and(|w| w.contains("directional albedo")), "{}", r.line());
    }

    #[test]
    fn non_finite_predictions_and_empty_samples_are_rejected() {
        let r = screen(
            &Shaped(|c: f64| if c > 0.9 { f64::NAN } else { 0.6 }),
            &observed(0.6),
            &ScreenSettings::default(),
        );
        assert!(r.non_finite > 0 && !r.passed(), "{}", r.line());
        assert!(!screen(&Shaped(|_| 0.6), &SampleSet::default(), &ScreenSettings::default()).passed());
    }

    #[test]
    fn cosine_directions_integrate_cosine_weighted_moments() {
        // E[cos θ] under the cosine-weighted density is 2/3; E[x] = E[y] = 0.
        let d = cosine_directions(4096);
        let n = d.len() as f64;
        let mean_z = d.iter().map(|v| v.z).sum::<f64>() / n;
        let mean_x = d.iter().map(|v| v.x).sum::<f64>() / n;
        assert!((mean_z - 2.0 / 3.0).abs() < 1e-3, "{mean_z}");
        assert!(mean_x.abs() < 1e-3, "{mean_x}");
        assert!(d.iter().all(|v| (v.length() - 1.0).abs() < 1e-12 && v.z > 0.0));
    }
}

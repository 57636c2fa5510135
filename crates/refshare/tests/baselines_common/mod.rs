//! Sample sets built directly from analytic models, for the baseline tests: surface points with
//! random normals seen from `+z`, lit by one random directional light per "image", so each
//! point has (up to) one sample per image, as in a real capture.

use refshare::core::angles::uvw_from_directions;
use refshare::core::{Frame, Vec3};
use refshare::samples::SampleSet;

/// A tiny deterministic generator for test scenes.
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Lcg(seed.wrapping_mul(6364136223846793005).wrapping_add(1))
    }
    /// Uniform in `[0, 1)`.
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A unit vector with `z ≥ cos(max_angle)`, uniform over that cap.
    pub fn cap(&mut self, max_angle: f64) -> Vec3 {
        let z = 1.0 - self.next() * (1.0 - max_angle.cos());
        let phi = 2.0 * std::f64::consts::PI * self.next();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// Surface points on a `side × side` grid of `(x, y)` with random normals within 60° of `+z`,
/// `images` random lights within 75° of `+z`, view `+z`. `brdf(point, l_local, v_local)` gives
/// the BRDF value; samples with `n·l ≤ 0.02` are dropped (attached shadow).
pub fn scene(
    side: usize,
    images: usize,
    seed: u64,
    brdf: impl Fn(usize, Vec3, Vec3) -> [f64; 3],
) -> SampleSet {
    let mut rng = Lcg::new(seed);
    let lights: Vec<Vec3> = (0..images).map(|_| rng.cap(75f64.to_radians())).collect();
    let mut set = SampleSet::default();
    let v = Vec3::Z;
    for p in 0..side * side {
        let n = rng.cap(60f64.to_radians());
        let xy = [((p % side) as f32 + 0.5) / side as f32, ((p / side) as f32 + 0.5) / side as f32];
        let frame = Frame::from_normal(n);
        for (i, &l) in lights.iter().enumerate() {
            let cos_i = n.dot(l);
            if cos_i <= 0.02 || n.dot(v) <= 0.0 {
                continue;
            }
            let f = brdf(p, frame.to_local(l), frame.to_local(v));
            let uvw = uvw_from_directions(n, l, v).expect("above the horizon");
            set.xy.push(xy);
            set.uvw.push(uvw.map(|c| c as f32));
            set.value.push(f.map(|c| c as f32));
            set.weight.push(cos_i as f32);
            set.normal.push(n);
            set.light.push(l);
            set.view.push(v);
            set.image.push(i as u32);
            set.pixel.push(p as u32);
        }
    }
    set
}

/// The shading points of the samples of `set` (to evaluate a model where it was fitted).
pub fn queries(set: &SampleSet) -> Vec<refshare::ShadingPoint> {
    (0..set.len())
        .map(|i| refshare::ShadingPoint {
            xy: [set.xy[i][0] as f64, set.xy[i][1] as f64],
            n: set.normal[i],
            l: set.light[i],
            v: set.view[i],
        })
        .collect()
}

/// Largest relative difference `|a − b| / max(|b|, floor)` over all channels.
pub fn max_relative(a: &[[f32; 3]], b: &[[f32; 3]], floor: f32) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs() / y[k].abs().max(floor)))
        .fold(0.0, f32::max)
}

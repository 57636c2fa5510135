//! The light sets of the synthetic scenes (docs/protocol.md, "Synthetic scenes"); all directional,
//! irradiance 1 (intensity `[1, 1, 1]`).
//!
//! **S1** (lights in the x–z plane, `l = (sin α, 0, cos α)`, `α = 2θd` from the `+z` view):
//! - input `i` of `n`: `θd = (π/2) · i / n`, `i = 0 … n−1` (evenly over `[0, π/2)`, the first is
//!   light = view);
//! - test `j` of `T`: `θd = (π/2) · (j + o) / T`, `j = 0 … T−1`, with the offset `o = 1/2` when `n`
//!   is odd and `o = 1/2 − 2^−(k+1)` when `2^k` is the largest power of two dividing `n ≥ 2`
//!   (so `1/4` for the default `n = 10`, `3/8` for `n = 4`, `1/2` for `n = 0`). This offset makes
//!   every test θd provably different from every input θd: `(j + o)/T = i/n` would need
//!   `2^(k+1)` to divide `n`.
//!
//! **S2** (elevation ≥ 20°, i.e. `l.z ≥ sin 20°`): two Fibonacci spirals on that spherical cap,
//! each spread evenly by area: point `i` of `N` has `z = 1 − (1 − sin 20°)(i + ½)/N` and azimuth
//! `φ0 + i·π(3 − √5)`. Inputs are the `K`-point spiral with `φ0` drawn from the seed; tests are the
//! `T`-point spiral with `φ0 + π`. The half-turn keeps the sets apart even when `K = T` (then the
//! `z` values coincide but every azimuth differs by π); tests assert a minimum separation.

use refshare_capture::Light;
use refshare_core::Vec3;
use std::f64::consts::{FRAC_PI_2, PI};

/// The unit intensity of every synthetic light.
pub const UNIT: [f32; 3] = [1.0, 1.0, 1.0];

/// The lowest S2 light elevation above the horizon, degrees.
pub const S2_MIN_ELEVATION_DEG: f64 = 20.0;

/// The S1 light for half-angle `theta_d` (radians): `α = 2θd` from the view in the x–z plane.
pub fn s1_light(theta_d: f64) -> Light {
    let (s, c) = (2.0 * theta_d).sin_cos();
    Light::directional(Vec3::new(s, 0.0, c), UNIT)
}

/// The `θd` of the `n` S1 input lights: `(π/2)·i/n`.
pub fn s1_input_theta_d(n: usize) -> Vec<f64> {
    (0..n).map(|i| FRAC_PI_2 * i as f64 / n as f64).collect()
}

/// The offset `o` of the S1 test grid for `n` inputs (module documentation).
pub fn s1_test_offset(n: usize) -> f64 {
    if n == 0 || n % 2 == 1 {
        return 0.5;
    }
    let k = n.trailing_zeros() as i32;
    0.5 - 2f64.powi(-(k + 1))
}

/// The `θd` of the `t` S1 test lights for `n` inputs: `(π/2)(j + o)/t`.
pub fn s1_test_theta_d(n: usize, t: usize) -> Vec<f64> {
    let o = s1_test_offset(n);
    (0..t).map(|j| FRAC_PI_2 * (j as f64 + o) / t as f64).collect()
}

/// The S1 input and test lights.
pub fn s1_lights(inputs: usize, tests: usize) -> (Vec<Light>, Vec<Light>) {
    (
        s1_input_theta_d(inputs).into_iter().map(s1_light).collect(),
        s1_test_theta_d(inputs, tests).into_iter().map(s1_light).collect(),
    )
}

/// `n` unit directions on a Fibonacci spiral over the cap `z ≥ sin(min_elevation)`, starting at
/// azimuth `phi0` (radians).
pub fn fibonacci_cap(n: usize, min_elevation_deg: f64, phi0: f64) -> Vec<Vec3> {
    let z_min = min_elevation_deg.to_radians().sin();
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (1.0 - z_min) * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (s, c) = (phi0 + golden * i as f64).sin_cos();
            Vec3::new(r * c, r * s, z)
        })
        .collect()
}

/// The S2 input and test lights (module documentation); `seed` rotates both spirals.
pub fn s2_lights(inputs: usize, tests: usize, seed: u64) -> (Vec<Light>, Vec<Light>) {
    let phi0 = 2.0 * PI * unit_interval(seed);
    let to_lights = |dirs: Vec<Vec3>| dirs.into_iter().map(|d| Light::directional(d, UNIT)).collect();
    (
        to_lights(fibonacci_cap(inputs, S2_MIN_ELEVATION_DEG, phi0)),
        to_lights(fibonacci_cap(tests, S2_MIN_ELEVATION_DEG, phi0 + PI)),
    )
}

/// A number in `[0, 1)` from `seed` (the first draw of SplitMix64), so that the seed is the only
/// source of randomness.
fn unit_interval(seed: u64) -> f64 {
    refshare_rbf::SplitMix64::new(seed).unit_f64()
}

#[cfg(test)]
mod tests {
    use super::*;
    use refshare_capture::LightKind;

    fn dir(l: &Light) -> Vec3 {
        match l.kind {
            LightKind::Directional { direction } => direction,
            LightKind::Point { .. } => unreachable!("synthetic lights are directional"),
        }
    }

    #[test]
    fn s1_test_angles_never_equal_input_angles() {
        // Exact check in integers: (j + o)/t = i/n with o = p/q  <=>  (j q + p) n = i q t.
        for n in 0..=64usize {
            let o = s1_test_offset(n);
            let q = 1u64 << 20;
            let p = (o * q as f64) as u64;
            assert_eq!(p as f64 / q as f64, o, "offset is dyadic");
            for t in 1..=64u64 {
                for j in 0..t {
                    let lhs = (j * q + p) * n as u64;
                    let i = lhs / (q * t);
                    assert!(
                        n == 0 || i * q * t != lhs || i >= n as u64,
                        "n={n} t={t} j={j} collides with an input"
                    );
                }
            }
        }
    }

    #[test]
    fn s1_lights_lie_in_the_xz_plane_at_twice_theta_d() {
        let (inputs, tests) = s1_lights(10, 21);
        assert_eq!((inputs.len(), tests.len()), (10, 21));
        assert!((dir(&inputs[0]) - Vec3::Z).length() < 1e-15, "first input: light = view");
        for (l, td) in tests.iter().zip(s1_test_theta_d(10, 21)) {
            let d = dir(l);
            assert_eq!(d.y, 0.0);
            assert!((d.z.clamp(-1.0, 1.0).acos() - 2.0 * td).abs() < 1e-12);
            assert!((0.0..FRAC_PI_2).contains(&td));
        }
    }

    #[test]
    fn s2_lights_are_above_20_degrees_disjoint_and_seeded() {
        let z_min = S2_MIN_ELEVATION_DEG.to_radians().sin();
        for (k, t, seed) in [(10, 40, 0), (5, 40, 1), (12, 12, 7), (3, 7, 99), (30, 60, 5)] {
            let (inputs, tests) = s2_lights(k, t, seed);
            assert_eq!((inputs.len(), tests.len()), (k, t));
            for l in inputs.iter().chain(&tests) {
                let d = dir(l);
                assert!((d.length() - 1.0).abs() < 1e-12 && d.z >= z_min, "{d:?}");
            }
            for a in &inputs {
                for b in &tests {
                    let angle = dir(a).dot(dir(b)).clamp(-1.0, 1.0).acos();
                    assert!(angle > 1e-3, "k={k} t={t}: an input and a test light coincide");
                }
            }
        }
        assert_eq!(s2_lights(10, 40, 3), s2_lights(10, 40, 3));
        assert_ne!(s2_lights(10, 40, 3).0, s2_lights(10, 40, 4).0);
    }

    #[test]
    fn fibonacci_cap_spreads_points_over_the_cap() {
        // The nearest-neighbour distance of an even spread varies little between points.
        let pts = fibonacci_cap(200, 20.0, 0.3);
        let nearest: Vec<f64> = pts
            .iter()
            .enumerate()
            .map(|(i, a)| {
                pts.iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, b)| (*a - *b).length())
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let min = nearest.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = nearest.iter().cloned().fold(0.0, f64::max);
        assert!(max / min < 2.5, "nearest-neighbour spread {min}..{max}");
    }
}

//! Properties of the BRDF-domain coordinates over random directions: round trips, reciprocity,
//! invariance under rotation about the normal, agreement with a plain vector-algebra reference,
//! and no NaN at the singular configurations.

use proptest::prelude::*;
use refshare_core::angles::{
    directions_from_half_diff, half_diff, half_diff_local, halfway_difference_local,
    iso_angles_from_directions, iso_angles_local, uvw, uvw_from_directions, uvw_local, HalfDiff,
    HorizonError,
};
use refshare_core::{Frame, Vec3};
use std::f64::consts::{FRAC_PI_2, PI};

/// A unit direction with polar angle `acos(cos_t)` and azimuth `phi` in the local frame.
fn dir(cos_t: f64, phi: f64) -> Vec3 {
    let s = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), cos_t)
}

/// Directions strictly above the local horizon.
fn upper() -> impl Strategy<Value = Vec3> {
    (1e-6f64..=1.0, -PI..PI).prop_map(|(c, p)| dir(c, p))
}

/// Any unit direction (for normals).
fn sphere() -> impl Strategy<Value = Vec3> {
    (-1.0f64..=1.0, -PI..PI).prop_map(|(c, p)| dir(c, p))
}

/// Rotation of `x` about the unit axis `k` by `angle` (Rodrigues).
fn rotate(x: Vec3, k: Vec3, angle: f64) -> Vec3 {
    let (s, c) = angle.sin_cos();
    x * c + k.cross(x) * s + k * (k.dot(x) * (1.0 - c))
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    d.min(2.0 * PI - d)
}

fn all_finite(hd: &HalfDiff) -> bool {
    [hd.theta_h, hd.phi_h, hd.theta_d, hd.phi_d].iter().all(|x| x.is_finite())
}

proptest! {
    #[test]
    fn directions_round_trip_through_half_diff(l in upper(), v in upper()) {
        let hd = half_diff_local(l, v);
        let (l2, v2) = directions_from_half_diff(&hd);
        prop_assert!((l - l2).length() < 1e-9, "l {l:?} -> {l2:?} via {hd:?}");
        prop_assert!((v - v2).length() < 1e-9, "v {v:?} -> {v2:?} via {hd:?}");
    }

    #[test]
    fn half_diff_round_trips_through_directions(
        theta_h in 1e-3f64..FRAC_PI_2, phi_h in -3.1f64..3.1,
        theta_d in 1e-3f64..FRAC_PI_2, phi_d in -3.1f64..3.1,
    ) {
        let hd = HalfDiff { theta_h, phi_h, theta_d, phi_d };
        let (l, v) = directions_from_half_diff(&hd);
        prop_assert!((l.length() - 1.0).abs() < 1e-12 && (v.length() - 1.0).abs() < 1e-12);
        let back = half_diff_local(l, v);
        prop_assert!((back.theta_h - theta_h).abs() < 1e-9 && (back.theta_d - theta_d).abs() < 1e-9);
        prop_assert!(angle_diff(back.phi_h, phi_h) < 1e-8 && angle_diff(back.phi_d, phi_d) < 1e-8,
            "{hd:?} -> {back:?}");
    }

    #[test]
    fn swapping_light_and_view_leaves_uvw_unchanged(n in sphere(), l in upper(), v in upper()) {
        let f = Frame::from_normal(n);
        let (lw, vw) = (f.to_world(l), f.to_world(v));
        let a = uvw_from_directions(n, lw, vw).unwrap();
        let b = uvw_from_directions(n, vw, lw).unwrap();
        prop_assert!(dist3(a, b) < 1e-9, "{a:?} vs {b:?}");
        // The full angles: same θh, θd, φh; φd moves by π.
        let (h1, h2) = (half_diff_local(l, v), half_diff_local(v, l));
        prop_assert!((h1.theta_h - h2.theta_h).abs() < 1e-12 && (h1.theta_d - h2.theta_d).abs() < 1e-12);
        if h1.theta_d > 1e-6 {
            prop_assert!(angle_diff(h1.phi_d + PI, h2.phi_d) < 1e-8);
        }
    }

    #[test]
    fn uvw_is_invariant_under_rotation_about_the_normal(
        n in sphere(), l in upper(), v in upper(), angle in -PI..PI, tangent in sphere(),
    ) {
        let f = Frame::from_normal(n);
        let (lw, vw) = (f.to_world(l), f.to_world(v));
        let a = uvw_from_directions(n, lw, vw).unwrap();
        let b = uvw_from_directions(n, rotate(lw, n, angle), rotate(vw, n, angle)).unwrap();
        prop_assert!(dist3(a, b) < 1e-9, "{a:?} vs {b:?}");
        // A different choice of tangent (a rotated local frame) changes φh, not (u, v, w).
        let g = Frame::from_normal_tangent(n, tangent);
        let c = uvw(&half_diff(&g, lw, vw));
        prop_assert!(dist3(a, c) < 1e-9, "{a:?} vs {c:?}");
    }

    #[test]
    fn angles_agree_with_a_plain_vector_reference(l in upper(), v in upper()) {
        let hd = half_diff_local(l, v);
        let h = (l + v).normalize();
        prop_assume!(h.z < 1.0 - 1e-6 && l.dot(h) < 1.0 - 1e-6);
        prop_assert!((hd.theta_h - h.z.clamp(-1.0, 1.0).acos()).abs() < 1e-6);
        prop_assert!((hd.theta_d - l.dot(h).clamp(-1.0, 1.0).acos()).abs() < 1e-6);
        // The h frame's x axis lies in the plane of n and h, pointing away from n.
        let x_h = -(Vec3::Z - h * h.z).normalize();
        let y_h = h.cross(x_h);
        let phi_d = l.dot(y_h).atan2(l.dot(x_h));
        prop_assert!(angle_diff(hd.phi_d, phi_d) < 1e-6, "{} vs {phi_d}", hd.phi_d);
        prop_assert!(angle_diff(hd.phi_h, h.y.atan2(h.x)) < 1e-6);
    }

    #[test]
    fn iso_angles_reduce_phi_d_into_zero_to_pi(l in upper(), v in upper()) {
        let iso = iso_angles_local(l, v);
        prop_assert!((0.0..PI).contains(&iso.phi_d));
        let w = iso.uvw();
        prop_assert!(dist3(w, uvw(&half_diff_local(l, v))) < 1e-12);
        prop_assert!((0.0..=1.0).contains(&w[2]) && w[0].hypot(w[1]) <= 1.0 + 1e-12);
    }

    #[test]
    fn fast_uvw_equals_uvw_of_the_isotropic_angles(n in sphere(), l in upper(), v in upper()) {
        let a = uvw_local(l, v);
        prop_assert!(dist3(a, iso_angles_local(l, v).uvw()) < 1e-9, "{a:?}");
        let f = Frame::from_normal(n);
        let (lw, vw) = (f.to_world(l), f.to_world(v));
        let world = uvw_from_directions(n, lw, vw).unwrap();
        let iso = iso_angles_from_directions(n, lw, vw).unwrap().uvw();
        prop_assert!(dist3(world, iso) < 1e-9, "{world:?} vs {iso:?}");
    }

    #[test]
    fn difference_vector_agrees_with_the_isotropic_angles(l in upper(), v in upper()) {
        let (sh, ch, d) = halfway_difference_local(l, v);
        let iso = iso_angles_local(l, v);
        prop_assert!((sh - iso.theta_h.sin()).abs() < 1e-12 && (ch - iso.theta_h.cos()).abs() < 1e-12);
        // IsoAngles folds φd into [0, π): d agrees up to the reciprocal flip (−dx, −dy, dz).
        let e = iso.difference_vector();
        let flip = Vec3::new(-e.x, -e.y, e.z);
        prop_assert!((d - e).length().min((d - flip).length()) < 1e-9, "{d:?} vs {e:?}");
    }

    #[test]
    fn retro_reflection_maps_to_w_zero(l in upper()) {
        let q = uvw_from_directions(Vec3::Z, l, l).unwrap();
        prop_assert!(q.iter().all(|x| x.is_finite()));
        prop_assert_eq!(q[2], 0.0);
        // θh is then the angle of l itself; φd is fixed at 0, so v = 0 and u = sin θh.
        prop_assert!((q[0] - l.x.hypot(l.y)).abs() < 1e-9 && q[1] == 0.0, "{q:?}");
    }

    #[test]
    fn near_singular_configurations_give_finite_angles(
        c in 0.0f64..=1.0, phi in -PI..PI, eps in prop_oneof![Just(0.0), 1e-300f64..1e-12, 1e-12f64..1e-6],
    ) {
        let l = dir(c, phi);
        // Nearly retro-reflective, nearly mirror about n, grazing.
        let cases = [
            (l, (l + Vec3::new(eps, -eps, eps)).normalize()),
            (l, Vec3::new(-l.x + eps, -l.y, l.z).normalize()),
            (dir(eps, phi), dir(eps, phi + 1.0)),
            (dir(eps, phi), Vec3::Z),
        ];
        for (a, b) in cases {
            let hd = half_diff_local(a, b);
            prop_assert!(all_finite(&hd), "{a:?} {b:?} -> {hd:?}");
            prop_assert!(uvw(&hd).iter().all(|x| x.is_finite()));
            prop_assert!(iso_angles_local(a, b).uvw().iter().all(|x| x.is_finite()));
            prop_assert!(uvw_local(a, b).iter().all(|x| x.is_finite()));
        }
    }
}

#[test]
fn halfway_at_normal_round_trips_and_has_no_noise_angle() {
    // Mirror configurations: h = n exactly, so φh is fixed to 0 and φd is the azimuth of l.
    for (theta, phi) in [(0.3, 0.0), (0.9, 2.0), (1.4, -2.5)] {
        let l = dir(f64::cos(theta), phi);
        let v = Vec3::new(-l.x, -l.y, l.z);
        let hd = half_diff_local(l, v);
        assert_eq!(hd.phi_h, 0.0);
        assert!(hd.theta_h.abs() < 1e-12);
        let (l2, v2) = directions_from_half_diff(&hd);
        assert!((l - l2).length() < 1e-12 && (v - v2).length() < 1e-12);
        let iso = iso_angles_local(l, v);
        assert_eq!(iso.phi_d, 0.0, "isotropic φd is fixed at θh = 0");
        let q = iso.uvw();
        assert!(q[0].abs() < 1e-12 && q[1].abs() < 1e-12 && (q[2] - 2.0 * theta / PI).abs() < 1e-12);
    }
}

#[test]
fn light_equal_view_is_reported_as_w_zero_not_nan() {
    let n = Vec3::new(0.2, -0.3, 0.9).normalize();
    let q = uvw_from_directions(n, n, n).unwrap();
    assert_eq!(q, [0.0, 0.0, 0.0]);
}

#[test]
fn below_horizon_in_world_space_is_reported() {
    let n = Vec3::new(0.0, 1.0, 0.0);
    let ok = Vec3::new(0.0, 0.5, 0.5);
    assert_eq!(uvw_from_directions(n, Vec3::new(0.0, -0.1, 1.0), ok), Err(HorizonError::LightBelowHorizon));
    assert_eq!(uvw_from_directions(n, ok, Vec3::new(1.0, 0.0, 0.0)), Err(HorizonError::ViewBelowHorizon));
    // Un-normalized inputs are normalized, not rejected.
    assert!(uvw_from_directions(n * 3.0, ok * 7.0, ok).is_ok());
}

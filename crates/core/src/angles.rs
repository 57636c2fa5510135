//! Rusinkiewicz halfway/difference angles, their isotropic reduction, and the paper's `(u, v, w)` map.
//!
//! Conventions (docs/method.md §1, §4): `l` (towards the light) and `v` (towards the camera) point away
//! from the surface; in the local frame the normal is `+z`. With `h = normalize(l + v)`:
//!
//! - `θh` is the angle between `n` and `h`, `φh` the azimuth of `h` about `n`;
//! - `θd` is the angle between `l` and `h`, `φd` the azimuth of `l` about `h`, measured from the
//!   plane holding `n` and `h` (Rusinkiewicz 1998): `l` expressed in the frame attached to `h` (rotate
//!   about `n` by `−φh`, then about the binormal by `−θh`) is
//!   `d = (sin θd cos φd, sin θd sin φd, cos θd)`.
//!
//! Singularities. When `sin θh ≈ 0` the azimuth `φh` is undefined; when `sin θd ≈ 0` so is `φd`.
//! Taking `atan2` of rounding noise there would give a random angle, so these functions use the
//! fixed value 0 instead (below [`AZIMUTH_EPS`]). At `θh = 0` with `φh := 0`, `φd` of [`HalfDiff`] is
//! still the well-defined azimuth of `l` in the local frame, which keeps the round trip
//! [`half_diff_local`] ↔ [`directions_from_half_diff`] exact; the isotropic reduction
//! [`IsoAngles`] sets it to 0 there too, because an isotropic BRDF cannot depend on it and the
//! value would otherwise change under rotation about `n`.
//!
//! ```
//! use refshare_core::angles::{uvw_from_directions, HorizonError};
//! use refshare_core::Vec3;
//! let n = Vec3::Z;
//! let l = Vec3::new(0.6, 0.0, 0.8);
//! let v = Vec3::new(-0.6, 0.0, 0.8); // the mirror direction: on the w axis
//! let [u, v_, w] = uvw_from_directions(n, l, v).unwrap();
//! assert!(u.abs() < 1e-12 && v_.abs() < 1e-12 && (w - 2.0 * 0.6f64.asin() / std::f64::consts::PI).abs() < 1e-12);
//! let below = Vec3::new(0.0, 0.6, -0.8);
//! assert_eq!(uvw_from_directions(n, below, v), Err(HorizonError::LightBelowHorizon));
//! ```
//!
//! Angles are computed with `atan2` of a sine and a cosine (never `acos` near ±1), so they are
//! accurate near 0 and never NaN for finite inputs.

use crate::math::{Frame, Vec3};
use std::f64::consts::{FRAC_PI_2, PI};

/// Below this value of `sin θh` (resp. `sin θd`) the azimuth `φh` (resp. `φd`) is taken to be 0.
pub const AZIMUTH_EPS: f64 = 1e-9;

/// Rusinkiewicz's halfway/difference angles of one pair of directions (radians).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HalfDiff {
    /// Angle between the normal and the halfway vector, in `[0, π]`.
    pub theta_h: f64,
    /// Azimuth of the halfway vector about the normal, in `(−π, π]` (0 when `sin θh ≈ 0`).
    pub phi_h: f64,
    /// Angle between the light direction and the halfway vector, in `[0, π/2]`.
    pub theta_d: f64,
    /// Azimuth of the light about the halfway vector, from the plane of `n` and `h`, in `(−π, π]`
    /// (0 when `sin θd ≈ 0`).
    pub phi_d: f64,
}

/// The isotropic reduction of [`HalfDiff`]: `φh` dropped and `φd` reduced to `[0, π)`, because
/// reciprocity (swapping `l` and `v`) maps `φd` to `φd + π`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IsoAngles {
    /// Angle between the normal and the halfway vector, in `[0, π]`.
    pub theta_h: f64,
    /// Angle between the light direction and the halfway vector, in `[0, π/2]`.
    pub theta_d: f64,
    /// Difference azimuth in `[0, π)`; 0 when `sin θh ≈ 0` or `sin θd ≈ 0`.
    pub phi_d: f64,
}

impl IsoAngles {
    /// The isotropic reduction of `hd`.
    #[inline]
    pub fn from_half_diff(hd: &HalfDiff) -> IsoAngles {
        let phi_d = if hd.theta_h.sin().abs() < AZIMUTH_EPS { 0.0 } else { reduce_mod_pi(hd.phi_d) };
        IsoAngles { theta_h: hd.theta_h, theta_d: hd.theta_d, phi_d }
    }

    /// The paper's `(u, v, w)` of these angles (see [`uvw`]).
    #[inline]
    pub fn uvw(&self) -> [f64; 3] {
        uvw_of(self.theta_h, self.theta_d, self.phi_d)
    }

    /// `d = l` in the halfway frame: `(sin θd cos φd, sin θd sin φd, cos θd)`.
    #[inline]
    pub fn difference_vector(&self) -> Vec3 {
        let (st, ct) = self.theta_d.sin_cos();
        let (sp, cp) = self.phi_d.sin_cos();
        Vec3::new(st * cp, st * sp, ct)
    }
}

impl From<HalfDiff> for IsoAngles {
    fn from(hd: HalfDiff) -> IsoAngles {
        IsoAngles::from_half_diff(&hd)
    }
}

/// `x mod π` in `[0, π)`, robust to the rounding of `rem_euclid` landing exactly on `π`.
#[inline]
fn reduce_mod_pi(x: f64) -> f64 {
    let r = x.rem_euclid(PI);
    if r >= PI {
        0.0
    } else {
        r
    }
}

/// What [`half_diff_local`] and [`uvw_local`] share: the halfway vector's polar parts and the
/// difference vector's tangential components in the halfway frame.
struct Halfway {
    /// `sin θh`, `cos θh`.
    sin_h: f64,
    cos_h: f64,
    /// `(cos φh, sin φh)`, `(1, 0)` when `sin θh` is below [`AZIMUTH_EPS`].
    cos_phi_h: f64,
    sin_phi_h: f64,
    /// `θd`.
    theta_d: f64,
    /// `(sin θd cos φd, sin θd sin φd)`.
    dx: f64,
    dy: f64,
}

#[inline]
fn halfway(l: Vec3, v: Vec3) -> Halfway {
    let sum = l + v;
    // For unit l, v: l − v = 2 (l − (l·h) h), twice the part of l across h. Using it instead of
    // rotating l itself avoids cancellation when θd is small.
    let e = (l - v) * 0.5;
    let sum_len = sum.length();
    // |l + v| = 2 cos θd and |l − v| = 2 sin θd: an accurate θd at both ends.
    let theta_d = e.length().atan2(0.5 * sum_len);
    let h = if sum_len > 1e-300 { sum / sum_len } else { Vec3::Z };
    let sin_h = (h.x * h.x + h.y * h.y).sqrt();
    let (cos_phi_h, sin_phi_h) = if sin_h < AZIMUTH_EPS { (1.0, 0.0) } else { (h.x / sin_h, h.y / sin_h) };
    // Rotate e about n by −φh, then about the (new) y axis by −θh.
    let x1 = cos_phi_h * e.x + sin_phi_h * e.y;
    let dy = -sin_phi_h * e.x + cos_phi_h * e.y;
    let dx = h.z * x1 - sin_h * e.z;
    Halfway { sin_h, cos_h: h.z, cos_phi_h, sin_phi_h, theta_d, dx, dy }
}

/// Halfway/difference angles of unit directions `l`, `v` given in the local frame (`n = +z`).
///
/// Directions below the horizon are accepted (the angles are still defined); use
/// [`uvw_from_directions`] where they must be reported. When `l = −v` the halfway vector is
/// undefined and `n` is used (`θh = 0`, `θd = π/2`). Never returns NaN for finite input.
#[inline]
pub fn half_diff_local(l: Vec3, v: Vec3) -> HalfDiff {
    let hw = halfway(l, v);
    let theta_h = hw.sin_h.atan2(hw.cos_h);
    let phi_h = if hw.sin_h < AZIMUTH_EPS { 0.0 } else { hw.sin_phi_h.atan2(hw.cos_phi_h) };
    let phi_d = if (hw.dx * hw.dx + hw.dy * hw.dy).sqrt() < AZIMUTH_EPS { 0.0 } else { hw.dy.atan2(hw.dx) };
    HalfDiff { theta_h, phi_h, theta_d: hw.theta_d, phi_d }
}

/// The paper's `(u, v, w)` of local unit directions (`n = +z`), computed without the azimuths:
/// `cos 2φd` and `sin 2φd` come straight from the difference vector, so this is several times
/// faster than `iso_angles_local(l, v).uvw()`, which it equals up to rounding (same conventions
/// at the singularities). Directions are not checked against the horizon.
#[inline]
pub fn uvw_local(l: Vec3, v: Vec3) -> [f64; 3] {
    let hw = halfway(l, v);
    let w = hw.theta_d / FRAC_PI_2;
    let r2 = hw.dx * hw.dx + hw.dy * hw.dy;
    if hw.sin_h < AZIMUTH_EPS || r2.sqrt() < AZIMUTH_EPS {
        // φd := 0 (IsoAngles' convention).
        return [hw.sin_h, 0.0, w];
    }
    let (c2, s2) = ((hw.dx * hw.dx - hw.dy * hw.dy) / r2, 2.0 * hw.dx * hw.dy / r2);
    [hw.sin_h * c2, hw.sin_h * s2, w]
}

/// The halfway/difference *vectors* of local unit directions, with no trigonometry:
/// `(sin θh, cos θh, d)` where `d = (sin θd cos φd, sin θd sin φd, cos θd)` is `l` in the frame
/// attached to `h`, with [`IsoAngles`]' convention `φd = 0` when `sin θh ≈ 0`. This is the
/// input of the measured-material fits; equal to the angle route up to rounding.
#[inline]
pub fn halfway_difference_local(l: Vec3, v: Vec3) -> (f64, f64, Vec3) {
    let hw = halfway(l, v);
    let cos_d = hw.theta_d.cos();
    if hw.sin_h < AZIMUTH_EPS {
        return (hw.sin_h, hw.cos_h, Vec3::new((hw.dx * hw.dx + hw.dy * hw.dy).sqrt(), 0.0, cos_d));
    }
    (hw.sin_h, hw.cos_h, Vec3::new(hw.dx, hw.dy, cos_d))
}

/// Halfway/difference angles of world-space unit directions `l`, `v` at a surface point whose
/// local frame is `frame` (its `n` is the normal).
#[inline]
pub fn half_diff(frame: &Frame, l: Vec3, v: Vec3) -> HalfDiff {
    half_diff_local(frame.to_local(l), frame.to_local(v))
}

/// The isotropic angles of local unit directions `l`, `v` (`n = +z`).
#[inline]
pub fn iso_angles_local(l: Vec3, v: Vec3) -> IsoAngles {
    IsoAngles::from_half_diff(&half_diff_local(l, v))
}

/// The inverse of [`half_diff_local`]: local unit directions `(l, v)` with these angles.
#[inline]
pub fn directions_from_half_diff(hd: &HalfDiff) -> (Vec3, Vec3) {
    let (st_d, ct_d) = hd.theta_d.sin_cos();
    let (sp_d, cp_d) = hd.phi_d.sin_cos();
    let (st_h, ct_h) = hd.theta_h.sin_cos();
    let (sp_h, cp_h) = hd.phi_h.sin_cos();
    // l in the halfway frame is d; v is its mirror image about h: (−dx, −dy, dz).
    let to_local = |dx: f64, dy: f64, dz: f64| {
        // About y by +θh, then about z by +φh.
        let x1 = ct_h * dx + st_h * dz;
        let z1 = -st_h * dx + ct_h * dz;
        Vec3::new(cp_h * x1 - sp_h * dy, sp_h * x1 + cp_h * dy, z1)
    };
    let (dx, dy, dz) = (st_d * cp_d, st_d * sp_d, ct_d);
    (to_local(dx, dy, dz), to_local(-dx, -dy, dz))
}

#[inline]
fn uvw_of(theta_h: f64, theta_d: f64, phi_d: f64) -> [f64; 3] {
    let s = theta_h.sin();
    let (s2, c2) = (2.0 * phi_d).sin_cos();
    [s * c2, s * s2, theta_d / FRAC_PI_2]
}

/// The paper's map `(u, v, w) = (sin θh cos 2φd, sin θh sin 2φd, 2θd/π)`.
///
/// It removes the `θh = 0` singularity (`u = v = 0` whatever `φd`) and builds in reciprocity
/// (`φd → φd + π` leaves it unchanged). Specular peaks lie on the `w` axis, retro-reflection in
/// the plane `w = 0`.
#[inline]
pub fn uvw(hd: &HalfDiff) -> [f64; 3] {
    uvw_of(hd.theta_h, hd.theta_d, hd.phi_d)
}

/// Why a configuration of directions has no `(u, v, w)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HorizonError {
    /// The normal is zero-length or not finite.
    BadNormal,
    /// The light direction is zero-length or not finite.
    BadLight,
    /// The view direction is zero-length or not finite.
    BadView,
    /// `n·l ≤ 0`: the light is at or below the horizon (attached shadow).
    LightBelowHorizon,
    /// `n·v ≤ 0`: the camera is at or below the horizon.
    ViewBelowHorizon,
    /// Both `n·l ≤ 0` and `n·v ≤ 0`.
    BothBelowHorizon,
}

impl std::fmt::Display for HorizonError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            HorizonError::BadNormal => "normal is zero-length or not finite",
            HorizonError::BadLight => "light direction is zero-length or not finite",
            HorizonError::BadView => "view direction is zero-length or not finite",
            HorizonError::LightBelowHorizon => "light is at or below the horizon (n·l ≤ 0)",
            HorizonError::ViewBelowHorizon => "view is at or below the horizon (n·v ≤ 0)",
            HorizonError::BothBelowHorizon => "light and view are at or below the horizon",
        })
    }
}

impl std::error::Error for HorizonError {}

impl From<HorizonError> for crate::Error {
    fn from(e: HorizonError) -> crate::Error {
        crate::Error::invalid("shading directions", e.to_string())
    }
}

/// Normalizes `n`, `l`, `v` (world space, any length), checks that both directions are strictly
/// above the horizon, and returns the isotropic angles. Errors say which input was at fault.
pub fn iso_angles_from_directions(n: Vec3, l: Vec3, v: Vec3) -> Result<IsoAngles, HorizonError> {
    let (l, v) = checked_local(n, l, v)?;
    Ok(iso_angles_local(l, v))
}

/// Normalizes and checks like [`iso_angles_from_directions`]; the unit local-frame `(l, v)`.
#[inline]
fn checked_local(n: Vec3, l: Vec3, v: Vec3) -> Result<(Vec3, Vec3), HorizonError> {
    let n = n.try_normalize().ok_or(HorizonError::BadNormal)?;
    let l = l.try_normalize().ok_or(HorizonError::BadLight)?;
    let v = v.try_normalize().ok_or(HorizonError::BadView)?;
    match (n.dot(l) > 0.0, n.dot(v) > 0.0) {
        (true, true) => {
            let f = Frame::from_normal(n);
            Ok((f.to_local(l), f.to_local(v)))
        }
        (false, true) => Err(HorizonError::LightBelowHorizon),
        (true, false) => Err(HorizonError::ViewBelowHorizon),
        (false, false) => Err(HorizonError::BothBelowHorizon),
    }
}

/// The paper's `(u, v, w)` for world-space `n`, `l`, `v` (normalized here). Reports, rather than
/// silently maps, `n·l ≤ 0`, `n·v ≤ 0` and zero or non-finite vectors.
#[inline]
pub fn uvw_from_directions(n: Vec3, l: Vec3, v: Vec3) -> Result<[f64; 3], HorizonError> {
    let (l, v) = checked_local(n, l, v)?;
    Ok(uvw_local(l, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn normal_incidence_maps_to_origin() {
        let hd = half_diff_local(Vec3::Z, Vec3::Z);
        assert_eq!(hd, HalfDiff::default());
        assert_eq!(uvw(&hd), [0.0, 0.0, 0.0]);
    }

    #[test]
    fn mirror_configuration_lies_on_w_axis() {
        for theta in [1e-6f64, 0.1, 0.7, 1.5] {
            let l = Vec3::new(theta.sin(), 0.0, theta.cos());
            let v = Vec3::new(-theta.sin(), 0.0, theta.cos());
            let q = uvw_from_directions(Vec3::Z, l, v).unwrap();
            assert!(close(q, [0.0, 0.0, 2.0 * theta / PI], 1e-12), "{q:?}");
        }
    }

    #[test]
    fn horizon_cases_are_reported() {
        let up = Vec3::Z;
        let below = Vec3::new(0.0, 1.0, -0.1);
        let flat = Vec3::new(1.0, 0.0, 0.0);
        assert_eq!(uvw_from_directions(up, below, up), Err(HorizonError::LightBelowHorizon));
        assert_eq!(uvw_from_directions(up, up, flat), Err(HorizonError::ViewBelowHorizon));
        assert_eq!(uvw_from_directions(up, below, flat), Err(HorizonError::BothBelowHorizon));
        assert_eq!(uvw_from_directions(Vec3::default(), up, up), Err(HorizonError::BadNormal));
        assert_eq!(uvw_from_directions(up, Vec3::new(f64::NAN, 0.0, 1.0), up), Err(HorizonError::BadLight));
        assert_eq!(uvw_from_directions(up, up, Vec3::default()), Err(HorizonError::BadView));
    }

    #[test]
    fn opposite_directions_do_not_produce_nan() {
        let l = Vec3::new(1.0, 0.0, 0.0);
        let hd = half_diff_local(l, -l);
        assert!([hd.theta_h, hd.phi_h, hd.theta_d, hd.phi_d].iter().all(|x| x.is_finite()));
        assert!((hd.theta_d - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn reduce_mod_pi_stays_in_range() {
        for x in [-1e-300, -PI, PI, 3.0 * PI - 1e-16, -0.0, 1.0, -1.0] {
            let r = reduce_mod_pi(x);
            assert!((0.0..PI).contains(&r), "{x} -> {r}");
        }
    }
}

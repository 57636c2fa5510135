//! A small `f64` 3-vector and orthonormal frames: all refshare needs of linear algebra in 3-D.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A 3-vector of `f64` (directions, positions, normals).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vec3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

impl Vec3 {
    /// The vector `(x, y, z)`.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3 { x, y, z }
    }
    /// `+z`, the canonical view direction and the normal of the local frame.
    pub const Z: Vec3 = Vec3::new(0.0, 0.0, 1.0);
    /// From an `[x, y, z]` array.
    pub fn from_array(a: [f64; 3]) -> Self {
        Vec3::new(a[0], a[1], a[2])
    }
    /// From an `f32` array.
    pub fn from_f32(a: [f32; 3]) -> Self {
        Vec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
    }
    /// As an `[x, y, z]` array.
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
    /// As an `f32` array.
    pub fn to_f32(self) -> [f32; 3] {
        [self.x as f32, self.y as f32, self.z as f32]
    }
    /// Dot product.
    pub fn dot(self, o: Vec3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product.
    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(self.y * o.z - self.z * o.y, self.z * o.x - self.x * o.z, self.x * o.y - self.y * o.x)
    }
    /// Euclidean length.
    pub fn length(self) -> f64 {
        self.dot(self).sqrt()
    }
    /// The unit vector along `self`, or `None` when the length is zero or not finite.
    pub fn try_normalize(self) -> Option<Vec3> {
        let len = self.length();
        (len.is_finite() && len > 1e-300).then(|| self / len)
    }
    /// The unit vector along `self`. Callers must know the vector is non-zero.
    pub fn normalize(self) -> Vec3 {
        self / self.length()
    }
    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

/// `(x, y, z)`, each as `f64` prints it: what error messages show users.
impl std::fmt::Display for Vec3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({}, {}, {})", self.x, self.y, self.z)
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, s: f64) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}
impl Div<f64> for Vec3 {
    type Output = Vec3;
    fn div(self, s: f64) -> Vec3 {
        Vec3::new(self.x / s, self.y / s, self.z / s)
    }
}

/// A right-handed orthonormal frame `(t, b, n)`; `n` is the local `+z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Tangent, local `+x`.
    pub t: Vec3,
    /// Bitangent, local `+y`.
    pub b: Vec3,
    /// Normal, local `+z`.
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit normal `n`, continuous in `n` except at one pole (Duff et al. 2017,
    /// "Building an orthonormal basis, revisited"). Isotropic models do not care which tangent.
    pub fn from_normal(n: Vec3) -> Frame {
        let sign = 1.0f64.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let t = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let bt = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { t, b: bt, n }
    }
    /// A frame with normal `n` and tangent `t` projected to be orthogonal to `n`.
    /// Falls back to [`Frame::from_normal`] when `t` is (nearly) parallel to `n`.
    pub fn from_normal_tangent(n: Vec3, t: Vec3) -> Frame {
        match (t - n * t.dot(n)).try_normalize() {
            Some(t) if (t - n * t.dot(n)).length() > 1e-9 => Frame { t, b: n.cross(t), n },
            _ => Frame::from_normal(n),
        }
    }
    /// World → local coordinates.
    pub fn to_local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.t), w.dot(self.b), w.dot(self.n))
    }
    /// Local → world coordinates.
    pub fn to_world(&self, l: Vec3) -> Vec3 {
        self.t * l.x + self.b * l.y + self.n * l.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal_and_round_trip() {
        for n in [Vec3::Z, -Vec3::Z, Vec3::new(0.3, -0.4, 0.866).normalize(), Vec3::new(1.0, 0.0, 0.0)] {
            let f = Frame::from_normal(n);
            for (a, b) in [(f.t, f.b), (f.b, f.n), (f.t, f.n)] {
                assert!(a.dot(b).abs() < 1e-12);
            }
            assert!((f.t.cross(f.b) - f.n).length() < 1e-12, "right-handed");
            let w = Vec3::new(0.2, 0.5, -0.7);
            assert!((f.to_world(f.to_local(w)) - w).length() < 1e-12);
        }
    }
}

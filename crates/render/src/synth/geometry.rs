//! Per-pixel geometry of the synthetic objects: the unit sphere (S1) and the unit hemisphere
//! `z = √(1 − x² − y²)` (S2), seen by an orthographic camera from any direction, and a plate with
//! a bump that shadows it (the `bump` scene), seen from `+z`.
//!
//! The image plane spans `[-1, 1]²` in the view's own right/up axes, so the object fills the
//! image; pixel centres are sampled; a pixel is in the mask when its ray hits the object.
//! Seen from `+z` both objects show the same upper half of the sphere.
//!
//! Surface coordinates are the *surface point's* `(x, y)` scaled to `[0, 1]²`,
//! `((p.x + 1)/2, (p.y + 1)/2)`, not the pixel's: from the canonical view they are the image-plane
//! coordinates (x right, y up), and from a rotated view a spatially varying model still looks up
//! the parameters of the point the pixel sees (E7's novel views).

use refshare_capture::Geometry;
use refshare_core::{Error, Result, Vec3};

/// Which of the two analytic objects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solid {
    /// The whole unit sphere.
    Sphere,
    /// The half-ball `|p| ≤ 1, z ≥ 0`; only its dome is ever seen (see [`ball_view`]).
    Hemisphere,
}

/// The largest image side the generators accept (a 16k × 16k image is already 3 GB of f32 RGB).
pub const MAX_SIZE: usize = 16384;

/// The unit sphere filling a `size × size` image, orthographic from `+z`.
pub fn sphere_geometry(size: usize) -> Result<Geometry> {
    ball_view(size, Vec3::Z, Solid::Sphere)
}

/// The unit hemisphere `z = √(1 − x² − y²)` filling a `size × size` image, seen from `+z`.
pub fn hemisphere_geometry(size: usize) -> Result<Geometry> {
    ball_view(size, Vec3::Z, Solid::Hemisphere)
}

/// Ray-cast `solid` with an orthographic camera looking from the unit direction `view` (towards the
/// camera). The image's right axis is `normalize(y × view)` (world `x` for the canonical view),
/// its up axis `view × right`; world `x` is used as right when `view` is parallel to `y`.
///
/// The half-ball's flat base faces `−z`; it is not modelled, so a hemisphere view needs
/// `view.z > 0`, where the base is never visible. Both objects are convex, so the renderer's
/// attached shadows are exact.
pub fn ball_view(size: usize, view: Vec3, solid: Solid) -> Result<Geometry> {
    if size == 0 || size > MAX_SIZE {
        return Err(Error::invalid("image size", format!("{size} is not in 1..={MAX_SIZE}")));
    }
    let d = view
        .try_normalize()
        .filter(|d| (d.length() - 1.0).abs() < 1e-9)
        .ok_or_else(|| Error::invalid("view direction", format!("{view} is not a non-zero finite vector")))?;
    if solid == Solid::Hemisphere && d.z <= 0.0 {
        return Err(Error::invalid(
            "view direction",
            format!("{d}: the hemisphere can only be seen from above (z > 0); its base is not modelled"),
        ));
    }
    let right = Vec3::new(0.0, 1.0, 0.0).cross(d).try_normalize().unwrap_or(Vec3::new(1.0, 0.0, 0.0));
    let up = d.cross(right);

    let mut g = blank(size, false);
    for row in 0..size {
        let b = 1.0 - 2.0 * (row as f64 + 0.5) / size as f64;
        for col in 0..size {
            let a = 2.0 * (col as f64 + 0.5) / size as f64 - 1.0;
            let rho2 = a * a + b * b;
            if rho2 >= 1.0 {
                continue;
            }
            // The ray through the image-plane point q (q ⊥ d, |q|² = rho2) first meets the sphere
            // where it is nearest the camera.
            let p = right * a + up * b + d * (1.0 - rho2).sqrt();
            if solid == Solid::Hemisphere && p.z < 0.0 {
                continue; // it passes below the base plane and never meets the half-ball
            }
            let i = row * size + col;
            let normal = p.normalize();
            g.mask[i] = true;
            g.normal[i] = normal.to_f32();
            g.position[i] = p.to_f32();
            g.surface[i] = [((p.x + 1.0) / 2.0) as f32, ((p.y + 1.0) / 2.0) as f32];
        }
    }
    Ok(g)
}

/// A `size × size` geometry of zeros, every pixel inside the mask or none.
fn blank(size: usize, inside: bool) -> Geometry {
    let n = size * size;
    Geometry {
        width: size,
        height: size,
        mask: vec![inside; n],
        normal: vec![[0.0; 3]; n],
        position: vec![[0.0; 3]; n],
        surface: vec![[0.0; 2]; n],
    }
}

/// Height of the `bump` scene's Gaussian bump (world units; the image spans `[-1, 1]`).
pub const BUMP_HEIGHT: f64 = 0.35;
/// Standard deviation of the bump (world units): its steepest slope is about 1.2.
pub const BUMP_SIGMA: f64 = 0.18;

/// The plate `z = h e^(−(x² + y²)/(2σ²))` over `[-1, 1]²` ([`BUMP_HEIGHT`], [`BUMP_SIGMA`]) filling
/// a `size × size` image, orthographic from `+z`, every pixel inside the mask; surface
/// coordinates `((x + 1)/2, (y + 1)/2)`. Under a light of elevation `e` the bump casts a shadow
/// about `h / tan e` long on the plate.
pub fn bump_geometry(size: usize) -> Result<Geometry> {
    if size == 0 || size > MAX_SIZE {
        return Err(Error::invalid("image size", format!("{size} is not in 1..={MAX_SIZE}")));
    }
    let n = size * size;
    let mut g = blank(size, true);
    let two_var = 2.0 * BUMP_SIGMA * BUMP_SIGMA;
    for i in 0..n {
        let (row, col) = (i / size, i % size);
        let x = 2.0 * (col as f64 + 0.5) / size as f64 - 1.0;
        let y = 1.0 - 2.0 * (row as f64 + 0.5) / size as f64;
        let z = BUMP_HEIGHT * (-(x * x + y * y) / two_var).exp();
        // ∇z = −z (x, y)/σ², and the normal is (−∂z/∂x, −∂z/∂y, 1) normalized.
        let normal = Vec3::new(z * x / (BUMP_SIGMA * BUMP_SIGMA), z * y / (BUMP_SIGMA * BUMP_SIGMA), 1.0);
        g.normal[i] = normal.normalize().to_f32();
        g.position[i] = [x as f32, y as f32, z as f32];
        g.surface[i] = [((x + 1.0) / 2.0) as f32, ((y + 1.0) / 2.0) as f32];
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bump_normals_are_the_slopes_of_its_heights() {
        let size = 40;
        let g = bump_geometry(size).unwrap();
        assert_eq!(g.mask_count(), size * size);
        let px = 2.0 / size as f64;
        for row in 1..size - 1 {
            for col in 1..size - 1 {
                let at = |r: usize, c: usize| g.position[r * size + c][2] as f64;
                // Central differences of the heights against the normal's slopes.
                let dzdx = (at(row, col + 1) - at(row, col - 1)) / (2.0 * px);
                let dzdy = (at(row - 1, col) - at(row + 1, col)) / (2.0 * px);
                let n = g.normal[row * size + col].map(f64::from);
                assert!((-n[0] / n[2] - dzdx).abs() < 0.08, "x slope at {row},{col}");
                assert!((-n[1] / n[2] - dzdy).abs() < 0.08, "y slope at {row},{col}");
            }
        }
        assert!(bump_geometry(0).is_err());
    }

    #[test]
    fn canonical_sphere_is_the_height_field_seen_from_above() {
        let g = sphere_geometry(16).unwrap();
        let plane = Geometry::image_plane_surface(16, 16);
        for (i, &[x, y]) in plane.iter().enumerate() {
            let (row, col) = (i / 16, i % 16);
            let a = (col as f64 + 0.5) / 8.0 - 1.0;
            let b = 1.0 - (row as f64 + 0.5) / 8.0;
            assert_eq!(g.mask[i], a * a + b * b < 1.0, "mask = inside the disk");
            if g.mask[i] {
                let n = g.normal[i];
                assert!((n[0] as f64 - a).abs() < 1e-6 && (n[1] as f64 - b).abs() < 1e-6);
                assert!((n[2] as f64 - (1.0 - a * a - b * b).sqrt()).abs() < 1e-6);
                assert!((g.surface[i][0] - x).abs() < 1e-6 && (g.surface[i][1] - y).abs() < 1e-6);
                let p = Vec3::from_f32(g.position[i]);
                assert!((p - Vec3::from_f32(n)).length() < 1e-6, "unit sphere: position = normal");
            }
        }
    }

    #[test]
    fn rotated_hemisphere_shows_only_the_dome_and_faces_the_camera() {
        let view = Vec3::new(40f64.to_radians().sin(), 0.0, 40f64.to_radians().cos());
        let hemi = ball_view(32, view, Solid::Hemisphere).unwrap();
        let sphere = ball_view(32, view, Solid::Sphere).unwrap();
        assert!(hemi.mask_count() < sphere.mask_count(), "part of the disk sees below the base");
        for i in 0..hemi.len() {
            if hemi.mask[i] {
                let n = Vec3::from_f32(hemi.normal[i]);
                assert!(n.z >= 0.0 && n.dot(view) > 0.0);
                let [sx, sy] = hemi.surface[i];
                assert!((sx as f64 - (n.x + 1.0) / 2.0).abs() < 1e-6);
                assert!((sy as f64 - (n.y + 1.0) / 2.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn bad_sizes_and_views_are_errors() {
        assert!(sphere_geometry(0).is_err());
        assert!(ball_view(8, Vec3::new(0.0, 0.0, 0.0), Solid::Sphere).is_err());
        assert!(ball_view(8, Vec3::new(0.0, 0.0, -1.0), Solid::Hemisphere).is_err());
        assert!(ball_view(8, Vec3::new(0.0, 0.0, -1.0), Solid::Sphere).is_ok());
    }
}

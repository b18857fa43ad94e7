//! Watertight ray-triangle intersection (Woop, Benthin and Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2013): the ray is sheared so that it runs along +z, and the three 2D
//! edge functions decide. A ray through a shared edge or vertex of a closed mesh hits
//! exactly one of the triangles there, never none; edge functions that round to zero are
//! recomputed in f64. This is the CPU twin the compute-shader traversal will mirror.

use glam::Vec3;

/// A ray with its shear constants precomputed.
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    /// The axis the ray runs most along (z after the permutation), and the two others.
    k: [usize; 3],
    shear: Vec3,
    /// 1 / dir, per axis (infinite for zero components), for the box tests.
    pub inv_dir: Vec3,
}

impl Ray {
    /// `dir` need not be unit length; t is measured in units of it. `None` for a zero or
    /// non-finite direction or origin.
    pub fn new(origin: Vec3, dir: Vec3) -> Option<Ray> {
        if !origin.is_finite() || !dir.is_finite() || dir == Vec3::ZERO {
            return None;
        }
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        // Keep the winding: swap x and y when the ray runs along -z.
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let shear = Vec3::new(dir[kx] / dir[kz], dir[ky] / dir[kz], 1.0 / dir[kz]);
        Some(Ray { origin, dir, k: [kx, ky, kz], shear, inv_dir: dir.recip() })
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// Where a ray hits a triangle: the distance along the ray and the barycentric weights of
/// the second and third vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

/// The ray's hit on triangle (a, b, c) with t in (t_min, t_max), either side facing.
pub fn intersect(ray: &Ray, a: Vec3, b: Vec3, c: Vec3, t_min: f32, t_max: f32) -> Option<TriangleHit> {
    let [kx, ky, kz] = ray.k;
    let s = ray.shear;
    let (a, b, c) = (a - ray.origin, b - ray.origin, c - ray.origin);
    // Shear and scale the vertices into the ray's space.
    let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
    let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
    let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);
    let (mut u, mut v, mut w) = (cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax);
    if u == 0.0 || v == 0.0 || w == 0.0 {
        // On an edge in f32: decide it exactly enough in f64, so neighbours agree.
        let f = |p: f32, q: f32, r: f32, t: f32| (p as f64 * q as f64 - r as f64 * t as f64) as f32;
        u = f(cx, by, cy, bx);
        v = f(ax, cy, ay, cx);
        w = f(bx, ay, by, ax);
    }
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 || !det.is_finite() {
        // Degenerate (zero area as the ray sees it), or the ray lies in its plane.
        return None;
    }
    let (az, bz, cz) = (s.z * a[kz], s.z * b[kz], s.z * c[kz]);
    let t_scaled = u * az + v * bz + w * cz;
    let inv = 1.0 / det;
    let t = t_scaled * inv;
    if !(t > t_min && t < t_max) {
        return None;
    }
    Some(TriangleHit { t, u: v * inv, v: w * inv })
}

/// The ray's entry and exit distances through an axis-aligned box, if it meets it within
/// (t_min, t_max). Infinite `inv_dir` components (rays parallel to a slab) are handled by the
/// min/max order. A ray lying exactly in the plane of a face it runs parallel to may count as
/// missing the box; boxes are padded when built (`bvh`), so that never loses a triangle.
pub fn hit_box(ray: &Ray, min: Vec3, max: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
    let t0 = (min - ray.origin) * ray.inv_dir;
    let t1 = (max - ray.origin) * ray.inv_dir;
    let near = t0.min(t1);
    let far = t0.max(t1);
    // f32::max ignores a NaN operand, so a NaN component does not cut the interval.
    let enter = near.x.max(near.y).max(near.z).max(t_min);
    let exit = far.x.min(far.y).min(far.z).min(t_max);
    (enter <= exit).then_some(enter)
}

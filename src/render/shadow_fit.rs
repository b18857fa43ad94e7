//! Fitting a light's shadow frustum to what its map must hold, pure (no GPU calls).
//!
//! A shadow map spends its texels evenly over its frustum's cross-section, so a frustum
//! wider than needed wastes them. Following a spot's cone alone, a 150° spot (outer 75°)
//! spans tan 76° ≈ 4.0 on each side of its axis, and a floor that fills a fraction of that
//! gets a fraction of the texels. Here the frustum's cross-section is the part of the cone
//! that the receivers (what the camera sees) occupy: a caster can only shadow a receiver
//! if it lies between it and the light, so it projects inside the receivers' footprint and
//! needs no room of its own, only depth. The depth range spans casters and receivers.
//!
//! Texel density: a map N texels across, whose cross-section is W wide in the light's
//! tangent units (W = 2 tan θ for a cone of half-angle θ followed whole), gives a surface
//! facing the light at distance d N / (W d) texels per unit of length; `Fit::texels_per_unit`
//! is N / W (texels per unit at distance 1; for a directional light, per world unit).

use glam::{DMat3, DMat4, DVec2, DVec3, Mat4};

use crate::scene::mesh::Bounds;
use crate::scene::transform::orthonormal_basis;

/// A light's view rotation (rows r, u, -f, looking down -z) from its direction alone. A
/// light has no up vector of the user's, so none is borrowed (the camera's look-at would
/// warn about `camera.up` for a light pointing straight down); any roll will do.
pub fn light_rotation(dir: DVec3) -> DMat3 {
    let f = dir.normalize();
    // World y as up where it is not parallel to the light; a basis of the direction where it is.
    let mut side = f.cross(DVec3::Y);
    if side.length() < 1e-9 {
        let (t, _) = orthonormal_basis(f);
        side = f.cross(t);
    }
    let r = side.normalize();
    DMat3::from_cols(r, r.cross(f), -f).transpose()
}

/// A box placed in camera-relative world space: a mesh's bounds and its transform.
#[derive(Debug, Clone, Copy)]
pub struct PlacedBox {
    pub model: DMat4,
    pub bounds: Bounds,
    /// Extra room on every side (displacement's reach), in object units.
    pub pad: f32,
}

impl PlacedBox {
    fn corners(&self, view: &DMat4) -> [DVec3; 8] {
        let c = self.bounds.center.as_dvec3();
        let h = self.bounds.half_extent.as_dvec3() + DVec3::splat(self.pad as f64);
        let m = *view * self.model;
        std::array::from_fn(|i| {
            let s = DVec3::new([-1.0, 1.0][i & 1], [-1.0, 1.0][(i >> 1) & 1], [-1.0, 1.0][(i >> 2) & 1]);
            m.transform_point3(c + h * s)
        })
    }
}

/// A fitted shadow frustum: clip-from-camera-relative-world, and how finely it samples.
#[derive(Debug, Clone, Copy)]
pub struct Fit {
    pub matrix: Mat4,
    /// The cross-section, in the light's tangent units (spot) or world units (directional).
    pub lo: DVec2,
    pub hi: DVec2,
    /// Texels per unit length at distance 1 (spot) or per world unit (directional), for a
    /// map `resolution` texels across: resolution / the larger side of the cross-section.
    pub texels_per_unit: f64,
}

/// Where `p` (light view space) falls on the light's cross-section: tangents for a spot,
/// plain x, y for a directional light.
fn on_section(p: DVec3, perspective: bool) -> DVec2 {
    if perspective {
        DVec2::new(p.x, p.y) / -p.z
    } else {
        DVec2::new(p.x, p.y)
    }
}

/// The union of the receivers' footprints on the light's cross-section, clamped to
/// `[-limit, limit]²`. A box that reaches behind the spot's plane has an unbounded
/// footprint, so it takes the whole limit.
fn footprint(receivers: &[PlacedBox], view: &DMat4, perspective: bool, limit: f64) -> (DVec2, DVec2) {
    let (mut lo, mut hi) = (DVec2::splat(f64::MAX), DVec2::splat(f64::MIN));
    for r in receivers {
        let corners = r.corners(view);
        if perspective && corners.iter().any(|p| -p.z <= 1e-9 * p.length().max(1.0)) {
            return (DVec2::splat(-limit), DVec2::splat(limit));
        }
        for p in corners {
            let s = on_section(p, perspective);
            lo = lo.min(s);
            hi = hi.max(s);
        }
    }
    let lo = lo.max(DVec2::splat(-limit));
    let hi = hi.min(DVec2::splat(limit));
    if !(lo.x < hi.x && lo.y < hi.y) {
        // Nothing seen lies in the light's reach: any small frustum inside it will do.
        return (DVec2::splat(-limit), DVec2::splat(limit));
    }
    (lo, hi)
}

/// The depth range (distances along the light's axis) of every corner in front of it.
fn depth_range<'a>(boxes: impl Iterator<Item = &'a PlacedBox>, view: &DMat4) -> (f64, f64) {
    let (mut near, mut far) = (f64::MAX, f64::MIN);
    for b in boxes {
        for p in b.corners(view) {
            near = near.min(-p.z);
            far = far.max(-p.z);
        }
    }
    (near, far)
}

/// A spot's shadow frustum: from its position along `rot`'s -z, over the part of its cone
/// (half-angle `outer_degrees`, plus a degree for the filter's reach) that the receivers
/// occupy, deep enough for every caster and receiver. Reverse-Z, like the shadow pass.
pub fn spot(rot: DMat3, position: DVec3, outer_degrees: f32, receivers: &[PlacedBox], casters: &[PlacedBox], resolution: u32) -> Fit {
    let view = DMat4::from_mat3(rot) * DMat4::from_translation(-position);
    let limit = ((outer_degrees as f64 + 1.0).min(89.0)).to_radians().tan();
    let (lo, hi) = footprint(receivers, &view, true, limit);
    let (near_all, far_all) = depth_range(receivers.iter().chain(casters), &view);
    let far = if far_all > 0.0 { far_all * 1.001 } else { 1.0 };
    // Casters behind the light cannot shadow what is in front; the near plane stays a
    // small positive distance so depth keeps its precision.
    let near = near_all.max(far * 1e-4).min(far * 0.5);
    let (c, s) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    let (a, b) = (near / (far - near), near * far / (far - near));
    // clip.x = (x + c.x z) / s.x, clip.y = -(y + c.y z) / s.y, clip.w = -z: NDC is the
    // section [lo, hi] mapped onto [-1, 1] (y down, as Vulkan's NDC).
    let proj =
        DMat4::from_cols_array(&[1.0 / s.x, 0.0, 0.0, 0.0, 0.0, -1.0 / s.y, 0.0, 0.0, c.x / s.x, -c.y / s.y, a, -1.0, 0.0, 0.0, b, 0.0]);
    let widest = (hi - lo).max_element();
    Fit { matrix: (proj * view).as_mat4(), lo, hi, texels_per_unit: resolution as f64 / widest }
}

/// A directional light's shadow frustum: an orthographic box along `rot`'s -z over the
/// receivers' footprint (within the scene's sphere `c`, `r`), deep enough for every caster.
pub fn directional(rot: DMat3, c: DVec3, r: f64, receivers: &[PlacedBox], casters: &[PlacedBox], resolution: u32) -> Fit {
    // The eye sits outside the scene sphere, so every depth is positive.
    let forward = -rot.row(2);
    let eye = c - forward * 2.0 * r;
    let view = DMat4::from_mat3(rot) * DMat4::from_translation(-eye);
    let centre = on_section(view.transform_point3(c), false);
    let (lo, hi) = footprint(receivers, &view, false, f64::MAX);
    let (lo, hi) = (lo.max(centre - r), hi.min(centre + r));
    let (lo, hi) = if lo.x < hi.x && lo.y < hi.y { (lo, hi) } else { (centre - r, centre + r) };
    let (near_all, far_all) = depth_range(receivers.iter().chain(casters), &view);
    let pad = 1e-3 * r;
    let (near, far) = if near_all < far_all { (near_all - pad, far_all + pad) } else { (0.5 * r, 3.5 * r) };
    let (cc, s) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    let (a, b) = (1.0 / (far - near), far / (far - near));
    let proj =
        DMat4::from_cols_array(&[1.0 / s.x, 0.0, 0.0, 0.0, 0.0, -1.0 / s.y, 0.0, 0.0, 0.0, 0.0, a, 0.0, -cc.x / s.x, cc.y / s.y, b, 1.0]);
    let widest = (hi - lo).max_element();
    Fit { matrix: (proj * view).as_mat4(), lo, hi, texels_per_unit: resolution as f64 / widest }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn floor(half: f64) -> PlacedBox {
        PlacedBox {
            model: DMat4::from_scale(DVec3::new(half, 1.0, half)),
            bounds: Bounds { center: Vec3::ZERO, radius: 1.5, half_extent: Vec3::new(1.0, 0.0, 1.0) },
            pad: 0.0,
        }
    }

    fn down() -> DMat3 {
        light_rotation(DVec3::NEG_Y)
    }

    #[test]
    fn a_wide_spot_fits_the_floor_it_lights_not_its_cone() {
        // A 150-degree spot 2 above a floor 4 wide: the floor spans tan = 1 each way; the cone
        // (plus a degree) would span tan 76 degrees = 4.01 each way.
        let f = floor(2.0);
        let fit = spot(down(), DVec3::new(0.0, 2.0, 0.0), 75.0, &[f], &[f], 1024);
        assert!((fit.lo + DVec2::ONE).abs().max_element() < 1e-9 && (fit.hi - DVec2::ONE).abs().max_element() < 1e-9, "{fit:?}");
        let cone = 76f64.to_radians().tan();
        assert!((fit.texels_per_unit - 512.0).abs() < 1e-6);
        assert!(fit.texels_per_unit / (1024.0 / (2.0 * cone)) > 4.0, "four times the texels of the cone's frustum");
        // Every corner of the floor lands inside the map, on its edges.
        for x in [-2.0, 2.0] {
            for z in [-2.0, 2.0] {
                let p = fit.matrix.project_point3(glam::Vec3::new(x, 0.0, z));
                assert!(p.x.abs() <= 1.0 + 1e-5 && p.y.abs() <= 1.0 + 1e-5 && (0.0..=1.0).contains(&p.z), "{p}");
                assert!((p.x.abs() - 1.0).abs() < 1e-4 && (p.y.abs() - 1.0).abs() < 1e-4, "{p}");
            }
        }
        // A floor wider than the cone is clamped to the cone.
        let wide = floor(100.0);
        let fit = spot(down(), DVec3::new(0.0, 2.0, 0.0), 75.0, &[wide], &[wide], 1024);
        assert!((fit.hi.x - cone).abs() < 1e-9 && (fit.lo.y + cone).abs() < 1e-9, "{fit:?}");
    }

    #[test]
    fn a_receiver_behind_the_spot_takes_the_whole_cone() {
        let f = floor(2.0);
        let fit = spot(down(), DVec3::new(0.0, -1.0, 0.0), 30.0, &[f], &[f], 256);
        let t = 31f64.to_radians().tan();
        assert!((fit.hi.x - t).abs() < 1e-9 && fit.matrix.is_finite(), "{fit:?}");
    }

    #[test]
    fn a_directional_light_fits_the_receivers_within_the_scene() {
        let f = floor(2.0);
        let tall = PlacedBox { model: DMat4::from_translation(DVec3::new(0.0, 0.5, 0.0)), ..floor(0.2) };
        let fit = directional(down(), DVec3::ZERO, 50.0, &[f], &[f, tall], 2048);
        assert!(((fit.hi - fit.lo).max_element() - 4.0).abs() < 1e-9, "{fit:?}");
        assert!((fit.texels_per_unit - 512.0).abs() < 1e-6);
        for p in [glam::Vec3::new(2.0, 0.0, 2.0), glam::Vec3::new(0.0, 0.5, 0.0), glam::Vec3::new(-2.0, 0.0, -2.0)] {
            let q = fit.matrix.project_point3(p);
            assert!(q.x.abs() <= 1.0 + 1e-5 && q.y.abs() <= 1.0 + 1e-5 && (0.0..=1.0).contains(&q.z), "{p} -> {q}");
        }
    }
}

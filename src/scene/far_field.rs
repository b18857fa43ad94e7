//! Area lights for the integrators that do not sample them (the rasterizer, Whitted): a
//! flat emitter becomes the spot light its far field is.

use glam::{DMat4, DVec3};

use super::desc::{LightDesc, LightKind, MaterialDesc};
use super::mesh::Mesh;

/// A flat emitter (every face within 0.1 degree of one normal) of radiance L and area A seen
/// from afar: a spot light at its centroid, aimed along its normal, of intensity L A cos(theta)
/// (exponent 1, the cone open to 88 degrees), which in the lights' convention (irradiance pi
/// times colour at unit distance) is colour L A / pi with inverse-square falloff.
/// `None` for what does not emit or is not flat.
pub(super) fn emitter_as_spot(mesh: &Mesh, to_world: &DMat4, m: &MaterialDesc) -> Option<LightDesc> {
    if !m.emits() {
        return None;
    }
    let le = m.emission().map(f64::from);
    let (mut area, mut centroid, mut normal) = (0.0, DVec3::ZERO, DVec3::ZERO);
    let mut faces = Vec::new();
    let normal_matrix = to_world.inverse().transpose();
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| to_world.transform_point3(DVec3::from(mesh.positions[t[k] as usize].map(f64::from))));
        let cross = (b - a).cross(c - a);
        let n_avg: DVec3 = t.iter().map(|&k| DVec3::from(mesh.normals[k as usize].map(f64::from))).sum();
        let cross = if cross.dot(normal_matrix.transform_vector3(n_avg)) < 0.0 { -cross } else { cross };
        area += 0.5 * cross.length();
        centroid += (a + b + c) / 3.0 * 0.5 * cross.length();
        normal += cross;
        faces.push(cross);
    }
    let n = normal.try_normalize()?;
    if !(area > 0.0) || faces.iter().any(|f| f.length() > 0.0 && f.normalize().dot(n) < (0.1f64).to_radians().cos()) {
        return None;
    }
    let peak = le.iter().cloned().fold(0.0, f64::max);
    Some(LightDesc {
        kind: LightKind::Spot,
        color: le.map(|e| (e / peak) as f32),
        intensity: (peak * area / std::f64::consts::PI) as f32,
        // Off the surface by 1% of its size, so that the emitter lies behind the cone and
        // neither its shadow rays nor its own shading see the spot.
        position: (centroid / area + n * 1e-2 * area.sqrt()).to_array(),
        direction: n.to_array(),
        attenuation: [0.0, 0.0, 1.0],
        // The cone's own falloff only in its last 0.1 degree: the cosine does the rest.
        inner_angle: 87.9,
        outer_angle: 88.0,
        exponent: 1.0,
        // Ray-traced shadows for Whitted (every light gets shadow rays); no shadow map for the
        // rasterizer: one cannot cover a cone of 176 degrees without tearing.
        shadow: false,
        ..Default::default()
    })
}

/// Whether `p` lies within an emitter's extent: its world-space box grown by half its
/// diagonal on every side. An explicit point or spot light there stands for the same lamp
/// as the emitter's far-field spot, so its light would be counted twice.
pub(super) fn within_extent(mesh: &Mesh, to_world: &DMat4, p: DVec3) -> bool {
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for v in &mesh.positions {
        let w = to_world.transform_point3(DVec3::from(v.map(f64::from)));
        lo = lo.min(w);
        hi = hi.max(w);
    }
    let grow = DVec3::splat(0.5 * (hi - lo).length());
    p.cmpge(lo - grow).all() && p.cmple(hi + grow).all()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extent_is_the_box_grown_by_half_its_diagonal() {
        // A unit square in the xz-plane at height 2: diagonal sqrt(2), grown by 0.707.
        let mesh = Mesh {
            positions: vec![[-0.5, 0.0, -0.5], [0.5, 0.0, -0.5], [0.5, 0.0, 0.5], [-0.5, 0.0, 0.5]],
            normals: vec![[0.0, -1.0, 0.0]; 4],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        let t = DMat4::from_translation(DVec3::new(0.0, 2.0, 0.0));
        assert!(within_extent(&mesh, &t, DVec3::new(0.0, 1.9, 0.0)), "just under the panel");
        assert!(within_extent(&mesh, &t, DVec3::new(1.2, 1.4, 0.0)), "within the grown box");
        assert!(!within_extent(&mesh, &t, DVec3::new(0.0, 1.0, 0.0)), "a metre below");
        assert!(!within_extent(&mesh, &t, DVec3::new(1.3, 2.0, 0.0)), "beside it, past the margin");
    }
}

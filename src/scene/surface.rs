//! Surface parameterization on the CPU: texture coordinates from projector functions, and
//! MikkTSpace tangents for normal maps (so maps baked elsewhere look right).

use std::f32::consts::{PI, TAU};

use glam::Vec3;

use super::mesh::Mesh;
use super::mesh_desc::UvSource;

/// Replaces the mesh's texture coordinates by a projector function of its object-space
/// positions (and, for `Box`, normals), normalized over its bounding box.
pub fn project_uvs(mesh: &mut Mesh, source: UvSource) {
    if source == UvSource::Mesh || mesh.positions.is_empty() {
        return;
    }
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for p in &mesh.positions {
        lo = lo.min(Vec3::from(*p));
        hi = hi.max(Vec3::from(*p));
    }
    let size = (hi - lo).max(Vec3::splat(1e-12));
    let centre = (lo + hi) * 0.5;
    let unit = |p: Vec3| (p - lo) / size;
    mesh.uvs = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| {
            let p = Vec3::from(*p);
            let u = unit(p);
            match source {
                // Seen from above with -z at the top, where image row 0 (v = 0) goes.
                UvSource::Planar => [u.x, u.z],
                UvSource::Box => {
                    let n = Vec3::from(*n).abs();
                    if n.x >= n.y && n.x >= n.z {
                        [u.z, 1.0 - u.y]
                    } else if n.y >= n.z {
                        [u.x, u.z]
                    } else {
                        [u.x, 1.0 - u.y]
                    }
                }
                UvSource::Spherical => {
                    let d = (p - centre).try_normalize().unwrap_or(Vec3::Y);
                    [0.5 + d.x.atan2(d.z) / TAU, d.y.clamp(-1.0, 1.0).acos() / PI]
                }
                UvSource::Cylindrical => {
                    let d = p - centre;
                    [0.5 + d.x.atan2(d.z) / TAU, 1.0 - u.y]
                }
                UvSource::Mesh => [0.0, 0.0],
            }
        })
        .collect();
}

struct Mikk<'a> {
    mesh: &'a Mesh,
    tangents: Vec<[f32; 4]>,
}

impl bevy_mikktspace::Geometry for Mikk<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.mesh.indices[face * 3 + vert] as usize]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.mesh.indices[face * 3 + vert] as usize]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.mesh.indices[face * 3 + vert] as usize]
    }
    fn set_tangent(&mut self, tangent_space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        // Indexed meshes share vertices between faces; MikkTSpace gives a shared vertex one
        // tangent unless a UV or normal seam splits it, which indexed meshes already do.
        if let Some(t) = tangent_space {
            let i = self.mesh.indices[face * 3 + vert] as usize;
            self.tangents[i] = t.tangent_encoded();
        }
    }
}

/// Per-vertex tangents (xyz) and handedness (w = +-1), MikkTSpace-compatible. `None` when the
/// mesh has no texture coordinates or the generator fails.
pub fn tangents(mesh: &Mesh) -> Option<Vec<[f32; 4]>> {
    if mesh.uvs.len() != mesh.positions.len() || mesh.normals.len() != mesh.positions.len() {
        return None;
    }
    let mut g = Mikk { mesh, tangents: vec![[1.0, 0.0, 0.0, 1.0]; mesh.positions.len()] };
    bevy_mikktspace::generate_tangents(&mut g).ok()?;
    Some(g.tangents)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::mesh_desc::Primitive;
    use crate::scene::primitives;

    #[test]
    fn projectors_cover_the_unit_square() {
        for source in [UvSource::Planar, UvSource::Box, UvSource::Spherical, UvSource::Cylindrical] {
            let mut m = primitives::build(Primitive::Sphere, 16, 8, 0.25);
            project_uvs(&mut m, source);
            assert_eq!(m.uvs.len(), m.positions.len());
            assert!(m.uvs.iter().flatten().all(|c| (-1e-6..=1.0 + 1e-6).contains(c)), "{source:?}");
        }
        let mut plane = primitives::build(Primitive::Plane, 3, 2, 0.25);
        project_uvs(&mut plane, UvSource::Planar);
        // The corner at (-1, 0, 1) is u = 0, v = 1: the bottom left seen from above.
        let i = plane.positions.iter().position(|p| *p == [-1.0, 0.0, 1.0]).unwrap();
        assert_eq!(plane.uvs[i], [0.0, 1.0]);
    }

    #[test]
    fn tangents_follow_u_and_are_orthogonal_to_the_normal() {
        let m = primitives::build(Primitive::Plane, 3, 2, 0.25);
        let t = tangents(&m).unwrap();
        for (i, t) in t.iter().enumerate() {
            let (tv, n) = (Vec3::new(t[0], t[1], t[2]), Vec3::from(m.normals[i]));
            assert!(tv.dot(n).abs() < 1e-5 && (tv.length() - 1.0).abs() < 1e-4);
            // The plane's u runs along +x.
            assert!(tv.x > 0.99, "{t:?}");
            assert!(t[3].abs() == 1.0);
        }
        let no_uv = Mesh { uvs: vec![], ..m };
        assert!(tangents(&no_uv).is_none());
    }
}

//! Triangle meshes on the CPU: positions, normals, texture coordinates, indices.

use glam::Vec3;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    /// Empty when the mesh has none.
    pub uvs: Vec<[f32; 2]>,
    pub indices: Vec<u32>,
    /// For a mesh tessellated from bicubic patches: their control points, which the
    /// rasterizer may tessellate on the GPU instead.
    pub patches: Option<PatchNet>,
}

/// Bicubic Bezier patches: 16 control points each, row by row, and the level the CPU cut
/// each side into (the GPU's uniform level too).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PatchNet {
    pub points: Vec<[f32; 3]>,
    pub level: u32,
}

impl PatchNet {
    pub fn count(&self) -> usize {
        self.points.len() / 16
    }
}

/// A bounding sphere in the mesh's own coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub center: Vec3,
    pub radius: f32,
    /// Half the size of the box of the positions, about `center`.
    pub half_extent: Vec3,
}

/// Twice the area times the unit normal of each triangle: zero for a degenerate one.
pub fn face_cross(positions: &[[f32; 3]], tri: [u32; 3]) -> Vec3 {
    let [a, b, c] = tri.map(|i| Vec3::from(positions[i as usize]));
    (b - a).cross(c - a)
}

/// Area-weighted vertex normals: each triangle adds its unnormalized cross product, so
/// large faces count more and zero-area triangles add nothing. A vertex touched only by
/// degenerate triangles gets +Y rather than NaN.
pub fn vertex_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut acc = vec![Vec3::ZERO; positions.len()];
    for tri in indices.chunks_exact(3) {
        let n = face_cross(positions, [tri[0], tri[1], tri[2]]);
        if n.is_finite() {
            for &i in tri {
                acc[i as usize] += n;
            }
        }
    }
    acc.into_iter().map(|n| n.try_normalize().unwrap_or(Vec3::Y).to_array()).collect()
}

impl Mesh {
    /// Checks what the GPU and the shaders rely on; `Err` says what is wrong.
    pub fn check(&self) -> Result<(), String> {
        if self.positions.is_empty() || self.indices.is_empty() {
            return Err("the mesh is empty (no vertices or no triangles)".into());
        }
        if self.indices.len() % 3 != 0 {
            return Err(format!("{} indices is not a whole number of triangles", self.indices.len()));
        }
        let n = self.positions.len();
        if let Some((at, i)) = self.indices.iter().enumerate().find(|(_, i)| **i as usize >= n) {
            return Err(format!("index {i} (at position {at}) is out of range for {n} vertices"));
        }
        if let Some(v) = self.positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(format!("vertex {v} has a NaN or infinite position"));
        }
        if !self.normals.is_empty() && self.normals.len() != n {
            return Err(format!("{} normals for {n} vertices", self.normals.len()));
        }
        if let Some(v) = self.normals.iter().position(|p| !(Vec3::from(*p).length() > 1e-12) || !p.iter().all(|c| c.is_finite())) {
            return Err(format!("vertex {v} has a zero-length or non-finite normal"));
        }
        if !self.uvs.is_empty() && self.uvs.len() != n {
            return Err(format!("{} texture coordinates for {n} vertices", self.uvs.len()));
        }
        Ok(())
    }

    /// Fills in area-weighted normals when the mesh has none.
    pub fn ensure_normals(&mut self) {
        if self.normals.is_empty() {
            self.normals = vertex_normals(&self.positions, &self.indices);
        }
    }

    /// The sphere around the box of the positions.
    pub fn bounds(&self) -> Bounds {
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        // A patch lies in the hull of its control points, wherever the GPU cuts it.
        let net = self.patches.iter().flat_map(|n| &n.points);
        for p in self.positions.iter().chain(net.clone()) {
            lo = lo.min(Vec3::from(*p));
            hi = hi.max(Vec3::from(*p));
        }
        let center = (lo + hi) * 0.5;
        let radius = self.positions.iter().chain(net).map(|p| Vec3::from(*p).distance(center)).fold(0.0, f32::max);
        Bounds { center, radius, half_extent: (hi - lo).max(Vec3::ZERO) * 0.5 }
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_triangles_do_not_poison_normals() {
        // A unit square in z = 0, plus a zero-area triangle and a sliver sharing vertex 0.
        let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0], [5.0, 5.0, 5.0]];
        let indices = vec![0, 1, 2, 0, 2, 3, 0, 1, 4, 5, 5, 5];
        let n = vertex_normals(&positions, &indices);
        for v in [0, 1, 2, 3] {
            assert!((Vec3::from(n[v]) - Vec3::Z).length() < 1e-6, "vertex {v}: {:?}", n[v]);
        }
        assert_eq!(n[5], [0.0, 1.0, 0.0], "only degenerate triangles: a finite fallback");
        assert!(n.iter().flatten().all(|c| c.is_finite()));
    }

    #[test]
    fn area_weighting_favours_large_faces() {
        // Vertex 0 is shared by a big triangle facing +z and a small one facing +x.
        let positions = vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]];
        let indices = vec![0, 1, 2, 0, 3, 4];
        let n = Vec3::from(vertex_normals(&positions, &indices)[0]);
        assert!(n.z > 0.99 && n.x > 0.0, "{n:?}");
    }

    #[test]
    fn check_names_the_problem() {
        let mut m = Mesh { positions: vec![[0.0; 3]; 3], indices: vec![0, 1, 3], ..Default::default() };
        assert!(m.check().unwrap_err().contains("index 3"));
        m.indices = vec![0, 1, 2];
        m.positions[1][2] = f32::NAN;
        assert!(m.check().unwrap_err().contains("vertex 1"));
        m.positions[1][2] = 0.0;
        m.normals = vec![[0.0, 0.0, 1.0], [0.0; 3], [0.0, 0.0, 1.0]];
        assert!(m.check().unwrap_err().contains("zero-length"));
        assert!(Mesh::default().check().unwrap_err().contains("empty"));
    }
}

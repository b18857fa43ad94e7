//! Wavefront OBJ through `tobj`: all groups merged into one mesh.

use std::path::Path;

use super::mesh::Mesh;

/// Loads an OBJ; `Err` says what is wrong with the file.
pub fn load(path: &Path) -> Result<Mesh, String> {
    if !path.exists() {
        return Err(format!("OBJ file {} does not exist", path.display()));
    }
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| format!("OBJ file {}: {e}", path.display()))?;
    let mut mesh = Mesh::default();
    let all_normals = models.iter().all(|m| !m.mesh.normals.is_empty());
    let all_uvs = models.iter().all(|m| !m.mesh.texcoords.is_empty());
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let count = m.positions.len() / 3;
        mesh.positions.extend(m.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
        if all_normals {
            mesh.normals.extend(m.normals.chunks_exact(3).map(|n| [n[0], n[1], n[2]]));
        }
        if all_uvs {
            // OBJ's v runs upwards; Vulkan's texture t runs downwards.
            mesh.uvs.extend(m.texcoords.chunks_exact(2).map(|t| [t[0], 1.0 - t[1]]));
        }
        for &i in &m.indices {
            if i as usize >= count {
                return Err(format!("OBJ file {}: face index {} is out of range for {count} vertices", path.display(), i + 1));
            }
            mesh.indices.push(base + i);
        }
    }
    mesh.check().map_err(|e| format!("OBJ file {}: {e}", path.display()))?;
    Ok(mesh)
}

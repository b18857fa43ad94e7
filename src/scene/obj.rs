//! Wavefront OBJ through `tobj`: all groups merged into one mesh.

use std::path::Path;

use super::mesh::Mesh;

/// Every face index refers to an element that can exist: tobj turns a relative index that
/// reaches before the first element into a huge unsigned one and multiplies it, which
/// overflows (found by fuzzing: a panic in debug builds, a wrong vertex in release).
fn check_face_indices(bytes: &[u8]) -> Result<u64, String> {
    let text = String::from_utf8_lossy(bytes);
    let (mut v, mut vt, mut vn) = (0i64, 0i64, 0i64);
    let mut triangles = 0u64;
    for (line_no, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => v += 1,
            Some("vt") => vt += 1,
            Some("vn") => vn += 1,
            Some("f") => {
                let mut corners = 0u64;
                for corner in words {
                    corners += 1;
                    for (k, part) in corner.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let Ok(i) = part.parse::<i64>() else { continue };
                        let (count, what) = [(v, "vertex"), (vt, "texture coordinate"), (vn, "normal")][k];
                        // Relative indices count back from the elements read so far.
                        let bad = if i < 0 { -i > count } else { i > (1 << 40) };
                        if bad || i == 0 {
                            return Err(format!("line {}: face index {i} refers to no {what} ({count} so far)", line_no + 1));
                        }
                    }
                }
                triangles += corners.saturating_sub(2);
            }
            _ => {}
        }
    }
    Ok(triangles)
}

/// The largest OBJ file read: 1 GiB of text is some 30 million faces (10^8 faces would be
/// some 3 GB, and several GB of memory once parsed).
pub const MAX_OBJ_BYTES: u64 = 1 << 30;

/// Loads an OBJ; `Err` says what is wrong with the file.
pub fn load(path: &Path) -> Result<Mesh, String> {
    load_within(path, crate::scene::render_settings::DEFAULT_MAX_TRIANGLES)
}

/// `load`, refusing a file of more than `max_triangles` triangles before it is parsed.
pub fn load_within(path: &Path, max_triangles: u64) -> Result<Mesh, String> {
    if !path.exists() {
        return Err(format!("OBJ file {} does not exist", path.display()));
    }
    let bytes = crate::files::read_input(path, MAX_OBJ_BYTES).map_err(|e| format!("OBJ file {} {e}", path.display()))?;
    parse_within(&bytes, &path.display().to_string(), max_triangles)
}

/// An OBJ from its bytes (`path` names it in errors); material libraries are not read.
pub fn parse(bytes: &[u8], path: &str) -> Result<Mesh, String> {
    parse_within(bytes, path, crate::scene::render_settings::DEFAULT_MAX_TRIANGLES)
}

/// `parse`, refusing more than `max_triangles` triangles (counted in a first pass over the
/// text, before the parser allocates for them).
pub fn parse_within(bytes: &[u8], path: &str, max_triangles: u64) -> Result<Mesh, String> {
    let triangles = check_face_indices(bytes).map_err(|e| format!("OBJ file {path}: {e}"))?;
    if triangles > max_triangles {
        return Err(format!("OBJ file {path}: its faces make {triangles} triangles, beyond render.max_triangles = {max_triangles}"));
    }
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed)).map_err(|e| format!("OBJ file {path}: {e}"))?;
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
                return Err(format!("OBJ file {path}: face index {} is out of range for {count} vertices", i + 1));
            }
            mesh.indices.push(base + i);
        }
    }
    mesh.check().map_err(|e| format!("OBJ file {path}: {e}"))?;
    Ok(mesh)
}

//! Where a scene's meshes come from (OBJ files, primitives, polygons, Bezier patches), each
//! distinct one loaded once and, for a large scene, on all cores.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::desc::SceneDesc;
use super::mesh::Mesh;
use super::mesh_desc::{MeshDesc, UvSource};
use super::validate::Ctx;
use super::{obj, primitives, surface};
use crate::error::Result;

const ONE_SOURCE: &str = "give exactly one of obj (a file), primitive, polygons, patches, control_grid, height_field and implicit";

type MeshLoader<'a> = Box<dyn FnOnce() -> Result<Mesh> + Send + 'a>;

/// Loads every distinct mesh the objects name, on all cores: reading and parsing OBJ files
/// is most of a large scene's start-up. Results are keyed by cache key; a load error stays
/// in its slot until the object loop reaches the first object that uses it, so errors are
/// still reported in object order. Objects past a description error are not preloaded.
///
/// Before anything is loaded, the distinct meshes whose triangles are known in advance are
/// counted against `render.max_triangles`: a scene that would pass it is refused, naming the
/// object that passes it, and nothing is built.
pub(super) fn preload_meshes(c: &Ctx, desc: &SceneDesc, base: &Path) -> Result<HashMap<String, Result<Mesh>>> {
    let mut jobs: Vec<(String, MeshLoader<'_>, UvSource)> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    let mut planned = 0u64;
    for (i, o) in desc.objects.iter().enumerate() {
        let Ok((mut key, load)) = mesh_source(c, &format!("objects[{i}].mesh"), &o.mesh, base) else { break };
        key.push_str(&format!(":{:?}", o.mesh.uv));
        if !seen.insert(key.clone()) {
            continue;
        }
        if let Some(n) = planned_triangles(&o.mesh) {
            planned = planned.saturating_add(n);
            if planned > c.max_triangles {
                return Err(c.err(
                    format!("objects[{i}].mesh"),
                    format!(
                        "makes {n} triangles, and the scene's meshes up to it {planned}, beyond render.max_triangles = {} \
                         (nothing was built; raise it, or lower segments, rings or patch_level)",
                        c.max_triangles
                    ),
                ));
            }
        }
        jobs.push((key, load, o.mesh.uv));
    }
    let finish = |load: MeshLoader<'_>, uv: UvSource| {
        load().map(|mut m| {
            m.ensure_normals();
            surface::project_uvs(&mut m, uv);
            m
        })
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(jobs.len());
    if threads <= 1 {
        return Ok(jobs.into_iter().map(|(k, load, uv)| (k, finish(load, uv))).collect());
    }
    // Dealt round-robin, so that large files spread over the threads as well as small ones.
    let mut shares: Vec<Vec<(String, MeshLoader<'_>, UvSource)>> = (0..threads).map(|_| Vec::new()).collect();
    for (i, job) in jobs.into_iter().enumerate() {
        shares[i % threads].push(job);
    }
    Ok(std::thread::scope(|s| {
        let finish = &finish;
        let handles: Vec<_> = shares
            .into_iter()
            .map(|share| s.spawn(move || share.into_iter().map(|(k, load, uv)| (k, finish(load, uv))).collect::<Vec<_>>()))
            .collect();
        // A thread that panicked loaded nothing: its meshes load again in the object loop.
        handles.into_iter().filter_map(|h| h.join().ok()).flatten().collect()
    }))
}

fn patch_triangles(patches: usize, level: u32) -> u64 {
    patches as u64 * 2 * level as u64 * level as u64
}

/// The triangles a mesh will have, where that is known without building it: primitives
/// (an upper bound), control grids, polygons and height fields with a resolution. OBJ and
/// patch files are counted as they are read, implicit surfaces once built.
fn planned_triangles(m: &MeshDesc) -> Option<u64> {
    use super::mesh_desc::Primitive as P;
    if let Some(p) = m.primitive {
        let (s, r) = (m.segments.max(3) as u64, m.rings.max(2) as u64);
        return Some(match p {
            P::Plane => 2,
            P::Cube => 12,
            P::Disc => s,
            P::Cylinder | P::Cone => 4 * s,
            P::Sphere | P::Torus => 2 * s * r,
        });
    }
    if !m.control_grid.is_empty() {
        let patches = super::patches::from_grid(&m.control_grid, m.patch_basis).ok()?;
        return Some(patch_triangles(patches.len(), m.patch_level));
    }
    if !m.polygons.is_empty() {
        return Some(m.polygons.iter().map(|p| p.len().saturating_sub(2) as u64).sum());
    }
    let [nx, nz] = m.height_field.as_ref()?.resolution?;
    Some(2 * nx as u64 * nz as u64)
}

/// A key that identifies the mesh (to load each once) and how to build it.
pub(super) fn mesh_source<'a>(c: &'a Ctx, key: &str, m: &'a MeshDesc, base: &Path) -> Result<(String, MeshLoader<'a>)> {
    let key = key.to_string();
    let sources = [
        m.obj.is_some(),
        m.primitive.is_some(),
        !m.polygons.is_empty(),
        m.patches.is_some(),
        !m.control_grid.is_empty(),
        m.height_field.is_some(),
        m.implicit.is_some(),
    ];
    if sources.iter().filter(|s| **s).count() != 1 {
        return Err(c.err(key, ONE_SOURCE));
    }
    if let Some(h) = &m.height_field {
        let (k, base) = (key.clone(), base.to_path_buf());
        return Ok((
            format!("height_field:{h:?}:{}", base.display()),
            Box::new(move || super::height_field::build(h, &base).map_err(|(sub, p)| c.err(format!("{k}.height_field.{sub}"), p))),
        ));
    }
    if let Some(d) = &m.implicit {
        let f = super::implicit::Implicit::from_desc(d).map_err(|(sub, p)| c.err(format!("{key}.implicit.{sub}"), p))?;
        let res = d.resolution;
        return Ok((format!("implicit:{d:?}"), Box::new(move || Ok(super::implicit::polygonize(&f, res)))));
    }
    if m.patches.is_some() || !m.control_grid.is_empty() {
        if !(1..=64).contains(&m.patch_level) {
            return Err(c.err(format!("{key}.patch_level"), format!("{} is not in 1..=64", m.patch_level)));
        }
        let (k, level, basis, orientation) = (key.clone(), m.patch_level, m.patch_basis, m.patch_orientation);
        if let Some(path) = &m.patches {
            let full: PathBuf = if path.is_absolute() { path.clone() } else { base.join(path) };
            let id = format!("patches:{}:{level}:{basis:?}:{orientation:?}", full.display());
            return Ok((
                id,
                Box::new(move || {
                    let fail = |p: String| c.err(format!("{k}.patches"), format!("{}: {p}", full.display()));
                    let text = crate::files::read_text(&full, 256 << 20).map_err(fail)?;
                    let mut patches = super::patches::parse(&text).map_err(fail)?;
                    if basis == super::patches::PatchBasis::Bspline {
                        patches = patches.iter().map(|p| super::patches::BezierPatch::from_bspline(&p.0)).collect();
                    }
                    let triangles = patch_triangles(patches.len(), level);
                    if triangles > c.max_triangles {
                        return Err(fail(format!(
                            "{} patches at patch_level {level} make {triangles} triangles, beyond render.max_triangles = {}",
                            patches.len(),
                            c.max_triangles
                        )));
                    }
                    Ok(super::patches::oriented_mesh(patches, level, orientation))
                }),
            ));
        }
        let id = format!("grid:{:?}:{level}:{basis:?}:{orientation:?}", m.control_grid);
        return Ok((
            id,
            Box::new(move || {
                let patches = super::patches::from_grid(&m.control_grid, basis).map_err(|p| c.err(format!("{k}.control_grid"), p))?;
                // A sheet encloses no volume: as given unless flipped.
                let orientation = if orientation == super::patches::PatchOrientation::Auto {
                    super::patches::PatchOrientation::AsGiven
                } else {
                    orientation
                };
                Ok(super::patches::oriented_mesh(patches, level, orientation))
            }),
        ));
    }
    match (&m.obj, m.primitive, m.polygons.is_empty()) {
        (None, None, false) => {
            let k = key.clone();
            let id = format!("polygons:{:?}", m.polygons);
            Ok((id, Box::new(move || primitives::polygons(&m.polygons).map_err(|p| c.err(format!("{k}.polygons"), p)))))
        }
        (Some(path), None, true) => {
            let full: PathBuf = if path.is_absolute() { path.clone() } else { base.join(path) };
            let k = key.clone();
            Ok((
                format!("obj:{}", full.display()),
                Box::new(move || obj::load_within(&full, c.max_triangles).map_err(|p| c.err(format!("{k}.obj"), p))),
            ))
        }
        (None, Some(p), true) => {
            if m.segments < 3 || m.rings < 2 || m.segments > 4096 || m.rings > 4096 {
                return Err(c.err(key, format!("segments ({}) must be in 3..=4096 and rings ({}) in 2..=4096", m.segments, m.rings)));
            }
            if !(m.minor_radius > 0.0 && m.minor_radius < 1.0) {
                return Err(c.err(format!("{key}.minor_radius"), format!("{} is not in (0, 1)", m.minor_radius)));
            }
            let id = format!("prim:{p:?}:{}:{}:{}", m.segments, m.rings, m.minor_radius);
            Ok((id, Box::new(move || Ok(primitives::build(p, m.segments, m.rings, m.minor_radius)))))
        }
        _ => Err(c.err(key, ONE_SOURCE)),
    }
}

//! The scene's meshes on the GPU: every mesh in one vertex and one index buffer, the tangent
//! stream beside them when a normal map is drawn, and CPU-displaced copies where displacement
//! cannot run in tessellation shaders (no tessellation, or the shadow pass).

use std::collections::HashMap;

use ash::vk;

use super::gpu_types::MeshVertex;
use super::passes::Build;
use super::passes::{Geometry, MeshRange};
use super::plan::FramePlan;
use super::stats::RenderStats;
use crate::error::{Error, Result};
use crate::gpu::{upload, Buffer};
use crate::scene::displace::{self, HeightMap};
use crate::scene::{Mesh, Scene, DISPLACEMENT_SLOT};

/// Vertex and index buffers are storage buffers too, so that compute passes (a ray tracer
/// building or walking a BVH over the same triangles) can read them without a copy.
const COMPUTE_READS: vk::BufferUsageFlags = vk::BufferUsageFlags::STORAGE_BUFFER;

pub struct SceneGeometry {
    /// Absent in a scene without meshes (billboards or particles only).
    pub vertices: Option<Buffer>,
    pub indices: Option<Buffer>,
    pub tangents: Option<Buffer>,
    /// The scene's meshes first, then the displaced copies.
    pub ranges: Vec<MeshRange>,
    /// Per object, the range it draws with and the one it casts shadows with.
    pub draw_mesh: Vec<usize>,
    pub shadow_mesh: Vec<usize>,
    pub scene_meshes: usize,
}

/// Vertex and index lists being filled, one range per mesh.
#[derive(Default)]
struct Lists {
    vertices: Vec<MeshVertex>,
    indices: Vec<u32>,
    ranges: Vec<MeshRange>,
}

/// A mesh's range in the shared lists, with the counts Vulkan's draw takes (u32 indices, an
/// i32 vertex offset) checked rather than cast: past them the draw would wrap.
pub fn mesh_range(first_index: usize, index_count: usize, vertex_offset: usize) -> Result<MeshRange> {
    let too_many = |what: &str| Error::invalid("scene geometry", format!("{what} exceeds what one indexed draw can address"));
    let first = u32::try_from(first_index).map_err(|_| too_many("the index total"))?;
    let count = u32::try_from(index_count).map_err(|_| too_many("a mesh's index count"))?;
    first.checked_add(count).ok_or_else(|| too_many("the index total"))?;
    let offset = i32::try_from(vertex_offset).map_err(|_| too_many("the vertex total"))?;
    Ok(MeshRange { first_index: first, index_count: count, vertex_offset: offset, patch_size: 3 })
}

impl Lists {
    /// Appends a mesh; returns its range's index.
    fn push(&mut self, m: &Mesh) -> Result<usize> {
        self.ranges.push(mesh_range(self.indices.len(), m.indices.len(), self.vertices.len())?);
        self.indices.extend_from_slice(&m.indices);
        self.vertices.extend(m.positions.iter().enumerate().map(|(i, p)| MeshVertex {
            position: *p,
            normal: m.normals[i],
            uv: m.uvs.get(i).copied().unwrap_or_default(),
        }));
        Ok(self.ranges.len() - 1)
    }
}

impl SceneGeometry {
    pub fn upload(b: &mut Build<'_>) -> Result<SceneGeometry> {
        let (ctx, scene, plan, tessellate) = (b.ctx, b.scene, b.plan, b.tessellate);
        let (commands, stats) = (&mut *b.commands, &mut *b.stats);
        let dev = ctx.device();
        let mut lists = Lists::default();
        for m in &scene.meshes {
            lists.push(m)?;
        }
        let (mut draw_mesh, shadow_mesh) = displaced_meshes(scene, plan, tessellate, &mut lists, stats)?;
        control_meshes(scene, tessellate, &mut lists, &mut draw_mesh, stats)?;
        let (vertices, indices) = if lists.vertices.is_empty() {
            (None, None)
        } else {
            let v = upload::buffer(
                dev,
                commands,
                vk::BufferUsageFlags::VERTEX_BUFFER | COMPUTE_READS,
                bytemuck::cast_slice(&lists.vertices),
                "scene vertices",
            )?;
            let i = upload::buffer(
                dev,
                commands,
                vk::BufferUsageFlags::INDEX_BUFFER | COMPUTE_READS,
                bytemuck::cast_slice(&lists.indices),
                "scene indices",
            )?;
            stats.resources.push(("scene vertices".into(), v.memory_size()));
            stats.resources.push(("scene indices".into(), i.memory_size()));
            (Some(v), Some(i))
        };
        // The tangent stream, only when some normal map is drawn (never on displaced meshes:
        // a displaced material takes no normal map).
        let tangents = if plan.needs_tangents {
            let t: Vec<[f32; 4]> = scene
                .meshes
                .iter()
                .zip(&scene.tangents)
                .flat_map(|(m, t)| t.clone().unwrap_or_else(|| vec![[1.0, 0.0, 0.0, 1.0]; m.positions.len()]))
                .collect();
            let b = upload::buffer(dev, commands, vk::BufferUsageFlags::VERTEX_BUFFER, bytemuck::cast_slice(&t), "tangents")?;
            stats.resources.push(("tangents".into(), b.memory_size()));
            Some(b)
        } else {
            None
        };
        Ok(SceneGeometry { vertices, indices, tangents, ranges: lists.ranges, draw_mesh, shadow_mesh, scene_meshes: scene.meshes.len() })
    }

    /// What the passes bind and draw from.
    pub fn view(&self) -> Geometry<'_> {
        Geometry {
            vertices: self.vertices.as_ref(),
            indices: self.indices.as_ref(),
            tangents: self.tangents.as_ref(),
            instances: None,
            ranges: &self.ranges,
        }
    }
}

/// Appends the control points of each patch mesh the GPU tessellates (16 indices a patch)
/// and points its objects' draws at them; shadows still come from the CPU's mesh.
fn control_meshes(scene: &Scene, tessellate: bool, lists: &mut Lists, draw: &mut [usize], stats: &mut RenderStats) -> Result<()> {
    let mut made: HashMap<usize, usize> = HashMap::new();
    for (oi, o) in scene.objects.iter().enumerate() {
        if !super::plan::PipelineKey::of_object(scene, o, tessellate).patches {
            continue;
        }
        let Some(net) = scene.meshes[o.mesh].patches.as_ref() else { continue };
        let range = match made.get(&o.mesh) {
            Some(r) => *r,
            None => {
                let control = Mesh {
                    positions: net.points.clone(),
                    normals: vec![[0.0, 0.0, 1.0]; net.points.len()],
                    indices: (0..net.points.len() as u32).collect(),
                    ..Default::default()
                };
                let r = lists.push(&control)?;
                lists.ranges[r].patch_size = 16;
                stats.resources.push((
                    format!("{}: {} bicubic patches for the GPU", o.name, net.count()),
                    (net.points.len() * (std::mem::size_of::<MeshVertex>() + 4)) as u64,
                ));
                made.insert(o.mesh, r);
                r
            }
        };
        draw[oi] = range;
    }
    Ok(())
}

/// Appends a CPU-subdivided, displaced copy of each (mesh, material) pair that needs one:
/// displaced objects drawn without tessellation, and displaced shadow casters (the shadow
/// pass has no tessellation stages). Returns each object's draw and shadow ranges.
fn displaced_meshes(
    scene: &Scene,
    plan: &FramePlan,
    tessellate: bool,
    lists: &mut Lists,
    stats: &mut RenderStats,
) -> Result<(Vec<usize>, Vec<usize>)> {
    let mut made: HashMap<(usize, usize), usize> = HashMap::new();
    let (mut draw, mut shadow) = (Vec::new(), Vec::new());
    for o in &scene.objects {
        let m = &scene.materials[o.material];
        let casts = plan.shadows() && !m.transparent();
        let Some(map) = m.maps[DISPLACEMENT_SLOT].as_ref().filter(|_| !tessellate || casts) else {
            draw.push(o.mesh);
            shadow.push(o.mesh);
            continue;
        };
        let range = match made.get(&(o.mesh, o.material)) {
            Some(r) => *r,
            None => {
                let height = HeightMap {
                    data: &scene.textures[map.texture].data,
                    sampling: &map.sampling,
                    scale: m.desc.displacement_scale,
                    midlevel: m.desc.displacement_midlevel,
                };
                let base = &scene.meshes[o.mesh];
                // A shadow caster for the tessellated path only needs its outline: its level
                // is lowered until the mesh fits a quarter of the CPU path's limit.
                let mut level = m.desc.tessellation;
                while tessellate && level > 1 && base.indices.len() / 3 * (level * level) as usize > displace::MAX_TRIANGLES / 4 {
                    level -= 1;
                }
                let key = if o.name.starts_with("objects[") { o.name.clone() } else { format!("objects.{}", o.name) };
                let mesh = displace::subdivide(base, &height, level).map_err(|problem| Error::Scene {
                    file: scene.source.clone(),
                    key,
                    problem,
                })?;
                let what = if tessellate { "shadow caster displaced on the CPU" } else { "displaced on the CPU" };
                stats.resources.push((
                    format!("{} {what}, level {level}: {} triangles", o.name, mesh.indices.len() / 3),
                    (mesh.positions.len() * std::mem::size_of::<MeshVertex>() + mesh.indices.len() * 4) as u64,
                ));
                let r = lists.push(&mesh)?;
                made.insert((o.mesh, o.material), r);
                r
            }
        };
        draw.push(if tessellate { o.mesh } else { range });
        shadow.push(range);
    }
    Ok((draw, shadow))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 9.13: totals past u32 / i32 are errors, not wrapped draw ranges.
    #[test]
    fn mesh_ranges_past_what_a_draw_addresses_are_errors() {
        let r = mesh_range(3_000_000_000, 1_000_000_000, 2_000_000_000).unwrap();
        assert_eq!((r.first_index, r.index_count, r.vertex_offset), (3_000_000_000, 1_000_000_000, 2_000_000_000));
        for (first, count, offset) in [(3_000_000_000, 2_000_000_000, 0), (1 << 32, 3, 0), (0, 3, 1 << 31)] {
            let e = mesh_range(first, count, offset).unwrap_err().to_string();
            assert!(e.contains("scene geometry") && e.contains("exceeds"), "{e}");
        }
    }
}

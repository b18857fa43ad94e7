//! What the drawing passes share: the target's formats, the scene's geometry as bound
//! buffers, and recording instanced mesh draws (split into batches where tessellated).

use ash::vk;

use crate::gpu::descriptor::DescriptorSets;
use crate::gpu::{Buffer, DepthTest, Pipeline};
use crate::render::frame::{Draw, Prepared};
use crate::render::frame_graph::FrameKind;
use crate::render::plan::FramePlan;

/// The rasterizer's kind of frame graph.
pub(crate) struct Raster;

/// What a rasterized frame's recording lends its passes.
pub(crate) struct RasterFrame<'a> {
    pub geo: Geometry<'a>,
    /// The frame's draw lists and shadow matrices.
    pub prepared: &'a Prepared,
    pub plan: &'a FramePlan,
    /// Displacement and patches run in tessellation shaders.
    pub tessellate: bool,
}

impl FrameKind for Raster {
    type Frame<'a> = RasterFrame<'a>;
    type Bindings<'a> = super::Bindings<'a>;
}

/// The colour and depth target a pass's pipelines draw into.
#[derive(Debug, Clone, Copy)]
pub struct DrawTarget {
    pub color: vk::Format,
    pub depth: vk::Format,
    pub samples: u32,
    pub reverse_z: bool,
}

impl DrawTarget {
    /// The depth test for this target's mapping, writing depth or not.
    pub fn depth_test(&self, write: bool) -> DepthTest {
        if self.reverse_z {
            DepthTest::ReverseZ { write }
        } else {
            DepthTest::Conventional { write }
        }
    }
}

/// Where each mesh lives in the shared vertex and index buffers.
#[derive(Debug, Clone, Copy)]
pub struct MeshRange {
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
    /// Indices a patch takes when the range is drawn tessellated: 3 for triangles, 16 for
    /// a bicubic patch's control points.
    pub patch_size: u32,
}

pub struct Geometry<'a> {
    /// Absent in a scene of billboards only (which then has no mesh draws either).
    pub vertices: Option<&'a Buffer>,
    pub indices: Option<&'a Buffer>,
    /// The tangent stream (binding 1), only when a normal map is drawn.
    pub tangents: Option<&'a Buffer>,
    /// The instance buffer, as per-instance vertex data (`gpu_types::with_instances`).
    pub instances: Option<&'a Buffer>,
    pub ranges: &'a [MeshRange],
}

impl Geometry<'_> {
    pub(super) fn bind(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: `cmd` is recording; the buffers outlive the frame.
        let (Some(v), Some(i)) = (self.vertices, self.indices) else { return };
        unsafe {
            dev.cmd_bind_vertex_buffers(cmd, 0, &[v.raw], &[0]);
            if let Some(t) = self.tangents {
                dev.cmd_bind_vertex_buffers(cmd, 1, &[t.raw], &[0]);
            }
            if let Some(b) = self.instances {
                dev.cmd_bind_vertex_buffers(cmd, crate::render::gpu_types::INSTANCE_BINDING, &[b.raw], &[0]);
            }
            dev.cmd_bind_index_buffer(cmd, i.raw, 0, vk::IndexType::UINT32);
        }
    }

    pub(super) fn draw(&self, dev: &ash::Device, cmd: vk::CommandBuffer, d: &Draw) {
        let r = self.ranges[d.mesh];
        if d.patch_triangles == 0 {
            // SAFETY: the range lies in the bound buffers; instances lie in the instance buffer.
            unsafe { dev.cmd_draw_indexed(cmd, r.index_count, d.instance_count, r.first_index, r.vertex_offset, d.first_instance) };
            return;
        }
        for (first_index, index_count, first_instance, instance_count) in patch_batches(r, d) {
            // SAFETY: as above; each batch is a sub-range of the mesh's whole patches.
            unsafe { dev.cmd_draw_indexed(cmd, index_count, instance_count, first_index, r.vertex_offset, first_instance) };
        }
    }
}

/// The most triangles one tessellated draw may generate. lavapipe (Mesa 22.3) silently drops
/// patches once a draw generates more than about 2^19 triangles (measured: 2,304 patches at
/// level 15 draw whole, at level 16 whole rows go missing); half that leaves a margin.
pub const MAX_TESSELLATED_TRIANGLES: u64 = 1 << 14;

/// Splits a tessellated draw into (first index, index count, first instance, instance count)
/// batches of whole patches that each stay under `MAX_TESSELLATED_TRIANGLES`.
pub fn patch_batches(r: MeshRange, d: &Draw) -> Vec<(u32, u32, u32, u32)> {
    let per_patch = d.patch_triangles.max(1) as u64;
    let size = r.patch_size.max(1);
    let patches = (r.index_count / size) as u64;
    let patches_per_batch = (MAX_TESSELLATED_TRIANGLES / per_patch).max(1);
    let mut out = Vec::new();
    if patches * per_patch * d.instance_count as u64 <= MAX_TESSELLATED_TRIANGLES {
        return vec![(r.first_index, r.index_count, d.first_instance, d.instance_count)];
    }
    // Instances a batch of the whole mesh may carry; meshes larger than a batch go one
    // instance at a time, in slices of patches.
    let instances_per_batch = (MAX_TESSELLATED_TRIANGLES / (patches * per_patch).max(1)).max(1) as u32;
    let mut inst = 0;
    while inst < d.instance_count {
        let n = instances_per_batch.min(d.instance_count - inst);
        let mut p = 0u64;
        while p < patches {
            let count = patches_per_batch.min(patches - p);
            out.push((r.first_index + size * p as u32, size * count as u32, d.first_instance + inst, n));
            p += count;
        }
        inst += n;
    }
    out
}

pub(super) fn bind(dev: &ash::Device, cmd: vk::CommandBuffer, pipeline: &Pipeline, sets: &DescriptorSets) {
    // SAFETY: `cmd` is recording inside a rendering scope compatible with the pipeline.
    unsafe {
        dev.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
        dev.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.layout, 0, &[sets.raw(0)], &[]);
    }
}

/// Draws groups in order, binding a pipeline only when it changes, and a material's maps
/// (set 1) when the material has them.
pub fn record_draws(
    dev: &ash::Device,
    cmd: vk::CommandBuffer,
    geo: &Geometry<'_>,
    pipelines: &[(&Pipeline, &DescriptorSets)],
    material_sets: &[Option<&DescriptorSets>],
    draws: &[Draw],
) {
    geo.bind(dev, cmd);
    let mut bound = usize::MAX;
    let mut mirrored = false;
    for d in draws {
        let (p, s) = pipelines[d.pipeline];
        if d.pipeline != bound {
            bind(dev, cmd, p, s);
            bound = d.pipeline;
        }
        if d.mirrored != mirrored {
            crate::gpu::pipeline::set_front_face(dev, cmd, d.mirrored);
            mirrored = d.mirrored;
        }
        if let Some(Some(m)) = material_sets.get(d.material) {
            // SAFETY: the pipeline's layout has set 1 for this material's maps.
            unsafe { dev.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, p.layout, 1, &[m.raw(0)], &[]) };
        }
        geo.draw(dev, cmd, d);
    }
    if mirrored {
        crate::gpu::pipeline::set_front_face(dev, cmd, false);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draw(patch_triangles: u32, instance_count: u32) -> Draw {
        Draw { object: 0, pipeline: 0, mesh: 0, material: 0, first_instance: 5, instance_count, patch_triangles, mirrored: false }
    }

    #[test]
    fn tessellated_draws_split_into_whole_patches_under_the_limit() {
        let r = MeshRange { first_index: 30, index_count: 3 * 2304, vertex_offset: 0, patch_size: 3 };
        for (per_patch, instances) in [(1, 1), (256, 1), (256, 7), (4096, 3), (1 << 20, 2)] {
            let batches = patch_batches(r, &draw(per_patch, instances));
            let mut covered = vec![0u32; 2304 * instances as usize];
            for &(first, count, first_inst, n) in &batches {
                assert_eq!(count % 3, 0);
                assert!(count as u64 / 3 * per_patch as u64 * n as u64 <= MAX_TESSELLATED_TRIANGLES || count == 3 && n == 1);
                for i in 0..n {
                    for p in 0..count / 3 {
                        let patch = (first - 30) / 3 + p;
                        covered[((first_inst - 5 + i) * 2304 + patch) as usize] += 1;
                    }
                }
            }
            assert!(covered.iter().all(|c| *c == 1), "per_patch {per_patch} x{instances}: every patch of every instance once");
        }
    }
}

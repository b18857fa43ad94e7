//! The storage buffers `trace.glsl` walks (bindings 11-17): bottom levels, triangles, their
//! vertex normals and meshes, uploaded once; the top level and the instances, host-visible
//! and rewritten when the eye or a transform moves. Shared by the tracing pass and the ray
//! queries of tests and benchmarks.

use ash::vk;

use super::scene_data::InstanceGpu;
use super::TraceScene;
use crate::error::Result;
use crate::gpu::descriptor::Resource;
use crate::gpu::shader::Binding;
use crate::gpu::{upload, Buffer, BufferMemory, Commands, Context};
use crate::render::bindings::{GRID, MESHES, NODES, SHADING, TOP_NODES, TRACE_INSTANCES, TRIANGLES};
use crate::render::gpu_scene::tracked_buffer;
use crate::render::stats::RenderStats;
use crate::scene::{Acceleration, Scene};

pub struct TraceBuffers {
    pub top_nodes: Buffer,
    pub instances: Buffer,
    /// Tree nodes; a grid scene has cells instead.
    nodes: Option<Buffer>,
    triangles: Buffer,
    shading: Buffer,
    meshes: Buffer,
    grid: Option<Buffer>,
}

impl TraceBuffers {
    pub fn upload(
        ctx: &Context,
        scene: &Scene,
        traced: &TraceScene,
        commands: &mut Commands,
        stats: &mut RenderStats,
    ) -> Result<TraceBuffers> {
        let dev = ctx.device();
        let arrays = traced.arrays(scene);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut uploaded = |bytes: &[u8], name: &str| -> Result<Buffer> {
            let buf = upload::buffer(dev, commands, storage, bytes, name)?;
            stats.resources.push((name.into(), buf.memory_size()));
            Ok(buf)
        };
        let grid_scene = traced.kind == Acceleration::Grid;
        let nodes = if grid_scene { None } else { Some(uploaded(bytemuck::cast_slice(&arrays.nodes), "trace bottom-level nodes")?) };
        let triangles = uploaded(bytemuck::cast_slice(&arrays.triangles), "trace triangles")?;
        let shading = uploaded(bytemuck::cast_slice(&arrays.shading), "trace vertex normals")?;
        let meshes = uploaded(bytemuck::cast_slice(&arrays.meshes), "trace meshes")?;
        let grid = if grid_scene { Some(uploaded(bytemuck::cast_slice(&arrays.grid), "trace grid cells")?) } else { None };
        let mut host = |size: usize, name: &str| tracked_buffer(ctx, size as u64, storage, BufferMemory::Upload, name, stats);
        // The top level holds at most 2n - 1 nodes for n instances.
        let n = scene.instance_count().max(1);
        let top_nodes = host(2 * n * 32, "trace top-level nodes")?;
        let instances = host(n * std::mem::size_of::<InstanceGpu>(), "trace instances")?;
        Ok(TraceBuffers { top_nodes, instances, nodes, triangles, shading, meshes, grid })
    }

    /// Writes the top level and the instances of `traced` as placed now.
    pub fn place(&mut self, traced: &TraceScene) -> Result<()> {
        self.top_nodes.write(bytemuck::cast_slice(&traced.top_nodes()))?;
        self.instances.write(bytemuck::cast_slice(&traced.instances_gpu()))
    }

    /// Every buffer, named, and whether the host rewrites it (for the frame graph).
    pub fn buffers(&self) -> Vec<(&'static str, vk::Buffer, bool)> {
        let mut b = vec![
            ("trace top-level nodes", self.top_nodes.raw, true),
            ("trace instances", self.instances.raw, true),
            ("trace triangles", self.triangles.raw, false),
            ("trace vertex normals", self.shading.raw, false),
            ("trace meshes", self.meshes.raw, false),
        ];
        b.extend(self.nodes.as_ref().map(|n| ("trace bottom-level nodes", n.raw, false)));
        b.extend(self.grid.as_ref().map(|g| ("trace grid cells", g.raw, false)));
        b
    }

    /// The bindings a shader of this scene's structure declares (`shading`: with the normals).
    pub fn bindings(&self, shading: bool) -> Vec<Binding> {
        let mut b = vec![TOP_NODES, TRACE_INSTANCES, TRIANGLES, MESHES];
        if shading {
            b.push(SHADING);
        }
        b.extend(self.nodes.as_ref().map(|_| NODES));
        b.extend(self.grid.as_ref().map(|_| GRID));
        b
    }

    /// The descriptor writes for `bindings`.
    pub fn writes(&self, shading: bool) -> Vec<(u32, Resource<'_>)> {
        let mut w = vec![
            (TOP_NODES.binding, Resource::Storage(&self.top_nodes)),
            (TRACE_INSTANCES.binding, Resource::Storage(&self.instances)),
            (TRIANGLES.binding, Resource::Storage(&self.triangles)),
            (MESHES.binding, Resource::Storage(&self.meshes)),
        ];
        if shading {
            w.push((SHADING.binding, Resource::Storage(&self.shading)));
        }
        w.extend(self.nodes.as_ref().map(|n| (NODES.binding, Resource::Storage(n))));
        w.extend(self.grid.as_ref().map(|g| (GRID.binding, Resource::Storage(g))));
        w
    }
}

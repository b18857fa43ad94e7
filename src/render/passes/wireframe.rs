//! The wireframe overlay (`RenderOptions::wireframe`, `ashlar render --wireframe`): the
//! edges of every opaque triangle drawn in one colour over the picture, hidden where
//! something is in front. With fillModeNonSolid, polygon mode LINE over the scene's indexed
//! meshes; without it (or when asked), a barycentric-edge shader over the same buffers read
//! as storage buffers, non-indexed (wireframe.vert's BARYCENTRIC variant).

use ash::vk;

use super::draws::{Geometry, Raster, RasterFrame};
use super::{Bindings, Build, Inputs};
use crate::error::{Error, Result};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader::{Binding, WireframeFrag, WireframeVert};
use crate::gpu::{Buffer, CullMode, GraphicsDesc, Pipeline};
use crate::render::bindings;
use crate::render::frame::Draw;
use crate::render::frame_graph::{Declare, FramePass, Rec};
use crate::render::gpu_types::{with_instances, MeshVertex};
use crate::render::graph::Split;
use crate::render::plan::PassKind;

/// How the overlay draws edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WirePath {
    /// Polygon mode LINE where the device has fillModeNonSolid, else barycentric.
    #[default]
    Auto,
    Lines,
    Barycentric,
}

/// The overlay: its colour (linear RGB) and how it draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wireframe {
    pub color: [f32; 3],
    pub path: WirePath,
}

impl Default for Wireframe {
    fn default() -> Self {
        Wireframe { color: [0.0, 0.0, 0.0], path: WirePath::Auto }
    }
}

const VERTICES: Binding = Binding::storage(0, 9);
const INDICES: Binding = Binding::storage(0, 10);

/// Field order is drop order: the set before the pipeline's layout.
pub struct WireframePass {
    sets: DescriptorSets,
    pipeline: Pipeline,
    barycentric: bool,
}

impl WireframePass {
    pub fn new(b: &mut Build<'_>, w: &Wireframe) -> Result<WireframePass> {
        let (ctx, target) = (b.ctx, &b.target);
        let lines_there = ctx.info().fill_mode_non_solid;
        let barycentric = match w.path {
            WirePath::Auto => !lines_there,
            WirePath::Lines if !lines_there => {
                return Err(Error::invalid(
                    "wireframe overlay",
                    format!("the device ({}) has no fillModeNonSolid for line polygons", ctx.info().name),
                ));
            }
            WirePath::Lines => false,
            WirePath::Barycentric => true,
        };
        let (vertex, fragment) = (WireframeVert { barycentric }.shader(), WireframeFrag { barycentric }.shader());
        let (base, bindings, name) = if barycentric {
            (Default::default(), vec![bindings::FRAME, VERTICES, INDICES], "wireframe (barycentric)")
        } else {
            (MeshVertex::position_layout(), vec![bindings::FRAME], "wireframe (lines)")
        };
        // The instance's placement rows only: the overlay has no use for its material.
        let mut layout = with_instances(base);
        if let Some((_, _, attributes)) = &mut layout.instance_buffer {
            attributes.truncate(3);
        }
        let [r, g, bl] = w.color.map(f32::to_bits);
        let pipeline = Pipeline::graphics(
            ctx.device(),
            &GraphicsDesc {
                fragment: Some(fragment),
                vertex_layout: layout,
                color_format: Some(target.color),
                depth_format: Some(target.depth),
                samples: target.samples,
                cull: CullMode::None,
                wireframe: !barycentric,
                depth: target.depth_test(false),
                bindings: &bindings,
                specialization: &[(1, r), (2, g), (3, bl)],
                // Towards the eye (larger depth in reverse-Z), by the depth's slope across
                // the pixel and a few units of its precision.
                depth_bias: Some(if target.reverse_z { (4.0, 1.5) } else { (-4.0, -1.5) }),
                push_constant_size: if barycentric { 4 } else { 0 },
                ..GraphicsDesc::new(name, vertex)
            },
        )?;
        b.stats.pipelines.push(format!("{name} ({vertex} + {fragment})"));
        let sets = pipeline.set0(name)?;
        Ok(WireframePass { sets, pipeline, barycentric })
    }

    pub fn write_sets(&self, frame: &Buffer, vertices: Option<&Buffer>, indices: Option<&Buffer>) -> Result<()> {
        let mut writes = vec![(bindings::FRAME.binding, Resource::Uniform(frame))];
        if self.barycentric {
            let (Some(v), Some(i)) = (vertices, indices) else { return Ok(()) };
            writes.push((VERTICES.binding, Resource::Storage(v)));
            writes.push((INDICES.binding, Resource::Storage(i)));
        }
        self.sets.write(0, &writes)
    }

    /// Draws the edges of `list` (the frame's opaque draws).
    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer, geo: &Geometry<'_>, list: &[Draw]) {
        if geo.vertices.is_none() || list.is_empty() {
            return;
        }
        self.pipeline.bind(dev, cmd, self.sets.raw(0));
        geo.bind(dev, cmd);
        for d in list {
            let r = geo.ranges[d.mesh];
            // Bicubic control points are not triangles: their tessellated surface has no
            // indexed triangles to outline.
            if r.patch_size != 3 {
                continue;
            }
            crate::gpu::pipeline::set_front_face(dev, cmd, d.mirrored);
            // SAFETY: the range lies in the bound buffers; instances in the instance buffer.
            unsafe {
                if self.barycentric {
                    dev.cmd_push_constants(cmd, self.pipeline.layout, vk::ShaderStageFlags::VERTEX, 0, &r.vertex_offset.to_ne_bytes());
                    dev.cmd_draw(cmd, r.index_count, d.instance_count, r.first_index, d.first_instance);
                } else {
                    dev.cmd_draw_indexed(cmd, r.index_count, d.instance_count, r.first_index, r.vertex_offset, d.first_instance);
                }
            }
        }
    }
}

/// The wireframe, where it was asked for.
pub(crate) fn make(b: &mut Build<'_>, i: &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>> {
    let Some(w) = i.wireframe else { return Ok(None) };
    Ok(super::boxed(Some(WireframePass::new(b, w)?)))
}

/// Over the opaque draws, after them.
impl FramePass<Raster> for WireframePass {
    fn draws(&self, kind: PassKind) -> bool {
        kind == PassKind::Wireframe
    }

    /// On the frame uniforms and the geometry.
    fn connect(&self, s: &Bindings<'_>) -> Result<()> {
        let g = &s.gpu.geometry;
        self.write_sets(&s.gpu.frame, g.vertices.as_ref(), g.indices.as_ref())
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        d.draw_in_target(0, kind.name(), |_| {});
        Ok(())
    }

    fn record(&mut self, _step: u32, r: &Rec<'_>, f: &mut RasterFrame<'_>) -> Result<Split> {
        // Displaced surfaces are outlined by nothing: their triangles are made on the GPU.
        let displaced = |d: &&Draw| f.tessellate && f.plan.pipelines[d.pipeline].displaced;
        let outlined: Vec<Draw> = f.prepared.opaque.iter().filter(|d| !displaced(d)).copied().collect();
        WireframePass::record(self, r.dev, r.cmd, &f.geo, &outlined);
        Ok(Split::Done)
    }
}

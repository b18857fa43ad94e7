//! Lines: the scene's line curves and control polygons, flattened on the CPU every frame for
//! that frame's camera (to each curve's `tolerance_px`, dashed in pixels), drawn as Vulkan
//! line lists with a dynamic width, one pipeline per rasterization mode the scene uses.
//! The vertices are host-written every frame, so each frame slot has its own buffer: a
//! frame never rewrites (or frees, when it grows) one that a frame in flight still reads.

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::DVec3;

use super::draws;
use super::draws::{Raster, RasterFrame};
use super::{Bindings, Build, Inputs};
use crate::curves::shape::dashes;
use crate::curves::{Curve, CurveStyle, LineMode};
use crate::error::{Error, Result};
use crate::gpu::barrier::BufferAccess;
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader;
use crate::gpu::{Blend, Buffer, BufferDesc, BufferMemory, CullMode, GraphicsDesc, Pipeline, VertexAttribute, VertexLayout};
use crate::render::bindings;
use crate::render::frame_graph::{Declare, FramePass, Rec};
use crate::render::graph::BufferHandle;
use crate::render::graph::Split;
use crate::render::plan::PassKind;
use crate::scene::{Camera, Scene};
use crate::Context;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct LineVertex {
    position: [f32; 3],
    color: [f32; 4],
}

fn layout() -> VertexLayout {
    let f = |location, format, offset| VertexAttribute { location, format, offset };
    VertexLayout {
        stride: std::mem::size_of::<LineVertex>() as u32,
        attributes: vec![f(0, vk::Format::R32G32B32_SFLOAT, 0), f(1, vk::Format::R32G32B32A32_SFLOAT, 12)],
        ..Default::default()
    }
}

/// One run of segments drawn with one pipeline and width.
#[derive(Debug, Clone, Copy)]
struct Run {
    pipeline: usize,
    width: f32,
    first: u32,
    count: u32,
}

/// Field order is drop order: the set before the pipelines' layouts.
pub struct LinePass {
    sets: DescriptorSets,
    pipelines: Vec<(LineMode, Pipeline)>,
    /// One vertex buffer per frame slot, made when the slot first draws lines.
    vertices: Vec<Option<Buffer>>,
    runs: Vec<Run>,
    /// The vertices as the frame graph knows them (a version per frame slot).
    graph_vertices: Option<BufferHandle>,
    ctx: Context,
}

/// Whether the scene draws any lines.
pub fn needed(scene: &Scene) -> bool {
    scene.curves.iter().any(|c| c.style == CurveStyle::Line || c.control.is_some())
}

fn vk_mode(m: LineMode) -> Option<vk::LineRasterizationModeEXT> {
    match m {
        LineMode::Default => None,
        LineMode::Rectangular => Some(vk::LineRasterizationModeEXT::RECTANGULAR),
        LineMode::Bresenham => Some(vk::LineRasterizationModeEXT::BRESENHAM),
        LineMode::Smooth => Some(vk::LineRasterizationModeEXT::RECTANGULAR_SMOOTH),
    }
}

impl LinePass {
    pub fn new(b: &mut Build<'_>) -> Result<Option<LinePass>> {
        let (ctx, scene, target) = (b.ctx, b.scene, &b.target);
        if !needed(scene) {
            return Ok(None);
        }
        let have = ctx.info().line_modes;
        let mut modes: Vec<LineMode> = scene.curves.iter().map(|c| c.line_mode).collect();
        modes.sort();
        modes.dedup();
        let mut pipelines = Vec::new();
        for mode in modes {
            let ok = match mode {
                LineMode::Default => true,
                LineMode::Rectangular => have.rectangular,
                LineMode::Bresenham => have.bresenham,
                LineMode::Smooth => have.smooth,
            };
            if !ok {
                let i = scene.curves.iter().position(|c| c.line_mode == mode).unwrap_or(0);
                return Err(Error::Scene {
                    file: scene.source.clone(),
                    key: format!("curves[{i}].line_mode"),
                    problem: format!(
                        "the device ({}) has no {} lines (VK_EXT_line_rasterization)",
                        ctx.info().name,
                        format!("{mode:?}").to_lowercase()
                    ),
                });
            }
            let name = format!("lines ({mode:?})").to_lowercase();
            let pipeline = Pipeline::graphics(
                ctx.device(),
                &GraphicsDesc {
                    fragment: Some(shader::LINE_FRAG),
                    vertex_layout: layout(),
                    color_format: Some(target.color),
                    depth_format: Some(target.depth),
                    samples: target.samples,
                    cull: CullMode::None,
                    depth: target.depth_test(true),
                    blend: if mode == LineMode::Smooth { Blend::Alpha } else { Blend::Off },
                    bindings: &[bindings::FRAME],
                    lines: Some(vk_mode(mode)),
                    ..GraphicsDesc::new(&name, shader::LINE_VERT)
                },
            )?;
            b.stats.pipelines.push(format!("{name} ({} + {})", shader::LINE_VERT, shader::LINE_FRAG));
            pipelines.push((mode, pipeline));
        }
        let sets = pipelines[0].1.set0("lines")?;
        Ok(Some(LinePass { sets, pipelines, vertices: Vec::new(), runs: Vec::new(), graph_vertices: None, ctx: ctx.clone() }))
    }

    pub fn write_sets(&self, frame: &Buffer) -> Result<()> {
        self.sets.write(0, &[(bindings::FRAME.binding, Resource::Uniform(frame))])
    }

    /// Flattens every line for this frame's camera into frame slot `slot`'s vertex buffer
    /// (grown when it is too small); returns the segments drawn. The slot's previous frame
    /// must be finished: its buffer is rewritten, or replaced.
    pub fn prepare(&mut self, scene: &Scene, slot: usize) -> Result<u64> {
        let (w, h) = (scene.output.width, scene.output.height);
        let segments = segments(&scene.curves, &scene.camera, w, h);
        let info = self.ctx.info();
        let widest = if info.wide_lines { info.line_width_range[1] } else { 1.0 };
        let mut vertices = Vec::new();
        self.runs.clear();
        for (curve, list) in scene.curves.iter().zip(&segments) {
            let pipeline = self.pipelines.iter().position(|(m, _)| *m == curve.line_mode).unwrap_or(0);
            for (width, color, segs) in list {
                let first = vertices.len() as u32;
                for (a, b) in segs {
                    for p in [a, b] {
                        vertices.push(LineVertex {
                            position: (*p - scene.camera.eye).as_vec3().to_array(),
                            color: [color[0], color[1], color[2], 1.0],
                        });
                    }
                }
                let count = vertices.len() as u32 - first;
                if count > 0 {
                    self.runs.push(Run { pipeline, width: (*width as f32).clamp(1.0, widest), first, count });
                }
            }
        }
        let bytes: &[u8] = bytemuck::cast_slice(&vertices);
        if self.vertices.len() <= slot {
            self.vertices.resize_with(slot + 1, || None);
        }
        let buffer = &mut self.vertices[slot];
        if buffer.as_ref().is_none_or(|b| b.desc.size < bytes.len() as u64) {
            let size = (bytes.len() as u64).next_power_of_two().max(4096);
            let desc = BufferDesc { size, usage: vk::BufferUsageFlags::VERTEX_BUFFER, memory: BufferMemory::Upload };
            *buffer = Some(Buffer::new(self.ctx.device(), desc, &format!("line vertices (frame slot {slot})"))?);
        }
        if let Some(b) = buffer {
            b.write(bytes)?;
        }
        Ok(vertices.len() as u64 / 2)
    }

    /// Frame slot `slot`'s vertex buffer, once `prepare` has made it.
    pub fn vertex_buffer(&self, slot: usize) -> Option<vk::Buffer> {
        self.vertices.get(slot)?.as_ref().map(|b| b.raw)
    }

    /// Records the draws `prepare` made for frame slot `slot`.
    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer, slot: usize) {
        let Some(Some(v)) = self.vertices.get(slot) else { return };
        // SAFETY: inside the target's rendering scope; the buffer lives as long as the pass.
        unsafe { dev.cmd_bind_vertex_buffers(cmd, 0, &[v.raw], &[0]) };
        let mut bound = usize::MAX;
        for r in &self.runs {
            let p = &self.pipelines[r.pipeline].1;
            if r.pipeline != bound {
                draws::bind(dev, cmd, p, &self.sets);
                bound = r.pipeline;
            }
            // SAFETY: as above; the run lies in the bound buffer.
            unsafe {
                dev.cmd_set_line_width(cmd, r.width);
                dev.cmd_draw(cmd, r.count, 1, r.first, 0);
            }
        }
    }
}

type Segments = Vec<(DVec3, DVec3)>;

/// Per curve, the (width px, colour, segments) it draws this frame: the curve itself when it
/// is a line (dashed in pixels), and its control polygon with a cross of 8 px at each point
/// when shown. Pure: what the tests check the tolerance and dashes on.
pub fn segments(curves: &[Curve], camera: &Camera, width: u32, height: u32) -> Vec<Vec<(f64, [f32; 3], Segments)>> {
    let map = camera.pixel_map(width, height);
    let pixels = |a: DVec3, b: DVec3| map(a).distance(map(b));
    let mut out = Vec::new();
    for c in curves {
        let mut list = Vec::new();
        if c.style == CurveStyle::Line {
            let poly = c.polyline(&map);
            let pieces = match c.dash {
                Some([on, off]) => dashes(&poly, on, off, &pixels),
                None => vec![poly],
            };
            let segs = pieces.iter().flat_map(|p| p.windows(2).map(|w| (w[0].0, w[1].0))).collect();
            list.push((c.width, c.color, segs));
        }
        if let Some((points, color)) = &c.control {
            let mut segs: Segments = points.windows(2).map(|w| (w[0], w[1])).collect();
            let (right, up) = (camera.rotation.row(0), camera.rotation.row(1));
            for p in points {
                // 4 px either way: world units per pixel from the map, near the point.
                let d = (p - camera.eye).length().max(1e-12) * 1e-3;
                let per_px = d / pixels(*p, *p + right * d).max(1e-12);
                let r = 4.0 * per_px;
                segs.push((*p - right * r, *p + right * r));
                segs.push((*p - up * r, *p + up * r));
            }
            list.push((1.0, *color, segs));
        }
        out.push(list);
    }
    out
}

/// The line pass, where the scene draws lines.
pub(crate) fn make(b: &mut Build<'_>, _i: &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>> {
    Ok(super::boxed(LinePass::new(b)?))
}

/// The lines, into the target, from the frame slot's own vertex buffer (each slot's is a
/// version of one graph resource, set as `prepare` makes it).
impl FramePass<Raster> for LinePass {
    fn draws(&self, kind: PassKind) -> bool {
        kind == PassKind::Lines
    }

    fn connect(&self, s: &Bindings<'_>) -> Result<()> {
        self.write_sets(&s.gpu.frame)
    }

    fn import(&mut self, d: &mut Declare<'_>) {
        let slots = d.shared.slots;
        self.graph_vertices = Some(d.import_host_buffer("line vertices", &vec![vk::Buffer::null(); slots]));
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        let v = self.graph_vertices;
        d.draw_in_target(0, kind.name(), |u| {
            if let Some(v) = v {
                u.buffer(v, BufferAccess::Vertex);
            }
        });
        Ok(())
    }

    fn record(&mut self, _step: u32, r: &Rec<'_>, _f: &mut RasterFrame<'_>) -> Result<Split> {
        LinePass::record(self, r.dev, r.cmd, r.slot);
        Ok(Split::Done)
    }
}

impl LinePass {
    /// The vertices' handle in the frame graph, once declared.
    pub(crate) fn graph_vertices(&self) -> Option<BufferHandle> {
        self.graph_vertices
    }
}

//! The rasterizer's frame as a frame graph: the plan's passes, each declaring the buffers
//! and images it reads and writes, so that `graph.rs` derives every barrier between them:
//! the frame data's copies after last frame's reads, the particle state between the
//! simulation, the sort and the draws, the shadow map between its layers and the forward
//! pass, the target's attachments, the supersampling blits and the copy out. Radiosity's
//! display draws through the same graph (no frame data, one slot).

use ash::vk;

use super::frame_slot::FrameSlot;
use super::graph::{BufferHandle, Graph, GraphBuilder, ImageHandle, PassBuilder, Step};
use super::passes::exposure::{ExposurePass, ExposureStep};
use super::passes::lines::LinePass;
use super::passes::particles::ParticleSystems;
use super::passes::shadow::ShadowPass;
use super::plan::{FramePlan, PassKind, Scope};
use super::Target;
use crate::error::Result;
use crate::gpu::barrier::{BufferAccess, ImageAccess, Shaders};
use crate::gpu::Context;

/// One node of the rasterizer's graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Node {
    /// The frame slot's host copies into the buffers the passes bind.
    Copies,
    /// A pass of the plan.
    Pass(PassKind),
    /// Supersampling level `n`: a blit from the level before.
    Blit(usize),
    /// The final image into the slot's readback.
    CopyOut,
    /// Auto exposure, over the readback.
    Exposure(ExposureStep),
}

/// Records the steps every rasterized graph shares: the target's rendering scope (cleared
/// to `clear` and `depth_clear`), the supersampling blits, the copy out into frame slot
/// `slot`'s readback and the auto exposure. Returns the node the caller records itself (a
/// pass, the copies).
pub(crate) fn record_shared(
    step: Step<'_, Node>,
    (target, exposure): (&Target, Option<&ExposurePass>),
    dev: &ash::Device,
    cmd: vk::CommandBuffer,
    (clear, depth_clear): ([f32; 4], f32),
    slot: usize,
) -> Result<Option<Node>> {
    match step {
        Step::BeginTarget => target.begin_rendering(dev, cmd, clear, depth_clear),
        Step::EndTarget => target.end_rendering(dev, cmd),
        Step::Pass(Node::Blit(level)) => target.record_blit(dev, cmd, *level),
        Step::Pass(Node::CopyOut) => target.record_copy_out(dev, cmd, slot),
        Step::Pass(Node::Exposure(s)) => {
            let missing = || crate::error::Error::invalid("auto exposure", "the plan names it but it was not built");
            exposure.ok_or_else(missing)?.record(dev, cmd, *s, slot)?
        }
        Step::Pass(node) => return Ok(Some(*node)),
    }
    Ok(None)
}

/// What the graph is built over.
pub(crate) struct Parts<'a> {
    pub ctx: &'a Context,
    pub plan: &'a FramePlan,
    pub target: &'a Target,
    pub slots: &'a [FrameSlot],
    pub shadows: Option<&'a ShadowPass>,
    pub particles: Option<&'a ParticleSystems>,
    pub lines: Option<&'a LinePass>,
}

/// The rasterizer's graph, and the handle of the line vertices (their buffers are made
/// as the lines need them, frame by frame).
pub(crate) struct RasterGraph {
    pub graph: Graph<Node>,
    pub line_vertices: Option<BufferHandle>,
    /// Only when the plan has `PassKind::AutoExposure`.
    pub exposure: Option<ExposurePass>,
}

pub(crate) fn build(p: Parts<'_>) -> Result<RasterGraph> {
    let mut g = GraphBuilder::new();
    // Frame data: host copies per slot, each into the one buffer the passes bind.
    let first = p.slots.first().map(|s| s.staging().collect::<Vec<_>>()).unwrap_or_default();
    let mut staged = Vec::new();
    let mut bound = Vec::new();
    for (k, (name, _, target)) in first.iter().enumerate() {
        let versions: Vec<vk::Buffer> = p.slots.iter().filter_map(|s| s.staging().nth(k).map(|(_, host, _)| host)).collect();
        staged.push(g.import_host_buffer(&format!("{name} (host copy)"), &versions));
        bound.push(g.import_buffer(name, *target));
    }
    g.pass(Node::Copies, "frame data copies", |u| {
        staged.iter().for_each(|h| {
            u.buffer(*h, BufferAccess::TransferSrc);
        });
        bound.iter().for_each(|h| {
            u.buffer(*h, BufferAccess::TransferDst);
        });
    });
    // Every draw may read any of the frame data, from any graphics stage.
    let reads_frame_data = |u: &mut PassBuilder<'_>| {
        for h in &bound {
            u.buffer(*h, BufferAccess::Vertex)
                .buffer(*h, BufferAccess::Uniform(Shaders::Graphics))
                .buffer(*h, BufferAccess::StorageRead(Shaders::Graphics));
        }
    };
    let particles: Vec<(BufferHandle, bool)> = p
        .particles
        .map(|ps| ps.graph_buffers().into_iter().map(|(name, raw, order)| (g.import_buffer(&name, raw), order)).collect())
        .unwrap_or_default();
    let shadow_map = p.shadows.map(|s| g.import_image("shadow map", s.map.raw, s.map.full_range()));
    let (color, resolve, depth, levels) = p.target.graph_images();
    let color_h = g.import_image("target colour", color.raw, color.full_range());
    let resolve_h = resolve.map(|r| g.import_image("target resolve", r.raw, r.full_range()));
    let depth_h = depth.map(|d| g.import_image("target depth", d.raw, d.full_range()));
    let level_h: Vec<ImageHandle> =
        levels.iter().map(|l| g.import_image(&format!("target {}x{}", l.desc.width, l.desc.height), l.raw, l.full_range())).collect();
    let slots = p.slots.len().max(1);
    let readbacks: Vec<vk::Buffer> = (0..slots).map(|s| p.target.readback(s).buffer_raw()).collect();
    let readback = g.import_buffer_per_slot("target readback", &readbacks);
    g.output(readback);
    let line_vertices = p.lines.map(|_| g.import_host_buffer("line vertices", &vec![vk::Buffer::null(); slots]));
    let mut exposure = None;

    let mut first_in_target = true;
    for &kind in &p.plan.passes {
        let name = kind.name();
        match kind {
            PassKind::ParticleSimulation => g.pass(Node::Pass(kind), name, |u| {
                // Kept: the simulation's steps must run even in a frame that draws nothing.
                u.side_effect();
                // The first frame clears the states (a transfer), then each step reads and
                // writes them: one split pass, its steps' barriers derived.
                u.split();
                for (h, order) in &particles {
                    if !order {
                        u.buffer(*h, BufferAccess::TransferDst).buffer(*h, BufferAccess::Storage(Shaders::Compute));
                    }
                }
            }),
            PassKind::ParticleSort => g.pass(Node::Pass(kind), name, |u| {
                // The keys, then each bitonic stage: one dispatch a recording.
                u.split();
                for (h, order) in &particles {
                    let access = if *order { BufferAccess::Storage(Shaders::Compute) } else { BufferAccess::StorageRead(Shaders::Compute) };
                    u.buffer(*h, access);
                }
            }),
            PassKind::ShadowMap(layer) => g.pass(Node::Pass(kind), name, |u| {
                reads_frame_data(u);
                if let Some(m) = shadow_map {
                    // Layer 0 starts the map afresh: each layer clears itself.
                    if layer == 0 {
                        u.image_discarding(m, ImageAccess::Depth);
                    } else {
                        u.image(m, ImageAccess::Depth);
                    }
                }
            }),
            PassKind::Resolve(_) => g.pass(Node::Pass(kind), name, |u| {
                // Ending the rendering scope averages the samples into the resolve image.
                u.in_target().image(color_h, ImageAccess::Color);
                if let Some(r) = resolve_h {
                    u.image_discarding(r, ImageAccess::Color);
                }
            }),
            PassKind::Downsample(_) => {
                for (k, &level) in level_h.iter().enumerate() {
                    let src = if k == 0 { resolve_h.unwrap_or(color_h) } else { level_h[k - 1] };
                    let (w, h) = (levels[k].desc.width, levels[k].desc.height);
                    g.pass(Node::Blit(k), format!("supersampling blit to {w}x{h}"), |u| {
                        u.image(src, ImageAccess::TransferSrc).image_discarding(level, ImageAccess::TransferDst);
                    });
                }
            }
            PassKind::Readback => g.pass(Node::CopyOut, name, |u| {
                u.image(level_h.last().copied().or(resolve_h).unwrap_or(color_h), ImageAccess::TransferSrc)
                    .buffer(readback, BufferAccess::TransferDst);
            }),
            PassKind::AutoExposure => {
                let (w, h) = (p.plan.target.width as u64, p.plan.target.height as u64);
                let e = exposure.insert(ExposurePass::new(p.ctx, w * h, slots)?);
                e.declare(&mut g, readback, Node::Exposure);
            }
            // After the fence, on the CPU.
            PassKind::Encode(_) => {}
            // Not drawn on the GPU in a frame: the tracer has its own loop, the solve runs once.
            PassKind::RayTrace(..) | PassKind::RadiositySolve => {}
            _ if kind.scope() == Scope::Target => g.pass(Node::Pass(kind), name, |u| {
                u.in_target();
                reads_frame_data(u);
                // The scope clears colour and depth when it begins: its first pass starts
                // them afresh, the others draw over what it drew.
                let first = std::mem::take(&mut first_in_target);
                for (h, access) in [(Some(color_h), ImageAccess::Color), (depth_h, ImageAccess::Depth)] {
                    match (h, first) {
                        (Some(h), true) => u.image_discarding(h, access),
                        (Some(h), false) => u.image(h, access),
                        (None, _) => u,
                    };
                }
                match kind {
                    PassKind::Opaque | PassKind::Transparent => {
                        if let Some(m) = shadow_map {
                            u.image(m, ImageAccess::Sampled(Shaders::Fragment));
                        }
                    }
                    PassKind::ParticlesAlpha | PassKind::ParticlesAdditive => {
                        for (h, _) in &particles {
                            u.buffer(*h, BufferAccess::StorageRead(Shaders::Vertex));
                        }
                    }
                    PassKind::Lines => {
                        if let Some(v) = line_vertices {
                            u.buffer(v, BufferAccess::Vertex);
                        }
                    }
                    _ => {}
                }
            }),
            _ => {}
        }
    }
    let mut graph = g.compile()?;
    graph.allocate(p.ctx.device())?;
    if let Some(e) = &mut exposure {
        let pixels: Vec<&crate::gpu::Buffer> = (0..slots).map(|s| p.target.readback(s).buffer()).collect();
        e.bind(&graph, &pixels)?;
    }
    Ok(RasterGraph { graph, line_vertices, exposure })
}

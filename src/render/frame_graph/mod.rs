//! The frame as one graph, whichever integrator draws it. Each pass is an object
//! (`FramePass`) that draws one or more of the plan's `PassKind`s: it declares its nodes
//! from the frame's shared resources (`Declare`), binds what the graph made for it, records
//! its steps, and says what it built. `FrameGraph::build` walks the plan's kinds in order,
//! asking the pass that draws each to declare it; the target's own steps (its rendering
//! scope, the MSAA resolve that ends it, the supersampling blits, the copy out) and the
//! copies of the frame data are the graph's built-in nodes; the passes every integrator
//! shares (auto exposure) are made here from the plan (`passes::shared_pass`).
//!
//! A new pass is its module implementing `FramePass`, its shader, and the line that adds its
//! kind to the plan (and, where every integrator runs it, its line in `shared_pass`).
//!
//! A pass's node in the graph is its place in the frame's pass list and a step of its own
//! (a pass may have several nodes: the particles' simulation, sort and draws; auto
//! exposure's clear, histogram and reduction). What a recording lends every pass (the draw
//! lists, the tracer's tiles) is the integrator's `FrameKind::Frame`.

mod walk;

use std::any::Any;

use ash::vk;

use super::graph::{BufferHandle, Graph, GraphBuilder, ImageHandle, PassBuilder, Split};
use super::plan::{PassKind, Post};
use super::stats::RenderStats;
use crate::error::Result;
use crate::gpu::barrier::{BufferAccess, ImageAccess, Shaders};
use crate::gpu::Buffer;

pub(crate) use walk::{Around, FrameGraph, Over};

/// An integrator's kind of frame: what its recordings lend the passes.
pub(crate) trait FrameKind: 'static {
    type Frame<'a>;
    /// What the passes bind their descriptor sets to once all are made (`connect`).
    type Bindings<'a>;
}

/// A node of a frame graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum NodeId {
    /// The frame slot's host copies into the buffers the passes bind.
    Copies,
    /// The end of the target's rendering scope: MSAA samples averaged into the resolve image.
    Resolve,
    /// Supersampling level `n`: a blit from the level before.
    Blit(usize),
    /// The target's final image into the slot's readback.
    CopyOut,
    /// Step `step` of pass `pass` (its place in the frame's pass list).
    Pass { pass: usize, step: u32 },
}

/// The frame's resources that more than one pass uses, as graph handles.
#[derive(Debug, Default)]
pub(crate) struct Shared {
    /// Frame slots.
    pub slots: usize,
    /// Every buffer of the frame data (frame uniforms, instances, lights...), as bound.
    pub frame_data: Vec<BufferHandle>,
    pub color: Option<ImageHandle>,
    pub depth: Option<ImageHandle>,
    /// The frame's float pixels, linear RGBA (a target's readback, a traced frame's output):
    /// what the passes after the picture read.
    pub pixels: Option<BufferHandle>,
    /// Published by the shadow pass, sampled by the passes that shade.
    pub shadow_map: Option<ImageHandle>,
    /// A pass has drawn into the target: the next draws over it (the first starts the
    /// attachments afresh).
    target_drawn: bool,
}

impl Shared {
    fn reads_frame_data(&self, u: &mut PassBuilder<'_>) {
        for h in &self.frame_data {
            u.buffer(*h, BufferAccess::Vertex)
                .buffer(*h, BufferAccess::Uniform(Shaders::Graphics))
                .buffer(*h, BufferAccess::StorageRead(Shaders::Graphics));
        }
    }
}

/// What a pass declares its nodes with.
pub(crate) struct Declare<'a> {
    g: &'a mut GraphBuilder<NodeId>,
    pub shared: &'a mut Shared,
    pass: usize,
}

impl Declare<'_> {
    pub fn import_image(&mut self, name: &str, image: vk::Image, range: vk::ImageSubresourceRange) -> ImageHandle {
        self.g.import_image(name, image, range)
    }

    pub fn import_buffer(&mut self, name: &str, buffer: vk::Buffer) -> BufferHandle {
        self.g.import_buffer(name, buffer)
    }

    /// A buffer the host writes every frame, a version per frame slot.
    pub fn import_host_buffer(&mut self, name: &str, versions: &[vk::Buffer]) -> BufferHandle {
        self.g.import_host_buffer(name, versions)
    }

    pub fn import_buffer_per_slot(&mut self, name: &str, versions: &[vk::Buffer]) -> BufferHandle {
        self.g.import_buffer_per_slot(name, versions)
    }

    /// A buffer the graph makes (`Graph::transient` once it is made).
    pub fn transient_buffer(&mut self, name: &str, size: u64, usage: vk::BufferUsageFlags) -> BufferHandle {
        self.g.transient_buffer(name, size, usage)
    }

    /// The host reads `h` after the frame: the passes that write it are kept.
    pub fn output(&mut self, h: BufferHandle) {
        self.g.output(h);
    }

    /// Node `step` of this pass.
    pub fn node(&mut self, step: u32, name: impl Into<String>, uses: impl FnOnce(&mut PassBuilder<'_>)) {
        self.g.pass(NodeId::Pass { pass: self.pass, step }, name, uses);
    }

    /// Node `step`, drawing: it may read any of the frame data from any graphics stage.
    pub fn draw(&mut self, step: u32, name: impl Into<String>, uses: impl FnOnce(&mut PassBuilder<'_>)) {
        let s = &*self.shared;
        self.g.pass(NodeId::Pass { pass: self.pass, step }, name, |u| {
            s.reads_frame_data(u);
            uses(u);
        });
    }

    /// Node `step`, drawing into the target: `draw`, into colour and depth. The scope
    /// clears both when it begins: its first pass starts them afresh, the others draw over
    /// what it drew.
    pub fn draw_in_target(&mut self, step: u32, name: impl Into<String>, uses: impl FnOnce(&mut PassBuilder<'_>)) {
        let first = !std::mem::replace(&mut self.shared.target_drawn, true);
        let s = &*self.shared;
        self.g.pass(NodeId::Pass { pass: self.pass, step }, name, |u| {
            u.in_target();
            s.reads_frame_data(u);
            for (h, access) in [(s.color, ImageAccess::Color), (s.depth, ImageAccess::Depth)] {
                match (h, first) {
                    (Some(h), true) => u.image_discarding(h, access),
                    (Some(h), false) => u.image(h, access),
                    (None, _) => u,
                };
            }
            uses(u);
        });
    }
}

/// Where a pass records a step.
pub(crate) struct Rec<'a> {
    pub dev: &'a ash::Device,
    pub cmd: vk::CommandBuffer,
    /// The frame slot recorded.
    pub slot: usize,
}

/// What a pass binds once the graph made its transients.
pub(crate) struct Bound<'a> {
    pub graph: &'a Graph<NodeId>,
    /// The frame's float pixels per slot (`Shared::pixels`).
    pub pixels: &'a [&'a Buffer],
}

/// Lets the frame's owner reach one of its passes by type.
pub(crate) trait AsAny {
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

/// The error for a step that pass `pass` never declared.
pub(crate) fn unknown_step(pass: &str, step: u32) -> crate::error::Error {
    crate::error::Error::invalid(format!("frame graph pass {pass}"), format!("has no step {step}"))
}

/// The pass of type `T` among `passes`.
pub(crate) fn find<T: 'static, K: FrameKind>(passes: &[Box<dyn FramePass<K>>]) -> Option<&T> {
    passes.iter().find_map(|p| (**p).as_any().downcast_ref::<T>())
}

/// One pass of a frame, for integrators of kind `K`.
pub(crate) trait FramePass<K: FrameKind>: AsAny + Send {
    /// Whether this pass draws `kind` of the plan.
    fn draws(&self, kind: PassKind) -> bool;

    /// Writes the descriptor sets over the scene's resources and the other passes' (the
    /// integrator calls it once all its passes are made: the rasterizer's shading passes
    /// sample the shadow pass's map).
    fn connect(&self, _bindings: &K::Bindings<'_>) -> Result<()> {
        Ok(())
    }

    /// Imports the resources the pass owns into the graph, publishing in `Declare::shared`
    /// those others use: for the integrator's own passes before any pass declares its
    /// nodes, for a shared pass just before it declares its own. A rebuilt graph imports
    /// again, in the same order, so the handles a pass keeps come out the same.
    fn import(&mut self, _d: &mut Declare<'_>) {}

    /// Declares the nodes that draw `kind`.
    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()>;

    /// Writes descriptor sets over what the graph made (its transients).
    fn bind(&mut self, _b: &Bound<'_>) -> Result<()> {
        Ok(())
    }

    /// Records step `step` (say what next: a step declared `split` may go again).
    fn record(&mut self, step: u32, r: &Rec<'_>, frame: &mut K::Frame<'_>) -> Result<Split>;

    /// Adds what the pass built to `stats` (pipelines, resources), once its graph is made
    /// (the rasterizer's passes add theirs as they are made, through `Build::stats`).
    fn report(&self, _graph: &Graph<NodeId>, _stats: &mut RenderStats) {}

    /// The host's post-processing of frame slot `slot`'s pixels once its fence signalled,
    /// given what the passes before this one made of it (auto exposure scales the exposure).
    fn post(&self, _slot: usize, post: Post, _stats: &mut RenderStats) -> Result<Post> {
        Ok(post)
    }
}

#[cfg(test)]
mod tests;

//! The frame graph: each pass declares the images and buffers it uses and how
//! (`ImageAccess`, `BufferAccess`); the graph orders the passes, leaves out those whose
//! results nothing reads, and derives every barrier between them from those declarations
//! (`gpu/barrier.rs` says what each access means). A resource the host writes for a frame
//! is versioned per frame slot, and the graph refuses to record a slot it has no version
//! for. Resources keep their state from one recording to the next, so last frame's reads
//! are waited for before this frame writes.
//!
//! Passes that draw into the target form one rendering scope: their barriers are recorded
//! before it begins (none may go inside dynamic rendering), and no barrier separates two of
//! them on the attachments they share (rasterization order keeps their draws in order).
//!
//! The graph holds no pass objects: a pass carries a payload `P` (for a frame,
//! `frame_graph::NodeId`), and `record` calls back with each payload in order, into one
//! command buffer.
//! `run` records and submits itself, and lets a compute pass declared `split` ask to be
//! recorded again, in the same submission (a chain of dispatches, the barriers between them
//! derived as any other) or in the next one (the host looks at what it wrote first): the ray
//! tracer's tiles and the batches its loop budget allows.
//!
//! A transient buffer or image is the graph's own (`GraphBuilder::transient_buffer`,
//! `transient_image`): made by `Graph::allocate` for the passes that use it, its contents
//! living from the first pass, which must write it (an image: overwrite it whole), to the
//! last. Transients never alive at the same time share bytes of a block of memory (one for
//! buffers; for images one, or more where one allocation's limit or their memory types
//! ask; `alias.rs` places them), and the first pass of each waits for the last uses of
//! those it shares with, as for any other dependency.

mod alias;
mod build;
mod record;
mod transient;

use std::fmt::Write as _;
use std::sync::Arc;

use ash::vk;

use crate::gpu::aliased::{AliasedBuffers, AliasedImages};
use crate::gpu::{barrier, Buffer, Image, ImageDesc};
pub use build::{GraphBuilder, PassBuilder};

/// An image the graph knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImageHandle(usize);

/// A buffer the graph knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BufferHandle(usize);

#[derive(Debug, Clone, Copy)]
enum Raw {
    Image { image: vk::Image, range: vk::ImageSubresourceRange },
    Buffer(vk::Buffer),
}

#[derive(Debug, Clone)]
struct Resource {
    name: String,
    /// One version, or one per frame slot.
    versions: Vec<Raw>,
    /// Read outside the graph after the frame (a readback): passes that write it are kept.
    output: bool,
    /// Written by the host each frame: must have a version per frame slot.
    host_written: bool,
    /// Made by the graph.
    transient: Option<Transient>,
}

/// What the graph makes for a transient.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Transient {
    Buffer { size: u64, usage: vk::BufferUsageFlags },
    Image(ImageDesc),
}

/// One use of a resource by a pass.
#[derive(Debug, Clone, PartialEq)]
struct Use {
    resource: usize,
    stage: vk::PipelineStageFlags2,
    access: vk::AccessFlags2,
    /// UNDEFINED for buffers.
    layout: vk::ImageLayout,
    /// The pass overwrites every texel (a cleared attachment): earlier contents may go.
    discard: bool,
    /// Declared in two image layouts (refused: an image has one layout within a pass).
    two_layouts: bool,
    /// How, in the graph's words (`--stats`).
    what: String,
}

impl Use {
    fn writes(&self) -> bool {
        !barrier::writes_of(self.access).is_empty()
    }
}

#[derive(Debug, Clone)]
struct Node<P> {
    payload: P,
    name: String,
    uses: Vec<Use>,
    in_target: bool,
    /// Kept whatever reads its results (work the host waits for, such as a simulation).
    side_effect: bool,
    /// May ask to be recorded again (`Split`).
    split: bool,
}

/// What a pass recorded by `Graph::run` asks for next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// It is finished: the next pass follows.
    Done,
    /// Record it again in this submission, after the barriers its own uses need.
    Again,
    /// Submit what is recorded and wait, outputs visible to the host, then record it again.
    Submit,
}

/// Stages, and the accesses within them.
type StageMask = (vk::PipelineStageFlags2, vk::AccessFlags2);

/// A resource version's state between its uses.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct State {
    layout: vk::ImageLayout,
    /// The last write (stage, written accesses), or a layout transition (stage, none).
    write: Option<StageMask>,
    /// Stages and accesses the last write has been made visible to.
    visible: StageMask,
    /// Stages that read it since the last write.
    reads: vk::PipelineStageFlags2,
    /// Used last inside the target's rendering scope number `n` (of this recording).
    scope: Option<u64>,
}

/// One derived dependency, before it becomes a Vulkan barrier.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Dependency {
    resource: usize,
    src: StageMask,
    dst: StageMask,
    layouts: (vk::ImageLayout, vk::ImageLayout),
    /// A transient taking over bytes that other transients used: a barrier on all memory
    /// (the accesses waited for went through the others; an image also gets its own, for
    /// its layout).
    memory: bool,
}

/// Where `Graph::allocate` put a transient.
#[derive(Debug, Clone, Copy)]
struct Placed {
    /// Its buffer or image in its kind's list.
    index: usize,
    /// Its block of memory (images may need several).
    block: usize,
    offset: u64,
    bytes: u64,
}

/// Transient images held apart from their graph (`Graph::hold_images`), in the order asked.
pub struct HeldImages {
    images: Arc<AliasedImages>,
    at: Vec<usize>,
}

impl HeldImages {
    pub fn all(&self) -> Vec<&Image> {
        self.at.iter().map(|&k| &self.images.images()[k]).collect()
    }
}

/// What comes next while a graph records.
pub enum Step<'a, P> {
    BeginTarget,
    Pass(&'a P),
    EndTarget,
}

/// A compiled graph: the passes to record, in order, and each resource's state.
pub struct Graph<P> {
    resources: Vec<Resource>,
    nodes: Vec<Node<P>>,
    order: Vec<usize>,
    culled: Vec<String>,
    states: Vec<Vec<State>>,
    /// Rendering scopes recorded so far (each gets its own number).
    scopes: u64,
    barriers_last: usize,
    transients: Transients,
}

/// The transients `Graph::allocate` made, and where they lie: buffers in one block, images
/// in others. Shared with a graph rebuilt over the same layout.
#[derive(Default, Clone)]
struct Transients {
    memory: Option<Arc<AliasedBuffers>>,
    images: Option<Arc<AliasedImages>>,
    /// What they were laid out for.
    key: transient::LayoutKey,
    /// Per resource: its buffer in `memory` or its image in `images`, its offset in that
    /// block, and its bytes.
    placed: Vec<Option<Placed>>,
    /// Per resource: the other transients whose bytes overlap its own.
    shares: Vec<Vec<usize>>,
}

impl<P> Graph<P> {
    /// The payloads of the passes recorded, in order.
    pub fn passes(&self) -> impl Iterator<Item = &P> {
        self.order.iter().map(|&i| &self.nodes[i].payload)
    }

    /// Barriers the last recording derived.
    pub fn barriers_last(&self) -> usize {
        self.barriers_last
    }

    /// The buffer the graph made for transient `h` (after `allocate`), for descriptor sets.
    pub fn transient(&self, h: BufferHandle) -> Option<&Buffer> {
        let p = self.transients.placed.get(h.0).copied().flatten()?;
        let is_buffer = matches!(self.resources[h.0].transient, Some(Transient::Buffer { .. }));
        self.transients.memory.as_ref().filter(|_| is_buffer).map(|m| &m.buffers()[p.index])
    }

    /// The image the graph made for transient `h` (after `allocate`).
    pub fn transient_image(&self, h: ImageHandle) -> Option<&Image> {
        let p = self.transients.placed.get(h.0).copied().flatten()?;
        let is_image = matches!(self.resources[h.0].transient, Some(Transient::Image(_)));
        self.transients.images.as_ref().filter(|_| is_image).map(|m| &m.images()[p.index])
    }

    /// Each transient made (after `allocate`), by name, with the bytes it needs: those that
    /// share bytes (`describe` says which) each count theirs.
    pub fn transients(&self) -> Vec<(&str, u64)> {
        let placed = self.transients.placed.iter().enumerate();
        placed.filter_map(|(r, p)| Some((self.resources[r].name.as_str(), p.as_ref()?.bytes))).collect()
    }

    /// Transient images `hs` (after `allocate`), held apart from the graph: a recording
    /// uses them while the graph records. None where one is not a transient image made.
    pub fn hold_images(&self, hs: &[ImageHandle]) -> Option<HeldImages> {
        let images = self.transients.images.clone()?;
        let at = (hs.iter())
            .map(|h| {
                let is_image = matches!(self.resources.get(h.0)?.transient, Some(Transient::Image(_)));
                self.transients.placed.get(h.0).copied().flatten().filter(|_| is_image).map(|p| p.index)
            })
            .collect::<Option<Vec<usize>>>()?;
        Some(HeldImages { images, at })
    }

    /// (bytes the transients need one by one, bytes of the blocks that hold them).
    pub fn transient_memory(&self) -> (u64, u64) {
        let sum = self.transients.placed.iter().flatten().map(|p| p.bytes).sum();
        let t = &self.transients;
        (sum, t.memory.as_ref().map_or(0, |m| m.memory_size()) + t.images.as_ref().map_or(0, |m| m.memory_size()))
    }

    /// The graph as `--stats` prints it: each pass with what it uses and how, the passes
    /// left out, and the resources.
    pub fn describe(&self) -> Vec<String> {
        let mut out = Vec::new();
        for &i in &self.order {
            let n = &self.nodes[i];
            let mut line = n.name.clone();
            if n.in_target {
                line.push_str(" [target]");
            }
            if n.split {
                line.push_str(" [split]");
            }
            let uses: Vec<String> = n.uses.iter().map(|u| format!("{} {}", u.what, self.resources[u.resource].name)).collect();
            if !uses.is_empty() {
                let _ = write!(line, ": {}", uses.join(", "));
            }
            out.push(line);
        }
        for c in &self.culled {
            out.push(format!("(left out, nothing reads its results) {c}"));
        }
        for (r, p) in self.transients.placed.iter().enumerate() {
            if let Some(Placed { offset, bytes, block, .. }) = p {
                let shared: Vec<&str> = self.transients.shares[r].iter().map(|&o| self.resources[o].name.as_str()).collect();
                let with = if shared.is_empty() { String::new() } else { format!(", sharing bytes with {}", shared.join(", ")) };
                let block = match (self.resources[r].transient, self.transients.images.as_ref().map_or(1, |i| i.blocks())) {
                    (Some(Transient::Image(_)), 0 | 1) => " of the images' block".to_string(),
                    (Some(Transient::Image(_)), _) => format!(" of the images' block {block}"),
                    _ => String::new(),
                };
                out.push(format!("(transient) {}: {bytes} bytes at {offset}{block}{with}", self.resources[r].name));
            }
        }
        let (sum, block) = self.transient_memory();
        if sum > 0 {
            out.push(format!(
                "(transient memory) {block} bytes for {sum} bytes of transients, {} saved by aliasing",
                sum.saturating_sub(block)
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests;

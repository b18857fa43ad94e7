//! Building a frame's graph from the plan and its passes, and recording it.

use ash::vk;

use super::{Bound, Declare, FrameKind, FramePass, NodeId, Rec, Shared};
use crate::error::{Error, Result};
use crate::gpu::barrier::{BufferAccess, ImageAccess};
use crate::gpu::{Buffer, Commands, Context, Image};
use crate::render::frame_slot::Copies;
use crate::render::graph::{BufferHandle, Graph, GraphBuilder, ImageHandle, Split, Step};
use crate::render::passes::shared_pass;
use crate::render::plan::{FramePlan, PassKind, Post};
use crate::render::stats::RenderStats;
use crate::render::target::{Attachments, Target};

/// What a frame's graph is built over.
pub(crate) struct Over<'a> {
    pub ctx: &'a Context,
    pub plan: &'a FramePlan,
    /// Frame slots (at least 1).
    pub slots: usize,
    /// The target the plan draws into, where it has one: its images (the graph's
    /// transients, `TargetDesc::images`) and its readbacks (the frame's pixels).
    pub target: Option<&'a Target>,
    /// (name, its host copy in each slot, the buffer it fills) for each piece of frame data.
    pub staged: Vec<(String, Vec<vk::Buffer>, vk::Buffer)>,
    /// The frame's float pixels per slot where no target holds them (a traced frame's).
    pub pixels: Vec<&'a Buffer>,
}

/// Around a recording: the target's scope and the frame data's copies.
pub(crate) struct Around<'a> {
    pub target: Option<&'a Target>,
    pub clear: [f32; 4],
    /// 0 for reverse-Z, 1 for conventional depth.
    pub depth_clear: f32,
    /// The slot's host copies, where the bound buffers do not hold this frame's data yet.
    pub copies: Option<Copies<'a>>,
}

/// A frame graph and the passes its nodes record. Field order is drop order: the graph's
/// transients before the passes whose sets name them.
pub(crate) struct FrameGraph<K: FrameKind> {
    pub graph: Graph<NodeId>,
    passes: Vec<Box<dyn FramePass<K>>>,
    /// The integrator's own passes; those after were made for this graph (`shared_pass`).
    own: usize,
    /// The target's images and readback in the graph, where the frame has a target.
    target: Option<TargetNodes>,
    /// Frame slots it was built for.
    slots: usize,
}

/// The target's images (transients, in the order of `TargetDesc::images`) and readback in
/// a graph.
struct TargetNodes {
    images: Vec<ImageHandle>,
    roles: Attachments<ImageHandle>,
    /// Each supersampling level's size.
    level_sizes: Vec<(u32, u32)>,
    readback: BufferHandle,
}

/// What `compose` made: the graph, the shared passes made for it, the target's nodes.
type Composed<K> = (Graph<NodeId>, Vec<Box<dyn FramePass<K>>>, Option<TargetNodes>);

impl<K: FrameKind> FrameGraph<K> {
    /// The graph of `over`'s plan, drawn by `passes` and the passes every integrator shares.
    pub fn build(over: &Over<'_>, mut passes: Vec<Box<dyn FramePass<K>>>) -> Result<FrameGraph<K>> {
        let (graph, made, target) = compose(over, &mut passes, None)?;
        let own = passes.len();
        passes.extend(made);
        Ok(FrameGraph { graph, passes, own, target, slots: over.slots.max(1) })
    }

    /// The graph again (for more frame slots), from the states the frames so far left, its
    /// transients (the target's images) the same memory where laid out the same; the
    /// shared passes made anew. Where that fails, the graph and passes stay as they were.
    pub fn rebuild(&mut self, over: &Over<'_>) -> Result<()> {
        let (mut graph, made, target) = match compose(over, &mut self.passes[..self.own], Some(&self.graph)) {
            Ok(c) => c,
            Err(e) => {
                // Own passes bound before the failure name the new graph's transients: bound
                // again to the graph kept.
                let pixels = pixels_of(over)?;
                let bound = Bound { graph: &self.graph, pixels: &pixels[..self.slots.min(pixels.len())] };
                self.passes[..self.own].iter_mut().try_for_each(|p| p.bind(&bound))?;
                return Err(e);
            }
        };
        graph.inherit(&self.graph);
        self.graph = graph;
        self.target = target;
        self.slots = over.slots.max(1);
        self.passes.truncate(self.own);
        self.passes.extend(made);
        Ok(())
    }

    /// The graph's description and transient memory, the transients it made (the target's
    /// images among them; each with the bytes it needs, the description says which share
    /// them), and what its passes built.
    pub fn report(&self, stats: &mut RenderStats) {
        self.describe_into(stats);
        stats.resources.extend(self.graph.transients().into_iter().map(|(name, bytes)| (name.to_string(), bytes)));
        self.passes.iter().for_each(|p| p.report(&self.graph, stats));
    }

    /// The graph's description and transient memory.
    pub fn describe_into(&self, stats: &mut RenderStats) {
        stats.graph = self.graph.describe();
        stats.transient_memory = self.graph.transient_memory();
    }

    /// The pass of type `T`, where the frame has one.
    pub fn get<T: 'static>(&self) -> Option<&T> {
        super::find(&self.passes)
    }

    /// The place of the pass of type `T` in the frame's list (its nodes' `NodeId::Pass`).
    pub fn index_of<T: 'static>(&self) -> Option<usize> {
        self.passes.iter().position(|p| (**p).as_any().is::<T>())
    }

    pub fn get_mut<T: 'static>(&mut self) -> Option<&mut T> {
        self.passes.iter_mut().find_map(|p| (**p).as_any_mut().downcast_mut::<T>())
    }

    /// The host's post-processing of slot `slot`'s pixels, through every pass's `post`.
    pub fn post(&self, slot: usize, post: Post, stats: &mut RenderStats) -> Result<Post> {
        self.passes.iter().try_fold(post, |post, p| p.post(slot, post, stats))
    }

    /// Records the frame for slot `slot` into `cmd`.
    pub fn record(&mut self, r: &Rec<'_>, frame: &mut K::Frame<'_>, around: &Around<'_>) -> Result<()> {
        let FrameGraph { graph, passes, target, .. } = self;
        let slot = r.slot;
        // The target's images, held apart from the graph while it records.
        let held = match (target.as_ref(), around.target) {
            (Some(nodes), Some(t)) => {
                let missing = || Error::invalid("frame graph", "the target's images were not made");
                Some((graph.hold_images(&nodes.images).ok_or_else(missing)?, t))
            }
            _ => None,
        };
        let attachments = held.as_ref().map(|(h, t)| Attachments::new(&t.desc, h.all())).transpose()?;
        let at = TargetSteps { attachments: attachments.as_ref(), around };
        graph.record(r.dev, r.cmd, slot, |step, dev, cmd| one_step(step, passes, &Rec { dev, cmd, slot }, frame, &at))
    }

    /// Records and submits the frame for slot `slot` (no target), leaving out the nodes
    /// `skip` names: submission by submission as split passes ask.
    pub fn run(&mut self, commands: &mut Commands, slot: usize, skip: impl Fn(&NodeId) -> bool, frame: &mut K::Frame<'_>) -> Result<()> {
        let FrameGraph { graph, passes, .. } = self;
        let around = Around { target: None, clear: [0.0; 4], depth_clear: 0.0, copies: None };
        let at = TargetSteps { attachments: None, around: &around };
        graph.run(commands, slot, skip, |step, dev, cmd| one_step(step, passes, &Rec { dev, cmd, slot }, frame, &at))
    }
}

/// What a recording records the target's own steps over: its images, and the scope's
/// clear values and the readbacks (`Around`).
struct TargetSteps<'a> {
    attachments: Option<&'a Attachments<&'a Image>>,
    around: &'a Around<'a>,
}

fn one_step<K: FrameKind>(
    step: Step<'_, NodeId>,
    passes: &mut [Box<dyn FramePass<K>>],
    r: &Rec<'_>,
    frame: &mut K::Frame<'_>,
    t: &TargetSteps<'_>,
) -> Result<Split> {
    let images = || t.attachments.ok_or_else(|| Error::invalid("frame graph", "a target step in a frame with no target"));
    let (dev, cmd) = (r.dev, r.cmd);
    match step {
        Step::BeginTarget => images()?.begin_rendering(dev, cmd, t.around.clear, t.around.depth_clear),
        Step::EndTarget => images()?.end_rendering(dev, cmd),
        Step::Pass(NodeId::Copies) => {
            if let Some(c) = &t.around.copies {
                c.record(dev, cmd);
            }
        }
        Step::Pass(NodeId::Resolve) => {}
        Step::Pass(NodeId::Blit(level)) => images()?.record_blit(dev, cmd, *level)?,
        Step::Pass(NodeId::CopyOut) => {
            let target = t.around.target.ok_or_else(|| Error::invalid("frame graph", "a copy out in a frame with no target"))?;
            target.readback_of(r.slot)?.record_image_copy(dev, cmd, images()?.last());
        }
        Step::Pass(NodeId::Pass { pass, step }) => {
            let missing = || Error::invalid(format!("frame graph pass {pass}"), "the graph names it but the frame has no such pass");
            return passes.get_mut(*pass).ok_or_else(missing)?.record(*step, r, frame);
        }
    }
    Ok(Split::Done)
}

/// Declares `over`'s frame: the frame data's copies, the target, then each of the plan's
/// kinds by the pass that draws it (one of the integrator's `own`, a target step, or a
/// shared pass made now, placed after them); compiled, its transients made (`old`'s where
/// laid out the same) and bound. Returns the graph, the shared passes made for it and the
/// target's nodes.
fn compose<K: FrameKind>(over: &Over<'_>, own: &mut [Box<dyn FramePass<K>>], old: Option<&Graph<NodeId>>) -> Result<Composed<K>> {
    let mut made: Vec<Box<dyn FramePass<K>>> = Vec::new();
    let mut g = GraphBuilder::new();
    let slots = over.slots.max(1);
    let mut shared = Shared { slots, ..Shared::default() };
    if !over.staged.is_empty() {
        let mut staged = Vec::new();
        for (name, versions, bound) in &over.staged {
            staged.push(g.import_host_buffer(&format!("{name} (host copy)"), versions));
            shared.frame_data.push(g.import_buffer(name, *bound));
        }
        let bound = shared.frame_data.clone();
        g.pass(NodeId::Copies, "frame data copies", |u| {
            staged.iter().for_each(|h| {
                u.buffer(*h, BufferAccess::TransferSrc);
            });
            bound.iter().for_each(|h| {
                u.buffer(*h, BufferAccess::TransferDst);
            });
        });
    }
    // The target's images are the graph's: those never alive at the same time (the
    // supersampling levels past the rendering scope, the scope's attachments) share bytes.
    let mut target = None;
    if let Some(t) = over.target {
        let specs = t.desc.images();
        let images: Vec<ImageHandle> = specs.iter().map(|(name, desc)| g.transient_image(name, *desc)).collect();
        let roles = Attachments::new(&t.desc, images.clone())?;
        let level_sizes = Attachments::new(&t.desc, specs.iter().map(|(_, d)| (d.width, d.height)).collect())?.levels;
        let readbacks = (0..slots).map(|s| Ok(t.readback_of(s)?.buffer_raw())).collect::<Result<Vec<vk::Buffer>>>()?;
        let readback = g.import_buffer_per_slot("target readback", &readbacks);
        g.output(readback);
        (shared.color, shared.depth, shared.pixels) = (Some(roles.color), roles.depth, Some(readback));
        target = Some(TargetNodes { images, roles, level_sizes, readback });
    }
    for (i, p) in own.iter_mut().enumerate() {
        p.import(&mut Declare { g: &mut g, shared: &mut shared, pass: i });
    }
    for &kind in &over.plan.passes {
        if let Some(i) = own.iter().position(|p| p.draws(kind)) {
            own[i].declare(kind, &mut Declare { g: &mut g, shared: &mut shared, pass: i })?;
            continue;
        }
        match (kind, &target) {
            (PassKind::Resolve(_), Some(t)) => g.pass(NodeId::Resolve, kind.name(), |u| {
                // Ending the rendering scope averages the samples into the resolve image.
                u.in_target().image(t.roles.color, ImageAccess::Color);
                if let Some(r) = t.roles.resolve {
                    u.image_discarding(r, ImageAccess::Color);
                }
            }),
            (PassKind::Downsample(_), Some(t)) => {
                for (k, (&level, &(w, h))) in t.roles.levels.iter().zip(&t.level_sizes).enumerate() {
                    g.pass(NodeId::Blit(k), format!("supersampling blit to {w}x{h}"), |u| {
                        u.image(t.roles.blit_source(k), ImageAccess::TransferSrc).image_discarding(level, ImageAccess::TransferDst);
                    });
                }
            }
            (PassKind::Readback, Some(t)) => g.pass(NodeId::CopyOut, kind.name(), |u| {
                u.image(t.roles.last(), ImageAccess::TransferSrc).buffer(t.readback, BufferAccess::TransferDst);
            }),
            // On the CPU: the encoding after the fence, the radiosity solve once.
            (PassKind::Encode(_) | PassKind::RadiositySolve, _) => {}
            _ => {
                let mut p = shared_pass::<K>(kind, over)?
                    .ok_or_else(|| Error::invalid(format!("pass {}", kind.name()), "the plan names it but nothing draws it"))?;
                let d = &mut Declare { g: &mut g, shared: &mut shared, pass: own.len() + made.len() };
                p.import(d);
                p.declare(kind, d)?;
                made.push(p);
            }
        }
    }
    let mut graph = g.compile()?;
    graph.allocate_reusing(over.ctx.device(), old)?;
    let readbacks = pixels_of(over)?;
    let bound = Bound { graph: &graph, pixels: &readbacks };
    own.iter_mut().chain(made.iter_mut()).try_for_each(|p| p.bind(&bound))?;
    Ok((graph, made, target))
}

/// The frame's float pixels per slot: the target's readbacks, or what `over` names.
fn pixels_of<'a>(over: &Over<'a>) -> Result<Vec<&'a Buffer>> {
    match over.target {
        Some(t) => (0..over.slots.max(1)).map(|s| Ok(t.readback_of(s)?.buffer())).collect(),
        None => Ok(over.pixels.clone()),
    }
}

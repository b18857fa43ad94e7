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
//! The graph holds no pass objects: a pass carries a payload `P` (for the rasterizer, its
//! `PassKind`), and `record` calls back with each payload in order, into one command buffer.
//! `run` records and submits itself, and lets a compute pass declared `split` ask to be
//! recorded again, in the same submission (a chain of dispatches, the barriers between them
//! derived as any other) or in the next one (the host looks at what it wrote first): the ray
//! tracer's tiles and the batches its loop budget allows.

use std::fmt::Write as _;

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu::barrier::{self, BufferAccess, ImageAccess, StageAccess};
use crate::gpu::Commands;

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

/// Declares one pass's uses.
pub struct PassBuilder<'a> {
    uses: &'a mut Vec<Use>,
    in_target: &'a mut bool,
    side_effect: &'a mut bool,
    split: &'a mut bool,
}

impl PassBuilder<'_> {
    fn add(&mut self, resource: usize, info: StageAccess, discard: bool, what: &'static str) -> &mut Self {
        // Two uses of one resource in a pass are one use of both.
        if let Some(u) = self.uses.iter_mut().find(|u| u.resource == resource) {
            u.stage |= info.stage;
            u.access |= info.access;
            u.discard &= discard;
            u.two_layouts |= u.layout != info.layout;
            if !u.what.split('+').any(|w| w == what) {
                u.what = format!("{}+{what}", u.what);
            }
            return self;
        }
        let u =
            Use { resource, stage: info.stage, access: info.access, layout: info.layout, discard, two_layouts: false, what: what.into() };
        self.uses.push(u);
        self
    }

    pub fn image(&mut self, h: ImageHandle, access: ImageAccess) -> &mut Self {
        self.add(h.0, access.info(), false, image_word(access))
    }

    /// An image whose earlier contents the pass does not need (it clears or overwrites it).
    pub fn image_discarding(&mut self, h: ImageHandle, access: ImageAccess) -> &mut Self {
        self.add(h.0, access.info(), true, image_word(access))
    }

    pub fn buffer(&mut self, h: BufferHandle, access: BufferAccess) -> &mut Self {
        self.add(h.0, access.info(), false, buffer_word(access))
    }

    /// The pass draws into the target (inside its rendering scope).
    pub fn in_target(&mut self) -> &mut Self {
        *self.in_target = true;
        self
    }

    /// Keep the pass even where nothing reads what it writes.
    pub fn side_effect(&mut self) -> &mut Self {
        *self.side_effect = true;
        self
    }

    /// The pass may be recorded several times, in one submission or several (`Split`); only
    /// outside the target.
    pub fn split(&mut self) -> &mut Self {
        *self.split = true;
        self
    }
}

fn image_word(a: ImageAccess) -> &'static str {
    match a {
        ImageAccess::Color => "color",
        ImageAccess::Depth => "depth",
        ImageAccess::TransferSrc => "transfer_src",
        ImageAccess::TransferDst => "transfer_dst",
        ImageAccess::Sampled(_) => "sampled",
        ImageAccess::Storage(_) => "storage",
    }
}

fn buffer_word(a: BufferAccess) -> &'static str {
    match a {
        BufferAccess::TransferSrc => "transfer_src",
        BufferAccess::TransferDst => "transfer_dst",
        BufferAccess::Uniform(_) => "uniform",
        BufferAccess::StorageRead(_) => "storage_read",
        BufferAccess::StorageWrite(_) => "storage_write",
        BufferAccess::Storage(_) => "storage",
        BufferAccess::Vertex => "vertex",
        BufferAccess::Index => "index",
        BufferAccess::HostRead => "host_read",
    }
}

/// Resources and passes, in the order the passes were declared.
pub struct GraphBuilder<P> {
    resources: Vec<Resource>,
    nodes: Vec<Node<P>>,
}

impl<P> Default for GraphBuilder<P> {
    fn default() -> Self {
        GraphBuilder { resources: Vec::new(), nodes: Vec::new() }
    }
}

impl<P: Clone> GraphBuilder<P> {
    pub fn new() -> Self {
        Self::default()
    }

    fn resource(&mut self, name: &str, versions: Vec<Raw>, host_written: bool) -> usize {
        self.resources.push(Resource { name: name.into(), versions, output: false, host_written });
        self.resources.len() - 1
    }

    /// An image made outside the graph (an attachment, a shadow map).
    pub fn import_image(&mut self, name: &str, image: vk::Image, range: vk::ImageSubresourceRange) -> ImageHandle {
        ImageHandle(self.resource(name, vec![Raw::Image { image, range }], false))
    }

    /// A buffer made outside the graph, the same in every frame slot.
    pub fn import_buffer(&mut self, name: &str, buffer: vk::Buffer) -> BufferHandle {
        BufferHandle(self.resource(name, vec![Raw::Buffer(buffer)], false))
    }

    /// A buffer the host writes each frame, one version per frame slot (`versions[slot]`).
    pub fn import_host_buffer(&mut self, name: &str, versions: &[vk::Buffer]) -> BufferHandle {
        BufferHandle(self.resource(name, versions.iter().map(|b| Raw::Buffer(*b)).collect(), true))
    }

    /// A buffer made outside the graph with one version per frame slot (written by the device).
    pub fn import_buffer_per_slot(&mut self, name: &str, versions: &[vk::Buffer]) -> BufferHandle {
        BufferHandle(self.resource(name, versions.iter().map(|b| Raw::Buffer(*b)).collect(), false))
    }

    /// The host reads `h` after the frame: what writes it is kept, and its last write is
    /// made visible to the host at the end of the frame.
    pub fn output(&mut self, h: BufferHandle) {
        self.resources[h.0].output = true;
    }

    /// Declares a pass; `uses` says what it reads and writes.
    pub fn pass(&mut self, payload: P, name: impl Into<String>, uses: impl FnOnce(&mut PassBuilder<'_>)) {
        let mut node = Node { payload, name: name.into(), uses: Vec::new(), in_target: false, side_effect: false, split: false };
        uses(&mut PassBuilder {
            uses: &mut node.uses,
            in_target: &mut node.in_target,
            side_effect: &mut node.side_effect,
            split: &mut node.split,
        });
        self.nodes.push(node);
    }

    /// Orders the passes and leaves out those whose results nothing reads.
    ///
    /// Order: a pass that reads a resource comes after the passes declared before it that
    /// write it; one that reads what only passes declared after it write comes after those;
    /// writes of one resource keep their declared order. Among passes free to go, the one
    /// declared first goes first, so a list already in order stays as it is.
    pub fn compile(self) -> Result<Graph<P>> {
        let GraphBuilder { resources, nodes } = self;
        if let Some(r) = resources.iter().find(|r| r.versions.is_empty()) {
            return Err(Error::invalid(format!("frame graph resource {}", r.name), "was imported with no buffer or image"));
        }
        for n in &nodes {
            if n.split && n.in_target {
                return Err(Error::invalid(
                    format!("frame graph pass {}", n.name),
                    "is split and in the target: no submission can end inside a rendering scope",
                ));
            }
            if let Some(u) = n.uses.iter().find(|u| u.two_layouts) {
                return Err(Error::invalid(
                    format!("frame graph pass {}", n.name),
                    format!("uses image {} in two layouts", resources[u.resource].name),
                ));
            }
        }
        let count = nodes.len();
        let mut after: Vec<Vec<usize>> = vec![Vec::new(); count];
        for (r, _) in resources.iter().enumerate() {
            let writers: Vec<usize> = (0..count).filter(|&i| nodes[i].uses.iter().any(|u| u.resource == r && u.writes())).collect();
            for (i, n) in nodes.iter().enumerate() {
                let Some(u) = n.uses.iter().find(|u| u.resource == r) else { continue };
                let before: Vec<usize> = writers.iter().copied().filter(|&w| w < i).collect();
                if u.writes() {
                    // Writes keep their order; a write waits for the reads declared before
                    // it of an earlier write (a read declared before every write reads
                    // what the writes make, so it goes after them instead).
                    after[i].extend(before);
                    let first_writer = writers.first().copied().unwrap_or(usize::MAX);
                    let readers =
                        (first_writer.saturating_add(1)..i).filter(|&j| nodes[j].uses.iter().any(|v| v.resource == r && !v.writes()));
                    after[i].extend(readers);
                } else if before.is_empty() {
                    after[i].extend(writers.iter().copied().filter(|&w| w > i));
                } else {
                    after[i].extend(before);
                }
            }
        }
        // Kahn's algorithm, the earliest declared ready pass first.
        let mut order = Vec::with_capacity(count);
        let mut placed = vec![false; count];
        while order.len() < count {
            let next = (0..count).find(|&i| !placed[i] && after[i].iter().all(|&d| placed[d]));
            let Some(i) = next else {
                let stuck: Vec<&str> = (0..count).filter(|&i| !placed[i]).map(|i| nodes[i].name.as_str()).collect();
                return Err(Error::invalid("frame graph", format!("passes wait on each other: {}", stuck.join(", "))));
            };
            placed[i] = true;
            order.push(i);
        }
        // Keep what an output, a side effect or a kept pass needs, walking back from the end.
        let mut needed: Vec<bool> = resources.iter().map(|r| r.output).collect();
        let mut kept = vec![false; count];
        for &i in order.iter().rev() {
            let n = &nodes[i];
            let useful = n.side_effect || n.uses.iter().any(|u| u.writes() && needed[u.resource]);
            if useful {
                kept[i] = true;
                for u in &n.uses {
                    // What it reads is needed from the passes before; what it overwrites
                    // whole is not.
                    needed[u.resource] = !u.writes() || !u.discard;
                }
            }
        }
        let culled = order.iter().filter(|&&i| !kept[i]).map(|&i| nodes[i].name.clone()).collect();
        let order: Vec<usize> = order.into_iter().filter(|&i| kept[i]).collect();
        // One rendering scope a frame: the target clears when it begins.
        let scopes = order.windows(2).filter(|w| !nodes[w[0]].in_target && nodes[w[1]].in_target).count()
            + order.first().is_some_and(|&i| nodes[i].in_target) as usize;
        if scopes > 1 {
            return Err(Error::invalid(
                "frame graph",
                "the passes in the target do not follow one another: a pass outside it orders between them",
            ));
        }
        check_scope(&resources, &nodes, &order)?;
        let states = resources.iter().map(|r| vec![State::default(); r.versions.len()]).collect();
        Ok(Graph { resources, nodes, order, culled, states, scopes: 0, barriers_last: 0 })
    }
}

/// Stages, and the accesses within them.
type StageMask = (vk::PipelineStageFlags2, vk::AccessFlags2);

/// No barrier may go inside a rendering scope, so its passes may share a resource only as
/// attachments (kept in order by rasterization) or as reads in one layout.
fn check_scope<P>(resources: &[Resource], nodes: &[Node<P>], order: &[usize]) -> Result<()> {
    let in_scope: Vec<&Node<P>> = order.iter().map(|&i| &nodes[i]).filter(|n| n.in_target).collect();
    for (k, a) in in_scope.iter().enumerate() {
        for u in &a.uses {
            let attachment = matches!(u.layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL | vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
            for b in &in_scope[k + 1..] {
                let Some(v) = b.uses.iter().find(|v| v.resource == u.resource) else { continue };
                let clash = if attachment { v.layout != u.layout } else { u.writes() || v.writes() || v.layout != u.layout };
                if clash {
                    return Err(Error::invalid(
                        format!("frame graph passes {} and {}", a.name, b.name),
                        format!(
                            "both use {} inside the target's rendering scope, where no barrier can go between them",
                            resources[u.resource].name
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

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
}

/// The dependency that `u` needs after `s`, and the state after `u`. `scope`: the rendering
/// scope `u` is in, if any.
fn transition(s: State, u: &Use, scope: Option<u64>) -> (Option<(StageMask, vk::ImageLayout)>, State) {
    let writes = barrier::writes_of(u.access);
    let new_layout = u.layout;
    let layout_change = new_layout != vk::ImageLayout::UNDEFINED && s.layout != new_layout;
    // Inside one rendering scope, uses of the same attachment follow rasterization order
    // (other resources' barriers all go before the scope, so they are derived as usual).
    let attachment = matches!(new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL | vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
    if attachment && scope.is_some() && s.scope == scope && !layout_change {
        let mut next = s;
        if !writes.is_empty() {
            next.write = Some((
                u.stage | s.write.map_or(vk::PipelineStageFlags2::NONE, |w| w.0),
                writes | s.write.map_or(vk::AccessFlags2::NONE, |w| w.1),
            ));
        }
        return (None, next);
    }
    let (src_stage, src_access) = s.write.unwrap_or((vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE));
    let old_layout = if u.discard { vk::ImageLayout::UNDEFINED } else { s.layout };
    if !writes.is_empty() || layout_change {
        // Write after write or read, or a layout transition: wait for all of it.
        let src_stage = src_stage | s.reads;
        let needed = s.write.is_some() || !s.reads.is_empty() || layout_change;
        let next = State {
            layout: if new_layout == vk::ImageLayout::UNDEFINED { s.layout } else { new_layout },
            write: Some((u.stage, writes)),
            // A write is visible to nothing yet (a layout transition is, to its own stages).
            visible: if writes.is_empty() { (u.stage, u.access) } else { (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE) },
            reads: if writes.is_empty() { u.stage } else { vk::PipelineStageFlags2::NONE },
            scope,
        };
        let layouts = if new_layout == vk::ImageLayout::UNDEFINED { vk::ImageLayout::UNDEFINED } else { old_layout };
        return (needed.then_some(((src_stage, src_access), layouts)), next);
    }
    // A read in the same layout: wait only if the last write is not yet visible here.
    let mut next = s;
    next.reads |= u.stage;
    next.scope = scope;
    let seen = s.visible.0.contains(u.stage) && s.visible.1.contains(u.access);
    if s.write.is_some() && !seen {
        // Only the latest (stages, accesses) is remembered: the union of two would claim
        // pairs no barrier made visible. Another read may get a barrier again, never none.
        next.visible = (u.stage, u.access);
        return (Some(((src_stage, src_access), s.layout)), next);
    }
    (None, next)
}

/// One recording, worked out before anything is recorded.
struct Schedule {
    groups: Vec<Group>,
    last: Vec<Dependency>,
    states: Vec<Vec<State>>,
    /// Rendering scopes numbered so far.
    scopes: u64,
}

/// A run of passes recorded together: one outside the target, or every pass of one
/// rendering scope; its barriers go first.
struct Group {
    in_target: bool,
    /// Positions in `Graph::order`.
    passes: std::ops::Range<usize>,
    /// (the node that needs it, the dependency)
    deps: Vec<(usize, Dependency)>,
}

impl<P> Graph<P> {
    /// Frame slot `slot`'s version of `h` is now `buffer` (one made as the frame needed it).
    pub fn set_buffer_version(&mut self, h: BufferHandle, slot: usize, buffer: vk::Buffer) {
        if let Some(v) = self.resources[h.0].versions.get_mut(slot) {
            *v = Raw::Buffer(buffer);
        }
    }

    /// Takes over the states `old` left its resources in (matched by name, version by
    /// version), for a graph rebuilt over the same resources (more frame slots).
    pub fn inherit<Q>(&mut self, old: &Graph<Q>) {
        self.scopes = old.scopes;
        for (r, res) in self.resources.iter().enumerate() {
            if let Some(o) = old.resources.iter().position(|x| x.name == res.name) {
                for (v, s) in self.states[r].iter_mut().enumerate() {
                    if let Some(prev) = old.states[o].get(v) {
                        *s = *prev;
                    }
                }
            }
        }
    }

    /// Refuses a frame slot that a host-written resource has no version for.
    pub fn check_slot(&self, slot: usize) -> Result<()> {
        // A host-written resource, or one with a version per slot, must have this slot's.
        match self.resources.iter().find(|r| (r.host_written || r.versions.len() > 1) && r.versions.len() <= slot) {
            Some(r) => Err(Error::invalid(
                format!("frame graph resource {}", r.name),
                format!("it has a version per frame slot, {} of them, none for frame slot {slot}", r.versions.len()),
            )),
            None => Ok(()),
        }
    }

    fn version(&self, resource: usize, slot: usize) -> usize {
        slot.min(self.resources[resource].versions.len() - 1)
    }

    /// The groups of one recording for `slot` with their dependencies, the final ones that
    /// make outputs visible to the host, and the states the recording leaves (taken only
    /// once it has been recorded).
    fn schedule(&self, slot: usize) -> Schedule {
        let mut states = self.states.clone();
        let mut groups = Vec::new();
        let mut k = 0;
        // Scopes are numbered across recordings: last frame's scope is not this one's.
        let mut scope_number = self.scopes;
        while k < self.order.len() {
            let in_target = self.nodes[self.order[k]].in_target;
            let run = if in_target { self.order[k..].iter().take_while(|&&i| self.nodes[i].in_target).count() } else { 1 };
            scope_number += in_target as u64;
            let scope = in_target.then_some(scope_number);
            let mut deps = Vec::new();
            for &i in &self.order[k..k + run] {
                deps.extend(self.uses_of(&mut states, i, slot, scope));
            }
            groups.push(Group { in_target, passes: k..k + run, deps });
            k += run;
        }
        let last = self.host_reads(&mut states, slot);
        Schedule { groups, last, states, scopes: scope_number }
    }

    /// The dependencies of pass `i` from `states`, which it moves on (`scope`: the rendering
    /// scope it is in, if any).
    fn uses_of(&self, states: &mut [Vec<State>], i: usize, slot: usize, scope: Option<u64>) -> Vec<(usize, Dependency)> {
        let mut deps = Vec::new();
        for u in &self.nodes[i].uses {
            let v = self.version(u.resource, slot);
            let (dep, next) = transition(states[u.resource][v], u, scope);
            states[u.resource][v] = next;
            if let Some((src, old)) = dep {
                deps.push((i, Dependency { resource: u.resource, src, dst: (u.stage, u.access), layouts: (old, u.layout) }));
            }
        }
        deps
    }

    /// The dependencies that make every output's last write visible to the host, which
    /// reads them once the submission's fence has signalled.
    fn host_reads(&self, states: &mut [Vec<State>], slot: usize) -> Vec<Dependency> {
        let host = BufferAccess::HostRead.info();
        let mut last = Vec::new();
        for (r, res) in self.resources.iter().enumerate() {
            if !res.output {
                continue;
            }
            let v = self.version(r, slot);
            let u = Use {
                resource: r,
                stage: host.stage,
                access: host.access,
                layout: host.layout,
                discard: false,
                two_layouts: false,
                what: "host_read".into(),
            };
            let (dep, next) = transition(states[r][v], &u, None);
            // The host's reads end the submission: later writes wait on its fence.
            states[r][v] = State { reads: vk::PipelineStageFlags2::NONE, ..next };
            if let Some((src, old)) = dep {
                last.push(Dependency { resource: r, src, dst: (host.stage, host.access), layouts: (old, host.layout) });
            }
        }
        last
    }

    /// Records the passes for frame slot `slot`: for each group, the barriers it needs, then
    /// its passes (`record` gets `Step::Pass`), those in the target between
    /// `Step::BeginTarget` and `Step::EndTarget`. Outputs are made visible to the host last.
    pub fn record(
        &mut self,
        dev: &ash::Device,
        cmd: vk::CommandBuffer,
        slot: usize,
        mut record: impl FnMut(Step<'_, P>, &ash::Device, vk::CommandBuffer) -> Result<()>,
    ) -> Result<()> {
        self.check_slot(slot)?;
        let Schedule { groups, last, states, scopes } = self.schedule(slot);
        let mut barriers = last.len();
        for g in &groups {
            let deps: Vec<Dependency> = g.deps.iter().map(|d| d.1).collect();
            barriers += deps.len();
            self.record_dependencies(dev, cmd, slot, &deps);
            if g.in_target {
                record(Step::BeginTarget, dev, cmd)?;
            }
            for &i in &self.order[g.passes.clone()] {
                record(Step::Pass(&self.nodes[i].payload), dev, cmd)?;
            }
            if g.in_target {
                record(Step::EndTarget, dev, cmd)?;
            }
        }
        self.record_dependencies(dev, cmd, slot, &last);
        self.barriers_last = barriers;
        // Recorded: the resources are now in the states it leaves.
        self.states = states;
        self.scopes = scopes;
        Ok(())
    }

    /// Records and submits the passes for frame slot `slot` that `skip` does not leave out,
    /// none in the target, waiting for each submission: `record` gets each pass
    /// (`Step::Pass`) and says what next; a pass not declared `split` must say `Done`.
    /// Outputs are made visible to the host at the end of every submission.
    pub fn run(
        &mut self,
        commands: &mut Commands,
        slot: usize,
        skip: impl Fn(&P) -> bool,
        mut record: impl FnMut(Step<'_, P>, &ash::Device, vk::CommandBuffer) -> Result<Split>,
    ) -> Result<()> {
        self.check_slot(slot)?;
        let order: Vec<usize> = self.order.iter().copied().filter(|&i| !skip(&self.nodes[i].payload)).collect();
        if let Some(&i) = order.iter().find(|&&i| self.nodes[i].in_target) {
            return Err(Error::invalid(
                format!("frame graph pass {}", self.nodes[i].name),
                "draws into the target: Graph::record records it",
            ));
        }
        let mut at = 0;
        let mut barriers = 0;
        loop {
            let before = self.states.clone();
            let finished = commands.run(|dev, cmd| loop {
                let Some(&i) = order.get(at) else {
                    let mut states = std::mem::take(&mut self.states);
                    let last = self.host_reads(&mut states, slot);
                    self.states = states;
                    barriers += last.len();
                    self.record_dependencies(dev, cmd, slot, &last);
                    return Ok(true);
                };
                let mut states = std::mem::take(&mut self.states);
                let deps: Vec<Dependency> = self.uses_of(&mut states, i, slot, None).into_iter().map(|d| d.1).collect();
                self.states = states;
                barriers += deps.len();
                self.record_dependencies(dev, cmd, slot, &deps);
                let asked = record(Step::Pass(&self.nodes[i].payload), dev, cmd)?;
                if asked != Split::Done && !self.nodes[i].split {
                    return Err(Error::invalid(
                        format!("frame graph pass {}", self.nodes[i].name),
                        "asked to be recorded again but is not split",
                    ));
                }
                match asked {
                    Split::Done => at += 1,
                    Split::Again => {}
                    Split::Submit => {
                        let mut states = std::mem::take(&mut self.states);
                        let last = self.host_reads(&mut states, slot);
                        self.states = states;
                        barriers += last.len();
                        self.record_dependencies(dev, cmd, slot, &last);
                        return Ok(false);
                    }
                }
            });
            match finished {
                Ok(true) => break,
                Ok(false) => {}
                Err(e) => {
                    // Not submitted (or not known to have run): the states it would leave are not taken.
                    self.states = before;
                    return Err(e);
                }
            }
        }
        self.barriers_last = barriers;
        Ok(())
    }

    fn record_dependencies(&self, dev: &ash::Device, cmd: vk::CommandBuffer, slot: usize, deps: &[Dependency]) {
        if deps.is_empty() {
            return;
        }
        let mut images = Vec::new();
        let mut buffers = Vec::new();
        for d in deps {
            match self.resources[d.resource].versions[self.version(d.resource, slot)] {
                Raw::Image { image, range } => images.push(barrier::image_barrier(image, range, d.src, d.dst, d.layouts)),
                Raw::Buffer(buffer) => buffers.push(barrier::buffer_barrier(buffer, d.src, d.dst)),
            }
        }
        barrier::record(dev, cmd, &images, &buffers);
    }

    /// The payloads of the passes recorded, in order.
    pub fn passes(&self) -> impl Iterator<Item = &P> {
        self.order.iter().map(|&i| &self.nodes[i].payload)
    }

    /// Barriers the last recording derived.
    pub fn barriers_last(&self) -> usize {
        self.barriers_last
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
        out
    }
}

#[cfg(test)]
#[path = "graph_tests.rs"]
mod tests;

//! Recording a compiled graph: each use's state moved on, the dependency it needs derived
//! and recorded as a barrier (`gpu/barrier.rs`), into one command buffer (`record`) or
//! submitted in as many submissions as split passes ask for (`run`).

use ash::vk;

use super::{BufferHandle, Dependency, Graph, Raw, Split, StageMask, State, Step, Use};
use crate::error::{Error, Result};
use crate::gpu::barrier::{self, BufferAccess};
use crate::gpu::Commands;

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

/// Where a walk of the order is: the position of the next pass, and the transients taken
/// over so far (`take_over`), across the submissions of one `run`.
struct Cursor {
    at: usize,
    taken: Vec<bool>,
}

impl Cursor {
    /// No `taken` at all in a graph without transients: nothing to take over each frame.
    fn new<P>(g: &Graph<P>) -> Cursor {
        Cursor { at: 0, taken: if g.has_transients() { vec![false; g.resources.len()] } else { Vec::new() } }
    }
}

/// How a walk ended: every pass recorded (with the dependencies that make outputs visible
/// to the host), or a split pass asked for a submission.
enum Walked {
    Finished(Vec<Dependency>),
    Submit,
}

/// Where `walk` hands the dependencies due: (the pass that needs it, the dependency).
type DependencySink<'a> = dyn FnMut(&[(usize, Dependency)]) + 'a;

/// One recording worked out without a device (the graph's tests): every dependency with
/// the pass that needs it, the final ones that make outputs visible to the host, and the
/// states and scope count it leaves.
#[cfg(test)]
pub(super) struct Schedule {
    pub(super) deps: Vec<(usize, Dependency)>,
    pub(super) last: Vec<Dependency>,
    pub(super) states: Vec<Vec<State>>,
    pub(super) scopes: u64,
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
        if let Some(name) = self.transients_missing() {
            return Err(Error::invalid(format!("frame graph transient {name}"), "was not made: Graph::allocate was not called"));
        }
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

    /// One recording for `slot` as `record` would make it, every pass done at once.
    #[cfg(test)]
    pub(super) fn schedule(&self, slot: usize) -> Schedule {
        let (mut states, mut scopes) = (self.states.clone(), self.scopes);
        let mut deps = Vec::new();
        let mut cursor = Cursor::new(self);
        let walked = self
            .walk(&self.order, &mut cursor, (&mut states, &mut scopes), slot, &mut |d| deps.extend_from_slice(d), &mut |_| Ok(Split::Done));
        let last = match walked {
            Ok(Walked::Finished(last)) => last,
            _ => Vec::new(),
        };
        Schedule { deps, last, states, scopes }
    }

    /// Walks `order` for `slot` from `cursor` and `states`, moving them on: `deps` gets the
    /// dependencies due before each group (every pass of a rendering scope, or one pass
    /// outside it, again before each repetition of a split pass), `step` each step, and
    /// answers for a pass what next. A split pass may ask `Again` (recorded again here) or
    /// `Submit` (the walk stops at it; walked again from the cursor, it is recorded again).
    /// Finished, returns the dependencies that make outputs visible to the host. The one
    /// walk of `record`, `run` and the graph's tests.
    fn walk(
        &self,
        order: &[usize],
        cursor: &mut Cursor,
        (states, scopes): (&mut [Vec<State>], &mut u64),
        slot: usize,
        deps: &mut DependencySink<'_>,
        step: &mut dyn FnMut(Step<'_, P>) -> Result<Split>,
    ) -> Result<Walked> {
        while cursor.at < order.len() {
            let k = cursor.at;
            let in_target = self.nodes[order[k]].in_target;
            let run = if in_target { order[k..].iter().take_while(|&&i| self.nodes[i].in_target).count() } else { 1 };
            // Scopes are numbered across recordings: last frame's scope is not this one's.
            *scopes += in_target as u64;
            let scope = in_target.then_some(*scopes);
            let mut due = Vec::new();
            for &i in &order[k..k + run] {
                let now = self.take_over(states, i, &mut cursor.taken)?;
                due.extend(self.uses_of(states, i, slot, scope, &now));
            }
            deps(&due);
            if in_target {
                step(Step::BeginTarget)?;
            }
            for &i in &order[k..k + run] {
                loop {
                    match step(Step::Pass(&self.nodes[i].payload))? {
                        Split::Done => break,
                        Split::Again if self.nodes[i].split => deps(&self.uses_of(states, i, slot, None, &[])),
                        // Never in the target: a split pass is refused there.
                        Split::Submit if self.nodes[i].split => return Ok(Walked::Submit),
                        _ => return Err(self.refused(i)),
                    }
                }
            }
            if in_target {
                step(Step::EndTarget)?;
            }
            cursor.at = k + run;
        }
        Ok(Walked::Finished(self.host_reads(states, slot)))
    }

    /// The error for pass `i` asking for what it may not: to go again unsplit, or (split,
    /// in `record`) for a submission.
    fn refused(&self, i: usize) -> Error {
        let what = if self.nodes[i].split {
            "asked for a submission, which Graph::record cannot make (Graph::run can)"
        } else {
            "asked to be recorded again but is not split"
        };
        Error::invalid(format!("frame graph pass {}", self.nodes[i].name), what)
    }

    /// The dependencies of pass `i` from `states`, which it moves on (`scope`: the rendering
    /// scope it is in, if any).
    /// `taken`: the transients that take their bytes over here (`take_over`), whose
    /// dependencies are on all memory where they share bytes.
    fn uses_of(&self, states: &mut [Vec<State>], i: usize, slot: usize, scope: Option<u64>, taken: &[usize]) -> Vec<(usize, Dependency)> {
        let mut deps = Vec::new();
        for u in &self.nodes[i].uses {
            let v = self.version(u.resource, slot);
            let (dep, next) = transition(states[u.resource][v], u, scope);
            states[u.resource][v] = next;
            if let Some((src, old)) = dep {
                // On all memory only where other transients used the bytes: alone, its own
                // last uses are all there is to wait for.
                let shares = self.transients.shares.get(u.resource).is_some_and(|s| !s.is_empty());
                let memory = taken.contains(&u.resource) && shares;
                deps.push((i, Dependency { resource: u.resource, src, dst: (u.stage, u.access), layouts: (old, u.layout), memory }));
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
                last.push(Dependency { resource: r, src, dst: (host.stage, host.access), layouts: (old, host.layout), memory: false });
            }
        }
        last
    }

    /// Records the passes for frame slot `slot`: for each group, the barriers it needs, then
    /// its passes (`record` gets `Step::Pass` and says what next: a split pass may ask to go
    /// again), those in the target between `Step::BeginTarget` and `Step::EndTarget`. Outputs
    /// are made visible to the host last.
    pub fn record(
        &mut self,
        dev: &ash::Device,
        cmd: vk::CommandBuffer,
        slot: usize,
        mut record: impl FnMut(Step<'_, P>, &ash::Device, vk::CommandBuffer) -> Result<Split>,
    ) -> Result<()> {
        self.check_slot(slot)?;
        let (mut states, mut scopes) = (self.states.clone(), self.scopes);
        let mut barriers = 0;
        let last = {
            let mut deps = |d: &[(usize, Dependency)]| {
                barriers += d.len();
                self.record_dependencies(dev, cmd, slot, &d.iter().map(|x| x.1).collect::<Vec<_>>());
            };
            let mut cursor = Cursor::new(self);
            match self.walk(&self.order, &mut cursor, (&mut states, &mut scopes), slot, &mut deps, &mut |s| record(s, dev, cmd))? {
                Walked::Finished(last) => last,
                Walked::Submit => return Err(self.refused(self.order[cursor.at])),
            }
        };
        self.record_dependencies(dev, cmd, slot, &last);
        self.barriers_last = barriers + last.len();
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
        let mut cursor = Cursor::new(self);
        let mut barriers = 0;
        loop {
            let before = self.states.clone();
            let finished = commands.run(|dev, cmd| {
                let (mut states, mut scopes) = (std::mem::take(&mut self.states), self.scopes);
                let walked = {
                    let mut deps = |d: &[(usize, Dependency)]| {
                        barriers += d.len();
                        self.record_dependencies(dev, cmd, slot, &d.iter().map(|x| x.1).collect::<Vec<_>>());
                    };
                    self.walk(&order, &mut cursor, (&mut states, &mut scopes), slot, &mut deps, &mut |s| record(s, dev, cmd))
                };
                (self.states, self.scopes) = (states, scopes);
                match walked? {
                    Walked::Finished(last) => {
                        barriers += last.len();
                        self.record_dependencies(dev, cmd, slot, &last);
                        Ok(true)
                    }
                    Walked::Submit => {
                        barriers += self.end_submission(dev, cmd, slot);
                        Ok(false)
                    }
                }
            });
            match finished {
                Ok(true) => break,
                Ok(false) => {}
                Err(e) => {
                    // Recorded but not submitted: the states it would leave are not taken. A
                    // submission that timed out is still pending and will run: they are.
                    if !commands.pending() {
                        self.states = before;
                    }
                    return Err(e);
                }
            }
        }
        self.barriers_last = barriers;
        Ok(())
    }

    /// Records the barriers that make every output visible to the host at the end of a
    /// submission; returns how many.
    fn end_submission(&mut self, dev: &ash::Device, cmd: vk::CommandBuffer, slot: usize) -> usize {
        let mut states = std::mem::take(&mut self.states);
        let last = self.host_reads(&mut states, slot);
        self.states = states;
        self.record_dependencies(dev, cmd, slot, &last);
        last.len()
    }

    fn record_dependencies(&self, dev: &ash::Device, cmd: vk::CommandBuffer, slot: usize, deps: &[Dependency]) {
        if deps.is_empty() {
            return;
        }
        let (mut memory, mut images, mut buffers) = (Vec::new(), Vec::new(), Vec::new());
        let mut first = Vec::new();
        for d in deps {
            match self.resources[d.resource].versions[self.version(d.resource, slot)] {
                Raw::Buffer(_) if d.memory => memory.push(barrier::memory(d.src, d.dst)),
                // An image taking over shared bytes: the others' accesses waited for and
                // their writes made visible on all memory first, then its layout from
                // UNDEFINED in a barrier chained after that one (a barrier's layout
                // transition is ordered only after its own source's writes are available).
                Raw::Image { image, range } if d.memory => {
                    first.push(barrier::memory(d.src, d.dst));
                    images.push(barrier::image_barrier(image, range, (d.dst.0, vk::AccessFlags2::NONE), d.dst, d.layouts));
                }
                Raw::Image { image, range } => images.push(barrier::image_barrier(image, range, d.src, d.dst, d.layouts)),
                Raw::Buffer(buffer) => buffers.push(barrier::buffer_barrier(buffer, d.src, d.dst)),
            }
        }
        if !first.is_empty() {
            barrier::record_all(dev, cmd, &first, &[], &[]);
        }
        barrier::record_all(dev, cmd, &memory, &images, &buffers);
    }
}

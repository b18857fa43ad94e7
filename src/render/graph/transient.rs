//! Making a graph's transient buffers: each used by a kept pass gets a buffer, placed in
//! one block of memory by lifetime (`alias.rs`), and each pass that uses one first is told
//! which others share its bytes, so that it waits for their last uses there.

use std::sync::Arc;

use ash::vk;

use super::alias::{self, Need};
use super::{Graph, Raw, State};
use crate::error::{Error, Result};
use crate::gpu::aliased::AliasedBuffers;
use crate::gpu::Device;

impl<P> Graph<P> {
    /// Makes the transient buffers of the passes kept (none without transients). Call once,
    /// before the first recording; a graph with transients refuses to record without them.
    pub fn allocate(&mut self, device: &Arc<Device>) -> Result<()> {
        if self.transients.memory.is_some() {
            // Passes hold the buffers' handles: new ones would leave them on freed memory.
            return Err(Error::invalid("frame graph", "its transients were already made (Graph::allocate is called once)"));
        }
        let (used, span) = self.spans();
        let specs: Vec<(String, u64, vk::BufferUsageFlags)> = used
            .iter()
            .map(|&r| {
                let (size, usage) = self.resources[r].transient.unwrap_or_default();
                (self.resources[r].name.clone(), size, usage)
            })
            .collect();
        let (mut needs, mut offsets) = (Vec::new(), Vec::new());
        let memory = AliasedBuffers::new(device, "frame graph transients", &specs, |requirements| {
            needs = used
                .iter()
                .zip(requirements)
                .map(|(&r, q)| {
                    let (first, last) = span[r].unwrap_or_default();
                    Need { size: q.size, align: q.alignment, first, last }
                })
                .collect();
            let (at, size) = alias::place(&needs);
            offsets.clone_from(&at);
            (at, size)
        })?;
        let raws: Vec<vk::Buffer> = memory.buffers().iter().map(|b| b.raw).collect();
        self.lay_out(&used, &needs, &offsets, &raws);
        self.transients.memory = Some(memory);
        Ok(())
    }

    /// The transients kept passes use, and each one's first and last position in the order.
    /// A use inside the target's rendering scope counts as a use all through it: the
    /// scope's barriers all go before it, so nothing could order two transients' uses there.
    fn spans(&self) -> (Vec<usize>, Vec<Option<(usize, usize)>>) {
        let in_target = |at: usize| self.nodes[self.order[at]].in_target;
        let mut span: Vec<Option<(usize, usize)>> = vec![None; self.resources.len()];
        for (at, &i) in self.order.iter().enumerate() {
            let (mut from, mut to) = (at, at);
            if in_target(at) {
                while from > 0 && in_target(from - 1) {
                    from -= 1;
                }
                while to + 1 < self.order.len() && in_target(to + 1) {
                    to += 1;
                }
            }
            for u in &self.nodes[i].uses {
                if self.resources[u.resource].transient.is_some() {
                    let s = span[u.resource].get_or_insert((from, to));
                    *s = (s.0.min(from), s.1.max(to));
                }
            }
        }
        ((0..self.resources.len()).filter(|&r| span[r].is_some()).collect(), span)
    }

    /// Records where the transients `used` (their `needs`) were placed, who shares bytes
    /// with whom, and their buffers `raws`.
    fn lay_out(&mut self, used: &[usize], needs: &[Need], offsets: &[u64], raws: &[vk::Buffer]) {
        let shares = alias::sharing(needs, offsets);
        let t = &mut self.transients;
        t.placed = vec![None; self.resources.len()];
        t.shares = vec![Vec::new(); self.resources.len()];
        for (k, &r) in used.iter().enumerate() {
            t.placed[r] = Some((k, offsets[k]));
            t.shares[r] = shares[k].iter().map(|&o| used[o]).collect();
            self.resources[r].versions = vec![Raw::Buffer(raws[k])];
        }
    }

    /// The layout `allocate` makes for transients of `size` bytes each (alignment 1), with
    /// made-up handles and no memory: for the graph's tests.
    #[cfg(test)]
    pub(super) fn lay_out_without_memory(&mut self) {
        use ash::vk::Handle;
        let (used, span) = self.spans();
        let needs: Vec<Need> = used
            .iter()
            .map(|&r| {
                let (first, last) = span[r].unwrap_or_default();
                Need { size: self.resources[r].transient.map_or(0, |t| t.0), align: 1, first, last }
            })
            .collect();
        let raws: Vec<vk::Buffer> = (0..used.len()).map(|k| vk::Buffer::from_raw(0x7000 + k as u64)).collect();
        let (offsets, _) = alias::place(&needs);
        self.lay_out(&used, &needs, &offsets, &raws);
    }

    /// Before pass `i` is first recorded: each transient it uses that this recording has not
    /// `taken` yet takes its bytes over, its state becoming that of every transient sharing
    /// them, so that its first write waits for all of their uses so far. Returns those taken
    /// here; refuses a transient whose first use in the recording reads it.
    pub(super) fn take_over(&self, states: &mut [Vec<State>], i: usize, taken: &mut [bool]) -> Result<Vec<usize>> {
        let mut now = Vec::new();
        if taken.is_empty() {
            // A graph without transients (`Cursor::new`).
            return Ok(now);
        }
        for u in &self.nodes[i].uses {
            let r = u.resource;
            if self.resources[r].transient.is_none() || std::mem::replace(&mut taken[r], true) {
                continue;
            }
            if !u.writes() {
                return Err(Error::invalid(
                    format!("frame graph transient {}", self.resources[r].name),
                    format!("is read by {} before any pass recorded writes it", self.nodes[i].name),
                ));
            }
            let mut m = State::default();
            for &o in std::iter::once(&r).chain(self.transients.shares.get(r).into_iter().flatten()) {
                let s = states[o][0];
                if let Some(w) = s.write {
                    m.write = Some(m.write.map_or(w, |x| (x.0 | w.0, x.1 | w.1)));
                }
                m.reads |= s.reads;
            }
            states[r][0] = m;
            now.push(r);
        }
        Ok(now)
    }

    /// A transient, if the graph has one and `allocate` has not made them.
    pub(super) fn transients_missing(&self) -> Option<&str> {
        let first = self.resources.iter().find(|r| r.transient.is_some())?;
        self.transients.memory.is_none().then_some(first.name.as_str())
    }

    /// Whether the graph declares a transient.
    pub(super) fn has_transients(&self) -> bool {
        self.resources.iter().any(|r| r.transient.is_some())
    }
}

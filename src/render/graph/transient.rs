//! Making a graph's transients: each used by a kept pass gets a buffer or an image, placed
//! by lifetime (`alias.rs`) in one block of memory for buffers and one for images (more
//! where one allocation's limit asks), and each
//! pass that uses one first is told which others share its bytes, so that it waits for
//! their last uses there.

use std::sync::Arc;

use ash::vk;

use super::alias::{self, Need};
use super::{Graph, Placed, Raw, State, Transient};
use crate::error::{Error, Result};
use crate::gpu::aliased::{AliasedBuffers, AliasedImages, Placement};
use crate::gpu::Device;

/// Why a transient image's first use in a frame, by `pass`, is refused.
pub(super) fn not_overwritten(pass: &str) -> String {
    format!("is not overwritten whole by {pass}, its first use in a frame (its texels are not kept between frames: declare it `image_discarding`)")
}

/// What decides the transients' layout: each one used (its resource, name, what is made,
/// first and last position in the order). Two graphs with the same key can share them.
pub(super) type LayoutKey = Vec<(usize, String, Transient, (usize, usize))>;

impl<P> Graph<P> {
    /// Makes the transient buffers and images of the passes kept (none without transients).
    /// Call once, before the first recording; a graph with transients refuses to record
    /// without them.
    pub fn allocate(&mut self, device: &Arc<Device>) -> Result<()> {
        self.allocate_reusing(device, None::<&Graph<P>>)
    }

    /// `allocate`, taking `old`'s transients where they are laid out the same (a graph
    /// rebuilt for more frame slots): the memory is shared, not made twice, and the handles
    /// passes bound stay valid for as long as either graph holds them.
    pub fn allocate_reusing<Q>(&mut self, device: &Arc<Device>, old: Option<&Graph<Q>>) -> Result<()> {
        if self.transients.memory.is_some() {
            // Passes hold the transients' handles: new ones would leave them on freed memory.
            return Err(Error::invalid("frame graph", "its transients were already made (Graph::allocate is called once)"));
        }
        let (used, span) = self.spans();
        let key: LayoutKey = (used.iter())
            .filter_map(|&r| Some((r, self.resources[r].name.clone(), self.resources[r].transient?, span[r].unwrap_or_default())))
            .collect();
        if let Some(old) = old.filter(|o| o.transients.memory.is_some() && o.transients.key == key) {
            self.transients = old.transients.clone();
            for &r in &used {
                self.resources[r].versions.clone_from(&old.resources[r].versions);
            }
            return Ok(());
        }
        let need = |r: usize, q: &vk::MemoryRequirements| {
            let (first, last) = span[r].unwrap_or_default();
            Need { size: q.size, align: q.alignment, types: q.memory_type_bits, first, last }
        };
        let mut buffer_specs = Vec::new();
        let mut image_specs = Vec::new();
        let (mut buffers, mut images) = (Vec::new(), Vec::new());
        for &r in &used {
            match self.resources[r].transient {
                Some(Transient::Buffer { size, usage }) => {
                    buffers.push(r);
                    buffer_specs.push((self.resources[r].name.clone(), size, usage));
                }
                Some(Transient::Image(desc)) => {
                    images.push(r);
                    image_specs.push((self.resources[r].name.clone(), desc));
                }
                None => {}
            }
        }
        let (mut needs, mut offsets) = ((Vec::new(), Vec::new()), (Vec::new(), Vec::new()));
        let memory = AliasedBuffers::new(device, "frame graph", &buffer_specs, |requirements| {
            needs.0 = buffers.iter().zip(requirements).map(|(&r, q)| need(r, q)).collect();
            let (at, size) = alias::place(&needs.0);
            offsets.0.clone_from(&at);
            (at, size)
        })?;
        // Images in as many blocks as one allocation's limit asks for.
        let mut image_blocks = Vec::new();
        let image_memory = AliasedImages::new(device, "frame graph", &image_specs, |requirements| {
            needs.1 = images.iter().zip(requirements).map(|(&r, q)| need(r, q)).collect();
            let (block, at, sizes) = alias::place_in_blocks(&needs.1, device.info.max_memory_allocation_size);
            offsets.1.clone_from(&at);
            image_blocks.clone_from(&block);
            Placement { block, offsets: at, sizes }
        })?;
        self.transients.placed = vec![None; self.resources.len()];
        self.transients.shares = vec![Vec::new(); self.resources.len()];
        // Buffers are sized as declared, images as the device needs them.
        let buffer_raws: Vec<Raw> = memory.buffers().iter().map(|b| Raw::Buffer(b.raw)).collect();
        let sizes: Vec<u64> = buffer_specs.iter().map(|s| s.1).collect();
        self.lay_out(&buffers, &needs.0, &vec![0; buffers.len()], &offsets.0, &sizes, buffer_raws);
        let image_raws: Vec<Raw> = (image_memory.images().iter()).map(|i| Raw::Image { image: i.raw, range: i.full_range() }).collect();
        let sizes: Vec<u64> = needs.1.iter().map(|n| n.size).collect();
        self.lay_out(&images, &needs.1, &image_blocks, &offsets.1, &sizes, image_raws);
        self.transients.memory = Some(Arc::new(memory));
        self.transients.images = Some(Arc::new(image_memory));
        self.transients.key = key;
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

    /// Records where the transients `group` (of one kind, their `needs`) were placed, in
    /// `blocks` at `offsets`, their `bytes`, who shares bytes with whom, and their handles
    /// `raws`.
    fn lay_out(&mut self, group: &[usize], needs: &[Need], blocks: &[usize], offsets: &[u64], bytes: &[u64], raws: Vec<Raw>) {
        let shares = alias::sharing(needs, blocks, offsets);
        let t = &mut self.transients;
        for (k, (&r, raw)) in group.iter().zip(raws).enumerate() {
            t.placed[r] = Some(Placed { index: k, block: blocks[k], offset: offsets[k], bytes: bytes[k] });
            t.shares[r] = shares[k].iter().map(|&o| group[o]).collect();
            self.resources[r].versions = vec![raw];
        }
    }

    /// The layout `allocate` makes, with made-up handles and no memory, buffers of their
    /// declared size and images of 4 bytes a texel and sample (alignment 1): for the
    /// graph's tests.
    #[cfg(test)]
    pub(super) fn lay_out_without_memory(&mut self) {
        use ash::vk::Handle;
        let (used, span) = self.spans();
        self.transients.placed = vec![None; self.resources.len()];
        self.transients.shares = vec![Vec::new(); self.resources.len()];
        for images in [false, true] {
            let group: Vec<usize> =
                used.iter().copied().filter(|&r| matches!(self.resources[r].transient, Some(Transient::Image(_))) == images).collect();
            let needs: Vec<Need> = group
                .iter()
                .map(|&r| {
                    let (first, last) = span[r].unwrap_or_default();
                    let size = match self.resources[r].transient {
                        Some(Transient::Buffer { size, .. }) => size,
                        Some(Transient::Image(d)) => {
                            d.width as u64 * d.height as u64 * 4 * d.samples.max(1) as u64 * d.layers.max(1) as u64
                        }
                        None => 0,
                    };
                    Need { size, align: 1, types: u32::MAX, first, last }
                })
                .collect();
            let raws: Vec<Raw> = (0..group.len())
                .map(|k| match self.resources[group[k]].versions[0] {
                    Raw::Image { range, .. } => Raw::Image { image: vk::Image::from_raw(0x8000 + k as u64), range },
                    Raw::Buffer(_) => Raw::Buffer(vk::Buffer::from_raw(0x7000 + k as u64)),
                })
                .collect();
            let (offsets, _) = alias::place(&needs);
            let bytes: Vec<u64> = needs.iter().map(|n| n.size).collect();
            self.lay_out(&group, &needs, &vec![0; group.len()], &offsets, &bytes, raws);
        }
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
            let image = matches!(self.resources[r].transient, Some(Transient::Image(_)));
            if !u.writes() || (image && !u.discard) {
                let n = &self.nodes[i].name;
                let problem = if image { not_overwritten(n) } else { format!("is read by {n} before any pass recorded writes it") };
                return Err(Error::invalid(format!("frame graph transient {}", self.resources[r].name), problem));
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

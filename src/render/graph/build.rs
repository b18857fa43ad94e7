//! Declaring a graph: resources imported, passes with their uses, and `compile`, which
//! orders the passes, leaves out those nothing needs and checks the target's scope.

use ash::vk;

use super::{BufferHandle, Graph, ImageHandle, Node, Raw, Resource, State, Transient, Use};
use crate::error::{Error, Result};
use crate::gpu::barrier::{BufferAccess, ImageAccess, StageAccess};
use crate::gpu::ImageDesc;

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
        self.resources.push(Resource { name: name.into(), versions, output: false, host_written, transient: None });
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

    /// A buffer the graph makes (`Graph::allocate`) for this frame's passes: the first
    /// pass that uses it must write it, and its bytes may be another transient's outside
    /// the passes that use it.
    pub fn transient_buffer(&mut self, name: &str, size: u64, usage: vk::BufferUsageFlags) -> BufferHandle {
        let r = self.resource(name, vec![Raw::Buffer(vk::Buffer::null())], false);
        self.resources[r].transient = Some(Transient::Buffer { size, usage });
        BufferHandle(r)
    }

    /// An image the graph makes (`Graph::allocate`) for this frame's passes: the first pass
    /// that uses it in a frame must overwrite it whole (`image_discarding`), and its bytes
    /// may be another transient image's outside the passes that use it.
    pub fn transient_image(&mut self, name: &str, desc: ImageDesc) -> ImageHandle {
        let r = self.resource(name, vec![Raw::Image { image: vk::Image::null(), range: desc.full_range() }], false);
        self.resources[r].transient = Some(Transient::Image(desc));
        ImageHandle(r)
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
        check_transients(&resources, &nodes, &order)?;
        let states = resources.iter().map(|r| vec![State::default(); r.versions.len()]).collect();
        Ok(Graph { resources, nodes, order, culled, states, scopes: 0, barriers_last: 0, transients: Default::default() })
    }
}

/// A transient holds nothing from before the frame (an image is overwritten whole first),
/// and the host cannot read it.
fn check_transients<P>(resources: &[Resource], nodes: &[Node<P>], order: &[usize]) -> Result<()> {
    for (r, res) in resources.iter().enumerate().filter(|(_, res)| res.transient.is_some()) {
        let bad = |problem: &str| Err(Error::invalid(format!("frame graph transient {}", res.name), problem.to_string()));
        if res.output {
            return bad("is read by the host after the frame: a transient's bytes are not kept (import a buffer)");
        }
        let first = order.iter().find_map(|&i| nodes[i].uses.iter().find(|u| u.resource == r).map(|u| (i, u)));
        if let Some((i, u)) = first {
            if !u.writes() {
                return bad(&format!("is read by {} before any pass writes it", nodes[i].name));
            }
            if matches!(res.transient, Some(Transient::Image(_))) && !u.discard {
                return bad(&super::transient::not_overwritten(&nodes[i].name));
            }
        }
    }
    Ok(())
}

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

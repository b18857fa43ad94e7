//! A traced frame in the frame graph: the sums reset (step 0), the tiles traced (step 1:
//! one pass, split into as many dispatches and submissions as the tiles and the loop budget
//! need) on the plan's `RayTrace`, and the copies to the host (step 2) on its `Readback`,
//! over every buffer the shader reads; the passes every integrator shares read the traced
//! pixels after them.

use ash::vk;

use super::pass::{SharedBuffers, TracePass};
use super::tile_run::TileRun;
use crate::error::{Error, Result};
use crate::gpu::barrier::{BufferAccess, Shaders};
use crate::render::frame_graph::{unknown_step, Declare, FrameGraph, FrameKind, FramePass, NodeId, Rec};
use crate::render::graph::{BufferHandle, Split};
use crate::render::plan::PassKind;

const RESET: u32 = 0;
const TILES: u32 = 1;
const COPY_OUT: u32 = 2;

/// The tracer's kind of frame graph.
pub(crate) struct Trace;

/// What a traced frame's run lends its passes: the trace pass and where its tiles stand.
pub(crate) struct TraceFrame<'a> {
    pub pass: &'a TracePass,
    pub tiles: TileRun<'a>,
}

impl FrameKind for Trace {
    type Frame<'a> = TraceFrame<'a>;
    type Bindings<'a> = ();
}

/// A buffer the tiles use: (name, buffer, written by the host, how the shader reads it).
type Read = (&'static str, vk::Buffer, bool, BufferAccess);

/// The trace pass's nodes, over the buffers it binds.
pub(crate) struct TraceNodes {
    name: String,
    sums: vk::Buffer,
    pixels: vk::Buffer,
    counters: vk::Buffer,
    readback: vk::Buffer,
    sums_readback: vk::Buffer,
    reads: Vec<Read>,
    /// Their handles in the graph, once imported.
    handles: Option<Handles>,
}

/// The trace pass's buffers as the graph knows them.
struct Handles {
    sums: BufferHandle,
    pixels: BufferHandle,
    counters: BufferHandle,
    readback: BufferHandle,
    sums_readback: BufferHandle,
    /// `TraceNodes::reads`, with how the shader reads each.
    reads: Vec<(BufferHandle, BufferAccess)>,
}

impl TraceNodes {
    /// `shared`: the scene's buffers the pass binds (materials, and the host-written frame
    /// uniforms, lights and emitters).
    pub fn new(pass: &TracePass, shared: &SharedBuffers<'_>) -> TraceNodes {
        let read = BufferAccess::StorageRead(Shaders::Compute);
        let mut reads: Vec<Read> = vec![
            ("materials", shared.materials.raw, false, read),
            ("trace frame", pass.trace_frame.raw, true, BufferAccess::Uniform(Shaders::Compute)),
        ];
        reads.extend(pass.structures.buffers().into_iter().map(|(name, raw, host)| (name, raw, host, read)));
        if let Some(f) = shared.frame.filter(|_| pass.frame_uniforms) {
            reads.push(("frame uniforms", f.raw, true, BufferAccess::Uniform(Shaders::Compute)));
        }
        let host_read =
            [("lights", shared.lights), ("emitting triangles", shared.emitters), ("adaptive sample targets", pass.targets.as_ref())];
        reads.extend(host_read.into_iter().filter_map(|(name, b)| b.map(|b| (name, b.raw, true, read))));
        TraceNodes {
            name: format!("trace tiles ({})", pass.shader),
            sums: pass.sums.raw,
            pixels: pass.pixels.raw,
            counters: pass.counters.raw,
            readback: pass.readback.raw,
            sums_readback: pass.sums_readback.raw,
            reads,
            handles: None,
        }
    }
}

impl FramePass<Trace> for TraceNodes {
    fn draws(&self, kind: PassKind) -> bool {
        matches!(kind, PassKind::RayTrace(..) | PassKind::Readback)
    }

    fn import(&mut self, d: &mut Declare<'_>) {
        let h = Handles {
            sums: d.import_buffer("trace sample sums", self.sums),
            pixels: d.import_buffer("trace pixels", self.pixels),
            counters: d.import_host_buffer("trace counters", &[self.counters]),
            readback: d.import_buffer("trace pixels readback", self.readback),
            sums_readback: d.import_buffer("trace sample sums readback", self.sums_readback),
            reads: Vec::new(),
        };
        for out in [h.counters, h.readback, h.sums_readback] {
            d.output(out);
        }
        let reads = (self.reads.iter())
            .map(|(name, raw, host, access)| {
                (if *host { d.import_host_buffer(name, &[*raw]) } else { d.import_buffer(name, *raw) }, *access)
            })
            .collect();
        d.shared.pixels = Some(h.pixels);
        self.handles = Some(Handles { reads, ..h });
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        let h = self.handles.as_ref().ok_or_else(|| Error::invalid("trace nodes", "declared before their buffers were imported"))?;
        if kind == PassKind::Readback {
            d.node(COPY_OUT, "copy to host", |p| {
                p.buffer(h.pixels, BufferAccess::TransferSrc)
                    .buffer(h.sums, BufferAccess::TransferSrc)
                    .buffer(h.readback, BufferAccess::TransferDst)
                    .buffer(h.sums_readback, BufferAccess::TransferDst);
            });
            return Ok(());
        }
        d.node(RESET, "reset sums", |p| {
            p.buffer(h.sums, BufferAccess::TransferDst);
        });
        d.node(TILES, self.name.clone(), |p| {
            p.split()
                .buffer(h.sums, BufferAccess::Storage(Shaders::Compute))
                .buffer(h.pixels, BufferAccess::StorageWrite(Shaders::Compute))
                .buffer(h.counters, BufferAccess::Storage(Shaders::Compute));
            for (handle, access) in &h.reads {
                p.buffer(*handle, *access);
            }
        });
        Ok(())
    }

    fn record(&mut self, step: u32, r: &Rec<'_>, f: &mut TraceFrame<'_>) -> Result<Split> {
        match step {
            RESET => f.pass.record_reset(r.dev, r.cmd),
            TILES => return f.tiles.next(r.dev, r.cmd),
            COPY_OUT => f.pass.record_copy_out(r.dev, r.cmd),
            _ => return Err(unknown_step("trace nodes", step)),
        }
        Ok(Split::Done)
    }
}

/// The node of `graph` that resets the sums (left out of a frame that goes on from them).
pub(crate) fn reset_node(graph: &FrameGraph<Trace>) -> Option<NodeId> {
    graph.index_of::<TraceNodes>().map(|pass| NodeId::Pass { pass, step: RESET })
}

//! Auto exposure (`output.auto_exposure`): a histogram of the frame's log2 luminance
//! (`exposure_histogram.comp`, after a clear), then its mean made into the exposure that
//! maps it to middle grey (`exposure.comp`), read by the host with the pixels and used by
//! the CPU's tone map. One pass for every integrator: it reads the frame's float pixels
//! where they are (a rasterized frame's readback buffer, a traced frame's output). The
//! histogram is a transient of the frame graph; the result has a buffer per frame slot.
//! `histogram` and `from_histogram` are the CPU twin, in the shaders' order of operations.

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu::barrier::{BufferAccess, Shaders};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader::{self, Binding};
use crate::gpu::{Buffer, BufferDesc, BufferMemory, ComputeDesc, Context, Pipeline};
use crate::render::frame_graph::{unknown_step, Bound, Declare, FrameKind, FramePass, NodeId, Rec};
use crate::render::graph::{BufferHandle, Graph, Split};
use crate::render::plan::{PassKind, Post};
use crate::render::stats::RenderStats;
use crate::shader_ids::{EXPOSURE_BINS, EXPOSURE_BINS_PER_EV, EXPOSURE_EV_OFFSET};

// `exposure_histogram.comp`'s, then `exposure.comp`'s.
const PIXELS: Binding = Binding::storage(0, 0);
const HISTOGRAM: Binding = Binding::storage(0, 1);
const BINS: Binding = Binding::storage(0, 0);
const RESULT: Binding = Binding::storage(0, 1);
/// The shaders' workgroup size, one bin an invocation.
const GROUP: u32 = 256;
const _: () = assert!(EXPOSURE_BINS == GROUP);
/// `exposure.comp`'s result: exposure, mean EV, pixels counted, padding.
const RESULT_BYTES: u64 = 16;

// The pass's steps in the frame graph.
const CLEAR: u32 = 0;
const HISTOGRAM_STEP: u32 = 1;
const REDUCE: u32 = 2;

/// What a frame's pixels said.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoExposure {
    /// 0.18 / 2^mean_ev: what the tone map multiplies by (times `output.exposure`).
    pub exposure: f32,
    /// The mean log2 luminance of the pixels counted (bin centres).
    pub mean_ev: f32,
    /// Pixels neither black nor non-finite.
    pub counted: u32,
}

pub struct ExposurePass {
    histogram: Pipeline,
    reduce: Pipeline,
    /// Per frame slot: the histogram's set and the reduction's, written by `bind`.
    sets: Vec<(DescriptorSets, DescriptorSets)>,
    results: Vec<Buffer>,
    count: u32,
    /// The histogram's handle in the graph `declare` went into.
    histogram_handle: Option<BufferHandle>,
    /// The graph's histogram buffer, once bound.
    histogram_buffer: vk::Buffer,
}

impl ExposurePass {
    /// For frames of `pixels` pixels, in `slots` frame slots.
    pub fn new(ctx: &Context, pixels: u64, slots: usize) -> Result<ExposurePass> {
        let count =
            u32::try_from(pixels).map_err(|_| Error::invalid("auto exposure", format!("{pixels} pixels is more than it counts")))?;
        let compute = |name, shader, bindings: &[Binding], push| {
            Pipeline::compute(ctx.device(), &ComputeDesc { name, shader, bindings, push_constant_size: push, specialization: &[] })
        };
        let histogram = compute("auto exposure histogram", shader::EXPOSURE_HISTOGRAM_COMP, &[PIXELS, HISTOGRAM], 4)?;
        let reduce = compute("auto exposure", shader::EXPOSURE_COMP, &[BINS, RESULT], 0)?;
        let mut sets = Vec::new();
        let mut results = Vec::new();
        for s in 0..slots.max(1) {
            sets.push((histogram.set0("auto exposure histogram set")?, reduce.set0("auto exposure set")?));
            let desc = BufferDesc { size: RESULT_BYTES, usage: vk::BufferUsageFlags::STORAGE_BUFFER, memory: BufferMemory::Readback };
            results.push(Buffer::new(ctx.device(), desc, &format!("auto exposure {s}"))?);
        }
        Ok(ExposurePass { histogram, reduce, sets, results, count, histogram_handle: None, histogram_buffer: vk::Buffer::null() })
    }

    /// Slot `slot`'s result, once its frame's fence has signalled.
    pub fn result(&self, slot: usize) -> Result<AutoExposure> {
        let bytes = self.results.get(slot).and_then(|b| b.mapped()).ok_or_else(|| Error::invalid("auto exposure", "no result to read"))?;
        let word = |k: usize| [bytes[4 * k], bytes[4 * k + 1], bytes[4 * k + 2], bytes[4 * k + 3]];
        Ok(AutoExposure {
            exposure: f32::from_le_bytes(word(0)),
            mean_ev: f32::from_le_bytes(word(1)),
            counted: u32::from_le_bytes(word(2)),
        })
    }
}

impl<K: FrameKind> FramePass<K> for ExposurePass {
    fn draws(&self, kind: PassKind) -> bool {
        kind == PassKind::AutoExposure
    }

    /// Three nodes after whatever writes the frame's pixels: the histogram (a transient)
    /// cleared, filled, and reduced into this slot's result, which the host reads.
    fn declare(&mut self, _kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        let pixels = d.shared.pixels.ok_or_else(|| Error::invalid("auto exposure", "the frame has no float pixels to read"))?;
        let bytes = EXPOSURE_BINS as u64 * 4;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let histogram = d.transient_buffer("auto exposure histogram", bytes, usage);
        let raws: Vec<vk::Buffer> = self.results.iter().map(|b| b.raw).collect();
        let result = d.import_buffer_per_slot("auto exposure", &raws);
        d.output(result);
        d.node(CLEAR, "auto exposure: clear the histogram", |u| {
            u.buffer(histogram, BufferAccess::TransferDst);
        });
        d.node(HISTOGRAM_STEP, "auto exposure: histogram of log2 luminance", |u| {
            u.buffer(pixels, BufferAccess::StorageRead(Shaders::Compute)).buffer(histogram, BufferAccess::Storage(Shaders::Compute));
        });
        d.node(REDUCE, "auto exposure: the exposure", |u| {
            u.buffer(histogram, BufferAccess::StorageRead(Shaders::Compute)).buffer(result, BufferAccess::StorageWrite(Shaders::Compute));
        });
        self.histogram_handle = Some(histogram);
        Ok(())
    }

    /// Writes the descriptor sets over the graph's histogram: `b.pixels[slot]` is what slot
    /// `slot`'s frames are read from (one for all).
    fn bind(&mut self, b: &Bound<'_>) -> Result<()> {
        let unbound = || Error::invalid("auto exposure", "bound before the frame graph made its histogram");
        let h = self.histogram_handle.ok_or_else(unbound)?;
        let histogram = b.graph.transient(h).ok_or_else(unbound)?;
        for (s, (hist_set, reduce_set)) in self.sets.iter().enumerate() {
            let px = b.pixels.get(s).or(b.pixels.last()).ok_or_else(|| Error::invalid("auto exposure", "no pixels to read"))?;
            hist_set.write(0, &[(PIXELS.binding, Resource::Storage(px)), (HISTOGRAM.binding, Resource::Storage(histogram))])?;
            reduce_set.write(0, &[(BINS.binding, Resource::Storage(histogram)), (RESULT.binding, Resource::Storage(&self.results[s]))])?;
        }
        self.histogram_buffer = histogram.raw;
        Ok(())
    }

    fn record(&mut self, step: u32, r: &Rec<'_>, _frame: &mut K::Frame<'_>) -> Result<Split> {
        if self.histogram_buffer == vk::Buffer::null() {
            return Err(Error::invalid("auto exposure", "recorded before bind"));
        }
        let (dev, cmd) = (r.dev, r.cmd);
        let sets = &self.sets[r.slot.min(self.sets.len() - 1)];
        match step {
            CLEAR => {
                // SAFETY: the histogram is the graph's live buffer with TRANSFER_DST usage;
                // the graph ordered its earlier uses before this.
                unsafe { dev.cmd_fill_buffer(cmd, self.histogram_buffer, 0, vk::WHOLE_SIZE, 0) };
            }
            HISTOGRAM_STEP => {
                self.histogram.bind(dev, cmd, sets.0.raw(0));
                // Rows of at most 65535 workgroups (every device's least maxComputeWorkGroupCount):
                // 2^32 pixels are 257 rows.
                let groups = self.count.div_ceil(GROUP).max(1);
                let row = groups.min(65535);
                // SAFETY: the layout has a 4-byte compute push range.
                unsafe {
                    dev.cmd_push_constants(cmd, self.histogram.layout, vk::ShaderStageFlags::COMPUTE, 0, &self.count.to_le_bytes());
                    dev.cmd_dispatch(cmd, row, groups.div_ceil(row), 1);
                }
            }
            REDUCE => {
                self.reduce.bind(dev, cmd, sets.1.raw(0));
                // SAFETY: a bound compute pipeline, one workgroup of one invocation a bin.
                unsafe { dev.cmd_dispatch(cmd, 1, 1, 1) };
            }
            _ => return Err(unknown_step("auto exposure", step)),
        }
        Ok(Split::Done)
    }

    /// Its two pipelines and its result buffers (the histogram is in the graph's transient
    /// memory).
    fn report(&self, _graph: &Graph<NodeId>, stats: &mut RenderStats) {
        stats.pipelines.push(format!("auto exposure ({} + {})", shader::EXPOSURE_HISTOGRAM_COMP, shader::EXPOSURE_COMP));
        stats.resources.extend(self.results.iter().enumerate().map(|(s, b)| (format!("auto exposure {s}"), b.memory_size())));
    }

    /// The tone map's exposure times the one slot `slot`'s pixels asked for (into `stats`).
    fn post(&self, slot: usize, post: Post, stats: &mut RenderStats) -> Result<Post> {
        let a = self.result(slot)?;
        stats.auto_exposure = Some(a);
        Ok(match post {
            Post::Encode { tonemap, exposure, encoding } => Post::Encode { tonemap, exposure: exposure * a.exposure, encoding },
            post => post,
        })
    }
}

/// The histogram `exposure_histogram.comp` makes of float RGBA pixels.
pub fn histogram(rgba: &[f32]) -> Vec<u32> {
    let mut bins = vec![0u32; EXPOSURE_BINS as usize];
    for p in rgba.chunks_exact(4) {
        let l = 0.2126f32 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
        if l > 0.0 && l.is_finite() {
            let at = (l.log2() + EXPOSURE_EV_OFFSET as f32) * EXPOSURE_BINS_PER_EV as f32 + 0.5;
            bins[at.floor().clamp(0.0, (EXPOSURE_BINS - 1) as f32) as usize] += 1;
        }
    }
    bins
}

/// What `exposure.comp` makes of a histogram (of `EXPOSURE_BINS` bins; other lengths are
/// summed alike, none counted is exposure 1): bin centres summed as its tree does.
pub fn from_histogram(bins: &[u32]) -> AutoExposure {
    let mut sum: Vec<f32> =
        (0..bins.len()).map(|k| bins[k] as f32 * (k as f32 / EXPOSURE_BINS_PER_EV as f32 - EXPOSURE_EV_OFFSET as f32)).collect();
    let mut count: Vec<u64> = bins.iter().map(|&n| n as u64).collect();
    if bins.is_empty() {
        (sum, count) = (vec![0.0], vec![0]);
    }
    let mut stride = bins.len() / 2;
    while stride > 0 {
        for k in 0..stride {
            sum[k] += sum[k + stride];
            count[k] += count[k + stride];
        }
        stride /= 2;
    }
    let (total, mean) = (count[0], if count[0] > 0 { sum[0] / count[0] as f32 } else { 0.0 });
    let counted = total.min(u32::MAX as u64) as u32;
    AutoExposure { exposure: if total > 0 { 0.18 / mean.exp2() } else { 1.0 }, mean_ev: mean, counted }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grey of luminance 2^e lands in the bin centred nearest e, and the exposure maps
    /// that bin's centre to 0.18.
    #[test]
    fn a_uniform_grey_gets_the_exposure_of_its_bin() {
        for e in [-3.0f32, 0.0, 0.3, 5.5] {
            let l = e.exp2();
            let px: Vec<f32> = (0..100).flat_map(|_| [l, l, l, 1.0]).collect();
            let r = from_histogram(&histogram(&px));
            assert_eq!(r.counted, 100);
            let centre = (e * 8.0 + 0.5).floor() / 8.0;
            assert!((r.mean_ev - centre).abs() < 1e-5, "{e}: {r:?}");
            assert!((r.exposure - 0.18 / centre.exp2()).abs() < 1e-5 * r.exposure, "{e}: {r:?}");
        }
        // Black, NaN and infinity are not counted; nothing counted is exposure 1.
        let r = from_histogram(&histogram(&[0.0, 0.0, 0.0, 1.0, f32::NAN, 0.0, 0.0, 1.0, f32::INFINITY, 1.0, 1.0, 1.0]));
        assert_eq!((r.counted, r.exposure), (0, 1.0));
        assert_eq!(from_histogram(&[]).exposure, 1.0);
    }
}

//! The offscreen target: colour (multisampled when asked, with a resolve), depth, the
//! supersampling levels, and the host buffers it is read back into. No swapchain.

mod attachments;

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu::barrier::{self, ImageState};
use crate::gpu::image::check_extent;
use crate::gpu::readback::Readback;
use crate::gpu::{ColorFormat, Context, Image};
pub(crate) use attachments::Attachments;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TargetDesc {
    pub width: u32,
    pub height: u32,
    pub format: ColorFormat,
    /// MSAA sample count: 1, or a count the device supports (lavapipe: 4).
    pub samples: u32,
    pub depth: bool,
    /// Render this many times larger in each direction and filter down (1, 2, 4, 8).
    pub supersampling: u32,
    /// Shaders read the readback too (auto exposure's histogram): a usage flag on it.
    pub readback_for_shaders: bool,
}

impl TargetDesc {
    pub fn new(width: u32, height: u32) -> Self {
        TargetDesc { width, height, format: ColorFormat::Rgba8Srgb, samples: 1, depth: true, supersampling: 1, readback_for_shaders: false }
    }
    pub fn supersampling(self, supersampling: u32) -> Self {
        TargetDesc { supersampling, ..self }
    }
    /// The size rendered at, before supersampling filters it down.
    pub fn render_size(&self) -> (u32, u32) {
        (self.width.saturating_mul(self.supersampling), self.height.saturating_mul(self.supersampling))
    }
    pub fn format(self, format: ColorFormat) -> Self {
        TargetDesc { format, ..self }
    }
    pub fn samples(self, samples: u32) -> Self {
        TargetDesc { samples, ..self }
    }
    pub fn depth(self, depth: bool) -> Self {
        TargetDesc { depth, ..self }
    }
    pub fn depth_format(&self) -> Option<vk::Format> {
        self.depth.then_some(crate::gpu::conv::DEPTH_FORMAT)
    }
}

/// A target: its description, and the host buffers its pixels are read back into, one per
/// frame slot. Its images are a frame graph's transients (`for_graph`: every integrator's
/// frame), or its own (`new`: the `Renderer`'s passes, recorded outside any graph).
pub struct Target {
    pub desc: TargetDesc,
    /// Its own images, in the order of `TargetDesc::images`; none where a graph makes them.
    images: Vec<Image>,
    /// One readback per frame slot (frames in flight); slot 0 always exists.
    readbacks: Vec<Readback>,
}

/// Checks a target description against the device before anything is created.
pub fn check(ctx: &Context, desc: &TargetDesc) -> Result<()> {
    let info = ctx.info();
    check_extent(&ctx.device, desc.width, desc.height)?;
    if ![1, 2, 4, 8].contains(&desc.supersampling) {
        return Err(Error::invalid("supersampling", format!("{} is not 1, 2, 4 or 8", desc.supersampling)));
    }
    let (rw, rh) = desc.render_size();
    check_extent(&ctx.device, rw, rh)?;
    if !info.msaa_counts.contains(&desc.samples) {
        return Err(Error::UnsupportedSamples {
            samples: desc.samples,
            device: info.name.clone(),
            format: format!("{:?} with D32_SFLOAT depth", desc.format),
            supported: info.msaa_counts.clone(),
        });
    }
    let features = ctx.device.format_properties(desc.format.vk()).optimal_tiling_features;
    if !features.contains(vk::FormatFeatureFlags::COLOR_ATTACHMENT) {
        return Err(Error::UnsupportedFormat { format: format!("{:?}", desc.format), feature: "colour attachment" });
    }
    let blit = vk::FormatFeatureFlags::BLIT_SRC | vk::FormatFeatureFlags::BLIT_DST | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
    if desc.supersampling > 1 && !features.contains(blit) {
        return Err(Error::UnsupportedFormat { format: format!("{:?}", desc.format), feature: "linear blits (for supersampling)" });
    }
    Ok(())
}

/// Checks a scene's output settings against the device before any GPU work, with errors
/// that name the scene file and the key at fault, the limit and the value.
pub fn check_scene_output(ctx: &Context, desc: &TargetDesc, file: &str) -> Result<()> {
    let info = ctx.info();
    let fail = |key: &str, problem: String| Err(Error::Scene { file: file.into(), key: key.into(), problem });
    let limit = info.max_image_dimension_2d;
    for (key, v) in [("output.width", desc.width), ("output.height", desc.height)] {
        if v > limit {
            return fail(key, format!("{v} is above the device limit maxImageDimension2D = {limit} of {}", info.name));
        }
    }
    let (rw, rh) = desc.render_size();
    if rw > limit || rh > limit {
        let fits = limit / desc.width.max(desc.height).max(1);
        return fail(
            "output.supersampling",
            format!(
                "{}x renders {}x{} x {} = {rw}x{rh}, above the device limit maxImageDimension2D = {limit}; at most {fits}x fits",
                desc.supersampling, desc.width, desc.height, desc.supersampling
            ),
        );
    }
    if !info.msaa_counts.contains(&desc.samples) {
        return fail(
            "output.msaa",
            format!("{}x MSAA is not supported by {}; supported sample counts: {:?}", desc.samples, info.name, info.msaa_counts),
        );
    }
    // The largest single image: the (multisampled) colour target at the render size.
    let bytes = rw as u64 * rh as u64 * desc.format.bytes_per_pixel() * desc.samples as u64;
    if bytes > info.max_memory_allocation_size {
        return fail(
            "output",
            format!(
                "the colour target ({rw}x{rh}, {:?}, {}x MSAA) needs {bytes} bytes, above the device limit \
                 maxMemoryAllocationSize = {}; lower width, height, supersampling or msaa",
                desc.format, desc.samples, info.max_memory_allocation_size
            ),
        );
    }
    check(ctx, desc).map_err(|e| Error::Scene { file: file.into(), key: "output".into(), problem: e.to_string() })
}

impl Target {
    /// A target with images of its own.
    pub fn new(ctx: &Context, desc: TargetDesc) -> Result<Target> {
        let mut target = Target::for_graph(ctx, desc)?;
        for (name, image) in desc.images() {
            target.images.push(Image::new(&ctx.device, image, &name)?);
        }
        Ok(target)
    }

    /// A target whose images the frame graph makes (`TargetDesc::images`): the readback
    /// alone.
    pub(crate) fn for_graph(ctx: &Context, desc: TargetDesc) -> Result<Target> {
        check(ctx, &desc)?;
        let readback = Readback::new(&ctx.device, desc.width, desc.height, desc.format, desc.readback_for_shaders, "target readback")?;
        Ok(Target { desc, images: Vec::new(), readbacks: vec![readback] })
    }

    /// Every image and buffer the target holds by name, with the device memory each holds:
    /// its own images (colour, resolve, depth, each supersampling level), the readback.
    pub fn resources(&self) -> Vec<(String, u64)> {
        let d = &self.desc;
        let mut out: Vec<(String, u64)> = d.images().into_iter().zip(&self.images).map(|((n, _), i)| (n, i.memory_size())).collect();
        out.push((format!("target readback {}x{} {:?}", d.width, d.height, d.format), self.readbacks[0].memory_size()));
        out
    }

    /// Its own images, for a recording outside any frame graph.
    fn own(&self) -> Result<Attachments<&Image>> {
        if self.images.is_empty() {
            return Err(Error::invalid("target", "its images are a frame graph's: it has none of its own to begin"));
        }
        Attachments::new(&self.desc, self.images.iter().collect())
    }

    /// Transitions its own attachments and begins dynamic rendering, clearing colour and
    /// depth. `depth_clear`: 0 for reverse-Z, 1 for conventional depth.
    pub(crate) fn begin(&self, dev: &ash::Device, cmd: vk::CommandBuffer, clear: [f32; 4], depth_clear: f32) -> Result<()> {
        let a = self.own()?;
        let to_attachment = |img: &Image, state| barrier::image_transition(img.raw, img.full_range(), ImageState::Undefined, state);
        let mut barriers = vec![to_attachment(a.color, ImageState::ColorAttachment)];
        barriers.extend(a.resolve.iter().map(|r| to_attachment(r, ImageState::ColorAttachment)));
        barriers.extend(a.depth.iter().map(|d| to_attachment(d, ImageState::DepthAttachment)));
        barrier::record(dev, cmd, &barriers, &[]);
        a.begin_rendering(dev, cmd, clear, depth_clear);
        Ok(())
    }

    /// Readbacks for `slots` frame slots in all (the attachments are shared: frames run on
    /// the GPU one after another; only the copies out must not overwrite each other).
    pub(crate) fn set_slots(&mut self, ctx: &Context, slots: usize) -> Result<()> {
        let d = self.desc;
        while self.readbacks.len() < slots {
            let name = format!("target readback {}", self.readbacks.len());
            self.readbacks.push(Readback::new(ctx.device(), d.width, d.height, d.format, d.readback_for_shaders, &name)?);
        }
        Ok(())
    }

    /// Frame slot `slot`'s readback.
    pub(crate) fn readback(&self, slot: usize) -> &Readback {
        &self.readbacks[slot]
    }

    /// Frame slot `slot`'s readback, where the target has one.
    pub(crate) fn readback_of(&self, slot: usize) -> Result<&Readback> {
        let n = self.readbacks.len();
        self.readbacks.get(slot).ok_or_else(|| Error::invalid(format!("frame slot {slot}"), format!("the target has {n} readbacks")))
    }

    /// Ends rendering into its own images and records the copy of the final pixels into
    /// the readback buffer.
    pub(crate) fn end(&self, dev: &ash::Device, cmd: vk::CommandBuffer) -> Result<()> {
        let a = self.own()?;
        a.end_rendering(dev, cmd);
        let to_src = |img: &Image, from| barrier::image_transition(img.raw, img.full_range(), from, ImageState::TransferSrc);
        barrier::record(dev, cmd, &[to_src(a.rendered(), ImageState::ColorAttachment)], &[]);
        for (level, dst) in a.levels.iter().enumerate() {
            barrier::record(
                dev,
                cmd,
                &[barrier::image_transition(dst.raw, dst.full_range(), ImageState::Undefined, ImageState::TransferDst)],
                &[],
            );
            a.record_blit(dev, cmd, level)?;
            barrier::record(dev, cmd, &[to_src(dst, ImageState::TransferDst)], &[]);
        }
        self.readback(0).record_copy(dev, cmd, a.last());
        Ok(())
    }
}

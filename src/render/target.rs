//! The offscreen target: colour (multisampled when asked, with a resolve), depth, and the
//! host buffer it is read back into. No swapchain.

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu::barrier::{self, ImageState};
use crate::gpu::image::check_extent;
use crate::gpu::mipmaps;
use crate::gpu::readback::Readback;
use crate::gpu::{ColorFormat, Context, Image, ImageDesc};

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

pub struct Target {
    pub desc: TargetDesc,
    /// Rendered into; multisampled when `samples > 1`.
    color: Image,
    /// The single-sampled image MSAA resolves into; absent without MSAA.
    resolve: Option<Image>,
    depth: Option<Image>,
    /// Supersampling: each image half the size of the one before, the last at output size.
    downsampled: Vec<Image>,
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
    pub fn new(ctx: &Context, desc: TargetDesc) -> Result<Target> {
        check(ctx, &desc)?;
        let dev = &ctx.device;
        let (w, h) = desc.render_size();
        let msaa = desc.samples > 1;
        let color_desc = if msaa {
            ImageDesc::color(w, h, desc.format)
                .samples(desc.samples)
                .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT)
        } else {
            ImageDesc::color(w, h, desc.format)
        };
        let color = Image::new(dev, color_desc, "target colour")?;
        let resolve = if msaa { Some(Image::new(dev, ImageDesc::color(w, h, desc.format), "target resolve")?) } else { None };
        let depth = if desc.depth { Some(Image::new(dev, ImageDesc::depth(w, h).samples(desc.samples), "target depth")?) } else { None };
        let mut downsampled = Vec::new();
        let (mut dw, mut dh) = (w, h);
        while dw > desc.width {
            (dw, dh) = (dw / 2, dh / 2);
            let usage = vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
            downsampled.push(Image::new(dev, ImageDesc::color(dw, dh, desc.format).usage(usage), &format!("target {dw}x{dh}"))?);
        }
        let readback = Readback::new(dev, desc.width, desc.height, desc.format, desc.readback_for_shaders, "target readback")?;
        Ok(Target { desc, color, resolve, depth, downsampled, readbacks: vec![readback] })
    }

    /// Every image and buffer of the target by name, with the device memory each holds:
    /// colour (multisampled with MSAA), resolve, depth, each supersampling level, readback.
    pub fn resources(&self) -> Vec<(String, u64)> {
        let d = &self.desc;
        let (w, h) = d.render_size();
        let mut out = vec![(format!("target colour {w}x{h} {:?} x{}", d.format, d.samples), self.color.memory_size())];
        if let Some(r) = &self.resolve {
            out.push((format!("target resolve {w}x{h} {:?}", d.format), r.memory_size()));
        }
        if let Some(z) = &self.depth {
            out.push((format!("target depth {w}x{h} D32 x{}", d.samples), z.memory_size()));
        }
        for i in &self.downsampled {
            out.push((format!("target supersampling level {}x{} {:?}", i.desc.width, i.desc.height, d.format), i.memory_size()));
        }
        out.push((format!("target readback {}x{} {:?}", d.width, d.height, d.format), self.readbacks[0].memory_size()));
        out
    }

    /// The single-sampled image rendering ends in.
    fn rendered(&self) -> &Image {
        self.resolve.as_ref().unwrap_or(&self.color)
    }

    /// Transitions the attachments and begins dynamic rendering, clearing colour and depth.
    /// `depth_clear`: 0 for reverse-Z, 1 for conventional depth.
    pub(crate) fn begin(&self, dev: &ash::Device, cmd: vk::CommandBuffer, clear: [f32; 4], depth_clear: f32) {
        let to_attachment = |img: &Image, state| barrier::image_transition(img.raw, img.full_range(), ImageState::Undefined, state);
        let mut barriers = vec![to_attachment(&self.color, ImageState::ColorAttachment)];
        barriers.extend(self.resolve.iter().map(|r| to_attachment(r, ImageState::ColorAttachment)));
        barriers.extend(self.depth.iter().map(|d| to_attachment(d, ImageState::DepthAttachment)));
        barrier::record(dev, cmd, &barriers, &[]);
        self.begin_rendering(dev, cmd, clear, depth_clear);
    }

    /// The images a frame graph tracks: the colour attachment, the resolve image (MSAA),
    /// depth, and each supersampling level in order.
    pub(crate) fn graph_images(&self) -> (&Image, Option<&Image>, Option<&Image>, &[Image]) {
        (&self.color, self.resolve.as_ref(), self.depth.as_ref(), &self.downsampled)
    }

    /// Supersampling level `level`: a linear blit from the level before (or the rendered
    /// image) into it; the graph has put both in their transfer layouts.
    pub(crate) fn record_blit(&self, dev: &ash::Device, cmd: vk::CommandBuffer, level: usize) {
        let src = if level == 0 { self.rendered() } else { &self.downsampled[level - 1] };
        mipmaps::blit_linear(dev, cmd, src, 0, &self.downsampled[level], 0);
    }

    /// The final image into frame slot `slot`'s readback (the graph makes it visible).
    pub(crate) fn record_copy_out(&self, dev: &ash::Device, cmd: vk::CommandBuffer, slot: usize) {
        self.readback(slot).record_image_copy(dev, cmd, self.downsampled.last().unwrap_or(self.rendered()));
    }

    /// Ends dynamic rendering (and with it the MSAA resolve).
    pub(crate) fn end_rendering(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: matches `begin_rendering`.
        unsafe { dev.cmd_end_rendering(cmd) };
    }

    /// Begins dynamic rendering with the attachments already in their layouts.
    pub(crate) fn begin_rendering(&self, dev: &ash::Device, cmd: vk::CommandBuffer, clear: [f32; 4], depth_clear: f32) {
        let mut color = vk::RenderingAttachmentInfo::default()
            .image_view(self.color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: clear } });
        if let Some(r) = &self.resolve {
            // The multisampled samples are not needed once averaged into the resolve image.
            color = color
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(r.view)
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        let colors = [color];
        let depth = self.depth.as_ref().map(|d| {
            vk::RenderingAttachmentInfo::default()
                .image_view(d.view)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: depth_clear, stencil: 0 } })
        });
        let extent = self.color.extent(); // the render size, before supersampling
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        let mut info = vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&colors);
        if let Some(d) = depth.as_ref() {
            info = info.depth_attachment(d);
        }
        let viewport =
            vk::Viewport { x: 0.0, y: 0.0, width: extent.width as f32, height: extent.height as f32, min_depth: 0.0, max_depth: 1.0 };
        // SAFETY: `cmd` is recording and the attachments are in the layouts named above.
        unsafe {
            dev.cmd_begin_rendering(cmd, &info);
            dev.cmd_set_viewport(cmd, 0, &[viewport]);
            dev.cmd_set_scissor(cmd, 0, &[area]);
        }
        crate::gpu::pipeline::set_front_face(dev, cmd, false);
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

    /// Ends rendering and records the copy of the final pixels into the readback buffer.
    pub(crate) fn end(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        self.end_into(dev, cmd, 0);
    }

    /// `end`, copying into frame slot `slot`'s readback.
    pub(crate) fn end_into(&self, dev: &ash::Device, cmd: vk::CommandBuffer, slot: usize) {
        // SAFETY: matches `begin`.
        unsafe { dev.cmd_end_rendering(cmd) };
        let mut src = self.rendered();
        let to_src = |img: &Image, from| barrier::image_transition(img.raw, img.full_range(), from, ImageState::TransferSrc);
        barrier::record(dev, cmd, &[to_src(src, ImageState::ColorAttachment)], &[]);
        // Each halving with a linear filter samples exactly between four source pixels: a
        // 2x2 box filter, so a chain of them is the full box filter of the factor.
        for dst in &self.downsampled {
            barrier::record(
                dev,
                cmd,
                &[barrier::image_transition(dst.raw, dst.full_range(), ImageState::Undefined, ImageState::TransferDst)],
                &[],
            );
            // Checked when the target was made: the format supports linear blits.
            mipmaps::blit_linear(dev, cmd, src, 0, dst, 0);
            barrier::record(dev, cmd, &[to_src(dst, ImageState::TransferDst)], &[]);
            src = dst;
        }
        self.readback(slot).record_copy(dev, cmd, src);
    }
}

//! The target's images as a frame records over them, wherever they live: a frame graph's
//! transients (the integrators' frames) or the target's own (`Renderer`). The graph puts
//! them in their layouts; these record the rendering scope, the supersampling blits and the
//! image the readback copies.

use ash::vk;

use super::TargetDesc;
use crate::error::{Error, Result};
use crate::gpu::{mipmaps, Image, ImageDesc};

impl TargetDesc {
    /// The target's images, each with its name (as `--stats` lists it) and description, in
    /// the order `Attachments::new` takes them: colour (multisampled with MSAA), the resolve
    /// image (MSAA), depth, then each supersampling level, half the size of the one before,
    /// the last at output size.
    pub(crate) fn images(&self) -> Vec<(String, ImageDesc)> {
        let (w, h) = self.render_size();
        let (format, samples) = (self.format, self.samples);
        let mut out = Vec::new();
        let color = ImageDesc::color(w, h, format);
        let name = format!("target colour {w}x{h} {format:?} x{samples}");
        if samples > 1 {
            // The samples live only in the rendering scope: averaged into the resolve image.
            let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT;
            out.push((name, color.samples(samples).usage(usage)));
            out.push((format!("target resolve {w}x{h} {format:?}"), color));
        } else {
            out.push((name, color));
        }
        if self.depth {
            out.push((format!("target depth {w}x{h} D32 x{samples}"), ImageDesc::depth(w, h).samples(samples)));
        }
        for k in 1..=self.levels() {
            let (dw, dh) = (w >> k, h >> k);
            let usage = vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
            out.push((format!("target supersampling level {dw}x{dh} {format:?}"), ImageDesc::color(dw, dh, format).usage(usage)));
        }
        out
    }

    /// Supersampling levels: one per halving (the factor is 1, 2, 4 or 8: `check`).
    fn levels(&self) -> usize {
        self.supersampling.max(1).ilog2() as usize
    }

    /// How many images `images` lists.
    pub(crate) fn image_count(&self) -> usize {
        1 + (self.samples > 1) as usize + self.depth as usize + self.levels()
    }
}

/// The target's images by role: the images themselves for a recording, their handles in a
/// frame graph, or anything else listed in the order of `TargetDesc::images`.
pub(crate) struct Attachments<T> {
    /// Rendered into; multisampled when `samples > 1`.
    pub color: T,
    /// The single-sampled image MSAA resolves into; absent without MSAA.
    pub resolve: Option<T>,
    pub depth: Option<T>,
    /// Supersampling: each image half the size of the one before, the last at output size.
    pub levels: Vec<T>,
}

impl<T> Attachments<T> {
    /// `images` in the order of `desc.images()`.
    pub fn new(desc: &TargetDesc, images: Vec<T>) -> Result<Attachments<T>> {
        let expected = desc.image_count();
        if images.len() != expected {
            return Err(Error::invalid("target", format!("{} images for a target of {expected}", images.len())));
        }
        let mut it = images.into_iter();
        let color = it.next().ok_or_else(|| Error::invalid("target", "no colour image"))?;
        let resolve = if desc.samples > 1 { it.next() } else { None };
        let depth = if desc.depth { it.next() } else { None };
        Ok(Attachments { color, resolve, depth, levels: it.collect() })
    }
}

impl<T: Copy> Attachments<T> {
    /// The single-sampled image rendering ends in.
    pub fn rendered(&self) -> T {
        self.resolve.unwrap_or(self.color)
    }

    /// The image at output size: the last supersampling level, or the rendered image.
    pub fn last(&self) -> T {
        self.levels.last().copied().unwrap_or(self.rendered())
    }

    /// Supersampling level `level`'s source: the level before, or the rendered image.
    pub fn blit_source(&self, level: usize) -> T {
        if level == 0 {
            self.rendered()
        } else {
            self.levels[level - 1]
        }
    }
}

impl Attachments<&Image> {
    /// Begins dynamic rendering with the attachments already in their layouts, clearing
    /// colour and depth. `depth_clear`: 0 for reverse-Z, 1 for conventional depth.
    pub fn begin_rendering(&self, dev: &ash::Device, cmd: vk::CommandBuffer, clear: [f32; 4], depth_clear: f32) {
        let mut color = vk::RenderingAttachmentInfo::default()
            .image_view(self.color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: clear } });
        if let Some(r) = self.resolve {
            // The multisampled samples are not needed once averaged into the resolve image.
            color = color
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(r.view)
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        let colors = [color];
        let depth = self.depth.map(|d| {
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

    /// Ends dynamic rendering (and with it the MSAA resolve).
    pub fn end_rendering(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: matches `begin_rendering`.
        unsafe { dev.cmd_end_rendering(cmd) };
    }

    /// Supersampling level `level`: a linear blit from the level before (or the rendered
    /// image) into it, both in their transfer layouts. Each halving with a linear filter
    /// samples exactly between four source pixels: a 2x2 box filter, so a chain of them is
    /// the full box filter of the factor.
    pub fn record_blit(&self, dev: &ash::Device, cmd: vk::CommandBuffer, level: usize) -> Result<()> {
        let missing = || Error::invalid("target", format!("has no supersampling level {level}"));
        let dst = self.levels.get(level).ok_or_else(missing)?;
        let src = self.blit_source(level);
        // Checked when the target was described: the format supports linear blits.
        mipmaps::blit_linear(dev, cmd, src, 0, dst, 0);
        Ok(())
    }
}
